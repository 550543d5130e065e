//! Progress of long work, reported to a caller-supplied observer: the library prints
//! nothing. The command line shows a progress bar; other callers may count, log, or check
//! for an interruption between batches.

use crate::error::SweepError;
use kirchhoff_dynamics::ode::Cancel;

/// An observer of long-running work. Calls come from worker threads, so it must be
/// `Sync`; every method has a default that does nothing.
pub trait Progress: Sync {
    /// A phase begins: `total` units of work called `what` (e.g. `sweep`, `boundaries`).
    fn begin(&self, total: u64, what: &str) {
        let _ = (total, what);
    }
    /// `n` more units are done.
    fn advance(&self, n: u64) {
        let _ = n;
    }
    /// The phase ended.
    fn end(&self) {}
    /// Whether the caller wants the work to stop (a signal, a notebook's interrupt).
    /// Polled between points and batches, and inside every point's integration (every
    /// few hundred steps, from the worker threads: keep it cheap); once true it must stay
    /// true. Work stopped
    /// this way ends with [`SweepError::Interrupted`] from the engine's entry points
    /// ([`crate::pipeline::run_sweep`], [`crate::zones::zone_map_with`]); the lower-level
    /// [`crate::evaluate::evaluate_in_phase`] and [`crate::ensemble::run_members`] return
    /// early with rows left unevaluated, which the caller must check with [`check`] and
    /// discard.
    fn cancelled(&self) -> bool {
        false
    }
}

/// `progress`'s [`Progress::cancelled`] as the integrators' [`Cancel`]: the engine hands
/// it to every Floquet evaluation, whose integration polls it every
/// [`CANCEL_POLL_STEPS`](kirchhoff_dynamics::ode::CANCEL_POLL_STEPS) steps, so that an
/// interruption stops the work inside a point, not only between points and batches. A
/// point stopped this way has no result ([`kirchhoff_floquet::FloquetError::Cancelled`]);
/// the engine discards it with the rest of the interrupted work.
#[derive(Clone, Copy)]
pub struct AsCancel<'a>(pub &'a dyn Progress);

impl Cancel for AsCancel<'_> {
    #[inline]
    fn cancelled(&self) -> bool {
        self.0.cancelled()
    }
}

/// `Err(SweepError::Interrupted)` if `progress` asks the work to stop.
pub fn check(progress: &dyn Progress) -> Result<(), SweepError> {
    if progress.cancelled() {
        Err(SweepError::Interrupted)
    } else {
        Ok(())
    }
}

/// Reports nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct Silent;

impl Progress for Silent {}
