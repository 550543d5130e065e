//! Benchmarks of the dynamics crate (figures in BENCHMARKS.md): the Kirchhoff right-hand
//! side (diagonal fast path and general tensors), one period of planar orbits at
//! rtol 1e-12, and 1000 time units of the chaotic caption orbit of Figure `tcflipchao`,
//! each integration also with `ode_solvers` 0.6.2 `Dop853` for comparison (autonomous
//! problems, where its `c12 = 0` node does not matter: DESIGN.md §7).
//!
//! Both integrators use the same controller (Hairer's `dop853.f` defaults: safety 0.9,
//! factors 1/3…6, β = 0, automatic initial step) and `rtol = atol`, so they take the same
//! steps (checked and printed below); `ode_solvers` runs with sparse output (it stores
//! every accepted step, no dense-output stages), ours with no observer.
//!
//! Run with `cargo bench -p kirchhoff-dynamics`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use kirchhoff_dynamics::ode::{Dop853, OdeOptions, OdeStats};
use kirchhoff_dynamics::planar::{Mode, PlanarOrbit};
use kirchhoff_dynamics::{Body, State};
use ode_solvers::{OutputType, System, Vector6};
use std::hint::black_box;
use std::time::Duration;

/// Initial condition of Figure `tcflipchao` (paper §4.2; crates/sweep/src/paper/captions.json).
const TCFLIPCHAO: State = [3.2, 0.0, 0.0001, 0.0001, 0.0001, 1.0];

/// A body with full symmetric `M`, `I` and a non-zero `S` (SPD generalized mass matrix),
/// close to the paper's body: exercises the general 6×6 path of the right-hand side.
fn general_body() -> Body {
    let p = Body::paper();
    let (m, i) = (p.m_diag(), p.i_diag());
    Body::from_tensors(
        [[m[0], 0.1, 0.05], [0.1, m[1], -0.08], [0.05, -0.08, m[2]]],
        [[i[0], 0.02, 0.01], [0.02, i[1], 0.015], [0.01, 0.015, i[2]]],
        [[0.03, 0.0, 0.01], [0.0, -0.02, 0.0], [0.02, 0.0, 0.01]],
    )
    .expect("SPD")
}

fn ours(rtol: f64) -> Dop853 {
    Dop853::new(OdeOptions {
        rtol,
        atol: rtol,
        ..OdeOptions::default()
    })
    .unwrap()
}

fn integrate_ours(solver: &Dop853, body: &Body, x0: State, t_end: f64) -> (State, OdeStats) {
    let sys = |_t: f64, y: &State, dy: &mut State| *dy = body.rhs(y);
    let out = solver.integrate(&sys, 0.0, x0, t_end).unwrap();
    (out.y, out.stats)
}

/// The Kirchhoff equations for `ode_solvers`.
struct Kirchhoff<'a>(&'a Body);

impl System<f64, Vector6<f64>> for Kirchhoff<'_> {
    fn system(&self, _t: f64, y: &Vector6<f64>, dy: &mut Vector6<f64>) {
        let f = self.0.rhs(&[y[0], y[1], y[2], y[3], y[4], y[5]]);
        for n in 0..6 {
            dy[n] = f[n];
        }
    }
}

/// One run of `ode_solvers`' DOP853 with dop853.f's defaults; returns the final state and
/// (accepted, rejected) steps.
fn integrate_ode_solvers(body: &Body, x0: State, t_end: f64, rtol: f64) -> (State, (u32, u32)) {
    let mut s = ode_solvers::Dop853::from_param(
        Kirchhoff(body),
        0.0,
        t_end,
        t_end,
        Vector6::from_row_slice(&x0),
        rtol,
        rtol,
        0.9,
        0.0,
        0.333,
        6.0,
        t_end,
        0.0,
        u32::MAX,
        1000,
        OutputType::Sparse,
    );
    let stats = s.integrate().unwrap();
    let y = s.y_out().last().unwrap();
    (
        [y[0], y[1], y[2], y[3], y[4], y[5]],
        (stats.accepted_steps, stats.rejected_steps),
    )
}

/// Building an ellipsoid body: Lamb's α, β, γ (three Carlson `R_D`) and the three cross
/// integrals `J` of the fluid inertia.
fn body_build(c: &mut Criterion) {
    let mut g = c.benchmark_group("body");
    g.measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1))
        .sample_size(20);
    g.bench_function("ellipsoid", |b| {
        b.iter(|| Body::ellipsoid(black_box(kirchhoff_dynamics::Ellipsoid::PAPER)))
    });
    g.finish();
}

fn rhs(c: &mut Criterion) {
    let diag = Body::paper();
    let general = general_body();
    assert!(diag.is_diagonal() && !general.is_diagonal());
    let x: State = [0.3718, -1.2093, 0.5, 0.2, 0.8447, -0.3];
    let mut g = c.benchmark_group("rhs");
    g.measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1))
        .sample_size(20);
    g.bench_function("diagonal", |b| b.iter(|| diag.rhs(black_box(&x))));
    g.bench_function("general", |b| b.iter(|| general.rhs(black_box(&x))));
    g.finish();
}

/// Runs one problem with both integrators, checks they agree and prints the step counts.
fn compare(
    c: &mut Criterion,
    group: &str,
    name: &str,
    body: &Body,
    x0: State,
    t_end: f64,
    rtol: f64,
    agree: Option<f64>,
) {
    let solver = ours(rtol);
    let (y_ours, stats) = integrate_ours(&solver, body, x0, t_end);
    let (y_os, (acc, rej)) = integrate_ode_solvers(body, x0, t_end, rtol);
    let diff = (0..6)
        .map(|n| (y_ours[n] - y_os[n]).abs())
        .fold(0.0, f64::max);
    if let Some(agree) = agree {
        assert!(
            diff <= agree,
            "{name}: ours and ode_solvers differ by {diff:e}"
        );
    }
    // Both conserve the invariants (E, P·P; L·P relative to |P||L|).
    let inv0 = body.invariants(&x0);
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let pl = norm(&x0[..3]) * norm(&x0[3..]);
    for y in [&y_ours, &y_os] {
        let d = inv0.drift(&body.invariants(y), pl);
        assert!(d.iter().all(|v| *v < 1e-8), "{name}: invariant drift {d:?}");
    }
    eprintln!(
        "{group}/{name}: t_end = {t_end:.6}, ours {} accepted + {} rejected steps \
         ({} RHS calls), ode_solvers {acc} + {rej}; final states differ by {diff:.1e}",
        stats.accepted, stats.rejected, stats.rhs_evals
    );
    let mut g = c.benchmark_group(group);
    g.measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1))
        .sample_size(20)
        .throughput(Throughput::Elements(stats.accepted));
    g.bench_function(format!("{name}/ours"), |b| {
        b.iter(|| integrate_ours(&solver, body, black_box(x0), t_end))
    });
    g.bench_function(format!("{name}/ode_solvers"), |b| {
        b.iter(|| integrate_ode_solvers(body, black_box(x0), t_end, rtol))
    });
    g.finish();
}

fn planar_period(c: &mut Criterion) {
    // One period at rtol = atol = 1e-12 from the closed-form initial state, at E = 1:
    // T_b and F_bc at the middle of their ranges, and T_c at 1e-6 below its separatrix
    // (long period, slow passages near the saddles).
    let b = Body::paper();
    for (name, mode, frac) in [
        ("T_b_mid", "T_b", Some(0.5)),
        ("F_bc_mid", "F_bc", Some(0.5)),
        ("T_c_sep_1e-6", "T_c", None),
    ] {
        let mode = Mode::parse(mode, &b).unwrap();
        let (lo, hi) = mode.existence(&b);
        let r = match frac {
            Some(f) => lo + f * (hi - lo),
            None => mode.transition(&b) * (1.0 - 1e-6),
        };
        let orbit = PlanarOrbit::new(&b, mode, r, 1.0).unwrap();
        let x0 = orbit.initial_state();
        compare(
            c,
            "planar_period",
            name,
            &b,
            x0,
            orbit.period,
            1e-12,
            Some(1e-9),
        );
    }
}

fn chaotic(c: &mut Criterion) {
    // 1000 time units of the chaotic T_c flipping orbit (Figure tcflipchao) at 1e-12. The
    // orbit is chaotic: rounding differences between the two codes grow to O(1) by
    // t = 1000, so only the invariants are compared.
    let b = Body::paper();
    let (name, t_end) = ("tcflipchao_1000", 1000.0);
    compare(c, "chaotic", name, &b, TCFLIPCHAO, t_end, 1e-12, None);
}

criterion_group!(benches, body_build, rhs, planar_period, chaotic);
criterion_main!(benches);
