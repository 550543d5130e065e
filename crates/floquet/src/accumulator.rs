//! The monodromy accumulator: the segments of one monodromy (resynchronized with the
//! closed-form orbit, bounded in growth), their product and inverse, and the symmetry
//! folds that build `C` from the integrated part of the period.

use crate::classify::growth_from_trace;
use crate::mat3::{adjugate3, det3, exp_or_one, max_abs, mul3, rescale};
use crate::monodromy::Setup;
use crate::symmetry::{S_REV, conj};
use crate::{
    FloquetError, FloquetOptions, FloquetResult, Stability, TRACE_TOL_FACTOR,
    multipliers_from_trace,
};
use kirchhoff_dynamics::ode::{OdeError, OdeStats, StepBudget};
use kirchhoff_dynamics::planar::PlanarOrbit;

/// One monodromy in progress: the segments integrated so far and the next one. The
/// scalar driver ([`monodromy`](crate::monodromy())) and the lane driver
/// ([`evaluate_batch`](crate::evaluate_batch)) run the same
/// segments through it.
pub(crate) struct Accumulator<'a> {
    setup: &'a Setup,
    /// The orbit integrated (at `E = 1` from [`evaluate`](crate::evaluate)).
    orbit: &'a PlanarOrbit,
    /// The orbit reported in the result, whose period gives `λ` (`orbit` scaled to the
    /// requested energy).
    report_orbit: &'a PlanarOrbit,
    rtol: f64,
    t_span: f64,
    n_sync: u32,
    base0: [f64; 3],
    pscale: f64,
    /// Φ over the integrated span (scaled by `e^{ls_phi}`) and, with the symmetries, its
    /// inverse (scaled by `e^{ls_inv}`), both as products of segment matrices.
    phi_acc: [[f64; 3]; 3],
    ls_phi: f64,
    inv_acc: [[f64; 3]; 3],
    ls_inv: f64,
    det_prod: f64,
    stats: OdeStats,
    /// The point's work budget ([`FloquetOptions::max_steps`]), shared by the segments.
    budget: StepBudget,
    segments: u32,
    closure_error: f64,
    /// Start of the next segment.
    t: f64,
    k_sync: u32,
    /// Initial step of the next segment (0: automatic), the previous one's `h_next`.
    pub(crate) h_init: f64,
}

/// The first step of a monodromy: a fraction of the integrated span that shrinks like
/// `rtol^(1/8)` (the method's order), `t_span/9` at `rtol = 1e-10`. The steps the
/// controller settles on are `t_span/5 … t_span/9` over every mode's range at that
/// tolerance, while Hairer's automatic guess starts 5–8× smaller and costs a step to
/// grow out of; a first step that is too long is rejected and shortened like any other.
/// Measured on bench/peers/points.json (median RHS evaluations per point at rtol 1e-8,
/// 1e-10, 1e-12): automatic 74, 110, 170; `t_span/5` 66, 108, 168; `t_span/9` 61, 97,
/// 157; `t_span/14` 61, 97, 163.
fn initial_step(t_span: f64, rtol: f64) -> f64 {
    let x: f64 = rtol / 1e-10;
    t_span / 9.0 * x.sqrt().sqrt().sqrt()
}

const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

impl<'a> Accumulator<'a> {
    pub(crate) fn new(
        setup: &'a Setup,
        orbit: &'a PlanarOrbit,
        report_orbit: &'a PlanarOrbit,
        opts: &FloquetOptions,
    ) -> Self {
        let t_span = orbit.period / f64::from(setup.fold);
        let base0 = orbit.in_plane_at(0.0);
        Self {
            setup,
            orbit,
            report_orbit,
            rtol: opts.rtol,
            t_span,
            n_sync: opts.resync.div_ceil(setup.fold).max(1),
            base0,
            pscale: orbit.p.max(base0[2].abs()),
            phi_acc: IDENTITY,
            ls_phi: 0.0,
            inv_acc: IDENTITY,
            ls_inv: 0.0,
            det_prod: 1.0,
            stats: OdeStats::default(),
            // (validated options: max_steps >= 1)
            budget: StepBudget::new(opts.max_steps.max(1)).expect("max_steps >= 1"),
            segments: 0,
            closure_error: 0.0,
            t: 0.0,
            k_sync: 1,
            h_init: initial_step(t_span, opts.rtol),
        }
    }

    fn checkpoint(&self, k: u32) -> f64 {
        if k >= self.n_sync {
            self.t_span
        } else {
            self.t_span * f64::from(k) / f64::from(self.n_sync)
        }
    }

    /// The next segment `(t0, y0, t_end)`, or `None` once the span is covered. Each
    /// segment starts on the closed-form orbit, so that integration error of the base
    /// orbit, amplified near the saddles of the in-plane flow, cannot accumulate; it ends
    /// at the next checkpoint or once Φ has grown by `max_segment_growth`.
    pub(crate) fn next_segment(&mut self) -> Option<(f64, [f64; 12], f64)> {
        if !(self.t < self.t_span) {
            return None;
        }
        while self.k_sync < self.n_sync && self.checkpoint(self.k_sync) <= self.t {
            self.k_sync += 1;
        }
        let mut y = [0.0; 12];
        y[..3].copy_from_slice(&if self.t == 0.0 {
            self.base0
        } else {
            self.orbit.in_plane_at(self.t)
        });
        for n in 0..3 {
            y[3 + 4 * n] = 1.0;
        }
        Some((self.t, y, self.checkpoint(self.k_sync)))
    }

    /// The `max_steps` of the next segment: what is left of the point's budget, or the
    /// point's [`FloquetError::WorkBudget`] when nothing is.
    pub(crate) fn segment_max_steps(&self) -> Result<u64, FloquetError> {
        match self.budget.remaining() {
            0 => Err(self.fail(self.budget.exhausted_at(self.t, self.h_init))),
            n => Ok(n),
        }
    }

    /// The point's error for the error of its current segment (run with
    /// [`Accumulator::segment_max_steps`]): the spent budget as
    /// [`FloquetError::WorkBudget`], every other error as it is.
    pub(crate) fn fail(&self, err: OdeError) -> FloquetError {
        match self.budget.explain(err, self.budget.limit()) {
            OdeError::BudgetExhausted {
                limit,
                integrations,
                t,
                h,
            } => FloquetError::WorkBudget {
                ratio: self.report_orbit.ratio,
                energy: self.report_orbit.energy,
                steps: limit,
                segments: integrations,
                t,
                span: self.t_span,
                percent: 100.0 * t / self.t_span,
                h,
            },
            OdeError::Cancelled { t, steps, .. } => self.cancelled(t, steps),
            other => other.into(),
        }
    }

    /// The point's [`FloquetError::Cancelled`], its current segment stopped at `t` after
    /// `steps` attempted steps (0 and the segment's start when it was not started).
    pub(crate) fn cancelled(&self, t: f64, steps: u64) -> FloquetError {
        FloquetError::Cancelled {
            ratio: self.report_orbit.ratio,
            energy: self.report_orbit.energy,
            steps: self.budget.used().saturating_add(steps),
            t,
            span: self.t_span,
        }
    }

    /// Start of the next segment.
    pub(crate) fn t(&self) -> f64 {
        self.t
    }

    /// What the monodromy needs of the body and the mode.
    pub(crate) fn setup(&self) -> &'a Setup {
        self.setup
    }

    /// Takes the end of a segment: its state `y` at `t_out` (`stopped` if it ended by
    /// growth), its statistics and the controller's next step.
    pub(crate) fn end_segment(
        &mut self,
        y: &[f64; 12],
        t_out: f64,
        stopped: bool,
        stats: OdeStats,
        h_next: f64,
    ) {
        let t_seg_end = self.checkpoint(self.k_sync);
        self.h_init = h_next;
        self.stats += stats;
        self.budget.charge(&stats);
        self.segments += 1;
        let mut seg = [[0.0; 3]; 3];
        for r in 0..3 {
            for col in 0..3 {
                seg[r][col] = y[3 + 3 * r + col];
            }
        }
        let d = det3(&seg);
        self.det_prod *= d;
        self.phi_acc = mul3(&seg, &self.phi_acc);
        rescale(&mut self.phi_acc, &mut self.ls_phi);
        if self.setup.fold > 1 {
            let mut adj = adjugate3(&seg);
            for v in adj.iter_mut().flatten() {
                *v /= d;
            }
            self.inv_acc = mul3(&self.inv_acc, &adj);
            rescale(&mut self.inv_acc, &mut self.ls_inv);
        }
        let t_end = if stopped { t_out } else { t_seg_end };
        let exact = self.orbit.in_plane_at(t_end);
        let seg_err = (0..3)
            .map(|n| (y[n] - exact[n]).abs())
            .fold(0.0f64, f64::max)
            / self.pscale;
        self.closure_error = self.closure_error.max(seg_err);
        self.t = if t_end >= t_seg_end && self.k_sync >= self.n_sync {
            self.t_span
        } else {
            t_end
        };
    }

    /// `C` from the integrated span, its trace, multipliers, classification and residuals;
    /// an error rather than a classification when `C` or the tolerance is not finite.
    pub(crate) fn finish(self) -> Result<FloquetResult, FloquetError> {
        let (fold, r_sgn) = (self.setup.fold, self.setup.r_sgn);
        let half = fold > 1;
        let (phi_acc, ls_phi, inv_acc, ls_inv) =
            (self.phi_acc, self.ls_phi, self.inv_acc, self.ls_inv);
        // Φ over the half period and its inverse (each scaled by e^{ls}).
        let (mut phi_h, mut inv_h, ls_h) = match fold {
            4 => {
                // Φh = R Φq⁻¹ R Φq, Φh⁻¹ = Φq⁻¹ R Φq R = R Φh R
                let phi_h = mul3(&conj(&inv_acc, &r_sgn), &phi_acc);
                (phi_h, conj(&phi_h, &r_sgn), ls_phi + ls_inv)
            }
            _ => (phi_acc, inv_acc, ls_phi),
        };
        let (mut ls_phi_h, mut ls_inv_h) = (ls_h, if fold == 4 { ls_h } else { ls_inv });
        rescale(&mut phi_h, &mut ls_phi_h);
        rescale(&mut inv_h, &mut ls_inv_h);
        let (mut c, mut log_scale) = if half {
            // C = S Φh⁻¹ S Φh
            (mul3(&conj(&inv_h, &S_REV), &phi_h), ls_phi_h + ls_inv_h)
        } else {
            (phi_acc, ls_phi)
        };
        rescale(&mut c, &mut log_scale);
        let trace_scaled = c[0][0] + c[1][1] + c[2][2];
        let trace = trace_scaled * exp_or_one(log_scale);
        let mu = growth_from_trace(trace_scaled, log_scale);
        // The trace is a sum of entries each known to ~rtol·‖C‖ (a Jordan block of the
        // degenerate, e.g. spheroidal, cases has ‖C‖ ≫ |Tr C|): classify within that.
        // With the symmetries, C = S Φh⁻¹ S Φh amplifies the errors of Φh by up to ‖Φh‖‖Φh⁻¹‖.
        // In the scaled frame (everything divided by e^{log_scale}), so that neither the trace
        // nor its tolerance overflow where the classification is made:
        // amp = ‖Φh‖‖Φh⁻¹‖ / e^{log_scale} (0 without the symmetries).
        let level_scale = exp_or_one(-log_scale);
        let amp = if half {
            max_abs(&phi_h) * max_abs(&inv_h) * exp_or_one(ls_phi_h + ls_inv_h - log_scale)
        } else {
            0.0
        };
        let tol_scaled = TRACE_TOL_FACTOR * self.rtol * max_abs(&c).max(amp).max(level_scale);
        // (a NaN would classify as stable: every comparison with it is false)
        if !(tol_scaled.is_finite() && c.iter().flatten().all(|v| v.is_finite())) {
            return Err(FloquetError::NonFiniteMonodromy {
                ratio: self.report_orbit.ratio,
                energy: self.report_orbit.energy,
                trace_scaled,
                tol_scaled,
                log_scale,
            });
        }
        let stability = Stability::of_scaled_trace(trace_scaled, level_scale, tol_scaled);
        // (infinite where Tr C itself overflows; the classification above does not)
        let trace_tolerance = tol_scaled * exp_or_one(log_scale);
        // δ(L·P) covector w = (L_j, P_i, P_k) in the order (p_j, l_i, l_k)
        let base0 = self.base0;
        let w = [base0[2], base0[0], base0[1]];
        let wn = w.iter().map(|v| v * v).sum::<f64>().sqrt();
        let cnorm = max_abs(&c);
        let mut drift = 0.0f64;
        for col in 0..3 {
            let wc: f64 = (0..3).map(|r| w[r] * c[r][col]).sum();
            // compare in the scaled frame: w·C_n vs w e^{−log_scale}
            drift = drift.max((wc - w[col] * level_scale).abs());
        }
        let first_integral_drift = drift / (wn * cnorm);
        let multipliers = multipliers_from_trace(trace);
        Ok(FloquetResult {
            orbit: *self.report_orbit,
            monodromy: c,
            log_scale,
            trace,
            multipliers,
            mu,
            lambda: mu / self.report_orbit.period,
            stability,
            trace_tolerance,
            det_residual: (self.det_prod - 1.0).abs(),
            first_integral_drift,
            closure_error: self.closure_error,
            segments: self.segments,
            symmetry_fold: fold,
            stats: self.stats,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kirchhoff_dynamics::Body;
    use kirchhoff_dynamics::planar::Mode;

    /// A NaN in the integrated fundamental matrix classified as stable (every comparison
    /// with NaN is false); the integrator rejects non-finite states, so the segments are
    /// fed by hand here.
    #[test]
    fn regress_a_monodromy_that_is_not_finite_is_an_error() {
        let b = Body::paper();
        let mode = Mode::ALL[2];
        let (lo, hi) = mode.existence(&b);
        let orbit = PlanarOrbit::new(&b, mode, 0.5 * (lo + hi), 1.0).unwrap();
        for opts in [
            FloquetOptions::default(),
            FloquetOptions::default().single_shot(),
        ] {
            let setup = Setup::new(&b, orbit.axes, orbit.family(), &opts).unwrap();
            let mut acc = Accumulator::new(&setup, &orbit, &orbit, &opts);
            while let Some((_, mut y, t1)) = acc.next_segment() {
                y[4] = f64::NAN;
                acc.end_segment(&y, t1, false, OdeStats::default(), 0.0);
            }
            let err = acc.finish().unwrap_err();
            assert!(
                matches!(err, FloquetError::NonFiniteMonodromy { ratio, .. } if ratio == orbit.ratio),
                "{err}"
            );
        }
    }
}
