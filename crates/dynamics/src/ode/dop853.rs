//! The DOP853 driver (`dop853.f`'s `DP86CO` without the stiffness test): step
//! acceptance, the FSAL bookkeeping and the calls to the observer.

use std::cell::{Cell, OnceCell};

use super::arith::{Arith, Plain};
use super::cancel::{Cancel, Never, poll};
use super::controller::{FACC1, UROUND, initial_step, step_factors};
use super::rk_step::{Stages, all_finite, combine_with_error, rk_stages};
use super::{Control, Observer, OdeError, OdeOptions, OdeStats, OdeSystem, Step};

/// Observer that does nothing (used by [`Dop853::integrate`]).
struct NoObserver;

impl<const N: usize> Observer<N> for NoObserver {
    #[inline(always)]
    fn on_step(&mut self, _step: &Step<'_, N>) -> Control {
        Control::Continue
    }
}

/// Result of an integration.
#[derive(Clone, Copy, Debug)]
pub struct Outcome<const N: usize> {
    /// Final time: `t_end` exactly, or the end of the step where the observer stopped.
    pub t: f64,
    /// State at `t`.
    pub y: [f64; N],
    /// Work counters.
    pub stats: OdeStats,
    /// `true` if the observer returned [`Control::Stop`] (possibly on the last step).
    pub stopped: bool,
    /// The step size the controller proposed after the last accepted step: a good
    /// `h_init` for a continuation of this integration.
    pub h_next: f64,
}

/// The DOP853 integrator with validated options.
#[derive(Clone, Copy, Debug)]
pub struct Dop853 {
    opts: OdeOptions,
}

impl Default for Dop853 {
    /// The integrator with [`OdeOptions::default`].
    fn default() -> Self {
        Self {
            opts: OdeOptions::default(),
        }
    }
}

impl Dop853 {
    /// An integrator with the given options (validated).
    pub fn new(opts: OdeOptions) -> Result<Self, OdeError> {
        opts.validate()?;
        Ok(Self { opts })
    }

    /// The options.
    pub fn options(&self) -> &OdeOptions {
        &self.opts
    }

    /// Integrates from `t0` to exactly `t_end` (forward or backward), landing on
    /// `t_end` exactly.
    ///
    /// The harmonic oscillator `y₀' = y₁`, `y₁' = −y₀` over ten periods, whose exact
    /// solution from `(1, 0)` is `(cos t, −sin t)`; the global error stays within a small
    /// multiple of the tolerance, and the statistics add up as in the module docs:
    ///
    /// ```
    /// use kirchhoff_dynamics::ode::{Dop853, OdeOptions};
    ///
    /// let tol = 1e-10;
    /// let solver = Dop853::new(OdeOptions { rtol: tol, atol: tol, ..OdeOptions::default() })?;
    /// let f = |_t: f64, y: &[f64; 2], dy: &mut [f64; 2]| *dy = [y[1], -y[0]];
    /// let t_end = 20.0 * std::f64::consts::PI;
    /// let out = solver.integrate(&f, 0.0, [1.0, 0.0], t_end)?;
    /// assert_eq!(out.t, t_end);
    /// assert!((out.y[0] - t_end.cos()).abs() <= 50.0 * tol);
    /// assert!((out.y[1] + t_end.sin()).abs() <= 50.0 * tol);
    /// let st = out.stats; // 1 + 1 (initial step) + 12 per accepted + 11 per rejected step
    /// assert_eq!(st.rhs_evals, 2 + 12 * st.accepted + 11 * st.rejected);
    /// # Ok::<(), kirchhoff_dynamics::ode::OdeError>(())
    /// ```
    pub fn integrate<S: OdeSystem<N>, const N: usize>(
        &self,
        sys: &S,
        t0: f64,
        y0: [f64; N],
        t_end: f64,
    ) -> Result<Outcome<N>, OdeError> {
        self.run::<Plain, S, NoObserver, Never, N>(sys, t0, y0, t_end, &mut NoObserver, &Never)
    }

    /// Same as [`Dop853::integrate`], calling `obs` after every accepted step;
    /// [`Control::Stop`] ends the integration early at that step's end
    /// (`outcome.stopped = true`, `outcome.t` = that step's `t`).
    pub fn integrate_with<S, O, const N: usize>(
        &self,
        sys: &S,
        t0: f64,
        y0: [f64; N],
        t_end: f64,
        obs: &mut O,
    ) -> Result<Outcome<N>, OdeError>
    where
        S: OdeSystem<N>,
        O: Observer<N>,
    {
        self.run::<Plain, S, O, Never, N>(sys, t0, y0, t_end, obs, &Never)
    }

    /// [`Dop853::integrate_with`] that polls `cancel` every
    /// [`CANCEL_POLL_STEPS`](super::CANCEL_POLL_STEPS) attempted steps (before the first
    /// one too) and ends with [`OdeError::Cancelled`] (`t`, `h` and the steps where it
    /// stopped) once it asks to stop. Not cancelled, the same steps and numbers as
    /// `integrate_with`.
    pub fn integrate_cancellable<S, O, C, const N: usize>(
        &self,
        sys: &S,
        t0: f64,
        y0: [f64; N],
        t_end: f64,
        obs: &mut O,
        cancel: &C,
    ) -> Result<Outcome<N>, OdeError>
    where
        S: OdeSystem<N>,
        O: Observer<N>,
        C: Cancel + ?Sized,
    {
        self.run::<Plain, S, O, C, N>(sys, t0, y0, t_end, obs, cancel)
    }

    /// [`Dop853::integrate_with`] with the stage sums, the solution update and the error
    /// norm rounded as `F` says ([`Plain`] is `integrate_with`; [`Fused`](super::Fused)
    /// uses `mul_add`, as the [`Lanes`](super::Lanes) do with the same `F`: bitwise the
    /// same results). Always inlined, so that inside a function compiled with
    /// `#[target_feature(enable = "fma")]` the `mul_add`s are FMA instructions.
    #[inline(always)]
    pub fn integrate_with_arith<F, S, O, const N: usize>(
        &self,
        sys: &S,
        t0: f64,
        y0: [f64; N],
        t_end: f64,
        obs: &mut O,
    ) -> Result<Outcome<N>, OdeError>
    where
        F: Arith,
        S: OdeSystem<N>,
        O: Observer<N>,
    {
        self.run::<F, S, O, Never, N>(sys, t0, y0, t_end, obs, &Never)
    }

    /// [`Dop853::integrate_with_arith`] polling `cancel` as
    /// [`Dop853::integrate_cancellable`] does (always inlined, for the same reason).
    #[inline(always)]
    pub fn integrate_cancellable_arith<F, S, O, C, const N: usize>(
        &self,
        sys: &S,
        t0: f64,
        y0: [f64; N],
        t_end: f64,
        obs: &mut O,
        cancel: &C,
    ) -> Result<Outcome<N>, OdeError>
    where
        F: Arith,
        S: OdeSystem<N>,
        O: Observer<N>,
        C: Cancel + ?Sized,
    {
        self.run::<F, S, O, C, N>(sys, t0, y0, t_end, obs, cancel)
    }

    /// The driver: dop853.f's `DP86CO` without the stiffness test, polling `cancel`.
    #[inline(always)]
    fn run<F, S, O, C, const N: usize>(
        &self,
        sys: &S,
        t0: f64,
        y0: [f64; N],
        t_end: f64,
        obs: &mut O,
        cancel: &C,
    ) -> Result<Outcome<N>, OdeError>
    where
        F: Arith,
        S: OdeSystem<N>,
        O: Observer<N>,
        C: Cancel + ?Sized,
    {
        if !(t0.is_finite() && t_end.is_finite()) || t_end == t0 {
            return Err(OdeError::InvalidSpan { t0, t_end });
        }
        if !all_finite(&y0) {
            return Err(OdeError::NonFiniteState { t: t0 });
        }
        let o = &self.opts;
        let (rtol, atol, safety) = (o.rtol, o.atol, o.safety);
        let posneg = if t_end > t0 { 1.0 } else { -1.0 };
        let h_max = o.h_max.min((t_end - t0).abs());

        let mut stats = OdeStats::default();
        let mut k: Stages<N> = [[0.0; N]; 13];
        let mut t = t0;
        let mut y = y0;
        let mut y_new = [0.0; N];
        sys.rhs(t, &y, &mut k[0]);
        stats.rhs_evals += 1;
        if !all_finite(&k[0]) {
            return Err(OdeError::NonFiniteState { t });
        }
        let mut h = if o.h_init == 0.0 {
            stats.rhs_evals += 1;
            initial_step(sys, t, &y, &k[0], posneg, h_max, rtol, atol)
        } else {
            o.h_init.min(h_max).copysign(posneg)
        };
        let mut facold: f64 = 1e-4;
        let mut reject = false;

        loop {
            let steps = stats.accepted + stats.rejected;
            if poll(cancel, steps) {
                return Err(OdeError::Cancelled { t, h, steps });
            }
            if steps >= o.max_steps {
                return Err(OdeError::TooManySteps {
                    t,
                    h,
                    max_steps: o.max_steps,
                });
            }
            if 0.1 * h.abs() <= t.abs() * UROUND {
                return Err(OdeError::StepSizeTooSmall { t, h });
            }
            let mut last = false;
            if (t + 1.01 * h - t_end) * posneg > 0.0 {
                h = t_end - t;
                last = true;
            }

            rk_stages::<F, S, N>(sys, t, h, &y, &mut k);
            stats.rhs_evals += 11;
            let mut err = combine_with_error::<F, N>(h, &y, &k, &mut y_new, rtol, atol);
            if !err.is_finite() {
                // NaN/inf in a stage, or an overflowing error norm of a finite step.
                if !(all_finite(&y_new) && k[1..12].iter().all(all_finite)) {
                    return Err(OdeError::NonFiniteState { t });
                }
                err = f64::MAX;
            }

            let (fac11, fac) = step_factors(err, facold, safety);
            let mut h_new = h / fac;

            if err <= 1.0 {
                facold = err.max(1e-4);
                stats.accepted += 1;
                let t_new = if last { t_end } else { t + h };
                sys.rhs(t_new, &y_new, &mut k[12]);
                stats.rhs_evals += 1;
                let control = {
                    let step = Step {
                        t_old: t,
                        t: t_new,
                        h,
                        y_old: &y,
                        y: &y_new,
                        k: &k,
                        sys,
                        dense: OnceCell::new(),
                        extra_evals: Cell::new(0),
                    };
                    let control = obs.on_step(&step);
                    stats.rhs_evals += step.extra_evals.get();
                    control
                };
                y = y_new;
                t = t_new;
                k[0] = k[12];
                if control == Control::Stop || last {
                    return Ok(Outcome {
                        t,
                        y,
                        stats,
                        stopped: control == Control::Stop,
                        h_next: h_new.abs().min(o.h_max),
                    });
                }
                if h_new.abs() > h_max {
                    h_new = posneg * h_max;
                }
                if reject {
                    h_new = posneg * h_new.abs().min(h.abs());
                }
                reject = false;
            } else {
                h_new = h / FACC1.min(fac11 / safety);
                reject = true;
                stats.rejected += 1;
            }
            h = h_new;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::test_problems::*;
    use std::f64::consts::PI;

    #[test]
    fn regress_non_autonomous() {
        // y' = cos(t) y, y(0) = 1, y = exp(sin t), to t = 20 at rtol = atol = 1e-12:
        // |error| ≤ 100 · rtol · max|y| (max|y| = e).
        let tol = 1e-12;
        let out = solver(tol, tol)
            .integrate(&cos_growth, 0.0, [1.0], 20.0)
            .unwrap();
        assert_eq!(out.t, 20.0);
        let err = (out.y[0] - 20.0_f64.sin().exp()).abs();
        assert!(err <= 100.0 * tol * 1.0_f64.exp(), "error {err:e}");
        // y' = t, y = t²/2: the method is exact for polynomials (up to rounding).
        let f = |t: f64, _y: &[f64; 1], d: &mut [f64; 1]| d[0] = t;
        let out = solver(tol, tol).integrate(&f, 0.0, [0.0], 10.0).unwrap();
        assert!((out.y[0] - 50.0).abs() <= 1e-13 * 50.0, "y = {}", out.y[0]);
    }

    #[test]
    fn analytic_harmonic_tolerance() {
        // Harmonic oscillator over 10 periods: global error ≤ C · tol with C = 50.
        let t_end = 20.0 * PI;
        for tol in [1e-6, 1e-9, 1e-12] {
            let out = solver(tol, tol)
                .integrate(&harmonic, 0.0, [1.0, 0.0], t_end)
                .unwrap();
            let err = max_abs_diff(&out.y, &harmonic_exact(t_end));
            assert!(err <= 50.0 * tol, "tol {tol:e}: error {err:e}");
        }
    }

    #[test]
    fn analytic_backward_integration() {
        // t_end < t0: harmonic from 0 to −10 and y' = cos(t) y from 20 to 0.
        let tol = 1e-12;
        let out = solver(tol, tol)
            .integrate(&harmonic, 0.0, [1.0, 0.0], -10.0)
            .unwrap();
        assert_eq!(out.t, -10.0);
        assert!(max_abs_diff(&out.y, &harmonic_exact(-10.0)) <= 100.0 * tol);
        let y20 = [20.0_f64.sin().exp()];
        let out = solver(tol, tol)
            .integrate(&cos_growth, 20.0, y20, 0.0)
            .unwrap();
        assert_eq!(out.t, 0.0);
        assert!((out.y[0] - 1.0).abs() <= 100.0 * tol * 1.0_f64.exp());
    }

    // ---- stats --------------------------------------------------------------------

    #[test]
    fn regress_stats_accounting() {
        // y' = −y on [0, 1] at rtol = atol = 1e-12: 1 + 1 (initial step) + 12 per
        // accepted + 11 per rejected step, and no dense output unless asked for.
        let f = |_t: f64, y: &[f64; 1], d: &mut [f64; 1]| d[0] = -y[0];
        let out = solver(1e-12, 1e-12).integrate(&f, 0.0, [1.0], 1.0).unwrap();
        let st = out.stats;
        assert_eq!(st.rhs_evals, 2 + 12 * st.accepted + 11 * st.rejected);
        // Pinned: a change of the controller or the coefficients changes this.
        assert_eq!(
            (st.accepted, st.rejected),
            (PINNED_ACCEPTED, PINNED_REJECTED)
        );
        assert!((out.y[0] - (-1.0_f64).exp()).abs() <= 1e-12);
        // With h_init given there is no initial-step evaluation; an observer that
        // does not interpolate costs nothing either.
        let opts = OdeOptions {
            h_init: 1e-3,
            ..OdeOptions::default()
        };
        let mut calls = 0;
        let out = Dop853::new(opts)
            .unwrap()
            .integrate_with(&f, 0.0, [1.0], 1.0, &mut |_s: &Step<'_, 1>| {
                calls += 1;
                Control::Continue
            })
            .unwrap();
        let st = out.stats;
        assert_eq!(calls, st.accepted);
        assert_eq!(st.rhs_evals, 1 + 12 * st.accepted + 11 * st.rejected);
        // Harmonic problem with rejections.
        let st = solver(1e-6, 1e-6)
            .integrate(&harmonic, 0.0, [1.0, 0.0], 100.0)
            .unwrap()
            .stats;
        assert_eq!(st.rhs_evals, 2 + 12 * st.accepted + 11 * st.rejected);
        let mut sum = st;
        sum += st;
        assert_eq!(sum.rhs_evals, 2 * st.rhs_evals);
    }

    const PINNED_ACCEPTED: u64 = 7;
    const PINNED_REJECTED: u64 = 0;

    #[test]
    fn regress_max_steps_and_stop_on_last_step() {
        let opts = OdeOptions {
            max_steps: 3,
            ..OdeOptions::default()
        };
        let err = Dop853::new(opts)
            .unwrap()
            .integrate(&harmonic, 0.0, [1.0, 0.0], 100.0)
            .unwrap_err();
        assert!(
            matches!(err, OdeError::TooManySteps { max_steps: 3, .. }),
            "{err:?}"
        );
        // Stopping after the first step.
        let out = solver(1e-10, 1e-10)
            .integrate_with(&harmonic, 0.0, [1.0, 0.0], 100.0, &mut |_s: &Step<
                '_,
                2,
            >| {
                Control::Stop
            })
            .unwrap();
        assert!(out.stopped && out.stats.accepted == 1 && out.t > 0.0 && out.t < 100.0);
    }

    #[test]
    fn regress_invalid_span_and_state() {
        let s = solver(1e-10, 1e-10);
        for (t0, t1) in [
            (1.0, 1.0),
            (f64::NAN, 1.0),
            (0.0, f64::NAN),
            (0.0, f64::INFINITY),
        ] {
            let err = s.integrate(&harmonic, t0, [1.0, 0.0], t1).unwrap_err();
            assert!(matches!(err, OdeError::InvalidSpan { .. }), "{err:?}");
        }
        let err = s
            .integrate(&harmonic, 0.0, [f64::NAN, 0.0], 1.0)
            .unwrap_err();
        assert_eq!(err, OdeError::NonFiniteState { t: 0.0 });
        // A stage producing NaN (f undefined beyond t = 0.5).
        let f =
            |t: f64, _y: &[f64; 1], d: &mut [f64; 1]| d[0] = if t > 0.5 { f64::NAN } else { 1.0 };
        let err = s.integrate(&f, 0.0, [0.0], 1.0).unwrap_err();
        match err {
            OdeError::NonFiniteState { t } => assert!((0.0..=0.5).contains(&t)),
            other => panic!("{other:?}"),
        }
    }

    // ---- comparison with ode_solvers 0.6.2 ----------------------------------------

    mod vs_ode_solvers {
        use super::*;
        use ode_solvers::{OutputType, System, Vector3};

        struct Lorenz;
        impl System<f64, Vector3<f64>> for Lorenz {
            fn system(&self, _t: f64, y: &Vector3<f64>, d: &mut Vector3<f64>) {
                d[0] = 10.0 * (y[1] - y[0]);
                d[1] = y[0] * (28.0 - y[2]) - y[1];
                d[2] = y[0] * y[1] - 8.0 / 3.0 * y[2];
            }
        }
        fn lorenz(_t: f64, y: &[f64; 3], d: &mut [f64; 3]) {
            d[0] = 10.0 * (y[1] - y[0]);
            d[1] = y[0] * (28.0 - y[2]) - y[1];
            d[2] = y[0] * y[1] - 8.0 / 3.0 * y[2];
        }

        struct Linear;
        const M: [[f64; 3]; 3] = [[-0.1, 1.0, 0.0], [-1.0, -0.1, 0.3], [0.0, -0.3, -0.05]];
        impl System<f64, Vector3<f64>> for Linear {
            fn system(&self, _t: f64, y: &Vector3<f64>, d: &mut Vector3<f64>) {
                for i in 0..3 {
                    d[i] = M[i][0] * y[0] + M[i][1] * y[1] + M[i][2] * y[2];
                }
            }
        }
        fn linear(_t: f64, y: &[f64; 3], d: &mut [f64; 3]) {
            for i in 0..3 {
                d[i] = M[i][0] * y[0] + M[i][1] * y[1] + M[i][2] * y[2];
            }
        }

        fn theirs<F: System<f64, Vector3<f64>>>(
            f: F,
            y0: [f64; 3],
            t_end: f64,
            tol: f64,
        ) -> ([f64; 3], u64, u64) {
            let mut s = ode_solvers::Dop853::new(f, 0.0, t_end, t_end, Vector3::from(y0), tol, tol);
            s.set_output(OutputType::Sparse);
            let st = s.integrate().unwrap();
            let y = s.y_out().last().unwrap();
            (
                [y[0], y[1], y[2]],
                st.accepted_steps as u64,
                st.rejected_steps as u64,
            )
        }

        fn compare(ours: Outcome<3>, theirs: ([f64; 3], u64, u64), ytol: f64) {
            let (y, acc, rej) = theirs;
            let scale = y.iter().map(|v| v.abs()).fold(1.0, f64::max);
            let d = max_abs_diff(&ours.y, &y);
            assert!(
                d <= ytol * scale,
                "states differ by {d:e}: {:?} vs {y:?}",
                ours.y
            );
            let (a, r) = (ours.stats.accepted, ours.stats.rejected);
            assert!(a.abs_diff(acc) * 50 <= acc, "accepted {a} vs {acc}");
            // ode_solvers does not count rejections before the first accepted step.
            assert!(r.abs_diff(rej) <= 2 + rej / 20, "rejected {r} vs {rej}");
        }

        #[test]
        fn regress_ode_solvers_lorenz() {
            let y0 = [1.0, 1.0, 1.0];
            for tol in [1e-8, 1e-11] {
                let ours = solver(tol, tol).integrate(&lorenz, 0.0, y0, 2.0).unwrap();
                compare(ours, theirs(Lorenz, y0, 2.0, tol), 1e-8);
            }
        }

        #[test]
        fn regress_ode_solvers_linear() {
            let y0 = [1.0, 0.5, -0.25];
            for tol in [1e-6, 1e-10, 1e-13] {
                let ours = solver(tol, tol).integrate(&linear, 0.0, y0, 50.0).unwrap();
                compare(ours, theirs(Linear, y0, 50.0, tol), 1e-8);
            }
        }
    }
}
