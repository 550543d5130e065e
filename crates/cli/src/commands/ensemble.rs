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
use kirchhoff_sweep::ensemble::{MemberResult, ensemble_metadata, parse_spec, plan, run_members};
use kirchhoff_sweep::evaluate::{check_threads, with_threads};
use kirchhoff_sweep::output::OutputPlan;
use kirchhoff_sweep::provenance::base_metadata;
use kirchhoff_sweep::schema::ensemble_table;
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
    /// Figure format of the overlay plot: png, svg, or none.
    #[arg(long = "plot-format", default_value = "png")]
    pub plot_format: String,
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
        let fig = EnsembleFigure {
            title: format!(
                "{name}: {} trajectories in L space, t ≤ {}",
                results.len() - failed,
                spec.t_end
            ),
            members: results
                .iter()
                .filter_map(|r| {
                    r.samples.as_ref().map(|(_, x)| {
                        (
                            r.label.clone(),
                            x.iter().map(|x| [x[3], x[4], x[5]]).collect(),
                        )
                    })
                })
                .collect(),
        };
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
