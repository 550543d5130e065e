//! Tests of the continuation: branch points on planar modes against the zone boundaries
//! (`Tr C` crossings of the 3×3 Floquet monodromy, located independently by
//! `boundary::find_crossing`), and branch switching.

use super::*;
use crate::FloquetOptions;
use crate::boundary::find_crossing;
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;

fn opts() -> ContinuationOptions {
    ContinuationOptions {
        orbit: OrbitOptions {
            rtol: 1e-13,
            ..OrbitOptions::default()
        },
        ..ContinuationOptions::default()
    }
}

/// Every `Tr C = 3` or `−1` crossing of `mode` in `[a, b]`: a scan of the 3×3 Floquet
/// trace on 1000 points, each sign change located by `find_crossing` (what `kirchhoff
/// zones` does), independent of the 6×6 continuation.
fn zone_boundaries(body: &Body, mode: Mode, a: f64, b: f64) -> Vec<(f64, f64)> {
    let fo = FloquetOptions::with_rtol(1e-13);
    let n = 1000;
    let rs: Vec<f64> = (0..=n).map(|k| a + (b - a) * k as f64 / n as f64).collect();
    let tr: Vec<f64> = rs
        .iter()
        .map(|r| crate::evaluate(body, mode, *r, 1.0, &fo).unwrap().trace)
        .collect();
    let mut out = Vec::new();
    for level in [3.0, -1.0] {
        for k in 0..n {
            if (tr[k] - level).signum() != (tr[k + 1] - level).signum() {
                let c = find_crossing(body, mode, level, rs[k], rs[k + 1], 1e-14, &fo).unwrap();
                out.push((c.ratio, level));
            }
        }
    }
    out.sort_by(|x, y| x.0.total_cmp(&y.0));
    out
}

/// Issue 15's acceptance: the branch points detected along every planar mode of the
/// paper's body (continued as a 6×6 periodic orbit, 98% of its existence range) are the
/// zone boundaries to 1e-9 in `r` (measured: ≤ 1e-11), and there are no others.
#[test]
fn branch_points_on_planar_modes_are_the_zone_boundaries() {
    let body = Body::paper();
    let mut total = 0;
    for mode in Mode::ALL {
        let name = mode.name(&body);
        let (lo, hi) = mode.existence(&body);
        let (a, b) = (lo + 0.02 * (hi - lo), hi - 0.02 * (hi - lo));
        let o = ContinuationOptions {
            r_min: a,
            r_max: b,
            max_points: 400,
            ..opts()
        };
        let start = FamilyStart::planar(&body, mode, a, 4, 1.0, &o).unwrap();
        let fam = continue_family(&body, &start, &o).unwrap();
        assert_eq!(fam.stop, StopReason::RangeLeft, "{name}");
        let want: Vec<_> = zone_boundaries(&body, mode, a, fam.points.last().unwrap().r.min(b))
            .into_iter()
            .filter(|(r, _)| *r > fam.points[0].r)
            .collect();
        assert_eq!(
            fam.events.len(),
            want.len(),
            "{name}: {:?} vs {want:?}",
            fam.events
        );
        for (e, (r, level)) in fam.events.iter().zip(&want) {
            let kind = if *level == 3.0 {
                EventKind::BranchPoint
            } else {
                EventKind::PeriodDoubling
            };
            assert_eq!(e.kind, kind, "{name} at {r}");
            assert!(
                (e.point.r - r).abs() <= 1e-9,
                "{name}: {} vs {r}",
                e.point.r
            );
            assert!(e.point.planar.amplitude == 0.0, "{name}: stays planar");
        }
        total += want.len();
    }
    // T_a 2, T_b 2, T_c 3, F_bc 1 in these ranges (Tr C crosses −1 nowhere there)
    assert_eq!(total, 8);
}

/// The first and last events of a family continued from `orbit` in `direction`.
fn meets(body: &Body, orbit: &PeriodicOrbit, direction: f64) -> OrbitFamily {
    let o = ContinuationOptions {
        r_min: 0.5,
        r_max: 7.5,
        max_points: 300,
        ..opts()
    };
    let st = FamilyStart::orbit(body, orbit, 8, direction, &o).unwrap();
    continue_family(body, &st, &o).unwrap()
}

fn caption_orbit(state: State, k: usize) -> PeriodicOrbit {
    use kirchhoff_dynamics::ode::Direction;
    use kirchhoff_dynamics::trajectory::Plane;
    let sec = Section {
        plane: Plane::coordinate(k, state[k]).unwrap(),
        direction: Direction::Rising,
    };
    let opts = OrbitOptions::default();
    find_orbit_multiple(&Body::paper(), &OrbitGuess::state(state), &sec, 8, &opts)
        .unwrap()
        .orbit
}

use kirchhoff_dynamics::State;

/// Checks that the family ends on `mode` at its zone boundary near `r` (the fold of the
/// bifurcating branch, located through a nearly singular bordered matrix: to 1e-8).
fn check_meeting(body: &Body, fam: &OrbitFamily, mode: &str, r: f64) {
    assert_eq!(
        fam.stop,
        StopReason::MetPlanarMode(mode.into()),
        "{:?}",
        fam.events
    );
    let last = fam.events.last().unwrap();
    assert_eq!(last.kind, EventKind::Fold);
    let m = Mode::parse(mode, body).unwrap();
    let fo = FloquetOptions::with_rtol(1e-13);
    let c = find_crossing(body, m, 3.0, r - 1e-3, r + 1e-3, 1e-14, &fo).unwrap();
    assert!(
        (last.point.r - c.ratio).abs() <= 1e-8,
        "{mode}: {} vs {}",
        last.point.r,
        c.ratio
    );
    assert!(
        (c.ratio - r).abs() <= 1e-9,
        "{mode}: boundary {} vs pinned {r}",
        c.ratio
    );
    // all of it elliptic, on the way only the meeting fold
    assert!(
        fam.points
            .iter()
            .all(|p| p.multipliers.pair_sum.abs() < 2.0 + 1e-9)
    );
    assert_eq!(fam.events.len(), 1, "{:?}", fam.events);
}

/// Issue 15's question for Zone 2: the family of the elliptic orbit at the centre of the
/// caption's "(a) dark grey" region is born at `T_c`'s boundary `r = 2.2705339691` (where
/// `T_c` turns unstable) and ends at `T_b`'s `r = 2.3608449066`: it spans exactly Zone 2,
/// bridging the two planar modes. The branch switch at `T_c`'s boundary gives the same
/// orbits (period against `r`).
#[test]
fn zone_two_family_bridges_t_c_and_t_b() {
    let body = Body::paper();
    let orbit = caption_orbit([-5.8736, 0.0, 0.0, 0.0, -1.9872, 2.7], 1);
    let up = meets(&body, &orbit, 1.0);
    check_meeting(&body, &up, "T_b", 2.3608449066);
    let down = meets(&body, &orbit, -1.0);
    check_meeting(&body, &down, "T_c", 2.2705339691);
    // the period at E = 1 falls from 4.7487 (at T_c) to 4.5409 (at T_b): the planar
    // periods there
    let t_at = |fam: &OrbitFamily| fam.events.last().unwrap().point.period;
    for (fam, mode) in [(&down, "T_c"), (&up, "T_b")] {
        let r = fam.events.last().unwrap().point.r;
        let p = kirchhoff_dynamics::planar::PlanarOrbit::new(
            &body,
            Mode::parse(mode, &body).unwrap(),
            r,
            1.0,
        )
        .unwrap();
        assert!((t_at(fam) - p.period).abs() <= 1e-7 * p.period, "{mode}");
    }
    // branch switching at T_c's boundary lands on the same family
    let tc = Mode::parse("T_c", &body).unwrap();
    let o = ContinuationOptions {
        r_min: 2.0,
        r_max: 2.5,
        ..opts()
    };
    let planar = continue_family(
        &body,
        &FamilyStart::planar(&body, tc, 2.2, 4, 1.0, &o).unwrap(),
        &o,
    )
    .unwrap();
    let bp = &planar.events[0];
    assert_eq!(bp.kind, EventKind::BranchPoint);
    let o2 = ContinuationOptions {
        r_min: 1.0,
        r_max: 6.0,
        max_points: 300,
        ..opts()
    };
    let switched = continue_family(
        &body,
        &FamilyStart::switch(&body, &planar, bp, 1.0, &o2).unwrap(),
        &o2,
    )
    .unwrap();
    check_meeting(&body, &switched, "T_b", 2.3608449066);
    // compare period(r) with the caption family, interpolated
    let mut caption: Vec<(f64, f64)> = down
        .points
        .iter()
        .chain(&up.points)
        .map(|p| (p.r, p.period))
        .collect();
    caption.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut compared = 0;
    for p in &switched.points[1..] {
        let k = caption.partition_point(|q| q.0 < p.r);
        if k == 0 || k == caption.len() {
            continue;
        }
        let ((r0, t0), (r1, t1)) = (caption[k - 1], caption[k]);
        let t = t0 + (t1 - t0) * (p.r - r0) / (r1 - r0);
        // linear interpolation over steps ≤ 0.1 in arclength: curvature error ≤ 1e-3
        assert!(
            (t - p.period).abs() <= 1e-3 * t,
            "r = {}: {} vs {t}",
            p.r,
            p.period
        );
        compared += 1;
    }
    assert!(compared >= 5, "{compared}");
}

/// Zone 7: the family of the caption's "black (two)" orbits (`r = 5.21`) is born at
/// `T_b`'s boundary `r = 5.0251011855` and ends at `T_a`'s `r = 5.4667030128`.
#[test]
fn zone_seven_family_bridges_t_b_and_t_a() {
    let body = Body::paper();
    let orbit = caption_orbit([-11.4025, -11.4025, -13.6511, -2.6, 2.6, 0.0], 2);
    assert_eq!(orbit.multipliers.stability, OrbitStability::Elliptic);
    // period 0.93553 at the caption's E = 85.679, ℓ + 1/ℓ = 0.63077
    assert!(
        (orbit.period - 0.9355330875).abs() <= 1e-8,
        "{}",
        orbit.period
    );
    assert!((orbit.multipliers.pair_sum - 0.6307671139).abs() <= 1e-8);
    check_meeting(&body, &meets(&body, &orbit, 1.0), "T_a", 5.4667030128);
    check_meeting(&body, &meets(&body, &orbit, -1.0), "T_b", 5.0251011855);
}

/// The whole zone diagram of the paper's body: the eight stability boundaries of the
/// planar modes (98% of their ranges) are four bifurcating families, each joining two
/// boundaries of different modes; the two switched at the remaining boundaries are
/// recognized as reached from the other end and not computed twice (one generation: the
/// tree below is `the_paper_body_s_tree…`).
#[test]
fn the_paper_body_has_four_bridge_families() {
    let body = Body::paper();
    let one = DiagramOptions {
        depth: 1,
        ..DiagramOptions::default()
    };
    let d = orbit_diagram(&body, &one).unwrap();
    assert_eq!(
        d.len(),
        6 + 4,
        "{:?}",
        d.iter().map(|f| &f.name).collect::<Vec<_>>()
    );
    let mut bridges = Vec::new();
    for f in &d[6..] {
        let fam = f.result.as_ref().unwrap();
        let StopReason::MetPlanarMode(end) = &fam.stop else {
            panic!("{}: {:?}", f.name, fam.stop)
        };
        let (parent, r0) = (f.parent.clone().unwrap(), fam.points[0].r);
        let r1 = fam.events.last().unwrap().point.r;
        bridges.push((parent, r0, end.clone(), r1));
    }
    let want = [
        ("T_a", 4.8693453112, "T_c", 4.2252214263),
        ("T_a", 5.4667030129, "T_b", 5.0251011855),
        ("T_b", 2.3608449066, "T_c", 2.2705339691),
        ("T_c", 4.7058820959, "F_bc", 6.9065642759),
    ];
    for ((p, r0, e, r1), (wp, wr0, we, wr1)) in bridges.iter().zip(want) {
        assert_eq!((p.as_str(), e.as_str()), (wp, we));
        assert!(
            (r0 - wr0).abs() <= 1e-9 && (r1 - wr1).abs() <= 1e-9,
            "{p} {r0} → {e} {r1}"
        );
    }
}

/// The doubled layout used for switching at a period doubling: a family point traversed
/// twice solves the doubled system, with `ℓ² + 1/ℓ² = s² − 2` for the single pass's
/// `s = ℓ + 1/ℓ`.
#[test]
fn the_doubled_system_is_solved_by_the_orbit_traversed_twice() {
    let body = Body::paper();
    let tc = Mode::parse("T_c", &body).unwrap();
    let o = opts();
    let fam = continue_family(
        &body,
        &FamilyStart::planar(&body, tc, 3.0, 4, 1.0, &o).unwrap(),
        &ContinuationOptions { max_points: 3, ..o },
    )
    .unwrap();
    let p = fam.points.last().unwrap();
    let layout = fam.layout.doubled();
    assert_eq!(layout.m(), 8);
    let z2 = fam.layout.double_z(&p.z, 2.0);
    let ctx = continuation::Ctx {
        body: &body,
        layout,
        targets: system::Targets::Family { c: 0.0 },
        opts: o,
    };
    let ev = ctx
        .eval(&z2, &continuation::phase_at(&body, &p.x0))
        .unwrap();
    assert!(ev.residual <= 1e-10, "{}", ev.residual);
    let m = analyse(&body, &p.x0, &ev.monodromy(), 1e-13).unwrap();
    let s = p.multipliers.pair_sum;
    assert!(
        (m.pair_sum - (s * s - 2.0)).abs() <= 1e-9 * (s * s).max(1.0),
        "{} vs {}",
        m.pair_sum,
        s * s - 2.0
    );
}

#[test]
fn regress_scan_events_do_not_depend_on_max_points_issue27() {
    // `orbit continue --from-mode T_c --at-boundary 2.2705 --max-points 4` found no
    // branch point (the scan of T_c over 2.2705 ± 0.01 inherited the budget of the
    // new family), with 5 it did. The scan's events for max_points 2 … 400 are the same
    // (bitwise: the same computation), and the branch point is the zone boundary
    // (`Tr C = 3` of the 3×3 Floquet trace, located independently) to the continuation's
    // location tolerance.
    let body = Body::paper();
    let tc = Mode::parse("T_c", &body).unwrap();
    let (a, b) = (2.2605, 2.2805);
    let scan = |max_points: usize| {
        let o = ContinuationOptions {
            max_points,
            ..opts()
        };
        scan_planar(&body, tc, a, b, 8, &o).unwrap()
    };
    let reference = scan(2);
    eprintln!(
        "scan of T_c over [{a}, {b}]: {} points",
        reference.points.len()
    );
    assert!(reference.points.len() < SCAN_MAX_POINTS);
    let bp: Vec<&FamilyEvent> = reference
        .events
        .iter()
        .filter(|e| e.kind == EventKind::BranchPoint)
        .collect();
    assert_eq!(bp.len(), 1, "{:?}", reference.events);
    let boundary = zone_boundaries(&body, tc, a, b);
    assert_eq!(boundary.len(), 1, "{boundary:?}");
    // 1e-9 in r: the event is located to 1e-12 in arclength, and Tr C to 1e-14
    assert!(
        (bp[0].point.r - boundary[0].0).abs() <= 1e-9,
        "{} vs {:?}",
        bp[0].point.r,
        boundary
    );
    for n in [3, 4, 5, 50, 400] {
        let other = scan(n);
        let r: Vec<f64> = other.events.iter().map(|e| e.point.r).collect();
        let r0: Vec<f64> = reference.events.iter().map(|e| e.point.r).collect();
        assert_eq!(r, r0, "max_points {n}");
    }
}
