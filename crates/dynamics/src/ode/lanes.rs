//! DOP853 on `B` independent integrations at once ("lanes"), for SIMD.
//!
//! The state of lane `l` is the column `y[·][l]` of a lane-minor array `[[f64; B]; N]`,
//! so that every stage sum `y + h Σ a k` is one vector operation per component across
//! the lanes, and `B` independent dependency chains hide the latency of the adds that a
//! single small system cannot (one DOP853 step of a 12-dimensional system is a chain of
//! 12 stages, each waiting for the previous one).
//!
//! Every lane has its own time, step size, controller state, span and statistics: each
//! follows exactly the step sequence that [`Dop853::integrate`](super::Dop853) takes for
//! it alone, with the same floating-point operations in the same order, so a lane's
//! results are bitwise those of the scalar integrator (tested). Lanes start, stop and
//! restart independently: a lane that finishes can be loaded with the next problem
//! while the others go on, which keeps the vector full over a queue of problems.
//!
//! Only autonomous systems (`y' = f(y)`): the right-hand side gets no time argument.

use super::arith::{Arith, Plain};
use super::cancel::{Cancel, poll};
use super::controller::{FACC1, UROUND, initial_guess, initial_refine, step_factors};
use super::tableau::{A, B as BW, BHH, ER};
use super::{OdeError, OdeOptions, OdeStats};

/// Right-hand side of `B` copies of an autonomous system, lane-minor: `y[i][l]` is
/// component `i` of lane `l`. Every lane's value must depend on that lane only.
pub trait LaneSystem<const N: usize, const B: usize> {
    /// Writes `f(y)` lane by lane into `dydt`.
    fn rhs(&self, y: &[[f64; B]; N], dydt: &mut [[f64; B]; N]);
}

/// What happened to a lane in one [`Lanes::step`].
#[derive(Clone, Debug, PartialEq)]
pub enum LaneEvent {
    /// The lane is not integrating (never started, finished or stopped).
    Idle,
    /// The step was rejected; the lane retries with a smaller step.
    Rejected,
    /// The step was accepted; `last` if it landed on the lane's `t_end` (the lane is
    /// then finished and idle).
    Accepted {
        /// The integration reached `t_end`.
        last: bool,
    },
    /// The integration of this lane failed (the lane is idle).
    Failed(OdeError),
}

#[derive(Clone, Copy, Debug)]
struct LaneState {
    active: bool,
    /// `k[0]` (and, if `h == 0`, the initial step) still to be computed.
    needs_k0: bool,
    t: f64,
    t_end: f64,
    h: f64,
    /// `|t_end − t0|` bounded by the option `h_max`.
    h_max: f64,
    posneg: f64,
    facold: f64,
    reject: bool,
    last: bool,
    /// The controller's proposal after the last accepted step (as [`super::Outcome`]).
    h_next: f64,
    /// The step limit of the current integration ([`Lanes::limit_steps`]).
    max_steps: u64,
    stats: OdeStats,
}

impl LaneState {
    const IDLE: Self = Self {
        active: false,
        needs_k0: false,
        t: 0.0,
        t_end: 0.0,
        h: 0.0,
        h_max: 0.0,
        posneg: 1.0,
        facold: 1e-4,
        reject: false,
        last: false,
        h_next: 0.0,
        max_steps: u64::MAX,
        stats: OdeStats {
            rhs_evals: 0,
            accepted: 0,
            rejected: 0,
        },
    };
}

/// `B` DOP853 integrations advanced together (see the module documentation), their sums
/// rounded as `F` says (bitwise those of [`Dop853::integrate_with_arith`](super::Dop853)
/// with the same `F`).
///
/// [`Lanes::start`] rejects a lane index `l ≥ B` with an error; the per-lane accessors
/// ([`Lanes::t`], [`Lanes::y`], [`Lanes::stop`], …) index like a slice and panic for it.
#[derive(Clone, Debug)]
pub struct Lanes<const N: usize, const B: usize, F: Arith = Plain> {
    arith: std::marker::PhantomData<F>,
    opts: OdeOptions,
    y: [[f64; B]; N],
    y_new: [[f64; B]; N],
    /// Stages 1–12 and the FSAL stage 13, as in the scalar integrator.
    k: [[[f64; B]; N]; 13],
    lane: [LaneState; B],
    /// Calls of [`Lanes::step_cancellable`] (its polls are counted in these).
    calls: u64,
}

#[inline(always)]
fn column<const N: usize, const B: usize>(a: &[[f64; B]; N], l: usize) -> [f64; N] {
    std::array::from_fn(|i| a[i][l])
}

impl<const N: usize, const B: usize, F: Arith> Lanes<N, B, F> {
    /// `B` idle lanes integrating with `opts` (validated; `opts.h_init` is ignored: each
    /// [`Lanes::start`] gives its own).
    pub fn new(opts: OdeOptions) -> Result<Self, OdeError> {
        opts.validate()?;
        Ok(Self {
            arith: std::marker::PhantomData,
            opts,
            y: [[0.0; B]; N],
            y_new: [[0.0; B]; N],
            k: [[[0.0; B]; N]; 13],
            lane: [LaneState::IDLE; B],
            calls: 0,
        })
    }

    /// Starts lane `l` on the integration from `(t0, y0)` to `t_end` with initial step
    /// `h_init` (`0` = automatic, as [`OdeOptions::h_init`]). Errors as
    /// [`Dop853::integrate`](super::Dop853::integrate) for the span, a non-finite `y0`
    /// or a bad `h_init`; the lane is then idle. [`OdeError::InvalidLane`] for `l ≥ B`.
    pub fn start(
        &mut self,
        l: usize,
        t0: f64,
        y0: &[f64; N],
        t_end: f64,
        h_init: f64,
    ) -> Result<(), OdeError> {
        if l >= B {
            return Err(OdeError::InvalidLane { lane: l, lanes: B });
        }
        self.lane[l] = LaneState::IDLE;
        if !(t0.is_finite() && t_end.is_finite()) || t_end == t0 {
            return Err(OdeError::InvalidSpan { t0, t_end });
        }
        if !y0.iter().all(|v| v.is_finite()) {
            return Err(OdeError::NonFiniteState { t: t0 });
        }
        if !(h_init == 0.0 || (h_init > 0.0 && h_init.is_finite())) {
            return Err(OdeError::InvalidOption {
                name: "h_init",
                value: h_init,
                allowed: "0 (automatic) or (0, inf)",
            });
        }
        for i in 0..N {
            self.y[i][l] = y0[i];
        }
        let posneg = if t_end > t0 { 1.0 } else { -1.0 };
        let h_max = self.opts.h_max.min((t_end - t0).abs());
        self.lane[l] = LaneState {
            active: true,
            needs_k0: true,
            t: t0,
            t_end,
            h: if h_init == 0.0 {
                0.0
            } else {
                h_init.min(h_max).copysign(posneg)
            },
            h_max,
            posneg,
            max_steps: self.opts.max_steps,
            ..LaneState::IDLE
        };
        Ok(())
    }

    /// Lowers the step limit of lane `l`'s current integration (started by
    /// [`Lanes::start`] with the options' `max_steps`) to `max_steps`, e.g. to what is
    /// left of a [`StepBudget`](super::StepBudget); the lane then fails with
    /// [`OdeError::TooManySteps`] as the scalar integrator with that `max_steps` would.
    pub fn limit_steps(&mut self, l: usize, max_steps: u64) {
        let s = &mut self.lane[l];
        s.max_steps = s.max_steps.min(max_steps);
    }

    /// Ends lane `l`'s integration where it is (after an accepted step, like an observer's
    /// `Control::Stop`).
    pub fn stop(&mut self, l: usize) {
        self.lane[l].active = false;
    }

    /// Whether lane `l` is integrating.
    pub fn is_active(&self, l: usize) -> bool {
        self.lane[l].active
    }

    /// Whether any lane is integrating.
    pub fn any_active(&self) -> bool {
        self.lane.iter().any(|s| s.active)
    }

    /// Current time of lane `l`.
    pub fn t(&self, l: usize) -> f64 {
        self.lane[l].t
    }

    /// Current state of lane `l`.
    pub fn y(&self, l: usize) -> [f64; N] {
        column(&self.y, l)
    }

    /// Component `i` of lane `l`'s current state.
    #[inline(always)]
    pub fn y_at(&self, i: usize, l: usize) -> f64 {
        self.y[i][l]
    }

    /// Work counters of lane `l`'s current (or last) integration.
    pub fn stats(&self, l: usize) -> OdeStats {
        self.lane[l].stats
    }

    /// The step size the controller proposed after lane `l`'s last accepted step (as
    /// [`super::Outcome::h_next`]).
    pub fn h_next(&self, l: usize) -> f64 {
        self.lane[l].h_next
    }

    /// First derivatives and initial steps of freshly started lanes (batched: one RHS
    /// evaluation over all lanes for each).
    #[inline(always)]
    fn prepare<S: LaneSystem<N, B>>(&mut self, sys: &S, ev: &mut [LaneEvent; B]) {
        if !self.lane.iter().any(|s| s.active && s.needs_k0) {
            return;
        }
        let (rtol, atol) = (self.opts.rtol, self.opts.atol);
        let mut f0 = [[0.0; B]; N];
        sys.rhs(&self.y, &mut f0);
        let mut want_h = false;
        let mut y1 = self.y;
        let mut guess = [(0.0, 0.0); B];
        for l in 0..B {
            let s = &mut self.lane[l];
            if !(s.active && s.needs_k0) {
                continue;
            }
            for i in 0..N {
                self.k[0][i][l] = f0[i][l];
            }
            s.stats.rhs_evals += 1;
            if !(0..N).all(|i| f0[i][l].is_finite()) {
                s.active = false;
                ev[l] = LaneEvent::Failed(OdeError::NonFiniteState { t: s.t });
                continue;
            }
            if s.h == 0.0 {
                want_h = true;
                let (y, f) = (column(&self.y, l), column(&f0, l));
                guess[l] = initial_guess(&y, &f, s.posneg, s.h_max, rtol, atol);
                for i in 0..N {
                    y1[i][l] = y[i] + guess[l].0 * f[i];
                }
            }
        }
        if want_h {
            let mut f1 = [[0.0; B]; N];
            sys.rhs(&y1, &mut f1);
            for l in 0..B {
                let s = &mut self.lane[l];
                if !(s.active && s.needs_k0 && s.h == 0.0) {
                    continue;
                }
                s.stats.rhs_evals += 1;
                let (y, f, g) = (column(&self.y, l), column(&f0, l), column(&f1, l));
                let (h, dnf) = guess[l];
                s.h = initial_refine(&y, &f, &g, h, dnf, s.posneg, s.h_max, rtol, atol);
            }
        }
        for s in self.lane.iter_mut() {
            s.needs_k0 = false;
        }
    }

    /// Ends every active lane's integration where it is with [`OdeError::Cancelled`]
    /// (its `t`, next `h` and attempted steps), reported as [`LaneEvent::Failed`] in `ev`
    /// (the other lanes' events are [`LaneEvent::Idle`]).
    pub fn cancel_all(&mut self, ev: &mut [LaneEvent; B]) {
        for (s, e) in self.lane.iter_mut().zip(ev.iter_mut()) {
            *e = LaneEvent::Idle;
            if s.active {
                s.active = false;
                *e = LaneEvent::Failed(OdeError::Cancelled {
                    t: s.t,
                    h: s.h,
                    steps: s.stats.accepted + s.stats.rejected,
                });
            }
        }
    }

    /// [`Lanes::step`], polling `cancel` every
    /// [`CANCEL_POLL_STEPS`](super::CANCEL_POLL_STEPS) calls (the first included): once it
    /// asks to stop, the call takes no step and cancels every active lane
    /// ([`Lanes::cancel_all`]). Not cancelled, the same steps and numbers as `step`.
    #[inline(always)]
    pub fn step_cancellable<S: LaneSystem<N, B>, C: Cancel + ?Sized>(
        &mut self,
        sys: &S,
        ev: &mut [LaneEvent; B],
        cancel: &C,
    ) {
        let calls = self.calls;
        self.calls += 1;
        if poll(cancel, calls) {
            self.cancel_all(ev);
        } else {
            self.step(sys, ev);
        }
    }

    /// One attempted step of every active lane; `ev[l]` tells what happened to lane `l`.
    #[inline(always)]
    pub fn step<S: LaneSystem<N, B>>(&mut self, sys: &S, ev: &mut [LaneEvent; B]) {
        for e in ev.iter_mut() {
            *e = LaneEvent::Idle;
        }
        self.prepare(sys, ev);
        let o = self.opts;
        // Per-lane checks and the step size (0 for idle lanes: their state stays put).
        let mut h = [0.0; B];
        for l in 0..B {
            let s = &mut self.lane[l];
            if !s.active {
                continue;
            }
            if s.stats.accepted + s.stats.rejected >= s.max_steps {
                s.active = false;
                ev[l] = LaneEvent::Failed(OdeError::TooManySteps {
                    t: s.t,
                    h: s.h,
                    max_steps: s.max_steps,
                });
                continue;
            }
            if 0.1 * s.h.abs() <= s.t.abs() * UROUND {
                s.active = false;
                ev[l] = LaneEvent::Failed(OdeError::StepSizeTooSmall { t: s.t, h: s.h });
                continue;
            }
            s.last = false;
            if (s.t + 1.01 * s.h - s.t_end) * s.posneg > 0.0 {
                s.h = s.t_end - s.t;
                s.last = true;
            }
            h[l] = s.h;
        }
        self.stages(sys, &h);
        let err = self.combine_with_error(&h);
        let mut any_accepted = false;
        let mut accepted = [false; B];
        let mut h_new = [0.0; B];
        for l in 0..B {
            let s = &mut self.lane[l];
            if !s.active {
                continue;
            }
            s.stats.rhs_evals += 11;
            let mut e = err[l];
            if !e.is_finite() {
                let finite = (0..N).all(|i| self.y_new[i][l].is_finite())
                    && self.k[1..12]
                        .iter()
                        .all(|k| (0..N).all(|i| k[i][l].is_finite()));
                if !finite {
                    s.active = false;
                    ev[l] = LaneEvent::Failed(OdeError::NonFiniteState { t: s.t });
                    continue;
                }
                e = f64::MAX;
            }
            let (fac11, fac) = step_factors(e, s.facold, o.safety);
            if e <= 1.0 {
                s.facold = e.max(1e-4);
                h_new[l] = s.h / fac;
                accepted[l] = true;
                any_accepted = true;
            } else {
                s.h /= FACC1.min(fac11 / o.safety);
                s.reject = true;
                s.stats.rejected += 1;
                ev[l] = LaneEvent::Rejected;
            }
        }
        if !any_accepted {
            return;
        }
        // FSAL: f at the new points (computed for all lanes, kept for the accepted ones).
        let mut k12 = [[0.0; B]; N];
        sys.rhs(&self.y_new, &mut k12);
        for l in 0..B {
            if !accepted[l] {
                continue;
            }
            let s = &mut self.lane[l];
            s.stats.accepted += 1;
            s.stats.rhs_evals += 1;
            s.t = if s.last { s.t_end } else { s.t + s.h };
            for i in 0..N {
                self.y[i][l] = self.y_new[i][l];
                self.k[0][i][l] = k12[i][l];
            }
            let mut hn = h_new[l];
            s.h_next = hn.abs().min(o.h_max);
            if s.last {
                s.active = false;
            } else {
                if hn.abs() > s.h_max {
                    hn = s.posneg * s.h_max;
                }
                if s.reject {
                    hn = s.posneg * hn.abs().min(s.h.abs());
                }
                s.reject = false;
                s.h = hn;
            }
            ev[l] = LaneEvent::Accepted { last: s.last };
        }
    }

    /// Stages 2–12 (the same sums, in the same order, as the scalar integrator).
    #[inline(always)]
    fn stages<S: LaneSystem<N, B>>(&mut self, sys: &S, h: &[f64; B]) {
        self.stage::<S, 1>(sys, h);
        self.stage::<S, 2>(sys, h);
        self.stage::<S, 3>(sys, h);
        self.stage::<S, 4>(sys, h);
        self.stage::<S, 5>(sys, h);
        self.stage::<S, 6>(sys, h);
        self.stage::<S, 7>(sys, h);
        self.stage::<S, 8>(sys, h);
        self.stage::<S, 9>(sys, h);
        self.stage::<S, 10>(sys, h);
        self.stage::<S, 11>(sys, h);
    }

    #[inline(always)]
    fn stage<S: LaneSystem<N, B>, const I: usize>(&mut self, sys: &S, h: &[f64; B]) {
        // Pairs of components, coefficient-major inside a pair: each component's sum has
        // its terms in the scalar order, and two sums interleave so that an add does not
        // wait for the previous one (1.3× faster than component by component; blocks of
        // 3, 4, 6 or 12 components were slower, measured with AVX2 and B = 4).
        const BLOCK: usize = 2;
        let a = &A[I];
        let k = &self.k;
        let mut ytmp = [[0.0; B]; N];
        let mut i0 = 0;
        while i0 < N {
            let nb = BLOCK.min(N - i0);
            let mut acc = [[0.0; B]; BLOCK];
            for b in 0..nb {
                for l in 0..B {
                    acc[b][l] = a[0] * k[0][i0 + b][l];
                }
            }
            for j in 1..I {
                if a[j] != 0.0 {
                    for b in 0..nb {
                        for l in 0..B {
                            acc[b][l] = F::mul_add(a[j], k[j][i0 + b][l], acc[b][l]);
                        }
                    }
                }
            }
            for b in 0..nb {
                for l in 0..B {
                    ytmp[i0 + b][l] = F::mul_add(h[l], acc[b][l], self.y[i0 + b][l]);
                }
            }
            i0 += BLOCK;
        }
        sys.rhs(&ytmp, &mut self.k[I]);
    }

    /// `y_new` and the scaled error of every lane (dop853.f's norm, per lane).
    #[inline(always)]
    fn combine_with_error(&mut self, h: &[f64; B]) -> [f64; B] {
        let (rtol, atol) = (self.opts.rtol, self.opts.atol);
        let k = &self.k;
        let mut err5 = [0.0; B];
        let mut err3 = [0.0; B];
        for i in 0..N {
            let mut bk = [0.0; B];
            let mut e5 = [0.0; B];
            for l in 0..B {
                bk[l] = BW[0] * k[0][i][l];
                e5[l] = ER[0] * k[0][i][l];
            }
            for j in 1..12 {
                if BW[j] != 0.0 {
                    for l in 0..B {
                        bk[l] = F::mul_add(BW[j], k[j][i][l], bk[l]);
                    }
                }
                if ER[j] != 0.0 {
                    for l in 0..B {
                        e5[l] = F::mul_add(ER[j], k[j][i][l], e5[l]);
                    }
                }
            }
            for l in 0..B {
                let y = self.y[i][l];
                let yn = F::mul_add(h[l], bk[l], y);
                self.y_new[i][l] = yn;
                let e3 = F::mul_add(
                    -BHH[11],
                    k[11][i][l],
                    F::mul_add(-BHH[8], k[8][i][l], F::mul_add(-BHH[0], k[0][i][l], bk[l])),
                );
                let inv_sk = 1.0 / F::mul_add(rtol, y.abs().max(yn.abs()), atol);
                let (e5, e3) = (e5[l] * inv_sk, e3 * inv_sk);
                err5[l] = F::mul_add(e5, e5, err5[l]);
                err3[l] = F::mul_add(e3, e3, err3[l]);
            }
        }
        let mut err = [0.0; B];
        for l in 0..B {
            let mut deno = err5[l] + 0.01 * err3[l];
            if deno <= 0.0 {
                deno = 1.0;
            }
            err[l] = h[l].abs() * err5[l] * (1.0 / (N as f64 * deno)).sqrt();
        }
        err
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::{Dop853, Outcome};

    /// Van der Pol, `μ = 2`: nonlinear, with rejected steps at loose tolerances.
    struct Vdp;
    const MU: f64 = 2.0;
    fn vdp(y: &[f64; 2]) -> [f64; 2] {
        [y[1], MU * (1.0 - y[0] * y[0]) * y[1] - y[0]]
    }
    impl<const B: usize> LaneSystem<2, B> for Vdp {
        fn rhs(&self, y: &[[f64; B]; 2], d: &mut [[f64; B]; 2]) {
            for l in 0..B {
                let f = vdp(&[y[0][l], y[1][l]]);
                d[0][l] = f[0];
                d[1][l] = f[1];
            }
        }
    }

    /// Runs lane problems `(t0, y0, t_end, h_init)` through 3 lanes, refilling lanes as
    /// they finish, and returns each problem's outcome.
    fn through_lanes<F: Arith>(
        opts: OdeOptions,
        problems: &[(f64, [f64; 2], f64, f64)],
    ) -> Vec<Outcome<2>> {
        let mut lanes = Lanes::<2, 3, F>::new(opts).unwrap();
        let mut slot = [None; 3];
        let mut next = 0;
        let mut out = vec![None; problems.len()];
        let mut ev: [LaneEvent; 3] = std::array::from_fn(|_| LaneEvent::Idle);
        loop {
            for l in 0..3 {
                if slot[l].is_none() && next < problems.len() {
                    let (t0, y0, t1, h) = problems[next];
                    lanes.start(l, t0, &y0, t1, h).unwrap();
                    slot[l] = Some(next);
                    next += 1;
                }
            }
            if slot.iter().all(Option::is_none) {
                break;
            }
            lanes.step(&Vdp, &mut ev);
            for l in 0..3 {
                if let LaneEvent::Accepted { last: true } = ev[l] {
                    let p = slot[l].take().unwrap();
                    out[p] = Some(Outcome {
                        t: lanes.t(l),
                        y: lanes.y(l),
                        stats: lanes.stats(l),
                        stopped: false,
                        h_next: lanes.h_next(l),
                    });
                }
                assert!(!matches!(ev[l], LaneEvent::Failed(_)));
            }
        }
        out.into_iter().map(Option::unwrap).collect()
    }

    #[test]
    fn regress_lanes_match_scalar_bitwise() {
        lanes_match_scalar::<Plain>();
        lanes_match_scalar::<crate::ode::Fused>();
    }

    /// Lanes and the scalar integrator with the same rounding `F`: bitwise equal.
    fn lanes_match_scalar<F: Arith>() {
        for rtol in [1e-4, 1e-8, 1e-12] {
            let opts = OdeOptions {
                rtol,
                atol: rtol,
                ..OdeOptions::default()
            };
            let problems: Vec<(f64, [f64; 2], f64, f64)> = (0..8)
                .map(|n| {
                    let x = n as f64;
                    let (t0, t1) = if n % 3 == 2 {
                        (x, -1.5 - x)
                    } else {
                        (0.1 * x, 3.0 + 2.0 * x)
                    };
                    (
                        t0,
                        [2.0 - 0.3 * x, 0.1 * x],
                        t1,
                        if n % 2 == 0 { 0.0 } else { 1e-3 },
                    )
                })
                .collect();
            let lanes = through_lanes::<F>(opts, &problems);
            let mut rejected = 0;
            for (p, got) in problems.iter().zip(&lanes) {
                let f = |_t: f64, y: &[f64; 2], d: &mut [f64; 2]| *d = vdp(y);
                let solver = Dop853::new(OdeOptions {
                    h_init: p.3,
                    ..opts
                })
                .unwrap();
                let mut obs = |_: &crate::ode::Step<'_, 2>| crate::ode::Control::Continue;
                let want = solver
                    .integrate_with_arith::<F, _, _, 2>(&f, p.0, p.1, p.2, &mut obs)
                    .unwrap();
                assert_eq!(got.t, want.t);
                assert_eq!(
                    got.y.map(f64::to_bits),
                    want.y.map(f64::to_bits),
                    "rtol {rtol}"
                );
                assert_eq!(got.stats, want.stats);
                assert_eq!(got.h_next.to_bits(), want.h_next.to_bits());
                rejected += want.stats.rejected;
            }
            if rtol == 1e-4 {
                assert!(rejected > 0, "the loose tolerance exercises rejections");
            }
        }
    }

    #[test]
    fn analytic_lane_failures_are_per_lane() {
        let mut lanes = Lanes::<2, 2>::new(OdeOptions {
            max_steps: 5,
            ..OdeOptions::default()
        })
        .unwrap();
        assert!(matches!(
            lanes.start(0, 0.0, &[1.0, 0.0], 0.0, 0.0),
            Err(OdeError::InvalidSpan { .. })
        ));
        assert!(matches!(
            lanes.start(0, 0.0, &[f64::NAN, 0.0], 1.0, 0.0),
            Err(OdeError::NonFiniteState { .. })
        ));
        lanes.start(0, 0.0, &[2.0, 0.0], 1e3, 0.0).unwrap();
        lanes.start(1, 0.0, &[2.0, 0.0], 1e-3, 0.0).unwrap();
        let mut ev: [LaneEvent; 2] = std::array::from_fn(|_| LaneEvent::Idle);
        let mut events = Vec::new();
        while lanes.any_active() {
            lanes.step(&Vdp, &mut ev);
            events.push(ev.clone());
        }
        // lane 1 lands on its short span; lane 0 runs out of steps on its own
        assert!(
            events
                .iter()
                .any(|e| e[1] == LaneEvent::Accepted { last: true })
        );
        assert!(
            events
                .iter()
                .any(|e| matches!(e[0], LaneEvent::Failed(OdeError::TooManySteps { .. })))
        );
    }

    #[test]
    fn analytic_lane_step_limit_is_the_scalar_max_steps() {
        // Lane 0 limited to 7 steps, lane 1 to 1000 (it lands): the failure is the one
        // the scalar integrator with max_steps = 7 reports, t and h bitwise.
        let mut lanes = Lanes::<2, 2>::new(OdeOptions::default()).unwrap();
        lanes.start(0, 0.0, &[2.0, 0.0], 50.0, 0.0).unwrap();
        lanes.limit_steps(0, 7);
        lanes.start(1, 0.0, &[2.0, 0.0], 1.0, 0.0).unwrap();
        lanes.limit_steps(1, 1000);
        // (a limit can only be lowered: 10⁹ leaves lane 1 at 1000)
        lanes.limit_steps(1, 1_000_000_000);
        let mut ev: [LaneEvent; 2] = std::array::from_fn(|_| LaneEvent::Idle);
        let mut failed = None;
        let mut landed = false;
        while lanes.any_active() {
            lanes.step(&Vdp, &mut ev);
            if let LaneEvent::Failed(e) = &ev[0] {
                failed = Some(e.clone());
            }
            landed |= ev[1] == LaneEvent::Accepted { last: true };
        }
        let f = |_t: f64, y: &[f64; 2], d: &mut [f64; 2]| *d = vdp(y);
        let scalar = Dop853::new(OdeOptions {
            max_steps: 7,
            ..OdeOptions::default()
        })
        .unwrap()
        .integrate(&f, 0.0, [2.0, 0.0], 50.0)
        .unwrap_err();
        assert!(matches!(
            scalar,
            OdeError::TooManySteps { max_steps: 7, .. }
        ));
        assert_eq!(failed, Some(scalar));
        assert!(landed);
        assert!(lanes.stats(1).accepted < 1000);
    }

    #[test]
    fn analytic_lanes_cancel_every_active_lane_at_a_poll() {
        // Two long Van der Pol runs and an idle lane; the flag is set after the first
        // poll: the lanes step exactly CANCEL_POLL_STEPS times (the same steps as
        // `step`), then the next call cancels both active lanes where they are.
        use crate::ode::CANCEL_POLL_STEPS;
        use std::sync::atomic::{AtomicBool, Ordering};
        let opts = OdeOptions::default();
        let mut lanes = Lanes::<2, 3>::new(opts).unwrap();
        let mut plain = Lanes::<2, 3>::new(opts).unwrap();
        for l in [&mut lanes, &mut plain] {
            l.start(0, 0.0, &[2.0, 0.0], 1e6, 0.0).unwrap();
            l.start(2, 0.0, &[1.0, 0.5], 1e6, 0.0).unwrap();
        }
        let stop = AtomicBool::new(false);
        let mut ev: [LaneEvent; 3] = std::array::from_fn(|_| LaneEvent::Idle);
        let mut ev_plain = ev.clone();
        for n in 0..CANCEL_POLL_STEPS {
            lanes.step_cancellable(&Vdp, &mut ev, &stop);
            plain.step(&Vdp, &mut ev_plain);
            assert_eq!(ev, ev_plain, "step {n}");
            stop.store(true, Ordering::Relaxed);
        }
        assert_eq!(lanes.y(0), plain.y(0));
        lanes.step_cancellable(&Vdp, &mut ev, &stop);
        assert!(!lanes.any_active());
        assert_eq!(ev[1], LaneEvent::Idle);
        for l in [0, 2] {
            let st = plain.stats(l);
            assert_eq!(
                ev[l],
                LaneEvent::Failed(OdeError::Cancelled {
                    t: plain.t(l),
                    h: plain.lane[l].h,
                    steps: st.accepted + st.rejected,
                }),
                "lane {l}"
            );
            assert_eq!(st.accepted + st.rejected, CANCEL_POLL_STEPS);
        }
    }

    #[test]
    fn regress_start_lane_out_of_range() {
        // Was an index panic in Lanes::start.
        let mut lanes = Lanes::<2, 2>::new(OdeOptions::default()).unwrap();
        assert_eq!(
            lanes.start(2, 0.0, &[1.0, 0.0], 1.0, 0.0),
            Err(OdeError::InvalidLane { lane: 2, lanes: 2 })
        );
        assert!(!lanes.any_active());
        assert!(lanes.start(1, 0.0, &[1.0, 0.0], 1.0, 0.0).is_ok());
    }
}
