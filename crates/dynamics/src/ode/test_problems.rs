//! Test problems with closed-form solutions and helpers shared by the integrator's tests.

use super::{Dop853, OdeOptions};

/// The harmonic oscillator `y₀' = y₁`, `y₁' = −y₀`.
pub(crate) fn harmonic(_t: f64, y: &[f64; 2], d: &mut [f64; 2]) {
    d[0] = y[1];
    d[1] = -y[0];
}

/// `y = (cos t, −sin t)`.
pub(crate) fn harmonic_exact(t: f64) -> [f64; 2] {
    [t.cos(), -t.sin()]
}

/// `y' = cos(t) y`, non-autonomous, `y = y(0) exp(sin t)`.
pub(crate) fn cos_growth(t: f64, y: &[f64; 1], d: &mut [f64; 1]) {
    d[0] = t.cos() * y[0];
}

/// `max_i |a_i − b_i|`.
pub(crate) fn max_abs_diff<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Observed orders `log2(e(h)/e(h/2))` of successive halvings.
pub(crate) fn observed_orders(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

/// An integrator with the given tolerances and otherwise default options.
pub(crate) fn solver(rtol: f64, atol: f64) -> Dop853 {
    Dop853::new(OdeOptions {
        rtol,
        atol,
        ..OdeOptions::default()
    })
    .unwrap()
}
