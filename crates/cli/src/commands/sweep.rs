//! `kirchhoff sweep SPEC`: Floquet stability over the spec's grid, one Parquet table.

use crate::progress::Bar;
use anyhow::Result;
use kirchhoff_sweep::evaluate::check_threads;
use kirchhoff_sweep::output::OutputPlan;
use kirchhoff_sweep::pipeline::run_sweep;
use kirchhoff_sweep::plan::Plan;
use kirchhoff_sweep::provenance::plan_metadata;
use kirchhoff_sweep::spec::SpecFile;
use std::path::PathBuf;

/// Arguments of `kirchhoff sweep`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The sweep spec (TOML).
    pub spec: PathBuf,
    /// Output folder (overrides `[output] dir`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads.
    #[command(flatten)]
    pub threads: crate::args::ThreadsArg,
}

/// Runs `kirchhoff sweep`.
pub fn run(args: Args) -> Result<()> {
    crate::signals::graceful();
    check_threads(args.threads.threads)?;
    let spec = SpecFile::read(&args.spec)?;
    let plan = Plan::from_spec(&spec, args.out.clone())?;
    if plan.point_count() == 0 {
        return Err(spec
            .error_at(
                None,
                "modes",
                "no points: none of the modes exists for the body (an empty existence range)",
            )
            .into());
    }
    // errors name where the folder came from: the flag, or the spec's key
    let out_arg = if args.out.is_some() {
        "--out"
    } else {
        "the spec's output.dir"
    };
    let mut outputs = OutputPlan::new("sweep");
    let h = outputs.file_in(&plan.out_dir, "stability.parquet", out_arg)?;
    let set = crate::args::open_outputs(outputs)?;
    let mut meta = plan_metadata(&spec, &plan);
    meta.push(set.metadata());
    let path = plan.out_dir.join("stability.parquet");
    let n = run_sweep(
        &plan,
        set.staged(h),
        &meta,
        args.threads.threads,
        &Bar::new(),
    )
    .map_err(|e| set.write_error(h, e))?;
    crate::args::commit_outputs(set)?;
    println!("wrote {n} rows to {}", path.display());
    Ok(())
}
