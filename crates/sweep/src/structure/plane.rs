//! A plane of bodies: two of `b/a`, `c/b`, `ρs/ρf` over ranges, the others the base
//! body's; mapped to the unit square (log-spaced for the density ratio).

use crate::continuation::trace::Z;
use kirchhoff_dynamics::{Body, DynamicsError, Ellipsoid};

/// A coordinate of the plane.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Axis {
    /// `b/a` (`a` the base body's).
    BOverA,
    /// `c/b`.
    COverB,
    /// `ρs/ρf` (`ρf` the base body's), on a log scale.
    DensityRatio,
}

impl Axis {
    /// `b_over_a`, `c_over_b`, `density_ratio` (the spec's and the tables' names).
    pub fn as_str(&self) -> &'static str {
        match self {
            Axis::BOverA => "b_over_a",
            Axis::COverB => "c_over_b",
            Axis::DensityRatio => "density_ratio",
        }
    }

    /// The axis named `s` ([`Axis::as_str`]).
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "b_over_a" => Some(Axis::BOverA),
            "c_over_b" => Some(Axis::COverB),
            "density_ratio" => Some(Axis::DensityRatio),
            _ => None,
        }
    }

    fn log(&self) -> bool {
        *self == Axis::DensityRatio
    }
}

/// Two axes over ranges, through a base body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// The base body: what the axes do not set.
    pub base: Ellipsoid,
    /// The axes `(q1, q2)`.
    pub axes: [Axis; 2],
    /// Their ranges `[lo, hi]`.
    pub ranges: [(f64, f64); 2],
}

impl Plane {
    /// The paper's shape plane: `b/a, c/b ∈ [0.04, 0.98]` at the paper's density (the
    /// default atlas grid's ranges).
    pub fn shape_default() -> Self {
        Plane {
            base: Ellipsoid::PAPER,
            axes: [Axis::BOverA, Axis::COverB],
            ranges: [(0.04, 0.98), (0.04, 0.98)],
        }
    }

    /// Checks the axes and ranges: two different axes, finite ranges with `lo < hi`,
    /// `0 < lo` and, for `b/a`, `c/b`, `hi < 1` (every body has `a > b > c`).
    pub fn validate(&self) -> crate::Result<()> {
        let bad = |message: String| crate::SweepError::Argument {
            name: "structure",
            message,
        };
        if self.axes[0] == self.axes[1] {
            return Err(bad(format!(
                "axes = [{0}, {0}]: give two different axes",
                self.axes[0].as_str()
            )));
        }
        for (axis, (lo, hi)) in self.axes.iter().zip(self.ranges) {
            let top = if axis.log() { f64::INFINITY } else { 1.0 };
            if !(lo > 0.0 && lo < hi && hi < top && hi.is_finite()) {
                return Err(bad(format!(
                    "{} range [{lo}, {hi}]: must satisfy 0 < lo < hi{}",
                    axis.as_str(),
                    if axis.log() { "" } else { " < 1" }
                )));
            }
        }
        Ok(())
    }

    fn coord(&self, k: usize, u: f64) -> f64 {
        let (lo, hi) = self.ranges[k];
        if self.axes[k].log() {
            (lo.ln() + u * (hi.ln() - lo.ln())).exp()
        } else {
            lo + u * (hi - lo)
        }
    }

    fn unit(&self, k: usize, v: f64) -> f64 {
        let (lo, hi) = self.ranges[k];
        if self.axes[k].log() {
            (v.ln() - lo.ln()) / (hi.ln() - lo.ln())
        } else {
            (v - lo) / (hi - lo)
        }
    }

    /// The plane's coordinates of the unit-square point `z`.
    pub fn q(&self, z: Z) -> [f64; 2] {
        [self.coord(0, z[0]), self.coord(1, z[1])]
    }

    /// The unit-square point of `q`.
    pub fn z(&self, q: [f64; 2]) -> Z {
        [self.unit(0, q[0]), self.unit(1, q[1])]
    }

    /// The ellipsoid at `q`: `b = a·(b/a)` first, then `c = b·(c/b)`, `ρs = ρf·(ρs/ρf)`.
    pub fn ellipsoid(&self, q: [f64; 2]) -> Ellipsoid {
        let mut e = self.base;
        let value = |axis: Axis| self.axes.iter().position(|&a| a == axis).map(|k| q[k]);
        if let Some(v) = value(Axis::BOverA) {
            e.b = e.a * v;
        }
        if let Some(v) = value(Axis::COverB) {
            e.c = e.b * v;
        }
        if let Some(v) = value(Axis::DensityRatio) {
            e.rho_s = e.rho_f * v;
        }
        e
    }

    /// The body at `q`.
    pub fn body(&self, q: [f64; 2]) -> Result<Body, DynamicsError> {
        Body::ellipsoid(self.ellipsoid(q))
    }
}
