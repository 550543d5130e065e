//! `kirchhoff sweep SPEC`: Floquet stability over the spec's grid, one Parquet table.

use crate::progress::Bar;
use anyhow::Result;
use kirchhoff_sweep::evaluate::check_threads;
use kirchhoff_sweep::output::OutputPlan;
use kirchhoff_sweep::pipeline::{run_sweep, run_sweep_range};
use kirchhoff_sweep::plan::Plan;
use kirchhoff_sweep::provenance::plan_metadata;
use kirchhoff_sweep::shard::{
    PART_FILE, RunInfo, SHARD_MANIFEST, ShardManifest, ShardState, canonical, check_shard_count,
    parse_shards, partition, sha256_file, shard_dir, slurm_ids, spec_hash, verify_shard,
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
    #[arg(long, requires = "shard")]
    pub shards: Option<usize>,
    /// The shard(s) to compute: an index (0-based), a range A-B or a list like 0,3-5.
    #[arg(long, requires = "shards")]
    pub shard: Option<String>,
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
    let run = &plan.out_dir;
    let info = RunInfo {
        version: 1,
        command: "sweep".into(),
        shards: k,
        points: plan.point_count(),
        spec_hash: spec_hash(plan),
        canonical: canonical(plan),
        spec: spec.text.clone(),
    };
    if run.exists() && !run.is_dir() {
        return Err(crate::usage(format!(
            "--out: '{}' is a file, not a folder",
            run.display()
        )));
    }
    // the run description first: a different spec is refused before any work
    kirchhoff_sweep::shard::claim_run(run, &info)?;
    let ranges = partition(plan, k);
    for &i in &selected {
        if let ShardState::Done(m) = verify_shard(run, i, &info.spec_hash) {
            println!(
                "shard {i} of {k}: already done ({} rows, checksum verified): nothing to do",
                m.rows
            );
            continue;
        }
        let started = std::time::Instant::now();
        let dir = shard_dir(run, i);
        let mut outputs = OutputPlan::new("sweep").without_manifest();
        let h = outputs.file_in(&dir, PART_FILE, "--out")?;
        let hm = outputs.file_in(&dir, SHARD_MANIFEST, "--out")?;
        let set = crate::args::open_outputs(outputs)?;
        let range = ranges[i].clone();
        let mut meta = plan_metadata(spec, plan);
        meta.push(set.metadata());
        meta.push(("shard".into(), i.to_string()));
        meta.push(("shards".into(), k.to_string()));
        meta.push((
            "shard_points".into(),
            format!("{}..{}", range.start, range.end),
        ));
        let n = run_sweep_range(
            plan,
            range.clone(),
            set.staged(h),
            &meta,
            args.threads.threads,
            &Bar::new(),
        )
        .map_err(|e| set.write_error(h, e))?;
        let manifest = ShardManifest {
            version: 1,
            spec_hash: info.spec_hash.clone(),
            shard: i,
            shards: k,
            start: range.start,
            end: range.end,
            rows: n,
            sha256: sha256_file(set.staged(h)).map_err(|e| {
                kirchhoff_sweep::SweepError::io(format!("cannot read '{}'", dir.display()), e)
            })?,
            seconds: started.elapsed().as_secs_f64(),
            finished: kirchhoff_sweep::provenance::now_rfc3339(),
            host: kirchhoff_sweep::provenance::hostname(),
            slurm: slurm_ids(),
        };
        set.write_file(hm, serde_json::to_string_pretty(&manifest)?.as_bytes())?;
        crate::args::commit_outputs(set)?;
        println!(
            "shard {i} of {k}: wrote {n} rows (points {}..{}) to {} in {:.2} s",
            range.start,
            range.end,
            dir.display(),
            started.elapsed().as_secs_f64()
        );
    }
    Ok(())
}
