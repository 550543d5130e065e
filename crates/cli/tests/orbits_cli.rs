//! `kirchhoff orbit continue` and `kirchhoff orbits` end to end: the Zone 2 family from a
//! planar mode's boundary (JSON and its tables), the zone diagram's two tables, and bad
//! input refused with one line naming the argument (exit 2, no partial output).

mod common;
use common::{TempDir, run};

fn rows(path: &std::path::Path) -> (usize, Vec<String>) {
    let f = std::fs::File::open(path).unwrap();
    let batches: Vec<_> = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(f)
        .unwrap()
        .build()
        .unwrap()
        .map(|b| b.unwrap())
        .collect();
    let names = batches[0]
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    (batches.iter().map(|b| b.num_rows()).sum(), names)
}

#[test]
fn orbit_continue_at_a_boundary_follows_the_zone_two_family() {
    let d = TempDir::new("orbit-continue");
    let out = run(
        d.path(),
        &[
            "orbit",
            "continue",
            "--from-mode",
            "T_c",
            "--at-boundary",
            "2.2705",
            "--out",
            "fam.parquet",
            "--events",
            "ev.parquet",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let f = &v["families"][0];
    assert_eq!(f["family"], "T_c/branch_point@2.2705339691", "{v}");
    let e = &f["events"][0];
    assert_eq!(
        (e["kind"].as_str(), e["planar_mode"].as_str()),
        (Some("fold"), Some("T_b"))
    );
    // T_b's zone boundary (crates/floquet/src/orbit/tests_continuation.rs)
    assert!(
        (e["r"].as_f64().unwrap() - 2.3608449066).abs() < 1e-9,
        "{e}"
    );
    let n = f["points"].as_u64().unwrap() as usize;
    let (r, cols) = rows(&d.path().join("fam.parquet"));
    assert_eq!(r, n);
    for c in [
        "family",
        "point",
        "r",
        "period",
        "p_a",
        "l_c",
        "pair_sum",
        "stability",
        "residual",
        "closure",
    ] {
        assert!(cols.iter().any(|x| x == c), "{c} in {cols:?}");
    }
    // the event and the stop row
    assert_eq!(rows(&d.path().join("ev.parquet")).0, 2);
}

#[test]
fn orbits_writes_the_families_and_events_of_the_zone_diagram() {
    let d = TempDir::new("orbits");
    let out = run(d.path(), &["orbits", "--out", "dia", "--max-points", "60"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (n, cols) = rows(&d.path().join("dia/orbits.parquet"));
    assert!(n > 6 * 50, "{n}");
    assert!(cols.iter().any(|c| c == "planar_amplitude"));
    let (m, _) = rows(&d.path().join("dia/orbit-events.parquet"));
    assert!(m >= 6, "{m}");
    let svg = std::fs::read_to_string(d.path().join("dia/orbit-branches.svg")).unwrap();
    assert!(
        svg.starts_with("<svg") && svg.contains("T_c"),
        "{}",
        &svg[..svg.len().min(200)]
    );
}

#[test]
fn orbit_continue_bad_input_is_one_line_naming_the_argument() {
    let d = TempDir::new("orbit-continue-bad");
    for (args, arg) in [
        (
            vec!["--from-mode", "T_c", "--at-boundary", "3.0"],
            "--at-boundary",
        ),
        (vec!["--from-mode", "T_x"], "--from-mode"),
        (vec!["--from-mode", "T_c", "--r", "9"], "--r"),
        (vec!["--preset", "zone2fol:adarkgrey"], "--section"),
        (
            vec![
                "--preset",
                "zone2fol:adarkgrey",
                "--section",
                "p_b=0",
                "--towards",
                "sideways",
            ],
            "--towards",
        ),
        (
            vec![
                "--p",
                "1,2,3",
                "--l",
                "0,0,1",
                "--section",
                "p_a=50",
                "--out",
                "x.parquet",
            ],
            "--section",
        ),
        (vec!["--from-mode", "T_c", "--ds", "-1"], "--ds"),
    ] {
        let mut a = vec!["orbit", "continue"];
        a.extend(args);
        let out = run(d.path(), &a);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{a:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{a:?}: {err}");
        assert!(err.contains(arg), "{a:?}: {err}");
        assert!(out.stdout.is_empty(), "{a:?}");
    }
    assert!(!d.path().join("x.parquet").exists());
}
