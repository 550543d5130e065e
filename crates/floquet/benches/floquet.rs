//! Benchmarks of the Floquet evaluation of the six planar modes (figures in BENCHMARKS.md):
//! the cost of one `evaluate` (monodromy over one period, segmented, at E = 1) for each mode
//! at rtol 1e-10 and 1e-12 over 20 ratios spread across the mode's range, and at
//! near-separatrix points `|r − r_sep| = 1e-6, 1e-10` (r_sep = 2M_i, where the period and
//! the growth per period diverge).
//!
//! Criterion times a sweep over the 20 ratios (throughput = 20 evaluations, so its
//! "elem/s" is evaluations per second). Before that, each ratio is timed on its own (median
//! of repeated runs) and the median over the ratios is printed with the median number of
//! accepted steps per period, which is the figure BENCHMARKS.md quotes.
//!
//! `floquet_batch` times the batched engine (`evaluate_many`: points in SIMD lanes) on the
//! same points, with the one-by-one loop beside it in the same group.
//!
//! Run with `cargo bench -p kirchhoff-floquet`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::{Family, Mode};
use kirchhoff_floquet::{BatchPoint, FloquetOptions, evaluate, evaluate_many};
use std::hint::black_box;
use std::time::{Duration, Instant};

const RTOLS: [f64; 2] = [1e-10, 1e-12];

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// 20 ratios at the midpoints of 20 equal parts of the mode's range.
fn ratios(b: &Body, mode: Mode) -> Vec<f64> {
    let (lo, hi) = mode.existence(b);
    (0..20)
        .map(|n| lo + (n as f64 + 0.5) / 20.0 * (hi - lo))
        .collect()
}

/// The two near-separatrix ratios of a mode (tumbling below 2M_i, flutter above).
fn near_separatrix(b: &Body, mode: Mode) -> [(f64, &'static str); 2] {
    let sep = mode.transition(b);
    let side = if mode.family == Family::Tumble {
        -1.0
    } else {
        1.0
    };
    [
        (sep + side * 1e-6, "sep_1e-6"),
        (sep + side * 1e-10, "sep_1e-10"),
    ]
}

/// Median wall time (ns) of one evaluation, and the accepted steps it takes.
fn time_one(b: &Body, mode: Mode, r: f64, opts: &FloquetOptions) -> (f64, u64, f64) {
    let res = evaluate(b, mode, r, 1.0, opts).unwrap();
    let steps = res.stats.accepted;
    let reps = 15;
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let s = Instant::now();
            black_box(evaluate(b, mode, black_box(r), 1.0, opts).unwrap());
            s.elapsed().as_nanos() as f64
        })
        .collect();
    (median(&mut t), steps, res.mu)
}

fn configure(g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>) {
    g.measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1))
        .sample_size(20);
}

fn ranges(c: &mut Criterion) {
    let b = Body::paper();
    let mut g = c.benchmark_group("floquet_range");
    configure(&mut g);
    g.throughput(Throughput::Elements(20));
    for mode in Mode::ALL {
        let name = mode.name(&b);
        let rs = ratios(&b, mode);
        for rtol in RTOLS {
            let opts = FloquetOptions::with_rtol(rtol);
            let (mut ns, mut steps): (Vec<f64>, Vec<f64>) = rs
                .iter()
                .map(|&r| {
                    let (t, s, _) = time_one(&b, mode, r, &opts);
                    (t, s as f64)
                })
                .unzip();
            let (ns_med, steps_med) = (median(&mut ns), median(&mut steps));
            eprintln!(
                "floquet_range/{name}/rtol={rtol:e}: median over 20 ratios {:.1} µs per \
                 evaluation, {steps_med} steps per period ({:.0} ns per step); \
                 range {:.1}–{:.1} µs",
                ns_med / 1e3,
                ns_med / steps_med,
                ns[0] / 1e3,
                ns[19] / 1e3
            );
            g.bench_function(format!("{name}/rtol={rtol:e}"), |bch| {
                bch.iter(|| {
                    for &r in &rs {
                        black_box(evaluate(&b, mode, black_box(r), 1.0, &opts).unwrap());
                    }
                })
            });
        }
    }
    g.finish();
}

fn separatrix(c: &mut Criterion) {
    let b = Body::paper();
    let mut g = c.benchmark_group("floquet_separatrix");
    configure(&mut g);
    for mode in Mode::ALL {
        let name = mode.name(&b);
        for (r, label) in near_separatrix(&b, mode) {
            for rtol in RTOLS {
                let opts = FloquetOptions::with_rtol(rtol);
                let (ns, steps, mu) = time_one(&b, mode, r, &opts);
                let res = evaluate(&b, mode, r, 1.0, &opts).unwrap();
                eprintln!(
                    "floquet_separatrix/{name}/{label}/rtol={rtol:e}: {:.1} µs, {steps} steps \
                     per period (τ = {:.2}, μ = {mu:.2}, {} segments), {:.0} ns per step",
                    ns / 1e3,
                    res.orbit.period,
                    res.segments,
                    ns / steps as f64
                );
                g.bench_function(format!("{name}/{label}/rtol={rtol:e}"), |bch| {
                    bch.iter(|| evaluate(&b, mode, black_box(r), 1.0, &opts).unwrap())
                });
            }
        }
    }
    g.finish();
}

/// The batched engine (`evaluate_many`, SIMD lanes) on the 120 points of the range
/// benchmark (20 per mode, modes mixed in one call) and on the 12 near-separatrix points,
/// against the same points one by one in the same group.
fn batched(c: &mut Criterion) {
    let b = Body::paper();
    let mut g = c.benchmark_group("floquet_batch");
    configure(&mut g);
    let range: Vec<BatchPoint<'_>> = Mode::ALL
        .iter()
        .flat_map(|&mode| ratios(&b, mode).into_iter().map(move |ratio| (mode, ratio)))
        .map(|(mode, ratio)| BatchPoint {
            body: &b,
            mode,
            ratio,
        })
        .collect();
    let sep: Vec<BatchPoint<'_>> = Mode::ALL
        .iter()
        .flat_map(|&mode| near_separatrix(&b, mode).map(|(ratio, _)| (mode, ratio)))
        .map(|(mode, ratio)| BatchPoint {
            body: &b,
            mode,
            ratio,
        })
        .collect();
    for (label, points) in [("range", &range), ("separatrix", &sep)] {
        g.throughput(Throughput::Elements(points.len() as u64));
        for rtol in RTOLS {
            let opts = FloquetOptions::with_rtol(rtol);
            g.bench_function(format!("{label}/many/rtol={rtol:e}"), |bch| {
                bch.iter(|| black_box(evaluate_many(black_box(points), 1.0, &opts)))
            });
            g.bench_function(format!("{label}/one_by_one/rtol={rtol:e}"), |bch| {
                bch.iter(|| {
                    for p in points.iter() {
                        black_box(evaluate(p.body, p.mode, black_box(p.ratio), 1.0, &opts).ok());
                    }
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, ranges, separatrix, batched);
criterion_main!(benches);
