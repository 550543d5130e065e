//! Choosing the batched [`Kernel`] by measurement, as FFTW's planner does.
//!
//! CPU flags say which kernels a CPU *can* run, not which is fastest: on an AMD Zen 4
//! (AVX-512) the 8-lane kernel measured 6.7–7.7 µs a point against 3.0–3.2 µs for the
//! 4-lane AVX2+FMA kernel (DESIGN.md §9, issue 26), although the flags rank it first.
//! So the kernel that [`evaluate_many`](crate::evaluate_many) and
//! [`evaluate_batch`](crate::evaluate_batch) use is chosen once per process, the first
//! time either runs: every [candidate](candidates) (available on this CPU, with the
//! rounding of [`evaluate`](crate::evaluate) here) is timed on a fixed set of
//! [`CALIBRATION_POINTS`] points of the paper's body, interleaved over
//! [`CALIBRATION_ROUNDS`] rounds, and the one with the smallest median time per point
//! wins. That costs a few milliseconds, once (about 0.3 ms a kernel and round on an AVX2
//! CPU), so nothing is cached on disk.
//!
//! The choice never changes a number: the candidates round alike, and kernels that round
//! alike are bitwise equal (tests/floquet_kernels.rs). It changes only the speed.
//! [`set_kernel`] overrides it (the CLI's `--kernel` and `KIRCHHOFF_KERNEL`, the Python
//! module's `set_kernel`), and [`chosen_kernel`] says what was chosen and how, for the
//! tables' provenance.

use crate::FloquetOptions;
use crate::batch::{BatchPoint, Kernel, many};
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;
use std::sync::OnceLock;
use std::time::Instant;

/// Points of the calibration set: eight of each mode of the paper's body, spread over
/// the middle of each mode's range (periods of the ordinary points, away from the
/// separatrix), so a batch fills the lanes as a sweep's batches do.
pub const CALIBRATION_POINTS: usize = 48;

/// Timed rounds of each candidate (interleaved, so a drift of the machine's speed reaches
/// every candidate alike); the median is compared.
pub const CALIBRATION_ROUNDS: usize = 5;

/// How the kernel in use was chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum KernelSource {
    /// This CPU has one candidate only: nothing to time.
    Only,
    /// Timed on the calibration set; the fastest median.
    Measured,
    /// Set by the caller ([`set_kernel`]).
    Override,
}

impl KernelSource {
    /// A short name (`only`, `measured`, `override`).
    pub fn name(self) -> &'static str {
        match self {
            KernelSource::Only => "only",
            KernelSource::Measured => "measured",
            KernelSource::Override => "override",
        }
    }
}

/// One candidate's measurement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KernelTiming {
    /// The kernel.
    pub kernel: Kernel,
    /// Median over the rounds of the time per point, in nanoseconds.
    pub ns_per_point: f64,
}

/// The kernel in use and how it was chosen.
#[derive(Clone, Debug, PartialEq)]
pub struct KernelChoice {
    /// The kernel every batched call runs.
    pub kernel: Kernel,
    /// How it was chosen.
    pub source: KernelSource,
    /// The candidates' measurements (empty unless [`KernelSource::Measured`]), in the
    /// order of [`candidates`].
    pub timings: Vec<KernelTiming>,
}

/// The kernels that may serve [`evaluate_many`](crate::evaluate_many) on this CPU: those
/// it can run whose rounding is that of [`evaluate`](crate::evaluate) here
/// ([`fused_rounding`](crate::fused_rounding)), so that batching stays bitwise equal to
/// one-by-one evaluation. [`Kernel::PortableFused`] (the C library's `fma`, slow) is a
/// candidate only where no hardware kernel rounds fused.
pub fn candidates() -> Vec<Kernel> {
    let fused = crate::fused_rounding();
    let hardware_fused = Kernel::ALL
        .iter()
        .any(|&k| k.available() && k.fused() && k != Kernel::PortableFused);
    Kernel::ALL
        .into_iter()
        .filter(|&k| k.available() && k.fused() == fused)
        .filter(|&k| !(k == Kernel::PortableFused && hardware_fused))
        .collect()
}

/// The calibration points' ratios for one mode of `body`: eight, at fractions
/// 0.10, 0.21, …, 0.87 of the mode's range (`r = lo + f·(hi − lo)`).
fn calibration_ratios(body: &Body, mode: Mode) -> impl Iterator<Item = f64> {
    let (lo, hi) = mode.existence(body);
    let n = CALIBRATION_POINTS / Mode::ALL.len();
    (0..n).map(move |q| lo + (0.10 + 0.11 * q as f64) * (hi - lo))
}

/// Times each of `kernels` (each must be available) on the calibration set, interleaved
/// over [`CALIBRATION_ROUNDS`] rounds after one untimed warm-up round, and returns the
/// medians per point in the order of `kernels`.
pub fn time_kernels(kernels: &[Kernel]) -> Vec<KernelTiming> {
    let body = Body::paper();
    let points: Vec<BatchPoint<'_>> = Mode::ALL
        .iter()
        .flat_map(|&mode| calibration_ratios(&body, mode).map(move |ratio| (mode, ratio)))
        .map(|(mode, ratio)| BatchPoint {
            body: &body,
            mode,
            ratio,
        })
        .collect();
    let opts = FloquetOptions::default();
    let mut times: Vec<Vec<f64>> = vec![Vec::with_capacity(CALIBRATION_ROUNDS); kernels.len()];
    for round in 0..=CALIBRATION_ROUNDS {
        for (k, &kernel) in kernels.iter().enumerate() {
            debug_assert!(kernel.available());
            let t0 = Instant::now();
            let out = many(&points, 1.0, &opts, kernel, true);
            let dt = t0.elapsed().as_secs_f64();
            std::hint::black_box(out);
            if round > 0 {
                times[k].push(dt * 1e9 / points.len() as f64);
            }
        }
    }
    kernels
        .iter()
        .zip(times)
        .map(|(&kernel, mut t)| {
            t.sort_by(f64::total_cmp);
            KernelTiming {
                kernel,
                ns_per_point: t[t.len() / 2],
            }
        })
        .collect()
}

/// The choice by measurement among [`candidates`] (module docs).
pub fn calibrate() -> KernelChoice {
    let cands = candidates();
    if cands.len() == 1 {
        return KernelChoice {
            kernel: cands[0],
            source: KernelSource::Only,
            timings: Vec::new(),
        };
    }
    let timings = time_kernels(&cands);
    // (ties go to the earlier candidate; `candidates` lists the narrower kernels first)
    let best = timings
        .iter()
        .min_by(|a, b| a.ns_per_point.total_cmp(&b.ns_per_point))
        .map(|t| t.kernel)
        .unwrap_or(cands[0]);
    KernelChoice {
        kernel: best,
        source: KernelSource::Measured,
        timings,
    }
}

static CHOICE: OnceLock<KernelChoice> = OnceLock::new();

/// The kernel of every batched call in this process: chosen by [`calibrate`] on first
/// use unless [`set_kernel`] chose it before.
pub fn chosen_kernel() -> &'static KernelChoice {
    CHOICE.get_or_init(calibrate)
}

/// Why [`set_kernel`] refused a kernel.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum KernelError {
    /// Not a kernel's name.
    #[error("unknown kernel `{name}` (allowed: {allowed})")]
    Unknown {
        /// The name given.
        name: String,
        /// The candidates' names on this CPU.
        allowed: String,
    },
    /// A kernel this CPU cannot run, or whose rounding differs from one-by-one evaluation.
    #[error("kernel `{name}` cannot serve this CPU (allowed here: {allowed})")]
    NotACandidate {
        /// The name given.
        name: String,
        /// The candidates' names on this CPU.
        allowed: String,
    },
    /// The kernel was already chosen (a batched call ran, or `set_kernel` was called with
    /// another kernel).
    #[error("the kernel is already chosen ({chosen}); set it before the first batched call")]
    AlreadyChosen {
        /// The kernel in use.
        chosen: &'static str,
    },
}

/// The candidates' names on this CPU, comma-separated (for messages).
pub fn candidate_names() -> String {
    candidates()
        .iter()
        .map(|k| k.name())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Parses a kernel name and checks that it is a [candidate](candidates) here.
pub fn parse_kernel(name: &str) -> Result<Kernel, KernelError> {
    let kernel = Kernel::from_name(name).ok_or_else(|| KernelError::Unknown {
        name: name.to_string(),
        allowed: candidate_names(),
    })?;
    if !candidates().contains(&kernel) {
        return Err(KernelError::NotACandidate {
            name: name.to_string(),
            allowed: candidate_names(),
        });
    }
    Ok(kernel)
}

/// Fixes the kernel of every batched call in this process (before the first one; calling
/// it again with the same kernel is allowed). The kernel must be a [candidate](candidates).
pub fn set_kernel(kernel: Kernel) -> Result<&'static KernelChoice, KernelError> {
    if !candidates().contains(&kernel) {
        return Err(KernelError::NotACandidate {
            name: kernel.name().to_string(),
            allowed: candidate_names(),
        });
    }
    let choice = CHOICE.get_or_init(|| KernelChoice {
        kernel,
        source: KernelSource::Override,
        timings: Vec::new(),
    });
    if choice.kernel != kernel {
        return Err(KernelError::AlreadyChosen {
            chosen: choice.kernel.name(),
        });
    }
    Ok(choice)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn candidates_round_like_evaluate_and_run_here() {
        let c = candidates();
        assert!(!c.is_empty());
        for k in &c {
            assert!(k.available(), "{k:?}");
            assert_eq!(k.fused(), crate::fused_rounding(), "{k:?}");
        }
    }

    #[test]
    fn names_round_trip() {
        for k in Kernel::ALL {
            assert_eq!(Kernel::from_name(k.name()), Some(k));
        }
        assert_eq!(Kernel::from_name("avx3"), None);
    }

    #[test]
    fn parse_rejects_unknown_and_foreign_kernels() {
        let e = parse_kernel("avx3").unwrap_err();
        assert!(matches!(e, KernelError::Unknown { .. }), "{e}");
        assert!(e.to_string().contains(&candidate_names()), "{e}");
        // a kernel whose rounding is not evaluate's here is no candidate
        let foreign = if crate::fused_rounding() {
            Kernel::Portable
        } else {
            Kernel::PortableFused
        };
        let e = parse_kernel(foreign.name()).unwrap_err();
        assert!(matches!(e, KernelError::NotACandidate { .. }), "{e}");
    }

    #[test]
    fn timing_measures_every_candidate() {
        let c = candidates();
        let t = time_kernels(&c);
        assert_eq!(t.len(), c.len());
        for (t, k) in t.iter().zip(&c) {
            assert_eq!(t.kernel, *k);
            assert!(t.ns_per_point.is_finite() && t.ns_per_point > 0.0, "{t:?}");
        }
    }

    #[test]
    fn calibration_points_are_in_range() {
        let body = Body::paper();
        for mode in Mode::ALL {
            let (lo, hi) = mode.existence(&body);
            let r: Vec<f64> = calibration_ratios(&body, mode).collect();
            assert_eq!(r.len(), CALIBRATION_POINTS / 6);
            assert!(r.iter().all(|&x| x > lo && x < hi), "{mode:?} {r:?}");
        }
    }
}
