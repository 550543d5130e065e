//! Brent's root finder (R. P. Brent, *Algorithms for Minimization without Derivatives*,
//! 1973, ch. 4; in the form of Press et al., *Numerical Recipes*, §9.3): inverse quadratic
//! and secant steps safeguarded by bisection. Shared by the event locator of
//! [`crate::ode`] and the stability-boundary search of the Floquet crate.

/// A located root.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Root {
    /// The root estimate (the bracket end with the smaller `|f|`).
    pub x: f64,
    /// Width of the final bracket (0 when `f(x) = 0` exactly).
    pub bracket: f64,
    /// Evaluations of `f` made here (not counting `fa`, `fb`).
    pub evaluations: u32,
}

/// Finds a root of `f` in `[a, b]` given `fa = f(a)`, `fb = f(b)` of opposite signs (or
/// one of them zero), to a bracket of `4 ε |x| + tol`. `f` may fail; the error is
/// returned as is.
pub fn brent<E>(
    mut f: impl FnMut(f64) -> Result<f64, E>,
    a: f64,
    fa: f64,
    b: f64,
    fb: f64,
    tol: f64,
) -> Result<Root, E> {
    let mut s = Brent::new(a, fa, b, fb, tol);
    loop {
        match s.step() {
            BrentStep::Evaluate(x) => s.tell(f(x)?),
            BrentStep::Done(root) => return Ok(root),
        }
    }
}

/// What [`Brent::step`] asks for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BrentStep {
    /// Evaluate `f` here and pass the value to [`Brent::tell`].
    Evaluate(f64),
    /// The search has ended.
    Done(Root),
}

/// [`brent`] as a state machine that asks for one value of `f` at a time, so that many
/// searches can advance together and have their points evaluated in one batch (SIMD
/// lanes); the iterates are bitwise those of [`brent`] (which runs on it).
#[derive(Clone, Debug)]
pub struct Brent {
    a: f64,
    fa: f64,
    b: f64,
    fb: f64,
    c: f64,
    fc: f64,
    d: f64,
    e: f64,
    tol: f64,
    evaluations: u32,
    /// Set once the search has ended.
    done: Option<Root>,
    /// Whether the last point asked for awaits its value.
    waiting: bool,
}

impl Brent {
    /// A search in `[a, b]` with `fa = f(a)`, `fb = f(b)` of opposite signs (or one of them
    /// zero), to a bracket of `4 ε |x| + tol`.
    pub fn new(a: f64, fa: f64, b: f64, fb: f64, tol: f64) -> Self {
        let root = |x| Root {
            x,
            bracket: 0.0,
            evaluations: 0,
        };
        let done = if fb == 0.0 {
            Some(root(b))
        } else if fa == 0.0 {
            Some(root(a))
        } else {
            None
        };
        Brent {
            a,
            fa,
            b,
            fb,
            c: b,
            fc: fb,
            d: b - a,
            e: b - a,
            tol,
            evaluations: 0,
            done,
            waiting: false,
        }
    }

    /// The next point to evaluate, or the root (at most 200 evaluations: then the last
    /// iterate). Calling it again before [`Brent::tell`] asks for the same point.
    pub fn step(&mut self) -> BrentStep {
        if let Some(r) = self.done {
            return BrentStep::Done(r);
        }
        if self.waiting {
            return BrentStep::Evaluate(self.b);
        }
        let done = |x: f64, bracket: f64, evaluations: u32| Root {
            x,
            bracket,
            evaluations,
        };
        if self.evaluations >= 200 {
            let r = done(self.b, (self.c - self.b).abs(), self.evaluations);
            self.done = Some(r);
            return BrentStep::Done(r);
        }
        let Brent {
            a,
            fa,
            b,
            fb,
            c,
            fc,
            d,
            e,
            tol,
            evaluations,
            ..
        } = self;
        let (tol, evaluations) = (*tol, *evaluations);
        if (*fb > 0.0) == (*fc > 0.0) {
            *c = *a;
            *fc = *fa;
            *d = *b - *a;
            *e = *d;
        }
        if fc.abs() < fb.abs() {
            *a = *b;
            *b = *c;
            *c = *a;
            *fa = *fb;
            *fb = *fc;
            *fc = *fa;
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * tol;
        let xm = 0.5 * (*c - *b);
        if *fb == 0.0 {
            let r = done(*b, 0.0, evaluations);
            self.done = Some(r);
            return BrentStep::Done(r);
        }
        if xm.abs() <= tol1 {
            let r = done(*b, (*c - *b).abs(), evaluations);
            self.done = Some(r);
            return BrentStep::Done(r);
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            let s = *fb / *fa;
            let (mut p, mut q);
            if *a == *c {
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                let qq = *fa / *fc;
                let r = *fb / *fc;
                p = s * (2.0 * xm * qq * (qq - r) - (*b - *a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * xm * q - (tol1 * q).abs()).min((*e * q).abs()) {
                *e = *d;
                *d = p / q;
            } else {
                *d = xm;
                *e = *d;
            }
        } else {
            *d = xm;
            *e = *d;
        }
        *a = *b;
        *fa = *fb;
        *b += if d.abs() > tol1 {
            *d
        } else {
            tol1.max(f64::MIN_POSITIVE).copysign(xm)
        };
        self.waiting = true;
        BrentStep::Evaluate(self.b)
    }

    /// The value of `f` at the point [`Brent::step`] asked for.
    pub fn tell(&mut self, fx: f64) {
        debug_assert!(self.waiting, "tell without a point asked for");
        self.fb = fx;
        self.evaluations += 1;
        self.waiting = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::convert::Infallible;

    #[test]
    fn analytic_roots() {
        let f = |x: f64| Ok::<f64, Infallible>(x * x - 2.0);
        let r = brent(f, 0.0, -2.0, 2.0, 2.0, 0.0).unwrap();
        assert!((r.x - 2f64.sqrt()).abs() <= 4.0 * f64::EPSILON * 2f64.sqrt());
        assert!(r.evaluations < 20);
        let g = |x: f64| Ok::<f64, Infallible>(x.cos() - x);
        let r = brent(g, 0.0, 1.0, 1.0, 1f64.cos() - 1.0, 1e-6).unwrap();
        assert!((r.x - 0.739_085_133_215_160_6).abs() < 1e-6);
        // an error from f is passed through
        let h = |_x: f64| Err::<f64, &str>("no");
        assert_eq!(brent(h, 0.0, -1.0, 1.0, 1.0, 0.0), Err("no"));
    }
}
