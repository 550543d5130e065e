#!/usr/bin/env python3
"""SciPy peer of `make compare`: Tr C of the planar modes with solve_ivp(method="DOP853").

Written as a SciPy user would: a numpy right-hand side of the 12 equations (in-plane base
orbit and the 3x3 fundamental matrix), `solve_ivp(rhs, (0, tau), y0, method="DOP853",
rtol=rtol, atol=atol)`, the period from `scipy.special.ellipk` (parameter m). Each point's
Tr C is first checked against the reference of points.json (ours at rtol 1e-13), then the
point is timed (median of repeats). Prints one JSON object.

Usage: python bench/peers/scipy_peer.py [--rtol 1e-10,1e-12] [--repeats 5]
"""

import argparse
import json
import sys
import time

import numpy as np
import scipy
from scipy.integrate import solve_ivp
from scipy.special import ellipk

sys.dont_write_bytecode = True  # no __pycache__ in the work tree
import common


def make_rhs(coeff, c):
    c0, c1 = c

    def rhs(t, y):
        pi, pk, lj = y[0], y[1], y[2]
        a = pi * coeff[0] + pk * coeff[1] + lj * coeff[2]
        dphi = a @ y[3:].reshape(3, 3)
        return np.concatenate(([-c0 * lj * pk, c0 * lj * pi, c1 * pi * pk], dphi.ravel()))

    return rhs


def trace_c(rhs, tau, y0, rtol, atol):
    sol = solve_ivp(rhs, (0.0, tau), y0, method="DOP853", rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(sol.message)
    phi = sol.y[3:, -1].reshape(3, 3)
    return float(np.trace(phi)), sol.nfev


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rtol", default="1e-10,1e-12")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--points", default=common.POINTS)
    args = ap.parse_args()

    doc = common.load_points(args.points)
    M, I = np.array(doc["M"]), np.array(doc["I"])
    pts = doc["points"]
    models = []
    for p in pts:
        coeff, c = common.mode_model(p, M, I)
        tau = common.period(p, M, I, ellipk)
        assert abs(tau - p["period"]) <= 1e-12 * tau, (p["mode"], p["r"], tau)
        models.append((make_rhs(coeff, c), tau, common.initial_state(p, I, M)))

    runs = []
    for rtol in [float(s) for s in args.rtol.split(",")]:
        traces, diffs, nfev, times = [], [], [], []
        t_run = time.perf_counter()
        for p, (rhs, tau, y0) in zip(pts, models):
            tr, nf = trace_c(rhs, tau, y0, rtol, rtol)
            d = common.rel_diff(tr, p["trace_ref"])
            traces.append(tr)
            diffs.append(d)
            nfev.append(nf)
            times.append(common.median_time(lambda: trace_c(rhs, tau, y0, rtol, rtol),
                                            args.repeats))
        runs.append({
            "rtol": rtol,
            "n_points": len(pts),
            "per_point_s_median": float(np.median(times)),
            "per_point_s_mean": float(np.mean(times)),
            "rhs_evals_median": float(np.median(nfev)),
            "max_rel_diff": float(max(diffs)),
            "n_agree_1e-8": int(sum(d <= 1e-8 for d in diffs)),
            "wall_s": time.perf_counter() - t_run,
            "per_point_s": times,
            "traces": traces,
        })
        print(f"scipy rtol {rtol:g}: median {np.median(times) * 1e3:.3f} ms/point, "
              f"max diff {max(diffs):.1e}", file=sys.stderr)
    print(json.dumps({
        "tool": "SciPy solve_ivp DOP853",
        "version": f"scipy {scipy.__version__}, numpy {np.__version__}, "
                   f"Python {sys.version.split()[0]}",
        "runs": runs,
    }))


if __name__ == "__main__":
    main()
