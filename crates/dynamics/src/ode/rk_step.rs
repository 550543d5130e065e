//! One explicit DOP853 step without error control decisions: the 12 stages and the
//! new state with the scaled error estimate of `dop853.f` (module docs of [`super`]).

use super::arith::Arith;
use super::system::OdeSystem;
use super::tableau::{A, B, BHH, C, ER};

/// Stage derivatives of one step: `k[0..12]` are stages 1–12, `k[12] = f(t, y)` at
/// the step's end (stage 13, the next step's `k₁`).
pub(super) type Stages<const N: usize> = [[f64; N]; 13];

#[inline(always)]
pub(super) fn all_finite<const N: usize>(y: &[f64; N]) -> bool {
    y.iter().all(|v| v.is_finite())
}

/// Stage `I+1` (0-based `I` in `1..12`): `k_I = f(t + c h, y + h Σ_{j<I} a_Ij k_j)`.
/// `I` is a const so that the zero coefficients are skipped at compile time.
#[inline(always)]
fn stage<F: Arith, S: OdeSystem<N>, const N: usize, const I: usize>(
    sys: &S,
    t: f64,
    h: f64,
    y: &[f64; N],
    k: &mut Stages<N>,
    ytmp: &mut [f64; N],
) {
    let a = &A[I];
    for i in 0..N {
        let mut acc = a[0] * k[0][i];
        for j in 1..I {
            if a[j] != 0.0 {
                acc = F::mul_add(a[j], k[j][i], acc);
            }
        }
        ytmp[i] = F::mul_add(h, acc, y[i]);
    }
    sys.rhs(t + C[I] * h, ytmp, &mut k[I]);
}

/// Stages 2–12 of a step from `(t, y)` with `k[0] = f(t, y)` given (11 RHS calls).
#[inline(always)]
pub(super) fn rk_stages<F: Arith, S: OdeSystem<N>, const N: usize>(
    sys: &S,
    t: f64,
    h: f64,
    y: &[f64; N],
    k: &mut Stages<N>,
) {
    let mut ytmp = [0.0; N];
    stage::<F, S, N, 1>(sys, t, h, y, k, &mut ytmp);
    stage::<F, S, N, 2>(sys, t, h, y, k, &mut ytmp);
    stage::<F, S, N, 3>(sys, t, h, y, k, &mut ytmp);
    stage::<F, S, N, 4>(sys, t, h, y, k, &mut ytmp);
    stage::<F, S, N, 5>(sys, t, h, y, k, &mut ytmp);
    stage::<F, S, N, 6>(sys, t, h, y, k, &mut ytmp);
    stage::<F, S, N, 7>(sys, t, h, y, k, &mut ytmp);
    stage::<F, S, N, 8>(sys, t, h, y, k, &mut ytmp);
    stage::<F, S, N, 9>(sys, t, h, y, k, &mut ytmp);
    stage::<F, S, N, 10>(sys, t, h, y, k, &mut ytmp);
    stage::<F, S, N, 11>(sys, t, h, y, k, &mut ytmp);
}

/// New state `y_new = y + h Σ b k` and the scaled error `err` of dop853.f, in one pass.
#[inline(always)]
pub(super) fn combine_with_error<F: Arith, const N: usize>(
    h: f64,
    y: &[f64; N],
    k: &Stages<N>,
    y_new: &mut [f64; N],
    rtol: f64,
    atol: f64,
) -> f64 {
    let mut err5 = 0.0;
    let mut err3 = 0.0;
    for i in 0..N {
        let mut bk = B[0] * k[0][i];
        let mut e5 = ER[0] * k[0][i];
        for j in 1..12 {
            if B[j] != 0.0 {
                bk = F::mul_add(B[j], k[j][i], bk);
            }
            if ER[j] != 0.0 {
                e5 = F::mul_add(ER[j], k[j][i], e5);
            }
        }
        let yn = F::mul_add(h, bk, y[i]);
        y_new[i] = yn;
        let e3 = F::mul_add(
            -BHH[11],
            k[11][i],
            F::mul_add(-BHH[8], k[8][i], F::mul_add(-BHH[0], k[0][i], bk)),
        );
        let inv_sk = 1.0 / F::mul_add(rtol, y[i].abs().max(yn.abs()), atol);
        let (e5, e3) = (e5 * inv_sk, e3 * inv_sk);
        err5 = F::mul_add(e5, e5, err5);
        err3 = F::mul_add(e3, e3, err3);
    }
    let mut deno = err5 + 0.01 * err3;
    if deno <= 0.0 {
        deno = 1.0;
    }
    h.abs() * err5 * (1.0 / (N as f64 * deno)).sqrt()
}

/// One step of size `h` from `(t, y)` with `k[0] = f(t, y)` given; fills all 13
/// stage derivatives and returns `y_new` (no error control).
#[cfg(test)]
pub(super) fn single_step<S: OdeSystem<N>, const N: usize>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    h: f64,
    k: &mut Stages<N>,
) -> [f64; N] {
    rk_stages::<super::Plain, S, N>(sys, t, h, y, k);
    let mut y_new = [0.0; N];
    let _ = combine_with_error::<super::Plain, N>(h, y, k, &mut y_new, 1.0, 1.0);
    sys.rhs(t + h, &y_new, &mut k[12]);
    y_new
}

/// `n` fixed steps from `t0` to `t_end` (for the convergence-order test).
#[cfg(test)]
fn integrate_fixed<S: OdeSystem<N>, const N: usize>(
    sys: &S,
    t0: f64,
    y0: [f64; N],
    t_end: f64,
    n: usize,
) -> [f64; N] {
    let h = (t_end - t0) / n as f64;
    let mut k: Stages<N> = [[0.0; N]; 13];
    let mut y = y0;
    sys.rhs(t0, &y, &mut k[0]);
    for m in 0..n {
        let t = t0 + m as f64 * h;
        y = single_step(sys, t, &y, h, &mut k);
        k[0] = k[12];
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::test_problems::*;

    #[test]
    fn analytic_convergence_order() {
        // Fixed steps h, h/2, h/4: observed order log2(e(h)/e(h/2)) ≥ 7.5.
        // Harmonic oscillator on [0, 10], exact (cos t, −sin t).
        let e: Vec<f64> = [10, 20, 40]
            .iter()
            .map(|&n| {
                let y = integrate_fixed(&harmonic, 0.0, [1.0, 0.0], 10.0, n);
                max_abs_diff(&y, &harmonic_exact(10.0))
            })
            .collect();
        let p = observed_orders(&e);
        assert!(p.iter().all(|&p| p >= 7.5), "errors {e:?}, orders {p:?}");
        // Non-autonomous y' = cos(t) y on [0, 10], exact exp(sin t): this checks the
        // nodes c_i too (with c12 = 0 the order collapses).
        let e: Vec<f64> = [10, 20, 40]
            .iter()
            .map(|&n| {
                let y = integrate_fixed(&cos_growth, 0.0, [1.0], 10.0, n);
                (y[0] - 10.0_f64.sin().exp()).abs()
            })
            .collect();
        let p = observed_orders(&e);
        assert!(p.iter().all(|&p| p >= 7.5), "errors {e:?}, orders {p:?}");
    }
}
