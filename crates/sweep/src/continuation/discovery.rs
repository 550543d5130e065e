//! The mapped coordinates of a mode's `(p, r)` plane, the boundary function on them, and
//! the discovery grid whose sign changes seed the curves.
//!
//! `P ∈ [0, 1]` is the family parameter, linear in `p` or in `ln p`. `X ∈ [0, 1]` is the
//! position in the mode's existence range `(lo(p), hi(p))` at that `p`: log-spaced in the
//! distance `d` to each end over `[0, A]` and `[1 − A, 1]` (from `d_min = end_min · end`,
//! or `end_min ·` width for an end at 0, at `X = 0` to 5 % of the width at `X = A`), and
//! uniform in between, as [`crate::plan::existence_grid`] samples a zone map. The map
//! follows the moving ends `2M_i(p)`, so the existence limits are the edges `X = 0, 1`
//! and the windows that accumulate at a separatrix are evenly spread in `X`. It extends
//! smoothly beyond `[0, 1]` in `X` (still inside the range), which the stencils use.

use super::trace::Z;
use super::{BodyFamily, CurveOptions};
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_floquet::FloquetOptions;
use kirchhoff_floquet::boundary::trace_minus;
use std::cell::RefCell;

/// The family parameter as the unit coordinate `P`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamMap {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
    /// In `ln p`.
    pub log: bool,
}

impl ParamMap {
    /// From a family.
    pub fn of(family: &dyn BodyFamily) -> Self {
        let (lo, hi) = family.range();
        Self {
            lo,
            hi,
            log: family.log_scale(),
        }
    }

    /// `p` at `P`.
    pub fn p(&self, u: f64) -> f64 {
        if self.log {
            (self.lo.ln() + u * (self.hi.ln() - self.lo.ln())).exp()
        } else {
            self.lo + u * (self.hi - self.lo)
        }
    }

    /// `P` at `p`.
    pub fn u(&self, p: f64) -> f64 {
        if self.log {
            (p.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (p - self.lo) / (self.hi - self.lo)
        }
    }

    /// `dp/dP` at `P`.
    pub fn dp_du(&self, u: f64) -> f64 {
        if self.log {
            self.p(u) * (self.hi.ln() - self.lo.ln())
        } else {
            self.hi - self.lo
        }
    }
}

/// The mapped coordinate `X` of an existence range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RangeMap {
    /// Uniform points in the middle.
    pub n: usize,
    /// Log-spaced points near each end.
    pub end_points: usize,
    /// Closest relative distance to an end.
    pub end_min: f64,
}

impl RangeMap {
    /// From the options.
    pub fn of(opts: &CurveOptions) -> Self {
        Self {
            n: opts.discovery_r,
            end_points: opts.end_points,
            end_min: opts.end_min,
        }
    }

    /// Grid spacing in `X`: the grid is `X_k = k · step`, `k = 0 ..= n + 2·end_points`.
    pub fn step(&self) -> f64 {
        1.0 / (self.n + 2 * self.end_points) as f64
    }

    /// Number of grid nodes.
    pub fn nodes(&self) -> usize {
        self.n + 2 * self.end_points + 1
    }

    /// Width `A` of each log band.
    pub fn band(&self) -> f64 {
        self.end_points as f64 * self.step()
    }

    fn ends(&self, (lo, hi): (f64, f64)) -> (f64, f64, f64) {
        let w = hi - lo;
        let d_band = 0.05 * w;
        let d_lo = (self.end_min * if lo > 0.0 { lo } else { w }).min(d_band);
        let d_hi = (self.end_min * hi).min(d_band);
        (d_band, d_lo, d_hi)
    }

    /// `r` and `dr/dX` at `X` in the range `(lo, hi)`.
    pub fn r(&self, range: (f64, f64), x: f64) -> (f64, f64) {
        let (lo, hi) = range;
        let w = hi - lo;
        let a = self.band();
        let (d_band, d_lo, d_hi) = self.ends(range);
        if x < a {
            let k = (d_band / d_lo).ln() / a;
            let d = d_lo * (k * x).exp();
            (lo + d, k * d)
        } else if x > 1.0 - a {
            let k = (d_band / d_hi).ln() / a;
            let d = d_hi * (k * (1.0 - x)).exp();
            (hi - d, k * d)
        } else {
            let s = (w - 2.0 * d_band) / (1.0 - 2.0 * a);
            (lo + d_band + s * (x - a), s)
        }
    }

    /// `X` of `r` in the range (the inverse of [`RangeMap::r`]).
    pub fn x(&self, range: (f64, f64), r: f64) -> f64 {
        let (lo, hi) = range;
        let w = hi - lo;
        let a = self.band();
        let (d_band, d_lo, d_hi) = self.ends(range);
        if r - lo < d_band {
            let k = (d_band / d_lo).ln() / a;
            ((r - lo) / d_lo).ln() / k
        } else if hi - r < d_band {
            let k = (d_band / d_hi).ln() / a;
            1.0 - ((hi - r) / d_hi).ln() / k
        } else {
            a + (r - lo - d_band) * (1.0 - 2.0 * a) / (w - 2.0 * d_band)
        }
    }
}

/// `g = Tr C − level` of one mode on the unit square, at one Floquet tolerance, with the
/// last few bodies kept (the stencils revisit the same `P`; building an ellipsoid's body
/// is cheap now, a few µs, but a clone is cheaper still).
pub struct ModeField<'a> {
    /// The family.
    pub family: &'a dyn BodyFamily,
    /// The mode.
    pub mode: Mode,
    /// 3 or −1.
    pub level: f64,
    /// `P`.
    pub param: ParamMap,
    /// `X`.
    pub range: RangeMap,
    /// Floquet options of every evaluation.
    pub opts: FloquetOptions,
    cache: RefCell<Vec<(u64, Body)>>,
}

impl<'a> ModeField<'a> {
    /// The field of `mode` at `level`, evaluated at tolerance `rtol`.
    pub fn new(
        family: &'a dyn BodyFamily,
        mode: Mode,
        level: f64,
        opts: &CurveOptions,
        rtol: f64,
    ) -> Self {
        Self {
            family,
            mode,
            level,
            param: ParamMap::of(family),
            range: RangeMap::of(opts),
            opts: FloquetOptions::with_rtol(rtol),
            cache: RefCell::new(Vec::new()),
        }
    }

    /// The body at `P` (cached).
    pub fn body(&self, u: f64) -> Option<Body> {
        let key = u.to_bits();
        if let Some((_, b)) = self.cache.borrow().iter().find(|(k, _)| *k == key) {
            return Some(b.clone());
        }
        let b = self.family.body(self.param.p(u)).ok()?;
        let mut c = self.cache.borrow_mut();
        if c.len() >= 8 {
            c.remove(0);
        }
        c.push((key, b.clone()));
        Some(b)
    }

    /// `(p, r, dr/dX)` at `z`.
    pub fn physical(&self, z: Z) -> Option<(f64, f64, f64)> {
        let body = self.body(z[0])?;
        let (lo, hi) = self.mode.existence(&body);
        if hi <= lo {
            return None;
        }
        let (r, dr) = self.range.r((lo, hi), z[1]);
        Some((self.param.p(z[0]), r, dr))
    }

    /// `g` at `z` (`None` where the mode does not exist or the evaluation fails).
    pub fn g(&self, z: Z) -> Option<f64> {
        let body = self.body(z[0])?;
        let (lo, hi) = self.mode.existence(&body);
        if hi <= lo {
            return None;
        }
        let (r, _) = self.range.r((lo, hi), z[1]);
        if !(r > lo && r < hi) {
            return None;
        }
        trace_minus(&body, self.mode, r, self.level, &self.opts)
            .ok()
            .filter(|g| g.is_finite() && g.abs() < f64::MAX)
    }
}

/// A seed of a curve: a root of `g` on a grid line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seed {
    /// Position.
    pub z: Z,
    /// The grid line: `(0, j)` the column `P_j`, `(1, k)` the row `X_k`.
    pub line: (usize, usize),
}

/// Samples of `Tr C` and its uncertainty on one column, `NaN` where it failed.
pub type Column = Vec<(f64, f64)>;

/// Brackets of sign changes of `g = value − level` along one line of samples (samples
/// within their uncertainty of the level carry no sign) and the local extrema close to
/// the level, where a narrow window may open between two samples: `(a, b, extreme)`
/// index pairs, with `extreme` true for the latter.
pub fn brackets(samples: &[(f64, f64)], level: f64) -> Vec<(usize, usize, bool)> {
    let signed: Vec<(usize, f64)> = samples
        .iter()
        .enumerate()
        .map(|(k, &(t, tol))| (k, t - level, tol))
        .filter(|&(_, g, tol)| g.is_finite() && g.abs() > tol)
        .map(|(k, g, _)| (k, g))
        .collect();
    let mut out: Vec<(usize, usize, bool)> = signed
        .windows(2)
        .filter(|w| w[0].1.signum() != w[1].1.signum())
        .map(|w| (w[0].0, w[1].0, false))
        .collect();
    for k in 1..samples.len().saturating_sub(1) {
        let g: Vec<f64> = (k - 1..=k + 1).map(|i| samples[i].0 - level).collect();
        if g.iter().any(|x| !x.is_finite()) {
            continue;
        }
        let same = g.iter().all(|x| x.signum() == g[1].signum());
        let extreme = (g[1] >= g[0] && g[1] >= g[2] && g[1] < 0.0)
            || (g[1] <= g[0] && g[1] <= g[2] && g[1] > 0.0);
        if same && extreme && g[1].abs() < 0.5 {
            out.push((k - 1, k + 1, true));
        }
    }
    out
}
