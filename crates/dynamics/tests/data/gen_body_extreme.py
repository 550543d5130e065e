#!/usr/bin/env python3
"""Reference tensors of ellipsoids with extreme aspect ratios, for
crates/dynamics/tests/extreme_aspect.rs.

Computed with mpmath alone (no Rust code involved), from Lamb, Hydrodynamics,
Arts. 114-115 (paper section 2.1):

  alpha = (2/3) abc R_D(b^2, c^2, a^2)   and cyclic (beta, gamma),
  V     = (4 pi / 3) abc,
  M_a   = rho_s V + rho_f V alpha / (2 - alpha),
  I_a   = rho_s V (b^2 + c^2) / 5
          + rho_f (V / 5) (b^2 - c^2)^2 (gamma - beta)
                  / (2 (b^2 - c^2) + (b^2 + c^2) (beta - gamma)),

and cyclic.  These are Lamb's formulas as printed, evaluated at DPS = 160
significant digits: the cancellations in 2 - alpha and in the inertia formula
lose at most ~2 x 60 digits at the most extreme shape here (aspect 1e-60), so
more than 40 digits remain.  Each value is checked three ways before it is
written:

  * the same formulas at DPS2 = 200 digits agree to 1e-40 relative;
  * 2 - alpha equals beta + gamma (alpha + beta + gamma = 2) to 1e-40;
  * alpha, beta, gamma equal mpmath.quad of Lamb's integrals
    abc * int_0^inf dl / ((a^2 + l) Delta) in the variable u = ln(l), split at
    the logarithms of the squared semiaxes (and every 4 units between them), at 30 digits, to 1e-20 relative.

Bodies with a spheroid's exact symmetry (two equal semiaxes y = z about an
axis) have no fluid inertia about that axis: the formula is 0/0 there and the
value written is the solid's alone (Lamb Art. 115: the fluid term is
proportional to (y^2 - z^2)^2 J with J finite).

Usage (from the repository root; needs `pip install mpmath`, ~1 min):

    python3 crates/dynamics/tests/data/gen_body_extreme.py

writes crates/dynamics/tests/data/body_extreme.json (deterministic: a rerun
gives the same file).  Floats are the correctly rounded binary64 values of the
mpmath results, written as strings in shortest round-trip form (parse them
with a correctly rounding parser); `strings` holds 25 digits.
"""

import json
import os
import platform
import sys

import mpmath
from mpmath import mp, mpf

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "body_extreme.json")
DPS = 160
DPS2 = 200


def shapes():
    """(label, a, b, c): every semiaxis a binary64 number in [1e-30, 1e30]."""
    out = []
    ks = [1, 2, 4, 6, 8, 10, 12, 13, 14, 15, 16, 18, 20, 25, 30]
    for k in ks:
        t = float("1e-%d" % k)
        # oblate: the thin disk a = c = 1, b -> 0, and the other labellings
        out.append(("disk b", 1.0, t, 1.0))
        out.append(("disk c", 1.0, 1.0, t))
        # prolate: a needle along a
        out.append(("needle a", 1.0, t, t))
        # triaxial, one small axis: a flat elliptic plate
        out.append(("plate", 1.0, 0.5, t))
        # triaxial, a long thin ribbon
        out.append(("ribbon", 1.0, t, 3.0 * t))
    for k in [1, 2, 4, 6, 8, 10, 12, 14, 15]:
        t = float("1e-%d" % k)
        # triaxial with two scales, 1 : 1e-k : 1e-2k
        out.append(("1:t:t^2", 1.0, t, float("1e-%d" % (2 * k))))
        out.append(("t^2:1:t", float("1e-%d" % (2 * k)), 1.0, t))
    # near-spheroids of extreme aspect (two axes equal to 1e-12 relative)
    for k in [8, 16, 30]:
        t = float("1e-%d" % k)
        out.append(("near disk", 1.0, t, 1.0 + 1e-12))
        out.append(("near needle", 1.0, t, t * (1.0 + 1e-12)))
    # the ends of the accepted range, aspect ratios up to 1e60
    out.append(("huge disk", 1e30, 1e30, 1.0))
    out.append(("tiny disk", 1e-30, 1.0, 1.0))
    out.append(("huge needle", 1e30, 1.0, 1.0))
    out.append(("range needle", 1e30, 1e-30, 1e-30))
    out.append(("range disk", 1e-30, 1e30, 1e30))
    out.append(("range plate", 1e-30, 1.0, 1e30))
    out.append(("sphere 1e-30", 1e-30, 1e-30, 1e-30))
    out.append(("sphere 1e30", 1e30, 1e30, 1e30))
    return out


DENSITIES = [(1.0, 1.0), (2.5, 1e-3), (1e-30, 1.0)]


def lamb(a, b, c):
    """alpha, beta, gamma at the current precision."""
    a, b, c = mpf(a), mpf(b), mpf(c)
    abc = a * b * c
    a2, b2, c2 = a * a, b * b, c * c
    k = mpf(2) / 3 * abc
    return [k * mpmath.elliprd(b2, c2, a2),
            k * mpmath.elliprd(c2, a2, b2),
            k * mpmath.elliprd(a2, b2, c2)]


def tensors(a, b, c, rho_s, rho_f):
    abg = lamb(a, b, c)
    sq = [mpf(a) ** 2, mpf(b) ** 2, mpf(c) ** 2]
    vol = 4 * mp.pi / 3 * mpf(a) * mpf(b) * mpf(c)
    rho_s, rho_f = mpf(rho_s), mpf(rho_f)
    m, i = [], []
    for n in range(3):
        m.append(rho_s * vol + rho_f * vol * abg[n] / (2 - abg[n]))
        y2, z2 = sq[(n + 1) % 3], sq[(n + 2) % 3]
        by, gz = abg[(n + 1) % 3], abg[(n + 2) % 3]
        solid = rho_s * vol * (y2 + z2) / 5
        if y2 == z2:
            fluid = mpf(0)
        else:
            d = y2 - z2
            fluid = rho_f * vol / 5 * d * d * (gz - by) / (2 * d + (y2 + z2) * (by - gz))
        i.append(solid + fluid)
    return abg, m, i


def quad_lamb(a, b, c, scale):
    """alpha/scale[0], beta/scale[1], gamma/scale[2] by quadrature of Lamb's
    integrals (l = e^u).  mpmath.quad's convergence test is absolute: the
    integrand is divided by the expected magnitude so that it is relative."""
    a, b, c = mpf(a), mpf(b), mpf(c)
    sq = [a * a, b * b, c * c]
    abc = a * b * c
    cuts = sorted(set(mpmath.log(s) for s in sq))
    # between the cuts, every 4 units of u: the integrand changes slope there
    fine = []
    for lo, hi in zip(cuts, cuts[1:]):
        n = int(mpmath.ceil((hi - lo) / 4))
        fine += [lo + (hi - lo) * j / n for j in range(n)]
    pts = [-mpmath.inf] + fine + [cuts[-1], mpmath.inf]
    out = []
    for n in range(3):
        def f(u, n=n):
            lam = mpmath.exp(u)
            delta = mpmath.sqrt((sq[0] + lam) * (sq[1] + lam) * (sq[2] + lam))
            return abc / scale[n] * lam / ((sq[n] + lam) * delta)
        out.append(mpmath.quad(f, pts))
    return out


def rel(x, y):
    return abs(x - y) / abs(y)


def f64(x):
    return float(x)


def r64(x):
    """A binary64 number as its shortest round-trip decimal string (a JSON number
    parser need not round correctly: serde_json's default one read 1e-30 as
    9.999999999999999e-31)."""
    return repr(float(x))


def s25(x):
    return mpmath.nstr(x, 25, min_fixed=-5, max_fixed=5)


def main():
    rows = []
    worst = {"dps": mpf(0), "sum": mpf(0), "quad": mpf(0)}
    for label, a, b, c in shapes():
        assert all(1e-30 <= x <= 1e30 for x in (a, b, c)), (label, a, b, c)
        for rho_s, rho_f in DENSITIES:
            mp.dps = DPS
            abg, m, i = tensors(a, b, c, rho_s, rho_f)
            s = abg[0] + abg[1] + abg[2]
            e_sum = abs(s - 2) / 2
            mp.dps = DPS2
            abg2, m2, i2 = tensors(a, b, c, rho_s, rho_f)
            e_dps = max(rel(x, y) for x, y in zip(abg + m + i, abg2 + m2 + i2))
            mp.dps = DPS
            assert e_dps < mpf("1e-40"), (label, a, b, c, e_dps)
            assert e_sum < mpf("1e-40"), (label, a, b, c, e_sum)
            worst["dps"] = max(worst["dps"], e_dps)
            worst["sum"] = max(worst["sum"], e_sum)
            if (rho_s, rho_f) == DENSITIES[0]:
                mp.dps = 30
                q = quad_lamb(a, b, c, abg)
                mp.dps = DPS
                e_q = max(abs(x - 1) for x in q)
                assert e_q < mpf("1e-20"), (label, a, b, c, e_q)
                worst["quad"] = max(worst["quad"], e_q)
            rows.append({
                "label": label,
                "abc": [r64(x) for x in (a, b, c)],
                "rho_s": r64(rho_s),
                "rho_f": r64(rho_f),
                "abg": [r64(f64(x)) for x in abg],
                "M": [r64(f64(x)) for x in m],
                "I": [r64(f64(x)) for x in i],
                "strings": {
                    "abg": [s25(x) for x in abg],
                    "M": [s25(x) for x in m],
                    "I": [s25(x) for x in i],
                },
            })
    doc = {
        "provenance": {
            "output": "crates/dynamics/tests/data/body_extreme.json",
            "script": "crates/dynamics/tests/data/gen_body_extreme.py",
            "command": "python3 crates/dynamics/tests/data/gen_body_extreme.py",
            "python": platform.python_version(),
            "mpmath": mpmath.__version__,
            "mpmath_backend": mpmath.libmp.BACKEND,
            "mp_dps": DPS,
            "check_dps": DPS2,
            "method": "Lamb's formulas with Carlson R_D (mpmath.elliprd) at mp_dps digits; "
                      "checked at check_dps digits, against alpha+beta+gamma = 2 and against "
                      "mpmath.quad of Lamb's integrals at 30 digits",
        },
        "checks": {
            "max_rel_diff_dps_vs_check_dps": mpmath.nstr(worst["dps"], 5),
            "max_abs_alpha_beta_gamma_sum_minus_2_over_2": mpmath.nstr(worst["sum"], 5),
            "max_rel_diff_carlson_vs_quadrature": mpmath.nstr(worst["quad"], 5),
        },
        "bodies": rows,
    }
    with open(OUT, "w") as fh:
        json.dump(doc, fh, indent=1)
        fh.write("\n")
    print("wrote %s: %d bodies; %s" % (OUT, len(rows), doc["checks"]), file=sys.stderr)


if __name__ == "__main__":
    main()
