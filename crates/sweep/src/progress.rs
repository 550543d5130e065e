//! Progress of long work, reported to a caller-supplied observer: the library prints
//! nothing. The command line shows a progress bar; other callers may count, log, or check
//! for an interruption between batches.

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
}

/// Reports nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct Silent;

impl Progress for Silent {}
