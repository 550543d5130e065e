//! The crate's error type.

use kirchhoff_dynamics::DynamicsError;
use kirchhoff_dynamics::ode::OdeError;

/// Errors of the Floquet crate.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum FloquetError {
    /// From the dynamics crate (bad parameters, a mode that does not exist …).
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    /// The integrator failed.
    #[error("integration failed")]
    Integration(#[from] OdeError),
    /// An option out of range.
    #[error("invalid option {name} = {value:?}: allowed {allowed}")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// Offending value.
        value: f64,
        /// Allowed range.
        allowed: &'static str,
    },
    /// A bracket for root finding that does not bracket a crossing.
    #[error("no crossing of Tr C = {level} in [{lo}, {hi}]: Tr C − level = {f_lo:e} and {f_hi:e}")]
    NoBracket {
        /// Trace level (3 or −1).
        level: f64,
        /// Lower end of the bracket.
        lo: f64,
        /// Upper end.
        hi: f64,
        /// `Tr C − level` at `lo`.
        f_lo: f64,
        /// `Tr C − level` at `hi`.
        f_hi: f64,
    },
}
