//! The per-point work budget (issue 11, class 8): one point's evaluation is bounded in
//! total, over all its segments, and a point that needs more fails with a reason that
//! says how far it got (steps, `t`, `h`), the same on the scalar and the lane paths.

use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_floquet::{
    BatchPoint, FloquetError, FloquetOptions, evaluate, evaluate_many, evaluate_many_portable,
    evaluate_rounded, fused_rounding,
};

/// The legal but extreme tensor body of issue 11: its out-of-plane motion (`I_a = 1e-6`)
/// is some 10⁹ times faster than the orbit (`I_c = 1e6`), so one point of `T_c` needs
/// billions of steps. Before the budget it ran for 5 min 20 s and failed with only
/// "integration failed" (the step limit was reset with every segment).
fn extreme() -> Body {
    Body::diagonal([1.0, 1.0000001, 1e6], [1e-6, 1.0, 1e6]).unwrap()
}

#[test]
fn regress_extreme_tensor_body_fails_on_its_budget_with_the_reason() {
    let body = extreme();
    let mode = Mode::parse("T_c", &body).unwrap();
    let opts = FloquetOptions {
        max_steps: 20_000,
        ..FloquetOptions::default()
    };
    for ratio in [0.5, 1.0, 1.9] {
        let err = evaluate(&body, mode, ratio, 1.0, &opts).unwrap_err();
        let FloquetError::WorkBudget {
            ratio: r,
            steps,
            segments,
            t,
            span,
            percent,
            h,
            ..
        } = err
        else {
            panic!("r = {ratio}: {err}");
        };
        assert_eq!((r, steps), (ratio, 20_000), "{err}");
        assert!(segments >= 1, "{err}");
        assert!(
            t > 0.0 && t < span && percent > 0.0 && percent < 100.0,
            "{err}"
        );
        assert!(h > 0.0 && h < 1e-3 * span, "{err}");
        // the reason is in the message: what ran out, how many steps, where
        let msg = err.to_string();
        for part in ["work budget", "20000 steps", "max_steps", "t = ", "h = "] {
            assert!(msg.contains(part), "{part:?} missing in {msg}");
        }
        assert!(!msg.contains('\n'), "{msg}");
    }
}

#[test]
fn regress_the_budget_is_the_same_error_in_the_lanes() {
    // A mix of the extreme body (fails on the budget) and ordinary points (finish well
    // within it), in lanes: every point's result is bitwise that of `evaluate`.
    let extreme = extreme();
    let paper = Body::paper();
    let tc = Mode::parse("T_c", &extreme).unwrap();
    let opts = FloquetOptions {
        max_steps: 5_000,
        ..FloquetOptions::default()
    };
    let mut points = Vec::new();
    for (n, ratio) in [0.3, 1.0, 1.7].into_iter().enumerate() {
        points.push(BatchPoint {
            body: &extreme,
            mode: tc,
            ratio,
        });
        let mode = Mode::ALL[n];
        let (lo, hi) = mode.existence(&paper);
        points.push(BatchPoint {
            body: &paper,
            mode,
            ratio: lo + 0.3 * (hi - lo),
        });
    }
    for (results, fused) in [
        (evaluate_many(&points, 1.0, &opts), fused_rounding()),
        (evaluate_many_portable(&points, 1.0, &opts), false),
    ] {
        for (p, r) in points.iter().zip(&results) {
            let single = evaluate_rounded(p.body, p.mode, p.ratio, 1.0, &opts, fused);
            assert_eq!(format!("{r:?}"), format!("{single:?}"));
            let spent = matches!(r, Err(FloquetError::WorkBudget { .. }));
            assert_eq!(spent, std::ptr::eq(p.body, &extreme), "{r:?}");
        }
    }
}

#[test]
fn analytic_the_budget_bounds_the_total_over_the_segments() {
    // A point next to the separatrix end of T_c (Tr C ≈ 5e39): several segments. The
    // budget equal to the steps it takes suffices; one step less fails, although with 3
    // or more segments every segment alone takes fewer steps than that (the limit is
    // the point's, not the segment's).
    let body = Body::paper();
    let mode = Mode::parse("T_c", &body).unwrap();
    let (_, hi) = mode.existence(&body);
    let ratio = hi - 1e-12 * hi;
    let res = evaluate(&body, mode, ratio, 1.0, &FloquetOptions::default()).unwrap();
    let total = res.stats.accepted + res.stats.rejected;
    assert!(res.segments >= 3, "{} segments", res.segments);
    let exact = FloquetOptions {
        max_steps: total,
        ..FloquetOptions::default()
    };
    assert_eq!(evaluate(&body, mode, ratio, 1.0, &exact), Ok(res.clone()));
    let short = FloquetOptions {
        max_steps: total - 1,
        ..exact
    };
    for r in [
        evaluate(&body, mode, ratio, 1.0, &short),
        evaluate_many(
            &[BatchPoint {
                body: &body,
                mode,
                ratio,
            }],
            1.0,
            &short,
        )[0]
        .clone(),
    ] {
        match r {
            Err(FloquetError::WorkBudget {
                steps, segments, ..
            }) => {
                assert_eq!(steps, total - 1);
                assert_eq!(segments, u64::from(res.segments));
            }
            other => panic!("{other:?}"),
        }
    }
    // and E only scales the orbit: the same steps, the same budget
    let at4 = evaluate(&body, mode, ratio, 4.0, &short).unwrap_err();
    assert!(
        matches!(at4, FloquetError::WorkBudget { energy: 4.0, .. }),
        "{at4}"
    );
    // a budget of zero steps is not an option
    let zero = FloquetOptions {
        max_steps: 0,
        ..exact
    };
    assert!(matches!(
        evaluate(&body, mode, ratio, 1.0, &zero),
        Err(FloquetError::InvalidOption {
            name: "max_steps",
            ..
        })
    ));
}
