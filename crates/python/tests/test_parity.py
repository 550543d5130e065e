"""Issue 25: specs from keyword arguments and dicts (the same spec structs as the command
line: bitwise the same tables), `pure()` and `poincare()` against the command line's
tables, `Table.to_pandas()`/`to_polars()`, and Ctrl-C stopping `trajectory()` and
`lyapunov()` between integration steps."""

import json
import signal
import subprocess
import sys
import textwrap
import time

import pandas as pd
import polars as pl
import pyarrow as pa
import pytest

import kirchhoff
from conftest import ROOT
from test_kirchhoff import assert_tables_equal, read_parquet

# what differs between a keyword call and the spec file it spells: the spec's text and
# the name it is reported under (the numbers, the other provenance and the schema do not)
SPEC_KEYS = {b"spec", b"spec_path"}


def without_spec(t) -> pa.Table:
    table = pa.table(t)
    meta = {k: v for k, v in table.schema.metadata.items() if k not in SPEC_KEYS}
    return table.replace_schema_metadata(meta)


# the spec file that the keywords of test_metamorphic_zones_keywords_equal_the_spec_file
# spell (written by hand, in another order and with comments: the parsed structs agree)
ZONES_SPEC = """
energy = 2.0
modes = ["T_a", "T_c", "F_bc"]
name = "kw"
[ratio]
end_points = 40
existence = 150   # per mode
[body]
rho_f = 1.0
a = 1.0
b = 0.7
c = 0.5
rho_s = 1.3
[tolerances]
boundary_rtol = 1e-12
rtol = 1e-10
[zones]
min_width_rel = 0.01
"""


def test_metamorphic_zones_keywords_equal_the_spec_file(cli, tmp_path):
    kw = kirchhoff.zones(
        body=kirchhoff.Body(1.0, 0.7, 0.5, rho_s=1.3),
        ratio={"existence": 150, "end_points": 40},
        modes=["T_a", "T_c", "F_bc"],
        energy=2.0,
        tolerances={"rtol": 1e-10, "boundary_rtol": 1e-12},
        name="kw",
    )
    spec = kirchhoff.zones(kirchhoff.Spec(ZONES_SPEC))
    as_dict = kirchhoff.zones(
        {
            "name": "kw",
            "energy": 2.0,
            "modes": ["T_a", "T_c", "F_bc"],
            "body": {"a": 1.0, "b": 0.7, "c": 0.5, "rho_s": 1.3, "rho_f": 1.0},
            "ratio": {"existence": 150, "end_points": 40},
            "tolerances": {"rtol": 1e-10, "boundary_rtol": 1e-12},
        }
    )
    for got in (kw, as_dict):
        for a, b in [
            (got.zones, spec.zones),
            (got.boundaries, spec.boundaries),
            (got.stability, spec.stability),
        ]:
            assert_tables_equal(without_spec(a), without_spec(b))
    assert kw.zones.metadata["spec_path"] == "<keywords>"
    # the metadata's spec is a spec file: the command line computes the same tables from it
    path = tmp_path / "kw.toml"
    path.write_text(kw.zones.metadata["spec"])
    cli("zones", path, "--out", tmp_path / "out", "--no-plot")
    for table, name in [(kw.zones, "zones.parquet"), (kw.boundaries, "zone-boundaries.parquet")]:
        assert_tables_equal(without_spec(table), without_spec(read_parquet(tmp_path / "out" / name)))


def test_zones_keywords_default_to_the_paper_spec():
    # keys left out are those of sweeps/zones.toml: the paper's body given explicitly
    # is the paper's diagram, bitwise
    kw, paper = kirchhoff.zones(body=kirchhoff.Body()), kirchhoff.zones()
    for a, b in [(kw.zones, paper.zones), (kw.boundaries, paper.boundaries)]:
        assert_tables_equal(without_spec(a), without_spec(b))
    assert pl.DataFrame(kw.zones).filter(~pl.col("fine_window")).height == 11


def test_metamorphic_atlas_keywords_equal_the_spec_file(tmp_path):
    # tests/browser/atlas.toml spelled as keywords (its left-out keys, the engine's
    # defaults, are the paper zone spec's values the keywords fill in)
    kw = kirchhoff.atlas(
        name="browser-check",
        modes="all",
        ratio={"existence": 120, "end_points": 120},
        b_over_a={"values": [0.5, 0.7, 0.9]},
        c_over_b={"values": [0.4, 0.8]},
        families={"density": {"param": "density_ratio", "logspace": [0.5, 2.0, 3]}},
        threads=2,
    )
    spec = kirchhoff.atlas(ROOT / "tests/browser/atlas.toml", threads=2)
    assert kw.bodies.num_rows == 9
    for name in ["bodies", "zones", "boundaries", "curves", "events"]:
        assert_tables_equal(without_spec(getattr(kw, name)), without_spec(getattr(spec, name)))
    assert kw.classes == spec.classes
    assert "[atlas.families.density]" in kw.bodies.metadata["spec"]


def test_keyword_spec_errors():
    with pytest.raises(ValueError, match=r"^body: give a spec or keyword arguments"):
        kirchhoff.zones(kirchhoff.Spec.paper(), body=kirchhoff.Body())
    with pytest.raises(ValueError, match=r"^<keywords>:\d+:1: key `foo`: unknown field `foo`"):
        kirchhoff.zones(body={"a": 1.0, "foo": 2.0})
    with pytest.raises(ValueError, match=r"^<keywords>:\d+:1: key `body\.c`: zones needs one body, the spec has 2"):
        kirchhoff.zones(body={"c": {"values": [0.5, 0.6]}})
    with pytest.raises(ValueError, match=r"^body: a spec's body is an ellipsoid or diagonal tensors"):
        kirchhoff.zones(body=kirchhoff.Body.from_tensors([[3, 0.1, 0], [0.1, 3, 0], [0, 0, 4]], [1, 1, 1]))
    with pytest.raises(ValueError, match=r"^ratio: expected a dict"):
        kirchhoff.zones(ratio=400)
    with pytest.raises(ValueError, match=r"^body\.b: None is not a value"):
        kirchhoff.zones(body={"b": None})
    with pytest.raises(ValueError, match=r"^spec: missing: give a spec"):
        kirchhoff.atlas()
    # a body from diagonal tensors is the spec's m, i
    t = kirchhoff.Body.from_tensors([2.6, 2.9, 3.6], [0.43, 0.64, 0.68])
    zm = kirchhoff.zones(body=t, ratio={"existence": 40, "end_points": 10})
    assert "m = [2.6, 2.9, 3.6]" in zm.zones.metadata["spec"]


# ---- pure modes and Poincaré sections against the command line ----


@pytest.mark.parametrize("axis, ratio", [("a", 0.3333), ("b", -1.25), ("c", 2.0)])
def test_pure_matches_cli(cli, axis, ratio):
    want = json.loads(cli("pure", "--axis", axis, "--ratio", ratio, "--p", 1.5, "--json"))
    assert kirchhoff.pure(kirchhoff.Body(), axis, ratio, p=1.5) == want


def test_pure_range_equals_cli_table(cli, tmp_path):
    body = kirchhoff.Body(1.0, 0.7, 0.4)
    cli("pure", "--axis", "all", "--range", "-1,2,301", "--p", 2.0, "--a", 1.0, "--b", 0.7,
        "--c", 0.4, "--out", tmp_path / "pure.parquet")
    got = kirchhoff.pure(body, "all", range=(-1.0, 2.0, 301), p=2.0)
    assert got.num_rows == 3 * 301
    assert_tables_equal(pa.table(got), read_parquet(tmp_path / "pure.parquet"))


def test_pure_errors():
    body = kirchhoff.Body()
    with pytest.raises(ValueError, match=r"^axis: must be a, b or c \(or all with range=\), got 'd'"):
        kirchhoff.pure(body, "d", 1.0)
    with pytest.raises(ValueError, match=r"^range: give ratio or range, not both"):
        kirchhoff.pure(body, "a", 1.0, range=(0.0, 1.0, 3))
    with pytest.raises(ValueError, match=r"^range: expected \(start, stop, n\) with start < stop"):
        kirchhoff.pure(body, "a", range=(1.0, 0.0, 3))
    with pytest.raises(ValueError, match=r"^p: must be a finite number > 0"):
        kirchhoff.pure(body, "a", 1.0, p=0.0)


@pytest.mark.parametrize(
    "kwargs, args",
    [
        (dict(figure="tcflipchao", plane="p_c=0", direction="rising"),
         ["--figure", "tcflipchao", "--plane", "p_c=0", "--direction", "rising"]),
        (dict(p=[0.1, -2.0, 0.3], l=[1.0, 0.2, 0.5], plane="L_B=0", direction="both", rtol=1e-10),
         ["--p", "0.1,-2,0.3", "--l", "1,0.2,0.5", "--plane", "L_B=0", "--direction", "both",
          "--rtol", 1e-10]),
    ],
)
def test_poincare_equals_cli_table(cli, tmp_path, kwargs, args):
    cli("poincare", *args, "--t-end", 300, "--out", tmp_path / "sec.parquet")
    got = kirchhoff.poincare(kirchhoff.Body(), t_end=300.0, **kwargs)
    assert got.num_rows > 10
    assert_tables_equal(pa.table(got), read_parquet(tmp_path / "sec.parquet"))


def test_poincare_errors():
    body = kirchhoff.Body()
    with pytest.raises(ValueError, match=r"^plane: unknown coordinate 'q_a'"):
        kirchhoff.poincare(body, figure="tcflipchao", t_end=1.0, plane="q_a=0")
    with pytest.raises(ValueError, match=r"^plane: expected COORDINATE=VALUE"):
        kirchhoff.poincare(body, figure="tcflipchao", t_end=1.0, plane="l_a")
    with pytest.raises(ValueError, match=r"^direction: expected rising, falling or both"):
        kirchhoff.poincare(body, figure="tcflipchao", t_end=1.0, direction="up")
    with pytest.raises(ValueError, match=r"^t_end: missing"):
        kirchhoff.poincare(body, figure="tcflipchao")


# ---- tables in pandas and polars ----


def test_to_pandas_and_to_polars():
    t = kirchhoff.zones().zones
    frame = t.to_pandas()
    assert isinstance(frame, pd.DataFrame)
    assert list(frame.columns) == t.column_names and len(frame) == t.num_rows
    assert frame.equals(pa.table(t).to_pandas())
    # pandas >= 3 reads the PyCapsule stream itself
    assert frame.equals(pd.DataFrame.from_arrow(t))
    assert frame["zone"].tolist()[:3] == ["1", "2", "3"]
    pf = t.to_polars()
    assert isinstance(pf, pl.DataFrame) and pf.equals(pl.DataFrame(t))


@pytest.mark.parametrize("method, missing", [("to_pandas", "pandas"), ("to_pandas", "pyarrow"),
                                             ("to_polars", "polars")])
def test_to_dataframe_without_the_library_says_what_to_install(monkeypatch, method, missing):
    t = kirchhoff.floquet_many(kirchhoff.Body(), "T_c", [1.0, 2.0])
    monkeypatch.setitem(sys.modules, missing, None)  # `import missing` raises ImportError
    with pytest.raises(ImportError, match=rf"^Table\.{method}\(\) needs {missing}, which cannot be "
                                          rf"imported .*: pip install "):
        getattr(t, method)()


# ---- Ctrl-C ----

# A run far beyond the integrator's 10^7-step budget: left alone it ends with a
# RuntimeError after every one of those steps; a Ctrl-C stops it at the next poll of the
# cancellation hook (every 256 steps).
LONG_RUN = {
    "trajectory": "kirchhoff.trajectory(body, figure='tcflipchao', t_end=1e12, samples=2)",
    "trajectory_body_frame": "kirchhoff.trajectory(body, figure='tcflipchao', t_end=1e12, "
                             "samples=2, body_frame=True)",
    "lyapunov": "kirchhoff.lyapunov(body, figure='tcflipchao', t_end=1e9, interval=1e3)",
}


@pytest.mark.parametrize("call", sorted(LONG_RUN))
def test_regress_ctrl_c_stops_a_long_integration(call):
    child = textwrap.dedent(f"""
        import kirchhoff
        body = kirchhoff.Body()
        print("started", flush=True)
        try:
            {LONG_RUN[call]}
            print("finished")
        except KeyboardInterrupt:
            print("interrupted")
        except RuntimeError as e:
            print("ran to its end:", e)
    """)
    proc = subprocess.Popen([sys.executable, "-c", child], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "started"
    time.sleep(0.5)  # well inside the integration
    sent = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    # (a generous bound, only so that a broken build fails instead of hanging)
    out, err = proc.communicate(timeout=300)
    stopped = time.perf_counter() - sent
    assert out.strip() == "interrupted", out + err
    assert proc.returncode == 0, err
    assert stopped < 30, f"stopped {stopped:.1f} s after SIGINT"
