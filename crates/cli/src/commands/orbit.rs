//! `kirchhoff orbit find`: one periodic orbit of the full system by shooting on a
//! Poincaré section (`kirchhoff_floquet::orbit`), printed as JSON and optionally written
//! as a one-row Parquet table.

use crate::commands::integrate::{check_state, initial_condition};
use crate::commands::poincare::{parse_direction, parse_plane};
use crate::usage;
use anyhow::Result;
use kirchhoff_dynamics::trajectory::Plane;
use kirchhoff_dynamics::{Body, Invariants, State};
use kirchhoff_floquet::orbit::{
    OrbitError, OrbitGuess, OrbitOptions, PeriodicOrbit, Section, find_orbit,
};
use kirchhoff_sweep::paper::find_preset;
use kirchhoff_sweep::provenance::{base_metadata, body_json};
use kirchhoff_sweep::schema::{STATE_COLUMNS, push_state_columns};
use kirchhoff_sweep::table::{Column, Table};
use serde_json::json;
use std::path::PathBuf;

/// Arguments of `kirchhoff orbit`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// What to do.
    #[command(subcommand)]
    pub command: OrbitCommand,
}

/// The subcommands of `kirchhoff orbit`.
#[derive(clap::Subcommand, Debug)]
pub enum OrbitCommand {
    /// One periodic orbit from a guess (--p/--l or --preset) on a section.
    Find(FindArgs),
    /// A family of periodic orbits continued in r (from a mode, a mode's boundary, or a guess).
    Continue(crate::commands::orbits::ContinueArgs),
}

/// Arguments of `kirchhoff orbit find`.
#[derive(clap::Args, Debug)]
pub struct FindArgs {
    /// Guessed linear momentum Pa,Pb,Pc (with --l).
    #[arg(long, allow_hyphen_values = true, conflicts_with = "preset")]
    pub p: Option<String>,
    /// Guessed angular momentum La,Lb,Lc (with --p).
    #[arg(long, allow_hyphen_values = true, conflicts_with = "preset")]
    pub l: Option<String>,
    /// A caption initial condition of the paper as the guess, `NAME[:LABEL]`, e.g.
    /// zone2fol:a-blue (the names of `kirchhoff trajectory --list-figures`).
    #[arg(long)]
    pub preset: Option<String>,
    /// The section plane COORDINATE=VALUE, e.g. p_a=0 (coordinates p_a … l_c).
    #[arg(long)]
    pub section: String,
    /// Which crossings are returns: rising, falling or both.
    #[arg(long, default_value = "rising")]
    pub direction: String,
    /// The guessed period (default: the time to the --returns-th return).
    #[arg(long, allow_hyphen_values = true)]
    pub period: Option<f64>,
    /// Returns to the section per period (≥ 1).
    #[arg(long, default_value_t = 1, allow_hyphen_values = true, value_parser = crate::args::count::<u32>)]
    pub returns: u32,
    /// Target P·P (default: that of the guess).
    #[arg(long = "pp", allow_hyphen_values = true)]
    pub p_dot_p: Option<f64>,
    /// Target E (default: that of the guess).
    #[arg(long, allow_hyphen_values = true)]
    pub energy: Option<f64>,
    /// Target L·P (default: that of the guess).
    #[arg(long = "lp", allow_hyphen_values = true)]
    pub l_dot_p: Option<f64>,
    /// Relative (and absolute) tolerance of the integrations, 1e-14 ≤ rtol ≤ 1e-6.
    #[arg(long, default_value_t = 1e-12, allow_hyphen_values = true)]
    pub rtol: f64,
    /// Newton iterations at most (≥ 1).
    #[arg(long = "max-iterations", default_value_t = 30, allow_hyphen_values = true, value_parser = crate::args::count::<u32>)]
    pub max_iterations: u32,
    /// A one-row Parquet table of the orbit.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The ellipsoid (defaults: the paper's body).
    #[command(flatten)]
    pub body: crate::args::BodyArgs,
}

/// Runs `kirchhoff orbit`.
pub fn run(args: Args) -> Result<()> {
    match args.command {
        OrbitCommand::Find(a) => find(a),
        OrbitCommand::Continue(a) => crate::commands::orbits::continue_cmd(a),
    }
}

fn guess(args: &FindArgs) -> Result<(State, Option<String>)> {
    guess_state(&args.preset, &args.p, &args.l)
}

/// The guess from `--preset` or `--p`/`--l`, with the preset's id.
pub fn guess_state(
    preset: &Option<String>,
    p: &Option<String>,
    l: &Option<String>,
) -> Result<(State, Option<String>)> {
    match (preset, p, l) {
        (Some(f), _, _) => {
            let p = find_preset(f).map_err(|e| {
                let msg = e.to_string();
                let msg = msg.trim_start_matches("--").trim_start_matches("figure: ");
                usage(format!("--preset: {msg}"))
            })?;
            Ok((p.state(), Some(p.id())))
        }
        (None, Some(p), Some(l)) => Ok((initial_condition(p, l)?, None)),
        (None, Some(_), None) => Err(usage("--l: missing (give --p and --l, or --preset)")),
        (None, None, Some(_)) => Err(usage("--p: missing (give --p and --l, or --preset)")),
        (None, None, None) => Err(usage(
            "--p, --l: give a guess (--p Pa,Pb,Pc --l La,Lb,Lc) or --preset NAME[:LABEL]",
        )),
    }
}

/// Checks an optional number (finite; `> 0` if `positive`), naming `arg`.
pub fn finite(arg: &str, v: Option<f64>, positive: bool) -> Result<Option<f64>> {
    match v {
        Some(x) if !x.is_finite() || (positive && !(x > 0.0)) => Err(usage(format!(
            "{arg}: {x} is not {}",
            if positive {
                "a finite number > 0"
            } else {
                "finite"
            }
        ))),
        v => Ok(v),
    }
}

/// The orbit error as one line naming the argument it is about. Bad input is a usage
/// error (exit code 2): options out of range, a section the guess does not cross or
/// crosses tangentially, a degenerate guess (a rest point). A numerical failure is not
/// bad input (exit code 1): Newton that does not converge, a monodromy that overflows,
/// an integration that fails; the line says where the search started.
pub fn explain(e: OrbitError, guess_arg: &str) -> anyhow::Error {
    match e {
        OrbitError::InvalidInput { name, reason } => {
            usage(format!("--{}: {reason}", name.replace('_', "-")))
        }
        e @ (OrbitError::NoReturn { .. } | OrbitError::NotTransversal(_)) => {
            usage(format!("--section: {e}"))
        }
        e @ OrbitError::Degenerate(_) => usage(format!("{guess_arg}: {e}")),
        e => anyhow::anyhow!("no periodic orbit found (starting from {guess_arg}): {e}"),
    }
}

/// An options error as a usage error naming the flag.
pub fn opts_error(e: OrbitError) -> anyhow::Error {
    match e {
        OrbitError::InvalidInput { name, reason } => {
            usage(format!("--{}: {reason}", name.replace('_', "-")))
        }
        e => anyhow::Error::new(e),
    }
}

/// The section `COORDINATE=VALUE` with its direction.
pub fn section_of(section: &str, direction: &str) -> Result<Section> {
    let (k, value) =
        parse_plane(section).map_err(|e| usage(e.to_string().replace("--plane", "--section")))?;
    Ok(Section {
        plane: Plane::coordinate(k, value).map_err(|e| usage(format!("--section: {e}")))?,
        direction: parse_direction(direction)?,
    })
}

fn find(args: FindArgs) -> Result<()> {
    let body = args.body.body()?;
    let (x0, preset) = guess(&args)?;
    check_state(&body, &x0)?;
    let (k, value) = parse_plane(&args.section)
        .map_err(|e| usage(e.to_string().replace("--plane", "--section")))?;
    let direction = parse_direction(&args.direction)?;
    let period = finite("--period", args.period, true)?;
    let inv0 = body.invariants(&x0);
    let invariants = Invariants {
        p_dot_p: finite("--pp", args.p_dot_p, true)?.unwrap_or(inv0.p_dot_p),
        energy: finite("--energy", args.energy, true)?.unwrap_or(inv0.energy),
        l_dot_p: finite("--lp", args.l_dot_p, false)?.unwrap_or(inv0.l_dot_p),
    };
    if args.returns < 1 {
        return Err(usage("--returns: 0 is not allowed (≥ 1)"));
    }
    let opts = OrbitOptions {
        rtol: args.rtol,
        max_iterations: args.max_iterations,
        returns: args.returns,
        ..OrbitOptions::default()
    };
    opts.validate().map_err(opts_error)?;
    let plan = match &args.out {
        Some(out) => {
            let mut plan = kirchhoff_sweep::output::OutputPlan::new("orbit find");
            let h = plan.file(out, "--out")?;
            Some((plan, h))
        }
        None => None,
    };
    let section = Section {
        plane: Plane::coordinate(k, value).map_err(|e| usage(format!("--section: {e}")))?,
        direction,
    };
    let start = OrbitGuess {
        state: x0,
        period,
        invariants: Some(invariants),
    };
    let guess_arg = if preset.is_some() {
        "--preset"
    } else {
        "--p, --l"
    };
    let orbit = find_orbit(&body, &start, &section, &opts).map_err(|e| explain(e, guess_arg))?;
    let section_text = format!("{} = {value} ({})", STATE_COLUMNS[k], args.direction);
    let report = orbit_json(&orbit, &section_text, preset.as_deref());
    if let Some((plan, handle)) = plan {
        let set = crate::args::open_outputs(plan)?;
        let mut meta = base_metadata();
        meta.push(set.metadata());
        meta.push(("body".into(), body_json(&body).to_string()));
        meta.push(("orbit".into(), report.to_string()));
        meta.push(("rtol".into(), format!("{:e}", opts.rtol)));
        set.write_table(handle, &orbit_table(&body, &orbit, &section_text), &meta)?;
        crate::args::commit_outputs(set)?;
    }
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}

/// The orbit as the JSON object `orbit find` prints.
pub fn orbit_json(o: &PeriodicOrbit, section: &str, preset: Option<&str>) -> serde_json::Value {
    let m = &o.multipliers;
    json!({
        "preset": preset,
        "section": section,
        "period": o.period,
        "initial_state": {"p": &o.x0[..3], "l": &o.x0[3..]},
        "invariants": {
            "p_dot_p": o.invariants.p_dot_p,
            "energy": o.invariants.energy,
            "l_dot_p": o.invariants.l_dot_p,
            "ratio": o.invariants.p_dot_p / o.invariants.energy,
        },
        "residual": {
            "closure": o.closure_residual,
            "newton": o.residual,
            "unfolding": o.unfolding,
            "transversality": o.transversality,
            "iterations": o.iterations,
        },
        "multipliers": {
            "pair": m.pair,
            "pair_sum": m.pair_sum,
            "pair_sum_tolerance": m.pair_sum_tolerance,
            "mu": m.mu,
            "lambda": m.mu / o.period,
            "trace6": m.trace6,
        },
        "trivial_multipliers": {
            "values": m.trivial,
            "distance_from_1": m.trivial_distance,
            "det_residual": m.det_residual,
            "block_residual": m.block_residual,
            "monodromy_norm": m.monodromy_norm,
        },
        "stability": m.stability.as_str(),
        "segments": o.monodromy.segments,
        "rhs_evals": o.stats.rhs_evals,
    })
}

/// The one-row table of an orbit.
pub fn orbit_table(body: &Body, o: &PeriodicOrbit, section: &str) -> Table {
    let m = &o.multipliers;
    let mut t = Table::default();
    t.push("section", "", Column::Str(vec![section.to_string()]));
    t.push("period", "time", Column::F64(vec![o.period]));
    push_state_columns(&mut t, body, &[o.x0]);
    t.push(
        "ratio",
        "P·P/E",
        Column::F64(vec![o.invariants.p_dot_p / o.invariants.energy]),
    );
    let f = |name: &str, unit: &str, v: f64, t: &mut Table| {
        t.push(name, unit, Column::F64(vec![v]));
    };
    f(
        "closure_residual",
        "relative to max|x0|",
        o.closure_residual,
        &mut t,
    );
    f("newton_residual", "scaled", o.residual, &mut t);
    f("transversality", "|n·f|/(|n||f|)", o.transversality, &mut t);
    t.push(
        "iterations",
        "count",
        Column::I64(vec![i64::from(o.iterations)]),
    );
    f("multiplier_re", "", m.pair[0][0], &mut t);
    f("multiplier_im", "", m.pair[0][1], &mut t);
    f("multiplier_inv_re", "", m.pair[1][0], &mut t);
    f("multiplier_inv_im", "", m.pair[1][1], &mut t);
    f("pair_sum", "ℓ + 1/ℓ", m.pair_sum, &mut t);
    f("mu", "ln|ℓ| per period", m.mu, &mut t);
    f("lambda", "1/time", m.mu / o.period, &mut t);
    f("trace6", "Tr Φ", m.trace6, &mut t);
    f(
        "trivial_distance",
        "max |λ − 1| of the four trivial",
        m.trivial_distance,
        &mut t,
    );
    f("det_residual", "|det M2 − 1|", m.det_residual, &mut t);
    t.push(
        "stability",
        "",
        Column::Str(vec![m.stability.as_str().to_string()]),
    );
    t
}
