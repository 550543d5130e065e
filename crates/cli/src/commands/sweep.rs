//! `kirchhoff sweep SPEC`: Floquet stability over the spec's grid, one Parquet table.

use crate::progress::Bar;
use anyhow::Result;
use kirchhoff_sweep::evaluate::check_threads;
use kirchhoff_sweep::pipeline::run_sweep;
use kirchhoff_sweep::plan::Plan;
use kirchhoff_sweep::provenance::plan_metadata;
use kirchhoff_sweep::spec::SpecFile;
use kirchhoff_sweep::table::check_writable;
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

/// Creates the output folder (if missing) and checks it can be written.
pub fn prepare_out_dir(dir: &std::path::Path) -> Result<()> {
    crate::args::create_out_dir(dir, "--out")?;
    Ok(check_writable(&dir.join("stability.parquet"), "--out")?)
}

/// Runs `kirchhoff sweep`.
pub fn run(args: Args) -> Result<()> {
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
    prepare_out_dir(&plan.out_dir)?;
    let meta = plan_metadata(&spec, &plan);
    let path = plan.out_dir.join("stability.parquet");
    let n = run_sweep(&plan, &path, &meta, args.threads.threads, &Bar::new())?;
    println!("wrote {n} rows to {}", path.display());
    Ok(())
}
