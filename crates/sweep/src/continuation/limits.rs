//! A boundary curve of one mode crossing another mode's existence limit or transition
//! `r = 2M_n(p)`: the zone sequence changes there (a zone of the first mode's boundary
//! starts or stops overlapping the other mode's range).
//!
//! Located by a 1-D root in `p` of `h(p) = g(p, 2M_n(p))` (`g = Tr C − level` of the
//! curve's mode): the crossing is transversal, so `h` has a simple root, bracketed by the
//! two curve points on either side of the limit, and refined by bisection-safeguarded
//! secant (Illinois) to `1e-14` relative in `p`. `r = 2M_n(p)` is then exact to rounding
//! of `M_n`; the accuracy in `r` is `|dM_n/dp|·δp`.

use super::{BodyFamily, Curve, CurveOptions, Event, EventKind};
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_floquet::FloquetOptions;
use kirchhoff_floquet::boundary::trace_minus;

const AXES: [&str; 3] = ["a", "b", "c"];

/// `h(p) = g(p, 2M_n(p))`, `None` where `2M_n(p)` is outside the curve's mode's range.
fn h_of(family: &dyn BodyFamily, c: &Curve, n: usize, p: f64, fo: &FloquetOptions) -> Option<f64> {
    let body: Body = family.body(p).ok()?;
    let r = 2.0 * body.m_diag()[n];
    let (lo, hi) = c.mode.existence(&body);
    if !(r > lo && r < hi) {
        return None;
    }
    trace_minus(&body, c.mode, r, c.level, fo)
        .ok()
        .filter(|g| g.is_finite() && g.abs() < f64::MAX)
}

/// The modes with `2M_n` as an end of their range (names and whether it is their
/// transition), at `body`.
fn owners(body: &Body, modes: &[Mode], n: usize) -> Vec<(&'static str, String)> {
    let limit = 2.0 * body.m_diag()[n];
    let mut out = vec![];
    for m in modes {
        let (lo, hi) = m.existence(body);
        for (end, lower) in [(lo, true), (hi, false)] {
            if end == limit {
                let what = if super::is_transition_end(*m, lower) {
                    "transition"
                } else {
                    "existence limit"
                };
                out.push((m.label(body), format!("{} of {}", what, m.label(body))));
            }
        }
    }
    out
}

/// Root of `h` in `[a, b]` (`h(a)`, `h(b)` of opposite signs), Illinois method.
fn illinois(h: impl Fn(f64) -> Option<f64>, mut a: f64, mut b: f64) -> Option<f64> {
    let (mut fa, mut fb) = (h(a)?, h(b)?);
    if fa == 0.0 {
        return Some(a);
    }
    if fb == 0.0 {
        return Some(b);
    }
    if fa.signum() == fb.signum() {
        return None;
    }
    let tol = 1e-14 * a.abs().max(b.abs()).max(1e-300);
    let mut side = 0;
    for _ in 0..200 {
        let mut x = b - fb * (b - a) / (fb - fa);
        if !(x > a.min(b) && x < a.max(b)) {
            x = 0.5 * (a + b);
        }
        let fx = h(x)?;
        if fx == 0.0 || (b - a).abs() <= tol {
            return Some(x);
        }
        if fx.signum() == fb.signum() {
            b = x;
            fb = fx;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = x;
            fa = fx;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
        if (b - a).abs() <= tol {
            return Some(0.5 * (a + b));
        }
    }
    Some(0.5 * (a + b))
}

/// Every crossing of curve `c` with `2M_n(p)` for the `n` whose limit is inside the
/// mode's range (not the mode's own ends); events and warnings.
pub fn limit_crossings(
    family: &dyn BodyFamily,
    modes: &[Mode],
    c: &Curve,
    opts: &CurveOptions,
) -> (Vec<Event>, Vec<String>) {
    let fo = FloquetOptions::with_rtol(opts.boundary_rtol);
    // the same crossing to 1e-10 of the family's range (in the mapped `P`: scale-free in p)
    let param = super::discovery::ParamMap::of(family);
    let mut events: Vec<Event> = vec![];
    let mut seen: Vec<(f64, usize)> = vec![];
    let mut warnings = vec![];
    // signed distance of every point to each 2M_n, NaN where 2M_n is not strictly
    // inside the curve's mode's range at that point's body
    let dist: Vec<[f64; 3]> = c
        .points
        .iter()
        .map(|q| match family.body(q.p) {
            Ok(b) => {
                let (lo, hi) = c.mode.existence(&b);
                std::array::from_fn(|n| {
                    let l = 2.0 * b.m_diag()[n];
                    if l > lo && l < hi { q.r - l } else { f64::NAN }
                })
            }
            Err(_) => [f64::NAN; 3],
        })
        .collect();
    for n in 0..3 {
        for k in 1..c.points.len() {
            let (d0, d1) = (dist[k - 1][n], dist[k][n]);
            if !(d0.is_finite() && d1.is_finite()) || d0.signum() == d1.signum() || d0 == 0.0 {
                continue;
            }
            let (pa, pb) = (c.points[k - 1].p, c.points[k].p);
            let h = |p: f64| h_of(family, c, n, p, &fo);
            // the segment brackets the crossing in p unless the curve turns in p there;
            // widen by the segment's length once
            let w = (pb - pa).abs();
            let (lo, hi) = (pa.min(pb), pa.max(pb));
            let root = illinois(h, lo, hi).or_else(|| illinois(h, lo - w, hi + w));
            let Some(p) = root else {
                warnings.push(format!(
                    "{} Tr C = {} crossing 2M_{} near p = {pa} not located",
                    c.mode_name, c.level, AXES[n]
                ));
                continue;
            };
            let Ok(body) = family.body(p) else { continue };
            let r = 2.0 * body.m_diag()[n];
            if seen
                .iter()
                .any(|&(q, m)| m == n && (param.u(q) - param.u(p)).abs() <= 1e-10)
            {
                continue;
            }
            seen.push((p, n));
            let who = owners(&body, modes, n);
            let mut names = vec![c.mode_name];
            names.extend(who.iter().map(|w| w.0).filter(|&w| w != c.mode_name));
            events.push(Event {
                kind: EventKind::LimitCrossing,
                p,
                r: Some(r),
                curves: vec![c.id],
                modes: names,
                detail: format!(
                    "{} Tr C = {} crosses r = 2M_{} ({}): the zone sequence changes; root of \
                     g(p, 2M_{}(p)) in p to 1e-14 relative",
                    c.mode_name,
                    c.level,
                    AXES[n],
                    if who.is_empty() {
                        "no mode's end among those traced".to_string()
                    } else {
                        who.iter()
                            .map(|w| w.1.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    },
                    AXES[n]
                ),
            });
        }
    }
    (events, warnings)
}
