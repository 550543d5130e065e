//! A boundary touching an existence limit: along the family, `Tr C` at the limit
//! `2M_k(p)` of a mode's range (at `end_min` from it, the unit square's edge) reaches a
//! level without crossing it: `Tr C = 1 + 2 cos θ` of the limit touches 3 where its
//! rotation `θ` passes a multiple of 2π and −1 where it passes an odd multiple of π. A
//! window of the mode closes on the limit there (the curves of its two sides come into
//! the limit from both sides of `p*`); modes sharing the end whose limits are the same
//! motion touch at the same point, and the events merge.
//!
//! Resolved where `θ` changes by less than π between two of the 65 samples; faster
//! winding (next to a spheroid limit) can hide touches between samples.
//!
//! `h(P) = g(P, X_edge)` is sampled at 65 points in `P`; a local minimum of `|h|` without
//! a sign change is refined by golden section, and taken as a touch when `|h| ≤`
//! [`TOUCH_G`] there and `h` keeps its sign on both sides. At a touch `h ≈ −s·k(P − P*)²`
//! (the multipliers of the limit meet at the level's double root and part again), so
//! `φ = ±√|h|` is analytic through `P*` with a simple root: a cubic through `φ` at
//! `P* ± δ, ± 2δ` gives `P*`, done with `δ` and `δ/2` (`δ` where `|h| ≈ 1e-8`, from the
//! samples' curvature); their difference is the reported accuracy.

use super::discovery::ModeField;
use super::unit::golden;
use super::{BodyFamily, Curve, CurveOptions, Event, EventKind, is_transition_end};
use kirchhoff_dynamics::planar::Mode;
use rayon::prelude::*;

/// Largest `|g|` at the edge that counts as touching the level (far below any sampled
/// `|g|` of a boundary that stays clear of the limit, far above the trace's noise).
pub const TOUCH_G: f64 = 1e-9;

const SAMPLES: usize = 65;

/// The root near `u0` of the cubic through `φ(u0 + k·δ)`, `k = −2, −1, 1, 2`, with
/// `φ = sign(k)·√|h|`.
fn v_root(h: &dyn Fn(f64) -> Option<f64>, u0: f64, d: f64) -> Option<f64> {
    let ks: [f64; 4] = [-2.0, -1.0, 1.0, 2.0];
    let mut ys = [0.0; 4];
    for (y, k) in ys.iter_mut().zip(ks) {
        *y = k.signum() * h(u0 + k * d)?.abs().sqrt();
    }
    // Lagrange cubic in x = (u − u0)/δ, Newton from 0
    let poly = |x: f64| -> (f64, f64) {
        let (mut v, mut dv) = (0.0, 0.0);
        for i in 0..4 {
            let (mut l, mut dl) = (1.0, 0.0);
            for j in 0..4 {
                if i != j {
                    let w = 1.0 / (ks[i] - ks[j]);
                    dl = dl * (x - ks[j]) * w + l * w;
                    l *= (x - ks[j]) * w;
                }
            }
            v += ys[i] * l;
            dv += ys[i] * dl;
        }
        (v, dv)
    };
    let mut x = 0.0;
    for _ in 0..50 {
        let (v, dv) = poly(x);
        if dv == 0.0 || !dv.is_finite() {
            return None;
        }
        let step = v / dv;
        x -= step;
        if step.abs() <= 1e-15 {
            break;
        }
    }
    (x.abs() < 1.0).then_some(u0 + x * d)
}

/// The touches of one mode's end at one level.
fn touches_of(
    family: &dyn BodyFamily,
    mode: Mode,
    lower: bool,
    level: f64,
    curves: &[Curve],
    opts: &CurveOptions,
) -> (Vec<Event>, Vec<String>) {
    let field = ModeField::new(family, mode, level, opts, opts.boundary_rtol);
    let xe = if lower { 0.0 } else { 1.0 };
    let h = |u: f64| field.g([u, xe]);
    let us: Vec<f64> = (0..SAMPLES)
        .map(|j| j as f64 / (SAMPLES - 1) as f64)
        .collect();
    let hs: Vec<Option<f64>> = us.iter().map(|&u| h(u)).collect();
    let (mut events, mut warnings) = (vec![], vec![]);
    for j in 1..SAMPLES - 1 {
        let (Some(a), Some(b), Some(c)) = (hs[j - 1], hs[j], hs[j + 1]) else {
            continue;
        };
        if a.signum() != b.signum() || b.signum() != c.signum() || b.abs() > a.abs().min(c.abs()) {
            continue;
        }
        let Some((ug, hg)) = golden(|u| h(u).map(f64::abs), us[j - 1], us[j + 1], false) else {
            continue;
        };
        if hg > TOUCH_G {
            continue;
        }
        // a touch keeps its sign on both sides; two close simple roots (a thin window of
        // the edge) do not: those are curve ends at the limit, traced as such
        let side = |d: f64| h(ug + d).is_some_and(|v| v == 0.0 || v.signum() == b.signum());
        if !(side(-1e-7) && side(1e-7)) {
            continue;
        }
        // widths where |h| ≈ 1e-8 (well above the trace's noise, close enough for the
        // cubic), from the curvature of the samples, in [1e-6, 1e-3] of the unit square
        let k = a.abs().min(c.abs()) / (us[1] - us[0]).powi(2);
        let d = (1e-8 / k).sqrt().clamp(1e-6, 1e-3);
        let root = |d: f64| v_root(&h, ug, d);
        let (Some(u1), Some(u2)) = (root(d), root(0.5 * d)) else {
            let name = field.body(ug).map_or("?", |b| mode.label(&b));
            warnings.push(format!(
                "{name} Tr C = {level} touching its limit near p = {}, r = {}: not located",
                field.param.p(ug),
                field.physical([ug, xe]).map_or(f64::NAN, |z| z.1)
                    * field.family.r_scale(field.param.p(ug)),
            ));
            continue;
        };
        let p = field.param.p(u2);
        let dp = (field.param.p(u1) - p).abs();
        let Some(body) = field.body(u2) else { continue };
        let (lo, hi) = mode.existence(&body);
        let r = if lower { lo } else { hi };
        let name = mode.label(&body);
        let span = (field.param.p(1.0) - field.param.p(0.0)).abs();
        let ids: Vec<usize> = curves
            .iter()
            .filter(|c| {
                c.mode == mode
                    && c.level == level
                    && c.points
                        .iter()
                        .any(|q| (q.p - p).abs() <= 1e-3 * span && (q.r - r).abs() <= 1e-3 * r)
            })
            .map(|c| c.id)
            .collect();
        if dp > 1e-8 {
            warnings.push(format!(
                "{name} Tr C = {level}: touch of its limit at p = {p} located only to {dp:.1e}"
            ));
        }
        events.push(Event {
            kind: EventKind::ExistenceLimit,
            p,
            r: Some(r),
            curves: ids,
            modes: vec![name],
            detail: format!(
                "Tr C of {name} at its existence limit touches {level} without crossing it \
                 (the limit's multipliers meet at the level's double root as its rotation \
                 passes a resonance): a window closes on the limit; V of sqrt|g| at \
                 end_min from the limit fitted at two widths, agreeing to {dp:.1e} in p"
            ),
        });
    }
    (events, warnings)
}

/// Every touch of an existence limit (`2M_k`, not `r → 0` or a transition, where windows
/// accumulate) by a level of each mode.
pub fn limit_touches(
    family: &dyn BodyFamily,
    modes: &[Mode],
    curves: &[Curve],
    opts: &CurveOptions,
) -> (Vec<Event>, Vec<String>) {
    let Ok(first) = family.body(family.range().0) else {
        return (vec![], vec![]);
    };
    let mut jobs: Vec<(Mode, bool, f64)> = vec![];
    for &m in modes {
        for lower in [true, false] {
            // not a transition (windows accumulate there) nor r -> 0
            if is_transition_end(m, lower) || (lower && m.existence(&first).0 == 0.0) {
                continue;
            }
            jobs.extend([3.0, -1.0].map(|l| (m, lower, l)));
        }
    }
    let found: Vec<(Vec<Event>, Vec<String>)> = jobs
        .par_iter()
        .map(|&(m, lower, l)| touches_of(family, m, lower, l, curves, opts))
        .collect();
    let mut events = vec![];
    let mut warnings = vec![];
    for (e, w) in found {
        events.extend(e);
        warnings.extend(w);
    }
    (events, warnings)
}
