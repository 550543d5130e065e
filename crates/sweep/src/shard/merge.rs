//! The merge of a complete run: each table's parts concatenated in shard order (the
//! single-machine table: shards are contiguous ranges of work items in index order), and
//! the shards' side files read back for the caller.

use super::verify::{RunStatus, ShardState, manifest_dir, parquet_metadata, shard_dir, status};
use super::{PART_FILE, SHARD_KEYS};
use crate::error::{Result, SweepError};
use std::path::Path;

/// Writes the single-machine table `table` of the complete, verified run `st` to `path`:
/// the shards' parts in shard order, with the provenance of the first part that has rows
/// (or of shard 0's), the keys in [`SHARD_KEYS`] dropped and `meta` added (an entry of
/// `meta` whose key is already there replaces its value in place). Returns the rows
/// written.
pub fn merge_table(
    run: &Path,
    st: &RunStatus,
    table: &str,
    path: &Path,
    meta: &[(String, String)],
    progress: &dyn crate::Progress,
) -> Result<usize> {
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let part = |i: usize| shard_dir(run, table, i).join(PART_FILE);
    let key = super::verify::part_key;
    let rows_of = |i: usize| match &st.shards[i] {
        ShardState::Done(m) => m.files.get(&key(table, i)).and_then(|f| f.rows),
        _ => None,
    };
    let total: usize = (0..st.info.shards).filter_map(rows_of).sum();
    // an empty part (a shard without any row of this table) may have the columns of an
    // empty table: the schema is the first non-empty part's
    let first = (0..st.info.shards)
        .find(|&i| rows_of(i).unwrap_or(0) > 0)
        .unwrap_or(0);
    let open = |i: usize| {
        let p = part(i);
        let f = crate::output::open_for_reading(&p)
            .map_err(|e| SweepError::io(format!("cannot open '{}'", p.display()), e))?;
        Ok::<_, SweepError>(ParquetRecordBatchReaderBuilder::try_new(f)?)
    };
    let mut kv: Vec<(String, String)> = parquet_metadata(&part(first))?
        .into_iter()
        .filter(|(k, _)| !SHARD_KEYS.contains(&k.as_str()))
        .collect();
    for (k, v) in meta {
        match kv.iter_mut().find(|e| &e.0 == k) {
            Some(e) => e.1 = v.clone(),
            None => kv.push((k.clone(), v.clone())),
        }
    }
    kv.push((
        "merged_from".into(),
        format!("{} shards, spec hash {}", st.info.shards, st.info.spec_hash),
    ));
    let schema = open(first)?.schema().clone();
    let mut sink = crate::table::ParquetSink::create_arrow(path, schema, &kv)?;
    progress.begin(total as u64, "merge");
    for i in 0..st.info.shards {
        crate::progress::check(progress)?;
        if rows_of(i).unwrap_or(0) == 0 {
            continue;
        }
        for batch in open(i)?.with_batch_size(65_536).build()? {
            let batch = batch?;
            progress.advance(batch.num_rows() as u64);
            sink.write_arrow(&batch)?;
        }
    }
    progress.end();
    let n = sink.finish()?;
    if n != total {
        return Err(SweepError::Internal(format!(
            "merged {n} rows of '{table}', the manifests say {total}"
        )));
    }
    Ok(n)
}

/// The side file `name` of every shard of a complete run, in shard order (their
/// checksums were verified by [`status`]).
pub fn read_side_files(run: &Path, st: &RunStatus, name: &str) -> Result<Vec<String>> {
    (0..st.info.shards)
        .map(|i| {
            let p = manifest_dir(run, &st.info, i).join(name);
            crate::output::read_text(&p)
                .map_err(|e| SweepError::io(format!("cannot read '{}'", p.display()), e))
        })
        .collect()
}

/// Writes the single-machine stability table of a complete, verified sweep run to
/// `path` (see [`merge_table`]): the same rows in the same order with the same values as
/// an unsharded run. Refuses an incomplete or inconsistent run, listing what is not done.
pub fn merge_sweep(
    run: &Path,
    arg: &str,
    path: &Path,
    meta: &[(String, String)],
    progress: &dyn crate::Progress,
) -> Result<usize> {
    let st = status(run, arg)?;
    st.check_complete(run, arg)?;
    let rows: usize = st.manifests().iter().map(|m| m.rows).sum();
    if rows != st.info.points {
        return Err(SweepError::Internal(format!(
            "the shards of '{}' hold {rows} rows for {} points",
            run.display(),
            st.info.points
        )));
    }
    merge_table(run, &st, super::TABLE, path, meta, progress)
}
