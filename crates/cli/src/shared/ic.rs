//! What the commands that integrate one trajectory share (`integrate`, `trajectory`,
//! `poincare`, `lyapunov`, `floquet`, `orbit`): the initial condition (`--p`/`--l` or a
//! caption preset, `--figure`), its checks, the tolerance and the sample count.

use crate::args::parse_vec3;
use crate::usage;
use anyhow::Result;
use kirchhoff_dynamics::{Body, State};
use kirchhoff_sweep::error::Num;
use kirchhoff_sweep::paper::{Preset, find_preset};
pub use kirchhoff_sweep::trajectory::ic_metadata;

/// The initial condition arguments shared by `trajectory`, `poincare` and `lyapunov`.
#[derive(clap::Args, Clone, Debug)]
pub struct IcArgs {
    /// Initial linear momentum Pa,Pb,Pc (with --l).
    #[arg(long, allow_hyphen_values = true, conflicts_with = "figure")]
    pub p: Option<String>,
    /// Initial angular momentum La,Lb,Lc (with --p).
    #[arg(long, allow_hyphen_values = true, conflicts_with = "figure")]
    pub l: Option<String>,
    /// A caption initial condition of the paper, `NAME[:LABEL]`, e.g. tcflipreg or
    /// zone7fol:dark-grey (see --list-figures).
    #[arg(long)]
    pub figure: Option<String>,
}

impl IcArgs {
    /// The initial state and the preset it came from.
    pub fn resolve(&self) -> Result<(State, Option<&'static Preset>)> {
        match (&self.figure, &self.p, &self.l) {
            (Some(f), _, _) => {
                let p = find_preset(f)?;
                Ok((p.state(), Some(p)))
            }
            (None, Some(p), Some(l)) => Ok((initial_condition(p, l)?, None)),
            (None, Some(_), None) => Err(usage("--l: missing (give --p and --l, or --figure)")),
            (None, None, Some(_)) => Err(usage("--p: missing (give --p and --l, or --figure)")),
            (None, None, None) => Err(usage(
                "--p, --l: give an initial condition (--p Pa,Pb,Pc --l La,Lb,Lc) or --figure NAME[:LABEL]",
            )),
        }
    }
}

/// One line describing the preset and its printed invariants.
pub fn describe(body: &Body, x0: &State, preset: Option<&Preset>) -> String {
    let inv = body.invariants(x0);
    let mut s = format!(
        "initial state P = {:?}, L = {:?}: E = {:.10}, P·P = {:.10}, L·P = {:.10}",
        &x0[..3],
        &x0[3..],
        inv.energy,
        inv.p_dot_p,
        inv.l_dot_p
    );
    if let Some(p) = preset {
        s = format!(
            "figure {} ({}), zone {}: {s}; printed E = {}, P·P = {}, L·P = {}",
            p.figure,
            p.label,
            p.zone.map_or("-".to_string(), |z| z.to_string()),
            p.energy,
            p.p_dot_p,
            p.l_dot_p
        );
        if let Some(n) = &p.note {
            s.push_str(&format!(" (caption check: {n})"));
        }
    }
    s
}

/// Checks `--samples`: at least 2, and no more than the memory budget holds at
/// `bytes_per_sample` (see [`kirchhoff_sweep::limits`]).
pub fn check_samples(n: usize, bytes_per_sample: u64) -> Result<usize> {
    if n < 2 {
        return Err(usage(format!("--samples: must be at least 2, got {n}")));
    }
    kirchhoff_sweep::limits::check_rows(n as u64, bytes_per_sample, "samples")
        .map_err(|e| usage(format!("--samples: {e}")))?;
    Ok(n)
}

/// Checks a tolerance argument.
pub fn check_rtol(arg: &str, rtol: f64) -> Result<f64> {
    if rtol.is_finite() && (1e-14..=1e-3).contains(&rtol) {
        Ok(rtol)
    } else {
        Err(usage(format!(
            "{arg}: must be between 1e-14 and 1e-3, got {}",
            Num(rtol)
        )))
    }
}

/// Parses and checks an initial condition `(P, L)`.
pub fn initial_condition(p: &str, l: &str) -> Result<State> {
    let p = parse_vec3("--p", p)?;
    let l = parse_vec3("--l", l)?;
    if p.iter().chain(l.iter()).all(|v| *v == 0.0) {
        return Err(usage(
            "--p, --l: the initial condition is all zero (a rest state): give a non-zero P or L",
        ));
    }
    Ok([p[0], p[1], p[2], l[0], l[1], l[2]])
}

/// Refuses an initial state whose invariants overflow `f64` (bad input: the tables and
/// drifts report them), naming the arguments.
pub fn check_state(body: &kirchhoff_dynamics::Body, x0: &State) -> Result<()> {
    kirchhoff_sweep::trajectory::check_initial_state(body, x0)
        .map_err(|reason| usage(format!("--p, --l: {reason}")))
}
