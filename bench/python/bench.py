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
parser.add_argument("--rounds", type=int, default=41, help="rounds of the per-call timing")
args = parser.parse_args()


def rss() -> int:
    """Resident set size now, bytes."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def peak() -> int:
    """Peak resident set size since the last reset_peak(), bytes (VmHWM)."""
    with open("/proc/self/status") as f:
        kb = next(line.split()[1] for line in f if line.startswith("VmHWM:"))
    return int(kb) * 1024


def reset_peak():
    """Resets the peak resident set size to the current one (Linux ≥ 4.0, clear_refs 5)."""
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")


def med(xs):
    return statistics.median(xs)


cpu = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name")), platform.machine())
print(f"# {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {cpu}, "
      f"{os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}, CPython {platform.python_version()}, "
      f"kirchhoff {kirchhoff.__version__} ({kirchhoff.GIT_COMMIT[:8]})")

# ---- 1. per-call overhead ----
body = kirchhoff.Body()
print("\n## floquet() per call against the Rust call")
print("Rounds alternate Rust (`_time_floquet(number=N)`: N calls of evaluate in a Rust loop) and Python")
print("(N calls of floquet() in timeit's loop), both on this thread and timed by its CPU clock")
print("(time.thread_time: time spent waiting for a core under load is not counted). The overhead is")
print("the median over rounds of (Python round − Rust round), per call.")
print("| point | Rust evaluate, per call | Python floquet(), per call | overhead (quartiles) |")
print("|---|---|---|---|")
for mode, ratio, rtol, number in [("T_b", 0.5, 1e-3, 5000), ("T_c", 3.9231, 1e-10, 2000)]:
    rust, py = [], []
    call = lambda: kirchhoff.floquet(body, mode, ratio, rtol=rtol)
    engine = lambda: _kirchhoff._time_floquet(body, mode, ratio, rtol=rtol, repeat=1, number=number)
    call()
    for _ in range(args.rounds):  # interleaved: a change of load hits both
        rust += [t / number for t in timeit.repeat(engine, repeat=1, number=1, timer=time.thread_time)]
        py += [t / number for t in timeit.repeat(call, repeat=1, number=number, timer=time.thread_time)]
    pairs = [b - a for a, b in zip(rust, py)]
    q = statistics.quantiles(pairs, n=4)
    print(f"| {mode} r = {ratio}, rtol {rtol:g} | {med(rust) * 1e6:.2f} µs | {med(py) * 1e6:.2f} µs "
          f"| **{med(pairs) * 1e6:.2f} µs** ({q[0] * 1e6:.2f} … {q[2] * 1e6:.2f}) |")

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
    def child_cpu():
        r = resource.getrusage(resource.RUSAGE_CHILDREN)
        return r.ru_utime + r.ru_stime

    walls = {k: [] for k in ("cli", "many", "sweep")}
    cpus = {k: [] for k in ("cli", "many", "sweep")}
    for run in range(args.runs):  # interleaved: a change of load hits all three
        w0, c0 = time.perf_counter(), child_cpu()
        subprocess.run([args.bin, "sweep", str(spec_path), "--out", str(tmp / f"out{run}"),
                        "--threads", str(args.threads)], check=True, capture_output=True)
        walls["cli"].append(time.perf_counter() - w0)
        cpus["cli"].append(child_cpu() - c0)
        for key, job in [("many", lambda: kirchhoff.floquet_many(body, modes, ratios, threads=args.threads)),
                         ("sweep", lambda: kirchhoff.sweep(str(spec_path), threads=args.threads))]:
            w0, c0 = time.perf_counter(), time.process_time()
            job()
            walls[key].append(time.perf_counter() - w0)
            cpus[key].append(time.process_time() - c0)
    print(f"\n## {n} points (6 modes × 16 667, rtol 1e-10), {args.threads} threads, {args.runs} runs each, interleaved")
    print("CPU = user + system time of all threads (the child's for the command line), the figure that")
    print("load from other processes does not inflate; wall for reference.")
    print("| what | CPU per point (median) | CPU runs, s | wall median | wall runs, s |")
    print("|---|---|---|---|---|")
    for key, what in [("cli", "`kirchhoff sweep` (whole process: start-up, plan, Parquet written)"),
                      ("many", "`kirchhoff.floquet_many(body, modes, ratios)` (100 002 names + a numpy array in)"),
                      ("sweep", "`kirchhoff.sweep(spec)` (in process)")]:
        print(f"| {what} | **{med(cpus[key]) / n * 1e6:.2f} µs** | " + ", ".join(f"{t:.3f}" for t in cpus[key])
              + f" | {med(walls[key]):.3f} s | " + ", ".join(f"{t:.3f}" for t in walls[key]) + " |")

# ---- 3. a million rows into polars without a copy ----
rows = 1_000_000
table = kirchhoff.trajectory(body, figure="tcflipreg", t_end=1000.0, samples=rows, rtol=1e-10)
nbytes = pa.table(table).nbytes
gc.collect()
address = pa.table(table).column("p_a").chunks[0].buffers()[1].address
conv_t, conv_peak, conv_rss, same = [], [], [], []
for _ in range(args.runs):
    reset_peak()
    before = rss()
    t0 = time.perf_counter()
    frame = pl.DataFrame(table)
    conv_t.append(time.perf_counter() - t0)
    conv_peak.append(peak() - before)
    conv_rss.append(rss() - before)
    assert frame.height == rows
    same.append(frame["p_a"].to_arrow().buffers()[1].address == address)
    del frame
    gc.collect()
frame = pl.DataFrame(table)
reset_peak()
before = rss()
t0 = time.perf_counter()
copied = frame.select(pl.col(pl.Float64) * 2.0)
copy_t = time.perf_counter() - t0
copy_peak = peak() - before
print(f"\n## {rows:,}-row table ({table.num_columns} columns, {nbytes / 1e6:.0f} MB of Arrow buffers) into polars, {args.runs} runs")
print("Peak = the high-water mark of the resident set (VmHWM, reset just before) minus the resident set before.")
print("| what | median time (runs) | peak memory added (runs) | polars holds the engine's buffer |")
print("|---|---|---|---|")
print(f"| `pl.DataFrame(t)` | {med(conv_t) * 1e6:.0f} µs (" + ", ".join(f"{t * 1e6:.0f}" for t in conv_t)
      + f") | {med(conv_peak) / 1e6:.2f} MB (" + ", ".join(f"{m / 1e6:.2f}" for m in conv_peak)
      + f") | {all(same)} |")
print(f"| for contrast, a copy: `df.select(pl.col(pl.Float64) * 2.0)` | {copy_t * 1e3:.0f} ms | "
      f"{copy_peak / 1e6:.0f} MB | |")
print(f"\nload at the end {os.getloadavg()[0]:.1f}")
