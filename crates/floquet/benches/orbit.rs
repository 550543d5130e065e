//! Benchmark of `orbit::find_orbit` (issue 15's target: one orbit from a nearby guess in
//! under 10 ms): the non-planar elliptic orbit at the invariants of `F_cb` at `r = 5.6`
//! (period ≈ 7.59) from a guess 1e-4 off, and the planar `T_c` at `r = 3.9231` from a guess
//! 1e-4 off, at the default tolerance (rtol 1e-12). Run with
//! `cargo bench -p kirchhoff-floquet --bench orbit`.

use criterion::{Criterion, criterion_group, criterion_main};
use kirchhoff_dynamics::ode::Direction;
use kirchhoff_dynamics::planar::{Mode, PlanarOrbit};
use kirchhoff_dynamics::trajectory::Plane;
use kirchhoff_dynamics::{Body, Invariants};
use kirchhoff_floquet::orbit::{
    ContinuationOptions, FamilyStart, OrbitGuess, OrbitOptions, Section, analyse, continue_family,
    find_orbit, monodromy6,
};
use kirchhoff_floquet::{FloquetOptions, evaluate};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let body = Body::paper();
    let opts = OrbitOptions::default();
    let nonplanar = OrbitGuess {
        state: [1e-4, 1.6483, -1.6979, -1e-4, 0.3068, 0.2976],
        period: None,
        invariants: Some(Invariants {
            energy: 1.0,
            p_dot_p: 5.6,
            l_dot_p: 0.0,
        }),
    };
    let sec = Section {
        plane: Plane::coordinate(0, 0.0).unwrap(),
        direction: Direction::Rising,
    };
    let o = find_orbit(&body, &nonplanar, &sec, &opts).unwrap();
    println!(
        "non-planar: period {:.10}, {} iterations, {} RHS evaluations (42-dim), closure {:e}",
        o.period, o.iterations, o.stats.rhs_evals, o.closure_residual
    );
    c.bench_function("find_orbit non-planar F_cb r=5.6 (1e-4 off)", |b| {
        b.iter(|| find_orbit(&body, black_box(&nonplanar), &sec, &opts).unwrap())
    });
    let mode = Mode::parse("T_c", &body).unwrap();
    let orbit = PlanarOrbit::new(&body, mode, 3.9231, 1.0).unwrap();
    let mut state = orbit.state_at(0.98 * orbit.period);
    for (n, v) in state.iter_mut().enumerate() {
        *v += 1e-4 * (n as f64 - 2.5);
    }
    let planar = OrbitGuess {
        state,
        period: None,
        invariants: Some(body.invariants(&orbit.initial_state())),
    };
    let psec = Section {
        plane: Plane::coordinate(orbit.axes.i, 0.0).unwrap(),
        direction: if orbit.axes.s > 0.0 {
            Direction::Falling
        } else {
            Direction::Rising
        },
    };
    let o = find_orbit(&body, &planar, &psec, &opts).unwrap();
    println!(
        "planar T_c: period {:.10}, {} iterations, {} RHS evaluations",
        o.period, o.iterations, o.stats.rhs_evals
    );
    c.bench_function("find_orbit planar T_c r=3.9231 (1e-4 off)", |b| {
        b.iter(|| find_orbit(&body, black_box(&planar), &psec, &opts).unwrap())
    });
}

/// A branch of 200 points with its events (target < 2 s on one core): `T_c` continued
/// from r = 0.1 with steps ≤ 0.025 (three branch points on the way), 4 segments; and the
/// Zone 2 bridge family switched to at `T_c`'s boundary 2.2705.
fn bench_branch(c: &mut Criterion) {
    let body = Body::paper();
    let mode = Mode::parse("T_c", &body).unwrap();
    let opts = ContinuationOptions {
        ds_max: 0.025,
        max_points: 200,
        r_min: 0.05,
        r_max: 5.2,
        ..ContinuationOptions::default()
    };
    let start = FamilyStart::planar(&body, mode, 0.1, 4, 1.0, &opts).unwrap();
    let fam = continue_family(&body, &start, &opts).unwrap();
    println!(
        "T_c branch: {} points to r = {:.4}, {} events ({:?})",
        fam.points.len(),
        fam.points.last().unwrap().r,
        fam.events.len(),
        fam.events
            .iter()
            .map(|e| (e.kind.as_str(), e.point.r))
            .collect::<Vec<_>>()
    );
    let mut g = c.benchmark_group("branch");
    g.sample_size(10);
    g.bench_function("T_c planar branch, 200 points with events", |b| {
        b.iter(|| continue_family(&body, black_box(&start), &opts).unwrap())
    });
    g.finish();
}

/// Single shot (the whole period in one variational integration, as BifurcationKit's
/// shooting does) against the segmented monodromy, near `T_c`'s separatrix
/// (`r = 2M_a(1 − δ)`): `ℓ + 1/ℓ + 1` against the Floquet crate's `Tr C` (segmented,
/// resynchronized with the closed form: the reference).
fn single_vs_segmented() {
    let body = Body::paper();
    let mode = Mode::parse("T_c", &body).unwrap();
    println!("near the T_c separatrix: relative error of 1 + ℓ + 1/ℓ against Tr C");
    for delta in [1e-2, 1e-4, 1e-6, 1e-8] {
        let r = mode.transition(&body) * (1.0 - delta);
        let orbit = PlanarOrbit::new(&body, mode, r, 1.0).unwrap();
        let x0 = orbit.initial_state();
        let tr = evaluate(&body, mode, r, 1.0, &FloquetOptions::with_rtol(1e-12))
            .unwrap()
            .trace;
        let mut line = format!("  δ = {delta:e}: Tr C = {tr:.6e}");
        for (name, growth) in [("single", f64::MAX), ("segmented", 1e3)] {
            let o = OrbitOptions {
                max_segment_growth: growth,
                ..OrbitOptions::default()
            };
            let m = monodromy6(&body, &x0, orbit.period, &o)
                .and_then(|mono| analyse(&body, &x0, &mono, o.rtol));
            match m {
                Ok(m) => {
                    let err = (m.pair_sum + 1.0 - tr).abs() / tr.abs().max(1.0);
                    line += &format!(", {name} {err:.1e}");
                }
                Err(e) => line += &format!(", {name} failed ({e})"),
            }
        }
        println!("{line}");
    }
}

fn bench_all(c: &mut Criterion) {
    single_vs_segmented();
    bench(c);
    bench_branch(c);
}

criterion_group!(benches, bench_all);
criterion_main!(benches);
