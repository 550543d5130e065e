//! Adaptive explicit Runge–Kutta integrator of Dormand and Prince, order 8(5,3)
//! ("DOP853"), with an order-7 dense output, on fixed-size states `[f64; N]`.
//!
//! Method, error control and step-size selection follow Hairer, Nørsett & Wanner,
//! *Solving Ordinary Differential Equations I* (2nd ed., 1993), §II.5 (embedded pairs),
//! §II.6 (dense output), §II.10 (DOP853) and Hairer's Fortran code `dop853.f`
//! (version of October 11, 2009), whose coefficients are transcribed below. The code
//! here is an independent Rust implementation.
//!
//! * **Stages.** 12 stages per step; the order-8 solution is `y₁ = y₀ + h Σ bᵢ kᵢ`.
//!   The derivative at the new point, `f(t₀+h, y₁)`, is evaluated once per accepted
//!   step and reused as `k₁` of the next step (FSAL), so an accepted step costs 12
//!   right-hand-side (RHS) evaluations and a rejected one 11.
//! * **Error.** With `skᵢ = atol + rtol·max(|y₀,ᵢ|, |y₁,ᵢ|)`, the scaled sums of squares
//!   `E5 = Σᵢ (Σⱼ erⱼ kⱼ,ᵢ / skᵢ)²` (5th-order error, `er = b − b̂₅`) and
//!   `E3 = Σᵢ (Σⱼ (bⱼ − b̂₃,ⱼ) kⱼ,ᵢ / skᵢ)²` (3rd-order error) are combined as in
//!   `dop853.f`: `err = |h|·E5 / √(n (E5 + 0.01 E3))`, i.e. with the error vectors
//!   `e5 = h Σ er k`, `e3 = h Σ (b − b̂₃) k`: `err = ‖e5‖² / √(n (‖e5‖² + 0.01 ‖e3‖²))`,
//!   which behaves like an order-8 estimate. The step is accepted if `err ≤ 1`.
//! * **Step size.** `fac = clamp(err^(1/8) / facold^β / safety, 1/6, 1/0.333)`,
//!   `h_new = h / fac`, with `β = 0` (Hairer's default, kept as a constant so that the
//!   `facold` bookkeeping of the Fortran code is preserved); after a rejection,
//!   `h_new = h / min(1/0.333, err^(1/8)/safety)` and the next accepted step may not
//!   grow. The last step is stretched to land exactly on `t_end` if `t + 1.01h` passes
//!   it. The stiffness test of `dop853.f` is omitted.
//! * **Initial step.** Hairer's `HINIT` (one extra RHS evaluation) when
//!   [`OdeOptions::h_init`] is 0.
//! * **Dense output.** The order-7 continuous extension needs 3 more RHS evaluations
//!   per step. They are done lazily, only when an observer calls
//!   [`Step::interpolate`] inside the step (not at the step's two end points), and
//!   are counted in [`OdeStats::rhs_evals`].
//!
//! Counting: `rhs_evals = 1 + [h_init == 0] + 12·accepted + 11·rejected + 3·(steps
//! whose dense output was used)`. Unlike `dop853.f`'s `NREJCT`, rejections before
//! the first accepted step are counted too.
//!
//! A note on other implementations: `ode_solvers` 0.6.2 uses the node `c₁₂ = 0`
//! instead of `c₁₂ = 1`, which is harmless for autonomous systems and wrong for
//! non-autonomous ones; here `c₁₂ = 1` (tested by `regress_non_autonomous` and by
//! the fixed-step convergence test on `y' = cos(t) y`).
//!
//! # Files
//! - `tableau.rs`: the Butcher tableau of `dop853.f` and its order-condition tests.
//! - `rk_step.rs`: one explicit step (the 12 stages) and its scaled error estimate.
//! - `controller.rs`: the step-size controller and the initial step (`HINIT`).
//! - `options.rs`: [`OdeOptions`] with `validate`, [`OdeStats`] and [`OdeError`].
//! - `arith.rs`: [`Arith`], the rounding of the sums ([`Plain`] or [`Fused`] `mul_add`).
//! - `budget.rs`: [`StepBudget`], one bound on the steps of several integrations.
//! - `cancel.rs`: [`Cancel`], a caller's request to stop, polled every
//!   [`CANCEL_POLL_STEPS`] steps.
//! - `system.rs`: the right-hand side and observer traits ([`OdeSystem`], [`Observer`]).
//! - `dop853.rs`: the driver [`Dop853`] and its [`Outcome`].
//! - `dense.rs`: an accepted [`Step`] with its order-7 dense output, and
//!   [`integrate_sampled`].
//! - `events.rs`: event location on the dense output ([`EventLocator`]).
//! - `lanes.rs`: the same integrator on `B` independent problems at once ([`Lanes`]).

pub mod arith;
mod budget;
mod cancel;
mod controller;
mod dense;
mod dop853;
mod events;
pub mod lanes;
mod options;
mod rk_step;
mod system;
mod tableau;
#[cfg(test)]
mod test_problems;

pub use arith::{Arith, Fused, Plain, fused_is_fast};
pub use budget::StepBudget;
pub use cancel::{CANCEL_POLL_STEPS, Cancel, Never};
pub use dense::{Step, integrate_sampled, integrate_sampled_cancellable};
pub use dop853::{Dop853, Outcome};
pub use events::{Direction, Event, EventLocator};
pub use lanes::{LaneEvent, LaneSystem, Lanes};
pub use options::{OdeError, OdeOptions, OdeStats};
pub use system::{Control, Observer, OdeSystem};
