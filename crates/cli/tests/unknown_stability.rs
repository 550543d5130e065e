//! Failed points are never counted as stable (issue 27, item 4), end to end: `kirchhoff
//! zones` on a body whose `T_c` and `F_cb` points all spend the work budget says their
//! stability is unknown (zones.parquet's `modes_unknown`, the zone table, warnings on
//! stderr and in report.html, never "No warnings"), and `kirchhoff atlas` gives such a
//! body `status = partial` with its warnings counted and no structure class.

mod common;
use arrow_array::{Array, Int64Array, ListArray, StringArray};
use common::{TempDir, run, stderr, stdout};
use std::path::Path;

/// The extreme tensor body of issue 11 (tests/work_budget.rs): every point of `T_c` and
/// `F_cb` spends the work budget (10⁶ steps) and fails; the other modes evaluate.
const EXTREME: &str = "name = \"budget\"\nmodes = \"all\"\n[body]\nm = [1, 1.0000001, 1e6]\n\
i = [1e-6, 1, 1e6]\n[ratio]\nexistence = 3\nend_points = 1\nend_min = 1e-3\n";

/// The same body as an atlas's one tensor body (the base body stays the default
/// ellipsoid).
const EXTREME_ATLAS: &str = "name = \"budget\"\nmodes = \"all\"\n[ratio]\nexistence = 3\n\
end_points = 1\nend_min = 1e-3\n[atlas.tensors]\nm_a = 1\nm_b = 1.0000001\nm_c = 1e6\n\
i_a = 1e-6\ni_b = 1\ni_c = 1e6\n";

fn batches(path: &Path) -> Vec<arrow_array::RecordBatch> {
    let f = std::fs::File::open(path).unwrap();
    parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(f)
        .unwrap()
        .build()
        .unwrap()
        .map(|b| b.unwrap())
        .collect()
}

/// A string column of a one-batch table (nulls as `None`), or a list of strings (each
/// list comma joined).
fn strings(path: &Path, name: &str) -> Vec<Option<String>> {
    let b = &batches(path)[0];
    let c = b.column_by_name(name).unwrap();
    if let Some(l) = c.as_any().downcast_ref::<ListArray>() {
        return (0..l.len())
            .map(|k| {
                let v = l.value(k);
                let v = v.as_any().downcast_ref::<StringArray>().unwrap();
                let items: Vec<&str> = v.iter().map(|s| s.unwrap()).collect();
                Some(items.join(","))
            })
            .collect();
    }
    let c = c.as_any().downcast_ref::<StringArray>().unwrap();
    (0..c.len())
        .map(|k| (!c.is_null(k)).then(|| c.value(k).to_string()))
        .collect()
}

#[test]
fn fault_zones_with_failed_points_say_the_stability_is_unknown_and_warn() {
    let d = TempDir::new("unknown-zones");
    std::fs::write(d.path().join("budget.toml"), EXTREME).unwrap();
    let o = run(d.path(), &["zones", "budget.toml", "--out", "out"]);
    // the tables are written: exit 0, with the warnings on stderr
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let err = stderr(&o);
    for mode in ["T_c", "F_cb"] {
        assert!(
            err.contains(&format!("warning: {mode}: stability unknown for r in [")),
            "{err}"
        );
    }
    assert!(err.contains("work budget spent"), "{err}");
    assert!(
        !err.contains("warning: T_b") && !err.contains("warning: T_a"),
        "{err}"
    );
    // the zone table on stdout marks the unknown modes with `?`
    let out = stdout(&o);
    assert!(out.contains("T_c?") && out.contains("F_cb?"), "{out}");
    // zones.parquet: every zone where T_c exists lists it as unknown, never unstable
    let zones = d.path().join("out/zones.parquet");
    let present = strings(&zones, "modes_present");
    let unstable = strings(&zones, "modes_unstable");
    let unknown = strings(&zones, "modes_unknown");
    let mut with_tc = 0;
    for (k, ((p, u), q)) in present.iter().zip(&unstable).zip(&unknown).enumerate() {
        let (p, u, q) = (
            p.as_deref().unwrap(),
            u.as_deref().unwrap(),
            q.as_deref().unwrap(),
        );
        for mode in ["T_c", "F_cb"] {
            let has = |s: &str| s.split(',').any(|m| m == mode);
            assert_eq!(has(p), has(q), "zone {k}: present {p}, unknown {q}");
            assert!(!has(u), "zone {k}: unstable {u}");
        }
        with_tc += usize::from(p.split(',').any(|m| m == "T_c"));
        assert!(
            q.split(',')
                .all(|m| m.is_empty() || m == "T_c" || m == "F_cb"),
            "{q}"
        );
    }
    assert!(with_tc > 0);
    // report.html: the warnings listed, the map called partial
    let html = std::fs::read_to_string(d.path().join("out/report.html")).unwrap();
    assert!(!html.contains("No warnings"), "the report says no warnings");
    assert!(html.contains("T_c: stability unknown for r in ["));
    assert!(html.contains("F_cb: stability unknown for r in ["));
    assert!(html.contains("Partial map"));
    assert!(html.contains("modes_unknown"));
    assert!(d.path().join("out/zones.svg").is_file());
}

#[test]
fn fault_an_atlas_body_with_failed_points_is_partial() {
    let d = TempDir::new("unknown-atlas");
    let spec = EXTREME_ATLAS.to_string();
    std::fs::write(d.path().join("atlas.toml"), spec).unwrap();
    let o = run(
        d.path(),
        &["atlas", "atlas.toml", "--out", "out", "--no-plot"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("warning: body 0: T_c: stability unknown"));
    let out = stdout(&o);
    assert!(out.contains("1 bodies (0 failed, 1 partial"), "{out}");
    let bodies = d.path().join("out/atlas-bodies.parquet");
    assert_eq!(strings(&bodies, "status"), [Some("partial".to_string())]);
    assert_eq!(strings(&bodies, "class"), [None]);
    assert_eq!(strings(&bodies, "canonical_sequence"), [None]);
    let seq = strings(&bodies, "sequence")[0].clone().unwrap();
    assert!(seq.contains("T_c?"), "{seq}");
    let b = &batches(&bodies)[0];
    let n = b.column_by_name("n_warnings").unwrap();
    let n = n.as_any().downcast_ref::<Int64Array>().unwrap();
    assert!(n.value(0) >= 2, "n_warnings = {}", n.value(0));
    let zones = d.path().join("out/atlas-zones.parquet");
    assert!(
        strings(&zones, "modes_unknown")
            .iter()
            .any(|s| s.as_deref().is_some_and(|s| s.contains("T_c")))
    );
    let html = std::fs::read_to_string(d.path().join("out/report.html")).unwrap();
    assert!(!html.contains("No warnings"), "the report says no warnings");
    assert!(html.contains("body 0: T_c: stability unknown"));
    assert!(html.contains("1 partial"));
}
