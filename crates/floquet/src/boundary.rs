//! Stability boundaries of planar modes: where `Tr C` crosses 3 (real pair leaves the
//! unit circle through +1) or −1 (through −1), located by Brent's method on `r`, and the
//! closed-form limits (existence `2M_k`, tumble/flutter transition `2M_i`).

use crate::{FloquetError, FloquetOptions, evaluate};
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;

/// A located crossing of `Tr C = level`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// `r` of the crossing.
    pub ratio: f64,
    /// The trace level, 3 or −1.
    pub level: f64,
    /// Final bracket width in `r`.
    pub bracket: f64,
    /// Function evaluations used.
    pub evaluations: u32,
}

/// `Tr C − level` at `r` (energy 1: `Tr C` is scale invariant, DESIGN.md §1).
pub fn trace_minus(
    body: &Body,
    mode: Mode,
    ratio: f64,
    level: f64,
    opts: &FloquetOptions,
) -> Result<f64, FloquetError> {
    let res = evaluate(body, mode, ratio, 1.0, opts)?;
    // beyond the f64 range the sign is what matters
    Ok(if res.log_scale > 0.0 {
        res.monodromy
            .iter()
            .enumerate()
            .map(|(n, r)| r[n])
            .sum::<f64>()
            .signum()
            * f64::MAX
    } else {
        res.trace - level
    })
}

/// Finds the crossing of `Tr C = level` in `[lo, hi]` by Brent's method to `r_tol`
/// (absolute, in `r`). The bracket must have a sign change.
pub fn find_crossing(
    body: &Body,
    mode: Mode,
    level: f64,
    lo: f64,
    hi: f64,
    r_tol: f64,
    opts: &FloquetOptions,
) -> Result<Crossing, FloquetError> {
    let f = |r: f64| trace_minus(body, mode, r, level, opts);
    let (mut a, mut b) = (lo, hi);
    let (mut fa, mut fb) = (f(a)?, f(b)?);
    let mut evals = 2u32;
    if fa == 0.0 {
        return Ok(Crossing {
            ratio: a,
            level,
            bracket: 0.0,
            evaluations: evals,
        });
    }
    if fb == 0.0 {
        return Ok(Crossing {
            ratio: b,
            level,
            bracket: 0.0,
            evaluations: evals,
        });
    }
    if fa.signum() == fb.signum() {
        return Err(FloquetError::NoBracket {
            level,
            lo,
            hi,
            f_lo: fa,
            f_hi: fb,
        });
    }
    // Brent (1973), ch. 4, in the form of Press et al. §9.3 (zbrent)
    let (mut c, mut fc) = (b, fb);
    let (mut d, mut e) = (b - a, b - a);
    for _ in 0..200 {
        if fb.signum() == fc.signum() {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * r_tol;
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol1 || fb == 0.0 {
            return Ok(Crossing {
                ratio: b,
                level,
                bracket: if fb == 0.0 { 0.0 } else { (c - b).abs() },
                evaluations: evals,
            });
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * xm * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            }
            p = p.abs();
            let min1 = 3.0 * xm * q - (tol1 * q).abs();
            let min2 = (e * q).abs();
            if 2.0 * p < min1.min(min2) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol1 { d } else { tol1.copysign(xm) };
        fb = f(b)?;
        evals += 1;
    }
    Ok(Crossing {
        ratio: b,
        level,
        bracket: (c - b).abs(),
        evaluations: evals,
    })
}
