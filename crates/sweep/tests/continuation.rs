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

/// Golden-section minimum of `f` on `[a, b]`.
fn golden_min(f: impl Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    let q = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (a, b);
    for _ in 0..300 {
        let (c, d) = (b - q * (b - a), a + q * (b - a));
        if f(c) < f(d) {
            b = d;
        } else {
            a = c;
        }
        if b - a <= 1e-15 * a.abs().max(1e-300) {
            break;
        }
    }
    let x = 0.5 * (a + b);
    (x, f(x))
}

#[test]
fn window_closings_agree_with_nested_one_dimensional_searches() {
    // a real family (c, the paper's a and b, near the disk end) whose T_b and F_bc
    // windows close at turning points in p of their boundaries. Independent check, by
    // nested 1-D searches in place of the continuation's 2-D stencils (module `locate`):
    // at fixed p the extremum of g in r (golden section), then the root in p of that
    // extremum (secant, bracketed); the fold is where both vanish
    let family = EllipsoidFamily {
        lo: 0.02,
        hi: 0.06,
        ..EllipsoidFamily::default_c()
    };
    let opts = CurveOptions {
        discovery_p: 12,
        discovery_r: 200,
        end_points: 100,
        end_min: 1e-8,
        ..CurveOptions::default()
    };
    let modes = [Mode::ALL[1], Mode::ALL[3]];
    let res = trace_family(&family, &modes, &[], &opts, &Silent).unwrap();
    let folds: Vec<_> = res
        .events
        .iter()
        .filter(|e| e.kind == EventKind::WindowClosing)
        .collect();
    assert!(folds.len() >= 2, "{:#?}", res.events);
    let fo = FloquetOptions::with_rtol(1e-13);
    for e in folds {
        let (pe, re) = (e.p, e.r.unwrap());
        let c = &res.curves[e.curves[0]];
        let g = |p: f64, r: f64| {
            let body = family.body(p).unwrap();
            evaluate(&body, c.mode, r, 1.0, &fo).unwrap().trace - c.level
        };
        // the extremum's kind from g_rr at the event, and its flatness
        let hr = 1e-3 * re;
        let grr = (g(pe, re + hr) - 2.0 * g(pe, re) + g(pe, re - hr)) / (hr * hr);
        let s = grr.signum();
        let (lo, hi) = c.mode.existence(&family.body(pe).unwrap());
        let w = (2e-2 * re).min(0.5 * (re - lo)).min(0.5 * (hi - re));
        let ext = |p: f64| golden_min(|r| s * g(p, r), re - w, re + w);
        let gext = |p: f64| s * ext(p).1;
        // bracket the root of the extremum in p, then secant with bisection
        let span = family.hi - family.lo;
        let mut d = 1e-9 * span;
        let (mut a, mut b) = (pe - d, pe + d);
        while gext(a).signum() == gext(b).signum() {
            d *= 4.0;
            assert!(
                d < 1e-3 * span,
                "no sign change of the extremum near p = {pe}"
            );
            (a, b) = (pe - d, pe + d);
        }
        let (mut fa, mut fb) = (gext(a), gext(b));
        for _ in 0..100 {
            let m = (a * fb - b * fa) / (fb - fa);
            let m = if m > a.min(b) && m < a.max(b) {
                m
            } else {
                0.5 * (a + b)
            };
            let fm = gext(m);
            if fm.signum() == fa.signum() {
                (a, fa) = (m, fm);
            } else {
                (b, fb) = (m, fm);
            }
            if (b - a).abs() <= 1e-15 {
                break;
            }
        }
        let p_ind = 0.5 * (a + b);
        let r_ind = ext(p_ind).0;
        // r at a fold is as good as the flatness of g in r allows: |g_rr|·δr²/2 = noise
        let r_floor = (2.0 * 1e-12 / grr.abs()).sqrt();
        eprintln!(
            "{} Tr C = {}: event p = {pe}, r = {re}; nested p = {p_ind}, r = {r_ind}; g_rr = \
             {grr:.3e}, r resolvable to {r_floor:.1e}",
            c.mode_name, c.level
        );
        assert!((p_ind - pe).abs() <= 1e-8, "p: event {pe}, nested {p_ind}");
        assert!(
            (r_ind - re).abs() <= 1e-8f64.max(r_floor),
            "r: event {re}, nested {r_ind}"
        );
    }
}

#[test]
fn flutter_modes_touch_their_shared_limit_at_the_same_point() {
    // along b (a = 1, c = 0.6), Tr C of F_bc and of F_ac at their shared end 2M_c touches 3
    // near b = 0.87441 (found in the default atlas: the curves of both modes crowd into the
    // limit there). Located separately for each mode, the two touches agree (the same limit
    // motion: a consistency check, not an independent one); the independent check is a
    // least-squares cubic through Tr C − 3 itself, whose extremum must be the touch; and
    // Tr C at the edge is clearly below 3 at 1e-4 on either side (a touch, not a crossing)
    let family = EllipsoidFamily {
        lo: 0.86,
        hi: 0.89,
        ..EllipsoidFamily::default_b()
    };
    let opts = CurveOptions::default();
    let body = family.body(0.87).unwrap();
    let modes: Vec<Mode> = Mode::ALL
        .into_iter()
        .filter(|m| ["F_bc", "F_ac"].contains(&m.label(&body)))
        .collect();
    assert_eq!(modes.len(), 2);
    let (events, warnings) =
        kirchhoff_sweep::continuation::touch::limit_touches(&family, &modes, &[], &opts);
    assert!(warnings.is_empty(), "{warnings:#?}");
    let at_3: Vec<_> = events
        .iter()
        .filter(|e| e.detail.contains("touches 3") && (e.p - 0.87441).abs() < 1e-4)
        .collect();
    assert_eq!(at_3.len(), 2, "{events:#?}");
    assert_ne!(at_3[0].modes, at_3[1].modes);
    let (p1, p2) = (at_3[0].p, at_3[1].p);
    eprintln!(
        "F touches: {p1} and {p2} (difference {:.1e})",
        (p1 - p2).abs()
    );
    assert!((p1 - p2).abs() <= 1e-9, "{p1} vs {p2}");
    let fo = FloquetOptions::with_rtol(1e-13);
    for &m in &modes {
        let edge = |p: f64| {
            let b = family.body(p).unwrap();
            let hi = m.existence(&b).1;
            evaluate(&b, m, hi * (1.0 - opts.end_min), 1.0, &fo)
                .unwrap()
                .trace
                - 3.0
        };
        assert!(edge(p1).abs() <= 1e-11, "{:e}", edge(p1));
        // independently of the V of sqrt|h|: the extremum of a least-squares cubic
        // through h itself at p1 ± k·25e-6, k = 1 … 4
        let xs: Vec<f64> = (1..=4)
            .flat_map(|k| [-1.0, 1.0].map(|s| s * k as f64 * 25e-6))
            .collect();
        let mut n = [[0.0f64; 5]; 4];
        for &x in &xs {
            let y = edge(p1 + x);
            let pw = [1.0, x, x * x, x * x * x];
            for i in 0..4 {
                for j in 0..4 {
                    n[i][j] += pw[i] * pw[j];
                }
                n[i][4] += pw[i] * y;
            }
        }
        for i in 0..4 {
            for r in i + 1..4 {
                let f = n[r][i] / n[i][i];
                for j in i..5 {
                    n[r][j] -= f * n[i][j];
                }
            }
        }
        let mut c = [0.0; 4];
        for i in (0..4).rev() {
            c[i] = (n[i][4] - (i + 1..4).map(|j| n[i][j] * c[j]).sum::<f64>()) / n[i][i];
        }
        let mut x = -c[1] / (2.0 * c[2]);
        for _ in 0..20 {
            x -= (c[1] + 2.0 * c[2] * x + 3.0 * c[3] * x * x) / (2.0 * c[2] + 6.0 * c[3] * x);
        }
        eprintln!("{m:?}: extremum of the cubic at p1 {x:+e}");
        assert!(x.abs() <= 1e-8, "cubic fit: p* = p1 {x:+e}");
        for d in [-1e-4, 1e-4] {
            assert!(
                edge(p1 + d) < -1e-9,
                "{m:?} at p* {d:+e}: {:e}",
                edge(p1 + d)
            );
        }
    }
}
