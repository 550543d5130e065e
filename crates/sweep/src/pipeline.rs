//! The sweep pipeline: a plan's points evaluated batch by batch on the thread pool while
//! the same pool tabulates, encodes and writes the previous batch, so that memory stays
//! flat however large the grid, the table is written as it is computed, and every core
//! computes.

use crate::error::Result;
use crate::evaluate::{Row, with_threads};
use crate::plan::{Plan, Point};
use crate::progress::Progress;
use crate::schema::rows_table;
use crate::table::ParquetSink;
use std::path::Path;

pub use crate::evaluate::{BATCH, evaluate_batches};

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
        let mut sink: Option<ParquetSink> = None;
        progress.begin(total as u64, "sweep");
        let (lo, hi) = (range.start, range.end);
        let chunks = plan
            .point_chunks(BATCH)
            .skip_while(move |c| c.last().is_some_and(|p| p.index < lo))
            .take_while(move |c| c.first().is_some_and(|p| p.index < hi))
            .map(move |c| -> Vec<Point> {
                c.into_iter()
                    .filter(|p| (lo..hi).contains(&p.index))
                    .collect()
            });
        let done = evaluate_batches(plan, chunks, progress, |rows| {
            write_rows(&mut sink, rows, path, meta)
        });
        progress.end();
        // (an interrupted table is only in the caller's staging folder or a temporary
        // file; it is not returned as a result)
        done?;
        match sink {
            Some(s) => s.finish(),
            // no rows (an empty shard): the table with its columns and no rows
            None => ParquetSink::create(path, &rows_table(&[]), meta)?.finish(),
        }
    })?
}

/// Tabulates `rows` and appends them to the table, starting it on the first
/// batch; the columns are encoded in parallel on the current pool.
pub fn write_rows(
    sink: &mut Option<ParquetSink>,
    rows: Vec<Row>,
    path: &Path,
    meta: &[(String, String)],
) -> Result<()> {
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
