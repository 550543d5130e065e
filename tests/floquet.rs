//! Floquet stability of the planar modes against independent references:
//! an mpmath Taylor-series monodromy at 30 digits (tests/data/floquet_reference.json,
//! made by tests/data/make_reference.py), a second method here (fundamental matrix along
//! the closed-form elliptic-function base orbit instead of the integrated one), faer's
//! eigenvalues, finite differences of the nonlinear flow, and the growth of a small
//! perturbation in the full 6D equations.

mod common;

use common::assert_close;
use kirchhoff_dynamics::ode::{Dop853, OdeOptions};
use kirchhoff_dynamics::planar::{Family, Mode, PlanarOrbit};
use kirchhoff_dynamics::{Body, State};
use kirchhoff_floquet::{FloquetOptions, OutOfPlane, Stability, evaluate};
use serde_json::Value;

fn reference() -> Value {
    serde_json::from_str(include_str!("data/floquet_reference.json")).unwrap()
}

fn body() -> Body {
    Body::paper()
}

fn mode(name: &str) -> Mode {
    Mode::parse(name, &body()).unwrap()
}

/// Monodromy by a second method: `Φ' = A(t)Φ` with the base orbit from the closed-form
/// Jacobi functions (a non-autonomous system) and `A` given by `a_of(base)`.
fn monodromy_analytic_base(
    orbit: &PlanarOrbit,
    a_of: &dyn Fn(&[f64; 3]) -> [[f64; 3]; 3],
    rtol: f64,
) -> [[f64; 3]; 3] {
    let solver = Dop853::new(OdeOptions {
        rtol,
        atol: rtol,
        ..OdeOptions::default()
    })
    .unwrap();
    let sys = |t: f64, y: &[f64; 9], dy: &mut [f64; 9]| {
        let a = a_of(&orbit.in_plane_at(t));
        for r in 0..3 {
            for c in 0..3 {
                dy[3 * r + c] = (0..3).map(|q| a[r][q] * y[3 * q + c]).sum();
            }
        }
    };
    let mut y0 = [0.0; 9];
    y0[0] = 1.0;
    y0[4] = 1.0;
    y0[8] = 1.0;
    let out = solver.integrate(&sys, 0.0, y0, orbit.period).unwrap();
    let mut c = [[0.0; 3]; 3];
    for r in 0..3 {
        for q in 0..3 {
            c[r][q] = out.y[3 * r + q];
        }
    }
    c
}

#[test]
fn reference_mpmath_traces() {
    // Every point of the 30-digit reference, at two tolerances: |ΔTr C| ≤ 10·rtol·max(1, |Tr C|).
    let b = body();
    let data = reference();
    let mut n = 0;
    for p in data["points"].as_array().unwrap() {
        if p["matrix"] != "jacobian" {
            continue;
        }
        let m = mode(p["mode"].as_str().unwrap());
        let r = p["r"].as_f64().unwrap();
        let tr = p["trace"].as_f64().unwrap();
        for rtol in [1e-10, 1e-12] {
            let res = evaluate(&b, m, r, 1.0, &FloquetOptions::with_rtol(rtol)).unwrap();
            assert_close(res.trace, tr, 10.0 * rtol, 10.0 * rtol);
            assert_close(res.orbit.period, p["period"].as_f64().unwrap(), 1e-13, 0.0);
            assert_eq!(
                res.stability == Stability::Stable,
                p["stable"].as_bool().unwrap(),
                "{} r = {r}",
                p["mode"]
            );
            // every entry of C (entry scale: the largest entry)
            let c_ref = &p["C"];
            let scale = res
                .monodromy
                .iter()
                .flatten()
                .fold(1.0f64, |a, v| a.max(v.abs()));
            for i in 0..3 {
                for j in 0..3 {
                    let e = c_ref[i][j].as_f64().unwrap();
                    assert_close(res.monodromy[i][j], e, 0.0, 20.0 * rtol * scale);
                }
            }
        }
        n += 1;
    }
    assert!(n >= 20, "reference points: {n}");
}

#[test]
fn analytic_base_second_method_agrees() {
    // The integrated-base monodromy equals the one along the closed-form orbit.
    let b = body();
    for m in Mode::ALL {
        let (lo, hi) = m.existence(&b);
        for frac in [0.13, 0.5, 0.87] {
            let r = lo + frac * (hi - lo);
            let res = evaluate(&b, m, r, 1.0, &FloquetOptions::with_rtol(1e-12)).unwrap();
            let oop = OutOfPlane::new(&b, res.orbit.axes);
            let c2 = monodromy_analytic_base(&res.orbit, &|x| oop.matrix(x), 1e-12);
            let scale = c2.iter().flatten().fold(1.0f64, |a, v| a.max(v.abs()));
            for i in 0..3 {
                for j in 0..3 {
                    assert_close(res.monodromy[i][j], c2[i][j], 0.0, 100.0 * 1e-12 * scale);
                }
            }
        }
    }
}

/// The paper's printed out-of-plane matrix for b-axis modes (eq. outofplane), rows and
/// columns (p_b, l_a, l_c), at base state (P_a0, P_c0, L_b0).
fn paper_tb_matrix(b: &Body, pa: f64, pc: f64, lb: f64) -> [[f64; 3]; 3] {
    let (m, i) = (b.m_diag(), b.i_diag());
    [
        [0.0, pc / i[0], -pa / i[2]],
        [
            (1.0 / m[1] - 1.0 / m[0]) * pc,
            0.0,
            (1.0 / i[1] - 1.0 / i[0]) * lb,
        ],
        [
            (1.0 / m[0] - 1.0 / m[2]) * pa,
            (1.0 / i[0] - 1.0 / i[2]) * lb,
            0.0,
        ],
    ]
}

#[test]
fn paper_tb_out_of_plane_matrix_is_misprinted() {
    // Derived by hand from the component equations (paper eq. kirchcomp):
    // ṗ_b = (1/I_a) P_c l_a − (1/I_c) P_a l_c (+ terms in in-plane perturbations),
    // l̇_a = (1/I_c − 1/I_b) L_b l_c + (1/M_c − 1/M_b) P_c p_b,
    // l̇_c = (1/I_b − 1/I_a) L_b l_a + (1/M_b − 1/M_a) P_a p_b.
    let b = body();
    let (m, i) = (b.m_diag(), b.i_diag());
    let (pa, pc, lb) = (0.3718, -1.2093, 0.8447);
    let derived = [
        [0.0, pc / i[0], -pa / i[2]],
        [
            (1.0 / m[2] - 1.0 / m[1]) * pc,
            0.0,
            (1.0 / i[2] - 1.0 / i[1]) * lb,
        ],
        [
            (1.0 / m[1] - 1.0 / m[0]) * pa,
            (1.0 / i[1] - 1.0 / i[0]) * lb,
            0.0,
        ],
    ];
    let tb = mode("T_b");
    let axes = tb.axes(&b);
    assert_eq!((axes.j, axes.i, axes.k), (1, 0, 2));
    // the crate's block, taken from the Jacobian of the full equations; base (P_i, P_k, L_j)
    let ours = OutOfPlane::new(&b, axes).matrix(&[pa, pc, lb]);
    for r in 0..3 {
        for c in 0..3 {
            assert_close(ours[r][c], derived[r][c], 1e-15, 1e-16);
        }
    }
    // The printed matrix agrees in row p_b and on the diagonal, and differs in the four
    // off-diagonal entries of rows l_a and l_c.
    let paper = paper_tb_matrix(&b, pa, pc, lb);
    let mut differing = vec![];
    for r in 0..3 {
        for c in 0..3 {
            if (paper[r][c] - ours[r][c]).abs() > 1e-12 {
                differing.push((r, c));
            }
        }
    }
    assert_eq!(differing, vec![(1, 0), (1, 2), (2, 0), (2, 1)]);
    // The misprint matters: with the printed matrix T_b at r = 0.2·2M_a is stable
    // (Tr C = −0.955, reference by mpmath), but the paper's own zone 1 has T_b unstable;
    // the Jacobian block gives Tr C = 3.753 (unstable).
    let data = reference();
    let pt = data["points"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["mode"] == "T_b" && p["matrix"] == "paper_eq_outofplane")
        .unwrap();
    let r = pt["r"].as_f64().unwrap();
    let orbit = PlanarOrbit::new(&b, tb, r, 1.0).unwrap();
    let c_paper =
        monodromy_analytic_base(&orbit, &|x| paper_tb_matrix(&b, x[0], x[1], x[2]), 1e-12);
    let tr_paper = c_paper[0][0] + c_paper[1][1] + c_paper[2][2];
    assert_close(tr_paper, pt["trace"].as_f64().unwrap(), 1e-9, 1e-9);
    assert_eq!(Stability::of_trace(tr_paper), Stability::Stable);
    let ours = evaluate(&b, tb, r, 1.0, &FloquetOptions::with_rtol(1e-12)).unwrap();
    assert_eq!(ours.stability, Stability::Unstable);
}

#[test]
fn invariant_cubic_faer_vieta_and_unit_multiplier() {
    let b = body();
    for m in Mode::ALL {
        let (lo, hi) = m.existence(&b);
        for frac in [0.05, 0.3, 0.6, 0.95] {
            let r = lo + frac * (hi - lo);
            let res = evaluate(&b, m, r, 1.0, &FloquetOptions::with_rtol(1e-12)).unwrap();
            let c = res.monodromy;
            let fm = faer::Mat::<f64>::from_fn(3, 3, |i, j| c[i][j]);
            let ev = fm.eigenvalues().unwrap();
            let t = res.trace;
            let scale = t.abs().max(1.0);
            // det C = 1 (traceless system) and the first integral
            // |det C − 1| ≲ segments·G²·rtol with the segment growth G = 1e3 (cofactors of a
            // segment matrix are O(G²)); observed ≤ 1e3·rtol.
            assert!(
                res.det_residual < 1e4 * 1e-12,
                "{} det {}",
                m.name(&b),
                res.det_residual
            );
            assert!(
                res.first_integral_drift < 1e-10,
                "drift {}",
                res.first_integral_drift
            );
            // one multiplier is exactly 1: faer finds one within √(rtol·|ℓ|)
            let nearest_one = ev
                .iter()
                .map(|z| (z.re - 1.0).hypot(z.im))
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest_one < 1e-5 * scale.sqrt(),
                "{} {nearest_one}",
                m.name(&b)
            );
            // paper's cubic roots vs faer eigenvalues, and Vieta (sum = Tr C, product = 1)
            for z in res.cubic_roots() {
                let d = ev
                    .iter()
                    .map(|e| (e.re - z[0]).hypot(e.im - z[1]))
                    .fold(f64::INFINITY, f64::min);
                assert!(d < 1e-6 * scale, "{} root {z:?} vs {ev:?}", m.name(&b));
            }
            let sum: f64 = res.cubic_roots().iter().map(|z| z[0]).sum();
            assert_close(sum, t, 1e-12, 1e-12);
            // reduced form: ℓ + 1/ℓ = Tr C − 1, product of multipliers 1
            let [_, l1, l2] = res.multipliers;
            assert_close(l1[0] + l2[0], t - 1.0, 1e-12, 1e-12);
            let prod = [l1[0] * l2[0] - l1[1] * l2[1], l1[0] * l2[1] + l1[1] * l2[0]];
            assert_close(prod[0], 1.0, 1e-12, 0.0);
            assert!(prod[1].abs() < 1e-12);
        }
    }
}

/// Full nonlinear 6D flow over time `t`.
fn flow(b: &Body, x0: State, t: f64, rtol: f64) -> State {
    let solver = Dop853::new(OdeOptions {
        rtol,
        atol: rtol * 1e-3,
        ..OdeOptions::default()
    })
    .unwrap();
    let sys = |_t: f64, y: &State, dy: &mut State| *dy = b.rhs(y);
    solver.integrate(&sys, 0.0, x0, t).unwrap().y
}

#[test]
fn invariant_monodromy_equals_finite_differences_of_the_flow() {
    // Central differences of the nonlinear flow over one period, in the out-of-plane
    // directions: error O(h²·|d³x/dε³|) + O(rtol/h); h = 1e-5 and rtol = 1e-13.
    let b = body();
    for (name, r) in [("T_c", 3.9231), ("F_bc", 6.2), ("T_a", 3.0)] {
        let res = evaluate(&b, mode(name), r, 1.0, &FloquetOptions::with_rtol(1e-12)).unwrap();
        let x0 = res.orbit.initial_state();
        let idx = OutOfPlane::indices(res.orbit.axes);
        let h = 1e-5;
        for (col, &n) in idx.iter().enumerate() {
            let (mut xp, mut xm) = (x0, x0);
            xp[n] += h;
            xm[n] -= h;
            let (fp, fm) = (
                flow(&b, xp, res.orbit.period, 1e-13),
                flow(&b, xm, res.orbit.period, 1e-13),
            );
            for (row, &q) in idx.iter().enumerate() {
                let fd = (fp[q] - fm[q]) / (2.0 * h);
                assert_close(res.monodromy[row][col], fd, 1e-5, 1e-5);
            }
        }
    }
}

#[test]
fn paper_growth_in_the_full_6d_equations() {
    // The paper's confirmation (§3.3): a small out-of-plane perturbation δ of the base orbit
    // in the full nonlinear 6D equations evolves as Cⁿδ over n periods (to O(|δ|²) and the
    // integration error, rtol 1e-13: relative agreement 1e-3 for |δ| = 1e-9): it grows
    // like |ℓ|ⁿ for unstable modes and stays bounded for stable ones.
    let b = body();
    let cases = [
        ("T_c", 3.9231, 10),
        ("F_bc", 6.2, 8),
        ("T_b", 1.5, 8),
        ("T_a", 2.0, 20),
    ];
    for (name, r, periods) in cases {
        let res = evaluate(&b, mode(name), r, 1.0, &FloquetOptions::with_rtol(1e-12)).unwrap();
        let x0 = res.orbit.initial_state();
        let idx = OutOfPlane::indices(res.orbit.axes);
        let eps = 1e-9;
        let delta = [eps, -0.5 * eps, 0.8 * eps];
        let mut xq = x0;
        for (k, &n) in idx.iter().enumerate() {
            xq[n] += delta[k];
        }
        let tau = res.orbit.period;
        let mut xb = x0;
        let mut pred = delta;
        let mut norms = vec![];
        for _ in 0..periods {
            xb = flow(&b, xb, tau, 1e-13);
            xq = flow(&b, xq, tau, 1e-13);
            let c = &res.monodromy;
            pred = [0, 1, 2].map(|r| (0..3).map(|q| c[r][q] * pred[q]).sum::<f64>());
            let meas: Vec<f64> = idx.iter().map(|&n| xq[n] - xb[n]).collect();
            let pn = pred.iter().map(|v| v * v).sum::<f64>().sqrt();
            for k in 0..3 {
                assert_close(meas[k], pred[k], 0.0, 1e-3 * pn);
            }
            norms.push(pn / eps);
        }
        if res.stability.is_unstable() {
            let ell = res.multipliers[1][0].abs();
            let per = norms[periods - 1] / norms[periods - 2];
            assert_close(per, ell, 5e-2, 0.0);
            assert!(norms[periods - 1] > ell.powi(periods as i32 - 1) / 10.0);
        } else {
            assert!(norms.iter().all(|g| *g < 50.0), "{name}: {norms:?}");
        }
    }
}

#[test]
fn analytic_single_shot_loses_accuracy_where_segments_do_not() {
    // Near its tumble/flutter end (r = 2M_a − 1e-12) T_c is violently unstable: μ ≈ 97 per
    // period, τ ≈ 108. The in-plane base orbit passes close to the saddles, where its own
    // integration error is amplified: a single-shot integration (the paper's procedure)
    // drifts off the orbit, and λ is wrong in the 6th digit. Segments that restart on the
    // closed-form orbit keep λ to 1e-8 between tolerances 1e-10 and 1e-13.
    let b = body();
    let tc = mode("T_c");
    let r = tc.transition(&b) - 1e-12;
    let seg = evaluate(&b, tc, r, 1.0, &FloquetOptions::with_rtol(1e-10)).unwrap();
    let seg_tight = evaluate(&b, tc, r, 1.0, &FloquetOptions::with_rtol(1e-13)).unwrap();
    let single = evaluate(
        &b,
        tc,
        r,
        1.0,
        &FloquetOptions::with_rtol(1e-10).single_shot(),
    )
    .unwrap();
    let single_tight = evaluate(
        &b,
        tc,
        r,
        1.0,
        &FloquetOptions::with_rtol(1e-13).single_shot(),
    )
    .unwrap();
    assert!(seg.mu > 90.0 && seg.mu < 100.0, "mu {}", seg.mu);
    assert!(seg.orbit.period > 100.0, "period {}", seg.orbit.period);
    assert_close(seg.lambda, seg_tight.lambda, 1e-8, 0.0);
    assert!(
        seg.closure_error < 1e3 * 1e-10,
        "closure {}",
        seg.closure_error
    );
    let single_err = (single.lambda - seg_tight.lambda).abs() / seg_tight.lambda;
    let single_tight_err = (single_tight.lambda - seg_tight.lambda).abs() / seg_tight.lambda;
    assert!(single_err > 1e-7, "single-shot error {single_err}");
    assert!(
        single_tight_err > 1e-8,
        "single-shot error at 1e-13 {single_tight_err}"
    );
    assert!(
        single.closure_error > 1e-5,
        "single closure {}",
        single.closure_error
    );
}

#[test]
fn analytic_limits_transition_and_existence() {
    // Tumble/flutter transition at r = 2M_i, existence limit 2M_k (DESIGN.md §2): the period
    // diverges approaching the transition from both sides and k → 1; it stays finite at
    // the existence ends.
    let b = body();
    let m = b.m_diag();
    for md in Mode::ALL {
        let ax = md.axes(&b);
        assert_eq!(md.transition(&b), 2.0 * m[ax.i]);
        let (lo, hi) = md.existence(&b);
        match md.family {
            Family::Tumble => assert_eq!((lo, hi), (0.0, 2.0 * m[ax.i])),
            Family::Flutter => assert_eq!((lo, hi), (2.0 * m[ax.i], 2.0 * m[ax.k])),
        }
        let near_t = if md.family == Family::Tumble {
            hi * (1.0 - 1e-12)
        } else {
            lo * (1.0 + 1e-12)
        };
        let o = PlanarOrbit::new(&b, md, near_t, 1.0).unwrap();
        let o2 = PlanarOrbit::new(
            &b,
            md,
            if md.family == Family::Tumble {
                hi * (1.0 - 1e-6)
            } else {
                lo * (1.0 + 1e-6)
            },
            1.0,
        )
        .unwrap();
        assert!(o.period > o2.period + 10.0 / o.eta, "{}", md.name(&b));
        assert_close(o.k(), 1.0, 1e-5, 0.0);
    }
    let tc = mode("T_c");
    assert!(
        PlanarOrbit::new(&b, tc, 1e-9, 1.0)
            .unwrap()
            .period
            .is_finite()
    );
    let fac = mode("F_ac");
    let top = fac.existence(&b).1;
    assert!(
        PlanarOrbit::new(&b, fac, top * (1.0 - 1e-9), 1.0)
            .unwrap()
            .period
            .is_finite()
    );
}

#[test]
fn invariant_reversing_symmetries_equal_the_full_period() {
    // C from a quarter period (symmetries about 0 and τ/4) and from a half period
    // (about 0) against the integration over the whole period, every mode, across its
    // range: entries agree to 100·rtol·‖C‖, and the integration is 4× and 2× shorter.
    let b = body();
    for m in Mode::ALL {
        let (lo, hi) = m.existence(&b);
        for frac in [0.02, 0.25, 0.5, 0.75, 0.98] {
            let r = lo + frac * (hi - lo);
            let opts = FloquetOptions::with_rtol(1e-12);
            let quarter = evaluate(&b, m, r, 1.0, &opts).unwrap();
            let half = evaluate(
                &b,
                m,
                r,
                1.0,
                &FloquetOptions {
                    quarter: false,
                    ..opts
                },
            )
            .unwrap();
            let full = evaluate(
                &b,
                m,
                r,
                1.0,
                &FloquetOptions {
                    symmetry: false,
                    ..opts
                },
            )
            .unwrap();
            assert_eq!(
                (
                    quarter.symmetry_fold,
                    half.symmetry_fold,
                    full.symmetry_fold
                ),
                (4, 2, 1)
            );
            let scale = full
                .monodromy
                .iter()
                .flatten()
                .fold(1.0f64, |a, v| a.max(v.abs()));
            for i in 0..3 {
                for j in 0..3 {
                    let e = full.monodromy[i][j];
                    assert_close(quarter.monodromy[i][j], e, 0.0, 100.0 * 1e-12 * scale);
                    assert_close(half.monodromy[i][j], e, 0.0, 100.0 * 1e-12 * scale);
                }
            }
            assert!(quarter.stats.accepted < half.stats.accepted);
            assert!(half.stats.accepted < full.stats.accepted);
        }
    }
}
