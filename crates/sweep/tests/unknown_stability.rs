//! Failed points are never counted as stable (issue 27, item 4): a mode whose points fail
//! (`status = failed`, the work budget spent) has unknown stability there, with a
//! warning; a failure between samples of different stability leaves the boundary's
//! location unknown (the unknown stretch is the interval it lies in); an atlas body with
//! such points is `partial`, with its warnings counted and no structure class.

use kirchhoff_dynamics::planar::Mode;
use kirchhoff_sweep::Silent;
use kirchhoff_sweep::atlas::classes::sequence;
use kirchhoff_sweep::atlas::{AtlasPlan, atlas_blocks, compute_body};
use kirchhoff_sweep::plan::Plan;
use kirchhoff_sweep::spec::SpecFile;
use kirchhoff_sweep::table::{Column, Table};
use kirchhoff_sweep::zones::{
    BoundaryKind, Sample, Warning, ZoneMap, window_rule, zone_map, zone_map_from_samples,
};
use std::path::Path;

/// The legal but extreme tensor body of issue 11 (`tests/work_budget.rs`): its
/// out-of-plane motion about `c` (`I_a = 1e-6`) is some 10⁹ times faster than the orbit,
/// so every point of `T_c` and `F_cb` spends the work budget (10⁶ steps) and fails; the
/// other modes evaluate.
const EXTREME: &str = "name = \"budget\"\nmodes = \"all\"\n[body]\nm = [1, 1.0000001, 1e6]\n\
i = [1e-6, 1, 1e6]\n[ratio]\nexistence = 3\nend_points = 1\nend_min = 1e-3\n";

/// The same body as an atlas's one tensor body (the base body stays the default
/// ellipsoid).
const EXTREME_ATLAS: &str = "name = \"budget\"\nmodes = \"all\"\n[ratio]\nexistence = 3\n\
end_points = 1\nend_min = 1e-3\n[atlas.tensors]\nm_a = 1\nm_b = 1.0000001\nm_c = 1e6\n\
i_a = 1e-6\ni_b = 1\ni_c = 1e6\n";

fn spec(text: &str) -> SpecFile {
    SpecFile::parse(Path::new("budget.toml"), text.to_string()).unwrap()
}

fn map_of(text: &str) -> (Plan, ZoneMap) {
    let s = spec(text);
    let plan = Plan::from_spec(&s, None).unwrap();
    let map = zone_map(&plan, window_rule(&s).unwrap()).unwrap();
    (plan, map)
}

/// The `(lo, hi)` of the unknown-stability warnings of `mode`.
fn unknown_warnings(map: &ZoneMap, mode: &str) -> Vec<(f64, f64, Vec<f64>)> {
    map.warnings
        .iter()
        .filter_map(|w| match w {
            Warning::UnknownStability {
                mode: m,
                lo,
                hi,
                hidden,
                ..
            } if *m == mode => Some((*lo, *hi, hidden.clone())),
            _ => None,
        })
        .collect()
}

#[test]
fn fault_modes_whose_points_all_fail_have_unknown_stability_with_a_warning() {
    let (plan, map) = map_of(EXTREME);
    let body = &plan.bodies[0].body;
    let failing = ["T_c", "F_cb"];
    // the premise: every point of T_c and F_cb failed, every other point evaluated
    for s in &map.samples {
        let name = s.mode.label(body);
        assert_eq!(!s.ok, failing.contains(&name), "{name} at r = {}", s.ratio);
    }
    for name in failing {
        let mode = Mode::parse(name, body).unwrap();
        let (lo, hi) = mode.existence(body);
        // one warning over the whole range, which names the mode and the failure
        assert_eq!(unknown_warnings(&map, name), [(lo, hi, vec![])], "{name}");
        let text = map
            .warnings
            .iter()
            .map(|w| w.to_string())
            .find(|w| w.starts_with(name))
            .unwrap();
        assert!(text.contains("stability unknown"), "{text}");
        assert!(text.contains("work budget spent"), "{text}");
        // wherever the mode exists, its stability is unknown: never stable, never
        // claimed unstable, and no stability boundary of it
        let mut covered = 0.0;
        for z in map.zones.iter().filter(|z| z.present.contains(&name)) {
            assert!(z.unknown.contains(&name), "{name} in {z:?}");
            assert!(!z.unstable.contains(&name), "{name} in {z:?}");
            if !z.window {
                covered += z.r_hi.min(hi) - z.r_lo.max(lo);
            }
        }
        assert_eq!(covered, hi - lo, "{name}: the zones cover its range");
        assert!(
            !map.boundaries
                .iter()
                .any(|b| b.mode_name == name && b.kind == BoundaryKind::Stability)
        );
    }
    // the modes that evaluate are never unknown
    for z in &map.zones {
        assert!(z.unknown.iter().all(|n| failing.contains(n)), "{z:?}");
    }
    assert!(map.is_partial());
}

#[test]
fn fault_a_failure_between_samples_of_different_stability_hides_where_the_boundary_is() {
    // The paper's body on a coarse grid: its T_c boundaries, then the same samples with
    // the two on either side of the first T_c boundary marked failed (as a spent budget
    // leaves them: no trace). The boundary must not be claimed anywhere between the
    // evaluated samples around the failures, whose stretch is unknown for T_c with the
    // crossing named as hidden; everything else is as before.
    let text = "modes = \"all\"\n[ratio]\nexistence = 40\nend_points = 20\nend_min = 1e-8\n";
    let s = spec(text);
    let plan = Plan::from_spec(&s, None).unwrap();
    let rule = window_rule(&s).unwrap();
    let full = zone_map(&plan, rule).unwrap();
    assert!(!full.is_partial(), "{:?}", full.warnings);
    // (from the samples as they are: the same map, bitwise)
    let again = zone_map_from_samples(&plan, rule, full.samples.clone(), &Silent).unwrap();
    assert_eq!(
        (&again.zones, &again.boundaries),
        (&full.zones, &full.boundaries)
    );
    assert_eq!(again.warnings, full.warnings);
    let body = &plan.bodies[0].body;
    let tc = Mode::parse("T_c", body).unwrap();
    let b = full
        .boundaries
        .iter()
        .find(|b| b.mode == tc && b.kind == BoundaryKind::Stability)
        .expect("a T_c boundary");
    let mut tc_rows: Vec<Sample> = full
        .samples
        .iter()
        .filter(|s| s.mode == tc)
        .copied()
        .collect();
    tc_rows.sort_by(|a, b| a.ratio.total_cmp(&b.ratio));
    let k = tc_rows.iter().position(|s| s.ratio > b.r).unwrap();
    let (fail_lo, fail_hi) = (tc_rows[k - 1].ratio, tc_rows[k].ratio);
    let (lo, hi) = (tc_rows[k - 2].ratio, tc_rows[k + 1].ratio);
    let samples: Vec<Sample> = full
        .samples
        .iter()
        .map(|s| {
            if s.mode == tc && (s.ratio == fail_lo || s.ratio == fail_hi) {
                Sample {
                    ok: false,
                    trace: None,
                    trace_tol: None,
                    lambda: None,
                    ..*s
                }
            } else {
                *s
            }
        })
        .collect();
    let map = zone_map_from_samples(&plan, rule, samples, &Silent).unwrap();
    let level = b.level.unwrap();
    assert_eq!(unknown_warnings(&map, "T_c"), [(lo, hi, vec![level])]);
    let w = map
        .warnings
        .iter()
        .map(|w| w.to_string())
        .find(|w| w.starts_with("T_c"));
    let w = w.unwrap();
    assert!(
        w.contains(&format!("Tr C = {level} is crossed in it")),
        "{w}"
    );
    assert!(w.contains("2 of the mode's"), "{w}");
    // no T_c boundary inside the stretch; the others are all still there
    assert!(
        !map.boundaries
            .iter()
            .any(|x| x.mode == tc && x.r > lo && x.r < hi),
        "{:?}",
        map.boundaries
    );
    let outside = |v: &[kirchhoff_sweep::zones::Boundary]| -> Vec<(String, u64)> {
        v.iter()
            .filter(|x| !(x.mode == tc && x.r > lo && x.r < hi))
            .map(|x| (x.mode_name.to_string(), x.r.to_bits()))
            .collect()
    };
    assert_eq!(outside(&map.boundaries), outside(&full.boundaries));
    // the stretch is a zone part (zone or window) of unknown T_c stability: its edges
    // are the stretch's ends, and T_c is neither stable nor unstable there
    let parts: Vec<_> = map
        .zones
        .iter()
        .filter(|z| z.unknown.contains(&"T_c"))
        .collect();
    assert!(!parts.is_empty());
    for z in &parts {
        assert!(!z.unstable.contains(&"T_c"), "{z:?}");
    }
    let lo_edge = map
        .zones
        .iter()
        .any(|z| z.unknown.contains(&"T_c") && z.r_lo == lo);
    let hi_edge = map
        .zones
        .iter()
        .any(|z| z.unknown.contains(&"T_c") && z.r_hi == hi);
    assert!(lo_edge && hi_edge, "{:#?}", map.zones);
    assert!(map.is_partial());
    // away from the stretch the characters are those of the full map
    let at = |m: &ZoneMap, r: f64| {
        m.zones
            .iter()
            .filter(|z| z.r_lo < r && r < z.r_hi)
            .min_by(|a, b| (a.r_hi - a.r_lo).total_cmp(&(b.r_hi - b.r_lo)))
            .map(|z| (z.present.clone(), z.unstable.clone()))
    };
    for r in [0.5 * lo, 0.5 * (hi + tc.existence(body).1)] {
        assert_eq!(at(&map, r), at(&full, r), "r = {r}");
    }
}

fn column<'a>(t: &'a Table, name: &str) -> &'a Column {
    &t.fields.iter().find(|f| f.name == name).unwrap().data
}

#[test]
fn fault_an_atlas_body_with_failed_points_is_partial_with_warnings_and_no_class() {
    // the extreme body as the atlas's one tensor body
    let text = EXTREME_ATLAS.to_string();
    let plan = AtlasPlan::from_spec(&spec(&text), None).unwrap();
    assert_eq!(plan.len(), 1);
    let out = compute_body(&plan, 0, &Silent).unwrap();
    assert_eq!(out.status(), "partial");
    assert_eq!(out.class(), None);
    let map = out.map.as_ref().unwrap();
    assert!(map.is_partial());
    // the sequence marks the unknown modes
    assert!(sequence(map).contains("T_c?"), "{}", sequence(map));
    let mut tables = vec![];
    let summary = atlas_blocks(&plan, 0..1, &Silent, |t| {
        tables.push(t);
        Ok(())
    })
    .unwrap();
    assert_eq!((summary.partial, summary.failed), (1, 0));
    assert!(summary.classes.is_empty());
    assert!(summary.bodies[0].partial && summary.bodies[0].class.is_none());
    assert!(
        summary
            .warnings
            .iter()
            .any(|w| w.contains("T_c: stability unknown"))
    );
    let bodies = &tables[0][0];
    match column(bodies, "status") {
        Column::Str(v) => assert_eq!(v, &["partial"]),
        c => panic!("{c:?}"),
    }
    match column(bodies, "n_warnings") {
        Column::OptI64(v) => assert!(v[0].is_some_and(|n| n >= 2), "{v:?}"),
        c => panic!("{c:?}"),
    }
    for name in ["class", "canonical_sequence"] {
        match column(bodies, name) {
            Column::OptStr(v) => assert_eq!(v, &[None], "{name}"),
            c => panic!("{c:?}"),
        }
    }
    // and the zones table says which modes are unknown where
    match column(&tables[0][1], "modes_unknown") {
        Column::StrList(v) => assert!(v.iter().any(|s| s.join(",").contains("T_c")), "{v:?}"),
        c => panic!("{c:?}"),
    }
}
