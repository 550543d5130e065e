//! An initial-condition problem on the constraint manifold: the targets (`P·P`, `E`,
//! `L·P`), the unknowns and their signs, the fixed components, and what a solution
//! or a failure reports. Solved by [`solve_ic`](super::solve_ic).

use super::COMPONENT_NAMES;
use crate::body::{Body, Invariants, State, Vec3};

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
    pub(super) fn bilinear(&self, body: &Body, x: &State, y: &State) -> f64 {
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
    /// The component `index` (0..6 = `P_a … L_c`); [`IcError::Invalid`] for any other
    /// index.
    pub fn component(index: usize, sign: Sign) -> Result<Self, IcError> {
        let Some(name) = COMPONENT_NAMES.get(index) else {
            return Err(IcError::Invalid(format!(
                "component index {index} out of range: 0..6 are {}",
                COMPONENT_NAMES.join(", ")
            )));
        };
        let mut direction = [0.0; 6];
        direction[index] = 1.0;
        Ok(Self {
            direction,
            sign,
            name: (*name).into(),
            whole_vector: false,
        })
    }

    /// The magnitude `s ≥ 0` of `P = s d̂`.
    pub fn p_magnitude(d: Vec3) -> Self {
        Self::magnitude(d, 0, "|P|")
    }

    /// The magnitude `s ≥ 0` of `L = s d̂`.
    pub fn l_magnitude(d: Vec3) -> Self {
        Self::magnitude(d, 3, "|L|")
    }

    /// `d` is scaled by its largest component before it is normalised, so that the
    /// squares neither overflow (`d = (1e160, 0, 0)`) nor underflow (`1e-170`); a zero or
    /// non-finite `d` gives a non-finite direction, which [`solve_ic`](super::solve_ic)
    /// rejects.
    fn magnitude(d: Vec3, offset: usize, name: &str) -> Self {
        let big = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let u = d.map(|v| v / big);
        let n = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
        let mut direction = [0.0; 6];
        for i in 0..3 {
            direction[offset + i] = u[i] / n;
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
