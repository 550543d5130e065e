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
    mut a: f64,
    mut fa: f64,
    mut b: f64,
    mut fb: f64,
    tol: f64,
) -> Result<Root, E> {
    let done = |x: f64, bracket: f64, evaluations: u32| {
        Ok(Root {
            x,
            bracket,
            evaluations,
        })
    };
    if fb == 0.0 {
        return done(b, 0.0, 0);
    }
    if fa == 0.0 {
        return done(a, 0.0, 0);
    }
    let (mut c, mut fc) = (b, fb);
    let (mut d, mut e) = (b - a, b - a);
    let mut evaluations = 0;
    for _ in 0..200 {
        if (fb > 0.0) == (fc > 0.0) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * tol;
        let xm = 0.5 * (c - b);
        if fb == 0.0 {
            return done(b, 0.0, evaluations);
        }
        if xm.abs() <= tol1 {
            return done(b, (c - b).abs(), evaluations);
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * xm * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * xm * q - (tol1 * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol1 {
            d
        } else {
            tol1.max(f64::MIN_POSITIVE).copysign(xm)
        };
        fb = f(b)?;
        evaluations += 1;
    }
    done(b, (c - b).abs(), evaluations)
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
