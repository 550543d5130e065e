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
    /// The point's work budget ([`FloquetOptions::max_steps`](crate::FloquetOptions)) is
    /// spent before its monodromy is complete.
    #[error(
        "work budget spent at r = {ratio}, E = {energy}: {steps} steps (max_steps, the limit \
         per point) in {segments} segment(s) reached t = {t:.4e} of {span:.4e} to integrate \
         ({percent:.3}%); last step size h = {h:.4e}"
    )]
    WorkBudget {
        /// `r` of the orbit.
        ratio: f64,
        /// `E` of the orbit.
        energy: f64,
        /// Attempted steps taken, the budget's total.
        steps: u64,
        /// Segments started, the unfinished one included.
        segments: u64,
        /// Time reached (at `E = 1`, where the monodromy is integrated).
        t: f64,
        /// The span to integrate (`τ / symmetry_fold` at `E = 1`).
        span: f64,
        /// `100 t / span`.
        percent: f64,
        /// The step size that would have been tried next.
        h: f64,
    },
    /// The caller's [`Cancel`](kirchhoff_dynamics::ode::Cancel) stopped the point's
    /// integration ([`evaluate_cancellable`](crate::evaluate_cancellable),
    /// [`evaluate_many_cancellable`](crate::evaluate_many_cancellable)), or the point was
    /// not started after it had: the point has no result.
    #[error(
        "cancelled at r = {ratio}, E = {energy} after {steps} steps: reached t = {t:.4e} of \
         {span:.4e} to integrate"
    )]
    Cancelled {
        /// `r` of the orbit.
        ratio: f64,
        /// `E` of the orbit.
        energy: f64,
        /// Attempted steps of the point when it stopped (0: not started).
        steps: u64,
        /// Time reached (at `E = 1`).
        t: f64,
        /// The span to integrate (at `E = 1`).
        span: f64,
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
    /// A monodromy whose trace or trace tolerance is not a finite number (in the scaled
    /// frame, where both stay finite for any finite `C`), so that it cannot be classified.
    #[error(
        "monodromy at r = {ratio}, E = {energy} is not finite: Tr C = {trace_scaled:e} and its \
         tolerance {tol_scaled:e}, both in units of e^{log_scale}"
    )]
    NonFiniteMonodromy {
        /// `r` of the orbit.
        ratio: f64,
        /// `E` of the orbit.
        energy: f64,
        /// `Tr C / e^{log_scale}`.
        trace_scaled: f64,
        /// Its tolerance, in the same units.
        tol_scaled: f64,
        /// The scale exponent.
        log_scale: f64,
    },
    /// The eigenvalues of a pure mode are not finite: `L₀ = ratio·P₀` or `P₀` is so large
    /// (or not finite) that the squares in the characteristic polynomial overflow.
    #[error(
        "pure mode about axis {axis} at L/P = {ratio:e}, P₀ = {p0:e}: the eigenvalues are not \
         finite (the coefficients of the characteristic polynomial, of order L₀⁴ and P₀⁴, \
         overflow)"
    )]
    NonFinitePure {
        /// Axis 0, 1, 2 (a, b, c).
        axis: usize,
        /// `L₀/P₀`.
        ratio: f64,
        /// `P₀`.
        p0: f64,
    },
    /// The eigenvalues of a 4×4 matrix could not be computed (faer's iteration does not
    /// converge on a matrix with non-finite entries) or are not finite.
    #[error(
        "no eigenvalues of the 4×4 matrix: {non_finite} of its 16 entries are not finite, \
         the largest finite one is {max_abs:e}"
    )]
    Eigenvalues {
        /// Number of entries that are NaN or infinite.
        non_finite: usize,
        /// The largest finite `|entry|`.
        max_abs: f64,
    },
}
