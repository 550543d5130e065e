//! [`Cancel`]: a caller's request that a long integration stop, polled by the integrator
//! every [`CANCEL_POLL_STEPS`] attempted steps (a relaxed atomic load or a flag behind a
//! trait object: nothing beside the work of a step). The integration then ends with
//! [`OdeError::Cancelled`](super::OdeError::Cancelled) where it is, its numbers
//! discarded; an integration that is never cancelled takes exactly the steps, and gives
//! exactly the numbers, of one that is not polled.
//!
//! The crate has no I/O and no signal code: what sets the flag (a signal handler, a
//! notebook's interrupt, a time limit) is the caller's.
//!
//! ```
//! use kirchhoff_dynamics::ode::{Dop853, OdeError};
//! use std::sync::atomic::{AtomicBool, Ordering};
//!
//! let f = |_t: f64, y: &[f64; 2], dy: &mut [f64; 2]| *dy = [y[1], -y[0]];
//! let stop = AtomicBool::new(false);
//! let solver = Dop853::default();
//! let mut obs = |_: &kirchhoff_dynamics::ode::Step<'_, 2>| kirchhoff_dynamics::ode::Control::Continue;
//! // not cancelled: the same as `integrate`
//! let out = solver.integrate_cancellable(&f, 0.0, [1.0, 0.0], 10.0, &mut obs, &stop)?;
//! assert_eq!(out.y, solver.integrate(&f, 0.0, [1.0, 0.0], 10.0)?.y);
//! // cancelled before it starts: it ends at once, at t0
//! stop.store(true, Ordering::Relaxed);
//! let err = solver.integrate_cancellable(&f, 0.0, [1.0, 0.0], 10.0, &mut obs, &stop);
//! assert!(matches!(err, Err(OdeError::Cancelled { t: 0.0, steps: 0, .. })));
//! # Ok::<(), OdeError>(())
//! ```

use std::sync::atomic::{AtomicBool, Ordering};

/// Attempted steps between two polls of a [`Cancel`]: a step of the 12-dimensional
/// variational system costs 12 right-hand sides (≈ 0.1–1 µs), so a cancellation is seen
/// within ≈ 0.3 ms of integration, and the poll costs nothing measurable.
pub const CANCEL_POLL_STEPS: u64 = 256;

/// Whether the caller wants the work to stop. Polled from the integrating thread (any
/// thread of a pool): it must be cheap, and once it returns `true` it should stay `true`.
pub trait Cancel: Sync {
    /// `true` once the work should stop.
    fn cancelled(&self) -> bool;
}

impl Cancel for AtomicBool {
    #[inline]
    fn cancelled(&self) -> bool {
        self.load(Ordering::Relaxed)
    }
}

impl<T: Cancel + ?Sized> Cancel for &T {
    #[inline]
    fn cancelled(&self) -> bool {
        (**self).cancelled()
    }
}

/// Never cancels (what the integrators use when no [`Cancel`] is given).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Never;

impl Cancel for Never {
    #[inline(always)]
    fn cancelled(&self) -> bool {
        false
    }
}

/// Whether an integration that has attempted `steps` steps polls `cancel` now (every
/// [`CANCEL_POLL_STEPS`], from the first) and it asks to stop.
#[inline(always)]
pub(crate) fn poll<C: Cancel + ?Sized>(cancel: &C, steps: u64) -> bool {
    steps.is_multiple_of(CANCEL_POLL_STEPS) && cancel.cancelled()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::{Control, Dop853, OdeError, Step};
    use std::sync::atomic::AtomicU64;

    /// Cancels once it has been polled `after` times, counting the polls.
    struct After {
        after: u64,
        polls: AtomicU64,
    }

    impl Cancel for After {
        fn cancelled(&self) -> bool {
            self.polls.fetch_add(1, Ordering::Relaxed) >= self.after
        }
    }

    fn harmonic(_t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
        *dy = [y[1], -y[0]];
    }

    #[test]
    fn analytic_cancel_is_polled_every_poll_steps_and_stops_there() {
        // The harmonic oscillator over 10⁴ periods at rtol 1e-12 takes some 10⁵ steps:
        // never cancelled, the result and the statistics are those of `integrate`; the
        // flag is polled once every CANCEL_POLL_STEPS attempted steps (from the first).
        let solver = Dop853::new(crate::ode::OdeOptions {
            rtol: 1e-12,
            atol: 1e-12,
            ..Default::default()
        })
        .unwrap();
        let t_end = 2e4 * std::f64::consts::PI;
        let mut obs = |_: &Step<'_, 2>| Control::Continue;
        let plain = solver.integrate(&harmonic, 0.0, [1.0, 0.0], t_end).unwrap();
        let never = After {
            after: u64::MAX,
            polls: AtomicU64::new(0),
        };
        let out = solver
            .integrate_cancellable(&harmonic, 0.0, [1.0, 0.0], t_end, &mut obs, &never)
            .unwrap();
        assert_eq!((out.y, out.stats), (plain.y, plain.stats));
        let steps = plain.stats.accepted + plain.stats.rejected;
        assert!(steps > 10 * CANCEL_POLL_STEPS, "{steps} steps");
        assert_eq!(
            never.polls.load(Ordering::Relaxed),
            steps.div_ceil(CANCEL_POLL_STEPS)
        );
        // cancelled at the third poll: stops after exactly 2 · CANCEL_POLL_STEPS steps
        let third = After {
            after: 2,
            polls: AtomicU64::new(0),
        };
        let err = solver
            .integrate_cancellable(&harmonic, 0.0, [1.0, 0.0], t_end, &mut obs, &third)
            .unwrap_err();
        match err {
            OdeError::Cancelled { t, h, steps } => {
                assert_eq!(steps, 2 * CANCEL_POLL_STEPS);
                assert!(t > 0.0 && t < t_end && h > 0.0, "t = {t}, h = {h}");
            }
            other => panic!("{other}"),
        }
        let msg = err.to_string();
        assert!(
            msg.starts_with("cancelled after 512 steps at t = "),
            "{msg}"
        );
    }
}
