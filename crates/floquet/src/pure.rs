//! Pure modes (paper §3.1): eigenvalues of the 4×4 linearization computed numerically
//! (faer) next to the closed form of `kirchhoff_dynamics::pure`.

use crate::FloquetError;
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::pure::{self as closed, Complex};

/// Pure-mode stability at one `L/P`.
#[derive(Clone, Debug, PartialEq)]
pub struct PureResult {
    /// Axis 0, 1, 2 (a, b, c).
    pub axis: usize,
    /// `L₀/P₀`.
    pub ratio: f64,
    /// Closed-form eigenvalues (paper §3.1).
    pub eigenvalues: [Complex; 4],
    /// Eigenvalues of the Jacobian block by faer, sorted like `eigenvalues` is not:
    /// sorted by real part, then imaginary part.
    pub numeric_eigenvalues: [Complex; 4],
    /// Largest real part (closed form).
    pub max_re_lambda: f64,
    /// Largest distance between a closed-form eigenvalue and the nearest numeric one.
    pub closed_vs_numeric: f64,
    /// `max Re λ ≤ tol` with `tol = 1e-9·(|λ| scale)`: (marginally) stable.
    pub stable: bool,
}

/// Eigenvalues of a real 4×4 matrix by faer; an error for a matrix with non-finite
/// entries (where faer's iteration does not converge) or non-finite eigenvalues.
pub fn eigenvalues4(a: &[[f64; 4]; 4]) -> Result<[Complex; 4], FloquetError> {
    let failed = || FloquetError::Eigenvalues {
        non_finite: a.iter().flatten().filter(|v| !v.is_finite()).count(),
        max_abs: a
            .iter()
            .flatten()
            .filter(|v| v.is_finite())
            .fold(0.0f64, |m, v| m.max(v.abs())),
    };
    let m = faer::Mat::<f64>::from_fn(4, 4, |r, c| a[r][c]);
    let ev = m.eigenvalues().map_err(|_| failed())?;
    let mut out = [[0.0; 2]; 4];
    for (o, e) in out.iter_mut().zip(ev.iter()) {
        *o = [e.re, e.im];
    }
    if !out.iter().flatten().all(|v| v.is_finite()) {
        return Err(failed());
    }
    out.sort_by(|p, q| p[0].total_cmp(&q[0]).then(p[1].total_cmp(&q[1])));
    Ok(out)
}

/// Analyses the pure mode about `axis` with `L₀ = ratio·P₀` (`P₀ = p0`); an error
/// ([`FloquetError::NonFinitePure`]) where the eigenvalues are not finite: where `L₀⁴` or
/// `P₀⁴` overflows (`|L₀|`, `|P₀|` beyond about `1e77`), or for a non-finite `p0`.
pub fn analyse(body: &Body, axis: usize, ratio: f64, p0: f64) -> Result<PureResult, FloquetError> {
    let eigenvalues = closed::eigenvalues(body, axis, ratio, p0)?;
    // (the folds below skip NaN: NaN eigenvalues would give max Re λ = −∞, "stable")
    if !eigenvalues.iter().flatten().all(|v| v.is_finite()) {
        return Err(FloquetError::NonFinitePure { axis, ratio, p0 });
    }
    let numeric = eigenvalues4(&closed::linearization(body, axis, ratio, p0)?)?;
    let scale = eigenvalues
        .iter()
        .fold(0.0f64, |m, l| m.max(l[0].hypot(l[1])))
        .max(1e-300);
    let closed_vs_numeric = eigenvalues
        .iter()
        .map(|l| {
            numeric
                .iter()
                .map(|n| (l[0] - n[0]).hypot(l[1] - n[1]))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0f64, f64::max);
    let max_re = eigenvalues
        .iter()
        .fold(f64::NEG_INFINITY, |m, l| m.max(l[0]));
    Ok(PureResult {
        axis,
        ratio,
        eigenvalues,
        numeric_eigenvalues: numeric,
        max_re_lambda: max_re,
        closed_vs_numeric,
        stable: max_re <= 1e-9 * scale,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn analytic_closed_form_equals_faer() {
        let b = Body::paper();
        for axis in 0..3 {
            for k in 0..60 {
                let lp = 0.05 * k as f64;
                let r = analyse(&b, axis, lp, 2.0).unwrap();
                let scale = r
                    .eigenvalues
                    .iter()
                    .fold(1e-3f64, |m, l| m.max(l[0].hypot(l[1])));
                // a double eigenvalue (at the Krein collision) is only accurate to √eps
                assert!(
                    r.closed_vs_numeric <= 1e-7 * scale,
                    "axis {axis} L/P {lp}: {r:?}"
                );
            }
        }
    }

    #[test]
    fn paper_critical_ratio_against_numeric_eigenvalues() {
        let b = Body::paper();
        let crit = closed::paper_critical_ratio_sq(&b).unwrap().sqrt();
        let max_re_num = |lp: f64| {
            let a = closed::linearization(&b, 0, lp, 1.0).unwrap();
            eigenvalues4(&a)
                .unwrap()
                .iter()
                .fold(f64::NEG_INFINITY, |m, l| m.max(l[0]))
        };
        assert!(max_re_num(crit * 0.99) > 1e-4);
        assert!(max_re_num(crit * 1.01) < 1e-7);
    }

    /// `kirchhoff pure --ratio 1.7e308` panicked in faer ("4x4 eigenvalues converge"), and
    /// `--ratio 1e200` reported NaN eigenvalues as stable (the folds skip NaN).
    #[test]
    fn regress_pure_beyond_the_f64_range_is_an_error() {
        let b = Body::paper();
        for (ratio, p0) in [(1.7e308, 1.0), (1e200, 1.0), (1e78, 1.0), (1.0, f64::NAN)] {
            let err = analyse(&b, 0, ratio, p0).unwrap_err();
            assert!(
                matches!(err, FloquetError::NonFinitePure { axis: 0, ratio: r, .. } if r == ratio),
                "L/P {ratio:e}, P₀ {p0:e}: {err}"
            );
        }
        // just inside: L₀⁴ ≈ 1e304
        assert!(analyse(&b, 0, 1e76, 1.0).unwrap().max_re_lambda.is_finite());
    }

    #[test]
    fn regress_eigenvalues_of_a_non_finite_matrix_are_an_error() {
        let mut a = [[0.0; 4]; 4];
        a[0][1] = 2.0;
        a[1][0] = f64::NAN;
        a[2][3] = f64::INFINITY;
        assert_eq!(
            eigenvalues4(&a),
            Err(FloquetError::Eigenvalues {
                non_finite: 2,
                max_abs: 2.0
            })
        );
    }
}
