//! Trajectories of the full system (paper §4–5): the body's motion in space, initial
//! conditions on the constraint manifold, Poincaré sections and the largest Lyapunov
//! exponent. Pure numerics, no I/O.
//!
//! # Motion in space
//! The body-frame state `(P, L)` is completed by the orientation `R` (body → lab) and
//! the centre of mass `x` (lab frame): `Ṙ = R [Ω]×`, `ẋ = R U`. `R` is carried as a unit
//! quaternion `q = (w, x, y, z)`, `R v = q v q*`, with `q̇ = ½ q ⊗ (0, Ω)`. The exact flow
//! keeps `|q| = 1`; to keep the *numerical* `|q|` at 1 the quaternion equation gets the
//! term `κ (1 − |q|²) q`, which vanishes on `|q| = 1` (the solution is unchanged) and
//! pulls rounding and truncation errors back onto it at the rate `2κ`
//! ([`BodyFrameSystem`]). Sampled quaternions are also normalised on output; the
//! largest deviation of the *integrated* `|q|` from 1 is reported
//! at the step ends ([`BodyFrameSamples::max_quat_defect`]) and, before
//! normalisation, at the dense-output samples ([`BodyFrameSamples::max_sample_defect`]).
//!
//! # Initial conditions on the constraint manifold
//! `P·P`, `E = ½ xᵀK⁻¹x` and `L·P` are quadratic forms in `x = (P, L)`. With the unknowns
//! `uₖ` along mutually orthogonal directions `eₖ` (single components, or the magnitude
//! of `P` or `L` along a given direction), `x = x₀ + Σ uₖ eₖ` and each target is a
//! quadratic polynomial in `u`. [`solve_ic`] solves them exactly: a target depending on
//! a single unknown is a quadratic (or linear) equation; a target linear in several
//! unknowns (such as `L·P`) eliminates one of them; two targets quadratic in the
//! squares of two unknowns only (such as `P·P` and `E` in two components of `P` for a
//! diagonal body) form a linear system in the squares. All real roots are returned,
//! filtered by the signs the caller asks for.
//!
//! # Poincaré sections
//! Crossings of a hyperplane `n·y = c` of the state space, located on the dense output
//! by [`EventLocator`](crate::ode::EventLocator) ([`poincare_section`] in `(P, L)`,
//! [`poincare_section_body_frame`] in the 13-dimensional state).
//!
//! # Largest Lyapunov exponent
//! Benettin's method: the tangent vector `δ` of the variational equations
//! `δ̇ = J(x) δ` (with `J` = [`Body::jacobian`](crate::Body::jacobian), evaluated here as
//! the exact bilinear form of the quadratic right-hand side, see
//! [`Body::tangent`](crate::Body::tangent)) is renormalised to unit length (in the
//! body-scaled norm of [`largest_lyapunov`]) every `Δt`;
//! `λ(t_n) = Σ ln|δ(t_k)| / t_n` is the running estimate ([`largest_lyapunov`]).
//!
//! # Files
//! - `quaternion.rs`: unit quaternions as rotations ([`Quat`], [`rotate`], [`body_axes`]).
//! - `body_frame.rs`: the 13-dimensional motion in space ([`BodyFrameSystem`],
//!   [`sample_body_frame`]).
//! - `ic_problem.rs`: the vocabulary of an initial-condition problem ([`IcProblem`],
//!   [`Target`], [`Unknown`], [`IcError`]).
//! - `ic_solve.rs`: its exact solution ([`solve_ic`]).
//! - `poincare.rs`: Poincaré sections ([`Plane`], [`poincare_section`]).
//! - `lyapunov.rs`: the largest Lyapunov exponent ([`largest_lyapunov`]).

mod body_frame;
mod ic_problem;
mod ic_solve;
mod lyapunov;
mod poincare;
mod quaternion;

pub use body_frame::{
    BodyFrameSamples, BodyFrameSystem, FullState, default_kappa, lab_momenta, sample_body_frame,
    sample_body_frame_cancellable,
};
pub use ic_problem::{IcError, IcProblem, IcSolution, Sign, Target, Targets, Unknown};
pub use ic_solve::solve_ic;
pub use lyapunov::{Lyapunov, LyapunovOptions, largest_lyapunov, largest_lyapunov_cancellable};
pub use poincare::{Crossing, Plane, poincare_section, poincare_section_body_frame};
pub use quaternion::{
    IDENTITY, Quat, body_axes, quat_mul, quat_norm, quat_normalize, rotate, rotation_matrix,
};

use crate::body::State;
use crate::ode::OdeError;

/// Names of the six body-frame components, in state order.
pub const COMPONENT_NAMES: [&str; 6] = ["P_a", "P_b", "P_c", "L_a", "L_b", "L_c"];

/// Errors of trajectory computations.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum TrajectoryError {
    /// The integrator failed.
    #[error(transparent)]
    Ode(#[from] OdeError),
    /// An argument outside its allowed range.
    #[error("invalid {name}: {reason}")]
    InvalidInput {
        /// Which argument.
        name: &'static str,
        /// Why it is rejected.
        reason: String,
    },
}

fn invalid(name: &'static str, reason: impl Into<String>) -> TrajectoryError {
    TrajectoryError::InvalidInput {
        name,
        reason: reason.into(),
    }
}

fn check_state(name: &'static str, x: &[f64]) -> Result<(), TrajectoryError> {
    if !x.iter().all(|v| v.is_finite()) {
        return Err(invalid(name, format!("{x:?} is not finite")));
    }
    if x.iter().all(|v| *v == 0.0) {
        return Err(invalid(name, "the state is all zero (a rest state)"));
    }
    Ok(())
}

fn norm6(x: &State) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Body;
    use crate::ode::{Direction, OdeOptions};

    pub(super) fn opts(rtol: f64) -> OdeOptions {
        OdeOptions {
            rtol,
            atol: rtol,
            ..OdeOptions::default()
        }
    }

    pub(super) fn rel_drift(a: f64, b: f64, scale: f64) -> f64 {
        (a - b).abs() / a.abs().max(scale)
    }

    #[test]
    fn regress_bad_inputs() {
        let body = Body::paper();
        let zero = [0.0; 6];
        assert!(largest_lyapunov(&body, zero, &LyapunovOptions::new(1.0)).is_err());
        let nan = [f64::NAN, 0.0, 0.0, 1.0, 0.0, 0.0];
        assert!(
            poincare_section(
                &body,
                nan,
                1.0,
                &Plane::coordinate(3, 0.0).unwrap(),
                Direction::Both,
                opts(1e-10)
            )
            .is_err()
        );
        let x = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0];
        let bad_plane = Plane {
            normal: [0.0; 6],
            offset: 0.0,
        };
        assert!(poincare_section(&body, x, 1.0, &bad_plane, Direction::Both, opts(1e-10)).is_err());
        let mut o = LyapunovOptions::new(10.0);
        o.interval = 0.0;
        assert!(largest_lyapunov(&body, x, &o).is_err());
        assert!(sample_body_frame(&body, x, [0.0; 4], [0.0; 3], &[1.0], opts(1e-10)).is_err());
    }
}
