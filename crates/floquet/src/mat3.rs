//! 3×3 matrix arithmetic on stack arrays, and products kept in range with a separate
//! scale exponent.

pub(crate) fn det3(a: &[[f64; 3]; 3]) -> f64 {
    a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
}

pub(crate) fn mul3(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut o = [[0.0; 3]; 3];
    for r in 0..3 {
        for c in 0..3 {
            o[r][c] = a[r][0] * b[0][c] + a[r][1] * b[1][c] + a[r][2] * b[2][c];
        }
    }
    o
}

pub(crate) fn max_abs(a: &[[f64; 3]; 3]) -> f64 {
    a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// `e^x`, exactly 1 without a call when `x = 0` (the common case of the scale exponents).
#[inline]
pub(crate) fn exp_or_one(x: f64) -> f64 {
    if x == 0.0 { 1.0 } else { x.exp() }
}

/// Keeps a matrix product in range: divides by its largest entry once that leaves
/// `[1e-100, 1e100]` and adds the logarithm to `log_scale`.
pub(crate) fn rescale(a: &mut [[f64; 3]; 3], log_scale: &mut f64) {
    let s = max_abs(a);
    if s > 1e100 || (s < 1e-100 && s > 0.0) {
        for v in a.iter_mut().flatten() {
            *v /= s;
        }
        *log_scale += s.ln();
    }
}

/// The adjugate (transposed cofactor matrix) of a 3×3 matrix: `A·adj(A) = det(A)·1`.
pub(crate) fn adjugate3(a: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let m =
        |r0: usize, r1: usize, c0: usize, c1: usize| a[r0][c0] * a[r1][c1] - a[r0][c1] * a[r1][c0];
    [
        [m(1, 2, 1, 2), -m(0, 2, 1, 2), m(0, 1, 1, 2)],
        [-m(1, 2, 0, 2), m(0, 2, 0, 2), -m(0, 1, 0, 2)],
        [m(1, 2, 0, 1), -m(0, 2, 0, 1), m(0, 1, 0, 1)],
    ]
}
