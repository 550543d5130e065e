//! Adaptive explicit Runge–Kutta integrator of Dormand and Prince, order 8(5,3)
//! ("DOP853"), with an order-7 dense output, on fixed-size states `[f64; N]`.
//!
//! Method, error control and step-size selection follow Hairer, Nørsett & Wanner,
//! *Solving Ordinary Differential Equations I* (2nd ed., 1993), §II.5 (embedded pairs),
//! §II.6 (dense output), §II.10 (DOP853) and Hairer's Fortran code `dop853.f`
//! (version of October 11, 2009), whose coefficients are transcribed below. The code
//! here is an independent Rust implementation.
//!
//! * **Stages.** 12 stages per step; the order-8 solution is `y₁ = y₀ + h Σ bᵢ kᵢ`.
//!   The derivative at the new point, `f(t₀+h, y₁)`, is evaluated once per accepted
//!   step and reused as `k₁` of the next step (FSAL), so an accepted step costs 12
//!   right-hand-side (RHS) evaluations and a rejected one 11.
//! * **Error.** With `skᵢ = atol + rtol·max(|y₀,ᵢ|, |y₁,ᵢ|)`, the scaled sums of squares
//!   `E5 = Σᵢ (Σⱼ erⱼ kⱼ,ᵢ / skᵢ)²` (5th-order error, `er = b − b̂₅`) and
//!   `E3 = Σᵢ (Σⱼ (bⱼ − b̂₃,ⱼ) kⱼ,ᵢ / skᵢ)²` (3rd-order error) are combined as in
//!   `dop853.f`: `err = |h|·E5 / √(n (E5 + 0.01 E3))`, i.e. with the error vectors
//!   `e5 = h Σ er k`, `e3 = h Σ (b − b̂₃) k`: `err = ‖e5‖² / √(n (‖e5‖² + 0.01 ‖e3‖²))`,
//!   which behaves like an order-8 estimate. The step is accepted if `err ≤ 1`.
//! * **Step size.** `fac = clamp(err^(1/8) / facold^β / safety, 1/6, 1/0.333)`,
//!   `h_new = h / fac`, with `β = 0` (Hairer's default, kept as a constant so that the
//!   `facold` bookkeeping of the Fortran code is preserved); after a rejection,
//!   `h_new = h / min(1/0.333, err^(1/8)/safety)` and the next accepted step may not
//!   grow. The last step is stretched to land exactly on `t_end` if `t + 1.01h` passes
//!   it. The stiffness test of `dop853.f` is omitted.
//! * **Initial step.** Hairer's `HINIT` (one extra RHS evaluation) when
//!   [`OdeOptions::h_init`] is 0.
//! * **Dense output.** The order-7 continuous extension needs 3 more RHS evaluations
//!   per step. They are done lazily, only when an observer calls
//!   [`Step::interpolate`] inside the step (not at the step's two end points), and
//!   are counted in [`OdeStats::rhs_evals`].
//!
//! Counting: `rhs_evals = 1 + [h_init == 0] + 12·accepted + 11·rejected + 3·(steps
//! whose dense output was used)`. Unlike `dop853.f`'s `NREJCT`, rejections before
//! the first accepted step are counted too.
//!
//! A note on other implementations: `ode_solvers` 0.6.2 uses the node `c₁₂ = 0`
//! instead of `c₁₂ = 1`, which is harmless for autonomous systems and wrong for
//! non-autonomous ones; here `c₁₂ = 1` (tested by `regress_non_autonomous` and by
//! the fixed-step convergence test on `y' = cos(t) y`).

pub mod lanes;

pub use lanes::{LaneEvent, LaneSystem, Lanes};

use std::cell::{Cell, OnceCell};
use std::ops::AddAssign;

// ---------------------------------------------------------------------------------
// Coefficients (Hairer's dop853.f; stage numbers are 1-based as in the Fortran code)
// ---------------------------------------------------------------------------------

/// Builds a dense row of length `M` from `(1-based index, value)` pairs.
const fn sparse<const M: usize>(entries: &[(usize, f64)]) -> [f64; M] {
    let mut row = [0.0; M];
    let mut n = 0;
    while n < entries.len() {
        row[entries[n].0 - 1] = entries[n].1;
        n += 1;
    }
    row
}

/// Pads the weights `b` (12 stages) to a row of the 16-stage matrix.
const fn pad16(b: [f64; 12]) -> [f64; 16] {
    let mut row = [0.0; 16];
    let mut n = 0;
    while n < 12 {
        row[n] = b[n];
        n += 1;
    }
    row
}

/// Nodes `c₁ … c₁₆`. Stages 1–12 form the step; stage 13 is the FSAL evaluation
/// `f(t+h, y₁)` (its row of `A` is `b`); stages 14–16 are the dense-output stages.
const C: [f64; 16] = [
    0.0,
    0.526001519587677318785587544488e-01,
    0.789002279381515978178381316732e-01,
    0.118350341907227396726757197510e+00,
    0.281649658092772603273242802490e+00,
    0.333333333333333333333333333333e+00,
    0.25e+00,
    0.307692307692307692307692307692e+00,
    0.651282051282051282051282051282e+00,
    0.6e+00,
    0.857142857142857142857142857142e+00,
    1.0, // c12 = 1 (ode_solvers 0.6.2 has 0 here)
    1.0, // c13: the FSAL stage at t + h
    0.1e+00,
    0.2e+00,
    0.777777777777777777777777777778e+00,
];

/// Weights `b` of the order-8 solution (`b₂ = … = b₅ = 0`).
const B: [f64; 12] = sparse(&[
    (1, 5.42937341165687622380535766363e-2),
    (6, 4.45031289275240888144113950566e0),
    (7, 1.89151789931450038304281599044e0),
    (8, -5.8012039600105847814672114227e0),
    (9, 3.1116436695781989440891606237e-1),
    (10, -1.52160949662516078556178806805e-1),
    (11, 2.01365400804030348374776537501e-1),
    (12, 4.47106157277725905176885569043e-2),
]);

/// `er = b − b̂₅`: the 5th-order error weights (`b̂₅` the embedded order-5 weights).
const ER: [f64; 12] = sparse(&[
    (1, 0.1312004499419488073250102996e-01),
    (6, -0.1225156446376204440720569753e+01),
    (7, -0.4957589496572501915214079952e+00),
    (8, 0.1664377182454986536961530415e+01),
    (9, -0.3503288487499736816886487290e+00),
    (10, 0.3341791187130174790297318841e+00),
    (11, 0.8192320648511571246570742613e-01),
    (12, -0.2235530786388629525884427845e-01),
]);

/// `b̂₃` ("bhh"): weights of the embedded order-3 solution, on stages 1, 9 and 12.
const BHH: [f64; 12] = sparse(&[
    (1, 0.244094488188976377952755905512e+00),
    (9, 0.733846688281611857341361741547e+00),
    (12, 0.220588235294117647058823529412e-01),
]);

/// The Runge–Kutta matrix `a_ij` of all 16 stages (row `i−1` is stage `i`; row 13 is `b`).
const A: [[f64; 16]; 16] = [
    [0.0; 16],
    sparse(&[(1, 5.26001519587677318785587544488e-2)]),
    sparse(&[
        (1, 1.97250569845378994544595329183e-2),
        (2, 5.91751709536136983633785987549e-2),
    ]),
    sparse(&[
        (1, 2.95875854768068491816892993775e-2),
        (3, 8.87627564304205475450678981324e-2),
    ]),
    sparse(&[
        (1, 2.41365134159266685502369798665e-1),
        (3, -8.84549479328286085344864962717e-1),
        (4, 9.24834003261792003115737966543e-1),
    ]),
    sparse(&[
        (1, 3.7037037037037037037037037037e-2),
        (4, 1.70828608729473871279604482173e-1),
        (5, 1.25467687566822425016691814123e-1),
    ]),
    sparse(&[
        (1, 3.7109375e-2),
        (4, 1.70252211019544039314978060272e-1),
        (5, 6.02165389804559606850219397283e-2),
        (6, -1.7578125e-2),
    ]),
    sparse(&[
        (1, 3.70920001185047927108779319836e-2),
        (4, 1.70383925712239993810214054705e-1),
        (5, 1.07262030446373284651809199168e-1),
        (6, -1.53194377486244017527936158236e-2),
        (7, 8.27378916381402288758473766002e-3),
    ]),
    sparse(&[
        (1, 6.24110958716075717114429577812e-1),
        (4, -3.36089262944694129406857109825e0),
        (5, -8.68219346841726006818189891453e-1),
        (6, 2.75920996994467083049415600797e1),
        (7, 2.01540675504778934086186788979e1),
        (8, -4.34898841810699588477366255144e1),
    ]),
    sparse(&[
        (1, 4.77662536438264365890433908527e-1),
        (4, -2.48811461997166764192642586468e0),
        (5, -5.90290826836842996371446475743e-1),
        (6, 2.12300514481811942347288949897e1),
        (7, 1.52792336328824235832596922938e1),
        (8, -3.32882109689848629194453265587e1),
        (9, -2.03312017085086261358222928593e-2),
    ]),
    sparse(&[
        (1, -9.3714243008598732571704021658e-1),
        (4, 5.18637242884406370830023853209e0),
        (5, 1.09143734899672957818500254654e0),
        (6, -8.14978701074692612513997267357e0),
        (7, -1.85200656599969598641566180701e1),
        (8, 2.27394870993505042818970056734e1),
        (9, 2.49360555267965238987089396762e0),
        (10, -3.0467644718982195003823669022e0),
    ]),
    sparse(&[
        (1, 2.27331014751653820792359768449e0),
        (4, -1.05344954667372501984066689879e1),
        (5, -2.00087205822486249909675718444e0),
        (6, -1.79589318631187989172765950534e1),
        (7, 2.79488845294199600508499808837e1),
        (8, -2.85899827713502369474065508674e0),
        (9, -8.87285693353062954433549289258e0),
        (10, 1.23605671757943030647266201528e1),
        (11, 6.43392746015763530355970484046e-1),
    ]),
    pad16(B),
    sparse(&[
        (1, 5.61675022830479523392909219681e-2),
        (7, 2.53500210216624811088794765333e-1),
        (8, -2.46239037470802489917441475441e-1),
        (9, -1.24191423263816360469010140626e-1),
        (10, 1.5329179827876569731206322685e-1),
        (11, 8.20105229563468988491666602057e-3),
        (12, 7.56789766054569976138603589584e-3),
        (13, -8.298e-3),
    ]),
    sparse(&[
        (1, 3.18346481635021405060768473261e-2),
        (6, 2.83009096723667755288322961402e-2),
        (7, 5.35419883074385676223797384372e-2),
        (8, -5.49237485713909884646569340306e-2),
        (11, -1.08347328697249322858509316994e-4),
        (12, 3.82571090835658412954920192323e-4),
        (13, -3.40465008687404560802977114492e-4),
        (14, 1.41312443674632500278074618366e-1),
    ]),
    sparse(&[
        (1, -4.28896301583791923408573538692e-1),
        (6, -4.69762141536116384314449447206e0),
        (7, 7.68342119606259904184240953878e0),
        (8, 4.06898981839711007970213554331e0),
        (9, 3.56727187455281109270669543021e-1),
        (13, -1.39902416515901462129418009734e-3),
        (14, 2.9475147891527723389556272149e0),
        (15, -9.15095847217987001081870187138e0),
    ]),
];

/// Dense-output coefficients `d_ij`, `i = 4 … 7` (rows 0 … 3) over the 16 stages:
/// `cont_i = h Σ_j d_ij k_j`.
const D: [[f64; 16]; 4] = [
    sparse(&[
        (1, -0.84289382761090128651353491142e+01),
        (6, 0.56671495351937776962531783590e+00),
        (7, -0.30689499459498916912797304727e+01),
        (8, 0.23846676565120698287728149680e+01),
        (9, 0.21170345824450282767155149946e+01),
        (10, -0.87139158377797299206789907490e+00),
        (11, 0.22404374302607882758541771650e+01),
        (12, 0.63157877876946881815570249290e+00),
        (13, -0.88990336451333310820698117400e-01),
        (14, 0.18148505520854727256656404962e+02),
        (15, -0.91946323924783554000451984436e+01),
        (16, -0.44360363875948939664310572000e+01),
    ]),
    sparse(&[
        (1, 0.10427508642579134603413151009e+02),
        (6, 0.24228349177525818288430175319e+03),
        (7, 0.16520045171727028198505394887e+03),
        (8, -0.37454675472269020279518312152e+03),
        (9, -0.22113666853125306036270938578e+02),
        (10, 0.77334326684722638389603898808e+01),
        (11, -0.30674084731089398182061213626e+02),
        (12, -0.93321305264302278729567221706e+01),
        (13, 0.15697238121770843886131091075e+02),
        (14, -0.31139403219565177677282850411e+02),
        (15, -0.93529243588444783865713862664e+01),
        (16, 0.35816841486394083752465898540e+02),
    ]),
    sparse(&[
        (1, 0.19985053242002433820987653617e+02),
        (6, -0.38703730874935176555105901742e+03),
        (7, -0.18917813819516756882830838328e+03),
        (8, 0.52780815920542364900561016686e+03),
        (9, -0.11573902539959630126141871134e+02),
        (10, 0.68812326946963000169666922661e+01),
        (11, -0.10006050966910838403183860980e+01),
        (12, 0.77771377980534432092869265740e+00),
        (13, -0.27782057523535084065932004339e+01),
        (14, -0.60196695231264120758267380846e+02),
        (15, 0.84320405506677161018159903784e+02),
        (16, 0.11992291136182789328035130030e+02),
    ]),
    sparse(&[
        (1, -0.25693933462703749003312586129e+02),
        (6, -0.15418974869023643374053993627e+03),
        (7, -0.23152937917604549567536039109e+03),
        (8, 0.35763911791061412378285349910e+03),
        (9, 0.93405324183624310003907691704e+02),
        (10, -0.37458323136451633156875139351e+02),
        (11, 0.10409964950896230045147246184e+03),
        (12, 0.29840293426660503123344363579e+02),
        (13, -0.43533456590011143754432175058e+02),
        (14, 0.96324553959188282948394950600e+02),
        (15, -0.39177261675615439165231486172e+02),
        (16, -0.14972683625798562581422125276e+03),
    ]),
];

// Step-size controller constants of dop853.f.
/// Lund stabilization `β` (Hairer's default 0: plain controller).
const BETA: f64 = 0.0;
/// Exponent `1/8 − 0.2 β`.
const EXPO1: f64 = 1.0 / 8.0 - BETA * 0.2;
/// `1/fac1` with `fac1 = 0.333`: the largest step decrease is `h/3`.
const FACC1: f64 = 1.0 / 0.333;
/// `1/fac2` with `fac2 = 6`: the largest step increase is `6h`.
const FACC2: f64 = 1.0 / 6.0;
/// Rounding unit used in the step-size underflow test.
const UROUND: f64 = f64::EPSILON;

// ---------------------------------------------------------------------------------
// Public types
// ---------------------------------------------------------------------------------

/// Right-hand side `y' = f(t, y)`.
pub trait OdeSystem<const N: usize> {
    /// Writes `f(t, y)` into `dydt`.
    fn rhs(&self, t: f64, y: &[f64; N], dydt: &mut [f64; N]);
}

impl<F, const N: usize> OdeSystem<N> for F
where
    F: Fn(f64, &[f64; N], &mut [f64; N]),
{
    #[inline(always)]
    fn rhs(&self, t: f64, y: &[f64; N], dydt: &mut [f64; N]) {
        self(t, y, dydt)
    }
}

/// Integration options. Start from [`OdeOptions::default`] and override fields.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OdeOptions {
    /// Relative tolerance, in `(0, 1)`; default `1e-10`. Values down to ~`1e-15`
    /// work (the step size may underflow below that).
    pub rtol: f64,
    /// Absolute tolerance, in `(0, ∞)`; default `1e-10`.
    pub atol: f64,
    /// Magnitude of the initial step: `0.0` (default) selects Hairer's automatic
    /// initial step, otherwise a finite value `> 0` (its sign is taken from the
    /// direction of integration).
    pub h_init: f64,
    /// Largest step magnitude, `> 0` (may be `∞`, the default; steps never exceed
    /// `|t_end − t0|` anyway).
    pub h_max: f64,
    /// Maximum number of attempted (accepted + rejected) steps, `≥ 1`; default `10⁷`.
    pub max_steps: u64,
    /// Safety factor of the step-size prediction, in `(0, 1)`; default `0.9`.
    pub safety: f64,
}

impl Default for OdeOptions {
    fn default() -> Self {
        Self {
            rtol: 1e-10,
            atol: 1e-10,
            h_init: 0.0,
            h_max: f64::INFINITY,
            max_steps: 10_000_000,
            safety: 0.9,
        }
    }
}

impl OdeOptions {
    /// Checks every field against its allowed range.
    pub fn validate(&self) -> Result<(), OdeError> {
        let bad = |name, value, allowed| {
            Err(OdeError::InvalidOption {
                name,
                value,
                allowed,
            })
        };
        if !(self.rtol > 0.0 && self.rtol < 1.0) {
            return bad("rtol", self.rtol, "(0, 1)");
        }
        if !(self.atol > 0.0 && self.atol.is_finite()) {
            return bad("atol", self.atol, "(0, inf)");
        }
        if !(self.h_init == 0.0 || (self.h_init > 0.0 && self.h_init.is_finite())) {
            return bad("h_init", self.h_init, "0 (automatic) or (0, inf)");
        }
        if self.h_max.is_nan() || self.h_max <= 0.0 {
            return bad("h_max", self.h_max, "(0, inf]");
        }
        if self.max_steps < 1 {
            return bad("max_steps", self.max_steps as f64, ">= 1");
        }
        if !(self.safety > 0.0 && self.safety < 1.0) {
            return bad("safety", self.safety, "(0, 1)");
        }
        Ok(())
    }
}

/// Work counters of an integration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OdeStats {
    /// Right-hand-side evaluations (including the initial-step guess and lazy
    /// dense output).
    pub rhs_evals: u64,
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps (all of them, including those before the first accepted step).
    pub rejected: u64,
}

impl AddAssign for OdeStats {
    fn add_assign(&mut self, rhs: Self) {
        self.rhs_evals += rhs.rhs_evals;
        self.accepted += rhs.accepted;
        self.rejected += rhs.rejected;
    }
}

/// Errors of the integrator.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum OdeError {
    /// An option is outside its allowed range.
    #[error("invalid option {name} = {value:?}: allowed {allowed}")]
    InvalidOption {
        /// Field name in [`OdeOptions`].
        name: &'static str,
        /// The offending value.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
    /// The span is not finite or empty (`t_end == t0`).
    #[error(
        "invalid integration span: t0 = {t0:?}, t_end = {t_end:?} (must be finite and distinct)"
    )]
    InvalidSpan {
        /// Start.
        t0: f64,
        /// End.
        t_end: f64,
    },
    /// Sample times for [`integrate_sampled`] are not finite or not monotone in the
    /// direction of integration, starting at `t0`.
    #[error("invalid sample time times[{index}] = {t:?}: must be finite and monotone from t0")]
    InvalidTimes {
        /// Index into the `times` slice.
        index: usize,
        /// The offending time.
        t: f64,
    },
    /// The initial state, or a stage of the step starting at `t`, is NaN or infinite.
    #[error("non-finite state or derivative in the step starting at t = {t:?}")]
    NonFiniteState {
        /// Start of the step (or `t0`).
        t: f64,
    },
    /// The step size fell below the rounding level of `t`.
    #[error("step size too small at t = {t:?}: h = {h:?}")]
    StepSizeTooSmall {
        /// Current time.
        t: f64,
        /// Step size at failure.
        h: f64,
    },
    /// More than `max_steps` steps would be needed.
    #[error("more than max_steps = {max_steps} steps needed (stopped at t = {t:?})")]
    TooManySteps {
        /// Time reached.
        t: f64,
        /// The limit.
        max_steps: u64,
    },
}

/// What an [`Observer`] wants after a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    /// Go on integrating.
    Continue,
    /// End the integration at the end of this step.
    Stop,
}

/// Stage derivatives of one step: `k[0..12]` are stages 1–12, `k[12] = f(t, y)` at
/// the step's end (stage 13, the next step's `k₁`).
type Stages<const N: usize> = [[f64; N]; 13];

/// One accepted step `[t_old, t]`, handed to the observer; it supports dense output.
pub struct Step<'a, const N: usize> {
    t_old: f64,
    t: f64,
    /// The signed step actually taken (`t − t_old` up to rounding).
    h: f64,
    y_old: &'a [f64; N],
    y: &'a [f64; N],
    k: &'a Stages<N>,
    sys: &'a dyn OdeSystem<N>,
    /// `cont₁ … cont₇` of dop853.f (`cont₀ = y_old`), computed on first use.
    dense: OnceCell<[[f64; N]; 7]>,
    /// RHS evaluations spent on the dense output (0 or 3), reported back to the stats.
    extra_evals: Cell<u64>,
}

impl<'a, const N: usize> Step<'a, N> {
    /// Start of the step.
    #[inline]
    pub fn t_old(&self) -> f64 {
        self.t_old
    }

    /// End of the step.
    #[inline]
    pub fn t(&self) -> f64 {
        self.t
    }

    /// State at [`Step::t_old`].
    #[inline]
    pub fn y_old(&self) -> &[f64; N] {
        self.y_old
    }

    /// State at [`Step::t`].
    #[inline]
    pub fn y(&self) -> &[f64; N] {
        self.y
    }

    /// Derivative `f(t_old, y_old)` (no extra cost).
    #[inline]
    pub fn dydt_old(&self) -> &[f64; N] {
        &self.k[0]
    }

    /// Derivative `f(t, y)` (no extra cost).
    #[inline]
    pub fn dydt(&self) -> &[f64; N] {
        &self.k[12]
    }

    /// Order-7 dense output at any `t` in `[t_old, t]` (either direction of
    /// integration). At the two end points it returns `y_old` and `y` exactly and
    /// costs nothing; elsewhere the first call in a step costs 3 RHS evaluations
    /// (counted in the stats), later calls are polynomial evaluations. Outside the
    /// step it extrapolates (with quickly degrading accuracy).
    pub fn interpolate(&self, t: f64) -> [f64; N] {
        if t == self.t {
            return *self.y;
        }
        if t == self.t_old {
            return *self.y_old;
        }
        let r = self.dense.get_or_init(|| self.dense_coefficients());
        let s = (t - self.t_old) / self.h;
        let s1 = 1.0 - s;
        let mut out = [0.0; N];
        for i in 0..N {
            out[i] = self.y_old[i]
                + s * (r[0][i]
                    + s1 * (r[1][i]
                        + s * (r[2][i]
                            + s1 * (r[3][i] + s * (r[4][i] + s1 * (r[5][i] + s * r[6][i]))))));
        }
        out
    }

    /// The 3 extra stages and the coefficients `cont₁ … cont₇` of dop853.f.
    fn dense_coefficients(&self) -> [[f64; N]; 7] {
        let (h, k, y0) = (self.h, self.k, self.y_old);
        let mut ext = [[0.0; N]; 3];
        let stage = |ext: &[[f64; N]; 3], j: usize, i: usize| {
            if j < 13 { k[j][i] } else { ext[j - 13][i] }
        };
        let mut ytmp = [0.0; N];
        for s in 13..16 {
            for i in 0..N {
                let mut acc = 0.0;
                for j in 0..s {
                    if A[s][j] != 0.0 {
                        acc += A[s][j] * stage(&ext, j, i);
                    }
                }
                ytmp[i] = y0[i] + h * acc;
            }
            self.sys.rhs(self.t_old + C[s] * h, &ytmp, &mut ext[s - 13]);
        }
        self.extra_evals.set(self.extra_evals.get() + 3);
        let mut r = [[0.0; N]; 7];
        for i in 0..N {
            let ydiff = self.y[i] - y0[i];
            let bspl = h * k[0][i] - ydiff;
            r[0][i] = ydiff;
            r[1][i] = bspl;
            r[2][i] = ydiff - h * k[12][i] - bspl;
            for (m, d) in D.iter().enumerate() {
                let mut acc = 0.0;
                for j in 0..16 {
                    if d[j] != 0.0 {
                        acc += d[j] * stage(&ext, j, i);
                    }
                }
                r[3 + m][i] = h * acc;
            }
        }
        r
    }
}

/// Called after every accepted step.
pub trait Observer<const N: usize> {
    /// Inspect the step (dense output available); return [`Control::Stop`] to end.
    fn on_step(&mut self, step: &Step<'_, N>) -> Control;
}

impl<F, const N: usize> Observer<N> for F
where
    F: FnMut(&Step<'_, N>) -> Control,
{
    #[inline(always)]
    fn on_step(&mut self, step: &Step<'_, N>) -> Control {
        self(step)
    }
}

/// Observer that does nothing (used by [`Dop853::integrate`]).
struct NoObserver;

impl<const N: usize> Observer<N> for NoObserver {
    #[inline(always)]
    fn on_step(&mut self, _step: &Step<'_, N>) -> Control {
        Control::Continue
    }
}

/// Result of an integration.
#[derive(Clone, Copy, Debug)]
pub struct Outcome<const N: usize> {
    /// Final time: `t_end` exactly, or the end of the step where the observer stopped.
    pub t: f64,
    /// State at `t`.
    pub y: [f64; N],
    /// Work counters.
    pub stats: OdeStats,
    /// `true` if the observer returned [`Control::Stop`] (possibly on the last step).
    pub stopped: bool,
    /// The step size the controller proposed after the last accepted step: a good
    /// `h_init` for a continuation of this integration.
    pub h_next: f64,
}

/// The DOP853 integrator with validated options.
#[derive(Clone, Copy, Debug)]
pub struct Dop853 {
    opts: OdeOptions,
}

impl Default for Dop853 {
    /// The integrator with [`OdeOptions::default`].
    fn default() -> Self {
        Self {
            opts: OdeOptions::default(),
        }
    }
}

// ---------------------------------------------------------------------------------
// The step
// ---------------------------------------------------------------------------------

#[inline(always)]
fn all_finite<const N: usize>(y: &[f64; N]) -> bool {
    y.iter().all(|v| v.is_finite())
}

/// Stage `I+1` (0-based `I` in `1..12`): `k_I = f(t + c h, y + h Σ_{j<I} a_Ij k_j)`.
/// `I` is a const so that the zero coefficients are skipped at compile time.
#[inline(always)]
fn stage<S: OdeSystem<N>, const N: usize, const I: usize>(
    sys: &S,
    t: f64,
    h: f64,
    y: &[f64; N],
    k: &mut Stages<N>,
    ytmp: &mut [f64; N],
) {
    let a = &A[I];
    for i in 0..N {
        let mut acc = a[0] * k[0][i];
        for j in 1..I {
            if a[j] != 0.0 {
                acc += a[j] * k[j][i];
            }
        }
        ytmp[i] = y[i] + h * acc;
    }
    sys.rhs(t + C[I] * h, ytmp, &mut k[I]);
}

/// Stages 2–12 of a step from `(t, y)` with `k[0] = f(t, y)` given (11 RHS calls).
#[inline(always)]
fn rk_stages<S: OdeSystem<N>, const N: usize>(
    sys: &S,
    t: f64,
    h: f64,
    y: &[f64; N],
    k: &mut Stages<N>,
) {
    let mut ytmp = [0.0; N];
    stage::<S, N, 1>(sys, t, h, y, k, &mut ytmp);
    stage::<S, N, 2>(sys, t, h, y, k, &mut ytmp);
    stage::<S, N, 3>(sys, t, h, y, k, &mut ytmp);
    stage::<S, N, 4>(sys, t, h, y, k, &mut ytmp);
    stage::<S, N, 5>(sys, t, h, y, k, &mut ytmp);
    stage::<S, N, 6>(sys, t, h, y, k, &mut ytmp);
    stage::<S, N, 7>(sys, t, h, y, k, &mut ytmp);
    stage::<S, N, 8>(sys, t, h, y, k, &mut ytmp);
    stage::<S, N, 9>(sys, t, h, y, k, &mut ytmp);
    stage::<S, N, 10>(sys, t, h, y, k, &mut ytmp);
    stage::<S, N, 11>(sys, t, h, y, k, &mut ytmp);
}

/// New state `y_new = y + h Σ b k` and the scaled error `err` of dop853.f, in one pass.
#[inline(always)]
fn combine_with_error<const N: usize>(
    h: f64,
    y: &[f64; N],
    k: &Stages<N>,
    y_new: &mut [f64; N],
    rtol: f64,
    atol: f64,
) -> f64 {
    let mut err5 = 0.0;
    let mut err3 = 0.0;
    for i in 0..N {
        let mut bk = B[0] * k[0][i];
        let mut e5 = ER[0] * k[0][i];
        for j in 1..12 {
            if B[j] != 0.0 {
                bk += B[j] * k[j][i];
            }
            if ER[j] != 0.0 {
                e5 += ER[j] * k[j][i];
            }
        }
        let yn = y[i] + h * bk;
        y_new[i] = yn;
        let e3 = bk - BHH[0] * k[0][i] - BHH[8] * k[8][i] - BHH[11] * k[11][i];
        let inv_sk = 1.0 / (atol + rtol * y[i].abs().max(yn.abs()));
        let (e5, e3) = (e5 * inv_sk, e3 * inv_sk);
        err5 += e5 * e5;
        err3 += e3 * e3;
    }
    let mut deno = err5 + 0.01 * err3;
    if deno <= 0.0 {
        deno = 1.0;
    }
    h.abs() * err5 * (1.0 / (N as f64 * deno)).sqrt()
}

/// dop853.f's step-size factors from the error `err` of a step: `(fac11, fac)`, with
/// `h_new = h / fac` after an accepted step (`1/6 ≤ h_new/h ≤ 1/0.333`) and
/// `h / min(1/0.333, fac11/safety)` after a rejected one. `err^(1/8)` by three square roots
/// (EXPO1 = 1/8 for BETA = 0), and the Lund stabilization only when BETA ≠ 0: `powf` was
/// 6 % of a Floquet evaluation.
#[inline(always)]
fn step_factors(err: f64, facold: f64, safety: f64) -> (f64, f64) {
    let fac11 = if BETA == 0.0 {
        err.sqrt().sqrt().sqrt()
    } else {
        err.powf(EXPO1)
    };
    let fac = if BETA == 0.0 {
        fac11
    } else {
        fac11 / facold.powf(BETA)
    };
    (fac11, FACC2.max(FACC1.min(fac / safety)))
}

/// Hairer's `HINIT` for order 8 (one RHS evaluation); `f0 = f(t, y)`.
fn initial_step<S: OdeSystem<N>, const N: usize>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    f0: &[f64; N],
    posneg: f64,
    h_max: f64,
    rtol: f64,
    atol: f64,
) -> f64 {
    let (h, dnf) = initial_guess(y, f0, posneg, h_max, rtol, atol);
    // Explicit Euler step, then an estimate of the second derivative.
    let mut y1 = [0.0; N];
    for i in 0..N {
        y1[i] = y[i] + h * f0[i];
    }
    let mut f1 = [0.0; N];
    sys.rhs(t + h, &y1, &mut f1);
    initial_refine(y, f0, &f1, h, dnf, posneg, h_max, rtol, atol)
}

/// First half of `HINIT`: the guess `h` from `‖y‖/‖f0‖` (and `‖f0‖²` scaled), before the
/// explicit Euler step `y + h f0` whose derivative [`initial_refine`] needs.
#[inline(always)]
fn initial_guess<const N: usize>(
    y: &[f64; N],
    f0: &[f64; N],
    posneg: f64,
    h_max: f64,
    rtol: f64,
    atol: f64,
) -> (f64, f64) {
    let (mut dnf, mut dny) = (0.0, 0.0);
    for i in 0..N {
        let sk = atol + rtol * y[i].abs();
        dnf += (f0[i] / sk) * (f0[i] / sk);
        dny += (y[i] / sk) * (y[i] / sk);
    }
    let h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    (h.min(h_max).copysign(posneg), dnf)
}

/// Second half of `HINIT`, from `f1 = f(t + h, y + h f0)`.
#[inline(always)]
fn initial_refine<const N: usize>(
    y: &[f64; N],
    f0: &[f64; N],
    f1: &[f64; N],
    h: f64,
    dnf: f64,
    posneg: f64,
    h_max: f64,
    rtol: f64,
    atol: f64,
) -> f64 {
    let mut der2 = 0.0;
    for i in 0..N {
        let sk = atol + rtol * y[i].abs();
        der2 += ((f1[i] - f0[i]) / sk) * ((f1[i] - f0[i]) / sk);
    }
    let der2 = der2.sqrt() / h;
    // h^8 · max(‖f0‖, ‖y''‖) = 0.01
    let der12 = der2.abs().max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 {
        1e-6_f64.max(h.abs() * 1e-3)
    } else {
        // x^(1/8) by three square roots (a step-size guess: the last bits do not matter)
        (0.01 / der12).sqrt().sqrt().sqrt()
    };
    (100.0 * h.abs()).min(h1).min(h_max).copysign(posneg)
}

impl Dop853 {
    /// An integrator with the given options (validated).
    pub fn new(opts: OdeOptions) -> Result<Self, OdeError> {
        opts.validate()?;
        Ok(Self { opts })
    }

    /// The options.
    pub fn options(&self) -> &OdeOptions {
        &self.opts
    }

    /// Integrates from `t0` to exactly `t_end` (forward or backward), landing on
    /// `t_end` exactly.
    pub fn integrate<S: OdeSystem<N>, const N: usize>(
        &self,
        sys: &S,
        t0: f64,
        y0: [f64; N],
        t_end: f64,
    ) -> Result<Outcome<N>, OdeError> {
        self.run(sys, t0, y0, t_end, &mut NoObserver)
    }

    /// Same as [`Dop853::integrate`], calling `obs` after every accepted step;
    /// [`Control::Stop`] ends the integration early at that step's end
    /// (`outcome.stopped = true`, `outcome.t` = that step's `t`).
    pub fn integrate_with<S, O, const N: usize>(
        &self,
        sys: &S,
        t0: f64,
        y0: [f64; N],
        t_end: f64,
        obs: &mut O,
    ) -> Result<Outcome<N>, OdeError>
    where
        S: OdeSystem<N>,
        O: Observer<N>,
    {
        self.run(sys, t0, y0, t_end, obs)
    }

    /// The driver: dop853.f's `DP86CO` without the stiffness test.
    #[inline]
    fn run<S, O, const N: usize>(
        &self,
        sys: &S,
        t0: f64,
        y0: [f64; N],
        t_end: f64,
        obs: &mut O,
    ) -> Result<Outcome<N>, OdeError>
    where
        S: OdeSystem<N>,
        O: Observer<N>,
    {
        if !(t0.is_finite() && t_end.is_finite()) || t_end == t0 {
            return Err(OdeError::InvalidSpan { t0, t_end });
        }
        if !all_finite(&y0) {
            return Err(OdeError::NonFiniteState { t: t0 });
        }
        let o = &self.opts;
        let (rtol, atol, safety) = (o.rtol, o.atol, o.safety);
        let posneg = if t_end > t0 { 1.0 } else { -1.0 };
        let h_max = o.h_max.min((t_end - t0).abs());

        let mut stats = OdeStats::default();
        let mut k: Stages<N> = [[0.0; N]; 13];
        let mut t = t0;
        let mut y = y0;
        let mut y_new = [0.0; N];
        sys.rhs(t, &y, &mut k[0]);
        stats.rhs_evals += 1;
        if !all_finite(&k[0]) {
            return Err(OdeError::NonFiniteState { t });
        }
        let mut h = if o.h_init == 0.0 {
            stats.rhs_evals += 1;
            initial_step(sys, t, &y, &k[0], posneg, h_max, rtol, atol)
        } else {
            o.h_init.min(h_max).copysign(posneg)
        };
        let mut facold: f64 = 1e-4;
        let mut reject = false;

        loop {
            if stats.accepted + stats.rejected >= o.max_steps {
                return Err(OdeError::TooManySteps {
                    t,
                    max_steps: o.max_steps,
                });
            }
            if 0.1 * h.abs() <= t.abs() * UROUND {
                return Err(OdeError::StepSizeTooSmall { t, h });
            }
            let mut last = false;
            if (t + 1.01 * h - t_end) * posneg > 0.0 {
                h = t_end - t;
                last = true;
            }

            rk_stages(sys, t, h, &y, &mut k);
            stats.rhs_evals += 11;
            let mut err = combine_with_error(h, &y, &k, &mut y_new, rtol, atol);
            if !err.is_finite() {
                // NaN/inf in a stage, or an overflowing error norm of a finite step.
                if !(all_finite(&y_new) && k[1..12].iter().all(all_finite)) {
                    return Err(OdeError::NonFiniteState { t });
                }
                err = f64::MAX;
            }

            let (fac11, fac) = step_factors(err, facold, safety);
            let mut h_new = h / fac;

            if err <= 1.0 {
                facold = err.max(1e-4);
                stats.accepted += 1;
                let t_new = if last { t_end } else { t + h };
                sys.rhs(t_new, &y_new, &mut k[12]);
                stats.rhs_evals += 1;
                let control = {
                    let step = Step {
                        t_old: t,
                        t: t_new,
                        h,
                        y_old: &y,
                        y: &y_new,
                        k: &k,
                        sys,
                        dense: OnceCell::new(),
                        extra_evals: Cell::new(0),
                    };
                    let control = obs.on_step(&step);
                    stats.rhs_evals += step.extra_evals.get();
                    control
                };
                y = y_new;
                t = t_new;
                k[0] = k[12];
                if control == Control::Stop || last {
                    return Ok(Outcome {
                        t,
                        y,
                        stats,
                        stopped: control == Control::Stop,
                        h_next: h_new.abs().min(o.h_max),
                    });
                }
                if h_new.abs() > h_max {
                    h_new = posneg * h_max;
                }
                if reject {
                    h_new = posneg * h_new.abs().min(h.abs());
                }
                reject = false;
            } else {
                h_new = h / FACC1.min(fac11 / safety);
                reject = true;
                stats.rejected += 1;
            }
            h = h_new;
        }
    }
}

// ---------------------------------------------------------------------------------
// Helpers built on the observer
// ---------------------------------------------------------------------------------

/// Samples the solution at the given `times` by dense output (for time series).
///
/// `times` must be finite and monotone (non-strictly) in the direction of
/// integration, starting at or after `t0`; the integration runs from `t0` to the
/// last time, which is hit exactly. Entries equal to `t0` return `y0`. An empty
/// `times` returns an empty vector without integrating.
pub fn integrate_sampled<S: OdeSystem<N>, const N: usize>(
    solver: &Dop853,
    sys: &S,
    t0: f64,
    y0: [f64; N],
    times: &[f64],
) -> Result<(Vec<[f64; N]>, OdeStats), OdeError> {
    let mut out = Vec::with_capacity(times.len());
    let Some(&t_end) = times.last() else {
        return Ok((out, OdeStats::default()));
    };
    if !t0.is_finite() {
        return Err(OdeError::InvalidSpan { t0, t_end });
    }
    let dir = if t_end >= t0 { 1.0 } else { -1.0 };
    let mut prev = t0;
    for (index, &t) in times.iter().enumerate() {
        if !t.is_finite() || (t - prev) * dir < 0.0 {
            return Err(OdeError::InvalidTimes { index, t });
        }
        prev = t;
    }
    if !all_finite(&y0) {
        return Err(OdeError::NonFiniteState { t: t0 });
    }
    let mut idx = times.iter().take_while(|&&t| t == t0).count();
    out.extend(std::iter::repeat_n(y0, idx));
    if idx == times.len() {
        return Ok((out, OdeStats::default()));
    }
    let mut obs = |step: &Step<'_, N>| {
        while idx < times.len() && (times[idx] - step.t()) * dir <= 0.0 {
            out.push(step.interpolate(times[idx]));
            idx += 1;
        }
        Control::Continue
    };
    let outcome = solver.integrate_with(sys, t0, y0, t_end, &mut obs)?;
    debug_assert_eq!(out.len(), times.len());
    Ok((out, outcome.stats))
}

/// Which sign changes of an event function count, in the order of integration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// `g` goes from negative to non-negative.
    Rising,
    /// `g` goes from positive to non-positive.
    Falling,
    /// Either.
    Both,
}

/// A located root of a scalar event function `g(t, y)`.
#[derive(Clone, Copy, Debug)]
pub struct Event<const N: usize> {
    /// Time of the root.
    pub t: f64,
    /// Dense-output state at `t`.
    pub y: [f64; N],
}

/// Event locator for a scalar function `g(t, y)`, driven from an observer.
///
/// It keeps `g` at the previous step's end. In each step `[t_old, t]` it reports
///
/// * one crossing if `g(t_old)` and `g(t)` have opposite signs (a crossing is
///   `g_old < 0 ≤ g_new` (rising) or `g_old > 0 ≥ g_new` (falling), in the order of
///   integration, so a root exactly at a step end is reported once);
/// * two crossings if `g` has the same strict sign at both ends but the opposite
///   sign at the step midpoint. The midpoint is first probed on the cubic Hermite
///   interpolant of `y_old, y, f_old, f` (no RHS evaluations), and only if that
///   suggests a sign change is it confirmed on the order-7 dense output. Pairs that
///   this midpoint probe misses, and odd numbers > 1 of roots in one step, are
///   reported as at most one crossing: it is a heuristic, cheap because steps are
///   short compared with the scale of `g` in most uses.
///
/// Roots are refined on the dense output by Brent's method until the bracket is
/// below `4 ε |t| + t_tol` (the default `t_tol` is 0). Each step in which a root is
/// refined costs the 3 dense-output RHS evaluations; steps without sign change cost
/// one or two evaluations of `g` only.
pub struct EventLocator<G, const N: usize> {
    g: G,
    direction: Direction,
    t_tol: f64,
    /// `(t, g(t, y))` at the end of the previous step checked.
    last: Option<(f64, f64)>,
}

impl<G: Fn(f64, &[f64; N]) -> f64, const N: usize> EventLocator<G, N> {
    /// A locator for the roots of `g` crossing in `direction`.
    pub fn new(g: G, direction: Direction) -> Self {
        Self {
            g,
            direction,
            t_tol: 0.0,
            last: None,
        }
    }

    /// Sets the absolute time tolerance added to `4 ε |t|` (negative or NaN means 0).
    pub fn with_tolerance(mut self, t_tol: f64) -> Self {
        self.t_tol = if t_tol > 0.0 { t_tol } else { 0.0 };
        self
    }

    #[inline]
    fn wanted(&self, rising: bool) -> bool {
        match self.direction {
            Direction::Both => true,
            Direction::Rising => rising,
            Direction::Falling => !rising,
        }
    }

    /// Call from an observer with each step; returns the events found in that step,
    /// in time order (allocates only when an event is found).
    pub fn check(&mut self, step: &Step<'_, N>) -> Vec<Event<N>> {
        let (t0, t1) = (step.t_old(), step.t());
        let g0 = match self.last {
            Some((t, g)) if t == t0 => g,
            _ => (self.g)(t0, step.y_old()),
        };
        let g1 = (self.g)(t1, step.y());
        self.last = Some((t1, g1));

        let mut events = Vec::new();
        let rising = g0 < 0.0 && g1 >= 0.0;
        let falling = g0 > 0.0 && g1 <= 0.0;
        if rising || falling {
            if self.wanted(rising) {
                events.push(self.locate(step, t0, g0, t1, g1));
            }
        } else if g0 * g1 > 0.0 {
            // Possible pair of crossings: probe the midpoint, cheaply first.
            let tm = 0.5 * (t0 + t1);
            let h = t1 - t0;
            let (ya, yb, fa, fb) = (step.y_old(), step.y(), step.dydt_old(), step.dydt());
            let mut yh = [0.0; N];
            for i in 0..N {
                yh[i] = 0.5 * (ya[i] + yb[i]) + 0.125 * h * (fa[i] - fb[i]);
            }
            if (self.g)(tm, &yh) * g0 < 0.0 {
                let gm = (self.g)(tm, &step.interpolate(tm));
                if gm * g0 < 0.0 {
                    let first_rising = g0 < 0.0;
                    if self.wanted(first_rising) {
                        events.push(self.locate(step, t0, g0, tm, gm));
                    }
                    if self.wanted(!first_rising) {
                        events.push(self.locate(step, tm, gm, t1, g1));
                    }
                }
            }
        }
        events
    }

    /// Brent's root finder (zeroin) on `g(s, interpolate(s))` over the bracket
    /// `[a, b]` with `g(a) = fa`, `g(b) = fb` of opposite signs (or `fb = 0`).
    fn locate(&self, step: &Step<'_, N>, a: f64, fa: f64, b: f64, fb: f64) -> Event<N> {
        let g = |s: f64| (self.g)(s, &step.interpolate(s));
        let t = crate::roots::brent(
            |s| Ok::<f64, std::convert::Infallible>(g(s)),
            a,
            fa,
            b,
            fb,
            self.t_tol,
        )
        .map_or_else(|e| match e {}, |r| r.x);
        Event {
            t,
            y: step.interpolate(t),
        }
    }
}

// ---------------------------------------------------------------------------------
// Test-only entry points
// ---------------------------------------------------------------------------------

/// One step of size `h` from `(t, y)` with `k[0] = f(t, y)` given; fills all 13
/// stage derivatives and returns `y_new` (no error control).
#[cfg(test)]
fn single_step<S: OdeSystem<N>, const N: usize>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    h: f64,
    k: &mut Stages<N>,
) -> [f64; N] {
    rk_stages(sys, t, h, y, k);
    let mut y_new = [0.0; N];
    let _ = combine_with_error(h, y, k, &mut y_new, 1.0, 1.0);
    sys.rhs(t + h, &y_new, &mut k[12]);
    y_new
}

/// `n` fixed steps from `t0` to `t_end` (for the convergence-order test).
#[cfg(test)]
fn integrate_fixed<S: OdeSystem<N>, const N: usize>(
    sys: &S,
    t0: f64,
    y0: [f64; N],
    t_end: f64,
    n: usize,
) -> [f64; N] {
    let h = (t_end - t0) / n as f64;
    let mut k: Stages<N> = [[0.0; N]; 13];
    let mut y = y0;
    sys.rhs(t0, &y, &mut k[0]);
    for m in 0..n {
        let t = t0 + m as f64 * h;
        y = single_step(sys, t, &y, h, &mut k);
        k[0] = k[12];
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    // ---- order conditions -------------------------------------------------------

    /// Rooted trees up to order `max` (Butcher), as lists of children indices into
    /// the returned vector (sorted by order), with their order and density γ.
    struct Tree {
        order: usize,
        gamma: f64,
        children: Vec<usize>,
    }

    fn trees(max: usize) -> Vec<Tree> {
        let mut all = vec![Tree {
            order: 1,
            gamma: 1.0,
            children: vec![],
        }];
        for n in 2..=max {
            let existing = all.len();
            let mut found = Vec::new();
            // Multisets of subtrees with total order n − 1, children indices
            // non-increasing so that each tree appears once.
            fn gen_multisets(
                all: &[Tree],
                remaining: usize,
                max_idx: usize,
                cur: &mut Vec<usize>,
                out: &mut Vec<Vec<usize>>,
            ) {
                if remaining == 0 {
                    out.push(cur.clone());
                    return;
                }
                for idx in (0..=max_idx).rev() {
                    if all[idx].order <= remaining {
                        cur.push(idx);
                        gen_multisets(all, remaining - all[idx].order, idx, cur, out);
                        cur.pop();
                    }
                }
            }
            gen_multisets(&all, n - 1, existing - 1, &mut Vec::new(), &mut found);
            for children in found {
                let gamma = n as f64 * children.iter().map(|&c| all[c].gamma).product::<f64>();
                all.push(Tree {
                    order: n,
                    gamma,
                    children,
                });
            }
        }
        all
    }

    /// Accurate dot product (Neumaier summation) so that the residuals measure the
    /// coefficients, not the test's own rounding.
    fn dot(a: &[f64], b: &[f64]) -> f64 {
        let (mut s, mut comp) = (0.0_f64, 0.0_f64);
        for (x, y) in a.iter().zip(b) {
            let v = x * y;
            let err = x.mul_add(*y, -v);
            let t = s + v;
            comp += if s.abs() >= v.abs() {
                (s - t) + v
            } else {
                (v - t) + s
            } + err;
            s = t;
        }
        s + comp
    }

    /// Elementary weights Φ_i(t) of all trees for the first `s` stages (Hairer I,
    /// §II.2, Def. 2.9): Φ(leaf) = 1, Φ_i([t₁…t_m]) = Π_k Σ_j a_ij Φ_j(t_k).
    fn elementary_weights(all: &[Tree], s: usize) -> Vec<Vec<f64>> {
        let mut phi: Vec<Vec<f64>> = Vec::with_capacity(all.len());
        for tree in all {
            let mut v = vec![1.0; s];
            for &c in &tree.children {
                for i in 0..s {
                    v[i] *= dot(&A[i][..s], &phi[c]);
                }
            }
            phi.push(v);
        }
        phi
    }

    /// Largest residual `|Σ b_i Φ_i(t) − 1/γ(t)|` over the trees up to `order`
    /// (order conditions, Hairer I, Theorem II.2.13; Table II.2.2 lists the trees).
    fn max_order_residual(b: &[f64], order: usize) -> f64 {
        let all = trees(order);
        let phi = elementary_weights(&all, b.len());
        all.iter()
            .zip(&phi)
            .map(|(t, p)| (dot(b, p) - 1.0 / t.gamma).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn order_conditions_tree_count() {
        // Number of rooted trees of orders 1..8: 1, 1, 2, 4, 9, 20, 48, 115 (A000081).
        let all = trees(8);
        let counts: Vec<usize> = (1..=8)
            .map(|n| all.iter().filter(|t| t.order == n).count())
            .collect();
        assert_eq!(counts, [1, 1, 2, 4, 9, 20, 48, 115]);
    }

    #[test]
    fn order_conditions_row_sums() {
        // c_i = Σ_j a_ij (Hairer I, Eq. (II.1.9)) for all 16 stages, including the
        // FSAL stage (row b, c = 1) and the three dense-output stages.
        for i in 0..16 {
            let sum = dot(&A[i], &[1.0; 16]);
            let scale: f64 = A[i].iter().map(|a| a.abs()).sum();
            let res = (sum - C[i]).abs();
            assert!(
                res <= 1e-15_f64.max(2.0 * f64::EPSILON * scale),
                "row {}: Σa = {sum:e}, c = {:e}, residual {res:e}",
                i + 1,
                C[i]
            );
        }
    }

    #[test]
    fn order_conditions_quadrature_order8() {
        // Σ b_i c_i^(q−1) = 1/q, q = 1..8 (bushy trees; Hairer I, Eq. (II.2.21)).
        for q in 1..=8_i32 {
            let cq: Vec<f64> = C[..12].iter().map(|c| c.powi(q - 1)).collect();
            let res = (dot(&B, &cq) - 1.0 / f64::from(q)).abs();
            assert!(res <= 1e-15, "q = {q}: residual {res:e}");
        }
    }

    #[test]
    fn order_conditions_all_trees_order8() {
        // All 200 order conditions Σ b_i Φ_i(t) = 1/γ(t), |t| ≤ 8, including
        // Σ b_i a_ij c_j = 1/6, Σ b_i c_i a_ij c_j = 1/8, Σ b_i a_ij a_jk c_k = 1/24.
        let res = max_order_residual(&B, 8);
        assert!(res <= 1e-14, "max residual {res:e}");
        // And the method is not of order 9 (some order-9 condition fails clearly).
        assert!(max_order_residual(&B, 9) > 1e-6);
    }

    #[test]
    fn order_conditions_embedded_order5_and_order3() {
        // b̂₅ = b − er satisfies all 17 conditions of order ≤ 5 ...
        let b5: Vec<f64> = B.iter().zip(&ER).map(|(b, e)| b - e).collect();
        let res5 = max_order_residual(&b5, 5);
        assert!(res5 <= 1e-14, "order-5 residual {res5:e}");
        assert!(max_order_residual(&b5, 6) > 1e-6);
        // ... and b̂₃ ("bhh") the 4 conditions of order ≤ 3.
        let res3 = max_order_residual(&BHH, 3);
        assert!(res3 <= 1e-14, "order-3 residual {res3:e}");
        assert!(max_order_residual(&BHH, 4) > 1e-6);
    }

    // ---- convergence ------------------------------------------------------------

    fn harmonic(_t: f64, y: &[f64; 2], d: &mut [f64; 2]) {
        d[0] = y[1];
        d[1] = -y[0];
    }

    /// `y = (cos t, −sin t)`.
    fn harmonic_exact(t: f64) -> [f64; 2] {
        [t.cos(), -t.sin()]
    }

    fn cos_growth(t: f64, y: &[f64; 1], d: &mut [f64; 1]) {
        d[0] = t.cos() * y[0];
    }

    fn max_abs_diff<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    fn observed_orders(errors: &[f64]) -> Vec<f64> {
        errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
    }

    #[test]
    fn analytic_convergence_order() {
        // Fixed steps h, h/2, h/4: observed order log2(e(h)/e(h/2)) ≥ 7.5.
        // Harmonic oscillator on [0, 10], exact (cos t, −sin t).
        let e: Vec<f64> = [10, 20, 40]
            .iter()
            .map(|&n| {
                let y = integrate_fixed(&harmonic, 0.0, [1.0, 0.0], 10.0, n);
                max_abs_diff(&y, &harmonic_exact(10.0))
            })
            .collect();
        let p = observed_orders(&e);
        assert!(p.iter().all(|&p| p >= 7.5), "errors {e:?}, orders {p:?}");
        // Non-autonomous y' = cos(t) y on [0, 10], exact exp(sin t): this checks the
        // nodes c_i too (with c12 = 0 the order collapses).
        let e: Vec<f64> = [10, 20, 40]
            .iter()
            .map(|&n| {
                let y = integrate_fixed(&cos_growth, 0.0, [1.0], 10.0, n);
                (y[0] - 10.0_f64.sin().exp()).abs()
            })
            .collect();
        let p = observed_orders(&e);
        assert!(p.iter().all(|&p| p >= 7.5), "errors {e:?}, orders {p:?}");
    }

    #[test]
    fn analytic_dense_output_order() {
        // One step from the exact value at t = 0.3: the interpolation error at
        // θ = 0.37 is O(h^8) (order-7 dense output).
        let t0: f64 = 0.3;
        let e: Vec<f64> = [0.4, 0.2, 0.1]
            .iter()
            .map(|&h| {
                let y0 = [t0.sin().exp()];
                let mut k: Stages<1> = [[0.0; 1]; 13];
                cos_growth(t0, &y0, &mut k[0]);
                let y1 = single_step(&cos_growth, t0, &y0, h, &mut k);
                let step = Step {
                    t_old: t0,
                    t: t0 + h,
                    h,
                    y_old: &y0,
                    y: &y1,
                    k: &k,
                    sys: &cos_growth,
                    dense: OnceCell::new(),
                    extra_evals: Cell::new(0),
                };
                let ts = t0 + 0.37 * h;
                (step.interpolate(ts)[0] - ts.sin().exp()).abs()
            })
            .collect();
        let p = observed_orders(&e);
        assert!(p.iter().all(|&p| p >= 7.5), "errors {e:?}, orders {p:?}");
    }

    // ---- adaptive integration against closed forms -----------------------------

    fn solver(rtol: f64, atol: f64) -> Dop853 {
        Dop853::new(OdeOptions {
            rtol,
            atol,
            ..OdeOptions::default()
        })
        .unwrap()
    }

    #[test]
    fn regress_non_autonomous() {
        // y' = cos(t) y, y(0) = 1, y = exp(sin t), to t = 20 at rtol = atol = 1e-12:
        // |error| ≤ 100 · rtol · max|y| (max|y| = e).
        let tol = 1e-12;
        let out = solver(tol, tol)
            .integrate(&cos_growth, 0.0, [1.0], 20.0)
            .unwrap();
        assert_eq!(out.t, 20.0);
        let err = (out.y[0] - 20.0_f64.sin().exp()).abs();
        assert!(err <= 100.0 * tol * 1.0_f64.exp(), "error {err:e}");
        // y' = t, y = t²/2: the method is exact for polynomials (up to rounding).
        let f = |t: f64, _y: &[f64; 1], d: &mut [f64; 1]| d[0] = t;
        let out = solver(tol, tol).integrate(&f, 0.0, [0.0], 10.0).unwrap();
        assert!((out.y[0] - 50.0).abs() <= 1e-13 * 50.0, "y = {}", out.y[0]);
    }

    #[test]
    fn analytic_harmonic_tolerance() {
        // Harmonic oscillator over 10 periods: global error ≤ C · tol with C = 50.
        let t_end = 20.0 * PI;
        for tol in [1e-6, 1e-9, 1e-12] {
            let out = solver(tol, tol)
                .integrate(&harmonic, 0.0, [1.0, 0.0], t_end)
                .unwrap();
            let err = max_abs_diff(&out.y, &harmonic_exact(t_end));
            assert!(err <= 50.0 * tol, "tol {tol:e}: error {err:e}");
        }
    }

    #[test]
    fn analytic_backward_integration() {
        // t_end < t0: harmonic from 0 to −10 and y' = cos(t) y from 20 to 0.
        let tol = 1e-12;
        let out = solver(tol, tol)
            .integrate(&harmonic, 0.0, [1.0, 0.0], -10.0)
            .unwrap();
        assert_eq!(out.t, -10.0);
        assert!(max_abs_diff(&out.y, &harmonic_exact(-10.0)) <= 100.0 * tol);
        let y20 = [20.0_f64.sin().exp()];
        let out = solver(tol, tol)
            .integrate(&cos_growth, 20.0, y20, 0.0)
            .unwrap();
        assert_eq!(out.t, 0.0);
        assert!((out.y[0] - 1.0).abs() <= 100.0 * tol * 1.0_f64.exp());
    }

    #[test]
    fn analytic_dense_output_midpoints() {
        // At every step midpoint the dense output matches (cos t, −sin t) to 100·rtol,
        // forward and backward; the end points return y_old and y exactly.
        let tol = 1e-10;
        for t_end in [30.0, -30.0] {
            let mut worst: f64 = 0.0;
            let mut steps = 0u64;
            let mut obs = |s: &Step<'_, 2>| {
                let tm = 0.5 * (s.t_old() + s.t());
                worst = worst.max(max_abs_diff(&s.interpolate(tm), &harmonic_exact(tm)));
                assert_eq!(s.interpolate(s.t_old()), *s.y_old());
                assert_eq!(s.interpolate(s.t()), *s.y());
                steps += 1;
                Control::Continue
            };
            let out = solver(tol, tol)
                .integrate_with(&harmonic, 0.0, [1.0, 0.0], t_end, &mut obs)
                .unwrap();
            assert!(worst <= 100.0 * tol, "worst midpoint error {worst:e}");
            let st = out.stats;
            assert_eq!(steps, st.accepted);
            // Dense output used in every step: +3 evaluations each.
            assert_eq!(
                st.rhs_evals,
                2 + 12 * st.accepted + 11 * st.rejected + 3 * steps
            );
        }
    }

    #[test]
    fn analytic_dense_output_near_end_points() {
        // Just inside the step, the polynomial agrees with the end values to rounding.
        let mut obs = |s: &Step<'_, 2>| {
            let d = s.t() - s.t_old();
            let a = s.interpolate(s.t_old() + 1e-9 * d);
            let b = s.interpolate(s.t() - 1e-9 * d);
            for i in 0..2 {
                assert!((a[i] - s.y_old()[i]).abs() <= 1e-14 + 2e-9 * d.abs());
                assert!((b[i] - s.y()[i]).abs() <= 1e-14 + 2e-9 * d.abs());
            }
            Control::Continue
        };
        solver(1e-8, 1e-8)
            .integrate_with(&harmonic, 0.0, [1.0, 0.0], 10.0, &mut obs)
            .unwrap();
    }

    #[test]
    fn analytic_integrate_sampled() {
        let tol = 1e-11;
        let times: Vec<f64> = (0..=100).map(|i| 0.1 * i as f64).collect();
        let (ys, stats) =
            integrate_sampled(&solver(tol, tol), &harmonic, 0.0, [1.0, 0.0], &times).unwrap();
        assert_eq!(ys.len(), times.len());
        assert_eq!(ys[0], [1.0, 0.0]);
        for (t, y) in times.iter().zip(&ys) {
            assert!(
                max_abs_diff(y, &harmonic_exact(*t)) <= 100.0 * tol,
                "t = {t}"
            );
        }
        assert!(stats.accepted > 0);
        // The last sample is the end point of the integration, hit exactly.
        let plain = solver(tol, tol)
            .integrate(&harmonic, 0.0, [1.0, 0.0], 10.0)
            .unwrap();
        assert_eq!(*ys.last().unwrap(), plain.y);
        // Backward samples.
        let back: Vec<f64> = times.iter().map(|t| -t).collect();
        let (ys, _) =
            integrate_sampled(&solver(tol, tol), &harmonic, 0.0, [1.0, 0.0], &back).unwrap();
        for (t, y) in back.iter().zip(&ys) {
            assert!(
                max_abs_diff(y, &harmonic_exact(*t)) <= 100.0 * tol,
                "t = {t}"
            );
        }
        // Bad sample times.
        let err = integrate_sampled(
            &solver(tol, tol),
            &harmonic,
            0.0,
            [1.0, 0.0],
            &[1.0, 0.5, 2.0],
        )
        .unwrap_err();
        assert_eq!(err, OdeError::InvalidTimes { index: 1, t: 0.5 });
        let (ys, st) =
            integrate_sampled(&solver(tol, tol), &harmonic, 0.0, [1.0, 0.0], &[]).unwrap();
        assert!(ys.is_empty() && st == OdeStats::default());
    }

    // ---- events -----------------------------------------------------------------

    fn events_on_harmonic(direction: Direction, t_end: f64) -> Vec<f64> {
        let mut loc = EventLocator::new(|_t: f64, y: &[f64; 2]| y[0], direction);
        let mut found = Vec::new();
        let mut obs = |s: &Step<'_, 2>| {
            found.extend(loc.check(s).iter().map(|e| e.t));
            Control::Continue
        };
        solver(1e-12, 1e-12)
            .integrate_with(&harmonic, 0.0, [1.0, 0.0], t_end, &mut obs)
            .unwrap();
        found
    }

    #[test]
    fn analytic_events_harmonic() {
        // y0 = cos t vanishes at π/2 + kπ: falling at k even, rising at k odd.
        let root = |k: usize| PI / 2.0 + k as f64 * PI;
        let check = |found: Vec<f64>, ks: &[usize]| {
            assert_eq!(found.len(), ks.len(), "found {found:?}");
            for (t, &k) in found.iter().zip(ks) {
                assert!(
                    (t - root(k)).abs() <= 1e-10,
                    "t = {t}, expected {}",
                    root(k)
                );
            }
        };
        check(events_on_harmonic(Direction::Both, 10.0), &[0, 1, 2]);
        check(events_on_harmonic(Direction::Falling, 10.0), &[0, 2]);
        check(events_on_harmonic(Direction::Rising, 10.0), &[1]);
        // Backward from 0 to −10: roots −π/2 (g goes 1 → 0 → −1: falling), −3π/2, −5π/2.
        let back = events_on_harmonic(Direction::Both, -10.0);
        assert_eq!(back.len(), 3);
        for (i, t) in back.iter().enumerate() {
            assert!((t + root(i)).abs() <= 1e-10);
        }
        let back_falling = events_on_harmonic(Direction::Falling, -10.0);
        assert_eq!(back_falling.len(), 2);
        assert!((back_falling[1] + root(2)).abs() <= 1e-10);
    }

    #[test]
    fn analytic_event_stop() {
        // Stop at the first rising root of cos t (3π/2): the outcome ends at the end
        // of the step containing it; the event state is (0, 1).
        let mut loc = EventLocator::new(|_t: f64, y: &[f64; 2]| y[0], Direction::Rising);
        let mut event = None;
        let mut obs = |s: &Step<'_, 2>| match loc.check(s).first() {
            Some(e) => {
                event = Some(*e);
                Control::Stop
            }
            None => Control::Continue,
        };
        let out = solver(1e-12, 1e-12)
            .integrate_with(&harmonic, 0.0, [1.0, 0.0], 100.0, &mut obs)
            .unwrap();
        let e = event.unwrap();
        assert!(out.stopped);
        assert!((e.t - 1.5 * PI).abs() <= 1e-10);
        assert!(out.t >= e.t && out.t < 100.0);
        assert!(e.y[0].abs() <= 1e-10 && (e.y[1] - 1.0).abs() <= 1e-10);
        assert!(max_abs_diff(&out.y, &harmonic_exact(out.t)) <= 1e-10);
    }

    #[test]
    fn analytic_event_double_crossing_in_one_step() {
        // y' = 1 in a single step 0 → 10 (h_init = 10; the method is exact), and
        // g = (y − 5)² − 0.01 > 0 at both ends with roots 4.9 (falling), 5.1 (rising)
        // inside the step: found through the midpoint probe.
        let f = |_t: f64, _y: &[f64; 1], d: &mut [f64; 1]| d[0] = 1.0;
        let opts = OdeOptions {
            h_init: 10.0,
            ..OdeOptions::default()
        };
        for (direction, expected) in [
            (Direction::Both, vec![4.9, 5.1]),
            (Direction::Falling, vec![4.9]),
            (Direction::Rising, vec![5.1]),
        ] {
            let mut loc = EventLocator::new(
                |_t: f64, y: &[f64; 1]| (y[0] - 5.0).powi(2) - 0.01,
                direction,
            )
            .with_tolerance(1e-13);
            let mut found = Vec::new();
            let mut obs = |s: &Step<'_, 1>| {
                found.extend(loc.check(s).iter().map(|e| e.t));
                Control::Continue
            };
            let out = Dop853::new(opts)
                .unwrap()
                .integrate_with(&f, 0.0, [0.0], 10.0, &mut obs)
                .unwrap();
            assert_eq!(out.stats.accepted, 1);
            assert_eq!(found.len(), expected.len(), "{direction:?}: {found:?}");
            for (t, e) in found.iter().zip(&expected) {
                assert!((t - e).abs() <= 1e-12, "{direction:?}: {t} vs {e}");
            }
        }
    }

    #[test]
    fn analytic_event_brent_tolerance() {
        // Root 1/3 of a cubic with a small slope there, bracketed by [0, 1]: located
        // to 4 ε |t| with t_tol = 0.
        let third = 1.0 / 3.0;
        let f = |s: f64| (s - third).powi(3) + 1e-3 * (s - third);
        let brent = |f: &dyn Fn(f64) -> f64, a: f64, fa, b: f64, fb, tol| {
            crate::roots::brent(|s| Ok::<f64, ()>(f(s)), a, fa, b, fb, tol)
                .unwrap()
                .x
        };
        let t = brent(&f, 0.0, f(0.0), 1.0, f(1.0), 0.0);
        assert!((t - third).abs() <= 4.0 * f64::EPSILON * third, "t = {t}");
        // With a tolerance the bracket stops earlier but stays within it.
        let t = brent(&f, 0.0, f(0.0), 1.0, f(1.0), 1e-6);
        assert!(
            (t - third).abs() <= 1e-6 + 4.0 * f64::EPSILON * third,
            "t = {t}"
        );
    }

    // ---- stats --------------------------------------------------------------------

    #[test]
    fn regress_stats_accounting() {
        // y' = −y on [0, 1] at rtol = atol = 1e-12: 1 + 1 (initial step) + 12 per
        // accepted + 11 per rejected step, and no dense output unless asked for.
        let f = |_t: f64, y: &[f64; 1], d: &mut [f64; 1]| d[0] = -y[0];
        let out = solver(1e-12, 1e-12).integrate(&f, 0.0, [1.0], 1.0).unwrap();
        let st = out.stats;
        assert_eq!(st.rhs_evals, 2 + 12 * st.accepted + 11 * st.rejected);
        // Pinned: a change of the controller or the coefficients changes this.
        assert_eq!(
            (st.accepted, st.rejected),
            (PINNED_ACCEPTED, PINNED_REJECTED)
        );
        assert!((out.y[0] - (-1.0_f64).exp()).abs() <= 1e-12);
        // With h_init given there is no initial-step evaluation; an observer that
        // does not interpolate costs nothing either.
        let opts = OdeOptions {
            h_init: 1e-3,
            ..OdeOptions::default()
        };
        let mut calls = 0;
        let out = Dop853::new(opts)
            .unwrap()
            .integrate_with(&f, 0.0, [1.0], 1.0, &mut |_s: &Step<'_, 1>| {
                calls += 1;
                Control::Continue
            })
            .unwrap();
        let st = out.stats;
        assert_eq!(calls, st.accepted);
        assert_eq!(st.rhs_evals, 1 + 12 * st.accepted + 11 * st.rejected);
        // Harmonic problem with rejections.
        let st = solver(1e-6, 1e-6)
            .integrate(&harmonic, 0.0, [1.0, 0.0], 100.0)
            .unwrap()
            .stats;
        assert_eq!(st.rhs_evals, 2 + 12 * st.accepted + 11 * st.rejected);
        let mut sum = st;
        sum += st;
        assert_eq!(sum.rhs_evals, 2 * st.rhs_evals);
    }

    const PINNED_ACCEPTED: u64 = 7;
    const PINNED_REJECTED: u64 = 0;

    #[test]
    fn regress_max_steps_and_stop_on_last_step() {
        let opts = OdeOptions {
            max_steps: 3,
            ..OdeOptions::default()
        };
        let err = Dop853::new(opts)
            .unwrap()
            .integrate(&harmonic, 0.0, [1.0, 0.0], 100.0)
            .unwrap_err();
        assert!(
            matches!(err, OdeError::TooManySteps { max_steps: 3, .. }),
            "{err:?}"
        );
        // Stopping after the first step.
        let out = solver(1e-10, 1e-10)
            .integrate_with(&harmonic, 0.0, [1.0, 0.0], 100.0, &mut |_s: &Step<
                '_,
                2,
            >| {
                Control::Stop
            })
            .unwrap();
        assert!(out.stopped && out.stats.accepted == 1 && out.t > 0.0 && out.t < 100.0);
    }

    // ---- errors -------------------------------------------------------------------

    #[test]
    fn regress_invalid_options() {
        let d = OdeOptions::default();
        let cases = [
            (OdeOptions { rtol: -1.0, ..d }, "rtol"),
            (OdeOptions { rtol: 1.0, ..d }, "rtol"),
            (
                OdeOptions {
                    rtol: f64::NAN,
                    ..d
                },
                "rtol",
            ),
            (OdeOptions { atol: 0.0, ..d }, "atol"),
            (
                OdeOptions {
                    atol: f64::INFINITY,
                    ..d
                },
                "atol",
            ),
            (OdeOptions { h_init: -1.0, ..d }, "h_init"),
            (
                OdeOptions {
                    h_init: f64::NAN,
                    ..d
                },
                "h_init",
            ),
            (OdeOptions { h_max: 0.0, ..d }, "h_max"),
            (OdeOptions { max_steps: 0, ..d }, "max_steps"),
            (OdeOptions { safety: 1.0, ..d }, "safety"),
            (OdeOptions { safety: 0.0, ..d }, "safety"),
        ];
        for (opts, field) in cases {
            match Dop853::new(opts) {
                Err(OdeError::InvalidOption { name, .. }) => assert_eq!(name, field),
                other => panic!("{field}: {other:?}"),
            }
        }
        let msg = Dop853::new(OdeOptions { rtol: -1.0, ..d })
            .unwrap_err()
            .to_string();
        assert_eq!(msg, "invalid option rtol = -1.0: allowed (0, 1)");
        for rtol in [1e-13, 1e-14] {
            assert!(Dop853::new(OdeOptions { rtol, ..d }).is_ok());
        }
        assert_eq!(*Dop853::new(d).unwrap().options(), d);
    }

    #[test]
    fn regress_invalid_span_and_state() {
        let s = solver(1e-10, 1e-10);
        for (t0, t1) in [
            (1.0, 1.0),
            (f64::NAN, 1.0),
            (0.0, f64::NAN),
            (0.0, f64::INFINITY),
        ] {
            let err = s.integrate(&harmonic, t0, [1.0, 0.0], t1).unwrap_err();
            assert!(matches!(err, OdeError::InvalidSpan { .. }), "{err:?}");
        }
        let err = s
            .integrate(&harmonic, 0.0, [f64::NAN, 0.0], 1.0)
            .unwrap_err();
        assert_eq!(err, OdeError::NonFiniteState { t: 0.0 });
        // A stage producing NaN (f undefined beyond t = 0.5).
        let f =
            |t: f64, _y: &[f64; 1], d: &mut [f64; 1]| d[0] = if t > 0.5 { f64::NAN } else { 1.0 };
        let err = s.integrate(&f, 0.0, [0.0], 1.0).unwrap_err();
        match err {
            OdeError::NonFiniteState { t } => assert!((0.0..=0.5).contains(&t)),
            other => panic!("{other:?}"),
        }
    }

    // ---- comparison with ode_solvers 0.6.2 ----------------------------------------

    mod vs_ode_solvers {
        use super::*;
        use ode_solvers::{OutputType, System, Vector3};

        struct Lorenz;
        impl System<f64, Vector3<f64>> for Lorenz {
            fn system(&self, _t: f64, y: &Vector3<f64>, d: &mut Vector3<f64>) {
                d[0] = 10.0 * (y[1] - y[0]);
                d[1] = y[0] * (28.0 - y[2]) - y[1];
                d[2] = y[0] * y[1] - 8.0 / 3.0 * y[2];
            }
        }
        fn lorenz(_t: f64, y: &[f64; 3], d: &mut [f64; 3]) {
            d[0] = 10.0 * (y[1] - y[0]);
            d[1] = y[0] * (28.0 - y[2]) - y[1];
            d[2] = y[0] * y[1] - 8.0 / 3.0 * y[2];
        }

        struct Linear;
        const M: [[f64; 3]; 3] = [[-0.1, 1.0, 0.0], [-1.0, -0.1, 0.3], [0.0, -0.3, -0.05]];
        impl System<f64, Vector3<f64>> for Linear {
            fn system(&self, _t: f64, y: &Vector3<f64>, d: &mut Vector3<f64>) {
                for i in 0..3 {
                    d[i] = M[i][0] * y[0] + M[i][1] * y[1] + M[i][2] * y[2];
                }
            }
        }
        fn linear(_t: f64, y: &[f64; 3], d: &mut [f64; 3]) {
            for i in 0..3 {
                d[i] = M[i][0] * y[0] + M[i][1] * y[1] + M[i][2] * y[2];
            }
        }

        fn theirs<F: System<f64, Vector3<f64>>>(
            f: F,
            y0: [f64; 3],
            t_end: f64,
            tol: f64,
        ) -> ([f64; 3], u64, u64) {
            let mut s = ode_solvers::Dop853::new(f, 0.0, t_end, t_end, Vector3::from(y0), tol, tol);
            s.set_output(OutputType::Sparse);
            let st = s.integrate().unwrap();
            let y = s.y_out().last().unwrap();
            (
                [y[0], y[1], y[2]],
                st.accepted_steps as u64,
                st.rejected_steps as u64,
            )
        }

        fn compare(ours: Outcome<3>, theirs: ([f64; 3], u64, u64), ytol: f64) {
            let (y, acc, rej) = theirs;
            let scale = y.iter().map(|v| v.abs()).fold(1.0, f64::max);
            let d = max_abs_diff(&ours.y, &y);
            assert!(
                d <= ytol * scale,
                "states differ by {d:e}: {:?} vs {y:?}",
                ours.y
            );
            let (a, r) = (ours.stats.accepted, ours.stats.rejected);
            assert!(a.abs_diff(acc) * 50 <= acc, "accepted {a} vs {acc}");
            // ode_solvers does not count rejections before the first accepted step.
            assert!(r.abs_diff(rej) <= 2 + rej / 20, "rejected {r} vs {rej}");
        }

        #[test]
        fn regress_ode_solvers_lorenz() {
            let y0 = [1.0, 1.0, 1.0];
            for tol in [1e-8, 1e-11] {
                let ours = solver(tol, tol).integrate(&lorenz, 0.0, y0, 2.0).unwrap();
                compare(ours, theirs(Lorenz, y0, 2.0, tol), 1e-8);
            }
        }

        #[test]
        fn regress_ode_solvers_linear() {
            let y0 = [1.0, 0.5, -0.25];
            for tol in [1e-6, 1e-10, 1e-13] {
                let ours = solver(tol, tol).integrate(&linear, 0.0, y0, 50.0).unwrap();
                compare(ours, theirs(Linear, y0, 50.0, tol), 1e-8);
            }
        }
    }
}
