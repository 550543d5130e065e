//! End-to-end tests of the `kirchhoff` commands `body`, `integrate`, `floquet` and `pure`:
//! the binary is run in a fresh temporary folder, its JSON and Parquet output read back
//! and checked against the libraries and the mpmath reference (tests/data/body.json);
//! bad input must exit with code 2, print exactly one line on stderr naming the argument,
//! and write nothing.

use arrow_array::types::Float64Type;
use arrow_array::{Array, ArrowPrimitiveType, Float64Array};
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::ode::{Dop853, OdeOptions};
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_dynamics::testutil::assert_close;
use kirchhoff_floquet::{FloquetOptions, evaluate};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use serde_json::Value;
use std::fs::File;
use std::path::Path;
use std::process::Output;

mod common;
use common::{TempDir, run};

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).unwrap()
}

/// Runs a command that must succeed (exit 0, nothing on stderr) and returns stdout.
fn run_ok(dir: &Path, args: &[&str]) -> String {
    let o = run(dir, args);
    assert!(
        o.status.success(),
        "{args:?}: exit {:?}, stderr {}",
        o.status.code(),
        stderr(&o)
    );
    assert_eq!(stderr(&o), "", "{args:?}");
    stdout(&o)
}

fn run_json(args: &[&str]) -> Value {
    let dir = TempDir::new("json");
    let out = run_ok(dir.path(), args);
    assert_eq!(out.lines().count(), 1, "one JSON object on one line: {out}");
    assert!(
        dir.entries().is_empty(),
        "{args:?} wrote {:?}",
        dir.entries()
    );
    serde_json::from_str(&out).unwrap()
}

/// Bad input: exit code 2, exactly one line on stderr that names `arg`, nothing on stdout,
/// and nothing written in the working folder (no output file, no temporary file).
#[track_caller]
fn assert_bad(args: &[&str], arg: &str) {
    let dir = TempDir::new("bad");
    let o = run(dir.path(), args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: stderr {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: stderr {err:?}");
    assert!(err.ends_with('\n'), "{args:?}: stderr {err:?}");
    assert!(
        err.contains(arg),
        "{args:?}: stderr {err:?} does not name {arg}"
    );
    assert_eq!(stdout(&o), "", "{args:?}");
    assert!(
        dir.entries().is_empty(),
        "{args:?} left {:?}",
        dir.entries()
    );
}

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn reference_body() -> Value {
    serde_json::from_str(include_str!("../../../tests/data/body.json")).unwrap()
}

#[test]
fn paper_body_json() {
    let j = run_json(&["body", "--json"]);
    let mut keys: Vec<&str> = j.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort();
    // S is printed only where it is not zero (never for an ellipsoid).
    assert_eq!(keys, ["I", "M", "M_s", "alpha_beta_gamma"]);
    let r = reference_body();
    for key in ["M", "I"] {
        let (ours, theirs) = (f64s(&j[key]), f64s(&r[key]));
        assert_eq!(ours.len(), 3);
        for n in 0..3 {
            assert_close(ours[n], theirs[n], 1e-14, 0.0);
        }
    }
    assert_close(
        j["M_s"].as_f64().unwrap(),
        r["M_s"].as_f64().unwrap(),
        1e-14,
        0.0,
    );
    let abg = f64s(&j["alpha_beta_gamma"]);
    for (n, key) in ["alpha", "beta", "gamma"].iter().enumerate() {
        assert_close(abg[n], r[key].as_f64().unwrap(), 1e-14, 0.0);
    }
    assert_close(abg.iter().sum(), 2.0, 1e-14, 0.0);
    // The paper's four decimals (§2.1).
    let m = f64s(&j["M"]);
    assert_eq!(
        m.iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>(),
        ["2.6455", "2.9464", "3.6059"]
    );
    // The explicit paper arguments give the same object; the text form names the values.
    let explicit = run_json(&[
        "body", "--a", "1", "--b", "0.8", "--c", "0.6", "--rho-s", "1", "--rho-f", "1", "--json",
    ]);
    assert_eq!(explicit, j);
    let dir = TempDir::new("body-text");
    let text = run_ok(dir.path(), &["body"]);
    assert!(
        text.contains("M   = (2.6455178211, 2.9464063645, 3.6058897341)"),
        "{text}"
    );
    assert!(text.contains("M_s = 2.0106192983"), "{text}");
}

#[test]
fn analytic_sphere_and_spheroid_body_json() {
    // A sphere: α = β = γ = 2/3, M = M_s(1 + ½) (added mass ½ ρ_f V), no fluid inertia,
    // I = (2/5) M_s a². A prolate spheroid (b = c) has I_a = solid part only. No NaN (the
    // fluid-inertia formula is 0/0 there; the library takes the limit).
    let j = run_json(&["body", "--a", "1", "--b", "1", "--c", "1", "--json"]);
    let ms = 4.0 / 3.0 * std::f64::consts::PI;
    assert_close(j["M_s"].as_f64().unwrap(), ms, 1e-15, 0.0);
    for n in 0..3 {
        assert_close(f64s(&j["alpha_beta_gamma"])[n], 2.0 / 3.0, 1e-14, 0.0);
        assert_close(f64s(&j["M"])[n], 1.5 * ms, 1e-14, 0.0);
        assert_close(f64s(&j["I"])[n], 0.4 * ms, 1e-14, 0.0);
    }
    let j = run_json(&["body", "--a", "1", "--b", "0.5", "--c", "0.5", "--json"]);
    let ms = 4.0 / 3.0 * std::f64::consts::PI * 0.25;
    assert_close(f64s(&j["I"])[0], ms / 5.0 * (0.25 + 0.25), 1e-13, 0.0);
    assert!(f64s(&j["I"]).iter().all(|v| v.is_finite() && *v > 0.0));
}

/// Reads a Parquet file: column names, the `f64` columns, the key-value metadata.
/// Column names, float columns and key-value metadata of a Parquet file.
type ParquetContents = (Vec<String>, Vec<Vec<f64>>, Vec<(String, String)>);

fn read_parquet(path: &Path) -> ParquetContents {
    let builder = ParquetRecordBatchReaderBuilder::try_new(File::open(path).unwrap()).unwrap();
    let kv = builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .cloned()
        .unwrap_or_default()
        .into_iter()
        .map(|k| (k.key, k.value.unwrap_or_default()))
        .collect();
    let schema = builder.schema().clone();
    let names: Vec<String> = schema.fields().iter().map(|f| f.name().clone()).collect();
    for f in schema.fields() {
        assert_eq!(f.data_type(), &Float64Type::DATA_TYPE, "{}", f.name());
        assert!(!f.is_nullable(), "{}", f.name());
    }
    let mut cols = vec![vec![]; names.len()];
    for batch in builder.build().unwrap() {
        let batch = batch.unwrap();
        for (n, col) in cols.iter_mut().enumerate() {
            let a = batch
                .column(n)
                .as_any()
                .downcast_ref::<Float64Array>()
                .unwrap();
            assert_eq!(a.null_count(), 0);
            col.extend(a.values().iter().copied());
        }
    }
    (names, cols, kv)
}

/// The three numbers of `max relative drift: energy X, p_dot_p Y, l_dot_p Z`.
fn printed_drifts(out: &str) -> [f64; 3] {
    let line = out
        .lines()
        .find(|l| l.starts_with("max relative drift:"))
        .unwrap_or_else(|| panic!("no drift line in {out}"));
    let mut v = [0.0; 3];
    for (n, key) in ["energy", "p_dot_p", "l_dot_p"].iter().enumerate() {
        let rest = &line[line.find(&format!("{key} ")).unwrap() + key.len() + 1..];
        v[n] = rest.split(',').next().unwrap().trim().parse().unwrap();
    }
    v
}

#[test]
fn invariant_integrate_writes_parquet() {
    // The IC of Figure tcflipreg, 10 time units, 101 samples, the default rtol 1e-10.
    let dir = TempDir::new("integrate");
    let out = run_ok(
        dir.path(),
        &[
            "integrate",
            "--p",
            "2,0,0.0001",
            "--l",
            "0.0001,0.0001,1",
            "--t-end",
            "10",
            "--samples",
            "101",
            "--out",
            "traj.parquet",
        ],
    );
    // The table, and no leftover temporary file.
    assert_eq!(dir.entries(), ["kirchhoff-manifest.json", "traj.parquet"]);
    assert!(
        out.starts_with("wrote 101 samples to traj.parquet ("),
        "{out}"
    );
    let (names, cols, kv) = read_parquet(&dir.path().join("traj.parquet"));
    let expected = [
        "t", "p_a", "p_b", "p_c", "l_a", "l_b", "l_c", "energy", "p_dot_p", "l_dot_p",
    ];
    assert_eq!(names, expected);
    assert!(cols.iter().all(|c| c.len() == 101));
    // Equally spaced times from 0 to exactly t_end; the first row is the IC.
    let t = &cols[0];
    for (n, tn) in t.iter().enumerate() {
        assert_close(*tn, 0.1 * n as f64, 1e-15, 1e-15);
    }
    assert_eq!((t[0], t[100]), (0.0, 10.0));
    let x0 = [2.0, 0.0, 0.0001, 0.0001, 0.0001, 1.0];
    for n in 0..6 {
        assert_eq!(cols[1 + n][0], x0[n]);
    }
    // Invariant columns are those of the state columns.
    let b = Body::paper();
    let state = |row: usize| [1, 2, 3, 4, 5, 6].map(|c| cols[c][row]);
    for row in 0..101 {
        let inv = b.invariants(&state(row));
        assert_close(cols[7][row], inv.energy, 1e-15, 0.0);
        assert_close(cols[8][row], inv.p_dot_p, 1e-15, 0.0);
        assert_close(cols[9][row], inv.l_dot_p, 1e-15, 1e-18);
    }
    // The last row against an independent run of the library at a 100× smaller tolerance.
    let solver = Dop853::new(OdeOptions {
        rtol: 1e-12,
        atol: 1e-12,
        ..OdeOptions::default()
    })
    .unwrap();
    let sys = |_t: f64, y: &[f64; 6], dy: &mut [f64; 6]| *dy = b.rhs(y);
    let end = solver.integrate(&sys, 0.0, x0, 10.0).unwrap().y;
    for n in 0..6 {
        assert_close(cols[1 + n][100], end[n], 0.0, 1e-7);
    }
    // The printed drifts are those of the table (E, P·P relative to t = 0; L·P relative to
    // |P||L| at t = 0), to the 4 printed digits, and small.
    let drifts = printed_drifts(&out);
    let (e0, pp0, lp0) = (cols[7][0], cols[8][0], cols[9][0]);
    let pl = (x0[..3].iter().map(|v| v * v).sum::<f64>()
        * x0[3..].iter().map(|v| v * v).sum::<f64>())
    .sqrt();
    let max_rel = |c: usize, v0: f64, s: f64| {
        cols[c]
            .iter()
            .map(|v| (v - v0).abs() / s)
            .fold(0.0f64, f64::max)
    };
    let table_drifts = [
        max_rel(7, e0, e0),
        max_rel(8, pp0, pp0),
        max_rel(9, lp0, pl),
    ];
    for n in 0..3 {
        assert_close(drifts[n], table_drifts[n], 1e-3, 1e-300);
        assert!(drifts[n] < 1e-8, "{out}");
    }
    // Provenance in the file's key-value metadata.
    let get = |k: &str| {
        kv.iter()
            .find(|(key, _)| key == k)
            .map(|(_, v)| v.clone())
            .unwrap_or_else(|| panic!("metadata key {k} missing: {kv:?}"))
    };
    assert_eq!(get("tool_version"), env!("CARGO_PKG_VERSION"));
    assert!(!get("git_commit").is_empty());
    let created = get("created");
    assert!(
        created.len() == 20 && created.starts_with("20") && created.ends_with('Z'),
        "{created}"
    );
    assert_eq!(get("rtol").parse::<f64>().unwrap(), 1e-10);
    let body: Value = serde_json::from_str(&get("body")).unwrap();
    assert_close(body["M"][0][0].as_f64().unwrap(), b.m_diag()[0], 1e-15, 0.0);
    assert_close(
        body["M_s"].as_f64().unwrap(),
        b.solid_mass().unwrap(),
        1e-15,
        0.0,
    );
    let units: Value = serde_json::from_str(&get("units")).unwrap();
    let mut unit_keys: Vec<&str> = units
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    unit_keys.sort();
    let mut expected_sorted = expected.to_vec();
    expected_sorted.sort();
    assert_eq!(unit_keys, expected_sorted);
}

#[test]
fn paper_floquet_json_t_c() {
    // Figure tcflipchao's printed ratio 3.9231 (Zone 3: T_c unstable).
    let j = run_json(&["floquet", "--mode", "T_c", "--ratio", "3.9231", "--json"]);
    for key in [
        "mode",
        "ratio",
        "energy",
        "exists",
        "family",
        "k",
        "period",
        "trace",
        "multipliers",
        "mu",
        "lambda",
        "stability",
    ] {
        assert!(j.get(key).is_some(), "missing {key}: {j}");
    }
    assert_eq!(j["mode"], "T_c");
    assert_eq!(j["ratio"], 3.9231);
    assert_eq!(j["energy"], 1.0);
    assert_eq!(j["exists"], true);
    assert_eq!(j["family"], "tumble");
    assert_eq!(j["stability"], "unstable");
    // The same numbers as the library.
    let b = Body::paper();
    let mode = Mode::parse("T_c", &b).unwrap();
    let res = evaluate(&b, mode, 3.9231, 1.0, &FloquetOptions::with_rtol(1e-10)).unwrap();
    assert_close(j["k"].as_f64().unwrap(), res.orbit.k(), 1e-15, 0.0);
    assert!(res.orbit.k() < 1.0);
    assert_close(j["period"].as_f64().unwrap(), res.orbit.period, 1e-15, 0.0);
    assert_close(j["trace"].as_f64().unwrap(), res.trace, 1e-15, 0.0);
    assert_close(j["mu"].as_f64().unwrap(), res.mu, 1e-15, 0.0);
    let (trace, mu, lambda, period) = (
        j["trace"].as_f64().unwrap(),
        j["mu"].as_f64().unwrap(),
        j["lambda"].as_f64().unwrap(),
        j["period"].as_f64().unwrap(),
    );
    assert!(trace > 3.0);
    assert_close(lambda, mu / period, 1e-15, 0.0);
    // Multipliers as [re, im] pairs: 1, ℓ, 1/ℓ, with ℓ + 1/ℓ = Tr C − 1 and μ = ln ℓ.
    let mults: Vec<Vec<f64>> = j["multipliers"]
        .as_array()
        .unwrap()
        .iter()
        .map(f64s)
        .collect();
    assert_eq!(mults.len(), 3);
    assert!(mults.iter().all(|z| z.len() == 2 && z[1] == 0.0));
    assert_eq!(mults[0], [1.0, 0.0]);
    assert_close(mults[1][0] + mults[2][0], trace - 1.0, 1e-14, 0.0);
    assert_close(mults[1][0] * mults[2][0], 1.0, 1e-14, 0.0);
    assert_close(mults[1][0].ln(), mu, 1e-14, 0.0);
    // Scaling (DESIGN.md §1): at E = 4 the trace and μ are the same, λ doubles.
    let j4 = run_json(&[
        "floquet", "--mode", "T_c", "--ratio", "3.9231", "--energy", "4", "--json",
    ]);
    assert_eq!(j4["energy"], 4.0);
    assert_close(j4["trace"].as_f64().unwrap(), trace, 1e-8, 0.0);
    assert_close(j4["mu"].as_f64().unwrap(), mu, 1e-8, 0.0);
    assert_close(j4["lambda"].as_f64().unwrap(), 2.0 * lambda, 1e-8, 0.0);
    assert_close(j4["period"].as_f64().unwrap(), period / 2.0, 1e-14, 0.0);
    // A stable tumble (T_c at r = 2, Zone 2…4 side: stable below the first crossing):
    // complex pair on the unit circle, μ = λ = 0.
    let js = run_json(&["floquet", "--mode", "T_c", "--ratio", "2", "--json"]);
    assert_eq!(js["stability"], "stable");
    assert_eq!(
        (js["mu"].as_f64(), js["lambda"].as_f64()),
        (Some(0.0), Some(0.0))
    );
    let z = f64s(&js["multipliers"][1]);
    assert_close(z[0].hypot(z[1]), 1.0, 1e-14, 0.0);
}

#[test]
fn analytic_floquet_json_outside_existence_range() {
    // Not an error: exists = false, with the range where the mode exists (DESIGN.md §2).
    let b = Body::paper();
    let m = b.m_diag();
    for (mode, ratio, lo, hi, family) in [
        ("F_ac", "2", 2.0 * m[1], 2.0 * m[2], "flutter"),
        ("T_c", "6", 0.0, 2.0 * m[0], "tumble"),
        ("F_cb", "7", 2.0 * m[0], 2.0 * m[1], "flutter"),
    ] {
        let j = run_json(&["floquet", "--mode", mode, "--ratio", ratio, "--json"]);
        assert_eq!(j["mode"], mode);
        assert_eq!(j["exists"], false);
        assert_eq!(j["family"], family);
        assert_eq!(j["ratio"].as_f64().unwrap(), ratio.parse::<f64>().unwrap());
        assert_eq!(f64s(&j["exists_for"]), [lo, hi]);
        assert!(j.get("trace").is_none());
    }
}

#[test]
fn analytic_pure_json() {
    let b = Body::paper();
    for (axis, ratio, stable) in [
        // a-axis: unstable below the critical L/P ≈ 0.4235 (paper §3.1), stable above
        ("a", 0.3333, false),
        ("a", 0.5, true),
        // b always unstable, c always (marginally) stable
        ("b", 0.3333, false),
        ("b", 2.0, false),
        ("c", 0.3333, true),
        ("c", 2.0, true),
    ] {
        let r = ratio.to_string();
        let j = run_json(&["pure", "--axis", axis, "--ratio", &r, "--json"]);
        for key in ["axis", "l_over_p", "eigenvalues", "max_re_lambda", "stable"] {
            assert!(j.get(key).is_some(), "missing {key}: {j}");
        }
        assert_eq!(j["axis"], axis);
        assert_eq!(j["l_over_p"].as_f64().unwrap(), ratio);
        assert_eq!(j["stable"], stable, "{axis} at {ratio}");
        let eig: Vec<Vec<f64>> = j["eigenvalues"]
            .as_array()
            .unwrap()
            .iter()
            .map(f64s)
            .collect();
        assert_eq!(eig.len(), 4);
        let max_re = eig.iter().map(|z| z[0]).fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(j["max_re_lambda"].as_f64().unwrap(), max_re);
        // Hamiltonian spectrum: symmetric under λ → −λ (so Σλ = 0).
        let (sr, si) = eig
            .iter()
            .fold((0.0, 0.0), |(a, c), z| (a + z[0], c + z[1]));
        assert!(sr.abs() < 1e-14 && si.abs() < 1e-14, "{eig:?}");
        let lib =
            kirchhoff_floquet::pure::analyse(&b, "abc".find(axis).unwrap(), ratio, 1.0).unwrap();
        assert_eq!(lib.max_re_lambda, max_re);
        // Stability depends on (L/P)² only: a negative ratio (allowed) gives the same.
        let neg = format!("-{r}");
        let jn = run_json(&["pure", "--axis", axis, "--ratio", &neg, "--json"]);
        assert_eq!(jn["stable"], stable);
        assert_close(jn["max_re_lambda"].as_f64().unwrap(), max_re, 1e-14, 1e-15);
        if axis == "a" {
            assert_close(
                j["critical_l_over_p"].as_f64().unwrap(),
                kirchhoff_dynamics::pure::paper_critical_ratio_sq(&b)
                    .unwrap()
                    .sqrt(),
                1e-15,
                0.0,
            );
        }
    }
}

const IC: [&str; 6] = [
    "--p",
    "2,0,0.0001",
    "--l",
    "0.0001,0.0001,1",
    "--t-end",
    "1",
];

/// `integrate` with the IC, one argument replaced (or added), writing `x.parquet`.
fn integrate_with(replace: &[(&'static str, &'static str)]) -> Vec<&'static str> {
    let mut args = vec!["integrate"];
    let mut ic: Vec<&'static str> = IC.to_vec();
    ic.extend(["--out", "x.parquet"]);
    for (flag, value) in replace {
        if let Some(pos) = ic.iter().position(|a| a == flag) {
            ic[pos + 1] = value;
        } else {
            ic.extend([*flag, *value]);
        }
    }
    args.extend(ic);
    args
}

#[test]
fn regress_bad_body_arguments() {
    for flag in ["--a", "--b", "--c", "--rho-s", "--rho-f"] {
        for value in ["0", "-1", "-0.5", "nan", "NaN", "inf", "-inf"] {
            assert_bad(&["body", flag, value], flag);
            // the same through integrate, which must not write its table either
            let mut args = integrate_with(&[]);
            args.extend([flag, value]);
            assert_bad(&args, flag);
        }
        // not a number at all: clap's message names the flag
        assert_bad(&["body", flag, "abc"], flag);
    }
}

#[test]
fn regress_bad_integrate_arguments() {
    for (flag, value) in [
        ("--p", "1,2"),
        ("--p", "a,b,c"),
        ("--p", "1,2,3,4"),
        ("--p", "1,,2"),
        ("--p", "1,nan,0"),
        ("--p", "1,inf,0"),
        ("--l", "1,2"),
        ("--l", "x,0,1"),
        ("--t-end", "0"),
        ("--t-end", "-1"),
        ("--t-end", "nan"),
        ("--t-end", "inf"),
        ("--rtol", "0"),
        ("--rtol", "-1e-10"),
        ("--rtol", "1e-20"),
        ("--rtol", "0.5"),
        ("--rtol", "nan"),
        ("--samples", "1"),
        ("--samples", "-1"),
        ("--samples", "x"),
    ] {
        assert_bad(&integrate_with(&[(flag, value)]), flag);
    }
    // An output path in a folder that does not exist: nothing is created.
    let dir = TempDir::new("missing");
    let args = integrate_with(&[("--out", "missing/x.parquet")]);
    let o = run(dir.path(), &args);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("--out") && err.contains("missing"), "{err}");
    assert!(dir.entries().is_empty());
    // A folder as the output path.
    assert_bad(&integrate_with(&[("--out", ".")]), "--out");
}

#[test]
fn regress_bad_floquet_and_pure_arguments() {
    let fl = |extra: &[&'static str]| {
        let mut v = vec!["floquet", "--mode", "T_c", "--ratio", "3.9231"];
        for pair in extra.chunks(2) {
            if let Some(pos) = v.iter().position(|a| *a == pair[0]) {
                v[pos + 1] = pair[1];
            } else {
                v.extend(pair);
            }
        }
        v
    };
    for mode in ["T_d", "F_ab", "t_c", "T_", "F_bcc", ""] {
        assert_bad(&fl(&["--mode", mode]), "--mode");
    }
    for ratio in ["0", "-1", "nan", "inf", "-inf"] {
        assert_bad(&fl(&["--ratio", ratio]), "--ratio");
    }
    for energy in ["0", "-2", "nan", "inf"] {
        assert_bad(&fl(&["--energy", energy]), "--energy");
    }
    for rtol in ["0", "1", "1e-15", "nan"] {
        assert_bad(&fl(&["--rtol", rtol]), "--rtol");
    }
    assert_bad(&fl(&["--a", "0"]), "--a");
    for axis in ["d", "A", "ab", "0", ""] {
        assert_bad(&["pure", "--axis", axis, "--ratio", "0.3"], "--axis");
    }
    for ratio in ["nan", "inf", "-inf", "x"] {
        assert_bad(&["pure", "--axis", "a", "--ratio", ratio], "--ratio");
    }
    assert_bad(
        &["pure", "--axis", "a", "--ratio", "0.3", "--p", "0"],
        "--p",
    );
}

#[test]
fn regress_missing_argument_is_named() {
    assert_bad(
        &["integrate", "--p", "1,0,0", "--l", "0,0,1", "--t-end", "1"],
        "--out",
    );
    assert_bad(&["floquet", "--ratio", "1"], "--mode");
    assert_bad(&["pure", "--axis", "a"], "--ratio");
}

/// One name per quantity (issue 25): the JSON of `floquet`, `ic` and `orbit find` names
/// `P·P/E` `r` (and `r / M_s` `r_over_ms`), as every table does; the old keys `ratio`,
/// `ratio_over_ms` stay beside them with the same values.
#[test]
fn json_names_p_dot_p_over_e_r_beside_the_old_key() {
    let j = run_json(&["floquet", "--mode", "T_c", "--ratio", "3.9231", "--json"]);
    assert_eq!(j["r"], 3.9231);
    assert_eq!(j["r"], j["ratio"]);
    assert_eq!(j["r_over_ms"], j["ratio_over_ms"]);
    assert!(j["r_over_ms"].as_f64().unwrap() > 0.0);
    let j = run_json(&["floquet", "--mode", "F_ac", "--ratio", "2", "--json"]);
    assert_eq!(j["exists"], false);
    assert_eq!(j["r"], 2.0);
    assert_eq!(j["r"], j["ratio"]);
    // the README's example (Fig. 5's caption); `ic` prints its JSON over several lines
    let dir = TempDir::new("ic-json");
    let j: Value = serde_json::from_str(&run_ok(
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
    ))
    .unwrap();
    let inv = &j["solutions"][0]["invariants"];
    let r = inv["p_dot_p"].as_f64().unwrap() / inv["energy"].as_f64().unwrap();
    assert_eq!(inv["r"].as_f64().unwrap(), r);
    assert_eq!(inv["r"], inv["ratio"]);
    assert_eq!(inv["r_over_ms"], inv["ratio_over_ms"]);
}
