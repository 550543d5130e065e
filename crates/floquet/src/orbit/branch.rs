//! Starting points of a continuation: a planar mode (closed form), an orbit found by
//! shooting, and branch switching at a located branch point or period doubling.
//!
//! # Branch switching
//! At a simple branch point the Jacobian `J` of the shooting system (one column more
//! than rows, `r` included) has a two-dimensional kernel: the old branch's tangent `τ`
//! and the new branch's direction. The bordered matrix `[J; τᵀ]` is then singular with
//! the new direction `v ⊥ τ` as its kernel, found by two steps of inverse iteration
//! (the located point is within the location tolerance of the singular one, so the
//! near-null vector dominates). The new family starts at the branch point with tangent
//! `±v`. At a period doubling the orbit traversed twice has a multiplier `(−1)² = 1`:
//! the same construction on the doubled system (segments repeated, period doubled)
//! gives the period-doubled family.

use super::continuation::{Ctx, FamilyEvent, FamilyStart, OrbitFamily, phase_at};
use super::multiple::segment_states;
use super::system::{Layout, Targets, solve_dense};
use super::{
    ContinuationOptions, EventKind, OrbitError, PeriodicOrbit, StopReason, continue_family,
};
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::{Mode, PlanarOrbit};

fn unit(mut v: Vec<f64>) -> Vec<f64> {
    let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    v.iter_mut().for_each(|x| *x /= n);
    v
}

/// The unit tangent with a positive `r` component (`direction` = +1) or negative (−1) at
/// a solved `z` of `ctx`.
fn tangent_along_r(ctx: &Ctx<'_>, z: &[f64], direction: f64) -> Result<Vec<f64>, OrbitError> {
    let phase = phase_at(ctx.body, &ctx.layout.state(z, 0));
    let ev = ctx.eval(z, &phase)?;
    let n = z.len();
    let mut er = vec![0.0; n];
    er[n - 1] = direction.signum();
    Ctx::tangent(&ev.jac, &er)
        .ok_or_else(|| OrbitError::Degenerate("singular tangent system at the start".into()))
}

impl FamilyStart {
    /// The planar mode `mode` at `r` (`E = 1`, `L·P = 0`), `segments` shooting segments,
    /// continued towards larger `r` (`direction > 0`) or smaller.
    pub fn planar(
        body: &Body,
        mode: Mode,
        r: f64,
        segments: usize,
        direction: f64,
        opts: &ContinuationOptions,
    ) -> Result<Self, OrbitError> {
        check_segments(segments)?;
        let orbit = PlanarOrbit::new(body, mode, r, 1.0).map_err(|e| OrbitError::InvalidInput {
            name: "mode",
            reason: e.to_string(),
        })?;
        let layout = Layout::equal(segments);
        let mut z = Vec::with_capacity(6 * segments + 5);
        let mut t = 0.0;
        for th in &layout.theta {
            z.extend(orbit.state_at(t));
            t += th * orbit.period;
        }
        z.extend([orbit.period, 0.0, 0.0, 0.0, r]);
        let ctx = Ctx {
            body,
            layout,
            targets: Targets::Family { c: 0.0 },
            opts: *opts,
        };
        let tangent = tangent_along_r(&ctx, &z, direction)?;
        Ok(Self {
            layout: ctx.layout,
            z,
            tangent,
            c: 0.0,
            switched: false,
        })
    }

    /// A periodic orbit (any energy: scaled to `E = 1`), continued towards larger `r`
    /// (`direction > 0`) or smaller, at its own `c = L·P/(|P|√E)`.
    pub fn orbit(
        body: &Body,
        orbit: &PeriodicOrbit,
        segments: usize,
        direction: f64,
        opts: &ContinuationOptions,
    ) -> Result<Self, OrbitError> {
        check_segments(segments)?;
        let inv = orbit.invariants;
        let s = 1.0 / inv.energy.sqrt();
        let x = orbit.x0.map(|v| s * v);
        let period = orbit.period / s;
        let r = inv.p_dot_p / inv.energy;
        let c = inv.l_dot_p / (inv.p_dot_p.sqrt() * inv.energy.sqrt());
        let layout = Layout::equal(segments);
        let states = segment_states(body, &x, period, &layout, &opts.orbit)?;
        let mut z: Vec<f64> = states.iter().flatten().copied().collect();
        z.extend([period, 0.0, 0.0, 0.0, r]);
        let ctx = Ctx {
            body,
            layout,
            targets: Targets::Family { c },
            opts: *opts,
        };
        // re-solve at fixed r (the scaled states carry the shooting's small errors)
        let n = z.len();
        let mut er = vec![0.0; n];
        er[n - 1] = 1.0;
        let phase = phase_at(body, &x);
        let (z, _, _) = ctx.correct(&z, &er, &phase)?;
        let tangent = tangent_along_r(&ctx, &z, direction)?;
        Ok(Self {
            layout: ctx.layout,
            z,
            tangent,
            c,
            switched: false,
        })
    }

    /// The new family at a branch point or period doubling of `family` (the event
    /// `event`), leaving on the side `side` (+1 or −1) of the new direction.
    pub fn switch(
        body: &Body,
        family: &OrbitFamily,
        event: &FamilyEvent,
        side: f64,
        opts: &ContinuationOptions,
    ) -> Result<Self, OrbitError> {
        let (layout, z, tau) = match event.kind {
            EventKind::BranchPoint => (
                family.layout.clone(),
                event.point.z.clone(),
                event.point.tangent.clone(),
            ),
            EventKind::PeriodDoubling => (
                family.layout.doubled(),
                family.layout.double_z(&event.point.z, 2.0),
                unit(family.layout.double_z(&event.point.tangent, 2.0)),
            ),
            EventKind::Fold => {
                return Err(OrbitError::InvalidInput {
                    name: "event",
                    reason: "a fold has no other branch to switch to".into(),
                });
            }
        };
        let ctx = Ctx {
            body,
            layout,
            targets: Targets::Family { c: family.c },
            opts: *opts,
        };
        let phase = phase_at(body, &ctx.layout.state(&z, 0));
        let ev = ctx.eval(&z, &phase)?;
        let a = Ctx::bordered(&ev.jac, &tau);
        let singular = || OrbitError::Degenerate("the bordered matrix is exactly singular".into());
        let mut w = unit((0..z.len()).map(|k| 1.0 + 0.1 * k as f64).collect());
        for _ in 0..3 {
            w = unit(solve_dense(a.clone(), w).ok_or_else(singular)?);
        }
        // project off τ (exactly orthogonal in exact arithmetic)
        let p: f64 = w.iter().zip(&tau).map(|(x, t)| x * t).sum();
        let v = unit(w.iter().zip(&tau).map(|(x, t)| x - p * t).collect());
        let sign = side.signum();
        Ok(Self {
            layout: ctx.layout,
            z,
            tangent: v.iter().map(|x| sign * x).collect(),
            c: family.c,
            switched: true,
        })
    }
}

/// The family switched to at `event` of `family` ([`FamilyStart::switch`], leaving on
/// the side `side`), continued ([`continue_family`]); an error if its first step jumped
/// to another branch.
///
/// A switched family whose first step lands farther from the event than the step
/// (`‖z₁ − z₀‖ > 1.25·Δs`; on the branch it is `Δs` up to the curvature's `O(Δs²)`)
/// jumped: the corrector converged elsewhere (as from a point off a branch point), and
/// the family is not the one branching there.
pub fn continue_switched(
    body: &Body,
    family: &OrbitFamily,
    event: &FamilyEvent,
    side: f64,
    opts: &ContinuationOptions,
) -> Result<OrbitFamily, OrbitError> {
    let start = FamilyStart::switch(body, family, event, side, opts)?;
    let f = continue_family(body, &start, opts)?;
    if let [p0, p1, ..] = f.points.as_slice() {
        let dz =
            p0.z.iter()
                .zip(&p1.z)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt();
        let ds = p1.s - p0.s;
        if dz > 1.25 * ds {
            return Err(OrbitError::Degenerate(format!(
                "the switch jumped to another branch: the first point is {dz:.3e} from the \
                 event for a step of {ds:.3e} (at r = {:.10})",
                p1.r
            )));
        }
    }
    Ok(f)
}

fn check_segments(segments: usize) -> Result<(), OrbitError> {
    if !(1..=200).contains(&segments) {
        return Err(OrbitError::InvalidInput {
            name: "segments",
            reason: format!("{segments} (allowed 1 ≤ segments ≤ 200)"),
        });
    }
    Ok(())
}

/// The points a [`scan_planar`] may take at most: a bound on its work, not a budget of
/// kept points. Scanning a window of `r` with steps of at most a quarter of the window
/// takes a few points (`T_c` of the paper's body over `2.2705 ± 0.01`: 8 points, at
/// `rtol = 1e-13`); the bound allows 500 times that.
pub const SCAN_MAX_POINTS: usize = 4000;

/// The planar mode `mode` continued over `r ∈ [r_lo, r_hi]` (`E = 1`, `segments`
/// shooting segments) to find its events (branch points, period doublings): the scan
/// behind starting a family at a mode's stability boundary.
///
/// Which events exist in the window does not depend on `opts.max_points` (the budget
/// of the families that are kept): the scan uses [`SCAN_MAX_POINTS`] instead, and steps
/// of at most `(r_hi − r_lo)/4` (and `opts.ds`, `opts.ds_max`). It ends when `r` leaves
/// the window; a scan that ends otherwise before covering it (the corrector failed, or
/// the bound was reached) is an error naming where it stopped, never "no event".
pub fn scan_planar(
    body: &Body,
    mode: Mode,
    r_lo: f64,
    r_hi: f64,
    segments: usize,
    opts: &ContinuationOptions,
) -> Result<OrbitFamily, OrbitError> {
    if !(r_lo.is_finite() && r_hi.is_finite() && r_lo < r_hi) {
        return Err(OrbitError::InvalidInput {
            name: "r_range",
            reason: format!("[{r_lo}, {r_hi}] (allowed r_lo < r_hi, finite)"),
        });
    }
    let step = 0.25 * (r_hi - r_lo);
    let o = ContinuationOptions {
        r_min: r_lo,
        r_max: r_hi,
        ds: opts.ds.min(step),
        ds_min: opts.ds_min.min(opts.ds.min(step)),
        ds_max: opts.ds_max.min(step),
        max_points: SCAN_MAX_POINTS,
        // a planar family has no pitchfork with itself: cover the whole window
        stop_at_planar: false,
        ..*opts
    };
    let start = FamilyStart::planar(body, mode, r_lo, segments, 1.0, &o)?;
    let family = continue_family(body, &start, &o)?;
    match &family.stop {
        StopReason::RangeLeft => Ok(family),
        stop => Err(OrbitError::ScanIncomplete {
            mode: mode.name(body),
            r_lo,
            r_hi,
            r: family.points.last().map_or(r_lo, |p| p.r),
            points: family.points.len(),
            stop: stop.describe(),
        }),
    }
}
