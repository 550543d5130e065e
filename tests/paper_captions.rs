//! The paper's body and figure captions against the engine: body tensors against mpmath
//! (tests/data/body.json), every caption initial condition's invariants against the printed
//! values (crates/sweep/src/paper/captions.json, made by tests/data/make_reference.py), conservation of
//! the invariants over long runs, integrated planar orbits against the closed-form
//! elliptic-function solutions, and the zone of every §4–5 caption example against the
//! stability of the planar modes at its ratio.

mod common;

use common::assert_close;
use kirchhoff_dynamics::ode::{Control, Dop853, OdeOptions, Step, integrate_sampled};
use kirchhoff_dynamics::planar::{Family, Mode, PlanarOrbit};
use kirchhoff_dynamics::{Body, State};
use kirchhoff_floquet::{FloquetOptions, evaluate};
use serde_json::Value;
use std::time::Instant;

fn body_ref() -> Value {
    serde_json::from_str(include_str!("data/body.json")).unwrap()
}

fn captions() -> Value {
    serde_json::from_str(kirchhoff_sweep::paper::CAPTIONS_JSON).unwrap()
}

/// The initial-condition entries of captions.json (skips the `planar_modulus` entries).
fn initial_conditions(data: &Value) -> Vec<&Value> {
    data["entries"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["kind"] == "initial_condition")
        .collect()
}

fn vec3(v: &Value) -> [f64; 3] {
    let a = v.as_array().unwrap();
    assert_eq!(a.len(), 3);
    [0, 1, 2].map(|n| a[n].as_f64().unwrap())
}

fn state(e: &Value) -> State {
    let (p, l) = (vec3(&e["p"]), vec3(&e["l"]));
    [p[0], p[1], p[2], l[0], l[1], l[2]]
}

fn name(e: &Value) -> String {
    format!(
        "{} {}",
        e["figure"].as_str().unwrap(),
        e["label"].as_str().unwrap()
    )
}

fn solver(rtol: f64) -> Dop853 {
    Dop853::new(OdeOptions {
        rtol,
        atol: rtol,
        ..OdeOptions::default()
    })
    .unwrap()
}

/// Number of decimals of a printed number (`"2.8710"` → 4, `"15"` → 0).
fn decimals(printed: &str) -> i32 {
    printed.split_once('.').map_or(0, |(_, f)| f.len() as i32)
}

/// `value` rounded half up (away from zero on ties, as Python's `ROUND_HALF_UP` in
/// make_reference.py) to `d` decimals, in units of the last decimal. Panics when `value`
/// lies within 1e-6 of a unit of a tie, where binary64 could not decide honestly.
fn round_half_up(value: f64, d: i32) -> i64 {
    let scaled = value.abs() * 10f64.powi(d);
    let frac = scaled - scaled.floor();
    assert!(
        (frac - 0.5).abs() > 1e-6,
        "{value} is too close to a rounding tie at {d} decimals"
    );
    (value.signum() * (scaled + 0.5).floor()) as i64
}

/// Whether `value` rounds (half up) to the printed string at its number of decimals.
fn rounds_to(value: f64, printed: &str) -> bool {
    let d = decimals(printed);
    let p: f64 = printed.parse().unwrap();
    round_half_up(value, d) == (p * 10f64.powi(d)).round() as i64
}

#[test]
fn paper_body_matches_mpmath() {
    // Reference: tests/data/body.json, mpmath at 30 digits (Carlson R_D, checked against
    // quadrature of Lamb's integrals). Observed with this build: largest relative error
    // 4.5e-16 (two ulps), printed by the test.
    let b = Body::paper();
    let r = body_ref();
    let mut worst = 0.0f64;
    let mut check = |actual: f64, expected: f64| {
        worst = worst.max((actual - expected).abs() / expected.abs());
        assert_close(actual, expected, 1e-14, 0.0);
    };
    let (m, i) = (b.m_diag(), b.i_diag());
    let (mr, ir) = (vec3(&r["M"]), vec3(&r["I"]));
    for n in 0..3 {
        check(m[n], mr[n]);
        check(i[n], ir[n]);
    }
    let ms = b.solid_mass().unwrap();
    check(ms, r["M_s"].as_f64().unwrap());
    let abg = b.lamb_abg().unwrap();
    for (n, key) in ["alpha", "beta", "gamma"].iter().enumerate() {
        check(abg[n], r[key].as_f64().unwrap());
    }
    eprintln!("body vs mpmath: largest relative error {worst:.2e}");
    // α + β + γ = 2 (Lamb, Art. 114)
    assert_close(abg.iter().sum::<f64>(), 2.0, 1e-14, 0.0);
    // The tensors are diagonal with S = 0 (the planar modes and the fast path need it).
    assert!(b.is_diagonal());
    // The paper's printed four-decimal values (§2.1; also in DESIGN.md §1).
    let printed = &r["paper_printed"];
    for n in 0..3 {
        let pm = printed["M"][n].as_str().unwrap();
        let pi = printed["I"][n].as_str().unwrap();
        assert_eq!(format!("{:.4}", m[n]), pm);
        assert_eq!(format!("{:.4}", i[n]), pi);
        assert!(rounds_to(m[n], pm) && rounds_to(i[n], pi));
    }
    assert_eq!(format!("{ms:.4}"), printed["M_s"].as_str().unwrap());
    assert_eq!(
        [m[0], m[1], m[2], i[0], i[1], i[2], ms].map(|v| format!("{v:.4}")),
        [
            "2.6455", "2.9464", "3.6059", "0.4275", "0.6383", "0.6769", "2.0106"
        ]
    );
}

#[test]
fn paper_caption_invariants() {
    let b = Body::paper();
    let data = captions();
    let ics = initial_conditions(&data);
    assert_eq!(ics.len(), 47);
    let (mut consistent, mut inconsistent) = (0, 0);
    for e in &ics {
        let inv = b.invariants(&state(e));
        let c = &e["computed"];
        // Our invariants equal mpmath's (30 digits) from the same IC.
        let ratio = inv.p_dot_p / inv.energy;
        for (ours, key) in [
            (inv.p_dot_p, "p_dot_p"),
            (inv.energy, "energy"),
            (ratio, "ratio_pp_over_e"),
            (ratio / b.solid_mass().unwrap(), "ratio_pp_over_e_ms"),
        ] {
            assert_close(ours, c[key].as_f64().unwrap(), 1e-12, 0.0);
        }
        // L·P to 1e-12 relative too, except where it cancels: the IC's components are
        // binary64 roundings of the printed decimals, so L·P is only defined to
        // ~ε·Σ|P_n L_n| (zone5fol light brown: L·P = 1.7e-4 from terms of size 14).
        let x = state(e);
        let lp_scale: f64 = (0..3).map(|n| (x[n] * x[3 + n]).abs()).sum();
        assert_close(
            inv.l_dot_p,
            c["l_dot_p"].as_f64().unwrap(),
            1e-12,
            4.0 * f64::EPSILON * lp_scale,
        );
        // Each printed quantity: consistent ones round to the printed value at the
        // printed precision; the data file's inconsistent ones really do not (so that
        // captions.json stays honest). The printed ratio is read as P·P/E (DESIGN.md §1).
        let flags = e["consistent"].as_object().unwrap();
        assert!(!flags.is_empty(), "{}", name(e));
        for (key, flag) in flags {
            let ours = match key.as_str() {
                "p_dot_p" => inv.p_dot_p,
                "l_dot_p" => inv.l_dot_p,
                "energy" => inv.energy,
                "ratio" => ratio,
                other => panic!("unexpected printed quantity {other}"),
            };
            let printed = e["printed_text"][key].as_str().unwrap();
            let ok = rounds_to(ours, printed);
            assert_eq!(
                ok,
                flag.as_bool().unwrap(),
                "{} {key}: computed {ours}, printed {printed}",
                name(e)
            );
            if ok {
                consistent += 1;
            } else {
                inconsistent += 1;
                assert!(
                    e["mismatch_diagnosis"][key].is_string(),
                    "{} {key}: an inconsistent value needs a diagnosis",
                    name(e)
                );
            }
        }
    }
    eprintln!("printed caption quantities: {consistent} consistent, {inconsistent} not");
    // The summary's counts are those of the entries.
    let all_ok = ics
        .iter()
        .filter(|e| {
            e["consistent"]
                .as_object()
                .unwrap()
                .values()
                .all(|v| v == true)
        })
        .count();
    assert_eq!(
        all_ok as u64,
        data["summary"]["all_consistent"].as_u64().unwrap()
    );

    // Figure planarsolutions prints moduli k for two planar orbits at E = 90: both are
    // inconsistent with P² = 15, 16 (the orbits are slow tumbles with k ≈ 0.09); our
    // closed-form orbit agrees with mpmath's k, and the printed k is far from it.
    for e in data["entries"].as_array().unwrap() {
        if e["kind"] != "planar_modulus" {
            continue;
        }
        let (p2, energy) = (
            e["p_squared"].as_f64().unwrap(),
            e["energy"].as_f64().unwrap(),
        );
        // P² = 15, 16 at E = 90 is below 2M_a: it is the tumbling T_b orbit either way.
        let tb = Mode::new(1, Family::Tumble);
        let orbit = PlanarOrbit::new(&b, tb, p2 / energy, energy).unwrap();
        assert_close(orbit.k(), e["computed"]["k"].as_f64().unwrap(), 1e-13, 0.0);
        assert_close(orbit.m, e["computed"]["m"].as_f64().unwrap(), 1e-13, 0.0);
        let printed = e["printed_text"]["k"].as_str().unwrap();
        assert_eq!(e["consistent"]["k"], false);
        assert!(!rounds_to(orbit.k(), printed));
        // The E that would give the printed k (recorded as a hint) does give it.
        let e_k = e["computed"]["energy_for_printed_k"].as_f64().unwrap();
        let k_printed: f64 = printed.parse().unwrap();
        let mode = if k_printed < 1.0 {
            tb
        } else {
            Mode::new(1, Family::Flutter)
        };
        let orbit = PlanarOrbit::new(&b, mode, p2 / e_k, e_k).unwrap();
        assert_close(orbit.k(), k_printed, 1e-9, 0.0);
    }
}

#[test]
fn invariant_caption_orbits_conserve() {
    // Over t = 0…1000 at rtol = atol = 1e-12 from every caption IC, the relative drift of
    // E and P·P (relative to their values at t = 0) and of L·P (relative to
    // max(|L·P|, |P||L|) at t = 0, since L·P vanishes or nearly so for most captions)
    // stays below 1e-9, checked after every accepted step. Observed: worst 4.9e-10 for
    // P·P and 4.4e-10 for E (zone7fol dark grey, |P| = 21, 77 402 steps), 9.6e-11 for L·P;
    // 1.87e6 steps in all, about 0.5 s.
    let b = Body::paper();
    let data = captions();
    let sol = solver(1e-12);
    let sys = |_t: f64, y: &State, dy: &mut State| *dy = b.rhs(y);
    let start = Instant::now();
    let mut worst = [
        (0.0f64, String::new()),
        (0.0, String::new()),
        (0.0, String::new()),
    ];
    let mut total_steps = 0u64;
    let mut max_steps = (0u64, String::new());
    for e in initial_conditions(&data) {
        let x0 = state(e);
        let inv0 = b.invariants(&x0);
        let pn = x0[..3].iter().map(|v| v * v).sum::<f64>().sqrt();
        let ln = x0[3..].iter().map(|v| v * v).sum::<f64>().sqrt();
        let mut drift = [0.0f64; 3];
        let mut obs = |step: &Step<'_, 6>| {
            let d = inv0.drift(&b.invariants(step.y()), pn * ln);
            for n in 0..3 {
                drift[n] = drift[n].max(d[n]);
            }
            Control::Continue
        };
        let out = sol.integrate_with(&sys, 0.0, x0, 1000.0, &mut obs).unwrap();
        assert_eq!(out.t, 1000.0);
        let label = name(e);
        for n in 0..3 {
            assert!(
                drift[n] < 1e-9,
                "{label}: drift of invariant {n} = {:e}",
                drift[n]
            );
            if drift[n] > worst[n].0 {
                worst[n] = (drift[n], label.clone());
            }
        }
        total_steps += out.stats.accepted;
        if out.stats.accepted > max_steps.0 {
            max_steps = (out.stats.accepted, label);
        }
    }
    for (n, inv) in ["E", "P·P", "L·P"].iter().enumerate() {
        eprintln!("worst drift of {inv}: {:.2e} ({})", worst[n].0, worst[n].1);
    }
    eprintln!(
        "{total_steps} accepted steps over 47 ICs, at most {} ({}); {:.2} s",
        max_steps.0,
        max_steps.1,
        start.elapsed().as_secs_f64()
    );
}

/// Integrated orbit vs closed form; distances relative to `scale = max(|P|, |L_j|)`.
struct PlanarComparison {
    /// `max |x(t) − x_an(t)|∞ / scale` over the samples.
    raw: f64,
    /// The same after aligning the phase: `max min_δ |x(t) − x_an(t + δ)|∞ / scale`.
    aligned: f64,
    /// The largest phase shift `|δ|` (time units).
    phase: f64,
    /// Largest relative error of `r = P·P/E` along the integrated orbit, at least 4ε
    /// (the initial state is rounded, and `r` is evaluated in floating point).
    eps_r: f64,
    /// Largest relative error of `E`.
    eps_e: f64,
    /// `max |ẋ|∞ / scale` along the orbit.
    speed: f64,
    /// Accepted steps.
    steps: u64,
}

/// The time shift `δ` minimizing `|x − x_an(t + δ)|` (Gauss–Newton, `d x_an/dt` from the
/// equations), starting from `guess`.
fn align_phase(b: &Body, orbit: &PlanarOrbit, x: &State, t: f64, guess: f64) -> f64 {
    let mut d = guess;
    for _ in 0..50 {
        let xa = orbit.state_at(t + d);
        let f = b.rhs(&xa);
        let num: f64 = (0..6).map(|n| (x[n] - xa[n]) * f[n]).sum();
        let den: f64 = f.iter().map(|v| v * v).sum();
        let step = num / den;
        d += step;
        if step.abs() <= 1e-15 * orbit.period {
            break;
        }
    }
    d
}

/// Integrates the full 6D equations from the orbit's initial state over `periods` periods
/// and compares with the closed form at `n + 1` equally spaced times.
fn compare_planar(
    b: &Body,
    orbit: &PlanarOrbit,
    rtol: f64,
    periods: f64,
    n: usize,
) -> PlanarComparison {
    let times: Vec<f64> = (0..=n)
        .map(|q| periods * orbit.period * q as f64 / n as f64)
        .collect();
    let sys = |_t: f64, y: &State, dy: &mut State| *dy = b.rhs(y);
    let x0 = orbit.initial_state();
    let (xs, stats) = integrate_sampled(&solver(rtol), &sys, 0.0, x0, &times).unwrap();
    let scale = orbit.p.max(orbit.inertia_j * orbit.eta);
    let dist = |a: &State, c: &State| (0..6).map(|q| (a[q] - c[q]).abs()).fold(0.0, f64::max);
    let mut c = PlanarComparison {
        raw: 0.0,
        aligned: 0.0,
        phase: 0.0,
        eps_r: 4.0 * f64::EPSILON,
        eps_e: 0.0,
        speed: 0.0,
        steps: stats.accepted,
    };
    let mut guess = 0.0;
    let ax = orbit.axes;
    for (t, x) in times.iter().zip(&xs) {
        let xa = orbit.state_at(*t);
        c.raw = c.raw.max(dist(x, &xa) / scale);
        let d = align_phase(b, orbit, x, *t, guess);
        guess = d;
        c.aligned = c.aligned.max(dist(x, &orbit.state_at(t + d)) / scale);
        c.phase = c.phase.max(d.abs());
        let inv = b.invariants(x);
        c.eps_r = c
            .eps_r
            .max((inv.p_dot_p / inv.energy - orbit.ratio).abs() / orbit.ratio);
        c.eps_e = c
            .eps_e
            .max((inv.energy - orbit.energy).abs() / orbit.energy);
        let speed = b.rhs(&xa).iter().fold(0.0f64, |m, v| m.max(v.abs()));
        c.speed = c.speed.max(speed / scale);
        // The out-of-plane components stay exactly zero (the plane is invariant).
        assert_eq!((x[ax.j], x[3 + ax.i], x[3 + ax.k]), (0.0, 0.0, 0.0));
    }
    c
}

/// `|d ln τ / d ln r|` of the closed-form period, by central differences that stay on the
/// orbit's side of the separatrix.
fn period_sensitivity(b: &Body, orbit: &PlanarOrbit) -> f64 {
    let r = orbit.ratio;
    let h = 1e-3 * (r - orbit.mode.transition(b)).abs() / r;
    let tau = |x: f64| {
        PlanarOrbit::new(b, orbit.mode, x, orbit.energy)
            .unwrap()
            .period
    };
    (tau(r * (1.0 + h)) - tau(r * (1.0 - h))).abs() / (2.0 * h * orbit.period)
}

#[test]
fn analytic_planar_orbits_match_elliptic_functions() {
    // The full 6D equations integrated at rtol = atol = 1e-12 from the closed-form initial
    // state, against the closed form (paper eq. solb; planar.rs) at 201 times over 10
    // periods, for all six modes at 10 %, 50 %, 90 % of their range and near the
    // separatrix r_sep = 2M_i at |r − r_sep|/r_sep = 1e-6 and 1e-9 (tumbling below it,
    // flutter above: both sides of the three separatrices).
    //
    // What limits the agreement, and what is asserted. ε_r, ε_E are the largest relative
    // errors of the integrated orbit's r = P·P/E and E (ε_r ≥ 4ε: the initial state is
    // rounded); S = |d ln τ/d ln r|, ≈ 1/(δ ln(16/|1−m|)) at relative distance δ from the
    // separatrix (≈ 0.05–17 inside the ranges, 7e4 at δ = 1e-6, 5e7 at δ = 1e-9).
    // 1. Shape: after aligning the phase, the distance to the closed-form orbit is
    //    ≤ 20·(rtol + ε_r/√|1−m|). Near the saddle the level curves of E on the P·P
    //    cylinder crowd together: a change ε of r moves the curve by ~ε/√|1−m| there.
    //    (Observed: ≤ 0.4 of this bound; ≤ 7.1e-11 absolute.)
    // 2. Phase: |δ| ≤ 20·t_end·(rtol + S·ε_r + ε_E/2). Since τ = 4K(m(r))/η(r, E) with
    //    η ∝ √E, an orbit whose r and E are off by ε_r, ε_E has its period off by
    //    S·ε_r + ε_E/2; the integrator's own phase error grows like rtol·t. Near the
    //    separatrix S·ε_r dominates: at δ = 1e-9 the rounding of the initial state alone
    //    (ε_r ≈ 1e-15) shifts the phase by ~1e-7 of a period in 10 periods, a property of
    //    the problem that no integrator beats. (Observed: ≤ 0.04 of this bound.)
    // 3. Raw, without alignment: ≤ shape bound + max|ẋ|·phase bound (to first order), and
    //    for the orbits inside the ranges directly ≤ 100·rtol (10 periods of phase error
    //    of ~rtol each). (Observed: 3e-5 at δ = 1e-9, ≤ 5.4e-11 inside the ranges.)
    let b = Body::paper();
    let rtol = 1e-12;
    let mut worst = [0.0f64; 3];
    let mut worst_interior = 0.0f64;
    for mode in Mode::ALL {
        let (lo, hi) = mode.existence(&b);
        let sep = mode.transition(&b);
        let side = if mode.family == Family::Tumble {
            -1.0
        } else {
            1.0
        };
        let mut ratios: Vec<(f64, bool)> = [0.1, 0.5, 0.9]
            .iter()
            .map(|f| (lo + f * (hi - lo), true))
            .collect();
        for d in [1e-6, 1e-9] {
            ratios.push((sep * (1.0 + side * d), false));
        }
        for (r, interior) in ratios {
            let orbit = PlanarOrbit::new(&b, mode, r, 1.0).unwrap();
            let c = compare_planar(&b, &orbit, rtol, 10.0, 200);
            let s = period_sensitivity(&b, &orbit);
            let t_end = 10.0 * orbit.period;
            let shape_tol = 20.0 * (rtol + c.eps_r / orbit.m1.abs().sqrt());
            let phase_tol = 20.0 * t_end * (rtol + s * c.eps_r + 0.5 * c.eps_e);
            let raw_tol = shape_tol + c.speed * phase_tol;
            let label = format!("{} at r = {r:.12} (1−m = {:.2e})", mode.name(&b), orbit.m1);
            eprintln!(
                "{label:42} S {s:7.1e} eps_r {:7.1e} eps_E {:7.1e} | raw {:7.1e} aligned {:7.1e} \
                 phase/tau {:7.1e} | of bound: shape {:5.3} phase {:5.3} raw {:5.3} | {} steps",
                c.eps_r,
                c.eps_e,
                c.raw,
                c.aligned,
                c.phase / orbit.period,
                c.aligned / shape_tol,
                c.phase / phase_tol,
                c.raw / raw_tol,
                c.steps
            );
            assert!(c.aligned <= shape_tol, "{label}: shape {:e}", c.aligned);
            assert!(c.phase <= phase_tol, "{label}: phase {:e}", c.phase);
            assert!(c.raw <= raw_tol, "{label}: raw {:e}", c.raw);
            if interior {
                assert!(c.raw <= 100.0 * rtol, "{label}: raw {:e}", c.raw);
                worst_interior = worst_interior.max(c.raw);
            }
            for (w, v) in worst
                .iter_mut()
                .zip([c.raw, c.aligned, c.phase / orbit.period])
            {
                *w = w.max(v);
            }
        }
    }
    eprintln!(
        "worst: raw {:.2e} ({worst_interior:.2e} inside the ranges), aligned {:.2e}, \
         phase/period {:.2e}",
        worst[0], worst[1], worst[2]
    );
}

/// What a zone of the paper's stability diagram says about a planar mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Char {
    /// The mode does not exist in the zone.
    Absent,
    /// It exists and is (marginally) stable.
    Stable,
    /// It exists and is unstable.
    Unstable,
}

/// The eleven zones of Figure `bifurcation` (paper §3.3), their characters as the paper
/// states them, for the modes in the order `T_a, T_b, T_c, F_bc, F_cb, F_ac` (that of
/// `Mode::ALL`). Existence follows the figure's caption ("red dashed lines indicate
/// transitions between tumble and flutter", "F_bc and F_cb appear at the same ratio",
/// "the appearance of F_ac coincides with the disappearance of F_cb") and the ranges of
/// DESIGN.md §2: zones 1–7 lie below r = 2M_a (tumbling only), zones 8–9 between 2M_a and
/// 2M_b (T_a, F_bc, F_cb), zones 10–11 above 2M_b (F_bc, F_ac). Stability, quoted from the
/// text (line numbers of kirchhoff-dynamics.tex, §4.2 = "Unstable planar modes",
/// §5 = "Collections of trajectories with vanishing angular invariant"):
const ZONES: [(u32, [Char; 6], &str); 11] = {
    use Char::{Absent as A, Stable as S, Unstable as U};
    [
        (
            1,
            [S, U, S, A, A, A],
            "§4.2 l.394, §5 l.532: only T_b unstable",
        ),
        (
            2,
            [S, U, U, A, A, A],
            "§4.2 l.425, §5 l.535: both T_b and T_c unstable",
        ),
        (
            3,
            [S, S, U, A, A, A],
            "§4.2 l.389, §5 l.582: only T_c unstable",
        ),
        (
            4,
            [S, S, S, A, A, A],
            "§5 l.583: all three tumbling modes stable",
        ),
        (5, [S, S, U, A, A, A], "§5 l.584: only T_c unstable"),
        (6, [U, S, U, A, A, A], "§5 l.586: both T_a and T_c unstable"),
        (
            7,
            [U, U, U, A, A, A],
            "§4.2 l.437, §5 l.604: all three tumbling modes unstable",
        ),
        (
            8,
            [U, A, A, U, U, A],
            "§5 l.630: T_a, F_bc and F_cb unstable",
        ),
        (
            9,
            [S, A, A, U, U, A],
            "§5 l.648: T_a stable, F_bc and F_cb unstable",
        ),
        (
            10,
            [A, A, A, U, A, S],
            "§4.2 l.480, §5 l.650: F_ac stable, F_bc unstable, F_cb gone",
        ),
        (11, [A, A, A, S, A, S], "§5 l.653: F_ac and F_bc stable"),
    ]
};

/// The character of every mode at `r = P·P/E` (Floquet at rtol 1e-10; at E = 1, since
/// stability depends on r only, DESIGN.md §1), with the smallest distance of a `Tr C`
/// to the stability limits −1 and 3 relative to `max(1, |Tr C|)`.
fn character(b: &Body, r: f64) -> ([Char; 6], f64) {
    let mut out = [Char::Absent; 6];
    let mut margin = f64::INFINITY;
    for (n, mode) in Mode::ALL.iter().enumerate() {
        let (lo, hi) = mode.existence(b);
        if !(r > lo && r < hi) {
            continue;
        }
        let res = evaluate(b, *mode, r, 1.0, &FloquetOptions::with_rtol(1e-10)).unwrap();
        out[n] = if res.stability.is_unstable() {
            Char::Unstable
        } else {
            Char::Stable
        };
        let m = (res.trace - 3.0).abs().min((res.trace + 1.0).abs()) / res.trace.abs().max(1.0);
        margin = margin.min(m);
    }
    (out, margin)
}

fn zones_with(ch: &[Char; 6]) -> Vec<u32> {
    ZONES
        .iter()
        .filter(|(_, c, _)| c == ch)
        .map(|(z, _, _)| *z)
        .collect()
}

#[test]
fn paper_zone_membership_of_captions() {
    // For every caption example of §4–5 with a zone (45 ICs), the character of the six
    // planar modes at the IC's own ratio r = P·P/E (not the printed ratio, which differs
    // for several captions: captions.json) equals the character of the zone it names.
    //
    // Three do not, each an IC whose printed E (and hence the printed ratio, which is the
    // printed P·P over the printed E) is inconsistent with the printed components beyond
    // rounding (captions.json: "not explained by rounding"); at the printed ratio each
    // matches its zone, so the zone is the paper's intent and the components are misprinted:
    // - zone2fol (a) silver-blue: r = 3.0513 (printed 2.3): only T_c unstable (zones 3/5);
    // - zone2fol (c) black: r = 5.1000 (printed 2.34): all tumbling unstable (zone 7); this
    //   IC is the one of Figure doublebhomo, whose caption says Zone 7, r = 5.1;
    // - zone5fol dark grey: r = 5.7340 (printed 4.8): T_a stable, F_bc and F_cb unstable
    //   (zone 9).
    // The other ratio mismatches (tcflipreg 2.6761 vs 2.6667, tcflipchao 3.8294 vs 3.9231,
    // tbhomo, tapmtb, zone8fol silver-blue 5.4193 vs 5.31) stay inside their zones.
    let b = Body::paper();
    let data = captions();
    let names: Vec<String> = Mode::ALL.iter().map(|m| m.name(&b)).collect();
    assert_eq!(names, ["T_a", "T_b", "T_c", "F_bc", "F_cb", "F_ac"]);
    let start = Instant::now();
    let mut checked = 0;
    let mut mismatches: Vec<(String, Vec<u32>)> = vec![];
    let mut min_margin = (f64::INFINITY, String::new());
    for e in initial_conditions(&data) {
        let Some(zone) = e["zone"].as_u64() else {
            continue;
        };
        checked += 1;
        let zone = zone as u32;
        let expected = ZONES.iter().find(|z| z.0 == zone).unwrap();
        let inv = b.invariants(&state(e));
        let r = inv.p_dot_p / inv.energy;
        let (ch, margin) = character(&b, r);
        // No classification sits on a knife edge: every Tr C is well away from −1 and 3.
        assert!(
            margin > 1e-6,
            "{}: Tr C within {margin:e} of a limit",
            name(e)
        );
        if margin < min_margin.0 {
            min_margin = (margin, name(e));
        }
        if ch == expected.1 {
            continue;
        }
        let unstable: Vec<&str> = (0..6)
            .filter(|&n| ch[n] == Char::Unstable)
            .map(|n| names[n].as_str())
            .collect();
        let printed = e["ratio"].as_f64().unwrap();
        let (ch_printed, _) = character(&b, printed);
        eprintln!(
            "{}: names zone {zone} ({}); at the IC's r = {r:.6} unstable {unstable:?} = \
             zone {:?}; at the printed r = {printed}: zone {:?}",
            name(e),
            expected.2,
            zones_with(&ch),
            zones_with(&ch_printed)
        );
        // At the printed ratio the caption is in its zone.
        assert_eq!(ch_printed, expected.1, "{}", name(e));
        mismatches.push((name(e), zones_with(&ch)));
    }
    assert_eq!(checked, 45);
    assert_eq!(
        mismatches,
        [
            ("zone2fol (a) silver-blue".to_string(), vec![3, 5]),
            ("zone2fol (c) black".to_string(), vec![7]),
            ("zone5fol dark grey".to_string(), vec![9]),
        ]
    );
    eprintln!(
        "{checked} caption examples, {} in their zone at the IC's ratio; smallest distance \
         of a Tr C to −1 or 3: {:.2e} ({}); {:.2} s",
        checked - mismatches.len(),
        min_margin.0,
        min_margin.1,
        start.elapsed().as_secs_f64()
    );
}
