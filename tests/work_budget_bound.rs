//! The per-point work budget bounds the work, not only the steps counted (issue 27, item 9),
//! and a cancellation reaches inside a point's integration.
//!
//! The budget-bound body is the paper's ellipsoid flattened to `c = 1e-15` (the issue's
//! repro), given by its tensors so that the test does not depend on how the added masses
//! of a thin disk are evaluated: `kirchhoff body --a 1 --b 0.8 --c 1e-15 --json` at commit
//! d50d620. Its `T_a` points grow `Φ` past `max_segment_growth` in every step: 10⁶ steps
//! in 10⁶ one-step segments, 3 % of the span, then the budget is spent.

use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::ode::{CANCEL_POLL_STEPS, Cancel};
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_floquet::{
    BatchPoint, FloquetError, FloquetOptions, Kernel, evaluate, evaluate_cancellable,
    evaluate_many, evaluate_many_cancellable, evaluate_many_kernel, evaluate_rounded,
};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

fn flat() -> Body {
    Body::diagonal(
        [
            3.351032163829115e-15,
            3.351032163829116e-15,
            1.676856356036371,
        ],
        [
            0.15286569833807198,
            0.26681553895970095,
            1.099138549735949e-15,
        ],
    )
    .unwrap()
}

/// Asks to stop from its `after`-th poll on, counting the polls.
struct AfterPolls {
    after: u64,
    polls: AtomicU64,
}

impl AfterPolls {
    fn new(after: u64) -> Self {
        Self {
            after,
            polls: AtomicU64::new(0),
        }
    }
}

impl Cancel for AfterPolls {
    fn cancelled(&self) -> bool {
        self.polls.fetch_add(1, Ordering::Relaxed) >= self.after
    }
}

#[test]
fn invariant_a_budget_bound_point_alone_in_the_lanes_costs_its_own_steps() {
    // A budget-bound point beside one ordinary point: once the ordinary point is done (or
    // at once, where at most a quarter of the lanes is busy), the lanes have drained and
    // the budget-bound point finishes on the scalar integrator. The lanes' vector work
    // (lane steps × lanes, every lane step computes every lane) stays a few dozen steps,
    // instead of the budget times the lane count (it was 20 000 lane steps: 160 000
    // lane-evaluations of work for a budget of 20 000 steps, on the 8-lane kernel). The
    // numbers are bitwise those of one-by-one evaluation.
    let flat = flat();
    let paper = Body::paper();
    let opts = FloquetOptions {
        max_steps: 20_000,
        ..FloquetOptions::default()
    };
    let points = [
        BatchPoint {
            body: &flat,
            mode: Mode::parse("T_a", &flat).unwrap(),
            ratio: 2e-15,
        },
        BatchPoint {
            body: &paper,
            mode: Mode::parse("T_c", &paper).unwrap(),
            ratio: 3.9231,
        },
    ];
    let mut kernels = 0;
    for kernel in Kernel::ALL {
        let Some((results, occupancy)) = evaluate_many_kernel(&points, 1.0, &opts, kernel) else {
            continue;
        };
        kernels += 1;
        for (p, r) in points.iter().zip(&results) {
            let single = evaluate_rounded(p.body, p.mode, p.ratio, 1.0, &opts, kernel.fused());
            assert_eq!(format!("{r:?}"), format!("{single:?}"), "{}", kernel.name());
        }
        assert!(
            matches!(
                results[0],
                Err(FloquetError::WorkBudget { steps: 20_000, .. })
            ),
            "{:?}",
            results[0]
        );
        // The lanes ran while the ordinary point did (7 steps) or the budget-bound point's
        // first segment (≈ 14 steps rejected from the first step t_span/9 down to
        // h ≈ 1e-8) went on: 15 lane steps measured; 20 000 before, the whole budget.
        let ordinary = results[1].as_ref().unwrap().stats;
        let ordinary_steps = ordinary.accepted + ordinary.rejected;
        assert!(
            occupancy.steps <= 64,
            "{}: {} lane steps for a point of {ordinary_steps} steps and one on a budget of \
             20000",
            kernel.name(),
            occupancy.steps
        );
    }
    assert!(kernels >= 2, "the portable kernels always run");
}

#[test]
fn fault_a_cancel_stops_a_budget_bound_point_inside_its_integration() {
    // The scalar path: 10⁶ one-step segments; the integration polls at the start of every
    // segment and every CANCEL_POLL_STEPS steps, so a cancel at the 1000th poll stops the
    // point after at most 1000 · CANCEL_POLL_STEPS steps, far inside its budget of 10⁶.
    let flat = flat();
    let ta = Mode::parse("T_a", &flat).unwrap();
    let opts = FloquetOptions::default();
    let cancel = AfterPolls::new(1000);
    let err = evaluate_cancellable(&flat, ta, 2e-15, 1.0, &opts, &cancel).unwrap_err();
    let FloquetError::Cancelled {
        ratio,
        steps,
        t,
        span,
        ..
    } = err
    else {
        panic!("{err}");
    };
    assert_eq!(ratio, 2e-15);
    assert!(
        (999..=1000 * CANCEL_POLL_STEPS).contains(&steps),
        "{steps} steps"
    );
    assert!(steps < opts.max_steps / 10, "{steps} steps");
    assert!(t > 0.0 && t < span, "{err}");
    let msg = err.to_string();
    assert!(
        msg.starts_with("cancelled at r = 0.000000000000002, E = 1 after "),
        "{msg}"
    );
    // never cancelled: bitwise `evaluate` (here: the budget's error, at its own place)
    let never = AtomicBool::new(false);
    let short = FloquetOptions {
        max_steps: 5_000,
        ..opts
    };
    assert_eq!(
        evaluate_cancellable(&flat, ta, 2e-15, 1.0, &short, &never),
        evaluate(&flat, ta, 2e-15, 1.0, &short)
    );
}

#[test]
fn fault_a_cancel_stops_the_lanes_and_the_points_not_started() {
    // Four budget-bound points and eight ordinary ones in the lanes: never cancelled,
    // bitwise `evaluate_many`; cancelled before the first step, every point is cancelled
    // with 0 steps; cancelled at the 40th poll (≈ 40 · CANCEL_POLL_STEPS lane steps), the
    // budget-bound points are cancelled far inside their budget and every point either has
    // its result (bitwise) or is cancelled.
    let flat = flat();
    let paper = Body::paper();
    let ta = Mode::parse("T_a", &flat).unwrap();
    let mut points: Vec<BatchPoint<'_>> = (0..4)
        .map(|n| BatchPoint {
            body: &flat,
            mode: ta,
            ratio: 2e-15 + 1e-16 * n as f64,
        })
        .collect();
    for n in 0..8 {
        let mode = Mode::ALL[n % 6];
        let (lo, hi) = mode.existence(&paper);
        points.push(BatchPoint {
            body: &paper,
            mode,
            ratio: lo + (0.2 + 0.07 * n as f64) * (hi - lo),
        });
    }
    let opts = FloquetOptions {
        max_steps: 200_000,
        ..FloquetOptions::default()
    };
    let plain = evaluate_many(&points, 1.0, &opts);
    let never = AtomicBool::new(false);
    assert_eq!(
        evaluate_many_cancellable(&points, 1.0, &opts, &never),
        plain
    );
    let at_once = AtomicBool::new(true);
    for r in evaluate_many_cancellable(&points, 1.0, &opts, &at_once) {
        assert!(
            matches!(r, Err(FloquetError::Cancelled { steps: 0, .. })),
            "{r:?}"
        );
    }
    let later = AfterPolls::new(40);
    let results = evaluate_many_cancellable(&points, 1.0, &opts, &later);
    for (n, (r, want)) in results.iter().zip(&plain).enumerate() {
        match r {
            Err(FloquetError::Cancelled { steps, .. }) => {
                assert!(*steps <= 41 * CANCEL_POLL_STEPS, "point {n}: {steps} steps");
            }
            other => {
                assert!(n >= 4, "point {n}: {other:?}");
                assert_eq!(other, want, "point {n}");
            }
        }
    }
}
