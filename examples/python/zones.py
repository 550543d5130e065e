"""The paper's zone diagram from Python: the zone table `kirchhoff zones` prints, and,
if matplotlib is installed, the diagram (largest exponent against r, zones shaded).

    make python && .venv/bin/python examples/python/zones.py [SPEC] [--plot zones.png]
"""

import argparse

import polars as pl

import kirchhoff

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("spec", nargs="?", help="a zone spec (default: the paper's diagram)")
parser.add_argument("--plot", help="write the diagram to this file (needs matplotlib)")
args = parser.parse_args()

zm = kirchhoff.zones(args.spec)
for warning in zm.warnings:
    print("warning:", warning)
zones = pl.DataFrame(zm.zones)
with pl.Config(tbl_rows=-1, tbl_hide_dataframe_shape=True, fmt_str_lengths=40):
    print(zones.select("zone", "r_lo", "r_hi", "r_lo_over_ms", "r_hi_over_ms", "modes_unstable"))
n_zones = zones.filter(~pl.col("fine_window")).height
print(f"{n_zones} zones, {zones.height - n_zones} fine windows, {zm.boundaries.num_rows} boundaries")

if args.plot:
    import matplotlib.pyplot as plt  # optional: only for the figure

    sweep = pl.DataFrame(zm.stability).filter(pl.col("status") == "ok")
    fig, ax = plt.subplots(figsize=(12, 6))
    for (mode,), points in sweep.sort("r").group_by("mode", maintain_order=True):
        ax.plot(points["r"], points["lambda"], label=mode, lw=1)
    for z in zones.filter(~pl.col("fine_window")).iter_rows(named=True):
        if int(z["zone"]) % 2:
            ax.axvspan(z["r_lo"], z["r_hi"], color="0.93", zorder=0)
        ax.text((z["r_lo"] + z["r_hi"]) / 2, 1.02, z["zone"], transform=ax.get_xaxis_transform(), ha="center")
    ax.set_xlabel("r = P·P/E")
    ax.set_ylabel("λ (largest Floquet exponent)")
    ax.legend(ncol=6, loc="upper left")
    fig.savefig(args.plot, dpi=120, bbox_inches="tight")
    print("wrote", args.plot)
