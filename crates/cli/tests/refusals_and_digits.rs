//! Issue 27's small defects: a `[zones]` table given to `kirchhoff sweep` (and its Slurm
//! job) is refused naming the key, `orbit continue --ds-max` is bounded by the unit body's
//! scale, and `kirchhoff body` prints significant digits (a thin disk's `M_s` is not
//! `0.0000000000`).

mod common;
use common::{TempDir, ok, usage_error};
use serde_json::Value;

/// `kirchhoff sweep` numbers no zones: a spec with a `[zones]` table is refused (exit 2,
/// one line naming the spec's line and the key, nothing written), as the atlas's table
/// is; without the table the same spec runs.
#[test]
fn regress_sweep_refuses_a_zones_table() {
    let d = TempDir::new("refuse-zones");
    let base = "name = \"tiny\"\nmodes = [\"T_c\"]\n[ratio]\nvalues = [1.0, 2.0]\n";
    std::fs::write(
        d.path().join("z.toml"),
        format!("{base}[zones]\nmin_width_rel = 0.01\n"),
    )
    .unwrap();
    std::fs::write(d.path().join("s.toml"), base).unwrap();
    let before = d.entries();
    let o = usage_error(
        d.path(),
        &["sweep", "z.toml", "--out", "o"],
        "z.toml:5:1: key `zones`",
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("kirchhoff zones"));
    assert_eq!(d.entries(), before, "wrote files");
    usage_error(
        d.path(),
        &["slurm", "z.toml", "--shards", "2", "--out", "run"],
        "z.toml:5:1: key `zones`",
    );
    assert_eq!(d.entries(), before, "wrote files");
    ok(d.path(), &["sweep", "s.toml", "--out", "o"]);
}

/// `--ds-max` is an arclength in the units of the unit body (the body scaled to the
/// paper's `M_max`, where every `r ≤ 2M_max° = 7.2118`): a step beyond that scale is
/// refused naming the flag and the allowed range; the bound itself is accepted.
#[test]
fn regress_orbit_continue_bounds_ds_max() {
    let d = TempDir::new("ds-max");
    let cont = [
        "orbit",
        "continue",
        "--from-mode",
        "T_c",
        "--at-boundary",
        "2.2705",
    ];
    for v in ["1e300", "7.3", "1e3"] {
        let o = usage_error(
            d.path(),
            &[&cont[..], &["--ds-max", v]].concat(),
            "--ds-max",
        );
        let e = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(
            e.starts_with("error: --ds-max:") && e.contains("7.2117"),
            "{e}"
        );
    }
    // 2·M_max° itself (the paper's body's M_c = 3.6058897341, crates/cli/tests/cli.rs)
    let v: Value = serde_json::from_str(&ok(
        d.path(),
        &[&cont[..], &["--ds-max", "7.2", "--max-points", "3"]].concat(),
    ))
    .unwrap();
    assert!(v["families"].is_array(), "{v}");
}

/// Every quantity `kirchhoff body` prints reads back as the JSON's value to its printed
/// digits, also for a thin disk (`b = 1e-20`: `M_s = 4.19e-20`, `α_b → 2`, `α_a, α_c ∝
/// b`), where a fixed 10 decimals printed zeros.
#[test]
fn regress_body_prints_significant_digits() {
    let d = TempDir::new("body-digits");
    for b in ["0.8", "1e-20", "1e-8"] {
        let args = ["body", "--a", "1", "--b", b, "--c", "1"];
        let j: Value =
            serde_json::from_str(&ok(d.path(), &[&args[..], &["--json"]].concat())).unwrap();
        let text = ok(d.path(), &args);
        let line = |key: &str| {
            text.lines()
                .find(|l| l.starts_with(key))
                .unwrap_or_else(|| panic!("no {key} in {text}"))
                .to_string()
        };
        // the numbers of a line, in order
        let numbers = |l: &str| -> Vec<f64> {
            l.split(['(', ')', ',', '='])
                .filter_map(|w| w.trim().parse::<f64>().ok())
                .collect()
        };
        let want = |key: &str| -> Vec<f64> {
            match &j[key] {
                Value::Array(a) => a.iter().map(|v| v.as_f64().unwrap()).collect(),
                v => vec![v.as_f64().unwrap()],
            }
        };
        let mut abg = want("alpha_beta_gamma");
        abg.push(abg.iter().sum());
        for (key, json, digits) in [
            ("M   =", want("M"), 11),
            ("I   =", want("I"), 11),
            ("M_s =", want("M_s"), 11),
            ("alpha, beta, gamma =", abg, 12),
        ] {
            let got = numbers(&line(key));
            assert_eq!(got.len(), json.len(), "b = {b}: {key} {got:?}");
            for (g, w) in got.iter().zip(&json) {
                // to half a unit in the last printed digit
                let tol = 0.5 * 10f64.powi(1 - digits) * w.abs() * 10.0;
                assert!(
                    (g - w).abs() <= tol && (*w == 0.0 || *g != 0.0),
                    "b = {b}: {key} prints {g} for {w}"
                );
            }
        }
    }
}
