//! The `kirchhoff` command line over the engine library `kirchhoff_sweep`: argument
//! definitions ([`cli`], [`args`]), one module per subcommand ([`commands`]), terminal
//! output, progress bars ([`progress`]), the figures ([`plot`], [`zones_plot`],
//! [`plot_trajectory`]) and the one error formatter ([`report`]). The only crate of the
//! workspace that uses clap, indicatif, plotters or anyhow.
//!
//! Exit codes: 0 success, 2 bad input (one line naming the argument or spec key), 1
//! anything else.

pub mod args;
pub mod cli;
pub mod commands;
pub mod plot;
pub mod plot_trajectory;
pub mod progress;
pub mod report;
pub mod zones_plot;

/// A usage error: bad input from the user. Printed as one line, exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// Shorthand to build a usage error inside `anyhow`.
pub fn usage(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(UsageError(msg.into()))
}
