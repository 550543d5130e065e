"""A stability atlas queried with polars, in process: which zone structures occur over a
grid of ellipsoid shapes, in what sequence their zones come, and the zones of the paper's
body along a density family. No files: the tables go from the engine to polars without
a copy.

    make python && .venv/bin/python examples/python/atlas_polars.py [SPEC]

SPEC defaults to a 12 × 12 shape grid and a 5-station density family (149 bodies, a
few seconds of CPU);
``sweeps/atlas.toml`` is the full atlas of ``make atlas`` (48 × 48, tens of minutes).
"""

import sys

import polars as pl

import kirchhoff

SMALL = """
name = "shape-grid"
modes = "all"
[ratio]                   # each body's zone map samples r = P·P/E as `kirchhoff zones`
existence = 200
end_points = 200
[atlas]                   # b = a·(b/a), c = b·(c/b): every body has a > b > c
b_over_a = { linspace = [0.1, 0.95, 12] }
c_over_b = { linspace = [0.1, 0.95, 12] }
[atlas.families.density]  # the paper's shape (1, 0.8, 0.6), rho_s/rho_f from 0.2 to 5
param = "density_ratio"
logspace = [0.2, 5.0, 5]
"""

spec = kirchhoff.Spec.read(sys.argv[1]) if len(sys.argv) > 1 else kirchhoff.Spec(SMALL, name="shape-grid.toml")
at = kirchhoff.atlas(spec, curves=False)
print(at)
for w in at.warnings:
    print("warning:", w)

bodies = pl.DataFrame(at.bodies)
zones = pl.DataFrame(at.zones)

# the structure classes of the shape grid: how many bodies, over which shapes, and the
# canonical zone sequence (unstable modes per zone, axes named by increasing M)
grid = bodies.filter(pl.col("set") == "grid")
classes = (
    grid.group_by("class", "canonical_sequence")
    .agg(
        bodies=pl.len(),
        n_zones=pl.col("n_zones").first(),
        b_over_a=pl.format("{}–{}", pl.col("b_over_a").min().round(2), pl.col("b_over_a").max().round(2)),
        c_over_b=pl.format("{}–{}", pl.col("c_over_b").min().round(2), pl.col("c_over_b").max().round(2)),
    )
    .sort(["bodies", "class"], descending=[True, False])
)
with pl.Config(tbl_rows=-1, fmt_str_lengths=120, tbl_hide_dataframe_shape=True):
    print(f"{grid.height} shapes, {classes.height} structure classes; the 10 most frequent:")
    print(classes.head(10).select("class", "bodies", "n_zones", "b_over_a", "c_over_b", "canonical_sequence"))

    # the number of zones over the shape grid (rows: b/a, columns: c/b)
    print("zones per body (rows b/a, columns c/b):")
    print(
        grid.select(pl.col("b_over_a").round(3), pl.col("c_over_b").round(3), "n_zones")
        .pivot(on="c_over_b", index="b_over_a", values="n_zones")
        .sort("b_over_a")
    )

    # the paper's body along the density family: its zones, r = P·P/E, unstable modes
    family = bodies.filter(pl.col("set") == "density").select("body", "p", "n_zones", "class")
    print("the density family (p = rho_s/rho_f):")
    print(family)
    paper = family.filter(pl.col("p") == 1.0)
    if paper.height:
        print("zones of the paper's body (rho_s = rho_f):")
        print(
            zones.filter((pl.col("body") == paper["body"][0]) & ~pl.col("fine_window")).select(
                "zone", "r_lo", "r_hi", "modes_unstable"
            )
        )
