//! Sharded sweeps (issue 13): merged tables of K = 1, 3 and 8 shards equal the unsharded
//! table; resume skips verified shards and recomputes missing or corrupted ones; a
//! different spec in a run folder is refused; a shard killed with -9 is never counted
//! done.

mod common;

use arrow_array::RecordBatch;
use common::{BIN, TempDir, assert_same_data, ok, run, stderr, stdout};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// All rows of a Parquet file as one batch.
fn read(path: &Path) -> RecordBatch {
    let f = std::fs::File::open(path).unwrap();
    let r = ParquetRecordBatchReaderBuilder::try_new(f)
        .unwrap()
        .build()
        .unwrap();
    let batches: Vec<RecordBatch> = r.map(Result::unwrap).collect();
    arrow_select_concat(&batches)
}

fn arrow_select_concat(batches: &[RecordBatch]) -> RecordBatch {
    // (no arrow-select dependency: compare batch by batch after re-chunking into rows)
    let schema = batches[0].schema();
    let cols = (0..schema.fields().len())
        .map(|c| {
            let arrays: Vec<&dyn arrow_array::Array> =
                batches.iter().map(|b| b.column(c).as_ref()).collect();
            concat(&arrays)
        })
        .collect();
    RecordBatch::try_new(schema, cols).unwrap()
}

fn concat(arrays: &[&dyn arrow_array::Array]) -> arrow_array::ArrayRef {
    use arrow_array::cast::AsArray;
    use arrow_array::types::{Float64Type, Int64Type};
    use arrow_array::{BooleanArray, Float64Array, Int64Array, StringArray};
    use arrow_schema::DataType;
    use std::sync::Arc;
    match arrays[0].data_type() {
        DataType::Float64 => Arc::new(
            arrays
                .iter()
                .flat_map(|a| a.as_primitive::<Float64Type>().iter())
                .collect::<Float64Array>(),
        ),
        DataType::Int64 => Arc::new(
            arrays
                .iter()
                .flat_map(|a| a.as_primitive::<Int64Type>().iter())
                .collect::<Int64Array>(),
        ),
        DataType::Utf8 => Arc::new(
            arrays
                .iter()
                .flat_map(|a| a.as_string::<i32>().iter())
                .collect::<StringArray>(),
        ),
        DataType::Boolean => Arc::new(
            arrays
                .iter()
                .flat_map(|a| a.as_boolean().iter())
                .collect::<BooleanArray>(),
        ),
        t => panic!("unexpected column type {t}"),
    }
}

fn spec(dir: &Path, name: &str, n: usize) -> String {
    std::fs::write(
        dir.join(format!("{name}.toml")),
        format!(
            "name = \"{name}\"\nmodes = \"all\"\n[ratio]\nexistence = {n}\nend_points = 20\n\
             [tolerances]\nrtol = 1e-10\n"
        ),
    )
    .unwrap();
    format!("{name}.toml")
}

#[test]
fn shards_merge_into_exactly_the_unsharded_table() {
    let dir = TempDir::new("shards");
    let d = dir.path();
    let s = spec(d, "s", 300);
    ok(d, &["sweep", &s, "--out", "un"]);
    let want = read(&d.join("un/stability.parquet"));
    for k in [1usize, 3, 8] {
        let run_dir = format!("run{k}");
        if k == 3 {
            // one task per shard, out of order
            for i in [2, 0, 1] {
                let out = ok(
                    d,
                    &[
                        "sweep",
                        &s,
                        "--out",
                        &run_dir,
                        "--shards",
                        "3",
                        "--shard",
                        &i.to_string(),
                    ],
                );
                assert!(out.starts_with(&format!("shard {i} of 3: wrote ")), "{out}");
            }
        } else {
            // one task doing several shards
            let sel = format!("0-{}", k - 1);
            ok(
                d,
                &[
                    "sweep",
                    &s,
                    "--out",
                    &run_dir,
                    "--shards",
                    &k.to_string(),
                    "--shard",
                    &sel,
                ],
            );
        }
        let st = ok(d, &["status", &run_dir]);
        assert!(
            st.contains(&format!("{k} done")) && st.contains("complete"),
            "{st}"
        );
        ok(d, &["merge", &run_dir]);
        let got = read(&d.join(&run_dir).join("merged/stability.parquet"));
        assert_same_data(&want, &got, &format!("K = {k}"));
        // the shards' own files, read as one Hive-style dataset, hold the same rows
        let parts: usize = (0..k)
            .map(|i| {
                read(
                    &d.join(&run_dir)
                        .join(format!("stability/shard={i:04}/part.parquet")),
                )
                .num_rows()
            })
            .sum();
        assert_eq!(parts, want.num_rows());
    }
}

#[test]
fn shards_resume_verify_and_refuse_a_different_spec() {
    let dir = TempDir::new("resume");
    let d = dir.path();
    let s = spec(d, "s", 100);
    ok(d, &["sweep", &s, "--out", "un"]);
    let want = read(&d.join("un/stability.parquet"));
    ok(
        d,
        &[
            "sweep", &s, "--out", "run", "--shards", "3", "--shard", "0,2",
        ],
    );
    // one shard missing: status says which, exit 1; merge refuses, one line, exit 2
    let o = run(d, &["status", "run"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stdout(&o).contains("to resubmit: --array=1"),
        "{}",
        stdout(&o)
    );
    let o = run(d, &["merge", "run"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(stderr(&o).lines().count(), 1);
    assert!(stderr(&o).contains("--array=1"), "{}", stderr(&o));
    assert!(
        !d.join("run/merged").exists(),
        "a refused merge creates nothing"
    );
    // done shards are skipped
    let out = ok(
        d,
        &[
            "sweep", &s, "--out", "run", "--shards", "3", "--shard", "0-2",
        ],
    );
    assert!(out.contains("shard 0 of 3: already done"), "{out}");
    assert!(out.contains("shard 1 of 3: wrote"), "{out}");
    // a corrupted table is inconsistent, recomputed, and merged equal again
    let part = d.join("run/stability/shard=0002/part.parquet");
    let mut bytes = std::fs::read(&part).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0xff;
    std::fs::write(&part, bytes).unwrap();
    let o = run(d, &["status", "run"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stdout(&o).contains("shard 2: inconsistent: the checksum of 'stability/shard=0002/part.parquet' does not match"),
        "{}",
        stdout(&o)
    );
    let out = ok(
        d,
        &["sweep", &s, "--out", "run", "--shards", "3", "--shard", "2"],
    );
    assert!(out.contains("shard 2 of 3: wrote"), "{out}");
    ok(d, &["merge", "run"]);
    assert_same_data(
        &want,
        &read(&d.join("run/merged/stability.parquet")),
        "resumed",
    );
    // another spec, or another shard count, into the same run folder is refused
    let other = spec(d, "other", 101);
    let o = run(
        d,
        &[
            "sweep", &other, "--out", "run", "--shards", "3", "--shard", "0",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("different spec"), "{}", stderr(&o));
    let o = run(
        d,
        &["sweep", &s, "--out", "run", "--shards", "4", "--shard", "0"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("a run of 3 shards"), "{}", stderr(&o));
    // a run folder whose run.json is replaced by one of another shard count: the old
    // shards' ranges do not match, so they are recomputed, never merged twice
    std::fs::remove_file(d.join("run/run.json")).unwrap();
    let out = ok(
        d,
        &[
            "sweep", &s, "--out", "run", "--shards", "4", "--shard", "0-3",
        ],
    );
    assert_eq!(out.matches("wrote").count(), 4, "{out}");
    ok(d, &["merge", "run"]);
    assert_same_data(
        &want,
        &read(&d.join("run/merged/stability.parquet")),
        "re-sharded",
    );
    // the merged table stays outside the shards' dataset
    let o = run(d, &["merge", "run", "--out", "run/stability/extra"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("inside the shards' dataset"),
        "{}",
        stderr(&o)
    );
    // bad selections
    for sel in ["3", "1-0", "a"] {
        let o = run(
            d,
            &["sweep", &s, "--out", "run", "--shards", "3", "--shard", sel],
        );
        assert_eq!(o.status.code(), Some(2), "{sel}");
        assert!(stderr(&o).starts_with("error: --shard: "), "{}", stderr(&o));
    }
}

#[test]
fn a_shard_killed_at_random_moments_is_never_counted_done() {
    let dir = TempDir::new("kill");
    let d = dir.path();
    let s = spec(d, "s", 40_000);
    ok(d, &["sweep", &s, "--out", "un"]);
    let want = read(&d.join("un/stability.parquet"));
    let shard0 = d.join("run/stability/shard=0000");
    for delay in [0u64, 40, 90] {
        let mut child = Command::new(BIN)
            .args([
                "sweep",
                &s,
                "--out",
                "run",
                "--shards",
                "2",
                "--shard",
                "0",
                "--threads",
                "1",
            ])
            .current_dir(d)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let start = Instant::now();
        let staged = loop {
            let running = shard0.exists()
                && std::fs::read_dir(&shard0).unwrap().any(|e| {
                    e.unwrap()
                        .file_name()
                        .to_string_lossy()
                        .starts_with(".kirchhoff-stage-")
                });
            if running {
                break true;
            }
            if child.try_wait().unwrap().is_some() {
                break false;
            }
            assert!(start.elapsed() < Duration::from_secs(60));
            std::thread::sleep(Duration::from_millis(2));
        };
        assert!(staged, "the shard ended before it could be killed");
        std::thread::sleep(Duration::from_millis(delay));
        let _ = child.kill();
        let _ = child.wait();
        let o = run(d, &["status", "run"]);
        assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
        assert!(stdout(&o).contains("0 done"), "{}", stdout(&o));
    }
    ok(
        d,
        &[
            "sweep", &s, "--out", "run", "--shards", "2", "--shard", "0-1",
        ],
    );
    ok(d, &["merge", "run"]);
    assert_same_data(
        &want,
        &read(&d.join("run/merged/stability.parquet")),
        "after kills",
    );
}
