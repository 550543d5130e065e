//! A shard's manifest, its verification, and the state of a whole run.

use super::{PART_FILE, RunInfo, SHARD_MANIFEST, read_run, sha256_file};
#[cfg(feature = "parquet")]
use crate::error::SweepError;
use crate::error::{Result, usage};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One file of a shard, as its manifest records it.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShardFile {
    /// Rows (Parquet files; `None` for a side file).
    pub rows: Option<usize>,
    /// SHA-256 of the file.
    pub sha256: String,
}

/// A shard's manifest (`_shard.json` in the shard's folder of the run's first table).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShardManifest {
    /// Format version (2).
    pub version: u32,
    /// [`RunInfo::spec_hash`] of the run.
    pub spec_hash: String,
    /// This shard's index.
    pub shard: usize,
    /// The number of shards.
    pub shards: usize,
    /// The first work item (point, body, member).
    pub start: usize,
    /// One past the last work item.
    pub end: usize,
    /// Rows of the run's first table in this shard.
    pub rows: usize,
    /// Every file of the shard, by path relative to the run folder
    /// (`TABLE/shard=NNNN/NAME`).
    pub files: BTreeMap<String, ShardFile>,
    /// Wall time of the evaluation and writing, seconds.
    pub seconds: f64,
    /// When it finished (UTC).
    pub finished: String,
    /// Host.
    pub host: String,
    /// `SLURM_JOB_ID`, `SLURM_ARRAY_JOB_ID`, `SLURM_ARRAY_TASK_ID` when set.
    pub slurm: BTreeMap<String, String>,
}

/// The folder name of shard `i` inside a table's folder.
pub fn shard_folder(i: usize) -> String {
    format!("shard={i:04}")
}

/// The folder of shard `i` of `table`.
pub fn shard_dir(run: &Path, table: &str, i: usize) -> PathBuf {
    run.join(table).join(shard_folder(i))
}

/// The folder that holds shard `i`'s manifest and side files: its folder of the run's
/// first table.
pub fn manifest_dir(run: &Path, info: &RunInfo, i: usize) -> PathBuf {
    shard_dir(run, &info.tables[0], i)
}

/// The path, relative to the run folder, of shard `i`'s part of `table`.
pub fn part_key(table: &str, i: usize) -> String {
    format!("{table}/{}/{PART_FILE}", shard_folder(i))
}

/// The path, relative to the run folder, of shard `i`'s side file `name`.
pub fn side_key(info: &RunInfo, name: &str, i: usize) -> String {
    format!("{}/{}/{name}", info.tables[0], shard_folder(i))
}

/// The state of one shard.
#[derive(Clone, Debug, PartialEq)]
pub enum ShardState {
    /// Its manifest verifies.
    Done(ShardManifest),
    /// Nothing committed.
    Missing,
    /// Something is there that does not verify (the reason).
    Inconsistent(String),
}

/// Checks shard `i` of the run `info`: manifest present, same spec hash, the item range
/// of the run's cuts, a part of every table and every side file, each file's SHA-256 and
/// (Parquet) row count as recorded.
pub fn verify_shard(run: &Path, i: usize, info: &RunInfo) -> ShardState {
    let dir = manifest_dir(run, info, i);
    // the manifest is the shard's seal, renamed after all its other files: without it,
    // parts in place are what a commit killed half-way (or a failed one) left, and the
    // shard is simply not there yet (its rerun replaces them, or the next task into the
    // folder completes the commit)
    let text = match crate::output::read_text(&dir.join(SHARD_MANIFEST)) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return ShardState::Missing,
        Err(e) => {
            return ShardState::Inconsistent(format!(
                "its manifest cannot be read ({})",
                crate::error::os_message(&e)
            ));
        }
    };
    let m: ShardManifest = match serde_json::from_str(&text) {
        Ok(m) => m,
        Err(e) => return ShardState::Inconsistent(format!("unreadable manifest ({e})")),
    };
    if m.spec_hash != info.spec_hash {
        return ShardState::Inconsistent("computed from a different spec".into());
    }
    if m.shard != i {
        return ShardState::Inconsistent(format!("the manifest is shard {}'s", m.shard));
    }
    if m.shards != info.shards || (m.start..m.end) != info.range(i) {
        return ShardState::Inconsistent(format!(
            "items {}..{} of {} shards, the run's shard {i} is {:?} of {}",
            m.start,
            m.end,
            m.shards,
            info.range(i),
            info.shards
        ));
    }
    let wanted = info
        .tables
        .iter()
        .map(|t| part_key(t, i))
        .chain(info.side_files.iter().map(|s| side_key(info, s, i)));
    for key in wanted {
        if !m.files.contains_key(&key) {
            return ShardState::Inconsistent(format!("the manifest lists no '{key}'"));
        }
    }
    for (key, f) in &m.files {
        let path = run.join(key);
        match sha256_file(&path) {
            Ok(s) if s == f.sha256 => {}
            Ok(_) => {
                return ShardState::Inconsistent(format!("the checksum of '{key}' does not match"));
            }
            Err(e) => {
                return ShardState::Inconsistent(format!(
                    "'{key}' cannot be read ({})",
                    crate::error::os_message(&e)
                ));
            }
        }
        #[cfg(feature = "parquet")]
        if let Some(rows) = f.rows {
            match parquet_rows(&path) {
                Ok(n) if n == rows => {}
                Ok(n) => {
                    return ShardState::Inconsistent(format!(
                        "'{key}' has {n} rows, the manifest says {rows}"
                    ));
                }
                Err(e) => return ShardState::Inconsistent(format!("unreadable '{key}' ({e})")),
            }
        }
    }
    // the rows the manifest states for the shard are its first table's, whose count was
    // just checked against the Parquet footer (for every kind of run)
    let first = m
        .files
        .get(&part_key(&info.tables[0], i))
        .and_then(|f| f.rows);
    if first != Some(m.rows) {
        return ShardState::Inconsistent(format!(
            "the manifest says {} rows, its part of '{}' has {}",
            m.rows,
            info.tables[0],
            first.map_or("no row count".to_string(), |n| n.to_string())
        ));
    }
    if info.command == "sweep" && m.rows != m.end - m.start {
        return ShardState::Inconsistent(format!(
            "{} rows for the {} points {}..{}",
            m.rows,
            m.end - m.start,
            m.start,
            m.end
        ));
    }
    ShardState::Done(m)
}

/// Rows of a Parquet file (from its footer).
#[cfg(feature = "parquet")]
pub fn parquet_rows(path: &Path) -> Result<usize> {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    let f = crate::output::open_for_reading(path)
        .map_err(|e| SweepError::io(format!("cannot open '{}'", path.display()), e))?;
    let r = SerializedFileReader::new(f)?;
    Ok(r.metadata().file_metadata().num_rows() as usize)
}

/// The key-value metadata of a Parquet file.
#[cfg(feature = "parquet")]
pub fn parquet_metadata(path: &Path) -> Result<Vec<(String, String)>> {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    let f = crate::output::open_for_reading(path)
        .map_err(|e| SweepError::io(format!("cannot open '{}'", path.display()), e))?;
    let r = SerializedFileReader::new(f)?;
    Ok(r.metadata()
        .file_metadata()
        .key_value_metadata()
        .map(|kv| {
            kv.iter()
                .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default())
}

/// What `status` finds in a run folder.
#[derive(Clone, Debug)]
pub struct RunStatus {
    /// The run.
    pub info: RunInfo,
    /// Per shard, in index order.
    pub shards: Vec<ShardState>,
}

impl RunStatus {
    /// Indices of the shards in state `pick`.
    pub fn indices(&self, pick: impl Fn(&ShardState) -> bool) -> Vec<usize> {
        (0..self.shards.len())
            .filter(|&i| pick(&self.shards[i]))
            .collect()
    }

    /// Refuses a run that is not complete, listing the shards that are not done.
    pub fn check_complete(&self, run: &Path, arg: &str) -> Result<()> {
        let missing = self.not_done();
        if missing.is_empty() {
            return Ok(());
        }
        Err(usage(format!(
            "{arg}: the run in '{}' is not complete: shards {} of {} are not done (see \
             `kirchhoff status`; resubmit them with --array={})",
            run.display(),
            super::array_syntax(&missing),
            self.info.shards,
            super::array_syntax(&missing)
        )))
    }

    /// Indices of the shards that are not done.
    pub fn not_done(&self) -> Vec<usize> {
        self.indices(|s| !matches!(s, ShardState::Done(_)))
    }

    /// The manifests of a complete run, in shard order.
    pub fn manifests(&self) -> Vec<&ShardManifest> {
        self.shards
            .iter()
            .filter_map(|s| match s {
                ShardState::Done(m) => Some(m),
                _ => None,
            })
            .collect()
    }
}

/// Verifies every shard of the run in `run` (`arg` names the folder in errors).
pub fn status(run: &Path, arg: &str) -> Result<RunStatus> {
    if !run.is_dir() {
        return Err(usage(format!("{arg}: '{}' is not a folder", run.display())));
    }
    let info = read_run(run)?.ok_or_else(|| {
        usage(format!(
            "{arg}: '{}' is not a sharded run (no {})",
            run.display(),
            super::RUN_FILE
        ))
    })?;
    if !info.cuts_are_valid() || info.tables.is_empty() {
        return Err(usage(format!(
            "{arg}: '{}' has shard cuts that do not cover its {} items, or no tables",
            run.join(super::RUN_FILE).display(),
            info.points
        )));
    }
    let shards = (0..info.shards)
        .map(|i| verify_shard(run, i, &info))
        .collect();
    Ok(RunStatus { info, shards })
}
