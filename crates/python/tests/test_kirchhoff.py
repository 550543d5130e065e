"""The Python module against the command line: the same numbers bitwise, the same tables,
the same one-line errors; the tables read by pyarrow, polars and DuckDB without a copy;
thread counts and interruption."""

import _thread
import inspect
import json
import math
import threading
import time

import duckdb
import numpy as np
import polars as pl
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq
import pytest

import kirchhoff

# provenance that differs between two runs of the same computation (time, process, the
# run's id in an output folder); git_commit is checked on its own
RUN_KEYS = {b"created", b"command_line", b"run_id", b"git_commit"}

SWEEP_SPEC = """
name = "python-check"
energy = 2.5
modes = "all"
[body]
a = 3.0
b = 2.0
c = { values = [1.0, 1.2] }
[ratio]
values = [0.5, 1.7, 3.9, 4.1, 5.5, 7.3]
"""


def read_parquet(path) -> pa.Table:
    """A table the command line wrote, with its file's key-value metadata (the
    provenance) as the schema metadata, where the module's tables carry it."""
    table = pq.read_table(path)
    meta = dict(pq.read_metadata(path).metadata)
    del meta[b"ARROW:schema"]
    return table.replace_schema_metadata(meta)


def assert_tables_equal(actual: pa.Table, expected: pa.Table):
    """Same schema (names, types, nullability, metadata less RUN_KEYS) and the same
    values: bitwise for floats (NaN and signed zeros included), nulls in the same rows."""
    assert actual.schema.names == expected.schema.names
    for a, e in zip(actual.schema, expected.schema):
        assert (a.name, a.type, a.nullable) == (e.name, e.type, e.nullable)
    meta = lambda t: {k: v for k, v in (t.schema.metadata or {}).items() if k not in RUN_KEYS}
    assert meta(actual) == meta(expected)
    assert actual.num_rows == expected.num_rows
    for name in actual.schema.names:
        a = actual.column(name).combine_chunks()
        e = expected.column(name).combine_chunks()
        assert a.is_null().to_pylist() == e.is_null().to_pylist(), name
        if pa.types.is_floating(a.type):
            bits = lambda c: pc.fill_null(c, 0.0).to_numpy(zero_copy_only=False).view(np.int64)
            assert np.array_equal(bits(a), bits(e)), name
        else:
            assert a.to_pylist() == e.to_pylist(), name


# ---- bodies ----


def test_body_matches_cli(cli):
    want = json.loads(cli("body", "--json", "--a", 1.5, "--c", 0.5, "--rho-f", 2))
    body = kirchhoff.Body(a=1.5, c=0.5, rho_f=2.0)
    assert [body.m[n][n] for n in range(3)] == want["M"]
    assert [body.i[n][n] for n in range(3)] == want["I"]
    assert body.m_s == want["M_s"]
    assert list(body.alpha_beta_gamma) == want["alpha_beta_gamma"]
    assert body.ellipsoid == {"a": 1.5, "b": 0.8, "c": 0.5, "rho_s": 1.0, "rho_f": 2.0}


def test_paper_body():
    # DESIGN.md §1 / paper §2.1: M = (2.6455, 2.9464, 3.6059), I = (0.4275, 0.6383, 0.6769)
    body = kirchhoff.Body()
    assert [round(body.m[n][n], 4) for n in range(3)] == [2.6455, 2.9464, 3.6059]
    assert [round(body.i[n][n], 4) for n in range(3)] == [0.4275, 0.6383, 0.6769]
    assert round(body.m_s, 4) == 2.0106
    assert math.isclose(sum(body.alpha_beta_gamma), 2.0, rel_tol=1e-14)
    assert body.modes == ["T_a", "T_b", "T_c", "F_bc", "F_cb", "F_ac"]
    assert body.existence("F_ac") == (2 * body.m[1][1], 2 * body.m[2][2])
    assert body == kirchhoff.Body(1.0, 0.8, 0.6, 1.0, 1.0) != kirchhoff.Body(b=0.7)
    # the signature Python shows (help(), the stubs) has the paper's body as its defaults
    defaults = {k: p.default for k, p in inspect.signature(kirchhoff.Body).parameters.items()}
    assert defaults == body.ellipsoid


def test_body_from_tensors():
    diag = kirchhoff.Body.from_tensors([2.0, 3.0, 4.0], [0.5, 0.6, 0.7])
    full = kirchhoff.Body.from_tensors(np.diag([2.0, 3.0, 4.0]), np.diag([0.5, 0.6, 0.7]))
    assert diag == full
    assert diag.m == ((2.0, 0.0, 0.0), (0.0, 3.0, 0.0), (0.0, 0.0, 4.0))
    assert diag.s == ((0.0,) * 3,) * 3
    assert diag.m_s is None and diag.alpha_beta_gamma is None and diag.ellipsoid is None
    # no M_s: no r / M_s
    assert kirchhoff.floquet(diag, "T_a", 1.0).ratio_over_ms is None


def test_body_errors():
    with pytest.raises(ValueError, match=r"\ba\b.*\[1e-30, 1e30\]"):
        kirchhoff.Body(a=-1.0)
    with pytest.raises(ValueError, match="rho_f"):
        kirchhoff.Body(rho_f=float("nan"))
    with pytest.raises(ValueError, match=r"^m: expected 3 numbers"):
        kirchhoff.Body.from_tensors([1.0, 2.0], [1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="positive definite"):
        kirchhoff.Body.from_tensors([1.0, -2.0, 3.0], [1.0, 1.0, 1.0])


# ---- one point ----


@pytest.mark.parametrize(
    "args",
    [
        ("T_c", 3.9231, 1.0, 1e-10),
        ("T_b", 2.3, 2.5, 1e-12),
        ("F_ac", 5.8929, 1.0, 1e-10),  # near the T_a / F_ac separatrix: long, growing
        ("F_bc", 6.0, 0.3, 1e-8),
        ("T_a", 5.2928, 1.0, 1e-10),  # Tr C beyond the float range: trace inf, null in JSON
    ],
)
def test_floquet_matches_cli(cli, args):
    mode, ratio, energy, rtol = args
    want = json.loads(
        cli("floquet", "--json", "--mode", mode, "--ratio", ratio, "--energy", energy, "--rtol", rtol)
    )
    res = kirchhoff.floquet(kirchhoff.Body(), mode, ratio, energy=energy, rtol=rtol)
    got = res.to_dict()
    assert sorted(got) == sorted(want)
    for key in want:
        assert got[key] == want[key], key
    # the attributes are the same numbers (complex and non-finite in Python's own form)
    assert res.mode == mode and res.stability == want["stability"]
    assert res.lambda_ == want["lambda"] and res.mu == want["mu"]
    assert res.trace == want["trace"] or (want["trace"] is None and math.isinf(res.trace))
    for z, w in zip(res.multipliers, want["multipliers"], strict=True):
        for v, wv in zip((z.real, z.imag), w):
            assert v == wv if wv is not None else not math.isfinite(v)
    assert res.exists_for == tuple(want["exists_for"]) and res.exists


@pytest.mark.parametrize("mode, ratio", [("T_a", 99.0), ("T_c", 6.0), ("F_ac", 1.0)])
def test_regress_floquet_absent_mode_equals_cli(cli, mode, ratio):
    # issue 25: a ratio outside the mode's existence range is an answer, not an error, as
    # `kirchhoff floquet --json` gives it (exists: false and the range)
    want = json.loads(cli("floquet", "--json", "--mode", mode, "--ratio", ratio))
    assert want["exists"] is False
    res = kirchhoff.floquet(kirchhoff.Body(), mode, ratio)
    assert res.to_dict() == want
    assert res.exists is False and res.exists_for == tuple(want["exists_for"])
    assert (res.mode, res.ratio, res.energy, res.family) == (mode, ratio, 1.0, want["family"])
    # one name per quantity: r (and the old ratio, kept)
    assert res.r == res.ratio == want["r"] == want["ratio"]
    assert res.stability is None and res.trace is None and res.multipliers is None
    assert "exists=False" in repr(res)


def test_floquet_errors():
    body = kirchhoff.Body()
    with pytest.raises(ValueError, match=r"^mode: unknown mode 'T_d': allowed T_a, T_b"):
        kirchhoff.floquet(body, "T_d", 1.0)
    with pytest.raises(ValueError, match=r"^ratio: must be a finite number > 0, got -1"):
        kirchhoff.floquet(body, "T_c", -1.0)
    with pytest.raises(ValueError, match=r"^energy: must be a finite number > 0, got inf"):
        kirchhoff.floquet(body, "T_c", 1.0, energy=math.inf)
    with pytest.raises(ValueError, match=r"^rtol: must be between 1e-14 and 1e-3, got 0.1"):
        kirchhoff.floquet(body, "T_c", 1.0, rtol=0.1)


# ---- many points ----


def test_floquet_many_equals_cli_sweep(cli, tmp_path):
    # the sweep's points of the first body, in its order (modes, then ratios), given as
    # arrays: the same rows as `kirchhoff sweep`, bitwise
    spec = tmp_path / "one.toml"
    spec.write_text(SWEEP_SPEC.replace("c = { values = [1.0, 1.2] }", "c = 1.2"))
    cli("sweep", spec, "--out", tmp_path / "out")
    want = read_parquet(tmp_path / "out/stability.parquet")
    body = kirchhoff.Body(a=3.0, b=2.0, c=1.2)
    ratios = np.array([0.5, 1.7, 3.9, 4.1, 5.5, 7.3])
    modes = [m for m in body.modes for _ in ratios]
    got = pa.table(kirchhoff.floquet_many(body, modes, np.tile(ratios, 6), energy=2.5))
    assert set(got.column("status").to_pylist()) == {"ok", "absent"}
    drop = lambda t: t.replace_schema_metadata({})
    assert_tables_equal(drop(got), drop(want))


def test_floquet_many_rows_equal_floquet():
    body = kirchhoff.Body()
    ratios = [0.3, 2.0, 4.0, 5.0, 6.0]
    t = pa.table(kirchhoff.floquet_many(body, "T_c", ratios, rtol=1e-11))
    assert t.column("status").to_pylist() == ["ok", "ok", "ok", "ok", "absent"]
    for row, r in zip(t.to_pylist(), ratios[:4]):
        one = kirchhoff.floquet(body, "T_c", r, rtol=1e-11)
        assert (row["trace"], row["mu"], row["lambda"], row["steps"]) == (
            one.trace,
            one.mu,
            one.lambda_,
            one.steps,
        )
    # the same points from a numpy array (the buffer) and a generator (iterated)
    for ratios_in in (np.array(ratios), (r for r in ratios)):
        again = pa.table(kirchhoff.floquet_many(body, "T_c", ratios_in, rtol=1e-11))
        assert_tables_equal(again.select(range(20)), t.select(range(20)))
    # integers from an array that is not of doubles
    ints = pa.table(kirchhoff.floquet_many(body, "T_b", np.array([1, 2, 3])))
    assert ints.column("r").to_pylist() == [1.0, 2.0, 3.0]
    empty = kirchhoff.floquet_many(body, "T_c", [])
    assert empty.num_rows == 0 and pa.table(empty).schema.names == t.schema.names


def test_floquet_many_errors():
    body = kirchhoff.Body()
    with pytest.raises(ValueError, match=r"^ratios\[1\]: r = P·P/E must be a finite number > 0, got NaN"):
        kirchhoff.floquet_many(body, "T_c", [1.0, math.nan])
    with pytest.raises(ValueError, match=r"^ratios: expected a 1-D array or a sequence of numbers"):
        kirchhoff.floquet_many(body, "T_c", "1.0")
    with pytest.raises(ValueError, match=r"^modes: 1 names for 2 ratios"):
        kirchhoff.floquet_many(body, ["T_c"], [1.0, 2.0])
    with pytest.raises(ValueError, match=r"^modes\[1\]: unknown mode 'F_ab'"):
        kirchhoff.floquet_many(body, ["T_c", "F_ab"], [1.0, 2.0])
    with pytest.raises(ValueError, match=r"threads: 5000: allowed 0 \(all cores\) \.\.= 4096"):
        kirchhoff.floquet_many(body, "T_c", [1.0], threads=5000)


# ---- zone maps and sweeps against the command line ----


def test_zones_default_equals_cli(cli, tmp_path):
    cli("zones", "--out", tmp_path, "--no-plot")
    zm = kirchhoff.zones()
    assert zm.warnings == []
    for table, name in [
        (zm.zones, "zones.parquet"),
        (zm.boundaries, "zone-boundaries.parquet"),
        (zm.stability, "stability.parquet"),
    ]:
        want = read_parquet(tmp_path / name)
        got = pa.table(table)
        assert_tables_equal(got, want)
        assert table.metadata["git_commit"] == kirchhoff.GIT_COMMIT
        assert table.num_rows == want.num_rows and table.column_names == want.schema.names
    zones = pl.DataFrame(zm.zones).filter(~pl.col("fine_window"))
    assert zones["zone"].to_list() == [str(n) for n in range(1, 12)]
    # print(t) shows the rows: all of a small table, the ends of a large one
    lines = str(zm.zones).splitlines()
    # (10 columns: `modes_unknown` joined the zones table, issue 27 item 4)
    assert lines[0] == "kirchhoff.Table: 19 rows × 10 columns"
    assert lines[1].split() == zm.zones.column_names
    assert [line.split()[0] for line in lines[2:]] == pa.table(zm.zones)["zone"].to_pylist()
    lines = str(zm.stability).splitlines()
    assert len(lines) == 2 + 21 and lines[12].split()[0] == "…" and lines[-1].split()[0] == "7199"


def test_zones_of_a_spec_file_equals_cli(cli, tmp_path):
    spec = tmp_path / "z.toml"
    spec.write_text(
        'name = "coarse"\n[body]\nc = 0.5\n[ratio]\nexistence = 150\nend_points = 40\n'
        "[zones]\nmin_width = 0.02\n"
    )
    cli("zones", spec, "--out", tmp_path / "out", "--no-plot", cwd=tmp_path)
    # the same path as the command line was given (spec_path in the metadata)
    zm = kirchhoff.zones(kirchhoff.Spec.read(spec))
    assert zm.zones.metadata["min_width"] == "0.02"
    for table, name in [(zm.zones, "zones.parquet"), (zm.boundaries, "zone-boundaries.parquet")]:
        assert_tables_equal(pa.table(table), read_parquet(tmp_path / "out" / name))
    # min_width given here wins over the spec's
    assert kirchhoff.zones(spec, min_width=0.0).zones.metadata["min_width"] == "0"


def test_sweep_equals_cli(cli, tmp_path):
    spec = tmp_path / "sweep.toml"
    spec.write_text(SWEEP_SPEC)
    cli("sweep", spec, "--out", tmp_path / "out")
    want = read_parquet(tmp_path / "out/stability.parquet")
    got = kirchhoff.sweep(str(spec))
    assert got.num_rows == 2 * 6 * 6
    assert_tables_equal(pa.table(got), want)
    # the spec as text, reported under the same name: the same table
    same = kirchhoff.sweep(kirchhoff.Spec(SWEEP_SPEC, name=str(spec)))
    assert_tables_equal(pa.table(same), want)


def test_threads_give_identical_tables():
    one, two = kirchhoff.zones(threads=1), kirchhoff.zones(threads=2)
    for a, b in [(one.zones, two.zones), (one.boundaries, two.boundaries), (one.stability, two.stability)]:
        assert_tables_equal(pa.table(a), pa.table(b))
    body = kirchhoff.Body()
    r = np.linspace(0.01, 7.2, 3001)
    a, b = (kirchhoff.floquet_many(body, "F_ac", r, threads=n) for n in (1, 2))
    assert_tables_equal(pa.table(a), pa.table(b))


# ---- the tables in dataframe tools ----


def test_tables_open_without_copies():
    t = kirchhoff.zones().stability
    first, second = pa.table(t), pa.table(t)
    address = lambda table: table.column("r").chunks[0].buffers()[1].address
    # two imports see the module's own buffer: nothing was copied
    assert address(first) == address(second)
    frame = pl.DataFrame(t)
    assert frame["r"].to_arrow().buffers()[1].address == address(first)
    assert frame.shape == (t.num_rows, t.num_columns)
    # polars reads a stream as a struct Series; unnested it is the same frame
    assert pl.from_arrow(t).struct.unnest().equals(frame)
    assert frame.schema["stability"] == pl.String and frame.schema["steps"] == pl.Int64
    counts = duckdb.sql(
        "SELECT mode, count(*) AS n, count(*) FILTER (WHERE stability = 'unstable') AS u "
        "FROM t GROUP BY mode ORDER BY mode"
    ).fetchall()
    assert [row[:2] for row in counts] == [(m, 1200) for m in sorted(kirchhoff.Body().modes)]
    unstable = (
        frame.filter(pl.col("stability") == "unstable").group_by("mode").len().sort("mode")
    )
    assert [(m, u) for m, _, u in counts if u] == list(unstable.iter_rows())
    units = json.loads(t.metadata["units"])
    assert units["r"] == "P.P/E (mass)" and set(units) == set(t.column_names)
    assert first.schema.metadata[b"spec_path"] == b"sweeps/zones.toml (built in)"


# ---- errors ----


def test_spec_errors_name_the_key(tmp_path):
    with pytest.raises(ValueError, match=r"^s\.toml:2:1: key `foo`: unknown field `foo`"):
        kirchhoff.Spec("[body]\nfoo = 1\n", name="s.toml")
    values = kirchhoff.Spec("[ratio]\nvalues = [1.0, 2.0]\n", name="v.toml")
    with pytest.raises(ValueError, match=r"^v\.toml:1:1: key `ratio\.existence`: zones samples"):
        kirchhoff.zones(values)
    two = kirchhoff.Spec("[body]\nc = { values = [0.5, 0.6] }\n[ratio]\nexistence = 10\n", name="b.toml")
    with pytest.raises(ValueError, match=r"^b\.toml:2:1: key `body\.c`: zones needs one body, the spec has 2"):
        kirchhoff.zones(two)
    with pytest.raises(ValueError, match=r"^min_width: must be a finite number >= 0, got -1"):
        kirchhoff.zones(min_width=-1.0)
    with pytest.raises(ValueError, match=r"key `ratio\.linspace`: \[ratio\] needs exactly one of"):
        kirchhoff.sweep(kirchhoff.Spec("energy = 1\n"))
    with pytest.raises(ValueError, match=r"cannot read '.*missing\.toml'"):
        kirchhoff.sweep(tmp_path / "missing.toml")
    with pytest.raises(ValueError, match=r"^spec: expected a kirchhoff\.Spec, a path"):
        kirchhoff.sweep(42)


# ---- interruption ----


def test_ctrl_c_stops_a_long_sweep():
    # 6 modes × 400 000 points take several seconds on one thread; a Ctrl-C after 0.3 s
    # must end the call within a fraction of that
    spec = kirchhoff.Spec("[ratio]\nexistence = 400000\n", name="long.toml")
    timer = threading.Timer(0.3, _thread.interrupt_main)
    started = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        kirchhoff.sweep(spec, threads=1)
    elapsed = time.perf_counter() - started
    timer.join()
    assert elapsed < 1.5, f"the sweep ran on for {elapsed:.2f} s after Ctrl-C"
    # the module works on afterwards
    assert kirchhoff.zones(threads=1).zones.num_rows == 19


def test_tables_have_mode_lists_body_columns_and_the_schema_version():
    # issue 25, "Tables" (CHANGELOG.md, schema version 2): mode lists are list<string>,
    # the empty list for none; a body-grid sweep's rows carry their bodies
    zm = kirchhoff.zones()
    z = pa.table(zm.zones)
    for name in ["modes_present", "modes_unstable", "modes_unknown"]:
        assert z.schema.field(name).type == pa.list_(pa.string()), name
    # zone 1 of the paper's body: T_b unstable (the zone table `kirchhoff zones` prints)
    assert z["modes_unstable"].to_pylist()[0] == ["T_b"]
    assert [] in z["modes_unstable"].to_pylist()
    for t in [zm.zones, zm.boundaries, zm.stability]:
        assert t.metadata["schema_version"] == "2"
    st = pa.table(kirchhoff.sweep({
        "modes": ["T_c"], "body": {"b": {"values": [0.7, 0.9]}}, "ratio": {"values": [1.0]},
    }))
    assert st["body_index"].to_pylist() == [0, 1]
    assert st["b"].to_pylist() == [0.7, 0.9]
    assert st["a"].to_pylist() == [1.0, 1.0] and st["c"].to_pylist() == [0.6, 0.6]
    for k, b in enumerate([0.7, 0.9]):
        body = kirchhoff.Body(b=b)
        m = [body.m[j][j] for j in range(3)]
        assert [st[n][k].as_py() for n in ["m_a", "m_b", "m_c"]] == m
