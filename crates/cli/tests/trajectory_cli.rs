//! End-to-end tests of the trajectory commands `trajectory`, `ic`, `ensemble`,
//! `poincare` and `lyapunov`: the binary runs in a fresh temporary folder, its JSON and
//! Parquet output is read back and checked; bad input must exit with code 2, print
//! exactly one line on stderr naming the argument, and write nothing.

use arrow_array::{Array, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use serde_json::Value;
use std::collections::BTreeMap;
use std::fs::File;
use std::path::Path;

mod common;
use common::{TempDir, run};

fn text(b: &[u8]) -> String {
    String::from_utf8(b.to_vec()).unwrap()
}

/// Runs a command that must succeed and returns stdout.
fn run_ok(dir: &Path, args: &[&str]) -> String {
    let o = run(dir, args);
    assert!(
        o.status.success(),
        "{args:?}: exit {:?}, stderr {}",
        o.status.code(),
        text(&o.stderr)
    );
    text(&o.stdout)
}

/// Runs a command that must fail with a usage error: exit 2, one stderr line that
/// contains `needle`, and no file written.
fn run_bad(args: &[&str], needle: &str) {
    let dir = TempDir::new("bad");
    let o = run(dir.path(), args);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: stderr {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{args:?}: stderr {err:?}"
    );
    assert!(
        err.contains(needle),
        "{args:?}: stderr {err:?} lacks {needle:?}"
    );
    assert!(
        dir.entries().is_empty(),
        "{args:?} wrote {:?}",
        dir.entries()
    );
}

/// A Parquet file: its batches concatenated per column, and its key-value metadata.
struct Read {
    batches: Vec<RecordBatch>,
    meta: BTreeMap<String, String>,
}

impl Read {
    fn open(path: &Path) -> Self {
        let b = ParquetRecordBatchReaderBuilder::try_new(File::open(path).unwrap()).unwrap();
        let meta = b
            .metadata()
            .file_metadata()
            .key_value_metadata()
            .map(|kv| {
                kv.iter()
                    .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
                    .collect()
            })
            .unwrap_or_default();
        let batches = b.build().unwrap().map(|r| r.unwrap()).collect();
        Self { batches, meta }
    }

    fn names(&self) -> Vec<String> {
        self.batches[0]
            .schema()
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect()
    }

    fn f64(&self, name: &str) -> Vec<f64> {
        self.batches
            .iter()
            .flat_map(|b| {
                let a = b
                    .column_by_name(name)
                    .unwrap_or_else(|| panic!("no column {name}"))
                    .as_any()
                    .downcast_ref::<Float64Array>()
                    .unwrap()
                    .clone();
                (0..a.len()).map(move |i| if a.is_null(i) { f64::NAN } else { a.value(i) })
            })
            .collect()
    }

    fn i64(&self, name: &str) -> Vec<i64> {
        self.batches
            .iter()
            .flat_map(|b| {
                let a = b
                    .column_by_name(name)
                    .unwrap()
                    .as_any()
                    .downcast_ref::<Int64Array>()
                    .unwrap()
                    .clone();
                (0..a.len()).map(move |i| a.value(i))
            })
            .collect()
    }

    fn str(&self, name: &str) -> Vec<Option<String>> {
        self.batches
            .iter()
            .flat_map(|b| {
                let a = b
                    .column_by_name(name)
                    .unwrap()
                    .as_any()
                    .downcast_ref::<StringArray>()
                    .unwrap()
                    .clone();
                (0..a.len()).map(move |i| (!a.is_null(i)).then(|| a.value(i).to_string()))
            })
            .collect()
    }

    fn bool(&self, name: &str) -> Vec<bool> {
        self.batches
            .iter()
            .flat_map(|b| {
                let a = b
                    .column_by_name(name)
                    .unwrap()
                    .as_any()
                    .downcast_ref::<BooleanArray>()
                    .unwrap()
                    .clone();
                (0..a.len()).map(move |i| a.value(i))
            })
            .collect()
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

#[test]
fn trajectory_figure_preset_with_body_frame_and_plot() {
    let dir = TempDir::new("traj");
    let out = run_ok(
        dir.path(),
        &[
            "trajectory",
            "--figure",
            "tcflipreg",
            "--t-end",
            "300",
            "--samples",
            "3001",
            "--body-frame",
            "--out",
            "t.parquet",
            "--plot",
            "t.svg",
        ],
    );
    assert!(
        out.contains("figure tcflipreg") && out.contains("max relative drift"),
        "{out}"
    );
    assert_eq!(
        dir.entries(),
        ["kirchhoff-manifest.json", "t.parquet", "t.svg"]
    );
    let r = Read::open(&dir.path().join("t.parquet"));
    let names = r.names();
    for c in [
        "t", "p_a", "p_b", "p_c", "l_a", "l_b", "l_c", "energy", "p_dot_p", "l_dot_p", "q_w",
        "q_x", "q_y", "q_z", "x", "y", "z",
    ] {
        assert!(names.contains(&c.to_string()), "{names:?}");
    }
    assert_eq!(r.meta["figure"], "tcflipreg");
    assert_eq!(r.meta["rtol"], "1e-12");
    assert!(r.meta.contains_key("max_quaternion_defect") && r.meta.contains_key("body"));
    let t = r.f64("t");
    assert_eq!(t.len(), 3001);
    assert_eq!((t[0], t[3000]), (0.0, 300.0));
    // the preset's IC, invariants conserved, quaternion unit
    let (pa, lc) = (r.f64("p_a"), r.f64("l_c"));
    assert_eq!((pa[0], lc[0]), (2.0, 1.0));
    let (e, pp) = (r.f64("energy"), r.f64("p_dot_p"));
    for n in 0..t.len() {
        assert!(rel(e[0], e[n]) <= 1e-9 && rel(pp[0], pp[n]) <= 1e-9);
    }
    let q: Vec<Vec<f64>> = ["q_w", "q_x", "q_y", "q_z"]
        .iter()
        .map(|c| r.f64(c))
        .collect();
    for n in 0..t.len() {
        let norm = (0..4).map(|k| q[k][n] * q[k][n]).sum::<f64>().sqrt();
        assert!((norm - 1.0).abs() <= 1e-12);
    }
    let (x, y) = (r.f64("x"), r.f64("y"));
    assert_eq!((x[0], y[0]), (0.0, 0.0));
    assert!(x.iter().chain(&y).all(|v| v.is_finite()));
    let svg = std::fs::read_to_string(dir.path().join("t.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("L space") && svg.contains("body axes"));
}

#[test]
fn trajectory_from_p_l_and_list() {
    let dir = TempDir::new("plain");
    run_ok(
        dir.path(),
        &[
            "trajectory",
            "--p",
            "0,-21.1279,0",
            "--l",
            "2.9133,0,0.02",
            "--t-end",
            "50",
            "--out",
            "a.parquet",
            "--plot",
            "a.png",
        ],
    );
    assert_eq!(
        dir.entries(),
        ["a.parquet", "a.png", "kirchhoff-manifest.json"]
    );
    let r = Read::open(&dir.path().join("a.parquet"));
    assert!(!r.names().contains(&"q_w".to_string()));
    assert!(!r.meta.contains_key("figure"));
    let list = run_ok(dir.path(), &["trajectory", "--list-figures"]);
    assert_eq!(list.lines().count(), 48, "{list}");
    assert!(list.contains("zone7fol:darkgrey"));
}

#[test]
fn bad_initial_conditions_exit_2_and_write_nothing() {
    let traj = |p: &str, l: &str| {
        vec![
            "trajectory".to_string(),
            "--p".into(),
            p.into(),
            "--l".into(),
            l.into(),
            "--t-end".into(),
            "10".into(),
            "--out".into(),
            "x.parquet".into(),
            "--plot".into(),
            "x.png".into(),
        ]
    };
    fn s(v: &[String]) -> Vec<&str> {
        v.iter().map(String::as_str).collect()
    }
    run_bad(&s(&traj("nan,0,0", "0,0,1")), "--p");
    run_bad(&s(&traj("0,0,0", "0,inf,1")), "--l");
    run_bad(&s(&traj("0,0,0", "0,0,0")), "all zero");
    run_bad(&s(&traj("1,2", "0,0,1")), "--p");
    run_bad(
        &[
            "trajectory",
            "--figure",
            "nosuch",
            "--t-end",
            "1",
            "--out",
            "x.parquet",
        ],
        "--figure",
    );
    run_bad(
        &[
            "trajectory",
            "--figure",
            "zone7fol",
            "--t-end",
            "1",
            "--out",
            "x.parquet",
        ],
        "LABEL",
    );
    run_bad(
        &[
            "trajectory",
            "--figure",
            "tcflipreg",
            "--t-end",
            "-1",
            "--out",
            "x.parquet",
        ],
        "--t-end",
    );
    run_bad(
        &[
            "trajectory",
            "--figure",
            "tcflipreg",
            "--t-end",
            "1",
            "--out",
            "x.parquet",
            "--plot",
            // (a format no figure is drawn in: .pdf is one since --plot draws PDF)
            "x.gif",
        ],
        "--plot",
    );
    run_bad(
        &["trajectory", "--figure", "tcflipreg", "--t-end", "1"],
        "--out",
    );
    // a target the manifold cannot reach
    run_bad(
        &[
            "ic",
            "--energy",
            "10",
            "--p",
            "0,-21.1279,0",
            "--l",
            "+?,0,0.02",
        ],
        "--energy",
    );
    run_bad(&["ic", "--pp", "-1", "--p", "?,0,0"], "--pp");
    run_bad(
        &[
            "ic",
            "--pp",
            "446.3902",
            "--energy",
            "85.6795",
            "--p",
            "0,-21.1279,0",
            "--l",
            "?,0,0.02",
        ],
        "--pp",
    );
    run_bad(&["ic", "--energy", "1", "--p", "1,0,0"], "no unknown");
    run_bad(&["ic", "--energy", "nan", "--l", "?,0,0"], "--energy");
    run_bad(&["ic", "--energy", "1", "--l", "?,?,0"], "underdetermined");
    run_bad(
        &[
            "poincare",
            "--p",
            "0,0,0",
            "--l",
            "0,0,0",
            "--t-end",
            "10",
            "--plane",
            "l_a=0",
            "--out",
            "x.parquet",
        ],
        "all zero",
    );
    run_bad(
        &[
            "poincare",
            "--figure",
            "tcflipreg",
            "--t-end",
            "10",
            "--plane",
            "l_x=0",
            "--out",
            "x.parquet",
        ],
        "--plane",
    );
    run_bad(
        &[
            "poincare",
            "--figure",
            "tcflipreg",
            "--t-end",
            "10",
            "--plane",
            "l_a=0",
            "--direction",
            "up",
            "--out",
            "x.parquet",
        ],
        "--direction",
    );
    run_bad(
        &[
            "lyapunov", "--p", "inf,0,0", "--l", "0,0,1", "--t-end", "10",
        ],
        "--p",
    );
    run_bad(
        &[
            "lyapunov",
            "--figure",
            "tcflipreg",
            "--t-end",
            "10",
            "--interval",
            "0",
        ],
        "--interval",
    );
}

#[test]
fn ic_solves_the_zone7_caption() {
    let dir = TempDir::new("ic");
    let out = run_ok(
        dir.path(),
        &[
            "ic",
            "--pp",
            "446.3902",
            "--energy",
            "85.6795",
            "--lp",
            "0",
            "--p",
            "0,-?,0",
            "--l",
            "+?,0,0.02",
        ],
    );
    let v: Value = serde_json::from_str(&out).unwrap();
    let sols = v["solutions"].as_array().unwrap();
    assert_eq!(sols.len(), 1);
    let s = &sols[0];
    let pb = s["values"]["P_b"].as_f64().unwrap();
    let la = s["values"]["L_a"].as_f64().unwrap();
    assert!(
        (pb + 21.1279).abs() < 0.5e-4 && (la - 2.9133).abs() < 0.5e-4,
        "{s}"
    );
    assert!(s["residuals"]["energy"].as_f64().unwrap().abs() < 1e-12);
    // unsigned unknowns: both roots of each, in increasing order of the first
    let out = run_ok(
        dir.path(),
        &["ic", "--energy", "1", "--p", "0,0,0", "--l", "?,0,0"],
    );
    let v: Value = serde_json::from_str(&out).unwrap();
    let l: Vec<f64> = v["solutions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["l"][0].as_f64().unwrap())
        .collect();
    assert_eq!(l.len(), 2);
    assert!((l[0] + l[1]).abs() < 1e-15 && l[0] < 0.0);
    // a direction with unknown magnitude
    let out = run_ok(
        dir.path(),
        &[
            "ic", "--energy", "2", "--lp", "0", "--p", "0,1,0", "--l-dir", "1,0,1",
        ],
    );
    let v: Value = serde_json::from_str(&out).unwrap();
    let s = &v["solutions"][0];
    assert!((s["invariants"]["energy"].as_f64().unwrap() - 2.0).abs() < 1e-14);
    assert!(s["values"]["|L|"].as_f64().unwrap() > 0.0);
    assert!(dir.entries().is_empty());
}

#[test]
fn poincare_of_a_pure_rotation_is_the_free_rigid_body() {
    // P = 0: the free rigid body. L·L and E are conserved, so the orbit in L space is
    // the closed curve E = E0, L·L = L0; every crossing of L_b = 0 lies on it, and in
    // one direction they all coincide (one crossing per period).
    let dir = TempDir::new("section");
    let out = run_ok(
        dir.path(),
        &[
            "poincare",
            "--p",
            "0,0,0",
            "--l",
            "1,0.2,0.3",
            "--t-end",
            "400",
            "--plane",
            "l_b=0",
            "--direction",
            "both",
            "--out",
            "s.parquet",
            "--plot",
            "s.png",
        ],
    );
    assert!(out.contains("crossings"), "{out}");
    assert_eq!(
        dir.entries(),
        ["kirchhoff-manifest.json", "s.parquet", "s.png"]
    );
    let r = Read::open(&dir.path().join("s.parquet"));
    assert_eq!(r.meta["plane"], "l_b = 0");
    let (la, lb, lc) = (r.f64("l_a"), r.f64("l_b"), r.f64("l_c"));
    let e = r.f64("energy");
    let rising = r.bool("rising");
    assert_eq!(r.i64("crossing").len(), la.len());
    assert!(la.len() > 40, "{} crossings", la.len());
    let ll0 = 1.0f64 + 0.04 + 0.09;
    let e0 = e[0];
    let first_up = rising.iter().position(|r| *r).unwrap();
    let first_down = rising.iter().position(|r| !*r).unwrap();
    for n in 0..la.len() {
        assert!(lb[n].abs() <= 1e-12);
        assert!(rel(la[n] * la[n] + lc[n] * lc[n], ll0) <= 1e-9);
        assert!(rel(e[n], e0) <= 1e-9);
        let k = if rising[n] { first_up } else { first_down };
        assert!((la[n] - la[k]).abs() <= 1e-8 && (lc[n] - lc[k]).abs() <= 1e-8);
    }
    // rising and falling alternate
    for w in rising.windows(2) {
        assert_ne!(w[0], w[1]);
    }
    for c in ["p_a", "p_b", "p_c"] {
        assert!(r.f64(c).iter().all(|v| *v == 0.0));
    }
}

#[test]
fn lyapunov_json_regular_vs_chaotic() {
    let dir = TempDir::new("lyap");
    let lam = |fig: &str| -> Value {
        let out = run_ok(
            dir.path(),
            &["lyapunov", "--figure", fig, "--t-end", "1000", "--json"],
        );
        serde_json::from_str(&out).unwrap()
    };
    let (reg, cha) = (lam("tcflipreg"), lam("tcflipchao"));
    let (lr, lc) = (
        reg["lambda_max"].as_f64().unwrap(),
        cha["lambda_max"].as_f64().unwrap(),
    );
    assert!(lr > 0.0 && lr < 0.012 && lc > 0.025, "{reg} {cha}");
    assert!(reg["spread_last_half"].as_f64().unwrap() >= 0.0);
    assert_eq!(cha["figure"], "tcflipchao");
    let text = run_ok(
        dir.path(),
        &[
            "lyapunov",
            "--p",
            "0,0,0",
            "--l",
            "1,0.2,0.3",
            "--t-end",
            "100",
        ],
    );
    assert!(
        text.contains("lambda_max = ") && text.contains("spread"),
        "{text}"
    );
    assert!(dir.entries().is_empty());
}

const SPEC: &str = r#"
name = "small"
t_end = 20.0
samples = 201
lyapunov_t_end = 30.0

[targets]
p_dot_p = 446.3902
energy = 85.6795
l_dot_p = 0.0

[[member]]
label = "dark grey"
p = "0,-?,0"
l = "+?,0,0.02"

[[member]]
label = "a-family"
p = "-?,0,0"
l = "0,+?,0"
vary = "l_c"
grid = { values = [0.01, 0.5, 2.0] }

[[member]]
label = "given"
p = "1,0,0"
l = "0,0,1"
"#;

#[test]
fn ensemble_is_independent_of_the_thread_count() {
    let dir = TempDir::new("ens");
    std::fs::write(dir.path().join("spec.toml"), SPEC).unwrap();
    let o1 = run(
        dir.path(),
        &["ensemble", "spec.toml", "--out", "one", "--threads", "1"],
    );
    assert_eq!(o1.status.code(), Some(0), "{}", text(&o1.stderr));
    // the member L_c = 2 cannot be reached (E too small): a failed row, a warning
    assert!(text(&o1.stderr).contains("1 member(s) failed"));
    run_ok(
        dir.path(),
        &[
            "ensemble",
            "spec.toml",
            "--out",
            "two",
            "--threads",
            "2",
            "--plot-format",
            "svg",
        ],
    );
    let a = Read::open(&dir.path().join("one/small.parquet"));
    let b = Read::open(&dir.path().join("two/small.parquet"));
    assert!(dir.path().join("one/small.png").exists());
    assert!(dir.path().join("two/small.svg").exists());
    assert_eq!(a.batches, b.batches);
    assert_eq!(a.meta["spec"], SPEC);
    let traj = a.i64("trajectory");
    let status = a.str("status");
    let labels = a.str("label");
    // members 0, 1, 2, 4 ok (201 rows each); member 3 (L_c = 2) failed (1 row)
    assert_eq!(traj.len(), 4 * 201 + 1);
    let failed: Vec<usize> = (0..traj.len())
        .filter(|&i| status[i].as_deref() == Some("failed"))
        .collect();
    assert_eq!(failed.len(), 1);
    let i = failed[0];
    assert_eq!(traj[i], 3);
    assert_eq!(labels[i].as_deref(), Some("a-family l_c=2"));
    assert!(
        a.str("error")[i]
            .as_deref()
            .unwrap()
            .contains("cannot be reached")
    );
    // every ok member is on the manifold and has an exponent
    let (e, pp, lp) = (a.f64("energy"), a.f64("p_dot_p"), a.f64("l_dot_p"));
    let lam = a.f64("lambda_max");
    for n in 0..traj.len() {
        if status[n].as_deref() == Some("ok") && traj[n] != 4 {
            assert!(rel(e[n], 85.6795) <= 1e-8 && rel(pp[n], 446.3902) <= 1e-8);
            assert!(lp[n].abs() <= 1e-8 * 21.2 * 3.0);
        }
        if status[n].as_deref() == Some("ok") {
            assert!(lam[n].is_finite() && lam[n] >= 0.0);
        }
    }
}

#[test]
fn ensemble_spec_errors_are_located_and_write_nothing() {
    let dir = TempDir::new("ensbad");
    let cases = [
        (
            "t_end = 1\nbogus = 1\n[[member]]\np = \"1,0,0\"\n",
            "2:1: key `bogus`",
        ),
        ("t_end = 1\n[[member]]\np = \"1,0\"\n", "key `member[0].p`"),
        (
            "t_end = -1\n[[member]]\np = \"1,0,0\"\n",
            "s.toml:1:1: key `t_end`",
        ),
        (
            "t_end = 1\nrtol = 1.0\n[[member]]\np = \"1,0,0\"\n",
            "s.toml:2:1: key `rtol`",
        ),
        (
            "t_end = 1\n[[member]]\np = \"1,0,0\"\nvary = \"l_q\"\ngrid = { values = [1] }\n",
            "member[0].vary",
        ),
        (
            "t_end = 1\n[[member]]\nl = \"?,?,0\"\n[member.targets]\nenergy = 1\n",
            "underdetermined",
        ),
        ("t_end = [1\n", "s.toml:1:"),
    ];
    for (spec, needle) in cases {
        std::fs::write(dir.path().join("s.toml"), spec).unwrap();
        let o = run(dir.path(), &["ensemble", "s.toml", "--out", "out"]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{spec}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err:?}");
        assert!(err.contains(needle), "{spec}: {err:?} lacks {needle:?}");
        assert_eq!(dir.entries(), ["s.toml"], "{spec}");
    }
}

#[test]
fn committed_zone7_spec_runs() {
    // sweeps/ensemble-zone7.toml, shortened through a copy with smaller t_end
    let spec = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../sweeps/ensemble-zone7.toml"),
    )
    .unwrap();
    let short = spec
        .replace("t_end = 100.0", "t_end = 5.0")
        .replace("lyapunov_t_end = 300.0", "lyapunov_t_end = 5.0");
    assert_ne!(short, spec);
    let dir = TempDir::new("zone7");
    std::fs::write(dir.path().join("z.toml"), &short).unwrap();
    let out = run_ok(
        dir.path(),
        &["ensemble", "z.toml", "--out", ".", "--plot-format", "none"],
    );
    assert!(out.contains("12 members, 0 failed"), "{out}");
    let r = Read::open(&dir.path().join("ensemble-zone7.parquet"));
    let labels = r.str("label");
    assert_eq!(labels[0].as_deref(), Some("black (upper signs)"));
    // the dark grey member starts at the caption's IC (to its printed decimals)
    let i = labels
        .iter()
        .position(|l| l.as_deref() == Some("dark grey"))
        .unwrap();
    let (pb, la) = (r.f64("p_b")[i], r.f64("l_a")[i]);
    assert!((pb + 21.1279).abs() < 0.5e-4 && (la - 2.9133).abs() < 0.5e-4);
}
