//! Brackets of stability changes from a mode's sorted samples, including windows that
//! open and close between two samples (found at local extrema of `Tr C` near a level).

use super::Sample;
use kirchhoff_floquet::FloquetOptions;

/// `Tr C − level` of a row (±inf for an overflowed trace, whose sign is still right).
fn excess(row: &Sample, level: f64) -> f64 {
    row.trace.map_or(f64::NAN, |t| t - level)
}

/// A search for the extreme of `Tr C` in `[a, b]` (the maximum if `maximize`) by Brent's
/// method (parabolic interpolation safeguarded by golden sections; Brent, *Algorithms for
/// Minimization without Derivatives*, 1973, ch. 5, `localmin`), located to `1e-7` of the
/// bracket's width: near a separatrix the samples, and so the brackets, are log-spaced in
/// the distance to the end, and the width is the scale on which `Tr C` varies there. The
/// search stops as soon as `Tr C` passes `target` (above it if `maximize`, below
/// otherwise): that point already splits the bracket into two sign changes.
///
/// A state machine that asks for one value of `Tr C` at a time ([`Extreme::step`],
/// [`Extreme::tell`]), so that the zone finder advances all its searches together and
/// evaluates their points in one batch of the SIMD lanes.
#[derive(Clone, Debug)]
pub(super) struct Extreme {
    sign: f64,
    target: f64,
    tol: f64,
    a: f64,
    b: f64,
    x: f64,
    w: f64,
    v: f64,
    fx: f64,
    fw: f64,
    fv: f64,
    d: f64,
    e: f64,
    /// The point asked for and not yet told (`None` before the first value).
    asked: Option<f64>,
    /// Whether `x`'s value is known.
    started: bool,
    iterations: u32,
    result: Option<Option<(f64, f64)>>,
}

/// What [`Extreme::step`] asks for.
pub(super) enum ExtremeStep {
    /// Evaluate `Tr C` here and pass it to [`Extreme::tell`].
    Evaluate(f64),
    /// The search has ended: the extreme's `(r, Tr C)`, or `None` if an evaluation failed.
    Done(Option<(f64, f64)>),
}

impl Extreme {
    pub(super) fn new((a, b): (f64, f64), maximize: bool, target: f64) -> Self {
        let tol = 1e-7 * (b - a).abs() + f64::EPSILON * b.abs();
        let (a, b) = (a.min(b), a.max(b));
        let golden = 0.5 * (3.0 - 5f64.sqrt());
        let x = a + golden * (b - a);
        Extreme {
            sign: if maximize { -1.0 } else { 1.0 },
            target,
            tol,
            a,
            b,
            x,
            w: x,
            v: x,
            fx: f64::NAN,
            fw: f64::NAN,
            fv: f64::NAN,
            d: 0.0,
            e: 0.0,
            asked: None,
            started: false,
            iterations: 0,
            result: None,
        }
    }

    fn finish(&mut self, r: Option<(f64, f64)>) -> ExtremeStep {
        self.result = Some(r);
        ExtremeStep::Done(r)
    }

    /// The next point to evaluate, or the result. Calling it again before
    /// [`Extreme::tell`] asks for the same point.
    pub(super) fn step(&mut self) -> ExtremeStep {
        if let Some(r) = self.result {
            return ExtremeStep::Done(r);
        }
        if let Some(u) = self.asked {
            return ExtremeStep::Evaluate(u);
        }
        if !self.started {
            self.asked = Some(self.x);
            return ExtremeStep::Evaluate(self.x);
        }
        let (sign, tol) = (self.sign, self.tol);
        let done = Some((self.x, sign * self.fx));
        // (200 iterations at most, then the best point so far)
        if self.iterations >= 200 || self.fx < sign * self.target {
            return self.finish(done);
        }
        let Extreme {
            a,
            b,
            x,
            w,
            v,
            fx,
            fw,
            fv,
            d,
            e,
            ..
        } = self;
        let m = 0.5 * (*a + *b);
        let t2 = 2.0 * tol;
        if (*x - m).abs() <= t2 - 0.5 * (*b - *a) {
            return self.finish(done);
        }
        let mut parabolic = false;
        if e.abs() > tol {
            let r = (*x - *w) * (*fx - *fv);
            let q = (*x - *v) * (*fx - *fw);
            let mut p = (*x - *v) * q - (*x - *w) * r;
            let mut q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            } else {
                q = -q;
            }
            let r = *e;
            *e = *d;
            if p.abs() < (0.5 * q * r).abs() && p > q * (*a - *x) && p < q * (*b - *x) {
                *d = p / q;
                let u = *x + *d;
                if u - *a < t2 || *b - u < t2 {
                    *d = if *x < m { tol } else { -tol };
                }
                parabolic = true;
            }
        }
        if !parabolic {
            *e = if *x < m { *b - *x } else { *a - *x };
            *d = 0.5 * (3.0 - 5f64.sqrt()) * *e;
        }
        let u = *x + if d.abs() >= tol { *d } else { tol.copysign(*d) };
        self.asked = Some(u);
        ExtremeStep::Evaluate(u)
    }

    /// `Tr C` at the point [`Extreme::step`] asked for (`None`: the evaluation failed,
    /// which ends the search without a result).
    pub(super) fn tell(&mut self, trace: Option<f64>) {
        let Some(u) = self.asked.take() else {
            debug_assert!(false, "tell without a point asked for");
            return;
        };
        let Some(t) = trace else {
            self.result = Some(None);
            return;
        };
        let fu = self.sign * t;
        if !self.started {
            self.started = true;
            (self.fx, self.fw, self.fv) = (fu, fu, fu);
            return;
        }
        self.iterations += 1;
        let Extreme {
            a,
            b,
            x,
            w,
            v,
            fx,
            fw,
            fv,
            ..
        } = self;
        if fu <= *fx {
            if u < *x {
                *b = *x;
            } else {
                *a = *x;
            }
            (*v, *fv, *w, *fw, *x, *fx) = (*w, *fw, *x, *fx, u, fu);
        } else {
            if u < *x {
                *a = u;
            } else {
                *b = u;
            }
            if fu <= *fw || *w == *x {
                (*v, *fv, *w, *fw) = (*w, *fw, u, fu);
            } else if fu <= *fv || *v == *x || *v == *w {
                (*v, *fv) = (u, fu);
            }
        }
    }
}

/// A search between three samples for a window that opens and closes between them: the
/// extreme of `Tr C` in `[lo, hi]`, which is a window of `level` if it passes `target`.
#[derive(Clone, Copy, Debug)]
pub(super) struct Candidate {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) level: f64,
    pub(super) maximize: bool,
    pub(super) target: f64,
}

impl Candidate {
    /// Its search.
    pub(super) fn search(&self) -> Extreme {
        Extreme::new((self.lo, self.hi), self.maximize, self.target)
    }

    /// The two brackets `(lo, x, level)`, `(x, hi, level)` if the extreme `(x, Tr C)`
    /// passes the target (a touch within the integration noise is a tangency, not a
    /// window).
    pub(super) fn brackets(&self, extreme: Option<(f64, f64)>) -> Option<[(f64, f64, f64); 2]> {
        let (x, fx) = extreme?;
        let passed = if self.maximize {
            fx > self.target
        } else {
            fx < self.target
        };
        passed.then_some([(self.lo, x, self.level), (x, self.hi, self.level)])
    }
}

/// Brackets `(lo, hi, level)` of stability changes of one mode from its sorted samples
/// (sign changes of `Tr C − level`), and the searches for windows that open and close
/// between two samples (at local extrema of `Tr C` close to a level), in the order the
/// zone finder appends their brackets: finish with [`finish_brackets`].
pub(super) fn brackets(
    rows: &[&Sample],
    opts: &FloquetOptions,
) -> (Vec<(f64, f64, f64)>, Vec<Candidate>) {
    let mut out = vec![];
    // samples within their trace uncertainty of a level carry no sign: bracket between
    // the nearest samples on either side that do
    for level in [3.0, -1.0] {
        let signed: Vec<(f64, f64)> = rows
            .iter()
            .map(|r| (r.ratio, excess(r, level), r.trace_tol.unwrap_or(0.0)))
            .filter(|&(_, x, tol)| !x.is_nan() && x.abs() > tol)
            .map(|(r, x, _)| (r, x))
            .collect();
        for w in signed.windows(2) {
            if w[0].1.signum() != w[1].1.signum() {
                out.push((w[0].0, w[1].0, level));
            }
        }
    }
    // local extrema near a level: the trace may cross and come back between samples
    let mut candidates = vec![];
    for w in rows.windows(3) {
        let noise = w
            .iter()
            .map(|r| r.trace_tol.unwrap_or(0.0))
            .fold(1e3 * opts.rtol, f64::max);
        let t: Vec<f64> = w.iter().map(|r| r.trace.unwrap_or(f64::NAN)).collect();
        if t.iter().any(|x| !x.is_finite()) {
            continue;
        }
        let (lo, hi) = (w[0].ratio, w[2].ratio);
        let mut push = |level: f64, maximize: bool, target: f64| {
            candidates.push(Candidate {
                lo,
                hi,
                level,
                maximize,
                target,
            })
        };
        let (peak, dip) = (t[1] >= t[0] && t[1] >= t[2], t[1] <= t[0] && t[1] <= t[2]);
        // (a sample within the noise of the level is marginal: nothing to search)
        if peak && t[1] < 3.0 - noise && t[1] > 3.0 - 0.5 {
            push(3.0, true, 3.0 + noise);
        }
        if dip && t[1] > -1.0 + noise && t[1] < -1.0 + 0.5 {
            push(-1.0, false, -1.0 - noise);
        }
        // and the mirror images: a brief return to stability inside an unstable stretch
        if dip && t[1] > 3.0 + noise && t[1] < 3.0 + 0.5 {
            push(3.0, false, 3.0 - noise);
        }
        if peak && t[1] < -1.0 - noise && t[1] > -1.0 - 0.5 {
            push(-1.0, true, -1.0 + noise);
        }
    }
    (out, candidates)
}

/// The brackets of one mode: its sign-change brackets, then those of the candidates
/// whose extreme passed the target, in candidate order, sorted by their lower end and
/// without duplicates.
pub(super) fn finish_brackets(
    mut out: Vec<(f64, f64, f64)>,
    candidates: &[Candidate],
    extremes: &[Option<(f64, f64)>],
) -> Vec<(f64, f64, f64)> {
    for (c, &x) in candidates.iter().zip(extremes) {
        if let Some(b) = c.brackets(x) {
            out.extend(b);
        }
    }
    out.sort_by(|p, q| p.0.total_cmp(&q.0));
    out.dedup();
    out
}
