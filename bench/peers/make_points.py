#!/usr/bin/env python3
"""Writes bench/peers/points.json: the point set shared by every peer of `make compare`.

Ten points per planar mode (60 in all) at Chebyshev fractions of each mode's existence
range of r = P·P/E (E = 1), denser towards the ends like the zone grid, none within
1e-3 of an end. Each point records the mode's axes, the base state at t = 0, the period
from the closed form (DESIGN.md §2), and our Tr C at rtol 1e-13 (from the CLI) as the
agreement reference. Standard library only; the period's K(m) by the AGM.

Usage: python3 bench/peers/make_points.py [--bin target/release/kirchhoff] [--out FILE]
"""

import argparse
import json
import math
import os
import subprocess
import sys

AXES = "abc"
# mode -> (j, i, k) as in DESIGN.md §2 for a body with M_a < M_b < M_c
MODES = {
    "T_a": ("a", "b", "c"),
    "T_b": ("b", "a", "c"),
    "T_c": ("c", "a", "b"),
    "F_bc": ("b", "a", "c"),
    "F_cb": ("c", "a", "b"),
    "F_ac": ("a", "b", "c"),
}
PER_MODE = 10
REF_RTOL = 1e-13


def ellipk(m):
    """K(m) with parameter m = k², 0 <= m < 1, by the arithmetic-geometric mean."""
    a, b = 1.0, math.sqrt(1.0 - m)
    for _ in range(40):  # quadratic convergence: 6 to 8 rounds reach rounding level
        if a - b <= 4e-16 * a:
            break
        a, b = 0.5 * (a + b), math.sqrt(a * b)
    return math.pi / (a + b)


def existence(mode, M):
    j, i, k = (AXES.index(c) for c in MODES[mode])
    # tumble: rho < M_i; flutter: M_i < rho < M_k (r = 2 rho)
    return (0.0, 2 * M[i]) if mode.startswith("T") else (2 * M[i], 2 * M[k])


def orbit(mode, r, M, I):
    j, i, k = (AXES.index(c) for c in MODES[mode])
    rho = r / 2
    gamma = rho / M[k]
    eta = math.sqrt(2 * (1 - gamma) / I[j])
    m = gamma / (1 - gamma) * (M[k] - M[i]) / M[i]
    tau = 4 * ellipk(m) / eta if m < 1 else 4 * ellipk(1 / m) / (math.sqrt(m) * eta)
    base = [0.0, math.sqrt(r), math.sqrt(I[j] * (2 - r / M[k]))]  # P_i, P_k, L_j
    return {"j": j, "i": i, "k": k, "m": m, "period": tau, "base": base}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default=os.path.join("target", "release", "kirchhoff"))
    ap.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "points.json"))
    args = ap.parse_args()

    body = json.loads(subprocess.run([args.bin, "body", "--json"], check=True,
                                     capture_output=True, text=True).stdout)
    M, I = body["M"], body["I"]
    assert M[0] < M[1] < M[2], "the mode table assumes M_a < M_b < M_c"
    points = []
    for mode in MODES:
        lo, hi = existence(mode, M)
        for n in range(PER_MODE):
            f = 0.5 * (1 - math.cos(math.pi * (n + 0.5) / PER_MODE))
            r = lo + (hi - lo) * f
            assert min(r - lo, hi - r) > 1e-3
            o = orbit(mode, r, M, I)
            out = subprocess.run([args.bin, "floquet", "--mode", mode, "--ratio", repr(r),
                                  "--rtol", repr(REF_RTOL), "--json"],
                                 check=True, capture_output=True, text=True).stdout
            ours = json.loads(out)
            # the closed form here and ours must give the same period
            assert abs(ours["period"] - o["period"]) <= 1e-12 * o["period"], (mode, r)
            points.append({"mode": mode, "r": r, "fraction": f, **o,
                           "trace_ref": ours["trace"], "stability": ours["stability"]})
    doc = {
        "about": "shared point set of make compare (bench/peers/make_points.py)",
        "E": 1.0,
        "M": M,
        "I": I,
        "state_order": "y = (P_i, P_k, L_j, Phi row-major), Phi rows/cols (p_j, l_i, l_k)",
        "reference": f"kirchhoff floquet --rtol {REF_RTOL:g} (trace_ref)",
        "points": points,
    }
    with open(args.out, "w") as fh:
        json.dump(doc, fh, indent=1)
        fh.write("\n")
    print(f"wrote {len(points)} points to {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
