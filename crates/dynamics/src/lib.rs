//! Kirchhoff equations of a rigid body in an ideal fluid (Oguns & Hanna, "Some
//! explorations of Kirchhoff dynamics", referred to as "the paper").
//!
//! # Equations and conventions
//! State `x = (P, L)` in the body frame; `P = M·U + S·Ω`, `L = I·Ω + Sᵀ·U`;
//! `Ṗ = P × Ω`, `L̇ = L × Ω + P × U` (paper eq. kirch). Invariants: energy
//! `E = ½(U·P + Ω·L)`, `P·P` and `L·P`. Axes are indexed `0, 1, 2` for the paper's
//! `a, b, c`. Jacobi functions use the parameter `m = k²` throughout.
//!
//! # Symbols
//! | symbol | here | meaning |
//! |---|---|---|
//! | `M, I, S` | [`Body::m`], [`Body::i`], [`Body::s`] | mass, inertia, propeller tensors |
//! | `M_s` | [`Body::solid_mass`] | solid mass of an ellipsoid |
//! | `α, β, γ` | [`Body::lamb_abg`] | Lamb's ellipsoid coefficients |
//! | `r` | `ratio` | `P·P / E` (the paper's printed ratio; DESIGN.md §1) |
//! | `ρ` | `rho` | `r / 2 = P·P / (2E)` |
//! | `γ` (planar) | [`planar::PlanarOrbit::gamma`] | `ρ / M_k` |
//! | `η`, `k`, `τ` | [`planar::PlanarOrbit`] | frequency, modulus, period of a planar orbit |
//!
//! # Modules
//! - [`body`]: tensors, the right-hand side, its Jacobian, invariants.
//! - [`ode`]: an adaptive Dormand–Prince 8(5,3) integrator with dense output and events.
//! - [`elliptic`]: Jacobi elliptic functions and `K(m)`.
//! - [`planar`]: the six planar modes (tumble and flutter) in closed form.
//! - [`pure`]: pure modes and their closed-form linear stability (paper §3.1).
//! - [`trajectory`]: the body's motion in space, initial conditions on the constraint
//!   manifold, Poincaré sections and the largest Lyapunov exponent (paper §4–5).
//! - [`roots`]: Brent's root finder, shared by the event locator and the Floquet crate.
//!
//! # A way in
//! Two small programs in `crates/dynamics/examples/` show the library end to end:
//! `trajectory_invariants.rs` integrates a trajectory of the paper's body and prints the
//! drift of `E`, `P·P` and `L·P`; `initial_condition.rs` puts a state on the constraint
//! manifold of given `P·P`, `E`, `L·P` with [`trajectory::solve_ic`] and checks it
//! (`cargo run --release -p kirchhoff-dynamics --example initial_condition`). The main
//! entry points [`ode::Dop853::integrate`], [`trajectory::solve_ic`] and
//! [`planar::PlanarOrbit`] carry runnable examples.

pub mod body;
pub mod elliptic;
pub mod ode;
pub mod planar;
pub mod pure;
pub mod roots;
#[doc(hidden)]
pub mod testutil;
pub mod trajectory;

pub use body::{Body, Ellipsoid, Invariants, Mat3, State, Vec3};

/// Errors of the dynamics crate.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum DynamicsError {
    /// A scalar parameter outside its allowed range.
    #[error("invalid {name} = {value:?}: allowed {allowed}")]
    InvalidParameter {
        /// Parameter name as the user gives it.
        name: &'static str,
        /// Offending value.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
    /// A tensor that is not finite, not symmetric, or not positive definite.
    #[error("invalid tensor {name}: {reason}")]
    InvalidTensor {
        /// Which tensor.
        name: &'static str,
        /// Why it is rejected.
        reason: String,
    },
    /// A mode that does not exist for this body and ratio.
    #[error("mode {mode} does not exist at ratio r = {ratio:?}: it exists for {range}")]
    ModeDoesNotExist {
        /// The mode's name.
        mode: String,
        /// `r = P·P/E`.
        ratio: f64,
        /// Its existence range in words.
        range: String,
    },
    /// The body is not of the kind the computation needs (e.g. planar modes need
    /// diagonal tensors and `S = 0`).
    #[error("unsupported body: {0}")]
    UnsupportedBody(String),
}
