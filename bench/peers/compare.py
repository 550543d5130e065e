#!/usr/bin/env python3
"""`make compare`: ours against the tools a user would otherwise pick, on the same points.

Runs, one after the other on the shared point set bench/peers/points.json (60 points, 10 per
planar mode; reference Tr C = ours at rtol 1e-13):

1. ours: `cargo run --release -p kirchhoff-peer-points -- --json` (bench/peers/points-driver)
   (single thread), once with `--breakdown` and once right before each peer (each peer's
   ratio is to the run just before it), and on the zone grid (`--zone-grid`);
2. the `ode_solvers` peer (bench/peers/rust-ode-solvers, built standalone into
   <target>/peers);
3. the SciPy peer (scipy_peer.py) and the JAX + diffrax peer (jax_peer.py) with this Python
   (the project venv; `make compare` installs them).

at rtol = atol = 1e-10 and 1e-12, prints one table (per-point cost: median over the points;
ratio to ours; max |ΔTr C| / max(1, |Tr C_ref|) against the reference; JIT time for JAX)
and writes it, with the date and machine, to BENCHMARKS.md under
`## Peer comparison (make compare)`, and the flop count under `## Roofline estimate`
(both sections replaced in place, the rest of the file untouched).

Usage: python bench/peers/compare.py [--rtol 1e-10,1e-12] [--no-write] [--skip jax,scipy]
"""

import argparse
import datetime
import json
import os
import platform
import re
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
CARGO = os.environ.get("CARGO", "cargo")
TARGET = os.environ.get("CARGO_TARGET_DIR") or os.path.join(ROOT, "target")
BENCHMARKS = os.path.join(ROOT, "BENCHMARKS.md")
PEER_HEADING = "## Peer comparison (make compare)"
ROOF_HEADING = "## Roofline estimate"


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def run_json(cmd, **kw):
    log("$ " + " ".join(cmd))
    out = subprocess.run(cmd, check=True, stdout=subprocess.PIPE, cwd=ROOT, text=True, **kw)
    return json.loads(out.stdout.strip().splitlines()[-1])


def ours(rtols, breakdown=False):
    return run_json([CARGO, "run", "--quiet", "--release", "-p", "kirchhoff-peer-points",
                     "--bin", "peer_points", "--", "--json", "--rtol", rtols]
                    + (["--breakdown"] if breakdown else []))


def ours_zone_grid():
    return run_json([CARGO, "run", "--quiet", "--release", "-p", "kirchhoff-peer-points",
                     "--bin", "peer_points", "--", "--json", "--zone-grid",
                     "--rtol", "1e-10", "--samples", "3"])


def ode_solvers(rtols):
    manifest = os.path.join(HERE, "rust-ode-solvers", "Cargo.toml")
    tdir = os.path.join(TARGET, "peers")
    subprocess.run([CARGO, "build", "--quiet", "--release", "--manifest-path", manifest,
                    "--target-dir", tdir], check=True, cwd=ROOT)
    return run_json([os.path.join(tdir, "release", "peer-ode-solvers"), "--rtol", rtols])


def python_peer(script, rtols):
    return run_json([sys.executable, os.path.join(HERE, script), "--rtol", rtols])


def machine():
    try:
        lscpu = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
    except OSError:
        lscpu = ""
    model = re.search(r"Model name:\s*(.+)", lscpu)
    model = model.group(1).strip() if model else platform.processor()
    mhz = None
    try:
        with open("/proc/cpuinfo") as fh:
            m = re.search(r"cpu MHz\s*:\s*([\d.]+)", fh.read())
            mhz = float(m.group(1)) if m else None
    except OSError:
        pass
    flags = re.search(r"Flags:\s*(.+)", lscpu)
    flags = set(flags.group(1).split()) if flags else set()
    simd = "avx512f" if "avx512f" in flags else "avx2" if "avx2" in flags else "sse2"
    return {
        "model": model,
        "cores": os.cpu_count(),
        "mhz": mhz,
        "simd": simd,
        "fma": "fma" in flags,
        "load": os.getloadavg(),
    }


def run_of(doc, rtol):
    for r in doc["runs"]:
        if abs(r["rtol"] - rtol) <= 1e-3 * rtol:
            return r
    return None


def fmt_time(s):
    if s is None:
        return "—"
    if s >= 1.0:
        return f"{s:.2f} s"
    if s >= 1e-3:
        return f"{s * 1e3:.2f} ms"
    return f"{s * 1e6:.2f} µs"


def fmt_ratio(x):
    if x is None:
        return "—"
    return f"{x:,.0f}×" if x >= 100 else f"{x:.1f}×" if x >= 10 else f"{x:.2f}×"


def build_table(results, rtols):
    """Rows: (tool, rtol, per point, ratio, max diff, agree, jit, note)."""
    rows = []
    ours_runs = results["ours"]
    for rtol in rtols:
        o = [run_of(d, rtol) for d in ours_runs]
        # ours = the batched evaluation (SIMD lanes), what sweeps and zones use; the
        # one-point-per-call figure is the row below it
        o_med = [r["many_per_point_ns"] * 1e-9 for r in o]
        o_single = [r["per_point_ns_median"] * 1e-9 for r in o]
        ref = statistics.median(o_med)

        def ours_before(peer):
            d = results["ours_before"].get(peer)
            return run_of(d, rtol)["many_per_point_ns"] * 1e-9 if d else ref

        zg = results.get("ours_zone_grid")
        zg = run_of(zg, rtol) if zg else None
        zone = (f"; zone grid of sweeps/zones.toml ({zg['n_points']} points): batched "
                f"{fmt_time(zg['many_per_point_ns'] * 1e-9)} per point, one by one median "
                f"{fmt_time(zg['per_point_ns_median'] * 1e-9)}, mean "
                f"{fmt_time(zg['per_point_ns_mean'] * 1e-9)}") if zg else ""
        identical = all(r.get("batch_identical") for r in o)
        rows.append(("**kirchhoff (ours)**", rtol, ref, 1.0, o[0]["max_rel_diff"],
                     f'{o[0]["n_agree_1e-8"]}/{o[0]["n_points"]}', None,
                     f"batched: the {o[0]['n_points']} points in one `evaluate_many` call, "
                     f"{o[0]['batch_lanes']} SIMD lanes (kernel `{o[0].get('batch_kernel', 'avx2')}`, "
                     f"chosen at run time), time / "
                     f"points (each mode's 10 points in a call of their own: "
                     f"{fmt_time(o[0]['batch_per_point_ns'] * 1e-9)}); results "
                     f"{'bitwise identical' if identical else 'NOT identical'} to one by one "
                     f"(same rounding); "
                     f"median of {len(o_med)} runs, one before each peer (range "
                     f"{fmt_time(min(o_med))}–{fmt_time(max(o_med))}); each peer's ratio is "
                     f"to the run just before it; {o[0]['steps_median']:.0f} steps, "
                     f"{o[0]['rhs_evals_median']:.0f} RHS evals (quarter period){zone}"))
        ts = statistics.median(o_single)
        rows.append(("kirchhoff (ours), one point per call", rtol, ts, ts / ref,
                     o[0]["max_rel_diff"], f'{o[0]["n_agree_1e-8"]}/{o[0]["n_points"]}', None,
                     f"`evaluate` per point (scalar integrator), median over the points; "
                     f"range over runs {fmt_time(min(o_single))}–{fmt_time(max(o_single))}"))
        od = results.get("ode_solvers")
        if od and run_of(od, rtol):
            r = run_of(od, rtol)
            t = r["per_point_ns_median"] * 1e-9
            rows.append(("ode_solvers 0.6.2 Dop853", rtol, t, t / ours_before("ode_solvers"), r["max_rel_diff"],
                         f'{r["n_agree_1e-8"]}/{r["n_points"]}', None,
                         f"OutputType::Sparse; {r['steps_median']:.0f} steps, "
                         f"{r['rhs_evals_median']:.0f} RHS evals; default Dense output: "
                         f"{fmt_time(r['per_point_ns_median_dense_output'] * 1e-9)}"))
        sp = results.get("scipy")
        if sp and run_of(sp, rtol):
            r = run_of(sp, rtol)
            t = r["per_point_s_median"]
            rows.append(("SciPy solve_ivp DOP853", rtol, t, t / ours_before("scipy"), r["max_rel_diff"],
                         f'{r["n_agree_1e-8"]}/{r["n_points"]}', None,
                         f"{r['rhs_evals_median']:.0f} RHS evals"))
        jx = results.get("jax")
        if jx and run_of(jx, rtol):
            r = run_of(jx, rtol)
            t = r["per_point_s_median"]
            name = jx["tool"].split(",")[0].replace("JAX + diffrax", "JAX + diffrax")
            ref_j = ours_before("jax")
            rows.append((f"{name}, vmap + jit, steady state", rtol, t, t / ref_j,
                         r["max_rel_diff"], f'{r["n_agree_1e-8"]}/{r["n_points"]}',
                         r["jit_s"],
                         f"one batch of {r['n_points']}: {fmt_time(r['batch_s_median'])}; "
                         f"steps median {r['steps_median']:.0f}, max {r['steps_max']}"))
            tj = r["per_point_s_with_jit"]
            rows.append((f"{name}, vmap + jit, JIT included", rtol, tj, tj / ref_j,
                         r["max_rel_diff"], f'{r["n_agree_1e-8"]}/{r["n_points"]}',
                         r["jit_s"], f"(JIT + one batch) / {r['n_points']} points"))
            ts = r["single_per_point_s_median"]
            rows.append((f"{name}, jit, one point per call", rtol, ts, ts / ref_j,
                         r["max_rel_diff"], f'{r["n_agree_1e-8"]}/{r["n_points"]}',
                         r["single_jit_s"], "no vmap; compiled once for all points"))
        for name in ("jax", "scipy"):
            if results.get(name + "_error"):
                rows.append((name, rtol, None, None, None, "—", None,
                             "not run: " + results[name + "_error"]))
    return rows


def markdown_table(rows):
    out = ["| tool | rtol = atol | per point (median) | ratio to ours | "
           "max \\|ΔTr C\\| / max(1, \\|Tr C\\|) | within 1e-8 | JIT | notes |",
           "|---|---|---|---|---|---|---|---|"]
    for tool, rtol, t, ratio, diff, agree, jit, note in rows:
        out.append(f"| {tool} | {rtol:.0e} | {fmt_time(t)} | {fmt_ratio(ratio)} | "
                   f"{'—' if diff is None else f'{diff:.1e}'} | {agree} | "
                   f"{fmt_time(jit) if jit is not None else '—'} | {note} |")
    return "\n".join(out)


# ------------------------------------------------------------------------------------
# Roofline: flops per Floquet point of our method
# ------------------------------------------------------------------------------------

# DOP853 (crates/dynamics/src/ode.rs): non-zeros of a_ij in stages 2..12, and per-component
# flops of the step's linear combinations.
STAGE_NNZ = [1, 2, 2, 3, 3, 4, 5, 6, 7, 8, 9]
# stage i: acc = a_i0 k_0 (1) + 2 per further non-zero, y + h acc (2)
STAGE_FLOPS = sum(2 * n + 1 for n in STAGE_NNZ)            # 111 per component
# combine_with_error: b·k (15), er·k (15), y + h bk (2), e3 (6), 1/sk (3 incl. the
# division), scaled e5 and e3 (2), the two sums of squares (4)
COMBINE_FLOPS = 15 + 15 + 2 + 6 + 3 + 2 + 4                # 47 per component
N = 12
# Variational::rhs (crates/floquet/src/variational.rs) writes out the fixed pattern of A:
# RHS_FLOPS_FIXED. The earlier sparse form (6 entries: v·base (1) and 3 multiply-adds
# (6) each) and the dense form are kept for the comparison rows.
RHS_FLOPS_SPARSE = 10 + 6 * 7                               # 52
RHS_FLOPS_DENSE = 10 + 45 + 45                              # forming A, then A·Φ
RHS_FLOPS_FIXED = 8 + 6 + 9 * 3                             # 41: written-out product


def roofline(bd, run, mach, clock_ghz=None):
    steps = run["steps_median"]
    evals = run["rhs_evals_median"]
    step_flops = N * (STAGE_FLOPS + COMBINE_FLOPS)
    flops = evals * RHS_FLOPS_FIXED + steps * step_flops
    t = run["per_point_ns_median"] * 1e-9
    t_batch = run["many_per_point_ns"] * 1e-9
    # the clock measured by the driver (a dependent add chain), else /proc/cpuinfo's
    ghz = clock_ghz if clock_ghz and clock_ghz == clock_ghz else (mach["mhz"] or 0) / 1e3
    lanes = {"avx512f": 8, "avx2": 4, "sse2": 2}[mach["simd"]]
    # 2 FP pipes per core (an FMA counts 2 flops); scalar = 1 lane
    peak_scalar = ghz * 2 * (2 if mach["fma"] else 1)
    peak_simd = peak_scalar * lanes
    peak_sse2 = ghz * 2 * 2                                  # the build's baseline target
    q_evals = bd["quarter_evals_median"]
    q_steps = q_evals / 12.0
    q_flops = q_evals * RHS_FLOPS_FIXED + q_steps * step_flops
    return {
        "steps": steps, "evals": evals, "step_flops": step_flops, "flops": flops,
        "t": t, "rate": flops / t * 1e-9 if t else None, "ghz": ghz, "lanes": lanes,
        "t_batch": t_batch, "rate_batch": flops / t_batch * 1e-9 if t_batch else None,
        # 4 lanes of AVX2 without FMA; with FMA (an FMA counts 2 flops)
        "peak_avx2_nofma": ghz * 2 * 4,
        "peak_avx2_fma": ghz * 2 * 4 * 2,
        "kernels": run.get("kernels", {}),
        "batch_kernel": run.get("batch_kernel", "avx2"),
        "peak_scalar": peak_scalar, "peak_simd": peak_simd, "peak_sse2": peak_sse2,
        "t_scalar": flops / (peak_scalar * 1e9) if ghz else None,
        "t_simd": flops / (peak_simd * 1e9) if ghz else None,
        "q_flops": q_flops,
    }


def roofline_md(bd, rf, mach):
    g = rf["ghz"]
    lines = [
        ROOF_HEADING,
        "",
        "Written by `make compare` (bench/peers/compare.py) from the same run as the table "
        "above; flops counted from the code, times measured.",
        "",
        "**Flops per Floquet point (rtol 1e-10, median point of bench/peers/points.json).**",
        "",
        f"- RHS of the 12-dimensional system (`Variational::rhs`, the fixed pattern of `A` "
        f"written out): {RHS_FLOPS_FIXED} flops. The earlier sparse form ({bd['nnz_a']} "
        f"non-zeros) is {RHS_FLOPS_SPARSE}, the dense form (`A` formed, then `A·Φ`) "
        f"{RHS_FLOPS_DENSE}.",
        f"- DOP853 step (ode.rs), besides its 12 RHS evaluations: stage sums "
        f"{STAGE_FLOPS} and solution + error norm {COMBINE_FLOPS} flops per component, "
        f"× {N} components = {rf['step_flops']} flops.",
        f"- Per point: {rf['evals']:.0f} RHS evaluations × {RHS_FLOPS_FIXED} + "
        f"{rf['steps']:.0f} steps × {rf['step_flops']} = **{rf['flops'] / 1e3:.1f} kflop** "
        f"(a quarter period, by the reversing symmetries about 0 and τ/4). The step arithmetic is "
        f"{rf['steps'] * rf['step_flops'] / rf['flops']:.0%} of it, the RHS the rest.",
        "",
        f"**Machine.** {mach['model']}, {g:.2f} GHz measured (a chain of dependent 1-cycle "
        f"integer adds, the fastest of 300 runs of 1 ms; `cpu MHz` of /proc/cpuinfo says "
        f"{(mach['mhz'] or 0) / 1e3:.2f}), {mach['simd'].upper()} with"
        f"{'' if mach['fma'] else 'out'} FMA, 2 FP pipes per core. Peak per core: scalar "
        f"{rf['peak_scalar']:.1f} Gflop/s (2 FMA/cycle), {rf['lanes']}-lane SIMD "
        f"{rf['peak_simd']:.0f} Gflop/s (with FMA: 2 pipes × {rf['lanes']} doubles × 2 flops "
        f"per cycle); AVX2 without FMA {rf['peak_avx2_nofma']:.1f} Gflop/s.",
        "",
        "| | time per point | Gflop/s | fraction of scalar peak | fraction of SIMD peak |",
        "|---|---|---|---|---|",
        f"| measured, one point per call (median point) | {fmt_time(rf['t'])} | {rf['rate']:.2f} | "
        f"{rf['rate'] / rf['peak_scalar']:.0%} | {rf['rate'] / rf['peak_simd']:.1%} |",
        *[f"| measured, batched, kernel `{name}` ({k['lanes']} lanes"
          f"{', fused' if k['fused'] else ''}{', the default here' if name == rf['batch_kernel'] else ''}) | "
          f"{fmt_time(k['per_point_ns'] * 1e-9)} | {rf['flops'] / k['per_point_ns']:.2f} | "
          f"{rf['flops'] / k['per_point_ns'] / rf['peak_scalar']:.0%} | "
          f"{rf['flops'] / k['per_point_ns'] / rf['peak_simd']:.1%} |"
          if isinstance(k, dict) else f"| kernel `{name}` | {k} | — | — | — |"
          for name, k in rf["kernels"].items()],
        f"| at scalar peak | {fmt_time(rf['t_scalar'])} | {rf['peak_scalar']:.1f} | 100 % | "
        f"{rf['peak_scalar'] / rf['peak_simd']:.0%} |",
        f"| at SIMD peak | {fmt_time(rf['t_simd'])} | {rf['peak_simd']:.0f} | — | 100 % |",
        "",
        "**Where the time goes** (same run, rtol 1e-10, medians over the points; "
        "`peer_points --breakdown`, which times copies of the library's system through the "
        "public integrator):",
        "",
        f"- One RHS evaluation: sparse (the library's earlier form) {bd['rhs_ns_sparse']:.1f} ns, dense "
        f"3×3 {bd['rhs_ns_dense']:.1f} ns, written-out fixed pattern (the library's now) "
        f"{bd['rhs_ns_fixed']:.1f} ns (the pattern of `A` is the same for all six modes).",
        f"- Steps: {bd['half_steps_median']:.0f} per half period, "
        f"{bd['half_evals_median']:.0f} RHS evaluations (full period "
        f"{bd['full_evals_median']:.0f}, quarter {bd['quarter_evals_median']:.0f}).",
        f"- Integrator alone over the half period, one segment: "
        f"{fmt_time(bd['half_ns_median'] * 1e-9)} (sparse RHS), "
        f"{fmt_time(bd['half_fixed_ns_median'] * 1e-9)} (fixed pattern); the library's "
        f"`evaluate` (quarter period in segments, restarted on the closed-form orbit: "
        f"{bd['orbit_new_ns']:.0f} ns to build it + {bd['orbit_in_plane_at_ns']:.0f} ns per "
        f"evaluation) {fmt_time(bd['lib_ns_median'] * 1e-9)}.",
        f"- Per step beyond the RHS (half period, sparse RHS): "
        f"{bd['per_step_overhead_ns']:.0f} ns (stage sums, error norm, control) against "
        f"12 × {bd['rhs_ns_sparse']:.1f} = {12 * bd['rhs_ns_sparse']:.0f} ns of RHS.",
        "",
        "**Alternatives measured in the same run** (copies of the system through the public "
        "integrator; segments of growth ≤ 1e3 restarted on the closed-form orbit, step size "
        "carried over, as the library does; max disagreement over the 60 points):",
        "",
        "| variant | per point (median) | RHS evals | max \\|ΔTr C\\| / max(1, \\|Tr C\\|) |",
        "|---|---|---|---|",
        f"| library `evaluate` (quarter period, fixed pattern, default options) | "
        f"{fmt_time(bd['lib_ns_median'] * 1e-9)} | {rf['evals']:.0f} | "
        f"{run_max_diff(bd, 'default'):.1e} |",
        f"| copy: full period, one segment | {fmt_time(bd['full_ns_median'] * 1e-9)} | "
        f"{bd['full_evals_median']:.0f} | {bd['max_rel_diff_full']:.1e} |",
        f"| copy: half period, segmented | {fmt_time(bd['half_seg_ns_median'] * 1e-9)} | "
        f"{bd['half_seg_evals_median']:.0f} | {bd['max_rel_diff_half_seg']:.1e} |",
        f"| copy: **quarter period** (second reversor at τ/4), segmented | "
        f"{fmt_time(bd['quarter_seg_ns_median'] * 1e-9)} | "
        f"{bd['quarter_seg_evals_median']:.0f} | {bd['max_rel_diff_quarter_seg']:.1e} |",
        f"| copy: quarter period, segmented, fixed-pattern RHS | "
        f"{fmt_time(bd['quarter_seg_fixed_ns_median'] * 1e-9)} | "
        f"{bd['quarter_seg_evals_median']:.0f} | (same equations) |",
        f"| copy: half / quarter period in one segment | "
        f"{fmt_time(bd['half_ns_median'] * 1e-9)} / "
        f"{fmt_time(bd['quarter_ns_median'] * 1e-9)} | {bd['half_evals_median']:.0f} / "
        f"{bd['quarter_evals_median']:.0f} | {bd['max_rel_diff_half']:.0e} / "
        f"{bd['max_rel_diff_quarter']:.0e} (growth unbounded: not usable) |",
        *[f"| copy: quarter period, fixed-pattern RHS, {x['batch']} neighbouring points of a "
          f"mode as one {12 * x['batch']}-equation system (shared step size, time scaled by "
          f"each τ), one segment | {fmt_time(x['per_point_ns_median'] * 1e-9)} per point "
          f"(same points one by one: {fmt_time(x['single_per_point_ns_median'] * 1e-9)}) | "
          f"{x['steps_batch_median']:.1f} steps per batch (one by one "
          f"{x['steps_single_median']:.1f}) | (one segment: as above) |"
          for x in bd.get("batched_quarter", [])],
        *[f"| library, `{p['policy']}` | {fmt_time(p['per_point_ns_median'] * 1e-9)} | "
          f"{p['rhs_evals_median']:.0f} | {p['max_rel_diff']:.1e} |"
          for p in bd["policies"] if p["policy"] != "default"],
        "",
        f"The quarter period costs ≈ {rf['q_flops'] / 1e3:.1f} kflop with the fixed-pattern "
        f"RHS: {fmt_time(rf['q_flops'] / (rf['peak_scalar'] * 1e9))} at the scalar peak, "
        f"{fmt_time(rf['q_flops'] / (rf['peak_simd'] * 1e9))} at the SIMD peak.",
    ]
    return "\n".join(lines)


def run_max_diff(bd, policy):
    for p in bd["policies"]:
        if p["policy"] == policy:
            return p["max_rel_diff"]
    return float("nan")


def replace_section(text, heading, body):
    """Replaces `heading` up to the next `## ` heading (or appends)."""
    pat = re.compile(r"^" + re.escape(heading) + r"[^\n]*\n.*?(?=^## |\Z)", re.S | re.M)
    block = body.rstrip() + "\n\n"
    if pat.search(text):
        return pat.sub(lambda _: block, text, count=1)
    if not text.endswith("\n"):
        text += "\n"
    return text + "\n" + block


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rtol", default="1e-10,1e-12")
    ap.add_argument("--no-write", action="store_true", help="print only")
    ap.add_argument("--skip", default="", help="comma-separated: ode_solvers,scipy,jax")
    args = ap.parse_args()
    skip = set(filter(None, args.skip.split(",")))
    rtols = [float(s) for s in args.rtol.split(",")]

    # ours runs right before each peer (the ratio of a peer uses that run) and at the end
    results = {"ours": [ours(args.rtol, breakdown=True)], "ours_before": {}}
    if "ode_solvers" not in skip:
        results["ours_before"]["ode_solvers"] = ours(args.rtol)
        results["ode_solvers"] = ode_solvers(args.rtol)
    for name, script in (("scipy", "scipy_peer.py"), ("jax", "jax_peer.py")):
        if name in skip:
            continue
        results["ours_before"][name] = ours(args.rtol)
        try:
            results[name] = python_peer(script, args.rtol)
        except (subprocess.CalledProcessError, json.JSONDecodeError, IndexError) as e:
            results[name + "_error"] = f"{script} failed ({e.__class__.__name__})"
            log(f"{script} failed: {e}")
    results["ours"].extend(results["ours_before"].values())
    if "zone_grid" not in skip:
        results["ours_zone_grid"] = ours_zone_grid()

    mach = machine()
    rows = build_table(results, rtols)
    table = markdown_table(rows)
    versions = [f"- ours: kirchhoff {results['ours'][0]['version']} "
                f"(`peer_points`, bench/peers/points-driver, release profile, default `x86-64` target)"]
    for name in ("ode_solvers", "scipy", "jax"):
        if name in results:
            versions.append(f"- {results[name]['tool']}: {results[name]['version']}")
    try:
        rustc = subprocess.run(["rustc", "--version"], capture_output=True,
                               text=True).stdout.strip()
    except OSError:
        rustc = "rustc ?"
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    load = ", ".join(f"{v:.1f}" for v in mach["load"])
    targets = []
    o10 = [r for r in rows if r[1] == 1e-10]
    by = {r[0]: r for r in o10}
    ours10 = by.get("**kirchhoff (ours)**")
    zg = run_of(results["ours_zone_grid"], 1e-10) if results.get("ours_zone_grid") else None
    if ours10:
        t10 = ours10[2]
        zline = (f", zone grid batched {fmt_time(zg['many_per_point_ns'] * 1e-9)}, "
                 f"one by one median {fmt_time(zg['per_point_ns_median'] * 1e-9)}"
                 if zg else "")
        targets.append(f"- ≤ 10 µs per point at rtol 1e-10: {fmt_time(t10)} batched on the "
                       f"point set{zline}: "
                       f"**{'met' if t10 <= 1e-5 else 'not met'}**.")
        for tool, goal in (("SciPy solve_ivp DOP853", 2000), ("ode_solvers 0.6.2 Dop853", 2)):
            if tool in by:
                ratio = by[tool][3]
                single = by.get("kirchhoff (ours), one point per call")
                also = (f" (one point per call: {fmt_ratio(by[tool][2] / single[2])})"
                        if single else "")
                targets.append(f"- ≥ {goal}× faster than {tool.split()[0]}: {fmt_ratio(ratio)} "
                               f"at rtol 1e-10{also}: "
                               f"**{'met' if ratio >= goal else 'not met'}**.")
    if ours10:
        sp = by.get("SciPy solve_ivp DOP853")
        targets.append(f"- issue 14: ≤ 0.6 µs per point at rtol 1e-10 batched on one core: "
                       f"{fmt_time(t10)}: **{'met' if t10 <= 0.6e-6 else 'not met'}**"
                       + (f"; ≥ 5,000× SciPy: {fmt_ratio(sp[3])}: "
                          f"**{'met' if sp[3] >= 5000 else 'not met'}**" if sp else "")
                       + (f"; ≤ 0.9 µs per point on the zone grid: "
                          f"{fmt_time(zg['many_per_point_ns'] * 1e-9)}: "
                          f"**{'met' if zg['many_per_point_ns'] <= 900 else 'not met'}**"
                          if zg else "") + ".")
    section = "\n".join([
        PEER_HEADING,
        "",
        f"Run {now} on `{mach['model']}` ({mach['cores']} cores, "
        f"{(mach['mhz'] or 0) / 1e3:.2f} GHz), load average {load} at the end (a shared "
        f"machine: compare the rows of this table, measured one after the other in one "
        f"run, not figures across runs); {rustc}, {platform.python_implementation()} "
        f"{platform.python_version()}.",
        "",
        "Same computation for every tool (DESIGN.md §2): the monodromy of one planar mode "
        "over one period from `P = √r e_k, L = √(I_j(2 − r/M_k)) e_j` (E = 1), 12 equations "
        "(in-plane base orbit + 3×3 fundamental matrix), rtol = atol, on the 60 points of "
        "bench/peers/points.json (10 per mode at Chebyshev fractions of each existence "
        "range). One thread everywhere. \"Per point\" is the median over the points of each "
        "point's median time; the disagreement is against the reference Tr C of the point "
        "set (ours at rtol 1e-13). The peers integrate the full period in one piece; ours "
        "integrates a quarter period (reversing symmetries about 0 and τ/4) in "
        "growth-bounded segments. Ours is timed as sweeps run it — all 60 points through "
        "one `evaluate_many` call (SIMD lanes, refilled as points finish; per point = the "
        "call's time / 60, a mean) — and one point per call (`evaluate`, the median over "
        "the points); the two give bitwise the same numbers. JAX's vmap over the 60 "
        "points is its batched counterpart. Ours is "
        "run just before each peer and each ratio uses that run, so that a change of load "
        "on the machine between tools does not enter the ratio.",
        "",
        table,
        "",
        "Targets of issue 6 (benchmarks, not tests), from this run:",
        "",
        *targets,
        "",
        "Versions:",
        "",
        *versions,
    ])
    bd = results["ours"][0]["breakdown"]
    rf = roofline(bd, run_of(results["ours"][0], 1e-10) or results["ours"][0]["runs"][0],
                  mach, results["ours"][0].get("clock_ghz"))
    roof = roofline_md(bd, rf, mach)
    print(section)
    print()
    print(roof)
    if not args.no_write:
        text = ""
        if os.path.exists(BENCHMARKS):
            with open(BENCHMARKS) as fh:
                text = fh.read()
        else:
            text = "# Benchmarks\n"
        text = replace_section(text, PEER_HEADING, section)
        text = replace_section(text, ROOF_HEADING, roof)
        with open(BENCHMARKS, "w") as fh:
            fh.write(text)
        log(f"wrote {PEER_HEADING!r} and {ROOF_HEADING!r} to {BENCHMARKS}")
    with open(os.path.join(TARGET, "peers-compare.json"), "w") as fh:
        json.dump({"machine": mach, "results": results}, fh)


if __name__ == "__main__":
    main()
