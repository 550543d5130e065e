#!/usr/bin/env python3
"""The tables open untouched in pyarrow, polars and DuckDB (issue: outputs that feed
dataframes). Writes fresh tables with the kirchhoff binary into a temporary folder, then
checks columns, types and row counts with each library. Run by `make pycheck`
(part of `make test`), which installs the libraries into .venv from PyPI."""

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import duckdb
import polars as pl
import pyarrow as pa
import pyarrow.parquet as pq

ATLAS_BODY = {
    "body": pa.int64(), "set": pa.string(), "p": pa.float64(), "b_over_a": pa.float64(),
    "c_over_b": pa.float64(), "density_ratio": pa.float64(),
}

# a small atlas: a 2 x 2 shape grid and a 3-station family through the paper's body
ATLAS_SPEC = """modes = "all"
[ratio]
existence = 100
end_points = 100
[atlas]
b_over_a = { values = [0.6, 0.9] }
c_over_b = { values = [0.5, 0.8] }
[atlas.families.b]
param = "b"
values = [0.7, 0.8, 0.9]
"""

EXPECTED = {
    "stability.parquet": {
        "index": pa.int64(), "body_index": pa.int64(),
        # each row's body (schema version 2): null a..rho_f for a body given by tensors
        "a": pa.float64(), "b": pa.float64(), "c": pa.float64(), "rho_s": pa.float64(),
        "rho_f": pa.float64(), "m_a": pa.float64(), "m_b": pa.float64(), "m_c": pa.float64(),
        "i_a": pa.float64(), "i_b": pa.float64(), "i_c": pa.float64(), "mode": pa.string(),
        "family": pa.string(), "r": pa.float64(), "r_over_ms": pa.float64(),
        "energy": pa.float64(), "k": pa.float64(), "period": pa.float64(),
        "trace": pa.float64(), "log10_abs_trace": pa.float64(), "mu": pa.float64(),
        "lambda": pa.float64(), "stability": pa.string(), "trace_tol": pa.float64(),
        "det_residual": pa.float64(),
        "first_integral_drift": pa.float64(), "closure_error": pa.float64(),
        "steps": pa.int64(), "status": pa.string(), "error": pa.string(),
    },
    "zone-boundaries.parquet": {
        "mode": pa.string(), "r": pa.float64(), "r_over_ms": pa.float64(),
        "kind": pa.string(), "level": pa.float64(), "bracket": pa.float64(),
        "check_offset": pa.float64(), "check_below": pa.float64(),
        "check_above": pa.float64(),
    },
    "zones.parquet": {
        "zone": pa.string(), "number": pa.int64(), "fine_window": pa.bool_(),
        "r_lo": pa.float64(), "r_hi": pa.float64(), "r_lo_over_ms": pa.float64(),
        # mode lists as Arrow list<string> (schema version 2; "none" is the empty list)
        "r_hi_over_ms": pa.float64(), "modes_present": pa.list_(pa.string()),
        "modes_unstable": pa.list_(pa.string()), "modes_unknown": pa.list_(pa.string()),
    },
    "atlas-bodies.parquet": {
        "body": pa.int64(), "set": pa.string(), "p": pa.float64(), "b_over_a": pa.float64(),
        "c_over_b": pa.float64(), "density_ratio": pa.float64(), "a": pa.float64(),
        "b": pa.float64(), "c": pa.float64(), "rho_s": pa.float64(), "rho_f": pa.float64(),
        "m_a": pa.float64(), "m_b": pa.float64(), "m_c": pa.float64(), "i_a": pa.float64(),
        "i_b": pa.float64(), "i_c": pa.float64(), "m_s": pa.float64(), "status": pa.string(),
        "error": pa.string(), "n_zones": pa.int64(), "n_windows": pa.int64(),
        "n_boundaries": pa.int64(), "n_warnings": pa.int64(), "sequence": pa.string(),
        "canonical_sequence": pa.string(), "class": pa.string(),
    },
    "trajectory.parquet": {
        "t": pa.float64(), "p_a": pa.float64(), "p_b": pa.float64(), "p_c": pa.float64(),
        "l_a": pa.float64(), "l_b": pa.float64(), "l_c": pa.float64(),
        "energy": pa.float64(), "p_dot_p": pa.float64(), "l_dot_p": pa.float64(),
    },
}

# the schema version the tables carry in their metadata (crates/sweep/src/schema.rs,
# SCHEMA_VERSION; CHANGELOG.md lists each version's changes)
SCHEMA_VERSION = b"2"

passed = 0
failed = 0


def check(cond, what):
    global passed, failed
    if cond:
        passed += 1
    else:
        failed += 1
        print(f"FAIL: {what}", file=sys.stderr)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        subprocess.run([args.bin, "zones", "--out", str(d), "--no-plot"], check=True,
                       stdout=subprocess.DEVNULL)
        subprocess.run([args.bin, "integrate", "--p", "2,0,0.0001", "--l", "0.0001,0.0001,1",
                        "--t-end", "50", "--samples", "501", "--out", str(d / "trajectory.parquet")],
                       check=True, stdout=subprocess.DEVNULL)
        (d / "atlas.toml").write_text(ATLAS_SPEC)
        subprocess.run([args.bin, "atlas", str(d / "atlas.toml"), "--out", str(d), "--no-plot"],
                       check=True, stdout=subprocess.DEVNULL)
        EXPECTED["atlas-zones.parquet"] = {**ATLAS_BODY, **EXPECTED["zones.parquet"]}
        EXPECTED["atlas-boundaries.parquet"] = {**ATLAS_BODY, **EXPECTED["zone-boundaries.parquet"]}
        rows = {}
        for name, cols in EXPECTED.items():
            path = d / name
            # pyarrow
            t = pq.read_table(path)
            check(t.schema.names == list(cols), f"{name}: pyarrow columns {t.schema.names}")
            for c, ty in cols.items():
                check(t.schema.field(c).type == ty, f"{name}.{c}: pyarrow type {t.schema.field(c).type}")
            meta = pq.read_metadata(path).metadata
            for key in [b"tool_version", b"git_commit", b"created", b"units", b"schema_version"]:
                check(key in meta, f"{name}: metadata key {key}")
            check(meta.get(b"schema_version") == SCHEMA_VERSION,
                  f"{name}: schema_version {meta.get(b'schema_version')}")
            json.loads(meta[b"units"])
            rows[name] = t.num_rows
            check(t.num_rows > 0, f"{name}: rows")
            # polars
            df = pl.read_parquet(path)
            check(df.columns == list(cols), f"{name}: polars columns")
            check(df.height == t.num_rows, f"{name}: polars rows {df.height}")
            # DuckDB
            n = duckdb.sql(f"SELECT count(*) FROM read_parquet('{path}')").fetchall()[0][0]
            check(n == t.num_rows, f"{name}: duckdb rows {n}")
            names = [r[0] for r in duckdb.sql(f"DESCRIBE SELECT * FROM read_parquet('{path}')").fetchall()]
            check(names == list(cols), f"{name}: duckdb columns {names}")
        # a query a user would write: the eleven zones and their unstable modes
        z = duckdb.sql(f"SELECT zone, modes_unstable FROM read_parquet('{d / 'zones.parquet'}') "
                       "WHERE NOT fine_window ORDER BY r_lo").fetchall()
        check(len(z) == 11, f"eleven zones, got {len(z)}")
        check(z[0] == ("1", ["T_b"]), f"zone 1 {z[0]}")
        # the list functions on the list columns: the zones where T_b is unstable, and the
        # zones with no unstable mode, whose list is empty (zones 4 and 11; the zone table
        # `kirchhoff zones` prints for the paper's body)
        tb = duckdb.sql(f"SELECT zone FROM read_parquet('{d / 'zones.parquet'}') "
                        "WHERE NOT fine_window AND list_contains(modes_unstable, 'T_b') "
                        "ORDER BY r_lo").fetchall()
        check([r[0] for r in tb] == ["1", "2", "7"], f"zones where T_b is unstable: {tb}")
        none = duckdb.sql(f"SELECT list(zone ORDER BY r_lo) FROM read_parquet('{d / 'zones.parquet'}') "
                          "WHERE len(modes_unstable) = 0 AND len(modes_present) > 0"
                          ).fetchall()[0][0]
        check(none == ["4", "11"], f"zones with no unstable mode: {none}")
        # polars reads the lists as lists
        zl = pl.read_parquet(d / "zones.parquet").filter(pl.col("modes_unstable").list.contains("T_b"))
        check(zl.filter(~pl.col("fine_window"))["zone"].to_list() == ["1", "2", "7"],
              f"polars: zones where T_b is unstable {zl['zone'].to_list()}")
        # every point of the paper's body evaluates: no mode's stability is unknown
        u = duckdb.sql(f"SELECT count(*) FROM read_parquet('{d / 'zones.parquet'}') "
                       "WHERE len(modes_unknown) > 0").fetchall()[0][0]
        check(u == 0, f"zones with modes_unknown: {u}")
        check(rows["trajectory.parquet"] == 501, "trajectory rows")
        # the atlas: one row per body; the family's paper body has the eleven zones
        check(rows["atlas-bodies.parquet"] == 7, f"atlas bodies {rows['atlas-bodies.parquet']}")
        a = duckdb.sql(f"SELECT count(*) FROM read_parquet('{d / 'atlas-zones.parquet'}') z JOIN "
                       f"read_parquet('{d / 'atlas-bodies.parquet'}') b USING (body) "
                       "WHERE b.set = 'b' AND b.p = 0.8 AND NOT z.fine_window").fetchall()[0][0]
        check(a == 11, f"atlas: the paper's body has eleven zones, got {a}")
        cl = pl.read_parquet(d / "atlas-bodies.parquet").group_by("class").len()
        check(cl.height >= 2, f"atlas: structure classes {cl.height}")
        st = pl.read_parquet(d / "stability.parquet")
        check(st.filter(pl.col("status") == "ok").height == st.height, "every sweep row ok")
        # a sharded run of the same spec, read as a Hive-style dataset by each library
        run = d / "run"
        # `kirchhoff sweep` refuses the [zones] table it would ignore: the zone spec without it
        zones_spec = (Path(__file__).resolve().parent.parent / "sweeps" / "zones.toml").read_text()
        assert "\n[zones]" in zones_spec, "sweeps/zones.toml has a [zones] table"
        spec = d / "sweep.toml"
        spec.write_text(zones_spec.split("\n[zones]")[0] + "\n")
        subprocess.run([args.bin, "sweep", str(spec), "--out", str(run), "--shards", "3",
                        "--shard", "0-2"], check=True, stdout=subprocess.DEVNULL)
        glob = str(run / "stability" / "*" / "*.parquet")
        dset = __import__("pyarrow.dataset").dataset.dataset(
            run / "stability", format="parquet", partitioning="hive")
        sharded = dset.to_table().sort_by("index")
        check(sharded.num_rows == st.height, f"sharded: pyarrow dataset rows {sharded.num_rows}")
        check(sharded.column("shard").to_pylist()[-1] in (2, "0002"), "sharded: hive column")
        check(sharded.drop(["shard"]).column("trace").equals(pa.table(st.to_arrow()).column("trace")),
              "sharded: the same traces as the unsharded table")
        n = duckdb.sql(f"SELECT count(*), count(DISTINCT shard) FROM read_parquet('{glob}', "
                       "hive_partitioning = true)").fetchall()[0]
        check(n == (st.height, 3), f"sharded: duckdb {n}")
        lf = pl.scan_parquet(glob, hive_partitioning=True).select(pl.len()).collect()
        check(lf.item() == st.height, f"sharded: polars scan {lf.item()}")
    print(f"dataframes: {passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
