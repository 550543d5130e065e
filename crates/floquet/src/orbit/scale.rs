//! The body's scales and the unit body: how the orbit computations are made scale-free.
//!
//! # The symmetry used
//! For a body `(M, I, S)` and positive `m, i`, the body `(M/m, I/i, S/√(m i))` (the *unit
//! body*) has the same motions up to units: with `P = √m P̂`, `L = √i L̂`, `t = √i t̂`,
//! `(P, L)(t)` solves the Kirchhoff equations of the body iff `(P̂, L̂)(t̂)` solves those
//! of the unit body, at the same energy `E = Ê` (`U = Û/√m`, `Ω = Ω̂/√i`). Hence
//! `r = m r̂`, periods `T = √i T̂`, `c = L·P/(|P|√E) = √i ĉ`, and every multiplier is the
//! same. Density scaling by `s` is `(m, i) = (s, s)`; size scaling by `k` is
//! `(k³, k⁵)` (DESIGN.md §9): both are cases of this one map.
//!
//! # The scales
//! [`BodyScales::of`] takes `m = M_max / M_max°`, `i = I_max / I_max°`: the largest
//! diagonal entries of `M` and `I` relative to those of the reference body, the paper's
//! (`M_max° = 3.6059`, `I_max° = 0.6769`, [`BodyScales::REFERENCE`]). Both are invariant
//! under relabelling the axes and exactly doubled when the body's densities are, so the
//! unit body of `2ρ` is bitwise the unit body of `ρ`; the unit body of the paper's body is
//! the paper's body itself (its factors are exactly 1), so the defaults tuned on it keep
//! their results there. The unit body has the reference body's `M_max` and `I_max`; the
//! physical bound of the ratio is `r ≤ 2M_max` (`E ≥ P·P/(2M_max)`).
//!
//! Every continuation of [`orbit_diagram`](super::orbit_diagram) (and of the CLI's `orbit
//! continue`) runs on the unit body and is mapped back with
//! [`BodyScales::family_from_unit`]; so every constant of
//! [`ContinuationOptions`](super::ContinuationOptions) (arclength steps, the period limit,
//! location tolerances, the windows of the planar-mode meeting) is in the unit body's units
//! and the results are scale-free: the same steps, the same events, `r` times `m` and
//! periods times `√i`.

use super::continuation::{FamilyEvent, FamilyPoint, OrbitFamily};
use super::{OrbitError, PeriodicOrbit};
use kirchhoff_dynamics::trajectory::Plane;
use kirchhoff_dynamics::{Body, Invariants, State};

/// The mass and inertia scales of a body relative to the reference body (see the module
/// docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyScales {
    /// `m = M_max / M_max°` (the factor of `r`).
    pub mass: f64,
    /// `i = I_max / I_max°` (`√i` is the factor of time at a given energy).
    pub inertia: f64,
}

fn maxes(body: &Body) -> (f64, f64) {
    let max = |v: [f64; 3]| v.into_iter().fold(0.0f64, f64::max);
    (max(body.m_diag()), max(body.i_diag()))
}

impl BodyScales {
    /// The reference body's `(M_max°, I_max°)`: the paper's body's (`M_c = 3.6059`,
    /// `I_c = 0.6769`, DESIGN.md §1).
    pub fn reference() -> (f64, f64) {
        maxes(&Body::paper())
    }

    /// The scales of `body`: its largest diagonal entries of `M` and `I` over the
    /// reference body's.
    pub fn of(body: &Body) -> Self {
        let ((m, i), (m0, i0)) = (maxes(body), Self::reference());
        Self {
            mass: m / m0,
            inertia: i / i0,
        }
    }

    /// `2·M_max` of the body: the largest ratio `r` of any motion.
    pub fn two_m_max(&self) -> f64 {
        2.0 * self.mass * Self::reference().0
    }

    /// The unit body `(M/m, I/i, S/√(m i))`.
    pub fn unit_body(&self, body: &Body) -> Result<Body, OrbitError> {
        let div = |t: &[[f64; 3]; 3], d: f64| t.map(|row| row.map(|v| v / d));
        Body::from_tensors(
            div(body.m(), self.mass),
            div(body.i(), self.inertia),
            div(body.s(), (self.mass * self.inertia).sqrt()),
        )
        .map_err(|e| OrbitError::InvalidInput {
            name: "body",
            reason: format!(
                "its unit body (M/{:e}, I/{:e}): {e}",
                self.mass, self.inertia
            ),
        })
    }

    /// The factors of `P` and `L` (`√m`, `√i`).
    fn factors(&self) -> (f64, f64) {
        (self.mass.sqrt(), self.inertia.sqrt())
    }

    /// The factor of time (`√i`): a time of the unit body times this is the body's at the
    /// same energy.
    pub fn time(&self) -> f64 {
        self.inertia.sqrt()
    }

    /// A state of the body in the unit body's units (`P/√m`, `L/√i`).
    pub fn state_to_unit(&self, x: &State) -> State {
        let (p, l) = self.factors();
        std::array::from_fn(|k| if k < 3 { x[k] / p } else { x[k] / l })
    }

    /// A state of the unit body in the body's units (`√m P̂`, `√i L̂`).
    pub fn state_from_unit(&self, x: &State) -> State {
        let (p, l) = self.factors();
        std::array::from_fn(|k| if k < 3 { x[k] * p } else { x[k] * l })
    }

    /// The plane `n·x = c` of the body in the unit body's coordinates: `(D n)·x̂ = c`
    /// with `D = diag(√m, √m, √m, √i, √i, √i)`, normalised as `n` is (a coordinate plane
    /// `p_c = v` becomes `p̂_c = v/√m`).
    pub fn plane_to_unit(&self, plane: &Plane) -> Plane {
        let (p, l) = self.factors();
        let d: State = std::array::from_fn(|k| plane.normal[k] * if k < 3 { p } else { l });
        let n0 = plane.normal.iter().map(|v| v * v).sum::<f64>().sqrt();
        let n1 = d.iter().map(|v| v * v).sum::<f64>().sqrt();
        let f = n0 / n1;
        Plane {
            normal: d.map(|v| v * f),
            offset: plane.offset * f,
        }
    }

    /// Invariants of the body in the unit body's units (`P·P/m`, `L·P/√(m i)`, `E`).
    pub fn invariants_to_unit(&self, inv: &Invariants) -> Invariants {
        Invariants {
            energy: inv.energy,
            p_dot_p: inv.p_dot_p / self.mass,
            l_dot_p: inv.l_dot_p / (self.mass * self.inertia).sqrt(),
        }
    }

    /// A periodic orbit of the unit body in the body's units (the state, the period, the
    /// invariants; the multipliers and the relative residuals are the same; the monodromy
    /// and its norm stay those of the unit body).
    pub fn orbit_from_unit(&self, o: &PeriodicOrbit) -> PeriodicOrbit {
        let inv = |v: &Invariants| Invariants {
            energy: v.energy,
            p_dot_p: v.p_dot_p * self.mass,
            l_dot_p: v.l_dot_p * (self.mass * self.inertia).sqrt(),
        };
        PeriodicOrbit {
            x0: self.state_from_unit(&o.x0),
            period: o.period * self.time(),
            targets: inv(&o.targets),
            invariants: inv(&o.invariants),
            ..*o
        }
    }

    /// The factors of the components of a family's unknowns `z = (x₀ … x_{m−1}, T, β, r)`.
    fn z_factors(&self, n: usize) -> Vec<f64> {
        let (p, l) = self.factors();
        let t = n - 5;
        (0..n)
            .map(|k| match k {
                k if k < t => {
                    if k % 6 < 3 {
                        p
                    } else {
                        l
                    }
                }
                k if k == t => self.time(),
                k if k == n - 1 => self.mass,
                // the unfolding parameters β (≈ 0: they absorb the integrator's drift)
                _ => 1.0,
            })
            .collect()
    }

    fn point_from_unit(&self, p: &FamilyPoint) -> FamilyPoint {
        let f = self.z_factors(p.z.len());
        let z: Vec<f64> = p.z.iter().zip(&f).map(|(v, f)| v * f).collect();
        let t: Vec<f64> = p.tangent.iter().zip(&f).map(|(v, f)| v * f).collect();
        let nt = t.iter().map(|v| v * v).sum::<f64>().sqrt();
        let tangent: Vec<f64> = t.iter().map(|v| v / nt).collect();
        FamilyPoint {
            r: p.r * self.mass,
            period: p.period * self.time(),
            x0: self.state_from_unit(&p.x0),
            tangent_r: tangent[tangent.len() - 1],
            z,
            tangent,
            // the same multipliers, relative residuals, arclength and planarity: those of
            // the unit body, which are scale-free
            ..p.clone()
        }
    }

    /// A family of the unit body in the body's units: `r` times `m`, periods and `c`
    /// times `√i`, the states by [`BodyScales::state_from_unit`], the tangents mapped and
    /// renormalised; the arclength `s`, the planar amplitudes, the residuals and the
    /// multipliers stay the unit body's (scale-free) values, and so does an event's
    /// bracket in arclength (one in `r`, of a meeting with a planar mode, is mapped).
    pub fn family_from_unit(&self, fam: OrbitFamily) -> OrbitFamily {
        OrbitFamily {
            c: fam.c * self.time(),
            points: fam.points.iter().map(|p| self.point_from_unit(p)).collect(),
            events: fam
                .events
                .iter()
                .map(|e| FamilyEvent {
                    point: self.point_from_unit(&e.point),
                    bracket: if e.met.is_some() {
                        e.bracket * self.mass
                    } else {
                        e.bracket
                    },
                    ..e.clone()
                })
                .collect(),
            ..fam
        }
    }
}
