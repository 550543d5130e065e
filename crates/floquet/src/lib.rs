//! Floquet stability of the planar modes (paper §3.3) and linear stability of the pure
//! modes (paper §3.1) of the Kirchhoff equations.
//!
//! # Planar modes
//! The perturbation of a planar orbit of mode `(j; i, k)` splits into an in-plane part and
//! the out-of-plane components `(p_j, l_i, l_k)` (paper eq. outofplane for `j = b`). The
//! out-of-plane block `A(t)` of the Jacobian is taken from
//! [`Body::jacobian`](kirchhoff_dynamics::Body::jacobian), so one code path serves all six
//! modes; since the equations are quadratic,
//! `A(t) = P_i(t)·A_Pi + P_k(t)·A_Pk + L_j(t)·A_Lj` with three constant matrices.
//! The monodromy `C` is the fundamental matrix after one period `τ`, integrated
//! alongside the base orbit (12 equations) by the order-8 integrator of
//! `kirchhoff_dynamics::ode`, in segments whose growth is bounded (each segment starts
//! from the identity; `C` is their product, kept with a separate scale exponent so that
//! `Tr C` never overflows).
//!
//! Facts used (DESIGN.md §2): `A` is traceless, so `det C = 1`; the linear first integral
//! `δ(L·P) = L_j p_j + P_i l_i + P_k l_k` makes one multiplier exactly 1 and the others
//! satisfy `ℓ + 1/ℓ = Tr C − 1`. Stable iff `−1 ≤ Tr C ≤ 3`. The growth per period is
//! `μ = ln|ℓ_max| = acosh(|t|)` with `t = (Tr C − 1)/2` (no cancellation), and the
//! exponent `λ = μ/τ` (paper: `τλ = ln ℓ`).
//!
//! The paper's cubic `ℓ³ − Tr(C) ℓ² + ½[(Tr C)² − Tr(C²)] ℓ − 1 = 0` (eq. cubic) is also
//! solved ([`FloquetResult::cubic_roots`]); its middle coefficient cancels
//! catastrophically when `Tr C` is large (it equals `Tr C` exactly for this system), which
//! is why the reduced form is the one used for classification.
//!
//! # Many points at once
//! [`evaluate_many`] (any bodies and modes) and [`evaluate_batch`] (one body and mode)
//! integrate points side by side in SIMD lanes ([`kirchhoff_dynamics::ode::Lanes`]; the
//! [`Kernel`] chosen at run time by timing the candidates this CPU runs: AVX-512 with 8
//! lanes, AVX2 with FMA, AVX2, or the portable baseline; [`chosen_kernel`]). Every lane repeats the operations of [`evaluate`] for its point,
//! with the same rounding (fused where the CPU has FMA), so the results are bitwise the
//! same; the sweeps use it.
//!
//! # A way in
//! [`evaluate`] and [`evaluate_many`] show one point and a batch in their examples;
//! `examples/one_point.rs` prints one point with its residuals
//! (`cargo run --release -p kirchhoff-floquet --example one_point -- T_c 3.9231`).

mod accumulator;
mod batch;
pub mod boundary;
mod classify;
pub mod cubic;
mod error;
mod mat3;
mod monodromy;
mod options;
pub mod orbit;
mod planner;
pub mod pure;
mod result;
mod symmetry;
mod variational;

pub use batch::{
    BatchPoint, Kernel, LANES, LANES_AVX512, Occupancy, evaluate_batch, evaluate_many,
    evaluate_many_cancellable, evaluate_many_kernel, evaluate_many_kernel_in_order,
    evaluate_many_portable,
};
pub use classify::{Stability, TRACE_TOL_FACTOR, multipliers_from_trace};
pub use error::FloquetError;
pub use monodromy::{evaluate, evaluate_cancellable, evaluate_rounded, fused_rounding, monodromy};
pub use options::FloquetOptions;
pub use planner::{
    CALIBRATION_POINTS, CALIBRATION_ROUNDS, KernelChoice, KernelError, KernelSource, KernelTiming,
    calibrate, candidate_names, candidates, chosen_kernel, parse_kernel, set_kernel, time_kernels,
};
pub use result::FloquetResult;
pub use variational::OutOfPlane;
