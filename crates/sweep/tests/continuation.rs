//! Boundary curves of body families against the zone finder at the stations, roots
//! re-evaluated independently, crossings against 1D root finding, thread independence.

use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_floquet::boundary::find_crossing;
use kirchhoff_floquet::{FloquetOptions, evaluate};
use kirchhoff_sweep::Silent;
use kirchhoff_sweep::continuation::{
    BodyFamily, CurveOptions, EllipsoidFamily, EventKind, FamilyCurves, trace_family,
};
use kirchhoff_sweep::plan::{BodyPoint, Plan, RatioGrid};
use kirchhoff_sweep::zones::{BoundaryKind, zone_map};

/// Coarse but honest: the zone finder runs on the same grid at every station.
fn coarse() -> CurveOptions {
    CurveOptions {
        discovery_p: 6,
        discovery_r: 60,
        end_points: 60,
        end_min: 1e-6,
        ..CurveOptions::default()
    }
}

fn density() -> EllipsoidFamily {
    EllipsoidFamily {
        lo: 0.5,
        hi: 2.0,
        ..EllipsoidFamily::default_density()
    }
}

fn shape_b() -> EllipsoidFamily {
    EllipsoidFamily {
        lo: 0.72,
        hi: 0.88,
        ..EllipsoidFamily::default_b()
    }
}

fn plan_at(family: &EllipsoidFamily, p: f64, opts: &CurveOptions) -> Plan {
    Plan {
        name: "station".into(),
        bodies: vec![BodyPoint {
            index: 0,
            ellipsoid: Some(family.ellipsoid(p)),
            body: family.body(p).unwrap(),
            modes: Mode::ALL.to_vec(),
        }],
        energy: 1.0,
        ratio: RatioGrid::Existence {
            n: opts.discovery_r,
            end_points: opts.end_points,
            end_min: opts.end_min,
        },
        rtol: opts.rtol,
        boundary_rtol: opts.boundary_rtol,
        boundary_r_tol: opts.boundary_r_tol,
        out_dir: std::env::temp_dir(),
    }
}

/// The acceptance: at every station the curves pass through the zone finder's
/// boundaries to 1e-9 in r, and no boundary is missing (and none is extra).
fn stations_match(family: &EllipsoidFamily, stations: &[f64]) -> FamilyCurves {
    let opts = coarse();
    let res = trace_family(family, &Mode::ALL, stations, &opts, &Silent).unwrap();
    // every seed was confirmed and traced (events not located to 1e-8 are reported)
    let bad: Vec<&String> = res
        .warnings
        .iter()
        .filter(|w| w.contains("seed") || w.contains("could not be written"))
        .collect();
    assert!(bad.is_empty(), "{bad:#?}");
    for w in &res.warnings {
        eprintln!("warning: {w}");
    }
    for &p in stations {
        let map = zone_map(&plan_at(family, p, &opts), 0.01).unwrap();
        let bounds: Vec<_> = map
            .boundaries
            .iter()
            .filter(|b| b.kind == BoundaryKind::Stability)
            .collect();
        assert!(!bounds.is_empty());
        let points: Vec<(Mode, f64, f64)> = res
            .curves
            .iter()
            .flat_map(|c| {
                c.points
                    .iter()
                    .filter(|q| q.station && q.p == p)
                    .map(move |q| (c.mode, c.level, q.r))
            })
            .collect();
        for b in &bounds {
            let level = b.level.unwrap();
            let best = points
                .iter()
                .filter(|(m, l, _)| *m == b.mode && *l == level)
                .map(|(_, _, r)| (r - b.r).abs())
                .fold(f64::INFINITY, f64::min);
            assert!(
                best <= 1e-9,
                "p = {p}: {} Tr C = {level} at r = {} missing from the curves (nearest {best:e})",
                b.mode_name,
                b.r
            );
        }
        for (m, l, r) in &points {
            assert!(
                bounds
                    .iter()
                    .any(|b| b.mode == *m && b.level == Some(*l) && (b.r - r).abs() <= 1e-9),
                "p = {p}: station point {m:?} {l} r = {r} is no boundary of the zone map"
            );
        }
        assert_eq!(points.len(), bounds.len());
    }
    res
}

#[test]
fn density_family_curves_pass_through_every_zone_boundary_at_the_stations() {
    stations_match(&density(), &[0.7, 1.0, 1.5]);
}

#[test]
fn b_family_curves_pass_through_every_zone_boundary_at_the_stations() {
    let res = stations_match(&shape_b(), &[0.8]);
    // a crossing of two modes' boundaries, located by 2D Newton, agrees with 1D root
    // finding at its p on both curves
    let crossings: Vec<_> = res
        .events
        .iter()
        .filter(|e| e.kind == EventKind::ModeCrossing)
        .collect();
    assert!(!crossings.is_empty(), "no crossing in this family");
    let fo = FloquetOptions::with_rtol(1e-13);
    for e in crossings {
        let body = shape_b().body(e.p).unwrap();
        let r = e.r.unwrap();
        for &id in &e.curves {
            let c = &res.curves[id];
            let h = 1e-7 * r;
            let x = find_crossing(&body, c.mode, c.level, r - h, r + h, 1e-12, &fo).unwrap();
            assert!(
                (x.ratio - r).abs() <= 1e-8,
                "{}: crossing r = {r}, 1D root {}",
                c.mode_name,
                x.ratio
            );
        }
    }
}

#[test]
fn traced_points_are_roots_when_evaluated_independently() {
    let family = density();
    let opts = coarse();
    let res = trace_family(&family, &Mode::ALL, &[1.0], &opts, &Silent).unwrap();
    let fo = FloquetOptions::with_rtol(opts.boundary_rtol);
    let mut checked = 0;
    // every 7th point (a fixed stride: "random" but reproducible)
    for (k, (c, q)) in res
        .curves
        .iter()
        .flat_map(|c| c.points.iter().map(move |q| (c, q)))
        .enumerate()
    {
        if k % 7 != 0 || q.residual_r > opts.r_tol {
            continue;
        }
        let body: Body = family.body(q.p).unwrap();
        let g = |r: f64| evaluate(&body, c.mode, r, 1.0, &fo).unwrap().trace - c.level;
        let h = 1e-7 * q.r.min(c.mode.existence(&body).1 - q.r).min(q.r);
        let gr = (g(q.r + h) - g(q.r - h)) / (2.0 * h);
        let dist = (g(q.r) / gr).abs();
        // the tracer's residual, re-computed with an independent derivative
        assert!(
            dist <= opts.r_tol,
            "{} at p = {}, r = {}: {dist:e}",
            c.mode_name,
            q.p,
            q.r
        );
        checked += 1;
    }
    assert!(checked > 50, "{checked}");
    // and the residuals beyond r_tol are few (next to turning points in p)
    let total: usize = res.curves.iter().map(|c| c.points.len()).sum();
    let beyond = res
        .curves
        .iter()
        .flat_map(|c| &c.points)
        .filter(|q| q.residual_r > opts.r_tol)
        .count();
    assert!(beyond * 20 <= total, "{beyond} of {total}");
}

#[test]
fn one_and_two_threads_give_identical_curves() {
    let run = |n: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap();
        pool.install(|| trace_family(&density(), &Mode::ALL, &[1.0], &coarse(), &Silent))
            .unwrap()
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
}
