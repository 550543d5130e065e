//! Every branch switch along the zone diagram of a body: each planar mode continued as
//! a periodic orbit of the full system over its existence range (less a margin at each
//! end, where the boundaries accumulate), and at each of its branch points and period
//! doublings the new family switched to and continued until it meets a planar mode,
//! leaves the range or fails. A family that ends at another mode's branch point is the
//! one that would start there (the bifurcating branch is symmetric), so that branch
//! point is not switched at again.
//!
//! # The tree
//! The switched families' own branch points and period doublings are switched at again,
//! generation after generation ([`DiagramOptions::depth`], default: until no new family),
//! breadth first. An event is not switched at when the family through it is already
//! known ([`NotSwitched::Reached`]): another family has a branch point or period doubling
//! at the same orbit (same `r` and period: the two families cross there), or started
//! there. At a branch point of a planar mode the two directions of the new branch are
//! mirror images (the out-of-plane component reversed) and one is followed; at a branch
//! point of a switched family both directions are followed (`…@r` and `…@r:2`), the
//! second dropped when it is the mirror image of the first (the same `r` and period
//! point by point). A period doubling's family is the doubled orbit continued (one
//! direction: the other is the same orbit half a period later).
//!
//! # Scale-free
//! Every family is computed on the body's unit body ([`BodyScales`]: the body scaled to
//! the paper's `M_max` and `I_max`) and mapped back, so every option below and every
//! constant of
//! [`ContinuationOptions`] (arclength steps, the period limit, the tolerances in `r`) is
//! relative to the body's scales: scaling the densities or the size of the body (or
//! relabelling its axes) scales every `r` by the same factor and changes nothing else.
//! The switched families run up to the physical bound of the ratio, `r ≤ 2M_max`
//! (`E ≥ P·P/(2M_max)`), unless [`DiagramOptions::switched_r_max`] caps them lower.

use super::{
    BodyScales, ContinuationOptions, EventKind, FamilyEvent, FamilyStart, OrbitError, OrbitFamily,
    StopReason, continue_family, continue_switched,
};
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;

/// Options of [`orbit_diagram`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiagramOptions {
    /// The continuation of every family, in the units of the body's unit body
    /// ([`BodyScales`]: `r` in units of `M_max/M_max°`, times in units of
    /// `√(I_max/I_max°)`, the arclength in those of the unit body's unknowns, where `°` is
    /// the paper's body). Its `r_min`, `r_max` are replaced
    /// by each planar mode's range; the switched families use
    /// `[0, switched_r_max · 2M_max]`.
    pub continuation: ContinuationOptions,
    /// Shooting segments of the planar families (the switched ones inherit them).
    pub segments: usize,
    /// The fraction of each existence range left out at each end, in `(0, 0.5)`.
    /// Default 0.02.
    pub edge: f64,
    /// `r_max` of the switched families as a fraction of `2M_max`, the largest ratio of
    /// any motion, in `(0, 1]`. Default 1 (no cap below the physical bound). A family
    /// that leaves a lower cap stops at a limit ([`DiagramFamily::limit`]).
    pub switched_r_max: f64,
    /// Generations of switched families: 1 switches at the planar modes' events only, 2
    /// also at those families' events, and so on. Default `usize::MAX` (until no new
    /// family). Events left by the limit are listed ([`NotSwitched::Depth`]).
    pub depth: usize,
    /// Families at most, the planar modes included (≥ 1): a bound on the work. Default
    /// 64. Events left by it are listed ([`NotSwitched::Budget`]).
    pub max_families: usize,
}

impl Default for DiagramOptions {
    fn default() -> Self {
        Self {
            continuation: ContinuationOptions {
                max_points: 400,
                ..ContinuationOptions::default()
            },
            segments: 4,
            edge: 0.02,
            switched_r_max: 1.0,
            depth: usize::MAX,
            max_families: 64,
        }
    }
}

/// Why an event of a family (a branch point or period doubling) was not switched at.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum NotSwitched {
    /// The family through it is known: the named one crosses there (a branch point or
    /// period doubling of its own at the same orbit), started there, or ended there (a
    /// bridge from another planar mode).
    Reached(String),
    /// Not located: the test function there (`ℓ + 1/ℓ ∓ 2`) is this far from 0, above
    /// [`LOCATED`] (the corrector failed inside the bracket, or the test changed sign
    /// through a pole, not a zero): switching there would start from a point off the
    /// branch point.
    Unlocated(f64),
    /// [`DiagramOptions::depth`] reached.
    Depth,
    /// [`DiagramOptions::max_families`] reached.
    Budget,
}

impl NotSwitched {
    /// One line: `reached by F`, `depth limit`, `family budget`.
    pub fn describe(&self) -> String {
        match self {
            Self::Reached(f) => format!("the family through it is {f}"),
            Self::Unlocated(t) => format!("not located (test function {t:.3e} there)"),
            Self::Depth => "depth limit reached".into(),
            Self::Budget => "family budget (max_families) reached".into(),
        }
    }
}

/// One family of the diagram.
#[derive(Clone, Debug)]
pub struct DiagramFamily {
    /// `T_c` for a planar mode; `T_c/branch_point@2.2705339691` for the family switched
    /// to at that event (`period_doubling@…` for a period-doubled one).
    pub name: String,
    /// The family it branched from.
    pub parent: Option<String>,
    /// The family, or why it could not be computed (the error carries the residual).
    pub result: Result<OrbitFamily, OrbitError>,
    /// Whether its `r` range was a cap (a user's `r_min`/`r_max`, a
    /// [`DiagramOptions::switched_r_max`] below 1) rather than the family's own range (a
    /// planar mode's existence range less the edges, or `[0, 2M_max]`): leaving a cap is
    /// a limit, leaving its own range is its end.
    pub r_capped: bool,
    /// The generation: 0 for a planar mode (or a family started from an orbit), 1 for a
    /// family switched at a planar mode's event, and so on.
    pub depth: usize,
    /// The event of the parent (an index into its `events`) this family was switched
    /// at.
    pub switched_at: Option<usize>,
    /// The events of this family (indices into its `events`) that were not switched at,
    /// and why.
    pub not_switched: Vec<(usize, NotSwitched)>,
    /// Its end when it is a homoclinic limit (see [`Homoclinic`]).
    pub homoclinic: Option<Homoclinic>,
}

/// A family that ends by approaching a planar mode's separatrix `r = 2M_i` with its
/// period growing without bound (an orbit homoclinic to the rotation about axis `i`).
/// Recognised when, where the continuation stopped (at a limit: its points, its period
/// bound or a corrector that fails as the orbits lengthen), the last `r` is within
/// [`HOMOCLINIC_R`] (relative) of `2M_i`, the period there is at least
/// [`HOMOCLINIC_GROWTH`] times the family's shortest, and over the last 5 points the
/// period did not decrease while `r` approached `2M_i` (near a separatrix the period
/// grows like `−ln|r − 2M_i|`, slowly: on the body `1, 0.9, 0.8, ρs = 2` a family from
/// `F_ac` reaches 124 (from 53) at `|r − 2M_a| = 9e-4` and 163 at `3e-5`). Only
/// separatrices of the planar modes are recognised.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Homoclinic {
    /// The axis `i` (0, 1, 2 for `a, b, c`).
    pub axis: usize,
    /// `2M_i` (in the body's units).
    pub r: f64,
    /// The period at the family's last point (at `E = 1`, in the body's units).
    pub period: f64,
}

/// See [`Homoclinic`].
pub const HOMOCLINIC_R: f64 = 1e-3;
/// See [`Homoclinic`].
pub const HOMOCLINIC_GROWTH: f64 = 2.0;

impl Homoclinic {
    /// The homoclinic end of `fam` on `body` (both in the same units), if it is one.
    pub fn of(body: &Body, fam: &OrbitFamily) -> Option<Self> {
        if matches!(
            fam.stop,
            StopReason::MetPlanarMode(_) | StopReason::RangeLeft
        ) {
            return None;
        }
        let pts = &fam.points;
        let n = pts.len();
        if n < 6 {
            return None;
        }
        let last = &pts[n - 1];
        let shortest = pts.iter().map(|p| p.period).fold(f64::INFINITY, f64::min);
        let growing = pts[n - 6..].windows(2).all(|w| w[1].period >= w[0].period);
        if !(growing && last.period >= HOMOCLINIC_GROWTH * shortest) {
            return None;
        }
        let m = body.m_diag();
        (0..3).find_map(|i| {
            let r = 2.0 * m[i];
            let nearer = pts[n - 6..]
                .windows(2)
                .all(|w| (w[1].r - r).abs() <= (w[0].r - r).abs());
            (nearer && (last.r - r).abs() <= HOMOCLINIC_R * r).then_some(Self {
                axis: i,
                r,
                period: last.period,
            })
        })
    }

    /// `homoclinic: the period grows without bound (163 at r = …) as r → 2M_a = …`.
    pub fn describe(&self) -> String {
        format!(
            "homoclinic: the period grows without bound ({:.4} at the last point) as r → 2M_{} = {:.10}",
            self.period,
            ["a", "b", "c"][self.axis],
            self.r
        )
    }
}

/// How a family of the diagram ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FamilyStatus {
    /// It reached its end: it met a planar mode, or left its own `r` range.
    Ok,
    /// It stopped at a limit: the points budget, the period limit, an `r` cap, or a
    /// corrector that failed down to the smallest step ([`DiagramFamily::limit`]).
    Limit,
    /// It could not start.
    Failed,
}

impl FamilyStatus {
    /// `ok`, `limit`, `failed` (the `status` of the families in the tables).
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::Limit => "limit",
            Self::Failed => "failed",
        }
    }
}

impl DiagramFamily {
    /// A family with no parent (a planar mode, or one continued from an orbit): depth 0,
    /// no events left out.
    pub fn root(name: String, result: Result<OrbitFamily, OrbitError>, r_capped: bool) -> Self {
        Self {
            name,
            parent: None,
            result,
            r_capped,
            depth: 0,
            switched_at: None,
            not_switched: Vec::new(),
            homoclinic: None,
        }
    }

    /// How the family ended, as one line: the homoclinic limit, or the stop reason.
    pub fn end(&self) -> Option<String> {
        let fam = self.result.as_ref().ok()?;
        Some(match &self.homoclinic {
            Some(h) => h.describe(),
            None => fam.stop.describe(),
        })
    }

    /// Why the family stopped short of its end, as one line (`None` when it reached it
    /// or could not start).
    pub fn limit(&self) -> Option<String> {
        let fam = self.result.as_ref().ok()?;
        let last = fam.points.last().map_or(f64::NAN, |p| p.r);
        if self.homoclinic.is_some() {
            return None;
        }
        let what = match &fam.stop {
            StopReason::MetPlanarMode(_) => return None,
            StopReason::RangeLeft if !self.r_capped => return None,
            s => s.describe(),
        };
        Some(format!(
            "{}: stopped at a limit after {} point(s), at r = {last}: {what}",
            self.name,
            fam.points.len()
        ))
    }

    /// How the family ended (see [`FamilyStatus`]).
    pub fn status(&self) -> FamilyStatus {
        match (&self.result, self.limit()) {
            (Err(_), _) => FamilyStatus::Failed,
            (Ok(_), Some(_)) => FamilyStatus::Limit,
            (Ok(_), None) => FamilyStatus::Ok,
        }
    }
}

/// The families of the zone diagram of `body` (see the module docs).
pub fn orbit_diagram(body: &Body, opts: &DiagramOptions) -> Result<Vec<DiagramFamily>, OrbitError> {
    if !(opts.edge > 0.0 && opts.edge < 0.5) {
        return Err(OrbitError::InvalidInput {
            name: "edge",
            reason: format!("{} (allowed 0 < edge < 0.5)", opts.edge),
        });
    }
    if !(opts.switched_r_max > 0.0 && opts.switched_r_max <= 1.0) {
        return Err(OrbitError::InvalidInput {
            name: "switched_r_max",
            reason: format!(
                "{} (allowed 0 < switched_r_max ≤ 1, a fraction of 2·M_max)",
                opts.switched_r_max
            ),
        });
    }
    if opts.max_families < 1 {
        return Err(OrbitError::InvalidInput {
            name: "max_families",
            reason: "0 (allowed ≥ 1)".into(),
        });
    }
    opts.continuation.validate()?;
    let scales = BodyScales::of(body);
    let unit = scales.unit_body(body)?;
    let back = |r: Result<OrbitFamily, OrbitError>| r.map(|f| scales.family_from_unit(f));
    let mut out: Vec<DiagramFamily> = Vec::new();
    // the families on the unit body, parallel to `out`
    let mut fams: Vec<Option<OrbitFamily>> = Vec::new();
    for mode in Mode::ALL {
        let (lo, hi) = mode.existence(&unit);
        if !(hi > lo) {
            continue;
        }
        let (a, b) = (lo + opts.edge * (hi - lo), hi - opts.edge * (hi - lo));
        let c = ContinuationOptions {
            r_min: a,
            r_max: b,
            ..opts.continuation
        };
        let fam = FamilyStart::planar(&unit, mode, a, opts.segments, 1.0, &c)
            .and_then(|s| continue_family(&unit, &s, &c));
        fams.push(fam.clone().ok());
        out.push(DiagramFamily::root(mode.name(&unit), back(fam), false));
    }
    let planar = out.len();
    // branch points of planar modes already reached from the other side, as (mode, r of
    // the unit body, the family that reached it)
    let mut reached: Vec<(String, f64, String)> = Vec::new();
    // the largest ratio of any motion at E = 1 is 2M_max: 2M_max° on the unit body
    let sw = ContinuationOptions {
        r_min: 0.0,
        r_max: 2.0 * BodyScales::reference().0 * opts.switched_r_max,
        ..opts.continuation
    };
    let mut queue: std::collections::VecDeque<usize> = (0..planar).collect();
    while let Some(fi) = queue.pop_front() {
        let Some(fam) = fams[fi].clone() else {
            continue;
        };
        let name = out[fi].name.clone();
        let depth = out[fi].depth;
        for (ei, e) in fam.events.iter().enumerate() {
            if e.kind == EventKind::Fold {
                continue;
            }
            let by = if fi < planar && e.kind == EventKind::BranchPoint {
                reached
                    .iter()
                    .find(|(m, r, _)| *m == name && (r - e.point.r).abs() <= SAME_R)
                    .map(|x| x.2.clone())
            } else {
                None
            }
            .or_else(|| through(&fams, &out, fi, e));
            if let Some(by) = by {
                out[fi].not_switched.push((ei, NotSwitched::Reached(by)));
                continue;
            }
            let test = match e.kind {
                EventKind::PeriodDoubling => e.point.multipliers.pair_sum + 2.0,
                _ => e.point.multipliers.pair_sum - 2.0,
            };
            if !(test.abs() <= LOCATED) {
                out[fi]
                    .not_switched
                    .push((ei, NotSwitched::Unlocated(test)));
                continue;
            }
            if depth.saturating_add(1) > opts.depth {
                out[fi].not_switched.push((ei, NotSwitched::Depth));
                continue;
            }
            // a planar mode's new branch and a period-doubled orbit: one direction (the
            // other is the mirror image, or the same orbit half a period later)
            let sides: &[f64] = if fi < planar || e.kind == EventKind::PeriodDoubling {
                &[1.0]
            } else {
                &[1.0, -1.0]
            };
            let label = format!("{name}/{}@{:.10}", e.kind.as_str(), e.point.r * scales.mass);
            for (k, side) in sides.iter().enumerate() {
                if out.len() >= opts.max_families {
                    out[fi].not_switched.push((ei, NotSwitched::Budget));
                    break;
                }
                let result = continue_switched(&unit, &fam, e, *side, &sw);
                // the second direction after the first (just pushed, `None` if it failed)
                if k == 1
                    && let (Some(Some(a)), Ok(b)) = (fams.last(), &result)
                    && mirror(a, b)
                {
                    continue;
                }
                let child = if k == 0 {
                    label.clone()
                } else {
                    format!("{label}:2")
                };
                if let Ok(f) = &result
                    && let StopReason::MetPlanarMode(m) = &f.stop
                    && let Some(last) = f.events.last()
                {
                    reached.push((m.clone(), last.point.r, child.clone()));
                }
                fams.push(result.clone().ok());
                out.push(DiagramFamily {
                    name: child,
                    parent: Some(name.clone()),
                    result: back(result),
                    r_capped: opts.switched_r_max < 1.0,
                    depth: depth + 1,
                    switched_at: Some(ei),
                    not_switched: Vec::new(),
                    homoclinic: None,
                });
                queue.push_back(out.len() - 1);
            }
        }
    }
    for f in &mut out {
        f.homoclinic = f
            .result
            .as_ref()
            .ok()
            .and_then(|fam| Homoclinic::of(body, fam));
    }
    Ok(out)
}

/// Two orbits of the unit body are one when their `r` agree to this (the events are
/// located to `1e-12` in arclength; families that cross meet to the corrector's
/// tolerance) …
const SAME_R: f64 = 1e-6;
/// … and their periods to this, relative.
const SAME_PERIOD: f64 = 1e-6;

/// Whether `(r, period)` are those of the orbit `(r0, period0)` (see [`SAME_R`]).
fn same_orbit(r: f64, period: f64, r0: f64, period0: f64) -> bool {
    (r - r0).abs() <= SAME_R && (period - period0).abs() <= SAME_PERIOD * period0.abs()
}

/// The known family through the event `e` of family `fi`, if any: one that crosses there
/// (a branch point or period doubling of its own at the same orbit) or started there (a
/// period-doubled family starts at twice the period).
fn through(
    fams: &[Option<OrbitFamily>],
    out: &[DiagramFamily],
    fi: usize,
    e: &FamilyEvent,
) -> Option<String> {
    let (r, t) = (e.point.r, e.point.period);
    fams.iter().zip(out).enumerate().find_map(|(j, (f, d))| {
        let f = f.as_ref()?;
        if j == fi {
            return None;
        }
        let crosses = f
            .events
            .iter()
            .any(|x| x.kind != EventKind::Fold && same_orbit(x.point.r, x.point.period, r, t));
        let start = f.points.first().is_some_and(|p| {
            d.parent.is_some()
                && (same_orbit(p.r, p.period, r, t) || same_orbit(p.r, p.period, r, 2.0 * t))
        });
        (crosses || start).then(|| d.name.clone())
    })
}

/// Whether the family `b` (the second direction of a switch) is the mirror image of `a`:
/// the same `r`, period and out-of-plane amplitude point by point over their common
/// first points (mirror images are the same computation with signs reversed).
fn mirror(a: &OrbitFamily, b: &OrbitFamily) -> bool {
    let n = a.points.len().min(b.points.len()).min(8);
    n >= 2
        && a.points[..n].iter().zip(&b.points[..n]).all(|(p, q)| {
            same_orbit(q.r, q.period, p.r, p.period)
                && (p.planar.amplitude - q.planar.amplitude).abs() <= 1e-6
        })
}

/// Events whose test function (`ℓ + 1/ℓ ∓ 2`) is within this of 0 are located (they are
/// located to `1e-12` in arclength: measured `≤ 1e-9` on the paper's body's tree, while
/// the events where the location failed are off by `1e-4` and more).
pub const LOCATED: f64 = 1e-6;
