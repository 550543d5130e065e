//! `kirchhoff status RUN` and `kirchhoff merge RUN`: the state of a sharded run (see
//! [`kirchhoff_sweep::shard`]) and its merge into the single-machine table.

use crate::progress::Bar;
use anyhow::Result;
use kirchhoff_sweep::output::OutputPlan;
use kirchhoff_sweep::shard::{ShardState, array_syntax, merge_sweep, status};
use std::path::PathBuf;

/// Arguments of `kirchhoff status`.
#[derive(clap::Args, Debug)]
pub struct StatusArgs {
    /// The run folder (the `--out` of `kirchhoff sweep --shards K --shard I`).
    pub run: PathBuf,
    /// Print only the shards to resubmit, in Slurm's `--array=` syntax (`3,17-19`), and
    /// exit 0; when every shard is done print nothing and exit 1 (for
    /// `todo=$(kirchhoff status RUN --array-only) && sbatch --array=$todo …`).
    #[arg(long = "array-only")]
    pub array_only: bool,
}

/// Arguments of `kirchhoff merge`.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// The run folder.
    pub run: PathBuf,
    /// Where to write `stability.parquet` (default: RUN/merged).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs `kirchhoff status`: one line per shard that is not done, a summary, and the
/// indices to resubmit in Slurm's `--array=` syntax. Exit code 0 when every shard is
/// done, 1 otherwise (so that a job script can test it). With `--array-only`, just the
/// list to resubmit (exit 0), or nothing and exit 1 when the run is complete.
pub fn status_run(args: StatusArgs) -> Result<()> {
    let st = status(&args.run, "RUN")?;
    let k = st.info.shards;
    if args.array_only {
        let todo = st.not_done();
        if todo.is_empty() {
            return Err(anyhow::anyhow!(
                "{}: all {k} shards are done: nothing to resubmit",
                args.run.display()
            ));
        }
        println!("{}", array_syntax(&todo));
        return Ok(());
    }
    for (i, s) in st.shards.iter().enumerate() {
        if let ShardState::Inconsistent(why) = s {
            println!("shard {i}: inconsistent: {why} (it will be recomputed)");
        }
    }
    let done = st.indices(|s| matches!(s, ShardState::Done(_)));
    let missing = st.indices(|s| matches!(s, ShardState::Missing));
    let bad = st.indices(|s| matches!(s, ShardState::Inconsistent(_)));
    let rows: usize = st
        .shards
        .iter()
        .map(|s| match s {
            ShardState::Done(m) => m.rows,
            _ => 0,
        })
        .sum();
    println!(
        "{}: {} {} shards of spec {}: {} done ({rows} rows of {}; {} work items in all), {} \
         missing, {} inconsistent",
        args.run.display(),
        k,
        st.info.command,
        &st.info.spec_hash[..12],
        done.len(),
        st.info.tables[0],
        st.info.points,
        missing.len(),
        bad.len()
    );
    let todo = st.not_done();
    if todo.is_empty() {
        println!(
            "complete: `kirchhoff merge {}` writes the merged outputs into RUN/merged",
            args.run.display()
        );
        Ok(())
    } else {
        println!("to resubmit: --array={}", array_syntax(&todo));
        Err(anyhow::anyhow!("{} of {k} shards are not done", todo.len()))
    }
}

/// Runs `kirchhoff merge`: the tables of the run's command (and, for an atlas, its
/// figures and report) as an unsharded run writes them.
pub fn merge_run(args: MergeArgs) -> Result<()> {
    crate::signals::graceful();
    let out = args.out.clone().unwrap_or_else(|| args.run.join("merged"));
    // refuse an incomplete run before creating anything
    let st = status(&args.run, "RUN")?;
    st.check_complete(&args.run, "RUN")?;
    // not inside the shards' datasets (nor the dataset folder itself), where it would be
    // read as one more partition and break the Hive layout
    for table in &st.info.tables {
        if let (Some(o), Ok(d)) = (resolved(&out), std::fs::canonicalize(args.run.join(table)))
            && o.starts_with(&d)
        {
            return Err(crate::usage(format!(
                "--out: '{}' is inside the shards' dataset '{}': choose a folder outside it",
                out.display(),
                d.display()
            )));
        }
    }
    match st.info.command.as_str() {
        "sweep" => {}
        "atlas" => return crate::shared::atlas_outputs::merge(&args.run, &st, &out, false),
        "ensemble" => return crate::shared::ensemble_outputs::merge(&args.run, &st, &out),
        c => {
            return Err(crate::usage(format!(
                "RUN: '{}' is a run of '{c}', which this kirchhoff cannot merge",
                args.run.display()
            )));
        }
    }
    let mut outputs = OutputPlan::new("merge");
    let h = outputs.file_in(&out, "stability.parquet", "--out")?;
    let set = crate::args::open_outputs(outputs)?;
    let mut meta: Vec<(String, String)> = kirchhoff_sweep::provenance::base_metadata()
        .into_iter()
        .filter(|(k, _)| k == "created" || k == "command_line")
        .collect();
    meta.push(set.metadata());
    let n = merge_sweep(&args.run, "RUN", set.staged(h), &meta, &Bar::new())
        .map_err(|e| set.write_error(h, e))?;
    crate::args::commit_outputs(set)?;
    println!(
        "merged {} shards: wrote {n} rows to {}",
        st.info.shards,
        out.join("stability.parquet").display()
    );
    Ok(())
}

/// `path` with its nearest existing ancestor resolved (symbolic links, `..`), the rest
/// appended as given: where a folder that may not exist yet would be.
fn resolved(path: &std::path::Path) -> Option<PathBuf> {
    let mut rest = vec![];
    let mut cur = path.to_path_buf();
    loop {
        if let Ok(c) = std::fs::canonicalize(&cur) {
            return Some(rest.iter().rev().fold(c, |p: PathBuf, n| p.join(n)));
        }
        rest.push(cur.file_name()?.to_os_string());
        cur = match cur.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
    }
}
