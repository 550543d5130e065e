//! What an integration is asked to do and what it reports: [`OdeOptions`] (validated),
//! [`OdeStats`] and [`OdeError`].

use std::ops::AddAssign;

/// Integration options. Start from [`OdeOptions::default`] and override fields.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OdeOptions {
    /// Relative tolerance, in `(0, 1)`; default `1e-10`. Values down to ~`1e-15`
    /// work (the step size may underflow below that).
    pub rtol: f64,
    /// Absolute tolerance, in `(0, ∞)`; default `1e-10`.
    pub atol: f64,
    /// Magnitude of the initial step: `0.0` (default) selects Hairer's automatic
    /// initial step, otherwise a finite value `> 0` (its sign is taken from the
    /// direction of integration).
    pub h_init: f64,
    /// Largest step magnitude, `> 0` (may be `∞`, the default; steps never exceed
    /// `|t_end − t0|` anyway).
    pub h_max: f64,
    /// Maximum number of attempted (accepted + rejected) steps of one integration, `≥ 1`;
    /// default `10⁷`. (A computation made of several integrations bounds its total with a
    /// [`StepBudget`](super::StepBudget).)
    pub max_steps: u64,
    /// Safety factor of the step-size prediction, in `(0, 1)`; default `0.9`.
    pub safety: f64,
}

impl Default for OdeOptions {
    fn default() -> Self {
        Self {
            rtol: 1e-10,
            atol: 1e-10,
            h_init: 0.0,
            h_max: f64::INFINITY,
            max_steps: 10_000_000,
            safety: 0.9,
        }
    }
}

impl OdeOptions {
    /// Checks every field against its allowed range.
    pub fn validate(&self) -> Result<(), OdeError> {
        let bad = |name, value, allowed| {
            Err(OdeError::InvalidOption {
                name,
                value,
                allowed,
            })
        };
        if !(self.rtol > 0.0 && self.rtol < 1.0) {
            return bad("rtol", self.rtol, "(0, 1)");
        }
        if !(self.atol > 0.0 && self.atol.is_finite()) {
            return bad("atol", self.atol, "(0, inf)");
        }
        if !(self.h_init == 0.0 || (self.h_init > 0.0 && self.h_init.is_finite())) {
            return bad("h_init", self.h_init, "0 (automatic) or (0, inf)");
        }
        if self.h_max.is_nan() || self.h_max <= 0.0 {
            return bad("h_max", self.h_max, "(0, inf]");
        }
        if self.max_steps < 1 {
            return bad("max_steps", self.max_steps as f64, ">= 1");
        }
        if !(self.safety > 0.0 && self.safety < 1.0) {
            return bad("safety", self.safety, "(0, 1)");
        }
        Ok(())
    }
}

/// Work counters of an integration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OdeStats {
    /// Right-hand-side evaluations (including the initial-step guess and lazy
    /// dense output).
    pub rhs_evals: u64,
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps (all of them, including those before the first accepted step).
    pub rejected: u64,
}

impl AddAssign for OdeStats {
    fn add_assign(&mut self, rhs: Self) {
        self.rhs_evals += rhs.rhs_evals;
        self.accepted += rhs.accepted;
        self.rejected += rhs.rejected;
    }
}

/// Errors of the integrator.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum OdeError {
    /// An option is outside its allowed range.
    #[error("invalid option {name} = {value:?}: allowed {allowed}")]
    InvalidOption {
        /// Field name in [`OdeOptions`].
        name: &'static str,
        /// The offending value.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
    /// The span is not finite or empty (`t_end == t0`).
    #[error(
        "invalid integration span: t0 = {t0:?}, t_end = {t_end:?} (must be finite and distinct)"
    )]
    InvalidSpan {
        /// Start.
        t0: f64,
        /// End.
        t_end: f64,
    },
    /// Sample times for [`integrate_sampled`](super::integrate_sampled) are not finite or
    /// not monotone in the direction of integration, starting at `t0`.
    #[error("invalid sample time times[{index}] = {t:?}: must be finite and monotone from t0")]
    InvalidTimes {
        /// Index into the `times` slice.
        index: usize,
        /// The offending time.
        t: f64,
    },
    /// The initial state, or a stage of the step starting at `t`, is NaN or infinite.
    #[error("non-finite state or derivative in the step starting at t = {t:?}")]
    NonFiniteState {
        /// Start of the step (or `t0`).
        t: f64,
    },
    /// The step size fell below the rounding level of `t`.
    #[error("step size too small at t = {t:?}: h = {h:?}")]
    StepSizeTooSmall {
        /// Current time.
        t: f64,
        /// Step size at failure.
        h: f64,
    },
    /// A lane index of [`Lanes::start`](super::Lanes::start) outside `0..B`.
    #[error("lane {lane} out of range: the integrator has {lanes} lanes")]
    InvalidLane {
        /// The offending index.
        lane: usize,
        /// The number of lanes `B`.
        lanes: usize,
    },
    /// More than `max_steps` steps would be needed.
    #[error(
        "more than max_steps = {max_steps} steps needed (stopped at t = {t:?} with step size \
         h = {h:e})"
    )]
    TooManySteps {
        /// Time reached.
        t: f64,
        /// The step size that would have been tried next.
        h: f64,
        /// The limit.
        max_steps: u64,
    },
    /// The caller's [`Cancel`](super::Cancel) asked the integration to stop (polled every
    /// [`CANCEL_POLL_STEPS`](super::CANCEL_POLL_STEPS) attempted steps).
    #[error("cancelled after {steps} steps at t = {t:?} (step size h = {h:e})")]
    Cancelled {
        /// Time reached.
        t: f64,
        /// The step size that would have been tried next.
        h: f64,
        /// Attempted steps of the integration when it stopped.
        steps: u64,
    },
    /// The total of a [`StepBudget`](super::StepBudget) shared by several integrations
    /// is spent.
    #[error(
        "step budget of {limit} steps (over {integrations} integration(s)) spent: stopped at \
         t = {t:?} with step size h = {h:e}"
    )]
    BudgetExhausted {
        /// The budget's total of attempted steps.
        limit: u64,
        /// Integrations run under the budget, the one that stopped (or could not start)
        /// included.
        integrations: u64,
        /// Time reached.
        t: f64,
        /// The step size that would have been tried next.
        h: f64,
    },
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::Dop853;

    #[test]
    fn regress_invalid_options() {
        let d = OdeOptions::default();
        let cases = [
            (OdeOptions { rtol: -1.0, ..d }, "rtol"),
            (OdeOptions { rtol: 1.0, ..d }, "rtol"),
            (
                OdeOptions {
                    rtol: f64::NAN,
                    ..d
                },
                "rtol",
            ),
            (OdeOptions { atol: 0.0, ..d }, "atol"),
            (
                OdeOptions {
                    atol: f64::INFINITY,
                    ..d
                },
                "atol",
            ),
            (OdeOptions { h_init: -1.0, ..d }, "h_init"),
            (
                OdeOptions {
                    h_init: f64::NAN,
                    ..d
                },
                "h_init",
            ),
            (OdeOptions { h_max: 0.0, ..d }, "h_max"),
            (OdeOptions { max_steps: 0, ..d }, "max_steps"),
            (OdeOptions { safety: 1.0, ..d }, "safety"),
            (OdeOptions { safety: 0.0, ..d }, "safety"),
        ];
        for (opts, field) in cases {
            match Dop853::new(opts) {
                Err(OdeError::InvalidOption { name, .. }) => assert_eq!(name, field),
                other => panic!("{field}: {other:?}"),
            }
        }
        let msg = Dop853::new(OdeOptions { rtol: -1.0, ..d })
            .unwrap_err()
            .to_string();
        assert_eq!(msg, "invalid option rtol = -1.0: allowed (0, 1)");
        for rtol in [1e-13, 1e-14] {
            assert!(Dop853::new(OdeOptions { rtol, ..d }).is_ok());
        }
        assert_eq!(*Dop853::new(d).unwrap().options(), d);
    }
}
