//! Brackets of stability changes from a mode's sorted samples, including windows that
//! open and close between two samples (found at local extrema of `Tr C` near a level).

use crate::evaluate::Row;
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_floquet::FloquetOptions;
use kirchhoff_floquet::boundary::trace_minus;

/// `Tr C − level` of a row (±inf for an overflowed trace, whose sign is still right).
fn excess(row: &Row, level: f64) -> f64 {
    row.trace.map_or(f64::NAN, |t| t - level)
}

/// Golden-section search for the extreme of `Tr C` in `[a, b]` (max if `maximize`).
fn extreme(
    body: &Body,
    mode: Mode,
    a: f64,
    b: f64,
    maximize: bool,
    opts: &FloquetOptions,
) -> Option<(f64, f64)> {
    let f = |r: f64| {
        trace_minus(body, mode, r, 0.0, opts)
            .ok()
            .map(|t| if maximize { -t } else { t })
    };
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (a, b);
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c)?, f(d)?);
    for _ in 0..60 {
        if (b - a).abs() <= 1e-12 * b.abs().max(1.0) {
            break;
        }
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c)?;
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d)?;
        }
    }
    let (x, fx) = if fc < fd { (c, fc) } else { (d, fd) };
    Some((x, if maximize { -fx } else { fx }))
}

/// Brackets `(lo, hi, level)` of stability changes of one mode from its sorted samples,
/// including windows that open and close between two samples (found at local extrema of
/// `Tr C` close to a level).
pub(super) fn brackets(
    body: &Body,
    mode: Mode,
    rows: &[&Row],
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
            && let Some((x, fx)) = extreme(body, mode, a, b, true, opts)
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
            && let Some((x, fx)) = extreme(body, mode, a, b, false, opts)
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
            && let Some((x, fx)) = extreme(body, mode, a, b, false, opts)
            && fx < 3.0 - noise
        {
            out.push((a, x, 3.0));
            out.push((x, b, 3.0));
        }
        if t[1] >= t[0]
            && t[1] >= t[2]
            && t[1] < -1.0 - noise
            && t[1] > -1.0 - 0.5
            && let Some((x, fx)) = extreme(body, mode, a, b, true, opts)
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
