//! `kirchhoff integrate`: the full Kirchhoff equations from an initial condition to a
//! Parquet time series with the invariants.

use crate::args::{BodyArgs, positive};
use crate::shared::ic::{check_rtol, check_state, initial_condition};
use anyhow::Result;
use kirchhoff_sweep::provenance::base_metadata;
use kirchhoff_sweep::provenance::body_json;
use kirchhoff_sweep::schema::trajectory_table;
use kirchhoff_sweep::trajectory::{max_drift, sample_trajectory};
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
    #[arg(long, default_value_t = 1001, allow_hyphen_values = true, value_parser = crate::args::count::<usize>)]
    pub samples: usize,
    /// Output Parquet file.
    #[arg(long)]
    pub out: PathBuf,
    /// The ellipsoid (defaults: the paper's body).
    #[command(flatten)]
    pub body: BodyArgs,
}

/// Runs `kirchhoff integrate`.
pub fn run(args: Args) -> Result<()> {
    let body = args.body.body()?;
    let x0 = initial_condition(&args.p, &args.l)?;
    check_state(&body, &x0)?;
    let t_end = positive("--t-end", args.t_end)?;
    let rtol = check_rtol("--rtol", args.rtol)?;
    crate::shared::ic::check_samples(args.samples, kirchhoff_sweep::limits::SAMPLE_BYTES)?;
    let outputs = crate::args::check_outputs("integrate", &args.out, None)?;
    let set = crate::args::open_outputs(outputs.plan)?;
    let s = sample_trajectory(&body, x0, t_end, rtol, args.samples)?;
    let table = trajectory_table(&body, &s);
    let drift = max_drift(&body, &s.x);
    let mut meta = base_metadata();
    meta.push(set.metadata());
    meta.push(("body".into(), body_json(&body).to_string()));
    meta.push(("rtol".into(), rtol.to_string()));
    meta.push(("atol".into(), rtol.to_string()));
    meta.push(("initial_state".into(), format!("{x0:?}")));
    meta.push(("steps".into(), s.steps.to_string()));
    set.write_table(outputs.table, &table, &meta)?;
    crate::args::commit_outputs(set)?;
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
