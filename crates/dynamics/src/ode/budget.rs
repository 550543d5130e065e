//! [`StepBudget`]: one bound on the total work of a computation made of several
//! integrations (the segments of a monodromy, the renormalisation intervals of a
//! Lyapunov exponent).
//!
//! [`OdeOptions::max_steps`] bounds one integration. A computation that restarts the
//! integrator segment after segment is bounded by nothing unless the segments share a
//! limit: each one is given what is left of the budget as its `max_steps`, and an
//! integration that stops on that limit reports the whole computation's budget as spent
//! ([`OdeError::BudgetExhausted`], with `t` and `h` where it stopped).

use super::{OdeError, OdeStats};

/// A total of attempted steps (accepted + rejected) shared by several integrations.
///
/// ```
/// use kirchhoff_dynamics::ode::{Dop853, OdeError, OdeOptions, StepBudget};
///
/// // the harmonic oscillator in unit intervals, all under one budget of 100 steps
/// let f = |_t: f64, y: &[f64; 2], dy: &mut [f64; 2]| *dy = [y[1], -y[0]];
/// let cap = OdeOptions::default().max_steps; // the limit of one integration
/// let mut budget = StepBudget::new(100)?;
/// let (mut t, mut y) = (0.0, [1.0, 0.0]);
/// let err = loop {
///     let max_steps = budget.segment_limit(cap);
///     if max_steps == 0 {
///         break budget.exhausted_at(t, 0.0);
///     }
///     let opts = OdeOptions { max_steps, ..OdeOptions::default() };
///     match Dop853::new(opts)?.integrate(&f, t, y, t + 1.0) {
///         Ok(out) => {
///             budget.charge(&out.stats);
///             (t, y) = (out.t, out.y);
///         }
///         Err(e) => break budget.explain(e, cap),
///     }
/// };
/// assert!(matches!(err, OdeError::BudgetExhausted { limit: 100, .. }), "{err}");
/// assert!(t > 5.0); // a few steps per unit interval
/// # Ok::<(), OdeError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StepBudget {
    limit: u64,
    used: u64,
    integrations: u64,
}

impl StepBudget {
    /// A budget of `limit ≥ 1` attempted steps.
    pub fn new(limit: u64) -> Result<Self, OdeError> {
        if limit < 1 {
            return Err(OdeError::InvalidOption {
                name: "max_steps",
                value: limit as f64,
                allowed: ">= 1",
            });
        }
        Ok(Self {
            limit,
            used: 0,
            integrations: 0,
        })
    }

    /// The total.
    pub fn limit(&self) -> u64 {
        self.limit
    }

    /// Steps charged so far.
    pub fn used(&self) -> u64 {
        self.used
    }

    /// What is left (0 when spent).
    pub fn remaining(&self) -> u64 {
        self.limit.saturating_sub(self.used)
    }

    /// Integrations charged so far.
    pub fn integrations(&self) -> u64 {
        self.integrations
    }

    /// The `max_steps` of the next integration: what is left, at most `cap` (the limit of
    /// one integration). 0 when the budget is spent (no valid `max_steps`: check
    /// [`StepBudget::remaining`] first and report [`StepBudget::exhausted_at`]).
    pub fn segment_limit(&self, cap: u64) -> u64 {
        self.remaining().min(cap)
    }

    /// Charges a finished integration's attempted steps.
    pub fn charge(&mut self, stats: &OdeStats) {
        self.used = self.used.saturating_add(stats.accepted + stats.rejected);
        self.integrations += 1;
    }

    /// The error of an integration run with `max_steps = segment_limit(cap)`: a
    /// [`OdeError::TooManySteps`] that stopped on the budget (not on `cap`) becomes
    /// [`OdeError::BudgetExhausted`]; every other error is returned as it is.
    pub fn explain(&self, err: OdeError, cap: u64) -> OdeError {
        match err {
            OdeError::TooManySteps { t, h, max_steps }
                if max_steps == self.remaining() && max_steps <= cap =>
            {
                OdeError::BudgetExhausted {
                    limit: self.limit,
                    integrations: self.integrations + 1,
                    t,
                    h,
                }
            }
            other => other,
        }
    }

    /// The error for a budget spent at `t` (next step size `h`) before the next
    /// integration could start (counted among the `integrations`, as the one that stopped).
    pub fn exhausted_at(&self, t: f64, h: f64) -> OdeError {
        OdeError::BudgetExhausted {
            limit: self.limit,
            integrations: self.integrations + 1,
            t,
            h,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::{Dop853, OdeOptions};

    fn harmonic(_t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
        *dy = [y[1], -y[0]];
    }

    #[test]
    fn analytic_budget_accounting() {
        assert!(matches!(
            StepBudget::new(0),
            Err(OdeError::InvalidOption {
                name: "max_steps",
                ..
            })
        ));
        let mut b = StepBudget::new(10).unwrap();
        assert_eq!((b.limit(), b.used(), b.remaining()), (10, 0, 10));
        assert_eq!(b.segment_limit(4), 4);
        b.charge(&OdeStats {
            rhs_evals: 90,
            accepted: 6,
            rejected: 1,
        });
        assert_eq!((b.used(), b.remaining(), b.integrations()), (7, 3, 1));
        assert_eq!(b.segment_limit(4), 3);
        // stopped on the budget (3 left, the cap 4 not reached): the budget's error
        let e = b.explain(
            OdeError::TooManySteps {
                t: 1.5,
                h: 0.25,
                max_steps: 3,
            },
            4,
        );
        assert_eq!(
            e,
            OdeError::BudgetExhausted {
                limit: 10,
                integrations: 2,
                t: 1.5,
                h: 0.25
            }
        );
        let msg = e.to_string();
        assert!(msg.contains("10 steps") && msg.contains("t = 1.5") && msg.contains("h = 2.5e-1"));
        // stopped on the cap of one integration (2 < 3 left): that integration's error
        let cap = OdeError::TooManySteps {
            t: 1.5,
            h: 0.25,
            max_steps: 2,
        };
        assert_eq!(b.explain(cap.clone(), 2), cap);
        // other errors pass through
        let other = OdeError::NonFiniteState { t: 1.0 };
        assert_eq!(b.explain(other.clone(), 4), other);
        b.charge(&OdeStats {
            rhs_evals: 40,
            accepted: 3,
            rejected: 0,
        });
        assert_eq!((b.remaining(), b.segment_limit(4)), (0, 0));
        assert_eq!(
            b.exhausted_at(2.0, 0.5),
            OdeError::BudgetExhausted {
                limit: 10,
                integrations: 3,
                t: 2.0,
                h: 0.5
            }
        );
    }

    #[test]
    fn analytic_budget_over_integrations_equals_one_integration() {
        // Ten unit intervals of the harmonic oscillator take S steps in total; a budget
        // of S lets all ten finish, S − 1 stops in the last one, at the same t as the
        // tenth integration with max_steps one short.
        let run = |limit: u64| -> Result<(f64, u64), OdeError> {
            let cap = OdeOptions::default().max_steps;
            let mut b = StepBudget::new(limit)?;
            let (mut t, mut y) = (0.0, [1.0, 0.0]);
            for _ in 0..10 {
                let opts = OdeOptions {
                    max_steps: b.segment_limit(cap),
                    ..OdeOptions::default()
                };
                if opts.max_steps == 0 {
                    return Err(b.exhausted_at(t, 0.0));
                }
                let out = Dop853::new(opts)?
                    .integrate(&harmonic, t, y, t + 1.0)
                    .map_err(|e| b.explain(e, cap))?;
                b.charge(&out.stats);
                (t, y) = (out.t, out.y);
            }
            Ok((t, b.used()))
        };
        let (t, total) = run(u64::MAX).unwrap();
        assert_eq!(t, 10.0);
        assert_eq!(run(total).unwrap(), (10.0, total));
        match run(total - 1).unwrap_err() {
            OdeError::BudgetExhausted {
                limit,
                integrations,
                t,
                h,
            } => {
                assert_eq!((limit, integrations), (total - 1, 10));
                assert!((9.0..10.0).contains(&t) && h > 0.0, "t = {t}, h = {h}");
            }
            other => panic!("{other}"),
        }
    }
}
