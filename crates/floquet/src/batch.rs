//! Many Floquet evaluations at once: the 12-dimensional system of every point in a lane
//! of [`Lanes`], so that the integrator's arithmetic runs as vector operations across
//! points. Points of any body and mode share the lanes (the coefficients are per lane).
//!
//! Each lane follows exactly the segments and steps that [`monodromy`](crate::monodromy())
//! takes for its point alone, with the same floating-point operations, so the results are
//! bitwise those of [`evaluate`](crate::evaluate) (tested): batching changes the speed,
//! never a number. A lane that finishes its point takes the next one, the longest points
//! (by period) first, so that the lanes stay full to the end of a call.
//!
//! # Code paths and the contract with one-by-one evaluation
//! The arithmetic is written once, generic over the lane count `B` and the rounding
//! [`Arith`] ([`Plain`] `a·b + c` or [`Fused`] `mul_add`), and compiled into one entry point
//! per [`Kernel`]: `#[target_feature(enable = "avx2,fma")]` (4 lanes),
//! `"avx512f,avx2,fma"` (8 lanes), `"avx2"` without FMA, and the target's baseline
//! (portable: any CPU). [`chosen_kernel`](crate::chosen_kernel) picks one at run time by
//! timing the candidates on this CPU (`planner.rs`). The fused kernels round
//! like [`evaluate`] does where the CPU has FMA ([`fused_rounding`](crate::fused_rounding));
//! the plain ones as it does where it has not. So on any machine `evaluate_many` and
//! `evaluate` are bitwise equal, and a point's result does not depend on the other points
//! of its batch, on the lane it ran in, on the lane count or on the thread count. Between
//! machines with and without FMA the results differ by rounding, and where that moves a
//! step's accept/reject decision by the integration error: tested to agree within
//! `0.1 · trace_tol` in `Tr C` (so within `10·rtol·max(1, ‖C‖, …)`), with the same class
//! away from the levels, on the zone grid and next to the separatrices
//! (tests/floquet_kernels.rs).
//!
//! # Drained lanes
//! A step of the lanes costs about as much with one busy lane as with all of them (the
//! 8-lane AVX-512 kernel took 4.5 s for one point of 10⁶ steps that the scalar driver
//! integrates in 0.85 s). So once no point is left to load and at most a quarter of the
//! lanes (at least one) are busy, a point whose segment ends integrates its remaining
//! segments on the scalar integrator with the same rounding: the same segments, steps and
//! numbers (each segment starts afresh from the closed-form orbit with the previous
//! segment's `h_next`, in a lane as in [`monodromy`](crate::monodromy())), at the cost of
//! the point's own work. A point on its work budget
//! ([`FloquetOptions::max_steps`](crate::FloquetOptions)) then costs what the budget says,
//! not the lane count times that.

use crate::accumulator::Accumulator;
use crate::monodromy::Setup;
use crate::variational::Variational;
use crate::{FloquetError, FloquetOptions, FloquetResult};
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::ode::{
    Arith, Cancel, Fused, LaneEvent, LaneSystem, Lanes, Never, OdeError, Plain,
};
use kirchhoff_dynamics::planar::{Mode, PlanarOrbit};

/// Points integrated side by side on the AVX2 and portable paths (8 with AVX-512).
pub const LANES: usize = 4;

/// Points integrated side by side on the AVX-512 path.
pub const LANES_AVX512: usize = 8;

/// A compiled lane driver: vector extension, lane count and rounding (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kernel {
    /// 4 lanes, the target's baseline (SSE2 on x86-64), plain rounding: any CPU.
    Portable,
    /// 4 lanes, baseline, fused rounding: `mul_add` through the C library's `fma` where the
    /// CPU lacks FMA instructions (slow); bitwise the numbers of [`Kernel::Avx2Fma`].
    PortableFused,
    /// 4 lanes of AVX2, plain rounding (a CPU with AVX2 but no FMA).
    Avx2,
    /// 4 lanes of AVX2 with FMA, fused rounding.
    Avx2Fma,
    /// 8 lanes of AVX-512F with FMA, fused rounding.
    Avx512,
}

impl Kernel {
    /// Every kernel, in the order above.
    pub const ALL: [Kernel; 5] = [
        Kernel::Portable,
        Kernel::PortableFused,
        Kernel::Avx2,
        Kernel::Avx2Fma,
        Kernel::Avx512,
    ];

    /// Whether its sums are fused (`mul_add`).
    pub fn fused(self) -> bool {
        matches!(
            self,
            Kernel::PortableFused | Kernel::Avx2Fma | Kernel::Avx512
        )
    }

    /// Points side by side.
    pub fn lanes(self) -> usize {
        match self {
            Kernel::Avx512 => LANES_AVX512,
            _ => LANES,
        }
    }

    /// Whether this CPU can run it (checked at run time).
    pub fn available(self) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::is_x86_feature_detected as has;
            match self {
                Kernel::Portable | Kernel::PortableFused => true,
                Kernel::Avx2 => has!("avx2"),
                Kernel::Avx2Fma => has!("avx2") && has!("fma"),
                Kernel::Avx512 => has!("avx512f") && has!("avx2") && has!("fma"),
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            matches!(self, Kernel::Portable | Kernel::PortableFused)
        }
    }

    /// The widest kernel this CPU runs whose rounding is that of
    /// [`evaluate`](crate::evaluate) here ([`fused_rounding`](crate::fused_rounding)), by
    /// CPU flags alone. Not necessarily the fastest (on AVX-512 CPUs the 8-lane kernel
    /// measured 2× slower than the 4-lane one): the batched calls use
    /// [`chosen_kernel`](crate::chosen_kernel), chosen by measurement.
    pub fn best() -> Kernel {
        if crate::fused_rounding() {
            [Kernel::Avx512, Kernel::Avx2Fma]
                .into_iter()
                .find(|k| k.available())
                .unwrap_or(Kernel::PortableFused)
        } else if Kernel::Avx2.available() {
            Kernel::Avx2
        } else {
            Kernel::Portable
        }
    }

    /// The kernel of a [`name`](Kernel::name), if it is one.
    pub fn from_name(name: &str) -> Option<Kernel> {
        Kernel::ALL.into_iter().find(|k| k.name() == name)
    }

    /// A short name (`portable`, `portable-fused`, `avx2`, `avx2-fma`, `avx512`).
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Portable => "portable",
            Kernel::PortableFused => "portable-fused",
            Kernel::Avx2 => "avx2",
            Kernel::Avx2Fma => "avx2-fma",
            Kernel::Avx512 => "avx512",
        }
    }
}

/// How full the lanes were over one call ([`evaluate_many_kernel`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Occupancy {
    /// Lane steps (calls of [`Lanes::step`]; the steps of points finished on the scalar
    /// integrator once the lanes drained are not among them).
    pub steps: u64,
    /// Sum over those steps of the lanes holding a point.
    pub busy: u64,
    /// Lanes of the kernel.
    pub lanes: u64,
}

impl Occupancy {
    /// `busy / (steps · lanes)`: 1 when every lane computed at every step.
    pub fn fraction(&self) -> f64 {
        self.busy as f64 / (self.steps * self.lanes).max(1) as f64
    }
}

/// One point of [`evaluate_many`].
#[derive(Clone, Copy, Debug)]
pub struct BatchPoint<'a> {
    /// The body.
    pub body: &'a Body,
    /// The planar mode.
    pub mode: Mode,
    /// `r = P·P/E`.
    pub ratio: f64,
}

/// The coefficients of [`Variational`], one per lane, and the rounding `F`.
struct LaneCoeffs<const B: usize, F> {
    arith: std::marker::PhantomData<F>,
    a01: [f64; B],
    a02: [f64; B],
    a10: [f64; B],
    a12: [f64; B],
    a20: [f64; B],
    a21: [f64; B],
    inv_mi: [f64; B],
    inv_mk: [f64; B],
    inv_ij: [f64; B],
    s: [f64; B],
}

impl<const B: usize, F> LaneCoeffs<B, F> {
    fn new() -> Self {
        Self {
            arith: std::marker::PhantomData,
            a01: [0.0; B],
            a02: [0.0; B],
            a10: [0.0; B],
            a12: [0.0; B],
            a20: [0.0; B],
            a21: [0.0; B],
            inv_mi: [0.0; B],
            inv_mk: [0.0; B],
            inv_ij: [0.0; B],
            s: [0.0; B],
        }
    }

    fn set(&mut self, l: usize, v: &Variational) {
        self.a01[l] = v.a01;
        self.a02[l] = v.a02;
        self.a10[l] = v.a10;
        self.a12[l] = v.a12;
        self.a20[l] = v.a20;
        self.a21[l] = v.a21;
        self.inv_mi[l] = v.inv_mi;
        self.inv_mk[l] = v.inv_mk;
        self.inv_ij[l] = v.inv_ij;
        self.s[l] = v.s;
    }
}

impl<const B: usize, F: Arith> LaneSystem<12, B> for LaneCoeffs<B, F> {
    #[inline(always)]
    fn rhs(&self, y: &[[f64; B]; 12], dy: &mut [[f64; B]; 12]) {
        // The scalar `Variational::rhs_with::<F>`, lane by lane (same operations, same order),
        // written as whole-lane operations so that each is one vector instruction.
        let (pi, pk, lj) = (&y[0], &y[1], &y[2]);
        let w: [f64; B] = std::array::from_fn(|l| lj[l] * self.inv_ij[l]);
        for l in 0..B {
            dy[0][l] = -self.s[l] * w[l] * pk[l];
            dy[1][l] = self.s[l] * w[l] * pi[l];
            dy[2][l] = self.s[l] * (self.inv_mi[l] - self.inv_mk[l]) * pi[l] * pk[l];
        }
        let a01: [f64; B] = std::array::from_fn(|l| self.a01[l] * pk[l]);
        let a02: [f64; B] = std::array::from_fn(|l| self.a02[l] * pi[l]);
        let a10: [f64; B] = std::array::from_fn(|l| self.a10[l] * pk[l]);
        let a12: [f64; B] = std::array::from_fn(|l| self.a12[l] * lj[l]);
        let a20: [f64; B] = std::array::from_fn(|l| self.a20[l] * pi[l]);
        let a21: [f64; B] = std::array::from_fn(|l| self.a21[l] * lj[l]);
        for q in 0..3 {
            for l in 0..B {
                let (f0, f1, f2) = (y[3 + q][l], y[6 + q][l], y[9 + q][l]);
                dy[3 + q][l] = F::mul_add(a01[l], f1, a02[l] * f2);
                dy[6 + q][l] = F::mul_add(a10[l], f0, a12[l] * f2);
                dy[9 + q][l] = F::mul_add(a20[l], f0, a21[l] * f1);
            }
        }
    }
}

/// [`evaluate`](crate::evaluate) at every ratio of `ratios` (one mode, one body, one
/// energy), results in the order of `ratios`; identical to calling `evaluate` on each.
pub fn evaluate_batch(
    body: &Body,
    mode: Mode,
    ratios: &[f64],
    energy: f64,
    opts: &FloquetOptions,
) -> Vec<Result<FloquetResult, FloquetError>> {
    let points: Vec<BatchPoint<'_>> = ratios
        .iter()
        .map(|&ratio| BatchPoint { body, mode, ratio })
        .collect();
    many(&points, energy, opts, crate::chosen_kernel().kernel, true).0
}

/// [`evaluate`](crate::evaluate) at every point (any bodies and modes, one energy),
/// results in the order of `points`; identical to calling `evaluate` on each.
///
/// # Example
/// Three points of the paper's body, one of them outside its mode's range:
/// ```
/// use kirchhoff_dynamics::Body;
/// use kirchhoff_dynamics::planar::Mode;
/// use kirchhoff_floquet::{BatchPoint, FloquetError, FloquetOptions, Stability};
/// use kirchhoff_floquet::{evaluate, evaluate_many};
///
/// let body = Body::paper();
/// let point = |name: &str, ratio: f64| -> Result<BatchPoint<'_>, String> {
///     Ok(BatchPoint { body: &body, mode: Mode::parse(name, &body)?, ratio })
/// };
/// let points = [point("T_c", 3.9231)?, point("T_b", 2.645517821131577)?, point("T_a", 100.0)?];
/// let opts = FloquetOptions::default();
/// let results = evaluate_many(&points, 1.0, &opts);
/// // in the order of the points (references: tests/data/floquet_reference.json)
/// assert_eq!(results[0].clone()?.stability, Stability::Unstable); // Tr C = 4.234…
/// assert_eq!(results[1].clone()?.stability, Stability::Stable); // Tr C = 2.802…
/// // a point that fails is that point's error, not the batch's
/// assert!(matches!(results[2], Err(FloquetError::Dynamics(_))));
/// // bitwise the results of `evaluate`, one by one
/// for (p, r) in points.iter().zip(&results) {
///     assert_eq!(*r, evaluate(p.body, p.mode, p.ratio, 1.0, &opts));
/// }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn evaluate_many(
    points: &[BatchPoint<'_>],
    energy: f64,
    opts: &FloquetOptions,
) -> Vec<Result<FloquetResult, FloquetError>> {
    many(points, energy, opts, crate::chosen_kernel().kernel, true).0
}

/// [`evaluate_many`], the lanes polling `cancel` every
/// [`CANCEL_POLL_STEPS`](kirchhoff_dynamics::ode::CANCEL_POLL_STEPS) steps: once it asks
/// to stop, the points in the lanes end with [`FloquetError::Cancelled`] where they are
/// and the points not yet started with the same error (0 steps), at once. Not
/// cancelled, bitwise the results of `evaluate_many`.
pub fn evaluate_many_cancellable(
    points: &[BatchPoint<'_>],
    energy: f64,
    opts: &FloquetOptions,
    cancel: &dyn Cancel,
) -> Vec<Result<FloquetResult, FloquetError>> {
    many_cancellable(
        points,
        energy,
        opts,
        crate::chosen_kernel().kernel,
        true,
        cancel,
    )
    .0
}

/// [`evaluate_many`] on the portable kernel ([`Kernel::Portable`]: baseline vector width,
/// plain rounding), bitwise [`evaluate_rounded`](crate::evaluate_rounded) with
/// `fused = false`: for tests that compare the code paths.
#[doc(hidden)]
pub fn evaluate_many_portable(
    points: &[BatchPoint<'_>],
    energy: f64,
    opts: &FloquetOptions,
) -> Vec<Result<FloquetResult, FloquetError>> {
    many(points, energy, opts, Kernel::Portable, true).0
}

/// [`evaluate_many`] on a given kernel, with the lanes' [`Occupancy`]; `None` if this CPU
/// cannot run it. For tests and benchmarks that compare the code paths.
#[doc(hidden)]
pub fn evaluate_many_kernel(
    points: &[BatchPoint<'_>],
    energy: f64,
    opts: &FloquetOptions,
    kernel: Kernel,
) -> Option<(Vec<Result<FloquetResult, FloquetError>>, Occupancy)> {
    kernel
        .available()
        .then(|| many(points, energy, opts, kernel, true))
}

/// [`evaluate_many_kernel`] with the points taken into the lanes in input order instead
/// of longest first: the same results (bitwise), for benchmarks of the lanes' occupancy.
#[doc(hidden)]
pub fn evaluate_many_kernel_in_order(
    points: &[BatchPoint<'_>],
    energy: f64,
    opts: &FloquetOptions,
    kernel: Kernel,
) -> Option<(Vec<Result<FloquetResult, FloquetError>>, Occupancy)> {
    kernel
        .available()
        .then(|| many(points, energy, opts, kernel, false))
}

/// A point ready for the lanes: its orbits (at `E` for the report, at `E = 1` to
/// integrate) and its mode's [`Setup`].
struct Prepared {
    orbit: PlanarOrbit,
    /// (boxed: absent in the common case `E = 1`, and the prepared points stay small)
    unit: Option<Box<PlanarOrbit>>,
    setup: usize,
}

/// The work of [`evaluate_many`] on `kernel` (available: checked by the callers), the
/// longest points first or in input order, never cancelled.
pub(crate) fn many(
    points: &[BatchPoint<'_>],
    energy: f64,
    opts: &FloquetOptions,
    kernel: Kernel,
    longest_first: bool,
) -> (Vec<Result<FloquetResult, FloquetError>>, Occupancy) {
    many_cancellable(points, energy, opts, kernel, longest_first, &Never)
}

/// [`many`], the lanes polling `cancel` ([`evaluate_many_cancellable`]).
fn many_cancellable(
    points: &[BatchPoint<'_>],
    energy: f64,
    opts: &FloquetOptions,
    kernel: Kernel,
    longest_first: bool,
    cancel: &dyn Cancel,
) -> (Vec<Result<FloquetResult, FloquetError>>, Occupancy) {
    if let Err(e) = opts.validate() {
        let r = points.iter().map(|_| Err(e.clone())).collect();
        return (r, Occupancy::default());
    }
    // The orbits first (a ratio outside the mode's range is that point's error, as in
    // `evaluate`), then what each (body, mode) shares, made once.
    let mut keys: Vec<(*const Body, Mode)> = Vec::new();
    let mut setups: Vec<Result<Setup, FloquetError>> = Vec::new();
    let prepared: Vec<Result<Prepared, FloquetError>> = points
        .iter()
        .map(|p| {
            let orbit = PlanarOrbit::new(p.body, p.mode, p.ratio, energy)?;
            let unit = if energy == 1.0 {
                None
            } else {
                Some(Box::new(PlanarOrbit::new(p.body, p.mode, p.ratio, 1.0)?))
            };
            let key = (p.body as *const Body, p.mode);
            let setup = match keys.iter().position(|k| *k == key) {
                Some(i) => i,
                None => {
                    keys.push(key);
                    setups.push(Setup::new(p.body, orbit.axes, orbit.family(), opts));
                    setups.len() - 1
                }
            };
            if let Err(e) = &setups[setup] {
                return Err(e.clone());
            }
            Ok(Prepared { orbit, unit, setup })
        })
        .collect();
    let setups: Vec<Option<Setup>> = setups.into_iter().map(Result::ok).collect();
    let order = schedule(&prepared, longest_first);
    run_kernel(kernel, &setups, &prepared, &order, opts, cancel)
}

/// The order in which the points enter the lanes: longest first (by the integrated
/// orbit's period, which the step count follows), so that the lanes drain on short points
/// at the end of a call, not on a long one running alone; or input order. The order
/// changes no result (each lane computes its own point).
fn schedule(prepared: &[Result<Prepared, FloquetError>], longest_first: bool) -> Vec<usize> {
    let mut order: Vec<usize> = (0..prepared.len()).collect();
    if longest_first {
        let period = |p: &Result<Prepared, FloquetError>| match p {
            Ok(p) => p.unit.as_deref().unwrap_or(&p.orbit).period,
            Err(_) => f64::INFINITY, // (no work: stored at once)
        };
        // (stable: equal periods keep their input order)
        order.sort_by(|&a, &b| period(&prepared[b]).total_cmp(&period(&prepared[a])));
    }
    order
}

type Results = (Vec<Result<FloquetResult, FloquetError>>, Occupancy);

/// Runs the lane driver compiled for `kernel`, which the CPU must be able to run.
fn run_kernel(
    kernel: Kernel,
    setups: &[Option<Setup>],
    prepared: &[Result<Prepared, FloquetError>],
    order: &[usize],
    opts: &FloquetOptions,
    cancel: &dyn Cancel,
) -> Results {
    debug_assert!(kernel.available());
    match kernel {
        Kernel::Portable => run::<LANES, Plain>(setups, prepared, order, opts, cancel),
        Kernel::PortableFused => run::<LANES, Fused>(setups, prepared, order, opts, cancel),
        #[cfg(target_arch = "x86_64")]
        #[allow(unsafe_code)]
        // SAFETY: the CPU has AVX2 (`Kernel::available`, checked by the callers).
        Kernel::Avx2 => unsafe { run_avx2(setups, prepared, order, opts, cancel) },
        #[cfg(target_arch = "x86_64")]
        #[allow(unsafe_code)]
        // SAFETY: the CPU has AVX2 and FMA (`Kernel::available`).
        Kernel::Avx2Fma => unsafe { run_avx2_fma(setups, prepared, order, opts, cancel) },
        #[cfg(target_arch = "x86_64")]
        #[allow(unsafe_code)]
        // SAFETY: the CPU has AVX-512F, AVX2 and FMA (`Kernel::available`).
        Kernel::Avx512 => unsafe { run_avx512(setups, prepared, order, opts, cancel) },
        #[cfg(not(target_arch = "x86_64"))]
        _ => unreachable!("only the portable kernels are available off x86-64"),
    }
}

/// [`run`] with AVX2 (its body is inlined here, so the stage sums and the right-hand side
/// become 256-bit operations on the four lanes), plain rounding.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn run_avx2(
    setups: &[Option<Setup>],
    prepared: &[Result<Prepared, FloquetError>],
    order: &[usize],
    opts: &FloquetOptions,
    cancel: &dyn Cancel,
) -> Results {
    run::<LANES, Plain>(setups, prepared, order, opts, cancel)
}

/// [`run`] with AVX2 and FMA: four lanes, every `mul_add` one `vfmadd` instruction.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn run_avx2_fma(
    setups: &[Option<Setup>],
    prepared: &[Result<Prepared, FloquetError>],
    order: &[usize],
    opts: &FloquetOptions,
    cancel: &dyn Cancel,
) -> Results {
    run::<LANES, Fused>(setups, prepared, order, opts, cancel)
}

/// [`run`] with AVX-512F: eight lanes in one 512-bit register per component.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
fn run_avx512(
    setups: &[Option<Setup>],
    prepared: &[Result<Prepared, FloquetError>],
    order: &[usize],
    opts: &FloquetOptions,
    cancel: &dyn Cancel,
) -> Results {
    run::<LANES_AVX512, Fused>(setups, prepared, order, opts, cancel)
}

/// The lane driver: loads points into free lanes, steps all lanes, ends and restarts
/// segments as [`monodromy`](crate::monodromy()) does.
#[inline(always)]
fn run<const B: usize, F: Arith>(
    setups: &[Option<Setup>],
    prepared: &[Result<Prepared, FloquetError>],
    order: &[usize],
    opts: &FloquetOptions,
    cancel: &dyn Cancel,
) -> Results {
    let n = prepared.len();
    // Results go straight to their place (no second pass that moves every result);
    // `failed[i]` marks a point whose error is already stored.
    let unevaluated = FloquetError::InvalidOption {
        name: "unevaluated point",
        value: f64::NAN,
        allowed: "(internal)",
    };
    let mut results: Vec<Result<FloquetResult, FloquetError>> =
        (0..n).map(|_| Err(unevaluated.clone())).collect();
    let mut failed = vec![false; n];
    let mut lanes = match Lanes::<12, B, F>::new(opts.ode()) {
        Ok(l) => l,
        Err(e) => {
            let r = (0..n).map(|_| Err(e.clone().into())).collect();
            return (r, Occupancy::default());
        }
    };
    let mut occupancy = Occupancy {
        lanes: B as u64,
        ..Occupancy::default()
    };
    let growth = opts.max_segment_growth;
    let mut slots: [Option<(usize, Accumulator<'_>)>; B] = std::array::from_fn(|_| None);
    let mut pending = order.iter().map(|&i| (i, &prepared[i])).peekable();
    // Busy lanes at or below which, with no point left to load, a point whose segment
    // ends finishes on the scalar integrator (module docs: "Drained lanes").
    let drained = (B / 4).max(1);
    let mut coeffs = LaneCoeffs::<B, F>::new();
    let mut events: [LaneEvent; B] = std::array::from_fn(|_| LaneEvent::Idle);
    // Set once `cancel` stopped the lanes: the points not started are cancelled too.
    let mut cancelled = false;
    // Starts the next segment of `acc` in lane `l`; `false` if there is none (or it
    // failed), with the point's result stored.
    let begin = |lanes: &mut Lanes<12, B, F>,
                 l: usize,
                 idx: usize,
                 acc: &mut Accumulator<'_>,
                 results: &mut Vec<Result<FloquetResult, FloquetError>>,
                 failed: &mut Vec<bool>|
     -> bool {
        let Some((t0, y0, t1)) = acc.next_segment() else {
            return false;
        };
        let started = acc.segment_max_steps().and_then(|max_steps| {
            lanes
                .start(l, t0, &y0, t1, acc.h_init)
                .map_err(|e| acc.fail(e))?;
            lanes.limit_steps(l, max_steps);
            Ok(())
        });
        match started {
            Ok(()) => true,
            Err(e) => {
                results[idx] = Err(e);
                failed[idx] = true;
                false
            }
        }
    };
    loop {
        // Fill the free lanes.
        for l in 0..B {
            while slots[l].is_none() {
                let Some((idx, orbit)) = pending.next() else {
                    break;
                };
                let p = match orbit {
                    Ok(p) => p,
                    Err(e) => {
                        results[idx] = Err(e.clone());
                        continue;
                    }
                };
                let setup = setups[p.setup].as_ref().expect("points with a setup");
                coeffs.set(l, &setup.sys);
                let unit = p.unit.as_deref().unwrap_or(&p.orbit);
                let mut acc = Accumulator::new(setup, unit, &p.orbit, opts);
                if cancelled {
                    results[idx] = Err(acc.cancelled(acc.t(), 0));
                    continue;
                }
                if begin(&mut lanes, l, idx, &mut acc, &mut results, &mut failed) {
                    slots[l] = Some((idx, acc));
                } else if !failed[idx] {
                    results[idx] = acc.finish();
                }
            }
        }
        if slots.iter().all(Option::is_none) {
            break;
        }
        occupancy.steps += 1;
        occupancy.busy += slots.iter().filter(|s| s.is_some()).count() as u64;
        lanes.step_cancellable(&coeffs, &mut events, cancel);
        for l in 0..B {
            let done = match &events[l] {
                LaneEvent::Accepted { last } => {
                    let grown = (3..12).any(|i| lanes.y_at(i, l).abs() > growth);
                    if !(grown || *last) {
                        continue;
                    }
                    if !*last {
                        lanes.stop(l);
                    }
                    let busy = slots.iter().filter(|s| s.is_some()).count();
                    let (idx, acc) = slots[l].as_mut().expect("an active lane has a point");
                    acc.end_segment(
                        &lanes.y(l),
                        lanes.t(l),
                        grown,
                        lanes.stats(l),
                        lanes.h_next(l),
                    );
                    if pending.peek().is_none() && busy <= drained {
                        // (the same segments, steps and numbers as in a lane)
                        if let Err(e) = crate::monodromy::run_segments::<F>(acc, opts, cancel) {
                            cancelled |= matches!(e, FloquetError::Cancelled { .. });
                            results[*idx] = Err(e);
                            failed[*idx] = true;
                        }
                        true
                    } else {
                        !begin(&mut lanes, l, *idx, acc, &mut results, &mut failed)
                    }
                }
                LaneEvent::Failed(e) => {
                    cancelled |= matches!(e, OdeError::Cancelled { .. });
                    let (idx, acc) = slots[l].as_ref().expect("a failed lane has a point");
                    results[*idx] = Err(acc.fail(e.clone()));
                    failed[*idx] = true;
                    true
                }
                LaneEvent::Rejected | LaneEvent::Idle => false,
            };
            if done {
                let (idx, acc) = slots[l].take().expect("a finished lane has a point");
                if !failed[idx] {
                    results[idx] = acc.finish();
                }
            }
        }
    }
    (results, occupancy)
}
