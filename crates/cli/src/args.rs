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
        .map_err(|e| usage(self.body_error(&e)))
    }

    /// A refused body as one line naming its flags: a parameter out of range names its
    /// flag; a body whose tensors cannot be formed (an aspect ratio beyond what `f64`
    /// holds) names the semiaxes with their values.
    fn body_error(&self, e: &kirchhoff_dynamics::DynamicsError) -> String {
        use kirchhoff_dynamics::DynamicsError;
        match e {
            DynamicsError::InvalidParameter { name, .. }
                if ["a", "b", "c", "rho_s", "rho_f"].contains(name) =>
            {
                format!("--{}: {e}", name.replace('_', "-"))
            }
            e => format!(
                "--a, --b, --c: the ellipsoid a = {}, b = {}, c = {} (rho_s = {}, rho_f = {}) \
                 makes no body: {e}",
                Num(self.a),
                Num(self.b),
                Num(self.c),
                Num(self.rho_s),
                Num(self.rho_f)
            ),
        }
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
            kirchhoff_figures::plot::format_of(p, "--plot")?;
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
    #[arg(long, default_value_t = 0, allow_hyphen_values = true, value_parser = count::<usize>)]
    pub threads: usize,
}

/// The integer types of count arguments, with their largest value (for the message).
pub trait CountType: TryFrom<u64> + Clone + Send + Sync + 'static {
    /// The largest value.
    const MAX: u64;
}

impl CountType for usize {
    const MAX: u64 = usize::MAX as u64;
}

impl CountType for u32 {
    const MAX: u64 = u32::MAX as u64;
}

/// Parses a count argument (a non-negative integer) for clap: the message says what the
/// argument takes (clap puts the argument's name before it), where clap's own parser
/// says "invalid digit found in string", and a negative value is not mistaken for an
/// unknown flag (the count arguments take hyphen values to reach this check).
pub fn count<T: CountType>(s: &str) -> Result<T, String> {
    let too_large = || format!("too large: takes a non-negative integer ≤ {}", T::MAX);
    if s.is_empty() || !s.bytes().all(|b| b.is_ascii_digit()) {
        return Err("takes a non-negative integer (0, 1, 2, …)".to_string());
    }
    let v: u64 = s.parse().map_err(|_| too_large())?;
    if v > T::MAX {
        return Err(too_large());
    }
    T::try_from(v).map_err(|_| too_large())
}
