//! Classification of a monodromy by its trace: stability, the trace tolerance, and the
//! growth and multipliers from the reduced form `ℓ + 1/ℓ = Tr C − 1`.

use crate::mat3::exp_or_one;
use kirchhoff_dynamics::pure::Complex;

/// The uncertainty of `Tr C` in units of `rtol·max(1, ‖C‖_max)` (the reference tests
/// observe ≤ 3).
pub const TRACE_TOL_FACTOR: f64 = 100.0;

/// Linear stability of a planar mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stability {
    /// `−1 ≤ Tr C ≤ 3`: multipliers on the unit circle.
    Stable,
    /// `Tr C > 3`: a real pair `ℓ > 1 > 1/ℓ`.
    Unstable,
    /// `Tr C < −1`: a real pair `ℓ < −1` (period-doubling kind).
    UnstableFlip,
}

impl Stability {
    /// `stable`, `unstable`, `unstable_flip`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Stability::Stable => "stable",
            Stability::Unstable => "unstable",
            Stability::UnstableFlip => "unstable_flip",
        }
    }

    /// Whether the mode is unstable (of either kind).
    pub fn is_unstable(&self) -> bool {
        !matches!(self, Stability::Stable)
    }

    /// The classification of a trace (exact levels). A NaN trace is not checked for and
    /// classifies as stable: the results of this crate never carry one.
    pub fn of_trace(trace: f64) -> Self {
        Self::of_trace_within(trace, 0.0)
    }

    /// The classification of a trace known to `±tol`: within `tol` of the levels 3 and −1
    /// the multipliers are on the unit circle to the accuracy of the computation
    /// (marginal), which counts as stable.
    pub fn of_trace_within(trace: f64, tol: f64) -> Self {
        if trace > 3.0 + tol {
            Stability::Unstable
        } else if trace < -1.0 - tol {
            Stability::UnstableFlip
        } else {
            Stability::Stable
        }
    }

    /// [`Stability::of_trace_within`] in a scaled frame, where every number is divided by
    /// `e^{log_scale}` so that neither the trace nor its tolerance overflow: the scaled
    /// trace and tolerance, and `level_scale = e^{−log_scale}` (the levels 3 and −1 become
    /// `3·level_scale` and `−level_scale`).
    pub(crate) fn of_scaled_trace(trace_scaled: f64, level_scale: f64, tol_scaled: f64) -> Self {
        if trace_scaled - 3.0 * level_scale > tol_scaled {
            Stability::Unstable
        } else if trace_scaled + level_scale < -tol_scaled {
            Stability::UnstableFlip
        } else {
            Stability::Stable
        }
    }
}

/// `μ = acosh(|t|)` from `t = (Tr C − 1)/2 = e^{log_scale}·t_n − ½`, accurate when huge.
pub(crate) fn growth_from_trace(trace_scaled: f64, log_scale: f64) -> f64 {
    let t = (trace_scaled * exp_or_one(log_scale) - 1.0) / 2.0;
    if t.abs() <= 1.0 {
        0.0
    } else if t.abs() < 1e300 {
        t.abs().acosh()
    } else {
        // |t| = e^{log_scale}|Tr_n|/2 overflows (or acosh would): acosh(x) = ln(2x) + O(x⁻²),
        // and the −1 is far below rounding
        log_scale + trace_scaled.abs().ln()
    }
}

/// Multipliers `[1, ℓ, 1/ℓ]` from `t = (Tr C − 1)/2` (`ℓ + 1/ℓ = 2t`); `ℓ` and `1/ℓ` are
/// NaN for a NaN trace.
pub fn multipliers_from_trace(trace: f64) -> [Complex; 3] {
    let t = (trace - 1.0) / 2.0;
    if t.is_nan() {
        return [[1.0, 0.0], [f64::NAN, f64::NAN], [f64::NAN, f64::NAN]];
    }
    if !t.is_finite() {
        let big = if t > 0.0 {
            f64::INFINITY
        } else {
            f64::NEG_INFINITY
        };
        return [[1.0, 0.0], [big, 0.0], [0.0, 0.0]];
    }
    if t.abs() <= 1.0 {
        let s = (1.0 - t * t).sqrt();
        [[1.0, 0.0], [t, s], [t, -s]]
    } else {
        let l = t + t.signum() * (t * t - 1.0).sqrt();
        [[1.0, 0.0], [l, 0.0], [1.0 / l, 0.0]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A NaN trace gave the multipliers `[1, −∞, 0]`, a real pair passed off as a result.
    #[test]
    fn regress_multipliers_of_a_trace_that_is_not_a_number_are_nan() {
        let m = multipliers_from_trace(f64::NAN);
        assert_eq!(m[0], [1.0, 0.0]);
        assert!(m[1..].iter().flatten().all(|v| v.is_nan()), "{m:?}");
        // infinite traces keep their pair
        assert_eq!(
            multipliers_from_trace(f64::INFINITY),
            [[1.0, 0.0], [f64::INFINITY, 0.0], [0.0, 0.0]]
        );
    }
}
