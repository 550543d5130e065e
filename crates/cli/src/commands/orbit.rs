//! `kirchhoff orbit find`: one periodic orbit of the full system by shooting on a
//! Poincaré section (`kirchhoff_floquet::orbit`), printed as JSON and optionally written
//! as a one-row Parquet table; `kirchhoff orbit continue`: one family of orbits
//! (`kirchhoff_floquet::orbit::continue_family`), as JSON and optionally as the tables
//! of `kirchhoff orbits` (`orbits.parquet`, `orbit-events.parquet`).

use crate::args::positive;
use crate::shared::ic::check_state;
use crate::shared::orbits::{
    check_segments, events_table, explain, family_json, finite, guess_state, metadata, opts_error,
    orbits_table, warn_limits,
};
use crate::shared::section::{parse_direction, parse_plane, section_of};
use crate::usage;
use anyhow::Result;
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_dynamics::trajectory::Plane;
use kirchhoff_dynamics::{Body, Invariants, State};
use kirchhoff_floquet::orbit::{
    BodyScales, ContinuationOptions, DiagramFamily, EventKind, FamilyStart, OrbitError,
    OrbitFamily, OrbitGuess, OrbitOptions, PeriodicOrbit, Section, continue_family,
    continue_switched, find_orbit, find_orbit_multiple,
};
use kirchhoff_sweep::error::Num;
use kirchhoff_sweep::output::OutputPlan;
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
    Continue(ContinueArgs),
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
        OrbitCommand::Continue(a) => continue_cmd(a),
    }
}

fn guess(args: &FindArgs) -> Result<(State, Option<String>)> {
    guess_state(&args.preset, &args.p, &args.l)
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
            "r": o.invariants.p_dot_p / o.invariants.energy,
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

/// The default initial arclength step of `orbit continue`.
const DS: f64 = 0.02;

/// Arguments of `kirchhoff orbit continue`.
#[derive(clap::Args, Debug)]
pub struct ContinueArgs {
    /// Start on this planar mode (T_a … F_ac), at --r (default: 2% into its range).
    #[arg(long = "from-mode", conflicts_with_all = ["p", "l", "preset", "section", "direction"])]
    pub from_mode: Option<String>,
    /// With --from-mode: switch to the family that branches off the mode at its stability
    /// boundary (branch point or period doubling) nearest this r (within ±0.01 on the
    /// paper's body, in proportion to M_max on others).
    #[arg(
        long = "at-boundary",
        requires = "from_mode",
        allow_hyphen_values = true
    )]
    pub at_boundary: Option<f64>,
    /// With --from-mode (and no --at-boundary): the starting r.
    #[arg(long, allow_hyphen_values = true, conflicts_with = "at_boundary")]
    pub r: Option<f64>,
    /// Guessed linear momentum Pa,Pb,Pc of an orbit to start from (with --l, --section).
    #[arg(long, allow_hyphen_values = true, conflicts_with = "preset")]
    pub p: Option<String>,
    /// Guessed angular momentum La,Lb,Lc (with --p).
    #[arg(long, allow_hyphen_values = true, conflicts_with = "preset")]
    pub l: Option<String>,
    /// A caption initial condition as the guess, `NAME[:LABEL]` (with --section).
    #[arg(long)]
    pub preset: Option<String>,
    /// The section of the guess's orbit, COORDINATE=VALUE (e.g. p_b=0).
    #[arg(long)]
    pub section: Option<String>,
    /// Which crossings are returns: rising, falling or both.
    #[arg(long, default_value = "rising")]
    pub direction: String,
    /// Continue towards larger r (up), smaller (down) or both (default: both from an
    /// orbit, up from a mode; a family switched at a boundary is continued away from it).
    #[arg(long, conflicts_with = "at_boundary")]
    pub towards: Option<String>,
    /// Shooting segments per period (1 ≤ segments ≤ 200).
    #[arg(long, default_value_t = 8, allow_hyphen_values = true, value_parser = crate::args::count::<usize>)]
    pub segments: usize,
    /// Initial arclength step, relative: in the units of the body scaled to the paper's
    /// body's M_max and I_max, on which the family is computed.
    #[arg(long, default_value_t = DS, allow_hyphen_values = true)]
    pub ds: f64,
    /// Largest arclength step (relative, as --ds; at most 7.2118, 2·M_max of the paper's
    /// body).
    #[arg(long = "ds-max", default_value_t = 0.1, allow_hyphen_values = true)]
    pub ds_max: f64,
    /// Points per direction at most (≥ 2).
    #[arg(long = "max-points", default_value_t = 300, allow_hyphen_values = true, value_parser = crate::args::count::<usize>)]
    pub max_points: usize,
    /// Stop below this r (absolute; default 0: no bound). Leaving it is a limit
    /// (status `limit`, a warning).
    #[arg(long = "r-min", allow_hyphen_values = true)]
    pub r_min: Option<f64>,
    /// Stop above this r (absolute; default 2·M_max, the largest ratio of any motion: no
    /// cap). Leaving it is a limit (status `limit`, a warning).
    #[arg(long = "r-max", allow_hyphen_values = true)]
    pub r_max: Option<f64>,
    /// Relative (and absolute) tolerance of the integrations, 1e-14 ≤ rtol ≤ 1e-6.
    #[arg(long, default_value_t = 1e-12, allow_hyphen_values = true)]
    pub rtol: f64,
    /// The family's points as a Parquet table (the orbits.parquet schema).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Its events as a Parquet table (the orbit-events.parquet schema).
    #[arg(long)]
    pub events: Option<PathBuf>,
    /// The ellipsoid (defaults: the paper's body).
    #[command(flatten)]
    pub body: crate::args::BodyArgs,
}

/// Checks the continuation's flags one by one, so that each refusal names the flag at
/// fault (the options' own check names a pair: `ds_max` for a `--ds` above it, `r_range`
/// for either end).
fn check_continue_flags(a: &ContinueArgs) -> Result<()> {
    positive("--ds", a.ds)?;
    positive("--ds-max", a.ds_max)?;
    // the steps are in the unit body's units, where every r is below 2·M_max°
    let cap = 2.0 * BodyScales::reference().0;
    if a.ds_max > cap {
        return Err(usage(format!(
            "--ds-max: {} (allowed --ds ≤ ds-max ≤ {} = 2·M_max of the paper's body: the \
             steps are relative, in the units of the body scaled to its M_max and I_max)",
            Num(a.ds_max),
            Num(cap)
        )));
    }
    if a.ds > a.ds_max {
        // blame the one the user changed (a --ds-max below the default --ds, or a --ds
        // above --ds-max)
        return Err(usage(if a.ds == DS {
            format!(
                "--ds-max: {} is smaller than --ds = {} (allowed ds ≤ ds-max)",
                Num(a.ds_max),
                Num(a.ds)
            )
        } else {
            format!(
                "--ds: {} is larger than --ds-max = {} (allowed 0 < ds ≤ ds-max)",
                Num(a.ds),
                Num(a.ds_max)
            )
        }));
    }
    let r_min = a.r_min.unwrap_or(0.0);
    if !(r_min.is_finite() && r_min >= 0.0) {
        return Err(usage(format!(
            "--r-min: must be a finite number ≥ 0, got {}",
            Num(r_min)
        )));
    }
    if let Some(r_max) = a.r_max
        && !(r_max.is_finite() && r_max > r_min)
    {
        return Err(usage(format!(
            "--r-max: must be a finite number above --r-min = {}, got {}",
            Num(r_min),
            Num(r_max)
        )));
    }
    if a.max_points < 2 {
        return Err(usage(format!(
            "--max-points: {} (allowed ≥ 2)",
            a.max_points
        )));
    }
    check_segments(a.segments)
}

/// The continuation options in the units of the unit body of `scales` (`--r-min`,
/// `--r-max` divided by `M_max`; the steps are relative already).
fn cont_opts(a: &ContinueArgs, scales: &BodyScales) -> Result<ContinuationOptions> {
    check_continue_flags(a)?;
    let r_min = a.r_min.unwrap_or(0.0);
    let r_max = a.r_max.unwrap_or(scales.two_m_max());
    let o = ContinuationOptions {
        orbit: OrbitOptions {
            rtol: a.rtol,
            ..OrbitOptions::default()
        },
        ds: a.ds,
        ds_min: 1e-7f64.min(a.ds),
        ds_max: a.ds_max,
        max_points: a.max_points,
        r_min,
        r_max,
        ..ContinuationOptions::default()
    };
    o.validate().map_err(opts_error)?;
    Ok(ContinuationOptions {
        r_min: r_min / scales.mass,
        r_max: r_max / scales.mass,
        ..o
    })
}

/// Runs `kirchhoff orbit continue`.
///
/// The families are computed on the body's unit body ([`BodyScales`]) and mapped back,
/// so the steps and tolerances are relative to the body's scales.
pub fn continue_cmd(a: ContinueArgs) -> Result<()> {
    if a.r.is_some() && a.from_mode.is_none() {
        return Err(usage(
            "--r: the starting r of a planar mode: give --from-mode (an orbit from a guess \
             starts at its own r)",
        ));
    }
    let body = a.body.body()?;
    let scales = BodyScales::of(&body);
    let unit = scales.unit_body(&body).map_err(opts_error)?;
    let opts = cont_opts(&a, &scales)?;
    let r_capped = a.r_min.is_some() || a.r_max.is_some();
    let towards: Vec<f64> = match (a.towards.as_deref(), a.from_mode.is_some()) {
        (Some("up"), _) | (None, true) => vec![1.0],
        (Some("down"), _) => vec![-1.0],
        (Some("both"), _) | (None, false) => vec![1.0, -1.0],
        (Some(x), _) => {
            return Err(usage(format!(
                "--towards: {x:?} is not one of up, down, both"
            )));
        }
    };
    let mut plan = OutputPlan::new("orbit continue");
    let h_out = a.out.as_ref().map(|p| plan.file(p, "--out")).transpose()?;
    let h_ev = a
        .events
        .as_ref()
        .map(|p| plan.file(p, "--events"))
        .transpose()?;
    let mut families: Vec<DiagramFamily> = Vec::new();
    let start_text;
    if let Some(name) = &a.from_mode {
        let mode = Mode::parse(name, &body).map_err(|e| usage(format!("--from-mode: {e}")))?;
        let (lo, hi) = mode.existence(&body);
        if let Some(rb) = a.at_boundary {
            finite("--at-boundary", Some(rb), true)?;
            start_text = format!("{name} at its boundary near r = {rb}");
            let mut f = switch_at_boundary(&unit, &scales, mode, rb, &opts, a.segments)?;
            f.r_capped = r_capped;
            families.push(f);
        } else {
            let r = finite("--r", a.r, true)?.unwrap_or(lo + 0.02 * (hi - lo));
            if !(r > lo && r < hi) {
                return Err(usage(format!(
                    "--r: {r} is outside the range of {name} ({lo} < r < {hi})"
                )));
            }
            start_text = format!("{name} at r = {r}");
            for d in &towards {
                let fam = FamilyStart::planar(&unit, mode, r / scales.mass, a.segments, *d, &opts)
                    .map_err(|e| explain(e, "--from-mode"))?;
                families.push(named(
                    format!("{name}{}", suffix(*d, towards.len())),
                    continue_family(&unit, &fam, &opts),
                    r_capped,
                ));
            }
        }
    } else {
        let (x0, preset) = guess_state(&a.preset, &a.p, &a.l)?;
        let Some(sec) = &a.section else {
            return Err(usage(
                "--section: missing (the section of the guess's orbit)",
            ));
        };
        let section = section_of(sec, &a.direction)?;
        let section = Section {
            plane: scales.plane_to_unit(&section.plane),
            ..section
        };
        let guess = OrbitGuess::state(scales.state_to_unit(&x0));
        let arg = if preset.is_some() {
            "--preset"
        } else {
            "--p, --l"
        };
        let orbit = find_orbit_multiple(&unit, &guess, &section, a.segments, &opts.orbit)
            .map_err(|e| explain(e, arg))?
            .orbit;
        let label = preset.unwrap_or_else(|| "guess".into());
        start_text = format!("{label} (orbit of period {})", orbit.period * scales.time());
        for d in &towards {
            let fam = FamilyStart::orbit(&unit, &orbit, a.segments, *d, &opts)
                .map_err(|e| explain(e, arg))?;
            families.push(named(
                format!("{label}{}", suffix(*d, towards.len())),
                continue_family(&unit, &fam, &opts),
                r_capped,
            ));
        }
    }
    let families: Vec<DiagramFamily> = families
        .into_iter()
        .map(|f| DiagramFamily {
            result: f.result.map(|fam| scales.family_from_unit(fam)),
            ..f
        })
        .collect();
    warn_limits(&families);
    let report = json!({
        "start": start_text,
        "families": families.iter().map(family_json).collect::<Vec<_>>(),
    });
    if h_out.is_some() || h_ev.is_some() {
        let set = crate::args::open_outputs(plan)?;
        let meta = metadata(&body, &set, &report);
        if let Some(h) = h_out {
            set.write_table(h, &orbits_table(&body, &families), &meta)?;
        }
        if let Some(h) = h_ev {
            set.write_table(h, &events_table(&body, &families), &meta)?;
        }
        crate::args::commit_outputs(set)?;
    }
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}

fn suffix(d: f64, n: usize) -> &'static str {
    match (n, d > 0.0) {
        (1, _) => "",
        (_, true) => "/up",
        (_, false) => "/down",
    }
}

fn named(name: String, result: Result<OrbitFamily, OrbitError>, r_capped: bool) -> DiagramFamily {
    DiagramFamily::root(name, result, r_capped)
}

/// The family branching off `mode` at its boundary nearest `rb`, computed on the unit
/// body `unit` of `scales`: the mode continued over `rb ± 0.01` of the unit body (±0.01
/// on the paper's body, in proportion to `M_max`), the event nearest `rb` located, the
/// branch switched. The family is in the unit body's units (messages in the body's).
fn switch_at_boundary(
    unit: &Body,
    scales: &BodyScales,
    mode: Mode,
    rb: f64,
    opts: &ContinuationOptions,
    segments: usize,
) -> Result<DiagramFamily> {
    let name = mode.name(unit);
    let (lo, hi) = mode.existence(unit);
    let rb_unit = rb / scales.mass;
    let (a, b) = (
        (rb_unit - 0.01).max(lo + 1e-3 * (hi - lo)),
        (rb_unit + 0.01).min(hi - 1e-3 * (hi - lo)),
    );
    let m = scales.mass;
    if !(a < b) {
        return Err(usage(format!(
            "--at-boundary: {rb} is outside the range of {name} ({} < r < {})",
            lo * m,
            hi * m
        )));
    }
    // the scan finds the events whatever --max-points (the budget of the kept family),
    // on the unit body (the window [a, b] is in its units)
    let planar = kirchhoff_floquet::orbit::scan_planar(unit, mode, a, b, segments, opts)
        .map_err(|e| explain(e, "--from-mode"))?;
    let Some(event) = planar
        .events
        .iter()
        .filter(|e| e.kind != EventKind::Fold)
        .min_by(|x, y| {
            (x.point.r - rb_unit)
                .abs()
                .total_cmp(&(y.point.r - rb_unit).abs())
        })
    else {
        return Err(usage(format!(
            "--at-boundary: {name} has no branch point or period doubling in [{}, {}]",
            a * m,
            b * m
        )));
    };
    let child = format!("{name}/{}@{:.10}", event.kind.as_str(), event.point.r * m);
    let result = continue_switched(unit, &planar, event, 1.0, opts);
    Ok(DiagramFamily {
        name: child,
        parent: Some(name),
        result,
        r_capped: false,
        depth: 1,
        switched_at: None,
        not_switched: Vec::new(),
        homoclinic: None,
    })
}
