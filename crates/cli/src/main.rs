//! `kirchhoff`: stability maps and trajectories of a rigid body in an ideal fluid.
use std::process::ExitCode;

/// Blocks SIGINT, SIGTERM and SIGUSR1 as the program's first act, before the Rust runtime
/// and `main` ([`kirchhoff_cli::signals::hold`]); `main` installs their handlers and
/// unblocks them first thing, so that a signal in the first milliseconds is a clean exit
/// with its code, not the default action (death by the signal).
#[cfg(target_os = "linux")]
extern "C" fn hold_signals() {
    kirchhoff_cli::signals::hold();
}

// SAFETY: a function pointer in `.init_array` is called once by the dynamic loader with
// no arguments, as `extern "C" fn()`; `hold_signals` only changes the signal mask.
#[cfg(target_os = "linux")]
#[allow(unsafe_code)]
#[used]
#[unsafe(link_section = ".init_array")]
static HOLD_SIGNALS: extern "C" fn() = hold_signals;

fn main() -> ExitCode {
    kirchhoff_cli::signals::install();
    if let Some(code) = kirchhoff_cli::signals::stop_if_received() {
        return code;
    }
    kirchhoff_cli::cli::main()
}
