//! `kirchhoff ensemble SPEC.toml`: families of initial conditions on the constraint
//! manifold, integrated in parallel, to one Parquet table with a `trajectory` column and
//! each member's largest Lyapunov exponent, plus an overlay of the members in `L` space
//! like the paper's Zone figures. The spec and the engine are
//! [`kirchhoff_sweep::ensemble`].

use crate::plot::render;
use crate::plot_trajectory::EnsembleFigure;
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
use kirchhoff_sweep::shard::{RunInfo, RunStatus, check_shard_count, parse_shards};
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
    /// Figure format of the overlay plot: png, svg, or none (not with --shards:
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
        "png" | "svg" => Some(args.plot_format.clone()),
        "none" => None,
        f => {
            return Err(usage(format!(
                "--plot-format: expected png, svg or none, got '{f}'"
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
        let fig = figure(&name, results.len() - failed, spec.t_end, members);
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

/// The overlay of the members in `L` space.
fn figure(
    name: &str,
    ok: usize,
    t_end: f64,
    members: Vec<(String, Vec<[f64; 3]>)>,
) -> EnsembleFigure {
    EnsembleFigure {
        title: format!("{name}: {ok} trajectories in L space, t ≤ {t_end}"),
        members,
    }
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
    crate::commands::shards::run_shards(&args.out, &info, &selected, |_, range, out| {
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

/// `kirchhoff merge RUN` of a complete ensemble run: `NAME.parquet` (the shards' parts
/// in order, the provenance's `members` list joined) and the overlay `NAME.png`, as an
/// unsharded run writes them.
pub fn merge(run: &std::path::Path, st: &RunStatus, out: &std::path::Path) -> Result<()> {
    use kirchhoff_sweep::shard::{PART_FILE, merge_table, parquet_metadata, shard_dir};
    let name = st.info.tables[0].clone();
    let mut outputs = OutputPlan::new("merge");
    let h_table = outputs.file_in(out, &format!("{name}.parquet"), "--out")?;
    let h_plot = outputs.file_in(out, &format!("{name}.png"), "--out")?;
    let set = crate::args::open_outputs(outputs)?;
    // the members of every shard, in order (each part's provenance lists its own)
    let mut members = vec![];
    for i in 0..st.info.shards {
        let kv = parquet_metadata(&shard_dir(run, &name, i).join(PART_FILE))?;
        let list = kv.iter().find(|e| e.0 == "members").map(|e| e.1.as_str());
        match list.map(serde_json::from_str::<Vec<serde_json::Value>>) {
            Some(Ok(v)) => members.extend(v),
            _ => {
                return Err(usage(format!(
                    "RUN: shard {i}'s table has no readable list of members"
                )));
            }
        }
    }
    let mut meta: Vec<(String, String)> = base_metadata()
        .into_iter()
        .filter(|(k, _)| k == "created" || k == "command_line")
        .collect();
    meta.push(set.metadata());
    meta.push((
        "members".into(),
        serde_json::Value::Array(members).to_string(),
    ));
    let rows = merge_table(run, st, &name, set.staged(h_table), &meta, &Bar::new())
        .map_err(|e| set.write_error(h_table, e))?;
    let t_end = parse_spec(&run.join(kirchhoff_sweep::shard::RUN_FILE), &st.info.spec)?.t_end;
    let (ok, overlay) = kirchhoff_sweep::ensemble::read_overlay(set.staged(h_table))?;
    render(
        &set,
        h_plot,
        (1400, 1400),
        &figure(&name, ok, t_end, overlay),
    )?;
    crate::args::commit_outputs(set)?;
    println!(
        "merged {} shards: wrote {rows} rows ({} members) to {}",
        st.info.shards,
        st.info.points,
        out.join(format!("{name}.parquet")).display()
    );
    Ok(())
}
