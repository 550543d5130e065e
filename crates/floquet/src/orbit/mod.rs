//! Periodic orbits of the full six-dimensional Kirchhoff system: shooting on a Poincaré
//! section, the 6×6 monodromy and its multipliers (issue 15, part 1).
//!
//! # The problem and why it is singular
//! The Kirchhoff equations are a Poisson system on `(P, L)` with two Casimirs `P·P`,
//! `L·P` and the energy `E`. A periodic orbit is not isolated in R⁶: it lies in a
//! three-parameter family (one orbit per level set of the three invariants, generically)
//! and can be started anywhere along itself. Its 6×6 monodromy `Φ` therefore has the
//! multiplier 1 four times — the time shift (`Φ f = f`), the energy (a Jordan block with
//! the time shift: the period changes along the family) and the two Casimirs — and the
//! plain shooting equations `φ_T(x₀) − x₀ = 0` have a singular Jacobian `[Φ − 1, f]`.
//!
//! # The formulation used: a map-level unfolding (bordered square system)
//! Unknowns `z = (x₀, T, β₁, β₂, β₃)`, ten equations:
//!
//! ```text
//! φ_T(x₀) − x₀ + Σᵢ βᵢ ∇Gᵢ(x₀) = 0      (6, closure)
//! n·x₀ − c                    = 0      (1, the section: fixes the phase)
//! Gᵢ(x₀) − gᵢ                 = 0      (3, the invariants P·P, L·P, E)
//! ```
//!
//! The section row fixes the phase, the invariant rows fix the level set, and the
//! columns `∇Gᵢ` with the unfolding parameters `βᵢ` make the system square (this is the
//! unfolding of Muñoz-Almaraz, Freire, Galán, Doedel & Vanderbauwhede, Physica D 181
//! (2003), applied to the map rather than the vector field). Why the solutions are
//! exactly the periodic orbits: every `Gᵢ` is a quadratic form, so for any `x, y`
//! `Gⱼ(y) − Gⱼ(x) = ∇Gⱼ(½(x + y))·(y − x)` exactly. With `y = φ_T(x₀)` the left side is
//! zero (the flow conserves `Gⱼ`), and the closure row gives `y − x₀ = −Σ βᵢ∇Gᵢ(x₀)`, so
//! `Σᵢ βᵢ ∇Gⱼ(m)·∇Gᵢ(x₀) = 0` with the nonsingular Gram-like matrix of the gradients
//! near the orbit: `β = 0`. At a numerical solution `β` absorbs the integrator's drift of
//! the invariants (reported as [`PeriodicOrbit::unfolding`], of the order of the
//! tolerance). The Jacobian `[[Φ − 1 + Σβᵢ Hᵢ, f(φ_T x₀), ∇G], [nᵀ, 0, 0], [∇Gᵀ, 0, 0]]`
//! is nonsingular at a nondegenerate orbit (non-trivial multiplier ≠ 1) crossing the
//! section transversally, so Newton converges quadratically. It was chosen over the
//! reduction to coordinates on section ∩ level set (which needs a chart of a curved
//! 2-surface and root branches of the invariant equations) and over the vector-field
//! unfolding `ẋ = f + Σ βᵢ ∇Gᵢ` (18 more variational equations for `∂φ/∂β`): it uses
//! only `Φ`, which the multipliers need anyway.
//!
//! # The monodromy and the multipliers
//! `Φ` is integrated with the variational equations `Φ̇ = J(x)Φ`
//! ([`Body::tangent`](kirchhoff_dynamics::Body::tangent)) in segments, each from the
//! identity, ending once an entry exceeds [`OrbitOptions::max_segment_growth`]; `Φ` is
//! their product ([`Monodromy6`]), as the Floquet crate does for the 3×3 block.
//!
//! The multipliers are read off `Φ` in an orthonormal basis adapted to the structure
//! ([`analyse`]): `w₁ ∥ f(x₀)`, `w₂, w₃` completing the tangent space of the level set
//! `W = {δ : ∇Gᵢ·δ = 0}`, and `u₁, u₂, u₃` spanning the gradients. Since `Φ f = f` and
//! `∇Gᵢᵀ Φ = ∇Gᵢᵀ` exactly, `Bᵀ Φ B` is block upper triangular with diagonal blocks
//! `1` (time shift), `M₂` (2×2, the linearized Poincaré map on the level set: `det M₂ =
//! 1`, eigenvalues `ℓ, 1/ℓ`) and `Q = 1₃` (the Casimirs and the energy). The trivial
//! multipliers are the entry `(w₁, w₁)` and the eigenvalues of `Q`; their distance from
//! 1, the lower blocks and `det M₂ − 1` are reported as checks. The non-trivial pair
//! comes from `ℓ + 1/ℓ = Tr M₂` (no cancellation when `ℓ` is large, unlike the eigen
//! decomposition of `Φ`, which mixes in the Jordan block). For a planar orbit
//! `Tr Φ = 3 + Tr C` with `C` the 3×3 monodromy of the Floquet crate.
//!
//! # Classification
//! With `s = Tr M₂` known to `±tol` (`tol = 100·rtol·max(1, ‖M₂‖)`): elliptic
//! (`|s| < 2`, a pair on the unit circle), hyperbolic (`s > 2`), flip-hyperbolic
//! (`s < −2`, `ℓ < −1`), parabolic (`s = 2` within `tol`: a branch point) and
//! flip-parabolic (`s = −2`: a period doubling).
//!
//! # Files
//! - `linalg.rs`: 6×6 products, the adapted basis, a pivoted LU solve.
//! - `flow.rs`: the variational system and the segmented monodromy ([`monodromy6`]).
//! - `multipliers.rs`: the reduction above ([`analyse`], [`OrbitMultipliers`]).
//! - `shoot.rs`: the first return to the section and Newton ([`find_orbit`]).
//! - `system.rs`, `multiple.rs`: the multiple-shooting system (segment states as
//!   unknowns, each segment's monodromy as its Jacobian block) and Newton on it
//!   ([`find_orbit_multiple`]).
//! - `continuation.rs`, `branch.rs`: pseudo-arclength continuation in `r` with located
//!   folds, branch points and period doublings ([`continue_family`]); starts from a
//!   planar mode, an orbit, or a branch switch ([`FamilyStart`]).
//! - `diagram.rs`: every branch switch along a body's zone diagram ([`orbit_diagram`]).
//! - `scale.rs`: the body's scales and its unit body, on which the diagram's and the
//!   CLI's continuations run so that they are scale-free ([`BodyScales`]).

mod branch;
mod continuation;
mod diagram;
mod flow;
mod linalg;
mod multiple;
mod multipliers;
mod scale;
mod shoot;
mod system;

pub use branch::{SCAN_MAX_POINTS, continue_switched, scan_planar};
pub use continuation::{
    ContinuationOptions, EventKind, FamilyEvent, FamilyPoint, FamilyStart, NEAR_PLANAR,
    OrbitFamily, Planarity, StopReason, continue_family, planar_mode_at, planarity,
};
pub use diagram::{
    DiagramFamily, DiagramOptions, FamilyStatus, HOMOCLINIC_GROWTH, HOMOCLINIC_R, Homoclinic,
    LOCATED, NotSwitched, orbit_diagram,
};
pub use flow::{Monodromy6, monodromy6};
pub use linalg::Mat6;
pub use multiple::{MultiOrbit, find_orbit_multiple};
pub use multipliers::{OrbitMultipliers, OrbitStability, analyse};
pub use scale::BodyScales;
pub(crate) use shoot::validate_guess;
pub use shoot::{OrbitGuess, PeriodicOrbit, find_orbit, first_return};

use kirchhoff_dynamics::Invariants;
use kirchhoff_dynamics::ode::{Direction, OdeError};
use kirchhoff_dynamics::trajectory::Plane;

/// A Poincaré section: the plane and which crossings count.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section {
    /// The plane `n·x = c` in `(P, L)`.
    pub plane: Plane,
    /// Which crossings count as returns.
    pub direction: Direction,
}

/// Options of the orbit search and of the monodromy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitOptions {
    /// Relative and absolute tolerance of the integrations, in `[1e-14, 1e-6]`.
    /// Default `1e-12`.
    pub rtol: f64,
    /// A monodromy segment ends once an entry of its fundamental matrix exceeds this,
    /// `≥ 2`. Default `1e3` (as [`FloquetOptions`](crate::FloquetOptions)).
    pub max_segment_growth: f64,
    /// Newton stops once the scaled residual (closure relative to `‖x₀‖∞`, section,
    /// invariants relative to their values) is at most this, in `[1e-14, 1e-6]`.
    /// Default `1e-11`.
    pub newton_tol: f64,
    /// The converged orbit must close to this (relative to `‖x₀‖∞`) or it is an error.
    /// Default `1e-10`.
    pub max_closure: f64,
    /// Newton iterations at most, `≥ 1`. Default 30.
    pub max_iterations: u32,
    /// The guessed period is the time to the `returns`-th return to the section, `≥ 1`
    /// (2 for an orbit that crosses the section twice in the chosen direction). Default 1.
    pub returns: u32,
    /// The first return is looked for up to this time (> 0), in units of the body's time
    /// scale at the guess's energy `E`, `√(i/E)` with `i = I_max/I_max°` (the paper's
    /// body's, [`BodyScales`]): the same on every scaled copy of a body (times scale as
    /// `k⁴` under size × `k`, as `1/√E` under energy). Default `1e3` (`1e3` time units
    /// on the paper's body at `E = 1`).
    pub search_time: f64,
    /// Attempted integration steps per integration (`≥ 1`). Default `10⁶`.
    pub max_steps: u64,
}

impl Default for OrbitOptions {
    fn default() -> Self {
        Self {
            rtol: 1e-12,
            max_segment_growth: 1e3,
            newton_tol: 1e-11,
            max_closure: 1e-10,
            max_iterations: 30,
            returns: 1,
            search_time: 1e3,
            max_steps: 1_000_000,
        }
    }
}

impl OrbitOptions {
    /// Checks every field's range (errors name the field).
    pub fn validate(&self) -> Result<(), OrbitError> {
        let bad =
            |name: &'static str, reason: String| Err(OrbitError::InvalidInput { name, reason });
        if !(self.rtol >= 1e-14 && self.rtol <= 1e-6) {
            return bad(
                "rtol",
                format!("{} (allowed 1e-14 ≤ rtol ≤ 1e-6)", self.rtol),
            );
        }
        if !(self.max_segment_growth >= 2.0) {
            return bad(
                "max_segment_growth",
                format!("{} (allowed ≥ 2)", self.max_segment_growth),
            );
        }
        if !(self.newton_tol >= 1e-14 && self.newton_tol <= 1e-6) {
            return bad(
                "newton_tol",
                format!("{} (allowed 1e-14 ≤ newton_tol ≤ 1e-6)", self.newton_tol),
            );
        }
        if !(self.max_closure > 0.0 && self.max_closure.is_finite()) {
            return bad("max_closure", format!("{} (allowed > 0)", self.max_closure));
        }
        if self.max_iterations < 1 {
            return bad("max_iterations", "0 (allowed ≥ 1)".into());
        }
        if self.returns < 1 {
            return bad("returns", "0 (allowed ≥ 1)".into());
        }
        if !(self.search_time > 0.0 && self.search_time.is_finite()) {
            return bad("search_time", format!("{} (allowed > 0)", self.search_time));
        }
        if self.max_steps < 1 {
            return bad("max_steps", "0 (allowed ≥ 1)".into());
        }
        Ok(())
    }
}

/// Errors of the orbit search.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum OrbitError {
    /// The integrator failed.
    #[error("integration failed: {0}")]
    Integration(#[from] OdeError),
    /// An argument or option out of range.
    #[error("invalid {name}: {reason}")]
    InvalidInput {
        /// Which argument.
        name: &'static str,
        /// Why.
        reason: String,
    },
    /// The trajectory of the guess does not return to the section often enough.
    #[error(
        "the trajectory from the guess crosses the section {found} time(s) up to t = {t_end} \
         ({needed} needed: the first crossing and {returns} return(s))"
    )]
    NoReturn {
        /// Crossings found.
        found: usize,
        /// Crossings needed.
        needed: usize,
        /// Returns asked for.
        returns: u32,
        /// The search horizon.
        t_end: f64,
    },
    /// The orbit runs (nearly) tangent to the section, where the phase is not fixed.
    #[error("the orbit is not transversal to the section: |n·f|/(|n||f|) = {0:e}")]
    NotTransversal(f64),
    /// Newton did not reach the tolerance.
    #[error(
        "Newton did not converge: after {iterations} iteration(s) the residual is {residual:e} \
         (best {best:e}; wanted ≤ {wanted:e}): {reason}"
    )]
    NoConvergence {
        /// Iterations done.
        iterations: u32,
        /// The residual at the last iterate.
        residual: f64,
        /// The smallest residual reached.
        best: f64,
        /// The tolerance.
        wanted: f64,
        /// What stopped it.
        reason: String,
    },
    /// The monodromy overflows (multipliers beyond about `1e300`).
    #[error("the monodromy overflows (log of its scale {0:.1}): too unstable for single shooting")]
    Overflow(f64),
    /// The gradients of the invariants or the vector field are dependent at the orbit
    /// (a rest point, `P = 0`, or `L ∥ P` with `f = 0`).
    #[error("degenerate orbit: {0}")]
    Degenerate(String),
    /// A scan of a planar mode ([`scan_planar`]) stopped before the end of its window:
    /// the events beyond are unknown.
    #[error(
        "the scan of {mode} over r in [{r_lo}, {r_hi}] stopped at r = {r} after {points} \
         points ({stop}): its events beyond are unknown"
    )]
    ScanIncomplete {
        /// The mode's name.
        mode: String,
        /// The window.
        r_lo: f64,
        /// See `r_lo`.
        r_hi: f64,
        /// Where it stopped.
        r: f64,
        /// The points computed.
        points: usize,
        /// Why it stopped.
        stop: String,
    },
}

/// The invariants as the ordered triple `(P·P, L·P, E)` used by the equations.
pub(crate) fn targets(inv: &Invariants) -> [f64; 3] {
    [inv.p_dot_p, inv.l_dot_p, inv.energy]
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_continuation;
#[cfg(test)]
mod tests_multiple;
#[cfg(test)]
mod tests_neighbours;
#[cfg(test)]
mod tests_tree;
