//! Continuation of a family of periodic orbits in `r = P·P/E` at fixed
//! `c = L·P/(|P|√E)` (at `E = 1` by the scaling symmetry): pseudo-arclength on the
//! multiple-shooting system of [`system`](super::system) with `r` as the extra unknown.
//!
//! # Steps
//! Predictor `z + Δs τ`; corrector Newton on `[F(z); τ·(z − z_pred)] = 0` with the phase
//! plane through the previous `x₀` normal to `f(x₀)` (moved with every accepted point);
//! the new tangent solves `[J; τᵀ] τ' = e_N`. The step grows ×1.5 after a corrector of at
//! most 3 iterations, halves after one of 6 or more, and a failed corrector is retried
//! with half the step down to [`ContinuationOptions::ds_min`].
//!
//! # Events (each located by Brent's method on the arclength from the previous point)
//! - fold: the `r` component of the tangent changes sign;
//! - branch point: `ℓ + 1/ℓ − 2` changes sign without a fold (a non-trivial multiplier
//!   through 1; at a planar mode, where its `Tr C` crosses 3);
//! - period doubling: `ℓ + 1/ℓ + 2` changes sign (through −1; `Tr C` crosses −1).
//!
//! A fold where the orbit is planar (out-of-plane amplitude, see [`FamilyPoint::planar`],
//! below [`NEAR_PLANAR`], and the mode's stability boundary next to it) is where a family that branched off a planar mode meets it again: the
//! pitchfork seen from the bifurcating side. The continuation stops there when
//! [`ContinuationOptions::stop_at_planar`] is set (beyond it is the mirror image).

use super::linalg::{max_norm, norm};
use super::system::{Eval, Layout, Targets, evaluate, solve_dense};
use super::{OrbitError, OrbitMultipliers, OrbitOptions, analyse};
use kirchhoff_dynamics::planar::{Family as PlanarFamily, Mode};
use kirchhoff_dynamics::trajectory::Plane;
use kirchhoff_dynamics::{Body, State};

/// Options of [`continue_family`].
///
/// Every length here (arclength steps, `r`, the period) is in the units of the body it is
/// used with. The defaults are chosen for a unit body ([`BodyScales`](super::BodyScales):
/// the body scaled to the paper's `M_max` and `I_max`, where `r ≤ 7.21` and periods at
/// `E = 1` are `O(5)`), on which [`orbit_diagram`](super::orbit_diagram) and the CLI run
/// every continuation, so that they are relative to the body's scales there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContinuationOptions {
    /// The integrations and Newton tolerances.
    pub orbit: OrbitOptions,
    /// Initial arclength step (> 0). Default 0.02.
    pub ds: f64,
    /// Smallest step before giving up (> 0). Default 1e-7.
    pub ds_min: f64,
    /// Largest step. Default 0.1.
    pub ds_max: f64,
    /// Points at most (≥ 2). Default 200.
    pub max_points: usize,
    /// Stop once `r` leaves `[r_min, r_max]`. Default 0 (no bound: `r > 0`).
    pub r_min: f64,
    /// See [`ContinuationOptions::r_min`]. Default `f64::MAX` (no cap: the ratio of any
    /// motion is at most `2M_max`).
    pub r_max: f64,
    /// Stop once the period (at `E = 1`) exceeds this. Default 200 (about 40 periods of
    /// the paper body's planar modes away from their separatrices).
    pub max_period: f64,
    /// Events are located to this arclength. Default 1e-12.
    pub locate_tol: f64,
    /// Corrector iterations at most. Default 8.
    pub corrector_iterations: u32,
    /// Stop at a fold where the orbit is planar. Default true.
    pub stop_at_planar: bool,
}

impl Default for ContinuationOptions {
    fn default() -> Self {
        Self {
            orbit: OrbitOptions::default(),
            ds: 0.02,
            ds_min: 1e-7,
            ds_max: 0.1,
            max_points: 200,
            r_min: 0.0,
            r_max: f64::MAX,
            max_period: 200.0,
            locate_tol: 1e-12,
            corrector_iterations: 8,
            stop_at_planar: true,
        }
    }
}

impl ContinuationOptions {
    /// Checks every field (errors name it).
    pub fn validate(&self) -> Result<(), OrbitError> {
        self.orbit.validate()?;
        let bad = |name: &'static str, v: String| Err(OrbitError::InvalidInput { name, reason: v });
        if !(self.ds > 0.0 && self.ds.is_finite()) {
            return bad("ds", format!("{} (allowed > 0)", self.ds));
        }
        if !(self.ds_min > 0.0 && self.ds_min <= self.ds) {
            return bad(
                "ds_min",
                format!("{} (allowed 0 < ds_min ≤ ds)", self.ds_min),
            );
        }
        if !(self.ds_max >= self.ds && self.ds_max.is_finite()) {
            return bad(
                "ds_max",
                format!("{} (allowed ds ≤ ds_max < ∞)", self.ds_max),
            );
        }
        if self.max_points < 2 {
            return bad("max_points", format!("{} (allowed ≥ 2)", self.max_points));
        }
        if !(self.r_min >= 0.0 && self.r_max > self.r_min && self.r_max.is_finite()) {
            return bad(
                "r_range",
                format!(
                    "[{}, {}] (allowed 0 ≤ r_min < r_max < ∞)",
                    self.r_min, self.r_max
                ),
            );
        }
        if !(self.max_period > 0.0) {
            return bad("max_period", format!("{} (allowed > 0)", self.max_period));
        }
        if !(self.locate_tol > 0.0 && self.locate_tol.is_finite()) {
            return bad("locate_tol", format!("{} (allowed > 0)", self.locate_tol));
        }
        if self.corrector_iterations < 1 {
            return bad("corrector_iterations", "0 (allowed ≥ 1)".into());
        }
        Ok(())
    }
}

/// How far an orbit is from the planar modes' invariant planes: `min_j
/// |(p_j, l_i, l_k)| / ‖x‖∞` at `x₀` and the rotation axis `j` of the minimum (0 iff the
/// orbit is planar: the plane is invariant).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Planarity {
    /// The rotation axis `j` of the nearest plane.
    pub axis: usize,
    /// The out-of-plane amplitude.
    pub amplitude: f64,
}

/// The planarity of a state (see [`Planarity`]).
pub fn planarity(x: &State) -> Planarity {
    let xs = max_norm(x).max(f64::MIN_POSITIVE);
    (0..3)
        .map(|j| {
            let (i, k) = ((j + 1) % 3, (j + 2) % 3);
            let a = (x[j] * x[j] + x[3 + i] * x[3 + i] + x[3 + k] * x[3 + k]).sqrt() / xs;
            Planarity {
                axis: j,
                amplitude: a,
            }
        })
        .min_by(|a, b| a.amplitude.total_cmp(&b.amplitude))
        .unwrap_or(Planarity {
            axis: 0,
            amplitude: f64::INFINITY,
        })
}

/// The planar mode with rotation axis `axis` at `r` (tumble below its separatrix `2M_i`,
/// flutter above).
pub fn planar_mode_at(body: &Body, axis: usize, r: f64) -> Mode {
    let tumble = Mode::new(axis, PlanarFamily::Tumble);
    if r < tumble.transition(body) {
        tumble
    } else {
        Mode::new(axis, PlanarFamily::Flutter)
    }
}

/// A fold whose orbit is this close to planar (see [`Planarity`]) is checked for a
/// meeting with the planar mode: the mode's `Tr C = 3` (or `−1`) crossing is looked for
/// within `±max(0.02, 2·bracket)` in `r` of the fold by the Floquet crate's root finder.
/// Near the pitchfork the bordered matrix is nearly singular and the corrector may step
/// over the tip (amplitudes of `1e-2` seen on either side), hence the generous bound.
pub const NEAR_PLANAR: f64 = 0.1;

/// Replaces a fold next to a planar mode's branch point by that branch point (the
/// closed-form planar orbit at the located `r`, evaluated on the family's layout) and
/// records the meeting in [`FamilyEvent::met`].
fn meet_planar(ctx: &Ctx<'_>, event: &mut FamilyEvent, phase: &Plane) {
    let p = &event.point;
    let mode = planar_mode_at(ctx.body, p.planar.axis, p.r);
    let w = (2.0 * event.bracket).max(0.02);
    let fo = crate::FloquetOptions::with_rtol(ctx.opts.orbit.rtol);
    let crossing = [3.0, -1.0].into_iter().find_map(|level| {
        crate::boundary::find_crossing(ctx.body, mode, level, p.r - w, p.r + w, 1e-13, &fo).ok()
    });
    let Some(c) = crossing else { return };
    let Ok(orbit) = kirchhoff_dynamics::planar::PlanarOrbit::new(ctx.body, mode, c.ratio, 1.0)
    else {
        return;
    };
    let turns = (p.period / orbit.period).round().max(1.0);
    let period = turns * orbit.period;
    let mut z = Vec::with_capacity(p.z.len());
    let mut t = 0.0;
    for th in &ctx.layout.theta {
        z.extend(orbit.state_at(t));
        t += th * period;
    }
    z.extend([period, 0.0, 0.0, 0.0, c.ratio]);
    let Ok(ev) = ctx.eval(&z, phase) else { return };
    if let Ok(point) = ctx.point(z, &ev, p.tangent.clone(), p.s) {
        event.point = point;
        event.bracket = c.bracket;
        event.met = Some(mode.name(ctx.body));
    }
}

/// One point of a family (at `E = 1`).
#[derive(Clone, Debug, PartialEq)]
pub struct FamilyPoint {
    /// `r = P·P/E`.
    pub r: f64,
    /// The period.
    pub period: f64,
    /// The initial state (on the phase plane through the previous point).
    pub x0: State,
    /// The multipliers.
    pub multipliers: OrbitMultipliers,
    /// The scaled residual of the shooting system.
    pub residual: f64,
    /// The largest segment mismatch relative to `‖x₀‖∞`.
    pub closure: f64,
    /// The `r` component of the unit tangent.
    pub tangent_r: f64,
    /// The arclength from the start.
    pub s: f64,
    /// Distance from the planar modes' planes.
    pub planar: Planarity,
    pub(crate) z: Vec<f64>,
    pub(crate) tangent: Vec<f64>,
}

/// The kind of a located event.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EventKind {
    /// `dr/ds = 0`.
    Fold,
    /// A non-trivial multiplier through 1 (not a fold).
    BranchPoint,
    /// A non-trivial multiplier through −1.
    PeriodDoubling,
}

impl EventKind {
    /// `fold`, `branch_point`, `period_doubling`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Fold => "fold",
            Self::BranchPoint => "branch_point",
            Self::PeriodDoubling => "period_doubling",
        }
    }
}

/// A located event: the point there and between which points it lies.
#[derive(Clone, Debug, PartialEq)]
pub struct FamilyEvent {
    /// What.
    pub kind: EventKind,
    /// The orbit at the event.
    pub point: FamilyPoint,
    /// It lies between points `after` and `after + 1`.
    pub after: usize,
    /// Final bracket width in arclength (in `r` for a meeting with a planar mode).
    pub bracket: f64,
    /// For a fold where the family meets a planar mode at that mode's branch point (or
    /// period doubling): the mode. The event's point is then the planar orbit there.
    pub met: Option<String>,
}

/// Why a continuation stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum StopReason {
    /// [`ContinuationOptions::max_points`] reached.
    MaxPoints,
    /// `r` left the range.
    RangeLeft,
    /// The period exceeded [`ContinuationOptions::max_period`].
    PeriodLimit,
    /// The family met a planar mode at a fold (a pitchfork from its bifurcating side).
    MetPlanarMode(String),
    /// The corrector failed down to the smallest step: the last error.
    StepFailed(String),
}

impl StopReason {
    /// A one-line description.
    pub fn describe(&self) -> String {
        match self {
            Self::MaxPoints => "max_points reached".into(),
            Self::RangeLeft => "r left [r_min, r_max]".into(),
            Self::PeriodLimit => "period above max_period".into(),
            Self::MetPlanarMode(m) => format!("met the planar mode {m} (pitchfork)"),
            Self::StepFailed(e) => format!("corrector failed at ds_min: {e}"),
        }
    }
}

/// A continued family.
#[derive(Clone, Debug, PartialEq)]
pub struct OrbitFamily {
    /// `c = L·P/(|P|√E)`.
    pub c: f64,
    /// The points in continuation order.
    pub points: Vec<FamilyPoint>,
    /// The located events in order.
    pub events: Vec<FamilyEvent>,
    /// Why it stopped.
    pub stop: StopReason,
    pub(crate) layout: Layout,
}

/// Where a continuation starts: a solved point, its tangent, the layout.
#[derive(Clone, Debug, PartialEq)]
pub struct FamilyStart {
    pub(crate) layout: Layout,
    pub(crate) z: Vec<f64>,
    pub(crate) tangent: Vec<f64>,
    pub(crate) c: f64,
    /// A branch switch: the start's tangent is perpendicular to the old branch, its `r`
    /// component of no meaning for the fold test, so the first interval is not tested.
    pub(crate) switched: bool,
}

/// The context of one family's computations.
pub(crate) struct Ctx<'a> {
    pub(crate) body: &'a Body,
    pub(crate) layout: Layout,
    pub(crate) targets: Targets,
    pub(crate) opts: ContinuationOptions,
}

/// The phase plane through `x` normal to `f(x)`.
pub(crate) fn phase_at(body: &Body, x: &State) -> Plane {
    let f = body.rhs(x);
    let n = norm(&f);
    let normal = f.map(|v| v / n);
    Plane {
        normal,
        offset: (0..6).map(|k| normal[k] * x[k]).sum(),
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn unit(mut v: Vec<f64>) -> Vec<f64> {
    let n = dot(&v, &v).sqrt();
    v.iter_mut().for_each(|x| *x /= n);
    v
}

impl Ctx<'_> {
    pub(crate) fn eval(&self, z: &[f64], phase: &Plane) -> Result<Eval, OrbitError> {
        evaluate(
            self.body,
            &self.layout,
            z,
            phase,
            &self.targets,
            &self.opts.orbit,
        )
    }

    /// `[J; τᵀ]`.
    pub(crate) fn bordered(jac: &[Vec<f64>], tau: &[f64]) -> Vec<Vec<f64>> {
        let mut a = jac.to_vec();
        a.push(tau.to_vec());
        a
    }

    /// The unit tangent at a point with Jacobian `jac`, oriented along `prev`.
    pub(crate) fn tangent(jac: &[Vec<f64>], prev: &[f64]) -> Option<Vec<f64>> {
        let n = prev.len();
        let mut e = vec![0.0; n];
        e[n - 1] = 1.0;
        let t = unit(solve_dense(Self::bordered(jac, prev), e)?);
        Some(if dot(&t, prev) < 0.0 {
            t.iter().map(|v| -v).collect()
        } else {
            t
        })
    }

    /// Newton on `[F(z); τ·(z − z_pred)] = 0` from `z_pred`: the solution, its
    /// evaluation and the iterations.
    pub(crate) fn correct(
        &self,
        z_pred: &[f64],
        tau: &[f64],
        phase: &Plane,
    ) -> Result<(Vec<f64>, Eval, u32), OrbitError> {
        let mut z = z_pred.to_vec();
        let mut ev = self.eval(&z, phase)?;
        let first = ev.residual;
        for it in 1..=self.opts.corrector_iterations {
            let mut rhs: Vec<f64> = ev.f.iter().map(|v| -v).collect();
            let arc: f64 = z
                .iter()
                .zip(z_pred)
                .zip(tau)
                .map(|((a, b), t)| (a - b) * t)
                .sum();
            rhs.push(-arc);
            let dz = solve_dense(Self::bordered(&ev.jac, tau), rhs)
                .ok_or_else(|| OrbitError::Degenerate("singular corrector matrix".into()))?;
            z.iter_mut().zip(&dz).for_each(|(a, d)| *a += d);
            ev = self.eval(&z, phase)?;
            let step = max_norm(&dz) / max_norm(&z);
            if ev.residual <= self.opts.orbit.newton_tol && step <= 1e-6 {
                if ev.closure > self.opts.orbit.max_closure {
                    break;
                }
                return Ok((z, ev, it));
            }
            if !(ev.residual < 1e3 * first.max(self.opts.orbit.newton_tol)) {
                break;
            }
        }
        Err(OrbitError::NoConvergence {
            iterations: self.opts.corrector_iterations,
            residual: ev.residual,
            best: ev.residual.min(first),
            wanted: self.opts.orbit.newton_tol,
            reason: "corrector".into(),
        })
    }

    /// The family point at a solved `z`.
    pub(crate) fn point(
        &self,
        z: Vec<f64>,
        ev: &Eval,
        tangent: Vec<f64>,
        s: f64,
    ) -> Result<FamilyPoint, OrbitError> {
        let x0 = self.layout.state(&z, 0);
        let mono = ev.monodromy();
        let multipliers = analyse(self.body, &x0, &mono, self.opts.orbit.rtol)?;
        let n = z.len();
        Ok(FamilyPoint {
            r: z[n - 1],
            period: z[self.layout.t()],
            x0,
            multipliers,
            residual: ev.residual,
            closure: ev.closure,
            tangent_r: tangent[n - 1],
            s,
            planar: planarity(&x0),
            z,
            tangent,
        })
    }
}

/// The test functions of a point: fold, branch point, period doubling.
fn tests_of(p: &FamilyPoint) -> [f64; 3] {
    let s = p.multipliers.pair_sum;
    [p.tangent_r, s - 2.0, s + 2.0]
}

/// Continues the family from `start` (see the module docs).
pub fn continue_family(
    body: &Body,
    start: &FamilyStart,
    opts: &ContinuationOptions,
) -> Result<OrbitFamily, OrbitError> {
    opts.validate()?;
    let ctx = Ctx {
        body,
        layout: start.layout.clone(),
        targets: Targets::Family { c: start.c },
        opts: *opts,
    };
    let mut phase = phase_at(body, &ctx.layout.state(&start.z, 0));
    let ev = ctx.eval(&start.z, &phase)?;
    let mut prev = ctx.point(start.z.clone(), &ev, start.tangent.clone(), 0.0)?;
    let mut points = vec![prev.clone()];
    let mut events = Vec::new();
    let mut ds = opts.ds;
    let stop = loop {
        if points.len() >= opts.max_points {
            break StopReason::MaxPoints;
        }
        let tau = prev.tangent.clone();
        let step = loop {
            let pred: Vec<f64> = prev.z.iter().zip(&tau).map(|(a, t)| a + ds * t).collect();
            match ctx.correct(&pred, &tau, &phase) {
                Ok(ok) => break Ok(ok),
                Err(e) if ds * 0.5 >= opts.ds_min => {
                    ds *= 0.5;
                    let _ = e;
                }
                Err(e) => break Err(e),
            }
        };
        let (z, ev, iters) = match step {
            Ok(s) => s,
            Err(e) => break StopReason::StepFailed(e.to_string()),
        };
        let Some(t_new) = Ctx::tangent(&ev.jac, &tau) else {
            break StopReason::StepFailed("singular tangent system".into());
        };
        let next = match ctx.point(z, &ev, t_new, prev.s + ds) {
            Ok(p) => p,
            Err(e) => break StopReason::StepFailed(e.to_string()),
        };
        let found = if start.switched && points.len() == 1 {
            Vec::new()
        } else {
            locate_events(&ctx, &prev, &next, ds, &phase, points.len() - 1)
        };
        let met = found.iter().find_map(|e| e.met.clone());
        events.extend(found);
        phase = phase_at(body, &next.x0);
        let (r, period) = (next.r, next.period);
        points.push(next.clone());
        prev = next;
        if let (Some(m), true) = (met, opts.stop_at_planar) {
            break StopReason::MetPlanarMode(m);
        }
        if !(r >= opts.r_min && r <= opts.r_max) {
            break StopReason::RangeLeft;
        }
        if period > opts.max_period {
            break StopReason::PeriodLimit;
        }
        if iters <= 3 {
            ds = (1.5 * ds).min(opts.ds_max);
        } else if iters >= 6 {
            ds = (0.5 * ds).max(opts.ds_min);
        }
    };
    Ok(OrbitFamily {
        c: start.c,
        points,
        events,
        stop,
        layout: ctx.layout,
    })
}

/// The family point at arclength `s` from `a` (corrected on the hyperplane through
/// `a + s·τₐ` normal to `τₐ`).
fn point_at(
    ctx: &Ctx<'_>,
    a: &FamilyPoint,
    phase: &Plane,
    s: f64,
) -> Result<FamilyPoint, OrbitError> {
    let pred: Vec<f64> = a.z.iter().zip(&a.tangent).map(|(x, t)| x + s * t).collect();
    let (z, ev, _) = ctx.correct(&pred, &a.tangent, phase)?;
    let t = Ctx::tangent(&ev.jac, &a.tangent)
        .ok_or_else(|| OrbitError::Degenerate("singular tangent system".into()))?;
    ctx.point(z, &ev, t, a.s + s)
}

/// A root of `test` in `[0, ds]` (`fa = test(0)`, `fb = test(ds)` of opposite signs) by
/// bisection where `test` may fail at some points: a failed midpoint is replaced by the
/// points at a quarter and three quarters of the bracket; the search ends when the
/// bracket is below `tol` or both fail. The root is the end with the smaller `|test|`,
/// the bracket the last one (the whole step if nothing could be evaluated).
fn bisect_around_failures(
    ds: f64,
    fa: f64,
    fb: f64,
    tol: f64,
    mut test: impl FnMut(f64) -> Result<f64, OrbitError>,
) -> kirchhoff_dynamics::roots::Root {
    let (mut lo, mut flo, mut hi, mut fhi) = (0.0, fa, ds, fb);
    let mut evaluations = 0;
    'outer: while hi - lo > tol {
        let w = hi - lo;
        for x in [lo + 0.5 * w, lo + 0.25 * w, lo + 0.75 * w] {
            evaluations += 1;
            if let Ok(v) = test(x) {
                if v == 0.0 {
                    return kirchhoff_dynamics::roots::Root {
                        x,
                        bracket: 0.0,
                        evaluations,
                    };
                }
                if v.signum() == flo.signum() {
                    (lo, flo) = (x, v);
                } else {
                    (hi, fhi) = (x, v);
                }
                continue 'outer;
            }
        }
        break;
    }
    kirchhoff_dynamics::roots::Root {
        x: if flo.abs() < fhi.abs() { lo } else { hi },
        bracket: hi - lo,
        evaluations,
    }
}

/// The events between two consecutive points, located by Brent on the arclength.
fn locate_events(
    ctx: &Ctx<'_>,
    a: &FamilyPoint,
    b: &FamilyPoint,
    ds: f64,
    phase: &Plane,
    after: usize,
) -> Vec<FamilyEvent> {
    let (ta, tb) = (tests_of(a), tests_of(b));
    let change = |k: usize| ta[k] != 0.0 && tb[k] != 0.0 && ta[k].signum() != tb[k].signum();
    let mut out = Vec::new();
    let fold = change(0);
    for (k, kind) in [
        (0, EventKind::Fold),
        (1, EventKind::BranchPoint),
        (2, EventKind::PeriodDoubling),
    ] {
        if !change(k) || (k == 1 && fold) {
            continue;
        }
        let mut last: Option<FamilyPoint> = None;
        let f = |s: f64| -> Result<f64, OrbitError> {
            let p = point_at(ctx, a, phase, s)?;
            let v = tests_of(&p)[k];
            last = Some(p);
            Ok(v)
        };
        let root =
            match kirchhoff_dynamics::roots::brent(f, 0.0, ta[k], ds, tb[k], ctx.opts.locate_tol) {
                Ok(root) => root,
                // the corrector fails inside the bracket (next to a branch point the
                // bordered matrix is singular, and Brent's steps come close to it): a
                // bisection that goes around the points where it fails
                Err(_) => bisect_around_failures(ds, ta[k], tb[k], ctx.opts.locate_tol, |s| {
                    point_at(ctx, a, phase, s).map(|p| tests_of(&p)[k])
                }),
            };
        // the point at the root itself (Brent's last evaluation need not be it)
        let at = point_at(ctx, a, phase, root.x).ok();
        let point = at
            .or(last)
            .unwrap_or_else(|| if root.x == 0.0 { a.clone() } else { b.clone() });
        let mut event = FamilyEvent {
            kind,
            point,
            after,
            bracket: root.bracket,
            met: None,
        };
        if kind == EventKind::Fold && event.point.planar.amplitude < NEAR_PLANAR {
            meet_planar(ctx, &mut event, phase);
        }
        out.push(event);
    }
    out.sort_by(|x, y| x.point.s.total_cmp(&y.point.s));
    out
}
