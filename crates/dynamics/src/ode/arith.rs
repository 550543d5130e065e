//! How the integrator's sums are rounded: [`Plain`] (`a·b + c`, two roundings) or
//! [`Fused`] (`a.mul_add(b, c)`, one rounding). The stage sums, the solution update and
//! the error norm of [`Dop853`](super::Dop853) and of [`Lanes`](super::Lanes) are written
//! once over this trait, so the scalar and the lane-wise integrators do the same
//! operations in the same order under either rounding and stay bitwise equal.
//!
//! `f64::mul_add` is exactly rounded on every target (IEEE 754 fusedMultiplyAdd): with
//! hardware FMA (compiled in a `#[target_feature(enable = "fma")]` function, or on
//! aarch64) it is one instruction, elsewhere a call to the C library's `fma`, slower but
//! the same number. So the choice of [`Arith`] decides the results, the instructions only
//! the speed; [`fused_is_fast`] says whether [`Fused`] runs in hardware on this CPU.

/// The rounding of `a·b + c` (see the module documentation).
pub trait Arith: Copy + Default + Send + Sync + std::fmt::Debug + 'static {
    /// `true` for [`Fused`].
    const FUSED: bool;
    /// `a·b + c`.
    fn mul_add(a: f64, b: f64, c: f64) -> f64;
}

/// `a·b + c` with two roundings (the product, then the sum): what a build without FMA
/// computes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Plain;

/// `a·b + c` with one rounding (`f64::mul_add`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Fused;

impl Arith for Plain {
    const FUSED: bool = false;
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        a * b + c
    }
}

impl Arith for Fused {
    const FUSED: bool = true;
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
}

/// Whether this CPU does [`Fused`] in hardware (x86-64 with FMA3, checked at run time;
/// aarch64 always); elsewhere `Fused` is correct but slow, and callers choose [`Plain`].
pub fn fused_is_fast() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(target_arch = "aarch64")]
    {
        true
    }
    #[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
    {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn analytic_fused_rounds_once() {
        // (1 + 2⁻²⁷)² − 1 = 2⁻²⁶ + 2⁻⁵⁴ exactly; the rounded product loses the 2⁻⁵⁴.
        let a = 1.0 + 2f64.powi(-27);
        assert_eq!(Fused::mul_add(a, a, -1.0), 2f64.powi(-26) + 2f64.powi(-54));
        assert_eq!(Plain::mul_add(a, a, -1.0), 2f64.powi(-26));
    }
}
