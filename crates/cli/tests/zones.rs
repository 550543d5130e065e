//! The stability diagram: the paper's eleven zones (§3.3, §5), boundaries checked
//! independently, caption examples in their zones, thread-count independence, bad specs.

use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_floquet::{FloquetOptions, evaluate};
use kirchhoff_sweep::plan::Plan;
use kirchhoff_sweep::spec::SpecFile;
use kirchhoff_sweep::zones::{BoundaryKind, ZoneMap, zone_map};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

const BIN: &str = env!("CARGO_BIN_EXE_kirchhoff");

fn spec_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../sweeps/zones.toml")
}

fn map() -> &'static ZoneMap {
    static MAP: OnceLock<ZoneMap> = OnceLock::new();
    MAP.get_or_init(|| {
        let spec = SpecFile::read(&spec_path()).unwrap();
        let plan = Plan::from_spec(&spec, None).unwrap();
        zone_map(&plan, 0.01).unwrap()
    })
}

fn set(s: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = s.iter().map(|x| x.to_string()).collect();
    v.sort();
    v
}

#[test]
fn paper_eleven_zones_with_their_characters() {
    // (zone, modes present, modes unstable) from the paper: §3.3 Fig. "bifurcation"
    // caption and the zone descriptions of §4.2 and §5 ("In Zone 1, only the intermediate
    // axis tumbling modes T_b are unstable", … "In Zone 11, these two remaining flutter
    // modes are stable").
    let tumbling = ["T_a", "T_b", "T_c"];
    let expected: [(u32, &[&str], &[&str]); 11] = [
        (1, &tumbling, &["T_b"]),
        (2, &tumbling, &["T_b", "T_c"]),
        (3, &tumbling, &["T_c"]),
        (4, &tumbling, &[]),
        (5, &tumbling, &["T_c"]),
        (6, &tumbling, &["T_a", "T_c"]),
        (7, &tumbling, &["T_a", "T_b", "T_c"]),
        (8, &["T_a", "F_bc", "F_cb"], &["T_a", "F_bc", "F_cb"]),
        (9, &["T_a", "F_bc", "F_cb"], &["F_bc", "F_cb"]),
        (10, &["F_bc", "F_ac"], &["F_bc"]),
        (11, &["F_bc", "F_ac"], &[]),
    ];
    let zones: Vec<_> = map().zones.iter().filter(|z| !z.window).collect();
    assert_eq!(zones.len(), 11, "{zones:#?}");
    for (z, (n, present, unstable)) in zones.iter().zip(expected) {
        assert_eq!(z.number, n);
        let mut p = z.present.clone();
        p.sort();
        let mut u = z.unstable.clone();
        u.sort();
        assert_eq!(p, set(present), "zone {n}");
        assert_eq!(u, set(unstable), "zone {n}");
    }
    // the zones tile (0, 2 M_c) without gaps; every fine window lies inside its zone, and
    // the windows of a zone tile parts of it without overlapping
    let b = Body::paper();
    assert_eq!(zones[0].r_lo, 0.0);
    assert_eq!(zones.last().unwrap().r_hi, 2.0 * b.m_diag()[2]);
    for w in zones.windows(2) {
        assert_eq!(w[0].r_hi, w[1].r_lo);
    }
    let windows: Vec<_> = map().zones.iter().filter(|z| z.window).collect();
    for w in &windows {
        let z = zones.iter().find(|z| z.number == w.number).unwrap();
        assert!(z.r_lo <= w.r_lo && w.r_hi <= z.r_hi, "{w:?} outside {z:?}");
        assert!(w.r_hi - w.r_lo < 0.01);
    }
    for p in windows.windows(2) {
        assert!(p[0].r_hi <= p[1].r_lo);
    }
    // paper: F_bc and F_cb appear at the same ratio (2 M_a); F_ac appears where F_cb
    // disappears (2 M_b); zone 11 ends at the upper limit of a and b modes (2 M_c).
    let m = b.m_diag();
    assert_eq!(zones[7].r_lo, 2.0 * m[0]);
    assert_eq!(zones[9].r_lo, 2.0 * m[1]);
}

#[test]
fn analytic_boundaries_pass_an_independent_check() {
    // Every stability boundary: Tr C − level changes sign between r − h and r + h with
    // h = min(1e-9, a quarter of the distance to the nearest boundary of the same mode),
    // re-evaluated here at another tolerance (rtol 1e-12, not the sweep's 1e-13).
    let b = Body::paper();
    let bs = &map().boundaries;
    let mut n = 0;
    for x in bs.iter().filter(|x| x.kind == BoundaryKind::Stability) {
        let nearest = bs
            .iter()
            .filter(|o| o.mode == x.mode && o.r != x.r && o.kind == BoundaryKind::Stability)
            .map(|o| (o.r - x.r).abs())
            .fold(f64::INFINITY, f64::min);
        let h = 1e-9f64.min(0.25 * nearest);
        let mode = x.mode;
        let level = x.level.unwrap();
        let f = |r: f64| {
            evaluate(&b, mode, r, 1.0, &FloquetOptions::with_rtol(1e-12))
                .unwrap()
                .trace
                - level
        };
        let (lo, hi) = (f(x.r - h), f(x.r + h));
        assert!(
            lo.signum() != hi.signum(),
            "{} at r = {}: {lo:e}, {hi:e} (h = {h:e})",
            x.mode_name,
            x.r
        );
        assert!(x.bracket.unwrap() <= 1e-9);
        // and the sweep's own check columns agree
        assert!(x.check_below.unwrap().signum() != x.check_above.unwrap().signum());
        n += 1;
    }
    assert!(n >= 20, "{n} stability boundaries");
}

#[test]
fn paper_captions_lie_in_their_zones() {
    // Every caption example of §4–5 with a zone: r = P·P/E from its initial condition
    // (crates/sweep/src/paper/captions.json; several captions print a ratio computed from rounded
    // P·P and E, which does not change the zone) lies in the zone the caption names.
    let data: serde_json::Value =
        serde_json::from_str(kirchhoff_sweep::paper::CAPTIONS_JSON).unwrap();
    let mut n = 0;
    for e in data["entries"].as_array().unwrap() {
        let Some(zone) = e["zone"].as_u64() else {
            continue;
        };
        if e["kind"] != "initial_condition" {
            continue;
        }
        let r = e["computed"]["ratio_pp_over_e"].as_f64().unwrap();
        let printed = e["ratio"].as_f64();
        let z = map()
            .zones
            .iter()
            .find(|z| !z.window && z.r_lo <= r && r < z.r_hi)
            .unwrap();
        let label = format!("{} {}", e["figure"], e["label"]);
        // Captions whose own P·P or E do not match their initial condition beyond rounding
        // (captions.json: zone2fol (a) silver-blue, zone2fol (c) black — the doublebhomo IC
        // under a zone-2 caption —, zone5fol dark grey, zone8fol silver-blue): the printed
        // ratio, made from the printed P·P and E, lies in the named zone.
        let broken = ["p_dot_p", "energy"].iter().any(|q| {
            e["mismatch_diagnosis"][q]
                .as_str()
                .is_some_and(|d| d.contains("not explained"))
        });
        if broken {
            let rp = printed.unwrap();
            let zp = map()
                .zones
                .iter()
                .find(|z| !z.window && z.r_lo <= rp && rp < z.r_hi)
                .unwrap();
            assert_eq!(zp.number, zone as u32, "{label}: printed r = {rp}");
            continue;
        }
        assert_eq!(
            z.number, zone as u32,
            "{label}: r = {r}, printed {printed:?}, zone {}",
            z.zone
        );
        n += 1;
    }
    assert!(n >= 25, "{n} captions checked");
}

fn run(args: &[&str]) -> std::process::Output {
    Command::new(BIN).args(args).output().unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kirchhoff-zones-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn read_batches(path: &Path) -> Vec<arrow_array::RecordBatch> {
    let f = std::fs::File::open(path).unwrap();
    parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(f)
        .unwrap()
        .build()
        .unwrap()
        .map(|b| b.unwrap())
        .collect()
}

/// The JSON of the report's table `id` (the `<script type="application/json">` after it).
fn report_json(html: &str, id: &str) -> serde_json::Value {
    let open =
        format!("<script type=\"application/json\" class=\"table-data\" data-table=\"{id}\">");
    let start = html
        .find(&open)
        .unwrap_or_else(|| panic!("{id} has no JSON"))
        + open.len();
    let end = start + html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..end]).unwrap()
}

/// The report's provenance block as JSON.
fn report_kv(html: &str) -> serde_json::Value {
    let open = "<script type=\"application/json\" class=\"kv-data\">";
    let start = html.find(open).unwrap() + open.len();
    let end = start + html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..end]).unwrap()
}

/// A Parquet table's rows as the report's JSON writes them (row-major; floats as JSON
/// numbers, lists as arrays, nulls as null), read independently through arrow.
fn table_json_rows(path: &Path) -> serde_json::Value {
    use arrow_array::Array;
    use arrow_array::cast::AsArray;
    use arrow_array::types::{Float64Type, Int64Type};
    use arrow_schema::DataType;
    let mut rows = Vec::new();
    for b in read_batches(path) {
        for i in 0..b.num_rows() {
            let row: Vec<serde_json::Value> = b
                .columns()
                .iter()
                .map(|c| {
                    if c.is_null(i) {
                        return serde_json::Value::Null;
                    }
                    match c.data_type() {
                        DataType::Float64 => c.as_primitive::<Float64Type>().value(i).into(),
                        DataType::Int64 => c.as_primitive::<Int64Type>().value(i).into(),
                        DataType::Boolean => c.as_boolean().value(i).into(),
                        DataType::Utf8 => c.as_string::<i32>().value(i).into(),
                        // a list of mode names: a JSON array of strings
                        DataType::List(_) => {
                            let v = c.as_list::<i32>().value(i);
                            let v: Vec<serde_json::Value> = v
                                .as_string::<i32>()
                                .iter()
                                .map(|s| s.unwrap().into())
                                .collect();
                            v.into()
                        }
                        t => panic!("column type {t}"),
                    }
                })
                .collect();
            rows.push(serde_json::Value::Array(row));
        }
    }
    serde_json::Value::Array(rows)
}

#[test]
fn regress_tables_identical_for_one_and_two_threads() {
    let d = tmp("threads");
    let (d1, d2) = (d.join("t1"), d.join("t2"));
    let spec = spec_path();
    for (dir, t) in [(&d1, "1"), (&d2, "2")] {
        let o = run(&[
            "zones",
            spec.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "--threads",
            t,
            "--no-plot",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    for name in [
        "stability.parquet",
        "zone-boundaries.parquet",
        "zones.parquet",
    ] {
        let (a, b) = (read_batches(&d1.join(name)), read_batches(&d2.join(name)));
        assert_eq!(a, b, "{name}");
        assert!(a.iter().map(|x| x.num_rows()).sum::<usize>() > 0);
    }
    // --no-plot still writes the report, saying the figure was skipped
    let html = std::fs::read_to_string(d1.join("report.html")).unwrap();
    assert!(html.contains("<p>Figure skipped (--no-plot).</p>"));
    assert!(!html.contains("<figure") && !html.contains("<svg"));
    assert_eq!(
        report_json(&html, "t-zones")["rows"],
        table_json_rows(&d1.join("zones.parquet"))
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn zones_writes_tables_figures_and_prints_the_table() {
    let d = tmp("all");
    let o = run(&["zones", "--out", d.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("11 zones"), "{out}");
    for f in [
        "stability.parquet",
        "zone-boundaries.parquet",
        "zones.parquet",
        "zones.svg",
        "zones.png",
        "report.html",
    ] {
        assert!(d.join(f).metadata().unwrap().len() > 1000, "{f}");
    }
    // the report: the figure inline, the two tables with the Parquet tables' rows, the
    // spec (escaped) and the provenance with the tables' run id
    let html = std::fs::read_to_string(d.join("report.html")).unwrap();
    assert_eq!(html.matches("<figure").count(), 1);
    assert!(html.contains("<use href=\"#kg0-"));
    for (id, file) in [
        ("t-zones", "zones.parquet"),
        ("t-boundaries", "zone-boundaries.parquet"),
    ] {
        let rows = table_json_rows(&d.join(file));
        assert_eq!(report_json(&html, id)["rows"], rows, "{id}");
        let body = &html[html.find(&format!("id=\"{id}\"")).unwrap()..];
        let body = &body[..body.find("</table>").unwrap()];
        assert_eq!(
            body.matches("<tr>").count(),
            rows.as_array().unwrap().len() + 1,
            "{id}"
        );
    }
    let spec = std::fs::read_to_string(spec_path()).unwrap();
    assert!(
        html.contains(
            &spec
                .replace('&', "&amp;")
                .replace('<', "&lt;")
                .replace('>', "&gt;")
        )
    );
    use parquet::file::reader::{FileReader, SerializedFileReader};
    let f = std::fs::File::open(d.join("zones.parquet")).unwrap();
    let r = SerializedFileReader::new(f).unwrap();
    let meta = report_kv(&html);
    let kv = r.metadata().file_metadata().key_value_metadata().unwrap();
    for key in [
        "run_id",
        "git_commit",
        "created",
        "rtol",
        "boundary_r_tol",
        "bodies",
    ] {
        let v = kv
            .iter()
            .find(|k| k.key == key)
            .and_then(|k| k.value.clone());
        assert_eq!(meta[key].as_str(), v.as_deref(), "{key}");
        assert!(v.is_some(), "{key}");
    }
    // no temporary files left behind
    for e in std::fs::read_dir(&d).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        assert!(!name.starts_with('.'), "{name}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn sweep_global_grid_rows_in_order_with_absent_modes() {
    let d = tmp("sweep");
    let spec = d.join("s.toml");
    std::fs::write(
        &spec,
        "modes = [\"T_c\", \"F_bc\"]\n[ratio]\nlinspace = [1.0, 7.0, 13]\n",
    )
    .unwrap();
    let o = run(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        d.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let b = read_batches(&d.join("stability.parquet"));
    let rows: usize = b.iter().map(|x| x.num_rows()).sum();
    assert_eq!(rows, 26);
    let status = b[0].column_by_name("status").unwrap();
    let status = status
        .as_any()
        .downcast_ref::<arrow_array::StringArray>()
        .unwrap();
    // T_c exists for r < 2M_a = 5.29: 9 of 13; F_bc for 5.29 < r < 7.21: 4 of 13
    let absent = (0..rows).filter(|&i| status.value(i) == "absent").count();
    assert_eq!(absent, 13);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_specs_exit_2_with_location_and_write_nothing() {
    let d = tmp("bad");
    let cases: &[(&str, &str)] = &[
        (
            "energy = 1\nfoo = 2\n[ratio]\nexistence = 10\n",
            "2:1: key `foo`",
        ),
        (
            "energy = \"x\"\n[ratio]\nexistence = 10\n",
            "1:10: key `energy`",
        ),
        ("[ratio]\nvalues = []\n", "key `ratio.values`"),
        (
            "[ratio]\nlinspace = [5.0, 1.0, 10]\n",
            "key `ratio.linspace`",
        ),
        ("[ratio]\nvalues = [100.0]\n", "outside every mode's range"),
        (
            "[ratio]\nexistence = 10\n[tolerances]\nrtol = -1e-10\n",
            "key `tolerances.rtol`",
        ),
        ("energy = 0\n[ratio]\nexistence = 10\n", "key `energy`"),
        (
            "[body]\na = -1.0\n[ratio]\nexistence = 10\n",
            "key `body.a`",
        ),
        (
            "[ratio]\nexistence = 10\n[body]\nb = { linspace = [0.1, 0.2, 0] }\n",
            "key `body.b`",
        ),
        (
            "modes = [\"T_q\"]\n[ratio]\nexistence = 10\n",
            "key `modes`",
        ),
    ];
    for (k, (text, want)) in cases.iter().enumerate() {
        let spec = d.join(format!("bad{k}.toml"));
        std::fs::write(&spec, text).unwrap();
        let out = d.join(format!("out{k}"));
        let o = run(&[
            "zones",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{text}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(
            err.contains(want) && err.contains(&format!("bad{k}.toml")),
            "{text}: {err}"
        );
        assert!(!out.exists(), "{text}: output written");
    }
    // an unwritable output folder (a file where the folder should be)
    let blocker = d.join("file");
    std::fs::write(&blocker, "x").unwrap();
    let o = run(&["zones", "--out", blocker.join("sub").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--out"));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn sweep_body_grid_is_a_further_dimension() {
    // A stability atlas across shapes: b = 0.7, 0.8, 0.9 (row-major: bodies, then modes,
    // then ratios); the middle body is the paper's, and its rows equal a one-body sweep.
    let d = tmp("atlas");
    let spec = d.join("atlas.toml");
    std::fs::write(
        &spec,
        "modes = [\"T_c\"]\n[body]\nb = { linspace = [0.7, 0.9, 3] }\n[ratio]\nvalues = [1.0, 3.9231]\n",
    )
    .unwrap();
    let o = run(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        d.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let b = read_batches(&d.join("stability.parquet"));
    let rows: usize = b.iter().map(|x| x.num_rows()).sum();
    assert_eq!(rows, 6);
    let col = |n: &str| b[0].column_by_name(n).unwrap().clone();
    let bi = col("body_index");
    let bi = bi
        .as_any()
        .downcast_ref::<arrow_array::Int64Array>()
        .unwrap();
    assert_eq!(bi.values().to_vec(), vec![0, 0, 1, 1, 2, 2]);
    let tr = col("trace");
    let tr = tr
        .as_any()
        .downcast_ref::<arrow_array::Float64Array>()
        .unwrap();
    let body = Body::paper();
    let tc = Mode::parse("T_c", &body).unwrap();
    for (k, r) in [(2usize, 1.0), (3, 3.9231)] {
        let res = evaluate(&body, tc, r, 1.0, &FloquetOptions::with_rtol(1e-10)).unwrap();
        assert_eq!(tr.value(k), res.trace);
    }
    // the shapes differ: the traces of the three bodies at r = 1 are distinct
    assert!(tr.value(0) != tr.value(2) && tr.value(2) != tr.value(4));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn regress_zone_diagram_formats() {
    // --format chooses the diagram's files (default svg,png); the SVG is the same file
    // whatever else is asked for; the PDF is a PDF (its content: kirchhoff-figures' tests)
    let d = tmp("formats");
    let (a, b) = (d.join("a"), d.join("b"));
    let o = run(&["zones", "--out", a.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = run(&[
        "zones",
        "--out",
        b.to_str().unwrap(),
        "--format",
        "pdf, svg",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(a.join("zones.png").is_file() && !a.join("zones.pdf").exists());
    assert!(!b.join("zones.png").exists());
    let svg = |dir: &Path| std::fs::read(dir.join("zones.svg")).unwrap();
    assert_eq!(svg(&a), svg(&b));
    assert!(
        std::fs::read(b.join("zones.pdf"))
            .unwrap()
            .starts_with(b"%PDF-")
    );
    // a bad list: exit code 2, one line naming --format, nothing written
    for bad in ["svg,jpg", "pdf,svg,pdf", ""] {
        let c = d.join("c");
        let o = run(&["zones", "--out", c.to_str().unwrap(), "--format", bad]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{bad:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{bad:?}: {err}");
        assert!(err.contains("--format: '"), "{bad:?}: {err}");
        assert!(!c.exists(), "{bad:?}");
    }
    let _ = std::fs::remove_dir_all(&d);
}
