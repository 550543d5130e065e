//! The multiple-shooting form of the unfolded system of the module docs of
//! [`orbit`](crate::orbit), shared by [`find_orbit_multiple`](super::find_orbit_multiple)
//! and the continuation.
//!
//! Unknowns `z = (x₀, …, x_{m−1}, T, β₁, β₂, β₃ [, r])`: `m` segment states, the period,
//! the unfolding and (in continuation) `r = P·P/E` at `E = 1`. Segment `i` runs for
//! `θᵢ T` (`Σ θᵢ = 1`). Equations (`6m + 4`):
//!
//! ```text
//! φ_{θᵢT}(xᵢ) − x_{i+1}                 = 0   (i < m − 1)
//! φ_{θ_{m−1}T}(x_{m−1}) − x₀ + Σ βⱼ∇Gⱼ(x₀) = 0
//! n·x₀ − c                              = 0   (phase)
//! Gⱼ(x₀) − gⱼ(r)                        = 0   (P·P, L·P, E)
//! ```
//!
//! Each segment's Jacobian block is its own monodromy `Φᵢ` (one integration from the
//! identity, growth bounded by the segment length), so Newton's linearization is as
//! accurate as the segments are short, and the product `Φ_{m−1}⋯Φ₀` is the monodromy of
//! the orbit: the segments are the monodromy's segments. The invariant targets are
//! either fixed or, along a family, `g(r) = (r, c√r, 1)` with `c = L·P/(|P|√E)`.

use super::linalg::{IDENTITY6, max_norm, mul6, norm, rescale6};
use super::multipliers::gradients;
use super::{Monodromy6, OrbitError, OrbitOptions, monodromy6, targets};
use kirchhoff_dynamics::ode::OdeStats;
use kirchhoff_dynamics::trajectory::Plane;
use kirchhoff_dynamics::{Body, State};

/// What the invariant rows ask for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Targets {
    /// Fixed `(P·P, L·P, E)`.
    Fixed([f64; 3]),
    /// `(r, c√r, 1)` with `r` the last unknown.
    Family {
        /// `c = L·P/(|P|√E)`.
        c: f64,
    },
}

impl Targets {
    fn values(&self, r: f64) -> [f64; 3] {
        match *self {
            Self::Fixed(g) => g,
            Self::Family { c } => [r, c * r.sqrt(), 1.0],
        }
    }

    fn d_dr(&self, r: f64) -> [f64; 3] {
        match *self {
            Self::Fixed(_) => [0.0; 3],
            Self::Family { c } => [1.0, 0.5 * c / r.sqrt(), 0.0],
        }
    }

    fn has_r(&self) -> bool {
        matches!(self, Self::Family { .. })
    }
}

/// The segments' fractions of the period and the unknowns' layout.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Layout {
    /// `θᵢ`, summing to 1.
    pub(crate) theta: Vec<f64>,
}

impl Layout {
    /// `m` equal segments.
    pub(crate) fn equal(m: usize) -> Self {
        Self {
            theta: vec![1.0 / m as f64; m],
        }
    }

    pub(crate) fn m(&self) -> usize {
        self.theta.len()
    }

    /// Index of `T`; `β` follow, then `r`.
    pub(crate) fn t(&self) -> usize {
        6 * self.m()
    }

    /// Equations.
    pub(crate) fn rows(&self) -> usize {
        6 * self.m() + 4
    }

    /// The layout of the orbit traversed twice (segments repeated).
    pub(crate) fn doubled(&self) -> Self {
        let mut theta: Vec<f64> = self.theta.iter().map(|t| 0.5 * t).collect();
        theta.extend_from_within(..);
        Self { theta }
    }

    pub(crate) fn state(&self, z: &[f64], i: usize) -> State {
        std::array::from_fn(|n| z[6 * i + n])
    }

    /// `z` of the doubled orbit (states repeated, `T` doubled, `β` and `r` kept).
    pub(crate) fn double_z(&self, z: &[f64], period_factor: f64) -> Vec<f64> {
        let t = self.t();
        let mut out = z[..t].to_vec();
        out.extend_from_within(..);
        out.push(period_factor * z[t]);
        out.extend_from_slice(&z[t + 1..]);
        out
    }
}

/// One evaluation: residual, Jacobian (rows × unknowns), the segments' monodromies.
pub(crate) struct Eval {
    pub(crate) f: Vec<f64>,
    pub(crate) jac: Vec<Vec<f64>>,
    pub(crate) segs: Vec<Monodromy6>,
    /// The largest mismatch `‖φ(xᵢ) − x_{i+1}‖∞` relative to `‖x₀‖∞`.
    pub(crate) closure: f64,
    /// The scaled residual (closure rows relative to `‖x₀‖∞`, the phase to `|n|‖x₀‖∞`,
    /// the invariants to their values, `‖x₀‖²` for `L·P`).
    pub(crate) residual: f64,
}

impl Eval {
    /// The monodromy of the whole orbit: the product of the segments'.
    pub(crate) fn monodromy(&self) -> Monodromy6 {
        let (mut acc, mut log_scale) = (IDENTITY6, 0.0);
        let mut stats = OdeStats::default();
        let mut segments = 0;
        for s in &self.segs {
            acc = mul6(&s.matrix, &acc);
            log_scale += s.log_scale;
            rescale6(&mut acc, &mut log_scale);
            stats += s.stats;
            segments += s.segments;
        }
        Monodromy6 {
            matrix: acc,
            log_scale,
            end: self.segs.last().map_or([0.0; 6], |s| s.end),
            segments,
            stats,
        }
    }

    pub(crate) fn stats(&self) -> OdeStats {
        let mut s = OdeStats::default();
        for m in &self.segs {
            s += m.stats;
        }
        s
    }
}

/// The Hessians of the invariants contracted with `β`: `Σ βᵢ Hᵢ`.
fn beta_hessian(body: &Body, beta: &[f64; 3]) -> [[f64; 6]; 6] {
    let mut hess = [[0.0; 6]; 6];
    for n in 0..6 {
        let mut e = [0.0; 6];
        e[n] = 1.0;
        let kinv = body.velocities(&e);
        for r in 0..6 {
            hess[r][n] = beta[2] * kinv[r];
        }
        if n < 3 {
            hess[n][n] += 2.0 * beta[0];
            hess[n + 3][n] += beta[1];
        } else {
            hess[n - 3][n] += beta[1];
        }
    }
    hess
}

/// The residual and Jacobian at `z` (see the module docs). With family targets `z` has
/// `r` last and the Jacobian one more column.
pub(crate) fn evaluate(
    body: &Body,
    layout: &Layout,
    z: &[f64],
    phase: &Plane,
    targets_of: &Targets,
    opts: &OrbitOptions,
) -> Result<Eval, OrbitError> {
    let m = layout.m();
    let ti = layout.t();
    let rows = layout.rows();
    let cols = rows + usize::from(targets_of.has_r());
    if z.len() != cols || !z.iter().all(|v| v.is_finite()) {
        return Err(OrbitError::InvalidInput {
            name: "unknowns",
            reason: format!("{} values, not all finite or not {cols}", z.len()),
        });
    }
    let period = z[ti];
    let beta = [z[ti + 1], z[ti + 2], z[ti + 3]];
    let r = if targets_of.has_r() { z[rows] } else { 1.0 };
    if !(period > 0.0) || !(r > 0.0) {
        return Err(OrbitError::InvalidInput {
            name: "period",
            reason: format!("T = {period}, r = {r} (both must be > 0)"),
        });
    }
    let x0 = layout.state(z, 0);
    let xs = max_norm(&x0).max(f64::MIN_POSITIVE);
    let mut f = vec![0.0; rows];
    let mut jac = vec![vec![0.0; cols]; rows];
    let mut segs = Vec::with_capacity(m);
    let mut closure = 0.0f64;
    let grads = gradients(body, &x0);
    let hess = beta_hessian(body, &beta);
    for i in 0..m {
        let xi = layout.state(z, i);
        let seg = monodromy6(body, &xi, layout.theta[i] * period, opts)?;
        let phi = seg.unscaled()?;
        let next = (i + 1) % m;
        let xn = layout.state(z, next);
        let fend = body.rhs(&seg.end);
        for row in 0..6 {
            let k = 6 * i + row;
            let mut v = seg.end[row] - xn[row];
            closure = closure.max(v.abs() / xs);
            if i == m - 1 {
                v += (0..3).map(|j| beta[j] * grads[j][row]).sum::<f64>();
            }
            f[k] = v;
            for c in 0..6 {
                jac[k][6 * i + c] += phi[row][c];
            }
            jac[k][6 * next + row] -= 1.0;
            jac[k][ti] = layout.theta[i] * fend[row];
            if i == m - 1 {
                for c in 0..6 {
                    jac[k][c] += hess[row][c];
                }
                for j in 0..3 {
                    jac[k][ti + 1 + j] = grads[j][row];
                }
            }
        }
        segs.push(seg);
    }
    let p = 6 * m;
    f[p] = phase.signed(&x0);
    jac[p][..6].copy_from_slice(&phase.normal);
    let g = targets_of.values(r);
    let dg = targets_of.d_dr(r);
    let gx = targets(&body.invariants(&x0));
    for j in 0..3 {
        f[p + 1 + j] = gx[j] - g[j];
        jac[p + 1 + j][..6].copy_from_slice(&grads[j]);
        if targets_of.has_r() {
            jac[p + 1 + j][rows] = -dg[j];
        }
    }
    if !f.iter().all(|v| v.is_finite()) {
        return Err(OrbitError::Overflow(0.0));
    }
    let inv_scale = [g[0].abs().max(f64::MIN_POSITIVE), xs * xs, g[2].abs()];
    let mut residual = (0..6 * m).map(|k| f[k].abs()).fold(0.0, f64::max) / xs;
    residual = residual.max(f[p].abs() / (norm(&phase.normal) * xs));
    for j in 0..3 {
        residual = residual.max(f[p + 1 + j].abs() / inv_scale[j].max(f64::MIN_POSITIVE));
    }
    Ok(Eval {
        f,
        jac,
        segs,
        closure,
        residual,
    })
}

/// Solves the dense system `a x = b` by LU with partial pivoting (`None` if singular).
pub(crate) fn solve_dense(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if !(a[p][c].abs() > 0.0 && a[p][c].is_finite()) {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        let (top, bottom) = a.split_at_mut(c + 1);
        let pivot_row = &top[c];
        for (k, row) in bottom.iter_mut().enumerate() {
            let fac = row[c] / pivot_row[c];
            if fac != 0.0 {
                for q in c..n {
                    row[q] -= fac * pivot_row[q];
                }
                b[c + 1 + k] -= fac * b[c];
            }
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}
