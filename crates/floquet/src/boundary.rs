//! Stability boundaries of planar modes: where `Tr C` crosses 3 (real pair leaves the
//! unit circle through +1) or −1 (through −1), located in `r` by the shared Brent routine
//! of `kirchhoff_dynamics::roots`. The closed-form limits (existence `2M_k`,
//! tumble/flutter transition `2M_i`) come from `Mode::existence` and `Mode::transition`.

use crate::{FloquetError, FloquetOptions, evaluate};
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;

/// A located crossing of `Tr C = level`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// `r` of the crossing.
    pub ratio: f64,
    /// The trace level, 3 or −1.
    pub level: f64,
    /// Final bracket width in `r`.
    pub bracket: f64,
    /// Function evaluations used.
    pub evaluations: u32,
}

impl Crossing {
    /// The crossing at Brent's `root` of `Tr C − level`, its evaluations counting the two
    /// at the bracket's ends (as [`find_crossing`] evaluates them before the search).
    pub fn from_root(root: kirchhoff_dynamics::roots::Root, level: f64) -> Self {
        Self {
            ratio: root.x,
            level,
            bracket: root.bracket,
            evaluations: root.evaluations + 2,
        }
    }
}

/// `Tr C − level` at `r` (energy 1: `Tr C` is scale invariant, DESIGN.md §1).
pub fn trace_minus(
    body: &Body,
    mode: Mode,
    ratio: f64,
    level: f64,
    opts: &FloquetOptions,
) -> Result<f64, FloquetError> {
    Ok(excess(&evaluate(body, mode, ratio, 1.0, opts)?, level))
}

/// `Tr C − level` of an evaluation ([`trace_minus`] of a result at hand, e.g. from the
/// batched [`evaluate_many`](crate::evaluate_many)): beyond the f64 range, `±f64::MAX`
/// with the trace's sign.
pub fn excess(res: &crate::FloquetResult, level: f64) -> f64 {
    // beyond the f64 range the sign is what matters
    if res.log_scale > 0.0 {
        res.monodromy
            .iter()
            .enumerate()
            .map(|(n, r)| r[n])
            .sum::<f64>()
            .signum()
            * f64::MAX
    } else {
        res.trace - level
    }
}

/// Finds the crossing of `Tr C = level` in `[lo, hi]` by Brent's method to `r_tol`
/// (absolute, in `r`, finite and `>= 0`). The bracket must have a sign change.
pub fn find_crossing(
    body: &Body,
    mode: Mode,
    level: f64,
    lo: f64,
    hi: f64,
    r_tol: f64,
    opts: &FloquetOptions,
) -> Result<Crossing, FloquetError> {
    if !(r_tol >= 0.0 && r_tol.is_finite()) {
        // (a NaN tolerance never converges: 200 evaluations, then the last iterate)
        return Err(FloquetError::InvalidOption {
            name: "r_tol",
            value: r_tol,
            allowed: "a finite number >= 0",
        });
    }
    let f = |r: f64| trace_minus(body, mode, r, level, opts);
    let (fa, fb) = (f(lo)?, f(hi)?);
    if fa != 0.0 && fb != 0.0 && fa.signum() == fb.signum() {
        return Err(FloquetError::NoBracket {
            level,
            lo,
            hi,
            f_lo: fa,
            f_hi: fb,
        });
    }
    let root = kirchhoff_dynamics::roots::brent(f, lo, fa, hi, fb, r_tol)?;
    Ok(Crossing::from_root(root, level))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A NaN tolerance ran Brent's 200 iterations (200 Floquet evaluations) and returned
    /// the last iterate as a crossing.
    #[test]
    fn regress_find_crossing_rejects_a_tolerance_that_is_not_a_number() {
        let b = Body::paper();
        let mode = Mode::ALL[2];
        let (lo, hi) = mode.existence(&b);
        let (lo, hi) = (lo + 0.25 * (hi - lo), lo + 0.75 * (hi - lo));
        for r_tol in [f64::NAN, -1e-9, f64::INFINITY] {
            let err = find_crossing(&b, mode, 3.0, lo, hi, r_tol, &FloquetOptions::default())
                .unwrap_err();
            assert!(
                matches!(err, FloquetError::InvalidOption { name: "r_tol", .. }),
                "{err}"
            );
        }
    }
}
