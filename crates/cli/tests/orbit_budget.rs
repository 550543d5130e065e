//! `kirchhoff orbit continue --at-boundary` (issue 27, item 6): with `--max-points 4`
//! the branch point of `T_c` near `r = 2.2705` was "not there", with 5 it was. Where a
//! branch point is must not depend on how many points of the new family are kept: the
//! mode is scanned with its own bound, and a family too short to follow ends with
//! `max_points reached` but starts at the same branch point.

mod common;
use common::{TempDir, run};

#[test]
fn regress_branch_point_does_not_depend_on_max_points_issue27() {
    let d = TempDir::new("orbit-budget");
    let mut found = Vec::new();
    for n in ["2", "3", "4", "5", "50"] {
        let o = run(
            d.path(),
            &[
                "orbit",
                "continue",
                "--from-mode",
                "T_c",
                "--at-boundary",
                "2.2705",
                "--max-points",
                n,
            ],
        );
        assert!(
            o.status.success(),
            "--max-points {n}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let fam = &v["families"][0];
        let name = fam["family"].as_str().unwrap().to_string();
        assert!(name.starts_with("T_c/branch_point@2.2705"), "{n}: {name}");
        let points = fam["points"].as_u64().unwrap();
        let r0 = fam["r_range"][0].as_f64().unwrap();
        let r1 = fam["r_range"][1].as_f64().unwrap();
        // the family starts at the branch point (named with r to 10 decimals) and moves
        // away from it, up or down: its start is the end of the range nearer the name
        let r_named: f64 = name.rsplit('@').next().unwrap().parse().unwrap();
        let r_start = if (r0 - r_named).abs() <= (r1 - r_named).abs() {
            r0
        } else {
            r1
        };
        assert!(
            (r_start - r_named).abs() <= 5e-11,
            "{n}: {r_start} vs {name}"
        );
        if n != "50" {
            assert_eq!(fam["stop"], "max_points reached", "{n}: {fam}");
            assert_eq!(points, n.parse::<u64>().unwrap(), "{n}: {fam}");
        }
        found.push((n, name, r_start));
    }
    // the branch point's name (r to 10 decimals) and the family's start agree; the
    // start is the located point itself, the same scan for every budget: to 1e-12
    // (the event location tolerance in arclength) in r
    let (_, name0, r0) = &found[0];
    for (n, name, r) in &found {
        assert_eq!(name, name0, "--max-points {n}");
        assert!((r - r0).abs() <= 1e-12, "--max-points {n}: {r} vs {r0}");
    }
}
