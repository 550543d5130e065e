//! Arguments shared by several subcommands: vectors, the body, tolerances.

use crate::usage;
use anyhow::Result;
use kirchhoff_dynamics::{Body, Ellipsoid};
use kirchhoff_sweep::error::Num;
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

/// Checks a table path (`--out`) and an optional figure path (`--plot`, `.svg` or
/// `.png`) before any work: both writable, and not the same file.
pub fn check_outputs(out: &Path, plot: Option<&Path>) -> Result<()> {
    kirchhoff_sweep::table::check_writable(out, "--out")?;
    if let Some(p) = plot {
        crate::plot::format_of(p, "--plot")?;
        kirchhoff_sweep::table::check_writable(p, "--plot")?;
        if p == out {
            return Err(usage(format!(
                "--plot: '{}' is also the --out table: give two different files",
                p.display()
            )));
        }
    }
    Ok(())
}

/// Creates the output folder `dir` (named by `arg` in errors) and its missing parents. A
/// refusal leaves nothing behind: if a level cannot be made (a name too long, no space)
/// the levels made before it are removed again.
pub fn create_out_dir(dir: &Path, arg: &str) -> Result<()> {
    if dir.exists() {
        if !dir.is_dir() {
            return Err(usage(format!(
                "{arg}: '{}' is a file, not a folder",
                dir.display()
            )));
        }
        return Ok(());
    }
    let missing: Vec<&Path> = dir
        .ancestors()
        .filter(|p| !p.as_os_str().is_empty())
        .take_while(|p| std::fs::symlink_metadata(p).is_err())
        .collect();
    for (n, level) in missing.iter().rev().enumerate() {
        if let Err(e) = std::fs::create_dir(level) {
            for made in missing.iter().rev().take(n).rev() {
                let _ = std::fs::remove_dir(made);
            }
            return Err(usage(format!(
                "{arg}: cannot create folder '{}': {e}",
                dir.display()
            )));
        }
    }
    Ok(())
}

/// `--threads`, shared by the subcommands that fan work across the cores.
#[derive(clap::Args, Clone, Copy, Debug)]
pub struct ThreadsArg {
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}
