//! The planar modes (paper §3.2; DESIGN.md §2): rotation about a body axis `j` with the
//! linear momentum in the plane of the other two axes `i, k`, where `M_i < M_k`
//! (`k` is the flutter axis, the second letter of `F_jk`).
//!
//! With `ρ = r/2 = P·P/(2E)`, `γ = ρ/M_k`, `η = √(2E(1−γ)/I_j)` and
//! `k² = γ/(1−γ)·(M_k − M_i)/M_i` (paper eq. solb, with the axis substitutions stated
//! after it), the orbit through `P = |P| e_k`, `L = I_j η e_j` at `t = 0` is
//!
//! `P_k = |P| cn(ηt | m)`, `P_i = −s |P| sn(ηt | m)`, `L_j = I_j η dn(ηt | m)`,
//!
//! with `m = k²` and `s = (e_j × e_k)·e_i = ±1` (for `j = b`: `s = 1`, the paper's
//! `P_a = −P sn`). Tumbling has `m < 1` (`ρ < M_i`), fluttering `m > 1`
//! (`M_i < ρ < M_k`), evaluated through the reciprocal-modulus identities.
//! The period is `τ = 4 K(m)/η` for `m < 1` and `4 K(1/m)/(kη)` for `m > 1`.

use crate::elliptic::JacobiParam;
use crate::{Body, DynamicsError, State};

/// Axis names in body order.
pub const AXIS_NAMES: [char; 3] = ['a', 'b', 'c'];

/// Tumbling (`k < 1`, end-over-end rotation) or fluttering (`k > 1`, libration).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Family {
    /// `T_j`: `ρ < M_i`.
    Tumble,
    /// `F_jk`: `M_i < ρ < M_k`.
    Flutter,
}

impl Family {
    /// `"tumble"` or `"flutter"`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Family::Tumble => "tumble",
            Family::Flutter => "flutter",
        }
    }
}

/// A planar mode: rotation axis `j` (0, 1, 2 for a, b, c) and family.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Mode {
    /// Rotation axis `j`.
    pub axis: usize,
    /// Tumble or flutter.
    pub family: Family,
}

/// The axes of a mode for a given body: rotation `j`, in-plane `i` (smaller `M`) and
/// flutter axis `k` (larger `M`), and the orientation sign `s = (e_j × e_k)·e_i`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeAxes {
    /// Rotation axis.
    pub j: usize,
    /// In-plane axis with the smaller mass coefficient.
    pub i: usize,
    /// In-plane axis with the larger mass coefficient (the flutter axis).
    pub k: usize,
    /// `(e_j × e_k)·e_i`.
    pub s: f64,
}

impl Mode {
    /// The six modes in the paper's order of appearance: `T_a, T_b, T_c, F_bc, F_cb, F_ac`
    /// (for a body with `M_a < M_b < M_c`).
    pub const ALL: [Mode; 6] = [
        Mode::new(0, Family::Tumble),
        Mode::new(1, Family::Tumble),
        Mode::new(2, Family::Tumble),
        Mode::new(1, Family::Flutter),
        Mode::new(2, Family::Flutter),
        Mode::new(0, Family::Flutter),
    ];

    /// A mode about `axis` (0, 1, 2; [`PlanarOrbit::new`] rejects any other axis).
    pub const fn new(axis: usize, family: Family) -> Self {
        Self { axis, family }
    }

    /// The mode's axes for this body (the flutter axis is the in-plane axis with the
    /// larger mass coefficient; ties go to the later axis).
    pub fn axes(&self, body: &Body) -> ModeAxes {
        let j = self.axis;
        let (p, q) = ((j + 1) % 3, (j + 2) % 3);
        let m = body.m_diag();
        let (i, k) = if m[p] < m[q] { (p, q) } else { (q, p) };
        // e_j × e_{j+1} = e_{j+2}: s = +1 iff k = j+1 (then e_j × e_k = e_i)
        let s = if k == p { 1.0 } else { -1.0 };
        ModeAxes { j, i, k, s }
    }

    /// The name, e.g. `T_a`, `F_bc` (the flutter axis letter depends on the body).
    pub fn name(&self, body: &Body) -> String {
        self.label(body).to_string()
    }

    /// The name as a static string (no allocation: sweeps write it once per row);
    /// `T_?` / `F_??` for an axis outside 0..3.
    pub fn label(&self, body: &Body) -> &'static str {
        const TUMBLE: [&str; 3] = ["T_a", "T_b", "T_c"];
        // [rotation axis j][flutter axis k]; j = k does not occur
        const FLUTTER: [[&str; 3]; 3] = [
            ["F_aa", "F_ab", "F_ac"],
            ["F_ba", "F_bb", "F_bc"],
            ["F_ca", "F_cb", "F_cc"],
        ];
        let ax = self.axes(body);
        match self.family {
            Family::Tumble => TUMBLE.get(ax.j).copied().unwrap_or("T_?"),
            Family::Flutter => FLUTTER
                .get(ax.j)
                .and_then(|r| r.get(ax.k))
                .copied()
                .unwrap_or("F_??"),
        }
    }

    /// Parses `T_a`, `T_b`, `T_c` or `F_jk`; for flutter the second letter must be
    /// this body's flutter axis about `j`.
    pub fn parse(name: &str, body: &Body) -> Result<Self, String> {
        let allowed = || {
            Mode::ALL
                .iter()
                .map(|m| m.name(body))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let letters: Vec<char> = name.chars().collect();
        let axis = |c: char| AXIS_NAMES.iter().position(|&a| a == c);
        let mode = match letters.as_slice() {
            ['T', '_', j] => axis(*j).map(|j| Mode::new(j, Family::Tumble)),
            ['F', '_', j, _] => axis(*j).map(|j| Mode::new(j, Family::Flutter)),
            _ => None,
        };
        match mode {
            Some(m) if m.name(body) == name => Ok(m),
            _ => Err(format!("unknown mode '{name}': allowed {}", allowed())),
        }
    }

    /// The open interval of `r = P·P/E` where the mode exists: `(0, 2M_i)` for tumbling,
    /// `(2M_i, 2M_k)` for flutter (empty when `M_i = M_k`).
    pub fn existence(&self, body: &Body) -> (f64, f64) {
        let ax = self.axes(body);
        let m = body.m_diag();
        match self.family {
            Family::Tumble => (0.0, 2.0 * m[ax.i]),
            Family::Flutter => (2.0 * m[ax.i], 2.0 * m[ax.k]),
        }
    }

    /// The tumble/flutter transition (separatrix) `r = 2M_i` of rotation about this axis.
    pub fn transition(&self, body: &Body) -> f64 {
        2.0 * body.m_diag()[self.axes(body).i]
    }
}

/// A planar periodic orbit, analytic in time.
///
/// The tumbling mode `T_b` of the paper's body at `r = P·P/E = 1` and `E = 1`: the
/// closed form keeps `E` and `P·P` and returns to its initial state after one period:
///
/// ```
/// use kirchhoff_dynamics::Body;
/// use kirchhoff_dynamics::planar::{Family, Mode, PlanarOrbit};
///
/// let body = Body::paper();
/// let orbit = PlanarOrbit::new(&body, Mode::new(1, Family::Tumble), 1.0, 1.0)?;
/// assert_eq!(orbit.mode.name(&body), "T_b");
/// assert!(orbit.m < 1.0); // tumbling
/// for t in [0.0, 0.3 * orbit.period, 0.77 * orbit.period] {
///     let inv = body.invariants(&orbit.state_at(t));
///     assert!((inv.energy - 1.0).abs() <= 1e-14 && (inv.p_dot_p - 1.0).abs() <= 1e-14);
/// }
/// let (x0, x1) = (orbit.initial_state(), orbit.state_at(orbit.period));
/// assert!(x0.iter().zip(&x1).all(|(a, b)| (a - b).abs() <= 1e-13));
/// # Ok::<(), kirchhoff_dynamics::DynamicsError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanarOrbit {
    /// The mode.
    pub mode: Mode,
    /// Its axes.
    pub axes: ModeAxes,
    /// `r = P·P/E`.
    pub ratio: f64,
    /// `E`.
    pub energy: f64,
    /// `|P|`.
    pub p: f64,
    /// `γ = ρ / M_k`.
    pub gamma: f64,
    /// `η = √(2E(1−γ)/I_j)`.
    pub eta: f64,
    /// The parameter `m = k²`.
    pub m: f64,
    /// `1 − m`, computed without cancellation as `(M_i − ρ)/(M_i(1 − γ))`, so that
    /// orbits within `1e-12` (or closer) of the separatrix keep their accuracy.
    pub m1: f64,
    /// The parameter prepared for repeated evaluation.
    pub param: JacobiParam,
    /// The period `τ`.
    pub period: f64,
    /// `I_j`.
    pub inertia_j: f64,
}

impl PlanarOrbit {
    /// The orbit of `mode` at `r = P·P/E = ratio` and energy `E`.
    pub fn new(body: &Body, mode: Mode, ratio: f64, energy: f64) -> Result<Self, DynamicsError> {
        if !body.is_diagonal() {
            return Err(DynamicsError::UnsupportedBody(
                "planar modes need diagonal M and I and S = 0".into(),
            ));
        }
        if mode.axis > 2 {
            return Err(DynamicsError::InvalidParameter {
                name: "axis",
                value: mode.axis as f64,
                allowed: "0, 1 or 2 (a, b, c)",
            });
        }
        if !(ratio.is_finite() && ratio > 0.0) {
            return Err(DynamicsError::InvalidParameter {
                name: "ratio",
                value: ratio,
                allowed: "a finite number > 0",
            });
        }
        if !(energy.is_finite() && energy > 0.0) {
            return Err(DynamicsError::InvalidParameter {
                name: "energy",
                value: energy,
                allowed: "a finite number > 0",
            });
        }
        let (lo, hi) = mode.existence(body);
        if !(ratio > lo && ratio < hi) {
            return Err(DynamicsError::ModeDoesNotExist {
                mode: mode.name(body),
                ratio,
                range: format!("{lo} < r < {hi}"),
            });
        }
        let axes = mode.axes(body);
        let mm = body.m_diag();
        let (mi, mk) = (mm[axes.i], mm[axes.k]);
        let ij = body.i_diag()[axes.j];
        let rho = 0.5 * ratio;
        let gamma = rho / mk;
        let eta = (2.0 * energy * (1.0 - gamma) / ij).sqrt();
        let m = gamma / (1.0 - gamma) * (mk - mi) / mi;
        // 1 − m = (M_i(1−γ) − γ(M_k − M_i)) / (M_i(1−γ)) = (M_i − ρ) / (M_i(1−γ)); M_i − ρ
        // is exact in floating point near the separatrix (Sterbenz).
        let m1 = (mi - rho) / (mi * (1.0 - gamma));
        let param = JacobiParam::from_m1(m1);
        let period = 4.0 * param.quarter_period() / eta;
        Ok(Self {
            mode,
            axes,
            ratio,
            energy,
            p: (ratio * energy).sqrt(),
            gamma,
            eta,
            m,
            m1,
            param,
            period,
            inertia_j: ij,
        })
    }

    /// The modulus `k = √m`.
    pub fn k(&self) -> f64 {
        self.m.sqrt()
    }

    /// Tumble (`m < 1`) or flutter (`m > 1`).
    pub fn family(&self) -> Family {
        self.mode.family
    }

    /// The state at `t = 0`: `P = |P| e_k`, `L = I_j η e_j`.
    pub fn initial_state(&self) -> State {
        self.state_at(0.0)
    }

    /// The in-plane components `(P_i, P_k, L_j)` at time `t` (closed form).
    #[inline]
    pub fn in_plane_at(&self, t: f64) -> [f64; 3] {
        let [sn, cn, dn] = self.param.sn_cn_dn(self.eta * t);
        [
            -self.axes.s * self.p * sn,
            self.p * cn,
            self.inertia_j * self.eta * dn,
        ]
    }

    /// The full state `(P, L)` at time `t` (closed form).
    pub fn state_at(&self, t: f64) -> State {
        let [pi, pk, lj] = self.in_plane_at(t);
        let mut x = [0.0; 6];
        x[self.axes.i] = pi;
        x[self.axes.k] = pk;
        x[3 + self.axes.j] = lj;
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::assert_close;

    #[test]
    fn paper_mode_names_and_ranges() {
        let b = Body::paper();
        let names: Vec<String> = Mode::ALL.iter().map(|m| m.name(&b)).collect();
        assert_eq!(names, ["T_a", "T_b", "T_c", "F_bc", "F_cb", "F_ac"]);
        let m = b.m_diag();
        // DESIGN.md §2 table, in ρ = r/2
        let expect = [
            (0.0, m[1]),
            (0.0, m[0]),
            (0.0, m[0]),
            (m[0], m[2]),
            (m[0], m[1]),
            (m[1], m[2]),
        ];
        for (mode, (lo, hi)) in Mode::ALL.iter().zip(expect) {
            assert_eq!(mode.existence(&b), (2.0 * lo, 2.0 * hi));
            assert_eq!(Mode::parse(&mode.name(&b), &b), Ok(*mode));
        }
        assert!(Mode::parse("F_ab", &b).is_err());
        assert!(Mode::parse("T_d", &b).unwrap_err().contains("allowed T_a"));
    }

    #[test]
    fn analytic_orbit_satisfies_equations_and_invariants() {
        let b = Body::paper();
        for mode in Mode::ALL {
            let (lo, hi) = mode.existence(&b);
            for frac in [0.1, 0.5, 0.9] {
                let r = lo + frac * (hi - lo);
                let orb = PlanarOrbit::new(&b, mode, r, 1.3).unwrap();
                let inv0 = b.invariants(&orb.initial_state());
                assert_close(inv0.energy, 1.3, 1e-14, 0.0);
                assert_close(inv0.p_dot_p, r * 1.3, 1e-14, 0.0);
                for t in [0.1, 0.37 * orb.period, 0.9 * orb.period] {
                    let x = orb.state_at(t);
                    let inv = b.invariants(&x);
                    assert_close(inv.energy, 1.3, 1e-13, 0.0);
                    assert_close(inv.p_dot_p, r * 1.3, 1e-13, 0.0);
                    // time derivative by central differences equals the Kirchhoff rhs
                    let h = 1e-5 * orb.period;
                    let (xp, xm) = (orb.state_at(t + h), orb.state_at(t - h));
                    let f = b.rhs(&x);
                    for n in 0..6 {
                        assert_close((xp[n] - xm[n]) / (2.0 * h), f[n], 1e-7, 1e-8);
                    }
                }
                // periodic
                let x_end = orb.state_at(orb.period);
                let x0 = orb.initial_state();
                for n in 0..6 {
                    assert_close(x_end[n], x0[n], 0.0, 1e-12 * orb.p.max(1.0));
                }
            }
        }
    }

    #[test]
    fn regress_mode_axis_out_of_range() {
        // A mode built with axis 3 made PlanarOrbit::new index I by it (a panic).
        let b = Body::paper();
        let bad = Mode::new(3, Family::Tumble);
        assert!(matches!(
            PlanarOrbit::new(&b, bad, 1.0, 1.0),
            Err(DynamicsError::InvalidParameter { name: "axis", .. })
        ));
        assert_eq!(bad.name(&b), "T_?");
    }
}
