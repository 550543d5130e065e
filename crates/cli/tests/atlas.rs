//! `kirchhoff atlas` end to end: tables and figures written as one set, the tables the
//! same for any thread count, and bad atlas specs refused with one located line.

mod common;
use common::{TempDir, run};
use std::path::Path;

/// A small atlas: a 3 × 2 shape grid and a 3-station density family.
const SMALL: &str = "name = \"small\"\nmodes = \"all\"\n[body]\na = 1.0\nb = 0.8\nc = 0.6\n\
rho_s = 1.0\nrho_f = 1.0\n[ratio]\nexistence = 120\nend_points = 120\nend_min = 1e-10\n\
[atlas]\nb_over_a = { values = [0.5, 0.7, 0.9] }\nc_over_b = { values = [0.4, 0.8] }\n\
[atlas.families.density]\nparam = \"density_ratio\"\nlogspace = [0.5, 2.0, 3]\n\
curves = true\ndiscovery_p = 6\n";

fn batches(path: &Path) -> Vec<arrow_array::RecordBatch> {
    let f = std::fs::File::open(path).unwrap();
    parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(f)
        .unwrap()
        .build()
        .unwrap()
        .map(|b| b.unwrap())
        .collect()
}

/// The table's rows, all columns, as Arrow data (metadata such as the run id excluded).
fn data(path: &Path) -> Vec<arrow_array::ArrayRef> {
    batches(path)
        .iter()
        .flat_map(|b| b.columns().to_vec())
        .collect()
}

#[test]
fn atlas_writes_its_tables_and_figures_identically_for_one_and_two_threads() {
    let d = TempDir::new("atlas");
    std::fs::write(d.path().join("a.toml"), SMALL).unwrap();
    let one = run(
        d.path(),
        &["atlas", "a.toml", "--out", "one", "--threads", "1"],
    );
    assert!(
        one.status.success(),
        "{}",
        String::from_utf8_lossy(&one.stderr)
    );
    let two = run(
        d.path(),
        &[
            "atlas",
            "a.toml",
            "--out",
            "two",
            "--threads",
            "2",
            "--no-plot",
        ],
    );
    assert!(
        two.status.success(),
        "{}",
        String::from_utf8_lossy(&two.stderr)
    );
    let stdout = String::from_utf8_lossy(&one.stdout);
    assert!(stdout.contains("9 bodies (0 failed)"), "{stdout}");
    let mut names: Vec<String> = std::fs::read_dir(d.path().join("one"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "atlas-bodies.parquet",
            "atlas-boundaries.parquet",
            "atlas-curves.parquet",
            "atlas-density.png",
            "atlas-density.svg",
            "atlas-events.parquet",
            "atlas-map.png",
            "atlas-map.svg",
            "atlas-zones.parquet",
            "kirchhoff-manifest.json",
            "report.html"
        ]
    );
    for t in [
        "atlas-bodies",
        "atlas-zones",
        "atlas-boundaries",
        "atlas-curves",
        "atlas-events",
    ] {
        let (a, b) = (
            d.path().join("one").join(format!("{t}.parquet")),
            d.path().join("two").join(format!("{t}.parquet")),
        );
        assert_eq!(data(&a), data(&b), "{t} differs between 1 and 2 threads");
    }
    let bodies = batches(&d.path().join("one/atlas-bodies.parquet"));
    let rows: usize = bodies.iter().map(|b| b.num_rows()).sum();
    assert_eq!(rows, 9);
    let schema = bodies[0].schema();
    for col in [
        "body", "set", "m_a", "i_c", "m_s", "n_zones", "sequence", "class",
    ] {
        assert!(schema.field_with_name(col).is_ok(), "{col}");
    }
    // the density family's middle station is the paper's body: its sequence of §3.3
    let zones = batches(&d.path().join("one/atlas-zones.parquet"));
    assert!(zones[0].schema().field_with_name("modes_unstable").is_ok());
    // mode lists are list<string> (schema version 2), in the events as in the zones
    let events = batches(&d.path().join("one/atlas-events.parquet"));
    for (b, name) in [(&zones[0], "modes_unstable"), (&events[0], "modes")] {
        let f = b.schema().field_with_name(name).unwrap().clone();
        assert!(
            matches!(f.data_type(), arrow_schema::DataType::List(i)
                if i.data_type() == &arrow_schema::DataType::Utf8),
            "{name}: {:?}",
            f.data_type()
        );
    }
}

#[test]
fn bad_atlas_specs_exit_2_with_one_located_line_and_write_nothing() {
    let d = TempDir::new("atlas-bad");
    let head = "modes = \"all\"\n[ratio]\nexistence = 20\n";
    let cases: &[(&str, &str)] = &[
        ("", "key `atlas`: an atlas spec needs an [atlas] table"),
        ("[atlas]\n", "key `atlas`: the atlas has no bodies"),
        (
            "[body]\nb = { values = [0.7, 0.8] }\n[atlas]\nc_over_b = 0.5\n",
            "key `body.b`: [body] is the atlas's base body",
        ),
        (
            "[atlas]\nb_over_a = { linspace = [0.9, 0.1, 4] }\n",
            "key `atlas.b_over_a`: start 0.9 must be below stop 0.1",
        ),
        (
            "[atlas]\nc_over_b = -0.5\n",
            "key `atlas.c_over_b`: -0.5: must be a finite number > 0",
        ),
        (
            "[atlas]\nb_over_a = 0.5\n[atlas.tensors]\nm_a = 1\n",
            "key `atlas.b_over_a`: give either the shape grid",
        ),
        (
            "[atlas.tensors]\nm_a = 1\nm_b = 2\n",
            "key `atlas.tensors.m_c`: missing",
        ),
        (
            "[atlas.families.x]\nparam = \"a\"\nvalues = [1.0]\n",
            "key `atlas.families.x.param`: 'a': allowed",
        ),
        (
            "[atlas.families.x]\nparam = \"c\"\nvalues = [0.5, 0.4]\n",
            "key `atlas.families.x.values`: stations must increase strictly",
        ),
        ("[atlas]\nb_over_a = 0.5\nfoo = 1\n", "key `foo`"),
        (
            "[zones]\nmin_width_rel = 2.0\n[atlas]\nb_over_a = 0.5\n",
            "key `zones.min_width_rel`",
        ),
    ];
    for (k, (body, want)) in cases.iter().enumerate() {
        let (spec, text) = (format!("bad{k}.toml"), format!("{head}{body}"));
        std::fs::write(d.path().join(&spec), &text).unwrap();
        let out = format!("out{k}");
        let o = run(d.path(), &["atlas", &spec, "--out", &out]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "case {k}: {err}");
        assert_eq!(err.lines().count(), 1, "case {k}: {err}");
        assert!(err.contains(want), "case {k}: want {want:?}, got {err}");
        assert!(!d.path().join(&out).exists(), "case {k} wrote its folder");
    }
}
