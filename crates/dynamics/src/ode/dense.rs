//! Dense output: an accepted [`Step`] with the order-7 continuous extension of
//! `dop853.f` (its 3 extra stages evaluated lazily), and [`integrate_sampled`], which
//! samples a solution at given times through it.

use std::cell::{Cell, OnceCell};

use super::rk_step::{Stages, all_finite};
use super::tableau::{A, C, D};
use super::{Cancel, Control, Dop853, Never, OdeError, OdeStats, OdeSystem};

/// One accepted step `[t_old, t]`, handed to the observer; it supports dense output.
pub struct Step<'a, const N: usize> {
    pub(super) t_old: f64,
    pub(super) t: f64,
    /// The signed step actually taken (`t − t_old` up to rounding).
    pub(super) h: f64,
    pub(super) y_old: &'a [f64; N],
    pub(super) y: &'a [f64; N],
    pub(super) k: &'a Stages<N>,
    pub(super) sys: &'a dyn OdeSystem<N>,
    /// `cont₁ … cont₇` of dop853.f (`cont₀ = y_old`), computed on first use.
    pub(super) dense: OnceCell<[[f64; N]; 7]>,
    /// RHS evaluations spent on the dense output (0 or 3), reported back to the stats.
    pub(super) extra_evals: Cell<u64>,
}

impl<'a, const N: usize> Step<'a, N> {
    /// Start of the step.
    #[inline]
    pub fn t_old(&self) -> f64 {
        self.t_old
    }

    /// End of the step.
    #[inline]
    pub fn t(&self) -> f64 {
        self.t
    }

    /// State at [`Step::t_old`].
    #[inline]
    pub fn y_old(&self) -> &[f64; N] {
        self.y_old
    }

    /// State at [`Step::t`].
    #[inline]
    pub fn y(&self) -> &[f64; N] {
        self.y
    }

    /// Derivative `f(t_old, y_old)` (no extra cost).
    #[inline]
    pub fn dydt_old(&self) -> &[f64; N] {
        &self.k[0]
    }

    /// Derivative `f(t, y)` (no extra cost).
    #[inline]
    pub fn dydt(&self) -> &[f64; N] {
        &self.k[12]
    }

    /// Order-7 dense output at any `t` in `[t_old, t]` (either direction of
    /// integration). At the two end points it returns `y_old` and `y` exactly and
    /// costs nothing; elsewhere the first call in a step costs 3 RHS evaluations
    /// (counted in the stats), later calls are polynomial evaluations. Outside the
    /// step it extrapolates (with quickly degrading accuracy).
    pub fn interpolate(&self, t: f64) -> [f64; N] {
        if t == self.t {
            return *self.y;
        }
        if t == self.t_old {
            return *self.y_old;
        }
        let r = self.dense.get_or_init(|| self.dense_coefficients());
        let s = (t - self.t_old) / self.h;
        let s1 = 1.0 - s;
        let mut out = [0.0; N];
        for i in 0..N {
            out[i] = self.y_old[i]
                + s * (r[0][i]
                    + s1 * (r[1][i]
                        + s * (r[2][i]
                            + s1 * (r[3][i] + s * (r[4][i] + s1 * (r[5][i] + s * r[6][i]))))));
        }
        out
    }

    /// The 3 extra stages and the coefficients `cont₁ … cont₇` of dop853.f.
    fn dense_coefficients(&self) -> [[f64; N]; 7] {
        let (h, k, y0) = (self.h, self.k, self.y_old);
        let mut ext = [[0.0; N]; 3];
        let stage = |ext: &[[f64; N]; 3], j: usize, i: usize| {
            if j < 13 { k[j][i] } else { ext[j - 13][i] }
        };
        let mut ytmp = [0.0; N];
        for s in 13..16 {
            for i in 0..N {
                let mut acc = 0.0;
                for j in 0..s {
                    if A[s][j] != 0.0 {
                        acc += A[s][j] * stage(&ext, j, i);
                    }
                }
                ytmp[i] = y0[i] + h * acc;
            }
            self.sys.rhs(self.t_old + C[s] * h, &ytmp, &mut ext[s - 13]);
        }
        self.extra_evals.set(self.extra_evals.get() + 3);
        let mut r = [[0.0; N]; 7];
        for i in 0..N {
            let ydiff = self.y[i] - y0[i];
            let bspl = h * k[0][i] - ydiff;
            r[0][i] = ydiff;
            r[1][i] = bspl;
            r[2][i] = ydiff - h * k[12][i] - bspl;
            for (m, d) in D.iter().enumerate() {
                let mut acc = 0.0;
                for j in 0..16 {
                    if d[j] != 0.0 {
                        acc += d[j] * stage(&ext, j, i);
                    }
                }
                r[3 + m][i] = h * acc;
            }
        }
        r
    }
}

/// Samples the solution at the given `times` by dense output (for time series).
///
/// `times` must be finite and monotone (non-strictly) in the direction of
/// integration, starting at or after `t0`; the integration runs from `t0` to the
/// last time, which is hit exactly. Entries equal to `t0` return `y0`. An empty
/// `times` returns an empty vector without integrating.
pub fn integrate_sampled<S: OdeSystem<N>, const N: usize>(
    solver: &Dop853,
    sys: &S,
    t0: f64,
    y0: [f64; N],
    times: &[f64],
) -> Result<(Vec<[f64; N]>, OdeStats), OdeError> {
    integrate_sampled_cancellable(solver, sys, t0, y0, times, &Never)
}

/// [`integrate_sampled`] polling `cancel` as [`Dop853::integrate_cancellable`] does: it
/// ends with [`OdeError::Cancelled`] once `cancel` asks to stop; never cancelled, the
/// same steps and samples.
pub fn integrate_sampled_cancellable<S, C, const N: usize>(
    solver: &Dop853,
    sys: &S,
    t0: f64,
    y0: [f64; N],
    times: &[f64],
    cancel: &C,
) -> Result<(Vec<[f64; N]>, OdeStats), OdeError>
where
    S: OdeSystem<N>,
    C: Cancel + ?Sized,
{
    let mut out = Vec::with_capacity(times.len());
    let Some(&t_end) = times.last() else {
        return Ok((out, OdeStats::default()));
    };
    if !t0.is_finite() {
        return Err(OdeError::InvalidSpan { t0, t_end });
    }
    let dir = if t_end >= t0 { 1.0 } else { -1.0 };
    let mut prev = t0;
    for (index, &t) in times.iter().enumerate() {
        if !t.is_finite() || (t - prev) * dir < 0.0 {
            return Err(OdeError::InvalidTimes { index, t });
        }
        prev = t;
    }
    if !all_finite(&y0) {
        return Err(OdeError::NonFiniteState { t: t0 });
    }
    let mut idx = times.iter().take_while(|&&t| t == t0).count();
    out.extend(std::iter::repeat_n(y0, idx));
    if idx == times.len() {
        return Ok((out, OdeStats::default()));
    }
    let mut obs = |step: &Step<'_, N>| {
        while idx < times.len() && (times[idx] - step.t()) * dir <= 0.0 {
            out.push(step.interpolate(times[idx]));
            idx += 1;
        }
        Control::Continue
    };
    let outcome = solver.integrate_cancellable(sys, t0, y0, t_end, &mut obs, cancel)?;
    debug_assert_eq!(out.len(), times.len());
    Ok((out, outcome.stats))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::rk_step::single_step;
    use crate::ode::test_problems::*;

    #[test]
    fn analytic_dense_output_order() {
        // One step from the exact value at t = 0.3: the interpolation error at
        // θ = 0.37 is O(h^8) (order-7 dense output).
        let t0: f64 = 0.3;
        let e: Vec<f64> = [0.4, 0.2, 0.1]
            .iter()
            .map(|&h| {
                let y0 = [t0.sin().exp()];
                let mut k: Stages<1> = [[0.0; 1]; 13];
                cos_growth(t0, &y0, &mut k[0]);
                let y1 = single_step(&cos_growth, t0, &y0, h, &mut k);
                let step = Step {
                    t_old: t0,
                    t: t0 + h,
                    h,
                    y_old: &y0,
                    y: &y1,
                    k: &k,
                    sys: &cos_growth,
                    dense: OnceCell::new(),
                    extra_evals: Cell::new(0),
                };
                let ts = t0 + 0.37 * h;
                (step.interpolate(ts)[0] - ts.sin().exp()).abs()
            })
            .collect();
        let p = observed_orders(&e);
        assert!(p.iter().all(|&p| p >= 7.5), "errors {e:?}, orders {p:?}");
    }

    #[test]
    fn analytic_dense_output_midpoints() {
        // At every step midpoint the dense output matches (cos t, −sin t) to 100·rtol,
        // forward and backward; the end points return y_old and y exactly.
        let tol = 1e-10;
        for t_end in [30.0, -30.0] {
            let mut worst: f64 = 0.0;
            let mut steps = 0u64;
            let mut obs = |s: &Step<'_, 2>| {
                let tm = 0.5 * (s.t_old() + s.t());
                worst = worst.max(max_abs_diff(&s.interpolate(tm), &harmonic_exact(tm)));
                assert_eq!(s.interpolate(s.t_old()), *s.y_old());
                assert_eq!(s.interpolate(s.t()), *s.y());
                steps += 1;
                Control::Continue
            };
            let out = solver(tol, tol)
                .integrate_with(&harmonic, 0.0, [1.0, 0.0], t_end, &mut obs)
                .unwrap();
            assert!(worst <= 100.0 * tol, "worst midpoint error {worst:e}");
            let st = out.stats;
            assert_eq!(steps, st.accepted);
            // Dense output used in every step: +3 evaluations each.
            assert_eq!(
                st.rhs_evals,
                2 + 12 * st.accepted + 11 * st.rejected + 3 * steps
            );
        }
    }

    #[test]
    fn analytic_dense_output_near_end_points() {
        // Just inside the step, the polynomial agrees with the end values to rounding.
        let mut obs = |s: &Step<'_, 2>| {
            let d = s.t() - s.t_old();
            let a = s.interpolate(s.t_old() + 1e-9 * d);
            let b = s.interpolate(s.t() - 1e-9 * d);
            for i in 0..2 {
                assert!((a[i] - s.y_old()[i]).abs() <= 1e-14 + 2e-9 * d.abs());
                assert!((b[i] - s.y()[i]).abs() <= 1e-14 + 2e-9 * d.abs());
            }
            Control::Continue
        };
        solver(1e-8, 1e-8)
            .integrate_with(&harmonic, 0.0, [1.0, 0.0], 10.0, &mut obs)
            .unwrap();
    }

    #[test]
    fn analytic_integrate_sampled() {
        let tol = 1e-11;
        let times: Vec<f64> = (0..=100).map(|i| 0.1 * i as f64).collect();
        let (ys, stats) =
            integrate_sampled(&solver(tol, tol), &harmonic, 0.0, [1.0, 0.0], &times).unwrap();
        assert_eq!(ys.len(), times.len());
        assert_eq!(ys[0], [1.0, 0.0]);
        for (t, y) in times.iter().zip(&ys) {
            assert!(
                max_abs_diff(y, &harmonic_exact(*t)) <= 100.0 * tol,
                "t = {t}"
            );
        }
        assert!(stats.accepted > 0);
        // The last sample is the end point of the integration, hit exactly.
        let plain = solver(tol, tol)
            .integrate(&harmonic, 0.0, [1.0, 0.0], 10.0)
            .unwrap();
        assert_eq!(*ys.last().unwrap(), plain.y);
        // Backward samples.
        let back: Vec<f64> = times.iter().map(|t| -t).collect();
        let (ys, _) =
            integrate_sampled(&solver(tol, tol), &harmonic, 0.0, [1.0, 0.0], &back).unwrap();
        for (t, y) in back.iter().zip(&ys) {
            assert!(
                max_abs_diff(y, &harmonic_exact(*t)) <= 100.0 * tol,
                "t = {t}"
            );
        }
        // Bad sample times.
        let err = integrate_sampled(
            &solver(tol, tol),
            &harmonic,
            0.0,
            [1.0, 0.0],
            &[1.0, 0.5, 2.0],
        )
        .unwrap_err();
        assert_eq!(err, OdeError::InvalidTimes { index: 1, t: 0.5 });
        let (ys, st) =
            integrate_sampled(&solver(tol, tol), &harmonic, 0.0, [1.0, 0.0], &[]).unwrap();
        assert!(ys.is_empty() && st == OdeStats::default());
    }
}
