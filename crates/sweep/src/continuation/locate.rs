//! Codimension-2 points of a level set `g(z) = 0` in the unit square `z = (P, X)`,
//! located to the noise of `g` rather than to the truncation of a first-order stencil.
//!
//! - **Turning point in `P`** (a window closing): near it the curve is a graph
//!   `P = π(X)` over `X`, and `g(·, X)` has a simple root there (`∂g/∂P ≠ 0`), so `π(X)`
//!   is a well-conditioned 1-D root at fixed `X`. The turning point is the extremum of
//!   `π`: Newton on `π′(X) = 0` with five-point stencils of step `w` for `π′` and `π″`
//!   (truncation `w⁴ π⁽⁵⁾/30`). Every value used is a root, never a difference of `g`
//!   in the direction where `∂g` vanishes. `P* = π(X*)` is accurate to the root's
//!   accuracy; `X*` to `δπ′/π″`.
//! - **Pinch** (two branches crossing, `∇g = 0`): Newton on the five-point gradient
//!   (truncation `h⁴`), the Hessian from three-point second differences as its Jacobian
//!   (which only sets the rate of convergence, not the point).
//!
//! Both are run by the caller at two steps (`w`, `w/2`); their difference, dominated by
//! the truncation at the larger step, is the reported accuracy.

use super::trace::Z;

/// The root `P` of `g(·, x)` near `p0`: Newton with the slope fixed at a central
/// difference of step `1e-5` at `p0` (convergence linear with a small factor), stopped
/// when the update is below `1e-15` or stops shrinking (the noise floor). `None` if it
/// leaves `p0 ± 0.05` or fails.
fn root_p<F: Fn(Z) -> Option<f64>>(f: &F, x: f64, p0: f64) -> Option<f64> {
    let d = 1e-5;
    let slope = (f([p0 + d, x])? - f([p0 - d, x])?) / (2.0 * d);
    if slope == 0.0 || !slope.is_finite() {
        return None;
    }
    let mut p = p0;
    let mut last = f64::INFINITY;
    for k in 0..40 {
        let g = f([p, x])?;
        if g == 0.0 {
            return Some(p);
        }
        let step = -g / slope;
        p += step;
        if !p.is_finite() || (p - p0).abs() > 0.05 {
            return None;
        }
        if step.abs() <= 1e-15 || (k >= 3 && step.abs() >= 0.5 * last) {
            return Some(p);
        }
        last = step.abs();
    }
    Some(p)
}

/// `π` at `x + j w`, `j = −2..=2`, and its five-point first and second derivatives.
fn stencil<F: Fn(Z) -> Option<f64>>(f: &F, x: f64, p0: f64, w: f64) -> Option<(f64, f64, f64)> {
    let mut v = [0.0; 5];
    for (j, slot) in v.iter_mut().enumerate() {
        *slot = root_p(f, x + (j as f64 - 2.0) * w, p0)?;
    }
    let d1 = (-v[4] + 8.0 * v[3] - 8.0 * v[1] + v[0]) / (12.0 * w);
    let d2 = (-v[4] + 16.0 * v[3] - 30.0 * v[2] + 16.0 * v[1] - v[0]) / (12.0 * w * w);
    Some((v[2], d1, d2))
}

/// The turning point in `P` of `g = 0` near `z` (see the module docs): five-point step
/// at most `w` in `X`, reduced to `0.01/|π″|` (a hundredth of the curve's radius of
/// curvature there) so that the stencil stays on the graph; converged when Newton's
/// update in `X` is below `tol`. `None` if a root or the iteration fails.
pub fn locate_fold<F: Fn(Z) -> Option<f64>>(f: &F, z: Z, w: f64, tol: f64) -> Option<Z> {
    let (mut p, mut x) = (z[0], z[1]);
    let mut w = w;
    let mut last = f64::INFINITY;
    for k in 0..40 {
        let (pc, d1, d2) = stencil(f, x, p, w)?;
        if d2 == 0.0 || !d2.is_finite() {
            return None;
        }
        let w_fit = 0.01 / d2.abs();
        if w_fit < w {
            w = w_fit;
            continue;
        }
        let dx = (-d1 / d2).clamp(-2.0 * w, 2.0 * w);
        p = pc;
        x += dx;
        // converged, or at the noise floor of π′ (the update stops shrinking)
        if dx.abs() <= tol || (k >= 4 && dx.abs() >= 0.5 * last && dx.abs() <= 1e3 * tol) {
            return Some([root_p(f, x, p)?, x]);
        }
        last = dx.abs();
    }
    None
}

/// The five-point gradient of step `h`.
pub fn gradient5<F: Fn(Z) -> Option<f64>>(f: &F, z: Z, h: f64) -> Option<Z> {
    let mut g = [0.0; 2];
    for (k, slot) in g.iter_mut().enumerate() {
        let at = |s: f64| {
            let mut y = z;
            y[k] += s * h;
            f(y)
        };
        *slot = (-at(2.0)? + 8.0 * at(1.0)? - 8.0 * at(-1.0)? + at(-2.0)?) / (12.0 * h);
    }
    (g[0].is_finite() && g[1].is_finite()).then_some(g)
}

/// The pinch (`∇g = 0`) near `z` (see the module docs); converged when the Newton update
/// is below `tol` or stops shrinking below `1e3·tol`.
pub fn locate_pinch<F: Fn(Z) -> Option<f64>>(f: &F, z: Z, h: f64, tol: f64) -> Option<Z> {
    let mut z = z;
    let mut last = f64::INFINITY;
    for k in 0..40 {
        let gr = gradient5(f, z, h)?;
        let at = |a: f64, b: f64| f([z[0] + a * h, z[1] + b * h]);
        let g0 = at(0.0, 0.0)?;
        let hpp = (at(1.0, 0.0)? - 2.0 * g0 + at(-1.0, 0.0)?) / (h * h);
        let hxx = (at(0.0, 1.0)? - 2.0 * g0 + at(0.0, -1.0)?) / (h * h);
        let hpx =
            (at(1.0, 1.0)? - at(1.0, -1.0)? - at(-1.0, 1.0)? + at(-1.0, -1.0)?) / (4.0 * h * h);
        let det = hpp * hxx - hpx * hpx;
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let d = [
            -(hxx * gr[0] - hpx * gr[1]) / det,
            -(hpp * gr[1] - hpx * gr[0]) / det,
        ];
        z = [z[0] + d[0], z[1] + d[1]];
        let n = d[0].hypot(d[1]);
        if n <= tol || (k >= 4 && n >= 0.5 * last && n <= 1e3 * tol) {
            return Some(z);
        }
        last = n;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic noise of relative size `amp` (a hash of the point's bits), as the
    /// Floquet tolerance leaves on `Tr C`.
    fn noise(z: Z, amp: f64) -> f64 {
        let h = z[0].to_bits().wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ z[1].to_bits().rotate_left(29);
        let h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
        amp * ((h >> 11) as f64 / (1u64 << 53) as f64 - 0.5)
    }

    #[test]
    fn analytic_fold_of_a_tilted_ellipse_with_noise() {
        // g = ((P−0.6)cosθ + (X−0.4)sinθ)²/A² + (−(P−0.6)sinθ + (X−0.4)cosθ)²/B² − 1,
        // its leftmost point P* = 0.6 − √(A²cos²θ + B²sin²θ), X* = 0.4 − (A² − B²) sinθ cosθ / √(…)
        let (a, b, th) = (0.2f64, 0.05f64, 0.3f64);
        let (c, s) = (th.cos(), th.sin());
        let g = move |z: Z| {
            let (u, v) = (z[0] - 0.6, z[1] - 0.4);
            let (e, n) = (u * c + v * s, -u * s + v * c);
            Some(e * e / (a * a) + n * n / (b * b) - 1.0 + noise(z, 1e-12))
        };
        let root = (a * a * c * c + b * b * s * s).sqrt();
        let exact = [0.6 - root, 0.4 - (a * a - b * b) * s * c / root];
        let start = [exact[0] + 1e-4, exact[1] + 3e-3];
        for w in [1e-3, 5e-4] {
            let z = locate_fold(&g, start, w, 1e-13).unwrap();
            // P* to the root's noise (1e-12/|∂g/∂P| ≈ 1e-13), X* to 1e-12/(w π″)
            assert!(
                (z[0] - exact[0]).abs() <= 1e-12,
                "{w}: P {:e}",
                z[0] - exact[0]
            );
            assert!(
                (z[1] - exact[1]).abs() <= 1e-9,
                "{w}: X {:e}",
                z[1] - exact[1]
            );
        }
    }

    #[test]
    fn analytic_pinch_of_two_crossing_parabolas_with_noise() {
        // g = (X − X₀ − k₁(P − P₀) − q(P − P₀)²)(X − X₀ − k₂(P − P₀)): two branches
        // crossing at (P₀, X₀), a saddle of g at level 0
        let (p0, x0) = (0.37, 0.61);
        let g = move |z: Z| {
            let (u, v) = (z[0] - p0, z[1] - x0);
            Some((v - 0.8 * u - 3.0 * u * u) * (v + 1.5 * u) + noise(z, 1e-12))
        };
        for h in [2e-3, 1e-3] {
            let z = locate_pinch(&g, [p0 + 2e-4, x0 - 1e-4], h, 1e-13).unwrap();
            assert!(
                (z[0] - p0).abs() <= 1e-9 && (z[1] - x0).abs() <= 1e-9,
                "{h}: {:e} {:e}",
                z[0] - p0,
                z[1] - x0
            );
        }
    }
}
