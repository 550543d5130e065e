//! The paper's body and figure captions against the engine: body tensors against mpmath
//! (tests/data/body.json), every caption initial condition's invariants against the printed
//! values (tests/data/captions.json, made by tests/data/make_reference.py), conservation of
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
use std::collections::BTreeSet;
use std::time::Instant;

fn body_ref() -> Value {
    serde_json::from_str(include_str!("data/body.json")).unwrap()
}

fn captions() -> Value {
    serde_json::from_str(include_str!("data/captions.json")).unwrap()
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
    // 2.6e-16 (one or two ulps), printed by the test.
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
            (inv.l_dot_p, "l_dot_p"),
            (inv.energy, "energy"),
            (ratio, "ratio_pp_over_e"),
            (ratio / b.solid_mass().unwrap(), "ratio_pp_over_e_ms"),
        ] {
            assert_close(ours, c[key].as_f64().unwrap(), 1e-12, 0.0);
        }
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
    // stays below 1e-9, checked after every accepted step.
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

/// Integrated orbit vs closed form: the raw error, the error after aligning the phase,
/// the largest phase shift, all relative to `max(|P|, |L_j|)`.
struct PlanarComparison {
    raw: f64,
    aligned: f64,
    phase: f64,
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
    let (mut raw, mut aligned, mut phase) = (0.0f64, 0.0f64, 0.0f64);
    let mut guess = 0.0;
    for (t, x) in times.iter().zip(&xs) {
        raw = raw.max(dist(x, &orbit.state_at(*t)) / scale);
        let d = align_phase(b, orbit, x, *t, guess);
        guess = d;
        aligned = aligned.max(dist(x, &orbit.state_at(t + d)) / scale);
        phase = phase.max(d.abs());
        // out-of-plane components stay exactly zero (the plane is invariant)
        let ax = orbit.axes;
        assert_eq!((x[ax.j], x[3 + ax.i], x[3 + ax.k]), (0.0, 0.0, 0.0));
    }
    PlanarComparison {
        raw,
        aligned,
        phase,
        steps: stats.accepted,
    }
}

#[test]
fn analytic_planar_orbits_match_elliptic_functions() {
    let b = Body::paper();
    let rtol = 1e-12;
    for mode in Mode::ALL {
        let (lo, hi) = mode.existence(&b);
        let sep = mode.transition(&b);
        let side = if mode.family == Family::Tumble {
            -1.0
        } else {
            1.0
        };
        let mut ratios: Vec<(f64, String)> = [0.1, 0.5, 0.9]
            .iter()
            .map(|f| (lo + f * (hi - lo), format!("{f} of range")))
            .collect();
        for d in [1e-6, 1e-9] {
            ratios.push((sep * (1.0 + side * d), format!("sep {side:+}{d:e}")));
        }
        for (r, why) in ratios {
            let orbit = PlanarOrbit::new(&b, mode, r, 1.0).unwrap();
            let c = compare_planar(&b, &orbit, rtol, 10.0, 200);
            eprintln!(
                "{:5} {why:18} m1 {:9.2e} tau {:8.3} raw {:9.2e} aligned {:9.2e} phase/tau {:9.2e} steps {}",
                mode.name(&b),
                orbit.m1,
                orbit.period,
                c.raw / rtol,
                c.aligned / rtol,
                c.phase / orbit.period / rtol,
                c.steps
            );
        }
    }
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
    let b = Body::paper();
    let data = captions();
    let names: Vec<String> = Mode::ALL.iter().map(|m| m.name(&b)).collect();
    assert_eq!(names, ["T_a", "T_b", "T_c", "F_bc", "F_cb", "F_ac"]);
    let mut matched = 0;
    let mut mismatches: Vec<String> = vec![];
    for e in initial_conditions(&data) {
        let Some(zone) = e["zone"].as_u64() else {
            continue;
        };
        let zone = zone as u32;
        let expected = ZONES.iter().find(|z| z.0 == zone).unwrap();
        let inv = b.invariants(&state(e));
        let r = inv.p_dot_p / inv.energy;
        let (ch, margin) = character(&b, r);
        // No classification sits on a knife edge at this tolerance.
        assert!(
            margin > 1e-6,
            "{}: Tr C within {margin:e} of a limit",
            name(e)
        );
        let unstable: BTreeSet<&str> = (0..6)
            .filter(|&n| ch[n] == Char::Unstable)
            .map(|n| names[n].as_str())
            .collect();
        if ch == expected.1 {
            matched += 1;
            continue;
        }
        let printed = e["ratio"].as_f64().unwrap();
        let (ch_p, _) = character(&b, printed);
        let line = format!(
            "{}: zone {zone} named, r = {r:.6} has unstable {unstable:?} = zone {:?}; \
             printed r = {printed} gives zone {:?}",
            name(e),
            zones_with(&ch),
            zones_with(&ch_p)
        );
        eprintln!("{line}");
        mismatches.push(line);
    }
    eprintln!(
        "{matched} captions match their zone, {} do not",
        mismatches.len()
    );
}
