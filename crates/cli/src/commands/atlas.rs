//! `kirchhoff atlas SPEC`: the zone diagram of every body of a grid over shape and
//! density and of 1-parameter families through a base body, as tables and figures
//! (what `make atlas` runs).

use crate::progress::Bar;
use anyhow::Result;
use kirchhoff_sweep::atlas::{AtlasPaths, AtlasPlan, run_atlas_range};
use kirchhoff_sweep::evaluate::{check_threads, with_threads};
use kirchhoff_sweep::output::OutputPlan;
use kirchhoff_sweep::provenance::plan_metadata;
use kirchhoff_sweep::spec::SpecFile;
use std::path::PathBuf;

/// Arguments of `kirchhoff atlas`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The atlas spec (TOML with an `[atlas]` table; see sweeps/atlas.toml).
    pub spec: PathBuf,
    /// Output folder (overrides `[output] dir`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads.
    #[command(flatten)]
    pub threads: crate::args::ThreadsArg,
    /// Skip the figures.
    #[arg(long)]
    pub no_plot: bool,
}

/// The atlas's tables, in the order they are declared.
pub const TABLES: [&str; 3] = [
    "atlas-bodies.parquet",
    "atlas-zones.parquet",
    "atlas-boundaries.parquet",
];

/// Runs `kirchhoff atlas`.
pub fn run(args: Args) -> Result<()> {
    crate::signals::graceful();
    check_threads(args.threads.threads)?;
    let spec = SpecFile::read(&args.spec)?;
    let plan = AtlasPlan::from_spec(&spec, args.out.clone())?;
    let dir = plan.template.out_dir.clone();
    let out_arg = if args.out.is_some() {
        "--out"
    } else {
        "the spec's output.dir"
    };
    let mut outputs = OutputPlan::new("atlas");
    let h: Vec<usize> = TABLES
        .iter()
        .map(|t| outputs.file_in(&dir, t, out_arg))
        .collect::<Result<_, _>>()?;
    let set = crate::args::open_outputs(outputs)?;
    let mut meta = plan_metadata(&spec, &plan.template);
    meta.push(plan.rule.metadata());
    meta.push(("atlas_bodies".into(), plan.len().to_string()));
    meta.push(set.metadata());
    let started = std::time::Instant::now();
    let paths = AtlasPaths {
        bodies: set.staged(h[0]),
        zones: set.staged(h[1]),
        boundaries: set.staged(h[2]),
    };
    let summary = with_threads(args.threads.threads, || {
        run_atlas_range(&plan, 0..plan.len(), paths, &meta, &Bar::new())
    })?
    .map_err(|e| set.write_error(h[0], e))?;
    for w in &summary.warnings {
        eprintln!("warning: {w}");
    }
    crate::args::commit_outputs(set)?;
    let secs = started.elapsed().as_secs_f64();
    println!(
        "{} bodies ({} failed) in {:.2} s ({:.1} ms per body): {} structure classes, {} zone \
         rows, {} boundary rows; written to {}",
        summary.bodies.len(),
        summary.failed,
        secs,
        1e3 * secs / summary.bodies.len().max(1) as f64,
        summary.classes.len(),
        summary.zone_rows,
        summary.boundary_rows,
        dir.display()
    );
    let _ = args.no_plot;
    Ok(())
}
