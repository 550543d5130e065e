//! Brackets of stability changes from a mode's sorted samples, including windows that
//! open and close between two samples (found at local extrema of `Tr C` near a level).

use super::Sample;
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_floquet::FloquetOptions;
use kirchhoff_floquet::boundary::trace_minus;

/// `Tr C − level` of a row (±inf for an overflowed trace, whose sign is still right).
fn excess(row: &Sample, level: f64) -> f64 {
    row.trace.map_or(f64::NAN, |t| t - level)
}

/// The extreme of `Tr C` in `[a, b]` (the maximum if `maximize`) by Brent's method
/// (parabolic interpolation safeguarded by golden sections; Brent, *Algorithms for
/// Minimization without Derivatives*, 1973, ch. 5, `localmin`), located to `1e-7` of the
/// bracket's width: near a separatrix the samples, and so the brackets, are log-spaced in
/// the distance to the end, and the width is the scale on which `Tr C` varies there. The
/// search stops as soon as `Tr C` passes `target` (above it if `maximize`, below
/// otherwise): that point already splits the bracket into two sign changes.
fn extreme(
    body: &Body,
    mode: Mode,
    (a, b): (f64, f64),
    maximize: bool,
    target: f64,
    opts: &FloquetOptions,
) -> Option<(f64, f64)> {
    // minimise g = ∓Tr C
    let sign = if maximize { -1.0 } else { 1.0 };
    let g = |r: f64| trace_minus(body, mode, r, 0.0, opts).ok().map(|t| sign * t);
    let passed = |gx: f64| gx < sign * target;
    let golden = 0.5 * (3.0 - 5f64.sqrt());
    let tol = 1e-7 * (b - a).abs() + f64::EPSILON * b.abs();
    let (mut a, mut b) = (a.min(b), a.max(b));
    let mut x = a + golden * (b - a);
    let (mut w, mut v) = (x, x);
    let mut fx = g(x)?;
    let (mut fw, mut fv) = (fx, fx);
    let (mut d, mut e) = (0.0f64, 0.0f64);
    for _ in 0..200 {
        if passed(fx) {
            break;
        }
        let m = 0.5 * (a + b);
        let t2 = 2.0 * tol;
        if (x - m).abs() <= t2 - 0.5 * (b - a) {
            break;
        }
        let mut parabolic = false;
        if e.abs() > tol {
            let r = (x - w) * (fx - fv);
            let q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            let mut q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            } else {
                q = -q;
            }
            let r = e;
            e = d;
            if p.abs() < (0.5 * q * r).abs() && p > q * (a - x) && p < q * (b - x) {
                d = p / q;
                let u = x + d;
                if u - a < t2 || b - u < t2 {
                    d = if x < m { tol } else { -tol };
                }
                parabolic = true;
            }
        }
        if !parabolic {
            e = if x < m { b - x } else { a - x };
            d = golden * e;
        }
        let u = x + if d.abs() >= tol { d } else { tol.copysign(d) };
        let fu = g(u)?;
        if fu <= fx {
            if u < x {
                b = x;
            } else {
                a = x;
            }
            (v, fv, w, fw, x, fx) = (w, fw, x, fx, u, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                (v, fv, w, fw) = (w, fw, u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    Some((x, sign * fx))
}

/// Brackets `(lo, hi, level)` of stability changes of one mode from its sorted samples,
/// including windows that open and close between two samples (found at local extrema of
/// `Tr C` close to a level).
pub(super) fn brackets(
    body: &Body,
    mode: Mode,
    rows: &[&Sample],
    opts: &FloquetOptions,
) -> Vec<(f64, f64, f64)> {
    let mut out = vec![];
    // samples within their trace uncertainty of a level carry no sign: bracket between
    // the nearest samples on either side that do
    for level in [3.0, -1.0] {
        let signed: Vec<(f64, f64)> = rows
            .iter()
            .map(|r| (r.ratio, excess(r, level), r.trace_tol.unwrap_or(0.0)))
            .filter(|&(_, x, tol)| !x.is_nan() && x.abs() > tol)
            .map(|(r, x, _)| (r, x))
            .collect();
        for w in signed.windows(2) {
            if w[0].1.signum() != w[1].1.signum() {
                out.push((w[0].0, w[1].0, level));
            }
        }
    }
    // local extrema near a level: the trace may cross and come back between samples
    for w in rows.windows(3) {
        let noise = w
            .iter()
            .map(|r| r.trace_tol.unwrap_or(0.0))
            .fold(1e3 * opts.rtol, f64::max);
        let t: Vec<f64> = w.iter().map(|r| r.trace.unwrap_or(f64::NAN)).collect();
        if t.iter().any(|x| !x.is_finite()) {
            continue;
        }
        let (a, b) = (w[0].ratio, w[2].ratio);
        // (a sample within the noise of the level is marginal: nothing to search)
        if t[1] >= t[0]
            && t[1] >= t[2]
            && t[1] < 3.0 - noise
            && t[1] > 3.0 - 0.5
            && let Some((x, fx)) = extreme(body, mode, (a, b), true, 3.0 + noise, opts)
            // a touch within the integration noise is a tangency, not a window
            && fx > 3.0 + noise
        {
            out.push((a, x, 3.0));
            out.push((x, b, 3.0));
        }
        if t[1] <= t[0]
            && t[1] <= t[2]
            && t[1] > -1.0 + noise
            && t[1] < -1.0 + 0.5
            && let Some((x, fx)) = extreme(body, mode, (a, b), false, -1.0 - noise, opts)
            && fx < -1.0 - noise
        {
            out.push((a, x, -1.0));
            out.push((x, b, -1.0));
        }
        // and the mirror images: a brief return to stability inside an unstable stretch
        if t[1] <= t[0]
            && t[1] <= t[2]
            && t[1] > 3.0 + noise
            && t[1] < 3.0 + 0.5
            && let Some((x, fx)) = extreme(body, mode, (a, b), false, 3.0 - noise, opts)
            && fx < 3.0 - noise
        {
            out.push((a, x, 3.0));
            out.push((x, b, 3.0));
        }
        if t[1] >= t[0]
            && t[1] >= t[2]
            && t[1] < -1.0 - noise
            && t[1] > -1.0 - 0.5
            && let Some((x, fx)) = extreme(body, mode, (a, b), true, -1.0 + noise, opts)
            && fx > -1.0 + noise
        {
            out.push((a, x, -1.0));
            out.push((x, b, -1.0));
        }
    }
    out.sort_by(|p, q| p.0.total_cmp(&q.0));
    out.dedup();
    out
}
