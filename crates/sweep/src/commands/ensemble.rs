//! `kirchhoff ensemble SPEC.toml`: families of initial conditions on the constraint
//! manifold (fixed `P·P`, `E`, `L·P` as in the paper's §5), integrated in parallel
//! (rayon, results in input order so the output does not depend on the thread count),
//! written as one Parquet table with a `trajectory` column and each member's largest
//! Lyapunov exponent, plus an overlay of the members in `L` space like the paper's Zone
//! figures.
//!
//! # Spec
//! ```toml
//! name = "zone7fol"            # output stem (default: the spec file's stem)
//! t_end = 300.0                # length of every trajectory
//! rtol = 1e-10                 # default 1e-10
//! samples = 3001               # samples per trajectory, default 2001
//! lyapunov = true              # default true
//! lyapunov_t_end = 300.0       # default t_end
//! lyapunov_interval = 1.0      # default 1
//!
//! [body]                       # optional, default the paper's ellipsoid
//! a = 1.0
//!
//! [targets]                    # shared targets; a member may override any of them
//! p_dot_p = 446.3902
//! energy = 85.6795
//! l_dot_p = 0.0
//!
//! [[member]]                   # one initial condition; ? / +? / -? mark unknowns
//! label = "dark grey"
//! p = "0,-?,0"
//! l = "+?,0,0.02"
//!
//! [[member]]                   # a family: one member per value of a fixed component
//! label = "P along -a"
//! p = "-?,0,0"
//! l = "0,+?,0"
//! vary = "l_c"
//! grid = { from = 0.05, to = 1.3, count = 6 }   # or values = [0.01, 0.25]
//!
//! [[member]]                   # directions with unknown magnitude
//! p_dir = "-11.4025,-11.4025,-13.6511"
//! l_dir = "-1,1,0"
//! ```
//! A member with no unknown is used as given. Errors in the spec (syntax, unknown keys,
//! a malformed member) stop before any work with `file:line:column: key …`; a member
//! whose targets cannot be reached becomes a row with `status = "failed"` and the
//! reason in `error`.

use crate::commands::ic::{Slot, build_problem, parse_slots};
use crate::commands::integrate::{check_rtol, max_drift, sample_trajectory};
use crate::plot::render;
use crate::plot_trajectory::EnsembleFigure;
use crate::provenance::base_metadata;
use crate::run::{progress, with_threads};
use crate::table::{Column, Table, check_writable, write_parquet};
use crate::usage;
use crate::util::{BodyArgs, body_json, jnum};
use anyhow::Result;
use kirchhoff_dynamics::ode::OdeOptions;
use kirchhoff_dynamics::trajectory::{
    IcError, LyapunovOptions, Targets, largest_lyapunov, solve_ic,
};
use kirchhoff_dynamics::{Body, State};
use rayon::prelude::*;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Target values in a spec.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// `P·P`.
    pub p_dot_p: Option<f64>,
    /// `E`.
    pub energy: Option<f64>,
    /// `L·P`.
    pub l_dot_p: Option<f64>,
}

impl TargetSpec {
    fn merged(&self, over: Option<&TargetSpec>) -> Targets {
        let o = over.copied().unwrap_or_default();
        Targets {
            p_dot_p: o.p_dot_p.or(self.p_dot_p),
            energy: o.energy.or(self.energy),
            l_dot_p: o.l_dot_p.or(self.l_dot_p),
        }
    }
}

/// An evenly spaced grid `from, …, to` with `count` points.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// First value.
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// Number of values (≥ 1; 1 gives `from`).
    pub count: usize,
}

/// The ellipsoid in a spec (missing keys: the paper's values).
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    /// Semiaxis a.
    pub a: Option<f64>,
    /// Semiaxis b.
    pub b: Option<f64>,
    /// Semiaxis c.
    pub c: Option<f64>,
    /// Solid density.
    pub rho_s: Option<f64>,
    /// Fluid density.
    pub rho_f: Option<f64>,
}

/// One `[[member]]` entry.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MemberSpec {
    /// Label (default `member N`).
    pub label: Option<String>,
    /// `P` with `?` markers (default `0,0,0`).
    pub p: Option<String>,
    /// `L` with `?` markers (default `0,0,0`).
    pub l: Option<String>,
    /// `P` direction with unknown magnitude (instead of `p`).
    pub p_dir: Option<String>,
    /// `L` direction with unknown magnitude (instead of `l`).
    pub l_dir: Option<String>,
    /// Target overrides.
    pub targets: Option<TargetSpec>,
    /// A fixed component (`p_a` … `l_c`) set to each of `values` / `grid`.
    pub vary: Option<String>,
    /// Values of `vary`.
    pub values: Option<Vec<f64>>,
    /// Grid of `vary`.
    pub grid: Option<GridSpec>,
}

fn default_rtol() -> f64 {
    1e-10
}
fn default_samples() -> usize {
    2001
}
fn default_true() -> bool {
    true
}
fn default_interval() -> f64 {
    1.0
}

/// An ensemble spec.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnsembleSpec {
    /// Output stem.
    pub name: Option<String>,
    /// Trajectory length.
    pub t_end: f64,
    /// Tolerance.
    #[serde(default = "default_rtol")]
    pub rtol: f64,
    /// Samples per trajectory.
    #[serde(default = "default_samples")]
    pub samples: usize,
    /// Compute each member's largest Lyapunov exponent.
    #[serde(default = "default_true")]
    pub lyapunov: bool,
    /// Run length for the exponent (default `t_end`).
    pub lyapunov_t_end: Option<f64>,
    /// Renormalisation interval.
    #[serde(default = "default_interval")]
    pub lyapunov_interval: f64,
    /// The body.
    pub body: Option<BodySpec>,
    /// Shared targets.
    #[serde(default)]
    pub targets: TargetSpec,
    /// Members.
    #[serde(rename = "member", default)]
    pub members: Vec<toml::Spanned<MemberSpec>>,
}

/// Line and column of the top-level `key = …` (1:1 if absent).
fn locate_key(text: &str, key: &str) -> (usize, usize) {
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let t = line.trim_start();
        if let Some(rest) = t.strip_prefix(key)
            && rest.trim_start().starts_with('=')
        {
            return crate::spec::line_col(text, offset + line.len() - t.len());
        }
        if t.starts_with('[') {
            break;
        }
        offset += line.len();
    }
    (1, 1)
}

/// Parses spec text; errors are one-line usage errors `file:line:col: key …: message`.
pub fn parse_spec(path: &Path, text: &str) -> Result<EnsembleSpec> {
    crate::spec::parse_toml(path, text)
}

/// A planned member: its label and either an initial state or the reason it failed.
#[derive(Clone, Debug)]
pub struct Planned {
    /// Label.
    pub label: String,
    /// The initial state, or why the targets cannot be reached.
    pub state: std::result::Result<State, String>,
}

/// A number with at most 10 significant digits, trailing zeros dropped.
fn short(v: f64) -> String {
    let s = format!("{:.*e}", 9, v);
    s.parse::<f64>().map_or(s, |r| r.to_string())
}

/// Index of `p_a` … `l_c`.
fn component_index(name: &str) -> Option<usize> {
    ["p_a", "p_b", "p_c", "l_a", "l_b", "l_c"]
        .iter()
        .position(|c| c.eq_ignore_ascii_case(name.trim()))
}

/// Expands and solves the members (cheap, sequential); spec errors are usage errors
/// located at the member.
pub fn plan(path: &Path, text: &str, spec: &EnsembleSpec, body: &Body) -> Result<Vec<Planned>> {
    let mut out = Vec::new();
    if spec.members.is_empty() {
        return Err(usage(format!(
            "{}:1:1: key `member`: the spec has no [[member]]",
            path.display()
        )));
    }
    for (n, sm) in spec.members.iter().enumerate() {
        let m = sm.get_ref();
        let (line, col) = crate::spec::line_col(text, sm.span().start);
        let at = |key: &str, msg: String| {
            usage(format!(
                "{}:{line}:{col}: key `member[{n}].{key}`: {msg}",
                path.display()
            ))
        };
        let strip = |e: anyhow::Error| {
            e.to_string()
                .split_once(": ")
                .map_or(e.to_string(), |(_, r)| r.to_string())
        };
        let p = match &m.p {
            Some(s) => parse_slots("p", s).map_err(|e| at("p", strip(e)))?,
            None => [Slot::Fixed(0.0); 3],
        };
        let l = match &m.l {
            Some(s) => parse_slots("l", s).map_err(|e| at("l", strip(e)))?,
            None => [Slot::Fixed(0.0); 3],
        };
        let dir = |key: &str, s: &Option<String>| -> Result<Option<[f64; 3]>> {
            let Some(s) = s else { return Ok(None) };
            let d = crate::util::parse_vec3(key, s).map_err(|e| at(key, strip(e)))?;
            if d.iter().all(|v| *v == 0.0) {
                return Err(at(key, "the direction is zero".into()));
            }
            Ok(Some(d))
        };
        let p_dir = dir("p_dir", &m.p_dir)?;
        let l_dir = dir("l_dir", &m.l_dir)?;
        if p_dir.is_some() && m.p.is_some() {
            return Err(at("p_dir", "give p or p_dir, not both".into()));
        }
        if l_dir.is_some() && m.l.is_some() {
            return Err(at("l_dir", "give l or l_dir, not both".into()));
        }
        let targets = spec.targets.merged(m.targets.as_ref());
        for (k, v) in [
            ("p_dot_p", targets.p_dot_p),
            ("energy", targets.energy),
            ("l_dot_p", targets.l_dot_p),
        ] {
            if let Some(v) = v
                && !v.is_finite()
            {
                return Err(at(&format!("targets.{k}"), format!("{v} is not finite")));
            }
        }
        let label = m.label.clone().unwrap_or_else(|| format!("member {n}"));
        // the values of the varied component
        let variants: Vec<(String, Option<(usize, f64)>)> = match (&m.vary, &m.values, &m.grid) {
            (None, None, None) => vec![(label.clone(), None)],
            (None, _, _) => return Err(at("vary", "values/grid need vary = \"COMPONENT\"".into())),
            (Some(c), vals, grid) => {
                let k = component_index(c)
                    .ok_or_else(|| at("vary", format!("unknown component '{c}' (p_a … l_c)")))?;
                let slot = if k < 3 { p[k] } else { l[k - 3] };
                if matches!(slot, Slot::Unknown(_)) {
                    return Err(at(
                        "vary",
                        format!("{c} is marked unknown; vary a fixed component"),
                    ));
                }
                if (k < 3 && p_dir.is_some()) || (k >= 3 && l_dir.is_some()) {
                    return Err(at(
                        "vary",
                        format!("{c} belongs to a direction with unknown magnitude"),
                    ));
                }
                let values: Vec<f64> = match (vals, grid) {
                    (Some(v), None) => v.clone(),
                    (None, Some(g)) => {
                        if g.count == 0 || g.count > 1_000_000 {
                            return Err(at(
                                "grid.count",
                                format!("must be 1 … 1000000, got {}", g.count),
                            ));
                        }
                        (0..g.count)
                            .map(|i| {
                                if g.count == 1 {
                                    g.from
                                } else {
                                    g.from + (g.to - g.from) * i as f64 / (g.count - 1) as f64
                                }
                            })
                            .collect()
                    }
                    (Some(_), Some(_)) => {
                        return Err(at("grid", "give values or grid, not both".into()));
                    }
                    (None, None) => {
                        return Err(at("vary", "needs values = [...] or grid = {...}".into()));
                    }
                };
                if values.is_empty() {
                    return Err(at("values", "is empty".into()));
                }
                if let Some(v) = values.iter().find(|v| !v.is_finite()) {
                    return Err(at("values", format!("{v} is not finite")));
                }
                values
                    .into_iter()
                    .map(|v| (format!("{label} {c}={}", short(v)), Some((k, v))))
                    .collect()
            }
        };
        for (label, var) in variants {
            let (mut p, mut l) = (p, l);
            if let Some((k, v)) = var {
                if k < 3 {
                    p[k] = Slot::Fixed(v);
                } else {
                    l[k - 3] = Slot::Fixed(v);
                }
            }
            let problem = build_problem(p, l, p_dir, l_dir, targets);
            let state = if problem.unknowns.is_empty() {
                let x = problem.base;
                if x.iter().all(|v| *v == 0.0) {
                    return Err(at(
                        "p",
                        "the initial condition is all zero (a rest state)".into(),
                    ));
                }
                Ok(x)
            } else {
                match solve_ic(body, &problem) {
                    Ok(sols) if sols.len() == 1 => Ok(sols[0].state),
                    Ok(sols) => Err(format!(
                        "{} solutions: mark the sign of the unknowns with +? or -?",
                        sols.len()
                    )),
                    Err(
                        e @ (IcError::NoSolution { .. }
                        | IcError::Inconsistent { .. }
                        | IcError::SignExcluded { .. }),
                    ) => Err(e.to_string()),
                    Err(e) => return Err(at("p", e.to_string())),
                }
            };
            out.push(Planned { label, state });
        }
    }
    Ok(out)
}

/// The result of one member.
#[derive(Clone, Debug)]
pub struct MemberResult {
    /// Label.
    pub label: String,
    /// Initial state if planned.
    pub x0: Option<State>,
    /// Sample times and states.
    pub samples: Option<(Vec<f64>, Vec<State>)>,
    /// Largest Lyapunov exponent and the spread of its estimate over the last half.
    pub lyapunov: Option<(f64, f64)>,
    /// Max relative drift of `E`, `P·P`, `L·P`.
    pub drift: Option<[f64; 3]>,
    /// Accepted steps of the trajectory.
    pub steps: Option<u64>,
    /// Why it failed.
    pub error: Option<String>,
}

/// Evaluates one member (trajectory and exponent).
pub fn evaluate(body: &Body, spec: &EnsembleSpec, m: &Planned) -> MemberResult {
    let mut r = MemberResult {
        label: m.label.clone(),
        x0: m.state.as_ref().ok().copied(),
        samples: None,
        lyapunov: None,
        drift: None,
        steps: None,
        error: None,
    };
    let x0 = match &m.state {
        Ok(x) => *x,
        Err(e) => {
            r.error = Some(e.clone());
            return r;
        }
    };
    match sample_trajectory(body, x0, spec.t_end, spec.rtol, spec.samples) {
        Ok(s) => {
            r.drift = Some(max_drift(body, &s.x));
            r.steps = Some(s.steps);
            r.samples = Some((s.t, s.x));
        }
        Err(e) => {
            r.error = Some(format!("{e:#}"));
            return r;
        }
    }
    if spec.lyapunov {
        let opts = LyapunovOptions {
            t_end: spec.lyapunov_t_end.unwrap_or(spec.t_end),
            interval: spec.lyapunov_interval,
            ode: OdeOptions {
                rtol: spec.rtol,
                atol: spec.rtol,
                ..OdeOptions::default()
            },
        };
        match largest_lyapunov(body, x0, &opts) {
            Ok(l) => r.lyapunov = Some((l.lambda_max, l.spread_last_half())),
            Err(e) => r.error = Some(format!("lyapunov: {e}")),
        }
    }
    r
}

/// The long table: one row per sample of every member (one row for a failed member).
pub fn ensemble_table(body: &Body, results: &[MemberResult]) -> Table {
    let mut traj = Vec::new();
    let mut label = Vec::new();
    let mut status = Vec::new();
    let mut error = Vec::new();
    let mut cols: Vec<Vec<Option<f64>>> = vec![Vec::new(); 7 + 3 + 2 + 3];
    for (n, r) in results.iter().enumerate() {
        let rows: Vec<(Option<f64>, Option<State>)> = match &r.samples {
            Some((t, x)) => t.iter().zip(x).map(|(t, x)| (Some(*t), Some(*x))).collect(),
            None => vec![(None, None)],
        };
        for (t, x) in rows {
            traj.push(n as i64);
            label.push(r.label.clone());
            status.push(if r.error.is_none() { "ok" } else { "failed" }.to_string());
            error.push(r.error.clone());
            cols[0].push(t);
            for k in 0..6 {
                cols[1 + k].push(x.map(|x| x[k]));
            }
            let inv = x.map(|x| body.invariants(&x));
            cols[7].push(inv.map(|i| i.energy));
            cols[8].push(inv.map(|i| i.p_dot_p));
            cols[9].push(inv.map(|i| i.l_dot_p));
            cols[10].push(r.lyapunov.map(|l| l.0));
            cols[11].push(r.lyapunov.map(|l| l.1));
            for k in 0..3 {
                cols[12 + k].push(r.drift.map(|d| d[k]));
            }
        }
    }
    let mut t = Table::default();
    t.push("trajectory", "member index", Column::I64(traj));
    t.push("label", "", Column::Str(label));
    t.push("status", "ok | failed", Column::Str(status));
    t.push("error", "", Column::OptStr(error));
    let names = [
        ("t", "time"),
        ("p_a", "momentum"),
        ("p_b", "momentum"),
        ("p_c", "momentum"),
        ("l_a", "angular momentum"),
        ("l_b", "angular momentum"),
        ("l_c", "angular momentum"),
        ("energy", "energy"),
        ("p_dot_p", "momentum^2"),
        ("l_dot_p", "momentum * angular momentum"),
        (
            "lambda_max",
            "1/time (largest Lyapunov exponent of the member)",
        ),
        (
            "lambda_spread",
            "1/time (max - min of the running estimate, last half)",
        ),
        ("drift_energy", "relative (max over the member)"),
        ("drift_p_dot_p", "relative (max over the member)"),
        ("drift_l_dot_p", "relative to |P||L| (max over the member)"),
    ];
    for ((name, unit), c) in names.iter().zip(cols) {
        t.push(name, unit, Column::OptF64(c));
    }
    t
}

/// Arguments of `kirchhoff ensemble`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The ensemble spec (TOML).
    pub spec: PathBuf,
    /// Output folder (created if missing): NAME.parquet and NAME.png.
    #[arg(long, default_value = ".")]
    pub out: PathBuf,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Figure format of the overlay plot: png, svg, or none.
    #[arg(long = "plot-format", default_value = "png")]
    pub plot_format: String,
}

fn body_of(spec: &EnsembleSpec) -> Result<Body> {
    let d = BodyArgs {
        a: 1.0,
        b: 0.8,
        c: 0.6,
        rho_s: 1.0,
        rho_f: 1.0,
    };
    let b = spec.body.unwrap_or_default();
    BodyArgs {
        a: b.a.unwrap_or(d.a),
        b: b.b.unwrap_or(d.b),
        c: b.c.unwrap_or(d.c),
        rho_s: b.rho_s.unwrap_or(d.rho_s),
        rho_f: b.rho_f.unwrap_or(d.rho_f),
    }
    .body()
}

/// Runs `kirchhoff ensemble`.
pub fn run(args: Args) -> Result<()> {
    let text = std::fs::read_to_string(&args.spec)
        .map_err(|e| usage(format!("SPEC: cannot read '{}': {e}", args.spec.display())))?;
    let spec = parse_spec(&args.spec, &text)?;
    let path = &args.spec;
    let bad = |key: &str, msg: String| {
        let (l, c) = locate_key(&text, key);
        usage(format!("{}:{l}:{c}: key `{key}`: {msg}", path.display()))
    };
    if !(spec.t_end.is_finite() && spec.t_end > 0.0) {
        return Err(bad(
            "t_end",
            format!("must be finite and > 0, got {}", spec.t_end),
        ));
    }
    if check_rtol("rtol", spec.rtol).is_err() {
        return Err(bad(
            "rtol",
            format!("must be between 1e-14 and 1e-3, got {}", spec.rtol),
        ));
    }
    if !(2..=10_000_000).contains(&spec.samples) {
        return Err(bad(
            "samples",
            format!("must be 2 … 10000000, got {}", spec.samples),
        ));
    }
    if let Some(t) = spec.lyapunov_t_end
        && !(t.is_finite() && t > 0.0)
    {
        return Err(bad(
            "lyapunov_t_end",
            format!("must be finite and > 0, got {t}"),
        ));
    }
    let lt = spec.lyapunov_t_end.unwrap_or(spec.t_end);
    if !(spec.lyapunov_interval.is_finite()
        && spec.lyapunov_interval > 0.0
        && lt / spec.lyapunov_interval <= 1e8)
    {
        return Err(bad(
            "lyapunov_interval",
            format!(
                "must be > 0 with at most 1e8 renormalisations, got {}",
                spec.lyapunov_interval
            ),
        ));
    }
    let format = match args.plot_format.as_str() {
        "png" | "svg" => Some(args.plot_format.clone()),
        "none" => None,
        f => {
            return Err(usage(format!(
                "--plot-format: expected png, svg or none, got '{f}'"
            )));
        }
    };
    let body = body_of(&spec).map_err(|e| bad("body", e.to_string()))?;
    let name = spec.name.clone().unwrap_or_else(|| {
        args.spec
            .file_stem()
            .map_or("ensemble".into(), |s| s.to_string_lossy().into_owned())
    });
    if name.is_empty() || name.contains(['/', '\\']) {
        return Err(bad("name", format!("'{name}' is not a file stem")));
    }
    let planned = plan(&args.spec, &text, &spec, &body)?;
    if args.out.exists() && !args.out.is_dir() {
        return Err(usage(format!(
            "--out: '{}' is not a folder",
            args.out.display()
        )));
    }
    if !args.out.exists() {
        std::fs::create_dir_all(&args.out).map_err(|e| {
            usage(format!(
                "--out: cannot create '{}': {e}",
                args.out.display()
            ))
        })?;
    }
    let table_path = args.out.join(format!("{name}.parquet"));
    check_writable(&table_path, "--out")?;
    let plot_path = format.map(|f| args.out.join(format!("{name}.{f}")));
    let start = std::time::Instant::now();
    let results: Vec<MemberResult> = with_threads(args.threads, || {
        use indicatif::ParallelProgressIterator;
        let bar = progress(planned.len(), "members");
        let r: Vec<MemberResult> = planned
            .par_iter()
            .progress_with(bar.clone())
            .map(|m| evaluate(&body, &spec, m))
            .collect();
        bar.finish_and_clear();
        r
    })?;
    let secs = start.elapsed().as_secs_f64();
    let table = ensemble_table(&body, &results);
    let mut meta = base_metadata();
    meta.push(("spec_path".into(), args.spec.display().to_string()));
    meta.push(("spec".into(), text.clone()));
    meta.push(("body".into(), body_json(&body).to_string()));
    meta.push(("rtol".into(), format!("{:e}", spec.rtol)));
    meta.push(("atol".into(), format!("{:e}", spec.rtol)));
    meta.push(("t_end".into(), spec.t_end.to_string()));
    meta.push((
        "members".into(),
        serde_json::Value::Array(
            results
                .iter()
                .map(|r| {
                    serde_json::json!({
                        "label": r.label,
                        "initial_state": r.x0.map(|x| serde_json::json!({"p": &x[..3], "l": &x[3..]})),
                        "lambda_max": r.lyapunov.map(|l| jnum(l.0)),
                        "error": r.error,
                    })
                })
                .collect(),
        )
        .to_string(),
    ));
    write_parquet(&table_path, &table, &meta)?;
    let failed = results.iter().filter(|r| r.error.is_some()).count();
    for (n, r) in results.iter().enumerate() {
        match (&r.error, r.x0) {
            (None, Some(x)) => println!(
                "{n:3} {:<32} P = [{:.6}, {:.6}, {:.6}] L = [{:.6}, {:.6}, {:.6}]  lambda_max = {}  max drift E {:.1e}",
                r.label,
                x[0],
                x[1],
                x[2],
                x[3],
                x[4],
                x[5],
                r.lyapunov.map_or("-".into(), |l| format!("{:.4}", l.0)),
                r.drift.map_or(f64::NAN, |d| d[0]),
            ),
            (Some(e), _) => println!("{n:3} {:<32} failed: {e}", r.label),
            _ => {}
        }
    }
    println!(
        "wrote {} rows ({} members, {failed} failed) to {} in {secs:.2} s",
        table.rows(),
        results.len(),
        table_path.display()
    );
    if failed > 0 {
        eprintln!("warning: {failed} member(s) failed (see the status and error columns)");
    }
    if let Some(pp) = plot_path {
        let fig = EnsembleFigure {
            title: format!(
                "{name}: {} trajectories in L space, t ≤ {}",
                results.len() - failed,
                spec.t_end
            ),
            members: results
                .iter()
                .filter_map(|r| {
                    r.samples.as_ref().map(|(_, x)| {
                        (
                            r.label.clone(),
                            x.iter().map(|x| [x[3], x[4], x[5]]).collect(),
                        )
                    })
                })
                .collect(),
        };
        render(&pp, (1400, 1400), &fig)?;
        println!("wrote {}", pp.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        let spec = match parse_spec(Path::new("s.toml"), text) {
            Ok(s) => s,
            Err(e) => return e.to_string(),
        };
        match plan(Path::new("s.toml"), text, &spec, &Body::paper()) {
            Ok(p) => format!("ok {}", p.len()),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn spec_errors_are_located() {
        let e = err("t_end = 1\nbogus = 2\n[[member]]\np = \"1,0,0\"\n");
        assert!(e.starts_with("s.toml:2:1: key `bogus`"), "{e}");
        let e = err("t_end = 1\n[[member]]\np = \"1,0,0\"\nl = \"0,0\"\n");
        assert!(e.starts_with("s.toml:2:1: key `member[0].l`"), "{e}");
        let e = err(
            "t_end = 1\n[targets]\nenergy = 1\n[[member]]\nl = \"?,0,0\"\nvary = \"l_a\"\nvalues = [1]\n",
        );
        assert!(
            e.contains("member[0].vary") && e.contains("marked unknown"),
            "{e}"
        );
        let e = err("t_end = 1\n[[member]]\np = \"0,0,0\"\n");
        assert!(e.contains("all zero"), "{e}");
        let e = err("t_end = \"x\"\n");
        assert!(e.starts_with("s.toml:1:") && !e.contains('\n'), "{e}");
        assert_eq!(
            err(
                "t_end = 1\n[targets]\nenergy = 1\n[[member]]\nl = \"+?,0,0\"\nvary = \"l_c\"\ngrid = { from = 0, to = 1, count = 3 }\n"
            ),
            "ok 3"
        );
    }
}
