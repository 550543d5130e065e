//! Roots of a real cubic `a x³ + b x² + c x + d = 0`, used for the paper's characteristic
//! equation (eq. cubic). Closed form (trigonometric for three real roots, Cardano
//! otherwise; Numerical Recipes §5.6) followed by Newton polishing of the real roots.

use kirchhoff_dynamics::pure::Complex;

/// The three roots, real ones first in decreasing order, then a conjugate pair
/// (positive imaginary part first). `a` must be non-zero.
pub fn roots(a: f64, b: f64, c: f64, d: f64) -> [Complex; 3] {
    let (b, c, d) = (b / a, c / a, d / a);
    // Scale x = σ y so that the coefficients are O(1): q³ and r² below would overflow for
    // |b| ≳ 1e51 (Floquet traces reach far beyond).
    let sigma = 1f64.max(b.abs()).max(c.abs().sqrt()).max(d.abs().cbrt());
    if sigma > 1e8 {
        let y = roots(
            1.0,
            b / sigma,
            c / (sigma * sigma),
            d / (sigma * sigma * sigma),
        );
        return y.map(|[re, im]| [re * sigma, im * sigma]);
    }
    let q = (b * b - 3.0 * c) / 9.0;
    let r = (2.0 * b * b * b - 9.0 * b * c + 27.0 * d) / 54.0;
    let polish = |mut x: f64| {
        for _ in 0..10 {
            let f = ((x + b) * x + c) * x + d;
            let df = (3.0 * x + 2.0 * b) * x + c;
            if df == 0.0 || !f.is_finite() {
                break;
            }
            let nx = x - f / df;
            if !nx.is_finite() {
                break;
            }
            let done = (nx - x).abs() <= 4.0 * f64::EPSILON * nx.abs();
            x = nx;
            if done {
                break;
            }
        }
        x
    };
    // The real root of largest magnitude from the closed form (accurate: no cancellation
    // against b/3), then the other two from the deflated quadratic, with their product
    // −d/x1 rather than c + x1(b + x1), which cancels when the roots are far apart
    // (as the Floquet multipliers ℓ, 1, 1/ℓ are).
    let x1 = if r * r < q * q * q {
        let theta = (r / (q * q * q).sqrt()).clamp(-1.0, 1.0).acos();
        let s = -2.0 * q.sqrt();
        let tau = 2.0 * std::f64::consts::PI;
        [theta, theta + tau, theta - tau]
            .map(|t| s * (t / 3.0).cos() - b / 3.0)
            .into_iter()
            .fold(0.0f64, |m, x| if x.abs() > m.abs() { x } else { m })
    } else {
        let big_a = -r.signum() * (r.abs() + (r * r - q * q * q).sqrt()).cbrt();
        let big_b = if big_a == 0.0 { 0.0 } else { q / big_a };
        big_a + big_b - b / 3.0
    };
    let x1 = polish(x1);
    // x² + p1 x + p0 with p1 = b + x1, p0 = −d/x1
    let p1 = b + x1;
    let p0 = if x1 != 0.0 { -d / x1 } else { c };
    let disc = p1 * p1 - 4.0 * p0;
    if disc >= 0.0 {
        let sq = disc.sqrt();
        let u = -0.5 * (p1 + if p1 >= 0.0 { sq } else { -sq });
        let (y1, y2) = if u == 0.0 { (0.0, 0.0) } else { (u, p0 / u) };
        let mut x = [x1, polish(y1), polish(y2)];
        x.sort_by(|p, q| q.total_cmp(p));
        [[x[0], 0.0], [x[1], 0.0], [x[2], 0.0]]
    } else {
        let im = 0.5 * (-disc).sqrt();
        [[x1, 0.0], [-0.5 * p1, im], [-0.5 * p1, -im]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(expected: [Complex; 3], got: [Complex; 3], tol: f64) {
        for (e, g) in expected.iter().zip(got.iter()) {
            assert!(
                (e[0] - g[0]).abs() <= tol * (1.0 + e[0].abs()) && (e[1] - g[1]).abs() <= tol,
                "{expected:?} vs {got:?}"
            );
        }
    }

    #[test]
    fn analytic_known_roots() {
        // (x − 1)(x − 2)(x − 3)
        check(
            [[3.0, 0.0], [2.0, 0.0], [1.0, 0.0]],
            roots(1.0, -6.0, 11.0, -6.0),
            1e-14,
        );
        // (x − 1)(x² + 1)
        check(
            [[1.0, 0.0], [0.0, 1.0], [0.0, -1.0]],
            roots(1.0, -1.0, 1.0, -1.0),
            1e-14,
        );
        // (x − 1)(x − 1e8)(x − 1e-8): the Floquet shape ℓ, 1, 1/ℓ
        let l = 1e8;
        let (s1, s2) = (l + 1.0 + 1.0 / l, l + 1.0 + 1.0 / l);
        check(
            [[l, 0.0], [1.0, 0.0], [1.0 / l, 0.0]],
            roots(1.0, -s1, s2, -1.0),
            1e-12,
        );
        // triple root
        check(
            [[2.0, 0.0], [2.0, 0.0], [2.0, 0.0]],
            roots(1.0, -6.0, 12.0, -8.0),
            1e-5,
        );
    }

    #[test]
    fn invariant_vieta() {
        for &(b, c, d) in &[
            (-3.5, 2.0, -1.0),
            (0.3, -4.0, 1.0),
            (10.0, 1.0, -1.0),
            (-1.0, 5.0, -1.0),
        ] {
            let z = roots(1.0, b, c, d);
            let sum: f64 = z.iter().map(|z| z[0]).sum();
            let (p01, p) = {
                let m =
                    |u: Complex, v: Complex| [u[0] * v[0] - u[1] * v[1], u[0] * v[1] + u[1] * v[0]];
                let pairs = m(z[0], z[1])[0] + m(z[0], z[2])[0] + m(z[1], z[2])[0];
                (pairs, m(m(z[0], z[1]), z[2])[0])
            };
            assert!((sum + b).abs() < 1e-12 * (1.0 + b.abs()));
            assert!((p01 - c).abs() < 1e-12 * (1.0 + c.abs()));
            assert!((p + d).abs() < 1e-12 * (1.0 + d.abs()));
        }
    }
}
