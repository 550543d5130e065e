//! `kirchhoff orbit continue` (one family) and `kirchhoff orbits [SPEC]` (every branch
//! switch along a body's zone diagram): the families as `orbits.parquet`, their events
//! as `orbit-events.parquet`, the branch diagram as `orbit-branches.svg` (with the zone
//! numbers of the body's zone map), the `L`-space views of the elliptic regions
//! (`orbit-zone2.svg`, `orbit-zone7.svg`, [`crate::orbit_views`]) and
//! `orbits-report.html` (`kirchhoff_floquet::orbit::{continue_family, orbit_diagram}`).

use crate::args::positive;
use crate::commands::orbit::{explain, finite, guess_state, opts_error, section_of};
use crate::html::Svg;
use crate::orbit_views::VIEWS;
use crate::orbits_report::{BRANCH_SIZE, REPORT_FILE, VIEW_SIZE, orbits_report};
use crate::usage;
use anyhow::Result;
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_floquet::orbit::{
    BodyScales, ContinuationOptions, DiagramFamily, DiagramOptions, EventKind, FamilyStart,
    NotSwitched, OrbitError, OrbitFamily, OrbitGuess, OrbitOptions, Section, StopReason,
    continue_family, find_orbit_multiple, orbit_diagram,
};
use kirchhoff_sweep::error::Num;
use kirchhoff_sweep::output::OutputPlan;
use kirchhoff_sweep::paper;
use kirchhoff_sweep::plan::Plan;
use kirchhoff_sweep::provenance::plan_metadata;
use kirchhoff_sweep::provenance::{base_metadata, body_json};
use kirchhoff_sweep::schema::push_state_columns;
use kirchhoff_sweep::spec::SpecFile;
use kirchhoff_sweep::table::{Column, Table};
use kirchhoff_sweep::zones::{check_zone_plan, zone_map};
use serde_json::json;
use std::path::PathBuf;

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

/// Checks `--segments` (shooting segments per period).
fn check_segments(segments: usize) -> Result<()> {
    if (1..=200).contains(&segments) {
        Ok(())
    } else {
        Err(usage(format!(
            "--segments: {segments} (allowed 1 ≤ segments ≤ 200)"
        )))
    }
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

/// Prints a warning for each family that stopped at a limit.
fn warn_limits(families: &[DiagramFamily]) {
    for f in families {
        if let Some(w) = f.limit() {
            eprintln!("warning: {w}");
        }
    }
    // events the tree could not switch at: not located, or for want of depth or budget
    let unlocated: Vec<String> = families
        .iter()
        .flat_map(|f| {
            let events = f
                .result
                .as_ref()
                .map(|x| x.events.as_slice())
                .unwrap_or(&[]);
            f.not_switched
                .iter()
                .filter_map(|(i, w)| match w {
                    NotSwitched::Unlocated(t) => events.get(*i).map(|e| {
                        format!(
                            "{}@{:.10} of {} (test {t:.2e})",
                            e.kind.as_str(),
                            e.point.r,
                            f.name
                        )
                    }),
                    _ => None,
                })
                .collect::<Vec<_>>()
        })
        .collect();
    if !unlocated.is_empty() {
        eprintln!(
            "warning: {} event(s) could not be located (the corrector fails next to them) and were not switched at: {}",
            unlocated.len(),
            unlocated.join("; ")
        );
    }
    for (why, what) in [
        (NotSwitched::Depth, "--depth"),
        (NotSwitched::Budget, "--max-families"),
    ] {
        let left: Vec<String> = families
            .iter()
            .flat_map(|f| {
                let events = f
                    .result
                    .as_ref()
                    .map(|x| x.events.as_slice())
                    .unwrap_or(&[]);
                f.not_switched
                    .iter()
                    .filter(|(_, w)| *w == why)
                    .filter_map(|(i, _)| events.get(*i))
                    .map(|e| format!("{}@{:.10} of {}", e.kind.as_str(), e.point.r, f.name))
                    .collect::<Vec<_>>()
            })
            .collect();
        if !left.is_empty() {
            eprintln!(
                "warning: the tree stopped at {what}: {} event(s) not switched at (the first: {}); raise {what} to follow them",
                left.len(),
                left[0]
            );
        }
    }
}

/// `reached:F`, `depth`, `budget`: why an event was not switched at, as in the tables.
fn not_switched_str(w: &NotSwitched) -> String {
    match w {
        NotSwitched::Reached(f) => format!("reached:{f}"),
        NotSwitched::Unlocated(_) => "unlocated".into(),
        NotSwitched::Depth => "depth".into(),
        NotSwitched::Budget => "budget".into(),
        _ => "other".into(),
    }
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
    let result = FamilyStart::switch(unit, &planar, event, 1.0, opts)
        .and_then(|s| continue_family(unit, &s, opts));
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

fn metadata(
    body: &Body,
    set: &kirchhoff_sweep::output::OutputSet,
    report: &serde_json::Value,
) -> Vec<(String, String)> {
    let mut meta = base_metadata();
    meta.push(set.metadata());
    meta.push(("body".into(), body_json(body).to_string()));
    meta.push(("orbits".into(), report.to_string()));
    meta
}

fn family_json(f: &DiagramFamily) -> serde_json::Value {
    match &f.result {
        Err(e) => {
            json!({"family": f.name, "parent": f.parent, "status": "failed", "error": e.to_string()})
        }
        Ok(fam) => {
            let rs = fam.points.iter().map(|p| p.r);
            let ts = fam.points.iter().map(|p| p.period);
            let mm = |it: &mut dyn Iterator<Item = f64>| {
                it.fold((f64::INFINITY, f64::NEG_INFINITY), |a, v| {
                    (a.0.min(v), a.1.max(v))
                })
            };
            let (r0, r1) = mm(&mut rs.into_iter());
            let (t0, t1) = mm(&mut ts.into_iter());
            let mut classes: Vec<&str> = fam
                .points
                .iter()
                .map(|p| p.multipliers.stability.as_str())
                .collect();
            classes.sort_unstable();
            classes.dedup();
            json!({
                "family": f.name,
                "parent": f.parent,
                "depth": f.depth,
                "not_switched": f.not_switched.iter().map(|(i, w)| json!({
                    "event": i,
                    "why": not_switched_str(w),
                })).collect::<Vec<_>>(),
                "status": f.status().as_str(),
                "limit": f.limit(),
                "points": fam.points.len(),
                "l_dot_p_over_p_sqrt_e": fam.c,
                "r_range": [r0, r1],
                "period_range_at_e1": [t0, t1],
                "stability": classes,
                "stop": f.end(),
                "events": fam.events.iter().map(|e| json!({
                    "kind": e.kind.as_str(),
                    "r": e.point.r,
                    "period": e.point.period,
                    "pair_sum": e.point.multipliers.pair_sum,
                    "planar_mode": e.met,
                    "planar_amplitude": e.point.planar.amplitude,
                })).collect::<Vec<_>>(),
            })
        }
    }
}

/// `orbits.parquet`: one row per point of every family, a failure row (status `failed`,
/// the error with its residual in `detail`) for a family that could not start.
pub fn orbits_table(body: &Body, families: &[DiagramFamily]) -> Table {
    let mut fam_col = Vec::new();
    let mut point = Vec::new();
    let mut status = Vec::new();
    let mut detail: Vec<Option<String>> = Vec::new();
    let mut xs = Vec::new();
    let mut f64s: [Vec<f64>; 10] = Default::default();
    let mut stab = Vec::new();
    let (mut parent, mut depth) = (Vec::new(), Vec::new());
    for f in families {
        let rows = f.result.as_ref().map_or(1, |fam| fam.points.len());
        parent.extend(std::iter::repeat_n(f.parent.clone(), rows));
        depth.extend(std::iter::repeat_n(f.depth as i64, rows));
        match &f.result {
            Err(e) => {
                fam_col.push(f.name.clone());
                point.push(-1);
                status.push("failed".to_string());
                detail.push(Some(e.to_string()));
                xs.push([0.0; 6]);
                for c in f64s.iter_mut() {
                    c.push(f64::NAN);
                }
                stab.push(None);
            }
            Ok(fam) => {
                for (k, p) in fam.points.iter().enumerate() {
                    fam_col.push(f.name.clone());
                    point.push(k as i64);
                    status.push("ok".to_string());
                    detail.push(None);
                    xs.push(p.x0);
                    let m = &p.multipliers;
                    for (c, v) in f64s.iter_mut().zip([
                        p.r,
                        p.period,
                        m.pair_sum,
                        m.pair[0][0],
                        m.pair[0][1],
                        m.mu,
                        m.trivial_distance,
                        p.residual,
                        p.closure,
                        p.planar.amplitude,
                    ]) {
                        c.push(v);
                    }
                    stab.push(Some(m.stability.as_str()));
                }
            }
        }
    }
    let opt =
        |v: &Vec<f64>| Column::OptF64(v.iter().map(|x| x.is_finite().then_some(*x)).collect());
    let mut t = Table::default();
    t.push(
        "family",
        "",
        Column::categories(fam_col.iter().map(|s| Some(s.as_str())), false),
    );
    t.push("point", "index (−1: failed)", Column::I64(point));
    t.push(
        "status",
        "",
        Column::categories(status.iter().map(|s| Some(s.as_str())), false),
    );
    t.push("detail", "", Column::OptStr(detail));
    t.push("r", "P·P/E", opt(&f64s[0]));
    t.push("period", "time at E = 1", opt(&f64s[1]));
    push_state_columns(&mut t, body, &xs);
    for (k, (name, unit)) in [
        ("pair_sum", "ℓ + 1/ℓ"),
        ("multiplier_re", ""),
        ("multiplier_im", ""),
        ("mu", "ln|ℓ| per period"),
        ("trivial_distance", "max |λ − 1| of the four trivial"),
        ("residual", "scaled Newton residual"),
        ("closure", "max segment mismatch / max|x0|"),
        ("planar_amplitude", "|(p_j, l_i, l_k)| / max|x0|"),
    ]
    .into_iter()
    .enumerate()
    {
        t.push(name, unit, opt(&f64s[k + 2]));
    }
    t.push("stability", "", Column::categories(stab.into_iter(), true));
    t.push(
        "parent",
        "the family it was switched from",
        Column::categories(parent.iter().map(|p| p.as_deref()), true),
    );
    t.push("depth", "generation (0: planar)", Column::I64(depth));
    t
}

/// The families switched at event `ei` of `f`: the first one's name and how many (two
/// directions at a branch point of a switched family: `NAME` and `NAME:2`).
fn children<'a>(
    families: &'a [DiagramFamily],
    f: &DiagramFamily,
    ei: usize,
) -> (Option<&'a str>, i64) {
    let mut kids = families
        .iter()
        .filter(|g| g.parent.as_deref() == Some(f.name.as_str()) && g.switched_at == Some(ei));
    let first = kids.next().map(|g| g.name.as_str());
    (first, first.map_or(0, |_| 1 + kids.count() as i64))
}

/// `orbit-events.parquet`: one row per located event, and one `stop` row per family with
/// why it stopped (`failed` with the error for a family that could not start).
pub fn events_table(body: &Body, families: &[DiagramFamily]) -> Table {
    let (mut fam_col, mut kind, mut met, mut detail) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut r, mut period, mut pair, mut amp, mut after) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut xs = Vec::new();
    let (mut parent, mut depth, mut child, mut kids, mut skipped) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for f in families {
        // the events, then the stop row (one row for a family that failed)
        let rows = f.result.as_ref().map_or(1, |fam| fam.events.len() + 1);
        parent.extend(std::iter::repeat_n(f.parent.clone(), rows));
        depth.extend(std::iter::repeat_n(f.depth as i64, rows));
        if let Ok(fam) = &f.result {
            for (ei, e) in fam.events.iter().enumerate() {
                let (c, n) = children(families, f, ei);
                child.push(c.map(str::to_string));
                kids.push((e.kind != EventKind::Fold).then_some(n));
                skipped.push(
                    f.not_switched
                        .iter()
                        .find(|(i, _)| *i == ei)
                        .map(|(_, w)| not_switched_str(w)),
                );
            }
        }
        child.push(None);
        kids.push(None);
        skipped.push(None);
        match &f.result {
            Err(e) => {
                fam_col.push(f.name.clone());
                kind.push("failed");
                met.push(None);
                detail.push(Some(e.to_string()));
                for c in [&mut r, &mut period, &mut pair, &mut amp] {
                    c.push(None);
                }
                after.push(None);
                xs.push([0.0; 6]);
            }
            Ok(fam) => {
                for e in &fam.events {
                    fam_col.push(f.name.clone());
                    kind.push(e.kind.as_str());
                    met.push(e.met.clone());
                    detail.push(None);
                    r.push(Some(e.point.r));
                    period.push(Some(e.point.period));
                    pair.push(Some(e.point.multipliers.pair_sum));
                    amp.push(Some(e.point.planar.amplitude));
                    after.push(Some(e.after as i64));
                    xs.push(e.point.x0);
                }
                let last = fam.points.last();
                fam_col.push(f.name.clone());
                kind.push("stop");
                met.push(match &fam.stop {
                    StopReason::MetPlanarMode(m) => Some(m.clone()),
                    _ => None,
                });
                detail.push(f.end());
                r.push(last.map(|p| p.r));
                period.push(last.map(|p| p.period));
                pair.push(last.map(|p| p.multipliers.pair_sum));
                amp.push(last.map(|p| p.planar.amplitude));
                after.push(Some(fam.points.len() as i64 - 1));
                xs.push(last.map_or([0.0; 6], |p| p.x0));
            }
        }
    }
    let mut t = Table::default();
    t.push(
        "family",
        "",
        Column::categories(fam_col.iter().map(|s| Some(s.as_str())), false),
    );
    t.push(
        "kind",
        "",
        Column::categories(kind.into_iter().map(Some), false),
    );
    t.push("planar_mode", "mode met", Column::OptStr(met));
    t.push("r", "P·P/E", Column::OptF64(r));
    t.push("period", "time at E = 1", Column::OptF64(period));
    t.push("pair_sum", "ℓ + 1/ℓ", Column::OptF64(pair));
    t.push("planar_amplitude", "", Column::OptF64(amp));
    t.push("after_point", "index", Column::OptI64(after));
    push_state_columns(&mut t, body, &xs);
    t.push("detail", "", Column::OptStr(detail));
    t.push(
        "parent",
        "the family's parent",
        Column::categories(parent.iter().map(|p| p.as_deref()), true),
    );
    t.push(
        "depth",
        "the family's generation (0: planar)",
        Column::I64(depth),
    );
    t.push(
        "child",
        "the family switched to here",
        Column::OptStr(child),
    );
    t.push(
        "children",
        "families switched to here",
        Column::OptI64(kids),
    );
    t.push(
        "not_switched",
        "reached:F, depth or budget",
        Column::OptStr(skipped),
    );
    t
}

/// Arguments of `kirchhoff orbits`.
#[derive(clap::Args, Debug)]
pub struct OrbitsArgs {
    /// The spec (TOML) whose body is used, and whose zone map (as `kirchhoff zones`
    /// computes it) numbers the zones; default: the paper's diagram (sweeps/zones.toml).
    pub spec: Option<PathBuf>,
    /// Output folder (overrides `[output] dir`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Shooting segments per period of the planar families.
    #[arg(long, default_value_t = 4, allow_hyphen_values = true, value_parser = crate::args::count::<usize>)]
    pub segments: usize,
    /// Points per family at most (≥ 2).
    #[arg(long = "max-points", default_value_t = 400, allow_hyphen_values = true, value_parser = crate::args::count::<usize>)]
    pub max_points: usize,
    /// The fraction of each existence range left out at each end, 0 < edge < 0.5.
    #[arg(long, default_value_t = 0.02, allow_hyphen_values = true)]
    pub edge: f64,
    /// Generations of switched families (≥ 1): 1 switches at the planar modes' branch
    /// points and period doublings only, 2 also at those of the families found, and so
    /// on. Default: until no new family (within --max-families).
    #[arg(long, allow_hyphen_values = true, value_parser = crate::args::count::<usize>)]
    pub depth: Option<usize>,
    /// Families at most, the planar modes included (≥ 1): a bound on the work of the
    /// tree. Events left by it are listed (`not_switched = budget`) and warned about.
    #[arg(long = "max-families", default_value_t = 64, allow_hyphen_values = true, value_parser = crate::args::count::<usize>)]
    pub max_families: usize,
    /// Skip the figures (orbit-branches.svg, orbit-zone*.svg; the report is still written).
    #[arg(long)]
    pub no_plot: bool,
}

/// Runs `kirchhoff orbits`.
pub fn orbits_cmd(a: OrbitsArgs) -> Result<()> {
    let spec = match &a.spec {
        Some(p) => SpecFile::read(p)?,
        None => paper::zones_spec(),
    };
    crate::commands::sweep::refuse_atlas(&spec, "orbits")?;
    let plan = Plan::from_spec(&spec, a.out.clone())?;
    if plan.bodies.len() != 1 {
        return Err(usage(format!(
            "SPEC: the body grid has {} bodies; orbits takes one",
            plan.bodies.len()
        )));
    }
    let body = plan.bodies[0].body.clone();
    if !body.is_diagonal() {
        return Err(usage(
            "SPEC: orbits needs a body with diagonal M, I and S = 0 (planar modes)",
        ));
    }
    let rule = check_zone_plan(&spec, &plan)?;
    let opts = DiagramOptions {
        continuation: ContinuationOptions {
            max_points: a.max_points,
            ..ContinuationOptions::default()
        },
        segments: a.segments,
        edge: a.edge,
        depth: a.depth.unwrap_or(usize::MAX),
        max_families: a.max_families,
        ..DiagramOptions::default()
    };
    check_segments(a.segments)?;
    if !(a.edge > 0.0 && a.edge < 0.5) {
        return Err(usage(format!(
            "--edge: {} (allowed 0 < edge < 0.5)",
            Num(a.edge)
        )));
    }
    opts.continuation.validate().map_err(opts_error)?;
    let out_arg = if a.out.is_some() {
        "--out"
    } else {
        "the spec's output.dir"
    };
    let mut outputs = OutputPlan::new("orbits");
    let h_o = outputs.file_in(&plan.out_dir, "orbits.parquet", out_arg)?;
    let h_e = outputs.file_in(&plan.out_dir, "orbit-events.parquet", out_arg)?;
    let h_report = outputs.file_in(&plan.out_dir, REPORT_FILE, out_arg)?;
    let h_fig = if a.no_plot {
        None
    } else {
        let views = VIEWS
            .iter()
            .map(|v| outputs.file_in(&plan.out_dir, v.file, out_arg))
            .collect::<Result<Vec<_>, _>>()?;
        Some((
            outputs.file_in(&plan.out_dir, "orbit-branches.svg", out_arg)?,
            views,
        ))
    };
    let map = zone_map(&plan, rule)?;
    let families = orbit_diagram(&body, &opts).map_err(opts_error)?;
    warn_limits(&families);
    let report = json!({
        "families": families.iter().map(family_json).collect::<Vec<_>>(),
    });
    let set = crate::args::open_outputs(outputs)?;
    let mut meta = metadata(&body, &set, &report);
    meta.extend(
        plan_metadata(&spec, &plan)
            .into_iter()
            .filter(|(k, _)| k == "spec" || k == "name"),
    );
    let events = events_table(&body, &families);
    set.write_table(h_o, &orbits_table(&body, &families), &meta)?;
    set.write_table(h_e, &events, &meta)?;
    let (mut views, mut branch, mut view_svgs) = (Vec::new(), None, Vec::new());
    if let Some((h, hv)) = h_fig {
        let fig = crate::orbits_plot::BranchFigure::new(&families, &body).with_zones(&map);
        crate::plot::render(&set, h, BRANCH_SIZE, &fig)?;
        branch = Some(Svg::render(BRANCH_SIZE, &fig)?);
        for (spec_v, h) in VIEWS.iter().zip(hv) {
            let v = crate::orbit_views::compute(&body, &families, &map, *spec_v)?;
            crate::plot::render(&set, h, VIEW_SIZE, &v)?;
            view_svgs.push(Svg::render(VIEW_SIZE, &v)?);
            views.push(v);
        }
    }
    let html = orbits_report(
        &families,
        &body,
        &spec,
        &meta,
        &events,
        &views,
        branch,
        view_svgs,
        plan.out_dir.join("report.html").is_file(),
    );
    set.write_file(h_report, html.to_html().as_bytes())?;
    crate::args::commit_outputs(set)?;
    for v in &views {
        match &v.orbit {
            Some(o) => println!(
                "{}: {} at r = {:.10} (period {:.6}, {}), closure {:.1e}",
                v.spec.file,
                o.family,
                o.point.r,
                o.point.period,
                o.point.multipliers.stability.as_str(),
                o.closure
            ),
            None => println!("{}: no bridge family through r = {}", v.spec.file, v.spec.r),
        }
    }
    for f in &families {
        match &f.result {
            Ok(fam) => println!(
                "{:<36} {:>4} points  r {:>9.6} … {:<9.6}  {}",
                f.name,
                fam.points.len(),
                fam.points.first().map_or(f64::NAN, |p| p.r),
                fam.points.last().map_or(f64::NAN, |p| p.r),
                f.end().unwrap_or_default()
            ),
            Err(e) => println!("{:<36} failed: {e}", f.name),
        }
    }
    println!("wrote {}", plan.out_dir.join("orbits.parquet").display());
    Ok(())
}
