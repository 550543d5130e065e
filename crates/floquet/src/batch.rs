//! Many Floquet evaluations at once: the 12-dimensional system of every point in a lane
//! of [`Lanes`], so that the integrator's arithmetic runs as vector operations across
//! points. Points of any body and mode share the lanes (the coefficients are per lane).
//!
//! Each lane follows exactly the segments and steps that [`monodromy`](crate::monodromy())
//! takes for its point alone, with the same floating-point operations, so the results are
//! bitwise those of [`evaluate`](crate::evaluate) (tested): batching changes the speed,
//! never a number. A lane that finishes its point takes the next one.

use crate::accumulator::Accumulator;
use crate::monodromy::Setup;
use crate::variational::Variational;
use crate::{FloquetError, FloquetOptions, FloquetResult};
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::ode::{LaneEvent, LaneSystem, Lanes};
use kirchhoff_dynamics::planar::{Mode, PlanarOrbit};

/// Points integrated side by side.
pub const LANES: usize = 4;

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

/// The coefficients of [`Variational`], one per lane.
struct LaneCoeffs<const B: usize> {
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

impl<const B: usize> LaneCoeffs<B> {
    fn new() -> Self {
        Self {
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

impl<const B: usize> LaneSystem<12, B> for LaneCoeffs<B> {
    #[inline(always)]
    fn rhs(&self, y: &[[f64; B]; 12], dy: &mut [[f64; B]; 12]) {
        // The scalar `Variational::rhs`, lane by lane (same operations, same order),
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
                dy[3 + q][l] = a01[l] * f1 + a02[l] * f2;
                dy[6 + q][l] = a10[l] * f0 + a12[l] * f2;
                dy[9 + q][l] = a20[l] * f0 + a21[l] * f1;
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
    many(&points, energy, opts, true)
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
    many(points, energy, opts, true)
}

/// [`evaluate_many`] on the target's baseline vector width only (no AVX2 even where the
/// CPU has it): for tests that compare the code paths.
#[doc(hidden)]
pub fn evaluate_many_portable(
    points: &[BatchPoint<'_>],
    energy: f64,
    opts: &FloquetOptions,
) -> Vec<Result<FloquetResult, FloquetError>> {
    many(points, energy, opts, false)
}

/// A point ready for the lanes: its orbits (at `E` for the report, at `E = 1` to
/// integrate) and its mode's [`Setup`].
struct Prepared {
    orbit: PlanarOrbit,
    /// (boxed: absent in the common case `E = 1`, and the prepared points stay small)
    unit: Option<Box<PlanarOrbit>>,
    setup: usize,
}

fn many(
    points: &[BatchPoint<'_>],
    energy: f64,
    opts: &FloquetOptions,
    allow_simd: bool,
) -> Vec<Result<FloquetResult, FloquetError>> {
    if let Err(e) = opts.validate() {
        return points.iter().map(|_| Err(e.clone())).collect();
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
    run_best(&setups, &prepared, opts, allow_simd)
}

/// The lane driver compiled for the best vector extension of the CPU (AVX2 where the
/// CPU has it, checked at run time; otherwise the target's baseline, SSE2 on x86-64).
/// No FMA: the operations, and so the results, are the same on every path.
fn run_best(
    setups: &[Option<Setup>],
    prepared: &[Result<Prepared, FloquetError>],
    opts: &FloquetOptions,
    allow_simd: bool,
) -> Vec<Result<FloquetResult, FloquetError>> {
    #[cfg(target_arch = "x86_64")]
    if allow_simd && std::arch::is_x86_feature_detected!("avx2") {
        #[allow(unsafe_code)]
        // SAFETY: `run_avx2` only needs AVX2, which the CPU has (checked just above).
        return unsafe { run_avx2(setups, prepared, opts) };
    }
    run::<LANES>(setups, prepared, opts)
}

/// [`run`] with AVX2 enabled (its body is inlined here, so the stage sums and the
/// right-hand side become 256-bit operations on the four lanes).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn run_avx2(
    setups: &[Option<Setup>],
    prepared: &[Result<Prepared, FloquetError>],
    opts: &FloquetOptions,
) -> Vec<Result<FloquetResult, FloquetError>> {
    run::<LANES>(setups, prepared, opts)
}

/// The lane driver: loads points into free lanes, steps all lanes, ends and restarts
/// segments as [`monodromy`](crate::monodromy()) does.
#[inline(always)]
fn run<const B: usize>(
    setups: &[Option<Setup>],
    prepared: &[Result<Prepared, FloquetError>],
    opts: &FloquetOptions,
) -> Vec<Result<FloquetResult, FloquetError>> {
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
    let mut lanes = match Lanes::<12, B>::new(opts.ode()) {
        Ok(l) => l,
        Err(e) => return (0..n).map(|_| Err(e.clone().into())).collect(),
    };
    let growth = opts.max_segment_growth;
    let mut slots: [Option<(usize, Accumulator<'_>)>; B] = std::array::from_fn(|_| None);
    let mut pending = prepared.iter().enumerate();
    let mut coeffs = LaneCoeffs::<B>::new();
    let mut events: [LaneEvent; B] = std::array::from_fn(|_| LaneEvent::Idle);
    // Starts the next segment of `acc` in lane `l`; `false` if there is none (or it
    // failed), with the point's result stored.
    let begin = |lanes: &mut Lanes<12, B>,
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
        lanes.step(&coeffs, &mut events);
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
                    let (idx, acc) = slots[l].as_mut().expect("an active lane has a point");
                    acc.end_segment(
                        &lanes.y(l),
                        lanes.t(l),
                        grown,
                        lanes.stats(l),
                        lanes.h_next(l),
                    );
                    !begin(&mut lanes, l, *idx, acc, &mut results, &mut failed)
                }
                LaneEvent::Failed(e) => {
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
    results
}
