//! Sharded runs: a sweep's points split into `K` shards that run anywhere (a Slurm job
//! array, several workstations, one after the other), each resumable, merged into exactly
//! the table an unsharded run writes.
//!
//! **Partition.** Shard `i` of `K` is a contiguous range of point indices, cut so that
//! every shard has about the same *estimated* cost ([`estimated_cost`]: points near the
//! ends of an existence range, where the period diverges, cost more). The cut depends only
//! on the plan, never on the thread count or the machine.
//!
//! **Layout of a run folder** (Hive-style, read directly by DuckDB
//! `read_parquet('RUN/stability/*/*.parquet', hive_partitioning = true)`, polars
//! `scan_parquet` with the same glob, and `pyarrow.dataset.dataset('RUN/stability',
//! partitioning = 'hive')`):
//!
//! ```text
//! RUN/run.json                           the spec, its hash and K (written once)
//! RUN/stability/shard=0003/part.parquet  shard 3's rows (index order)
//! RUN/stability/shard=0003/_shard.json   shard 3's manifest (a leading `_`: not data,
//!                                        skipped by dataset readers)
//! ```
//!
//! A shard's manifest records the spec hash, the shard index and point range, the rows,
//! the SHA-256 of its Parquet file, timings, the host and the Slurm job and array ids
//! when present. A shard is *done* only when its manifest verifies (same spec hash, the
//! file's checksum and row count); the files of a shard are committed together by
//! [`crate::output`] (staged, then renamed), so a shard killed at any moment is either
//! done or not there.

use crate::error::{Result, SweepError, usage};
use crate::plan::{Plan, Point};
use sha2::{Digest, Sha256};
use std::ops::Range;
use std::path::{Path, PathBuf};

/// The table folder of a sharded sweep.
pub const TABLE: &str = "stability";
/// A shard's Parquet file.
pub const PART_FILE: &str = "part.parquet";
/// A shard's manifest.
pub const SHARD_MANIFEST: &str = "_shard.json";
/// The run's description.
pub const RUN_FILE: &str = "run.json";
/// The most shards a run may have.
pub const MAX_SHARDS: usize = 1_000_000;

/// Parses `--shard`: an index, a range `A-B` (inclusive) or a comma-separated list of
/// both, each `< shards`; sorted, without repeats.
pub fn parse_shards(s: &str, shards: usize) -> Result<Vec<usize>> {
    let bad = |why: String| {
        usage(format!(
            "--shard: {why}; expected an index, a range A-B or a list like 0,3-5 (each 0 ..= {})",
            shards.saturating_sub(1)
        ))
    };
    let mut out = vec![];
    for part in s.split(',').map(str::trim) {
        let (a, b) = match part.split_once('-') {
            Some((a, b)) => (a.trim(), b.trim()),
            None => (part, part),
        };
        let parse = |t: &str| {
            t.parse::<usize>()
                .map_err(|_| bad(format!("'{t}' is not a shard index")))
        };
        let (a, b) = (parse(a)?, parse(b)?);
        if a > b {
            return Err(bad(format!("the range {a}-{b} is empty")));
        }
        if b >= shards {
            return Err(bad(format!("{b} is not below --shards {shards}")));
        }
        if b - a >= MAX_SHARDS {
            return Err(bad(format!("the range {a}-{b} is too long")));
        }
        out.extend(a..=b);
    }
    out.sort_unstable();
    out.dedup();
    Ok(out)
}

/// Checks `--shards`.
pub fn check_shard_count(shards: usize) -> Result<()> {
    if (1..=MAX_SHARDS).contains(&shards) {
        Ok(())
    } else {
        Err(usage(format!(
            "--shards: {shards}: allowed 1 ..= {MAX_SHARDS}"
        )))
    }
}

/// The relative cost of evaluating a point, for balancing shards: 1, plus the logarithm
/// of the inverse relative distance to the nearest end of the mode's existence range
/// (the period, and with it the number of steps, grows like that log near the
/// separatrices); 0.05 for a point outside its mode's range (refused at once).
pub fn estimated_cost(plan: &Plan, p: &Point) -> f64 {
    let (lo, hi) = p.mode.existence(&plan.bodies[p.body].body);
    if !(p.ratio > lo && p.ratio < hi) {
        return 0.05;
    }
    let d = ((p.ratio - lo).min(hi - p.ratio) / (hi - lo)).max(1e-300);
    1.0 + (1.0 / d).ln()
}

/// The point ranges of the `shards` shards of `plan`: contiguous, in index order,
/// covering every point, cut at equal estimated cost (two streaming passes over the
/// points: memory stays flat). A shard may be empty when there are fewer points than
/// shards.
pub fn partition(plan: &Plan, shards: usize) -> Vec<Range<usize>> {
    let n = plan.point_count();
    let cost_of =
        |chunk: &[Point]| -> Vec<f64> { chunk.iter().map(|p| estimated_cost(plan, p)).collect() };
    let total: f64 = plan
        .point_chunks(65_536)
        .map(|c| cost_of(&c).iter().sum::<f64>())
        .sum();
    // cut before the first point whose cumulative cost reaches total·i/K
    let mut cuts = Vec::with_capacity(shards + 1);
    cuts.push(0);
    let mut acc = 0.0;
    let mut next = 1;
    for chunk in plan.point_chunks(65_536) {
        for (p, c) in chunk.iter().zip(cost_of(&chunk)) {
            while next < shards && acc >= total * next as f64 / shards as f64 {
                cuts.push(p.index);
                next += 1;
            }
            acc += c;
        }
    }
    while cuts.len() < shards {
        cuts.push(n);
    }
    cuts.push(n);
    cuts.windows(2).map(|w| w[0]..w[1]).collect()
}

/// The SHA-256 of a file, in hex.
pub fn sha256_file(path: &Path) -> std::io::Result<String> {
    use std::io::Read;
    let mut f = std::fs::File::open(path)?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = f.read(&mut buf)?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
    }
    Ok(hex(&h.finalize()))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The plan in canonical form (what determines every number of the table: the bodies'
/// tensors, modes, ratio grid, energy and tolerances; not the output folder or the
/// spec's comments), with the tool version and git commit.
pub fn canonical(plan: &Plan) -> String {
    let bodies: Vec<serde_json::Value> = plan
        .bodies
        .iter()
        .map(|b| {
            serde_json::json!({
                "m": b.body.m(),
                "i": b.body.i(),
                "modes": b.modes.iter().map(|m| m.label(&b.body)).collect::<Vec<_>>(),
            })
        })
        .collect();
    serde_json::json!({
        "tool_version": crate::provenance::VERSION,
        "git_commit": crate::provenance::GIT_COMMIT,
        "name": plan.name,
        "bodies": bodies,
        "ratio": format!("{:?}", plan.ratio),
        "energy": plan.energy,
        "rtol": plan.rtol,
        "boundary_rtol": plan.boundary_rtol,
        "boundary_r_tol": plan.boundary_r_tol,
    })
    .to_string()
}

/// The spec hash: SHA-256 of [`canonical`].
pub fn spec_hash(plan: &Plan) -> String {
    hex(&Sha256::digest(canonical(plan).as_bytes()))
}

/// What `RUN/run.json` holds.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunInfo {
    /// Format version (1).
    pub version: u32,
    /// The subcommand (`sweep`).
    pub command: String,
    /// The number of shards.
    pub shards: usize,
    /// The number of points.
    pub points: usize,
    /// [`spec_hash`].
    pub spec_hash: String,
    /// [`canonical`].
    pub canonical: String,
    /// The spec's text as given.
    pub spec: String,
}

/// A shard's manifest (`_shard.json`).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShardManifest {
    /// Format version (1).
    pub version: u32,
    /// [`spec_hash`] of the run.
    pub spec_hash: String,
    /// This shard's index.
    pub shard: usize,
    /// The number of shards.
    pub shards: usize,
    /// The first point index.
    pub start: usize,
    /// One past the last point index.
    pub end: usize,
    /// Rows in the Parquet file.
    pub rows: usize,
    /// SHA-256 of the Parquet file.
    pub sha256: String,
    /// Wall time of the evaluation and writing, seconds.
    pub seconds: f64,
    /// When it finished (UTC).
    pub finished: String,
    /// Host.
    pub host: String,
    /// `SLURM_JOB_ID`, `SLURM_ARRAY_JOB_ID`, `SLURM_ARRAY_TASK_ID` when set.
    pub slurm: std::collections::BTreeMap<String, String>,
}

/// The folder of shard `i`.
pub fn shard_dir(run: &Path, i: usize) -> PathBuf {
    run.join(TABLE).join(format!("shard={i:04}"))
}

/// The Slurm variables of this process.
pub fn slurm_ids() -> std::collections::BTreeMap<String, String> {
    ["SLURM_JOB_ID", "SLURM_ARRAY_JOB_ID", "SLURM_ARRAY_TASK_ID"]
        .iter()
        .filter_map(|k| std::env::var(k).ok().map(|v| (k.to_string(), v)))
        .collect()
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

/// Checks shard `i` of a run whose spec hash is `hash`: manifest present, same hash,
/// the Parquet file's SHA-256 and row count as recorded.
pub fn verify_shard(run: &Path, i: usize, hash: &str) -> ShardState {
    let dir = shard_dir(run, i);
    let text = match std::fs::read_to_string(dir.join(SHARD_MANIFEST)) {
        Ok(t) => t,
        Err(_) => {
            return if dir.join(PART_FILE).exists() {
                ShardState::Inconsistent("a table without its manifest".into())
            } else {
                ShardState::Missing
            };
        }
    };
    let m: ShardManifest = match serde_json::from_str(&text) {
        Ok(m) => m,
        Err(e) => return ShardState::Inconsistent(format!("unreadable manifest ({e})")),
    };
    if m.spec_hash != hash {
        return ShardState::Inconsistent("computed from a different spec".into());
    }
    if m.shard != i {
        return ShardState::Inconsistent(format!("the manifest is shard {}'s", m.shard));
    }
    match sha256_file(&dir.join(PART_FILE)) {
        Ok(s) if s == m.sha256 => {}
        Ok(_) => return ShardState::Inconsistent("the table's checksum does not match".into()),
        Err(e) => {
            return ShardState::Inconsistent(format!(
                "the table cannot be read ({})",
                crate::error::os_message(&e)
            ));
        }
    }
    #[cfg(feature = "parquet")]
    {
        match parquet_rows(&dir.join(PART_FILE)) {
            Ok(n) if n == m.rows && n == m.end - m.start => {}
            Ok(n) => {
                return ShardState::Inconsistent(format!("{n} rows, the manifest says {}", m.rows));
            }
            Err(e) => return ShardState::Inconsistent(format!("unreadable table ({e})")),
        }
    }
    ShardState::Done(m)
}

/// Rows of a Parquet file (from its footer).
#[cfg(feature = "parquet")]
pub fn parquet_rows(path: &Path) -> Result<usize> {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    let f = std::fs::File::open(path)
        .map_err(|e| SweepError::io(format!("cannot open '{}'", path.display()), e))?;
    let r = SerializedFileReader::new(f)?;
    Ok(r.metadata().file_metadata().num_rows() as usize)
}

/// Reads `RUN/run.json`, if there is one.
pub fn read_run(run: &Path) -> Result<Option<RunInfo>> {
    match std::fs::read_to_string(run.join(RUN_FILE)) {
        Ok(t) => serde_json::from_str(&t).map(Some).map_err(|e| {
            usage(format!(
                "'{}' is not a run description of kirchhoff ({e})",
                run.join(RUN_FILE).display()
            ))
        }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(SweepError::io(
            format!("cannot read '{}'", run.join(RUN_FILE).display()),
            e,
        )),
    }
}

/// Makes sure `RUN/run.json` describes `info`: writes it if missing (atomically, without
/// replacing one a concurrent shard wrote first), refuses a different spec or shard count.
pub fn claim_run(run: &Path, info: &RunInfo) -> Result<()> {
    std::fs::create_dir_all(run).map_err(|e| {
        usage(format!(
            "--out: cannot create folder '{}': {}",
            run.display(),
            crate::error::os_message(&e)
        ))
    })?;
    let path = run.join(RUN_FILE);
    if !path.exists() {
        let tmp = run.join(format!(
            "{}{}-run",
            crate::output::TEMP_PREFIX,
            std::process::id()
        ));
        let text = serde_json::to_string_pretty(info)
            .map_err(|e| SweepError::Internal(format!("run.json: {e}")))?;
        std::fs::write(&tmp, text)
            .map_err(|e| SweepError::io(format!("cannot write in '{}'", run.display()), e))?;
        // a hard link never replaces: if another shard was first, its file stays
        let linked = std::fs::hard_link(&tmp, &path);
        let _ = std::fs::remove_file(&tmp);
        if let Err(e) = linked
            && e.kind() != std::io::ErrorKind::AlreadyExists
        {
            return Err(SweepError::io(
                format!("cannot write '{}'", path.display()),
                e,
            ));
        }
    }
    let have = read_run(run)?
        .ok_or_else(|| SweepError::Internal(format!("'{}' vanished", path.display())))?;
    if have.spec_hash != info.spec_hash {
        return Err(usage(format!(
            "--out: '{}' holds a run of a different spec (hash {} there, {} here): use another folder",
            run.display(),
            &have.spec_hash[..12.min(have.spec_hash.len())],
            &info.spec_hash[..12]
        )));
    }
    if have.shards != info.shards {
        return Err(usage(format!(
            "--shards: '{}' is a run of {} shards, not {}",
            run.display(),
            have.shards,
            info.shards
        )));
    }
    Ok(())
}

/// Key-value metadata keys of a shard's table that a merged table does not carry (they
/// differ from shard to shard, or are rewritten by the writer).
pub const SHARD_KEYS: [&str; 8] = [
    "shard",
    "shards",
    "shard_points",
    "run_id",
    "created",
    "command_line",
    "units",
    "ARROW:schema",
];

/// The key-value metadata of a Parquet file.
#[cfg(feature = "parquet")]
pub fn parquet_metadata(path: &Path) -> Result<Vec<(String, String)>> {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    let f = std::fs::File::open(path)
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
            array_syntax(&missing),
            self.info.shards,
            array_syntax(&missing)
        )))
    }

    /// Indices of the shards that are not done.
    pub fn not_done(&self) -> Vec<usize> {
        self.indices(|s| !matches!(s, ShardState::Done(_)))
    }
}

/// Verifies every shard of the run in `run` (`arg` names the folder in errors).
pub fn status(run: &Path, arg: &str) -> Result<RunStatus> {
    if !run.is_dir() {
        return Err(usage(format!("{arg}: '{}' is not a folder", run.display())));
    }
    let info = read_run(run)?.ok_or_else(|| {
        usage(format!(
            "{arg}: '{}' is not a sharded run (no {RUN_FILE})",
            run.display()
        ))
    })?;
    let shards = (0..info.shards)
        .map(|i| verify_shard(run, i, &info.spec_hash))
        .collect();
    Ok(RunStatus { info, shards })
}

/// Writes the single-machine stability table of a complete, verified run to `path` with
/// the shards' provenance (the keys in [`SHARD_KEYS`] dropped) and `meta` added: the same
/// rows in the same order with the same values as an unsharded run. Refuses an incomplete
/// or inconsistent run, listing what is not done.
#[cfg(feature = "parquet")]
pub fn merge_sweep(
    run: &Path,
    arg: &str,
    path: &Path,
    meta: &[(String, String)],
    progress: &dyn crate::Progress,
) -> Result<usize> {
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let st = status(run, arg)?;
    st.check_complete(run, arg)?;
    let mut kv: Vec<(String, String)> = parquet_metadata(&shard_dir(run, 0).join(PART_FILE))?
        .into_iter()
        .filter(|(k, _)| !SHARD_KEYS.contains(&k.as_str()))
        .collect();
    kv.extend(meta.iter().cloned());
    kv.push((
        "merged_from".into(),
        format!("{} shards, spec hash {}", st.info.shards, st.info.spec_hash),
    ));
    let mut sink = crate::table::ParquetSink::create(path, &crate::schema::rows_table(&[]), &kv)?;
    progress.begin(st.info.points as u64, "merge");
    for i in 0..st.info.shards {
        crate::progress::check(progress)?;
        let part = shard_dir(run, i).join(PART_FILE);
        let f = std::fs::File::open(&part)
            .map_err(|e| SweepError::io(format!("cannot open '{}'", part.display()), e))?;
        let reader = ParquetRecordBatchReaderBuilder::try_new(f)?
            .with_batch_size(65_536)
            .build()?;
        for batch in reader {
            let batch = batch?;
            progress.advance(batch.num_rows() as u64);
            sink.write_arrow(&batch)?;
        }
    }
    progress.end();
    sink.finish()
}

/// Slurm's `--array=` syntax for a sorted list of indices (`0-3,7,9-10`).
pub fn array_syntax(idx: &[usize]) -> String {
    let mut parts: Vec<String> = vec![];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && idx[j + 1] == idx[j] + 1 {
            j += 1;
        }
        parts.push(if i == j {
            idx[i].to_string()
        } else {
            format!("{}-{}", idx[i], idx[j])
        });
        i = j + 1;
    }
    parts.join(",")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_lists_parse_and_are_checked() {
        assert_eq!(parse_shards("3", 8).unwrap(), [3]);
        assert_eq!(parse_shards("0-2,5, 1", 8).unwrap(), [0, 1, 2, 5]);
        for bad in ["8", "2-1", "x", "1-", "-1", ""] {
            let e = parse_shards(bad, 8).unwrap_err().to_string();
            assert!(
                e.starts_with("--shard: ") && !e.contains('\n'),
                "{bad}: {e}"
            );
        }
        assert!(check_shard_count(0).is_err());
        assert!(check_shard_count(MAX_SHARDS + 1).is_err());
    }

    #[test]
    fn array_syntax_compresses_runs() {
        assert_eq!(array_syntax(&[0, 1, 2, 3, 7, 9, 10]), "0-3,7,9-10");
        assert_eq!(array_syntax(&[5]), "5");
        assert_eq!(array_syntax(&[]), "");
    }

    #[test]
    fn partitions_cover_every_point_once_and_balance_the_cost() {
        let plan = Plan::from_spec(&crate::paper::zones_spec(), None).unwrap();
        let n = plan.point_count();
        for k in [1, 2, 3, 8, 50] {
            let parts = partition(&plan, k);
            assert_eq!(parts.len(), k);
            assert_eq!(parts[0].start, 0);
            assert_eq!(parts[k - 1].end, n);
            for w in parts.windows(2) {
                assert_eq!(w[0].end, w[1].start);
            }
            // balanced: every shard's estimated cost within one point's cost (≤ 1 + ln
            // of the closest end distance) of the mean
            let pts = plan.points();
            let cost = |r: &Range<usize>| -> f64 {
                pts[r.clone()]
                    .iter()
                    .map(|p| estimated_cost(&plan, p))
                    .sum()
            };
            let mean = cost(&(0..n)) / k as f64;
            let worst = pts
                .iter()
                .map(|p| estimated_cost(&plan, p))
                .fold(0.0, f64::max);
            for r in &parts {
                assert!((cost(r) - mean).abs() <= worst + 1e-9, "{k}: {r:?}");
            }
        }
        // more shards than points: empty shards at the end, still a cover
        let parts = partition(&plan, n + 5);
        assert_eq!(parts.iter().map(|r| r.len()).sum::<usize>(), n);
    }

    #[test]
    fn the_spec_hash_ignores_the_output_folder_and_sees_every_number() {
        let spec = crate::paper::zones_spec();
        let a = Plan::from_spec(&spec, None).unwrap();
        let b = Plan::from_spec(&spec, Some(PathBuf::from("elsewhere"))).unwrap();
        assert_eq!(spec_hash(&a), spec_hash(&b));
        let mut c = a.clone();
        c.rtol *= 1.0 + f64::EPSILON;
        assert_ne!(spec_hash(&a), spec_hash(&c));
    }
}
