//! The variational system of the full equations and the segmented 6×6 monodromy.

use super::linalg::{IDENTITY6, Mat6, max_abs6, mul6, rescale6};
use super::{OrbitError, OrbitOptions};
use kirchhoff_dynamics::ode::{Control, Dop853, OdeError, OdeOptions, OdeStats, OdeSystem, Step};
use kirchhoff_dynamics::{Body, State};

/// The state and its fundamental matrix (row major): 6 + 36 equations,
/// `ẋ = f(x)`, `Φ̇ = J(x) Φ` with `J(x)δ` from [`Body::tangent`].
pub(crate) struct Tangent<'a> {
    pub(crate) body: &'a Body,
}

impl OdeSystem<42> for Tangent<'_> {
    #[inline]
    fn rhs(&self, _t: f64, y: &[f64; 42], dy: &mut [f64; 42]) {
        let x: State = [y[0], y[1], y[2], y[3], y[4], y[5]];
        let f = self.body.rhs(&x);
        dy[..6].copy_from_slice(&f);
        for c in 0..6 {
            let d = [
                y[6 + c],
                y[12 + c],
                y[18 + c],
                y[24 + c],
                y[30 + c],
                y[36 + c],
            ];
            let t = self.body.tangent(&x, &d);
            for r in 0..6 {
                dy[6 + 6 * r + c] = t[r];
            }
        }
    }
}

/// The ODE options of the orbit integrations.
pub(crate) fn ode_options(opts: &OrbitOptions) -> OdeOptions {
    OdeOptions {
        rtol: opts.rtol,
        atol: opts.rtol,
        max_steps: opts.max_steps,
        ..OdeOptions::default()
    }
}

/// The flow map over one period and its monodromy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Monodromy6 {
    /// `Φ(T)` divided by `e^{log_scale}` (row major; row = component of `δx(T)`).
    pub matrix: Mat6,
    /// The scale exponent (0 unless the product left `[1e-100, 1e100]`).
    pub log_scale: f64,
    /// `φ_T(x₀)`.
    pub end: State,
    /// Segments integrated.
    pub segments: u32,
    /// Work of all segments.
    pub stats: OdeStats,
}

impl Monodromy6 {
    /// `Φ(T)` itself; [`OrbitError::Overflow`] when it does not fit in `f64`.
    pub fn unscaled(&self) -> Result<Mat6, OrbitError> {
        if self.log_scale > 700.0 {
            return Err(OrbitError::Overflow(self.log_scale));
        }
        let s = self.log_scale.exp();
        let mut m = self.matrix;
        for v in m.iter_mut().flatten() {
            *v *= s;
        }
        Ok(m)
    }

    /// `Tr Φ(T)`.
    pub fn trace(&self) -> f64 {
        (0..6).map(|n| self.matrix[n][n]).sum::<f64>() * self.log_scale.exp()
    }
}

/// `φ_T(x₀)` and `Φ(T)` from the variational equations, in segments of bounded growth
/// (each from the identity, ending once an entry of its matrix exceeds
/// [`OrbitOptions::max_segment_growth`]; `Φ` is their product). The base orbit runs on
/// from segment to segment (no closed form to resynchronize with, unlike the planar
/// modes of the Floquet crate).
pub fn monodromy6(
    body: &Body,
    x0: &State,
    period: f64,
    opts: &OrbitOptions,
) -> Result<Monodromy6, OrbitError> {
    opts.validate()?;
    if !(period > 0.0 && period.is_finite()) {
        return Err(OrbitError::InvalidInput {
            name: "period",
            reason: format!("{period} (allowed: finite > 0)"),
        });
    }
    if !x0.iter().all(|v| v.is_finite()) {
        return Err(OrbitError::InvalidInput {
            name: "initial state",
            reason: format!("{x0:?} is not finite"),
        });
    }
    let sys = Tangent { body };
    let growth = opts.max_segment_growth;
    let mut ode = ode_options(opts);
    let (mut t, mut x) = (0.0, *x0);
    let (mut acc, mut log_scale) = (IDENTITY6, 0.0);
    let mut stats = OdeStats::default();
    let mut segments = 0u32;
    while t < period {
        let mut y = [0.0; 42];
        y[..6].copy_from_slice(&x);
        for n in 0..6 {
            y[6 + 7 * n] = 1.0;
        }
        let mut obs = |s: &Step<'_, 42>| {
            if s.y()[6..].iter().any(|v| v.abs() > growth) {
                Control::Stop
            } else {
                Control::Continue
            }
        };
        let used = stats.accepted + stats.rejected;
        if used >= opts.max_steps {
            return Err(OdeError::TooManySteps {
                t,
                h: ode.h_init,
                max_steps: opts.max_steps,
            }
            .into());
        }
        ode.max_steps = opts.max_steps - used;
        let out = Dop853::new(ode)?.integrate_with(&sys, t, y, period, &mut obs)?;
        stats += out.stats;
        segments += 1;
        let mut seg = [[0.0; 6]; 6];
        for r in 0..6 {
            seg[r].copy_from_slice(&out.y[6 + 6 * r..12 + 6 * r]);
        }
        acc = mul6(&seg, &acc);
        rescale6(&mut acc, &mut log_scale);
        x.copy_from_slice(&out.y[..6]);
        t = if out.stopped && out.t < period {
            out.t
        } else {
            period
        };
        ode.h_init = out.h_next;
    }
    if !(acc.iter().flatten().all(|v| v.is_finite()) && max_abs6(&acc) > 0.0) {
        return Err(OrbitError::Overflow(log_scale));
    }
    Ok(Monodromy6 {
        matrix: acc,
        log_scale,
        end: x,
        segments,
        stats,
    })
}
