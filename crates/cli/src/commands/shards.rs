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
        "{}: {} shards of spec {}: {} done ({rows} of {} rows), {} missing, {} inconsistent",
        args.run.display(),
        k,
        &st.info.spec_hash[..12],
        done.len(),
        st.info.points,
        missing.len(),
        bad.len()
    );
    let todo = st.not_done();
    if todo.is_empty() {
        println!(
            "complete: `kirchhoff merge {}` writes the table",
            args.run.display()
        );
        Ok(())
    } else {
        println!("to resubmit: --array={}", array_syntax(&todo));
        Err(anyhow::anyhow!("{} of {k} shards are not done", todo.len()))
    }
}

/// Runs `kirchhoff merge`.
pub fn merge_run(args: MergeArgs) -> Result<()> {
    crate::signals::graceful();
    let out = args.out.clone().unwrap_or_else(|| args.run.join("merged"));
    // refuse an incomplete run before creating anything
    let st = status(&args.run, "RUN")?;
    st.check_complete(&args.run, "RUN")?;
    // not inside the shards' dataset, where it would be read as one more shard
    if let (Ok(o), Ok(d)) = (
        std::fs::canonicalize(out.parent().unwrap_or(&out)),
        std::fs::canonicalize(args.run.join(kirchhoff_sweep::shard::TABLE)),
    ) && o.starts_with(&d)
    {
        return Err(crate::usage(format!(
            "--out: '{}' is inside the shards' dataset '{}': choose a folder outside it",
            out.display(),
            d.display()
        )));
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
