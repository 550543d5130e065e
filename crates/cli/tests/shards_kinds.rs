//! Sharded atlases and ensembles (issue 13): the merged tables of K = 1, 3 and 8 shards
//! equal the unsharded tables (and the merged atlas's figures are the unsharded ones,
//! byte for byte); a shard killed with -9 at seeded random moments is never counted done
//! without its verified manifest, and the resumed run merges into the same tables; a
//! different spec in a run folder is refused with one line and exit code 2.

mod common;

use arrow_array::RecordBatch;
use common::{BIN, TempDir, assert_same_data, ok, run, stderr, stdout};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// All rows of a Parquet file as one batch (the reader's batches span row groups).
fn read(path: &Path) -> RecordBatch {
    let f = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let builder = ParquetRecordBatchReaderBuilder::try_new(f).unwrap();
    let schema = builder.schema().clone();
    let mut r = builder.with_batch_size(1 << 30).build().unwrap();
    let b = r
        .next()
        .map(Result::unwrap)
        .unwrap_or_else(|| RecordBatch::new_empty(schema));
    assert!(r.next().is_none(), "one batch");
    b
}

/// The key-value metadata of a Parquet file.
fn metadata(path: &Path) -> Vec<(String, String)> {
    let f = std::fs::File::open(path).unwrap();
    let r = ParquetRecordBatchReaderBuilder::try_new(f).unwrap();
    r.metadata()
        .file_metadata()
        .key_value_metadata()
        .map(|kv| {
            kv.iter()
                .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default()
}

/// The provenance that must be the same in a merged and an unsharded table: every key but
/// the run's own (`run_id`, `created`, `command_line`, `merged_from`, the writer's).
fn provenance(path: &Path) -> Vec<(String, String)> {
    let mut v: Vec<_> = metadata(path)
        .into_iter()
        .filter(|(k, _)| {
            ![
                "run_id",
                "created",
                "command_line",
                "merged_from",
                "ARROW:schema",
            ]
            .contains(&k.as_str())
        })
        .collect();
    v.sort();
    v
}

/// 40 shape bodies (two blocks: 32 + 8) and a traced 3-station density family (3 more
/// bodies and one more work item).
const ATLAS: &str = "name = \"sharded\"\nmodes = \"all\"\n[body]\na = 1.0\nb = 0.8\nc = 0.6\n\
rho_s = 1.0\nrho_f = 1.0\n[ratio]\nexistence = 40\nend_points = 24\nend_min = 1e-8\n\
[atlas]\nb_over_a = { linspace = [0.3, 0.95, 8] }\nc_over_b = { linspace = [0.3, 0.9, 5] }\n\
[atlas.families.density]\nparam = \"density_ratio\"\nlogspace = [0.5, 2.0, 3]\n\
curves = true\ndiscovery_p = 5\n";

const ATLAS_TABLES: [&str; 5] = [
    "atlas-bodies",
    "atlas-zones",
    "atlas-boundaries",
    "atlas-curves",
    "atlas-events",
];

/// Runs shards `0..k` of `cmd` (atlas or ensemble): for K = 3 one task per shard, out of
/// order; else one task for all.
fn run_all_shards(d: &Path, cmd: &str, spec: &str, run_dir: &str, k: usize) {
    let ks = k.to_string();
    let sels: Vec<String> = if k == 3 {
        vec!["2".into(), "0".into(), "1".into()]
    } else {
        vec![format!("0-{}", k - 1)]
    };
    for sel in &sels {
        let out = ok(
            d,
            &[cmd, spec, "--out", run_dir, "--shards", &ks, "--shard", sel],
        );
        assert!(out.contains("wrote"), "{out}");
    }
    let st = ok(d, &["status", run_dir]);
    assert!(
        st.contains(&format!("{k} {cmd} shards")) && st.contains(&format!("{k} done")),
        "{st}"
    );
}

#[test]
fn atlas_shards_merge_into_exactly_the_unsharded_tables_and_figures() {
    let dir = TempDir::new("atlas-shards");
    let d = dir.path();
    std::fs::write(d.join("a.toml"), ATLAS).unwrap();
    ok(d, &["atlas", "a.toml", "--out", "un"]);
    for k in [1usize, 3, 8] {
        let run_dir = format!("run{k}");
        run_all_shards(d, "atlas", "a.toml", &run_dir, k);
        let info: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(d.join(&run_dir).join("run.json")).unwrap(),
        )
        .unwrap();
        // cuts only between blocks of 32 bodies (or at the family item, 43)
        for c in info["cuts"].as_array().unwrap() {
            let c = c.as_u64().unwrap();
            assert!([0, 32, 43, 44].contains(&c), "K = {k}: cut {c}");
        }
        ok(d, &["merge", &run_dir]);
        let merged = d.join(&run_dir).join("merged");
        for t in ATLAS_TABLES {
            let f = format!("{t}.parquet");
            let want = d.join("un").join(&f);
            let got = merged.join(&f);
            assert_same_data(&read(&want), &read(&got), &format!("K = {k}: {t}"));
            assert_eq!(provenance(&want), provenance(&got), "K = {k}: {t}");
        }
        // the figures are drawn from the shards' summaries exactly as from the run's
        for f in ["atlas-density.svg", "atlas-map.svg"] {
            let want = std::fs::read(d.join("un").join(f)).unwrap();
            let got = std::fs::read(merged.join(f)).unwrap();
            assert!(want == got, "K = {k}: {f} differs");
        }
        assert!(merged.join("report.html").is_file());
        // Hive-style: the parts of each table, read together, hold the table's rows
        let rows: usize = (0..k)
            .map(|i| {
                read(
                    &d.join(&run_dir)
                        .join(format!("atlas-bodies/shard={i:04}/part.parquet")),
                )
                .num_rows()
            })
            .sum();
        assert_eq!(rows, 43);
    }
    // a different spec into the same run folder: refused before any work, one line
    std::fs::write(
        d.join("b.toml"),
        ATLAS.replace("existence = 40", "existence = 41"),
    )
    .unwrap();
    let o = run(
        d,
        &[
            "atlas", "b.toml", "--out", "run3", "--shards", "3", "--shard", "0",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    assert!(stderr(&o).contains("different spec"), "{}", stderr(&o));
    // rerunning a done shard does nothing and says so
    let out = ok(
        d,
        &[
            "atlas", "a.toml", "--out", "run3", "--shards", "3", "--shard", "1",
        ],
    );
    assert!(out.contains("shard 1 of 3: already done"), "{out}");
}

/// A small xorshift generator: the kill moments are random but reproducible.
struct Rng(u64);

impl Rng {
    fn below(&mut self, n: u64) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0 % n
    }
}

/// Whether shard `i`'s manifest and parts are all there and readable with the rows the
/// manifest lists (checked here, independently of `status`).
fn committed(run: &Path, table0: &str, i: usize) -> bool {
    let m = run.join(format!("{table0}/shard={i:04}/_shard.json"));
    let Ok(text) = std::fs::read_to_string(m) else {
        return false;
    };
    let m: serde_json::Value = serde_json::from_str(&text).unwrap();
    m["files"].as_object().unwrap().iter().all(|(key, f)| {
        let p = run.join(key);
        match f["rows"].as_u64() {
            Some(rows) => p.is_file() && read(&p).num_rows() as u64 == rows,
            None => p.is_file(),
        }
    })
}

/// Kills `cmd … --shards K --shard 0-(K-1) --threads 1` with SIGKILL at seeded random
/// moments after it began staging; after each kill, `status` counts done exactly the
/// shards that are committed; then resumes and checks the merge against `want`.
fn kill_and_resume(d: &Path, cmd: &str, spec: &str, k: usize, table0: &str, seed: u64) {
    let mut rng = Rng(seed);
    let run_dir = d.join("killed");
    let ks = k.to_string();
    let sel = format!("0-{}", k - 1);
    let mut done_seen = 0;
    for attempt in 0..5 {
        let mut child = Command::new(BIN)
            .args([
                cmd,
                spec,
                "--out",
                "killed",
                "--shards",
                &ks,
                "--shard",
                &sel,
                "--threads",
                "1",
            ])
            .current_dir(d)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // wait until it stages something (its shard folders hold a staging folder)
        let start = Instant::now();
        let staging = |run: &Path| {
            std::fs::read_dir(run.join(table0)).is_ok_and(|it| {
                it.flatten().any(|e| {
                    std::fs::read_dir(e.path()).is_ok_and(|s| {
                        s.flatten().any(|f| {
                            f.file_name()
                                .to_string_lossy()
                                .starts_with(".kirchhoff-stage-")
                        })
                    })
                })
            })
        };
        while !staging(&run_dir) && child.try_wait().unwrap().is_none() {
            assert!(start.elapsed() < Duration::from_secs(120));
            std::thread::sleep(Duration::from_millis(1));
        }
        let delay = rng.below(400);
        std::thread::sleep(Duration::from_millis(delay));
        let _ = child.kill();
        let _ = child.wait();
        let o = run(d, &["status", "killed"]);
        let text = stdout(&o);
        let committed: Vec<usize> = (0..k).filter(|&i| committed(&run_dir, table0, i)).collect();
        assert!(
            text.contains(&format!("{} done", committed.len())),
            "attempt {attempt} (killed after {delay} ms): {text}"
        );
        assert!(committed.len() >= done_seen, "a done shard was lost");
        done_seen = committed.len();
        assert_eq!(o.status.code(), Some(if done_seen == k { 0 } else { 1 }));
        if done_seen == k {
            break;
        }
    }
    ok(
        d,
        &[
            cmd, spec, "--out", "killed", "--shards", &ks, "--shard", &sel,
        ],
    );
    ok(d, &["merge", "killed"]);
}

#[test]
fn an_atlas_shard_killed_at_random_moments_is_never_counted_done_and_resumes() {
    let dir = TempDir::new("atlas-kill");
    let d = dir.path();
    std::fs::write(d.join("a.toml"), ATLAS).unwrap();
    ok(d, &["atlas", "a.toml", "--out", "un", "--no-plot"]);
    kill_and_resume(d, "atlas", "a.toml", 3, "atlas-bodies", 0x0005_eeda_71a5);
    for t in ATLAS_TABLES {
        let f = format!("{t}.parquet");
        assert_same_data(
            &read(&d.join("un").join(&f)),
            &read(&d.join("killed/merged").join(&f)),
            &format!("after kills: {t}"),
        );
    }
}

/// 12 members: a family of 10 and two single members, one of which cannot be reached.
const ENSEMBLE: &str = "name = \"ens\"\nt_end = 20.0\nsamples = 201\nlyapunov_t_end = 20.0\n\
[targets]\np_dot_p = 4.0\nenergy = 1.5\nl_dot_p = 0.0\n\
[[member]]\nlabel = \"family\"\np = \"-?,0,0\"\nl = \"0,+?,0\"\nvary = \"l_c\"\n\
grid = { linspace = [0.05, 0.5, 10] }\n\
[[member]]\nlabel = \"single\"\np = \"0,-?,0\"\nl = \"+?,0,0.02\"\n\
[[member]]\nlabel = \"unreachable\"\np = \"0,-?,0\"\nl = \"+?,0,50\"\n";

#[test]
fn ensemble_shards_merge_into_exactly_the_unsharded_table() {
    let dir = TempDir::new("ensemble-shards");
    let d = dir.path();
    std::fs::write(d.join("e.toml"), ENSEMBLE).unwrap();
    ok(d, &["ensemble", "e.toml", "--out", "un"]);
    let want = d.join("un/ens.parquet");
    for k in [1usize, 3, 8] {
        let run_dir = format!("run{k}");
        run_all_shards(d, "ensemble", "e.toml", &run_dir, k);
        ok(d, &["merge", &run_dir]);
        let got = d.join(&run_dir).join("merged/ens.parquet");
        assert_same_data(&read(&want), &read(&got), &format!("K = {k}"));
        // the provenance lists every member, as the unsharded run's does
        assert_eq!(provenance(&want), provenance(&got), "K = {k}");
        let png = std::fs::read(d.join(&run_dir).join("merged/ens.png")).unwrap();
        assert!(
            png == std::fs::read(d.join("un/ens.png")).unwrap(),
            "K = {k}: the overlay"
        );
    }
    std::fs::write(
        d.join("f.toml"),
        ENSEMBLE.replace("t_end = 20.0", "t_end = 21.0"),
    )
    .unwrap();
    let o = run(
        d,
        &[
            "ensemble", "f.toml", "--out", "run3", "--shards", "3", "--shard", "0",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    assert!(stderr(&o).contains("different spec"), "{}", stderr(&o));
    // kills, then resume
    kill_and_resume(d, "ensemble", "e.toml", 4, "ens", 0x0e45_eb1e);
    assert_same_data(
        &read(&want),
        &read(&d.join("killed/merged/ens.parquet")),
        "after kills",
    );
}
