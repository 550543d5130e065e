//! `kirchhoff integrate`: the full Kirchhoff equations from an initial condition to a
//! Parquet time series with the invariants.

use crate::provenance::base_metadata;
use crate::table::{Column, Table, check_writable, write_parquet};
use crate::usage;
use crate::util::{BodyArgs, body_json, parse_vec3, positive};
use anyhow::Result;
use kirchhoff_dynamics::ode::{Dop853, OdeOptions, integrate_sampled};
use kirchhoff_dynamics::{Body, State};
use std::path::PathBuf;

/// Arguments of `kirchhoff integrate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Initial linear momentum Pa,Pb,Pc.
    #[arg(long, allow_hyphen_values = true)]
    pub p: String,
    /// Initial angular momentum La,Lb,Lc.
    #[arg(long, allow_hyphen_values = true)]
    pub l: String,
    /// End time (> 0).
    #[arg(long = "t-end", allow_hyphen_values = true)]
    pub t_end: f64,
    /// Relative (and absolute) tolerance, 1e-14 ≤ rtol ≤ 1e-3.
    #[arg(long, default_value_t = 1e-10, allow_hyphen_values = true)]
    pub rtol: f64,
    /// Number of equally spaced output samples including t = 0 and t_end (≥ 2).
    #[arg(long, default_value_t = 1001, allow_hyphen_values = true)]
    pub samples: usize,
    /// Output Parquet file.
    #[arg(long)]
    pub out: PathBuf,
    /// The ellipsoid (defaults: the paper's body).
    #[command(flatten)]
    pub body: BodyArgs,
}

/// Checks a tolerance argument.
pub fn check_rtol(arg: &str, rtol: f64) -> Result<f64> {
    if rtol.is_finite() && (1e-14..=1e-3).contains(&rtol) {
        Ok(rtol)
    } else {
        Err(usage(format!(
            "{arg}: must be between 1e-14 and 1e-3, got {rtol}"
        )))
    }
}

/// A sampled trajectory of the full system.
pub struct Sampled {
    /// Sample times.
    pub t: Vec<f64>,
    /// States at the sample times.
    pub x: Vec<State>,
    /// Accepted steps.
    pub steps: u64,
}

/// Integrates the full equations and samples `samples` equally spaced times.
pub fn sample_trajectory(
    body: &Body,
    x0: State,
    t_end: f64,
    rtol: f64,
    samples: usize,
) -> Result<Sampled> {
    let solver = Dop853::new(OdeOptions {
        rtol,
        atol: rtol,
        ..OdeOptions::default()
    })?;
    let times: Vec<f64> = (0..samples)
        .map(|n| t_end * n as f64 / (samples - 1) as f64)
        .collect();
    let sys = |_t: f64, y: &State, dy: &mut State| *dy = body.rhs(y);
    let (x, stats) = integrate_sampled(&solver, &sys, 0.0, x0, &times)?;
    Ok(Sampled {
        t: times,
        x,
        steps: stats.accepted,
    })
}

/// The standard time-series table: t, momenta, invariants.
pub fn trajectory_table(body: &Body, s: &Sampled) -> Table {
    let mut t = Table::default();
    t.push("t", "time", Column::F64(s.t.clone()));
    push_state_columns(&mut t, body, &s.x);
    t
}

/// Appends the columns `p_a … l_c` and the invariants `energy, p_dot_p, l_dot_p` of the
/// states `xs`.
pub fn push_state_columns(t: &mut Table, body: &Body, xs: &[State]) {
    for (n, name) in ["p_a", "p_b", "p_c", "l_a", "l_b", "l_c"]
        .iter()
        .enumerate()
    {
        let unit = if n < 3 {
            "momentum"
        } else {
            "angular momentum"
        };
        t.push(name, unit, Column::F64(xs.iter().map(|x| x[n]).collect()));
    }
    let inv: Vec<_> = xs.iter().map(|x| body.invariants(x)).collect();
    t.push(
        "energy",
        "energy",
        Column::F64(inv.iter().map(|i| i.energy).collect()),
    );
    t.push(
        "p_dot_p",
        "momentum^2",
        Column::F64(inv.iter().map(|i| i.p_dot_p).collect()),
    );
    t.push(
        "l_dot_p",
        "momentum * angular momentum",
        Column::F64(inv.iter().map(|i| i.l_dot_p).collect()),
    );
}

/// Largest relative drift of `E`, `P·P`, `L·P` over the samples (`L·P` relative to
/// `max(|L·P|, |P||L|)` at `t = 0`).
pub fn max_drift(body: &Body, xs: &[State]) -> [f64; 3] {
    let i0 = body.invariants(&xs[0]);
    let x0 = &xs[0];
    let pn = (x0[0] * x0[0] + x0[1] * x0[1] + x0[2] * x0[2]).sqrt();
    let ln = (x0[3] * x0[3] + x0[4] * x0[4] + x0[5] * x0[5]).sqrt();
    let mut d = [0.0f64; 3];
    for x in xs {
        let dr = i0.drift(&body.invariants(x), pn * ln);
        for n in 0..3 {
            d[n] = d[n].max(dr[n]);
        }
    }
    d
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

/// Runs `kirchhoff integrate`.
pub fn run(args: Args) -> Result<()> {
    let body = args.body.body()?;
    let x0 = initial_condition(&args.p, &args.l)?;
    let t_end = positive("--t-end", args.t_end)?;
    let rtol = check_rtol("--rtol", args.rtol)?;
    if args.samples < 2 || args.samples > 100_000_000 {
        return Err(usage(format!(
            "--samples: must be between 2 and 100000000, got {}",
            args.samples
        )));
    }
    check_writable(&args.out, "--out")?;
    let s = sample_trajectory(&body, x0, t_end, rtol, args.samples)?;
    let table = trajectory_table(&body, &s);
    let drift = max_drift(&body, &s.x);
    let mut meta = base_metadata();
    meta.push(("body".into(), body_json(&body).to_string()));
    meta.push(("rtol".into(), rtol.to_string()));
    meta.push(("atol".into(), rtol.to_string()));
    meta.push(("initial_state".into(), format!("{x0:?}")));
    meta.push(("steps".into(), s.steps.to_string()));
    write_parquet(&args.out, &table, &meta)?;
    println!(
        "wrote {} samples to {} ({} steps)",
        s.t.len(),
        args.out.display(),
        s.steps
    );
    println!(
        "max relative drift: energy {:.3e}, p_dot_p {:.3e}, l_dot_p {:.3e}",
        drift[0], drift[1], drift[2]
    );
    Ok(())
}
