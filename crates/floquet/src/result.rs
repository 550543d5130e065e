//! The result of one Floquet evaluation.

use crate::mat3::mul3;
use crate::{Stability, cubic};
use kirchhoff_dynamics::ode::OdeStats;
use kirchhoff_dynamics::planar::PlanarOrbit;
use kirchhoff_dynamics::pure::Complex;

/// The result of one Floquet evaluation of a planar mode.
#[derive(Clone, Debug, PartialEq)]
pub struct FloquetResult {
    /// The planar orbit (mode, `r`, `E`, `k`, `τ` …).
    pub orbit: PlanarOrbit,
    /// The monodromy matrix divided by `exp(log_scale)`, rows and columns `(p_j, l_i, l_k)`.
    pub monodromy: [[f64; 3]; 3],
    /// `C = exp(log_scale) · monodromy`; zero unless `C` would overflow.
    pub log_scale: f64,
    /// `Tr C` (may be `±inf` if it exceeds the `f64` range; `mu` stays finite).
    pub trace: f64,
    /// Multipliers from the reduced form: `[1, ℓ, 1/ℓ]` with `|ℓ| ≥ 1`.
    pub multipliers: [Complex; 3],
    /// `μ = ln|ℓ|` per period.
    pub mu: f64,
    /// `λ = μ/τ`.
    pub lambda: f64,
    /// The classification, within `trace_tolerance` of the levels.
    pub stability: Stability,
    /// The uncertainty of `Tr C` used to classify: `100·rtol·max(1, ‖C‖, ‖Φ‖‖Φ⁻¹‖)`
    /// (max-norms; `Φ` over the half period when the symmetries are used).
    pub trace_tolerance: f64,
    /// `|det Φ − 1|` of the integrated fundamental matrix (the product of the segments'
    /// determinants; over the integrated part of the period, see `symmetry_fold`).
    pub det_residual: f64,
    /// Drift of the linear first integral `δ(L·P)`: `|w·C − w| / |w|`, relative to
    /// `‖C‖` (max-norm), with `w = (L_j, P_i, P_k)` at `t = 0`.
    pub first_integral_drift: f64,
    /// Largest distance, relative to `max(|P|, |L_j|)`, between the integrated base orbit
    /// at the end of a segment and the closed-form orbit there.
    pub closure_error: f64,
    /// Number of segments.
    pub segments: u32,
    /// `1`, `2` or `4`: the integration covered `τ / fold` (the reversing symmetries
    /// about `t = 0` and `t = τ/4` give the rest).
    pub symmetry_fold: u32,
    /// Integrator statistics summed over the segments.
    pub stats: OdeStats,
}

impl FloquetResult {
    /// Roots of the paper's cubic `ℓ³ − Tr(C) ℓ² + ½[(Tr C)² − Tr(C²)] ℓ − 1 = 0`
    /// (eq. cubic), with its coefficients computed from `C`; NaN when `C` is kept scaled
    /// (`log_scale ≠ 0`, where the coefficients overflow). Classification uses the
    /// reduced form instead (see the crate documentation).
    pub fn cubic_roots(&self) -> [Complex; 3] {
        if self.log_scale != 0.0 {
            return [[f64::NAN, f64::NAN]; 3];
        }
        let c = &self.monodromy;
        let c2 = mul3(c, c);
        let tr2 = c2[0][0] + c2[1][1] + c2[2][2];
        let trace = self.trace;
        cubic::roots(1.0, -trace, 0.5 * (trace * trace - tr2), -1.0)
    }
}
