//! Property tests (issue 11): the integrator and the Floquet evaluation on random bodies
//! — ellipsoids with semiaxes and densities over several decades, and diagonal tensor
//! bodies — at random states and ratios. Every result is finite or an error with a
//! reason, nothing panics, and the mathematics holds to tolerances stated as multiples
//! of the requested `rtol`:
//!
//! - the integrator conserves `E`, `P·P` and `L·P` (the Kirchhoff equations' invariants);
//! - `det C = 1` (the out-of-plane system is traceless: volume preservation) and the
//!   linear first integral `δ(L·P)` is conserved by the monodromy;
//! - `Tr C` from the quarter-period integration with the two reversing symmetries agrees
//!   with `Tr C` from the whole period integrated without them (a second method), within
//!   the two results' own trace tolerances;
//! - the SIMD lanes give bitwise the results of the scalar evaluation.
//!
//! Deterministic: a fixed seed and algorithm (ChaCha), a fixed number of cases, no
//! failure persistence and no environment overrides of what is set here; a failure
//! prints the shrunk counterexample, which reruns as it is.

use kirchhoff_dynamics::body::Ellipsoid;
use kirchhoff_dynamics::ode::{Dop853, OdeOptions};
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_dynamics::{Body, State};
use kirchhoff_floquet::{BatchPoint, FloquetError, FloquetOptions, evaluate, evaluate_many};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use std::cell::Cell;

/// The runner: `cases` cases from a fixed seed.
fn runner(cases: u32, seed: u8) -> TestRunner {
    let config = Config {
        cases,
        failure_persistence: None,
        rng_algorithm: RngAlgorithm::ChaCha,
        max_shrink_iters: 256,
        ..Config::default()
    };
    TestRunner::new_with_rng(
        config,
        TestRng::from_seed(RngAlgorithm::ChaCha, &[seed; 32]),
    )
}

/// `10^x` for `x` uniform in `[lo, hi]`.
fn decades(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo..=hi).prop_map(|x: f64| 10f64.powf(x))
}

/// How a random body is given.
#[derive(Clone, Debug)]
enum BodySpec {
    /// Semiaxes over four decades, densities over six.
    Ellipsoid(Ellipsoid),
    /// Diagonal `M` and `I`, each entry over six decades.
    Tensors([f64; 3], [f64; 3]),
}

impl BodySpec {
    fn build(&self) -> Result<Body, String> {
        match self {
            BodySpec::Ellipsoid(e) => Body::ellipsoid(*e).map_err(|e| e.to_string()),
            BodySpec::Tensors(m, i) => Body::diagonal(*m, *i).map_err(|e| e.to_string()),
        }
    }
}

fn any_body() -> impl Strategy<Value = BodySpec> {
    let ellipsoid = (
        decades(-2.0, 2.0),
        decades(-2.0, 2.0),
        decades(-2.0, 2.0),
        decades(-3.0, 3.0),
        decades(-3.0, 3.0),
    )
        .prop_map(|(a, b, c, rho_s, rho_f)| {
            BodySpec::Ellipsoid(Ellipsoid {
                a,
                b,
                c,
                rho_s,
                rho_f,
            })
        });
    let d = || decades(-3.0, 3.0);
    let tensors = ((d(), d(), d()), (d(), d(), d()))
        .prop_map(|(m, i)| BodySpec::Tensors([m.0, m.1, m.2], [i.0, i.1, i.2]));
    prop_oneof![ellipsoid, tensors]
}

/// A state with components of either sign over four decades (some exactly zero).
fn any_state() -> impl Strategy<Value = State> {
    let c = prop_oneof![
        1 => Just(0.0),
        6 => (decades(-2.0, 2.0), any::<bool>()).prop_map(|(v, neg)| if neg { -v } else { v }),
    ];
    proptest::array::uniform6(c).prop_filter("not the rest state", |x| x.iter().any(|v| *v != 0.0))
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|c| c * c).sum::<f64>().sqrt()
}

/// The invariants' conservation, as a multiple of `rtol` per attempted step: each step's
/// local error is kept within `rtol` of the state (relative control of `P` and `L`), the
/// invariants are smooth functions of it, so over `N` steps they drift by at most a
/// small multiple of `N·rtol` (observed: at most 0.3·rtol·(N + 10) over these 1000
/// cases, on bodies whose `M`, `I` span six decades). Allowed: `3·(N + 10)·rtol`.
const INVARIANT_FACTOR_PER_STEP: f64 = 3.0;

#[test]
fn property_integrator_conserves_the_invariants_or_fails_with_a_reason() {
    let rtol = 1e-10;
    let failures = Cell::new(0u32);
    let worst = Cell::new(0.0f64);
    let result = runner(1000, 11).run(&(any_body(), any_state(), 0.5..20.0f64), |(spec, x0, n)| {
        let body = match spec.build() {
            Ok(b) => b,
            Err(reason) => {
                prop_assert!(!reason.is_empty());
                return Ok(());
            }
        };
        // n turns of the fastest rate at t = 0 (|Ω| and the |P||U|/|L| of L' = L×Ω + P×U)
        let u = body.velocities(&x0);
        let (pn, ln) = (norm(&x0[..3]), norm(&x0[3..]));
        let rate = norm(&u[3..])
            + if ln > 0.0 {
                pn * norm(&u[..3]) / ln
            } else {
                0.0
            };
        let t_end = n / rate.max(1e-12);
        let solver = Dop853::new(OdeOptions {
            rtol,
            // relative control of both P and L (an atol from the larger would leave the
            // smaller, and its invariant, to absolute errors)
            atol: rtol
                * [pn, ln]
                    .into_iter()
                    .filter(|v| *v > 0.0)
                    .fold(f64::MAX, f64::min),
            max_steps: 20_000,
            ..OdeOptions::default()
        })
        .unwrap();
        let sys = |_t: f64, y: &State, dy: &mut State| *dy = body.rhs(y);
        match solver.integrate(&sys, 0.0, x0, t_end) {
            Ok(out) => {
                prop_assert!(out.y.iter().all(|v| v.is_finite()), "{:?}", out.y);
                prop_assert_eq!(out.t, t_end);
                let (i0, i1) = (body.invariants(&x0), body.invariants(&out.y));
                let d = i0.drift(&i1, pn * ln);
                let steps = (out.stats.accepted + out.stats.rejected) as f64;
                for (name, v) in ["E", "P·P", "L·P"].iter().zip(d) {
                    worst.set(worst.get().max(v / rtol / (steps + 10.0)));
                    prop_assert!(
                        v <= INVARIANT_FACTOR_PER_STEP * (steps + 10.0) * rtol,
                        "{} drifted by {:e} = {:.0}·rtol over {} steps",
                        name,
                        v,
                        v / rtol,
                        steps
                    );
                }
            }
            Err(e) => {
                // a failure says why, in one line
                let msg = e.to_string();
                prop_assert!(!msg.is_empty() && !msg.contains('\n'), "{msg}");
                failures.set(failures.get() + 1);
            }
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    // the property is about results: most random cases must produce one
    let (failures, worst) = (failures.get(), worst.get());
    eprintln!("integrations: {failures} of 1000 failed; largest drift {worst:.2}·rtol per step");
    assert!(failures <= 50, "{failures} of 1000 integrations failed");
    assert!(worst > 0.0, "some drift was measured");
}

/// `|det C − 1|` and the drift of `δ(L·P)`, as a multiple of `rtol` per segment.
const RESIDUAL_FACTOR: f64 = 2000.0;

/// A random point: a mode, and a ratio inside its range, uniform or close to an end.
fn any_ratio_fraction() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => 0.001..0.999f64,
        1 => decades(-10.0, -3.0),
        1 => decades(-10.0, -3.0).prop_map(|d| 1.0 - d),
    ]
}

#[test]
fn property_floquet_results_are_finite_or_fail_with_a_reason() {
    let rtol = 1e-10;
    let opts = FloquetOptions {
        max_steps: 20_000,
        ..FloquetOptions::with_rtol(rtol)
    };
    let full = FloquetOptions {
        symmetry: false,
        quarter: false,
        ..opts
    };
    let worst_det = Cell::new(0.0f64);
    let ok = Cell::new(0u32);
    let compared = Cell::new(0u32);
    let result = runner(500, 23).run(
        &(any_body(), 0..6usize, any_ratio_fraction()),
        |(spec, m, frac)| {
            let Ok(body) = spec.build() else {
                return Ok(());
            };
            let mode = Mode::ALL[m];
            let (lo, hi) = mode.existence(&body);
            let ratio = lo + frac * (hi - lo);
            if !(ratio > lo && ratio < hi) {
                return Ok(());
            }
            let res = evaluate(&body, mode, ratio, 1.0, &opts);
            // the lanes: bitwise the same, failures included
            let lanes = evaluate_many(
                &[BatchPoint {
                    body: &body,
                    mode,
                    ratio,
                }],
                1.0,
                &opts,
            );
            prop_assert_eq!(format!("{:?}", lanes[0]), format!("{res:?}"));
            let res = match res {
                Ok(r) => r,
                Err(e) => {
                    check_reason(&e)?;
                    return Ok(());
                }
            };
            ok.set(ok.get() + 1);
            for (name, v) in [
                ("mu", res.mu),
                ("lambda", res.lambda),
                ("period", res.orbit.period),
                ("det_residual", res.det_residual),
                ("first_integral_drift", res.first_integral_drift),
                ("closure_error", res.closure_error),
                ("log_scale", res.log_scale),
            ] {
                prop_assert!(v.is_finite(), "{name} = {v}");
            }
            prop_assert!(res.monodromy.iter().flatten().all(|v| v.is_finite()));
            // det C = 1 and δ(L·P) conserved, to a multiple of rtol per segment (observed:
            // at most ~370·rtol per segment over these 500 points, on the flattest and
            // densest bodies; allowed RESIDUAL_FACTOR = 2000)
            let seg = f64::from(res.segments);
            worst_det.set(
                worst_det
                    .get()
                    .max(res.det_residual.max(res.first_integral_drift) / rtol / seg),
            );
            prop_assert!(
                res.det_residual <= RESIDUAL_FACTOR * rtol * seg,
                "|det C − 1| = {:e} over {} segments",
                res.det_residual,
                res.segments
            );
            prop_assert!(
                res.first_integral_drift <= RESIDUAL_FACTOR * rtol * seg,
                "first-integral drift {:e} over {} segments",
                res.first_integral_drift,
                res.segments
            );
            // the second method: the whole period without the symmetries. Within the two
            // trace tolerances plus what the two results' own residuals allow, relative to
            // |Tr C|: 100·rtol per segment (each known to ~100·rtol, TRACE_TOL_FACTOR; the
            // trace tolerance does not count the segments of a product of large growth) and
            // 10× the base orbit's closure error (integrated over the whole period, the
            // base orbit near a separatrix drifts far more than over a quarter, and Tr C
            // with it; the trace tolerance does not count that either)
            let second = (res.symmetry_fold > 1 && res.trace.is_finite())
                .then(|| evaluate(&body, mode, ratio, 1.0, &full).ok())
                .flatten()
                .filter(|f| f.trace.is_finite());
            if let Some(f) = second {
                compared.set(compared.get() + 1);
                let segments = f64::from(res.segments + f.segments);
                let closure = res.closure_error.max(f.closure_error);
                let tol = res.trace_tolerance
                    + f.trace_tolerance
                    + res.trace.abs() * (100.0 * rtol * segments + 10.0 * closure);
                prop_assert!(
                    (res.trace - f.trace).abs() <= tol,
                    "Tr C {:e} (fold {}) vs {:e} (whole period): differ by {:e} > {:e}",
                    res.trace,
                    res.symmetry_fold,
                    f.trace,
                    (res.trace - f.trace).abs(),
                    tol
                );
            }
            Ok(())
        },
    );
    if let Err(e) = result {
        panic!("{e}");
    }
    let (ok, compared) = (ok.get(), compared.get());
    eprintln!(
        "floquet: {ok} of 500 points evaluated, {compared} traces compared; residuals at most \
         {:.1}·rtol per segment",
        worst_det.get()
    );
    assert!(ok >= 400, "only {ok} of 500 points evaluated");
    assert!(compared >= 300, "only {compared} traces compared");
}

/// An error is a reason: one line, and for a spent budget, how far the point got.
fn check_reason(e: &FloquetError) -> Result<(), TestCaseError> {
    let msg = e.to_string();
    prop_assert!(!msg.is_empty() && !msg.contains('\n'), "{msg:?}");
    if let FloquetError::WorkBudget { t, span, h, .. } = e {
        prop_assert!(
            t.is_finite() && *t >= 0.0 && t <= span && h.is_finite(),
            "{msg}"
        );
    }
    Ok(())
}
