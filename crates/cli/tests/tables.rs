//! The tables read naturally (issue 25, "Tables"): mode lists are Arrow
//! `list<string>` (the empty list for none, shown `none` in the report), every row of a
//! body-grid sweep carries its body, and every table the command line writes carries
//! the schema version in its metadata.

mod common;
use arrow_array::cast::AsArray;
use arrow_array::types::Int64Type;
use arrow_array::{Array, RecordBatch};
use arrow_schema::DataType;
use common::{TempDir, floats, ok};
use kirchhoff_dynamics::{Body, Ellipsoid};
use kirchhoff_sweep::schema::{SCHEMA_VERSION, SCHEMA_VERSION_KEY};
use std::path::{Path, PathBuf};

fn batches(path: &Path) -> Vec<RecordBatch> {
    let f = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(f)
        .unwrap()
        .build()
        .unwrap()
        .map(|b| b.unwrap())
        .collect()
}

/// The list column `name` of a table (one list of strings per row).
fn lists(path: &Path, name: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for b in batches(path) {
        let c = b.column_by_name(name).unwrap();
        let c = c
            .as_list_opt::<i32>()
            .unwrap_or_else(|| panic!("{name}: {:?}, not a list", c.data_type()));
        assert_eq!(c.null_count(), 0, "{name}");
        for k in 0..c.len() {
            let v = c.value(k);
            out.push(
                v.as_string::<i32>()
                    .iter()
                    .map(|s| s.unwrap().to_string())
                    .collect(),
            );
        }
    }
    out
}

#[test]
fn regress_zone_mode_lists_are_lists_of_strings_and_none_is_shown() {
    // were comma-joined strings, "" for none, which the report showed as a blank cell
    let d = TempDir::new("tables-lists");
    ok(d.path(), &["zones", "--out", "out"]);
    let zones = d.path().join("out/zones.parquet");
    let b = &batches(&zones)[0];
    for name in ["modes_present", "modes_unstable", "modes_unknown"] {
        let f = b.schema().field_with_name(name).unwrap().clone();
        let DataType::List(item) = f.data_type() else {
            panic!("{name}: {:?}", f.data_type())
        };
        assert_eq!(item.data_type(), &DataType::Utf8, "{name}");
        assert!(!f.is_nullable(), "{name}");
    }
    let present = lists(&zones, "modes_present");
    let unstable = lists(&zones, "modes_unstable");
    // the paper's zone 1 (§3.3): T_a, T_b, T_c present, T_b unstable
    assert_eq!(present[0], ["T_a", "T_b", "T_c"]);
    assert_eq!(unstable[0], ["T_b"]);
    // a zone where modes exist and none is unstable has the empty list
    let stable = (0..present.len())
        .filter(|&k| !present[k].is_empty() && unstable[k].is_empty())
        .count();
    assert!(stable > 0, "{unstable:?}");
    // every point of the paper's body evaluates: no list of unknown modes has an entry
    assert!(lists(&zones, "modes_unknown").iter().all(Vec::is_empty));
    // the report's zone table shows the empty list as "none"
    let html = std::fs::read_to_string(d.path().join("out/report.html")).unwrap();
    let table = &html[html.find("id=\"t-zones\"").unwrap()..];
    let table = &table[..table.find("</table>").unwrap()];
    assert!(table.contains("<td>none</td>"), "{table}");
    assert!(
        table.contains("<td>T_a, T_b, T_c</td><td>T_b</td>"),
        "{table}"
    );
    assert!(!table.contains("<td></td>"), "{table}");
}

#[test]
fn invariant_body_grid_rows_carry_their_bodies_bitwise() {
    let d = TempDir::new("tables-bodies");
    // a 3 × 2 grid over b and rho_s (row major: b outer); values given, so the spec's
    // numbers are the truth, bitwise
    let bs = [0.7, 0.85, 0.9];
    let rhos = [0.5, 2.0];
    std::fs::write(
        d.path().join("grid.toml"),
        "modes = [\"T_c\", \"T_a\"]\n[body]\nb = { values = [0.7, 0.85, 0.9] }\n\
         rho_s = { values = [0.5, 2.0] }\n[ratio]\nvalues = [1.0, 1.5]\n",
    )
    .unwrap();
    ok(d.path(), &["sweep", "grid.toml", "--out", "g"]);
    let b = batches(&d.path().join("g/stability.parquet"));
    let index: Vec<i64> = b
        .iter()
        .flat_map(|b| {
            let c = b.column_by_name("body_index").unwrap();
            c.as_primitive::<Int64Type>().values().to_vec()
        })
        .collect();
    assert_eq!(index.len(), 6 * 2 * 2);
    let cols = [
        "a", "b", "c", "rho_s", "rho_f", "m_a", "m_b", "m_c", "i_a", "i_b", "i_c",
    ];
    let values: Vec<Vec<Option<f64>>> = cols.iter().map(|n| floats(&b, n)).collect();
    // the body columns follow body_index
    let names: Vec<String> = b[0]
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    let at = names.iter().position(|n| n == "body_index").unwrap();
    assert_eq!(names[at + 1..at + 12], cols.map(String::from));
    for (row, &k) in index.iter().enumerate() {
        let k = k as usize;
        let e = Ellipsoid {
            b: bs[k / 2],
            rho_s: rhos[k % 2],
            ..Ellipsoid::PAPER
        };
        let body = Body::ellipsoid(e).unwrap();
        let (m, i) = (body.m_diag(), body.i_diag());
        let want = [
            e.a, e.b, e.c, e.rho_s, e.rho_f, m[0], m[1], m[2], i[0], i[1], i[2],
        ];
        for (c, w) in want.iter().enumerate() {
            assert_eq!(
                values[c][row].map(f64::to_bits),
                Some(w.to_bits()),
                "row {row} (body {k}): {}",
                cols[c]
            );
        }
    }
    // a body given by its tensors: no ellipsoid (nulls), the tensors as given
    std::fs::write(
        d.path().join("tensors.toml"),
        "modes = [\"T_c\"]\n[body]\nm = [2.6, 2.9, 3.6]\ni = [0.43, 0.64, 0.68]\n\
         [ratio]\nvalues = [1.0]\n",
    )
    .unwrap();
    ok(d.path(), &["sweep", "tensors.toml", "--out", "t"]);
    let b = batches(&d.path().join("t/stability.parquet"));
    for n in ["a", "b", "c", "rho_s", "rho_f"] {
        assert_eq!(floats(&b, n), [None], "{n}");
    }
    let want = [2.6, 2.9, 3.6, 0.43, 0.64, 0.68];
    for (n, w) in cols[5..].iter().zip(want) {
        assert_eq!(floats(&b, n), [Some(w)], "{n}");
    }
}

/// Every `.parquet` file under `dir`, recursively.
fn parquet_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(parquet_files(&p));
        } else if p.extension().is_some_and(|x| x == "parquet") {
            out.push(p);
        }
    }
    out.sort();
    out
}

#[test]
fn invariant_every_table_the_command_line_writes_has_the_schema_version() {
    let d = TempDir::new("tables-version");
    let p = d.path();
    std::fs::write(
        p.join("z.toml"),
        "modes = [\"T_c\"]\n[ratio]\nexistence = 20\nend_points = 4\n",
    )
    .unwrap();
    std::fs::write(
        p.join("a.toml"),
        "modes = \"all\"\n[ratio]\nexistence = 20\nend_points = 4\n\
         [atlas]\nb_over_a = { values = [0.6, 0.9] }\n",
    )
    .unwrap();
    std::fs::write(
        p.join("e.toml"),
        "t_end = 1.0\nsamples = 3\nlyapunov = false\n[[member]]\np = \"1,0,0\"\nl = \"0,0,1\"\n",
    )
    .unwrap();
    let runs: [&[&str]; 10] = [
        &["zones", "z.toml", "--out", "zones", "--no-plot"],
        &["sweep", "z.toml", "--out", "sweep"],
        &[
            "sweep", "z.toml", "--out", "shards", "--shards", "2", "--shard", "0-1",
        ],
        &["atlas", "a.toml", "--out", "atlas", "--no-plot"],
        &[
            "pure",
            "--axis",
            "a",
            "--range",
            "0,1,5",
            "--out",
            "pure.parquet",
        ],
        &["integrate", "--t-end", "1", "--out", "integrate.parquet"],
        &["trajectory", "--t-end", "1", "--out", "trajectory.parquet"],
        &[
            "poincare",
            "--t-end",
            "20",
            "--plane",
            "p_c=0",
            "--out",
            "poincare.parquet",
        ],
        &["ensemble", "e.toml", "--out", "ensemble"],
        &[
            "orbit",
            "continue",
            "--from-mode",
            "T_c",
            "--at-boundary",
            "2.2705",
            "--out",
            "orbit.parquet",
        ],
    ];
    let state = ["--p", "1,0,0.1", "--l", "0.1,0.2,1"];
    for args in runs {
        let mut args = args.to_vec();
        if ["integrate", "trajectory", "poincare"].contains(&args[0]) {
            args.extend(state);
        }
        ok(p, &args);
    }
    let files = parquet_files(p);
    let names: Vec<String> = files
        .iter()
        .map(|f| f.strip_prefix(p).unwrap().display().to_string())
        .collect();
    for want in [
        "zones/stability.parquet",
        "zones/zones.parquet",
        "zones/zone-boundaries.parquet",
        "sweep/stability.parquet",
        "atlas/atlas-bodies.parquet",
        "atlas/atlas-zones.parquet",
        "atlas/atlas-boundaries.parquet",
        "pure.parquet",
        "integrate.parquet",
        "trajectory.parquet",
        "poincare.parquet",
        "orbit.parquet",
    ] {
        assert!(names.iter().any(|n| n == want), "{want} not in {names:?}");
    }
    assert!(
        names.iter().any(|n| n.starts_with("ensemble/")),
        "{names:?}"
    );
    assert!(names.iter().any(|n| n.starts_with("shards/")), "{names:?}");
    for f in &files {
        let r = std::fs::File::open(f).unwrap();
        let meta = parquet::file::reader::SerializedFileReader::new(r).unwrap();
        use parquet::file::reader::FileReader;
        let kv = meta
            .metadata()
            .file_metadata()
            .key_value_metadata()
            .cloned();
        let versions: Vec<Option<String>> = kv
            .unwrap_or_default()
            .into_iter()
            .filter(|k| k.key == SCHEMA_VERSION_KEY)
            .map(|k| k.value)
            .collect();
        assert_eq!(
            versions,
            [Some(SCHEMA_VERSION.to_string())],
            "{}",
            f.display()
        );
    }
}
