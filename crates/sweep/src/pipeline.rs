//! The sweep pipeline: a plan's points evaluated batch by batch on the thread pool while
//! the same pool tabulates, encodes and writes the previous batch, so that memory stays
//! flat however large the grid, the table is written as it is computed, and every core
//! computes.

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
        // Batch n is tabulated and encoded as work items of the same pool that evaluates
        // batch n + 1 (`rayon::join`): no thread beside the workers competes with them for
        // the cores, and whichever part finishes first helps with the other. At most two
        // batches are alive (the one written, the one computed): memory stays flat.
        let mut sink: Option<ParquetSink> = None;
        let mut written: Option<Vec<Row>> = None;
        progress.begin(total as u64, "sweep");
        let mut interrupted = false;
        let mut result: Result<()> = Ok(());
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
            let previous = written.take();
            let (wrote, rows) = rayon::join(
                || write_rows(&mut sink, previous, path, meta),
                || evaluate_in_phase(plan, &chunk, plan.rtol, progress),
            );
            if let Err(e) = wrote {
                result = Err(e);
                break;
            }
            // (a batch cut short is not written: its rows are unevaluated)
            if progress.cancelled() {
                interrupted = true;
                break;
            }
            written = Some(rows);
        }
        progress.end();
        if interrupted {
            // the partial table is only in the caller's staging folder or a temporary
            // file; it is not returned as a result
            return Err(SweepError::Interrupted);
        }
        result?;
        write_rows(&mut sink, written.take(), path, meta)?;
        match sink {
            Some(s) => s.finish(),
            // no rows (an empty shard): the table with its columns and no rows
            None => ParquetSink::create(path, &rows_table(&[]), meta)?.finish(),
        }
    })?
}

/// Tabulates `rows` (if any) and appends them to the table, starting it on the first
/// batch; the columns are encoded in parallel on the current pool.
fn write_rows(
    sink: &mut Option<ParquetSink>,
    rows: Option<Vec<Row>>,
    path: &Path,
    meta: &[(String, String)],
) -> Result<()> {
    let Some(rows) = rows else {
        return Ok(());
    };
    let t = rows_table(&rows);
    drop(rows);
    match sink {
        None => {
            let mut s = ParquetSink::create(path, &t, meta)?;
            s.write(&t)?;
            *sink = Some(s);
        }
        Some(s) => s.write(&t)?,
    }
    Ok(())
}
