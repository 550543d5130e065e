use super::*;

#[test]
fn analytic_plane_maps_round_trip() {
    let p = Plane {
        base: Ellipsoid::PAPER,
        axes: [Axis::COverB, Axis::DensityRatio],
        ranges: [(0.1, 0.9), (0.05, 20.0)],
    };
    let q = p.q([0.25, 0.5]);
    assert!((q[0] - 0.3).abs() < 1e-15);
    // the middle of a log axis is the geometric mean
    assert!((q[1] - 1.0).abs() < 1e-14);
    let z = p.z(q);
    assert!((z[0] - 0.25).abs() < 1e-15 && (z[1] - 0.5).abs() < 1e-15);
    let e = p.ellipsoid([0.5, 2.0]);
    assert_eq!((e.a, e.b, e.c, e.rho_s), (1.0, 0.8, 0.4, 2.0));
    let s = Plane::shape_default().ellipsoid([0.5, 0.5]);
    assert_eq!((s.b, s.c), (0.5, 0.25));
}

use kirchhoff_dynamics::Ellipsoid;
use kirchhoff_floquet::boundary::trace_minus;

/// The plane around the paper's body (b/a = 0.8, c/b = 0.75) with one discovery line
/// per axis, both through the paper's body, at a coarse discovery resolution; traced once
/// for the tests of this module.
fn paper_plane() -> Plane {
    Plane {
        ranges: [(0.7, 0.9), (0.6, 0.9)],
        ..Plane::shape_default()
    }
}

fn paper_structure() -> &'static Structure {
    static S: std::sync::OnceLock<Structure> = std::sync::OnceLock::new();
    S.get_or_init(|| {
        let mut opts = StructureOptions {
            lines: 1,
            ..StructureOptions::default()
        };
        opts.curve.discovery_p = 16;
        opts.curve.discovery_r = 150;
        opts.curve.end_points = 150;
        trace_structure(&paper_plane(), &Mode::ALL, &opts, &crate::Silent).unwrap()
    })
}

/// Root of `g` of `mode` in `[lo, hi]` by plain bisection on the physical body (no unit
/// scaling, no secant): the independent check of the curves' `r`.
fn bisect(body: &Body, mode: Mode, level: f64, mut lo: f64, mut hi: f64) -> f64 {
    let fo = FloquetOptions::with_rtol(1e-13);
    let f = |r: f64| trace_minus(body, mode, r, level, &fo).unwrap();
    let flo = f(lo);
    assert!(
        flo.signum() != f(hi).signum(),
        "no sign change in [{lo}, {hi}]: {flo:e} {:e} {:e} ({mode:?} {level})",
        f(0.5 * (lo + hi)),
        f(hi)
    );
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if f(mid).signum() == flo.signum() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn analytic_paper_plane_has_crossing_and_limit_curves_through_it() {
    let s = paper_structure();
    let kinds = |k: CurveKind| s.curves.iter().filter(|c| c.spec.kind == k).count();
    assert!(kinds(CurveKind::Crossing) >= 1, "{:#?}", s.curves.len());
    assert!(kinds(CurveKind::Limit) >= 1);
    for c in &s.curves {
        assert!(
            c.points.len() >= 3,
            "curve {} has {} points",
            c.id,
            c.points.len()
        );
        assert_eq!(
            c.id,
            s.curves.iter().position(|x| std::ptr::eq(x, c)).unwrap()
        );
    }
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

/// Every point satisfies both equations: its distances in `r` to each condition's root
/// are at most 1e-9 of the body's scale of `r` (`m = M_max/M_max°`, 1 on the paper's
/// body; the boundary tolerance is 1e-13), and its distance to the curve in the unit
/// square at most 1e-9.
#[test]
fn invariant_curve_points_satisfy_both_equations() {
    let s = paper_structure();
    let plane = paper_plane();
    for c in &s.curves {
        for p in &c.points {
            let body = plane.body(p.q).unwrap();
            let m = kirchhoff_floquet::orbit::BodyScales::of(&body).mass;
            assert!(
                p.res_a <= 1e-9 * m,
                "curve {} at {:?}: res_a {:e}",
                c.id,
                p.q,
                p.res_a
            );
            if let Some(b) = p.res_b {
                assert!(b <= 1e-9 * m, "curve {} at {:?}: res_b {b:e}", c.id, p.q);
            }
            assert!(
                p.res_q <= 1e-9,
                "curve {} at {:?}: res_q {:e}",
                c.id,
                p.q,
                p.res_q
            );
        }
    }
}

/// At 50 points spread over the curves, bisection in `r` on the physical body (a method
/// the tracer does not use) finds the first condition's root at the point's `r` to 1e-8
/// relative, and the second condition independently: a crossing's other mode has its
/// root there too; a limit's `2M_i` is that root; an end curve's point is `end_min` from
/// `r = 0` (`end_min·2M_k`) and the root is within 1e-9 of the body's scale of `r` of it
/// (absolute: next to `r = 0` a relative accuracy means nothing).
#[test]
fn independent_bisection_agrees_with_curve_points() {
    let s = paper_structure();
    let plane = paper_plane();
    let all: Vec<(&StructureCurve, &StructurePoint)> = s
        .curves
        .iter()
        .filter(|c| c.spec.kind != CurveKind::Fold)
        .flat_map(|c| c.points.iter().map(move |p| (c, p)))
        .collect();
    assert!(all.len() >= 50, "{} points", all.len());
    let picks = 50;
    for k in 0..picks {
        let (c, p) = all[k * (all.len() - 1) / (picks - 1)];
        let body = plane.body(p.q).unwrap();
        let m = kirchhoff_floquet::orbit::BodyScales::of(&body).mass;
        if c.spec.kind == CurveKind::End {
            let (_, end_min) = c.spec.end.unwrap();
            let (lo, hi) = c.spec.mode.existence(&body);
            assert_eq!(lo, 0.0);
            let end = end_min * hi;
            assert!(
                (end - p.r).abs() <= 1e-12 * end,
                "curve {}: {end} vs {}",
                c.id,
                p.r
            );
            let root = bisect(&body, c.spec.mode, c.spec.level, 0.5 * p.r, p.r + 1e-9 * m);
            assert!(
                (root - p.r).abs() <= 1e-9 * m,
                "curve {}: {root} vs {}",
                c.id,
                p.r
            );
            continue;
        }
        // a sign change within 1e-8 relative (thin windows, next to an accumulation,
        // can be narrower than 1e-6)
        let w = 1e-8 * p.r;
        let root = bisect(&body, c.spec.mode, c.spec.level, p.r - w, p.r + w);
        assert!(
            (root - p.r).abs() <= 1e-8 * p.r,
            "curve {} at {:?}: {root} vs {}",
            c.id,
            p.q,
            p.r
        );
        match c.spec.kind {
            CurveKind::Crossing => {
                let (mode, level) = c.spec.other.unwrap();
                let other = bisect(&body, mode, level, p.r - w, p.r + w);
                assert!(
                    (other - p.r).abs() <= 1e-8 * p.r,
                    "curve {}: {other} vs {}",
                    c.id,
                    p.r
                );
            }
            CurveKind::Limit => {
                let limit = 2.0 * body.m_diag()[c.spec.limit.unwrap()];
                assert!(
                    (limit - root).abs() <= 1e-8 * root,
                    "curve {}: 2M {limit} vs {root}",
                    c.id
                );
            }
            CurveKind::End | CurveKind::Fold => unreachable!(),
        }
    }
}
