//! Benchmarks of the trajectory tools (`kirchhoff_dynamics::trajectory`): trajectory
//! throughput in time units per second at rtol 1e-10 (plain 6-dimensional system and
//! with the body's motion in space, 13-dimensional), Lyapunov throughput (12-dimensional
//! variational system, renormalised every Δt = 1), a Poincaré section and one solve of
//! an initial condition on the constraint manifold.
//!
//! Orbits: Figure `tcflipchao` (E ≈ 2.67, Zone 3) and Figure `zone7fol` dark grey
//! (E = 85.68, Zone 7; faster motion, more steps per time unit), initial conditions from
//! crates/sweep/src/paper/captions.json. Criterion's "elements" are time units.
//!
//! Run with `cargo bench -p kirchhoff-dynamics --bench trajectory`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use kirchhoff_dynamics::ode::{Direction, Dop853, OdeOptions};
use kirchhoff_dynamics::trajectory::{
    IDENTITY, IcProblem, LyapunovOptions, Plane, Sign, Targets, Unknown, largest_lyapunov,
    poincare_section, sample_body_frame, solve_ic,
};
use kirchhoff_dynamics::{Body, State};
use std::hint::black_box;
use std::time::Duration;

/// Figure `tcflipchao` (paper §4.2).
const TCFLIPCHAO: State = [3.2, 0.0, 0.0001, 0.0001, 0.0001, 1.0];
/// Figure `zone7fol`, dark grey (paper §5).
const ZONE7: State = [0.0, -21.1279, 0.0, 2.9133, 0.0, 0.02];
/// Length of every benchmarked run.
const T: f64 = 1000.0;

fn opts() -> OdeOptions {
    OdeOptions {
        rtol: 1e-10,
        atol: 1e-10,
        ..OdeOptions::default()
    }
}

fn bench(c: &mut Criterion) {
    let body = Body::paper();
    let solver = Dop853::new(opts()).unwrap();
    let sys = |_t: f64, y: &State, dy: &mut State| *dy = body.rhs(y);
    let mut g = c.benchmark_group("trajectory");
    g.measurement_time(Duration::from_secs(4));
    g.throughput(Throughput::Elements(T as u64));
    for (name, x0) in [("tcflipchao", TCFLIPCHAO), ("zone7_darkgrey", ZONE7)] {
        let st = solver.integrate(&sys, 0.0, x0, T).unwrap().stats;
        println!(
            "{name}: {} steps per {T} time units (6-dim, rtol 1e-10)",
            st.accepted
        );
        g.bench_function(format!("{name}/6d_1000tu"), |b| {
            b.iter(|| black_box(solver.integrate(&sys, 0.0, black_box(x0), T).unwrap().y))
        });
        let times = [0.0, T];
        let f = sample_body_frame(&body, x0, IDENTITY, [0.0; 3], &times, opts()).unwrap();
        println!("{name}: {} steps (13-dim body frame)", f.stats.accepted);
        g.bench_function(format!("{name}/body_frame_1000tu"), |b| {
            b.iter(|| {
                black_box(
                    sample_body_frame(&body, black_box(x0), IDENTITY, [0.0; 3], &times, opts())
                        .unwrap()
                        .r[1],
                )
            })
        });
        let lo = LyapunovOptions {
            t_end: T,
            interval: 1.0,
            ode: opts(),
        };
        let l = largest_lyapunov(&body, x0, &lo).unwrap();
        println!(
            "{name}: lambda_max({T}) = {:.4}, {} steps (12-dim)",
            l.lambda_max, l.stats.accepted
        );
        g.bench_function(format!("{name}/lyapunov_1000tu"), |b| {
            b.iter(|| {
                black_box(
                    largest_lyapunov(&body, black_box(x0), &lo)
                        .unwrap()
                        .lambda_max,
                )
            })
        });
        let plane = Plane::coordinate(5, 0.0).unwrap();
        g.bench_function(format!("{name}/poincare_lc0_1000tu"), |b| {
            b.iter(|| {
                black_box(
                    poincare_section(&body, black_box(x0), T, &plane, Direction::Both, opts())
                        .unwrap()
                        .0
                        .len(),
                )
            })
        });
    }
    g.finish();
    let problem = IcProblem {
        base: [0.0, 0.0, 0.0, 0.0, 0.0, 0.02],
        unknowns: vec![
            Unknown::component(1, Sign::Negative).unwrap(),
            Unknown::component(3, Sign::Positive).unwrap(),
        ],
        targets: Targets {
            p_dot_p: Some(446.3902),
            energy: Some(85.6795),
            l_dot_p: Some(0.0),
        },
    };
    c.bench_function("ic/solve_zone7_darkgrey", |b| {
        b.iter(|| black_box(solve_ic(&body, black_box(&problem)).unwrap()))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
