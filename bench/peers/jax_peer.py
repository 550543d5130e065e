#!/usr/bin/env python3
"""JAX + diffrax peer of `make compare`: Tr C of the planar modes, vmapped over the points.

Written as a JAX user would: float64, one `diffrax.diffeqsolve` per point with
`diffrax.Dopri8` (Tsit5 if Dopri8 is missing) and `PIDController(rtol, atol)` from
t = 0 to t1 = tau, `SaveAt(t1=True)`, `jax.vmap` over all points (each point carries its
mode's coefficient matrices, so the six modes share one compiled function), `jax.jit`.
The first call's time (tracing + XLA compilation + one run) is reported as the JIT time,
separately from the steady-state time of later calls (median of repeats, divided by the
number of points). Tr C is checked against the reference of points.json before timing.
Prints one JSON object.

Usage: python bench/peers/jax_peer.py [--rtol 1e-10,1e-12] [--repeats 5]
"""

import argparse
import json
from importlib import metadata
import os
import sys
import time

os.environ.setdefault("JAX_PLATFORMS", "cpu")

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)

import diffrax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from scipy.special import ellipk  # noqa: E402

sys.dont_write_bytecode = True  # no __pycache__ in the work tree
import common  # noqa: E402

SOLVER = getattr(diffrax, "Dopri8", None) or diffrax.Tsit5


def vector_field(t, y, args):
    coeff, c = args
    pi, pk, lj = y[0], y[1], y[2]
    a = pi * coeff[0] + pk * coeff[1] + lj * coeff[2]
    dphi = a @ y[3:].reshape(3, 3)
    base = jnp.stack([-c[0] * lj * pk, c[0] * lj * pi, c[1] * pi * pk])
    return jnp.concatenate([base, dphi.ravel()])


def make_batch(rtol, atol):
    term = diffrax.ODETerm(vector_field)
    solver = SOLVER()
    controller = diffrax.PIDController(rtol=rtol, atol=atol)

    def one(tau, y0, coeff, c):
        sol = diffrax.diffeqsolve(term, solver, t0=0.0, t1=tau, dt0=None, y0=y0,
                                  args=(coeff, c), stepsize_controller=controller,
                                  saveat=diffrax.SaveAt(t1=True), max_steps=100_000)
        phi = sol.ys[-1, 3:].reshape(3, 3)
        return jnp.trace(phi), sol.stats["num_steps"]

    return jax.jit(jax.vmap(one)), jax.jit(one)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rtol", default="1e-10,1e-12")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--points", default=common.POINTS)
    args = ap.parse_args()

    doc = common.load_points(args.points)
    M, I = np.array(doc["M"]), np.array(doc["I"])
    pts = doc["points"]
    taus, y0s, coeffs, cs = [], [], [], []
    for p in pts:
        coeff, c = common.mode_model(p, M, I)
        tau = common.period(p, M, I, ellipk)
        assert abs(tau - p["period"]) <= 1e-12 * tau
        taus.append(tau)
        y0s.append(common.initial_state(p, I, M))
        coeffs.append(coeff)
        cs.append(c)
    batch_args = tuple(jnp.asarray(np.array(v)) for v in (taus, y0s, coeffs, cs))
    ref = [p["trace_ref"] for p in pts]

    runs = []
    for rtol in [float(s) for s in args.rtol.split(",")]:
        fn, fn1 = make_batch(rtol, rtol)
        t0 = time.perf_counter()
        tr, steps = jax.block_until_ready(fn(*batch_args))
        jit_s = time.perf_counter() - t0
        traces = [float(v) for v in np.asarray(tr)]
        diffs = [common.rel_diff(a, b) for a, b in zip(traces, ref)]
        batch_s = common.median_time(lambda: jax.block_until_ready(fn(*batch_args)),
                                     args.repeats, min_time=1.0)
        # the same solve jitted without vmap, one point per call (compiled once)
        t0 = time.perf_counter()
        jax.block_until_ready(fn1(*(a[0] for a in batch_args)))
        jit1_s = time.perf_counter() - t0
        single = []
        for n in range(len(pts)):
            a_n = tuple(a[n] for a in batch_args)
            single.append(common.median_time(lambda: jax.block_until_ready(fn1(*a_n)),
                                             args.repeats))
        runs.append({
            "rtol": rtol,
            "n_points": len(pts),
            "jit_s": jit_s,
            "single_jit_s": jit1_s,
            "single_per_point_s_median": float(np.median(single)),
            "batch_s_median": batch_s,
            "per_point_s_median": batch_s / len(pts),
            "per_point_s_with_jit": (jit_s + batch_s) / len(pts),
            "steps_median": float(np.median(np.asarray(steps))),
            "steps_max": int(np.max(np.asarray(steps))),
            "max_rel_diff": float(max(diffs)),
            "n_agree_1e-8": int(sum(d <= 1e-8 for d in diffs)),
            "traces": traces,
        })
        print(f"jax rtol {rtol:g}: jit {jit_s:.2f} s, batch {batch_s * 1e3:.2f} ms "
              f"({batch_s / len(pts) * 1e6:.1f} us/point), one point per call "
              f"{np.median(single) * 1e6:.1f} us, max diff {max(diffs):.1e}",
              file=sys.stderr)
    print(json.dumps({
        "tool": f"JAX + diffrax {SOLVER.__name__}, vmap + jit",
        "version": ", ".join(f"{d} {metadata.version(d)}"
                             for d in ("jax", "jaxlib", "diffrax", "equinox"))
                   + f", device {jax.devices()[0].platform}",
        "runs": runs,
    }))


if __name__ == "__main__":
    main()
