//! Timing driver of `make compare` (bench/peers/): our Floquet evaluation on the shared
//! point set `bench/peers/points.json`, one thread.
//!
//! For each tolerance (default 1e-10 and 1e-12, `rtol = atol`), every point is timed on its
//! own (median of repeated samples, each sample a loop of calls long enough for the clock)
//! and the median over the points is reported, with the largest disagreement of `Tr C`
//! with the reference of the point set (`|ΔTr| / max(1, |Tr_ref|)`).
//!
//! `--breakdown` also measures where the time goes at rtol 1e-10: steps and RHS
//! evaluations per point, the cost of one RHS evaluation of the 12-dimensional system (a
//! copy of the library's sparse `Variational::rhs`) and of the dense 3×3 variant, the
//! integrator alone on that copy, the closed-form orbit, and the alternatives that the
//! time-reversal symmetry allows: full period, half period (what the library does), and a
//! quarter period through the second reversing symmetry at `t = τ/4`.
//!
//! `--zone-grid` times the default zone grid of `sweeps/zones.toml` (400 interior points
//! per mode and 400 log-spaced points towards each end down to 1e-10) instead of the
//! point set, which is what the ≤ 10 µs target of issue 6 refers to.
//!
//! Usage:
//! `cargo run --release -p kirchhoff-peer-points -- [--points FILE]
//! [--rtol 1e-10,1e-12] [--breakdown] [--zone-grid] [--json]`

use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_floquet::{
    BatchPoint, FloquetOptions, Kernel, Occupancy, evaluate, evaluate_batch, evaluate_many,
    evaluate_many_kernel, evaluate_many_kernel_in_order,
};
use serde_json::{Value, json};
use std::hint::black_box;
use std::time::Instant;

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Median wall time in ns of one call of `f`: `samples` samples, each a loop of calls
/// lasting at least ~1 ms.
fn time_ns(samples: usize, mut f: impl FnMut()) -> f64 {
    f();
    let t0 = Instant::now();
    f();
    let one = t0.elapsed().as_secs_f64().max(1e-9);
    let inner = ((1e-3 / one).ceil() as usize).clamp(1, 1_000_000);
    let v: Vec<f64> = (0..samples)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..inner {
                f();
            }
            t.elapsed().as_secs_f64() * 1e9 / inner as f64
        })
        .collect();
    median(&v)
}

fn rel_diff(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

struct Point {
    mode: Mode,
    name: String,
    r: f64,
    trace_ref: f64,
}

fn load_points(path: &str, body: &Body) -> Vec<Point> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let doc: Value = serde_json::from_str(&text).expect("points.json is JSON");
    doc["points"]
        .as_array()
        .expect("points array")
        .iter()
        .map(|p| {
            let name = p["mode"].as_str().expect("mode").to_string();
            Point {
                mode: Mode::parse(&name, body).expect("mode name"),
                name,
                r: p["r"].as_f64().expect("r"),
                trace_ref: p["trace_ref"].as_f64().expect("trace_ref"),
            }
        })
        .collect()
}

/// `sweeps/zones.toml`'s grid: the sweep crate's `existence_grid(range, 400, 400, 1e-10)`.
fn zone_grid(body: &Body) -> Vec<Point> {
    let mut out = Vec::new();
    for mode in Mode::ALL {
        let (lo, hi) = mode.existence(body);
        let w = hi - lo;
        let mut v: Vec<f64> = (1..=400).map(|k| lo + w * k as f64 / 401.0).collect();
        for (end, dir) in [(lo, 1.0), (hi, -1.0)] {
            let d_max = 0.05 * w;
            let d_min = (1e-10 * if end > 0.0 { end } else { w }).min(d_max);
            for k in 0..400 {
                let f = k as f64 / 399.0;
                let r = end + dir * (d_max.ln() + (d_min.ln() - d_max.ln()) * f).exp();
                if r > lo && r < hi {
                    v.push(r);
                }
            }
        }
        v.sort_by(f64::total_cmp);
        v.dedup();
        out.extend(v.into_iter().map(|r| Point {
            mode,
            name: mode.name(body),
            r,
            trace_ref: f64::NAN,
        }));
    }
    out
}

/// The core's clock in GHz, measured: a chain of dependent 1-cycle integer adds (8 per
/// loop iteration, the loop's own decrement and branch run beside them), timed over many
/// 1 ms runs and the fastest taken (on a shared machine most runs are interrupted).
#[cfg(target_arch = "x86_64")]
fn measured_ghz() -> f64 {
    let n: u64 = 400_000;
    let mut best = f64::INFINITY;
    for _ in 0..300 {
        let t0 = Instant::now();
        let (mut x, mut k) = (0u64, n);
        // SAFETY: register-only arithmetic and a local loop.
        #[allow(unsafe_code)]
        unsafe {
            std::arch::asm!(
                "2:",
                "add {x}, 1", "add {x}, 1", "add {x}, 1", "add {x}, 1",
                "add {x}, 1", "add {x}, 1", "add {x}, 1", "add {x}, 1",
                "dec {k}",
                "jnz 2b",
                x = inout(reg) x,
                k = inout(reg) k,
                options(nomem, nostack),
            );
        }
        black_box((x, k));
        best = best.min(t0.elapsed().as_secs_f64());
    }
    (8 * n) as f64 / best * 1e-9
}

#[cfg(not(target_arch = "x86_64"))]
fn measured_ghz() -> f64 {
    f64::NAN
}

mod breakdown;

use breakdown::breakdown;

// ---------------------------------------------------------------------------------

struct Args {
    points: String,
    rtols: Vec<f64>,
    breakdown: bool,
    zone_grid: bool,
    json: bool,
    samples: usize,
}

fn parse_args() -> Args {
    let mut a = Args {
        points: concat!(env!("CARGO_MANIFEST_DIR"), "/../points.json").into(),
        rtols: vec![1e-10, 1e-12],
        breakdown: false,
        zone_grid: false,
        json: false,
        samples: 11,
    };
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--points" => a.points = it.next().expect("--points FILE"),
            "--rtol" => {
                a.rtols = it
                    .next()
                    .expect("--rtol LIST")
                    .split(',')
                    .map(|s| s.parse().expect("a number"))
                    .collect()
            }
            "--samples" => a.samples = it.next().expect("N").parse().expect("N"),
            "--breakdown" => a.breakdown = true,
            "--zone-grid" => a.zone_grid = true,
            "--json" => a.json = true,
            "-h" | "--help" => {
                eprintln!(
                    "peer_points [--points FILE] [--rtol 1e-10,1e-12] [--samples 11] \
                     [--breakdown] [--zone-grid] [--json]"
                );
                std::process::exit(0);
            }
            other => panic!("unknown argument {other}"),
        }
    }
    a
}

fn timing(body: &Body, points: &[Point], rtol: f64, samples: usize) -> Value {
    let opts = FloquetOptions::with_rtol(rtol);
    let mut ns = Vec::with_capacity(points.len());
    let mut traces = Vec::with_capacity(points.len());
    let (mut steps, mut evals, mut segs) = (Vec::new(), Vec::new(), Vec::new());
    let mut max_diff = 0.0f64;
    let mut n_agree = 0usize;
    let mut singles = Vec::with_capacity(points.len());
    for p in points {
        let res = evaluate(body, p.mode, p.r, 1.0, &opts).expect("evaluate");
        traces.push(res.trace);
        steps.push((res.stats.accepted + res.stats.rejected) as f64);
        evals.push(res.stats.rhs_evals as f64);
        segs.push(f64::from(res.segments));
        if p.trace_ref.is_finite() {
            let d = rel_diff(res.trace, p.trace_ref);
            max_diff = max_diff.max(d);
            n_agree += usize::from(d <= 1e-8);
        }
        ns.push(time_ns(samples, || {
            black_box(evaluate(body, p.mode, black_box(p.r), 1.0, &opts).unwrap());
        }));
        singles.push(res);
    }
    // The library's batched evaluation (points of a mode in SIMD lanes): the same
    // numbers, bitwise; timed per mode over that mode's points, per point = total / n.
    let mut batch_ns_total = 0.0;
    let mut batch_identical = true;
    let mut batch_by_mode = serde_json::Map::new();
    for mode in Mode::ALL {
        let (idx, ratios): (Vec<usize>, Vec<f64>) = points
            .iter()
            .enumerate()
            .filter(|(_, p)| p.mode == mode)
            .map(|(i, p)| (i, p.r))
            .unzip();
        if ratios.is_empty() {
            continue;
        }
        let res = evaluate_batch(body, mode, &ratios, 1.0, &opts);
        for (&i, r) in idx.iter().zip(&res) {
            batch_identical &= r.as_ref().expect("batch") == &singles[i];
        }
        let t = time_ns(samples, || {
            black_box(evaluate_batch(body, mode, black_box(&ratios), 1.0, &opts));
        });
        batch_ns_total += t;
        batch_by_mode.insert(mode.name(body), json!(t / ratios.len() as f64));
    }
    // All points in one call (modes mixed in the lanes), as a sweep over many bodies and
    // modes runs, and as JAX's vmap takes the whole grid.
    let all: Vec<BatchPoint<'_>> = points
        .iter()
        .map(|p| BatchPoint {
            body,
            mode: p.mode,
            ratio: p.r,
        })
        .collect();
    let res = evaluate_many(&all, 1.0, &opts);
    for (single, r) in singles.iter().zip(&res) {
        batch_identical &= r.as_ref().expect("batch") == single;
    }
    let all_ns = time_ns(samples, || {
        black_box(evaluate_many(black_box(&all), 1.0, &opts));
    }) / points.len() as f64;
    // Every lane kernel this CPU runs (kirchhoff_floquet::Kernel), all points in one call,
    // and the lanes' occupancy: in that call and in calls of the chunk size a sweep uses
    // on two threads (evaluate_in_phase: n / 128 clamped to 8..=256).
    let mut kernels = serde_json::Map::new();
    for kernel in Kernel::ALL {
        let Some((_, occ)) = evaluate_many_kernel(&all, 1.0, &opts, kernel) else {
            kernels.insert(kernel.name().into(), json!("not available on this CPU"));
            continue;
        };
        let t = time_ns(samples, || {
            black_box(evaluate_many_kernel(black_box(&all), 1.0, &opts, kernel));
        }) / points.len() as f64;
        let chunk = (points.len() / 128).clamp(8, 256);
        let chunked = |longest_first: bool| {
            let (mut steps, mut busy) = (0, 0);
            for c in all.chunks(chunk) {
                let (_, o) = if longest_first {
                    evaluate_many_kernel(c, 1.0, &opts, kernel)
                } else {
                    evaluate_many_kernel_in_order(c, 1.0, &opts, kernel)
                }
                .expect("available");
                steps += o.steps;
                busy += o.busy;
            }
            Occupancy {
                steps,
                busy,
                lanes: occ.lanes,
            }
        };
        let (_, in_order) = evaluate_many_kernel_in_order(&all, 1.0, &opts, kernel).unwrap();
        let t_in_order = time_ns(samples, || {
            black_box(evaluate_many_kernel_in_order(
                black_box(&all),
                1.0,
                &opts,
                kernel,
            ));
        }) / points.len() as f64;
        kernels.insert(
            kernel.name().into(),
            json!({
                "per_point_ns": t,
                "lanes": kernel.lanes(),
                "fused": kernel.fused(),
                "occupancy_one_call": occ.fraction(),
                "occupancy_chunked": chunked(true).fraction(),
                "in_order_per_point_ns": t_in_order,
                "in_order_occupancy_one_call": in_order.fraction(),
                "in_order_occupancy_chunked": chunked(false).fraction(),
                "chunk": chunk,
                "lane_steps": occ.steps,
            }),
        );
    }
    let mut by_mode = serde_json::Map::new();
    for mode in Mode::ALL {
        let name = mode.name(body);
        let v: Vec<f64> = points
            .iter()
            .zip(&ns)
            .filter(|(p, _)| p.name == name)
            .map(|(_, &t)| t)
            .collect();
        if !v.is_empty() {
            by_mode.insert(name, json!(median(&v)));
        }
    }
    json!({
        "rtol": rtol,
        "n_points": points.len(),
        "per_point_ns_median": median(&ns),
        "per_point_ns_mean": ns.iter().sum::<f64>() / ns.len() as f64,
        "per_point_ns_max": ns.iter().cloned().fold(0.0, f64::max),
        "per_point_ns_by_mode": by_mode,
        "batch_per_point_ns": batch_ns_total / points.len() as f64,
        "many_per_point_ns": all_ns,
        "batch_per_point_ns_by_mode": batch_by_mode,
        "batch_lanes": Kernel::best().lanes(),
        "batch_kernel": Kernel::best().name(),
        "kernels": kernels,
        "batch_identical": batch_identical,
        "steps_median": median(&steps),
        "steps_mean": steps.iter().sum::<f64>() / steps.len() as f64,
        "rhs_evals_median": median(&evals),
        "rhs_evals_mean": evals.iter().sum::<f64>() / evals.len() as f64,
        "segments_median": median(&segs),
        "max_rel_diff": max_diff,
        "n_agree_1e-8": n_agree,
        "per_point_ns": ns,
        "traces": traces,
    })
}

fn main() {
    let args = parse_args();
    let body = Body::paper();
    if let Ok(spec) = std::env::var("PEER_POINTS_PROFILE") {
        // Profiling aid (perf, callgrind): PEER_POINTS_PROFILE=PATH:SECONDS loops one path
        // over the points for that long; PATH is `many` (all points in one evaluate_many),
        // `portable` (the same without AVX2), a kernel by name (`avx2`, `avx2-fma`,
        // `portable-fused`, …) or `single` (evaluate per point).
        let points = if args.zone_grid {
            zone_grid(&body)
        } else {
            load_points(&args.points, &body)
        };
        let opts = FloquetOptions::with_rtol(args.rtols[0]);
        let (what, secs) = spec.split_once(':').unwrap_or(("many", spec.as_str()));
        let secs: f64 = secs.parse().expect("seconds");
        let all: Vec<BatchPoint<'_>> = points
            .iter()
            .map(|p| BatchPoint {
                body: &body,
                mode: p.mode,
                ratio: p.r,
            })
            .collect();
        let t0 = Instant::now();
        let mut n = 0usize;
        while t0.elapsed().as_secs_f64() < secs {
            match what {
                "many" => {
                    black_box(evaluate_many(&all, 1.0, &opts));
                }
                "portable" => {
                    black_box(kirchhoff_floquet::evaluate_many_portable(&all, 1.0, &opts));
                }
                k if Kernel::ALL.iter().any(|x| x.name() == k) => {
                    let kernel = *Kernel::ALL.iter().find(|x| x.name() == k).unwrap();
                    black_box(evaluate_many_kernel(&all, 1.0, &opts, kernel).expect("kernel"));
                }
                "single" => {
                    for p in &all {
                        black_box(evaluate(p.body, p.mode, p.ratio, 1.0, &opts).ok());
                    }
                }
                other => panic!("PEER_POINTS_PROFILE: unknown path {other}"),
            }
            n += all.len();
        }
        eprintln!(
            "{what}: {:.0} ns/point",
            t0.elapsed().as_secs_f64() * 1e9 / n as f64
        );
        return;
    }
    let points = if args.zone_grid {
        zone_grid(&body)
    } else {
        load_points(&args.points, &body)
    };
    let samples = if args.zone_grid {
        args.samples.min(3)
    } else {
        args.samples
    };
    let runs: Vec<Value> = args
        .rtols
        .iter()
        .map(|&rtol| timing(&body, &points, rtol, samples))
        .collect();
    let bd = args
        .breakdown
        .then(|| breakdown(&body, &points, args.samples));
    if args.json {
        let mut doc = json!({
            "tool": "kirchhoff (ours)",
            "version": env!("CARGO_PKG_VERSION"),
            "clock_ghz": measured_ghz(),
            "points": if args.zone_grid { "zone grid (sweeps/zones.toml)".to_string() } else { args.points.clone() },
            "runs": runs,
        });
        if let Some(b) = bd {
            doc["breakdown"] = b;
        }
        println!("{doc}");
        return;
    }
    for r in &runs {
        println!(
            "rtol {:e}: {} points, median {:.0} ns/point (mean {:.0}), median steps {}, \
             RHS evals {}, max |ΔTr C|/max(1,|Tr|) = {:.1e} ({} within 1e-8)",
            r["rtol"].as_f64().unwrap(),
            r["n_points"],
            r["per_point_ns_median"].as_f64().unwrap(),
            r["per_point_ns_mean"].as_f64().unwrap(),
            r["steps_median"],
            r["rhs_evals_median"],
            r["max_rel_diff"].as_f64().unwrap(),
            r["n_agree_1e-8"],
        );
        println!("  by mode: {}", r["per_point_ns_by_mode"]);
        println!(
            "  kernels (best: {}): {}",
            r["batch_kernel"],
            serde_json::to_string_pretty(&r["kernels"]).expect("json")
        );
        println!(
            "  batched ({} lanes): all points in one call {:.0} ns/point, per mode {:.0} \
             ns/point, identical to one by one: {}; by mode {}",
            r["batch_lanes"],
            r["many_per_point_ns"].as_f64().unwrap(),
            r["batch_per_point_ns"].as_f64().unwrap(),
            r["batch_identical"],
            r["batch_per_point_ns_by_mode"]
        );
    }
    if let Some(mut b) = bd {
        b.as_object_mut().unwrap().remove("rows");
        println!(
            "breakdown: {}",
            serde_json::to_string_pretty(&b).expect("json")
        );
    }
}
