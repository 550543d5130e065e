//! `kirchhoff atlas` end to end: tables and figures written as one set, the tables the
//! same for any thread count, and bad atlas specs refused with one located line.

mod common;
use common::{TempDir, floats, run};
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

/// A 3 × 3 shape grid around the paper's body with its structure diagram (one discovery
/// line per axis, both through the paper's body).
const STRUCTURE: &str = "name = \"structure\"\nmodes = \"all\"\n[body]\na = 1.0\nb = 0.8\n\
c = 0.6\nrho_s = 1.0\nrho_f = 1.0\n[ratio]\nexistence = 150\nend_points = 150\n\
end_min = 1e-10\n[atlas]\nb_over_a = { values = [0.7, 0.8, 0.9] }\n\
c_over_b = { values = [0.6, 0.75, 0.9] }\n[atlas.structure]\nlines = 1\ndiscovery_p = 16\n";

fn strings(b: &[arrow_array::RecordBatch], name: &str) -> Vec<Option<String>> {
    use arrow_array::Array;
    use arrow_array::cast::AsArray;
    b.iter()
        .flat_map(|b| {
            let c = b.column_by_name(name).unwrap();
            let c = c.as_string::<i32>();
            (0..c.len())
                .map(|k| (!c.is_null(k)).then(|| c.value(k).to_string()))
                .collect::<Vec<_>>()
        })
        .collect()
}

/// Whether the segments `p1 p2` and `q1 q2` cross (properly).
fn segments_cross(p1: [f64; 2], p2: [f64; 2], q1: [f64; 2], q2: [f64; 2]) -> bool {
    let o = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    };
    o(p1, p2, q1) * o(p1, p2, q2) < 0.0 && o(q1, q2, p1) * o(q1, q2, p2) < 0.0
}

/// The structure diagram end to end: `atlas-structure.parquet` with its columns, points
/// satisfying both equations to 1e-9 in `r`, the figure and the report's table; and the
/// acceptance on this grid: every two neighbouring grid bodies whose canonical zone
/// sequences differ are separated by at least one traced curve.
#[test]
fn atlas_structure_separates_every_two_neighbours_that_differ() {
    let d = TempDir::new("atlas-structure");
    std::fs::write(d.path().join("s.toml"), STRUCTURE).unwrap();
    let o = run(d.path(), &["atlas", "s.toml", "--out", "out"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("structure of the b_over_a x c_over_b plane"),
        "{stdout}"
    );
    let out = d.path().join("out");
    for f in ["atlas-structure.svg", "atlas-structure.png"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let report = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(report.contains("Event curves of the structure diagram"));
    let s = batches(&out.join("atlas-structure.parquet"));
    assert!(!s.is_empty());
    let schema = s[0].schema();
    for (name, ty) in [
        ("curve", "Int64"),
        ("kind", "Utf8"),
        ("b_over_a", "Float64"),
        ("c_over_b", "Float64"),
        ("r", "Float64"),
        ("residual_r", "Float64"),
    ] {
        let f = schema.field_with_name(name).unwrap();
        assert_eq!(format!("{:?}", f.data_type()), ty, "{name}");
    }
    assert!(matches!(
        schema.field_with_name("modes").unwrap().data_type(),
        arrow_schema::DataType::List(_)
    ));
    let kinds = strings(&s, "kind");
    assert!(kinds.iter().any(|k| k.as_deref() == Some("crossing")));
    assert!(kinds.iter().any(|k| k.as_deref() == Some("limit")));
    // both equations hold at every point (the paper's body's scale of r is 1)
    for name in ["residual_r", "residual_r_other"] {
        for v in floats(&s, name).into_iter().flatten() {
            assert!(v <= 1e-9, "{name} = {v:e}");
        }
    }
    for v in floats(&s, "residual_q").into_iter().flatten() {
        assert!(v <= 1e-9, "residual_q = {v:e}");
    }
    // the curves' polylines
    let ids: Vec<i64> = s
        .iter()
        .flat_map(|b| {
            use arrow_array::cast::AsArray;
            b.column_by_name("curve")
                .unwrap()
                .as_primitive::<arrow_array::types::Int64Type>()
                .values()
                .to_vec()
        })
        .collect();
    let (x, y) = (floats(&s, "b_over_a"), floats(&s, "c_over_b"));
    let pts: Vec<(i64, [f64; 2])> = ids
        .iter()
        .zip(x.iter().zip(&y))
        .map(|(&c, (x, y))| (c, [x.unwrap(), y.unwrap()]))
        .collect();
    let crossed = |a: [f64; 2], b: [f64; 2]| {
        pts.windows(2)
            .any(|w| w[0].0 == w[1].0 && segments_cross(a, b, w[0].1, w[1].1))
    };
    // the grid bodies and their canonical sequences
    let bodies = batches(&out.join("atlas-bodies.parquet"));
    let (bx, by) = (floats(&bodies, "b_over_a"), floats(&bodies, "c_over_b"));
    let seq = strings(&bodies, "canonical_sequence");
    let body: Vec<([f64; 2], String)> = (0..seq.len())
        .map(|k| ([bx[k].unwrap(), by[k].unwrap()], seq[k].clone().unwrap()))
        .collect();
    assert_eq!(body.len(), 9);
    let mut differing = 0;
    for (i, (p, s1)) in body.iter().enumerate() {
        for (q, s2) in &body[i + 1..] {
            let neighbours = ((p[0] - q[0]).abs() < 0.11 && p[1] == q[1])
                || ((p[1] - q[1]).abs() < 0.16 && p[0] == q[0]);
            if neighbours && s1 != s2 {
                differing += 1;
                assert!(
                    crossed(*p, *q),
                    "{p:?} and {q:?} differ with no curve between them"
                );
            }
        }
    }
    assert!(differing >= 4, "{differing} differing neighbours");
}

#[test]
fn bad_structure_specs_exit_2_with_one_located_line_and_write_nothing() {
    let d = TempDir::new("atlas-structure-bad");
    let head = "modes = \"all\"\n[ratio]\nexistence = 20\n[atlas]\n";
    let grid = "b_over_a = { values = [0.7, 0.9] }\nc_over_b = { values = [0.6, 0.9] }\n";
    let cases: &[(&str, &str)] = &[
        (
            "b_over_a = { values = [0.7, 0.9] }\n[atlas.structure]\n",
            "key `atlas.structure.axes`: the grid varies 1 axes",
        ),
        (
            "[atlas.structure]\naxes = [\"b_over_a\", \"b_over_a\"]\n",
            "key `atlas.structure.axes`: as given: the plane needs two different axes",
        ),
        (
            "[atlas.structure]\naxes = [\"b_over_a\", \"rho\"]\n",
            "key `atlas.structure.axes`: 'rho': allowed",
        ),
        (
            "[atlas.structure]\naxes = [\"b_over_a\", \"density_ratio\"]\n",
            "key `atlas.structure.axes`: density_ratio is not a grid of the atlas",
        ),
        (
            "[atlas.structure]\nlines = 0\n",
            "key `atlas.structure.lines`: 0: allowed 1 ..= 64",
        ),
        ("[atlas.structure]\nline = 2\n", "key `line`"),
    ];
    for (k, (body, want)) in cases.iter().enumerate() {
        let grid = if body.starts_with("b_over_a") {
            ""
        } else {
            grid
        };
        let (spec, text) = (format!("bad{k}.toml"), format!("{head}{grid}{body}"));
        std::fs::write(d.path().join(&spec), &text).unwrap();
        let out = format!("out{k}");
        let o = run(d.path(), &["atlas", &spec, "--out", &out]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "case {k}: {err}");
        assert_eq!(err.lines().count(), 1, "case {k}: {err}");
        assert!(err.contains(want), "case {k}: want {want:?}, got {err}");
        assert!(!d.path().join(&out).exists(), "case {k} wrote its folder");
    }
    // a sharded run does not trace the structure: refused before anything is written
    std::fs::write(
        d.path().join("s.toml"),
        format!("{head}{grid}[atlas.structure]\n"),
    )
    .unwrap();
    let o = run(
        d.path(),
        &[
            "atlas", "s.toml", "--out", "run", "--shards", "2", "--shard", "0",
        ],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("key `atlas.structure`: a sharded atlas does not trace"),
        "{err}"
    );
    assert!(!d.path().join("run").exists());
}
