"""Benchmarks of the Python module (BENCHMARKS.md, "Python module"):

1. per-call overhead of ``floquet()`` against the Rust call it wraps
   (``kirchhoff_floquet::evaluate``, timed inside Rust by ``kirchhoff._kirchhoff._time_floquet``
   on the same point, in the same process, the two interleaved round by round);
2. ``floquet_many`` on 100 002 points against ``kirchhoff sweep`` on the same points
   (the whole process, Parquet written) and ``kirchhoff.sweep()`` in process;
3. a 1 000 000-row table (``trajectory(samples=1_000_000)``, 10 float columns, 80 MB)
   into polars: time, and the resident memory before and after (zero copy), against a
   polars expression that writes every float column once (a copy).

    make python && .venv/bin/python bench/python/bench.py --bin target/release/kirchhoff
"""

import argparse
import gc
import os
import pathlib
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
import timeit

import numpy as np
import polars as pl
import pyarrow as pa

import kirchhoff
from kirchhoff import _kirchhoff

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--bin", default="target/release/kirchhoff", help="the kirchhoff binary")
parser.add_argument("--runs", type=int, default=5, help="runs of each whole measurement")
parser.add_argument("--threads", type=int, default=2)
args = parser.parse_args()


def rss() -> int:
    """Resident set size now, bytes."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def peak() -> int:
    """Peak resident set size so far, bytes."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def med(xs):
    return statistics.median(xs)


print(f"# {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {platform.processor() or platform.machine()}, "
      f"{os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}, CPython {platform.python_version()}, "
      f"kirchhoff {kirchhoff.__version__} ({kirchhoff.GIT_COMMIT[:8]})")

# ---- 1. per-call overhead ----
body = kirchhoff.Body()
print("\n## floquet() per call against the Rust call (medians of rounds; each round = mean over `number` calls)")
print("| point | Rust evaluate | Python floquet() | overhead |")
print("|---|---|---|---|")
for mode, ratio, number in [("T_c", 3.9231, 2000), ("T_b", 0.5, 2000), ("F_ac", 6.5, 1000)]:
    rust, py = [], []
    call = lambda: kirchhoff.floquet(body, mode, ratio)
    call()
    for _ in range(15):  # interleaved: a change of load hits both
        rust += _kirchhoff._time_floquet(body, mode, ratio, repeat=1, number=number)
        py += [t / number for t in timeit.repeat(call, repeat=1, number=number)]
    r, p = med(rust), med(py)
    # the overhead per round (round n of Python minus round n of Rust), then its median
    over = med([b - a for a, b in zip(rust, py)])
    print(f"| {mode} r = {ratio} | {r * 1e6:.2f} µs | {p * 1e6:.2f} µs | **{over * 1e6:.2f} µs** "
          f"(rounds {min(b - a for a, b in zip(rust, py)) * 1e6:.2f} … {max(b - a for a, b in zip(rust, py)) * 1e6:.2f}) |")

# ---- 2. floquet_many against the command line's sweep ----
with tempfile.TemporaryDirectory() as tmp:
    tmp = pathlib.Path(tmp)
    spec_path = tmp / "bench.toml"
    spec_path.write_text('name = "bench"\nmodes = "all"\n[ratio]\nexistence = 16667\n')
    points = pa.table(kirchhoff.sweep(str(spec_path)))
    n = points.num_rows
    modes = points.column("mode").to_pylist()
    ratios = points.column("r").to_numpy()
    # the same points: floquet_many gives the sweep's numbers
    many = pa.table(kirchhoff.floquet_many(body, modes, ratios, threads=args.threads))
    assert many.column("trace").equals(points.column("trace")), "floquet_many differs from sweep"
    cli_t, many_t, sweep_t = [], [], []
    for run in range(args.runs):
        t0 = time.perf_counter()
        subprocess.run([args.bin, "sweep", str(spec_path), "--out", str(tmp / f"out{run}"),
                        "--threads", str(args.threads)], check=True, capture_output=True)
        cli_t.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        kirchhoff.floquet_many(body, modes, ratios, threads=args.threads)
        many_t.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        kirchhoff.sweep(str(spec_path), threads=args.threads)
        sweep_t.append(time.perf_counter() - t0)
    print(f"\n## {n} points (6 modes × 16 667, rtol 1e-10), {args.threads} threads, {args.runs} runs each, interleaved")
    print("| what | median wall | per point | runs |")
    print("|---|---|---|---|")
    for what, ts in [("`kirchhoff sweep` (whole process, Parquet written)", cli_t),
                     ("`kirchhoff.floquet_many(body, modes, ratios)` (list of names + numpy array in)", many_t),
                     ("`kirchhoff.sweep(spec)` (in process)", sweep_t)]:
        print(f"| {what} | {med(ts):.3f} s | {med(ts) / n * 1e6:.2f} µs | "
              + ", ".join(f"{t:.3f}" for t in ts) + " |")

# ---- 3. a million rows into polars without a copy ----
rows = 1_000_000
table = kirchhoff.trajectory(body, figure="tcflipreg", t_end=1000.0, samples=rows, rtol=1e-10)
nbytes = pa.table(table).nbytes
gc.collect()
conv_t, conv_rss = [], []
for _ in range(args.runs):
    before = rss()
    t0 = time.perf_counter()
    frame = pl.DataFrame(table)
    conv_t.append(time.perf_counter() - t0)
    conv_rss.append(rss() - before)
    assert frame.height == rows
    same = frame["p_a"].to_arrow().buffers()[1].address == pa.table(table).column("p_a").chunks[0].buffers()[1].address
    del frame
    gc.collect()
peak_before = peak()
before = rss()
frame = pl.DataFrame(table)
peak_after_view = peak()
t0 = time.perf_counter()
copied = frame.select(pl.col(pl.Float64) + 0.0)
copy_t = time.perf_counter() - t0
copy_rss = rss() - before
print(f"\n## {rows:,}-row table ({table.num_columns} columns, {nbytes / 1e6:.0f} MB of Arrow buffers) into polars, {args.runs} runs")
print("| what | median time | resident memory added | |")
print("|---|---|---|---|")
print(f"| `pl.DataFrame(t)` | {med(conv_t) * 1e6:.0f} µs (" + ", ".join(f"{t * 1e6:.0f}" for t in conv_t)
      + f") | {med(conv_rss) / 1e6:.2f} MB (" + ", ".join(f"{m / 1e6:.2f}" for m in conv_rss)
      + f") | same buffer address as the engine's: {same}; peak RSS unchanged by it: {peak_after_view == peak_before} |")
print(f"| a copy for contrast: `df.select(pl.col(pl.Float64) + 0.0)` | {copy_t * 1e3:.0f} ms | "
      f"{copy_rss / 1e6:.0f} MB | |")
print(f"\npeak RSS of this process: {peak() / 1e6:.0f} MB")
