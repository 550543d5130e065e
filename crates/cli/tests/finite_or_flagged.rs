//! Issue 11, classes 7 and 8 end to end: every number the binary writes or prints is
//! finite or explicitly flagged (a failed row with its reason, a null with the reason
//! under `"non_finite"`, or a refusal of the input), and one point's work is bounded
//! (a point that needs more fails with a reason, not after minutes with "integration
//! failed").

use arrow_array::{Array, Float64Array, RecordBatch, StringArray};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use serde_json::Value;
use std::fs::File;
use std::path::Path;

mod common;
use common::{TempDir, run};

/// A table of a few rows (one batch).
fn read(path: &Path) -> RecordBatch {
    let mut reader = ParquetRecordBatchReaderBuilder::try_new(File::open(path).unwrap())
        .unwrap()
        .build()
        .unwrap();
    let b = reader.next().unwrap().unwrap();
    assert!(reader.next().is_none(), "one batch");
    b
}

fn f64_col<'a>(b: &'a RecordBatch, name: &str) -> &'a Float64Array {
    b.column_by_name(name)
        .unwrap()
        .as_any()
        .downcast_ref::<Float64Array>()
        .unwrap()
}

fn str_at(b: &RecordBatch, name: &str, row: usize) -> Option<String> {
    let c = b.column_by_name(name).unwrap();
    let c = c.as_any().downcast_ref::<StringArray>().expect("utf8");
    (!c.is_null(row)).then(|| c.value(row).to_string())
}

/// Every float of every column: finite or null.
fn assert_all_finite(b: &RecordBatch) {
    for (f, c) in b.schema().fields().iter().zip(b.columns()) {
        if let Some(c) = c.as_any().downcast_ref::<Float64Array>() {
            for i in 0..c.len() {
                assert!(
                    c.is_null(i) || c.value(i).is_finite(),
                    "{} row {i}: {}",
                    f.name(),
                    c.value(i)
                );
            }
        }
    }
}

#[test]
fn regress_integrate_with_overflowing_invariants_is_refused() {
    // Wrote infinite invariants and reported a drift of 0, with exit 0.
    let dir = TempDir::new("overflow");
    for cmd in [
        &["integrate", "--t-end", "1", "--out", "run.parquet"][..],
        &["trajectory", "--t-end", "1", "--out", "run.parquet"][..],
        &["lyapunov", "--t-end", "1", "--json"][..],
        &[
            "poincare",
            "--t-end",
            "1",
            "--plane",
            "p_c=0",
            "--out",
            "s.parquet",
        ][..],
    ] {
        let mut args = cmd.to_vec();
        args.extend(["--p", "1e200,0,0", "--l", "1e200,0,0"]);
        let o = run(dir.path(), &args);
        let err = String::from_utf8(o.stderr).unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.contains("--p, --l") && err.contains("overflow") && err.contains("finite"),
            "{err}"
        );
        assert!(o.stdout.is_empty());
        assert!(dir.entries().is_empty(), "{:?}", dir.entries());
    }
    // the largest states that can be reported are integrated as usual
    let o = run(
        dir.path(),
        &[
            "integrate",
            "--p",
            "1e150,0,0",
            "--l",
            "1e150,0,0",
            "--t-end",
            "1",
            "--samples",
            "3",
            "--out",
            "run.parquet",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let b = read(&dir.path().join("run.parquet"));
    assert_all_finite(&b);
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(out.contains("max relative drift"), "{out}");
    assert!(
        !out.to_lowercase().contains("nan") && !out.contains("inf"),
        "{out}"
    );
}

/// The body and point where `Tr C` exceeds the f64 range (`‖C‖ ≈ e^{900}`): 100 × 1 ×
/// 0.01 semiaxes, `T_c` at `1e-6` below its upper end.
const OVERFLOW_BODY: [&str; 6] = ["--a", "100", "--b", "1", "--c", "0.01"];

#[test]
fn regress_floquet_json_flags_what_it_cannot_print() {
    // Printed "trace": null (and null multipliers and cubic roots) with nothing to say
    // that they overflowed.
    let dir = TempDir::new("fq");
    let mut args = vec!["floquet", "--mode", "T_c", "--ratio", "1e-9", "--json"];
    args.extend(OVERFLOW_BODY);
    let o = run(dir.path(), &args);
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let hi = v["exists_for"][1].as_f64().unwrap();
    let ratio = (hi * (1.0 - 1e-6)).to_string();
    args[4] = &ratio;
    let o = run(dir.path(), &args);
    assert!(o.status.success());
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["mu"].as_f64().unwrap() > 709.0, "{v}"); // e^709 is the f64 limit
    assert!(v["trace"].is_null());
    let flags = v["non_finite"].as_object().expect("the nulls are flagged");
    for key in ["trace", "trace_tolerance", "multipliers", "cubic_roots"] {
        assert!(flags[key].as_str().unwrap().contains(':'), "{key}: {v}");
    }
    // every null in the object is a flagged key (or an element of one)
    for (k, x) in v.as_object().unwrap() {
        let nulls = match x {
            Value::Null => true,
            Value::Array(a) => a
                .iter()
                .flat_map(|e| e.as_array().cloned().unwrap_or_else(|| vec![e.clone()]))
                .any(|e| e.is_null()),
            _ => false,
        };
        assert!(
            !nulls || flags.contains_key(k),
            "{k} is null unflagged: {v}"
        );
    }
    // an ordinary point has nothing to flag
    let o = run(
        dir.path(),
        &["floquet", "--mode", "T_c", "--ratio", "3.9231", "--json"],
    );
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v.get("non_finite").is_none(), "{v}");
}

#[test]
fn regress_sweep_rows_are_finite_or_failed_with_their_reason() {
    // (1) Tr C beyond the f64 range was written as inf in an "ok" row: now null, the size
    // in log10_abs_trace. (2) The extreme tensor body of issue 11 ran for 5 min 20 s and
    // failed with "integration failed": now its work budget (10⁶ steps) is spent in
    // about half a second and the row says so.
    let dir = TempDir::new("rows");
    let spec = r#"
        name = "overflow"
        modes = ["T_c"]
        [body]
        a = 100.0
        b = 1.0
        c = 0.01
        [ratio]
        existence = 2
        end_points = 2
        end_min = 1e-6
    "#;
    std::fs::write(dir.path().join("overflow.toml"), spec).unwrap();
    let o = run(
        dir.path(),
        &["sweep", "overflow.toml", "--out", "o", "--threads", "1"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let b = read(&dir.path().join("o/stability.parquet"));
    assert_all_finite(&b);
    let (trace, log10) = (f64_col(&b, "trace"), f64_col(&b, "log10_abs_trace"));
    let overflowed: Vec<usize> = (0..b.num_rows()).filter(|&i| trace.is_null(i)).collect();
    assert!(!overflowed.is_empty(), "the spec reaches Tr C beyond 1e308");
    for i in overflowed {
        assert_eq!(str_at(&b, "status", i).as_deref(), Some("ok"));
        assert!(log10.value(i) > 308.0, "{}", log10.value(i));
        assert!(str_at(&b, "stability", i).is_some());
    }

    let spec = r#"
        name = "extreme"
        modes = ["T_c"]
        [body]
        m = [1, 1.0000001, 1e6]
        i = [1e-6, 1, 1e6]
        [ratio]
        values = [1.0]
    "#;
    std::fs::write(dir.path().join("extreme.toml"), spec).unwrap();
    let o = run(
        dir.path(),
        &["sweep", "extreme.toml", "--out", "e", "--threads", "1"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let b = read(&dir.path().join("e/stability.parquet"));
    assert_all_finite(&b);
    assert_eq!(str_at(&b, "status", 0).as_deref(), Some("failed"));
    let error = str_at(&b, "error", 0).unwrap();
    assert!(
        error.starts_with("work budget spent at r = 1, E = 1: 1000000 steps"),
        "{error}"
    );
    assert!(error.contains("t = ") && error.contains("h = "), "{error}");
}
