//! The `kirchhoff` command line over the engine library `kirchhoff_sweep`: argument
//! definitions ([`cli`], [`args`]), one module per subcommand ([`commands`]), terminal
//! output, progress bars ([`progress`]), the figures ([`plot`], [`zones_plot`],
//! [`plot_trajectory`]), the HTML report ([`html`]) and the one error formatter ([`report`]). The only crate of the
//! workspace that uses clap, indicatif, plotters or anyhow.
//!
//! Exit codes: 0 success; 1 a failure of the machine or the computation (I/O, a full
//! disk, an integration that fails where a result was required); 2 bad input (one line
//! naming the argument or spec key; nothing written); 3 the output folder is in use by
//! another run (the message names it); 130 / 143 / 138 stopped by SIGINT / SIGTERM / SIGUSR1 (nothing
//! written, the previous outputs untouched).

pub mod args;
pub mod atlas_plot;
pub mod atlas_report;
pub mod cli;
pub mod commands;
pub mod html;
pub mod orbit_views;
pub mod orbits_plot;
pub mod orbits_report;
pub mod plot;
pub mod plot_trajectory;
pub mod progress;
pub mod report;
pub mod signals;
pub mod zones_plot;
pub mod zones_report;

/// A usage error: bad input from the user. Printed as one line, exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// Shorthand to build a usage error inside `anyhow`.
pub fn usage(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(UsageError(msg.into()))
}
