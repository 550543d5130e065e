//! Many Floquet evaluations of one mode at once: the 12-dimensional system of every point
//! in a lane of [`Lanes`], so that the integrator's arithmetic runs as vector operations
//! across points.
//!
//! Each lane follows exactly the segments and steps that [`monodromy`](crate::monodromy)
//! takes for its point alone, with the same floating-point operations, so the results are
//! bitwise those of [`evaluate`](crate::evaluate) (tested): batching changes the speed,
//! never a number. A lane that finishes its point takes the next one.

use crate::{Accumulator, FloquetError, FloquetOptions, FloquetResult, Setup, Variational};
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::ode::{LaneEvent, LaneSystem, Lanes};
use kirchhoff_dynamics::planar::{Mode, PlanarOrbit};

/// Points integrated side by side.
pub const LANES: usize = 4;

impl<const B: usize> LaneSystem<12, B> for Variational {
    #[inline(always)]
    fn rhs(&self, y: &[[f64; B]; 12], dy: &mut [[f64; B]; 12]) {
        // The scalar `Variational::rhs`, lane by lane (same operations, same order),
        // written as whole-lane operations so that each is one vector instruction.
        let (pi, pk, lj) = (&y[0], &y[1], &y[2]);
        let w: [f64; B] = std::array::from_fn(|l| lj[l] * self.inv_ij);
        let dm = self.inv_mi - self.inv_mk;
        for l in 0..B {
            dy[0][l] = -self.s * w[l] * pk[l];
            dy[1][l] = self.s * w[l] * pi[l];
            dy[2][l] = self.s * dm * pi[l] * pk[l];
        }
        let a01: [f64; B] = std::array::from_fn(|l| self.a01 * pk[l]);
        let a02: [f64; B] = std::array::from_fn(|l| self.a02 * pi[l]);
        let a10: [f64; B] = std::array::from_fn(|l| self.a10 * pk[l]);
        let a12: [f64; B] = std::array::from_fn(|l| self.a12 * lj[l]);
        let a20: [f64; B] = std::array::from_fn(|l| self.a20 * pi[l]);
        let a21: [f64; B] = std::array::from_fn(|l| self.a21 * lj[l]);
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
    batch(body, mode, ratios, energy, opts, true)
}

fn batch(
    body: &Body,
    mode: Mode,
    ratios: &[f64],
    energy: f64,
    opts: &FloquetOptions,
    allow_simd: bool,
) -> Vec<Result<FloquetResult, FloquetError>> {
    let all = |e: FloquetError| ratios.iter().map(|_| Err(e.clone())).collect();
    if let Err(e) = opts.validate() {
        return all(e);
    }
    // The orbits first (a ratio outside the mode's range is that point's error), then
    // what the mode shares.
    let orbits: Vec<Result<(PlanarOrbit, PlanarOrbit), FloquetError>> = ratios
        .iter()
        .map(|&r| {
            let orbit = PlanarOrbit::new(body, mode, r, energy)?;
            let unit = if energy == 1.0 {
                orbit
            } else {
                PlanarOrbit::new(body, mode, r, 1.0)?
            };
            Ok((orbit, unit))
        })
        .collect();
    let Some(first) = orbits.iter().find_map(|o| o.as_ref().ok()) else {
        return orbits
            .into_iter()
            .map(|o| o.map(|_| unreachable!()))
            .collect();
    };
    let setup = match Setup::new(body, first.1.axes, first.1.family(), opts) {
        Ok(s) => s,
        Err(e) => {
            return orbits
                .into_iter()
                .map(|o| o.and_then(|_| Err(e.clone())))
                .collect();
        }
    };
    run_best(&setup, orbits, opts, allow_simd)
}

/// [`evaluate_batch`] on the target's baseline vector width only (no AVX2 even where
/// the CPU has it): for tests that compare the code paths.
#[doc(hidden)]
pub fn evaluate_batch_portable(
    body: &Body,
    mode: Mode,
    ratios: &[f64],
    energy: f64,
    opts: &FloquetOptions,
) -> Vec<Result<FloquetResult, FloquetError>> {
    batch(body, mode, ratios, energy, opts, false)
}

/// The lane driver compiled for the best vector extension of the CPU (AVX2 where the
/// CPU has it, checked at run time; otherwise the target's baseline, SSE2 on x86-64).
/// No FMA: the operations, and so the results, are the same on every path.
fn run_best(
    setup: &Setup,
    orbits: Vec<Result<(PlanarOrbit, PlanarOrbit), FloquetError>>,
    opts: &FloquetOptions,
    allow_simd: bool,
) -> Vec<Result<FloquetResult, FloquetError>> {
    #[cfg(target_arch = "x86_64")]
    if allow_simd && std::arch::is_x86_feature_detected!("avx2") {
        #[allow(unsafe_code)]
        // SAFETY: `run_avx2` only needs AVX2, which the CPU has (checked just above).
        return unsafe { run_avx2(setup, orbits, opts) };
    }
    run::<LANES>(setup, orbits, opts)
}

/// [`run`] with AVX2 enabled (its body is inlined here, so the stage sums and the
/// right-hand side become 256-bit operations on the four lanes).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn run_avx2(
    setup: &Setup,
    orbits: Vec<Result<(PlanarOrbit, PlanarOrbit), FloquetError>>,
    opts: &FloquetOptions,
) -> Vec<Result<FloquetResult, FloquetError>> {
    run::<LANES>(setup, orbits, opts)
}

/// The lane driver: loads points into free lanes, steps all lanes, ends and restarts
/// segments as [`monodromy`](crate::monodromy) does.
#[inline(always)]
fn run<const B: usize>(
    setup: &Setup,
    orbits: Vec<Result<(PlanarOrbit, PlanarOrbit), FloquetError>>,
    opts: &FloquetOptions,
) -> Vec<Result<FloquetResult, FloquetError>> {
    let n = orbits.len();
    let mut results: Vec<Option<Result<FloquetResult, FloquetError>>> = vec![None; n];
    let mut lanes = match Lanes::<12, B>::new(opts.ode()) {
        Ok(l) => l,
        Err(e) => return (0..n).map(|_| Err(e.clone().into())).collect(),
    };
    let growth = opts.max_segment_growth;
    let mut slots: [Option<(usize, Accumulator<'_>)>; B] = std::array::from_fn(|_| None);
    let mut pending = orbits.iter().enumerate();
    let mut events: [LaneEvent; B] = std::array::from_fn(|_| LaneEvent::Idle);
    // Starts the next segment of `acc` in lane `l`; `false` if there is none (or it
    // failed), with the point's result stored.
    let begin = |lanes: &mut Lanes<12, B>,
                 l: usize,
                 idx: usize,
                 acc: &mut Accumulator<'_>,
                 results: &mut Vec<Option<Result<FloquetResult, FloquetError>>>|
     -> bool {
        match acc.next_segment() {
            Some((t0, y0, t1)) => match lanes.start(l, t0, &y0, t1, acc.h_init) {
                Ok(()) => true,
                Err(e) => {
                    results[idx] = Some(Err(e.into()));
                    false
                }
            },
            None => false,
        }
    };
    loop {
        // Fill the free lanes.
        for l in 0..B {
            while slots[l].is_none() {
                let Some((idx, orbit)) = pending.next() else {
                    break;
                };
                let (orbit, unit) = match orbit {
                    Ok(o) => (&o.0, &o.1),
                    Err(e) => {
                        results[idx] = Some(Err(e.clone()));
                        continue;
                    }
                };
                let mut acc = Accumulator::new(setup, unit, orbit, opts);
                if begin(&mut lanes, l, idx, &mut acc, &mut results) {
                    slots[l] = Some((idx, acc));
                } else if results[idx].is_none() {
                    results[idx] = Some(Ok(acc.finish()));
                }
            }
        }
        if slots.iter().all(Option::is_none) {
            break;
        }
        lanes.step(&setup.sys, &mut events);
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
                    !begin(&mut lanes, l, *idx, acc, &mut results)
                }
                LaneEvent::Failed(e) => {
                    let (idx, _) = slots[l].as_ref().expect("a failed lane has a point");
                    results[*idx] = Some(Err(e.clone().into()));
                    true
                }
                LaneEvent::Rejected | LaneEvent::Idle => false,
            };
            if done {
                let (idx, acc) = slots[l].take().expect("a finished lane has a point");
                if results[idx].is_none() {
                    results[idx] = Some(Ok(acc.finish()));
                }
            }
        }
    }
    results
        .into_iter()
        .map(|r| r.expect("every point evaluated"))
        .collect()
}
