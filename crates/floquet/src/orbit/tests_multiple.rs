//! Tests of multiple shooting against the closed-form planar modes and the 3×3 Floquet
//! monodromy, and against single shooting from the same guess.

use super::*;
use crate::{FloquetOptions, evaluate};
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::ode::Direction;
use kirchhoff_dynamics::planar::{Mode, PlanarOrbit};
use kirchhoff_dynamics::trajectory::Plane;

/// A guess `eps` off the planar orbit (every component), just before its section.
fn perturbed(orbit: &PlanarOrbit, eps: f64) -> State {
    let mut state = orbit.state_at(0.98 * orbit.period);
    for (n, v) in state.iter_mut().enumerate() {
        *v += eps * (n as f64 - 2.5);
    }
    state
}

use kirchhoff_dynamics::State;

const EPS: f64 = 1e-4;

fn planar_section(orbit: &PlanarOrbit) -> Section {
    Section {
        plane: Plane::coordinate(orbit.axes.i, 0.0).unwrap(),
        direction: if orbit.axes.s > 0.0 {
            Direction::Falling
        } else {
            Direction::Rising
        },
    }
}

/// F_cb at r = 5.6 has Tr C ≈ 7e4 (ℓ ≈ 7e4): single shooting from 1e-4 off fails
/// (its basin is about 1/ℓ ≈ 1e-5), 16 segments converge to the closed-form orbit with
/// the Floquet crate's multipliers.
#[test]
fn multiple_shooting_converges_where_single_shooting_does_not() {
    let body = Body::paper();
    let mode = Mode::parse("F_cb", &body).unwrap();
    let r = 5.6;
    let orbit = PlanarOrbit::new(&body, mode, r, 1.0).unwrap();
    let tr_c = evaluate(&body, mode, r, 1.0, &FloquetOptions::with_rtol(1e-12))
        .unwrap()
        .trace;
    assert!(tr_c > 1e4, "{tr_c}");
    let guess = OrbitGuess {
        state: perturbed(&orbit, EPS),
        period: Some(orbit.period * 1.001),
        invariants: Some(body.invariants(&orbit.initial_state())),
    };
    let section = planar_section(&orbit);
    let opts = OrbitOptions::default();
    let single = find_orbit(&body, &guess, &section, &opts);
    assert!(single.is_err(), "single shooting converged: {single:?}");
    let multi = find_orbit_multiple(&body, &guess, &section, 16, &opts).unwrap();
    let o = &multi.orbit;
    assert_eq!(multi.states.len(), 16);
    assert!(o.residual <= opts.newton_tol && o.closure_residual <= opts.max_closure);
    assert!((o.period - orbit.period).abs() <= 1e-10 * orbit.period);
    let x_ref = orbit.initial_state();
    let dx = (0..6)
        .map(|n| (o.x0[n] - x_ref[n]).abs())
        .fold(0.0, f64::max);
    assert!(dx <= 1e-9, "x0 {:?} vs {x_ref:?}", o.x0);
    // every segment start lies on the closed-form orbit
    for (i, x) in multi.states.iter().enumerate() {
        let want = orbit.state_at(i as f64 / 16.0 * orbit.period);
        let d = (0..6).map(|n| (x[n] - want[n]).abs()).fold(0.0, f64::max);
        assert!(d <= 1e-9, "segment {i}: {d:e}");
    }
    let s = o.multipliers.pair_sum;
    assert!(
        (s + 1.0 - tr_c).abs() <= 1e-8 * tr_c,
        "1 + ℓ + 1/ℓ = {} vs Tr C = {tr_c}",
        s + 1.0
    );
    assert_eq!(o.multipliers.stability, OrbitStability::Hyperbolic);
}

/// With one segment the segmented formulation is single shooting: the same orbit and
/// multipliers as `find_orbit` (the Zone 2 caption orbit).
#[test]
fn one_segment_agrees_with_single_shooting() {
    let body = Body::paper();
    let section = Section {
        plane: Plane::coordinate(1, 0.0).unwrap(),
        direction: Direction::Rising,
    };
    let guess = OrbitGuess::state([-5.8736, 0.0, 0.0, 0.0, -1.9872, 2.7]);
    let opts = OrbitOptions::default();
    let a = find_orbit(&body, &guess, &section, &opts).unwrap();
    for m in [1, 5] {
        let b = find_orbit_multiple(&body, &guess, &section, m, &opts).unwrap();
        assert!(
            (a.period - b.orbit.period).abs() <= 1e-10 * a.period,
            "m = {m}"
        );
        let d = (0..6)
            .map(|n| (a.x0[n] - b.orbit.x0[n]).abs())
            .fold(0.0, f64::max);
        assert!(d <= 1e-9, "m = {m}: {d:e}");
        let (sa, sb) = (a.multipliers.pair_sum, b.orbit.multipliers.pair_sum);
        assert!((sa - sb).abs() <= 1e-9, "m = {m}: {sa} vs {sb}");
    }
}
