//! The zone finder on bodies other than the paper's: the scale-free window rule
//! (`[zones] min_width_rel`) and the independent checks near separatrices.
//!
//! References: `r = P·P/E` has units of mass. Scaling the body by `s` (all semiaxes)
//! multiplies `M`, `I` and `M_s` by `s³`; scaling both densities by `k` multiplies them by
//! `k`. Either way the equations in `r / M` are unchanged (DESIGN.md §1, scaling), so the
//! boundaries scale exactly by `s³` (or `k`) and a scale-free rule must give the same zones.

use kirchhoff_sweep::plan::Plan;
use kirchhoff_sweep::spec::SpecFile;
use kirchhoff_sweep::zones::{BoundaryKind, WindowRule, ZoneMap, window_rule, zone_map};
use std::path::Path;

/// The paper's zone spec with the body's lines replaced.
fn spec(body: &str, zones: &str) -> SpecFile {
    let text = format!(
        "name = \"t\"\nmodes = \"all\"\n[body]\n{body}\n[ratio]\nexistence = 400\n\
         end_points = 400\nend_min = 1e-10\n[tolerances]\nrtol = 1e-10\n\
         boundary_rtol = 1e-13\nboundary_r_tol = 1e-11\n[zones]\n{zones}\n"
    );
    SpecFile::parse(Path::new("t.toml"), text).unwrap()
}

fn map(body: &str, zones: &str) -> (ZoneMap, WindowRule) {
    let s = spec(body, zones);
    let plan = Plan::from_spec(&s, None).unwrap();
    let rule = window_rule(&s).unwrap();
    (zone_map(&plan, rule).unwrap(), rule)
}

/// Zone names and whether each is a window.
fn names(m: &ZoneMap) -> Vec<(String, bool)> {
    m.zones.iter().map(|z| (z.zone.clone(), z.window)).collect()
}

const PAPER: &str = "a = 1.0\nb = 0.8\nc = 0.6\nrho_s = 1.0\nrho_f = 1.0";

#[test]
fn relative_default_gives_the_paper_zones_as_the_absolute_width_did() {
    let (rel, rule) = map(PAPER, "");
    assert_eq!(rule, WindowRule::DEFAULT);
    let (abs, _) = map(PAPER, "min_width = 0.01");
    assert_eq!(names(&rel), names(&abs));
    assert_eq!(rel.zones, abs.zones);
    assert_eq!(rel.zones.iter().filter(|z| !z.window).count(), 11);
    assert_eq!(rel.zones.iter().filter(|z| z.window).count(), 8);
}

#[test]
fn relative_rule_is_invariant_under_scaling_the_absolute_is_not() {
    // s = 0.3: M scales by 0.027, zone 2 (0.090 wide in r for the paper's body) becomes
    // 0.0024 wide, under an absolute 0.01 a "window"; under the relative rule a zone
    let s: f64 = 0.3;
    let small = format!(
        "a = {}\nb = {}\nc = {}\nrho_s = 1.0\nrho_f = 1.0",
        s,
        0.8 * s,
        0.6 * s
    );
    let (paper, _) = map(PAPER, "");
    let (rel, _) = map(&small, "");
    let (abs, _) = map(&small, "min_width = 0.01");
    assert_eq!(names(&rel), names(&paper));
    let s3 = s.powi(3);
    for (z, p) in rel.zones.iter().zip(&paper.zones) {
        assert_eq!((&z.present, &z.unstable), (&p.present, &p.unstable));
        // the boundaries are located to 1e-11 in r (boundary_r_tol) on each body
        assert!((z.r_hi - s3 * p.r_hi).abs() <= 1e-11 + 1e-9 * p.r_hi * s3);
    }
    assert!(
        abs.zones.iter().filter(|z| !z.window).count() < 11,
        "the absolute rule should lose zones on the small body: {:?}",
        names(&abs)
    );
    // densities scaled by 20 (a heavy body, r up to 144): the same zones again
    let (heavy, _) = map("a = 1.0\nb = 0.8\nc = 0.6\nrho_s = 20.0\nrho_f = 20.0", "");
    assert_eq!(names(&heavy), names(&paper));
}

#[test]
fn every_stability_boundary_keeps_a_check_inside_its_range() {
    // a flat, light body: its boundaries crowd its separatrices; the check offset is at
    // most half the distance to the nearer end of the mode's range, so both checks exist
    let (m, _) = map("a = 1.0\nb = 0.7\nc = 0.1\nrho_s = 0.2\nrho_f = 1.0", "");
    let body = Plan::from_spec(
        &spec("a = 1.0\nb = 0.7\nc = 0.1\nrho_s = 0.2\nrho_f = 1.0", ""),
        None,
    )
    .unwrap()
    .bodies[0]
        .body
        .clone();
    let mut n = 0;
    for b in m
        .boundaries
        .iter()
        .filter(|b| b.kind == BoundaryKind::Stability)
    {
        let (lo, hi) = b.mode.existence(&body);
        let h = b.check_offset.unwrap();
        assert!(h > 0.0 && h <= 0.5 * (b.r - lo).min(hi - b.r), "{b:?}");
        let (below, above) = (b.check_below.unwrap(), b.check_above.unwrap());
        assert!(below.signum() != above.signum(), "{b:?}");
        n += 1;
    }
    assert!(n > 0);
}

#[test]
fn bad_window_rules_are_refused_at_their_key() {
    let err = |z: &str| {
        let s = spec(PAPER, z);
        window_rule(&s).unwrap_err().to_string()
    };
    assert!(err("min_width = 0.01\nmin_width_rel = 0.01").contains("zones.min_width_rel"));
    assert!(err("min_width_rel = 1.5").contains("must be a finite number in [0, 1)"));
    assert!(err("min_width_rel = -0.1").contains("zones.min_width_rel"));
    assert!(err("min_width = -1").contains("zones.min_width"));
}
