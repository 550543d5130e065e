//! Ensembles (`kirchhoff ensemble SPEC.toml`): families of initial conditions on the constraint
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
//! [body]                       # optional, default the paper's ellipsoid; the
//! a = 1.0                      # [body] table of every spec (one body, no grids)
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
//! grid = { linspace = [0.05, 1.3, 6] }   # or values = [0.01, 0.25], logspace
//!
//! [[member]]                   # directions with unknown magnitude
//! p_dir = "-11.4025,-11.4025,-13.6511"
//! l_dir = "-1,1,0"
//! ```
//! A member with no unknown is used as given. Errors in the spec (syntax, unknown keys,
//! a malformed member) stop before any work with `file:line:column: key …`; a member
//! whose targets cannot be reached becomes a row with `status = "failed"` and the
//! reason in `error`.

use crate::error::{Num, Result, SweepError};
use crate::ic::{Slot, build_problem, parse_slots, parse_vec3};
use crate::limits::{ENSEMBLE_SAMPLE_BYTES, check_rows};
use crate::plan::{body_grid, expand, grid_len};
use crate::progress::Progress;
use crate::provenance::{body_json, jnum};
use crate::spec::{BodySpec, GridSpec, line_col, locate};
use crate::trajectory::{max_drift, sample_trajectory};
use kirchhoff_dynamics::ode::OdeOptions;
use kirchhoff_dynamics::trajectory::{
    IcError, LyapunovOptions, Targets, largest_lyapunov, solve_ic,
};
use kirchhoff_dynamics::{Body, State};
use rayon::prelude::*;
use serde::Deserialize;
use std::path::Path;

/// An error and its sources on one line (`a: b: c`).
fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut src = e.source();
    while let Some(x) = src {
        s.push_str(": ");
        s.push_str(&x.to_string());
        src = x.source();
    }
    s
}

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
    /// A fixed component (`p_a` … `l_c`) set to each value of `grid`.
    pub vary: Option<String>,
    /// The values of `vary`: the grid syntax of every spec (`linspace`, `logspace` or
    /// `values`).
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
    /// The body (one body: the `[body]` table of every spec, without grids).
    pub body: Option<BodySpec>,
    /// Shared targets.
    #[serde(default)]
    pub targets: TargetSpec,
    /// Members.
    #[serde(rename = "member", default)]
    pub members: Vec<toml::Spanned<MemberSpec>>,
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
    crate::schema::STATE_COLUMNS
        .iter()
        .position(|c| c.eq_ignore_ascii_case(name.trim()))
}

/// Expands and solves the members (cheap, sequential); spec errors are usage errors
/// located at the member.
pub fn plan(path: &Path, text: &str, spec: &EnsembleSpec, body: &Body) -> Result<Vec<Planned>> {
    let mut out = Vec::new();
    if spec.members.is_empty() {
        return Err(SweepError::spec(
            path,
            (1, 1),
            Some("member".into()),
            "the spec has no [[member]]",
        ));
    }
    for (n, sm) in spec.members.iter().enumerate() {
        let m = sm.get_ref();
        let at_line = line_col(text, sm.span().start);
        let at = |key: &str, msg: String| {
            SweepError::spec(path, at_line, Some(format!("member[{n}].{key}")), msg)
        };
        let strip = |e: SweepError| {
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
            let d = parse_vec3(key, s).map_err(|e| at(key, strip(e)))?;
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
                return Err(at(
                    &format!("targets.{k}"),
                    format!("{} is not finite", Num(v)),
                ));
            }
        }
        let label = m.label.clone().unwrap_or_else(|| format!("member {n}"));
        // the values of the varied component
        let variants: Vec<(String, Option<(usize, f64)>)> = match (&m.vary, &m.grid) {
            (None, None) => vec![(label.clone(), None)],
            (None, Some(_)) => return Err(at("vary", "grid needs vary = \"COMPONENT\"".into())),
            (Some(c), grid) => {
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
                let Some(g) = grid else {
                    return Err(at(
                        "vary",
                        "needs grid = { linspace = [start, stop, n] } (or logspace, values)".into(),
                    ));
                };
                // the samples of every member are held at once: check before expanding
                let members = out.len() as u64 + grid_len(g);
                check_rows(
                    members.saturating_mul(spec.samples as u64),
                    ENSEMBLE_SAMPLE_BYTES,
                    "samples",
                )
                .map_err(|e| {
                    at(
                        "grid",
                        format!("{members} members of {} samples: {e}", spec.samples),
                    )
                })?;
                let values = expand("member", "grid", g).map_err(|e| at("grid", e.message))?;
                if values.len() > 1_000_000 {
                    return Err(at(
                        "grid",
                        format!("{} values: at most 1000000 members", values.len()),
                    ));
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
    check_rows(
        (out.len() as u64).saturating_mul(spec.samples as u64),
        ENSEMBLE_SAMPLE_BYTES,
        "samples",
    )
    .map_err(|e| {
        locate(
            path,
            text,
            None,
            "samples",
            format!("{} members of {} samples: {e}", out.len(), spec.samples),
        )
    })?;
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

impl MemberResult {
    /// A member skipped because the work was interrupted (never written: see
    /// [`Progress::cancelled`]).
    fn interrupted() -> Self {
        MemberResult {
            label: String::new(),
            x0: None,
            samples: None,
            lyapunov: None,
            drift: None,
            steps: None,
            error: Some("interrupted".into()),
        }
    }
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
            let drift = max_drift(body, &s.x);
            if !drift.iter().all(|d| d.is_finite()) {
                r.error = Some(format!("the invariants' drift {drift:?} is not finite"));
                return r;
            }
            r.drift = Some(drift);
            r.steps = Some(s.steps);
            r.samples = Some((s.t, s.x));
        }
        Err(e) => {
            r.error = Some(error_chain(&e));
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
            Ok(l) if !(l.lambda_max.is_finite() && l.spread_last_half().is_finite()) => {
                r.error = Some(format!(
                    "lyapunov: the exponent {} (spread {}) is not a finite number",
                    l.lambda_max,
                    l.spread_last_half()
                ))
            }
            Ok(l) => r.lyapunov = Some((l.lambda_max, l.spread_last_half())),
            Err(e) => r.error = Some(format!("lyapunov: {e}")),
        }
    }
    r
}

impl EnsembleSpec {
    /// Checks the top-level values (the members are checked by [`plan`]); errors are
    /// located at the key in `text`, the spec's source read from `path`.
    pub fn validate(&self, path: &Path, text: &str) -> Result<()> {
        let bad = |key: &str, msg: String| locate(path, text, None, key, msg);
        if !(self.t_end.is_finite() && self.t_end > 0.0) {
            return Err(bad(
                "t_end",
                format!("must be finite and > 0, got {}", Num(self.t_end)),
            ));
        }
        if !(self.rtol.is_finite() && (1e-14..=1e-3).contains(&self.rtol)) {
            return Err(bad(
                "rtol",
                format!("must be between 1e-14 and 1e-3, got {}", Num(self.rtol)),
            ));
        }
        if !(2..=10_000_000).contains(&self.samples) {
            return Err(bad(
                "samples",
                format!("must be 2 … 10000000, got {}", self.samples),
            ));
        }
        if let Some(t) = self.lyapunov_t_end
            && !(t.is_finite() && t > 0.0)
        {
            return Err(bad(
                "lyapunov_t_end",
                format!("must be finite and > 0, got {}", Num(t)),
            ));
        }
        let lt = self.lyapunov_t_end.unwrap_or(self.t_end);
        if !(self.lyapunov_interval.is_finite()
            && self.lyapunov_interval > 0.0
            && lt / self.lyapunov_interval <= 1e8)
        {
            return Err(bad(
                "lyapunov_interval",
                format!(
                    "must be > 0 with at most 1e8 renormalisations, got {}",
                    Num(self.lyapunov_interval)
                ),
            ));
        }
        Ok(())
    }

    /// The output stem: `name`, or the stem of the spec file `path`; it must be a file
    /// name (not empty, no `/` or `\\`). Errors are located at `name` in `text`.
    pub fn output_name(&self, path: &Path, text: &str) -> Result<String> {
        let name = self.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map_or("ensemble".into(), |s| s.to_string_lossy().into_owned())
        });
        if name.is_empty() || name.contains(['/', '\\']) {
            return Err(locate(
                path,
                text,
                None,
                "name",
                format!("'{name}' is not a file stem"),
            ));
        }
        Ok(name)
    }

    /// The body (default: the paper's); one body, no grids. Errors are located at the
    /// `[body]` key in `text`.
    pub fn body(&self, path: &Path, text: &str) -> Result<Body> {
        let bs = self.body.clone().unwrap_or_default();
        let mut bodies = body_grid(&bs)
            .map_err(|e| locate(path, text, e.table.as_deref(), &e.key, e.message))?;
        if bodies.len() != 1 {
            return Err(locate(
                path,
                text,
                Some("body"),
                bs.first_grid_key(),
                format!("an ensemble has one body, the grid gives {}", bodies.len()),
            ));
        }
        Ok(bodies.remove(0).1)
    }
}

/// Integrates every planned member in parallel (results in input order), each member one
/// unit of the phase `members` reported to `progress`.
pub fn run_members(
    body: &Body,
    spec: &EnsembleSpec,
    planned: &[Planned],
    progress: &dyn Progress,
) -> Vec<MemberResult> {
    progress.begin(planned.len() as u64, "members");
    let r = planned
        .par_iter()
        .map(|m| {
            if progress.cancelled() {
                return MemberResult::interrupted();
            }
            let r = evaluate(body, spec, m);
            progress.advance(1);
            r
        })
        .collect();
    progress.end();
    r
}

/// The provenance of an ensemble table (what follows the tool's and the run's entries):
/// the spec's path and text, the body, the tolerances, `t_end` and every member's
/// label, initial state, exponent and error. The command line's `ensemble` and the
/// Python module's `ensemble()` both write these.
pub fn ensemble_metadata(
    path: &Path,
    text: &str,
    spec: &EnsembleSpec,
    body: &Body,
    results: &[MemberResult],
) -> Vec<(String, String)> {
    let members = results
        .iter()
        .map(|r| {
            serde_json::json!({
                "label": r.label,
                "initial_state": r.x0.map(|x| serde_json::json!({"p": &x[..3], "l": &x[3..]})),
                "lambda_max": r.lyapunov.map(|l| jnum(l.0)),
                "error": r.error,
            })
        })
        .collect();
    vec![
        ("spec_path".into(), path.display().to_string()),
        ("spec".into(), text.to_string()),
        ("body".into(), body_json(body).to_string()),
        ("rtol".into(), format!("{:e}", spec.rtol)),
        ("atol".into(), format!("{:e}", spec.rtol)),
        ("t_end".into(), spec.t_end.to_string()),
        (
            "members".into(),
            serde_json::Value::Array(members).to_string(),
        ),
    ]
}

/// The run description of a sharded ensemble (`kirchhoff ensemble --shards K`, see
/// [`crate::shard`]): one work item per planned member (cost 1, or 0.05 for a member
/// whose targets cannot be reached), one table named `name` (the output stem). The
/// canonical form holds every number a member's row depends on: the integration
/// settings, the body and every planned initial state.
pub fn shard_run_info(
    text: &str,
    spec: &EnsembleSpec,
    body: &Body,
    planned: &[Planned],
    name: &str,
    shards: usize,
) -> crate::shard::RunInfo {
    let canonical = crate::shard::canonical_debug(
        "ensemble",
        &(
            name,
            spec.t_end,
            spec.rtol,
            spec.samples,
            spec.lyapunov,
            spec.lyapunov_t_end,
            spec.lyapunov_interval,
            body,
            planned,
        ),
    );
    let units = || {
        planned
            .iter()
            .enumerate()
            .map(|(i, m)| (i, if m.state.is_ok() { 1.0 } else { 0.05 }))
    };
    crate::shard::RunInfo {
        version: 2,
        command: "ensemble".into(),
        shards,
        points: planned.len(),
        spec_hash: crate::shard::hash_text(&canonical),
        canonical,
        spec: text.to_string(),
        cuts: crate::shard::cut_units(units, planned.len(), shards),
        tables: vec![name.to_string()],
        side_files: vec![],
    }
}

/// Per member: its label and `(l_a, l_b, l_c)` samples.
pub type Overlay = Vec<(String, Vec<[f64; 3]>)>;

/// The members' `L` samples read back from an ensemble table (for the overlay figure of
/// a merged run): the number of members with status `ok` and, for each in order, its
/// label and `(l_a, l_b, l_c)` samples.
#[cfg(feature = "parquet")]
pub fn read_overlay(path: &Path) -> Result<(usize, Overlay)> {
    use arrow_array::cast::AsArray;
    use arrow_array::types::{Float64Type, Int64Type};
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let f = std::fs::File::open(path)
        .map_err(|e| SweepError::io(format!("cannot open '{}'", path.display()), e))?;
    let reader = ParquetRecordBatchReaderBuilder::try_new(f)?
        .with_batch_size(65_536)
        .build()?;
    let mut out: Vec<(i64, String, Vec<[f64; 3]>)> = vec![];
    let mut ok = 0;
    let missing = |c: &str| SweepError::Internal(format!("the ensemble table has no column {c}"));
    for batch in reader {
        let batch = batch?;
        let col = |c: &str| batch.column_by_name(c).ok_or_else(|| missing(c));
        let traj = col("trajectory")?.as_primitive::<Int64Type>().clone();
        let label = col("label")?.as_string::<i32>().clone();
        let status = col("status")?.as_string::<i32>().clone();
        let l: Vec<_> = ["l_a", "l_b", "l_c"]
            .iter()
            .map(|c| col(c).map(|a| a.as_primitive::<Float64Type>().clone()))
            .collect::<Result<_>>()?;
        for r in 0..batch.num_rows() {
            if status.value(r) != "ok" {
                continue;
            }
            let t = traj.value(r);
            if out.last().is_none_or(|m| m.0 != t) {
                ok += 1;
                out.push((t, label.value(r).to_string(), vec![]));
            }
            let x = [l[0].value(r), l[1].value(r), l[2].value(r)];
            out.last_mut().expect("pushed").2.push(x);
        }
    }
    Ok((ok, out.into_iter().map(|m| (m.1, m.2)).collect()))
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
            "t_end = 1\n[targets]\nenergy = 1\n[[member]]\nl = \"?,0,0\"\nvary = \"l_a\"\ngrid = { values = [1] }\n",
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
                "t_end = 1\n[targets]\nenergy = 1\n[[member]]\nl = \"+?,0,0\"\nvary = \"l_c\"\ngrid = { linspace = [0, 1, 3] }\n"
            ),
            "ok 3"
        );
    }
}
