//! Tests of the orbit search and the 6×6 monodromy against independent references: finite
//! differences of the flow map, the closed-form planar modes and the 3×3 Floquet
//! monodromy of this crate, and plain re-integration.

use super::*;
use crate::{FloquetOptions, evaluate};
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::ode::{Direction, Dop853, OdeOptions};
use kirchhoff_dynamics::planar::{Mode, PlanarOrbit};
use kirchhoff_dynamics::trajectory::Plane;

fn flow(body: &Body, x: &State, t: f64, rtol: f64) -> State {
    let sys = |_t: f64, y: &State, dy: &mut State| *dy = body.rhs(y);
    let o = OdeOptions {
        rtol,
        atol: rtol,
        ..OdeOptions::default()
    };
    Dop853::new(o)
        .unwrap()
        .integrate(&sys, 0.0, *x, t)
        .unwrap()
        .y
}

use kirchhoff_dynamics::State;

/// A state of the paper's body off every planar mode (P·P = 4, E ≈ 1.5 scale).
const GENERIC: State = [0.6, 1.4, 1.2, 0.3, -0.2, 0.5];

#[test]
fn monodromy_matches_central_differences_of_the_flow_map() {
    let body = Body::paper();
    let t = 7.3;
    let opts = OrbitOptions {
        rtol: 1e-13,
        max_segment_growth: 10.0,
        ..OrbitOptions::default()
    };
    let mono = monodromy6(&body, &GENERIC, t, &opts).unwrap();
    assert!(mono.segments > 1, "growth 10 must split the span");
    let phi = mono.unscaled().unwrap();
    let end = flow(&body, &GENERIC, t, 1e-13);
    for n in 0..6 {
        assert!((mono.end[n] - end[n]).abs() <= 1e-10, "end state {n}");
    }
    // central differences: truncation h²‖φ'''‖ ~ 1e-8, rounding rtol/h ~ 1e-8
    let h = 1e-4;
    let norm = phi.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut worst = 0.0f64;
    for c in 0..6 {
        let (mut xp, mut xm) = (GENERIC, GENERIC);
        xp[c] += h;
        xm[c] -= h;
        let (fp, fm) = (flow(&body, &xp, t, 1e-13), flow(&body, &xm, t, 1e-13));
        for r in 0..6 {
            let fd = (fp[r] - fm[r]) / (2.0 * h);
            worst = worst.max((fd - phi[r][c]).abs() / norm);
        }
    }
    assert!(
        worst <= 1e-6,
        "variational vs finite differences: {worst:e}"
    );
    // one segment gives the same matrix to the tolerance
    let single = monodromy6(
        &body,
        &GENERIC,
        t,
        &OrbitOptions {
            max_segment_growth: f64::MAX,
            ..opts
        },
    )
    .unwrap();
    assert_eq!(single.segments, 1);
    let p1 = single.unscaled().unwrap();
    let d = (0..6)
        .flat_map(|r| (0..6).map(move |c| (r, c)))
        .map(|(r, c)| (p1[r][c] - phi[r][c]).abs())
        .fold(0.0f64, f64::max);
    assert!(d <= 1e-9 * norm, "segmented vs single: {d:e}");
}

/// Points of the zone grid of sweeps/zones.toml (equally spaced interior points
/// `lo + (hi − lo)·k/401` and points `10^−q` relative to the ends), five per mode.
fn grid_points(body: &Body) -> Vec<(Mode, f64)> {
    let mut pts = Vec::new();
    for mode in Mode::ALL {
        let (lo, hi) = mode.existence(body);
        for k in [40, 200, 361] {
            pts.push((mode, lo + (hi - lo) * f64::from(k) / 401.0));
        }
        // near the separatrix end (the lower end of a flutter range, the upper of a
        // tumble range) and near the other end
        let sep = mode.transition(body);
        let (near, far) = if (sep - lo).abs() < (sep - hi).abs() {
            (lo * (1.0 + 1e-4), hi * (1.0 - 1e-3))
        } else {
            (hi * (1.0 - 1e-4), lo + (hi - lo) * 1e-3)
        };
        pts.push((mode, near));
        pts.push((mode, far));
    }
    pts
}

#[test]
fn planar_orbits_trace_of_the_six_by_six_monodromy_is_three_plus_tr_c() {
    let body = Body::paper();
    let opts = OrbitOptions {
        rtol: 1e-13,
        ..OrbitOptions::default()
    };
    let fopts = FloquetOptions::with_rtol(1e-13);
    let mut n = 0;
    for (mode, r) in grid_points(&body) {
        let orbit = PlanarOrbit::new(&body, mode, r, 1.0).unwrap();
        let x0 = orbit.initial_state();
        let mono = monodromy6(&body, &x0, orbit.period, &opts).unwrap();
        let m = analyse(&body, &x0, &mono, opts.rtol).unwrap();
        let tr_c = evaluate(&body, mode, r, 1.0, &fopts).unwrap().trace;
        let tol = 1e-9 * tr_c.abs().max(1.0);
        let name = mode.name(&body);
        assert!(
            (m.trace6 - 3.0 - tr_c).abs() <= tol,
            "{name} r = {r}: Tr Φ6 − 3 = {} vs Tr C = {tr_c}",
            m.trace6 - 3.0
        );
        assert!(
            (m.pair_sum + 1.0 - tr_c).abs() <= tol,
            "{name} r = {r}: 1 + ℓ + 1/ℓ = {} vs Tr C = {tr_c}",
            m.pair_sum + 1.0
        );
        // the trivial structure, to the integration's accuracy times the monodromy's size
        let scale = 1e4 * opts.rtol * m.monodromy_norm.max(1.0);
        assert!(m.block_residual <= 1e4 * opts.rtol, "{name} r = {r}: {m:?}");
        assert!(m.trivial_distance <= scale.sqrt(), "{name} r = {r}: {m:?}");
        n += 1;
    }
    assert_eq!(n, 30);
}

fn planar_section(orbit: &PlanarOrbit) -> Section {
    // x0 has P_i = 0 with Ṗ_i = −s ω P_k: crossing in the direction of −s
    Section {
        plane: Plane::coordinate(orbit.axes.i, 0.0).unwrap(),
        direction: if orbit.axes.s > 0.0 {
            Direction::Falling
        } else {
            Direction::Rising
        },
    }
}

fn check_reintegration(body: &Body, o: &PeriodicOrbit) {
    let end = flow(body, &o.x0, o.period, 1e-13);
    let xs = o.x0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let close = (0..6).map(|n| (end[n] - o.x0[n]).abs()).fold(0.0, f64::max) / xs;
    assert!(close <= 1e-9, "re-integrated closure {close:e}");
    let d = o.targets.drift(&body.invariants(&end), xs * xs);
    assert!(d.iter().all(|v| *v <= 1e-11), "invariants {d:?}");
    let d0 = o.targets.drift(&o.invariants, xs * xs);
    assert!(d0.iter().all(|v| *v <= 1e-11), "invariants of x0 {d0:?}");
}

#[test]
fn newton_recovers_planar_orbits_from_perturbed_guesses() {
    let body = Body::paper();
    let opts = OrbitOptions::default();
    for (mode, r) in [
        ("T_a", 1.2),
        ("T_b", 3.0),
        ("T_c", 3.9231),
        ("F_ac", 6.5),
        ("F_bc", 6.0),
        ("F_cb", 5.6),
    ] {
        let mode = Mode::parse(mode, &body).unwrap();
        let orbit = PlanarOrbit::new(&body, mode, r, 1.0).unwrap();
        // a guess off the orbit (out of its plane too), off the level set and with a
        // period 0.1% off. Single shooting converges within about 1/|ℓ| of an orbit
        // (F_cb at 5.6 has Tr C ≈ 7e4): the offset shrinks with Tr C; the unstable
        // orbits need the period guess, their neighbours return early or late. The
        // guess is just before the section, so that the first crossing comes soon.
        let tr_c = evaluate(&body, mode, r, 1.0, &FloquetOptions::with_rtol(1e-12))
            .unwrap()
            .trace;
        let eps = 1e-3 / tr_c.abs().max(10.0);
        let mut state = orbit.state_at(0.98 * orbit.period);
        for (n, v) in state.iter_mut().enumerate() {
            *v += eps * (n as f64 - 2.5);
        }
        let guess = OrbitGuess {
            state,
            period: Some(orbit.period * 1.001),
            invariants: Some(body.invariants(&orbit.initial_state())),
        };
        let name = mode.name(&body);
        let o = find_orbit(&body, &guess, &planar_section(&orbit), &opts)
            .unwrap_or_else(|e| panic!("{name} at r = {r}: {e}"));
        assert!(
            o.residual <= opts.newton_tol && o.closure_residual <= 1e-10,
            "{name}: {o:?}"
        );
        assert!(
            (o.period - orbit.period).abs() <= 1e-10 * orbit.period,
            "{name}: period {} vs closed form {}",
            o.period,
            orbit.period
        );
        let x_ref = orbit.initial_state();
        let dx = (0..6)
            .map(|n| (o.x0[n] - x_ref[n]).abs())
            .fold(0.0, f64::max);
        assert!(dx <= 1e-9, "{name}: x0 {:?} vs closed form {x_ref:?}", o.x0);
        assert!(
            o.unfolding.iter().all(|b| *b <= 1e3 * opts.rtol),
            "{name}: β {:?}",
            o.unfolding
        );
        check_reintegration(&body, &o);
        assert!(
            (o.multipliers.pair_sum + 1.0 - tr_c).abs() <= 1e-8 * tr_c.abs().max(1.0),
            "{name}: {} vs {tr_c}",
            o.multipliers.pair_sum + 1.0
        );
    }
}

#[test]
fn bad_guesses_and_sections_are_errors_with_the_residual() {
    let body = Body::paper();
    let section = Section {
        plane: Plane::coordinate(0, 0.0).unwrap(),
        direction: Direction::Rising,
    };
    let opts = OrbitOptions {
        max_iterations: 2,
        ..OrbitOptions::default()
    };
    match find_orbit(&body, &OrbitGuess::state(GENERIC), &section, &opts) {
        Err(OrbitError::NoConvergence {
            residual,
            iterations,
            ..
        }) => {
            assert!(residual > opts.newton_tol && residual.is_finite() && iterations <= 2)
        }
        other => panic!("{other:?}"),
    }
    // a plane the trajectory never reaches
    let far = Section {
        plane: Plane::coordinate(0, 100.0).unwrap(),
        direction: Direction::Both,
    };
    let e = find_orbit(
        &body,
        &OrbitGuess::state(GENERIC),
        &far,
        &OrbitOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(e, OrbitError::NoReturn { found: 0, .. }), "{e}");
    let bad = OrbitOptions {
        rtol: 0.1,
        ..OrbitOptions::default()
    };
    assert!(matches!(
        find_orbit(&body, &OrbitGuess::state(GENERIC), &section, &bad),
        Err(OrbitError::InvalidInput { name: "rtol", .. })
    ));
    assert!(
        find_orbit(
            &body,
            &OrbitGuess::state([0.0; 6]),
            &section,
            &OrbitOptions::default()
        )
        .is_err()
    );
}

/// A non-planar periodic orbit at the invariants of `F_cb` at `r = 5.6` (`E = 1`,
/// `P·P = 5.6`, `L·P = 0`), found from a guess 1e-3 off the (strongly unstable) planar
/// orbit: elliptic, period ≈ 7.5895 (issue 15's search, pinned here).
fn nonplanar_orbit(body: &Body, section: &Section) -> PeriodicOrbit {
    let guess = OrbitGuess {
        state: [
            0.0,
            1.6482346620,
            -1.6980348933,
            0.0,
            0.3067262621,
            0.2977305466,
        ],
        period: Some(7.5895),
        invariants: Some(Invariants {
            energy: 1.0,
            p_dot_p: 5.6,
            l_dot_p: 0.0,
        }),
    };
    find_orbit(body, &guess, section, &OrbitOptions::default()).unwrap()
}

use kirchhoff_dynamics::Invariants;

#[test]
fn multipliers_do_not_depend_on_the_section_or_the_phase() {
    let body = Body::paper();
    let pa = Section {
        plane: Plane::coordinate(0, 0.0).unwrap(),
        direction: Direction::Rising,
    };
    let a = nonplanar_orbit(&body, &pa);
    assert!(a.x0[0].abs() < 1e-14 && a.x0[3].abs() > 1e-6 || a.x0[3].abs() <= 1e-6);
    // not planar: no momentum component stays zero along the orbit
    let mid = flow(&body, &a.x0, 0.3 * a.period, 1e-13);
    assert!(mid.iter().all(|v| v.abs() > 1e-3), "{mid:?}");
    check_reintegration(&body, &a);
    assert_eq!(a.multipliers.stability, OrbitStability::Elliptic);
    assert!(
        a.multipliers.trivial_distance <= 1e-10,
        "{:?}",
        a.multipliers
    );
    // a second section (L_b = its value at 0.3 T) and phase (start there)
    let lb = Section {
        plane: Plane::coordinate(4, mid[4]).unwrap(),
        direction: Direction::Both,
    };
    let guess = OrbitGuess {
        state: mid,
        period: Some(a.period),
        invariants: Some(a.targets),
    };
    let b = find_orbit(&body, &guess, &lb, &OrbitOptions::default()).unwrap();
    check_reintegration(&body, &b);
    assert!(
        (b.period - a.period).abs() <= 1e-10 * a.period,
        "{} vs {}",
        b.period,
        a.period
    );
    let (sa, sb) = (a.multipliers.pair_sum, b.multipliers.pair_sum);
    assert!((sa - sb).abs() <= 1e-9, "ℓ + 1/ℓ: {sa} vs {sb}");
    // a third: a plane with a general normal through a point at 0.7 T
    let p3 = flow(&body, &a.x0, 0.7 * a.period, 1e-13);
    let normal = [0.3, -0.2, 0.5, 1.0, 0.4, -0.6];
    let c = find_orbit(
        &body,
        &OrbitGuess { state: p3, ..guess },
        &Section {
            plane: Plane {
                normal,
                offset: (0..6).map(|n| normal[n] * p3[n]).sum(),
            },
            direction: Direction::Both,
        },
        &OrbitOptions::default(),
    )
    .unwrap();
    assert!((c.multipliers.pair_sum - sa).abs() <= 1e-9);
    assert!((c.multipliers.trace6 - a.multipliers.trace6).abs() <= 1e-9);
}

#[test]
fn a_spurious_root_of_the_unfolded_system_is_an_error_not_an_orbit() {
    // 1e-5 off the strongly unstable F_cb at 5.6 with no period guess: the first
    // return comes 25% early and Newton lands on a root with β ≠ 0
    let body = Body::paper();
    let mode = Mode::parse("F_cb", &body).unwrap();
    let orbit = PlanarOrbit::new(&body, mode, 5.6, 1.0).unwrap();
    let mut state = orbit.state_at(0.05 * orbit.period);
    for (n, v) in state.iter_mut().enumerate() {
        *v += 1e-5 * (n as f64 - 2.5);
    }
    let guess = OrbitGuess {
        state,
        period: None,
        invariants: Some(body.invariants(&orbit.initial_state())),
    };
    match find_orbit(
        &body,
        &guess,
        &planar_section(&orbit),
        &OrbitOptions::default(),
    ) {
        Err(OrbitError::NoConvergence { residual, .. }) => assert!(residual > 1e-10),
        Ok(o) => {
            // if it converges it must be a genuine orbit
            check_reintegration(&body, &o);
        }
        Err(e) => panic!("{e}"),
    }
}

/// Issue 15's question, first case: from the caption initial condition "(a) dark grey"
/// of the paper's Zone 2 figure (zone2fol, r = 2.3), Newton lands on a periodic orbit
/// through `P ∥ e_a` with `L` oblique in the `L_b–L_c` plane — not a planar mode (those
/// have `L ∥` one axis) — elliptic, period 1.2075983283. Checked independently by the
/// orbit traversed twice (two returns): its pair sum is `s² − 2` of the single one's `s`.
#[test]
fn zone_two_caption_guess_finds_an_elliptic_non_planar_orbit() {
    let body = Body::paper();
    let section = Section {
        plane: Plane::coordinate(1, 0.0).unwrap(),
        direction: Direction::Rising,
    };
    let guess = OrbitGuess::state([-5.8736, 0.0, 0.0, 0.0, -1.9872, 2.7]);
    let once = find_orbit(&body, &guess, &section, &OrbitOptions::default()).unwrap();
    check_reintegration(&body, &once);
    assert!((once.period - 1.2075983283).abs() < 1e-8, "{}", once.period);
    assert_eq!(once.multipliers.stability, OrbitStability::Elliptic);
    let x = once.x0;
    assert!(x[1].abs() < 1e-12 && x[2].abs() < 1e-12, "P ∥ e_a: {x:?}");
    assert!(x[4].abs() > 1.0 && x[5].abs() > 1.0, "L oblique: {x:?}");
    let twice = find_orbit(
        &body,
        &guess,
        &section,
        &OrbitOptions {
            returns: 2,
            ..OrbitOptions::default()
        },
    )
    .unwrap();
    assert!((twice.period - 2.0 * once.period).abs() < 1e-10 * twice.period);
    let s = once.multipliers.pair_sum;
    assert!((twice.multipliers.pair_sum - (s * s - 2.0)).abs() < 1e-9);
}

/// The search for the first return is relative to the body's time scale: the orbit of
/// `nonplanar_orbit` on the body with its semi-axes × 4 and `L × 4` (size scaling,
/// DESIGN.md §9: `E → E/64`, times × 4⁴ = 256, period ≈ 1943) is found as on the paper's
/// body, its period × 256 to 1e-9 (a multiple of the tolerance 1e-12: the error control
/// is not covariant under scaling). Fails with an absolute search time of 1e3.
#[test]
fn metamorphic_search_time_scales_with_the_body() {
    let body = Body::paper();
    let section = Section {
        plane: Plane::coordinate(0, 0.0).unwrap(),
        direction: Direction::Rising,
    };
    let a = nonplanar_orbit(&body, &section);
    let k = 4.0;
    let big = Body::ellipsoid(kirchhoff_dynamics::Ellipsoid {
        a: k,
        b: 0.8 * k,
        c: 0.6 * k,
        ..kirchhoff_dynamics::Ellipsoid::PAPER
    })
    .unwrap();
    let scale =
        |x: &State| -> State { std::array::from_fn(|n| if n < 3 { x[n] } else { k * x[n] }) };
    let guess = OrbitGuess {
        state: scale(&a.x0),
        period: None,
        invariants: Some(Invariants {
            energy: a.targets.energy / k.powi(3),
            p_dot_p: a.targets.p_dot_p,
            l_dot_p: k * a.targets.l_dot_p,
        }),
    };
    let b = find_orbit(&big, &guess, &section, &OrbitOptions::default()).unwrap();
    let t = k.powi(4);
    assert!(
        (b.period - t * a.period).abs() <= 1e-9 * t * a.period,
        "{} vs {}",
        b.period,
        t * a.period
    );
    // the horizon of a search that finds nothing scales too
    let never = Section {
        plane: Plane::coordinate(0, 1e3).unwrap(),
        direction: Direction::Rising,
    };
    let horizon =
        |body: &Body, x: &State| match first_return(body, x, &never, &OrbitOptions::default()) {
            Err(OrbitError::NoReturn { t_end, .. }) => t_end,
            other => panic!("{other:?}"),
        };
    let (h0, h1) = (horizon(&body, &a.x0), horizon(&big, &scale(&a.x0)));
    assert!((h1 - t * h0).abs() <= 1e-12 * t * h0, "{h1} vs {}", t * h0);
}
