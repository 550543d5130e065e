//! Options of a Floquet evaluation and their validation.

use crate::FloquetError;
use kirchhoff_dynamics::ode::OdeOptions;

/// Options of a Floquet evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FloquetOptions {
    /// Relative tolerance of the integration, in `[1e-14, 1e-3]`. Default `1e-10`.
    pub rtol: f64,
    /// Absolute tolerance; `0` means `rtol` (the state is normalized so that the
    /// fundamental matrix starts at the identity). Default `0`.
    pub atol: f64,
    /// A segment ends once the largest entry of its fundamental matrix exceeds this,
    /// in `[2, 1e300]`. Default `1e3`. Use `f64::MAX` (or [`FloquetOptions::single_shot`])
    /// for one segment.
    pub max_segment_growth: f64,
    /// Number of equally spaced checkpoints per period where a new segment starts from
    /// the closed-form base orbit, in `[1, 1000]`. Default 4.
    pub resync: u32,
    /// Use the reversing symmetry of the orbit: integrate half a period and build `C`
    /// from it (see [`monodromy`](crate::monodromy())). Default `true`.
    pub symmetry: bool,
    /// With `symmetry`, also use the reversing symmetry about `τ/4`: integrate a quarter
    /// period. Default `true`.
    pub quarter: bool,
    /// The work budget of one point: attempted steps (accepted + rejected) summed over
    /// all its segments, `≥ 1`. Default [`FloquetOptions::DEFAULT_MAX_STEPS`]. A point
    /// that needs more fails with [`FloquetError::WorkBudget`] (steps, `t`, `h`).
    pub max_steps: u64,
}

impl Default for FloquetOptions {
    fn default() -> Self {
        Self {
            rtol: 1e-10,
            atol: 0.0,
            max_segment_growth: 1e3,
            resync: 4,
            symmetry: true,
            quarter: true,
            max_steps: Self::DEFAULT_MAX_STEPS,
        }
    }
}

impl FloquetOptions {
    /// The default [`FloquetOptions::max_steps`]: `10⁶` attempted steps, at most about a
    /// second of one core (the worst case, a segment restarted after every step: 1.3·10⁷
    /// right-hand sides, 1.1 s measured; a point left alone in the SIMD lanes finishes on
    /// the scalar integrator, see [`evaluate_many`](crate::evaluate_many)). Every point of the paper's body and of the committed sweeps
    /// takes fewer than 10⁴ (the most: the boundaries next to the separatrices, at
    /// `boundary_rtol = 1e-13`); a point of an extreme tensor body whose out-of-plane
    /// motion is 10⁹ times faster than its orbit would otherwise integrate for hours.
    pub const DEFAULT_MAX_STEPS: u64 = 1_000_000;

    /// The given tolerance with default segmentation.
    pub fn with_rtol(rtol: f64) -> Self {
        Self {
            rtol,
            ..Self::default()
        }
    }

    /// One segment over the period: no re-orthonormalization and no resynchronization
    /// of the base orbit (the plain "practical numerical procedure" of the paper).
    pub fn single_shot(self) -> Self {
        Self {
            max_segment_growth: f64::MAX,
            resync: 1,
            symmetry: false,
            quarter: false,
            ..self
        }
    }

    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), FloquetError> {
        let bad = |name, value, allowed| {
            Err(FloquetError::InvalidOption {
                name,
                value,
                allowed,
            })
        };
        if !(self.rtol >= 1e-14 && self.rtol <= 1e-3) {
            return bad("rtol", self.rtol, "1e-14 <= rtol <= 1e-3");
        }
        if !(self.atol >= 0.0 && self.atol.is_finite()) {
            return bad("atol", self.atol, "a finite number >= 0 (0 = rtol)");
        }
        if !(1..=1000).contains(&self.resync) {
            return bad("resync", self.resync as f64, "1 <= resync <= 1000");
        }
        if !(self.max_segment_growth >= 2.0) {
            return bad("max_segment_growth", self.max_segment_growth, ">= 2");
        }
        if self.max_steps < 1 {
            return bad("max_steps", self.max_steps as f64, ">= 1");
        }
        Ok(())
    }

    pub(crate) fn ode(&self) -> OdeOptions {
        OdeOptions {
            rtol: self.rtol,
            atol: if self.atol > 0.0 {
                self.atol
            } else {
                self.rtol
            },
            // (no segment can use more than the point; the segments share the budget
            // through the accumulator's StepBudget)
            max_steps: self.max_steps,
            ..OdeOptions::default()
        }
    }
}
