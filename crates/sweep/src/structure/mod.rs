//! Where in a plane of bodies the zone structure changes (issue 23): the event curves.
//!
//! For a plane of bodies `q = (q1, q2)` (two of `b/a`, `c/b`, `ρs/ρf`) every stability
//! boundary is a surface `g_m(r; q) = Tr C_m(r; q) − level = 0`. A body's ordered zone
//! structure changes only where, in `(r, q1, q2)`, two conditions hold at once; each such
//! pair of equations is a curve, whose projection on the plane is where the structure
//! changes. Three kinds are traced here:
//! - **fold** (`g = 0`, `∂g/∂r = 0`): an instability window opens or closes;
//! - **crossing** (`g_m = 0`, `g_n = 0`, modes `m ≠ n`): two modes' boundaries swap
//!   their order in `r`;
//! - **limit** (`g_m = 0` at `r = 2M_i(q)`): a boundary meets another mode's existence
//!   limit or transition.
//!
//! Each is traced as the zero set of one scalar function `h(q)` on the plane, whose inner
//! unknown `r` is solved for at every `q`: `h = g(r*(q))` at the extremum `r*` of `g` in
//! `r` (fold), `h = g_n(r_m(q))` at the root `r_m` of `g_m` (crossing), `h = g_m(2M_i(q))`
//! (limit). Each `h` is well conditioned where the pair of equations is regular (at a
//! fold, `∂h/∂q = ∂g/∂q` at the extremum, and an error `δr` in `r*` changes `h` by only
//! `½ g_rr δr²`), so the curves are the regular level sets of [`trace`], the families'
//! pseudo-arclength tracer, run in the plane's unit square. Every step is taken on each
//! body's unit body ([`unit_body`]), so every constant is relative to the body's scales.
//!
//! Seeds come from **discovery lines**: `lines` lines of constant `q2` and `lines` of
//! constant `q1` across the plane, each a 1-parameter family whose codimension-2 events
//! [`trace_family`] finds (window closings, mode crossings, limit crossings). Seeds of one
//! kind and one set of modes and levels are traced in order, each skipped when it lies on
//! a curve already traced; groups run in parallel, so the result does not depend on the
//! thread count.
//!
//! Every written point carries its residuals: the distance in `r` to the first
//! condition's root (to the extremum, for a fold), the same for the second condition (a
//! crossing's other mode; none for a fold, whose root in `r` is double), and `|h|/|∇h|`,
//! the distance in the plane's unit square to the curve.

pub mod plane;

pub use plane::{Axis, Plane};

use crate::continuation::discovery::RangeMap;
use crate::continuation::trace::{Stop, TraceOptions, Z, correct, node, trace};
use crate::continuation::{
    BodyFamily, CurveOptions, EventKind, FamilyCurves, trace_family, unit_body,
};
use crate::progress::{Progress, check};
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_floquet::FloquetOptions;
use kirchhoff_floquet::boundary::trace_minus;
use rayon::prelude::*;
use std::cell::RefCell;

/// What an event curve is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum CurveKind {
    /// An instability window opens or closes (`g = 0`, `∂g/∂r = 0`).
    Fold,
    /// Two modes' boundaries cross (`g_m = 0 = g_n`).
    Crossing,
    /// A boundary meets the limit `2M_i` of another mode (`g_m(2M_i) = 0`).
    Limit,
    /// A boundary leaves its own mode's range at an existence limit (`r → 0`, the steady
    /// rotation, or `2M_k`): `g_m = 0` at `end_min` from the end, as the zone maps sample.
    End,
}

impl CurveKind {
    /// `fold`, `crossing`, `limit`, `end`.
    pub fn as_str(&self) -> &'static str {
        match self {
            CurveKind::Fold => "fold",
            CurveKind::Crossing => "crossing",
            CurveKind::Limit => "limit",
            CurveKind::End => "end",
        }
    }
}

/// The equations of one event curve: its kind, the boundary `(mode, level)` of the first
/// condition, and the second mode's boundary (crossing) or the limit's axis (limit).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EventSpec {
    /// The kind.
    pub kind: CurveKind,
    /// The first condition's mode.
    pub mode: Mode,
    /// Its level (3 or −1).
    pub level: f64,
    /// A crossing's second boundary.
    pub other: Option<(Mode, f64)>,
    /// A limit's axis `i` (the limit is `r = 2M_i`).
    pub limit: Option<usize>,
    /// An end curve's end (`true`: the upper end of the range) and the relative distance
    /// `end_min` from it at which `g` is evaluated.
    pub end: Option<(bool, f64)>,
}

impl EventSpec {
    fn same(&self, o: &EventSpec) -> bool {
        self.kind == o.kind
            && self.mode == o.mode
            && self.level == o.level
            && self.other == o.other
            && self.limit == o.limit
            && self.end == o.end
    }
}

/// One solution of the inner problem at a point of the plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inner {
    /// `h(q)`.
    pub h: f64,
    /// `r` of the unit body.
    pub r: f64,
    /// Distance in (unit) `r` to the first condition's root (fold: to the extremum).
    pub res_a: f64,
    /// Distance in (unit) `r` to the second condition's root (crossing; `None` otherwise).
    pub res_b: Option<f64>,
}

/// `g = Tr C − level` of `mode` at `r` (unit body), `None` outside the mode's range.
fn g(body: &Body, mode: Mode, level: f64, r: f64, fo: &FloquetOptions) -> Option<f64> {
    let (lo, hi) = mode.existence(body);
    if !(r > lo && r < hi) {
        return None;
    }
    trace_minus(body, mode, r, level, fo)
        .ok()
        .filter(|v| v.is_finite() && v.abs() < f64::MAX)
}

/// The largest step of the stencils in `r` at `r` inside `(lo, hi)`: `rel·r`, at most a
/// quarter of the room to either end.
fn stencil_step(body: &Body, mode: Mode, r: f64, rel: f64) -> f64 {
    let (lo, hi) = mode.existence(body);
    (rel * r).min(0.25 * (r - lo)).min(0.25 * (hi - r))
}

/// The root of `g` in `r` near `r0` by the secant method, and `|g|/|∂g/∂r|` there;
/// `None` if it leaves `r0 ± 2 %` or the mode's range.
pub fn root_r(
    body: &Body,
    mode: Mode,
    level: f64,
    r0: f64,
    fo: &FloquetOptions,
) -> Option<(f64, f64)> {
    let d = stencil_step(body, mode, r0, 1e-7);
    if !(d > 0.0) {
        return None;
    }
    let (mut x0, mut x1) = (r0 - d, r0 + d);
    let (mut g0, mut g1) = (g(body, mode, level, x0, fo)?, g(body, mode, level, x1, fo)?);
    let mut last = f64::INFINITY;
    for _ in 0..60 {
        if g1 == g0 {
            break;
        }
        let x2 = x1 - g1 * (x1 - x0) / (g1 - g0);
        if !x2.is_finite() || (x2 - r0).abs() > 0.02 * r0 {
            return None;
        }
        let step = (x2 - x1).abs();
        let g2 = g(body, mode, level, x2, fo)?;
        (x0, g0, x1, g1) = (x1, g1, x2, g2);
        if g1 == 0.0 || step <= 1e-15 * x1 || (step <= 1e-10 * x1 && step >= 0.5 * last) {
            break;
        }
        last = step;
    }
    Some((x1, distance_r(body, mode, level, x1, g1, fo)?))
}

/// `|g| / |∂g/∂r|` at `r` (`g` the value there), the slope by a central difference of
/// step `1e-7 r`: the distance in `r` to the root.
fn distance_r(
    body: &Body,
    mode: Mode,
    level: f64,
    r: f64,
    gr: f64,
    fo: &FloquetOptions,
) -> Option<f64> {
    let d = stencil_step(body, mode, r, 1e-7);
    let slope = (g(body, mode, level, r + d, fo)? - g(body, mode, level, r - d, fo)?) / (2.0 * d);
    Some(if slope != 0.0 && slope.is_finite() {
        (gr / slope).abs()
    } else {
        f64::INFINITY
    })
}

/// `g` at `r + j w`, `j = −2..=2`, and its five-point first and second derivatives.
fn stencil_r(
    body: &Body,
    mode: Mode,
    level: f64,
    r: f64,
    w: f64,
    fo: &FloquetOptions,
) -> Option<(f64, f64, f64)> {
    let mut v = [0.0; 5];
    for (j, slot) in v.iter_mut().enumerate() {
        *slot = g(body, mode, level, r + (j as f64 - 2.0) * w, fo)?;
    }
    let d1 = (-v[4] + 8.0 * v[3] - 8.0 * v[1] + v[0]) / (12.0 * w);
    let d2 = (-v[4] + 16.0 * v[3] - 30.0 * v[2] + 16.0 * v[1] - v[0]) / (12.0 * w * w);
    Some((v[2], d1, d2))
}

/// The extremum of `g` in `r` near `r0`: Newton on five-point `∂g/∂r` with step `1e-4 r`
/// (truncation `w⁴`); `(r*, g(r*), |∂g/∂r| / |∂²g/∂r²|)`. `None` if it leaves `r0 ± 2 %`.
pub fn extremum_r(
    body: &Body,
    mode: Mode,
    level: f64,
    r0: f64,
    fo: &FloquetOptions,
) -> Option<(f64, f64, f64)> {
    let mut r = r0;
    let mut last = f64::INFINITY;
    for _ in 0..30 {
        let w = stencil_step(body, mode, r, 1e-4);
        if !(w > 0.0) {
            return None;
        }
        let (v, d1, d2) = stencil_r(body, mode, level, r, w, fo)?;
        if d2 == 0.0 || !d2.is_finite() {
            return None;
        }
        let step = -d1 / d2;
        let res = step.abs();
        if res <= 1e-13 * r || (res <= 1e-8 * r && res >= 0.5 * last) {
            return Some((r, v, res));
        }
        r += step;
        if !r.is_finite() || (r - r0).abs() > 0.02 * r0 {
            return None;
        }
        last = res;
    }
    None
}

/// Whether `r` is within [`ACCUMULATION`] of an end of `mode`'s range.
fn near_end(body: &Body, mode: Mode, r: f64) -> bool {
    let (lo, hi) = mode.existence(body);
    (r - lo).min(hi - r) <= ACCUMULATION * hi
}

/// The inner problem of `spec` at the unit body `body`, from the guess `r0` (unit `r`);
/// `None` where it fails or its `r` comes within [`ACCUMULATION`] of an end of one of the
/// modes' ranges (a curve ends there: the windows and crossings accumulate).
pub fn inner(spec: &EventSpec, body: &Body, r0: f64, fo: &FloquetOptions) -> Option<Inner> {
    let out = inner_raw(spec, body, r0, fo)?;
    if spec.kind == CurveKind::End {
        return Some(out);
    }
    let modes = [Some(spec.mode), spec.other.map(|o| o.0)];
    if modes.iter().flatten().any(|&m| near_end(body, m, out.r)) {
        return None;
    }
    Some(out)
}

fn inner_raw(spec: &EventSpec, body: &Body, r0: f64, fo: &FloquetOptions) -> Option<Inner> {
    match spec.kind {
        CurveKind::Fold => {
            let (r, v, res) = extremum_r(body, spec.mode, spec.level, r0, fo)?;
            Some(Inner {
                h: v,
                r,
                res_a: res,
                res_b: None,
            })
        }
        CurveKind::Crossing => {
            let (mode_b, level_b) = spec.other?;
            let (r, res_a) = root_r(body, spec.mode, spec.level, r0, fo)?;
            let h = g(body, mode_b, level_b, r, fo)?;
            Some(Inner {
                h,
                r,
                res_a,
                res_b: Some(distance_r(body, mode_b, level_b, r, h, fo)?),
            })
        }
        CurveKind::Limit => {
            let r = 2.0 * body.m_diag()[spec.limit?];
            let h = g(body, spec.mode, spec.level, r, fo)?;
            // the distance in r from 2M_i to the boundary's root
            Some(Inner {
                h,
                r,
                res_a: distance_r(body, spec.mode, spec.level, r, h, fo)?,
                res_b: None,
            })
        }
        CurveKind::End => {
            let (upper, end_min) = spec.end?;
            let range = RangeMap {
                n: 2,
                end_points: 2,
                end_min,
            };
            let r = range
                .r(spec.mode.existence(body), if upper { 1.0 } else { 0.0 })
                .0;
            let h = g(body, spec.mode, spec.level, r, fo)?;
            // the slope over 1e-7 of the range inward (next to r -> 0, a step relative
            // to r itself would be below the noise of Tr C)
            let (lo, hi) = spec.mode.existence(body);
            let d = 1e-7 * (hi - lo) * if upper { -1.0 } else { 1.0 };
            let slope = (g(body, spec.mode, spec.level, r + d, fo)? - h) / d;
            Some(Inner {
                h,
                r,
                res_a: if slope != 0.0 && slope.is_finite() {
                    (h / slope).abs()
                } else {
                    f64::INFINITY
                },
                res_b: None,
            })
        }
    }
}

/// Resolution and tolerances of [`trace_structure`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StructureOptions {
    /// Discovery lines per axis.
    pub lines: usize,
    /// The discovery lines' options (as the atlas families': the bodies' zone-map
    /// sampling and tolerances); `discovery_p` columns along each line.
    pub curve: CurveOptions,
    /// Step control of the tracer in the plane's unit square.
    pub step: TraceOptions,
}

impl Default for StructureOptions {
    fn default() -> Self {
        Self {
            lines: 4,
            curve: CurveOptions::default(),
            step: TraceOptions {
                h0: 2e-3,
                h_min: 1e-7,
                h_max: 0.01,
                max_steps: 800,
                // a stalled corrector is accepted only at the noise of h itself
                noise: 1e-10,
                ..TraceOptions::default()
            },
        }
    }
}

/// A point of an event curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StructurePoint {
    /// The plane's coordinates.
    pub q: [f64; 2],
    /// `r = P·P/E` of the body (physical).
    pub r: f64,
    /// Distance in `r` to the first condition's root (fold: to the extremum in `r`).
    pub res_a: f64,
    /// Distance in `r` to the second condition's root (crossing only).
    pub res_b: Option<f64>,
    /// `|h|/|∇h|`: the distance to the curve in the plane's unit square.
    pub res_q: f64,
}

/// One traced event curve.
#[derive(Clone, Debug, PartialEq)]
pub struct StructureCurve {
    /// Index in [`Structure::curves`].
    pub id: usize,
    /// Its equations.
    pub spec: EventSpec,
    /// The modes' names (at the seed's body), the first condition's first.
    pub modes: Vec<&'static str>,
    /// The limit's name (`2M_a`, …) of a limit curve.
    pub limit_name: Option<&'static str>,
    /// How the first point ends it (`edge`, `closed`, `lost: …`, `max_steps`).
    pub start: String,
    /// How the last point ends it.
    pub end: String,
    /// Whether it is closed.
    pub closed: bool,
    /// The points in order.
    pub points: Vec<StructurePoint>,
    /// Seeds (events on the discovery lines) that lie on it.
    pub seeds: usize,
}

/// Everything [`trace_structure`] finds.
#[derive(Clone, Debug, PartialEq)]
pub struct Structure {
    /// The curves, by kind, modes and levels, then seed order.
    pub curves: Vec<StructureCurve>,
    /// Events on the discovery lines whose kind is not traced as a curve here (pinches),
    /// by kind.
    pub untraced: Vec<(String, usize)>,
    /// What went wrong without stopping the work (seeds not traced).
    pub warnings: Vec<String>,
    /// The discovery lines' own notes and warnings, prefixed by the line.
    pub notes: Vec<String>,
}

/// A discovery line: `q_fixed = value`, the other coordinate over the plane's range in
/// its unit coordinate `p ∈ [0, 1]`.
struct Line<'a> {
    plane: &'a Plane,
    /// The unit coordinate held fixed (0: `q1`, 1: `q2`).
    axis: usize,
    value: f64,
}

impl Line<'_> {
    fn z(&self, p: f64) -> Z {
        if self.axis == 0 {
            [self.value, p]
        } else {
            [p, self.value]
        }
    }
}

impl BodyFamily for Line<'_> {
    fn body(&self, p: f64) -> Result<Body, kirchhoff_dynamics::DynamicsError> {
        self.plane.body(self.plane.q(self.z(p)))
    }
    fn range(&self) -> (f64, f64) {
        (0.0, 1.0)
    }
    fn log_scale(&self) -> bool {
        false
    }
    fn label(&self) -> String {
        format!(
            "{} = {}",
            self.plane.axes[self.axis].as_str(),
            self.plane.q(self.z(0.0))[self.axis]
        )
    }
}

/// A seed: the spec, the point in the unit square, and the unit body's `r` there.
#[derive(Clone, Debug)]
struct Seed {
    spec: EventSpec,
    z: Z,
    r_unit: f64,
    modes: Vec<&'static str>,
    limit_name: Option<&'static str>,
    line: String,
}

/// Events closer than this (relative to the range's upper end) to an end of their
/// modes' ranges are not traced: windows accumulate there.
pub const ACCUMULATION: f64 = 1e-6;

const LIMIT_NAMES: [&str; 3] = ["2M_a", "2M_b", "2M_c"];

/// One more untraced event of kind `what`.
fn count(untraced: &mut Vec<(String, usize)>, what: String) {
    match untraced.iter_mut().find(|u| u.0 == what) {
        Some(u) => u.1 += 1,
        None => untraced.push((what, 1)),
    }
}

/// The seeds from one discovery line's events.
fn seeds_of(
    line: &Line<'_>,
    fc: &FamilyCurves,
    end_min: f64,
    untraced: &mut Vec<(String, usize)>,
) -> Vec<Seed> {
    let mut out = vec![];
    for e in &fc.events {
        let kind = match e.kind {
            EventKind::WindowClosing => CurveKind::Fold,
            EventKind::ModeCrossing => CurveKind::Crossing,
            EventKind::LimitCrossing => CurveKind::Limit,
            EventKind::ExistenceLimit => CurveKind::End,
            EventKind::Pinch => {
                count(untraced, e.kind.as_str().to_string());
                continue;
            }
            _ => continue,
        };
        let Some(r) = e.r else { continue };
        let Ok(body) = line.body(e.p) else { continue };
        let Ok((unit, scales)) = unit_body(&body) else {
            continue;
        };
        let r_unit = r / scales.mass;
        let Some(c) = e.curves.first().and_then(|&i| fc.curves.get(i)) else {
            // a touch of a limit: the line is tangent there to a curve it does not cross
            count(
                untraced,
                format!("{} without a curve (a touch)", e.kind.as_str()),
            );
            continue;
        };
        // next to an end of a mode's range, windows and crossings accumulate (the
        // paper's 9a-10d): such events are counted, not traced (as zone maps stop at
        // end_min)
        if kind != CurveKind::End
            && e.curves
                .iter()
                .filter_map(|&id| fc.curves.get(id))
                .any(|c| near_end(&unit, c.mode, r_unit))
        {
            count(
                untraced,
                format!("{} within {ACCUMULATION:e} of a range end", e.kind.as_str()),
            );
            continue;
        }
        let mut spec = EventSpec {
            kind,
            mode: c.mode,
            level: c.level,
            other: None,
            limit: None,
            end: None,
        };
        let mut modes = vec![c.mode_name];
        let mut limit_name = None;
        match kind {
            CurveKind::Crossing => {
                let Some(d) = e.curves.get(1).and_then(|&i| fc.curves.get(i)) else {
                    continue;
                };
                // a canonical order: the smaller (mode, level) first
                let (x, y) = (
                    (c.mode, c.level, c.mode_name),
                    (d.mode, d.level, d.mode_name),
                );
                let (x, y) = if (x.0, x.1.to_bits()) <= (y.0, y.1.to_bits()) {
                    (x, y)
                } else {
                    (y, x)
                };
                spec.mode = x.0;
                spec.level = x.1;
                spec.other = Some((y.0, y.1));
                modes = vec![x.2, y.2];
            }
            CurveKind::Limit => {
                // the limit 2M_i nearest to the event's r
                let m = unit.m_diag();
                let i = (0..3)
                    .min_by(|&a, &b| {
                        (2.0 * m[a] - r_unit)
                            .abs()
                            .total_cmp(&(2.0 * m[b] - r_unit).abs())
                    })
                    .unwrap_or(0);
                spec.limit = Some(i);
                limit_name = Some(LIMIT_NAMES[i]);
            }
            CurveKind::End => {
                let (lo, hi) = c.mode.existence(&unit);
                let upper = (hi - r_unit).abs() < (r_unit - lo).abs();
                if upper || lo > 0.0 {
                    // at end_min from 2M_k, Tr C is not resolved well enough to trace
                    count(
                        untraced,
                        "existence limit at 2M_k (Tr C unresolved at end_min)".into(),
                    );
                    continue;
                }
                spec.end = Some((upper, end_min));
                let at = if upper { hi } else { lo };
                let m = unit.m_diag();
                limit_name = Some(
                    (0..3)
                        .find(|&i| 2.0 * m[i] == at)
                        .map_or("r -> 0", |i| LIMIT_NAMES[i]),
                );
            }
            CurveKind::Fold => {}
        }
        out.push(Seed {
            spec,
            z: line.z(e.p),
            r_unit,
            modes,
            limit_name,
            line: line.label(),
        });
    }
    out
}

fn stop_name(s: &Stop) -> String {
    match s {
        Stop::Edge(_) => "edge".into(),
        Stop::Closed => "closed".into(),
        Stop::Lost(why) => format!("lost: {why}"),
        Stop::MaxSteps => "max_steps".into(),
        Stop::Joined => "joined".into(),
    }
}

/// Distance from `z` to the polyline `pts` in the unit square.
fn distance_to(pts: &[Z], z: Z) -> f64 {
    let d2 = |a: Z, b: Z| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
    let mut best = pts.first().map_or(f64::INFINITY, |&p| d2(p, z));
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let ab = [b[0] - a[0], b[1] - a[1]];
        let len2 = ab[0] * ab[0] + ab[1] * ab[1];
        let t = if len2 > 0.0 {
            (((z[0] - a[0]) * ab[0] + (z[1] - a[1]) * ab[1]) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        best = best.min(d2([a[0] + t * ab[0], a[1] + t * ab[1]], z));
    }
    best.sqrt()
}

/// The evaluator of one curve's `h` on the unit square: the inner problem solved from
/// the `r` of the nearest point already solved (the seed's at first), so that the tracer
/// may go back to the seed for the second branch.
struct Field<'a> {
    plane: &'a Plane,
    spec: EventSpec,
    fo: FloquetOptions,
    solved: RefCell<Vec<(Z, f64)>>,
}

impl Field<'_> {
    fn guess(&self, z: Z) -> f64 {
        let solved = self.solved.borrow();
        let d2 = |a: Z| (a[0] - z[0]).powi(2) + (a[1] - z[1]).powi(2);
        solved
            .iter()
            .min_by(|a, b| d2(a.0).total_cmp(&d2(b.0)))
            .map_or(f64::NAN, |s| s.1)
    }

    /// The inner solution at `z`, and the body's scale of `r`.
    fn solve(&self, z: Z) -> Option<(Inner, f64)> {
        let body = self.plane.body(self.plane.q(z)).ok()?;
        let (unit, scales) = unit_body(&body).ok()?;
        let out = inner(&self.spec, &unit, self.guess(z), &self.fo)?;
        self.solved.borrow_mut().push((z, out.r));
        Some((out, scales.mass))
    }

    fn h(&self, z: Z) -> Option<f64> {
        Some(self.solve(z)?.0.h)
    }
}

/// Traces one curve from `seed`.
fn trace_seed(
    plane: &Plane,
    seed: &Seed,
    opts: &StructureOptions,
) -> Result<StructureCurve, String> {
    let field = Field {
        plane,
        spec: seed.spec,
        fo: FloquetOptions::with_rtol(opts.curve.boundary_rtol),
        solved: RefCell::new(vec![(seed.z, seed.r_unit)]),
    };
    let f = |z: Z| field.h(z);
    // the seed onto the curve: Newton along the gradient (the line's event is located to
    // its own tolerance, in its own (p, r) map)
    let g0 = f(seed.z).ok_or("h failed at the seed")?;
    let n0 = node(&f, seed.z, g0, [1.0, 0.0], opts.step.fd_h).ok_or("no gradient at the seed")?;
    let v = n0.t;
    let c = v[0] * seed.z[0] + v[1] * seed.z[1];
    let (z0, _, _) =
        correct(&f, seed.z, n0.grad, v, c, &opts.step).ok_or("the seed's corrector failed")?;
    let traced = trace(&f, z0, &opts.step)?;
    // the written points: the inner problem solved again at each node, from its
    // predecessor's r
    let mut points = Vec::with_capacity(traced.nodes.len());
    for n in &traced.nodes {
        let (s, m) = field
            .solve(n.z)
            .ok_or("the inner problem failed at a traced node")?;
        let grad = n.grad[0].hypot(n.grad[1]);
        points.push(StructurePoint {
            q: plane.q(n.z),
            r: s.r * m,
            res_a: s.res_a * m,
            res_b: s.res_b.map(|x| x * m),
            res_q: if grad > 0.0 {
                (s.h / grad).abs()
            } else {
                f64::INFINITY
            },
        });
    }
    Ok(StructureCurve {
        id: 0,
        spec: seed.spec,
        modes: seed.modes.clone(),
        limit_name: seed.limit_name,
        start: stop_name(&traced.start),
        end: stop_name(&traced.end),
        closed: traced.closed,
        points,
        seeds: 1,
    })
}

/// Traces the event curves of the plane (see the module docs). Reports the phases
/// `lines` and `structure` to `progress`.
pub fn trace_structure(
    plane: &Plane,
    modes: &[Mode],
    opts: &StructureOptions,
    progress: &dyn Progress,
) -> crate::Result<Structure> {
    plane.validate()?;
    if opts.lines == 0 {
        return Err(crate::SweepError::Argument {
            name: "structure",
            message: "lines = 0: give at least one discovery line per axis".into(),
        });
    }
    // the discovery lines, at the centres of `lines` equal bands of each axis
    let lines: Vec<Line<'_>> = (0..2)
        .flat_map(|axis| {
            (0..opts.lines).map(move |k| Line {
                plane,
                axis,
                value: (k as f64 + 0.5) / opts.lines as f64,
            })
        })
        .collect();
    let mut seeds = vec![];
    let mut untraced = vec![];
    let mut notes = vec![];
    for line in &lines {
        check(progress)?;
        let fc = trace_family(line, modes, &[], &opts.curve, progress)?;
        for w in fc.warnings.iter().chain(&fc.notes) {
            notes.push(format!("line {}: {w}", line.label()));
        }
        seeds.extend(seeds_of(line, &fc, opts.curve.end_min, &mut untraced));
    }
    // groups of one spec, in the order of first appearance
    let mut groups: Vec<Vec<Seed>> = vec![];
    for s in seeds {
        match groups.iter_mut().find(|g| g[0].spec.same(&s.spec)) {
            Some(g) => g.push(s),
            None => groups.push(vec![s]),
        }
    }
    progress.begin(groups.len() as u64, "structure");
    let traced: Vec<(Vec<StructureCurve>, Vec<String>)> = groups
        .par_iter()
        .map(|group| {
            let mut curves: Vec<StructureCurve> = vec![];
            let mut zs: Vec<Vec<Z>> = vec![];
            let mut warnings = vec![];
            for seed in group {
                if progress.cancelled() {
                    break;
                }
                // on a curve already traced (to 1e-5 of the unit square)?
                if let Some(k) = zs.iter().position(|pts| distance_to(pts, seed.z) <= 1e-5) {
                    curves[k].seeds += 1;
                    continue;
                }
                match trace_seed(plane, seed, opts) {
                    Ok(c) if c.points.len() < 3 => warnings.push(format!(
                        "{} of {} from the event at {} on line {}: not traced (the tracer \
                         stopped within {} points: {} / {})",
                        seed.spec.kind.as_str(),
                        seed.modes.join(" & "),
                        fmt_q(plane, plane.q(seed.z)),
                        seed.line,
                        c.points.len(),
                        c.start,
                        c.end
                    )),
                    Ok(c) => {
                        zs.push(c.points.iter().map(|p| plane.z(p.q)).collect());
                        curves.push(c);
                    }
                    Err(e) => warnings.push(format!(
                        "{} of {} from the event at {} on line {}: not traced ({e})",
                        seed.spec.kind.as_str(),
                        seed.modes.join(" & "),
                        fmt_q(plane, plane.q(seed.z)),
                        seed.line
                    )),
                }
            }
            progress.advance(1);
            (curves, warnings)
        })
        .collect();
    check(progress)?;
    let mut curves = vec![];
    let mut warnings = vec![];
    for (c, w) in traced {
        curves.extend(c);
        warnings.extend(w);
    }
    curves.sort_by(|a, b| {
        let key = |c: &StructureCurve| {
            (
                c.spec.kind,
                c.spec.mode,
                c.spec.level.to_bits(),
                c.spec.other.map(|o| (o.0, o.1.to_bits())),
                c.spec.limit,
                c.spec.end.map(|e| e.0),
            )
        };
        key(a).cmp(&key(b))
    });
    for (i, c) in curves.iter_mut().enumerate() {
        c.id = i;
    }
    Ok(Structure {
        curves,
        untraced,
        warnings,
        notes,
    })
}

fn fmt_q(plane: &Plane, q: [f64; 2]) -> String {
    format!(
        "{} = {}, {} = {}",
        plane.axes[0].as_str(),
        q[0],
        plane.axes[1].as_str(),
        q[1]
    )
}

#[cfg(test)]
mod tests;

/// One row per point of every event curve (`atlas-structure.parquet`): the plane's two
/// coordinates are named after its axes (`b_over_a`, `c_over_b`, `density_ratio`).
pub fn structure_table(plane: &Plane, s: &Structure) -> crate::table::Table {
    use crate::table::{Column, Table};
    let rows: Vec<(&StructureCurve, &StructurePoint)> = s
        .curves
        .iter()
        .flat_map(|c| c.points.iter().map(move |p| (c, p)))
        .collect();
    let mut t = Table::default();
    t.push(
        "curve",
        "id of the event curve",
        Column::I64(rows.iter().map(|r| r.0.id as i64).collect()),
    );
    t.push(
        "kind",
        "fold (a window opens or closes) | crossing (two modes' boundaries swap) | limit \
         (a boundary meets another mode's 2M_i)",
        Column::Str(rows.iter().map(|r| r.0.spec.kind.as_str().into()).collect()),
    );
    t.push(
        "modes",
        "the modes involved (names at the curve's first body), the first condition's first",
        Column::StrList(
            rows.iter()
                .map(|r| r.0.modes.iter().map(|m| m.to_string()).collect())
                .collect(),
        ),
    );
    t.push(
        "level",
        "Tr C of the first condition's boundary (3 or -1)",
        Column::F64(rows.iter().map(|r| r.0.spec.level).collect()),
    );
    t.push(
        "other_level",
        "Tr C of a crossing's second boundary",
        Column::OptF64(rows.iter().map(|r| r.0.spec.other.map(|o| o.1)).collect()),
    );
    t.push(
        "limit",
        "a limit curve's 2M_i",
        Column::OptStr(
            rows.iter()
                .map(|r| r.0.limit_name.map(str::to_string))
                .collect(),
        ),
    );
    t.push(
        "start",
        "how the curve's first point ends it (edge | closed | lost: why | max_steps)",
        Column::Str(rows.iter().map(|r| r.0.start.clone()).collect()),
    );
    t.push(
        "end",
        "how its last point ends it",
        Column::Str(rows.iter().map(|r| r.0.end.clone()).collect()),
    );
    for k in 0..2 {
        t.push(
            plane.axes[k].as_str(),
            "",
            Column::F64(rows.iter().map(|r| r.1.q[k]).collect()),
        );
    }
    t.push(
        "r",
        "P.P/E",
        Column::F64(rows.iter().map(|r| r.1.r).collect()),
    );
    let finite = |v: f64| Some(v).filter(|x| x.is_finite());
    t.push(
        "residual_r",
        "distance in r to the first condition's root (a fold: to the extremum of Tr C in r)",
        Column::OptF64(rows.iter().map(|r| finite(r.1.res_a)).collect()),
    );
    t.push(
        "residual_r_other",
        "distance in r to a crossing's second boundary",
        Column::OptF64(rows.iter().map(|r| r.1.res_b.and_then(finite)).collect()),
    );
    t.push(
        "residual_q",
        "distance to the curve in the plane's unit square (|h|/|grad h|)",
        Column::OptF64(rows.iter().map(|r| finite(r.1.res_q)).collect()),
    );
    t
}

/// One row per event curve (the report's table): its equations, points, ends and
/// largest residuals.
pub fn curves_summary_table(s: &Structure) -> crate::table::Table {
    use crate::table::{Column, Table};
    let c = &s.curves;
    let worst = |f: &dyn Fn(&StructurePoint) -> Option<f64>| -> Vec<Option<f64>> {
        c.iter()
            .map(|c| {
                c.points
                    .iter()
                    .filter_map(f)
                    .filter(|v| v.is_finite())
                    .reduce(f64::max)
            })
            .collect()
    };
    let mut t = Table::default();
    t.push(
        "curve",
        "",
        Column::I64(c.iter().map(|c| c.id as i64).collect()),
    );
    t.push(
        "kind",
        "",
        Column::Str(c.iter().map(|c| c.spec.kind.as_str().into()).collect()),
    );
    t.push(
        "modes",
        "",
        Column::StrList(
            c.iter()
                .map(|c| c.modes.iter().map(|m| m.to_string()).collect())
                .collect(),
        ),
    );
    t.push(
        "limit",
        "",
        Column::OptStr(c.iter().map(|c| c.limit_name.map(str::to_string)).collect()),
    );
    t.push(
        "points",
        "",
        Column::I64(c.iter().map(|c| c.points.len() as i64).collect()),
    );
    t.push(
        "seeds",
        "events of the discovery lines on the curve",
        Column::I64(c.iter().map(|c| c.seeds as i64).collect()),
    );
    t.push(
        "start",
        "",
        Column::Str(c.iter().map(|c| c.start.clone()).collect()),
    );
    t.push(
        "end",
        "",
        Column::Str(c.iter().map(|c| c.end.clone()).collect()),
    );
    t.push(
        "max_residual_r",
        "largest distance in r to either condition's root",
        Column::OptF64(worst(&|p| Some(p.res_a.max(p.res_b.unwrap_or(0.0))))),
    );
    t.push(
        "max_residual_q",
        "largest distance to the curve in the unit square",
        Column::OptF64(worst(&|p| Some(p.res_q))),
    );
    t
}
