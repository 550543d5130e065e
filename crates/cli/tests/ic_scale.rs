//! `kirchhoff ic` at every scale (issue 27, item 7): `--pp 1e-100` said "the real roots
//! give |P| = -0" (roots ±1e-50 merged by an absolute tolerance, then printed to 12
//! decimals), and `--p-dir 1e160,0,0` was "zero" (its square overflowed). Each solution
//! is checked by recomputing `P·P`, `E` and `L·P` from the printed state and the printed
//! body (the paper's, diagonal: `E = ½(Σ P²/M + Σ L²/I)`) to 1e-12 relative.

mod common;

use common::{BIN, stderr};
use serde_json::Value;
use std::process::Command;

fn ic(args: &[&str]) -> std::process::Output {
    Command::new(BIN)
        .arg("ic")
        .args(args)
        .output()
        .expect("the kirchhoff binary runs")
}

/// A solution's `(P, L)`.
type PL = ([f64; 3], [f64; 3]);

/// The solutions of a successful run, and the report.
fn solutions(args: &[&str]) -> (Vec<PL>, Value) {
    let o = ic(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let v3 = |x: &Value| {
        let a = x.as_array().unwrap();
        [0, 1, 2].map(|k| a[k].as_f64().unwrap())
    };
    let sols = v["solutions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| (v3(&s["p"]), v3(&s["l"])))
        .collect();
    (sols, v)
}

/// `(P·P, E, L·P, |P||L|)` recomputed from a state and the report's diagonal body.
fn invariants(report: &Value, p: [f64; 3], l: [f64; 3]) -> [f64; 4] {
    let d = |k: &str| {
        let a = report["body"][k].as_array().unwrap();
        [0, 1, 2].map(|n| a[n].as_f64().unwrap())
    };
    let (m, i) = (d("M_diag"), d("I_diag"));
    let pp: f64 = p.iter().map(|x| x * x).sum();
    let ll: f64 = l.iter().map(|x| x * x).sum();
    let e = 0.5
        * (0..3)
            .map(|n| p[n] * p[n] / m[n] + l[n] * l[n] / i[n])
            .sum::<f64>();
    let lp: f64 = (0..3).map(|n| l[n] * p[n]).sum();
    [pp, e, lp, pp.sqrt() * ll.sqrt()]
}

fn close(what: &str, got: f64, want: f64, scale: f64) {
    let err = (got - want).abs() / want.abs().max(scale);
    assert!(err <= 1e-12, "{what}: {got:e} vs {want:e} (rel {err:e})");
}

#[test]
fn regress_tiny_pp_roots_are_not_merged_issue27() {
    // the issue's `--pp 1e-100`: P_a = ±1e-50, the positive root kept
    let (sols, rep) = solutions(&["--pp", "1e-100", "--p", "+?,0,0"]);
    assert_eq!(sols.len(), 1, "{rep}");
    close("P_a", sols[0].0[0], 1e-50, 0.0);
    // both roots without a sign
    let (sols, _) = solutions(&["--pp", "1e-100", "--p", "?,0,0"]);
    assert_eq!(sols.len(), 2);
    assert!(sols[0].0[0] < 0.0 && sols[1].0[0] > 0.0);
    // as a magnitude, with an energy that puts L at another scale
    let args = [
        "--pp", "1e-100", "--p-dir", "1,0,0", "--energy", "1", "--l-dir", "0,1,0", "--lp", "0",
    ];
    let (sols, rep) = solutions(&args);
    assert_eq!(sols.len(), 1, "{rep}");
    let [pp, e, lp, s] = invariants(&rep, sols[0].0, sols[0].1);
    close("P·P", pp, 1e-100, 0.0);
    close("E", e, 1.0, 0.0);
    close("L·P", lp, 0.0, s);
}

#[test]
fn regress_huge_and_tiny_directions_issue27() {
    // `--p-dir 1e160,0,0` was called zero (its square overflowed), 1e-170 likewise
    // (underflow): any nonzero finite direction is a direction
    for dir in ["1e160,0,0", "1e-170,0,0", "1e300,1e300,0", "5e-324,0,0"] {
        let (sols, rep) = solutions(&["--pp", "2", "--p-dir", dir]);
        assert_eq!(sols.len(), 1, "{dir}: {rep}");
        let p = sols[0].0;
        close("P·P", p.iter().map(|x| x * x).sum(), 2.0, 0.0);
        let want = if dir.starts_with("1e300") {
            [1.0, 1.0, 0.0]
        } else {
            [2f64.sqrt(), 0.0, 0.0]
        };
        for k in 0..3 {
            close(dir, p[k], want[k], 1.0);
        }
    }
    // the zero direction is still refused, naming the flag
    let o = ic(&["--pp", "2", "--p-dir", "0,0,0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--p-dir"), "{}", stderr(&o));
}

#[test]
fn regress_tiny_roots_are_printed_as_numbers_issue27() {
    // L·P = -1e-60 with P = (1, 0, 0) needs L_a = -1e-60 < 0: excluded by +?, and the
    // message names the root (it printed "-0")
    let o = ic(&["--lp", "-1e-60", "--p", "1,0,0", "--l", "+?,0,0"]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(err.contains("L_a = -1e-60"), "{err}");
    assert!(!err.contains("-0,") && !err.contains("= -0\n"), "{err}");
}

#[test]
fn metamorphic_ic_at_every_scale() {
    // Figure zone7fol, dark grey (the module docs of `ic`), scaled: the state by s, the
    // targets by s². P·P from 1e-100 to 1e100: one solution at every scale, equal to s
    // times the unscaled one (to 1e-12), with its invariants recomputed to 1e-12.
    let run = |s: f64| {
        let (pp, e, lc) = (446.3902 * s * s, 85.6795 * s * s, 0.02 * s);
        let l = format!("+?,0,{lc:e}");
        let (pp_s, e_s) = (format!("{pp:e}"), format!("{e:e}"));
        let args = [
            "--pp", &pp_s, "--energy", &e_s, "--lp", "0", "--p", "0,-?,0", "--l", &l,
        ];
        let (sols, rep) = solutions(&args);
        assert_eq!(sols.len(), 1, "s = {s:e}: {rep}");
        let (p, l) = sols[0];
        let [gpp, ge, glp, sc] = invariants(&rep, p, l);
        close("P·P", gpp, pp, 0.0);
        close("E", ge, e, 0.0);
        close("L·P", glp, 0.0, sc);
        (p, l)
    };
    let (p1, l1) = run(1.0);
    for k in -50..=50 {
        let s = 10f64.powi(k);
        let (p, l) = run(s);
        for n in 0..3 {
            close("P", p[n], s * p1[n], s * p1[1].abs());
            close("L", l[n], s * l1[n], s * l1[0].abs());
        }
    }
    // and with P and L at unrelated scales: |P| from 1e-50 to 1e50 with |L| up to 1e50
    for (pp, e) in [
        ("1e-100", "1"),
        ("1e-100", "1e100"),
        ("1", "1e100"),
        ("1e100", "1e100"),
    ] {
        let args = ["--pp", pp, "--energy", e, "--p", "+?,0,0", "--l", "0,+?,0"];
        let (sols, rep) = solutions(&args);
        assert_eq!(sols.len(), 1, "{rep}");
        let [gpp, ge, glp, sc] = invariants(&rep, sols[0].0, sols[0].1);
        close("P·P", gpp, pp.parse().unwrap(), 0.0);
        close("E", ge, e.parse().unwrap(), 0.0);
        close("L·P", glp, 0.0, sc);
    }
}
