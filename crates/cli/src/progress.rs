//! Progress bars on stderr (hidden when stderr is not a terminal), as the engine's
//! [`Progress`] observer.

use indicatif::{ProgressBar, ProgressStyle};
use kirchhoff_sweep::Progress;
use std::sync::Mutex;

/// A progress bar with rate and ETA for each phase the engine reports.
#[derive(Default)]
pub struct Bar {
    bar: Mutex<Option<ProgressBar>>,
}

impl Bar {
    /// A bar that appears when the first phase begins.
    pub fn new() -> Self {
        Self::default()
    }
}

/// A progress bar on stderr with rate and ETA (hidden when stderr is not a terminal).
fn progress(n: usize, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(n as u64);
    if let Ok(style) = ProgressStyle::with_template(
        "{msg:>12} [{elapsed_precise}] {wide_bar} {pos}/{len} ({per_sec}, ETA {eta})",
    ) {
        bar.set_style(style);
    }
    bar.set_message(what.to_string());
    bar
}

impl Progress for Bar {
    fn begin(&self, total: u64, what: &str) {
        let bar = progress(total as usize, what);
        if let Ok(mut b) = self.bar.lock()
            && let Some(old) = b.replace(bar)
        {
            old.finish_and_clear();
        }
    }

    fn advance(&self, n: u64) {
        if let Ok(b) = self.bar.lock()
            && let Some(bar) = b.as_ref()
        {
            bar.inc(n);
        }
    }

    fn end(&self) {
        if let Ok(mut b) = self.bar.lock()
            && let Some(bar) = b.take()
        {
            bar.finish_and_clear();
        }
    }

    // (polled from the integrators every 256 steps: two atomic loads)
    fn cancelled(&self) -> bool {
        crate::signals::received().is_some()
    }
}
