"""``kirchhoff.atlas()`` in process against ``kirchhoff atlas SPEC --no-plot`` on the same
spec (BENCHMARKS.md, "Python module"): CPU time (user + system of all threads; a loaded
machine inflates wall times, not CPU times) and wall time, runs interleaved, medians.
The default spec is a 6 × 6 shape grid at the paper's density (36 bodies, no curves);
the two runs' ``atlas-bodies`` tables are checked equal.

    make python && .venv/bin/python bench/python/atlas.py --bin target/release/kirchhoff
"""

import argparse
import os
import pathlib
import resource
import statistics
import subprocess
import tempfile
import time

import pyarrow as pa
import pyarrow.parquet as pq

import kirchhoff

SPEC = """
name = "bench-atlas"
modes = "all"
[ratio]
existence = 200
end_points = 200
[atlas]
b_over_a = { linspace = [0.2, 0.95, 6] }
c_over_b = { linspace = [0.2, 0.95, 6] }
"""

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--bin", default="target/release/kirchhoff", help="the kirchhoff binary")
parser.add_argument("--runs", type=int, default=5)
parser.add_argument("--threads", type=int, default=2)
parser.add_argument("--spec", help="an atlas spec (default: the 6 × 6 grid above)")
args = parser.parse_args()


def cpu_self() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


with tempfile.TemporaryDirectory() as tmp:
    spec = pathlib.Path(args.spec) if args.spec else pathlib.Path(tmp) / "atlas.toml"
    if not args.spec:
        spec.write_text(SPEC)
    cli, mod = [], []
    for run in range(args.runs):
        out = pathlib.Path(tmp) / f"out{run}"
        t0 = time.perf_counter()
        done = subprocess.run(
            [args.bin, "atlas", spec, "--out", out, "--no-plot", "--threads", str(args.threads)],
            capture_output=True,
            text=True,
        )
        wall = time.perf_counter() - t0
        assert done.returncode == 0, done.stderr
        r = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = r.ru_utime + r.ru_stime - sum(c for c, _ in cli)
        cli.append((cpu, wall))
        c0, t0 = cpu_self(), time.perf_counter()
        at = kirchhoff.atlas(str(spec), threads=args.threads)
        mod.append((cpu_self() - c0, time.perf_counter() - t0))
        want = pq.read_table(out / "atlas-bodies.parquet")
        got = pa.table(at.bodies)
        assert got.replace_schema_metadata({}).equals(want.replace_schema_metadata({}))
    n = at.bodies.num_rows
    for name, runs in [("kirchhoff atlas SPEC --no-plot", cli), ("kirchhoff.atlas(spec)", mod)]:
        cpu = statistics.median(c for c, _ in runs)
        wall = statistics.median(w for _, w in runs)
        print(
            f"| `{name}` | {1e3 * cpu / n:.1f} ms | "
            f"{', '.join(f'{c:.2f}' for c, _ in runs)} | {wall:.2f} s |"
        )
    print(f"({n} bodies, {args.threads} threads, load: {os.getloadavg()[0]:.1f})")
