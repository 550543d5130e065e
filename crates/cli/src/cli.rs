//! Argument definitions and the thin `main`: parse → run → exit code.
//!
//! Exit codes: see the crate docs (0, 1, 2 bad input, 3 output folder in use, 130/143/138
//! interrupted).

use crate::commands;
use crate::report;
use clap::{Parser, Subcommand};
use kirchhoff_sweep::SweepError;
use std::process::ExitCode;

/// Stability maps and trajectories of a rigid body in an ideal fluid (Kirchhoff equations).
#[derive(Parser, Debug)]
#[command(name = "kirchhoff", version, about, long_about = None)]
pub struct Cli {
    /// The batched Floquet kernel (`avx2-fma`, `avx512`, `avx2`, `portable`, …; those this
    /// CPU can serve with the rounding of one-by-one evaluation). Default: the fastest,
    /// timed on this CPU at the first batched call; also `KIRCHHOFF_KERNEL`. Changes the
    /// speed only, never a number.
    #[arg(long, global = true, value_name = "NAME")]
    pub kernel: Option<String>,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Body tensors of an ellipsoid in a fluid (M, I, M_s, Lamb's α β γ).
    Body(commands::body::Args),
    /// Integrate the full Kirchhoff equations and write a Parquet time series.
    Integrate(commands::integrate::Args),
    /// Floquet stability of one planar mode at one ratio r = P·P/E.
    Floquet(commands::floquet::Args),
    /// Linear stability of a pure mode at one ratio L/P.
    Pure(commands::pure::Args),
    /// Floquet stability over a grid (TOML spec) to one Parquet table.
    Sweep(commands::sweep::Args),
    /// The stability diagram: sweep, boundaries, zones, tables and figures.
    Zones(commands::zones::Args),
    /// The stability atlas: zone diagrams over shape and density, tables and figures.
    Atlas(commands::atlas::Args),
    /// One trajectory (from --p/--l or a figure caption of the paper) to Parquet and a figure.
    Trajectory(commands::trajectory::Args),
    /// Initial conditions on the manifold of given P·P, E, L·P (solve for marked components).
    Ic(commands::ic::Args),
    /// Many trajectories from a TOML spec in parallel, with Lyapunov exponents and an overlay plot.
    Ensemble(commands::ensemble::Args),
    /// Poincaré section: crossings of a plane in (P, L) space to Parquet and a scatter plot.
    Poincare(commands::poincare::Args),
    /// Largest Lyapunov exponent of a trajectory (Benettin's method).
    Lyapunov(commands::lyapunov::Args),
    /// Periodic orbits of the full system: `orbit find` (shooting on a section, multipliers).
    Orbit(commands::orbit::Args),
    /// Every branch switch along a body's zone diagram: orbits.parquet, orbit-events.parquet.
    Orbits(commands::orbits::OrbitsArgs),
    /// The state of a sharded run: shards done, missing, inconsistent; what to resubmit.
    Status(commands::shards::StatusArgs),
    /// Merge a complete sharded run into the single-machine table.
    Merge(commands::shards::MergeArgs),
    /// Write a Slurm job array (one shard a task) and its dependent merge job for a sweep.
    Slurm(commands::slurm::Args),
}

/// Runs the command line and maps errors to exit codes.
pub fn main() -> ExitCode {
    crate::signals::install();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                let _ = e.print();
                return ExitCode::SUCCESS;
            }
            let subcommands: Vec<String> = <Cli as clap::CommandFactory>::command()
                .get_subcommands()
                .map(|s| s.get_name().to_string())
                .collect();
            eprintln!("{}", report::clap_line(&e, &subcommands));
            return ExitCode::from(2);
        }
    };
    if let Err(e) = kirchhoff_sweep::kernel::configure(cli.kernel.as_deref()) {
        report::print(&anyhow::Error::new(e));
        return ExitCode::from(2);
    }
    let result = match cli.command {
        Command::Body(a) => commands::body::run(a),
        Command::Integrate(a) => commands::integrate::run(a),
        Command::Floquet(a) => commands::floquet::run(a),
        Command::Pure(a) => commands::pure::run(a),
        Command::Sweep(a) => commands::sweep::run(a),
        Command::Zones(a) => commands::zones::run(a),
        Command::Atlas(a) => commands::atlas::run(a),
        Command::Trajectory(a) => commands::trajectory::run(a),
        Command::Ic(a) => commands::ic::run(a),
        Command::Ensemble(a) => commands::ensemble::run(a),
        Command::Poincare(a) => commands::poincare::run(a),
        Command::Lyapunov(a) => commands::lyapunov::run(a),
        Command::Orbit(a) => commands::orbit::run(a),
        Command::Orbits(a) => commands::orbits::orbits_cmd(a),
        Command::Status(a) => commands::shards::status_run(a),
        Command::Merge(a) => commands::shards::merge_run(a),
        Command::Slurm(a) => commands::slurm::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let engine = e.downcast_ref::<SweepError>();
            if let Some(SweepError::Interrupted) = engine {
                let sig = crate::signals::received().unwrap_or(signal_hook::consts::SIGINT);
                eprintln!(
                    "error: stopped by {}: nothing was written (the previous outputs are untouched)",
                    crate::signals::name(sig)
                );
                return ExitCode::from((128 + sig) as u8);
            }
            report::print(&e);
            if report::is_usage(&e) {
                ExitCode::from(2)
            } else if let Some(SweepError::Busy { .. }) = engine {
                ExitCode::from(3)
            } else {
                ExitCode::from(1)
            }
        }
    }
}
