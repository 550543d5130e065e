//! `kirchhoff orbit continue` and `kirchhoff orbits` end to end: the Zone 2 family from a
//! planar mode's boundary (JSON and its tables), the zone diagram's two tables, and bad
//! input refused with one line naming the argument (exit 2, no partial output).

mod common;
use common::{TempDir, run, usage_error};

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
    let out = run(d.path(), &["orbits", "--out", "dia"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (n, cols) = rows(&d.path().join("dia/orbits.parquet"));
    assert!(n > 6 * 100, "{n}");
    assert!(cols.iter().any(|c| c == "planar_amplitude"));
    let (m, _) = rows(&d.path().join("dia/orbit-events.parquet"));
    assert!(m >= 6, "{m}");
    let svg = std::fs::read_to_string(d.path().join("dia/orbit-branches.svg")).unwrap();
    assert!(
        svg.starts_with("<svg") && svg.contains("T_c") && svg.trim_end().ends_with("</svg>"),
        "{}",
        &svg[..svg.len().min(200)]
    );
    // the zone numbers of the zone map along the top (zones.parquet of `kirchhoff zones`
    // numbers the paper body's zones 1 … 11)
    for z in ["1", "2", "7", "11"] {
        assert!(
            svg.contains(&format!("fill=\"#3C3C78\">\n{z}\n</text>")),
            "zone {z}"
        );
    }
    // the L-space views: the orbit (black, 3 px) and three nearby trajectories
    for (file, plane, zone) in [
        ("orbit-zone2.svg", ("L_b", "L_c"), "Zone 2"),
        ("orbit-zone7.svg", ("L_a", "L_b"), "Zone 7"),
    ] {
        let v = std::fs::read_to_string(d.path().join("dia").join(file)).unwrap();
        assert!(
            v.starts_with("<svg") && v.trim_end().ends_with("</svg>"),
            "{file}"
        );
        assert!(v.contains(zone) && v.contains("periodic orbit"), "{file}");
        assert!(v.contains(plane.0) && v.contains(plane.1), "{file}");
        let black = v.matches("<polyline").count();
        assert!(black >= 4, "{file}: {black} polylines");
        assert!(
            v.contains("stroke=\"#000000\" stroke-width=\"3\" points="),
            "{file}: no orbit path"
        );
        // (the Okabe–Ito orange, bluish green and vermillion of kirchhoff_figures::style)
        for c in ["#E69F00", "#009E73", "#D55E00"] {
            assert!(
                v.contains(&format!("stroke=\"{c}\" stroke-width=\"1\" points=")),
                "{file}: {c}"
            );
        }
    }
    let out_s = String::from_utf8_lossy(&out.stdout);
    // the orbits drawn close when re-integrated (independent of the shooting): closure
    // printed as `closure 1.2e-9`, required below 1e-6 (1e4 × the tolerance 1e-10)
    for line in out_s.lines().filter(|l| l.starts_with("orbit-zone")) {
        let c: f64 = line.rsplit(' ').next().unwrap().parse().unwrap();
        assert!(c < 1e-6, "{line}");
        assert!(line.contains("elliptic"), "{line}");
    }
    assert_eq!(
        out_s
            .lines()
            .filter(|l| l.starts_with("orbit-zone"))
            .count(),
        2,
        "{out_s}"
    );
    let html = std::fs::read_to_string(d.path().join("dia/orbits-report.html")).unwrap();
    assert_eq!(html.matches("<figure").count(), 3);
    for id in ["t-views", "t-families", "t-events"] {
        assert!(html.contains(id), "{id}");
    }
    // no zones report in this folder: no link to it
    assert!(!html.contains("href=\"report.html\""));
}

#[test]
fn the_zones_report_links_to_the_orbits_report_of_its_folder() {
    let d = TempDir::new("orbits-link");
    let out = run(
        d.path(),
        &["orbits", "--out", "res", "--max-points", "20", "--no-plot"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(d.path().join("res/orbits-report.html").is_file());
    assert!(!d.path().join("res/orbit-zone2.svg").exists());
    let out = run(d.path(), &["zones", "--out", "res", "--no-plot"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let html = std::fs::read_to_string(d.path().join("res/report.html")).unwrap();
    assert!(html.contains("<a href=\"orbits-report.html\">"), "no link");
    // and a zones report alone has none
    let out = run(d.path(), &["zones", "--out", "alone", "--no-plot"]);
    assert!(out.status.success());
    let html = std::fs::read_to_string(d.path().join("alone/report.html")).unwrap();
    assert!(!html.contains("orbits-report.html"));
}

#[test]
fn orbits_bad_input_is_one_line_and_writes_nothing() {
    let d = TempDir::new("orbits-bad");
    std::fs::write(
        d.path().join("grid.toml"),
        "name = \"g\"\nmodes = \"all\"\n[ratio]\nvalues = [1.0, 2.0]\n",
    )
    .unwrap();
    for (args, arg) in [
        (vec!["--segments", "0"], "--segments"),
        (vec!["--edge", "0.7"], "edge"),
        (vec!["grid.toml"], "existence"),
    ] {
        let mut a = vec!["orbits", "--out", "bad"];
        a.extend(args);
        usage_error(d.path(), &a, arg);
        assert!(!d.path().join("bad").exists(), "{a:?}");
    }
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
        let out = usage_error(d.path(), &a, arg);
        assert!(out.stdout.is_empty(), "{a:?}");
    }
    assert!(!d.path().join("x.parquet").exists());
}
