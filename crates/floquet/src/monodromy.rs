//! The scalar drivers: one point's monodromy, segment by segment, and what a monodromy
//! needs of the body and the mode.

use crate::accumulator::Accumulator;
use crate::symmetry::{S_REV, reversor};
use crate::variational::{Rounded, Variational};
use crate::{FloquetError, FloquetOptions, FloquetResult, OutOfPlane};
use kirchhoff_dynamics::ode::{Arith, Cancel, Control, Dop853, Fused, Never, Plain, Step};
use kirchhoff_dynamics::planar::{Mode, ModeAxes, PlanarOrbit};
use kirchhoff_dynamics::{Body, DynamicsError};

/// Floquet analysis of `mode` at `r = P·P/E = ratio` and energy `E` (computed at
/// `E = 1` and scaled: `λ ∝ √E`, `τ ∝ 1/√E`, `C` and `μ` independent of `E`).
///
/// # Example
/// The paper's body, mode `T_c` at `r = 3.9231`; the reference `Tr C = 4.23436945327177`
/// is the 30-digit Taylor-series monodromy of tests/data/floquet_reference.json.
/// ```
/// use kirchhoff_dynamics::Body;
/// use kirchhoff_dynamics::planar::Mode;
/// use kirchhoff_floquet::{FloquetOptions, Stability, evaluate};
///
/// let body = Body::paper();
/// let mode = Mode::parse("T_c", &body)?;
/// let opts = FloquetOptions::with_rtol(1e-10);
/// let res = evaluate(&body, mode, 3.9231, 1.0, &opts)?;
/// assert!((res.trace - 4.23436945327177).abs() <= 10.0 * opts.rtol * res.trace);
/// assert_eq!(res.stability, Stability::Unstable); // Tr C > 3
/// // multipliers 1, ℓ, 1/ℓ with ℓ + 1/ℓ = Tr C − 1, and μ = ln ℓ
/// let [one, l, inv] = res.multipliers;
/// assert_eq!(one, [1.0, 0.0]);
/// assert!((l[0] + inv[0] - (res.trace - 1.0)).abs() <= 1e-14 * res.trace);
/// assert!((res.mu - l[0].ln()).abs() <= 1e-14);
/// // det C = 1 and the linear first integral, to the tolerance
/// assert!(res.det_residual <= 100.0 * opts.rtol);
/// assert!(res.first_integral_drift <= 100.0 * opts.rtol);
/// // E only scales time: the same C at E = 4, half the period, twice λ
/// let at4 = evaluate(&body, mode, 3.9231, 4.0, &opts)?;
/// assert_eq!(at4.trace, res.trace);
/// assert!((at4.lambda - 2.0 * res.lambda).abs() <= 1e-14 * res.lambda);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn evaluate(
    body: &Body,
    mode: Mode,
    ratio: f64,
    energy: f64,
    opts: &FloquetOptions,
) -> Result<FloquetResult, FloquetError> {
    evaluate_cancellable(body, mode, ratio, energy, opts, &Never)
}

/// [`evaluate`], its integration polling `cancel` every
/// [`CANCEL_POLL_STEPS`](kirchhoff_dynamics::ode::CANCEL_POLL_STEPS) steps: once it asks
/// to stop, the point ends with [`FloquetError::Cancelled`] within that many steps.
/// Not cancelled, bitwise the result of `evaluate`.
pub fn evaluate_cancellable(
    body: &Body,
    mode: Mode,
    ratio: f64,
    energy: f64,
    opts: &FloquetOptions,
    cancel: &dyn Cancel,
) -> Result<FloquetResult, FloquetError> {
    opts.validate()?;
    let orbit = PlanarOrbit::new(body, mode, ratio, energy)?;
    if energy == 1.0 {
        return monodromy_rounded(body, &orbit, &orbit, opts, fused_rounding(), cancel);
    }
    // Scaling (P, L) → s(P, L), t → t/s maps solutions to solutions (DESIGN.md §1): C and
    // μ do not depend on E, τ scales like 1/√E. Integrate at E = 1, where the time and
    // momentum scales are O(1), and report the orbit at E (in the result and in errors).
    let unit = PlanarOrbit::new(body, mode, ratio, 1.0)?;
    monodromy_rounded(body, &unit, &orbit, opts, fused_rounding(), cancel)
}

/// The monodromy of a given planar orbit (see [`evaluate`]).
pub fn monodromy(
    body: &Body,
    orbit: &PlanarOrbit,
    opts: &FloquetOptions,
) -> Result<FloquetResult, FloquetError> {
    opts.validate()?;
    monodromy_rounded(body, orbit, orbit, opts, fused_rounding(), &Never)
}

/// The rounding of the integrator's sums that [`evaluate`] and
/// [`evaluate_many`](crate::evaluate_many) use on this CPU: fused (`mul_add`) where the
/// CPU has FMA in hardware ([`fused_is_fast`](kirchhoff_dynamics::ode::fused_is_fast)),
/// plain elsewhere. Both drivers choose alike, so they stay bitwise equal.
pub fn fused_rounding() -> bool {
    kirchhoff_dynamics::ode::fused_is_fast()
}

/// [`evaluate`] with the rounding forced (`fused`: `mul_add`, else two roundings), for
/// tests that compare the code paths; `fused` runs through the C library's `fma` where
/// the CPU lacks it (slow, same numbers).
#[doc(hidden)]
pub fn evaluate_rounded(
    body: &Body,
    mode: Mode,
    ratio: f64,
    energy: f64,
    opts: &FloquetOptions,
    fused: bool,
) -> Result<FloquetResult, FloquetError> {
    opts.validate()?;
    let orbit = PlanarOrbit::new(body, mode, ratio, energy)?;
    if energy == 1.0 {
        return monodromy_rounded(body, &orbit, &orbit, opts, fused, &Never);
    }
    let unit = PlanarOrbit::new(body, mode, ratio, 1.0)?;
    monodromy_rounded(body, &unit, &orbit, opts, fused, &Never)
}

/// Dispatch on the rounding: fused in a function compiled with FMA where the CPU has it.
fn monodromy_rounded(
    body: &Body,
    orbit: &PlanarOrbit,
    report: &PlanarOrbit,
    opts: &FloquetOptions,
    fused: bool,
    cancel: &dyn Cancel,
) -> Result<FloquetResult, FloquetError> {
    if !fused {
        return monodromy_with::<Plain>(body, orbit, report, opts, cancel);
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        #[allow(unsafe_code)]
        // SAFETY: `monodromy_fma` needs AVX2 and FMA, which the CPU has (checked above).
        return unsafe { monodromy_fma(body, orbit, report, opts, cancel) };
    }
    monodromy_with::<Fused>(body, orbit, report, opts, cancel)
}

/// [`monodromy_with`] `<Fused>` compiled with AVX2 and FMA (each `mul_add` one
/// instruction).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn monodromy_fma(
    body: &Body,
    orbit: &PlanarOrbit,
    report: &PlanarOrbit,
    opts: &FloquetOptions,
    cancel: &dyn Cancel,
) -> Result<FloquetResult, FloquetError> {
    monodromy_with::<Fused>(body, orbit, report, opts, cancel)
}

/// The monodromy of `orbit`, reported as that of `report` (the same orbit at another
/// energy: its period gives `λ`), the integrator's sums rounded as `F` says, polling
/// `cancel`.
#[inline(always)]
fn monodromy_with<F: Arith>(
    body: &Body,
    orbit: &PlanarOrbit,
    report: &PlanarOrbit,
    opts: &FloquetOptions,
    cancel: &dyn Cancel,
) -> Result<FloquetResult, FloquetError> {
    // (the fields are public: an orbit built by hand with a NaN period would give no
    // segment at all and C = 1, "stable")
    if !(orbit.period.is_finite() && orbit.period > 0.0) {
        return Err(DynamicsError::InvalidParameter {
            name: "period",
            value: orbit.period,
            allowed: "a finite number > 0 (an orbit from PlanarOrbit::new)",
        }
        .into());
    }
    let setup = Setup::new(body, orbit.axes, orbit.family(), opts)?;
    let mut acc = Accumulator::new(&setup, orbit, report, opts);
    run_segments::<F>(&mut acc, opts, cancel)?;
    acc.finish()
}

/// Integrates the remaining segments of `acc` one after the other on the scalar
/// integrator (the lane driver hands a point over to it when its lanes have drained:
/// [`evaluate_many`](crate::evaluate_many)), polling `cancel`.
#[inline(always)]
pub(crate) fn run_segments<F: Arith>(
    acc: &mut Accumulator<'_>,
    opts: &FloquetOptions,
    cancel: &dyn Cancel,
) -> Result<(), FloquetError> {
    let growth = opts.max_segment_growth;
    let mut ode = opts.ode();
    while let Some((t0, y0, t1)) = acc.next_segment() {
        let mut obs = |step: &Step<'_, 12>| {
            if step.y()[3..].iter().any(|v| v.abs() > growth) {
                Control::Stop
            } else {
                Control::Continue
            }
        };
        ode.h_init = acc.h_init;
        ode.max_steps = acc.segment_max_steps()?;
        let sys = Rounded::<F>(&acc.setup().sys, std::marker::PhantomData);
        let out = Dop853::new(ode)?
            .integrate_cancellable_arith::<F, _, _, _, 12>(&sys, t0, y0, t1, &mut obs, cancel)
            .map_err(|e| acc.fail(e))?;
        acc.end_segment(&out.y, out.t, out.stopped, out.stats, out.h_next);
    }
    Ok(())
}

/// What a monodromy needs of the body and the mode, shared by all orbits of the mode.
pub(crate) struct Setup {
    pub(crate) sys: Variational,
    /// `1`, `2` or `4` (see [`FloquetResult::symmetry_fold`]).
    pub(crate) fold: u32,
    /// The reversor about `τ/4`.
    pub(crate) r_sgn: [f64; 3],
}

impl Setup {
    pub(crate) fn new(
        body: &Body,
        axes: ModeAxes,
        family: kirchhoff_dynamics::planar::Family,
        opts: &FloquetOptions,
    ) -> Result<Self, FloquetError> {
        let oop = OutOfPlane::new(body, axes);
        let sys = Variational::new(body, &oop)?;
        let (r_sgn, r_parity) = match family {
            kirchhoff_dynamics::planar::Family::Tumble => ([1.0, 1.0, -1.0], [-1.0, 1.0, -1.0]),
            kirchhoff_dynamics::planar::Family::Flutter => ([1.0, -1.0, -1.0], [-1.0, -1.0, 1.0]),
        };
        let fold: u32 = if !opts.symmetry || !reversor(&oop, S_REV, [1.0, -1.0, -1.0]) {
            1
        } else if opts.quarter && reversor(&oop, r_sgn, r_parity) {
            4
        } else {
            2
        };
        Ok(Self { sys, fold, r_sgn })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An orbit built by hand with a NaN period integrated no segment and reported `C = 1`
    /// (`Tr C = 3`, stable).
    #[test]
    fn regress_monodromy_rejects_an_orbit_whose_period_is_not_a_number() {
        let b = Body::paper();
        let mode = Mode::ALL[2];
        let (lo, hi) = mode.existence(&b);
        let mut orbit = PlanarOrbit::new(&b, mode, 0.5 * (lo + hi), 1.0).unwrap();
        for period in [f64::NAN, f64::INFINITY, 0.0] {
            orbit.period = period;
            let err = monodromy(&b, &orbit, &FloquetOptions::default()).unwrap_err();
            assert!(
                matches!(
                    err,
                    FloquetError::Dynamics(DynamicsError::InvalidParameter { name: "period", .. })
                ),
                "{err}"
            );
        }
    }
}
