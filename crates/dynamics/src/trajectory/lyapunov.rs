//! The largest Lyapunov exponent by Benettin's method (module docs of [`super`]).

use super::{TrajectoryError, check_state, invalid, norm6};
use crate::body::{Body, State};
use crate::ode::{
    Cancel, Control, Dop853, Never, OdeError, OdeOptions, OdeStats, Step, StepBudget,
};

/// Options of [`largest_lyapunov`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LyapunovOptions {
    /// Length of the run (> 0).
    pub t_end: f64,
    /// Renormalisation interval `Δt` (> 0); default 1.
    pub interval: f64,
    /// Integrator options for the 12-dimensional system. Its `max_steps` bounds the whole
    /// run, all renormalisation intervals together (a [`StepBudget`]): a run that needs
    /// more fails with [`OdeError::BudgetExhausted`].
    pub ode: OdeOptions,
}

impl LyapunovOptions {
    /// A run of length `t_end` with `Δt = 1` and the default integrator options.
    pub fn new(t_end: f64) -> Self {
        Self {
            t_end,
            interval: 1.0,
            ode: OdeOptions::default(),
        }
    }
}

/// Result of [`largest_lyapunov`].
#[derive(Clone, Debug, PartialEq)]
pub struct Lyapunov {
    /// The final estimate `λ(t_end)` (1 / time units).
    pub lambda_max: f64,
    /// Renormalisation times `t_k`.
    pub times: Vec<f64>,
    /// The running estimate `λ(t_k)`.
    pub running: Vec<f64>,
    /// The state at `t_end`.
    pub final_state: State,
    /// Work counters (all segments).
    pub stats: OdeStats,
}

impl Lyapunov {
    /// `max − min` of the running estimate over the last half of the run
    /// (`t_k ≥ t_end / 2`).
    pub fn spread_last_half(&self) -> f64 {
        let t_end = self.times.last().copied().unwrap_or(0.0);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (t, l) in self.times.iter().zip(&self.running) {
            if *t >= 0.5 * t_end {
                lo = lo.min(*l);
                hi = hi.max(*l);
            }
        }
        if hi >= lo { hi - lo } else { 0.0 }
    }

    /// The running estimate at the last renormalisation time `≤ t`.
    pub fn estimate_at(&self, t: f64) -> Option<f64> {
        let n = self.times.partition_point(|s| *s <= t);
        n.checked_sub(1).and_then(|k| self.running.get(k).copied())
    }
}

/// The largest Lyapunov exponent of the orbit of `x0` by Benettin's method (see the
/// module docs). Reproducible and covariant: the tangent vector is measured in the
/// body-scaled norm `‖δ‖² = |δP|²/m + |δL|²/i` (`m = M_max/M_max°`, `i = I_max/I_max°`
/// relative to the paper's body, as `kirchhoff_floquet::orbit::BodyScales`) and starts,
/// in the scaled coordinates `(δP/√m, δL/√i)`, along `(1, 1, 1)/√3` in `P` plus the
/// direction of `L₀/√i` in `L` (normalised): a direction that permutes (and for `L`
/// changes sign under a reflection) with the axes, and scales with the state under the
/// density, size and energy symmetries (DESIGN.md §9), so the finite-time estimate maps
/// as the limit does (`λ/s`, `λ/k⁴`, `λ·σ`, the same under relabelling), not only the
/// limit `t → ∞`.
pub fn largest_lyapunov(
    body: &Body,
    x0: State,
    opts: &LyapunovOptions,
) -> Result<Lyapunov, TrajectoryError> {
    largest_lyapunov_cancellable(body, x0, opts, &Never)
}

/// [`largest_lyapunov`] polling `cancel` between steps
/// ([`Dop853::integrate_cancellable`]): it ends with [`OdeError::Cancelled`] once
/// `cancel` asks to stop; never cancelled, the same steps and numbers.
pub fn largest_lyapunov_cancellable<C: Cancel + ?Sized>(
    body: &Body,
    x0: State,
    opts: &LyapunovOptions,
    cancel: &C,
) -> Result<Lyapunov, TrajectoryError> {
    check_state("initial state", &x0)?;
    if !(opts.t_end.is_finite() && opts.t_end > 0.0) {
        return Err(invalid(
            "t_end",
            format!("{} must be finite and > 0", opts.t_end),
        ));
    }
    if !(opts.interval.is_finite() && opts.interval > 0.0) {
        return Err(invalid(
            "interval",
            format!("{} must be finite and > 0", opts.interval),
        ));
    }
    let segments = (opts.t_end / opts.interval).ceil().max(1.0);
    if segments > 1e8 {
        return Err(invalid(
            "interval",
            "more than 1e8 renormalisations".to_string(),
        ));
    }
    let segments = segments as usize;
    opts.ode.validate()?;
    let sys = |_t: f64, y: &[f64; 12], dy: &mut [f64; 12]| {
        let x = [y[0], y[1], y[2], y[3], y[4], y[5]];
        let d = [y[6], y[7], y[8], y[9], y[10], y[11]];
        let f = body.rhs(&x);
        let g = body.tangent(&x, &d);
        dy[..6].copy_from_slice(&f);
        dy[6..].copy_from_slice(&g);
    };
    let (sp, sl) = body_scales(body);
    let scaled_norm = |d: &[f64]| {
        ((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) / sp
            + (d[3] * d[3] + d[4] * d[4] + d[5] * d[5]) / sl)
            .sqrt()
    };
    // the starting direction in the scaled coordinates, mapped back
    let ln = norm6(&[x0[3], x0[4], x0[5], 0.0, 0.0, 0.0]);
    let third = 1.0 / 3f64.sqrt();
    let mut raw = [third, third, third, 0.0, 0.0, 0.0];
    if ln > 0.0 {
        for j in 0..3 {
            raw[3 + j] = x0[3 + j] / ln;
        }
    }
    let mut y = [0.0; 12];
    y[..6].copy_from_slice(&x0);
    for j in 0..6 {
        y[6 + j] = raw[j] * if j < 3 { sp.sqrt() } else { sl.sqrt() };
    }
    let n0 = scaled_norm(&y[6..]);
    for v in &mut y[6..] {
        *v /= n0;
    }
    let mut stats = OdeStats::default();
    let mut sum_log = 0.0;
    let mut times = Vec::with_capacity(segments);
    let mut running = Vec::with_capacity(segments);
    let mut ode = opts.ode;
    let cap = opts.ode.max_steps;
    let mut budget = StepBudget::new(cap)?;
    let mut t = 0.0;
    for k in 0..segments {
        let t1 = if k + 1 == segments {
            opts.t_end
        } else {
            (k + 1) as f64 * opts.interval
        };
        ode.max_steps = budget.segment_limit(cap);
        if ode.max_steps == 0 {
            return Err(budget.exhausted_at(t, ode.h_init).into());
        }
        let mut no_observer = |_: &Step<'_, 12>| Control::Continue;
        let out = Dop853::new(ode)?
            .integrate_cancellable(&sys, t, y, t1, &mut no_observer, cancel)
            .map_err(|e| budget.explain(e, cap))?;
        budget.charge(&out.stats);
        stats += out.stats;
        // restart the next segment with the mean accepted step of this one
        if out.stats.accepted > 0 {
            ode.h_init = ((t1 - t) / out.stats.accepted as f64).min(opts.interval);
        }
        y = out.y;
        let dn = scaled_norm(&y[6..]);
        if !(dn.is_finite() && dn > 0.0) {
            return Err(TrajectoryError::Ode(OdeError::NonFiniteState { t }));
        }
        sum_log += dn.ln();
        for j in 6..12 {
            y[j] /= dn;
        }
        t = t1;
        times.push(t1);
        running.push(sum_log / t1);
    }
    Ok(Lyapunov {
        lambda_max: sum_log / opts.t_end,
        times,
        running,
        final_state: [y[0], y[1], y[2], y[3], y[4], y[5]],
        stats,
    })
}

/// `(m, i) = (M_max/M_max°, I_max/I_max°)`: the body's mass and inertia scales relative
/// to the paper's body (1 there).
fn body_scales(body: &Body) -> (f64, f64) {
    let max = |v: [f64; 3]| v.into_iter().fold(0.0f64, f64::max);
    let paper = Body::paper();
    (
        max(body.m_diag()) / max(paper.m_diag()),
        max(body.i_diag()) / max(paper.i_diag()),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::assert_close;
    use std::sync::atomic::{AtomicBool, Ordering};

    /// Cancels once it has been polled `after` times.
    struct After(u64, std::sync::atomic::AtomicU64);

    impl Cancel for After {
        fn cancelled(&self) -> bool {
            self.1.fetch_add(1, Ordering::Relaxed) >= self.0
        }
    }

    #[test]
    fn invariant_cancellable_lyapunov_is_the_plain_one_until_cancelled() {
        // never cancelled: bitwise the numbers and steps of `largest_lyapunov`; cancelled
        // at the start, or in the middle of the run (at the 50th poll),
        // it ends with OdeError::Cancelled (each of the 200 segments is polled at its start,
        // and every 256 steps inside)
        let body = Body::paper();
        let x0 = [0.0, -21.1279, 0.0, 2.9133, 0.0, 0.02];
        let opts = LyapunovOptions::new(200.0);
        let plain = largest_lyapunov(&body, x0, &opts).unwrap();
        let never =
            largest_lyapunov_cancellable(&body, x0, &opts, &AtomicBool::new(false)).unwrap();
        assert_eq!(never.running, plain.running);
        assert_eq!(
            (never.final_state, never.stats),
            (plain.final_state, plain.stats)
        );
        let now = largest_lyapunov_cancellable(&body, x0, &opts, &AtomicBool::new(true));
        assert!(
            matches!(
                now,
                Err(TrajectoryError::Ode(OdeError::Cancelled {
                    t: 0.0,
                    steps: 0,
                    ..
                }))
            ),
            "{now:?}"
        );
        let later = After(50, Default::default());
        match largest_lyapunov_cancellable(&body, x0, &opts, &later) {
            Err(TrajectoryError::Ode(OdeError::Cancelled { t, .. })) => {
                assert!(t > 0.0 && t < opts.t_end, "t = {t}")
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn analytic_tangent_equals_jacobian() {
        let body = Body::from_tensors(
            [[3.0, 0.2, 0.1], [0.2, 2.5, 0.0], [0.1, 0.0, 4.0]],
            [[0.5, 0.01, 0.0], [0.01, 0.6, 0.02], [0.0, 0.02, 0.7]],
            [[0.1, 0.0, 0.05], [0.0, -0.1, 0.0], [0.02, 0.0, 0.0]],
        )
        .unwrap();
        for b in [body, Body::paper()] {
            let x = [0.3, -1.2, 0.7, 0.4, 0.1, -0.5];
            let d = [0.1, 0.2, -0.3, 0.5, -0.7, 0.11];
            let jac = b.jacobian(&x);
            let t = b.tangent(&x, &d);
            for r in 0..6 {
                let jd: f64 = (0..6).map(|c| jac[r][c] * d[c]).sum();
                assert_close(t[r], jd, 1e-13, 1e-14);
            }
        }
    }

    #[test]
    fn regress_lyapunov_pure_rotation_decays() {
        // A free rigid body near its stable a-axis rotation is integrable: the
        // estimate decays like ln(t)/t.
        let body = Body::paper();
        let x0 = [0.0, 0.0, 0.0, 1.0, 0.2, 0.3];
        let run = |t: f64| largest_lyapunov(&body, x0, &LyapunovOptions::new(t)).unwrap();
        let (a, b) = (run(100.0), run(400.0));
        assert!(
            b.lambda_max < 0.5 * a.lambda_max,
            "{} {}",
            a.lambda_max,
            b.lambda_max
        );
        assert!(b.lambda_max < 0.05);
        // the history is consistent with the final value
        assert_eq!(*b.running.last().unwrap(), b.lambda_max);
        assert_eq!(b.estimate_at(100.0), b.running.get(99).copied());
        assert!(b.spread_last_half() >= 0.0);
    }

    #[test]
    fn regress_lyapunov_max_steps_bounds_the_whole_run() {
        // max_steps was the limit of each renormalisation interval: 10⁸ intervals could
        // each take 10⁷ steps. It bounds the run: the steps of the whole run suffice, one
        // less fails with the budget's error (the last interval alone takes far fewer).
        let body = Body::paper();
        let x0 = [0.0, 0.0, 0.0, 1.0, 0.2, 0.3];
        let full = largest_lyapunov(&body, x0, &LyapunovOptions::new(50.0)).unwrap();
        let total = full.stats.accepted + full.stats.rejected;
        let with = |max_steps| LyapunovOptions {
            ode: OdeOptions {
                max_steps,
                ..OdeOptions::default()
            },
            ..LyapunovOptions::new(50.0)
        };
        assert_eq!(largest_lyapunov(&body, x0, &with(total)).unwrap(), full);
        let err = largest_lyapunov(&body, x0, &with(total - 1)).unwrap_err();
        match err {
            TrajectoryError::Ode(OdeError::BudgetExhausted {
                limit,
                integrations,
                t,
                ..
            }) => {
                assert_eq!((limit, integrations), (total - 1, 50));
                assert!((49.0..50.0).contains(&t), "t = {t}");
            }
            other => panic!("{other}"),
        }
    }

    #[test]
    fn regress_estimate_at_inconsistent_history() {
        // A hand-built result with fewer estimates than times: None, not an index panic.
        let l = Lyapunov {
            lambda_max: 0.0,
            times: vec![1.0, 2.0],
            running: vec![0.5],
            final_state: [0.0; 6],
            stats: OdeStats::default(),
        };
        assert_eq!(l.estimate_at(0.5), None);
        assert_eq!(l.estimate_at(1.5), Some(0.5));
        assert_eq!(l.estimate_at(2.5), None);
    }
}
