//! The variational system of a planar orbit: the out-of-plane block `A(t)` of the
//! Jacobian and the 12-dimensional system (base orbit and fundamental matrix).

use crate::FloquetError;
use kirchhoff_dynamics::ode::{Arith, Plain};
use kirchhoff_dynamics::planar::ModeAxes;
use kirchhoff_dynamics::{Body, DynamicsError};

/// The out-of-plane block `A = P_i A_Pi + P_k A_Pk + L_j A_Lj`, rows and columns
/// `(p_j, l_i, l_k)`, from the Jacobian of the full equations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutOfPlane {
    /// The mode's axes.
    pub axes: ModeAxes,
    /// Coefficient matrices of `P_i`, `P_k`, `L_j`.
    pub coeff: [[[f64; 3]; 3]; 3],
}

impl OutOfPlane {
    /// Extracts the block from [`Body::jacobian`] evaluated at unit in-plane states.
    pub fn new(body: &Body, axes: ModeAxes) -> Self {
        let idx = Self::indices(axes);
        let base = [axes.i, axes.k, 3 + axes.j];
        let mut coeff = [[[0.0; 3]; 3]; 3];
        for (n, &b) in base.iter().enumerate() {
            let mut x = [0.0; 6];
            x[b] = 1.0;
            let jac = body.jacobian(&x);
            for r in 0..3 {
                for c in 0..3 {
                    coeff[n][r][c] = jac[idx[r]][idx[c]];
                }
            }
        }
        Self { axes, coeff }
    }

    /// The state indices `(p_j, l_i, l_k)` of the out-of-plane perturbation.
    pub fn indices(axes: ModeAxes) -> [usize; 3] {
        [axes.j, 3 + axes.i, 3 + axes.k]
    }

    /// `A` at in-plane state `(P_i, P_k, L_j)`.
    #[inline]
    pub fn matrix(&self, base: &[f64; 3]) -> [[f64; 3]; 3] {
        let mut a = [[0.0; 3]; 3];
        for r in 0..3 {
            for c in 0..3 {
                a[r][c] = base[0] * self.coeff[0][r][c]
                    + base[1] * self.coeff[1][r][c]
                    + base[2] * self.coeff[2][r][c];
            }
        }
        a
    }
}

/// The 12-dimensional system: in-plane base `(P_i, P_k, L_j)` and the 3×3 fundamental
/// matrix (row major), autonomous. For every mode of a body with diagonal tensors the
/// out-of-plane block has the shape
/// `[[0, a01 P_k, a02 P_i], [a10 P_k, 0, a12 L_j], [a20 P_i, a21 L_j, 0]]` (checked when
/// built, from the Jacobian), written out here: 6 products for `A`, 18 for `AΦ`.
pub(crate) struct Variational {
    pub(crate) a01: f64,
    pub(crate) a02: f64,
    pub(crate) a10: f64,
    pub(crate) a12: f64,
    pub(crate) a20: f64,
    pub(crate) a21: f64,
    /// `1/M_i, 1/M_k, 1/I_j` and the sign `s`.
    pub(crate) inv_mi: f64,
    pub(crate) inv_mk: f64,
    pub(crate) inv_ij: f64,
    pub(crate) s: f64,
}

impl Variational {
    pub(crate) fn new(body: &Body, oop: &OutOfPlane) -> Result<Self, FloquetError> {
        let axes = oop.axes;
        // (row, column) → base component index (0: P_i, 1: P_k, 2: L_j)
        let shape = [
            [None, Some(1), Some(0)],
            [Some(1), None, Some(2)],
            [Some(0), Some(2), None],
        ];
        for r in 0..3 {
            for c in 0..3 {
                for n in 0..3 {
                    if shape[r][c] != Some(n) && oop.coeff[n][r][c] != 0.0 {
                        return Err(FloquetError::Dynamics(DynamicsError::UnsupportedBody(
                            format!(
                                "out-of-plane block entry ({r}, {c}) depends on base component {n}"
                            ),
                        )));
                    }
                }
            }
        }
        let k = |r: usize, c: usize| oop.coeff[shape[r][c].expect("off-diagonal")][r][c];
        Ok(Self {
            a01: k(0, 1),
            a02: k(0, 2),
            a10: k(1, 0),
            a12: k(1, 2),
            a20: k(2, 0),
            a21: k(2, 1),
            inv_mi: 1.0 / body.m_diag()[axes.i],
            inv_mk: 1.0 / body.m_diag()[axes.k],
            inv_ij: 1.0 / body.i_diag()[axes.j],
            s: axes.s,
        })
    }
}

impl Variational {
    /// The right-hand side with the sums of `AΦ` rounded as `F` says (`a·f + b·g` as
    /// `F::mul_add(a, f, b·g)`); the lanes of [`crate::batch`] do the same per lane.
    #[inline(always)]
    pub(crate) fn rhs_with<F: Arith>(&self, y: &[f64; 12], dy: &mut [f64; 12]) {
        // In-plane Kirchhoff equations about j, with s = (e_j × e_k)·e_i and ω = L_j/I_j:
        // Ṗ_i = −s ω P_k, Ṗ_k = s ω P_i, L̇_j = s (1/M_i − 1/M_k) P_i P_k
        // (for j = b, s = 1: the paper's eq. kirchplanar).
        let (pi, pk, lj) = (y[0], y[1], y[2]);
        let w = lj * self.inv_ij;
        dy[0] = -self.s * w * pk;
        dy[1] = self.s * w * pi;
        dy[2] = self.s * (self.inv_mi - self.inv_mk) * pi * pk;
        let (a01, a02) = (self.a01 * pk, self.a02 * pi);
        let (a10, a12) = (self.a10 * pk, self.a12 * lj);
        let (a20, a21) = (self.a20 * pi, self.a21 * lj);
        for q in 0..3 {
            let (f0, f1, f2) = (y[3 + q], y[6 + q], y[9 + q]);
            dy[3 + q] = F::mul_add(a01, f1, a02 * f2);
            dy[6 + q] = F::mul_add(a10, f0, a12 * f2);
            dy[9 + q] = F::mul_add(a20, f0, a21 * f1);
        }
    }
}

/// [`Variational`] as an ODE system whose sums are rounded as `F` says.
pub(crate) struct Rounded<'a, F>(
    pub(crate) &'a Variational,
    pub(crate) std::marker::PhantomData<F>,
);

impl<F: Arith> kirchhoff_dynamics::ode::OdeSystem<12> for Rounded<'_, F> {
    #[inline(always)]
    fn rhs(&self, _t: f64, y: &[f64; 12], dy: &mut [f64; 12]) {
        self.0.rhs_with::<F>(y, dy);
    }
}

impl kirchhoff_dynamics::ode::OdeSystem<12> for Variational {
    #[inline(always)]
    fn rhs(&self, _t: f64, y: &[f64; 12], dy: &mut [f64; 12]) {
        self.rhs_with::<Plain>(y, dy);
    }
}
