//! Unit quaternions `q = (w, x, y, z)` as rotations body frame → lab frame: `R v = q v q*`.

use crate::body::{Vec3, cross};

/// A quaternion `(w, x, y, z)`; unit quaternions represent rotations.
pub type Quat = [f64; 4];

/// The identity rotation.
pub const IDENTITY: Quat = [1.0, 0.0, 0.0, 0.0];

/// Hamilton product `a ⊗ b`.
#[inline]
pub fn quat_mul(a: &Quat, b: &Quat) -> Quat {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// `|q|`.
#[inline]
pub fn quat_norm(q: &Quat) -> f64 {
    (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt()
}

/// `q / |q|`.
#[inline]
pub fn quat_normalize(q: &Quat) -> Quat {
    let n = quat_norm(q);
    [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
}

/// The rotation of `q / |q|` applied to `v`: body frame → lab frame.
#[inline]
pub fn rotate(q: &Quat, v: &Vec3) -> Vec3 {
    let n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
    let s = 2.0 / n2;
    let u = [q[1], q[2], q[3]];
    let uv = cross(&u, v);
    let uuv = cross(&u, &uv);
    [
        v[0] + s * (q[0] * uv[0] + uuv[0]),
        v[1] + s * (q[0] * uv[1] + uuv[1]),
        v[2] + s * (q[0] * uv[2] + uuv[2]),
    ]
}

/// The rotation matrix `R` of `q / |q|` (row major; column `j` is body axis `j` in the
/// lab frame).
pub fn rotation_matrix(q: &Quat) -> [[f64; 3]; 3] {
    let axes = body_axes(q);
    let mut r = [[0.0; 3]; 3];
    for (j, a) in axes.iter().enumerate() {
        for i in 0..3 {
            r[i][j] = a[i];
        }
    }
    r
}

/// The body axes `a, b, c` expressed in the lab frame (unit vectors: the tips of the
/// body frame on the unit sphere).
pub fn body_axes(q: &Quat) -> [Vec3; 3] {
    [
        rotate(q, &[1.0, 0.0, 0.0]),
        rotate(q, &[0.0, 1.0, 0.0]),
        rotate(q, &[0.0, 0.0, 1.0]),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::assert_close;

    #[test]
    fn analytic_rotation_helpers() {
        // 90° about c: a → b, b → −a
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let q = [h, 0.0, 0.0, h];
        let axes = body_axes(&q);
        let expect = [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
        for (a, e) in axes.iter().zip(expect) {
            for i in 0..3 {
                assert_close(a[i], e[i], 0.0, 1e-15);
            }
        }
        // scale invariance and composition: R(p ⊗ q) = R(p) R(q)
        let p = [0.3, -0.2, 0.9, 0.1];
        let r = [0.5, 0.5, -0.1, 0.7];
        let v = [0.3, -1.1, 2.0];
        let pr = quat_mul(&p, &r);
        let lhs = rotate(&pr, &v);
        let rhs = rotate(&p, &rotate(&r, &v));
        let scaled = rotate(&[3.0 * p[0], 3.0 * p[1], 3.0 * p[2], 3.0 * p[3]], &v);
        let pv = rotate(&p, &v);
        for i in 0..3 {
            assert_close(lhs[i], rhs[i], 0.0, 1e-14);
            assert_close(scaled[i], pv[i], 0.0, 1e-14);
        }
        let m = rotation_matrix(&p);
        for i in 0..3 {
            let mv: f64 = (0..3).map(|j| m[i][j] * v[j]).sum();
            assert_close(mv, pv[i], 0.0, 1e-14);
        }
    }
}
