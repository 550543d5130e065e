//! Body tensors: the 6×6 generalized mass matrix `[[M, S], [Sᵀ, I]]` relating the
//! momenta `(P, L)` to the velocities `(U, Ω)` (paper §2, eq. kirchAJconst), and the
//! ellipsoid body of Lamb (Hydrodynamics, Arts. 114, 115, 118; paper §2.1).
//!
//! Lamb's coefficients are Carlson integrals:
//! `α = abc ∫₀^∞ dλ / ((a²+λ) Δ) = ⅔ abc R_D(b², c², a²)` and cyclic, with
//! `Δ = √((a²+λ)(b²+λ)(c²+λ))`; `α + β + γ = 2`.
//!
//! The added mass `ρ_f V α/(2 − α)` is evaluated as `ρ_f V α/(β + γ)`: for a thin disk
//! moving broadside `α → 2` and `2 − α ∝ c/a` cancels completely (at `b = 1e-16` the
//! disk's `M_b` came out 3.77 instead of 8/3); the sum of two positive terms does not.
//! Each `R_D` keeps its relative accuracy at any ratio of its arguments (Carlson's
//! duplication, rescaled into range by the `ellip` crate), so `α, β, γ` do too; the
//! tests check every tensor entry against mpmath (160 digits) to 1e-12 relative for
//! aspect ratios down to 1e-60 (`tests/extreme_aspect.rs`).
//!
//! The fluid moment of inertia `(b²−c²)²(γ−β) / (2(b²−c²) + (b²+c²)(β−γ))` is 0/0 for a
//! spheroid. Writing `γ − β = (b²−c²) J_bc` with
//! `J_bc = abc ∫₀^∞ dλ / ((b²+λ)(c²+λ)Δ)` removes the cancellation:
//! `I_fluid,a = (4π/15) ρ_f abc (b²−c²)² J_bc / (2 − (b²+c²) J_bc)`, finite (and zero) for
//! `b = c`; its denominator is evaluated as `α + 2K`, `K = abc ∫ λ dλ/((b²+λ)(c²+λ)Δ)`,
//! which does not cancel for a thin disk. `J` is a difference of two Carlson `R_D` divided by `b² − c²`, computed by a
//! duplication recurrence that never forms the difference (`cross_carlson`); the tests
//! check it against the difference where that does not cancel and against an exp-sinh
//! quadrature everywhere.

use crate::DynamicsError;

/// A 3-vector.
pub type Vec3 = [f64; 3];
/// A 3×3 matrix, row major.
pub type Mat3 = [[f64; 3]; 3];
/// A state `x = (P, L)` or a velocity `(U, Ω)`.
pub type State = [f64; 6];

/// Semiaxes and densities of a uniform ellipsoid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ellipsoid {
    /// Semiaxis along the body's `a` (first) axis.
    pub a: f64,
    /// Semiaxis along `b`.
    pub b: f64,
    /// Semiaxis along `c`.
    pub c: f64,
    /// Solid density `ρ_s`.
    pub rho_s: f64,
    /// Fluid density `ρ_f`.
    pub rho_f: f64,
}

impl Ellipsoid {
    /// The paper's body (§2.1): `a, b, c = 1, 0.8, 0.6`, `ρ_s = ρ_f = 1`; defined here
    /// once for every crate, spec default and command-line default.
    pub const PAPER: Ellipsoid = Ellipsoid {
        a: 1.0,
        b: 0.8,
        c: 0.6,
        rho_s: 1.0,
        rho_f: 1.0,
    };
}

impl Default for Ellipsoid {
    /// The paper's body, [`Ellipsoid::PAPER`].
    fn default() -> Self {
        Self::PAPER
    }
}

/// A rigid body in an ideal fluid: its generalized mass matrix and what it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    m: Mat3,
    i: Mat3,
    s: Mat3,
    /// Inverse of the 6×6 generalized mass matrix.
    kinv: [[f64; 6]; 6],
    /// `Some((1/M, 1/I))` when `M`, `I` are diagonal and `S = 0` (the fast path).
    diag_inv: Option<(Vec3, Vec3)>,
    solid_mass: Option<f64>,
    abg: Option<Vec3>,
    ellipsoid: Option<Ellipsoid>,
}

/// Semiaxes and densities are accepted in `[1e-30, 1e30]`: the tensors are products of
/// up to five of them (`ρ a b c (b² + c²)`), which must stay within the `f64` range.
fn check_positive(name: &'static str, value: f64) -> Result<(), DynamicsError> {
    if value.is_finite() && (1e-30..=1e30).contains(&value) {
        Ok(())
    } else {
        Err(DynamicsError::InvalidParameter {
            name,
            value,
            allowed: "a number in [1e-30, 1e30]",
        })
    }
}

/// Lamb's `α, β, γ` for semiaxes `a, b, c` (Carlson form, `α + β + γ = 2`). Each semiaxis
/// must be a number in `[1e-30, 1e30]`, as in [`Body::ellipsoid`].
pub fn lamb_coefficients(a: f64, b: f64, c: f64) -> Result<Vec3, DynamicsError> {
    check_positive("a", a)?;
    check_positive("b", b)?;
    check_positive("c", c)?;
    let (a2, b2, c2) = (a * a, b * b, c * c);
    let abc = a * b * c;
    // R_D(x, y, z) needs x, y ≥ 0 and z > 0: guaranteed by the checks above.
    let rd = |x: f64, y: f64, z: f64| {
        ellip::elliprd(x, y, z).map_err(|_| DynamicsError::InvalidParameter {
            name: "semiaxes",
            value: x.min(y).min(z).sqrt(),
            allowed: "positive numbers (Carlson's R_D)",
        })
    };
    Ok([
        2.0 / 3.0 * abc * rd(b2, c2, a2)?,
        2.0 / 3.0 * abc * rd(c2, a2, b2)?,
        2.0 / 3.0 * abc * rd(a2, b2, c2)?,
    ])
}

/// `J_yz = abc ∫₀^∞ dλ / ((y+λ)(z+λ)Δ)` for squared semiaxes `x2, y2, z2` (see module docs).
fn lamb_cross_integral(abc: f64, x2: f64, y2: f64, z2: f64) -> f64 {
    // J_yz = abc ∫ (x+t)^{-1/2} (y+t)^{-3/2} (z+t)^{-3/2} dt = ⅔ abc E(x, y, z)
    2.0 / 3.0 * abc * cross_carlson(x2, y2, z2)
}

/// `E(x, y, z) = (R_D(x, z, y) − R_D(x, y, z)) / (z − y) = (3/2) ∫₀^∞ dt /
/// (√(x+t) (y+t)^{3/2} (z+t)^{3/2})`, without the cancellation of the difference.
///
/// Carlson's duplication `R_D(x, y, z) = ¼ R_D(x', y', z') + 3 / (√z (z + λ))`, with
/// `λ = √x√y + √y√z + √z√x` and `x' = (x + λ)/4` (and `y'`, `z'`), uses one `λ` for both
/// orderings `R_D(x, y, z)` and `R_D(x, z, y)`, and `z' − y' = (z − y)/4`. Subtracting and
/// dividing by `z − y`,
///
/// `E(x, y, z) = E(x', y', z') / 16 + 3 T`, where
/// `T = (1/(√y (y+λ)) − 1/(√z (z+λ))) / (z − y)
///    = (y + √y√z + z + λ) / ((√y + √z) √y √z (y+λ)(z+λ))`
///
/// (factor `√z(z+λ) − √y(y+λ) = (√z − √y)(y + √y√z + z + λ)` and
/// `√z − √y = (z − y)/(√z + √y)`): a sum of positive terms, finite for `y = z`. The
/// arguments converge to a common value `A` (their spread shrinks by 4 per step) while
/// the remainder's weight falls by 16; the remainder is `E ≈ (3/5) A^{-5/2}` with the
/// exponent-weighted mean `A = (x + 3y + 3z)/7`, exact to first order in the spread.
/// Stops when the weighted remainder is below `1e-17` of the sum and the spread below
/// `1e-4` (then the remainder's own error is below `1e-8` of it): about 15 steps of three
/// square roots each, against a 641-point quadrature before.
fn cross_carlson(mut x: f64, mut y: f64, mut z: f64) -> f64 {
    let mut sum = 0.0;
    let mut weight = 1.0;
    for _ in 0..200 {
        let (sx, sy, sz) = (x.sqrt(), y.sqrt(), z.sqrt());
        let lam = sx * sy + sy * sz + sz * sx;
        let t = (y + sy * sz + z + lam) / ((sy + sz) * sy * sz) / ((y + lam) * (z + lam));
        sum += weight * 3.0 * t;
        x = 0.25 * (x + lam);
        y = 0.25 * (y + lam);
        z = 0.25 * (z + lam);
        weight /= 16.0;
        let a = (x + 3.0 * y + 3.0 * z) / 7.0;
        let tail = weight * 0.6 / (a * a * a.sqrt());
        let spread = (x.max(y).max(z) - x.min(y).min(z)) / a;
        if tail <= 1e-17 * sum && spread <= 1e-4 {
            return sum + tail;
        }
    }
    let a = (x + 3.0 * y + 3.0 * z) / 7.0;
    sum + weight * 0.6 / (a * a * a.sqrt())
}

impl Body {
    /// The body of a uniform ellipsoid in a fluid (paper §2.1, Lamb Arts. 114–118).
    /// Any positive semiaxes (spheroids and spheres included) and positive densities.
    pub fn ellipsoid(e: Ellipsoid) -> Result<Self, DynamicsError> {
        check_positive("a", e.a)?;
        check_positive("b", e.b)?;
        check_positive("c", e.c)?;
        check_positive("rho_s", e.rho_s)?;
        check_positive("rho_f", e.rho_f)?;
        let (a, b, c) = (e.a, e.b, e.c);
        let (a2, b2, c2) = (a * a, b * b, c * c);
        let abc = a * b * c;
        let vol = 4.0 * std::f64::consts::PI / 3.0 * abc;
        let abg = lamb_coefficients(a, b, c)?;
        let mut m = [[0.0; 3]; 3];
        for n in 0..3 {
            // 2 − α = β + γ (α + β + γ = 2): a sum of positive terms. The difference
            // cancels for a thin disk moving broadside (α → 2, 2 − α ∝ c/a): at
            // b = 1e-16 it kept no correct digit. Where α ≤ 1, 2 − α ≥ 1 loses nothing and
            // is kept (the tensors of ordinary bodies stay bitwise what they were)
            let rest = if abg[n] > 1.0 {
                abg[(n + 1) % 3] + abg[(n + 2) % 3]
            } else {
                2.0 - abg[n]
            };
            m[n][n] = e.rho_s * vol + e.rho_f * vol * abg[n] / rest;
        }
        // (axis, the other two squared semiaxes y², z², and x² of the axis itself)
        let sq = [a2, b2, c2];
        let e_axes = [a, b, c];
        let mut inertia = [[0.0; 3]; 3];
        for n in 0..3 {
            let (y2, z2, x2) = (sq[(n + 1) % 3], sq[(n + 2) % 3], sq[n]);
            let solid = e.rho_s * vol / 5.0 * (y2 + z2);
            let j = lamb_cross_integral(abc, x2, y2, z2);
            // (y − z)(y + z): relative accuracy of a few ulps also for y ≈ z
            let (y, z) = (e_axes[(n + 1) % 3], e_axes[(n + 2) % 3]);
            // (only within 1 % of a spheroid: elsewhere y² − z² loses at most ≈ 2e-14 and
            // is kept, so the tensors of ordinary bodies stay bitwise what they were)
            let d = if (y2 - z2).abs() < 1e-2 * y2.max(z2) {
                (y - z) * (y + z)
            } else {
                y2 - z2
            };
            // 2 − (y²+z²) J = α_x + 2K with K = abc ∫ λ dλ / ((y²+λ)(z²+λ)Δ) > 0 (from
            // α+β+γ = 2 and (y²+z²) = (y²+λ) + (z²+λ) − 2λ), and K = β_y − z² J for
            // z ≤ y (else γ_z − y² J), a difference that cannot cancel much; the direct
            // form cancels for a thin disk rotating about a diameter (2 − … ∝ c/a)
            let (by, gz) = (abg[(n + 1) % 3], abg[(n + 2) % 3]);
            let k = if z2 <= y2 { by - z2 * j } else { gz - y2 * j };
            let fluid = e.rho_f * vol / 5.0 * d * d * j / (abg[n] + 2.0 * k);
            inertia[n][n] = solid + fluid;
        }
        let mut body = Self::from_tensors(m, inertia, [[0.0; 3]; 3])?;
        body.solid_mass = Some(e.rho_s * vol);
        body.abg = Some(abg);
        body.ellipsoid = Some(e);
        Ok(body)
    }

    /// The paper's body (§2.1).
    pub fn paper() -> Self {
        Self::ellipsoid(Ellipsoid::default()).expect("the paper's body is valid")
    }

    /// A body from explicit tensors: `M`, `I` symmetric, `S` arbitrary, such that the
    /// 6×6 matrix `[[M, S], [Sᵀ, I]]` is symmetric positive definite.
    pub fn from_tensors(m: Mat3, i: Mat3, s: Mat3) -> Result<Self, DynamicsError> {
        for (name, t) in [("M", &m), ("I", &i), ("S", &s)] {
            for row in t {
                for &v in row {
                    if !v.is_finite() {
                        return Err(DynamicsError::InvalidTensor {
                            name,
                            reason: format!("entry {v} is not finite"),
                        });
                    }
                }
            }
        }
        for (name, t) in [("M", &m), ("I", &i)] {
            let scale = t.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
            for r in 0..3 {
                for c in 0..r {
                    if (t[r][c] - t[c][r]).abs() > 1e-12 * scale {
                        return Err(DynamicsError::InvalidTensor {
                            name,
                            reason: format!(
                                "not symmetric: [{r}][{c}] = {} but [{c}][{r}] = {}",
                                t[r][c], t[c][r]
                            ),
                        });
                    }
                }
            }
        }
        let mut k = [[0.0; 6]; 6];
        for r in 0..3 {
            for c in 0..3 {
                k[r][c] = 0.5 * (m[r][c] + m[c][r]);
                k[r + 3][c + 3] = 0.5 * (i[r][c] + i[c][r]);
                k[r][c + 3] = s[r][c];
                k[c + 3][r] = s[r][c];
            }
        }
        let kinv = spd_inverse(&k).ok_or_else(|| DynamicsError::InvalidTensor {
            name: "[[M, S], [S^T, I]]",
            reason: "the generalized mass matrix is not positive definite".into(),
        })?;
        let diagonal = (0..3).all(|r| {
            (0..3).all(|c| (r == c || (m[r][c] == 0.0 && i[r][c] == 0.0)) && s[r][c] == 0.0)
        });
        let diag_inv = diagonal.then(|| {
            (
                [1.0 / m[0][0], 1.0 / m[1][1], 1.0 / m[2][2]],
                [1.0 / i[0][0], 1.0 / i[1][1], 1.0 / i[2][2]],
            )
        });
        let sym = |t: &Mat3| {
            let mut o = *t;
            for r in 0..3 {
                for c in 0..3 {
                    o[r][c] = 0.5 * (t[r][c] + t[c][r]);
                }
            }
            o
        };
        Ok(Self {
            m: sym(&m),
            i: sym(&i),
            s,
            kinv,
            diag_inv,
            solid_mass: None,
            abg: None,
            ellipsoid: None,
        })
    }

    /// A body with diagonal `M = diag(m)`, `I = diag(i)` and `S = 0`.
    pub fn diagonal(m: Vec3, i: Vec3) -> Result<Self, DynamicsError> {
        let d = |v: Vec3| [[v[0], 0.0, 0.0], [0.0, v[1], 0.0], [0.0, 0.0, v[2]]];
        Self::from_tensors(d(m), d(i), [[0.0; 3]; 3])
    }

    /// The mass tensor `M`.
    pub fn m(&self) -> &Mat3 {
        &self.m
    }
    /// The inertia tensor `I`.
    pub fn i(&self) -> &Mat3 {
        &self.i
    }
    /// The propeller tensor `S`.
    pub fn s(&self) -> &Mat3 {
        &self.s
    }
    /// Diagonal of `M`.
    pub fn m_diag(&self) -> Vec3 {
        [self.m[0][0], self.m[1][1], self.m[2][2]]
    }
    /// Diagonal of `I`.
    pub fn i_diag(&self) -> Vec3 {
        [self.i[0][0], self.i[1][1], self.i[2][2]]
    }
    /// Whether `M`, `I` are diagonal and `S = 0` (planar modes exist in the paper's form).
    pub fn is_diagonal(&self) -> bool {
        self.diag_inv.is_some()
    }
    /// Solid mass `M_s = ρ_s·(4π/3)abc` for an ellipsoid.
    pub fn solid_mass(&self) -> Option<f64> {
        self.solid_mass
    }
    /// Lamb's `(α, β, γ)` for an ellipsoid.
    pub fn lamb_abg(&self) -> Option<Vec3> {
        self.abg
    }
    /// The ellipsoid this body was made from.
    pub fn ellipsoid_params(&self) -> Option<Ellipsoid> {
        self.ellipsoid
    }

    /// Velocities `(U, Ω) = K⁻¹ (P, L)`.
    #[inline]
    pub fn velocities(&self, x: &State) -> State {
        if let Some((im, ii)) = &self.diag_inv {
            [
                x[0] * im[0],
                x[1] * im[1],
                x[2] * im[2],
                x[3] * ii[0],
                x[4] * ii[1],
                x[5] * ii[2],
            ]
        } else {
            let mut v = [0.0; 6];
            for r in 0..6 {
                v[r] = (0..6).map(|c| self.kinv[r][c] * x[c]).sum();
            }
            v
        }
    }

    /// The Kirchhoff equations (paper eq. kirch): `Ṗ = P × Ω`, `L̇ = L × Ω + P × U`.
    #[inline]
    pub fn rhs(&self, x: &State) -> State {
        let v = self.velocities(x);
        let (p, l) = ([x[0], x[1], x[2]], [x[3], x[4], x[5]]);
        let (u, w) = ([v[0], v[1], v[2]], [v[3], v[4], v[5]]);
        let pw = cross(&p, &w);
        let lw = cross(&l, &w);
        let pu = cross(&p, &u);
        [
            pw[0],
            pw[1],
            pw[2],
            lw[0] + pu[0],
            lw[1] + pu[1],
            lw[2] + pu[2],
        ]
    }

    /// The tangent map `J(x) δ` of the Kirchhoff equations: the right-hand side is the
    /// quadratic form `f(x) = F(x, x)` (`F` bilinear), so `J(x) δ = F(x, δ) + F(δ, x)`,
    /// i.e. with `(U, Ω) = K⁻¹x`, `(u, ω) = K⁻¹δ`:
    /// `δṖ = δP × Ω + P × ω`, `δL̇ = δL × Ω + L × ω + δP × U + P × u`.
    #[inline]
    pub fn tangent(&self, x: &State, d: &State) -> State {
        let v = self.velocities(x);
        let dv = self.velocities(d);
        let (p, l) = ([x[0], x[1], x[2]], [x[3], x[4], x[5]]);
        let (dp, dl) = ([d[0], d[1], d[2]], [d[3], d[4], d[5]]);
        let (u, w) = ([v[0], v[1], v[2]], [v[3], v[4], v[5]]);
        let (du, dw) = ([dv[0], dv[1], dv[2]], [dv[3], dv[4], dv[5]]);
        let a = cross(&dp, &w);
        let b = cross(&p, &dw);
        let c1 = cross(&dl, &w);
        let c2 = cross(&l, &dw);
        let c3 = cross(&dp, &u);
        let c4 = cross(&p, &du);
        [
            a[0] + b[0],
            a[1] + b[1],
            a[2] + b[2],
            c1[0] + c2[0] + c3[0] + c4[0],
            c1[1] + c2[1] + c3[1] + c4[1],
            c1[2] + c2[2] + c3[2] + c4[2],
        ]
    }

    /// The Jacobian `∂ẋ/∂x` of [`Body::rhs`] at `x` (row = component of ẋ): the tangent
    /// map applied to the unit vectors. The equations are quadratic, so the Jacobian is
    /// linear in `x`.
    pub fn jacobian(&self, x: &State) -> [[f64; 6]; 6] {
        let mut jac = [[0.0; 6]; 6];
        for n in 0..6 {
            let mut e = [0.0; 6];
            e[n] = 1.0;
            let col = self.tangent(x, &e);
            for r in 0..6 {
                jac[r][n] = col[r];
            }
        }
        jac
    }

    /// The three invariants at `x`.
    pub fn invariants(&self, x: &State) -> Invariants {
        let v = self.velocities(x);
        Invariants {
            energy: 0.5 * (0..6).map(|n| v[n] * x[n]).sum::<f64>(),
            p_dot_p: x[0] * x[0] + x[1] * x[1] + x[2] * x[2],
            l_dot_p: x[0] * x[3] + x[1] * x[4] + x[2] * x[5],
        }
    }
}

/// The conserved quantities of the Kirchhoff equations (paper §2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Invariants {
    /// `E = ½(U·P + Ω·L)`.
    pub energy: f64,
    /// `P·P`.
    pub p_dot_p: f64,
    /// `L·P`.
    pub l_dot_p: f64,
}

impl Invariants {
    /// Largest relative drift of each invariant from `self` to `other`, relative to
    /// `max(|self|, scale)`; `L·P` is measured against `scale = |P|·|L|` when given,
    /// since it may vanish.
    pub fn drift(&self, other: &Invariants, lp_scale: f64) -> [f64; 3] {
        let rel = |a: f64, b: f64, s: f64| (b - a).abs() / a.abs().max(s).max(f64::MIN_POSITIVE);
        [
            rel(self.energy, other.energy, 0.0),
            rel(self.p_dot_p, other.p_dot_p, 0.0),
            rel(self.l_dot_p, other.l_dot_p, lp_scale),
        ]
    }
}

/// `a × b`.
#[inline]
pub fn cross(a: &Vec3, b: &Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Inverse of a symmetric positive definite 6×6 matrix by Cholesky; `None` if not SPD.
///
/// A pivot counts as positive when it exceeds `1e-13` times its own diagonal entry: the
/// test is invariant under `K → D K D` for any positive diagonal `D`, so it does not
/// depend on the units of `M` (mass) and `I` (mass·length²), nor on the size of the
/// body (the paper's body scaled by 1e-8 or 1e8 is accepted).
fn spd_inverse(k: &[[f64; 6]; 6]) -> Option<[[f64; 6]; 6]> {
    let mut lo = [[0.0; 6]; 6];
    for r in 0..6 {
        for c in 0..=r {
            let mut sum = k[r][c];
            for q in 0..c {
                sum -= lo[r][q] * lo[c][q];
            }
            if r == c {
                if !(k[r][r] > 0.0 && sum > 1e-13 * k[r][r]) {
                    return None;
                }
                lo[r][r] = sum.sqrt();
            } else {
                lo[r][c] = sum / lo[c][c];
            }
        }
    }
    let mut inv = [[0.0; 6]; 6];
    for col in 0..6 {
        // solve L y = e_col, then Lᵀ x = y
        let mut y = [0.0; 6];
        for r in 0..6 {
            let mut s = if r == col { 1.0 } else { 0.0 };
            for q in 0..r {
                s -= lo[r][q] * y[q];
            }
            y[r] = s / lo[r][r];
        }
        let mut x = [0.0; 6];
        for r in (0..6).rev() {
            let mut s = y[r];
            for q in r + 1..6 {
                s -= lo[q][r] * x[q];
            }
            x[r] = s / lo[r][r];
        }
        for r in 0..6 {
            inv[r][col] = x[r];
        }
    }
    Some(inv)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::assert_close;

    #[test]
    fn paper_body_values() {
        // paper §2.1, printed to 4 decimals
        let b = Body::paper();
        let m = b.m_diag();
        let i = b.i_diag();
        for (x, y) in m.iter().zip([2.6455, 2.9464, 3.6059]) {
            assert!((x - y).abs() <= 5e-5, "M {x} vs {y}");
        }
        for (x, y) in i.iter().zip([0.4275, 0.6383, 0.6769]) {
            assert!((x - y).abs() <= 5e-5, "I {x} vs {y}");
        }
        assert!((b.solid_mass().unwrap() - 2.0106).abs() <= 5e-5);
        let abg = b.lamb_abg().unwrap();
        assert_close(abg.iter().sum::<f64>(), 2.0, 1e-14, 0.0);
    }

    /// `∫₀^∞ f(λ) dλ` by the exp-sinh rule `λ = s·exp(π/2 · sinh t)`, step `h = 1/64`,
    /// `|t| ≤ 5` (641 points): the former production algorithm, kept as the independent
    /// reference. The integrands are smooth, positive and decay like `λ^{-7/2}`.
    fn exp_sinh_quadrature(f: impl Fn(f64) -> f64, scale: f64) -> f64 {
        let h = 1.0 / 64.0;
        let half_pi = std::f64::consts::FRAC_PI_2;
        let mut sum = 0.0;
        let n = (5.0 / h) as i32;
        for j in -n..=n {
            let t = j as f64 * h;
            let lam = scale * (half_pi * t.sinh()).exp();
            let term = f(lam) * half_pi * t.cosh() * lam;
            if term.is_finite() {
                sum += term;
            }
        }
        sum * h
    }

    /// `J_yz / abc` by quadrature.
    fn cross_quadrature(x2: f64, y2: f64, z2: f64) -> f64 {
        exp_sinh_quadrature(
            |l| 1.0 / ((y2 + l) * (z2 + l) * ((x2 + l) * (y2 + l) * (z2 + l)).sqrt()),
            (x2 * y2 * z2).cbrt(),
        )
    }

    /// Shapes from needles to disks, near-spheroids of both kinds, and spheroids exactly.
    fn shapes() -> Vec<(f64, f64, f64)> {
        let mut v = vec![
            (1.0, 0.8, 0.6),
            (3.0, 1.0, 0.2),
            (1.0, 2.0, 5.0),
            (1.0, 1.0, 1.0),
        ];
        for &s in &[1e-3, 0.01, 0.1, 0.5, 0.9, 1.0, 1.1, 2.0, 10.0, 100.0, 1e3] {
            for &d in &[0.0, 1e-12, 1e-8, 1e-5, 1e-3, 0.1, 0.5] {
                // axis x with the two others y, z = s·(1, 1 + d): every aspect ratio
                v.push((1.0, s, s * (1.0 + d)));
                v.push((s * (1.0 + d), 1.0, s));
            }
        }
        v
    }

    #[test]
    fn analytic_cross_integral_matches_quadrature() {
        // against the exp-sinh quadrature at every shape, all three axes: the integrand
        // is positive (condition 1), the quadrature's sum of 641 positive terms is
        // accurate to a few 1e-16; 1e-14 is ≈ 45 ulps.
        let mut worst = 0.0f64;
        for (a, b, c) in shapes() {
            let sq = [a * a, b * b, c * c];
            for n in 0..3 {
                let (x2, y2, z2) = (sq[n], sq[(n + 1) % 3], sq[(n + 2) % 3]);
                let fast = cross_carlson(x2, y2, z2) * 2.0 / 3.0;
                let reference = cross_quadrature(x2, y2, z2);
                let rel = (fast - reference).abs() / reference;
                worst = worst.max(rel);
                assert!(
                    rel <= 1e-14,
                    "({a}, {b}, {c}) axis {n}: {fast:e} vs {reference:e}"
                );
            }
        }
        eprintln!("worst relative difference to the quadrature: {worst:e}");
    }

    #[test]
    fn analytic_cross_integral_matches_carlson() {
        // J_yz (y − z) = γ − β ... as a difference of R_D; the difference has the condition
        // number κ = (R_D(x,z,y) + R_D(x,y,z)) / |R_D(x,z,y) − R_D(x,y,z)|: agree to 8 ulps·κ.
        let eps = f64::EPSILON;
        for (a, b, c) in shapes() {
            let sq = [a * a, b * b, c * c];
            for n in 0..3 {
                let (x2, y2, z2) = (sq[n], sq[(n + 1) % 3], sq[(n + 2) % 3]);
                if y2 == z2 {
                    continue;
                }
                let d1 = ellip::elliprd(x2, z2, y2).unwrap();
                let d2 = ellip::elliprd(x2, y2, z2).unwrap();
                let kappa = (d1 + d2) / (d1 - d2).abs();
                let diff = (d1 - d2) / (z2 - y2);
                let fast = cross_carlson(x2, y2, z2);
                let rel = (fast - diff).abs() / fast;
                assert!(
                    rel <= 8.0 * eps * kappa,
                    "({a}, {b}, {c}) axis {n}: {rel:e}, κ {kappa:e}"
                );
            }
        }
        // and, through Body, γ − β = (b² − c²) J_bc at the paper's body
        let abg = lamb_coefficients(1.0, 0.8, 0.6).unwrap();
        let j = lamb_cross_integral(0.48, 1.0, 0.64, 0.36);
        assert_close(j * (0.64 - 0.36), abg[2] - abg[1], 1e-14, 0.0);
    }

    #[test]
    fn analytic_cross_integral_at_equal_arguments() {
        // x = y = z = A: E = (3/2)∫ (A+t)^{-7/2} dt = (3/5) A^{-5/2}
        for &a in &[1e-20, 0.3, 1.0, 7.0, 1e20] {
            assert_close(cross_carlson(a, a, a), 0.6 / (a * a * a.sqrt()), 1e-15, 0.0);
        }
        // y = z ≠ x: R_C(x, y) = ½∫ (x+t)^{-1/2} (y+t)^{-1} dt gives
        // ∂²R_C/∂y² = ∫ (x+t)^{-1/2} (y+t)^{-3} dt, so E = (3/2) ∂²R_C/∂y²; central
        // differences with h = 1e-3 y are good to ≈ 1e-6 (truncation), 1e-5 asserted
        for &(x, y) in &[(0.36f64, 1.0f64), (4.0, 1.0), (1e-6, 1.0), (1e4, 1.0)] {
            let rc = |y: f64| ellip::elliprc(x, y).unwrap();
            let h = 1e-3 * y;
            let second = (rc(y + h) - 2.0 * rc(y) + rc(y - h)) / (h * h);
            assert_close(cross_carlson(x, y, y), 1.5 * second, 1e-5, 0.0);
        }
    }

    #[test]
    fn analytic_sphere_and_spheroid_limits() {
        // sphere: α = β = γ = 2/3, added mass ½ ρ_f V, no added inertia (Lamb Art. 92).
        let s = Body::ellipsoid(Ellipsoid {
            a: 1.5,
            b: 1.5,
            c: 1.5,
            rho_s: 2.0,
            rho_f: 1.0,
        })
        .unwrap();
        let v = 4.0 / 3.0 * std::f64::consts::PI * 1.5f64.powi(3);
        for n in 0..3 {
            assert_close(s.m_diag()[n], 2.0 * v + 0.5 * v, 1e-14, 0.0);
            assert_close(s.i_diag()[n], 2.0 * v / 5.0 * 2.0 * 2.25, 1e-14, 0.0);
        }
        // spheroid: continuous in the limit b → c, never NaN
        let near = |eps: f64| {
            Body::ellipsoid(Ellipsoid {
                a: 1.0,
                b: 0.6 + eps,
                c: 0.6,
                rho_s: 1.0,
                rho_f: 1.0,
            })
            .unwrap()
        };
        let exact = near(0.0);
        assert!(exact.i_diag().iter().all(|v| v.is_finite()));
        for eps in [1e-4, 1e-6, 1e-9] {
            let b = near(eps);
            for n in 0..3 {
                assert_close(b.i_diag()[n], exact.i_diag()[n], 20.0 * eps, 0.0);
                assert_close(b.m_diag()[n], exact.m_diag()[n], 20.0 * eps, 0.0);
            }
        }
    }

    #[test]
    fn invariant_jacobian_matches_finite_differences() {
        let b = Body::from_tensors(
            [[3.0, 0.2, 0.1], [0.2, 2.5, 0.0], [0.1, 0.0, 4.0]],
            [[0.5, 0.01, 0.0], [0.01, 0.6, 0.02], [0.0, 0.02, 0.7]],
            [[0.1, 0.0, 0.05], [0.0, -0.1, 0.0], [0.02, 0.0, 0.0]],
        )
        .unwrap();
        let x = [0.3, -1.2, 0.7, 0.4, 0.1, -0.5];
        let jac = b.jacobian(&x);
        let h = 1e-6;
        for n in 0..6 {
            let (mut xp, mut xm) = (x, x);
            xp[n] += h;
            xm[n] -= h;
            let (fp, fm) = (b.rhs(&xp), b.rhs(&xm));
            for r in 0..6 {
                // quadratic right-hand side: central differences are exact up to rounding
                assert_close(jac[r][n], (fp[r] - fm[r]) / (2.0 * h), 1e-8, 1e-9);
            }
        }
    }

    #[test]
    fn invariant_rhs_conserves_invariants() {
        // d/dt of E, P·P, L·P along the vector field vanish (general tensors).
        let b = Body::from_tensors(
            [[3.0, 0.2, 0.1], [0.2, 2.5, 0.0], [0.1, 0.0, 4.0]],
            [[0.5, 0.01, 0.0], [0.01, 0.6, 0.02], [0.0, 0.02, 0.7]],
            [[0.1, 0.0, 0.05], [0.0, -0.1, 0.0], [0.02, 0.0, 0.0]],
        )
        .unwrap();
        let x = [0.3, -1.2, 0.7, 0.4, 0.1, -0.5];
        let f = b.rhs(&x);
        let v = b.velocities(&x);
        let de: f64 = (0..6).map(|n| v[n] * f[n]).sum();
        let dpp: f64 = 2.0 * (0..3).map(|n| x[n] * f[n]).sum::<f64>();
        let dlp: f64 = (0..3).map(|n| f[n] * x[n + 3] + x[n] * f[n + 3]).sum();
        assert!(de.abs() < 1e-14 && dpp.abs() < 1e-14 && dlp.abs() < 1e-14);
    }

    #[test]
    fn bad_input_is_rejected() {
        let mut e = Ellipsoid {
            b: -1.0,
            ..Ellipsoid::default()
        };
        assert!(matches!(
            Body::ellipsoid(e),
            Err(DynamicsError::InvalidParameter { name: "b", .. })
        ));
        e.b = f64::NAN;
        assert!(Body::ellipsoid(e).is_err());
        let not_spd = Body::diagonal([1.0, 1.0, -1.0], [1.0, 1.0, 1.0]);
        assert!(matches!(not_spd, Err(DynamicsError::InvalidTensor { .. })));
        let asym = Body::from_tensors(
            [[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            [[0.0; 3]; 3],
        );
        assert!(asym.unwrap_err().to_string().contains("not symmetric"));
        // S too large makes the 6×6 matrix indefinite although M and I are SPD
        let big_s = Body::from_tensors(
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            [[2.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
        );
        assert!(big_s.is_err());
    }

    #[test]
    fn regress_lamb_coefficients_reject_bad_semiaxes() {
        // Was a panic in R_D ("R_D arguments are positive") for a negative semiaxis.
        for (a, b, c, name) in [
            (-1.0, 0.8, 0.6, "a"),
            (1.0, 0.0, 0.6, "b"),
            (1.0, 0.8, f64::NAN, "c"),
            (1.0, f64::INFINITY, 0.6, "b"),
        ] {
            match lamb_coefficients(a, b, c) {
                Err(DynamicsError::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
                other => panic!("({a}, {b}, {c}): {other:?}"),
            }
        }
        let abg = lamb_coefficients(1.0, 0.8, 0.6).unwrap();
        assert_close(abg.iter().sum::<f64>(), 2.0, 1e-14, 0.0);
    }

    #[test]
    fn regress_positive_definiteness_is_scale_invariant() {
        // the paper's body scaled by 1e-8 and 1e8: M scales as s³, I as s⁵, so a pivot
        // threshold relative to the largest entry of the whole matrix rejected them
        for scale in [1e-8, 1e8] {
            let e = Ellipsoid {
                a: scale,
                b: 0.8 * scale,
                c: 0.6 * scale,
                ..Ellipsoid::PAPER
            };
            let b = Body::ellipsoid(e).unwrap();
            let p = Body::paper();
            for n in 0..3 {
                assert_close(b.m_diag()[n], p.m_diag()[n] * scale.powi(3), 1e-13, 0.0);
            }
            let t = Body::from_tensors(mat_diag(b.m_diag()), mat_diag(b.i_diag()), [[0.0; 3]; 3]);
            assert!(t.is_ok(), "scale {scale}: {t:?}");
        }
        // still refused: a coupling S that makes the 6×6 matrix indefinite, whatever the
        // units, and a zero inertia
        let mut s = [[0.0; 3]; 3];
        s[0][0] = 2.0;
        let one = mat_diag([1.0; 3]);
        assert!(Body::from_tensors(one, one, s).is_err());
        assert!(Body::from_tensors(one, mat_diag([1.0, 0.0, 1.0]), [[0.0; 3]; 3]).is_err());
    }

    fn mat_diag(d: [f64; 3]) -> Mat3 {
        let mut m = [[0.0; 3]; 3];
        for n in 0..3 {
            m[n][n] = d[n];
        }
        m
    }
}
