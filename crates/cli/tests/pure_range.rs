//! `kirchhoff pure --range`: the pure-mode eigenvalues over a grid of L/P.

use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_kirchhoff");

#[test]
fn paper_pure_mode_sweep_table_and_figure() {
    let d = std::env::temp_dir().join(format!("kirchhoff-pure-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let (out, plot) = (d.join("pure.parquet"), d.join("pure.svg"));
    let o = Command::new(BIN)
        .args(["pure", "--axis", "all", "--range", "0,2,201"])
        .args([
            "--out",
            out.to_str().unwrap(),
            "--plot",
            plot.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(plot.metadata().unwrap().len() > 1000);
    let f = std::fs::File::open(&out).unwrap();
    let batches: Vec<_> = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(f)
        .unwrap()
        .build()
        .unwrap()
        .map(|b| b.unwrap())
        .collect();
    let rows: usize = batches.iter().map(|b| b.num_rows()).sum();
    assert_eq!(rows, 3 * 201);
    let b = &batches[0];
    let col = |n: &str| {
        b.column_by_name(n)
            .unwrap()
            .as_any()
            .downcast_ref::<arrow_array::Float64Array>()
            .unwrap()
            .clone()
    };
    let (ratio, max_re, diff) = (
        col("l_over_p"),
        col("max_re_lambda"),
        col("closed_vs_numeric"),
    );
    let axis = b.column_by_name("axis").unwrap();
    let axis = axis
        .as_any()
        .downcast_ref::<arrow_array::StringArray>()
        .unwrap();
    // paper §3.1: b always unstable, c always (marginally) stable, a unstable below the
    // critical L/P = 0.4235 and stable above; closed form equals faer's eigenvalues.
    for i in 0..b.num_rows() {
        assert!(diff.value(i) < 1e-9, "row {i}");
        let (r, m) = (ratio.value(i), max_re.value(i));
        match axis.value(i) {
            "b" => assert!(m > 0.1),
            "c" => assert!(m < 1e-9),
            "a" if r < 0.42 => assert!(m > 1e-3, "a at {r}: {m}"),
            "a" if r > 0.43 => assert!(m < 1e-9, "a at {r}: {m}"),
            _ => {}
        }
    }
    // bad range: one line, exit 2, nothing written
    let bad = d.join("bad.parquet");
    let o = Command::new(BIN)
        .args([
            "pure",
            "--axis",
            "a",
            "--range",
            "2,1,10",
            "--out",
            bad.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&o.stderr)
            .trim_end()
            .lines()
            .count(),
        1
    );
    assert!(!bad.exists());
    let _ = std::fs::remove_dir_all(&d);
}
