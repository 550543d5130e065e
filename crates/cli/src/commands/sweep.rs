//! `kirchhoff sweep SPEC`: Floquet stability over the spec's grid, one Parquet table.

use crate::progress::Bar;
use crate::shared::spec::{refuse_atlas, refuse_zones};
use anyhow::Result;
use kirchhoff_sweep::evaluate::check_threads;
use kirchhoff_sweep::output::OutputPlan;
use kirchhoff_sweep::pipeline::{run_sweep, run_sweep_range};
use kirchhoff_sweep::plan::Plan;
use kirchhoff_sweep::provenance::plan_metadata;
use kirchhoff_sweep::shard::{
    RunInfo, canonical, check_shard_count, parse_shards, partition, spec_hash,
};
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
    /// Split the points into this many shards (a sharded run: the output folder becomes
    /// the run folder; see `kirchhoff status` and `kirchhoff merge`).
    #[arg(long, requires = "shard", allow_hyphen_values = true, value_parser = crate::args::count::<usize>)]
    pub shards: Option<usize>,
    /// The shard(s) to compute: an index (0-based), a range A-B or a list like 0,3-5.
    #[arg(long, requires = "shards", allow_hyphen_values = true)]
    pub shard: Option<String>,
}

/// Runs `kirchhoff sweep`.
pub fn run(args: Args) -> Result<()> {
    crate::signals::graceful();
    check_threads(args.threads.threads)?;
    let spec = SpecFile::read(&args.spec)?;
    refuse_atlas(&spec, "sweep")?;
    refuse_zones(&spec)?;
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
    if let (Some(k), Some(sel)) = (args.shards, &args.shard) {
        return run_shards(&args, &spec, &plan, k, sel);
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

/// `--shards K --shard SEL`: computes the selected shards into the run folder, skipping
/// those already done (their manifests verify).
fn run_shards(args: &Args, spec: &SpecFile, plan: &Plan, k: usize, sel: &str) -> Result<()> {
    check_shard_count(k)?;
    let selected = parse_shards(sel, k)?;
    let info = RunInfo {
        version: 2,
        command: "sweep".into(),
        shards: k,
        points: plan.point_count(),
        spec_hash: spec_hash(plan),
        canonical: canonical(plan),
        spec: spec.text.clone(),
        cuts: {
            let r = partition(plan, k);
            let mut c: Vec<usize> = r.iter().map(|r| r.start).collect();
            c.push(plan.point_count());
            c
        },
        tables: vec![kirchhoff_sweep::shard::TABLE.into()],
        side_files: vec![],
    };
    crate::shared::shards::run_shards(&plan.out_dir, &info, &selected, |_, range, out| {
        let mut meta = plan_metadata(spec, plan);
        meta.extend(out.meta.iter().cloned());
        let h = out.parts[0];
        run_sweep_range(
            plan,
            range,
            out.set.staged(h),
            &meta,
            args.threads.threads,
            &Bar::new(),
        )
        .map_err(|e| out.set.write_error(h, e))?;
        Ok(())
    })
}
