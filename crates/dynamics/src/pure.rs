//! Pure modes (paper §3.1, after Holmes et al. 1998): steady translation and rotation
//! along one principal axis `x`, `P = P₀ e_x`, `L = L₀ e_x`: fixed points of the
//! Kirchhoff equations for a body with diagonal tensors and `S = 0`.
//!
//! Linearized about the fixed point, the perturbation `(p_y, p_z, l_y, l_z)` with
//! `(x, y, z)` a cyclic permutation of `(a, b, c)` obeys a 4×4 system (paper eq.
//! pureperturb for `x = a`), whose characteristic polynomial is
//! `λ⁴ + 2c₂λ² + c₀` with `c₀`, `c₂` in closed form (paper §3.1):
//! `λ = ±√(−c₂ ± √(c₂² − c₀))`. The paper's critical ratio for the `a` axis
//! is [`paper_critical_ratio_sq`].

use crate::{Body, DynamicsError};

/// A complex number as `[re, im]`.
pub type Complex = [f64; 2];

/// The cyclic axis triple `(x, y, z)` for a pure mode about `axis`.
fn triple(axis: usize) -> (usize, usize, usize) {
    (axis, (axis + 1) % 3, (axis + 2) % 3)
}

fn check(body: &Body, axis: usize, l_over_p: f64) -> Result<(), DynamicsError> {
    if !body.is_diagonal() {
        return Err(DynamicsError::UnsupportedBody(
            "pure modes need diagonal M and I and S = 0".into(),
        ));
    }
    if axis > 2 {
        return Err(DynamicsError::InvalidParameter {
            name: "axis",
            value: axis as f64,
            allowed: "a, b or c",
        });
    }
    if !l_over_p.is_finite() {
        return Err(DynamicsError::InvalidParameter {
            name: "ratio",
            value: l_over_p,
            allowed: "a finite number (L/P)",
        });
    }
    Ok(())
}

/// The coefficients `(c₀, c₂)` of the characteristic polynomial `λ⁴ + 2c₂λ² + c₀` of the
/// pure mode about `axis` with `L₀ = (L/P)·P₀` (paper §3.1, cyclically permuted).
/// Errors as [`eigenvalues`] (an axis other than 0, 1, 2, a body that is not diagonal,
/// a non-finite `L/P`).
pub fn characteristic_coefficients(
    body: &Body,
    axis: usize,
    l_over_p: f64,
    p0: f64,
) -> Result<(f64, f64), DynamicsError> {
    check(body, axis, l_over_p)?;
    let (x, y, z) = triple(axis);
    let (m, i) = (body.m_diag(), body.i_diag());
    let l0 = l_over_p * p0;
    let (l2, p2) = (l0 * l0, p0 * p0);
    let c0 = -1.0 / (i[y] * i[z])
        * ((i[x] - i[y]) / (i[x] * i[x]) * l2 + (m[x] - m[y]) / (m[x] * m[y]) * p2)
        * ((i[z] - i[x]) / (i[x] * i[x]) * l2 + (m[z] - m[x]) / (m[z] * m[x]) * p2);
    let two_c2 = 1.0 / (i[x] * i[x]) * (1.0 - (i[x] / i[y] - 1.0) * (1.0 - i[x] / i[z])) * l2
        + ((m[x] - m[y]) / (m[x] * m[y] * i[z]) - (m[z] - m[x]) / (m[z] * m[x] * i[y])) * p2;
    Ok((c0, 0.5 * two_c2))
}

/// Principal square root of a complex number.
fn csqrt([re, im]: Complex) -> Complex {
    let r = re.hypot(im);
    let a = ((r + re.abs()) * 0.5).sqrt();
    if a == 0.0 {
        return [0.0, 0.0];
    }
    if re >= 0.0 {
        [a, im / (2.0 * a)]
    } else {
        [im.abs() / (2.0 * a), a.copysign(im)]
    }
}

/// The four eigenvalues `λ = ±√(−c₂ ± √(c₂² − c₀))` in closed form.
pub fn eigenvalues(
    body: &Body,
    axis: usize,
    l_over_p: f64,
    p0: f64,
) -> Result<[Complex; 4], DynamicsError> {
    let (c0, c2) = characteristic_coefficients(body, axis, l_over_p, p0)?;
    let d = csqrt([c2 * c2 - c0, 0.0]);
    let s1 = csqrt([-c2 + d[0], d[1]]);
    let s2 = csqrt([-c2 - d[0], -d[1]]);
    Ok([s1, [-s1[0], -s1[1]], s2, [-s2[0], -s2[1]]])
}

/// The largest real part of the eigenvalues (closed form).
pub fn max_re_lambda(
    body: &Body,
    axis: usize,
    l_over_p: f64,
    p0: f64,
) -> Result<f64, DynamicsError> {
    Ok(eigenvalues(body, axis, l_over_p, p0)?
        .iter()
        .fold(f64::NEG_INFINITY, |a, l| a.max(l[0])))
}

/// The 4×4 linearization about the pure mode, rows and columns `(p_y, p_z, l_y, l_z)`,
/// taken from the Jacobian of the full equations ([`Body::jacobian`]); for `axis = a`
/// it is the paper's eq. pureperturb.
pub fn linearization(
    body: &Body,
    axis: usize,
    l_over_p: f64,
    p0: f64,
) -> Result<[[f64; 4]; 4], DynamicsError> {
    check(body, axis, l_over_p)?;
    let (x, y, z) = triple(axis);
    let mut state = [0.0; 6];
    state[x] = p0;
    state[3 + x] = l_over_p * p0;
    let jac = body.jacobian(&state);
    let idx = [y, z, 3 + y, 3 + z];
    let mut a = [[0.0; 4]; 4];
    for r in 0..4 {
        for c in 0..4 {
            a[r][c] = jac[idx[r]][idx[c]];
        }
    }
    Ok(a)
}

/// The paper's critical `(L_a/P_a)²` for the `a`-axis pure mode (§3.1): unstable below,
/// (marginally) stable above. Returns `None` where the formula's square root is not real.
pub fn paper_critical_ratio_sq(body: &Body) -> Option<f64> {
    let (m, i) = (body.m_diag(), body.i_diag());
    let f1 = -(1.0 / m[1] - 1.0 / m[0]) * (2.0 - i[0] / i[2])
        - (1.0 / m[0] - 1.0 / m[2]) * (i[0] / i[1] - 2.0);
    let f2 = -(1.0 / m[1] - 1.0 / m[0]) * i[0] / i[2] - (1.0 / m[0] - 1.0 / m[2]) * i[0] / i[1];
    let q = 1.0 - (f2 / f1).powi(2);
    (q >= 0.0).then(|| i[1] * i[2] / (i[1] + i[2] - i[0]) * (1.0 + q.sqrt()) * f1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::assert_close;

    /// Characteristic polynomial of a 4×4 matrix: coefficients of λ⁴ + e1 λ³ + e2 λ² + e3 λ + e4
    /// from the principal minors (Faddeev–LeVerrier by hand).
    fn charpoly(a: &[[f64; 4]; 4]) -> [f64; 4] {
        let mul = |x: &[[f64; 4]; 4], y: &[[f64; 4]; 4]| {
            let mut o = [[0.0; 4]; 4];
            for r in 0..4 {
                for c in 0..4 {
                    o[r][c] = (0..4).map(|q| x[r][q] * y[q][c]).sum();
                }
            }
            o
        };
        let tr = |x: &[[f64; 4]; 4]| (0..4).map(|n| x[n][n]).sum::<f64>();
        let a2 = mul(a, a);
        let a3 = mul(&a2, a);
        let a4 = mul(&a3, a);
        let (p1, p2, p3, p4) = (tr(a), tr(&a2), tr(&a3), tr(&a4));
        // Newton's identities
        let e1 = p1;
        let e2 = (e1 * p1 - p2) / 2.0;
        let e3 = (e2 * p1 - e1 * p2 + p3) / 3.0;
        let e4 = (e3 * p1 - e2 * p2 + e1 * p3 - p4) / 4.0;
        [-e1, e2, -e3, e4]
    }

    #[test]
    fn analytic_closed_form_matches_jacobian_charpoly() {
        let b = Body::paper();
        for axis in 0..3 {
            for lp in [0.0, 0.1, 1.0 / 3.0, 0.5, 0.8, 2.0] {
                let a = linearization(&b, axis, lp, 1.7).unwrap();
                let cp = charpoly(&a);
                let (c0, c2) = characteristic_coefficients(&b, axis, lp, 1.7).unwrap();
                let scale = 1.0 + c0.abs() + c2.abs();
                assert!(cp[0].abs() < 1e-13 * scale && cp[2].abs() < 1e-13 * scale);
                assert_close(cp[1], 2.0 * c2, 1e-12, 1e-14 * scale);
                assert_close(cp[3], c0, 1e-12, 1e-14 * scale);
                // every closed-form eigenvalue is a root of the characteristic polynomial
                for l in eigenvalues(&b, axis, lp, 1.7).unwrap() {
                    let l2 = [l[0] * l[0] - l[1] * l[1], 2.0 * l[0] * l[1]];
                    let l4 = [l2[0] * l2[0] - l2[1] * l2[1], 2.0 * l2[0] * l2[1]];
                    let v = [l4[0] + 2.0 * c2 * l2[0] + c0, l4[1] + 2.0 * c2 * l2[1]];
                    assert!(v[0].hypot(v[1]) < 1e-12 * scale, "residual {v:?}");
                }
            }
        }
    }

    #[test]
    fn paper_pureperturb_matrix_a_axis() {
        // paper eq. pureperturb, rows/cols (p_b, p_c, l_b, l_c)
        let b = Body::paper();
        let (m, i) = (b.m_diag(), b.i_diag());
        let (p, l) = (3.0, 1.0);
        let paper = [
            [0.0, l / i[0], 0.0, -p / i[2]],
            [-l / i[0], 0.0, p / i[1], 0.0],
            [
                0.0,
                (1.0 / m[0] - 1.0 / m[2]) * p,
                0.0,
                (1.0 / i[0] - 1.0 / i[2]) * l,
            ],
            [
                (1.0 / m[1] - 1.0 / m[0]) * p,
                0.0,
                (1.0 / i[1] - 1.0 / i[0]) * l,
                0.0,
            ],
        ];
        let a = linearization(&b, 0, l / p, p).unwrap();
        for r in 0..4 {
            for c in 0..4 {
                assert_close(a[r][c], paper[r][c], 1e-15, 1e-15);
            }
        }
    }

    #[test]
    fn paper_stability_claims() {
        let b = Body::paper();
        // b-axis: always unstable; c-axis: always (marginally) stable (paper §3.1)
        for k in 0..200 {
            let lp = 0.02 * k as f64;
            assert!(max_re_lambda(&b, 1, lp, 1.0).unwrap() > 1e-6, "b at {lp}");
            assert!(max_re_lambda(&b, 2, lp, 1.0).unwrap() <= 1e-12, "c at {lp}");
        }
        // a-axis: unstable below the critical ratio, stable above
        let crit = paper_critical_ratio_sq(&b).unwrap().sqrt();
        assert!(max_re_lambda(&b, 0, 0.98 * crit, 1.0).unwrap() > 1e-6);
        assert!(max_re_lambda(&b, 0, 1.02 * crit, 1.0).unwrap() <= 1e-12);
        // the caption example L_a/P_a = 1/3 (Fig. Puremode1) is unstable
        assert!(max_re_lambda(&b, 0, 1.0 / 3.0, 3.0).unwrap() > 0.0);
        // b-axis example L_b/P_b = 1/2 (Fig. mode2B) is unstable
        assert!(max_re_lambda(&b, 1, 0.5, 2.0).unwrap() > 0.0);
    }

    #[test]
    fn analytic_critical_ratio_is_the_stability_boundary() {
        // bisection on the closed-form max Re λ (independent of the paper's formula)
        let b = Body::paper();
        let unstable = |lp: f64| max_re_lambda(&b, 0, lp, 1.0).unwrap() > 1e-9;
        let (mut lo, mut hi) = (0.0, 5.0);
        assert!(unstable(lo) && !unstable(hi));
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if unstable(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let crit = paper_critical_ratio_sq(&b).unwrap().sqrt();
        assert_close(0.5 * (lo + hi), crit, 1e-6, 0.0);
    }

    #[test]
    fn regress_axis_out_of_range_is_an_error() {
        // characteristic_coefficients indexed the tensors by `axis` unchecked (a panic
        // for axis > 2); every pure-mode function now rejects it.
        let b = Body::paper();
        let is_axis_error =
            |e: DynamicsError| matches!(e, DynamicsError::InvalidParameter { name: "axis", .. });
        assert!(is_axis_error(
            characteristic_coefficients(&b, 3, 0.5, 1.0).unwrap_err()
        ));
        assert!(is_axis_error(eigenvalues(&b, 3, 0.5, 1.0).unwrap_err()));
        assert!(is_axis_error(linearization(&b, 7, 0.5, 1.0).unwrap_err()));
        assert!(is_axis_error(max_re_lambda(&b, 3, 0.5, 1.0).unwrap_err()));
        let general = Body::from_tensors(
            [[3.0, 0.2, 0.1], [0.2, 2.5, 0.0], [0.1, 0.0, 4.0]],
            [[0.5, 0.01, 0.0], [0.01, 0.6, 0.02], [0.0, 0.02, 0.7]],
            [[0.0; 3]; 3],
        )
        .unwrap();
        assert!(matches!(
            characteristic_coefficients(&general, 0, 0.5, 1.0),
            Err(DynamicsError::UnsupportedBody(_))
        ));
    }
}
