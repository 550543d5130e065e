//! Sharded runs: the work items of a sweep (points), an atlas (bodies, then one item per
//! family whose boundary curves are traced) or an ensemble (members) split into `K`
//! shards that run anywhere (a Slurm job array, several workstations, one after the
//! other), each resumable, merged into exactly the tables an unsharded run writes.
//!
//! **Partition.** Shard `i` of `K` is a contiguous range of items, cut between work
//! units ([`cut_units`]) so that every shard has about the same *estimated* cost (sweep:
//! [`estimated_cost`], points near the ends of an existence range cost more; atlas: a
//! block of `atlas::run::BLOCK` bodies is one unit, never split, and a traced family one
//! more; ensemble: one unit per member). The cuts depend only on the plan, never on the
//! thread count or the machine, and are written once into `run.json`.
//!
//! **Layout of a run folder** (Hive-style, one folder per table, read directly by DuckDB
//! `read_parquet('RUN/stability/*/*.parquet', hive_partitioning = true)`, polars
//! `scan_parquet` with the same glob, and `pyarrow.dataset.dataset('RUN/stability',
//! partitioning = 'hive')`):
//!
//! ```text
//! RUN/run.json                             the command, spec, its hash, K, the cuts,
//!                                          the tables (written once)
//! RUN/TABLE/shard=0003/part.parquet        shard 3's rows of TABLE (index order), for
//!                                          every table of the run
//! RUN/TABLE0/shard=0003/_shard.json        shard 3's manifest, in its folder of the first
//!                                          table (a leading `_`: not data, skipped by
//!                                          dataset readers), beside its side files
//! ```
//!
//! A shard's manifest records the spec hash, the shard index and item range, the rows
//! and SHA-256 of each of its files, timings, the host and the Slurm job and array ids
//! when present. A shard is *done* only when its manifest verifies (same spec hash, every
//! file's checksum and row count, checked against the Parquet footers, and the rows it
//! states for the shard, for every kind of run); the files of a shard are committed
//! together by [`crate::output`] (staged, marked, then renamed folder by folder, the
//! manifest's folder last and the manifest itself, the set's seal, after every other
//! file), so a shard killed at any moment is either done or not there (parts without a
//! manifest are a commit that the next task into the folder completes, or that a rerun
//! replaces). A task that writes no shard removes the `run.json` it made ([`Claim`]).

use crate::error::{Result, SweepError, usage};
use crate::plan::{Plan, Point};
use sha2::{Digest, Sha256};
use std::ops::Range;
use std::path::Path;

#[cfg(feature = "parquet")]
mod merge;
mod verify;

#[cfg(feature = "parquet")]
pub use merge::{merge_sweep, merge_table, read_side_files};
pub use verify::{
    RunStatus, ShardFile, ShardManifest, ShardState, manifest_dir, part_key, shard_dir,
    shard_folder, side_key, status, verify_shard,
};
#[cfg(feature = "parquet")]
pub use verify::{parquet_metadata, parquet_rows};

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
    let units = || {
        plan.point_chunks(65_536).flat_map(|chunk| {
            chunk
                .iter()
                .map(|p| (p.index, estimated_cost(plan, p)))
                .collect::<Vec<_>>()
        })
    };
    ranges(&cut_units(units, plan.point_count(), shards))
}

/// Cuts a sequence of work units into `shards` contiguous shards of about equal cost.
/// `units()` yields each unit as `(its first item, its cost)`, items in increasing
/// order (a unit is one item, or a block that must stay whole); `end` is one past the
/// last item. A cut falls before the first unit whose cumulative cost reaches
/// `total·i/K`, so every shard's cost is within one unit's cost of the mean. Returns the
/// `K + 1` cuts (items); shards at the end may be empty.
pub fn cut_units<I: Iterator<Item = (usize, f64)>>(
    units: impl Fn() -> I,
    end: usize,
    shards: usize,
) -> Vec<usize> {
    let total: f64 = units().map(|u| u.1).sum();
    let mut cuts = Vec::with_capacity(shards + 1);
    cuts.push(0);
    let mut acc = 0.0;
    let mut next = 1;
    for (start, c) in units() {
        while next < shards && acc >= total * next as f64 / shards as f64 {
            cuts.push(start);
            next += 1;
        }
        acc += c;
    }
    while cuts.len() < shards {
        cuts.push(end);
    }
    cuts.push(end);
    cuts
}

/// The ranges between consecutive cuts.
pub fn ranges(cuts: &[usize]) -> Vec<Range<usize>> {
    cuts.windows(2).map(|w| w[0]..w[1]).collect()
}

/// The SHA-256 of a file, in hex.
pub fn sha256_file(path: &Path) -> std::io::Result<String> {
    use std::io::Read;
    let mut f = crate::output::open_for_reading(path)?;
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
        "boundary_r_tol": plan.boundary_r_tol.to_string(),
    })
    .to_string()
}

/// The spec hash of a sweep: SHA-256 of [`canonical`].
pub fn spec_hash(plan: &Plan) -> String {
    hash_text(&canonical(plan))
}

/// The SHA-256 of a canonical form, in hex (the spec hash of a run).
pub fn hash_text(canonical: &str) -> String {
    hex(&Sha256::digest(canonical.as_bytes()))
}

/// A canonical form made of a value's `Debug` text (exact: floats print so that they
/// read back to the same bits), with the tool version and git commit: for plans whose
/// every number is in their fields (the atlas, the ensemble).
pub fn canonical_debug(command: &str, value: &impl std::fmt::Debug) -> String {
    serde_json::json!({
        "tool_version": crate::provenance::VERSION,
        "git_commit": crate::provenance::GIT_COMMIT,
        "command": command,
        "plan": format!("{value:?}"),
    })
    .to_string()
}

/// What `RUN/run.json` holds.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunInfo {
    /// Format version (1).
    pub version: u32,
    /// The subcommand (`sweep`, `atlas`, `ensemble`).
    pub command: String,
    /// The number of shards.
    pub shards: usize,
    /// The number of work items (sweep: points; atlas: bodies, then one per traced
    /// family; ensemble: members).
    pub points: usize,
    /// [`spec_hash`].
    pub spec_hash: String,
    /// [`canonical`].
    pub canonical: String,
    /// The spec's text as given.
    pub spec: String,
    /// The shards' item ranges: shard `i` is `cuts[i]..cuts[i + 1]` (`K + 1` entries),
    /// written once with the run, so that every shard, on any machine, uses the same
    /// cuts.
    pub cuts: Vec<usize>,
    /// The tables, one Hive-style folder each (`TABLE/shard=NNNN/part.parquet`); the
    /// first table's shard folders also hold the manifests and side files.
    #[serde(default = "default_tables")]
    pub tables: Vec<String>,
    /// Files besides the tables that every shard writes into its manifest's folder
    /// (names starting with `_`, which dataset readers skip).
    #[serde(default)]
    pub side_files: Vec<String>,
}

fn default_tables() -> Vec<String> {
    vec![TABLE.to_string()]
}

impl RunInfo {
    /// The point range of shard `i`.
    pub fn range(&self, i: usize) -> Range<usize> {
        self.cuts[i]..self.cuts[i + 1]
    }

    /// Whether the cuts tile `0..points` in `shards` ranges.
    pub fn cuts_are_valid(&self) -> bool {
        self.cuts.len() == self.shards + 1
            && self.cuts.first() == Some(&0)
            && self.cuts.last() == Some(&self.points)
            && self.cuts.windows(2).all(|w| w[0] <= w[1])
    }
}

/// The Slurm variables of this process.
pub fn slurm_ids() -> std::collections::BTreeMap<String, String> {
    ["SLURM_JOB_ID", "SLURM_ARRAY_JOB_ID", "SLURM_ARRAY_TASK_ID"]
        .iter()
        .filter_map(|k| std::env::var(k).ok().map(|v| (k.to_string(), v)))
        .collect()
}

/// Reads `RUN/run.json`, if there is one.
pub fn read_run(run: &Path) -> Result<Option<RunInfo>> {
    match crate::output::read_text(&run.join(RUN_FILE)) {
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

/// What [`claim_run`] found or made in a run folder.
#[derive(Clone, Debug)]
pub struct Claim {
    /// The run as recorded, whose cuts every shard uses.
    pub info: RunInfo,
    /// (device, inode) of the `run.json` this claim wrote (`None`: another was there).
    wrote: Option<(u64, u64)>,
    /// Whether this claim created the run folder.
    made_dir: bool,
}

impl Claim {
    /// Undoes what the claim made, for a task that then wrote no shard (a full disk, an
    /// interruption, a failed computation): removes `run.json` if it is still the one
    /// this claim wrote and no shard of any task has begun in the run folder (every
    /// table folder absent or empty), then the run folder if the claim created it and it
    /// is empty. A run folder is thus never left holding a description and nothing else
    /// by the task that made it.
    pub fn undo(&self, run: &Path) {
        let Some(wrote) = self.wrote else { return };
        let path = run.join(RUN_FILE);
        let ours = std::fs::symlink_metadata(&path).is_ok_and(|m| dev_ino(&m) == wrote);
        let begun = self
            .info
            .tables
            .iter()
            .any(|t| std::fs::read_dir(run.join(t)).is_ok_and(|mut d| d.next().is_some()));
        if !ours || begun {
            return;
        }
        let _ = std::fs::remove_file(&path);
        for t in &self.info.tables {
            let _ = std::fs::remove_dir(run.join(t));
        }
        if self.made_dir {
            let _ = std::fs::remove_dir(run);
        }
    }
}

#[cfg(unix)]
fn dev_ino(m: &std::fs::Metadata) -> (u64, u64) {
    use std::os::unix::fs::MetadataExt;
    (m.dev(), m.ino())
}

#[cfg(not(unix))]
fn dev_ino(_m: &std::fs::Metadata) -> (u64, u64) {
    (0, 0)
}

/// Makes sure `RUN/run.json` describes `info`: writes it if missing (atomically, without
/// replacing one a concurrent shard wrote first), refuses a different spec or shard count.
/// Returns the run as recorded, whose cuts every shard uses (the first writer's, even if
/// this machine would cut differently), and what was made ([`Claim::undo`] removes it
/// again when no shard could be written).
pub fn claim_run(run: &Path, info: &RunInfo) -> Result<Claim> {
    let made_dir = !run.exists();
    std::fs::create_dir_all(run).map_err(|e| {
        usage(format!(
            "--out: cannot create folder '{}': {}",
            run.display(),
            crate::error::os_message(&e)
        ))
    })?;
    let mut claim = Claim {
        info: info.clone(),
        wrote: None,
        made_dir,
    };
    let path = run.join(RUN_FILE);
    if std::fs::symlink_metadata(&path).is_err() {
        // unique across hosts and pid namespaces (shards of a job array start together)
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        let tmp = run.join(format!(
            "{}{}-{}-{nanos}-run",
            crate::output::TEMP_PREFIX,
            crate::provenance::hostname(),
            std::process::id()
        ));
        let text = serde_json::to_string_pretty(info)
            .map_err(|e| SweepError::Internal(format!("run.json: {e}")))?;
        let written = std::fs::write(&tmp, text).and_then(|()| {
            std::fs::File::open(&tmp)?.sync_all()?;
            std::fs::symlink_metadata(&tmp).map(|m| dev_ino(&m))
        });
        let id = match written {
            Ok(id) => id,
            Err(e) => {
                // (a full disk: neither the temporary file nor the folder stays)
                let _ = std::fs::remove_file(&tmp);
                claim.undo(run);
                if made_dir {
                    let _ = std::fs::remove_dir(run);
                }
                return Err(SweepError::Output {
                    path,
                    reason: crate::error::os_message(&e),
                });
            }
        };
        // a hard link never replaces: if another shard was first, its file stays
        let linked = std::fs::hard_link(&tmp, &path);
        let _ = std::fs::remove_file(&tmp);
        match linked {
            Ok(()) => claim.wrote = Some(id),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
            Err(e) => {
                if made_dir {
                    let _ = std::fs::remove_dir(run);
                }
                return Err(SweepError::io(
                    format!("cannot write '{}'", path.display()),
                    e,
                ));
            }
        }
    }
    let fail = |claim: &Claim, e: SweepError| {
        claim.undo(run);
        Err(e)
    };
    let have = match read_run(run) {
        Ok(Some(h)) => h,
        Ok(None) => {
            return Err(SweepError::Internal(format!(
                "'{}' vanished",
                path.display()
            )));
        }
        Err(e) => return fail(&claim, e),
    };
    if have.spec_hash != info.spec_hash {
        return fail(
            &claim,
            usage(format!(
                "--out: '{}' holds a run of a different spec (hash {} there, {} here): use \
                 another folder",
                run.display(),
                &have.spec_hash[..12.min(have.spec_hash.len())],
                &info.spec_hash[..12]
            )),
        );
    }
    if have.shards != info.shards {
        return fail(
            &claim,
            usage(format!(
                "--shards: '{}' is a run of {} shards, not {}",
                run.display(),
                have.shards,
                info.shards
            )),
        );
    }
    if !have.cuts_are_valid() {
        return fail(
            &claim,
            usage(format!(
                "--out: '{}' has shard cuts that do not cover its {} points",
                path.display(),
                have.points
            )),
        );
    }
    claim.info = have;
    Ok(claim)
}

/// Key-value metadata keys of a shard's table that a merged table does not carry (they
/// differ from shard to shard, or are rewritten by the writer).
pub const SHARD_KEYS: [&str; 7] = [
    "shard",
    "shards",
    "shard_points",
    "run_id",
    "created",
    "command_line",
    "ARROW:schema",
];

/// The kind of a spec, by its top-level keys: `atlas` (an `[atlas]` table), `ensemble`
/// (`t_end` or `[[member]]`), else `sweep` (text that is not TOML is a sweep's, whose
/// reader reports the error).
pub fn spec_kind(text: &str) -> &'static str {
    match toml::from_str::<toml::Table>(text) {
        Ok(t) if t.contains_key("atlas") => "atlas",
        Ok(t) if t.contains_key("t_end") || t.contains_key("member") => "ensemble",
        _ => "sweep",
    }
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
    use std::path::PathBuf;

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
