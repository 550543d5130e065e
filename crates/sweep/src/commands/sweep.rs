//! `kirchhoff sweep SPEC`: Floquet stability over the spec's grid, one Parquet table.

use crate::plan::Plan;
use crate::provenance::base_metadata;
use crate::run::{evaluate_with_bar, progress, rows_table, with_threads};
use crate::spec::SpecFile;
use crate::table::{ParquetSink, check_writable};
use anyhow::Result;
use std::path::PathBuf;

/// Arguments of `kirchhoff sweep`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The sweep spec (TOML).
    pub spec: PathBuf,
    /// Output folder (overrides `[output] dir`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}

/// Points per batch: memory stays flat as the grid grows, and batch n is written while
/// batch n + 1 is computed.
pub const BATCH: usize = 8_192;

/// Provenance of a plan's tables.
pub fn plan_metadata(spec: &SpecFile, plan: &Plan) -> Vec<(String, String)> {
    let mut meta = base_metadata();
    meta.push(("spec_path".into(), spec.path.display().to_string()));
    meta.push(("spec".into(), spec.text.clone()));
    meta.push(("name".into(), plan.name.clone()));
    let bodies: Vec<_> = plan
        .bodies
        .iter()
        .map(|b| crate::util::body_json(&b.body))
        .collect();
    meta.push((
        "bodies".into(),
        serde_json::Value::Array(bodies).to_string(),
    ));
    meta.push(("energy".into(), plan.energy.to_string()));
    meta.push(("rtol".into(), plan.rtol.to_string()));
    meta.push(("boundary_rtol".into(), plan.boundary_rtol.to_string()));
    meta.push(("boundary_r_tol".into(), plan.boundary_r_tol.to_string()));
    meta
}

/// Creates the output folder (if missing) and checks it can be written.
pub fn prepare_out_dir(dir: &std::path::Path) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(crate::usage(format!(
            "--out: '{}' is a file, not a folder",
            dir.display()
        )));
    }
    if !dir.exists() {
        std::fs::create_dir_all(dir).map_err(|e| {
            crate::usage(format!(
                "--out: cannot create folder '{}': {e}",
                dir.display()
            ))
        })?;
    }
    check_writable(&dir.join("stability.parquet"), "--out")
}

/// Runs `kirchhoff sweep`.
pub fn run(args: Args) -> Result<()> {
    crate::run::check_threads(args.threads)?;
    let spec = SpecFile::read(&args.spec)?;
    let plan = Plan::from_spec(&spec, args.out.clone())?;
    let plan_ref = &plan;
    let total: usize = plan
        .bodies
        .iter()
        .flat_map(|b| b.modes.iter().map(move |&m| plan_ref.ratios(b, m).len()))
        .sum();
    if total == 0 {
        return Err(spec.error_at(
            None,
            "modes",
            "no points: none of the modes exists for the body (an empty existence range)",
        ));
    }
    prepare_out_dir(&plan.out_dir)?;
    let meta = plan_metadata(&spec, &plan);
    let path = plan.out_dir.join("stability.parquet");
    // Compute batch n + 1 while a writer thread tabulates, encodes and writes batch n.
    let n = with_threads(args.threads, || -> Result<usize> {
        let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<crate::run::Row>>(1);
        std::thread::scope(|scope| {
            let writer = scope.spawn(|| -> Result<usize> {
                let mut sink: Option<ParquetSink> = None;
                for rows in rx {
                    let t = rows_table(&rows);
                    match &mut sink {
                        None => {
                            // this thread runs beside the workers: encode here, not in their pool
                            let mut s = ParquetSink::create_with(&path, &t, &meta, false)?;
                            s.write(&t)?;
                            sink = Some(s);
                        }
                        Some(s) => s.write(&t)?,
                    }
                }
                match sink {
                    Some(s) => s.finish(),
                    None => Ok(0),
                }
            });
            let bar = progress(total, "sweep");
            for chunk in plan.point_chunks(BATCH) {
                let rows = evaluate_with_bar(&plan, &chunk, plan.rtol, &bar);
                if tx.send(rows).is_err() {
                    break; // the writer failed: its error is reported below
                }
            }
            bar.finish_and_clear();
            drop(tx);
            writer.join().expect("writer thread")
        })
    })??;
    println!("wrote {n} rows to {}", path.display());
    Ok(())
}
