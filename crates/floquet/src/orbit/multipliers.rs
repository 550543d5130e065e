//! The multipliers of a periodic orbit from its 6×6 monodromy, reduced in a basis adapted
//! to the vector field and the invariants (see the module docs of
//! [`orbit`](crate::orbit)).

use super::linalg::{adapted_basis, in_basis};
use super::{Monodromy6, OrbitError};
use crate::TRACE_TOL_FACTOR;
use kirchhoff_dynamics::pure::Complex;
use kirchhoff_dynamics::{Body, State};

/// Linear stability of a periodic orbit from its non-trivial pair `ℓ, 1/ℓ`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum OrbitStability {
    /// `|Tr M₂| < 2`: `ℓ = e^{±iθ}` on the unit circle.
    Elliptic,
    /// `Tr M₂ > 2`: real `ℓ > 1 > 1/ℓ`.
    Hyperbolic,
    /// `Tr M₂ < −2`: real `ℓ < −1`.
    FlipHyperbolic,
    /// `Tr M₂ = 2` within the tolerance: `ℓ = 1` twice (a branch point or fold).
    Parabolic,
    /// `Tr M₂ = −2` within the tolerance: `ℓ = −1` twice (a period doubling).
    FlipParabolic,
}

impl OrbitStability {
    /// `elliptic`, `hyperbolic`, `flip_hyperbolic`, `parabolic`, `flip_parabolic`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Elliptic => "elliptic",
            Self::Hyperbolic => "hyperbolic",
            Self::FlipHyperbolic => "flip_hyperbolic",
            Self::Parabolic => "parabolic",
            Self::FlipParabolic => "flip_parabolic",
        }
    }

    /// The class of `s = ℓ + 1/ℓ` known to `±tol`.
    pub fn of_pair_sum(s: f64, tol: f64) -> Self {
        if (s - 2.0).abs() <= tol {
            Self::Parabolic
        } else if (s + 2.0).abs() <= tol {
            Self::FlipParabolic
        } else if s > 2.0 {
            Self::Hyperbolic
        } else if s < -2.0 {
            Self::FlipHyperbolic
        } else {
            Self::Elliptic
        }
    }
}

/// The multipliers of a periodic orbit and the checks of the trivial ones.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitMultipliers {
    /// `Tr Φ` of the 6×6 monodromy (`= 4 + ℓ + 1/ℓ`; for a planar orbit `3 + Tr C`).
    pub trace6: f64,
    /// `ℓ + 1/ℓ = Tr M₂`, the trace of the reduced 2×2 map.
    pub pair_sum: f64,
    /// Its uncertainty, `100·rtol·max(1, ‖M₂‖_max)`.
    pub pair_sum_tolerance: f64,
    /// `ℓ` and `1/ℓ` (`|ℓ| ≥ 1`, or the pair `e^{±iθ}`), as `[re, im]`.
    pub pair: [Complex; 2],
    /// `μ = ln|ℓ|` (0 for elliptic orbits).
    pub mu: f64,
    /// The class.
    pub stability: OrbitStability,
    /// The four trivial multipliers: the time shift (`(w₁, w₁)` entry) and the
    /// eigenvalues of the block `Q` on the gradients of the Casimirs and energy.
    pub trivial: [Complex; 4],
    /// Their largest distance from 1.
    pub trivial_distance: f64,
    /// `|det M₂ − 1| / max(1, ‖M₂‖²)`.
    pub det_residual: f64,
    /// The largest entry of the blocks of `BᵀΦB` that vanish exactly (`Φ f = f`, `W`
    /// invariant), relative to the largest entry of `Φ`.
    pub block_residual: f64,
    /// The largest entry of `Φ` (`‖Φ‖_max`): the trivial checks are good to about
    /// `rtol·‖Φ‖_max`.
    pub monodromy_norm: f64,
}

/// The gradients of `P·P`, `L·P` and `E` at `x`.
pub(crate) fn gradients(body: &Body, x: &State) -> [[f64; 6]; 3] {
    let v = body.velocities(x);
    [
        [2.0 * x[0], 2.0 * x[1], 2.0 * x[2], 0.0, 0.0, 0.0],
        [x[3], x[4], x[5], x[0], x[1], x[2]],
        v,
    ]
}

/// Eigenvalues of a real 3×3 matrix by faer, sorted by real then imaginary part.
fn eigenvalues3(a: &[[f64; 3]; 3]) -> Result<[Complex; 3], OrbitError> {
    let m = faer::Mat::<f64>::from_fn(3, 3, |r, c| a[r][c]);
    let ev = m
        .eigenvalues()
        .map_err(|_| OrbitError::Degenerate(format!("no eigenvalues of the block Q = {a:?}")))?;
    let mut out = [[0.0; 2]; 3];
    for (o, e) in out.iter_mut().zip(ev.iter()) {
        *o = [e.re, e.im];
    }
    out.sort_by(|p, q| p[0].total_cmp(&q[0]).then(p[1].total_cmp(&q[1])));
    Ok(out)
}

/// The multipliers of the periodic orbit through `x0` whose monodromy is `mono`,
/// integrated with relative tolerance `rtol` (see the module docs of
/// [`orbit`](crate::orbit)).
pub fn analyse(
    body: &Body,
    x0: &State,
    mono: &Monodromy6,
    rtol: f64,
) -> Result<OrbitMultipliers, OrbitError> {
    let phi = mono.unscaled()?;
    let grads = gradients(body, x0);
    let f = body.rhs(x0);
    let basis = adapted_basis(&grads, &f).ok_or_else(|| {
        OrbitError::Degenerate(format!(
            "the vector field and the gradients of P·P, L·P, E are dependent at {x0:?}"
        ))
    })?;
    let a = in_basis(&phi, &basis);
    let norm = phi.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut lower = 0.0f64;
    for r in 1..6 {
        lower = lower.max(a[r][0].abs());
    }
    for r in 3..6 {
        for c in 1..3 {
            lower = lower.max(a[r][c].abs());
        }
    }
    let m2 = [[a[1][1], a[1][2]], [a[2][1], a[2][2]]];
    let m2_norm = m2.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let s = m2[0][0] + m2[1][1];
    let det = m2[0][0] * m2[1][1] - m2[0][1] * m2[1][0];
    let tol = TRACE_TOL_FACTOR * rtol * m2_norm.max(1.0);
    let stability = OrbitStability::of_pair_sum(s, tol);
    let h = 0.5 * s;
    let (pair, mu) = if h.abs() <= 1.0 {
        let im = (1.0 - h * h).sqrt();
        ([[h, im], [h, -im]], 0.0)
    } else {
        let l = h + h.signum() * (h * h - 1.0).sqrt();
        ([[l, 0.0], [1.0 / l, 0.0]], h.abs().acosh())
    };
    let q = [
        [a[3][3], a[3][4], a[3][5]],
        [a[4][3], a[4][4], a[4][5]],
        [a[5][3], a[5][4], a[5][5]],
    ];
    let ev = eigenvalues3(&q)?;
    let trivial = [[a[0][0], 0.0], ev[0], ev[1], ev[2]];
    let trivial_distance = trivial
        .iter()
        .map(|z| (z[0] - 1.0).hypot(z[1]))
        .fold(0.0f64, f64::max);
    let trace6: f64 = (0..6).map(|n| phi[n][n]).sum();
    if !(s.is_finite() && trace6.is_finite() && trivial_distance.is_finite()) {
        return Err(OrbitError::Overflow(mono.log_scale));
    }
    Ok(OrbitMultipliers {
        trace6,
        pair_sum: s,
        pair_sum_tolerance: tol,
        pair,
        mu,
        stability,
        trivial,
        trivial_distance,
        det_residual: (det - 1.0).abs() / m2_norm.powi(2).max(1.0),
        block_residual: lower / norm,
        monodromy_norm: norm,
    })
}
