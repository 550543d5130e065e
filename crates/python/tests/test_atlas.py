"""`kirchhoff.atlas()` against `kirchhoff atlas`: the five tables bitwise, the same
counts, the same one-line errors; thread counts; the tables in dataframe tools without
a copy; interruption."""

import _thread
import re
import threading
import time

import duckdb
import polars as pl
import pyarrow as pa
import pytest

import kirchhoff
from test_kirchhoff import assert_tables_equal, read_parquet

# A small atlas (a few seconds): a 3 × 2 shape grid at the paper's density and a
# 3-station density family through the paper's body whose boundaries are traced as
# curves (atlas-curves, atlas-events).
ATLAS_SPEC = """
name = "python-atlas"
modes = "all"
[ratio]
existence = 120
end_points = 120
[atlas]
b_over_a = { values = [0.5, 0.7, 0.9] }
c_over_b = { values = [0.4, 0.8] }
[atlas.families.density]
param = "density_ratio"
logspace = [0.5, 2.0, 3]
curves = true
"""

NAMES = ["bodies", "zones", "boundaries", "curves", "events"]


@pytest.fixture(scope="module")
def spec_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("atlas") / "atlas.toml"
    path.write_text(ATLAS_SPEC)
    return path


@pytest.fixture(scope="module")
def by_cli(spec_file, cli):
    """The command line's run of the spec: its folder and what it printed."""
    out = spec_file.parent / "out"
    printed = cli("atlas", spec_file, "--out", out, "--no-plot", "--threads", 2)
    return out, printed


@pytest.fixture(scope="module")
def one_thread(spec_file):
    return kirchhoff.atlas(str(spec_file), threads=1)


def test_atlas_equals_cli(by_cli, one_thread):
    out, printed = by_cli
    at = one_thread
    for name in NAMES:
        want = read_parquet(out / f"atlas-{name}.parquet")
        table = getattr(at, name)
        assert_tables_equal(pa.table(table), want)
        assert table.metadata["atlas_bodies"] == "9"
        assert table.metadata["git_commit"] == kirchhoff.GIT_COMMIT
    # the counts the command line prints: bodies, classes, zone and boundary rows
    m = re.search(
        r"(\d+) bodies \((\d+) failed\) .*: (\d+) structure classes, (\d+) zone rows, "
        r"(\d+) boundary rows",
        printed,
    )
    assert m, printed
    bodies, failed, classes, zone_rows, boundary_rows = map(int, m.groups())
    assert (bodies, failed) == (at.bodies.num_rows, 0)
    assert (zone_rows, boundary_rows) == (at.zones.num_rows, at.boundaries.num_rows)
    assert classes == len(at.classes)
    m = re.search(r"family density: (\d+) boundary curves, (\d+) codimension-2 events", printed)
    assert m, printed
    curves = pl.DataFrame(at.curves)
    assert int(m.group(1)) == curves["curve"].n_unique() > 0
    assert int(m.group(2)) == at.events.num_rows
    # every body's class is listed with its canonical sequence
    frame = pl.DataFrame(at.bodies)
    assert frame["status"].unique().to_list() == ["ok"]
    pairs = set(frame.select("class", "canonical_sequence").iter_rows())
    assert pairs == set(at.classes.items())
    assert repr(at).startswith("kirchhoff.Atlas(9 bodies, ")


def test_an_atlas_body_is_its_zone_map(one_thread):
    # independent of the atlas's code path: the family's station at rho_s/rho_f = 1 is
    # the paper's body, whose zone map `zones()` computes on its own with the same
    # sampling; the atlas's rows for it are that map's, body columns in front
    bodies = pl.DataFrame(one_thread.bodies)
    paper = bodies.filter((pl.col("set") == "density") & (pl.col("p") == 1.0))
    assert paper.height == 1
    index = paper["body"][0]
    zm = kirchhoff.zones(
        kirchhoff.Spec('modes = "all"\n[ratio]\nexistence = 120\nend_points = 120\n'),
        threads=1,
    )
    for atlas_t, zones_t in [(one_thread.zones, zm.zones), (one_thread.boundaries, zm.boundaries)]:
        rows = pl.DataFrame(atlas_t).filter(pl.col("body") == index)
        mine = pl.DataFrame(zones_t)
        assert rows.select(mine.columns).equals(mine)
    assert paper["n_zones"][0] == pl.DataFrame(zm.zones).filter(~pl.col("fine_window")).height


def test_threads_give_identical_atlases(spec_file, one_thread):
    two = kirchhoff.atlas(kirchhoff.Spec.read(spec_file), threads=2)
    for name in NAMES:
        assert_tables_equal(pa.table(getattr(two, name)), pa.table(getattr(one_thread, name)))
    assert (two.classes, two.warnings, two.notes) == (
        one_thread.classes,
        one_thread.warnings,
        one_thread.notes,
    )


def test_without_curves(spec_file, one_thread):
    at = kirchhoff.atlas(spec_file, curves=False)
    for name in ["bodies", "zones", "boundaries"]:
        assert_tables_equal(pa.table(getattr(at, name)), pa.table(getattr(one_thread, name)))
    for name in ["curves", "events"]:
        t = getattr(at, name)
        assert t.num_rows == 0 and t.column_names == getattr(one_thread, name).column_names


def test_atlas_tables_open_without_copies(one_thread):
    zones, bodies = one_thread.zones, one_thread.bodies
    address = lambda table: table.column("r_lo").chunks[0].buffers()[1].address
    first, second = pa.table(zones), pa.table(zones)
    assert address(first) == address(second)
    frame = pl.DataFrame(zones)
    assert frame["r_lo"].to_arrow().buffers()[1].address == address(first)
    # the zone count of every body, three ways
    counted = duckdb.sql(
        "SELECT b.body, b.n_zones, count(*) FILTER (WHERE NOT z.fine_window) AS n "
        "FROM bodies b JOIN zones z ON z.body = b.body GROUP BY ALL ORDER BY b.body"
    ).fetchall()
    assert len(counted) == bodies.num_rows
    assert all(n_zones == n for _, n_zones, n in counted)
    per_body = frame.filter(~pl.col("fine_window")).group_by("body").len().sort("body")
    assert per_body["len"].to_list() == [n for _, _, n in counted]


@pytest.mark.parametrize(
    "text, key",
    [
        ('[ratio]\nexistence = 50\n[atlas]\nb_over_a = { values = [0.5, -1.0] }\n', "atlas.b_over_a"),
        ("[ratio]\nexistence = 50\n[atlas]\nbogus = 1\n", "bogus"),
        (
            '[ratio]\nexistence = 50\n[atlas.families.x]\nparam = "d"\nvalues = [1.0]\n',
            "atlas.families.x.param",
        ),
        ("[ratio]\nexistence = 50\n", "atlas"),
    ],
)
def test_bad_specs_raise_the_cli_message(cli_error, tmp_path, text, key):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    want = cli_error("atlas", path, "--out", tmp_path / "out", "--no-plot")
    assert f"key `{key}`" in want, want
    with pytest.raises(ValueError) as err:
        kirchhoff.atlas(path)
    assert str(err.value) == want
    assert not (tmp_path / "out").exists()
    with pytest.raises(ValueError, match=r"^spec: expected a kirchhoff\.Spec, a path"):
        kirchhoff.atlas(3.5)


def test_ctrl_c_stops_a_long_atlas():
    # 2 304 bodies take minutes on one thread; a Ctrl-C after 0.5 s must end the call
    # long before (it is checked between blocks and inside each body's zone map)
    spec = kirchhoff.Spec(
        '[ratio]\nexistence = 400\n[atlas]\nb_over_a = { linspace = [0.04, 0.98, 48] }\n'
        "c_over_b = { linspace = [0.04, 0.98, 48] }\n",
        name="long-atlas.toml",
    )
    timer = threading.Timer(0.5, _thread.interrupt_main)
    started = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        kirchhoff.atlas(spec, threads=1)
    elapsed = time.perf_counter() - started
    timer.join()
    assert elapsed < 10.0, f"the atlas ran on for {elapsed:.2f} s after Ctrl-C"
    assert kirchhoff.zones(threads=1).zones.num_rows == 19
