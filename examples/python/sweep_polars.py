"""A Floquet sweep queried with polars, in process: where is each planar mode unstable,
how fast does the out-of-plane perturbation grow, and which body of the grid is the most
stable. No files: the table goes from the engine to polars without a copy.

    make python && .venv/bin/python examples/python/sweep_polars.py
"""

import polars as pl

import kirchhoff

# three bodies (c = 0.5, 0.6, 0.7), every mode over its existence range, r = P·P/E
spec = kirchhoff.Spec(
    """
name = "c-family"
modes = "all"
[body]
c = { values = [0.5, 0.6, 0.7] }
[ratio]
existence = 2000
""",
    name="c-family.toml",
)
sweep = pl.DataFrame(kirchhoff.sweep(spec, threads=0))
print(f"{sweep.height} points, {sweep.width} columns; units: r = P·P/E, lambda = mu/period")

ok = sweep.filter(pl.col("status") == "ok")
summary = (
    ok.group_by("c", "mode")
    .agg(
        unstable_share=(pl.col("stability") != "stable").mean(),
        max_mu=pl.col("mu").max(),
        r_of_max_mu=pl.col("r").sort_by("mu").last(),
    )
    .sort("c", "mode")
)
with pl.Config(tbl_rows=-1, tbl_hide_dataframe_shape=True):
    print(summary)

# the body whose modes are stable over the largest share of their ranges (every row
# carries its body's a, b, c, rho_s, rho_f and tensors: no join with the metadata)
best = (
    ok.group_by("body_index", "c")
    .agg(stable_share=(pl.col("stability") == "stable").mean())
    .sort("stable_share", descending=True)
    .row(0, named=True)
)
print(
    f"most stable body: index {best['body_index']}, c = {best['c']} "
    f"({best['stable_share']:.1%} of the points stable)"
)
