//! `kirchhoff sweep SPEC`: Floquet stability over the spec's grid, one Parquet table.

use crate::plan::Plan;
use crate::provenance::base_metadata;
use crate::run::{evaluate_all, rows_table, with_threads};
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

/// Rows per Parquet batch: memory stays flat as the grid grows.
pub const BATCH: usize = 65_536;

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
    let spec = SpecFile::read(&args.spec)?;
    let plan = Plan::from_spec(&spec, args.out.clone())?;
    prepare_out_dir(&plan.out_dir)?;
    let plan_ref = &plan;
    let total: usize = plan
        .bodies
        .iter()
        .flat_map(|b| b.modes.iter().map(move |&m| plan_ref.ratios(b, m).len()))
        .sum();
    let meta = plan_metadata(&spec, &plan);
    let path = plan.out_dir.join("stability.parquet");
    let n = with_threads(args.threads, || -> Result<usize> {
        let mut sink: Option<ParquetSink> = None;
        let bar_total = total;
        let mut done = 0;
        for chunk in plan.point_chunks(BATCH) {
            let rows = evaluate_all(&plan, &chunk, plan.rtol, "sweep");
            done += rows.len();
            let t = rows_table(&rows);
            match &mut sink {
                None => {
                    let mut s = ParquetSink::create(&path, &t, &meta)?;
                    s.write(&t)?;
                    sink = Some(s);
                }
                Some(s) => s.write(&t)?,
            }
            if bar_total > BATCH {
                eprintln!("{done}/{bar_total} points");
            }
        }
        match sink {
            Some(s) => s.finish(),
            None => Ok(0),
        }
    })??;
    println!("wrote {n} rows to {}", path.display());
    Ok(())
}
