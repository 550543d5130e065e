//! Every branch switch along the zone diagram of a body: each planar mode continued as
//! a periodic orbit of the full system over its existence range (less a margin at each
//! end, where the boundaries accumulate), and at each of its branch points and period
//! doublings the new family switched to and continued until it meets a planar mode,
//! leaves the range or fails. A family that ends at another mode's branch point is the
//! one that would start there (the bifurcating branch is symmetric), so that branch
//! point is not switched at again.

use super::{
    ContinuationOptions, EventKind, FamilyStart, OrbitError, OrbitFamily, StopReason,
    continue_family,
};
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;

/// Options of [`orbit_diagram`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiagramOptions {
    /// The continuation of every family (its `r_min`, `r_max` are replaced by each
    /// planar mode's range; the switched families use `[0, switched_r_max]`).
    pub continuation: ContinuationOptions,
    /// Shooting segments of the planar families (the switched ones inherit them).
    pub segments: usize,
    /// The fraction of each existence range left out at each end, in `(0, 0.5)`.
    /// Default 0.02.
    pub edge: f64,
    /// `r_max` of the switched families. Default 10.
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
            switched_r_max: 10.0,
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
}

/// The families of the zone diagram of `body` (see the module docs).
pub fn orbit_diagram(body: &Body, opts: &DiagramOptions) -> Result<Vec<DiagramFamily>, OrbitError> {
    if !(opts.edge > 0.0 && opts.edge < 0.5) {
        return Err(OrbitError::InvalidInput {
            name: "edge",
            reason: format!("{} (allowed 0 < edge < 0.5)", opts.edge),
        });
    }
    opts.continuation.validate()?;
    let mut out = Vec::new();
    let mut planar = Vec::new();
    for mode in Mode::ALL {
        let (lo, hi) = mode.existence(body);
        if !(hi > lo) {
            continue;
        }
        let (a, b) = (lo + opts.edge * (hi - lo), hi - opts.edge * (hi - lo));
        let c = ContinuationOptions {
            r_min: a,
            r_max: b,
            ..opts.continuation
        };
        let fam = FamilyStart::planar(body, mode, a, opts.segments, 1.0, &c)
            .and_then(|s| continue_family(body, &s, &c));
        planar.push((mode.name(body), fam.clone().ok()));
        out.push(DiagramFamily {
            name: mode.name(body),
            parent: None,
            result: fam,
        });
    }
    // branch points already reached from the other side, as (mode, r)
    let mut reached: Vec<(String, f64)> = Vec::new();
    let sw = ContinuationOptions {
        r_min: 0.0,
        r_max: opts.switched_r_max,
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
            let child = format!("{name}/{}@{:.10}", e.kind.as_str(), e.point.r);
            let result = FamilyStart::switch(body, fam, e, 1.0, &sw)
                .and_then(|s| continue_family(body, &s, &sw));
            if let Ok(f) = &result
                && let StopReason::MetPlanarMode(m) = &f.stop
                && let Some(last) = f.events.last()
            {
                reached.push((m.clone(), last.point.r));
            }
            out.push(DiagramFamily {
                name: child,
                parent: Some(name.clone()),
                result,
            });
        }
    }
    Ok(out)
}
