//! The batched Floquet evaluation (points in SIMD lanes) gives bitwise the results of
//! evaluating each point on its own with the same rounding, on every code path (the best
//! kernel of the CPU against `evaluate`, the portable baseline against `evaluate` with
//! plain rounding; every kernel on the zone grid: tests/floquet_kernels.rs), for every mode, near the ends of the ranges (several segments),
//! at other tolerances, energies and options, and for points that fail.

use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::body::Ellipsoid;
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_floquet::{
    BatchPoint, FloquetOptions, FloquetResult, LANES, evaluate, evaluate_batch, evaluate_many,
    evaluate_many_portable, evaluate_rounded,
};

/// Bitwise comparison (`Debug` prints the shortest round-trip form of every float, and
/// NaN, which `==` would reject, as `NaN`).
fn same(
    a: &Result<FloquetResult, kirchhoff_floquet::FloquetError>,
    b: &Result<FloquetResult, kirchhoff_floquet::FloquetError>,
) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

/// Ratios across a mode's range, log-spaced towards both ends (down to 1e-10 of the
/// ends: many segments, periods ≫ 1), in shuffled order so that neighbouring lanes
/// differ in length.
fn ratios(body: &Body, mode: Mode, n: usize) -> Vec<f64> {
    let (lo, hi) = mode.existence(body);
    let mut v = Vec::new();
    for i in 0..n {
        v.push(lo + (hi - lo) * (i as f64 + 0.5) / n as f64);
    }
    for e in [-1.0, -3.0, -6.0, -10.0] {
        let d = 10f64.powf(e) * (hi - lo);
        v.push(lo + d);
        v.push(hi - d);
    }
    // a deterministic shuffle
    let len = v.len();
    (0..len).map(|i| v[(i * 7 + 3) % len]).collect()
}

fn check(body: &Body, mode: Mode, rs: &[f64], energy: f64, opts: &FloquetOptions) -> usize {
    let fast = evaluate_batch(body, mode, rs, energy, opts);
    let points: Vec<BatchPoint<'_>> = rs
        .iter()
        .map(|&ratio| BatchPoint { body, mode, ratio })
        .collect();
    let portable = evaluate_many_portable(&points, energy, opts);
    assert_eq!(fast.len(), rs.len());
    assert_eq!(portable.len(), rs.len());
    for (i, &r) in rs.iter().enumerate() {
        let single = evaluate(body, mode, r, energy, opts);
        assert!(
            same(&fast[i], &single),
            "{} r = {r}: batch {:?}\n single {:?}",
            mode.name(body),
            fast[i],
            single
        );
        let plain = evaluate_rounded(body, mode, r, energy, opts, false);
        assert!(
            same(&portable[i], &plain),
            "{} r = {r}: portable",
            mode.name(body)
        );
    }
    rs.len()
}

#[test]
fn batch_equals_single_for_every_mode() {
    let body = Body::paper();
    let opts = FloquetOptions::default();
    let mut n = 0;
    let mut multi_segment = 0;
    for mode in Mode::ALL {
        let rs = ratios(&body, mode, 13);
        n += check(&body, mode, &rs, 1.0, &opts);
        multi_segment += rs
            .iter()
            .filter(|&&r| evaluate(&body, mode, r, 1.0, &opts).unwrap().segments > 1)
            .count();
    }
    assert!(n > 6 * LANES * 3);
    // the near-separatrix points restart segments inside a lane
    assert!(
        multi_segment >= 5,
        "{multi_segment} points with several segments"
    );
}

#[test]
fn batch_equals_single_for_other_tolerances_energies_and_options() {
    let body = Body::paper();
    let variants = [
        FloquetOptions::with_rtol(1e-13),
        FloquetOptions::with_rtol(1e-6),
        FloquetOptions {
            resync: 16,
            ..FloquetOptions::default()
        },
        FloquetOptions {
            max_segment_growth: 10.0,
            ..FloquetOptions::default()
        },
        FloquetOptions {
            quarter: false,
            ..FloquetOptions::default()
        },
        FloquetOptions::default().single_shot(),
    ];
    for opts in &variants {
        for mode in [Mode::ALL[0], Mode::ALL[4]] {
            let rs = ratios(&body, mode, 5);
            check(&body, mode, &rs, 1.0, opts);
        }
    }
    let mode = Mode::ALL[2];
    let rs = ratios(&body, mode, 5);
    check(&body, mode, &rs, 37.5, &FloquetOptions::default());
    check(&body, mode, &rs, 1e-200, &FloquetOptions::default());
}

#[test]
fn batch_reports_failures_per_point() {
    let body = Body::paper();
    let mode = Mode::ALL[1];
    let (lo, hi) = mode.existence(&body);
    let mid = 0.5 * (lo + hi);
    // outside the range, NaN, and good points in between: each fails or not on its own
    let rs = [
        mid,
        lo - 1.0,
        f64::NAN,
        mid * 1.001,
        hi + 1.0,
        lo,
        mid * 0.999,
    ];
    check(&body, mode, &rs, 1.0, &FloquetOptions::default());
    let res = evaluate_batch(&body, mode, &rs, 1.0, &FloquetOptions::default());
    let ok: Vec<bool> = res.iter().map(|r| r.is_ok()).collect();
    assert_eq!(ok, [true, false, false, true, false, false, true]);
    // options are checked once for all
    let bad = FloquetOptions::with_rtol(0.5);
    let res = evaluate_batch(&body, mode, &rs, 1.0, &bad);
    assert!(res.iter().all(|r| r.is_err()));
    assert!(evaluate_batch(&body, mode, &[], 1.0, &FloquetOptions::default()).is_empty());
}

#[test]
fn mixed_bodies_and_modes_share_the_lanes() {
    // every mode of two bodies interleaved point by point: each lane changes body and
    // mode from one point to the next
    let bodies = [
        Body::paper(),
        Body::ellipsoid(Ellipsoid {
            a: 1.0,
            b: 0.7,
            c: 0.45,
            rho_s: 2.0,
            rho_f: 1.0,
        })
        .unwrap(),
    ];
    let mut points = Vec::new();
    for k in 0..9 {
        for body in &bodies {
            for mode in Mode::ALL {
                let (lo, hi) = mode.existence(body);
                let ratio = match k {
                    0 => lo + 1e-9 * (hi - lo),
                    8 => hi - 1e-7 * (hi - lo),
                    _ => lo + (hi - lo) * k as f64 / 8.0,
                };
                points.push(BatchPoint { body, mode, ratio });
            }
        }
    }
    for energy in [1.0, 4.0] {
        let opts = FloquetOptions::default();
        let fast = evaluate_many(&points, energy, &opts);
        let portable = evaluate_many_portable(&points, energy, &opts);
        for (i, p) in points.iter().enumerate() {
            let single = evaluate(p.body, p.mode, p.ratio, energy, &opts);
            assert!(
                same(&fast[i], &single),
                "point {i}: {:?} vs {:?}",
                fast[i],
                single
            );
            let plain = evaluate_rounded(p.body, p.mode, p.ratio, energy, &opts, false);
            assert!(same(&portable[i], &plain), "point {i} portable");
        }
    }
}
