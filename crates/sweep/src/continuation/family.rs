//! One-parameter families of bodies `p ↦ Body(p)` and the committed defaults of the atlas.

use kirchhoff_dynamics::{Body, DynamicsError, Ellipsoid};
use kirchhoff_floquet::orbit::BodyScales;

/// A one-parameter family of bodies. Implementations must be cheap to call from many
/// threads (the tracer builds a body at every point it evaluates).
pub trait BodyFamily: Sync {
    /// The body at parameter `p`.
    fn body(&self, p: f64) -> Result<Body, DynamicsError>;
    /// The traced parameter range `[lo, hi]` (inside the family's open range, if any).
    fn range(&self) -> (f64, f64);
    /// Whether `p` is sampled and stepped in `ln p` (e.g. a density ratio).
    fn log_scale(&self) -> bool;
    /// A short name for tables and figures, e.g. `b`, `rho_ratio`.
    fn label(&self) -> String;
    /// What degenerates at each end of the range (`[at lo, at hi]`), if the range stops
    /// short of a limit body (a spheroid, a disk); `None` for an end that is not a limit.
    fn end_limits(&self) -> [Option<EndLimit>; 2] {
        [None, None]
    }
    /// The solid mass `M_s` at `p`, if the body has one (for `r / M_s`).
    fn solid_mass(&self, p: f64) -> Option<f64> {
        self.body(p).ok()?.solid_mass()
    }
    /// The factor from this family's `r` at `p` to the physical `r`: 1 for a family of
    /// physical bodies, `m = M_max/M_max°` for the unit bodies [`UnitBodies`] the tracer
    /// works on (a tolerance given in physical `r` is divided by it).
    fn r_scale(&self, _p: f64) -> f64 {
        1.0
    }
}

/// A family seen through its unit bodies (`kirchhoff_floquet::orbit::BodyScales`): at
/// every `p` the body `(M/m, I/i, S/√(m i))` with `m = M_max/M_max°`, `i = I_max/I_max°`
/// relative to the paper's body, whose motions are those of the body up to units (`r =
/// m r̂`, times `√i t̂`, the same multipliers and `Tr C`). Scaling a family's densities
/// by a power of 2 leaves its unit bodies bitwise the same, and size scaling leaves them
/// the same up to rounding, so every constant of the tracer (steps, tolerances in `r`,
/// thresholds) is relative to each body's scale; the paper's body is its own unit body.
pub struct UnitBodies<'a> {
    /// The family of physical bodies.
    pub inner: &'a dyn BodyFamily,
}

impl UnitBodies<'_> {
    /// The scales `(m, i)` of the physical body at `p`.
    fn scales(&self, p: f64) -> Result<(Body, BodyScales), DynamicsError> {
        let b = self.inner.body(p)?;
        let s = BodyScales::of(&b);
        Ok((b, s))
    }
}

/// The unit body of `b` (see [`UnitBodies`]): `(M/m, I/i, S/√(m i))` and its scales.
pub fn unit_body(b: &Body) -> Result<(Body, BodyScales), DynamicsError> {
    let s = BodyScales::of(b);
    let div = |t: &[[f64; 3]; 3], d: f64| t.map(|row| row.map(|v| v / d));
    let unit = Body::from_tensors(
        div(b.m(), s.mass),
        div(b.i(), s.inertia),
        div(b.s(), (s.mass * s.inertia).sqrt()),
    )?;
    Ok((unit, s))
}

impl BodyFamily for UnitBodies<'_> {
    fn body(&self, p: f64) -> Result<Body, DynamicsError> {
        let (b, _) = self.scales(p)?;
        Ok(unit_body(&b)?.0)
    }

    fn range(&self) -> (f64, f64) {
        self.inner.range()
    }

    fn log_scale(&self) -> bool {
        self.inner.log_scale()
    }

    fn label(&self) -> String {
        self.inner.label()
    }

    fn end_limits(&self) -> [Option<EndLimit>; 2] {
        self.inner.end_limits()
    }

    fn solid_mass(&self, p: f64) -> Option<f64> {
        Some(self.inner.solid_mass(p)? / self.r_scale(p))
    }

    fn r_scale(&self, p: f64) -> f64 {
        self.scales(p).map_or(1.0, |(_, s)| s.mass)
    }
}

/// A limit body just beyond one end of a family's traced range.
#[derive(Clone, Debug, PartialEq)]
pub struct EndLimit {
    /// The parameter value of the limit body (e.g. `b = c`).
    pub p: f64,
    /// What it is, e.g. `prolate spheroid b = c`.
    pub what: String,
}

/// The parameter an [`EllipsoidFamily`] varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FamilyParam {
    /// The semiaxis `b` (`a`, `c` fixed).
    B,
    /// The semiaxis `c` (`a`, `b` fixed).
    C,
    /// The density ratio `ρs/ρf` (`ρf` fixed).
    DensityRatio,
}

impl FamilyParam {
    /// `b`, `c` or `rho_ratio`.
    pub fn as_str(&self) -> &'static str {
        match self {
            FamilyParam::B => "b",
            FamilyParam::C => "c",
            FamilyParam::DensityRatio => "rho_ratio",
        }
    }
}

/// Ellipsoids with one semiaxis or the density ratio varying from a base body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EllipsoidFamily {
    /// The body whose other parameters are kept.
    pub base: Ellipsoid,
    /// What varies.
    pub param: FamilyParam,
    /// Lower end of the traced range.
    pub lo: f64,
    /// Upper end of the traced range.
    pub hi: f64,
    /// Step in `ln p`.
    pub log: bool,
}

/// Relative margin kept from the open ends of a shape family (spheroids, disks).
pub const SHAPE_MARGIN: f64 = 1e-3;

impl EllipsoidFamily {
    /// `b ∈ (c, a)` with `a = 1`, `c = 0.6` (the paper's density), a relative margin
    /// [`SHAPE_MARGIN`] short of the prolate (`b = c`) and oblate (`b = a`) spheroids.
    pub fn default_b() -> Self {
        let base = Ellipsoid::PAPER;
        let w = base.a - base.c;
        Self {
            base,
            param: FamilyParam::B,
            lo: base.c + SHAPE_MARGIN * w,
            hi: base.a - SHAPE_MARGIN * w,
            log: false,
        }
    }

    /// `c ∈ (0, b)` with `a = 1`, `b = 0.8`, a relative margin [`SHAPE_MARGIN`] short of
    /// the flat elliptic disk (`c = 0`) and of the prolate spheroid (`c = b`).
    pub fn default_c() -> Self {
        let base = Ellipsoid::PAPER;
        Self {
            base,
            param: FamilyParam::C,
            lo: SHAPE_MARGIN * base.b,
            hi: base.b * (1.0 - SHAPE_MARGIN),
            log: false,
        }
    }

    /// `ρs/ρf ∈ [0.05, 20]`, log-spaced, for the paper's shape (`ρf = 1`).
    pub fn default_density() -> Self {
        Self {
            base: Ellipsoid::PAPER,
            param: FamilyParam::DensityRatio,
            lo: 0.05,
            hi: 20.0,
            log: true,
        }
    }

    /// The ellipsoid at parameter `p`.
    pub fn ellipsoid(&self, p: f64) -> Ellipsoid {
        let mut e = self.base;
        match self.param {
            FamilyParam::B => e.b = p,
            FamilyParam::C => e.c = p,
            FamilyParam::DensityRatio => e.rho_s = p * e.rho_f,
        }
        e
    }

    /// The family's name, e.g. `b` or `rho_ratio`.
    pub fn name(&self) -> &'static str {
        self.param.as_str()
    }
}

impl BodyFamily for EllipsoidFamily {
    fn body(&self, p: f64) -> Result<Body, DynamicsError> {
        // about 4 µs (Carlson forms only), against 7 µs or more per Floquet evaluation:
        // no caching needed
        Body::ellipsoid(self.ellipsoid(p))
    }

    fn solid_mass(&self, p: f64) -> Option<f64> {
        let e = self.ellipsoid(p);
        Some(e.rho_s * (4.0 * std::f64::consts::PI / 3.0 * (e.a * e.b * e.c)))
    }

    fn range(&self) -> (f64, f64) {
        (self.lo, self.hi)
    }

    fn log_scale(&self) -> bool {
        self.log
    }

    fn label(&self) -> String {
        self.name().to_string()
    }

    fn end_limits(&self) -> [Option<EndLimit>; 2] {
        let e = self.base;
        // the nearest limit body beyond each end, if it is within 5 % of the range
        let near = |p: f64, end: f64| (p - end).abs() <= 0.05 * (self.hi - self.lo).abs();
        let limit = |p: f64, what: &str| {
            Some(EndLimit {
                p,
                what: what.to_string(),
            })
        };
        match self.param {
            FamilyParam::B => [
                if near(e.c, self.lo) {
                    limit(e.c, "prolate spheroid b = c")
                } else {
                    None
                },
                if near(e.a, self.hi) {
                    limit(e.a, "oblate spheroid b = a")
                } else {
                    None
                },
            ],
            FamilyParam::C => [
                if near(0.0, self.lo) {
                    limit(0.0, "flat elliptic disk c = 0")
                } else {
                    None
                },
                if near(e.b, self.hi) {
                    limit(e.b, "prolate spheroid c = b")
                } else {
                    None
                },
            ],
            FamilyParam::DensityRatio => [None, None],
        }
    }
}
