//! Arguments shared by several subcommands: vectors, the body, tolerances.

use crate::usage;
use anyhow::Result;
use kirchhoff_dynamics::{Body, Ellipsoid};
use kirchhoff_sweep::error::Num;
use kirchhoff_sweep::output::{OutputPlan, OutputSet};
use std::path::Path;

/// Parses `x,y,z` into three finite numbers; errors name the argument.
pub fn parse_vec3(arg: &str, s: &str) -> Result<[f64; 3]> {
    Ok(kirchhoff_sweep::ic::parse_vec3(arg, s)?)
}

/// Checks a positive finite value; the error names the argument.
pub fn positive(arg: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(usage(format!(
            "{arg}: must be a finite number > 0, got {}",
            Num(v)
        )))
    }
}

/// The ellipsoid arguments shared by subcommands (defaults: the paper's body).
#[derive(clap::Args, Clone, Debug)]
pub struct BodyArgs {
    /// Semiaxis a.
    #[arg(long, default_value_t = Ellipsoid::PAPER.a, allow_hyphen_values = true)]
    pub a: f64,
    /// Semiaxis b.
    #[arg(long, default_value_t = Ellipsoid::PAPER.b, allow_hyphen_values = true)]
    pub b: f64,
    /// Semiaxis c.
    #[arg(long, default_value_t = Ellipsoid::PAPER.c, allow_hyphen_values = true)]
    pub c: f64,
    /// Solid density.
    #[arg(long = "rho-s", default_value_t = Ellipsoid::PAPER.rho_s, allow_hyphen_values = true)]
    pub rho_s: f64,
    /// Fluid density.
    #[arg(long = "rho-f", default_value_t = Ellipsoid::PAPER.rho_f, allow_hyphen_values = true)]
    pub rho_f: f64,
}

impl BodyArgs {
    /// Builds the body; errors name the flag.
    pub fn body(&self) -> Result<Body> {
        for (flag, v) in [
            ("--a", self.a),
            ("--b", self.b),
            ("--c", self.c),
            ("--rho-s", self.rho_s),
            ("--rho-f", self.rho_f),
        ] {
            positive(flag, v)?;
        }
        Body::ellipsoid(Ellipsoid {
            a: self.a,
            b: self.b,
            c: self.c,
            rho_s: self.rho_s,
            rho_f: self.rho_f,
        })
        .map_err(|e| usage(e.to_string()))
    }
}

/// The declared outputs of a table command: the `--out` table and the optional `--plot`
/// figure (`.svg` or `.png`), checked before any work (see
/// [`kirchhoff_sweep::output`]: existing links, fifos, devices, folders and read-only
/// files refused, the two must be different files).
pub struct Outputs {
    /// The declared set (open it with [`open_outputs`] once the input is validated).
    pub plan: OutputPlan,
    /// Handle of the table.
    pub table: usize,
    /// Handle of the figure, if any.
    pub plot: Option<usize>,
}

/// Checks `--out` and `--plot` of `command` (see [`Outputs`]).
pub fn check_outputs(command: &str, out: &Path, plot: Option<&Path>) -> Result<Outputs> {
    let mut plan = OutputPlan::new(command);
    let table = plan.file(out, "--out")?;
    let plot = match plot {
        Some(p) => {
            crate::plot::format_of(p, "--plot")?;
            Some(plan.file(p, "--plot")?)
        }
        None => None,
    };
    Ok(Outputs { plan, table, plot })
}

/// Opens a declared output set (locks, staging) and reports on stderr what it found
/// (stale locks, debris of interrupted runs).
pub fn open_outputs(plan: OutputPlan) -> Result<OutputSet> {
    let set = plan.open()?;
    for n in set.notes() {
        eprintln!("note: {n}");
    }
    Ok(set)
}

/// Checks for a signal, then commits the set (see [`kirchhoff_sweep::output`]).
pub fn commit_outputs(set: OutputSet) -> Result<()> {
    crate::signals::check()?;
    set.commit()?;
    Ok(())
}

/// `--threads`, shared by the subcommands that fan work across the cores.
#[derive(clap::Args, Clone, Copy, Debug)]
pub struct ThreadsArg {
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}
