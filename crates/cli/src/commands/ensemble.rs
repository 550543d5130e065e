//! `kirchhoff ensemble SPEC.toml`: families of initial conditions on the constraint
//! manifold, integrated in parallel, to one Parquet table with a `trajectory` column and
//! each member's largest Lyapunov exponent, plus an overlay of the members in `L` space
//! like the paper's Zone figures. The spec and the engine are
//! [`kirchhoff_sweep::ensemble`].

use crate::plot::render;
use crate::progress::Bar;
use crate::usage;
use anyhow::Result;
use kirchhoff_sweep::ensemble::{
    EnsembleSpec, MemberResult, Planned, ensemble_metadata, parse_spec, plan, run_members,
    shard_run_info,
};
use kirchhoff_sweep::evaluate::{check_threads, with_threads};
use kirchhoff_sweep::output::OutputPlan;
use kirchhoff_sweep::provenance::base_metadata;
use kirchhoff_sweep::schema::{ensemble_table, ensemble_table_from};
use kirchhoff_sweep::shard::{RunInfo, check_shard_count, parse_shards};
use std::path::PathBuf;

/// Arguments of `kirchhoff ensemble`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The ensemble spec (TOML).
    pub spec: PathBuf,
    /// Output folder (created if missing): NAME.parquet and NAME.png.
    #[arg(long, default_value = ".")]
    pub out: PathBuf,
    /// Worker threads.
    #[command(flatten)]
    pub threads: crate::args::ThreadsArg,
    /// Figure format of the overlay plot: png, svg, pdf (vector, fonts embedded), or none (not with --shards:
    /// `kirchhoff merge` draws the overlay).
    #[arg(long = "plot-format", default_value = "png", conflicts_with = "shards")]
    pub plot_format: String,
    /// Split the members into this many shards (a sharded run: `--out` becomes the run
    /// folder; see `kirchhoff status` and `kirchhoff merge`, which draws the overlay).
    #[arg(long, requires = "shard", allow_hyphen_values = true, value_parser = crate::args::count::<usize>)]
    pub shards: Option<usize>,
    /// The shard(s) to compute: an index (0-based), a range A-B or a list like 0,3-5.
    #[arg(long, requires = "shards", allow_hyphen_values = true)]
    pub shard: Option<String>,
}

/// Runs `kirchhoff ensemble`.
pub fn run(args: Args) -> Result<()> {
    crate::signals::graceful();
    let text = kirchhoff_sweep::spec::read_spec(&args.spec)?;
    let spec = parse_spec(&args.spec, &text)?;
    spec.validate(&args.spec, &text)?;
    let format = match args.plot_format.as_str() {
        "png" | "svg" | "pdf" => Some(args.plot_format.clone()),
        "none" => None,
        f => {
            return Err(usage(format!(
                "--plot-format: expected png, svg, pdf or none, got '{f}'"
            )));
        }
    };
    let body = spec.body(&args.spec, &text)?;
    let name = spec.output_name(&args.spec, &text)?;
    let planned = plan(&args.spec, &text, &spec, &body)?;
    check_threads(args.threads.threads)?;
    if args.out.exists() && !args.out.is_dir() {
        return Err(usage(format!(
            "--out: '{}' is not a folder",
            args.out.display()
        )));
    }
    let mut outputs = OutputPlan::new("ensemble");
    let h_table = outputs.file_in(&args.out, &format!("{name}.parquet"), "--out")?;
    let plot_name = format.map(|f| format!("{name}.{f}"));
    let h_plot = match &plot_name {
        Some(n) => Some(outputs.file_in(&args.out, n, "--out")?),
        None => None,
    };
    if let (Some(k), Some(sel)) = (args.shards, &args.shard) {
        let info = shard_run_info(&text, &spec, &body, &planned, &name, k);
        return run_shards(&args, &text, &spec, &body, &planned, info, sel);
    }
    let table_path = args.out.join(format!("{name}.parquet"));
    let plot_path = plot_name.map(|n| args.out.join(n));
    let set = crate::args::open_outputs(outputs)?;
    let start = std::time::Instant::now();
    let results: Vec<MemberResult> = with_threads(args.threads.threads, || {
        run_members(&body, &spec, &planned, &Bar::new())
    })?;
    crate::signals::check()?;
    let secs = start.elapsed().as_secs_f64();
    let table = ensemble_table(&body, &results);
    let mut meta = base_metadata();
    meta.push(set.metadata());
    meta.extend(ensemble_metadata(&args.spec, &text, &spec, &body, &results));
    set.write_table(h_table, &table, &meta)?;
    if let Some(h) = h_plot {
        let failed = results.iter().filter(|r| r.error.is_some()).count();
        let members = results
            .iter()
            .filter_map(|r| {
                r.samples.as_ref().map(|(_, x)| {
                    (
                        r.label.clone(),
                        x.iter().map(|x| [x[3], x[4], x[5]]).collect(),
                    )
                })
            })
            .collect();
        let fig = crate::shared::ensemble_outputs::figure(
            &name,
            results.len() - failed,
            spec.t_end,
            members,
        );
        render(&set, h, (1400, 1400), &fig)?;
    }
    crate::args::commit_outputs(set)?;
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
        println!("wrote {}", pp.display());
    }
    Ok(())
}

/// `--shards K --shard SEL`: the selected shards' members into the run folder `--out`.
fn run_shards(
    args: &Args,
    text: &str,
    spec: &EnsembleSpec,
    body: &kirchhoff_dynamics::Body,
    planned: &[Planned],
    info: RunInfo,
    sel: &str,
) -> Result<()> {
    check_shard_count(info.shards)?;
    let selected = parse_shards(sel, info.shards)?;
    crate::shared::shards::run_shards(&args.out, &info, &selected, |_, range, out| {
        let first = range.start;
        let results: Vec<MemberResult> = with_threads(args.threads.threads, || {
            run_members(body, spec, &planned[range], &Bar::new())
        })?;
        crate::signals::check()?;
        let mut meta = base_metadata();
        meta.extend(out.meta.iter().cloned());
        meta.extend(ensemble_metadata(&args.spec, text, spec, body, &results));
        let table = ensemble_table_from(body, &results, first);
        out.set.write_table(out.parts[0], &table, &meta)?;
        let failed = results.iter().filter(|r| r.error.is_some()).count();
        if failed > 0 {
            eprintln!("warning: {failed} member(s) failed (see the status and error columns)");
        }
        Ok(())
    })
}
