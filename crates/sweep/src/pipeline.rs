//! The sweep pipeline: a plan's points evaluated batch by batch on the thread pool while
//! a writer thread tabulates, encodes and writes the previous batch, so that memory stays
//! flat however large the grid and the table is written as it is computed.

use crate::error::{Result, SweepError};
use crate::evaluate::{Row, evaluate_in_phase, with_threads};
use crate::plan::Plan;
use crate::progress::Progress;
use crate::schema::rows_table;
use crate::table::ParquetSink;
use std::path::Path;

/// Points per batch: memory stays flat as the grid grows, and batch n is written while
/// batch n + 1 is computed.
pub const BATCH: usize = 8_192;

/// Evaluates every point of `plan` on a pool of `threads` threads (0 = all cores) and
/// writes the stability table to `path` (temporary file, renamed when complete) with
/// the key-value metadata `meta`; progress is one phase `sweep`. Returns the number of
/// rows written.
pub fn run_sweep(
    plan: &Plan,
    path: &Path,
    meta: &[(String, String)],
    threads: usize,
    progress: &dyn Progress,
) -> Result<usize> {
    run_sweep_range(plan, 0..plan.point_count(), path, meta, threads, progress)
}

/// As [`run_sweep`], for the points whose indices are in `range` (a shard: see
/// [`crate::shard`]); the rows are exactly those of the unsharded table's `range`.
pub fn run_sweep_range(
    plan: &Plan,
    range: std::ops::Range<usize>,
    path: &Path,
    meta: &[(String, String)],
    threads: usize,
    progress: &dyn Progress,
) -> Result<usize> {
    let total = range.len();
    with_threads(threads, || -> Result<usize> {
        let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<Row>>(1);
        std::thread::scope(|scope| {
            let writer = scope.spawn(|| -> Result<usize> {
                let mut sink: Option<ParquetSink> = None;
                for rows in rx {
                    let t = rows_table(&rows);
                    match &mut sink {
                        None => {
                            // this thread runs beside the workers: encode here, not in their pool
                            let mut s = ParquetSink::create_with(path, &t, meta, false)?;
                            s.write(&t)?;
                            sink = Some(s);
                        }
                        Some(s) => s.write(&t)?,
                    }
                }
                match sink {
                    Some(s) => s.finish(),
                    // no rows (an empty shard): the table with its columns and no rows
                    None => ParquetSink::create_with(path, &rows_table(&[]), meta, false)?.finish(),
                }
            });
            progress.begin(total as u64, "sweep");
            let mut interrupted = false;
            for chunk in plan.point_chunks(BATCH) {
                let (first, last) = match (chunk.first(), chunk.last()) {
                    (Some(a), Some(b)) => (a.index, b.index),
                    _ => continue,
                };
                if last < range.start {
                    continue;
                }
                if first >= range.end {
                    break;
                }
                let chunk: Vec<_> = chunk
                    .into_iter()
                    .filter(|p| range.contains(&p.index))
                    .collect();
                let rows = evaluate_in_phase(plan, &chunk, plan.rtol, progress);
                // (a batch cut short is not sent: its rows are unevaluated)
                if progress.cancelled() {
                    interrupted = true;
                    break;
                }
                if tx.send(rows).is_err() {
                    break; // the writer failed: its error is reported below
                }
            }
            progress.end();
            drop(tx);
            let written = writer
                .join()
                .map_err(|_| SweepError::Internal("the Parquet writer thread panicked".into()))?;
            if interrupted {
                // the partial table is only in the caller's staging folder or a temporary
                // file; it is not returned as a result
                return Err(SweepError::Interrupted);
            }
            written
        })
    })?
}
