//! Floquet stability of the planar modes (paper §3.3) and linear stability of the pure
//! modes (paper §3.1) of the Kirchhoff equations.
//!
//! # Planar modes
//! The perturbation of a planar orbit of mode `(j; i, k)` splits into an in-plane part and
//! the out-of-plane components `(p_j, l_i, l_k)` (paper eq. outofplane for `j = b`). The
//! out-of-plane block `A(t)` of the Jacobian is taken from [`Body::jacobian`], so one
//! code path serves all six modes; since the equations are quadratic,
//! `A(t) = P_i(t)·A_Pi + P_k(t)·A_Pk + L_j(t)·A_Lj` with three constant matrices.
//! The monodromy `C` is the fundamental matrix after one period `τ`, integrated
//! alongside the base orbit (12 equations) by the order-8 integrator of
//! `kirchhoff_dynamics::ode`, in segments whose growth is bounded (each segment starts
//! from the identity; `C` is their product, kept with a separate scale exponent so that
//! `Tr C` never overflows).
//!
//! Facts used (DESIGN.md §2): `A` is traceless, so `det C = 1`; the linear first integral
//! `δ(L·P) = L_j p_j + P_i l_i + P_k l_k` makes one multiplier exactly 1 and the others
//! satisfy `ℓ + 1/ℓ = Tr C − 1`. Stable iff `−1 ≤ Tr C ≤ 3`. The growth per period is
//! `μ = ln|ℓ_max| = acosh(|t|)` with `t = (Tr C − 1)/2` (no cancellation), and the
//! exponent `λ = μ/τ` (paper: `τλ = ln ℓ`).
//!
//! The paper's cubic `ℓ³ − Tr(C) ℓ² + ½[(Tr C)² − Tr(C²)] ℓ − 1 = 0` (eq. cubic) is also
//! solved ([`FloquetResult::cubic_roots`]); its middle coefficient cancels
//! catastrophically when `Tr C` is large (it equals `Tr C` exactly for this system), which
//! is why the reduced form is the one used for classification.
//!
//! # Many points at once
//! [`evaluate_many`] (any bodies and modes) and [`evaluate_batch`] (one body and mode)
//! integrate four points side by side in SIMD lanes
//! ([`kirchhoff_dynamics::ode::Lanes`]; AVX2 where the CPU has it, detected at run time).
//! Every lane repeats the operations of [`evaluate`] for its point, so the results are
//! bitwise the same; the sweeps use it. About 2× faster per point than one by one.

use kirchhoff_dynamics::ode::{Control, Dop853, OdeError, OdeOptions, OdeStats, Step};
use kirchhoff_dynamics::planar::{Mode, ModeAxes, PlanarOrbit};
use kirchhoff_dynamics::pure::Complex;
use kirchhoff_dynamics::{Body, DynamicsError};

mod batch;
pub mod boundary;
pub mod cubic;
pub mod pure;

pub use batch::{BatchPoint, LANES, evaluate_batch, evaluate_many, evaluate_many_portable};

/// Errors of the Floquet crate.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum FloquetError {
    /// From the dynamics crate (bad parameters, a mode that does not exist …).
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    /// The integrator failed.
    #[error("integration failed")]
    Integration(#[from] OdeError),
    /// An option out of range.
    #[error("invalid option {name} = {value:?}: allowed {allowed}")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// Offending value.
        value: f64,
        /// Allowed range.
        allowed: &'static str,
    },
    /// A bracket for root finding that does not bracket a crossing.
    #[error("no crossing of Tr C = {level} in [{lo}, {hi}]: Tr C − level = {f_lo:e} and {f_hi:e}")]
    NoBracket {
        /// Trace level (3 or −1).
        level: f64,
        /// Lower end of the bracket.
        lo: f64,
        /// Upper end.
        hi: f64,
        /// `Tr C − level` at `lo`.
        f_lo: f64,
        /// `Tr C − level` at `hi`.
        f_hi: f64,
    },
}

/// The uncertainty of `Tr C` in units of `rtol·max(1, ‖C‖_max)` (the reference tests
/// observe ≤ 3).
pub const TRACE_TOL_FACTOR: f64 = 100.0;

/// Options of a Floquet evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FloquetOptions {
    /// Relative tolerance of the integration, in `[1e-14, 1e-3]`. Default `1e-10`.
    pub rtol: f64,
    /// Absolute tolerance; `0` means `rtol` (the state is normalized so that the
    /// fundamental matrix starts at the identity). Default `0`.
    pub atol: f64,
    /// A segment ends once the largest entry of its fundamental matrix exceeds this,
    /// in `[2, 1e300]`. Default `1e3`. Use `f64::MAX` (or [`FloquetOptions::single_shot`])
    /// for one segment.
    pub max_segment_growth: f64,
    /// Number of equally spaced checkpoints per period where a new segment starts from
    /// the closed-form base orbit, in `[1, 1000]`. Default 4.
    pub resync: u32,
    /// Use the reversing symmetry of the orbit: integrate half a period and build `C`
    /// from it (see [`monodromy`]). Default `true`.
    pub symmetry: bool,
    /// With `symmetry`, also use the reversing symmetry about `τ/4`: integrate a quarter
    /// period. Default `true`.
    pub quarter: bool,
}

impl Default for FloquetOptions {
    fn default() -> Self {
        Self {
            rtol: 1e-10,
            atol: 0.0,
            max_segment_growth: 1e3,
            resync: 4,
            symmetry: true,
            quarter: true,
        }
    }
}

impl FloquetOptions {
    /// The given tolerance with default segmentation.
    pub fn with_rtol(rtol: f64) -> Self {
        Self {
            rtol,
            ..Self::default()
        }
    }

    /// One segment over the period: no re-orthonormalization and no resynchronization
    /// of the base orbit (the plain "practical numerical procedure" of the paper).
    pub fn single_shot(self) -> Self {
        Self {
            max_segment_growth: f64::MAX,
            resync: 1,
            symmetry: false,
            quarter: false,
            ..self
        }
    }

    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), FloquetError> {
        let bad = |name, value, allowed| {
            Err(FloquetError::InvalidOption {
                name,
                value,
                allowed,
            })
        };
        if !(self.rtol >= 1e-14 && self.rtol <= 1e-3) {
            return bad("rtol", self.rtol, "1e-14 <= rtol <= 1e-3");
        }
        if !(self.atol >= 0.0 && self.atol.is_finite()) {
            return bad("atol", self.atol, "a finite number >= 0 (0 = rtol)");
        }
        if !(1..=1000).contains(&self.resync) {
            return bad("resync", self.resync as f64, "1 <= resync <= 1000");
        }
        if !(self.max_segment_growth >= 2.0) {
            return bad("max_segment_growth", self.max_segment_growth, ">= 2");
        }
        Ok(())
    }

    fn ode(&self) -> OdeOptions {
        OdeOptions {
            rtol: self.rtol,
            atol: if self.atol > 0.0 {
                self.atol
            } else {
                self.rtol
            },
            ..OdeOptions::default()
        }
    }
}

/// Linear stability of a planar mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stability {
    /// `−1 ≤ Tr C ≤ 3`: multipliers on the unit circle.
    Stable,
    /// `Tr C > 3`: a real pair `ℓ > 1 > 1/ℓ`.
    Unstable,
    /// `Tr C < −1`: a real pair `ℓ < −1` (period-doubling kind).
    UnstableFlip,
}

impl Stability {
    /// `stable`, `unstable`, `unstable_flip`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Stability::Stable => "stable",
            Stability::Unstable => "unstable",
            Stability::UnstableFlip => "unstable_flip",
        }
    }

    /// Whether the mode is unstable (of either kind).
    pub fn is_unstable(&self) -> bool {
        !matches!(self, Stability::Stable)
    }

    /// The classification of a trace (exact levels).
    pub fn of_trace(trace: f64) -> Self {
        Self::of_trace_within(trace, 0.0)
    }

    /// The classification of a trace known to `±tol`: within `tol` of the levels 3 and −1
    /// the multipliers are on the unit circle to the accuracy of the computation
    /// (marginal), which counts as stable.
    pub fn of_trace_within(trace: f64, tol: f64) -> Self {
        if trace > 3.0 + tol {
            Stability::Unstable
        } else if trace < -1.0 - tol {
            Stability::UnstableFlip
        } else {
            Stability::Stable
        }
    }
}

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
struct Variational {
    a01: f64,
    a02: f64,
    a10: f64,
    a12: f64,
    a20: f64,
    a21: f64,
    /// `1/M_i, 1/M_k, 1/I_j` and the sign `s`.
    inv_mi: f64,
    inv_mk: f64,
    inv_ij: f64,
    s: f64,
}

impl Variational {
    fn new(body: &Body, oop: &OutOfPlane) -> Result<Self, FloquetError> {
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

impl kirchhoff_dynamics::ode::OdeSystem<12> for Variational {
    #[inline(always)]
    fn rhs(&self, _t: f64, y: &[f64; 12], dy: &mut [f64; 12]) {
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
            dy[3 + q] = a01 * f1 + a02 * f2;
            dy[6 + q] = a10 * f0 + a12 * f2;
            dy[9 + q] = a20 * f0 + a21 * f1;
        }
    }
}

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
fn reversor(oop: &OutOfPlane, sgn: [f64; 3], parity: [f64; 3]) -> bool {
    (0..3).all(|n| {
        (0..3).all(|r| {
            (0..3).all(|c| oop.coeff[n][r][c] * sgn[r] * sgn[c] == parity[n] * oop.coeff[n][r][c])
        })
    })
}

/// `D a D` for `D = diag(sgn)`.
fn conj(a: &[[f64; 3]; 3], sgn: &[f64; 3]) -> [[f64; 3]; 3] {
    let mut o = *a;
    for r in 0..3 {
        for c in 0..3 {
            o[r][c] *= sgn[r] * sgn[c];
        }
    }
    o
}

/// The result of one Floquet evaluation of a planar mode.
#[derive(Clone, Debug, PartialEq)]
pub struct FloquetResult {
    /// The planar orbit (mode, `r`, `E`, `k`, `τ` …).
    pub orbit: PlanarOrbit,
    /// The monodromy matrix divided by `exp(log_scale)`, rows and columns `(p_j, l_i, l_k)`.
    pub monodromy: [[f64; 3]; 3],
    /// `C = exp(log_scale) · monodromy`; zero unless `C` would overflow.
    pub log_scale: f64,
    /// `Tr C` (may be `±inf` if it exceeds the `f64` range; `mu` stays finite).
    pub trace: f64,
    /// Multipliers from the reduced form: `[1, ℓ, 1/ℓ]` with `|ℓ| ≥ 1`.
    pub multipliers: [Complex; 3],
    /// `μ = ln|ℓ|` per period.
    pub mu: f64,
    /// `λ = μ/τ`.
    pub lambda: f64,
    /// The classification, within `trace_tolerance` of the levels.
    pub stability: Stability,
    /// The uncertainty of `Tr C` used to classify: `100·rtol·max(1, ‖C‖, ‖Φ‖‖Φ⁻¹‖)`
    /// (max-norms; `Φ` over the half period when the symmetries are used).
    pub trace_tolerance: f64,
    /// `|det Φ − 1|` of the integrated fundamental matrix (the product of the segments'
    /// determinants; over the integrated part of the period, see `symmetry_fold`).
    pub det_residual: f64,
    /// Drift of the linear first integral `δ(L·P)`: `|w·C − w| / |w|`, relative to
    /// `‖C‖` (max-norm), with `w = (L_j, P_i, P_k)` at `t = 0`.
    pub first_integral_drift: f64,
    /// Largest distance, relative to `max(|P|, |L_j|)`, between the integrated base orbit
    /// at the end of a segment and the closed-form orbit there.
    pub closure_error: f64,
    /// Number of segments.
    pub segments: u32,
    /// `1`, `2` or `4`: the integration covered `τ / fold` (the reversing symmetries
    /// about `t = 0` and `t = τ/4` give the rest).
    pub symmetry_fold: u32,
    /// Integrator statistics summed over the segments.
    pub stats: OdeStats,
}

impl FloquetResult {
    /// Roots of the paper's cubic `ℓ³ − Tr(C) ℓ² + ½[(Tr C)² − Tr(C²)] ℓ − 1 = 0`
    /// (eq. cubic), with its coefficients computed from `C`; NaN when `C` is kept scaled
    /// (`log_scale ≠ 0`, where the coefficients overflow). Classification uses the
    /// reduced form instead (see the crate documentation).
    pub fn cubic_roots(&self) -> [Complex; 3] {
        if self.log_scale != 0.0 {
            return [[f64::NAN, f64::NAN]; 3];
        }
        let c = &self.monodromy;
        let c2 = mul3(c, c);
        let tr2 = c2[0][0] + c2[1][1] + c2[2][2];
        let trace = self.trace;
        cubic::roots(1.0, -trace, 0.5 * (trace * trace - tr2), -1.0)
    }
}

fn det3(a: &[[f64; 3]; 3]) -> f64 {
    a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
}

fn mul3(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut o = [[0.0; 3]; 3];
    for r in 0..3 {
        for c in 0..3 {
            o[r][c] = a[r][0] * b[0][c] + a[r][1] * b[1][c] + a[r][2] * b[2][c];
        }
    }
    o
}

fn max_abs(a: &[[f64; 3]; 3]) -> f64 {
    a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// `e^x`, exactly 1 without a call when `x = 0` (the common case of the scale exponents).
#[inline]
fn exp_or_one(x: f64) -> f64 {
    if x == 0.0 { 1.0 } else { x.exp() }
}

/// `μ = acosh(|t|)` from `t = (Tr C − 1)/2 = e^{log_scale}·t_n − ½`, accurate when huge.
fn growth_from_trace(trace_scaled: f64, log_scale: f64) -> f64 {
    let t = (trace_scaled * exp_or_one(log_scale) - 1.0) / 2.0;
    if t.abs() <= 1.0 {
        0.0
    } else if t.abs() < 1e300 {
        t.abs().acosh()
    } else {
        // |t| = e^{log_scale}|Tr_n|/2 overflows (or acosh would): acosh(x) = ln(2x) + O(x⁻²),
        // and the −1 is far below rounding
        log_scale + trace_scaled.abs().ln()
    }
}

/// Multipliers `[1, ℓ, 1/ℓ]` from `t = (Tr C − 1)/2` (`ℓ + 1/ℓ = 2t`).
pub fn multipliers_from_trace(trace: f64) -> [Complex; 3] {
    let t = (trace - 1.0) / 2.0;
    if !t.is_finite() {
        let big = if t > 0.0 {
            f64::INFINITY
        } else {
            f64::NEG_INFINITY
        };
        return [[1.0, 0.0], [big, 0.0], [0.0, 0.0]];
    }
    if t.abs() <= 1.0 {
        let s = (1.0 - t * t).sqrt();
        [[1.0, 0.0], [t, s], [t, -s]]
    } else {
        let l = t + t.signum() * (t * t - 1.0).sqrt();
        [[1.0, 0.0], [l, 0.0], [1.0 / l, 0.0]]
    }
}

/// Floquet analysis of `mode` at `r = P·P/E = ratio` and energy `E` (computed at
/// `E = 1` and scaled: `λ ∝ √E`, `τ ∝ 1/√E`, `C` and `μ` independent of `E`).
pub fn evaluate(
    body: &Body,
    mode: Mode,
    ratio: f64,
    energy: f64,
    opts: &FloquetOptions,
) -> Result<FloquetResult, FloquetError> {
    opts.validate()?;
    let orbit = PlanarOrbit::new(body, mode, ratio, energy)?;
    if energy == 1.0 {
        return monodromy(body, &orbit, opts);
    }
    // Scaling (P, L) → s(P, L), t → t/s maps solutions to solutions (DESIGN.md §1): C and
    // μ do not depend on E, τ scales like 1/√E. Integrate at E = 1, where the time and
    // momentum scales are O(1), and report the orbit at E.
    let unit = PlanarOrbit::new(body, mode, ratio, 1.0)?;
    let mut res = monodromy(body, &unit, opts)?;
    res.orbit = orbit;
    res.lambda = res.mu / orbit.period;
    Ok(res)
}

/// The monodromy of a given planar orbit (see [`evaluate`]).
pub fn monodromy(
    body: &Body,
    orbit: &PlanarOrbit,
    opts: &FloquetOptions,
) -> Result<FloquetResult, FloquetError> {
    opts.validate()?;
    let setup = Setup::new(body, orbit.axes, orbit.family(), opts)?;
    let mut acc = Accumulator::new(&setup, orbit, orbit, opts);
    let growth = opts.max_segment_growth;
    let mut ode = opts.ode();
    while let Some((t0, y0, t1)) = acc.next_segment() {
        let mut obs = |step: &Step<'_, 12>| {
            if step.y()[3..].iter().any(|v| v.abs() > growth) {
                Control::Stop
            } else {
                Control::Continue
            }
        };
        ode.h_init = acc.h_init;
        let out = Dop853::new(ode)?.integrate_with(&setup.sys, t0, y0, t1, &mut obs)?;
        acc.end_segment(&out.y, out.t, out.stopped, out.stats, out.h_next);
    }
    Ok(acc.finish())
}

/// What a monodromy needs of the body and the mode, shared by all orbits of the mode.
struct Setup {
    sys: Variational,
    /// `1`, `2` or `4` (see [`FloquetResult::symmetry_fold`]).
    fold: u32,
    /// The reversor about `τ/4`.
    r_sgn: [f64; 3],
}

/// The reversor about `t = 0` (see [`reversor`]).
const S_REV: [f64; 3] = [1.0, -1.0, 1.0];

impl Setup {
    fn new(
        body: &Body,
        axes: ModeAxes,
        family: kirchhoff_dynamics::planar::Family,
        opts: &FloquetOptions,
    ) -> Result<Self, FloquetError> {
        let oop = OutOfPlane::new(body, axes);
        let sys = Variational::new(body, &oop)?;
        let (r_sgn, r_parity) = match family {
            kirchhoff_dynamics::planar::Family::Tumble => ([1.0, 1.0, -1.0], [-1.0, 1.0, -1.0]),
            kirchhoff_dynamics::planar::Family::Flutter => ([1.0, -1.0, -1.0], [-1.0, -1.0, 1.0]),
        };
        let fold: u32 = if !opts.symmetry || !reversor(&oop, S_REV, [1.0, -1.0, -1.0]) {
            1
        } else if opts.quarter && reversor(&oop, r_sgn, r_parity) {
            4
        } else {
            2
        };
        Ok(Self { sys, fold, r_sgn })
    }
}

/// One monodromy in progress: the segments integrated so far and the next one. The
/// scalar driver ([`monodromy`]) and the lane driver ([`evaluate_batch`]) run the same
/// segments through it.
struct Accumulator<'a> {
    setup: &'a Setup,
    /// The orbit integrated (at `E = 1` from [`evaluate`]).
    orbit: &'a PlanarOrbit,
    /// The orbit reported in the result, whose period gives `λ` (`orbit` scaled to the
    /// requested energy).
    report_orbit: &'a PlanarOrbit,
    rtol: f64,
    t_span: f64,
    n_sync: u32,
    base0: [f64; 3],
    pscale: f64,
    /// Φ over the integrated span (scaled by `e^{ls_phi}`) and, with the symmetries, its
    /// inverse (scaled by `e^{ls_inv}`), both as products of segment matrices.
    phi_acc: [[f64; 3]; 3],
    ls_phi: f64,
    inv_acc: [[f64; 3]; 3],
    ls_inv: f64,
    det_prod: f64,
    stats: OdeStats,
    segments: u32,
    closure_error: f64,
    /// Start of the next segment.
    t: f64,
    k_sync: u32,
    /// Initial step of the next segment (0: automatic), the previous one's `h_next`.
    h_init: f64,
}

/// The first step of a monodromy: a fraction of the integrated span that shrinks like
/// `rtol^(1/8)` (the method's order), `t_span/9` at `rtol = 1e-10`. The steps the
/// controller settles on are `t_span/5 … t_span/9` over every mode's range at that
/// tolerance, while Hairer's automatic guess starts 5–8× smaller and costs a step to
/// grow out of; a first step that is too long is rejected and shortened like any other.
/// Measured on bench/peers/points.json (median RHS evaluations per point at rtol 1e-8,
/// 1e-10, 1e-12): automatic 74, 110, 170; `t_span/5` 66, 108, 168; `t_span/9` 61, 97,
/// 157; `t_span/14` 61, 97, 163.
fn initial_step(t_span: f64, rtol: f64) -> f64 {
    let x: f64 = rtol / 1e-10;
    t_span / 9.0 * x.sqrt().sqrt().sqrt()
}

const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

impl<'a> Accumulator<'a> {
    fn new(
        setup: &'a Setup,
        orbit: &'a PlanarOrbit,
        report_orbit: &'a PlanarOrbit,
        opts: &FloquetOptions,
    ) -> Self {
        let t_span = orbit.period / f64::from(setup.fold);
        let base0 = orbit.in_plane_at(0.0);
        Self {
            setup,
            orbit,
            report_orbit,
            rtol: opts.rtol,
            t_span,
            n_sync: opts.resync.div_ceil(setup.fold).max(1),
            base0,
            pscale: orbit.p.max(base0[2].abs()),
            phi_acc: IDENTITY,
            ls_phi: 0.0,
            inv_acc: IDENTITY,
            ls_inv: 0.0,
            det_prod: 1.0,
            stats: OdeStats::default(),
            segments: 0,
            closure_error: 0.0,
            t: 0.0,
            k_sync: 1,
            h_init: initial_step(t_span, opts.rtol),
        }
    }

    fn checkpoint(&self, k: u32) -> f64 {
        if k >= self.n_sync {
            self.t_span
        } else {
            self.t_span * f64::from(k) / f64::from(self.n_sync)
        }
    }

    /// The next segment `(t0, y0, t_end)`, or `None` once the span is covered. Each
    /// segment starts on the closed-form orbit, so that integration error of the base
    /// orbit, amplified near the saddles of the in-plane flow, cannot accumulate; it ends
    /// at the next checkpoint or once Φ has grown by `max_segment_growth`.
    fn next_segment(&mut self) -> Option<(f64, [f64; 12], f64)> {
        if !(self.t < self.t_span) {
            return None;
        }
        while self.k_sync < self.n_sync && self.checkpoint(self.k_sync) <= self.t {
            self.k_sync += 1;
        }
        let mut y = [0.0; 12];
        y[..3].copy_from_slice(&if self.t == 0.0 {
            self.base0
        } else {
            self.orbit.in_plane_at(self.t)
        });
        for n in 0..3 {
            y[3 + 4 * n] = 1.0;
        }
        Some((self.t, y, self.checkpoint(self.k_sync)))
    }

    /// Takes the end of a segment: its state `y` at `t_out` (`stopped` if it ended by
    /// growth), its statistics and the controller's next step.
    fn end_segment(
        &mut self,
        y: &[f64; 12],
        t_out: f64,
        stopped: bool,
        stats: OdeStats,
        h_next: f64,
    ) {
        let t_seg_end = self.checkpoint(self.k_sync);
        self.h_init = h_next;
        self.stats += stats;
        self.segments += 1;
        let mut seg = [[0.0; 3]; 3];
        for r in 0..3 {
            for col in 0..3 {
                seg[r][col] = y[3 + 3 * r + col];
            }
        }
        let d = det3(&seg);
        self.det_prod *= d;
        self.phi_acc = mul3(&seg, &self.phi_acc);
        rescale(&mut self.phi_acc, &mut self.ls_phi);
        if self.setup.fold > 1 {
            let mut adj = adjugate3(&seg);
            for v in adj.iter_mut().flatten() {
                *v /= d;
            }
            self.inv_acc = mul3(&self.inv_acc, &adj);
            rescale(&mut self.inv_acc, &mut self.ls_inv);
        }
        let t_end = if stopped { t_out } else { t_seg_end };
        let exact = self.orbit.in_plane_at(t_end);
        let seg_err = (0..3)
            .map(|n| (y[n] - exact[n]).abs())
            .fold(0.0f64, f64::max)
            / self.pscale;
        self.closure_error = self.closure_error.max(seg_err);
        self.t = if t_end >= t_seg_end && self.k_sync >= self.n_sync {
            self.t_span
        } else {
            t_end
        };
    }

    /// `C` from the integrated span, its trace, multipliers, classification and residuals.
    fn finish(self) -> FloquetResult {
        let (fold, r_sgn) = (self.setup.fold, self.setup.r_sgn);
        let half = fold > 1;
        let (phi_acc, ls_phi, inv_acc, ls_inv) =
            (self.phi_acc, self.ls_phi, self.inv_acc, self.ls_inv);
        // Φ over the half period and its inverse (each scaled by e^{ls}).
        let (mut phi_h, mut inv_h, ls_h) = match fold {
            4 => {
                // Φh = R Φq⁻¹ R Φq, Φh⁻¹ = Φq⁻¹ R Φq R = R Φh R
                let phi_h = mul3(&conj(&inv_acc, &r_sgn), &phi_acc);
                (phi_h, conj(&phi_h, &r_sgn), ls_phi + ls_inv)
            }
            _ => (phi_acc, inv_acc, ls_phi),
        };
        let (mut ls_phi_h, mut ls_inv_h) = (ls_h, if fold == 4 { ls_h } else { ls_inv });
        rescale(&mut phi_h, &mut ls_phi_h);
        rescale(&mut inv_h, &mut ls_inv_h);
        let (mut c, mut log_scale) = if half {
            // C = S Φh⁻¹ S Φh
            (mul3(&conj(&inv_h, &S_REV), &phi_h), ls_phi_h + ls_inv_h)
        } else {
            (phi_acc, ls_phi)
        };
        rescale(&mut c, &mut log_scale);
        let trace_scaled = c[0][0] + c[1][1] + c[2][2];
        let trace = trace_scaled * exp_or_one(log_scale);
        let mu = growth_from_trace(trace_scaled, log_scale);
        // The trace is a sum of entries each known to ~rtol·‖C‖ (a Jordan block of the
        // degenerate, e.g. spheroidal, cases has ‖C‖ ≫ |Tr C|): classify within that.
        // With the symmetries, C = S Φh⁻¹ S Φh amplifies the errors of Φh by up to ‖Φh‖‖Φh⁻¹‖.
        // In the scaled frame (everything divided by e^{log_scale}), so that neither the trace
        // nor its tolerance overflow where the classification is made:
        // amp = ‖Φh‖‖Φh⁻¹‖ / e^{log_scale} (0 without the symmetries).
        let level_scale = exp_or_one(-log_scale);
        let amp = if half {
            max_abs(&phi_h) * max_abs(&inv_h) * exp_or_one(ls_phi_h + ls_inv_h - log_scale)
        } else {
            0.0
        };
        let tol_scaled = TRACE_TOL_FACTOR * self.rtol * max_abs(&c).max(amp).max(level_scale);
        let stability = if trace_scaled - 3.0 * level_scale > tol_scaled {
            Stability::Unstable
        } else if trace_scaled + level_scale < -tol_scaled {
            Stability::UnstableFlip
        } else {
            Stability::Stable
        };
        // (infinite where Tr C itself overflows; the classification above does not)
        let trace_tolerance = tol_scaled * exp_or_one(log_scale);
        // δ(L·P) covector w = (L_j, P_i, P_k) in the order (p_j, l_i, l_k)
        let base0 = self.base0;
        let w = [base0[2], base0[0], base0[1]];
        let wn = w.iter().map(|v| v * v).sum::<f64>().sqrt();
        let cnorm = max_abs(&c);
        let mut drift = 0.0f64;
        for col in 0..3 {
            let wc: f64 = (0..3).map(|r| w[r] * c[r][col]).sum();
            // compare in the scaled frame: w·C_n vs w e^{−log_scale}
            drift = drift.max((wc - w[col] * level_scale).abs());
        }
        let first_integral_drift = drift / (wn * cnorm);
        let multipliers = multipliers_from_trace(trace);
        FloquetResult {
            orbit: *self.report_orbit,
            monodromy: c,
            log_scale,
            trace,
            multipliers,
            mu,
            lambda: mu / self.report_orbit.period,
            stability,
            trace_tolerance,
            det_residual: (self.det_prod - 1.0).abs(),
            first_integral_drift,
            closure_error: self.closure_error,
            segments: self.segments,
            symmetry_fold: fold,
            stats: self.stats,
        }
    }
}

/// Keeps a matrix product in range: divides by its largest entry once that leaves
/// `[1e-100, 1e100]` and adds the logarithm to `log_scale`.
fn rescale(a: &mut [[f64; 3]; 3], log_scale: &mut f64) {
    let s = max_abs(a);
    if s > 1e100 || (s < 1e-100 && s > 0.0) {
        for v in a.iter_mut().flatten() {
            *v /= s;
        }
        *log_scale += s.ln();
    }
}

/// The adjugate (transposed cofactor matrix) of a 3×3 matrix: `A·adj(A) = det(A)·1`.
fn adjugate3(a: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let m =
        |r0: usize, r1: usize, c0: usize, c1: usize| a[r0][c0] * a[r1][c1] - a[r0][c1] * a[r1][c0];
    [
        [m(1, 2, 1, 2), -m(0, 2, 1, 2), m(0, 1, 1, 2)],
        [-m(1, 2, 0, 2), m(0, 2, 0, 2), -m(0, 1, 0, 2)],
        [m(1, 2, 0, 1), -m(0, 2, 0, 1), m(0, 1, 0, 1)],
    ]
}
