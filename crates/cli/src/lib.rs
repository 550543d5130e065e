//! The `kirchhoff` command line over the engine library `kirchhoff_sweep`: argument
//! definitions ([`cli`], [`args`]), one module per subcommand ([`commands`]), terminal
//! output, progress bars ([`progress`]), figures written into output sets ([`plot`]; the
//! figures and HTML reports themselves are drawn by [`kirchhoff_figures`]) and the one
//! error formatter ([`report`]). The only crate of the workspace that uses clap,
//! indicatif or anyhow.
//!
//! Exit codes: 0 success; 1 a failure of the machine or the computation (I/O, a full
//! disk, an integration that fails where a result was required); 2 bad input (one line
//! naming the argument or spec key; nothing written); 3 the output folder is in use by
//! another run (the message names it); 130 / 143 / 138 stopped by SIGINT / SIGTERM / SIGUSR1 (nothing
//! written, the previous outputs untouched).

pub mod args;
pub mod cli;
pub mod commands;
pub mod plot;
pub mod progress;
pub mod report;
pub mod shared;
pub mod signals;

/// A usage error: bad input from the user. Printed as one line, exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// Shorthand to build a usage error inside `anyhow`.
pub fn usage(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(UsageError(msg.into()))
}
