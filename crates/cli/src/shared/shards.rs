//! A sharded run of any command (`sweep`, `atlas`, `ensemble` with `--shards K --shard
//! SEL`): claiming the run folder, computing the selected shards, their manifests (see
//! [`kirchhoff_sweep::shard`]).

use anyhow::Result;
use kirchhoff_sweep::output::OutputPlan;
use kirchhoff_sweep::shard::{ShardState, array_syntax};

/// What a shard's computation writes: the staged files of one shard.
pub struct ShardOutputs<'a> {
    /// The open output set (the shard's folders, locked and staged).
    pub set: &'a kirchhoff_sweep::output::OutputSet,
    /// The handles of the shard's part of each table, in the run's table order.
    pub parts: Vec<usize>,
    /// The handles of the side files, in the run's order.
    pub side: Vec<usize>,
    /// The key-value entries that name the shard (run id, shard, shards, items), to be
    /// appended to each table's provenance.
    pub meta: Vec<(String, String)>,
}

/// `--shards K --shard SEL` of any command: claims the run folder `run` for `wanted`
/// (a different spec or shard count is refused before any work), then computes each
/// selected shard that is not done with `compute(i, items, outputs)` (which writes every
/// staged file of `outputs`), records each file's rows and SHA-256 in the shard's
/// manifest and commits the shard (the manifest's folder last). A shard whose manifest
/// verifies is skipped; one locked by another task is skipped and reported (exit as
/// [`kirchhoff_sweep::SweepError::Busy`] once the others are done).
pub fn run_shards(
    run: &std::path::Path,
    wanted: &kirchhoff_sweep::shard::RunInfo,
    selected: &[usize],
    mut compute: impl FnMut(usize, std::ops::Range<usize>, &ShardOutputs) -> Result<()>,
) -> Result<()> {
    if run.exists() && !run.is_dir() {
        return Err(crate::usage(format!(
            "--out: '{}' is a file, not a folder",
            run.display()
        )));
    }
    // the run description first: a different spec is refused before any work
    let claim = kirchhoff_sweep::shard::claim_run(run, wanted)?;
    let mut wrote = false;
    let result = compute_shards(run, &claim.info, selected, &mut wrote, &mut compute);
    if result.is_err() && !wrote {
        // a task that wrote no shard leaves no run description it made (a full disk on
        // the first shard, a failed computation, an interruption)
        claim.undo(run);
    }
    result
}

/// The loop of [`run_shards`] over the selected shards; `wrote` is set once a shard is
/// committed or found done.
fn compute_shards(
    run: &std::path::Path,
    info: &kirchhoff_sweep::shard::RunInfo,
    selected: &[usize],
    wrote: &mut bool,
    compute: &mut impl FnMut(usize, std::ops::Range<usize>, &ShardOutputs) -> Result<()>,
) -> Result<()> {
    use kirchhoff_sweep::SweepError;
    use kirchhoff_sweep::shard::{
        PART_FILE, SHARD_MANIFEST, ShardFile, ShardManifest, part_key, shard_dir, side_key,
        verify_shard,
    };
    let info = info.clone();
    let k = info.shards;
    let mut busy = vec![];
    for &i in selected {
        if let ShardState::Done(m) = verify_shard(run, i, &info) {
            println!(
                "shard {i} of {k}: already done ({} rows, checksums verified): nothing to do",
                m.rows
            );
            *wrote = true;
            continue;
        }
        let started = std::time::Instant::now();
        let mdir = kirchhoff_sweep::shard::manifest_dir(run, &info, i);
        let mut outputs = OutputPlan::new(&info.command).without_manifest();
        // the other tables' folders first: the manifest's folder is committed last
        let mut parts = vec![0; info.tables.len()];
        for (t, table) in info.tables.iter().enumerate().skip(1) {
            parts[t] = outputs.file_in(&shard_dir(run, table, i), PART_FILE, "--out")?;
        }
        parts[0] = outputs.file_in(&mdir, PART_FILE, "--out")?;
        let side: Vec<usize> = info
            .side_files
            .iter()
            .map(|s| outputs.file_in(&mdir, s, "--out"))
            .collect::<Result<_, _>>()?;
        let hm = outputs.file_in(&mdir, SHARD_MANIFEST, "--out")?;
        // the manifest is renamed last: a shard is done or absent, never half there
        outputs.seal(hm);
        let set = match crate::args::open_outputs(outputs) {
            Ok(s) => s,
            Err(e) => match e.downcast_ref::<SweepError>() {
                // another task is computing it: go on with the others
                Some(SweepError::Busy { holder, .. }) => {
                    println!("shard {i} of {k}: being computed by {holder}: skipped");
                    busy.push(i);
                    continue;
                }
                _ => return Err(e),
            },
        };
        // it may have been committed between the check above and the lock (or completed
        // now, by the replay of a commit that a killed task had begun)
        if let ShardState::Done(m) = verify_shard(run, i, &info) {
            println!(
                "shard {i} of {k}: already done ({} rows): nothing to do",
                m.rows
            );
            *wrote = true;
            continue;
        }
        // the manifest of an inconsistent earlier attempt goes first: until the new one is
        // renamed into place (after every other file of the shard), the shard is absent
        let old = mdir.join(SHARD_MANIFEST);
        if std::fs::symlink_metadata(&old).is_ok() {
            std::fs::remove_file(&old)
                .map_err(|e| SweepError::io(format!("cannot remove '{}'", old.display()), e))?;
        }
        let range = info.range(i);
        let out = ShardOutputs {
            set: &set,
            parts: parts.clone(),
            side: side.clone(),
            meta: vec![
                set.metadata(),
                ("shard".into(), i.to_string()),
                ("shards".into(), k.to_string()),
                (
                    "shard_points".into(),
                    format!("{}..{}", range.start, range.end),
                ),
            ],
        };
        compute(i, range.clone(), &out)?;
        let sha = |h: usize| {
            kirchhoff_sweep::shard::sha256_file(set.staged(h)).map_err(|e| {
                SweepError::io(format!("cannot read '{}'", set.staged(h).display()), e)
            })
        };
        let mut files = std::collections::BTreeMap::new();
        for (t, table) in info.tables.iter().enumerate() {
            let rows = kirchhoff_sweep::shard::parquet_rows(set.staged(parts[t]))?;
            files.insert(
                part_key(table, i),
                ShardFile {
                    rows: Some(rows),
                    sha256: sha(parts[t])?,
                },
            );
        }
        for (s, name) in info.side_files.iter().enumerate() {
            files.insert(
                side_key(&info, name, i),
                ShardFile {
                    rows: None,
                    sha256: sha(side[s])?,
                },
            );
        }
        let rows = files[&part_key(&info.tables[0], i)].rows.unwrap_or(0);
        let manifest = ShardManifest {
            version: 2,
            spec_hash: info.spec_hash.clone(),
            shard: i,
            shards: k,
            start: range.start,
            end: range.end,
            rows,
            files,
            seconds: started.elapsed().as_secs_f64(),
            finished: kirchhoff_sweep::provenance::now_rfc3339(),
            host: kirchhoff_sweep::provenance::hostname(),
            slurm: kirchhoff_sweep::shard::slurm_ids(),
        };
        set.write_file(hm, serde_json::to_string_pretty(&manifest)?.as_bytes())?;
        crate::args::commit_outputs(set)?;
        *wrote = true;
        println!(
            "shard {i} of {k}: wrote {rows} rows (items {}..{}) to {} in {:.2} s",
            range.start,
            range.end,
            mdir.display(),
            started.elapsed().as_secs_f64()
        );
    }
    if !busy.is_empty() {
        return Err(SweepError::Busy {
            dir: run.to_path_buf(),
            holder: format!(
                "shards {} were being computed by other runs",
                array_syntax(&busy)
            ),
        }
        .into());
    }
    Ok(())
}
