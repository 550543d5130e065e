//! The `kirchhoff` command line tool: parse → plan → run → write.
//!
//! Subcommands live in [`commands`]; tables are written by [`table`] (Parquet, written
//! to a temporary file and renamed); provenance metadata by [`provenance`].

pub mod cli;
pub mod commands;
pub mod plan;
pub mod plot;
pub mod plot_trajectory;
pub mod provenance;
pub mod run;
pub mod spec;
pub mod table;
pub mod util;
pub mod zones;
pub mod zones_plot;

/// A usage error: bad input from the user. Printed as one line, exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// Shorthand to build a usage error inside `anyhow`.
pub fn usage(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(UsageError(msg.into()))
}
