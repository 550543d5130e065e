//! The atlas against `kirchhoff zones`: a body's map in the atlas is the zone finder on
//! that body alone (bitwise), tensor bodies agree with the ellipsoids they come from, and
//! a body with its axes relabelled gives the same zones with relabelled modes.

use kirchhoff_dynamics::Body;
use kirchhoff_sweep::atlas::classes::{canonical_sequence, class_id, relabel, sequence};
use kirchhoff_sweep::atlas::{AtlasPlan, compute_body};
use kirchhoff_sweep::plan::Plan;
use kirchhoff_sweep::spec::SpecFile;
use kirchhoff_sweep::zones::{ZoneMap, window_rule, zone_map};
use kirchhoff_sweep::{Silent, paper};
use std::path::Path;

/// The paper's zone spec (sweeps/zones.toml) with `extra` appended.
fn atlas_spec(extra: &str) -> SpecFile {
    let base = paper::zones_spec().text;
    SpecFile::parse(Path::new("atlas.toml"), format!("{base}\n{extra}")).unwrap()
}

fn body_map(plan: &AtlasPlan, index: usize) -> ZoneMap {
    compute_body(plan, index, &Silent).unwrap().map.unwrap()
}

fn paper_map() -> ZoneMap {
    let spec = paper::zones_spec();
    let plan = Plan::from_spec(&spec, None).unwrap();
    zone_map(&plan, window_rule(&spec).unwrap()).unwrap()
}

#[test]
fn paper_body_in_a_family_is_kirchhoff_zones_bitwise() {
    let spec = atlas_spec("[atlas.families.b]\nparam = \"b\"\nvalues = [0.7, 0.8]\n");
    let plan = AtlasPlan::from_spec(&spec, None).unwrap();
    assert_eq!(plan.len(), 2);
    let b = plan.body(1).unwrap();
    assert_eq!((b.set.as_str(), b.p), ("b", Some(0.8)));
    assert_eq!(b.point.body, Body::paper());
    let m = body_map(&plan, 1);
    let z = paper_map();
    assert_eq!(m.zones, z.zones);
    assert_eq!(m.boundaries, z.boundaries);
    assert_eq!(m.zones.iter().filter(|z| !z.window).count(), 11);
    // the sequence of §3.3: zone by zone the unstable modes
    assert_eq!(
        sequence(&m),
        "T_b | T_b T_c | T_c | - | T_c | T_a T_c | T_a T_b T_c | T_a F_bc F_cb | F_bc F_cb \
         | F_bc | -"
    );
    assert_eq!(canonical_sequence(&m, &Body::paper()), sequence(&m));
}

/// `[atlas.tensors]` with one value per key.
fn tensor_spec(m: [f64; 3], i: [f64; 3]) -> SpecFile {
    atlas_spec(&format!(
        "[atlas.tensors]\nm_a = {:?}\nm_b = {:?}\nm_c = {:?}\ni_a = {:?}\ni_b = {:?}\ni_c = {:?}\n",
        m[0], m[1], m[2], i[0], i[1], i[2]
    ))
}

#[test]
fn tensor_body_of_the_paper_ellipsoid_gives_its_zones() {
    let p = Body::paper();
    let plan = AtlasPlan::from_spec(&tensor_spec(p.m_diag(), p.i_diag()), None).unwrap();
    let b = plan.body(0).unwrap();
    assert_eq!(
        (b.point.body.m_diag(), b.point.body.i_diag()),
        (p.m_diag(), p.i_diag())
    );
    let m = body_map(&plan, 0);
    let z = paper_map();
    assert_eq!(m.zones.len(), z.zones.len());
    for (a, b) in m.boundaries.iter().zip(&z.boundaries) {
        assert_eq!((a.mode, a.kind, a.level), (b.mode, b.kind, b.level));
        // the boundary tolerance (boundary_r_tol = 1e-11); the Body differs only in how
        // it was made (no solid mass recorded)
        assert!((a.r - b.r).abs() <= 2e-11, "{a:?} {b:?}");
    }
}

#[test]
fn relabelled_axes_give_the_same_zones_relabelled() {
    let p = Body::paper();
    let (m, i) = (p.m_diag(), p.i_diag());
    // body 2's axis 0 is the paper's c, axis 1 its a, axis 2 its b: the paper's mode
    // names map a → b, b → c, c → a
    let letters = ['b', 'c', 'a'];
    let m2 = [m[2], m[0], m[1]];
    let i2 = [i[2], i[0], i[1]];
    let p1 = AtlasPlan::from_spec(&tensor_spec(m, i), None).unwrap();
    let p2 = AtlasPlan::from_spec(&tensor_spec(m2, i2), None).unwrap();
    let (z1, z2) = (body_map(&p1, 0), body_map(&p2, 0));
    assert_eq!(z1.zones.len(), z2.zones.len());
    for (a, b) in z1.zones.iter().zip(&z2.zones) {
        assert_eq!(a.zone, b.zone);
        assert_eq!(a.window, b.window);
        assert!((a.r_lo - b.r_lo).abs() <= 2e-11 && (a.r_hi - b.r_hi).abs() <= 2e-11);
        let mut u: Vec<String> = a.unstable.iter().map(|n| relabel(n, &letters)).collect();
        let mut v: Vec<String> = b.unstable.iter().map(|n| n.to_string()).collect();
        u.sort();
        v.sort();
        assert_eq!(u, v, "zone {}", a.zone);
        let mut u: Vec<String> = a.present.iter().map(|n| relabel(n, &letters)).collect();
        let mut v: Vec<String> = b.present.iter().map(|n| n.to_string()).collect();
        u.sort();
        v.sort();
        assert_eq!(u, v, "zone {}", a.zone);
    }
    // body 2 has M_b < M_c < M_a: its own names differ (e.g. F_ca for the paper's F_bc) ...
    assert_ne!(sequence(&z1), sequence(&z2));
    assert!(sequence(&z2).contains("F_ca"));
    // ... and its canonical sequence and class are the paper's
    let b2 = p2.body(0).unwrap().point.body;
    assert_eq!(canonical_sequence(&z2, &b2), canonical_sequence(&z1, &p));
    assert_eq!(
        class_id(&canonical_sequence(&z2, &b2)),
        class_id(&sequence(&z1))
    );
}

#[test]
fn grid_bodies_follow_the_documented_order() {
    let spec = atlas_spec(
        "[atlas]\nb_over_a = { values = [0.5, 0.9] }\nc_over_b = { values = [0.3, 0.6, 0.9] }\n\
         [atlas.families.d]\nparam = \"density_ratio\"\nvalues = [2.0]\n",
    );
    let plan = AtlasPlan::from_spec(&spec, None).unwrap();
    assert_eq!(plan.len(), 7);
    let b = plan.body(4).unwrap(); // row-major: b/a = 0.9, c/b = 0.6
    assert_eq!(
        (b.b_over_a, b.c_over_b, b.density_ratio),
        (Some(0.9), Some(0.6), Some(1.0))
    );
    let e = b.point.ellipsoid.unwrap();
    assert_eq!((e.a, e.b, e.c), (1.0, 0.9, 0.9 * 0.6));
    let d = plan.body(6).unwrap();
    assert_eq!((d.set.as_str(), d.p), ("d", Some(2.0)));
    let e = d.point.ellipsoid.unwrap();
    assert_eq!((e.b, e.c, e.rho_s, e.rho_f), (0.8, 0.6, 2.0, 1.0));
    assert!(plan.body(7).is_err());
}

#[test]
fn family_curves_pass_through_every_station_boundary() {
    // a coarse density family: every stability boundary of every station's zone map is a
    // station point of a traced curve of the same mode and level, to 1e-9 in r, and every
    // station point is one of those boundaries (issue 12's acceptance, end to end)
    let text = "modes = \"all\"\n[ratio]\nexistence = 120\nend_points = 120\n\
                [atlas.families.d]\nparam = \"density_ratio\"\nvalues = [0.7, 1.0, 1.5]\n\
                curves = true\ndiscovery_p = 8\n";
    let spec = SpecFile::parse(Path::new("d.toml"), text.into()).unwrap();
    let plan = AtlasPlan::from_spec(&spec, None).unwrap();
    let f = &plan.families[0];
    let fc = kirchhoff_sweep::atlas::curves::family_curves(&plan, f, &Silent).unwrap();
    let mut matched = 0;
    for k in 0..plan.len() {
        let body = plan.body(k).unwrap();
        let p = body.p.unwrap();
        let m = body_map(&plan, k);
        let stations: Vec<(&str, f64, f64)> = fc
            .curves
            .iter()
            .flat_map(|c| {
                c.points
                    .iter()
                    .filter(|q| q.station && q.p == p)
                    .map(move |q| (c.mode_name, c.level, q.r))
            })
            .collect();
        let stab: Vec<_> = m
            .boundaries
            .iter()
            .filter(|b| b.kind == kirchhoff_sweep::zones::BoundaryKind::Stability)
            .collect();
        for b in &stab {
            assert!(
                stations.iter().any(|s| s.0 == b.mode_name
                    && Some(s.1) == b.level
                    && (s.2 - b.r).abs() <= 1e-9),
                "p = {p}: boundary {} {:?} at r = {} is on no curve",
                b.mode_name,
                b.level,
                b.r
            );
            matched += 1;
        }
        for s in &stations {
            assert!(
                stab.iter().any(|b| b.mode_name == s.0
                    && b.level == Some(s.1)
                    && (s.2 - b.r).abs() <= 1e-9),
                "p = {p}: station point {s:?} is no boundary of the zone map"
            );
        }
    }
    assert!(matched >= 20, "{matched} boundaries matched");
    let t = kirchhoff_sweep::atlas::curves::curves_table(&[("d".into(), fc.clone())]);
    assert_eq!(
        t.rows(),
        fc.curves.iter().map(|c| c.points.len()).sum::<usize>()
    );
}
