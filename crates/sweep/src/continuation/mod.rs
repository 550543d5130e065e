//! Stability boundaries of one-parameter body families as curves in the `(p, r)` plane,
//! traced by pseudo-arclength continuation, and the codimension-2 events where they meet
//! each other or the existence limits (issue 12; DESIGN.md §8).
//!
//! Along a family `p ↦ Body(p)` ([`BodyFamily`]), each boundary `g(p, r) = Tr C(r; p) −
//! level = 0`, `level ∈ {3, −1}`, of each planar mode is a curve. [`trace_family`]:
//! - **discovers** them on a grid in the mapped coordinates `(P, X)` of
//!   [`discovery`] (uniform and log-spaced near each end of the mode's existence range,
//!   following the moving ends `2M_i(p)`; the stations are grid columns): every sign change
//!   of a column or row, and every local extremum of a column close to a level (a window
//!   between two samples), is root-found into a seed, so closed islands are found too;
//! - **traces** each seed not already on a traced curve in both directions ([`trace`]) to
//!   the edge of the `p` range, an existence limit or transition (the mapped edge
//!   `X = 0, 1`, at `end_min` from the end), or back to its start;
//! - adds every crossing of a **station** `p = p_k`, root-found at fixed `p_k` in `r`;
//! - locates the **events** ([`events`]): curve ends at existence limits and transitions,
//!   windows closing (turning points in `p`), pinches (`∇g = 0`), crossings of boundaries
//!   of different modes, and the spheroid limits at the ends of a shape family.
//!
//! Every point written out carries its residual `|g|/|∂g/∂r|` at the boundary tolerance.
//! The results do not depend on the thread count: the work is split by mode and level,
//! each traced in a fixed order, and the output sorted canonically.

pub mod discovery;
pub mod events;
pub mod family;
mod limits;
pub mod locate;
pub mod touch;
pub mod trace;
mod unit;

pub use family::{BodyFamily, EllipsoidFamily, EndLimit, FamilyParam, UnitBodies, unit_body};

use crate::plan::RTol;
use crate::progress::{Progress, check};
use discovery::{Column, ParamMap, RangeMap};
use kirchhoff_dynamics::planar::{Family, Mode};
use kirchhoff_floquet::{FloquetOptions, evaluate_batch};
use rayon::prelude::*;

/// Resolution and tolerances of [`trace_family`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurveOptions {
    /// Columns of the discovery grid in `p` (the stations are added).
    pub discovery_p: usize,
    /// Uniform points of the discovery grid in the middle of each existence range (as a
    /// zone map's `existence = n`).
    pub discovery_r: usize,
    /// Log-spaced points near each end of each existence range (as `end_points`).
    pub end_points: usize,
    /// Closest relative distance to an end (as `end_min`): the curves are traced down to
    /// it and no further.
    pub end_min: f64,
    /// Floquet tolerance of the discovery grid.
    pub rtol: f64,
    /// Floquet tolerance of every root and traced point.
    pub boundary_rtol: f64,
    /// Bracket of the root finder at seeds and stations, in `r` (as `boundary_r_tol`;
    /// by default relative to each body's `2·M_max`).
    pub boundary_r_tol: RTol,
    /// Required accuracy in `r` of a written point (`|g|/|∂g/∂r|`), relative to the
    /// body's scale: in the `r` of its unit body ([`UnitBodies`]), i.e. times `m =
    /// M_max/M_max°` in the body's `r` (`m = 1` on the paper's body).
    pub r_tol: f64,
    /// Step control of the continuation, in the unit square `(P, X)`.
    pub step: trace::TraceOptions,
}

impl Default for CurveOptions {
    /// The zone finder's defaults where they apply (`sweeps/zones.toml`: 400 uniform and
    /// 400 end points, `end_min = 1e-10`, `rtol = 1e-10`, `boundary_rtol = 1e-13`,
    /// `boundary_r_tol` relative, [`RTol::BOUNDARY_DEFAULT`]), 64 columns in `p`.
    fn default() -> Self {
        Self {
            discovery_p: 64,
            discovery_r: 400,
            end_points: 400,
            end_min: 1e-10,
            rtol: 1e-10,
            boundary_rtol: 1e-13,
            boundary_r_tol: RTol::BOUNDARY_DEFAULT,
            r_tol: 1e-10,
            step: trace::TraceOptions::default(),
        }
    }
}

/// How a curve ends.
#[derive(Clone, Debug, PartialEq)]
pub enum CurveEnd {
    /// At an end of the family's range of `p`.
    DomainEdge,
    /// At an end of the mode's existence range that is not a transition (`2M_k`, or
    /// `r → 0`), reached at `end_min` from it.
    ExistenceLimit,
    /// At the tumble/flutter transition `2M_i`, reached at `end_min` from it: windows
    /// accumulate there, and the curve is truncated.
    Transition,
    /// A closed curve (both ends are its start).
    Closed,
    /// The continuation lost the curve (the reason).
    Lost(String),
    /// The step budget ran out.
    MaxSteps,
}

impl CurveEnd {
    /// `domain_edge`, `existence`, `transition`, `closed`, `lost`, `max_steps`.
    pub fn as_str(&self) -> &'static str {
        match self {
            CurveEnd::DomainEdge => "domain_edge",
            CurveEnd::ExistenceLimit => "existence",
            CurveEnd::Transition => "transition",
            CurveEnd::Closed => "closed",
            CurveEnd::Lost(_) => "lost",
            CurveEnd::MaxSteps => "max_steps",
        }
    }
}

/// A point of a traced curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurvePoint {
    /// Arc length from the curve's first point, in the unit square `(P, X)`.
    pub s: f64,
    /// The family parameter.
    pub p: f64,
    /// `r = P·P/E`.
    pub r: f64,
    /// `r / M_s` (`None` for a body without a solid mass).
    pub r_over_ms: Option<f64>,
    /// `|g| / |∂g/∂r|` at the boundary tolerance: the distance in `r` to the root at
    /// this `p` (large only next to a turning point in `p`, where `∂g/∂r → 0`; infinite
    /// where `∂g/∂r` is exactly 0, written as null).
    pub residual_r: f64,
    /// Whether this is the crossing of a station `p = p_k`, root-found at fixed `p_k`.
    pub station: bool,
}

/// One traced boundary curve.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    /// Index in [`FamilyCurves::curves`].
    pub id: usize,
    /// The mode.
    pub mode: Mode,
    /// Its name along the family (from the body at the curve's first point).
    pub mode_name: &'static str,
    /// 3 or −1.
    pub level: f64,
    /// How the first point ends the curve.
    pub start: CurveEnd,
    /// How the last point ends the curve.
    pub end: CurveEnd,
    /// Whether it is closed (an island).
    pub closed: bool,
    /// The points in order of arc length (a closed curve repeats its first at the end).
    pub points: Vec<CurvePoint>,
}

/// What an [`Event`] is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum EventKind {
    /// A boundary ends at an existence limit (`2M_k`, or `r → 0`).
    ExistenceLimit,
    /// A boundary reaches a transition `2M_i` (at `end_min`: windows accumulate there).
    Transition,
    /// An instability window closes: a turning point in `p` of a boundary, where its two
    /// branches in `r` merge.
    WindowClosing,
    /// Two boundary branches of one mode cross (`∇g = 0`: the pinch of a tongue).
    Pinch,
    /// Boundaries of two different modes cross: the zone sequence changes.
    ModeCrossing,
    /// A boundary crosses another mode's existence limit or transition `2M_n`: the zone
    /// sequence changes.
    LimitCrossing,
    /// A limit body (spheroid, disk) just beyond an end of the family.
    SpheroidLimit,
}

impl EventKind {
    /// `existence`, `transition`, `window_closing`, `pinch`, `mode_crossing`,
    /// `limit_crossing`, `spheroid_limit`.
    pub fn as_str(&self) -> &'static str {
        match self {
            EventKind::ExistenceLimit => "existence",
            EventKind::Transition => "transition",
            EventKind::WindowClosing => "window_closing",
            EventKind::Pinch => "pinch",
            EventKind::ModeCrossing => "mode_crossing",
            EventKind::LimitCrossing => "limit_crossing",
            EventKind::SpheroidLimit => "spheroid_limit",
        }
    }
}

/// A codimension-2 point.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// What.
    pub kind: EventKind,
    /// The family parameter.
    pub p: f64,
    /// `r` (`None` for a spheroid limit, which concerns the whole body).
    pub r: Option<f64>,
    /// The curves involved (ids).
    pub curves: Vec<usize>,
    /// The modes involved.
    pub modes: Vec<&'static str>,
    /// In words, with the location's accuracy.
    pub detail: String,
}

/// Everything [`trace_family`] finds.
#[derive(Clone, Debug, PartialEq)]
pub struct FamilyCurves {
    /// The family's label.
    pub family: String,
    /// The curves, by mode (in the order given), level (3, then −1), then `p` and `r` of
    /// the first point.
    pub curves: Vec<Curve>,
    /// The events, by kind, then `p`, then `r`.
    pub events: Vec<Event>,
    /// What the caller should know: accumulations truncated at `end_min` (how many
    /// curves near each end), points whose residual exceeds `r_tol`.
    pub notes: Vec<String>,
    /// What went wrong without stopping the work (a seed that could not be traced, an
    /// event not located to the tolerance).
    pub warnings: Vec<String>,
}

fn bad(name: &str, value: impl std::fmt::Display, allowed: &str) -> crate::SweepError {
    crate::SweepError::Argument {
        name: "curves",
        message: format!("{name} = {value}: {allowed}"),
    }
}

fn validate(family: &dyn BodyFamily, modes: &[Mode], opts: &CurveOptions) -> crate::Result<()> {
    let (lo, hi) = family.range();
    if !(lo.is_finite() && hi.is_finite() && lo < hi) || (family.log_scale() && lo <= 0.0) {
        return Err(bad(
            "range",
            format!("[{lo}, {hi}]"),
            "must be finite with lo < hi (lo > 0 on a log scale)",
        ));
    }
    if modes.is_empty() {
        return Err(bad("modes", "[]", "give at least one mode"));
    }
    if opts.discovery_p < 2 {
        return Err(bad("discovery_p", opts.discovery_p, "must be at least 2"));
    }
    if opts.discovery_r < 2 || opts.end_points < 2 {
        return Err(bad(
            "discovery_r, end_points",
            format!("{}, {}", opts.discovery_r, opts.end_points),
            "must be at least 2 each",
        ));
    }
    if !(opts.end_min > 0.0 && opts.end_min < 0.05) {
        return Err(bad("end_min", opts.end_min, "must be in (0, 0.05)"));
    }
    for (name, v) in [("rtol", opts.rtol), ("boundary_rtol", opts.boundary_rtol)] {
        if !(1e-14..=1e-3).contains(&v) {
            return Err(bad(name, v, "must be in [1e-14, 1e-3]"));
        }
    }
    for (name, v) in [
        ("r_tol", opts.r_tol),
        ("boundary_r_tol", opts.boundary_r_tol.value()),
    ] {
        if !(v > 0.0 && v.is_finite()) {
            return Err(bad(name, v, "must be a finite number > 0"));
        }
    }
    Ok(())
}

/// The discovery grid's columns in `P`: `discovery_p` equally spaced (ends included) and
/// the stations, sorted; and the column index of each station (`None` outside the range).
fn columns(param: &ParamMap, n: usize, stations: &[f64]) -> (Vec<f64>, Vec<Option<usize>>) {
    let mut cols: Vec<f64> = (0..n).map(|j| j as f64 / (n - 1) as f64).collect();
    let su: Vec<Option<f64>> = stations
        .iter()
        .map(|&p| {
            let u = param.u(p);
            (0.0..=1.0).contains(&u).then_some(u)
        })
        .collect();
    cols.extend(su.iter().flatten());
    cols.sort_by(f64::total_cmp);
    cols.dedup();
    let idx = su
        .iter()
        .map(|u| u.and_then(|u| cols.iter().position(|&c| c == u)))
        .collect();
    (cols, idx)
}

/// Traces every stability boundary of `modes` along `family` (see the module docs),
/// with the crossings of the `stations` added to the curves. Reports the phases
/// `discovery`, `curves` and `events` to `progress` and stops with
/// [`crate::SweepError::Interrupted`] when it asks to.
pub fn trace_family(
    family: &dyn BodyFamily,
    modes: &[Mode],
    stations: &[f64],
    opts: &CurveOptions,
    progress: &dyn Progress,
) -> crate::Result<FamilyCurves> {
    validate(family, modes, opts)?;
    // every step on the unit bodies (scale-free), mapped back to `r` at the end
    let physical = family;
    let unit_bodies = UnitBodies { inner: physical };
    let family: &dyn BodyFamily = &unit_bodies;
    let param = ParamMap::of(family);
    let range = RangeMap::of(opts);
    let (cols, station_cols) = columns(&param, opts.discovery_p, stations);
    // discovery: Tr C on every (column, mode), batched
    let jobs: Vec<(usize, usize)> = (0..modes.len())
        .flat_map(|m| (0..cols.len()).map(move |j| (m, j)))
        .collect();
    progress.begin((jobs.len() * range.nodes()) as u64, "discovery");
    let fopts = FloquetOptions::with_rtol(opts.rtol);
    let grid: Vec<Column> = jobs
        .par_iter()
        .map(|&(m, j)| {
            if progress.cancelled() {
                return vec![];
            }
            let col = discovery_column(family, modes[m], &param, &range, cols[j], &fopts);
            progress.advance(range.nodes() as u64);
            col
        })
        .collect();
    progress.end();
    check(progress)?;
    // curves: one unit per (mode, level), each traced in a fixed order
    let units: Vec<(usize, f64)> = (0..modes.len())
        .flat_map(|m| [3.0, -1.0].map(|l| (m, l)))
        .collect();
    progress.begin(units.len() as u64, "curves");
    let results: Vec<unit::UnitCurves> = units
        .par_iter()
        .map(|&(m, level)| {
            let samples = &grid[m * cols.len()..(m + 1) * cols.len()];
            let u = unit::trace_unit(
                family,
                modes[m],
                level,
                &cols,
                samples,
                &station_cols,
                stations,
                opts,
                progress,
            );
            progress.advance(1);
            u
        })
        .collect();
    progress.end();
    check(progress)?;
    let mut curves = vec![];
    let mut warnings = vec![];
    let mut marks = vec![];
    for (k, u) in results.into_iter().enumerate() {
        warnings.extend(u.warnings);
        for (c, m) in u.curves.into_iter().zip(u.marks) {
            curves.push((k, c, m));
        }
    }
    // canonical order: unit (mode, level), then the first point
    curves.sort_by(|a, b| {
        a.0.cmp(&b.0)
            .then(a.1.points[0].p.total_cmp(&b.1.points[0].p))
            .then(a.1.points[0].r.total_cmp(&b.1.points[0].r))
    });
    let mut out = vec![];
    for (id, (_, mut c, m)) in curves.into_iter().enumerate() {
        c.id = id;
        out.push(c);
        marks.push(m);
    }
    let mut notes = notes(family, modes, &out, &range, opts);
    let (events, ev_warnings, ev_notes) =
        events::find_events(family, modes, &out, &marks, opts, progress)?;
    warnings.extend(ev_warnings);
    notes.extend(ev_notes);
    Ok(FamilyCurves {
        family: family.label(),
        curves: out.into_iter().map(|c| to_physical(physical, c)).collect(),
        events: events
            .into_iter()
            .map(|e| Event {
                r: e.r.map(|r| r * unit_bodies.r_scale(e.p)),
                ..e
            })
            .collect(),
        notes,
        warnings,
    })
}

/// A curve traced on the unit bodies in the physical body's units: `r` and its residual
/// times `m(p)`, `r/M_s` of the physical body; the arclength (in the unit square) stays.
fn to_physical(physical: &dyn BodyFamily, mut c: Curve) -> Curve {
    let unit = UnitBodies { inner: physical };
    for q in &mut c.points {
        let m = unit.r_scale(q.p);
        q.r *= m;
        q.residual_r *= m;
        q.r_over_ms = physical.solid_mass(q.p).map(|ms| q.r / ms);
    }
    c
}

/// Points per `evaluate_batch` call of a discovery column.
const DISCOVERY_CHUNK: usize = 64;

/// `Tr C` and its uncertainty at the grid nodes of one column (NaN where it fails).
fn discovery_column(
    family: &dyn BodyFamily,
    mode: Mode,
    param: &ParamMap,
    range: &RangeMap,
    u: f64,
    fopts: &FloquetOptions,
) -> Column {
    let n = range.nodes();
    let Ok(body) = family.body(param.p(u)) else {
        return vec![(f64::NAN, 0.0); n];
    };
    let (lo, hi) = mode.existence(&body);
    if hi <= lo {
        return vec![(f64::NAN, 0.0); n];
    }
    let ratios: Vec<f64> = (0..n)
        .map(|k| range.r((lo, hi), k as f64 * range.step()).0)
        .collect();
    // in chunks: a batch's working memory grows with its points' periods (long next to
    // the ends), and a column of 801 of them peaked at 250 MB; results are those of one
    // call (`evaluate_batch` equals `evaluate` point by point)
    ratios
        .chunks(DISCOVERY_CHUNK)
        .flat_map(|c| evaluate_batch(&body, mode, c, 1.0, fopts))
        .map(|res| match res {
            Ok(f) if f.log_scale == 0.0 => (f.trace, f.trace_tolerance),
            // beyond the f64 range: far from both levels, with its sign
            Ok(f) => (f64::MAX.copysign(f.trace), 0.0),
            Err(_) => (f64::NAN, 0.0),
        })
        .collect()
}

/// The accumulations truncated at `end_min` and the points beyond `r_tol`.
fn notes(
    family: &dyn BodyFamily,
    modes: &[Mode],
    curves: &[Curve],
    range: &RangeMap,
    opts: &CurveOptions,
) -> Vec<String> {
    let mut notes = vec![];
    for &m in modes {
        let mine: Vec<&Curve> = curves.iter().filter(|c| c.mode == m).collect();
        let name = mine.first().map(|c| c.mode_name).unwrap_or("?");
        for (end, lower) in [("lower", true), ("upper", false)] {
            // curves with a point in the log band of this end
            let near = mine
                .iter()
                .filter(|c| {
                    c.points.iter().any(|q| {
                        let Ok(b) = family.body(q.p) else {
                            return false;
                        };
                        let x = range.x(m.existence(&b), q.r);
                        if lower {
                            x < range.band()
                        } else {
                            x > 1.0 - range.band()
                        }
                    })
                })
                .count();
            let at_end = mine
                .iter()
                .filter(|c| {
                    let want = if is_transition_end(m, lower) {
                        CurveEnd::Transition
                    } else {
                        CurveEnd::ExistenceLimit
                    };
                    c.start == want || c.end == want
                })
                .count();
            if is_transition_end(m, lower) && near > 0 {
                notes.push(format!(
                    "{name}: {near} curves within 5 % of the transition at the {end} end of the \
                     range, {at_end} of them reaching end_min = {:e} (relative) from it: the \
                     accumulation of windows there is truncated at end_min",
                    opts.end_min
                ));
            }
        }
    }
    let beyond = curves
        .iter()
        .flat_map(|c| c.points.iter())
        .filter(|q| !(q.residual_r <= opts.r_tol))
        .count();
    if beyond > 0 {
        notes.push(format!(
            "{beyond} traced points have |g|/|dg/dr| > r_tol = {:e}*m (m = M_max/M_max of \
             the paper's body; next to turning points in p, where dg/dr -> 0; they are roots \
             in the normal direction)",
            opts.r_tol
        ));
    }
    notes
}

/// Whether the lower (`lower`) or upper end of `mode`'s range is its transition `2M_i`.
pub fn is_transition_end(mode: Mode, lower: bool) -> bool {
    match mode.family {
        Family::Tumble => !lower,
        Family::Flutter => lower,
    }
}

/// An existence limit or transition of a mode along a family, sampled for plotting.
#[derive(Clone, Debug, PartialEq)]
pub struct LimitCurve {
    /// The mode.
    pub mode: Mode,
    /// Its name.
    pub mode_name: &'static str,
    /// [`crate::zones::BoundaryKind::Existence`] or `Transition`.
    pub kind: crate::zones::BoundaryKind,
    /// `(p, r)` at `n` parameter values (uniform in `P`), `r = 2M_i(p)` or `2M_k(p)`.
    pub points: Vec<(f64, f64)>,
}

/// The lower and upper ends of every mode's existence range along the family (except
/// `r = 0`), at `n ≥ 2` values of `p` spaced as the family steps (linear or log).
pub fn limit_curves(
    family: &dyn BodyFamily,
    modes: &[Mode],
    n: usize,
) -> crate::Result<Vec<LimitCurve>> {
    let param = ParamMap::of(family);
    let n = n.max(2);
    let bodies = (0..n)
        .map(|k| {
            let p = param.p(k as f64 / (n - 1) as f64);
            family.body(p).map(|b| (p, b))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut out = vec![];
    for &m in modes {
        for lower in [true, false] {
            let points: Vec<(f64, f64)> = bodies
                .iter()
                .map(|(p, b)| {
                    let (lo, hi) = m.existence(b);
                    (*p, if lower { lo } else { hi })
                })
                .collect();
            if points.iter().all(|q| q.1 == 0.0) {
                continue;
            }
            out.push(LimitCurve {
                mode: m,
                mode_name: m.label(&bodies[0].1),
                kind: if is_transition_end(m, lower) {
                    crate::zones::BoundaryKind::Transition
                } else {
                    crate::zones::BoundaryKind::Existence
                },
                points,
            });
        }
    }
    Ok(out)
}
