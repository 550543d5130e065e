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
use kirchhoff_floquet::orbit::{OrbitGuess, OrbitOptions, Section, find_orbit};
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

criterion_group!(benches, bench);
criterion_main!(benches);
