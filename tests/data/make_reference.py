#!/usr/bin/env python3
"""Independent high-precision reference data for the `kirchhoff` crates.

Everything here is computed with mpmath from the formulas of the paper
(Oguns & Hanna, `kirchhoff-dynamics.tex`) and the design notes, without using
any of the Rust code.  Three files are written: body.json and
floquet_reference.json next to this script, captions.json into the engine's
paper module (crates/sweep/src/paper/, which embeds it for `--figure` and the
tests):

  body.json               Lamb's alpha, beta, gamma and the tensors M, I, M_s of
                          the Aref-Jones ellipsoid (paper section 2.1).
  captions.json           every initial condition printed in the paper's figure
                          captions, with its invariants recomputed and checked
                          against the printed values.
  floquet_reference.json  monodromy matrices of the out-of-plane linearization
                          of the six planar modes (paper section 3.3), from a
                          Taylor-series integrator at 30 and 45 digits.

Usage (from the repository root):

    python3 tests/data/make_reference.py all [--tex PATH]
    python3 tests/data/make_reference.py body|captions|floquet

`--tex` names the paper source; when it exists, the caption transcription below
is checked against the numbers parsed from the .tex and the run fails on any
difference.

Conventions: the body axes are a, b, c; the state is (P_a, P_b, P_c, L_a, L_b,
L_c) in the body frame; Jacobi parameter m = k^2; r = P.P/E, rho = r/2.
"""

import argparse
import hashlib
import json
import math
import os
import random
import re
import sys
import time
from decimal import ROUND_DOWN, ROUND_HALF_UP, Decimal
from fractions import Fraction

import mpmath
from mpmath import mp

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_TEX = "/work/shared/paper/kirchhoff-dynamics.tex"
AXES = "abc"
STR_DIGITS = 25  # significant digits of the string copies of the values


# --------------------------------------------------------------------------
# Output helpers
# --------------------------------------------------------------------------

def provenance(output):
    return {
        "output": output,
        "script": "tests/data/make_reference.py",
        "command": "python3 tests/data/make_reference.py " + " ".join(sys.argv[1:]),
        "python": sys.version.split()[0],
        "mpmath": mpmath.__version__,
        "mpmath_backend": mpmath.libmp.BACKEND,
    }


def fl(x):
    """The correctly rounded binary64 value of an mpf (or a real mpc)."""
    return float(mp.mpf(x))


def st(x, digits=STR_DIGITS):
    return mp.nstr(mp.mpf(x), digits, min_fixed=-6, max_fixed=6)


def _scalar_json(v):
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"non-finite value {v!r} in output")
        return repr(v)
    return json.dumps(v)


def to_json(obj, indent=0):
    """JSON text with lists of scalars kept on one line.

    Floats are written in Python's shortest round-trip form (at most 17
    significant digits): the text parses back to exactly the same binary64.
    """
    pad, inner = " " * indent, " " * (indent + 2)
    if isinstance(obj, dict):
        if not obj:
            return "{}"
        items = [f"{inner}{json.dumps(k)}: {to_json(v, indent + 2)}" for k, v in obj.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(obj, (list, tuple)):
        if all(not isinstance(v, (dict, list, tuple)) for v in obj):
            return "[" + ", ".join(_scalar_json(v) for v in obj) + "]"
        items = [inner + to_json(v, indent + 2) for v in obj]
        return "[\n" + ",\n".join(items) + "\n" + pad + "]"
    return _scalar_json(obj)


# captions.json is data of the engine's paper module; the others stay here
PAPER_DIR = os.path.join(HERE, "..", "..", "crates", "sweep", "src", "paper")


def write_json(name, obj):
    path = os.path.join(PAPER_DIR if name == "captions.json" else HERE, name)
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(to_json(obj) + "\n")
    os.replace(tmp, path)
    print(f"wrote {path}", file=sys.stderr)


# --------------------------------------------------------------------------
# Task 1: the body (paper section 2.1)
# --------------------------------------------------------------------------

SEMIAXES = ("1", "0.8", "0.6")
RHO_S, RHO_F = "1", "1"
PAPER_BODY = {  # printed to four decimals in section 2.1
    "M": ("2.6455", "2.9464", "3.6059"),
    "I": ("0.4275", "0.6383", "0.6769"),
    "M_s": "2.0106",
}


def body_tensors():
    """Lamb's coefficients and the diagonal tensors at the current mp.dps."""
    a, b, c = (mp.mpf(s) for s in SEMIAXES)
    rs, rf = mp.mpf(RHO_S), mp.mpf(RHO_F)
    abc = a * b * c
    # alpha = abc * int_0^inf dlam / ((a^2+lam) Delta) = (2/3) abc R_D(b^2, c^2, a^2), cyclic.
    alpha = 2 * abc * mp.elliprd(b**2, c**2, a**2) / 3
    beta = 2 * abc * mp.elliprd(c**2, a**2, b**2) / 3
    gamma = 2 * abc * mp.elliprd(a**2, b**2, c**2) / 3
    vol = 4 * mp.pi * abc / 3
    m_s = rs * vol
    M = [m_s + rf * vol * x / (2 - x) for x in (alpha, beta, gamma)]

    def fluid_moment(p2, q2, lp, lq):
        # rho_f (4 pi/15) abc (p^2-q^2)^2 (lq-lp) / (2(p^2-q^2) + (p^2+q^2)(lp-lq))
        return rf * 4 * mp.pi * abc / 15 * (p2 - q2) ** 2 * (lq - lp) / (
            2 * (p2 - q2) + (p2 + q2) * (lp - lq))

    solid = [rs * 4 * mp.pi * abc / 15 * s for s in (b**2 + c**2, c**2 + a**2, a**2 + b**2)]
    fluid = [fluid_moment(b**2, c**2, beta, gamma),
             fluid_moment(c**2, a**2, gamma, alpha),
             fluid_moment(a**2, b**2, alpha, beta)]
    I = [s + f for s, f in zip(solid, fluid)]
    return {"alpha": alpha, "beta": beta, "gamma": gamma, "M": M, "I": I, "M_s": m_s}


def lamb_by_quadrature():
    """alpha, beta, gamma straight from Lamb's integrals (independent check)."""
    a, b, c = (mp.mpf(s) for s in SEMIAXES)
    delta = lambda lam: mp.sqrt((a**2 + lam) * (b**2 + lam) * (c**2 + lam))
    return [a * b * c * mp.quad(lambda lam, s=s: 1 / ((s**2 + lam) * delta(lam)), [0, 1, 10, mp.inf])
            for s in (a, b, c)]


def rounds_to(value, printed):
    """Whether `value` rounded (half up) to the decimals of the string `printed` equals it."""
    p = Decimal(printed)
    v = Decimal(mp.nstr(mp.mpf(value), 40, min_fixed=-50, max_fixed=50))
    return v.quantize(p, rounding=ROUND_HALF_UP) == p


def make_body():
    mp.dps = 30
    bt = body_tensors()
    quad = lamb_by_quadrature()
    lamb = [bt["alpha"], bt["beta"], bt["gamma"]]
    checks = {
        "alpha_plus_beta_plus_gamma_minus_2": st(sum(lamb) - 2, 5),
        "max_abs_diff_carlson_vs_quadrature": st(max(abs(x - y) for x, y in zip(lamb, quad)), 5),
        "paper_four_decimals": {
            "M": [rounds_to(x, p) for x, p in zip(bt["M"], PAPER_BODY["M"])],
            "I": [rounds_to(x, p) for x, p in zip(bt["I"], PAPER_BODY["I"])],
            "M_s": rounds_to(bt["M_s"], PAPER_BODY["M_s"]),
        },
    }
    out = {
        "provenance": dict(provenance("body.json"), mp_dps=30,
                           method="Carlson R_D (mpmath.elliprd) for alpha, beta, gamma; "
                                  "checked against mpmath.quad of Lamb's integrals"),
        "input": {"semiaxes_abc": [float(s) for s in SEMIAXES],
                  "rho_s": float(RHO_S), "rho_f": float(RHO_F)},
        "alpha": fl(bt["alpha"]), "beta": fl(bt["beta"]), "gamma": fl(bt["gamma"]),
        "M": [fl(x) for x in bt["M"]],
        "I": [fl(x) for x in bt["I"]],
        "M_s": fl(bt["M_s"]),
        "strings": {
            "alpha": st(bt["alpha"]), "beta": st(bt["beta"]), "gamma": st(bt["gamma"]),
            "M": [st(x) for x in bt["M"]], "I": [st(x) for x in bt["I"]], "M_s": st(bt["M_s"]),
        },
        "paper_printed": {"M": list(PAPER_BODY["M"]), "I": list(PAPER_BODY["I"]),
                          "M_s": PAPER_BODY["M_s"]},
        "checks": checks,
    }
    write_json("body.json", out)
    return out


# --------------------------------------------------------------------------
# Task 2: the figure captions
# --------------------------------------------------------------------------
#
# Transcribed by hand from the captions of kirchhoff-dynamics.tex, as printed
# (strings keep the printed number of decimals).  `shared` holds the caption's
# "For all cases ..." values, applied to each IC of the set.  The order of the
# ICs is the order in the caption.  The "black (two)" IC of Figure zone7fol,
# P = [-+11.4025, -11.4025, -13.6511], L = [-2.6, +-2.6, 0], is split into its
# upper-sign and lower-sign members.

CAPTION_SETS = [
    {"figure": "Puremode1", "zone": None,
     "shared": {"p_dot_p": "9.0006", "l_dot_p": "3.0004", "energy": "2.8710"},
     "ics": [("main", ["3.0001", "0.0001", "0.0001"], ["1.0001", "0.0001", "0.0001"])]},
    {"figure": "mode2B", "zone": None,
     "shared": {"p_dot_p": "4.0004", "l_dot_p": "2.0003", "energy": "1.4623"},
     "ics": [("main", ["0.0001", "2.0001", "0.0001"], ["0.0001", "1.0001", "0.0001"])]},
    {"figure": "tcflipreg", "zone": 3,
     "shared": {"p_dot_p": "4", "l_dot_p": "0.0003", "energy": "1.5", "ratio": "2.6667"},
     "ics": [("main", ["2", "0", "0.0001"], ["0.0001", "0.0001", "1"])]},
    {"figure": "tcflipchao", "zone": 3,
     "shared": {"p_dot_p": "10.2", "l_dot_p": "0.000042", "energy": "2.6", "ratio": "3.9231"},
     "ics": [("main", ["3.2", "0", "0.0001"], ["0.0001", "0.0001", "1"])]},
    {"figure": "tbhomo", "zone": 2,
     "shared": {"p_dot_p": "34.7117", "l_dot_p": "0", "energy": "15", "ratio": "2.3141"},
     "ics": [("main", ["-5.8916", "0", "0"], ["0", "-3.2836", "0.01"])]},
    {"figure": "tbpmta", "zone": 7,
     "shared": {"p_dot_p": "445.21", "l_dot_p": "0.0225", "energy": "85.6795", "ratio": "5.1962"},
     "ics": [("main", ["21.1", "0.001", "0.001"], ["0.001", "1.4", "0.001"])]},
    {"figure": "doublebhomo", "zone": 7,
     "shared": {"p_dot_p": "127.5", "l_dot_p": "0", "energy": "25", "ratio": "5.1"},
     "ics": [("main", ["-11.2916", "0", "0"], ["0", "1.0734", "0.01"])]},
    {"figure": "tapmtb", "zone": 7,
     "shared": {"p_dot_p": "51.84", "l_dot_p": "0.0083", "energy": "9.9", "ratio": "5.2364"},
     "ics": [("main", ["0.0011", "7.2", "0.001"], ["1", "0.001", "0.0001"])]},
    {"figure": "pmtapmtb2", "zone": 7,
     "shared": {"p_dot_p": "449.44", "l_dot_p": "0.0242", "energy": "86.4790", "ratio": "5.1971"},
     "ics": [("main", ["0.001", "21.2", "0"], ["2.9545", "0.001", "0.001"])]},
    {"figure": "flutterregular", "zone": 10,
     "shared": {"p_dot_p": "36", "l_dot_p": "0.0007", "energy": "5.7752", "ratio": "6.2336"},
     "ics": [("main", ["0", "0.0001", "6"], ["0.0001", "1", "0.0001"])]},
    {"figure": "flutterchaotic", "zone": 10,
     "shared": {"p_dot_p": "27.04", "l_dot_p": "0.0006", "energy": "4.5327", "ratio": "5.9655"},
     "ics": [("main", ["0", "0.0001", "5.2"], ["0.0001", "1", "0.0001"])]},
    {"figure": "zone2fol", "zone": 2, "panel": "a",
     "shared": {"p_dot_p": "34.5", "l_dot_p": "0", "energy": "15", "ratio": "2.3"},
     "ics": [
         ("reddish-brown", ["0", "-5.8736", "0"], ["-2.7678527", "0", "0.5"]),
         ("purple", ["0", "-5.8736", "0"], ["-2.300", "0", "2"]),
         ("silver-blue", ["0", "-5.8736", "0"], ["-1.4611", "0", "2"]),
         ("coffee-brown", ["0", "-5.8736701", "0"], ["-0.1951455", "0", "3.51"]),
         ("light grey", ["-5.8736", "0", "0"], ["0", "-3.2901", "0.01"]),
         ("black", ["-5.8736", "0", "0"], ["0", "-0.01", "3.38"]),
         ("dark grey", ["-5.8736", "0", "0"], ["0", "-1.9872", "2.7"]),
     ]},
    {"figure": "zone2fol", "zone": 2, "panel": "b",
     "shared": {"p_dot_p": "34.5", "l_dot_p": "0", "energy": "15", "ratio": "2.3"},
     "ics": [
         ("reddish-brown", ["0", "-5.8736701", "0"], ["-0.1951455", "0", "3.51"]),
         ("black", ["-5.8736", "0", "0"], ["0", "-3.2901", "0.01"]),
         ("purple", ["5.8736701", "0", "0"], ["0", "-2.6973762", "1.94"]),
         ("blue", ["-5.8736", "0", "0"], ["0", "-0.01", "3.38"]),
         ("grey", ["5.8736701", "0", "0"], ["0", "-2.5021", "2.2"]),
     ]},
    {"figure": "zone2fol", "zone": 2, "panel": "c",
     "shared": {"p_dot_p": "35.1", "l_dot_p": "0", "energy": "15", "ratio": "2.34"},
     "ics": [
         ("reddish-brown", ["0", "-5.9245253", "0"], ["-0.1986177", "0", "3.49"]),
         ("black", ["-11.2916", "0", "0"], ["0", "1.0734", "0.01"]),
         ("purple", ["-5.9245", "0", "0"], ["0", "-2.3857", "2.3"]),
         ("blue", ["-5.9245", "0", "0"], ["0", "-3.2680", "0.01"]),
         ("grey", ["-5.9245253", "0", "0"], ["0", "-3.1204533", "1"]),
     ]},
    {"figure": "zone5fol", "zone": 5,
     "shared": {"p_dot_p": "192", "l_dot_p": "0", "energy": "40", "ratio": "4.8"},
     "ics": [
         ("blue", ["-13.8564", "0", "0"], ["0", "-2.1796", "0.01"]),
         ("light brown", ["-8.1741", "-11.1642", "-0.7373"], ["1.74865", "-1.36152", "1.22945"]),
         ("light grey", ["-13.8564", "0", "0"], ["0", "-0.41804", "2.2"]),
         ("reddish-brown", ["-13.8564", "0", "0"], ["0", "-0.9833", "2"]),
         ("dark grey", ["0", "-13.8564", "0"], ["0", "1.0734", "0.01"]),
         ("black", ["0", "-13.8564", "0"], ["-2.3307", "0", "1.2"]),
     ]},
    {"figure": "zone7fol", "zone": 7,
     "shared": {"p_dot_p": "446.3902", "l_dot_p": "0", "energy": "85.6795", "ratio": "5.21"},
     "ics": [
         ("black (two), upper signs", ["-11.4025", "-11.4025", "-13.6511"], ["-2.6", "2.6", "0"]),
         ("black (two), lower signs", ["11.4025", "-11.4025", "-13.6511"], ["-2.6", "-2.6", "0"]),
         ("dark grey", ["0", "-21.1279", "0"], ["2.9133", "0", "0.02"]),
         ("reddish-brown", ["-21.1279", "0", "0"], ["0", "-1.2942", "0.01"]),
         ("silver-blue", ["-21.1279", "0", "0"], ["0", "1.2713260", "0.25"]),
         ("light grey", ["-21.1279", "0", "0"], ["0", "0.2854", "1.3"]),
     ]},
    {"figure": "zone8fol", "zone": 8,
     "shared": {"p_dot_p": "132.75", "l_dot_p": "0", "energy": "25", "ratio": "5.31"},
     "ics": [
         ("dark grey", ["4.6571", "-7.4513", "-7.4523"], ["-1.6", "-1", "0"]),
         ("black", ["0", "-11.5217", "0"], ["-1.4538", "0", "0.02"]),
         ("silver-blue", ["0", "-11.5217", "0"], ["-1.13075", "0", "0.8"]),
         ("light grey", ["0", "-11.5217", "0"], ["0.01", "0", "-1.82948"]),
     ]},
    {"figure": "zone10fol", "zone": 10,
     "shared": {"p_dot_p": "29.4625", "l_dot_p": "0", "energy": "4.5327", "ratio": "6.5"},
     "ics": [
         ("silver-blue", ["0", "1.5564", "5.2"], ["-0.4869", "-0.3340", "0.1"]),
         ("grey", ["1.5565", "0", "5.1999"], ["-0.3341", "0.4892", "0.1"]),
         ("black", ["2.1124", "0", "5"], ["-0.0023", "-0.5332", "0.001"]),
     ]},
]

# Figure planarsolutions prints no IC, only P^2, E and k of two T_b / F_bc orbits.
PLANAR_EXAMPLES = {
    "figure": "planarsolutions", "energy": "90",
    "orbits": [("purple", "T_b", "15", "0.822"), ("maroon", "F_bc", "16", "1.36")],
}

QUANTITIES = ("p_dot_p", "l_dot_p", "energy", "ratio")


def parse_tex_captions(tex):
    """The numbers of every figure caption, parsed from the .tex source.

    Returns {label: {"vectors": [(colour, P, L)], "scalars": sorted [(kind, text)]}}
    with the +-/-+ pair expanded into its upper- and lower-sign members.
    """
    out = {}
    for fig in re.findall(r"\\begin\{figure\}(.*?)\\end\{figure\}", tex, re.S):
        label = re.search(r"\\label\{([^}]*)\}", fig).group(1)
        vec = r"\\(?:bm|mathbf)\{\s*%s\s*\}\s*=\s*\[([^\]]*)\]"
        pairs = re.findall(r"([A-Za-z][A-Za-z\- ]*?(?: \(two\))?)\s*\$" + vec % "P"
                           + r"\$\s*,\s*\$" + vec % "L" + r"\$", fig)
        vectors = []
        for colour, p, l in pairs:
            colour = "main" if colour.strip().lower() == "initial conditions" else colour.strip()
            p = [x.strip() for x in p.split(",")]
            l = [x.strip() for x in l.split(",")]
            if any("\\mp" in x or "\\pm" in x for x in p + l):
                for sign, name in ((0, "upper signs"), (1, "lower signs")):
                    def pick(x):
                        m = re.match(r"\\(mp|pm)\s*(.*)", x)
                        if not m:
                            return x
                        neg = (m.group(1) == "mp") != (sign == 1)
                        return ("-" if neg else "") + m.group(2)
                    vectors.append((f"{colour}, {name}", [pick(x) for x in p], [pick(x) for x in l]))
            else:
                vectors.append((colour, p, l))
        scalars = []
        dot = r"\\bm\{\s*%s\s*\}\s*\\cdot\s*\\bm\{\s*P\s*\}"
        for kind, pattern in (("p_dot_p", r"\$" + dot % "P" + r"\s*=\s*([-0-9.]+)\$"),
                              ("l_dot_p", r"\$\s*" + dot % "L" + r"\s*=\s*([-0-9.]+)\$"),
                              ("energy", r"\$E\s*=\s*([-0-9.]+)\$"),
                              ("ratio", r"\\frac\{" + dot % "P" + r"\}\{EM_s\}\s*=\s*([-0-9.]+)"),
                              ("zone", r"\(Zone (\d+)\)"),
                              ("p_squared", r"\$P\^2\s*=\s*([0-9.]+)"),
                              ("k", r"\$k \\approx ([0-9.]+)\$")):
            scalars += [(kind, v) for v in re.findall(pattern, fig)]
        out[label] = {"vectors": vectors, "scalars": sorted(set(scalars))}
    return out


def check_transcription(tex_path):
    """Compare CAPTION_SETS and PLANAR_EXAMPLES with the .tex; raise on a difference."""
    with open(tex_path, encoding="utf-8") as f:
        tex = f.read()
    parsed = parse_tex_captions(tex)
    mine = {}
    for s in CAPTION_SETS:
        entry = mine.setdefault(s["figure"], {"vectors": [], "scalars": set()})
        entry["vectors"] += [(c, p, l) for c, p, l in s["ics"]]
        entry["scalars"] |= set(s["shared"].items())
        if s["zone"] is not None and not s["figure"].startswith("zone"):
            entry["scalars"].add(("zone", str(s["zone"])))
    pe = PLANAR_EXAMPLES
    mine[pe["figure"]] = {"vectors": [], "scalars": {("energy", pe["energy"])}
                          | {("p_squared", o[2]) for o in pe["orbits"]}
                          | {("k", o[3]) for o in pe["orbits"]}}
    problems = []
    for fig, m in mine.items():
        if fig not in parsed:
            problems.append(f"{fig}: no such figure label in the .tex")
            continue
        if m["vectors"] != parsed[fig]["vectors"]:
            problems.append(f"{fig}: ICs differ\n  mine   {m['vectors']}\n  parsed {parsed[fig]['vectors']}")
        if sorted(m["scalars"]) != parsed[fig]["scalars"]:
            problems.append(f"{fig}: scalars differ\n  mine   {sorted(m['scalars'])}\n"
                            f"  parsed {parsed[fig]['scalars']}")
    missed = [f for f, v in parsed.items() if v["vectors"] and f not in mine]
    problems += [f"{f}: caption has ICs but is not transcribed" for f in missed]
    if problems:
        raise SystemExit("caption transcription does not match the .tex:\n" + "\n".join(problems))
    with open(tex_path, "rb") as f:
        digest = hashlib.sha256(f.read()).hexdigest()
    return {"tex_path": tex_path, "tex_sha256": digest,
            "figures_checked": sorted(mine), "result": "transcription identical to the parsed .tex"}


def invariants(body, p, l):
    P = [mp.mpf(x) for x in p]
    L = [mp.mpf(x) for x in l]
    pp = mp.fsum(x * x for x in P)
    lp = mp.fsum(x * y for x, y in zip(L, P))
    e = (mp.fsum(x * x / m for x, m in zip(P, body["M"]))
         + mp.fsum(x * x / i for x, i in zip(L, body["I"]))) / 2
    return {"p_dot_p": pp, "l_dot_p": lp, "energy": e,
            "ratio_pp_over_e": pp / e, "ratio_pp_over_e_ms": pp / (e * body["M_s"])}


def planar_m(body, i, k, pp, e):
    """m = k^2 of a planar mode (DESIGN section 2): gamma = rho/M_k, rho = P.P/(2E)."""
    Mi, Mk = body["M"][AXES.index(i)], body["M"][AXES.index(k)]
    rho = pp / (2 * e)
    gam = rho / Mk
    m = gam / (1 - gam) * (Mk - Mi) / Mi
    return m


def last_unit(text):
    """One unit in the last printed digit of an IC component that looks computed,
    else 0.  The paper prints computed values to four decimal places (section
    2.1): a component with at least four decimals and at least three
    significant digits (5.8916, 2.9545, -0.3340) may be rounded; shorter ones
    (2, 5.2, 0.01) and small perturbations (0.0001, 0.0011) are taken as exact."""
    t = Decimal(text).as_tuple()
    if -t.exponent >= 4 and len(t.digits) >= 3:  # Decimal drops leading zeros from digits
        return mp.mpf(10) ** t.exponent
    return mp.mpf(0)


def ic_rounding_bound(body, p, l, q, fraction):
    """First-order bound on the change of invariant q when every IC component
    moves by `fraction` of its last_unit (each with its worst sign)."""
    base = invariants(body, p, l)[q]
    comps = list(p) + list(l)
    bound = mp.mpf(0)
    for n, text in enumerate(comps):
        d = fraction * last_unit(text)
        if d:
            shifted = [mp.mpf(x) for x in comps]
            worst = mp.mpf(0)
            for sgn in (1, -1):
                shifted[n] = mp.mpf(text) + sgn * d
                worst = max(worst, abs(invariants(body, shifted[:3], shifted[3:])[q] - base))
            bound += worst
    return bound


def truncates_to(value, printed):
    p = Decimal(printed)
    v = Decimal(mp.nstr(mp.mpf(value), 40, min_fixed=-50, max_fixed=50))
    return v.quantize(p, rounding=ROUND_DOWN) == p


def diagnose(body, p, l, q, printed, value):
    """Why a computed invariant does not round to the printed one, if it can be told."""
    if truncates_to(value, printed):
        return "printed value truncated, not rounded"
    slack = mp.mpf(10) ** Decimal(printed).as_tuple().exponent / 2
    miss = abs(value - mp.mpf(printed))
    if miss <= slack + ic_rounding_bound(body, p, l, q, mp.mpf("0.5")):
        return "within the rounding of the printed IC components"
    if miss <= slack + ic_rounding_bound(body, p, l, q, mp.mpf(1)):
        return "within the truncation of the printed IC components"
    return "not explained by rounding"


def energy_repairs(body, p, l, e_printed):
    """For each nonzero L component: the value (same sign) that alone gives the
    printed E.  L does not enter P.P, so the other invariants change only via L.P."""
    P = [mp.mpf(x) for x in p]
    L = [mp.mpf(x) for x in l]
    out = {}
    for n in range(3):
        if L[n] == 0:
            continue
        rest = 2 * mp.mpf(e_printed) - mp.fsum(x * x / m for x, m in zip(P, body["M"])) - mp.fsum(
            L[q] ** 2 / body["I"][q] for q in range(3) if q != n)
        if rest > 0:
            out["L_" + AXES[n]] = fl(mp.sign(L[n]) * mp.sqrt(rest * body["I"][n]))
    return out


def make_captions(tex_path):
    mp.dps = 30
    body = body_tensors()
    tex_check = check_transcription(tex_path) if tex_path and os.path.exists(tex_path) else {
        "result": f"not checked: {tex_path!r} not found"}
    names = {"p_dot_p": "P.P", "l_dot_p": "L.P", "energy": "E"}
    entries, seen = [], {}
    for s in CAPTION_SETS:
        for colour, p, l in s["ics"]:
            label = colour if "panel" not in s else f"({s['panel']}) {colour}"
            comp = invariants(body, p, l)
            printed = s["shared"]
            consistent, notes, diagnosis = {}, [], {}
            for q in ("p_dot_p", "l_dot_p", "energy"):
                consistent[q] = rounds_to(comp[q], printed[q])
                if not consistent[q]:
                    diagnosis[q] = diagnose(body, p, l, q, printed[q], comp[q])
                    notes.append(f"{names[q]}: printed {printed[q]}, computed "
                                 f"{mp.nstr(comp[q], 10)} ({diagnosis[q]})")
            ratio = None
            if "ratio" in printed:
                pr = printed["ratio"]
                pp_e = rounds_to(comp["ratio_pp_over_e"], pr)
                pp_ems = rounds_to(comp["ratio_pp_over_e_ms"], pr)
                from_printed = mp.mpf(printed["p_dot_p"]) / mp.mpf(printed["energy"])
                fp_e = rounds_to(from_printed, pr)
                consistent["ratio"] = pp_e
                if not pp_e:
                    diagnosis["ratio"] = ("printed ratio is printed P.P / printed E" if fp_e
                                          else "not explained by rounding")
                    notes.append(f"ratio: printed {pr}, computed P.P/E = "
                                 f"{mp.nstr(comp['ratio_pp_over_e'], 8)}"
                                 + (f" (printed P.P / printed E = {mp.nstr(from_printed, 8)} matches)"
                                    if fp_e else " (not explained by rounding)"))
                ratio = {
                    "matches_pp_over_e": pp_e,
                    "matches_pp_over_e_ms": pp_ems,
                    "printed_pp_over_printed_e": fl(from_printed),
                    "printed_pp_over_printed_e_matches": fp_e,
                    "printed_pp_over_printed_e_ms_matches": rounds_to(from_printed / body["M_s"], pr),
                    "reading": ("P.P/E" if pp_e else "P.P/(E M_s)" if pp_ems else
                                "P.P/E (from the printed P.P and E)" if fp_e else "neither"),
                }
            key = (tuple(p), tuple(l))
            same = [f"{f} {c}" for f, c in seen.get(key, []) if f != s["figure"]]
            seen.setdefault(key, []).append((s["figure"], label))
            if same and not all(consistent.values()):
                notes.append("this IC is printed also in " + ", ".join(same))
            entry = {
                "kind": "initial_condition",
                "figure": s["figure"], "label": label, "zone": s["zone"],
                "p": [float(x) for x in p], "l": [float(x) for x in l],
                "p_dot_p": float(printed["p_dot_p"]), "l_dot_p": float(printed["l_dot_p"]),
                "energy": float(printed["energy"]),
                "ratio": float(printed["ratio"]) if "ratio" in printed else None,
                "printed_text": {"p": p, "l": l, **printed},
                "computed": {q: fl(v) for q, v in comp.items()},
                "consistent": consistent,
                "mismatch_diagnosis": diagnosis,
                "ratio_reading": ratio,
                "same_ic_as": same,
                "note": "; ".join(notes),
            }
            if diagnosis.get("energy") == "not explained by rounding":
                entry["energy_repairs"] = energy_repairs(body, p, l, printed["energy"])
            entries.append(entry)
    # Figure planarsolutions: k of the T_b / F_bc examples (axes j=b, i=a, k=c).
    pe = PLANAR_EXAMPLES
    e = mp.mpf(pe["energy"])
    Ma, Mc = body["M"][0], body["M"][2]
    for colour, mode, p2, kprinted in pe["orbits"]:
        m = planar_m(body, "a", "c", mp.mpf(p2), e)
        kk = mp.sqrt(m)
        # The energy for which the printed P^2 would give the printed k:
        # m = g/(1-g) (Mc-Ma)/Ma  =>  g = q/(1+q), q = m Ma/(Mc-Ma); E = P^2/(2 g Mc).
        q = mp.mpf(kprinted) ** 2 * Ma / (Mc - Ma)
        e_needed = mp.mpf(p2) / (2 * q / (1 + q) * Mc)
        ok = rounds_to(kk, kprinted)
        kind = "tumbling" if m < 1 else "flutter"
        entries.append({
            "kind": "planar_modulus",
            "figure": pe["figure"], "label": colour, "zone": None, "mode": mode,
            "axes": {"j": "b", "i": "a", "k": "c"},
            "p_squared": float(p2), "energy": float(pe["energy"]), "k": float(kprinted),
            "printed_text": {"p_squared": p2, "energy": pe["energy"], "k": kprinted},
            "computed": {"rho": fl(mp.mpf(p2) / (2 * e)), "k": fl(kk), "m": fl(m),
                         "orbit_kind": kind,
                         "energy_for_printed_k": fl(e_needed)},
            "consistent": {"k": ok},
            "mismatch_diagnosis": {} if ok else {"k": "not explained by rounding"},
            "note": "" if ok else (
                f"k: printed ~{kprinted}, computed {mp.nstr(kk, 8)} from P^2={p2}, E={pe['energy']} "
                f"({kind}, rho=P^2/2E={mp.nstr(mp.mpf(p2) / (2 * e), 6)}, flutter needs rho > M_a); "
                f"the printed k would need E = {mp.nstr(e_needed, 6)} at this P^2"),
        })
    ics = [x for x in entries if x["kind"] == "initial_condition"]
    readings = {}
    for x in ics:
        if x["ratio_reading"]:
            readings[x["ratio_reading"]["reading"]] = readings.get(x["ratio_reading"]["reading"], 0) + 1
    summary = {
        "initial_conditions": len(ics),
        "all_consistent": sum(all(x["consistent"].values()) for x in ics),
        "mismatches": [f"{x['figure']} {x['label']}: {x['note']}" for x in entries if x["note"]],
        "mismatches_not_explained_by_rounding": [
            f"{x['figure']} {x['label']}: " + ", ".join(
                q for q, d in x["mismatch_diagnosis"].items() if d.startswith("not explained"))
            for x in entries if any(d.startswith("not explained")
                                    for d in x.get("mismatch_diagnosis", {}).values())],
        "ratio_readings": readings,
        "ratio_reading_of_printed_pp_and_e": {
            "P.P/E": sum(1 for x in ics if x["ratio_reading"]
                         and x["ratio_reading"]["printed_pp_over_printed_e_matches"]),
            "P.P/(E M_s)": sum(1 for x in ics if x["ratio_reading"]
                               and x["ratio_reading"]["printed_pp_over_printed_e_ms_matches"]),
        },
    }
    out = {
        "provenance": dict(provenance("captions.json"), mp_dps=30,
                           energy="E = (P.M^-1.P + L.I^-1.L)/2 with the body of body.json",
                           rounding="a computed value is consistent when it rounds (half up) to the "
                                    "printed value at the printed number of decimals",
                           transcription_check=tex_check),
        "summary": summary,
        "entries": entries,
    }
    write_json("captions.json", out)
    return out


# --------------------------------------------------------------------------
# Task 3: Floquet reference for the planar modes
# --------------------------------------------------------------------------
#
# Symbolic form of eq. (kirchcomp).  A coefficient is a dict {inverse mass: int}
# over the symbols iM_a..iI_c (1/M_a, ..., 1/I_c); a term (out, coef, u, v)
# contributes coef * u * v to d(out)/dt.

VARS = ("Pa", "Pb", "Pc", "La", "Lb", "Lc")
INVS = ("iMa", "iMb", "iMc", "iIa", "iIb", "iIc")

KIRCHCOMP = [
    ("Pa", {"iIc": 1}, "Pb", "Lc"), ("Pa", {"iIb": -1}, "Pc", "Lb"),
    ("Pb", {"iIa": 1}, "Pc", "La"), ("Pb", {"iIc": -1}, "Pa", "Lc"),
    ("Pc", {"iIb": 1}, "Pa", "Lb"), ("Pc", {"iIa": -1}, "Pb", "La"),
    ("La", {"iIc": 1, "iIb": -1}, "Lb", "Lc"), ("La", {"iMc": 1, "iMb": -1}, "Pb", "Pc"),
    ("Lb", {"iIa": 1, "iIc": -1}, "Lc", "La"), ("Lb", {"iMa": 1, "iMc": -1}, "Pc", "Pa"),
    ("Lc", {"iIb": 1, "iIa": -1}, "La", "Lb"), ("Lc", {"iMb": 1, "iMa": -1}, "Pa", "Pb"),
]

# Eq. (eq:outofplane) of the paper, as printed: the T_b / F_bc out-of-plane block,
# rows and columns (p_b, l_a, l_c).  An entry is a dict {(inverse mass, variable): int}.
PAPER_TB_OUT_OF_PLANE = [
    [{}, {("iIa", "Pc"): 1}, {("iIc", "Pa"): -1}],
    [{("iMb", "Pc"): 1, ("iMa", "Pc"): -1}, {}, {("iIb", "Lb"): 1, ("iIa", "Lb"): -1}],
    [{("iMa", "Pa"): 1, ("iMc", "Pa"): -1}, {("iIa", "Lb"): 1, ("iIc", "Lb"): -1}, {}],
]
# Eq. (eq:inplane), rows and columns (p_a, p_c, l_b); checked as well.
PAPER_TB_IN_PLANE = [
    [{}, {("iIb", "Lb"): -1}, {("iIb", "Pc"): -1}],
    [{("iIb", "Lb"): 1}, {}, {("iIb", "Pa"): 1}],
    [{("iMc", "Pc"): 1, ("iMb", "Pc"): -1}, {("iMc", "Pa"): 1, ("iMb", "Pa"): -1}, {}],
]

MODES = [  # DESIGN section 2: name, j, i, k, existence range of rho = r/2 as (low, high) mass names
    ("T_a", "a", "b", "c", None, "b"),
    ("F_ac", "a", "b", "c", "b", "c"),
    ("T_b", "b", "a", "c", None, "a"),
    ("F_bc", "b", "a", "c", "a", "c"),
    ("T_c", "c", "a", "b", None, "a"),
    ("F_cb", "c", "a", "b", "a", "b"),
]
FRACTIONS_OF_RANGE = ("0.2", "0.5", "0.8")
# The T_c examples of Figures tcflipreg and tcflipchao: the printed ratios, and
# the exact P.P/E of their printed P.P and E.
TC_EXTRA = [("2.6667", "printed ratio, Figure tcflipreg"),
            ("3.9231", "printed ratio, Figure tcflipchao"),
            ("4/1.5", "printed P.P/E of Figure tcflipreg (exact 8/3)"),
            ("10.2/2.6", "printed P.P/E of Figure tcflipchao (exact 51/13)")]

# Two resolutions of the Taylor integrator: working digits, series order, and
# step as a fraction of the distance of the nearest complex singularity of the
# base orbit (K'/eta for tumbling, K'(1/m)/(sqrt(m) eta) for flutter).
LEVELS = [
    {"name": "coarse", "dps": 30, "order": 32, "step_fraction": "0.1"},
    {"name": "fine", "dps": 45, "order": 46, "step_fraction": "0.08"},
]


def jacobian_symbolic():
    """d(kirchcomp)/d(state) by the product rule: J[out][var] = {(inv, var'): int}."""
    J = {o: {m: {} for m in VARS} for o in VARS}
    for out, coef, u, v in KIRCHCOMP:
        for wrt, other in ((u, v), (v, u)):
            entry = J[out][wrt]
            for inv, n in coef.items():
                entry[(inv, other)] = entry.get((inv, other), 0) + n
    for o in VARS:
        for m in VARS:
            J[o][m] = {key: n for key, n in J[o][m].items() if n}
    return J


def eval_coef(coef, inv):
    return sum(n * inv[s] for s, n in coef.items())


def eval_entry(entry, inv, x):
    return sum(n * inv[s] * x[v] for (s, v), n in entry.items())


def rhs_terms(inv, x):
    f = {v: 0 for v in VARS}
    for out, coef, u, v in KIRCHCOMP:
        f[out] += eval_coef(coef, inv) * x[u] * x[v]
    return f


def rhs_vector_form(M, I, x):
    """Eq. (kirch) with S = 0: dP/dt = P x Omega, dL/dt = L x Omega + P x U."""
    P = [x["Pa"], x["Pb"], x["Pc"]]
    L = [x["La"], x["Lb"], x["Lc"]]
    U = [p / m for p, m in zip(P, M)]
    W = [q / i for q, i in zip(L, I)]
    cross = lambda u, v: [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
    dP = cross(P, W)
    dL = [s + t for s, t in zip(cross(L, W), cross(P, U))]
    return dict(zip(VARS, dP + dL))


def fmt_entry(entry):
    """Human-readable form of a symbolic entry, grouped by state variable."""
    if not entry:
        return "0"
    byvar = {}
    for (s, v), n in entry.items():
        byvar.setdefault(v, []).append((s, n))
    parts = []
    for v in VARS:
        if v not in byvar:
            continue
        terms = sorted(byvar[v], key=lambda t: INVS.index(t[0]))
        coef = " ".join(f"{'+' if n > 0 else '-'}{'' if abs(n) == 1 else abs(n)}1/{s[1:]}"
                        for s, n in terms)
        parts.append(f"({coef}) {v[0]}_{v[1]}0")
    return " + ".join(parts)


def check_jacobian(J, body):
    """Exact checks of the derivation, and the comparison with the paper's matrices."""
    rng = random.Random(20240517)
    rand = lambda: Fraction(rng.randint(-999, 999), rng.randint(1, 97))
    # 1. kirchcomp as transcribed equals the vector form, exactly, at random rational points.
    # 2. J(x) e_m equals the central difference (f(x+e_m) - f(x-e_m))/2, exact for a quadratic f.
    for _ in range(20):
        M = [Fraction(rng.randint(1, 999), rng.randint(1, 97)) for _ in range(3)]
        I = [Fraction(rng.randint(1, 999), rng.randint(1, 97)) for _ in range(3)]
        inv = dict(zip(INVS, [1 / v for v in M + I]))
        x = {v: rand() for v in VARS}
        assert rhs_terms(inv, x) == rhs_vector_form(M, I, x), "kirchcomp != vector form"
        for m in VARS:
            xp = dict(x, **{m: x[m] + 1})
            xm = dict(x, **{m: x[m] - 1})
            fp, fm = rhs_terms(inv, xp), rhs_terms(inv, xm)
            for o in VARS:
                assert (fp[o] - fm[o]) / 2 == eval_entry(J[o][m], inv, x), f"J[{o}][{m}] wrong"
    # 3. On a planar base state the out-of-plane block decouples from the in-plane one.
    decoupling = {}
    for name, j, i, k, _, _ in MODES:
        inplane = ("P" + i, "P" + k, "L" + j)
        outplane = ("P" + j, "L" + i, "L" + k)
        on_base = lambda e: {key: n for key, n in e.items() if key[1] in inplane}
        decoupling[name] = all(not on_base(J[o][m]) for o in outplane for m in inplane) and all(
            not on_base(J[o][m]) for o in inplane for m in outplane)
    # 4. The paper's printed T_b blocks, symbolically (entries are linear in the
    #    inverse masses and in the base state, so exact dict equality is a proof).
    def compare(paper, rows, cols):
        out = []
        for r, row in zip(rows, paper):
            for c, printed in zip(cols, row):
                derived = {key: n for key, n in J[r][c].items() if key[1] in ("Pa", "Pc", "Lb")}
                out.append({"row": "d" + r[0].lower() + "_" + r[1] + "/dt",
                            "column": c[0].lower() + "_" + c[1],
                            "derived": fmt_entry(derived), "paper": fmt_entry(printed),
                            "agree": derived == printed})
        return out
    out_cmp = compare(PAPER_TB_OUT_OF_PLANE, ("Pb", "La", "Lc"), ("Pb", "La", "Lc"))
    in_cmp = compare(PAPER_TB_IN_PLANE, ("Pa", "Pc", "Lb"), ("Pa", "Pc", "Lb"))
    # 5. The same, numerically, with the body of body.json at a random planar state.
    inv = dict(zip(INVS, [1 / v for v in body["M"] + body["I"]]))
    x = {v: mp.mpf(0) for v in VARS}
    x.update(Pa=mp.mpf("0.3718"), Pc=mp.mpf("-1.2093"), Lb=mp.mpf("0.8447"))
    numeric = {
        "state": {"P_a0": 0.3718, "P_c0": -1.2093, "L_b0": 0.8447},
        "derived": [[fl(eval_entry(J[r][c], inv, x)) for c in ("Pb", "La", "Lc")] for r in ("Pb", "La", "Lc")],
        "paper": [[fl(eval_entry(e, inv, x)) for e in row] for row in PAPER_TB_OUT_OF_PLANE],
    }
    return {
        "kirchcomp_equals_vector_form": True,
        "jacobian_equals_exact_central_differences": True,
        "exact_checks": "20 random rational states and tensors, Fraction arithmetic",
        "out_of_plane_block_decouples": decoupling,
        "paper_tb_out_of_plane": {
            "equation": "eq:outofplane", "rows_and_columns": ["p_b", "l_a", "l_c"],
            "all_agree": all(e["agree"] for e in out_cmp),
            "disagreeing": [f"{e['row']} wrt {e['column']}" for e in out_cmp if not e["agree"]],
            "entries": out_cmp, "numeric_example": numeric,
        },
        "paper_tb_in_plane": {
            "equation": "eq:inplane", "rows_and_columns": ["p_a", "p_c", "l_b"],
            "all_agree": all(e["agree"] for e in in_cmp),
            "disagreeing": [f"{e['row']} wrt {e['column']}" for e in in_cmp if not e["agree"]],
            "entries": in_cmp,
        },
    }


def block_matrices(J_entry, inv, base, block):
    """A(t) = sum_m x_m(t) A_m over the base variables m: the constant A_m."""
    return {m: [[sum(n * inv[s] for (s, v), n in J_entry(r, c).items() if v == m) for c in block]
                for r in block] for m in base}


def conv(u, w, n):
    """n-th Taylor coefficient of the product of two series."""
    return mp.fdot(u[: n + 1], w[n::-1])


def taylor_monodromy(base_terms, base, y0, A, tau, nsteps, order):
    """Integrate the planar orbit and the 3x3 variational system over [0, tau].

    base_terms: [(out, c, u, v)]: d(out)/dt += c u v on the base variables;
    A: {m: 3x3}: the out-of-plane matrix is sum_m y_m(t) A[m].
    Fixed step h = tau/nsteps, Taylor series of degree `order` per step.
    """
    h = tau / nsteps
    y = dict(y0)
    D = [[mp.mpf(int(r == c)) for c in range(3)] for r in range(3)]
    nz = [(r, s, m, A[m][r][s]) for r in range(3) for s in range(3) for m in base if A[m][r][s]]
    for _ in range(nsteps):
        Y = {v: [y[v]] for v in base}
        S = [[[D[r][c]] for c in range(3)] for r in range(3)]
        for n in range(order):
            new = {v: mp.mpf(0) for v in base}
            for out, coef, u, v in base_terms:
                new[out] += coef * conv(Y[u], Y[v], n)
            newS = [[mp.fsum(a * conv(Y[m], S[s][c], n) for (r2, s, m, a) in nz if r2 == r)
                     for c in range(3)] for r in range(3)]
            for v in base:
                Y[v].append(new[v] / (n + 1))
            for r in range(3):
                for c in range(3):
                    S[r][c].append(newS[r][c] / (n + 1))
        horner = lambda cs: mp.fsum(cf * h**q for q, cf in enumerate(cs))
        y = {v: horner(Y[v]) for v in base}
        D = [[horner(S[r][c]) for c in range(3)] for r in range(3)]
    return y, D


def floquet_point(mode, r_value, level, J, paper_matrix=False):
    name, j, i, k, _, _ = mode
    mp.dps = level["dps"]
    body = body_tensors()
    inv = dict(zip(INVS, [1 / v for v in body["M"] + body["I"]]))
    E = mp.mpf(1)
    r = r_value()
    pp = r * E
    Mi, Mk = body["M"][AXES.index(i)], body["M"][AXES.index(k)]
    Ij = body["I"][AXES.index(j)]
    rho = pp / (2 * E)
    gam = rho / Mk
    eta = mp.sqrt(2 * E * (1 - gam) / Ij)
    m = gam / (1 - gam) * (Mk - Mi) / Mi
    if m < 1:
        tau = 4 * mp.ellipk(m) / eta
        radius = mp.ellipk(1 - m) / eta
    else:
        tau = 4 * mp.ellipk(1 / m) / (mp.sqrt(m) * eta)
        radius = mp.ellipk(1 - 1 / m) / (mp.sqrt(m) * eta)
    base = ("P" + i, "P" + k, "L" + j)
    block = ("P" + j, "L" + i, "L" + k)
    y0 = {base[0]: mp.mpf(0), base[1]: mp.sqrt(pp), base[2]: mp.sqrt(Ij * (2 * E - pp / Mk))}
    base_terms = [(o, eval_coef(c, inv), u, v) for o, c, u, v in KIRCHCOMP
                  if o in base and u in base and v in base]
    if paper_matrix:
        assert name in ("T_b", "F_bc")
        entry = lambda rr, cc: PAPER_TB_OUT_OF_PLANE[block.index(rr)][block.index(cc)]
    else:
        entry = lambda rr, cc: J[rr][cc]
    A = block_matrices(entry, inv, base, block)
    nsteps = max(8, int(mp.ceil(tau / (mp.mpf(level["step_fraction"]) * radius))))
    y, C = taylor_monodromy(base_terms, base, y0, A, tau, nsteps, level["order"])
    closure = mp.sqrt(mp.fsum((y[v] - y0[v]) ** 2 for v in base))
    energy = lambda s: (s[base[0]] ** 2 / Mi + s[base[1]] ** 2 / Mk + s[base[2]] ** 2 / Ij) / 2
    pp_of = lambda s: s[base[0]] ** 2 + s[base[1]] ** 2
    # delta(L.P) = L_j p_j + P_i l_i + P_k l_k is a linear first integral: w^T C = w^T.
    w = [y0[base[2]], y0[base[0]], y0[base[1]]]
    fi_res = max(abs(mp.fsum(w[r2] * C[r2][c] for r2 in range(3)) - w[c]) for c in range(3))
    Cm = mp.matrix(C)
    tr = Cm[0, 0] + Cm[1, 1] + Cm[2, 2]
    det = mp.det(Cm)
    tr2 = sum(Cm[a, b] * Cm[b, a] for a in range(3) for b in range(3))
    roots = mp.polyroots([1, -tr, (tr**2 - tr2) / 2, -det], maxsteps=200, extraprec=2 * mp.prec)
    # Largest modulus first; moduli equal in binary64 (the unit circle) by real, then imaginary part.
    roots = sorted(roots, key=lambda z: (-float(abs(z)), -float(mp.re(z)), -float(mp.im(z))))
    t = (tr - 1) / 2
    if abs(t) > 1:
        ell = t + mp.sign(t) * mp.sqrt(t * t - 1)
        mu = mp.log(abs(ell))
    else:
        mu = mp.mpf(0)
    return {
        "mode": name, "j": j, "i": i, "k": k, "r": r, "rho": rho, "E": E, "gamma": gam,
        "eta": eta, "m": m, "k_modulus": mp.sqrt(m), "period": tau, "nsteps": nsteps,
        "C": C, "trace": tr, "det": det, "tr_c2": tr2, "multipliers": roots, "mu": mu,
        "lambda": mu / tau, "closure": closure,
        "energy_drift": abs(energy(y) - E), "pp_drift": abs(pp_of(y) - pp),
        "first_integral_residual": fi_res, "one_multiplier_residual": min(abs(z - 1) for z in roots),
    }


def crosscheck_odefun(mode, r, trace_taylor, J, dps=20):
    """A second method: mpmath.odefun (its own adaptive Taylor integrator) on the
    full 6D eq. kirchcomp with the 3x3 block taken from the full Jacobian, and
    the base orbit at t = period/3 against the paper's Jacobi-function solution
    (eq. solb and the substitutions after it: P_i = s P sn, P_k = P cn,
    L_j = I_j eta dn with s = -1 for rotation about b, +1 about a and c)."""
    name, j, i, k, _, _ = mode
    mp.dps = dps
    body = body_tensors()
    inv = dict(zip(INVS, [1 / v for v in body["M"] + body["I"]]))
    Mi, Mk = body["M"][AXES.index(i)], body["M"][AXES.index(k)]
    Ij = body["I"][AXES.index(j)]
    E, pp = mp.mpf(1), mp.mpf(r)
    gam = pp / 2 / Mk
    eta = mp.sqrt(2 * E * (1 - gam) / Ij)
    m = gam / (1 - gam) * (Mk - Mi) / Mi
    if m < 1:
        tau = 4 * mp.ellipk(m) / eta
        jac = lambda u: [mp.ellipfun(f, u, m) for f in ("sn", "cn", "dn")]
    else:
        tau = 4 * mp.ellipk(1 / m) / (mp.sqrt(m) * eta)
        q = mp.sqrt(m)  # sn(u,k) = sn(ku,1/k)/k, cn(u,k) = dn(ku,1/k), dn(u,k) = cn(ku,1/k)
        jac = lambda u: [mp.ellipfun("sn", q * u, 1 / m) / q, mp.ellipfun("dn", q * u, 1 / m),
                         mp.ellipfun("cn", q * u, 1 / m)]
    block = ("P" + j, "L" + i, "L" + k)
    x0 = {v: mp.mpf(0) for v in VARS}
    x0["P" + k] = mp.sqrt(pp)
    x0["L" + j] = mp.sqrt(Ij * (2 * E - pp / Mk))

    def rhs(t, z):
        x = dict(zip(VARS, z[:6]))
        f = rhs_terms(inv, x)
        out = [f[v] for v in VARS]
        for c in range(3):
            col = dict(zip(block, z[6 + 3 * c: 9 + 3 * c]))
            out += [mp.fsum(eval_entry(J[rr][ss], inv, x) * col[ss] for ss in block) for rr in block]
        return out

    sol = mp.odefun(rhs, 0, [x0[v] for v in VARS] + [1, 0, 0, 0, 1, 0, 0, 0, 1])
    zt = sol(tau / 3)
    sn, cn, dn = jac(eta * tau / 3)
    sign = -1 if j == "b" else 1
    want = {"P" + i: sign * mp.sqrt(pp) * sn, "P" + k: mp.sqrt(pp) * cn, "L" + j: Ij * eta * dn}
    base_err = max(abs(zt[VARS.index(v)] - w) for v, w in want.items())
    out_of_plane = max(abs(zt[VARS.index(v)]) for v in block)
    z = sol(tau)
    trace = mp.fsum(z[6 + 4 * n] for n in range(3))
    return {
        "mode": name, "r": fl(pp), "dps": dps,
        "trace_taylor": fl(trace_taylor), "trace_odefun": fl(trace),
        "agree_digits": round(digits_agree(trace, trace_taylor, max(1, abs(trace))), 2),
        "base_vs_jacobi_functions_at_period_over_3": fl(base_err),
        "out_of_plane_base_components_at_period_over_3": fl(out_of_plane),
    }


def digits_agree(x, y, scale):
    d = abs(x - y)
    if d == 0:
        return float(mp.dps)
    return fl(-mp.log10(d / scale))


def make_floquet():
    t0 = time.perf_counter()
    mp.dps = 30
    J = jacobian_symbolic()
    jac_check = check_jacobian(J, body_tensors())
    points = []
    for mode in MODES:
        name, j, i, k, lo, hi = mode
        specs = []
        for frac in FRACTIONS_OF_RANGE:
            def r_value(lo=lo, hi=hi, frac=frac):
                bt = body_tensors()
                low = 0 if lo is None else 2 * bt["M"][AXES.index(lo)]
                high = 2 * bt["M"][AXES.index(hi)]
                return low + mp.mpf(frac) * (high - low)
            specs.append((r_value, f"{frac} of the existence range of r", False))
        if name == "T_c":
            for expr, why in TC_EXTRA:
                num, _, den = expr.partition("/")
                specs.append((lambda num=num, den=den: mp.mpf(num) / mp.mpf(den or 1), why, False))
        if name in ("T_b", "F_bc"):
            specs += [(f, w + "; paper's printed eq:outofplane instead of the Jacobian", True)
                      for f, w, _ in specs[:3]]
        for r_value, why, paper in specs:
            res = [floquet_point(mode, r_value, lev, J, paper_matrix=paper) for lev in LEVELS]
            coarse, fine = res
            mp.dps = LEVELS[1]["dps"]
            scale = max(abs(v) for row in fine["C"] for v in row)
            agree_c = min(digits_agree(a, b, scale) for ra, rb in zip(coarse["C"], fine["C"])
                          for a, b in zip(ra, rb))
            agree_tr = digits_agree(coarse["trace"], fine["trace"], max(1, abs(fine["trace"])))
            f = fine
            stable = bool(-1 <= f["trace"] <= 3)
            points.append({
                "mode": f["mode"], "matrix": "paper_eq_outofplane" if paper else "jacobian",
                "axes": {"j": j, "i": i, "k": k}, "why": why,
                "r": fl(f["r"]), "r_over_m_s": fl(f["r"] / body_tensors()["M_s"]),
                "rho": fl(f["rho"]), "E": fl(f["E"]), "gamma": fl(f["gamma"]), "eta": fl(f["eta"]),
                "m": fl(f["m"]), "k": fl(f["k_modulus"]),
                "orbit": "tumbling" if f["m"] < 1 else "flutter",
                "period": fl(f["period"]),
                "trace": fl(f["trace"]), "det": fl(f["det"]),
                "C": [[fl(v) for v in row] for row in f["C"]],
                "multipliers": [[fl(mp.re(z)), fl(mp.im(z))] for z in f["multipliers"]],
                "mu": fl(f["mu"]), "lambda": fl(f["lambda"]), "stable": stable,
                "strings": {
                    "r": st(f["r"]), "m": st(f["m"]), "period": st(f["period"]),
                    "trace": st(f["trace"]), "det": st(f["det"]), "mu": st(f["mu"]),
                    "C": [[st(v) for v in row] for row in f["C"]],
                },
                "converged_digits": {"C_max_abs_rel": round(agree_c, 2), "trace": round(agree_tr, 2)},
                "residuals": {
                    "closure_error": fl(f["closure"]),
                    "closure_error_coarse": fl(coarse["closure"]),
                    "energy_drift": fl(f["energy_drift"]), "pp_drift": fl(f["pp_drift"]),
                    "det_minus_1": fl(f["det"] - 1),
                    "first_integral_w_C_minus_w": fl(f["first_integral_residual"]),
                    "nearest_multiplier_minus_1": fl(f["one_multiplier_residual"]),
                },
                "steps": {"coarse": coarse["nsteps"], "fine": fine["nsteps"]},
            })
            print(f"{f['mode']:5s} {'paper' if paper else 'jac  '} r={mp.nstr(f['r'], 8):>10s} "
                  f"m={mp.nstr(f['m'], 6):>9s} tau={mp.nstr(f['period'], 8):>11s} "
                  f"trC={mp.nstr(f['trace'], 12):>18s} digits={agree_c:.1f} "
                  f"closure={mp.nstr(f['closure'], 2)}  [{time.perf_counter() - t0:.0f} s]",
                  file=sys.stderr)
    crosscheck = []
    for mode in MODES:
        mid = next(p for p in points if p["mode"] == mode[0] and p["matrix"] == "jacobian"
                   and p["why"].startswith("0.5 "))
        mp.dps = LEVELS[1]["dps"]
        r_mid, tr_mid = mp.mpf(mid["strings"]["r"]), mp.mpf(mid["strings"]["trace"])
        crosscheck.append(crosscheck_odefun(mode, r_mid, tr_mid, J))
        print(f"odefun {mode[0]:5s} digits={crosscheck[-1]['agree_digits']}  "
              f"[{time.perf_counter() - t0:.0f} s]", file=sys.stderr)
    mp.dps = 30
    out = {
        "provenance": dict(provenance("floquet_reference.json"),
                           method="fixed-step Taylor series of the planar orbit and the 3x3 "
                                  "out-of-plane variational system, coefficients by Cauchy products "
                                  "(both are quadratic ODEs); two resolutions, the fine one reported",
                           levels=LEVELS),
        "conventions": {
            "equations": "paper eq. kirchcomp (component form), S = 0, diagonal M and I from body.json",
            "E": 1, "r": "P.P/E", "rho": "r/2", "gamma": "rho/M_k", "eta": "sqrt(2E(1-gamma)/I_j)",
            "m": "k^2 = gamma/(1-gamma) (M_k-M_i)/M_i",
            "period": "4K(m)/eta for m<1; 4K(1/m)/(sqrt(m) eta) for m>1 (K with parameter m)",
            "base_start": "P = sqrt(P.P) e_k, L = sqrt(I_j (2E - P.P/M_k)) e_j, other components 0",
            "perturbation_order": "(p_j, l_i, l_k): rows and columns of C",
            "C": "fundamental matrix at t = period from the identity at t = 0 (columns: images of the unit perturbations)",
            "multipliers": "roots of l^3 - Tr C l^2 + (Tr^2 C - Tr C^2)/2 l - det C, as [re, im], largest modulus first",
            "mu": "ln|l| of the largest multiplier, from l = t + sign(t) sqrt(t^2-1), t = (Tr C - 1)/2; 0 if |t| <= 1",
            "lambda": "mu / period",
            "stable": "-1 <= Tr C <= 3",
            "converged_digits": "-log10 of the coarse-fine difference relative to max|C| (or max(1,|Tr C|))",
            "matrix": "jacobian: the block derived from eq. kirchcomp; paper_eq_outofplane: the paper's "
                      "printed T_b block (diagnostic only)",
        },
        "jacobian_check": jac_check,
        "crosscheck_odefun": crosscheck,
        "summary": [[p["mode"], p["matrix"], p["r"], p["trace"], "stable" if p["stable"] else "unstable"]
                    for p in points],
        "points": points,
    }
    write_json("floquet_reference.json", out)
    print(f"floquet: {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("what", choices=("all", "body", "captions", "floquet"))
    ap.add_argument("--tex", default=DEFAULT_TEX, help="paper source for the transcription check")
    args = ap.parse_args()
    t0 = time.perf_counter()
    if args.what in ("all", "body"):
        make_body()
    if args.what in ("all", "captions"):
        make_captions(args.tex)
    if args.what in ("all", "floquet"):
        make_floquet()
    print(f"total: {time.perf_counter() - t0:.1f} s", file=sys.stderr)


if __name__ == "__main__":
    main()
