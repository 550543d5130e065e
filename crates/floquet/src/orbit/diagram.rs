//! Every branch switch along the zone diagram of a body: each planar mode continued as
//! a periodic orbit of the full system over its existence range (less a margin at each
//! end, where the boundaries accumulate), and at each of its branch points and period
//! doublings the new family switched to and continued until it meets a planar mode,
//! leaves the range or fails. A family that ends at another mode's branch point is the
//! one that would start there (the bifurcating branch is symmetric), so that branch
//! point is not switched at again.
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
    BodyScales, ContinuationOptions, EventKind, FamilyStart, OrbitError, OrbitFamily, StopReason,
    continue_family,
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
    /// Why the family stopped short of its end, as one line (`None` when it reached it
    /// or could not start).
    pub fn limit(&self) -> Option<String> {
        let fam = self.result.as_ref().ok()?;
        let last = fam.points.last().map_or(f64::NAN, |p| p.r);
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
    opts.continuation.validate()?;
    let scales = BodyScales::of(body);
    let unit = scales.unit_body(body)?;
    let back = |r: Result<OrbitFamily, OrbitError>| r.map(|f| scales.family_from_unit(f));
    let mut out = Vec::new();
    let mut planar = Vec::new();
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
        planar.push((mode.name(&unit), fam.clone().ok()));
        out.push(DiagramFamily {
            name: mode.name(&unit),
            parent: None,
            result: back(fam),
            r_capped: false,
        });
    }
    // branch points already reached from the other side, as (mode, r) of the unit body
    let mut reached: Vec<(String, f64)> = Vec::new();
    // the largest ratio of any motion at E = 1 is 2M_max: 2M_max° on the unit body
    let sw = ContinuationOptions {
        r_min: 0.0,
        r_max: 2.0 * BodyScales::reference().0 * opts.switched_r_max,
        ..opts.continuation
    };
    for (name, fam) in &planar {
        let Some(fam) = fam else { continue };
        for e in &fam.events {
            if e.kind == EventKind::Fold {
                continue;
            }
            let seen = reached
                .iter()
                .any(|(m, r)| m == name && (r - e.point.r).abs() <= 1e-6);
            if seen && e.kind == EventKind::BranchPoint {
                continue;
            }
            let child = format!("{name}/{}@{:.10}", e.kind.as_str(), e.point.r * scales.mass);
            let result = FamilyStart::switch(&unit, fam, e, 1.0, &sw)
                .and_then(|s| continue_family(&unit, &s, &sw));
            if let Ok(f) = &result
                && let StopReason::MetPlanarMode(m) = &f.stop
                && let Some(last) = f.events.last()
            {
                reached.push((m.clone(), last.point.r));
            }
            out.push(DiagramFamily {
                name: child,
                parent: Some(name.clone()),
                result: back(result),
                r_capped: opts.switched_r_max < 1.0,
            });
        }
    }
    Ok(out)
}
