//! The batched kernel: chosen by measurement unless `--kernel` or `KIRCHHOFF_KERNEL` names
//! one; recorded in the tables' provenance; never a number changed by the choice (issue 26).

mod common;

use common::{TempDir, usage_error};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::fs::File;
use std::path::Path;
use std::process::Command;

const SPEC: &str = "name = \"kernel-check\"\nmodes = \"all\"\n[body]\na = 1.0\nb = 0.8\nc = 0.6\n\
rho_s = 1.0\nrho_f = 1.0\n[ratio]\nexistence = 12\n";

/// A sweep into `dir/<tag>/stability.parquet` with `args` and `env` (key, value); its data
/// and key-value metadata.
fn sweep(
    dir: &Path,
    tag: &str,
    args: &[&str],
    env: Option<(&str, &str)>,
) -> (Vec<arrow_array::RecordBatch>, Vec<(String, String)>) {
    let mut cmd = Command::new(common::BIN);
    cmd.current_dir(dir)
        .args(["sweep", "spec.toml", "--out", tag])
        .args(args)
        .env_remove("KIRCHHOFF_KERNEL");
    if let Some((k, v)) = env {
        cmd.env(k, v);
    }
    let out = cmd.output().unwrap();
    assert!(out.status.success(), "{args:?}: {}", common::stderr(&out));
    let path = dir.join(tag).join("stability.parquet");
    let b = ParquetRecordBatchReaderBuilder::try_new(File::open(path).unwrap()).unwrap();
    let kv = b
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .cloned()
        .unwrap_or_default()
        .into_iter()
        .map(|k| (k.key, k.value.unwrap_or_default()))
        .collect();
    (b.build().unwrap().map(Result::unwrap).collect(), kv)
}

fn get<'a>(kv: &'a [(String, String)], key: &str) -> &'a str {
    kv.iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.as_str())
        .unwrap_or_else(|| panic!("no {key} in {kv:?}"))
}

#[test]
fn invariant_every_kernel_gives_the_same_table_and_is_recorded() {
    let dir = TempDir::new("kernel");
    std::fs::write(dir.path().join("spec.toml"), SPEC).unwrap();
    let (default, kv) = sweep(dir.path(), "default", &[], None);
    let choice = get(&kv, "batch_kernel_choice");
    let cands = kirchhoff_floquet::candidates();
    let expect = if cands.len() == 1 { "only" } else { "measured" };
    assert_eq!(choice, expect, "{kv:?}");
    assert!(
        cands.iter().any(|k| k.name() == get(&kv, "batch_kernel")),
        "{kv:?}"
    );
    for (n, k) in cands.iter().enumerate() {
        // by option, and by the environment variable
        let (rows, kv) = sweep(
            dir.path(),
            &format!("opt{n}"),
            &["--kernel", k.name()],
            None,
        );
        assert_eq!(get(&kv, "batch_kernel"), k.name());
        assert_eq!(get(&kv, "batch_kernel_choice"), "override");
        assert_eq!(rows.len(), default.len());
        for (a, b) in rows.iter().zip(&default) {
            common::assert_same_data(a, b, k.name());
        }
        let (rows, kv) = sweep(
            dir.path(),
            &format!("env{n}"),
            &[],
            Some(("KIRCHHOFF_KERNEL", k.name())),
        );
        assert_eq!(get(&kv, "batch_kernel"), k.name());
        for (a, b) in rows.iter().zip(&default) {
            common::assert_same_data(a, b, k.name());
        }
    }
}

#[test]
fn usage_a_kernel_that_is_not_a_candidate_names_the_argument() {
    let dir = TempDir::new("kernel-bad");
    std::fs::write(dir.path().join("spec.toml"), SPEC).unwrap();
    let out = usage_error(
        dir.path(),
        &["sweep", "spec.toml", "--out", "x", "--kernel", "avx3"],
        "--kernel",
    );
    let err = common::stderr(&out);
    assert!(err.contains(&kirchhoff_floquet::candidate_names()), "{err}");
    // a kernel this CPU cannot serve with evaluate's rounding (the portable kernel of the
    // other rounding is never a candidate)
    let foreign = if kirchhoff_floquet::fused_rounding() {
        "portable"
    } else {
        "portable-fused"
    };
    usage_error(
        dir.path(),
        &["sweep", "spec.toml", "--out", "x", "--kernel", foreign],
        "--kernel",
    );
    // the environment variable, named as it is
    let out = Command::new(common::BIN)
        .current_dir(dir.path())
        .args(["sweep", "spec.toml", "--out", "x"])
        .env("KIRCHHOFF_KERNEL", "nope")
        .output()
        .unwrap();
    let err = common::stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("KIRCHHOFF_KERNEL"), "{err}");
    assert!(!dir.path().join("x").exists(), "no output on bad input");
}
