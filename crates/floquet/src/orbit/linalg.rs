//! Small dense linear algebra on stack arrays for the orbit code: 6×6 products, an
//! orthonormal basis adapted to the conserved quantities, and a pivoted LU solve.

/// A 6×6 matrix, row major.
pub type Mat6 = [[f64; 6]; 6];

pub(crate) const IDENTITY6: Mat6 = {
    let mut m = [[0.0; 6]; 6];
    let mut n = 0;
    while n < 6 {
        m[n][n] = 1.0;
        n += 1;
    }
    m
};

pub(crate) fn mul6(a: &Mat6, b: &Mat6) -> Mat6 {
    let mut o = [[0.0; 6]; 6];
    for r in 0..6 {
        for k in 0..6 {
            let v = a[r][k];
            for c in 0..6 {
                o[r][c] += v * b[k][c];
            }
        }
    }
    o
}

pub(crate) fn max_abs6(a: &Mat6) -> f64 {
    a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// Divides `a` by its largest entry once that leaves `[1e-100, 1e100]`, adding the
/// logarithm to `log_scale` (as the 3×3 accumulator does).
pub(crate) fn rescale6(a: &mut Mat6, log_scale: &mut f64) {
    let s = max_abs6(a);
    if s > 1e100 || (s < 1e-100 && s > 0.0) {
        for v in a.iter_mut().flatten() {
            *v /= s;
        }
        *log_scale += s.ln();
    }
}

pub(crate) fn dot(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    (0..6).map(|n| a[n] * b[n]).sum()
}

pub(crate) fn norm(a: &[f64; 6]) -> f64 {
    dot(a, a).sqrt()
}

pub(crate) fn max_norm(a: &[f64]) -> f64 {
    a.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// Orthonormalizes `v` against the first `n` vectors of `basis` (modified Gram–Schmidt,
/// twice) and returns it with the norm of what was left before normalization.
fn orthonormalize(basis: &[[f64; 6]], mut v: [f64; 6]) -> ([f64; 6], f64) {
    for _ in 0..2 {
        for b in basis {
            let p = dot(b, &v);
            for n in 0..6 {
                v[n] -= p * b[n];
            }
        }
    }
    let s = norm(&v);
    if s > 0.0 {
        for x in v.iter_mut() {
            *x /= s;
        }
    }
    (v, s)
}

/// An orthonormal basis `[w₁, w₂, w₃, u₁, u₂, u₃]` of R⁶ with `u` spanning the
/// gradients `grads` (orthonormalized in order) and `w₁ ∥ f` projected off them; `w₂,
/// w₃` complete it from the unit vectors that keep most after projection. `None` when
/// the gradients or `f` are (numerically) dependent.
pub(crate) fn adapted_basis(grads: &[[f64; 6]; 3], f: &[f64; 6]) -> Option<[[f64; 6]; 6]> {
    let mut u: Vec<[f64; 6]> = Vec::with_capacity(6);
    for g in grads {
        let (v, s) = orthonormalize(&u, *g);
        if !(s > 1e-10 * norm(g)) {
            return None;
        }
        u.push(v);
    }
    let (w1, s) = orthonormalize(&u, *f);
    if !(s > 1e-10 * norm(f)) {
        return None;
    }
    let mut all = u.clone();
    all.push(w1);
    let mut rest = Vec::with_capacity(2);
    for _ in 0..2 {
        let mut best = ([0.0; 6], 0.0);
        for n in 0..6 {
            let mut e = [0.0; 6];
            e[n] = 1.0;
            let (v, s) = orthonormalize(&all, e);
            if s > best.1 {
                best = (v, s);
            }
        }
        all.push(best.0);
        rest.push(best.0);
    }
    Some([w1, rest[0], rest[1], u[0], u[1], u[2]])
}

/// `Bᵀ A B` for a basis stored as rows `b[n]` (the columns of `B`).
pub(crate) fn in_basis(a: &Mat6, b: &[[f64; 6]; 6]) -> Mat6 {
    let mut ab = [[0.0; 6]; 6]; // column n of A·B stored as row n
    for n in 0..6 {
        for r in 0..6 {
            ab[n][r] = dot(&a[r], &b[n]);
        }
    }
    let mut o = [[0.0; 6]; 6];
    for r in 0..6 {
        for c in 0..6 {
            o[r][c] = dot(&b[r], &ab[c]);
        }
    }
    o
}

/// Solves `a x = b` (dimension `N`) by LU with partial pivoting; `None` if a pivot
/// vanishes (returned with the ratio of the smallest to the largest pivot otherwise).
pub(crate) fn solve<const N: usize>(
    mut a: [[f64; N]; N],
    mut b: [f64; N],
) -> Option<([f64; N], f64)> {
    let (mut pmin, mut pmax) = (f64::INFINITY, 0.0f64);
    for c in 0..N {
        let p = (c..N).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if !(a[p][c].abs() > 0.0) || !a[p][c].is_finite() {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        pmin = pmin.min(a[c][c].abs());
        pmax = pmax.max(a[c][c].abs());
        for r in c + 1..N {
            let f = a[r][c] / a[c][c];
            if f != 0.0 {
                for k in c..N {
                    a[r][k] -= f * a[c][k];
                }
                b[r] -= f * b[c];
            }
        }
    }
    let mut x = [0.0; N];
    for r in (0..N).rev() {
        let s: f64 = (r + 1..N).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    Some((x, pmin / pmax))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solve_recovers_a_known_solution() {
        let a = [[2.0, 1.0, 0.0], [1.0, 3.0, 1.0], [0.0, 1.0, 4.0]];
        let x = [1.0, -2.0, 0.5];
        let b: [f64; 3] = std::array::from_fn(|r| (0..3).map(|c| a[r][c] * x[c]).sum());
        let (y, _) = solve(a, b).unwrap();
        for n in 0..3 {
            assert!((y[n] - x[n]).abs() < 1e-14);
        }
        assert!(solve([[1.0, 2.0], [2.0, 4.0]], [1.0, 1.0]).is_none());
    }

    #[test]
    fn adapted_basis_is_orthonormal() {
        let g = [
            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 1.0, 0.0, 0.0, 0.0],
            [0.3, 0.0, 0.0, 1.0, 0.0, 0.0],
        ];
        let f = [0.0, 1.0, -1.0, 0.0, 2.0, 0.0];
        let b = adapted_basis(&g, &f).unwrap();
        for r in 0..6 {
            for c in 0..6 {
                let want = if r == c { 1.0 } else { 0.0 };
                assert!((dot(&b[r], &b[c]) - want).abs() < 1e-14);
            }
        }
        assert!(adapted_basis(&[g[0], g[0], g[2]], &f).is_none());
    }
}
