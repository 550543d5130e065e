//! `kirchhoff orbit find` end to end: the JSON report and the one-row table of a
//! periodic orbit, and bad input refused with one line naming the argument (exit 2).

mod common;
use common::{TempDir, run, usage_error};

#[test]
fn orbit_find_prints_the_orbit_and_writes_one_row() {
    let d = TempDir::new("orbit");
    let out = run(
        d.path(),
        &[
            "orbit",
            "find",
            "--p",
            "1e-4,1.6483,-1.6979",
            "--l",
            "-1e-4,0.3068,0.2976",
            "--section",
            "p_a=0",
            "--pp",
            "5.6",
            "--energy",
            "1",
            "--lp",
            "0",
            "--out",
            "orbit.parquet",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // the non-planar elliptic orbit of the library's tests (period 7.5895471258)
    assert!(
        (v["period"].as_f64().unwrap() - 7.5895471258).abs() < 1e-9,
        "{v}"
    );
    assert_eq!(v["stability"], "elliptic");
    assert!(v["residual"]["closure"].as_f64().unwrap() <= 1e-10);
    assert!(
        v["trivial_multipliers"]["distance_from_1"]
            .as_f64()
            .unwrap()
            <= 1e-10
    );
    let f = std::fs::File::open(d.path().join("orbit.parquet")).unwrap();
    let batches: Vec<_> = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(f)
        .unwrap()
        .build()
        .unwrap()
        .map(|b| b.unwrap())
        .collect();
    assert_eq!(batches.iter().map(|b| b.num_rows()).sum::<usize>(), 1);
    let schema = batches[0].schema();
    for col in [
        "period",
        "p_a",
        "l_c",
        "pair_sum",
        "trivial_distance",
        "stability",
    ] {
        assert!(schema.column_with_name(col).is_some(), "{col}");
    }
}

#[test]
fn orbit_find_bad_input_is_one_line_naming_the_argument() {
    let d = TempDir::new("orbit-bad");
    for (args, arg) in [
        (
            vec!["--p", "0,1,0", "--l", "0,0,1", "--section", "p_a=100"],
            "--section",
        ),
        (
            vec!["--p", "0,1,0", "--l", "0,0,1", "--section", "p_x=0"],
            "--section",
        ),
        (vec!["--preset", "nosuch", "--section", "p_a=0"], "--preset"),
        (
            vec![
                "--p",
                "0,1,0",
                "--l",
                "1,0,1",
                "--section",
                "p_a=0",
                "--rtol",
                "1",
            ],
            "--rtol",
        ),
        (
            vec![
                "--p",
                "0,1,0",
                "--l",
                "1,0,1",
                "--section",
                "p_a=0",
                "--period",
                "-1",
            ],
            "--period",
        ),
    ] {
        let mut a = vec!["orbit", "find"];
        a.extend(args);
        let out = usage_error(d.path(), &a, arg);
        assert!(out.stdout.is_empty(), "{a:?}");
    }
    // Newton that does not converge is a numerical failure, not bad input (issue 27,
    // item 12: this case was a usage error, exit 2): exit 1, one line saying where the
    // search started
    let a = [
        "orbit",
        "find",
        "--p",
        "0.6,1.4,1.2",
        "--l",
        "0.3,-0.2,0.5",
        "--section",
        "p_a=0",
        "--max-iterations",
        "2",
        "--out",
        "x.parquet",
    ];
    let out = run(d.path(), &a);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("--p, --l"), "{err}");
    assert!(out.stdout.is_empty());
    // no partial output for the failed run with --out
    assert!(!d.path().join("x.parquet").exists());
}
