//! Codimension-2 events of a family's boundary curves: ends at existence limits and
//! transitions, windows closing (turning points in `p`), pinches (`∇g = 0`), crossings
//! of boundaries of different modes (2D Newton on `g₁ = g₂ = 0`), and the limit bodies
//! at the ends of a shape family.
//!
//! Located points carry their accuracy: a turning point or a pinch is located twice,
//! with finite-difference steps `h` and `2h`, and the difference is reported (and warned
//! about above 1e-8); a crossing's Newton iteration stops when its update is below
//! `1e-12` relative.

use super::discovery::{ModeField, ParamMap};
use super::locate::{locate_fold, locate_pinch};
use super::trace::{Mark, MarkKind, Z};
use super::unit::segments_cross;
use super::{BodyFamily, Curve, CurveEnd, CurveOptions, Event, EventKind};
use crate::progress::{Progress, check};
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_floquet::FloquetOptions;
use kirchhoff_floquet::boundary::trace_minus;
use rayon::prelude::*;

/// Events, warnings and notes.
pub type Found = (Vec<Event>, Vec<String>, Vec<String>);

enum Job<'a> {
    Mark(&'a Curve, Mark),
    Pair(&'a Curve, &'a Curve),
    Limits(&'a Curve),
}

/// All events of the curves (see the module docs), sorted by kind, `p`, `r`.
pub fn find_events(
    family: &dyn BodyFamily,
    modes: &[Mode],
    curves: &[Curve],
    marks: &[Vec<Mark>],
    opts: &CurveOptions,
    progress: &dyn Progress,
) -> crate::Result<Found> {
    let mut events = vec![];
    let mut warnings = vec![];
    let mut notes = vec![];
    // ends of curves at existence limits and transitions
    for c in curves {
        for (end, q) in [
            (&c.start, c.points[0]),
            (&c.end, c.points[c.points.len() - 1]),
        ] {
            let kind = match end {
                CurveEnd::ExistenceLimit => EventKind::ExistenceLimit,
                CurveEnd::Transition => EventKind::Transition,
                _ => continue,
            };
            let what = if kind == EventKind::Transition {
                "reaches the transition 2M_i (windows accumulate there: traced down to \
                 end_min and truncated)"
            } else if family
                .body(q.p)
                .is_ok_and(|b| q.r < 1e-3 * crate::plan::two_m_max(&b))
            {
                // r → 0 (relative to the body's scale of r, 2·M_max: the other ends are
                // at 2M_k, at least 2·M_min)
                "reaches r -> 0 (the steady rotation)"
            } else {
                "ends at the existence limit 2M_k"
            };
            events.push(Event {
                kind,
                p: q.p,
                r: Some(q.r),
                curves: vec![c.id],
                modes: vec![c.mode_name],
                detail: format!(
                    "Tr C = {} of {} {what}; located at relative distance end_min = {:e} \
                     from the limit",
                    c.level, c.mode_name, opts.end_min
                ),
            });
        }
    }
    // turning points, pinches and crossings, in parallel
    let mut jobs: Vec<Job<'_>> = vec![];
    for (c, ms) in curves.iter().zip(marks) {
        for m in ms {
            if matches!(m.kind, MarkKind::FoldP | MarkKind::Pinch) {
                jobs.push(Job::Mark(c, *m));
            }
        }
    }
    jobs.extend(curves.iter().map(Job::Limits));
    for (i, a) in curves.iter().enumerate() {
        for b in &curves[i + 1..] {
            if a.mode != b.mode && overlap(a, b) {
                jobs.push(Job::Pair(a, b));
            }
        }
    }
    let folds_r: usize = marks
        .iter()
        .flatten()
        .filter(|m| m.kind == MarkKind::FoldX)
        .count();
    if folds_r > 0 {
        notes.push(format!(
            "{folds_r} turning points in r were stepped round (not events)"
        ));
    }
    progress.begin(jobs.len() as u64, "events");
    let found: Vec<(Vec<Event>, Vec<String>)> = jobs
        .par_iter()
        .map(|job| {
            if progress.cancelled() {
                return (vec![], vec![]);
            }
            let out = match job {
                Job::Mark(c, m) => mark_event(family, c, *m, opts),
                Job::Pair(a, b) => crossings(family, a, b, opts),
                Job::Limits(c) => super::limits::limit_crossings(family, modes, c, opts),
            };
            progress.advance(1);
            out
        })
        .collect();
    progress.end();
    check(progress)?;
    let mut unlocated: Vec<String> = vec![];
    let (touches, touch_warnings) = super::touch::limit_touches(family, modes, curves, opts);
    events.extend(touches);
    for (e, w) in found.into_iter().chain([(vec![], touch_warnings)]) {
        events.extend(e);
        for w in w {
            if w.ends_with(UNLOCATED) {
                unlocated.push(w);
            } else {
                warnings.push(w);
            }
        }
    }
    let (points, plain) = parse_unlocated(unlocated);
    warnings.extend(plain);
    let (near, far) = near_limit_events(family, &events, points);
    if !near.is_empty() {
        notes.push(format!(
            "{} turning points, pinches and crossings marked within 1e-4 (of the range in p, \
             relative in r) of a located existence-limit or limit-crossing event of their \
             modes were not located separately: \
             the curves crowd into the limit there ({})",
            near.len(),
            summarize_unlocated(family, &near).join("; ")
        ));
    }
    warnings.extend(summarize_unlocated(family, &far));
    events.extend(limits(family, modes, curves));
    events.sort_by(|a, b| {
        a.kind
            .cmp(&b.kind)
            .then(a.p.total_cmp(&b.p))
            .then(a.r.unwrap_or(0.0).total_cmp(&b.r.unwrap_or(0.0)))
            .then(a.curves.cmp(&b.curves))
    });
    let (events, merged) = dedup(events, DEDUP_TOL);
    if merged > 0 {
        notes.push(format!(
            "{merged} events found more than once (the same point from several marks or \
             curves, within {DEDUP_TOL:e} relative in p and r) were merged"
        ));
    }
    Ok((events, warnings, notes))
}

/// Events of one kind closer than this (relative, in `p` and in `r`) are one event:
/// well above their location accuracy (1e-8 absolute at `r ≈ 1`, from the h/h-2 check)
/// and far below the spacing of distinct events.
pub const DEDUP_TOL: f64 = 1e-7;

/// Merges events of the same kind at the same point (to `tol` relative in `p` and `r`):
/// the first is kept, with the union of the curves and modes. `events` must be sorted by
/// kind, then `p`. Returns the events and how many were merged away.
pub fn dedup(events: Vec<Event>, tol: f64) -> (Vec<Event>, usize) {
    let mut out: Vec<Event> = vec![];
    let mut merged = 0;
    for e in events {
        let same = out
            .iter_mut()
            .rev()
            .take_while(|o| o.kind == e.kind)
            .find(|o| {
                (o.p - e.p).abs() <= tol * o.p.abs().max(e.p.abs()).max(1e-300)
                    && match (o.r, e.r) {
                        (Some(a), Some(b)) => {
                            (a - b).abs() <= tol * a.abs().max(b.abs()).max(1e-300)
                        }
                        (None, None) => true,
                        _ => false,
                    }
            });
        match same {
            Some(o) => {
                for c in &e.curves {
                    if !o.curves.contains(c) {
                        o.curves.push(*c);
                    }
                }
                for m in &e.modes {
                    if !o.modes.contains(m) {
                        o.modes.push(m);
                    }
                }
                merged += 1;
            }
            None => out.push(e),
        }
    }
    (out, merged)
}

/// The tail of a warning for a mark (turning point, pinch) or a crossing candidate that
/// was not located: `"{what} near p = …, r = …{UNLOCATED}"`.
pub(super) const UNLOCATED: &str = " not located";

/// `(what, p, r)` of each unlocated warning, and the warnings without a point (kept
/// as they are).
fn parse_unlocated(warnings: Vec<String>) -> (Vec<(String, f64, f64)>, Vec<String>) {
    let parse = |w: &str| -> Option<(String, f64, f64)> {
        let (what, at) = w.split_once(" near p = ")?;
        let (p, r) = at.trim_end_matches(UNLOCATED).split_once(", r = ")?;
        Some((what.to_string(), p.parse().ok()?, r.parse().ok()?))
    };
    let mut points = vec![];
    let mut other = vec![];
    for w in warnings {
        match parse(&w) {
            Some(q) => points.push(q),
            None => other.push(w),
        }
    }
    (points, other)
}

/// Unlocated points: `(what, p, r)`.
type Unlocated = Vec<(String, f64, f64)>;

/// The unlocated points within `1e-4` of the family's span in `p` and `1e-4` relative in
/// `r` of a located existence-limit or limit-crossing event of one of their modes, and
/// the others.
fn near_limit_events(
    family: &dyn BodyFamily,
    events: &[Event],
    points: Unlocated,
) -> (Unlocated, Unlocated) {
    let (lo, hi) = family.range();
    let span = hi - lo;
    let anchors: Vec<(f64, f64, &[&str])> = events
        .iter()
        .filter(|e| matches!(e.kind, EventKind::ExistenceLimit | EventKind::LimitCrossing))
        .filter_map(|e| Some((e.p, e.r?, e.modes.as_slice())))
        .collect();
    // near in p and r, and of a mode of the event (`what` names the point's modes)
    points.into_iter().partition(|(what, p, r)| {
        anchors.iter().any(|&(pe, re, modes)| {
            (p - pe).abs() <= 1e-4 * span
                && (r - re).abs() <= 1e-4 * re.abs()
                && modes.iter().any(|m| what.contains(&format!("{m} ")))
        })
    })
}

/// One line per kind and curve (or pair) for the unlocated points, with their number and
/// the ranges of `p` and `r` (the `r` of the family's bodies in the physical body's, by
/// [`BodyFamily::r_scale`]).
fn summarize_unlocated(family: &dyn BodyFamily, points: &[(String, f64, f64)]) -> Vec<String> {
    let mut groups: Vec<(String, Vec<(f64, f64)>)> = vec![];
    for (what, p, r) in points {
        let r = r * family.r_scale(*p);
        match groups.iter_mut().find(|g| &g.0 == what) {
            Some(g) => g.1.push((*p, r)),
            None => groups.push((what.clone(), vec![(*p, r)])),
        }
    }
    groups
        .into_iter()
        .map(|(what, at)| {
            let fold = |f: fn(&(f64, f64)) -> f64| {
                at.iter()
                    .map(f)
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                        (l.min(v), h.max(v))
                    })
            };
            let (pl, ph) = fold(|q| q.0);
            let (rl, rh) = fold(|q| q.1);
            format!(
                "{what}: {} points not located, p in [{pl}, {ph}], r in [{rl}, {rh}]",
                at.len()
            )
        })
        .collect()
}

fn bbox(c: &Curve) -> [f64; 4] {
    c.points.iter().fold(
        [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ],
        |b, q| [b[0].min(q.p), b[1].max(q.p), b[2].min(q.r), b[3].max(q.r)],
    )
}

fn overlap(a: &Curve, b: &Curve) -> bool {
    let (x, y) = (bbox(a), bbox(b));
    x[0] <= y[1] && y[0] <= x[1] && x[2] <= y[3] && y[2] <= x[3]
}

/// A turning point in `p` or a pinch near the mark, in the mode's unit square.
fn mark_event(
    family: &dyn BodyFamily,
    c: &Curve,
    m: Mark,
    opts: &CurveOptions,
) -> (Vec<Event>, Vec<String>) {
    let field = ModeField::new(family, c.mode, c.level, opts, opts.boundary_rtol);
    let f = |z: Z| field.g(z);
    let q = c.points[m.index];
    let Some(body) = field.body(field.param.u(q.p)) else {
        return (vec![], vec![]);
    };
    let z0 = [
        field.param.u(q.p),
        field.range.x(c.mode.existence(&body), q.r),
    ];
    // five-point stencils (module `locate`) at steps h and h/2 in the unit square
    let h = match m.kind {
        MarkKind::Pinch => 2e-3,
        _ => 1e-3,
    };
    let locate = |h: f64| match m.kind {
        MarkKind::Pinch => locate_pinch(&f, z0, h, 1e-13),
        _ => locate_fold(&f, z0, h, 1e-13),
    };
    let (kind, what) = match m.kind {
        MarkKind::Pinch => (
            EventKind::Pinch,
            "two branches cross (grad g = 0: the non-trivial multipliers coincide)",
        ),
        _ => (
            EventKind::WindowClosing,
            "turning point in p: two boundaries in r merge and the window closes",
        ),
    };
    let (Some(a), Some(b)) = (locate(h), locate(0.5 * h)) else {
        return (
            vec![],
            vec![format!(
                "{} Tr C = {}: {} near p = {}, r = {}{UNLOCATED}",
                c.mode_name,
                c.level,
                kind.as_str(),
                q.p,
                q.r
            )],
        );
    };
    let (Some((p, r, _)), Some((pb, rb, _))) = (field.physical(b), field.physical(a)) else {
        return (vec![], vec![]);
    };
    let (dp, dr) = ((p - pb).abs(), (r - rb).abs());
    // printed in the body's r (`r` and `dr` are the unit body's)
    let sc = family.r_scale(p);
    let mut warnings = vec![];
    if dp.max(dr) > 1e-8 {
        warnings.push(format!(
            "{} Tr C = {}: {} at p = {p}, r = {} located only to {:.1e} in p, {:.1e} in r",
            c.mode_name,
            c.level,
            kind.as_str(),
            r * sc,
            dp,
            dr * sc
        ));
    }
    let dr = dr * sc;
    let event = Event {
        kind,
        p,
        r: Some(r),
        curves: vec![c.id],
        modes: vec![c.mode_name],
        detail: format!(
            "{} Tr C = {}: {what}; five-point stencils of steps h and h/2 agree to {dp:.1e} \
             in p, {dr:.1e} in r",
            c.mode_name, c.level
        ),
    };
    (vec![event], warnings)
}

/// `g` of a curve's mode and level at `(p, r)`.
fn g_of(family: &dyn BodyFamily, c: &Curve, p: f64, r: f64, opts: &FloquetOptions) -> Option<f64> {
    let body: Body = family.body(p).ok()?;
    let (lo, hi) = c.mode.existence(&body);
    if !(r > lo && r < hi) {
        return None;
    }
    trace_minus(&body, c.mode, r, c.level, opts)
        .ok()
        .filter(|g| g.is_finite() && g.abs() < f64::MAX)
}

/// 2D Newton on `g_a(p, r) = g_b(p, r) = 0` from `(p, r)`, central-difference Jacobian
/// with steps `ε^(1/3)` relative; the point and the last update.
pub fn newton_crossing(
    family: &dyn BodyFamily,
    a: &Curve,
    b: &Curve,
    p: f64,
    r: f64,
    opts: &CurveOptions,
) -> Option<(f64, f64, f64, f64)> {
    let fo = FloquetOptions::with_rtol(opts.boundary_rtol);
    let (plo, phi) = family.range();
    let sp = if family.log_scale() {
        p.abs()
    } else {
        phi - plo
    };
    let (mut p, mut r) = (p, r);
    for _ in 0..30 {
        let body = family.body(p).ok()?;
        let room = [a.mode.existence(&body), b.mode.existence(&body)]
            .iter()
            .map(|&(lo, hi)| (r - lo).min(hi - r))
            .fold(f64::INFINITY, f64::min);
        let (hp, hr) = (6e-6 * sp, (6e-6 * r).min(0.25 * room));
        let ga = g_of(family, a, p, r, &fo)?;
        let gb = g_of(family, b, p, r, &fo)?;
        let d = |c: &Curve, dp: f64, dr: f64| -> Option<f64> {
            Some(
                (g_of(family, c, p + dp, r + dr, &fo)? - g_of(family, c, p - dp, r - dr, &fo)?)
                    / 2.0,
            )
        };
        let (ap, ar) = (d(a, hp, 0.0)? / hp, d(a, 0.0, hr)? / hr);
        let (bp, br) = (d(b, hp, 0.0)? / hp, d(b, 0.0, hr)? / hr);
        let det = ap * br - ar * bp;
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let dp = -(br * ga - ar * gb) / det;
        let dr = -(ap * gb - bp * ga) / det;
        p += dp;
        r += dr;
        if dp.abs() <= 1e-12 * sp && dr.abs() <= 1e-12 * r {
            return Some((p, r, dp.abs(), dr.abs()));
        }
    }
    None
}

/// Crossings of two curves of different modes.
fn crossings(
    family: &dyn BodyFamily,
    a: &Curve,
    b: &Curve,
    opts: &CurveOptions,
) -> (Vec<Event>, Vec<String>) {
    let param = ParamMap::of(family);
    let za: Vec<Z> = a.points.iter().map(|q| [param.u(q.p), q.r]).collect();
    let zb: Vec<Z> = b.points.iter().map(|q| [param.u(q.p), q.r]).collect();
    let mut events: Vec<Event> = vec![];
    let mut warnings = vec![];
    let mut failed: Vec<(f64, f64)> = vec![];
    for wa in za.windows(2) {
        for wb in zb.windows(2) {
            let Some(t) = segments_cross(wa[0], wa[1], wb[0], wb[1]) else {
                continue;
            };
            let u = wa[0][0] + t * (wa[1][0] - wa[0][0]);
            let r = wa[0][1] + t * (wa[1][1] - wa[0][1]);
            // modes whose ranges only touch (T_a below 2M_b, F_ac above it) cannot cross:
            // their curves only come close at the shared end
            if let Ok(body) = family.body(param.p(u)) {
                let ((la, ha), (lb, hb)) = (a.mode.existence(&body), b.mode.existence(&body));
                if ha <= lb || hb <= la {
                    continue;
                }
            }
            match newton_crossing(family, a, b, param.p(u), r, opts) {
                Some((p, r, dp, dr_unit)) => {
                    let dr = dr_unit * family.r_scale(p);
                    let seen = events.iter().any(|e| {
                        // to 1e-9 of the family's range (in the mapped P) and in r
                        (param.u(e.p) - param.u(p)).abs() <= 1e-9
                            && e.r.is_some_and(|x| (x - r).abs() <= 1e-9 * r)
                    });
                    if !seen {
                        events.push(Event {
                            kind: EventKind::ModeCrossing,
                            p,
                            r: Some(r),
                            curves: vec![a.id, b.id],
                            modes: vec![a.mode_name, b.mode_name],
                            detail: format!(
                                "{} Tr C = {} crosses {} Tr C = {}: the zone sequence \
                                 changes; Newton's last update {dp:.1e} in p, {dr:.1e} in r",
                                a.mode_name, a.level, b.mode_name, b.level
                            ),
                        });
                    }
                }
                None => failed.push((param.p(u), r)),
            }
        }
    }
    // one line per pair (summarized by the caller): where two curves run along each other
    // (both ending at a shared end, or hugging r -> 0) the polylines cross many times
    for (p, r) in failed {
        warnings.push(format!(
            "crossing of {} Tr C = {} and {} Tr C = {} near p = {p}, r = {r}{UNLOCATED}",
            a.mode_name, a.level, b.mode_name, b.level
        ));
    }
    (events, warnings)
}

/// The limit bodies beyond the family's ends: what degenerates there.
fn limits(family: &dyn BodyFamily, modes: &[Mode], curves: &[Curve]) -> Vec<Event> {
    let (lo, hi) = family.range();
    let mut out = vec![];
    for (side, limit) in family.end_limits().into_iter().enumerate() {
        let Some(limit) = limit else { continue };
        let end = if side == 0 { lo } else { hi };
        let at_end: Vec<usize> = curves
            .iter()
            .filter(|c| {
                [c.points[0], c.points[c.points.len() - 1]]
                    .iter()
                    .any(|q| q.p == end)
            })
            .map(|c| c.id)
            .collect();
        let (body, which) = match family.body(limit.p) {
            Ok(b) => (Some(b), format!("at the limit p = {}", limit.p)),
            Err(e) => (
                family.body(end).ok(),
                format!(
                    "the limit body p = {} is not a body ({e}); at the traced end p = {end}",
                    limit.p
                ),
            ),
        };
        let mut detail = format!("{}: {which}", limit.what);
        let mut names = vec![];
        if let Some(b) = body {
            let m = b.m_diag();
            let inertia = b.i_diag();
            let close = |x: f64, y: f64| (x - y).abs() <= 1e-6 * x.abs().max(y.abs());
            let axes = ["a", "b", "c"];
            for i in 0..3 {
                for j in i + 1..3 {
                    if close(m[i], m[j]) {
                        detail += &format!("; M_{} = M_{}", axes[i], axes[j]);
                    }
                }
            }
            let empty: Vec<&str> = modes
                .iter()
                .filter(|md| {
                    let (l, h) = md.existence(&b);
                    h - l <= 1e-6 * h.abs().max(1e-300)
                })
                .map(|md| md.label(&b))
                .collect();
            if !empty.is_empty() {
                detail += &format!("; empty existence range: {}", empty.join(", "));
            }
            for (i, x) in modes.iter().enumerate() {
                for y in &modes[i + 1..] {
                    let (ax, ay) = (x.axes(&b), y.axes(&b));
                    if x.family == y.family
                        && close(m[ax.i], m[ay.i])
                        && close(m[ax.k], m[ay.k])
                        && close(inertia[ax.j], inertia[ay.j])
                    {
                        detail += &format!("; {} and {} coincide", x.label(&b), y.label(&b));
                    }
                }
            }
            names = modes.iter().map(|md| md.label(&b)).collect();
        }
        detail += &format!("; {} curves reach this end of the range", at_end.len());
        out.push(Event {
            kind: EventKind::SpheroidLimit,
            p: limit.p,
            r: None,
            curves: at_end,
            modes: names,
            detail,
        });
    }
    out
}
