//! The reversing symmetries of the out-of-plane system, which let a monodromy integrate
//! half or a quarter of the period.

use crate::OutOfPlane;

/// The reversor about `t = 0` (see [`reversor`]).
pub(crate) const S_REV: [f64; 3] = [1.0, -1.0, 1.0];

/// Reversing symmetries of the out-of-plane system (time-reversal of the orbit).
///
/// About `t = 0`: the orbit through `P_i = 0` satisfies
/// `(P_i, P_k, L_j)(−t) = (−P_i, P_k, L_j)(t)`; with `S = diag(1, −1, 1)` on
/// `(p_j, l_i, l_k)`, `S A(t) S = −A(−t)` when `S` keeps the `P_i` part of `A` and flips the
/// `P_k` and `L_j` parts. Then `Φ(−t) = S Φ(t) S` and the monodromy from 0 is
/// `C = S Φ(τ/2)⁻¹ S Φ(τ/2)`.
///
/// About `t = τ/4`: for tumbling `P_k(τ/4) = 0` and `P_i, L_j` are even about `τ/4`,
/// `P_k` odd, so `R = diag(1, 1, −1)` must flip the `P_i` and `L_j` parts and keep the
/// `P_k` part; for flutter `L_j(τ/4) = 0`, `L_j` is odd, and `R = diag(1, −1, −1)`
/// flips the `P_i`, `P_k` parts and keeps the `L_j` part. Then with `Φq = Φ(τ/4)`,
/// `Φ(τ/2) = R Φq⁻¹ R Φq`: a quarter period suffices.
///
/// Whether `D = diag(sgn)` acts on the parts of `A` with the given parities (checked on
/// the coefficient matrices).
pub(crate) fn reversor(oop: &OutOfPlane, sgn: [f64; 3], parity: [f64; 3]) -> bool {
    (0..3).all(|n| {
        (0..3).all(|r| {
            (0..3).all(|c| oop.coeff[n][r][c] * sgn[r] * sgn[c] == parity[n] * oop.coeff[n][r][c])
        })
    })
}

/// `D a D` for `D = diag(sgn)`.
pub(crate) fn conj(a: &[[f64; 3]; 3], sgn: &[f64; 3]) -> [[f64; 3]; 3] {
    let mut o = *a;
    for r in 0..3 {
        for c in 0..3 {
            o[r][c] *= sgn[r] * sgn[c];
        }
    }
    o
}
