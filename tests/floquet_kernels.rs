//! The lane kernels (portable, portable with fused rounding, AVX2, AVX2 + FMA, AVX-512)
//! against one-by-one evaluation, on the zone grid of sweeps/zones.toml and on points
//! next to the separatrices (many segments, periods ≫ 1). The contract (batch.rs):
//! - every kernel this CPU runs is bitwise `evaluate_rounded` with the kernel's rounding;
//! - a point's result does not depend on the other points of its call (shuffled,
//!   re-batched) nor on the lane count;
//! - fused and plain rounding agree within `0.1 · trace_tol` in `Tr C` (`trace_tol` is
//!   `100·rtol·max(1, ‖C‖, …)`, so within `10·rtol·max(1, ‖C‖, …)`: where a rounding
//!   difference moves an accept/reject decision the step sequences differ and the results
//!   by the integration error, not by ulps), with the same class wherever `Tr C` is
//!   farther than that from the levels 3 and −1. Observed (2026-12-16): at most
//!   `4.8e-3 · trace_tol` on the zone grid, `3.8e-2 · trace_tol` next to the separatrices.

use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_floquet::{
    BatchPoint, FloquetError, FloquetOptions, FloquetResult, Kernel, evaluate, evaluate_many,
    evaluate_many_kernel, evaluate_many_kernel_in_order, evaluate_rounded, fused_rounding,
};
use kirchhoff_sweep::plan::Plan;
use kirchhoff_sweep::spec::SpecFile;
use std::path::Path;

type Res = Result<FloquetResult, FloquetError>;

/// Bitwise comparison (`Debug` prints the shortest round-trip form of every float).
fn same(a: &Res, b: &Res) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

/// The (mode, ratio) points of sweeps/zones.toml (7 200 points, the paper's body) and its
/// tolerance.
fn zone_grid() -> (Vec<(Mode, f64)>, f64) {
    let spec = SpecFile::read(Path::new("sweeps/zones.toml")).expect("sweeps/zones.toml");
    let plan = Plan::from_spec(&spec, None).expect("a valid spec");
    assert_eq!(plan.bodies.len(), 1);
    let body = &plan.bodies[0].body;
    let points: Vec<(Mode, f64)> = plan
        .points()
        .into_iter()
        .filter(|p| {
            let (lo, hi) = p.mode.existence(body);
            p.ratio > lo && p.ratio < hi
        })
        .map(|p| (p.mode, p.ratio))
        .collect();
    assert!(points.len() > 7000, "{} points", points.len());
    (points, plan.rtol)
}

/// Ratios next to both ends of every mode's range, 1e-3 … 1e-12 of the range away
/// (several segments; `Tr C` up to 1e30 and more).
fn near_separatrix(body: &Body) -> Vec<(Mode, f64)> {
    let mut v = Vec::new();
    for mode in Mode::ALL {
        let (lo, hi) = mode.existence(body);
        for e in 3..=12 {
            let d = 10f64.powi(-e) * (hi - lo);
            v.push((mode, lo + d));
            v.push((mode, hi - d));
        }
    }
    v
}

fn batch<'a>(body: &'a Body, pts: &[(Mode, f64)]) -> Vec<BatchPoint<'a>> {
    pts.iter()
        .map(|&(mode, ratio)| BatchPoint { body, mode, ratio })
        .collect()
}

/// A named point set and its tolerance.
type PointSet = (&'static str, Vec<(Mode, f64)>, f64);

fn sets() -> Vec<PointSet> {
    let body = Body::paper();
    let (grid, rtol) = zone_grid();
    vec![
        ("zone grid", grid, rtol),
        ("near the separatrices", near_separatrix(&body), 1e-10),
    ]
}

#[test]
fn every_kernel_is_bitwise_one_by_one_with_its_rounding() {
    let body = Body::paper();
    let mut ran = Vec::new();
    for (what, pts, rtol) in sets() {
        let opts = FloquetOptions::with_rtol(rtol);
        let points = batch(&body, &pts);
        let single: [Vec<Res>; 2] = [false, true].map(|fused| {
            pts.iter()
                .map(|&(m, r)| evaluate_rounded(&body, m, r, 1.0, &opts, fused))
                .collect()
        });
        assert!(single[0].iter().all(Result::is_ok), "{what}: all evaluate");
        for kernel in Kernel::ALL {
            let Some((got, occ)) = evaluate_many_kernel(&points, 1.0, &opts, kernel) else {
                continue; // not on this CPU (AVX-512 here): see BENCHMARKS.md
            };
            ran.push(kernel);
            assert_eq!(occ.lanes as usize, kernel.lanes());
            let want = &single[kernel.fused() as usize];
            for (i, (g, w)) in got.iter().zip(want).enumerate() {
                assert!(
                    same(g, w),
                    "{what}, kernel {}, point {i} {:?}: {g:?}\nvs {w:?}",
                    kernel.name(),
                    pts[i]
                );
            }
        }
    }
    // the portable kernels run everywhere; on x86-64 CI (AVX2 + FMA) the AVX2 ones too
    assert!(ran.contains(&Kernel::Portable) && ran.contains(&Kernel::PortableFused));
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        assert!(ran.contains(&Kernel::Avx2) && ran.contains(&Kernel::Avx2Fma));
    }
}

#[test]
fn the_default_path_is_the_best_kernel_and_evaluate_rounds_alike() {
    let body = Body::paper();
    let best = Kernel::best();
    assert!(best.available());
    assert_eq!(best.fused(), fused_rounding());
    let pts = near_separatrix(&body);
    let opts = FloquetOptions::with_rtol(1e-10);
    let points = batch(&body, &pts);
    let many = evaluate_many(&points, 1.0, &opts);
    let (kern, _) = evaluate_many_kernel(&points, 1.0, &opts, best).unwrap();
    for (i, &(m, r)) in pts.iter().enumerate() {
        let one = evaluate(&body, m, r, 1.0, &opts);
        assert!(same(&many[i], &one), "point {i}");
        assert!(same(&kern[i], &one), "point {i}");
    }
}

#[test]
fn results_do_not_depend_on_the_batch() {
    // The zone grid shuffled and cut into calls of 1, 3, 7, 64 and all points, on every
    // kernel this CPU runs: each point's result bitwise that of the whole grid in order.
    let body = Body::paper();
    let (pts, rtol) = zone_grid();
    let opts = FloquetOptions::with_rtol(rtol);
    let n = pts.len();
    // a deterministic shuffle (multiplicative, coprime step)
    let step = (0..).map(|k| 4099 + k).find(|s| gcd(*s, n) == 1).unwrap();
    let order: Vec<usize> = (0..n).map(|i| (i * step + 17) % n).collect();
    let shuffled: Vec<(Mode, f64)> = order.iter().map(|&i| pts[i]).collect();
    for kernel in [Kernel::best(), Kernel::Portable] {
        let (whole, sorted) =
            evaluate_many_kernel(&batch(&body, &pts), 1.0, &opts, kernel).unwrap();
        // the lanes filled in input order instead of longest first: the same results and
        // the same work (lane steps of points); only the idle lane steps may differ
        let (fifo, in_order) =
            evaluate_many_kernel_in_order(&batch(&body, &pts), 1.0, &opts, kernel).unwrap();
        for (i, (a, b)) in whole.iter().zip(&fifo).enumerate() {
            assert!(
                same(a, b),
                "kernel {}, input order: point {i}",
                kernel.name()
            );
        }
        assert_eq!(sorted.busy, in_order.busy, "the same lane steps of work");
        for size in [1, 3, 7, 64, n] {
            // (only a stretch of the grid for the small calls: 1-point calls are slow)
            let take = if size < 64 { 600 } else { n };
            let mut got = Vec::new();
            for c in shuffled[..take].chunks(size) {
                got.extend(
                    evaluate_many_kernel(&batch(&body, c), 1.0, &opts, kernel)
                        .unwrap()
                        .0,
                );
            }
            for (j, g) in got.iter().enumerate() {
                let i = order[j];
                assert!(
                    same(g, &whole[i]),
                    "kernel {}, calls of {size}: point {i}",
                    kernel.name()
                );
            }
        }
    }
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 { a } else { gcd(b, a % b) }
}

#[test]
fn fused_and_plain_rounding_agree_far_inside_trace_tol() {
    let body = Body::paper();
    let mut differ = 0;
    for (what, pts, rtol) in sets() {
        let opts = FloquetOptions::with_rtol(rtol);
        let mut worst: f64 = 0.0;
        for &(m, r) in &pts {
            let p = evaluate_rounded(&body, m, r, 1.0, &opts, false).unwrap();
            let f = evaluate_rounded(&body, m, r, 1.0, &opts, true).unwrap();
            differ += (p.trace != f.trace) as usize;
            // in the scaled frame (Tr C itself may overflow far from the ends)
            // (in p's frame: the scales agree unless a segment ended at another step)
            let (tp, tf) = (
                scaled_trace(&p),
                scaled_trace(&f) * (f.log_scale - p.log_scale).exp(),
            );
            let tol = p.trace_tolerance * (-p.log_scale).exp();
            let tol = if tol.is_finite() && tol > 0.0 {
                tol
            } else {
                // scaled tolerance from the scaled monodromy
                100.0 * rtol * max_abs(&p.monodromy).max(1.0)
            };
            let rel = (tp - tf).abs() / tol;
            worst = worst.max(rel);
            assert!(
                rel <= 0.1,
                "{what}: {} r = {r}: Tr C plain {} fused {}, {rel:.2e} trace_tol",
                m.name(&body),
                p.trace,
                f.trace
            );
            let near_level = [3.0, -1.0]
                .iter()
                .any(|lv| (p.trace - lv).abs() <= 0.2 * tol);
            if !near_level {
                assert_eq!(p.stability, f.stability, "{what}: r = {r}");
            }
        }
        eprintln!("{what}: max |ΔTr C| = {worst:.2e} trace_tol");
    }
    // fused rounding is not plain rounding: the comparison above is not vacuous
    assert!(differ > 100, "{differ} traces differ");
}

fn scaled_trace(r: &FloquetResult) -> f64 {
    (0..3).map(|i| r.monodromy[i][i]).sum()
}

fn max_abs(c: &[[f64; 3]; 3]) -> f64 {
    c.iter().flatten().fold(0.0, |m, v| m.max(v.abs()))
}
