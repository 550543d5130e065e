//! Step-size selection of `dop853.f`: the controller constants, the step-size factors
//! after an accepted or rejected step, and Hairer's initial step `HINIT`.

use super::system::OdeSystem;

// Step-size controller constants of dop853.f.
/// Lund stabilization `β` (Hairer's default 0: plain controller).
const BETA: f64 = 0.0;
/// Exponent `1/8 − 0.2 β`.
const EXPO1: f64 = 1.0 / 8.0 - BETA * 0.2;
/// `1/fac1` with `fac1 = 0.333`: the largest step decrease is `h/3`.
pub(super) const FACC1: f64 = 1.0 / 0.333;
/// `1/fac2` with `fac2 = 6`: the largest step increase is `6h`.
const FACC2: f64 = 1.0 / 6.0;
/// Rounding unit used in the step-size underflow test.
pub(super) const UROUND: f64 = f64::EPSILON;

/// dop853.f's step-size factors from the error `err` of a step: `(fac11, fac)`, with
/// `h_new = h / fac` after an accepted step (`1/6 ≤ h_new/h ≤ 1/0.333`) and
/// `h / min(1/0.333, fac11/safety)` after a rejected one. `err^(1/8)` by three square roots
/// (EXPO1 = 1/8 for BETA = 0), and the Lund stabilization only when BETA ≠ 0: `powf` was
/// 6 % of a Floquet evaluation.
#[inline(always)]
pub(super) fn step_factors(err: f64, facold: f64, safety: f64) -> (f64, f64) {
    let fac11 = if BETA == 0.0 {
        err.sqrt().sqrt().sqrt()
    } else {
        err.powf(EXPO1)
    };
    let fac = if BETA == 0.0 {
        fac11
    } else {
        fac11 / facold.powf(BETA)
    };
    (fac11, FACC2.max(FACC1.min(fac / safety)))
}

/// Hairer's `HINIT` for order 8 (one RHS evaluation); `f0 = f(t, y)`.
pub(super) fn initial_step<S: OdeSystem<N>, const N: usize>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    f0: &[f64; N],
    posneg: f64,
    h_max: f64,
    rtol: f64,
    atol: f64,
) -> f64 {
    let (h, dnf) = initial_guess(y, f0, posneg, h_max, rtol, atol);
    // Explicit Euler step, then an estimate of the second derivative.
    let mut y1 = [0.0; N];
    for i in 0..N {
        y1[i] = y[i] + h * f0[i];
    }
    let mut f1 = [0.0; N];
    sys.rhs(t + h, &y1, &mut f1);
    initial_refine(y, f0, &f1, h, dnf, posneg, h_max, rtol, atol)
}

/// First half of `HINIT`: the guess `h` from `‖y‖/‖f0‖` (and `‖f0‖²` scaled), before the
/// explicit Euler step `y + h f0` whose derivative [`initial_refine`] needs.
#[inline(always)]
pub(super) fn initial_guess<const N: usize>(
    y: &[f64; N],
    f0: &[f64; N],
    posneg: f64,
    h_max: f64,
    rtol: f64,
    atol: f64,
) -> (f64, f64) {
    let (mut dnf, mut dny) = (0.0, 0.0);
    for i in 0..N {
        let sk = atol + rtol * y[i].abs();
        dnf += (f0[i] / sk) * (f0[i] / sk);
        dny += (y[i] / sk) * (y[i] / sk);
    }
    let h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    (h.min(h_max).copysign(posneg), dnf)
}

/// Second half of `HINIT`, from `f1 = f(t + h, y + h f0)`.
#[inline(always)]
pub(super) fn initial_refine<const N: usize>(
    y: &[f64; N],
    f0: &[f64; N],
    f1: &[f64; N],
    h: f64,
    dnf: f64,
    posneg: f64,
    h_max: f64,
    rtol: f64,
    atol: f64,
) -> f64 {
    let mut der2 = 0.0;
    for i in 0..N {
        let sk = atol + rtol * y[i].abs();
        der2 += ((f1[i] - f0[i]) / sk) * ((f1[i] - f0[i]) / sk);
    }
    let der2 = der2.sqrt() / h;
    // h^8 · max(‖f0‖, ‖y''‖) = 0.01
    let der12 = der2.abs().max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 {
        1e-6_f64.max(h.abs() * 1e-3)
    } else {
        // x^(1/8) by three square roots (a step-size guess: the last bits do not matter)
        (0.01 / der12).sqrt().sqrt().sqrt()
    };
    (100.0 * h.abs()).min(h1).min(h_max).copysign(posneg)
}
