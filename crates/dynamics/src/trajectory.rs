//! Trajectories of the full system (paper §4–5): the body's motion in space, initial
//! conditions on the constraint manifold, Poincaré sections and the largest Lyapunov
//! exponent. Pure numerics, no I/O.
//!
//! # Motion in space
//! The body-frame state `(P, L)` is completed by the orientation `R` (body → lab) and
//! the centre of mass `x` (lab frame): `Ṙ = R [Ω]×`, `ẋ = R U`. `R` is carried as a unit
//! quaternion `q = (w, x, y, z)`, `R v = q v q*`, with `q̇ = ½ q ⊗ (0, Ω)`. The exact flow
//! keeps `|q| = 1`; to keep the *numerical* `|q|` at 1 the quaternion equation gets the
//! term `κ (1 − |q|²) q`, which vanishes on `|q| = 1` (the solution is unchanged) and
//! pulls rounding and truncation errors back onto it at the rate `2κ`
//! ([`BodyFrameSystem`]). Sampled quaternions are also normalised on output; the
//! largest deviation of the *integrated* `|q|` from 1 is reported
//! at the step ends ([`BodyFrameSamples::max_quat_defect`]) and, before
//! normalisation, at the dense-output samples ([`BodyFrameSamples::max_sample_defect`]).
//!
//! # Initial conditions on the constraint manifold
//! `P·P`, `E = ½ xᵀK⁻¹x` and `L·P` are quadratic forms in `x = (P, L)`. With the unknowns
//! `uₖ` along mutually orthogonal directions `eₖ` (single components, or the magnitude
//! of `P` or `L` along a given direction), `x = x₀ + Σ uₖ eₖ` and each target is a
//! quadratic polynomial in `u`. [`solve_ic`] solves them exactly: a target depending on
//! a single unknown is a quadratic (or linear) equation; a target linear in several
//! unknowns (such as `L·P`) eliminates one of them; two targets quadratic in the
//! squares of two unknowns only (such as `P·P` and `E` in two components of `P` for a
//! diagonal body) form a linear system in the squares. All real roots are returned,
//! filtered by the signs the caller asks for.
//!
//! # Poincaré sections
//! Crossings of a hyperplane `n·y = c` of the state space, located on the dense output
//! by [`EventLocator`] ([`poincare_section`] in `(P, L)`, [`poincare_section_body_frame`]
//! in the 13-dimensional state).
//!
//! # Largest Lyapunov exponent
//! Benettin's method: the tangent vector `δ` of the variational equations
//! `δ̇ = J(x) δ` (with `J` = [`Body::jacobian`], evaluated here as the exact bilinear
//! form of the quadratic right-hand side, see [`Body::tangent`]) is renormalised to unit length
//! every `Δt`; `λ(t_n) = Σ ln|δ(t_k)| / t_n` is the running estimate ([`largest_lyapunov`]).

use crate::body::{Body, Invariants, State, Vec3, cross};
use crate::ode::{
    Control, Direction, Dop853, EventLocator, OdeError, OdeOptions, OdeStats, OdeSystem, Step,
};

/// A quaternion `(w, x, y, z)`; unit quaternions represent rotations.
pub type Quat = [f64; 4];

/// The 13-dimensional state: `P` (0..3), `L` (3..6), `q` (6..10), centre of mass (10..13).
pub type FullState = [f64; 13];

/// The identity rotation.
pub const IDENTITY: Quat = [1.0, 0.0, 0.0, 0.0];

/// Names of the six body-frame components, in state order.
pub const COMPONENT_NAMES: [&str; 6] = ["P_a", "P_b", "P_c", "L_a", "L_b", "L_c"];

/// Errors of trajectory computations.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum TrajectoryError {
    /// The integrator failed.
    #[error(transparent)]
    Ode(#[from] OdeError),
    /// An argument outside its allowed range.
    #[error("invalid {name}: {reason}")]
    InvalidInput {
        /// Which argument.
        name: &'static str,
        /// Why it is rejected.
        reason: String,
    },
}

fn invalid(name: &'static str, reason: impl Into<String>) -> TrajectoryError {
    TrajectoryError::InvalidInput {
        name,
        reason: reason.into(),
    }
}

fn check_state(name: &'static str, x: &[f64]) -> Result<(), TrajectoryError> {
    if !x.iter().all(|v| v.is_finite()) {
        return Err(invalid(name, format!("{x:?} is not finite")));
    }
    if x.iter().all(|v| *v == 0.0) {
        return Err(invalid(name, "the state is all zero (a rest state)"));
    }
    Ok(())
}

// ---------------------------------------------------------------------------------
// Rotations
// ---------------------------------------------------------------------------------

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

/// The lab-frame linear and angular momentum `(R P, R L + x × R P)` about the lab
/// origin; both are conserved by the full motion (the impulse of the body–fluid system).
pub fn lab_momenta(y: &FullState) -> (Vec3, Vec3) {
    let q = [y[6], y[7], y[8], y[9]];
    let p = rotate(&q, &[y[0], y[1], y[2]]);
    let l = rotate(&q, &[y[3], y[4], y[5]]);
    let xp = cross(&[y[10], y[11], y[12]], &p);
    (p, [l[0] + xp[0], l[1] + xp[1], l[2] + xp[2]])
}

/// The 13-dimensional system `(P, L, q, x)` with the quaternion stabilisation
/// `κ (1 − |q|²) q` (see the module docs).
#[derive(Clone, Copy, Debug)]
pub struct BodyFrameSystem<'a> {
    /// The body.
    pub body: &'a Body,
    /// The stabilisation rate `κ ≥ 0` (0 switches it off).
    pub kappa: f64,
}

impl BodyFrameSystem<'_> {
    /// The right-hand side at `y`.
    #[inline]
    pub fn eval(&self, y: &FullState) -> FullState {
        let x: State = [y[0], y[1], y[2], y[3], y[4], y[5]];
        let f = self.body.rhs(&x);
        let v = self.body.velocities(&x);
        let q = [y[6], y[7], y[8], y[9]];
        let w = [0.0, 0.5 * v[3], 0.5 * v[4], 0.5 * v[5]];
        let qd = quat_mul(&q, &w);
        let n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
        let k = self.kappa * (1.0 - n2);
        let xd = rotate(&q, &[v[0], v[1], v[2]]);
        [
            f[0],
            f[1],
            f[2],
            f[3],
            f[4],
            f[5],
            qd[0] + k * q[0],
            qd[1] + k * q[1],
            qd[2] + k * q[2],
            qd[3] + k * q[3],
            xd[0],
            xd[1],
            xd[2],
        ]
    }
}

impl OdeSystem<13> for BodyFrameSystem<'_> {
    #[inline]
    fn rhs(&self, _t: f64, y: &FullState, dydt: &mut FullState) {
        *dydt = self.eval(y);
    }
}

/// The default stabilisation rate: `1 + |Ω(x₀)|`, the body's rotation rate scale.
pub fn default_kappa(body: &Body, x0: &State) -> f64 {
    let v = body.velocities(x0);
    1.0 + (v[3] * v[3] + v[4] * v[4] + v[5] * v[5]).sqrt()
}

/// A sampled trajectory with the body's motion in space.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyFrameSamples {
    /// Sample times.
    pub t: Vec<f64>,
    /// Body-frame states `(P, L)`.
    pub x: Vec<State>,
    /// Orientations (normalised unit quaternions).
    pub q: Vec<Quat>,
    /// Centre-of-mass positions in the lab frame.
    pub r: Vec<Vec3>,
    /// Largest `| |q| − 1 |` of the integrated quaternion at the step ends.
    pub max_quat_defect: f64,
    /// Largest `| |q| − 1 |` of the dense-output quaternion at the samples before
    /// normalisation (the order-7 interpolant is less accurate than the steps).
    pub max_sample_defect: f64,
    /// Work counters.
    pub stats: OdeStats,
}

/// Integrates `(P, L, q, x)` from `x0` with `q = q0`, centre of mass `r0`, and samples
/// the given `times` (finite, non-decreasing, starting at or after 0) by dense output.
pub fn sample_body_frame(
    body: &Body,
    x0: State,
    q0: Quat,
    r0: Vec3,
    times: &[f64],
    opts: OdeOptions,
) -> Result<BodyFrameSamples, TrajectoryError> {
    check_state("initial state", &x0)?;
    let qn = quat_norm(&q0);
    if !(qn.is_finite() && qn > 0.0 && r0.iter().all(|v| v.is_finite())) {
        return Err(invalid(
            "initial orientation",
            format!("q = {q0:?}, r = {r0:?}"),
        ));
    }
    let q0 = quat_normalize(&q0);
    let Some(&t_end) = times.last() else {
        return Ok(BodyFrameSamples {
            t: vec![],
            x: vec![],
            q: vec![],
            r: vec![],
            max_quat_defect: 0.0,
            max_sample_defect: 0.0,
            stats: OdeStats::default(),
        });
    };
    let mut prev = 0.0;
    for &t in times {
        if !(t.is_finite() && t >= prev) {
            return Err(invalid("sample times", format!("{t} is not >= {prev}")));
        }
        prev = t;
    }
    let sys = BodyFrameSystem {
        body,
        kappa: default_kappa(body, &x0),
    };
    let y0: FullState = [
        x0[0], x0[1], x0[2], x0[3], x0[4], x0[5], q0[0], q0[1], q0[2], q0[3], r0[0], r0[1], r0[2],
    ];
    let mut out = BodyFrameSamples {
        t: times.to_vec(),
        x: Vec::with_capacity(times.len()),
        q: Vec::with_capacity(times.len()),
        r: Vec::with_capacity(times.len()),
        max_quat_defect: 0.0,
        max_sample_defect: 0.0,
        stats: OdeStats::default(),
    };
    let push = |out: &mut BodyFrameSamples, y: &FullState| {
        let q = [y[6], y[7], y[8], y[9]];
        out.max_sample_defect = out.max_sample_defect.max((quat_norm(&q) - 1.0).abs());
        out.x.push([y[0], y[1], y[2], y[3], y[4], y[5]]);
        out.q.push(quat_normalize(&q));
        out.r.push([y[10], y[11], y[12]]);
    };
    let mut idx = 0;
    while idx < times.len() && times[idx] == 0.0 {
        push(&mut out, &y0);
        idx += 1;
    }
    if idx == times.len() {
        return Ok(out);
    }
    let solver = Dop853::new(opts)?;
    let mut defect = 0.0f64;
    let mut obs = |s: &Step<'_, 13>| {
        let y = s.y();
        defect = defect.max((quat_norm(&[y[6], y[7], y[8], y[9]]) - 1.0).abs());
        while idx < times.len() && times[idx] <= s.t() {
            let y = s.interpolate(times[idx]);
            push(&mut out, &y);
            idx += 1;
        }
        Control::Continue
    };
    let outcome = solver.integrate_with(&sys, 0.0, y0, t_end, &mut obs)?;
    out.max_quat_defect = defect;
    out.stats = outcome.stats;
    Ok(out)
}

// ---------------------------------------------------------------------------------
// Initial conditions on the constraint manifold
// ---------------------------------------------------------------------------------

/// One of the three conserved quantities used as a target.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Target {
    /// `P·P`.
    PDotP,
    /// `E = ½(U·P + Ω·L)`.
    Energy,
    /// `L·P`.
    LDotP,
}

impl Target {
    /// All three, in the order `P·P, E, L·P`.
    pub const ALL: [Target; 3] = [Target::PDotP, Target::Energy, Target::LDotP];

    /// The symbol, e.g. `P·P`.
    pub fn symbol(&self) -> &'static str {
        match self {
            Target::PDotP => "P·P",
            Target::Energy => "E",
            Target::LDotP => "L·P",
        }
    }

    /// The symmetric bilinear form `B(x, y)` with `B(x, x)` the quantity.
    #[inline]
    fn bilinear(&self, body: &Body, x: &State, y: &State) -> f64 {
        match self {
            Target::PDotP => x[0] * y[0] + x[1] * y[1] + x[2] * y[2],
            Target::Energy => {
                let v = body.velocities(y);
                0.5 * (0..6).map(|n| x[n] * v[n]).sum::<f64>()
            }
            Target::LDotP => {
                0.5 * (x[0] * y[3]
                    + x[1] * y[4]
                    + x[2] * y[5]
                    + x[3] * y[0]
                    + x[4] * y[1]
                    + x[5] * y[2])
            }
        }
    }

    /// The quantity at `x`.
    pub fn value(&self, body: &Body, x: &State) -> f64 {
        self.bilinear(body, x, x)
    }

    /// The quantity in an [`Invariants`].
    pub fn of(&self, inv: &Invariants) -> f64 {
        match self {
            Target::PDotP => inv.p_dot_p,
            Target::Energy => inv.energy,
            Target::LDotP => inv.l_dot_p,
        }
    }
}

impl std::fmt::Display for Target {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.symbol())
    }
}

/// Target values of the invariants; `None` leaves an invariant free.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Targets {
    /// Target `P·P` (≥ 0).
    pub p_dot_p: Option<f64>,
    /// Target energy (> 0).
    pub energy: Option<f64>,
    /// Target `L·P`.
    pub l_dot_p: Option<f64>,
}

impl Targets {
    /// The given targets in the order `P·P, E, L·P`.
    pub fn list(&self) -> Vec<(Target, f64)> {
        Target::ALL
            .iter()
            .zip([self.p_dot_p, self.energy, self.l_dot_p])
            .filter_map(|(t, v)| v.map(|v| (*t, v)))
            .collect()
    }
}

/// Which root of an unknown to keep.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Sign {
    /// Every real root.
    #[default]
    Any,
    /// Roots `≥ 0`.
    Positive,
    /// Roots `≤ 0`.
    Negative,
}

/// An unknown of an initial-condition problem: the state moves along `direction`.
#[derive(Clone, Debug, PartialEq)]
pub struct Unknown {
    /// Direction in `(P, L)` space (a unit component vector, or `(d̂, 0)` / `(0, d̂)`).
    pub direction: State,
    /// Which roots to keep.
    pub sign: Sign,
    /// A name for messages, e.g. `L_c` or `|L|`.
    pub name: String,
    /// `true` if the unknown is the magnitude of a whole vector (`P = s d̂` or
    /// `L = s d̂`): the fixed components of that vector are then ignored.
    pub whole_vector: bool,
}

impl Unknown {
    /// The component `index` (0..6 = `P_a … L_c`).
    pub fn component(index: usize, sign: Sign) -> Self {
        assert!(index < 6, "component index {index} out of range");
        let mut direction = [0.0; 6];
        direction[index] = 1.0;
        Self {
            direction,
            sign,
            name: COMPONENT_NAMES[index].into(),
            whole_vector: false,
        }
    }

    /// The magnitude `s ≥ 0` of `P = s d̂`.
    pub fn p_magnitude(d: Vec3) -> Self {
        Self::magnitude(d, 0, "|P|")
    }

    /// The magnitude `s ≥ 0` of `L = s d̂`.
    pub fn l_magnitude(d: Vec3) -> Self {
        Self::magnitude(d, 3, "|L|")
    }

    fn magnitude(d: Vec3, offset: usize, name: &str) -> Self {
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let mut direction = [0.0; 6];
        for i in 0..3 {
            direction[offset + i] = d[i] / n;
        }
        Self {
            direction,
            sign: Sign::Positive,
            name: name.into(),
            whole_vector: true,
        }
    }
}

/// An initial-condition problem: fixed components, unknowns and targets.
#[derive(Clone, Debug, PartialEq)]
pub struct IcProblem {
    /// The fixed components (entries along component unknowns, and the whole vector of
    /// a magnitude unknown, are ignored).
    pub base: State,
    /// The unknowns (mutually orthogonal directions).
    pub unknowns: Vec<Unknown>,
    /// The targets.
    pub targets: Targets,
}

/// One solution of an [`IcProblem`].
#[derive(Clone, Debug, PartialEq)]
pub struct IcSolution {
    /// The state `(P, L)`.
    pub state: State,
    /// The solved value of each unknown, in the problem's order.
    pub values: Vec<f64>,
    /// The invariants at `state`.
    pub invariants: Invariants,
    /// For each given target: `(target, achieved − target)`.
    pub residuals: Vec<(Target, f64)>,
}

/// Why an initial-condition problem has no (usable) solution.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum IcError {
    /// Malformed problem (non-finite numbers, overlapping unknowns, bad target values).
    #[error("{0}")]
    Invalid(String),
    /// The target cannot be reached on the manifold.
    #[error("no solution: {target} = {value} cannot be reached: {reason}")]
    NoSolution {
        /// The target that fails.
        target: Target,
        /// Its value.
        value: f64,
        /// The reachable range or the conflict.
        reason: String,
    },
    /// A target is fixed by the given components alone and does not match.
    #[error(
        "{target} = {value} does not match the fixed components, which give {target} = {fixed} \
         (make a component it depends on unknown, or drop this target)"
    )]
    Inconsistent {
        /// The target.
        target: Target,
        /// Its value.
        value: f64,
        /// What the fixed components give.
        fixed: f64,
    },
    /// Fewer targets than unknowns.
    #[error(
        "underdetermined: {unknowns} unknown(s) ({names}) but only {targets} target(s) depend on \
         them (give more targets or fix more components)"
    )]
    Underdetermined {
        /// Number of unknowns.
        unknowns: usize,
        /// Number of targets depending on them.
        targets: usize,
        /// Names of the unknowns.
        names: String,
    },
    /// More targets than unknowns.
    #[error(
        "overdetermined: {targets} targets ({names}) depend on only {unknowns} unknown(s) \
         (drop a target or make another component unknown)"
    )]
    Overdetermined {
        /// Number of unknowns.
        unknowns: usize,
        /// Number of targets depending on them.
        targets: usize,
        /// Names of the targets.
        names: String,
    },
    /// Every root has the wrong sign.
    #[error("no solution with {unknown} {sign}: the real roots give {unknown} = {roots}")]
    SignExcluded {
        /// The unknown.
        unknown: String,
        /// `>= 0` or `<= 0`.
        sign: &'static str,
        /// The excluded roots.
        roots: String,
    },
    /// A combination the closed-form solver does not handle.
    #[error("unsupported: {0}")]
    Unsupported(String),
}

/// Coefficients of one target along the current unknown directions:
/// `f(x₀ + Σ uₖ eₖ) = c + 2 Σ bₖ uₖ + Σ Qₖₗ uₖ uₗ`.
struct Quadratic {
    c: f64,
    b: Vec<f64>,
    q: Vec<Vec<f64>>,
    /// Which unknowns it depends on.
    dep: Vec<usize>,
}

fn norm6(x: &State) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// The largest entry of `|K⁻¹|` (scale of the energy form).
fn energy_scale(body: &Body) -> f64 {
    let mut s = 0.0f64;
    for n in 0..6 {
        let mut e = [0.0; 6];
        e[n] = 1.0;
        for v in body.velocities(&e) {
            s = s.max(v.abs());
        }
    }
    s
}

fn form_scale(body: &Body, t: Target) -> f64 {
    match t {
        Target::PDotP => 1.0,
        Target::Energy => 0.5 * energy_scale(body),
        Target::LDotP => 0.5,
    }
}

fn quadratic(body: &Body, t: Target, x0: &State, dirs: &[State]) -> Quadratic {
    let n = dirs.len();
    let c = t.value(body, x0);
    let b: Vec<f64> = dirs.iter().map(|e| t.bilinear(body, e, x0)).collect();
    let q: Vec<Vec<f64>> = dirs
        .iter()
        .map(|e| dirs.iter().map(|f| t.bilinear(body, e, f)).collect())
        .collect();
    let s = form_scale(body, t);
    let tol_q = 1e-13 * s;
    let tol_b = 1e-13 * s * norm6(x0);
    let dep = (0..n)
        .filter(|&k| b[k].abs() > tol_b || q[k].iter().any(|v| v.abs() > tol_q))
        .collect();
    Quadratic { c, b, q, dep }
}

fn fmt_num(v: f64) -> String {
    format!("{}", (v * 1e12).round() / 1e12)
}

/// Real roots of `a u² + b u + c = 0`; `Ok(None)` if every `u` solves it.
fn quadratic_roots(a: f64, b: f64, c: f64, scale: f64) -> Option<Vec<f64>> {
    let tiny = 1e-300;
    if a.abs() <= 1e-14 * (b.abs() + tiny) || a == 0.0 {
        if b == 0.0 {
            return if c.abs() <= 1e-14 * scale {
                None
            } else {
                Some(vec![])
            };
        }
        return Some(vec![-c / b]);
    }
    let mut disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        if disc >= -1e-13 * (b * b + (4.0 * a * c).abs()) {
            disc = 0.0;
        } else {
            return Some(vec![]);
        }
    }
    let sq = disc.sqrt();
    let qq = -0.5 * (b + if b >= 0.0 { sq } else { -sq });
    if qq == 0.0 {
        return Some(vec![0.0]);
    }
    let (r1, r2) = (qq / a, c / qq);
    if r1 == r2 || sq == 0.0 {
        Some(vec![r1])
    } else {
        Some(vec![r1.min(r2), r1.max(r2)])
    }
}

/// Consistency tolerance of a target value `target` against `value` at scale `scale`.
fn consistent(target: f64, value: f64, scale: f64) -> bool {
    (value - target).abs() <= 1e-10 * (target.abs() + value.abs() + scale)
}

/// `L·P` scale `|P||L|` at `x`.
fn lp_scale(x: &State) -> f64 {
    let p = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
    let l = (x[3] * x[3] + x[4] * x[4] + x[5] * x[5]).sqrt();
    p * l
}

fn target_scale(t: Target, x: &State) -> f64 {
    match t {
        Target::LDotP => lp_scale(x),
        _ => 0.0,
    }
}

fn solve_rec(
    body: &Body,
    x0: State,
    dirs: Vec<State>,
    names: Vec<String>,
    eqs: Vec<(Target, f64)>,
    out: &mut Vec<State>,
) -> Result<(), IcError> {
    let quads: Vec<Quadratic> = eqs
        .iter()
        .map(|(t, _)| quadratic(body, *t, &x0, &dirs))
        .collect();
    let mut live = Vec::new();
    for ((t, v), qd) in eqs.iter().zip(quads) {
        if qd.dep.is_empty() {
            if !consistent(*v, qd.c, target_scale(*t, &x0)) {
                return Err(IcError::Inconsistent {
                    target: *t,
                    value: *v,
                    fixed: qd.c,
                });
            }
        } else {
            live.push(((*t, *v), qd));
        }
    }
    let n = dirs.len();
    if n == 0 {
        out.push(x0);
        return Ok(());
    }
    if live.len() < n {
        return Err(IcError::Underdetermined {
            unknowns: n,
            targets: live.len(),
            names: names.join(", "),
        });
    }
    if live.len() > n {
        return Err(IcError::Overdetermined {
            unknowns: n,
            targets: live.len(),
            names: live
                .iter()
                .map(|((t, _), _)| t.symbol())
                .collect::<Vec<_>>()
                .join(", "),
        });
    }
    let rest_eqs = |skip: usize| -> Vec<(Target, f64)> {
        live.iter()
            .enumerate()
            .filter(|(i, _)| *i != skip)
            .map(|(_, (e, _))| *e)
            .collect()
    };
    // (1) a target depending on a single unknown: a quadratic in it
    if let Some(i) = live.iter().position(|(_, q)| q.dep.len() == 1) {
        let ((t, v), q) = &live[i];
        let k = q.dep[0];
        let (a, b, c) = (q.q[k][k], 2.0 * q.b[k], q.c - v);
        let roots = quadratic_roots(a, b, c, v.abs() + q.c.abs()).ok_or_else(|| {
            IcError::Underdetermined {
                unknowns: n,
                targets: n - 1,
                names: names.join(", "),
            }
        })?;
        if roots.is_empty() {
            let extreme = q.c - q.b[k] * q.b[k] / a;
            let (word, rel) = if a > 0.0 {
                ("minimum", "<")
            } else {
                ("maximum", ">")
            };
            return Err(IcError::NoSolution {
                target: *t,
                value: *v,
                reason: format!(
                    "varying {}, the given components reach a {word} {t} = {} ({t} {rel} {} is \
                     impossible)",
                    names[k],
                    fmt_num(extreme),
                    fmt_num(extreme),
                ),
            });
        }
        let others = rest_eqs(i);
        let mut dirs2 = dirs.clone();
        let e = dirs2.remove(k);
        let mut names2 = names.clone();
        names2.remove(k);
        for u in roots {
            let mut x = x0;
            for j in 0..6 {
                x[j] += u * e[j];
            }
            solve_rec(body, x, dirs2.clone(), names2.clone(), others.clone(), out)?;
        }
        return Ok(());
    }
    // (2) a target linear in its unknowns eliminates one of them
    if let Some(i) = live
        .iter()
        .position(|(_, q)| q.q.iter().flatten().all(|v| *v == 0.0))
    {
        let ((_, v), q) = &live[i];
        let ks = *q
            .dep
            .iter()
            .max_by(|&&a, &&b| q.b[a].abs().total_cmp(&q.b[b].abs()))
            .expect("a live target has dependencies");
        let bs = q.b[ks];
        let shift = (v - q.c) / (2.0 * bs);
        let mut x = x0;
        for j in 0..6 {
            x[j] += shift * dirs[ks][j];
        }
        let mut dirs2 = Vec::new();
        let mut names2 = Vec::new();
        for k in 0..n {
            if k != ks {
                let mut e = dirs[k];
                for j in 0..6 {
                    e[j] -= q.b[k] / bs * dirs[ks][j];
                }
                dirs2.push(e);
                names2.push(names[k].clone());
            }
        }
        return solve_rec(body, x, dirs2, names2, rest_eqs(i), out);
    }
    // (3) two targets quadratic in the squares of two unknowns only
    if n == 2 {
        let pure =
            |q: &Quadratic| q.b.iter().all(|v| *v == 0.0) && q.q[0][1] == 0.0 && q.q[1][0] == 0.0;
        let ((t1, v1), q1) = &live[0];
        let ((t2, v2), q2) = &live[1];
        if pure(q1) && pure(q2) {
            let det = q1.q[0][0] * q2.q[1][1] - q1.q[1][1] * q2.q[0][0];
            let scale = (q1.q[0][0] * q2.q[1][1]).abs() + (q1.q[1][1] * q2.q[0][0]).abs();
            if det.abs() <= 1e-12 * scale {
                return Err(IcError::Unsupported(format!(
                    "{t1} and {t2} are proportional in {} and {}: they cannot fix both",
                    names[0], names[1]
                )));
            }
            let (r1, r2) = (v1 - q1.c, v2 - q2.c);
            let s1 = (r1 * q2.q[1][1] - r2 * q1.q[1][1]) / det;
            let s2 = (q1.q[0][0] * r2 - q2.q[0][0] * r1) / det;
            let tol = 1e-13 * (v1.abs() + v2.abs() + q1.c.abs() + q2.c.abs());
            let mut roots = Vec::new();
            for (s, name) in [(s1, &names[0]), (s2, &names[1])] {
                if s < -tol {
                    return Err(IcError::NoSolution {
                        target: *t1,
                        value: *v1,
                        reason: format!(
                            "together with {t2} = {v2} it would need {name}² = {} < 0",
                            fmt_num(s)
                        ),
                    });
                }
                let r = s.max(0.0).sqrt();
                roots.push(if r == 0.0 { vec![0.0] } else { vec![-r, r] });
            }
            for &u1 in &roots[0] {
                for &u2 in &roots[1] {
                    let mut x = x0;
                    for j in 0..6 {
                        x[j] += u1 * dirs[0][j] + u2 * dirs[1][j];
                    }
                    out.push(x);
                }
            }
            return Ok(());
        }
    }
    Err(IcError::Unsupported(format!(
        "the targets couple the unknowns {} in a way that needs a quartic solve; fix one more \
         component",
        names.join(", ")
    )))
}

/// Solves an initial-condition problem exactly (see the module docs): every real
/// solution that respects the unknowns' signs, in increasing order of the first
/// unknown's value.
pub fn solve_ic(body: &Body, problem: &IcProblem) -> Result<Vec<IcSolution>, IcError> {
    let bad = |m: String| Err(IcError::Invalid(m));
    if !problem.base.iter().all(|v| v.is_finite()) {
        return bad(format!(
            "fixed components {:?} are not finite",
            problem.base
        ));
    }
    if problem.unknowns.is_empty() {
        return bad("no unknown: mark at least one component to solve for".into());
    }
    for (t, v) in problem.targets.list() {
        if !v.is_finite() {
            return bad(format!("target {t} = {v} is not finite"));
        }
        match t {
            Target::PDotP if v < 0.0 => {
                return Err(IcError::NoSolution {
                    target: t,
                    value: v,
                    reason: "P·P is never negative".into(),
                });
            }
            Target::Energy if v <= 0.0 => {
                return Err(IcError::NoSolution {
                    target: t,
                    value: v,
                    reason: "the energy is positive for every state but rest".into(),
                });
            }
            _ => {}
        }
    }
    let block = |u: &Unknown| -> Result<usize, IcError> {
        let p = u.direction[..3].iter().any(|v| *v != 0.0);
        let l = u.direction[3..].iter().any(|v| *v != 0.0);
        match (p, l) {
            (true, false) => Ok(0),
            (false, true) => Ok(1),
            _ => Err(IcError::Invalid(format!(
                "unknown {}: its direction must lie in P or in L",
                u.name
            ))),
        }
    };
    let mut base = problem.base;
    for (k, u) in problem.unknowns.iter().enumerate() {
        let n = norm6(&u.direction);
        if !(n.is_finite() && n > 0.0) {
            return bad(format!(
                "unknown {}: direction {:?} is zero or not finite",
                u.name, u.direction
            ));
        }
        let bk = block(u)?;
        for other in &problem.unknowns[..k] {
            let same_block = block(other)? == bk;
            if same_block && (u.whole_vector || other.whole_vector) {
                return bad(format!(
                    "unknowns {} and {} overlap (a magnitude unknown of P or L excludes \
                     other unknowns of the same vector)",
                    other.name, u.name
                ));
            }
            let dot: f64 = (0..6).map(|j| u.direction[j] * other.direction[j]).sum();
            if dot.abs() > 1e-12 * n * norm6(&other.direction) {
                return bad(format!(
                    "unknowns {} and {} are not along orthogonal directions",
                    other.name, u.name
                ));
            }
        }
        if u.whole_vector {
            // the unknown magnitude replaces the whole vector
            let r = if bk == 0 { 0..3 } else { 3..6 };
            base[r].fill(0.0);
        } else {
            // the fixed part along an unknown is ignored
            let along: f64 = (0..6).map(|j| base[j] * u.direction[j]).sum::<f64>() / (n * n);
            for j in 0..6 {
                base[j] -= along * u.direction[j];
            }
        }
    }
    let dirs: Vec<State> = problem.unknowns.iter().map(|u| u.direction).collect();
    let names: Vec<String> = problem.unknowns.iter().map(|u| u.name.clone()).collect();
    let mut states = Vec::new();
    solve_rec(
        body,
        base,
        dirs.clone(),
        names,
        problem.targets.list(),
        &mut states,
    )?;
    let value_of = |x: &State, k: usize| -> f64 {
        let e = &dirs[k];
        (0..6).map(|j| (x[j] - base[j]) * e[j]).sum::<f64>() / e.iter().map(|v| v * v).sum::<f64>()
    };
    // deduplicate (double roots), then filter by sign
    let mut unique: Vec<State> = Vec::new();
    for x in states {
        let s = norm6(&x).max(1.0);
        if !unique
            .iter()
            .any(|y| (0..6).all(|j| (x[j] - y[j]).abs() <= 1e-14 * s))
        {
            unique.push(x);
        }
    }
    let mut kept = unique.clone();
    for (k, u) in problem.unknowns.iter().enumerate() {
        let before = kept.clone();
        kept.retain(|x| {
            let v = value_of(x, k);
            match u.sign {
                Sign::Any => true,
                Sign::Positive => v >= 0.0,
                Sign::Negative => v <= 0.0,
            }
        });
        if kept.is_empty() {
            let roots: Vec<String> = before.iter().map(|x| fmt_num(value_of(x, k))).collect();
            return Err(IcError::SignExcluded {
                unknown: u.name.clone(),
                sign: if u.sign == Sign::Positive {
                    ">= 0"
                } else {
                    "<= 0"
                },
                roots: roots.join(", "),
            });
        }
    }
    let mut sols: Vec<IcSolution> = kept
        .into_iter()
        .map(|x| {
            let inv = body.invariants(&x);
            IcSolution {
                state: x,
                values: (0..dirs.len()).map(|k| value_of(&x, k)).collect(),
                invariants: inv,
                residuals: problem
                    .targets
                    .list()
                    .into_iter()
                    .map(|(t, v)| (t, t.of(&inv) - v))
                    .collect(),
            }
        })
        .collect();
    sols.sort_by(|a, b| {
        a.values
            .partial_cmp(&b.values)
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    Ok(sols)
}

// ---------------------------------------------------------------------------------
// Poincaré sections
// ---------------------------------------------------------------------------------

/// A hyperplane `normal · y = offset` in `(P, L)` space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// Normal vector `n`.
    pub normal: State,
    /// Offset `c`.
    pub offset: f64,
}

impl Plane {
    /// The plane `x[index] = value` (index 0..6 = `P_a … L_c`).
    pub fn coordinate(index: usize, value: f64) -> Self {
        assert!(index < 6, "component index {index} out of range");
        let mut normal = [0.0; 6];
        normal[index] = 1.0;
        Self {
            normal,
            offset: value,
        }
    }

    /// `n·x − c` (positive on the side `n` points to).
    #[inline]
    pub fn signed(&self, x: &[f64]) -> f64 {
        (0..6).map(|j| self.normal[j] * x[j]).sum::<f64>() - self.offset
    }

    fn validate(&self) -> Result<(), TrajectoryError> {
        if !(self.normal.iter().all(|v| v.is_finite()) && self.offset.is_finite())
            || self.normal.iter().all(|v| *v == 0.0)
        {
            return Err(invalid("plane", format!("{self:?} is not a finite plane")));
        }
        Ok(())
    }
}

/// One crossing of a section plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing<const N: usize> {
    /// Time of the crossing.
    pub t: f64,
    /// State there.
    pub y: [f64; N],
    /// `true` if the orbit crosses along the normal (`n·ẏ > 0`).
    pub rising: bool,
}

fn crossings<S: OdeSystem<N>, const N: usize>(
    sys: &S,
    y0: [f64; N],
    t_end: f64,
    plane: &Plane,
    direction: Direction,
    opts: OdeOptions,
) -> Result<(Vec<Crossing<N>>, OdeStats), TrajectoryError> {
    plane.validate()?;
    if !(t_end.is_finite() && t_end > 0.0) {
        return Err(invalid("t_end", format!("{t_end} must be finite and > 0")));
    }
    let solver = Dop853::new(opts)?;
    let mut loc = EventLocator::new(|_t: f64, y: &[f64; N]| plane.signed(y), direction);
    let mut found = Vec::new();
    let mut obs = |s: &Step<'_, N>| {
        for e in loc.check(s) {
            let mut f = [0.0; N];
            sys.rhs(e.t, &e.y, &mut f);
            found.push(Crossing {
                t: e.t,
                y: e.y,
                rising: plane.signed(&f) + plane.offset > 0.0,
            });
        }
        Control::Continue
    };
    let out = solver.integrate_with(sys, 0.0, y0, t_end, &mut obs)?;
    Ok((found, out.stats))
}

/// Crossings of `plane` by the orbit of `x0` over `[0, t_end]` in the given direction.
pub fn poincare_section(
    body: &Body,
    x0: State,
    t_end: f64,
    plane: &Plane,
    direction: Direction,
    opts: OdeOptions,
) -> Result<(Vec<Crossing<6>>, OdeStats), TrajectoryError> {
    check_state("initial state", &x0)?;
    let sys = |_t: f64, y: &State, dy: &mut State| *dy = body.rhs(y);
    crossings(&sys, x0, t_end, plane, direction, opts)
}

/// Crossings of `plane` (in the `(P, L)` components) by the 13-dimensional motion from
/// `x0` with orientation `q0` and centre of mass at the origin; the crossings carry
/// the orientation and position too (quaternion not normalised).
pub fn poincare_section_body_frame(
    body: &Body,
    x0: State,
    q0: Quat,
    t_end: f64,
    plane: &Plane,
    direction: Direction,
    opts: OdeOptions,
) -> Result<(Vec<Crossing<13>>, OdeStats), TrajectoryError> {
    check_state("initial state", &x0)?;
    let q0 = quat_normalize(&q0);
    if !q0.iter().all(|v| v.is_finite()) {
        return Err(invalid("initial orientation", format!("{q0:?}")));
    }
    let sys = BodyFrameSystem {
        body,
        kappa: default_kappa(body, &x0),
    };
    let y0 = [
        x0[0], x0[1], x0[2], x0[3], x0[4], x0[5], q0[0], q0[1], q0[2], q0[3], 0.0, 0.0, 0.0,
    ];
    crossings(&sys, y0, t_end, plane, direction, opts)
}

// ---------------------------------------------------------------------------------
// Largest Lyapunov exponent
// ---------------------------------------------------------------------------------

/// Options of [`largest_lyapunov`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LyapunovOptions {
    /// Length of the run (> 0).
    pub t_end: f64,
    /// Renormalisation interval `Δt` (> 0); default 1.
    pub interval: f64,
    /// Integrator options for the 12-dimensional system.
    pub ode: OdeOptions,
}

impl LyapunovOptions {
    /// A run of length `t_end` with `Δt = 1` and the default integrator options.
    pub fn new(t_end: f64) -> Self {
        Self {
            t_end,
            interval: 1.0,
            ode: OdeOptions::default(),
        }
    }
}

/// Result of [`largest_lyapunov`].
#[derive(Clone, Debug, PartialEq)]
pub struct Lyapunov {
    /// The final estimate `λ(t_end)` (1 / time units).
    pub lambda_max: f64,
    /// Renormalisation times `t_k`.
    pub times: Vec<f64>,
    /// The running estimate `λ(t_k)`.
    pub running: Vec<f64>,
    /// The state at `t_end`.
    pub final_state: State,
    /// Work counters (all segments).
    pub stats: OdeStats,
}

impl Lyapunov {
    /// `max − min` of the running estimate over the last half of the run
    /// (`t_k ≥ t_end / 2`).
    pub fn spread_last_half(&self) -> f64 {
        let t_end = self.times.last().copied().unwrap_or(0.0);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (t, l) in self.times.iter().zip(&self.running) {
            if *t >= 0.5 * t_end {
                lo = lo.min(*l);
                hi = hi.max(*l);
            }
        }
        if hi >= lo { hi - lo } else { 0.0 }
    }

    /// The running estimate at the last renormalisation time `≤ t`.
    pub fn estimate_at(&self, t: f64) -> Option<f64> {
        let n = self.times.partition_point(|s| *s <= t);
        (n > 0).then(|| self.running[n - 1])
    }
}

/// The largest Lyapunov exponent of the orbit of `x0` by Benettin's method (see the
/// module docs). The initial tangent vector is a fixed generic unit vector, so results
/// are reproducible.
pub fn largest_lyapunov(
    body: &Body,
    x0: State,
    opts: &LyapunovOptions,
) -> Result<Lyapunov, TrajectoryError> {
    check_state("initial state", &x0)?;
    if !(opts.t_end.is_finite() && opts.t_end > 0.0) {
        return Err(invalid(
            "t_end",
            format!("{} must be finite and > 0", opts.t_end),
        ));
    }
    if !(opts.interval.is_finite() && opts.interval > 0.0) {
        return Err(invalid(
            "interval",
            format!("{} must be finite and > 0", opts.interval),
        ));
    }
    let segments = (opts.t_end / opts.interval).ceil().max(1.0);
    if segments > 1e8 {
        return Err(invalid(
            "interval",
            "more than 1e8 renormalisations".to_string(),
        ));
    }
    let segments = segments as usize;
    opts.ode.validate()?;
    let sys = |_t: f64, y: &[f64; 12], dy: &mut [f64; 12]| {
        let x = [y[0], y[1], y[2], y[3], y[4], y[5]];
        let d = [y[6], y[7], y[8], y[9], y[10], y[11]];
        let f = body.rhs(&x);
        let g = body.tangent(&x, &d);
        dy[..6].copy_from_slice(&f);
        dy[6..].copy_from_slice(&g);
    };
    // a fixed generic direction
    let raw = [0.4, -0.3, 0.5, 0.2, 0.6, -0.3];
    let rn = norm6(&raw);
    let mut y = [0.0; 12];
    y[..6].copy_from_slice(&x0);
    for j in 0..6 {
        y[6 + j] = raw[j] / rn;
    }
    let mut stats = OdeStats::default();
    let mut sum_log = 0.0;
    let mut times = Vec::with_capacity(segments);
    let mut running = Vec::with_capacity(segments);
    let mut ode = opts.ode;
    let mut t = 0.0;
    for k in 0..segments {
        let t1 = if k + 1 == segments {
            opts.t_end
        } else {
            (k + 1) as f64 * opts.interval
        };
        let out = Dop853::new(ode)?.integrate(&sys, t, y, t1)?;
        stats += out.stats;
        // restart the next segment with the mean accepted step of this one
        if out.stats.accepted > 0 {
            ode.h_init = ((t1 - t) / out.stats.accepted as f64).min(opts.interval);
        }
        y = out.y;
        let dn = (6..12).map(|j| y[j] * y[j]).sum::<f64>().sqrt();
        if !(dn.is_finite() && dn > 0.0) {
            return Err(TrajectoryError::Ode(OdeError::NonFiniteState { t }));
        }
        sum_log += dn.ln();
        for j in 6..12 {
            y[j] /= dn;
        }
        t = t1;
        times.push(t1);
        running.push(sum_log / t1);
    }
    Ok(Lyapunov {
        lambda_max: sum_log / opts.t_end,
        times,
        running,
        final_state: [y[0], y[1], y[2], y[3], y[4], y[5]],
        stats,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::assert_close;

    fn opts(rtol: f64) -> OdeOptions {
        OdeOptions {
            rtol,
            atol: rtol,
            ..OdeOptions::default()
        }
    }

    fn rel_drift(a: f64, b: f64, scale: f64) -> f64 {
        (a - b).abs() / a.abs().max(scale)
    }

    // ---- rotations -------------------------------------------------------------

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

    // ---- body frame ------------------------------------------------------------

    #[test]
    fn invariant_body_frame_long_run() {
        // zone7fol dark grey (the most energetic preset): invariants, unit quaternion
        // and the lab-frame impulse over a long run at rtol 1e-12.
        let body = Body::paper();
        let x0 = [0.0, -21.1279, 0.0, 2.9133, 0.0, 0.02];
        let times: Vec<f64> = (0..=500).map(|n| n as f64).collect();
        let s = sample_body_frame(&body, x0, IDENTITY, [0.0; 3], &times, opts(1e-12)).unwrap();
        assert!(s.max_quat_defect <= 1e-12, "defect {:e}", s.max_quat_defect);
        assert!(
            s.max_sample_defect <= 1e-10,
            "defect {:e}",
            s.max_sample_defect
        );
        assert!(
            s.q.iter()
                .all(|q| (quat_norm(q) - 1.0).abs() <= 4.0 * f64::EPSILON)
        );
        let i0 = body.invariants(&x0);
        let y0: FullState = [
            x0[0], x0[1], x0[2], x0[3], x0[4], x0[5], 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        ];
        let (p0, l0) = lab_momenta(&y0);
        let mut worst = [0.0f64; 3];
        for n in 0..s.t.len() {
            let i = body.invariants(&s.x[n]);
            worst[0] = worst[0].max(rel_drift(i0.energy, i.energy, 0.0));
            worst[1] = worst[1].max(rel_drift(i0.p_dot_p, i.p_dot_p, 0.0));
            worst[2] = worst[2].max((i.l_dot_p - i0.l_dot_p).abs() / lp_scale(&x0));
            assert!(
                worst.iter().all(|w| *w <= 1e-9),
                "t = {}: {worst:?}",
                s.t[n]
            );
            let q = s.q[n];
            let r = s.r[n];
            let y = [
                s.x[n][0], s.x[n][1], s.x[n][2], s.x[n][3], s.x[n][4], s.x[n][5], q[0], q[1], q[2],
                q[3], r[0], r[1], r[2],
            ];
            let (p, l) = lab_momenta(&y);
            for k in 0..3 {
                // lab impulse conserved (R P) and lab angular impulse (R L + x × R P)
                assert_close(p[k], p0[k], 0.0, 1e-9 * 21.2);
                assert_close(l[k], l0[k], 0.0, 1e-9 * (21.2 * 500.0));
            }
        }
        println!(
            "drifts {worst:?}, quaternion defect {:e} (samples {:e}), {} steps",
            s.max_quat_defect, s.max_sample_defect, s.stats.accepted
        );
        // and the quaternion stabilisation does not change the solution: compare with
        // the unstabilised system at t = 20 (this orbit is chaotic: at t = 50 the two
        // differ by ~1e-8 through the amplification of rtol-level differences alone)
        let t50 = 20.0;
        let y0s = y0;
        let plain = Dop853::new(opts(1e-12))
            .unwrap()
            .integrate(
                &BodyFrameSystem {
                    body: &body,
                    kappa: 0.0,
                },
                0.0,
                y0s,
                t50,
            )
            .unwrap();
        let stab = &s;
        let q50 = quat_normalize(&[plain.y[6], plain.y[7], plain.y[8], plain.y[9]]);
        for k in 0..4 {
            assert_close(stab.q[20][k], q50[k], 0.0, 1e-8);
        }
        for k in 0..3 {
            assert_close(stab.r[20][k], plain.y[10 + k], 0.0, 1e-7);
        }
    }

    // ---- free rigid body -------------------------------------------------------

    #[test]
    fn analytic_free_rigid_body_section() {
        // P = 0: P stays 0, L·L and E are conserved, so the orbit in L is periodic and
        // each rising crossing of L_b = 0 is the same point; the lab angular momentum
        // h = R L is fixed, so the tips of a body axis at the crossings lie on a closed
        // curve: the circle {v : |v| = 1, v·ĥ = const}; the precession angle per period
        // is irrational in general, so they spread around it.
        let body = Body::paper();
        let x0 = [0.0, 0.0, 0.0, 1.0, 0.2, 0.3];
        let ll = |x: &[f64]| x[3] * x[3] + x[4] * x[4] + x[5] * x[5];
        let e0 = body.invariants(&x0).energy;
        let (cr, _) = poincare_section_body_frame(
            &body,
            x0,
            IDENTITY,
            700.0,
            &Plane::coordinate(4, 0.0),
            Direction::Rising,
            opts(1e-12),
        )
        .unwrap();
        assert!(cr.len() > 20, "{} crossings", cr.len());
        let h = rotate(&IDENTITY, &[x0[3], x0[4], x0[5]]);
        let hn = ll(&x0).sqrt();
        let hh = [h[0] / hn, h[1] / hn, h[2] / hn];
        let first = cr[0].y;
        let mut angles = Vec::new();
        let c0 = x0[5] / hn; // e_c · L̂ at the crossing point
        let _ = c0;
        let mut cos_ref = None;
        for c in &cr {
            let y = c.y;
            assert!(c.rising);
            assert_eq!(&y[..3], &[0.0; 3]);
            assert!(rel_drift(ll(&x0), ll(&y), 0.0) <= 1e-9);
            let x: State = [y[0], y[1], y[2], y[3], y[4], y[5]];
            assert!(rel_drift(e0, body.invariants(&x).energy, 0.0) <= 1e-9);
            assert!(y[4].abs() <= 1e-12);
            // the same point in L space
            for k in 3..6 {
                assert_close(y[k], first[k], 0.0, 1e-8);
            }
            let q = [y[6], y[7], y[8], y[9]];
            let lab = rotate(&q, &[y[3], y[4], y[5]]);
            for k in 0..3 {
                assert_close(lab[k], h[k], 0.0, 1e-9);
            }
            // tip of the c axis on the circle around ĥ
            let v = rotate(&q, &[0.0, 0.0, 1.0]);
            let cosv = v[0] * hh[0] + v[1] * hh[1] + v[2] * hh[2];
            let cref = *cos_ref.get_or_insert(cosv);
            assert_close(cosv, cref, 0.0, 1e-9);
            // azimuth around ĥ
            let perp = [
                v[0] - cosv * hh[0],
                v[1] - cosv * hh[1],
                v[2] - cosv * hh[2],
            ];
            let e1 = {
                let a = cross(&hh, &[0.0, 0.0, 1.0]);
                let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
                [a[0] / n, a[1] / n, a[2] / n]
            };
            let e2 = cross(&hh, &e1);
            let ang = (perp[0] * e2[0] + perp[1] * e2[1] + perp[2] * e2[2])
                .atan2(perp[0] * e1[0] + perp[1] * e1[1] + perp[2] * e1[2]);
            angles.push(ang);
        }
        // spread over the circle: the largest gap between azimuths is small
        angles.sort_by(f64::total_cmp);
        let mut gap = angles[0] + 2.0 * std::f64::consts::PI - angles[angles.len() - 1];
        for w in angles.windows(2) {
            gap = gap.max(w[1] - w[0]);
        }
        assert!(
            gap < 1.0,
            "largest azimuth gap {gap}, {} crossings: {angles:?}",
            angles.len()
        );
    }

    // ---- initial conditions ----------------------------------------------------

    fn comp(i: usize, s: Sign) -> Unknown {
        Unknown::component(i, s)
    }

    #[test]
    fn analytic_ic_zone7_dark_grey() {
        // Figure zone7fol, dark grey: P·P = 446.3902, E = 85.6795, L·P = 0 with
        // P = [0, P_b < 0, 0], L = [L_a > 0, 0, 0.02] gives the printed
        // P = [0, −21.1279, 0], L = [2.9133, 0, 0.02].
        let body = Body::paper();
        let problem = IcProblem {
            base: [0.0, 0.0, 0.0, 0.0, 0.0, 0.02],
            unknowns: vec![comp(1, Sign::Negative), comp(3, Sign::Positive)],
            targets: Targets {
                p_dot_p: Some(446.3902),
                energy: Some(85.6795),
                l_dot_p: Some(0.0),
            },
        };
        let sols = solve_ic(&body, &problem).unwrap();
        assert_eq!(sols.len(), 1);
        let s = &sols[0];
        assert!((s.values[0] - -21.1279).abs() <= 0.5e-4, "{:?}", s.values);
        assert!((s.values[1] - 2.9133).abs() <= 0.5e-4, "{:?}", s.values);
        for (_, r) in &s.residuals {
            assert!(r.abs() <= 1e-12 * 446.0);
        }
        // all four sign combinations without sign constraints
        let mut any = problem.clone();
        any.unknowns = vec![comp(1, Sign::Any), comp(3, Sign::Any)];
        assert_eq!(solve_ic(&body, &any).unwrap().len(), 4);
    }

    #[test]
    fn analytic_ic_elimination_and_squares() {
        let body = Body::paper();
        let t = Targets {
            p_dot_p: Some(4.0),
            energy: Some(1.49),
            l_dot_p: Some(0.0003),
        };
        // L·P linear in (L_a, L_b) eliminates one; E fixes the other.
        let p = IcProblem {
            base: [2.0, 0.0, 0.0001, 0.0, 0.0, 1.0],
            unknowns: vec![comp(3, Sign::Any), comp(4, Sign::Positive)],
            targets: Targets {
                p_dot_p: None,
                energy: Some(1.5),
                ..t
            },
        };
        let sols = solve_ic(&body, &p).unwrap();
        assert_eq!(sols.len(), 1);
        let inv = sols[0].invariants;
        assert_close(inv.energy, 1.5, 1e-14, 0.0);
        assert_close(inv.l_dot_p, 0.0003, 1e-12, 0.0);
        // P·P and E in the squares of (P_a, P_c): four roots
        let p = IcProblem {
            base: [0.0, 0.0, 0.0, 0.0001, 0.0001, 1.0],
            unknowns: vec![comp(0, Sign::Any), comp(2, Sign::Any)],
            targets: Targets { l_dot_p: None, ..t },
        };
        let sols = solve_ic(&body, &p).unwrap();
        assert_eq!(sols.len(), 4);
        for s in &sols {
            assert_close(s.invariants.p_dot_p, 4.0, 1e-14, 0.0);
            assert_close(s.invariants.energy, 1.49, 1e-14, 0.0);
        }
        // magnitude of L along a direction
        let p = IcProblem {
            base: [0.0, 2.0, 0.0, 0.0, 0.0, 0.0],
            unknowns: vec![Unknown::l_magnitude([1.0, 0.0, 1.0])],
            targets: Targets {
                energy: Some(1.0),
                l_dot_p: Some(0.0),
                ..Targets::default()
            },
        };
        let sols = solve_ic(&body, &p).unwrap();
        assert_eq!(sols.len(), 1);
        let x = sols[0].state;
        assert!(x[3] > 0.0 && (x[3] - x[5]).abs() <= 1e-15 * x[3]);
        assert_close(sols[0].invariants.energy, 1.0, 1e-14, 0.0);
        // a magnitude along an axis replaces the whole vector (the fixed L_a = 5 of
        // the base is ignored), and it excludes component unknowns of the same vector
        let mut q = p.clone();
        q.base[3] = 5.0;
        q.unknowns = vec![Unknown::l_magnitude([0.0, 0.0, 2.0])];
        let x = solve_ic(&body, &q).unwrap()[0].state;
        assert!(x[3] == 0.0 && x[4] == 0.0 && x[5] > 0.0);
        q.unknowns.push(Unknown::component(4, Sign::Any));
        assert!(matches!(solve_ic(&body, &q), Err(IcError::Invalid(_))));
    }

    #[test]
    fn regress_ic_errors() {
        let body = Body::paper();
        let base = IcProblem {
            base: [0.0, -21.1279, 0.0, 0.0, 0.0, 0.02],
            unknowns: vec![comp(3, Sign::Positive)],
            targets: Targets {
                energy: Some(10.0),
                ..Targets::default()
            },
        };
        // E = 10 is below the energy of the fixed P alone
        let err = solve_ic(&body, &base).unwrap_err();
        assert!(
            matches!(
                err,
                IcError::NoSolution {
                    target: Target::Energy,
                    ..
                }
            ),
            "{err}"
        );
        assert!(err.to_string().contains("minimum E"), "{err}");
        // P·P fixed by the given P and not matching
        let mut p = base.clone();
        p.targets = Targets {
            p_dot_p: Some(446.3902),
            energy: Some(85.6795),
            ..Targets::default()
        };
        let err = solve_ic(&body, &p).unwrap_err();
        assert!(
            matches!(
                err,
                IcError::Inconsistent {
                    target: Target::PDotP,
                    ..
                }
            ),
            "{err}"
        );
        // more unknowns than targets
        let mut p = base.clone();
        p.unknowns.push(comp(4, Sign::Any));
        assert!(matches!(
            solve_ic(&body, &p).unwrap_err(),
            IcError::Underdetermined { .. }
        ));
        // sign excluded: L_a < 0 asked, but with E high enough both signs exist → fine;
        // P_b^2 = -1 impossible
        let p = IcProblem {
            base: [0.0; 6],
            unknowns: vec![comp(1, Sign::Any)],
            targets: Targets {
                p_dot_p: Some(-1.0),
                ..Targets::default()
            },
        };
        assert!(matches!(
            solve_ic(&body, &p).unwrap_err(),
            IcError::NoSolution { .. }
        ));
        // a linear target with the wrong sign
        let p = IcProblem {
            base: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            unknowns: vec![comp(3, Sign::Positive)],
            targets: Targets {
                l_dot_p: Some(-1.0),
                ..Targets::default()
            },
        };
        assert!(matches!(
            solve_ic(&body, &p).unwrap_err(),
            IcError::SignExcluded { .. }
        ));
        let p = IcProblem {
            base: [f64::NAN; 6],
            ..base.clone()
        };
        assert!(matches!(
            solve_ic(&body, &p).unwrap_err(),
            IcError::Invalid(_)
        ));
    }

    // ---- tangent map and Lyapunov ----------------------------------------------

    #[test]
    fn analytic_tangent_equals_jacobian() {
        let body = Body::from_tensors(
            [[3.0, 0.2, 0.1], [0.2, 2.5, 0.0], [0.1, 0.0, 4.0]],
            [[0.5, 0.01, 0.0], [0.01, 0.6, 0.02], [0.0, 0.02, 0.7]],
            [[0.1, 0.0, 0.05], [0.0, -0.1, 0.0], [0.02, 0.0, 0.0]],
        )
        .unwrap();
        for b in [body, Body::paper()] {
            let x = [0.3, -1.2, 0.7, 0.4, 0.1, -0.5];
            let d = [0.1, 0.2, -0.3, 0.5, -0.7, 0.11];
            let jac = b.jacobian(&x);
            let t = b.tangent(&x, &d);
            for r in 0..6 {
                let jd: f64 = (0..6).map(|c| jac[r][c] * d[c]).sum();
                assert_close(t[r], jd, 1e-13, 1e-14);
            }
        }
    }

    #[test]
    fn regress_lyapunov_pure_rotation_decays() {
        // A free rigid body near its stable a-axis rotation is integrable: the
        // estimate decays like ln(t)/t.
        let body = Body::paper();
        let x0 = [0.0, 0.0, 0.0, 1.0, 0.2, 0.3];
        let run = |t: f64| largest_lyapunov(&body, x0, &LyapunovOptions::new(t)).unwrap();
        let (a, b) = (run(100.0), run(400.0));
        assert!(
            b.lambda_max < 0.5 * a.lambda_max,
            "{} {}",
            a.lambda_max,
            b.lambda_max
        );
        assert!(b.lambda_max < 0.05);
        // the history is consistent with the final value
        assert_eq!(*b.running.last().unwrap(), b.lambda_max);
        assert_eq!(b.estimate_at(100.0), b.running.get(99).copied());
        assert!(b.spread_last_half() >= 0.0);
    }

    #[test]
    fn regress_bad_inputs() {
        let body = Body::paper();
        let zero = [0.0; 6];
        assert!(largest_lyapunov(&body, zero, &LyapunovOptions::new(1.0)).is_err());
        let nan = [f64::NAN, 0.0, 0.0, 1.0, 0.0, 0.0];
        assert!(
            poincare_section(
                &body,
                nan,
                1.0,
                &Plane::coordinate(3, 0.0),
                Direction::Both,
                opts(1e-10)
            )
            .is_err()
        );
        let x = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0];
        let bad_plane = Plane {
            normal: [0.0; 6],
            offset: 0.0,
        };
        assert!(poincare_section(&body, x, 1.0, &bad_plane, Direction::Both, opts(1e-10)).is_err());
        let mut o = LyapunovOptions::new(10.0);
        o.interval = 0.0;
        assert!(largest_lyapunov(&body, x, &o).is_err());
        assert!(sample_body_frame(&body, x, [0.0; 4], [0.0; 3], &[1.0], opts(1e-10)).is_err());
    }
}
