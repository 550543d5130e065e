//! The bodies of an atlas, in a fixed order: the grid (row-major over `b/a`, `c/b`,
//! `ρs/ρf`, or over `M_a … I_c` for tensors), then each family's stations in name
//! order. Bodies are made on demand from their index, so an atlas of millions of bodies
//! (or one shard of it) holds none of them in memory.

use super::spec::{FamilyDef, FamilyParam, families, positive_values};
use crate::plan::{BodyPoint, Plan, RatioGrid};
use crate::spec::{BodySpec, Dim, KeyError, Modes, SpecFile};
use crate::zones::{WindowRule, window_rule};
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::body::Ellipsoid;
use kirchhoff_dynamics::planar::Mode;
use std::path::PathBuf;

/// At most this many bodies in one atlas.
pub const MAX_BODIES: u64 = 10_000_000;

/// The grid part of an atlas.
#[derive(Clone, Debug, PartialEq)]
pub enum AtlasGrid {
    /// No grid: families only.
    None,
    /// Shapes and densities around the base body's `a` and `ρf`.
    Shape {
        /// `b/a`.
        b_over_a: Vec<f64>,
        /// `c/b`.
        c_over_b: Vec<f64>,
        /// `ρs/ρf`.
        density_ratio: Vec<f64>,
    },
    /// Diagonal tensors `M_a, M_b, M_c, I_a, I_b, I_c`.
    Tensors([Vec<f64>; 6]),
}

impl AtlasGrid {
    /// The number of bodies.
    pub fn len(&self) -> usize {
        match self {
            AtlasGrid::None => 0,
            AtlasGrid::Shape {
                b_over_a,
                c_over_b,
                density_ratio,
            } => b_over_a.len() * c_over_b.len() * density_ratio.len(),
            AtlasGrid::Tensors(d) => d.iter().map(Vec::len).product(),
        }
    }

    /// Whether the grid has no bodies.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One body of the atlas.
#[derive(Clone, Debug)]
pub struct AtlasBody {
    /// Its index in the atlas (the order of the tables).
    pub index: usize,
    /// `grid` or the family's name.
    pub set: String,
    /// The family parameter's value (families only).
    pub p: Option<f64>,
    /// `b/a` (ellipsoids).
    pub b_over_a: Option<f64>,
    /// `c/b` (ellipsoids).
    pub c_over_b: Option<f64>,
    /// `ρs/ρf` (ellipsoids).
    pub density_ratio: Option<f64>,
    /// The body and its modes.
    pub point: BodyPoint,
}

/// A checked atlas: the per-body settings (a one-body plan), the grid and the families.
#[derive(Clone, Debug)]
pub struct AtlasPlan {
    /// The per-body settings: ratio sampling, tolerances, energy, output folder; its one
    /// body is the base body.
    pub template: Plan,
    /// The base body.
    pub base: Ellipsoid,
    /// The grid.
    pub grid: AtlasGrid,
    /// The families, in name order.
    pub families: Vec<FamilyDef>,
    /// Which intervals are fine windows.
    pub rule: WindowRule,
    /// The structure diagram's plane and resolution (`[atlas.structure]`).
    pub structure: Option<StructureDef>,
}

/// `[atlas.structure]`, checked: the plane (the grid's cells along its two axes, half a
/// spacing beyond the outer bodies; the grid's one value of the third) and the discovery
/// lines.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StructureDef {
    /// The plane.
    pub plane: crate::structure::Plane,
    /// Discovery lines per axis.
    pub lines: usize,
    /// Columns of each line's discovery grid.
    pub discovery_p: usize,
}

/// `[atlas.structure]` of `spec` on the checked `grid`.
fn structure_def(
    spec: &SpecFile,
    s: &super::spec::StructureSpec,
    base: &Ellipsoid,
    grid: &AtlasGrid,
) -> crate::Result<StructureDef> {
    use crate::structure::{Axis, Plane};
    let table = Some("atlas.structure");
    let AtlasGrid::Shape {
        b_over_a,
        c_over_b,
        density_ratio,
    } = grid
    else {
        return Err(spec.error_at(
            table,
            "axes",
            "the structure is traced in the plane of the shape grid: give b_over_a, \
             c_over_b or density_ratio grids in [atlas]",
        ));
    };
    let values = |a: Axis| match a {
        Axis::BOverA => b_over_a,
        Axis::COverB => c_over_b,
        Axis::DensityRatio => density_ratio,
    };
    let all = [Axis::BOverA, Axis::COverB, Axis::DensityRatio];
    let varied: Vec<Axis> = all.into_iter().filter(|&a| values(a).len() > 1).collect();
    let axes: Vec<Axis> = match &s.axes {
        None => varied.clone(),
        Some(names) => names
            .iter()
            .map(|n| {
                Axis::parse(n).ok_or_else(|| {
                    spec.error_at(
                        table,
                        "axes",
                        format!("'{n}': allowed \"b_over_a\", \"c_over_b\", \"density_ratio\""),
                    )
                })
            })
            .collect::<crate::Result<_>>()?,
    };
    if axes.len() != 2 || axes[0] == axes[1] {
        return Err(spec.error_at(
            table,
            "axes",
            format!(
                "{}: the plane needs two different axes, each a grid of the atlas",
                if s.axes.is_some() {
                    "as given".to_string()
                } else {
                    format!("the grid varies {} axes", varied.len())
                }
            ),
        ));
    }
    if let Some(a) = axes.iter().find(|a| values(**a).len() < 2) {
        return Err(spec.error_at(
            table,
            "axes",
            format!(
                "{} is not a grid of the atlas: give it a linspace or logspace in [atlas]",
                a.as_str()
            ),
        ));
    }
    if let Some(a) = varied.iter().find(|a| !axes.contains(a)) {
        return Err(spec.error_at(
            table,
            "axes",
            format!(
                "the grid also varies {}: the structure is traced in a plane (fix it to one value)",
                a.as_str()
            ),
        ));
    }
    // the grid's cells: half a spacing beyond the outer bodies (in ln for the density
    // ratio), short of the spheroids b = a, c = b by SHAPE_MARGIN, so that the curves
    // between the outer bodies and their neighbours are inside the plane
    let range = |a: Axis| {
        let mut v: Vec<f64> = values(a).clone();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let log = a == Axis::DensityRatio;
        let t = |x: f64| if log { x.ln() } else { x };
        let inv = |x: f64| if log { x.exp() } else { x };
        let lo = inv(t(v[0]) - 0.5 * (t(v[1]) - t(v[0])));
        let hi = inv(t(v[n - 1]) + 0.5 * (t(v[n - 1]) - t(v[n - 2])));
        let m = crate::continuation::family::SHAPE_MARGIN;
        if log {
            (lo, hi)
        } else {
            (lo.max(m), hi.min(1.0 - m))
        }
    };
    // the axes not in the plane keep the grid's one value
    let mut body = *base;
    let (dr, rb, rc) = (density_ratio[0], b_over_a[0], c_over_b[0]);
    body.b = body.a * rb;
    body.c = body.b * rc;
    body.rho_s = body.rho_f * dr;
    let plane = Plane {
        base: body,
        axes: [axes[0], axes[1]],
        ranges: [range(axes[0]), range(axes[1])],
    };
    plane
        .validate()
        .map_err(|e| spec.error_at(table, "axes", e.to_string()))?;
    let count = |key: &str, v: Option<u64>, def: u64, max: u64| -> crate::Result<usize> {
        let n = v.unwrap_or(def);
        if !(1..=max).contains(&n) {
            return Err(spec.error_at(table, key, format!("{n}: allowed 1 ..= {max}")));
        }
        Ok(n as usize)
    };
    Ok(StructureDef {
        plane,
        lines: count("lines", s.lines, 4, 64)?,
        discovery_p: count("discovery_p", s.discovery_p, 32, 100_000)?.max(2),
    })
}

fn grid_key_count(d: &Option<Dim>) -> u64 {
    match d {
        Some(Dim::Grid(g)) => crate::plan::grid_len(g),
        _ => 1,
    }
}

impl AtlasPlan {
    /// Refuses a sharded run (`--shards`, `kirchhoff slurm`) of a plan with
    /// `[atlas.structure]`: the structure is traced by an unsharded run only.
    pub fn check_shardable(&self, spec: &SpecFile) -> crate::Result<()> {
        if self.structure.is_some() {
            return Err(spec.error_at(
                Some("atlas"),
                "structure",
                "a sharded atlas does not trace the structure: run `kirchhoff atlas` \
                 unsharded, or remove [atlas.structure]",
            ));
        }
        Ok(())
    }

    /// Checks the spec's `[atlas]` (and the per-body keys) into a plan; errors are
    /// located in the file. `out` overrides `[output] dir`.
    pub fn from_spec(spec: &SpecFile, out: Option<PathBuf>) -> crate::Result<Self> {
        let s = &spec.spec;
        let Some(atlas) = &s.atlas else {
            return Err(spec.error_at(
                None,
                "atlas",
                "an atlas spec needs an [atlas] table (a grid and/or [atlas.families.NAME])",
            ));
        };
        let bs = s.body.clone().unwrap_or_default();
        if let Some(k) = [
            ("a", &bs.a),
            ("b", &bs.b),
            ("c", &bs.c),
            ("rho_s", &bs.rho_s),
            ("rho_f", &bs.rho_f),
        ]
        .iter()
        .find(|(_, d)| matches!(d, Some(Dim::Grid(_))))
        {
            return Err(spec.error_at(
                Some("body"),
                k.0,
                "[body] is the atlas's base body (one value per key); grids go in [atlas]",
            ));
        }
        if bs.m.is_some() || bs.i.is_some() {
            return Err(spec.error_at(
                Some("body"),
                if bs.m.is_some() { "m" } else { "i" },
                "the atlas's base body is an ellipsoid; tensor grids go in [atlas.tensors]",
            ));
        }
        if !matches!(&s.modes, Modes::All(m) if m == "all") {
            return Err(spec.error_at(
                None,
                "modes",
                "an atlas maps every mode (their names follow each body's axis ordering): \
                 use modes = \"all\"",
            ));
        }
        let template = Plan::from_spec(spec, out)?;
        if !matches!(template.ratio, RatioGrid::Existence { .. }) {
            return Err(spec.error_at(
                Some("ratio"),
                "existence",
                "an atlas samples every mode over its existence range: use existence = n",
            ));
        }
        crate::zones::check_size(&template).map_err(|e| spec.locate(e))?;
        let rule = window_rule(spec)?;
        let base = base_ellipsoid(&bs);
        let shape_keys = [
            ("b_over_a", &atlas.b_over_a),
            ("c_over_b", &atlas.c_over_b),
            ("density_ratio", &atlas.density_ratio),
        ];
        let grid = if let Some(t) = &atlas.tensors {
            if let Some((k, _)) = shape_keys.iter().find(|(_, d)| d.is_some()) {
                return Err(spec.error_at(
                    Some("atlas"),
                    k,
                    "give either the shape grid (b_over_a, c_over_b, density_ratio) or \
                     [atlas.tensors], not both",
                ));
            }
            tensor_grid(t).map_err(|e| spec.locate(e))?
        } else if shape_keys.iter().any(|(_, d)| d.is_some()) {
            let n = shape_keys
                .iter()
                .try_fold(1u64, |t, (_, d)| t.checked_mul(grid_key_count(d)));
            if n.is_none_or(|n| n > MAX_BODIES) {
                return Err(spec.error_at(
                    Some("atlas"),
                    "b_over_a",
                    format!("more than {MAX_BODIES} bodies"),
                ));
            }
            let v = |k: &str, d: &Option<Dim>, def: f64| {
                positive_values("atlas", k, d, def).map_err(|e| spec.locate(e))
            };
            AtlasGrid::Shape {
                b_over_a: v("b_over_a", &atlas.b_over_a, base.b / base.a)?,
                c_over_b: v("c_over_b", &atlas.c_over_b, base.c / base.b)?,
                density_ratio: v(
                    "density_ratio",
                    &atlas.density_ratio,
                    base.rho_s / base.rho_f,
                )?,
            }
        } else {
            AtlasGrid::None
        };
        let families = families(atlas).map_err(|e| spec.locate(e))?;
        let total = grid.len() as u64
            + families
                .iter()
                .map(|f| f.stations.len() as u64)
                .sum::<u64>();
        if total == 0 {
            return Err(spec.error_at(
                None,
                "atlas",
                "the atlas has no bodies: give a grid (b_over_a, c_over_b, density_ratio or \
                 [atlas.tensors]) or [atlas.families.NAME]",
            ));
        }
        if total > MAX_BODIES {
            return Err(spec.error_at(
                Some("atlas"),
                "b_over_a",
                format!("{total} bodies: at most {MAX_BODIES}"),
            ));
        }
        let structure = match &atlas.structure {
            Some(st) => Some(structure_def(spec, st, &base, &grid)?),
            None => None,
        };
        let plan = AtlasPlan {
            template,
            base,
            grid,
            families,
            rule,
            structure,
        };
        // every family station and the grid's corners must make a body
        if let AtlasGrid::Shape {
            b_over_a,
            c_over_b,
            density_ratio,
        } = &plan.grid
        {
            check_shape_corners(&plan.base, [b_over_a, c_over_b, density_ratio])
                .map_err(|e| spec.locate(e))?;
        }
        for f in &plan.families {
            for &p in &f.stations {
                plan.family_ellipsoid(f.param, p).map_err(|e| {
                    spec.error_at(Some(&format!("atlas.families.{}", f.name)), "param", e)
                })?;
            }
        }
        Ok(plan)
    }

    /// The number of bodies.
    pub fn len(&self) -> usize {
        self.grid.len()
            + self
                .families
                .iter()
                .map(|f| f.stations.len())
                .sum::<usize>()
    }

    /// Whether the atlas has no bodies (a checked plan always has some).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The body of a family with parameter value `p`.
    pub fn family_ellipsoid(&self, param: FamilyParam, p: f64) -> Result<Ellipsoid, String> {
        let mut e = self.base;
        match param {
            FamilyParam::B => e.b = p,
            FamilyParam::C => e.c = p,
            FamilyParam::DensityRatio => e.rho_s = p * e.rho_f,
        }
        Body::ellipsoid(e).map(|_| e).map_err(|err| err.to_string())
    }

    /// Body `index` (`0 .. len()`); an error if its parameters make no body.
    pub fn body(&self, index: usize) -> Result<AtlasBody, String> {
        let n_grid = self.grid.len();
        let mut b = AtlasBody {
            index,
            set: "grid".into(),
            p: None,
            b_over_a: None,
            c_over_b: None,
            density_ratio: None,
            point: BodyPoint {
                index: 0,
                ellipsoid: None,
                body: Body::paper(),
                modes: Mode::ALL.to_vec(),
            },
        };
        let (ellipsoid, body) = if index < n_grid {
            match &self.grid {
                AtlasGrid::Shape {
                    b_over_a,
                    c_over_b,
                    density_ratio,
                } => {
                    let (nc, nd) = (c_over_b.len(), density_ratio.len());
                    let (i, j, k) = (index / (nc * nd), (index / nd) % nc, index % nd);
                    let (ba, cb, dr) = (b_over_a[i], c_over_b[j], density_ratio[k]);
                    b.b_over_a = Some(ba);
                    b.c_over_b = Some(cb);
                    b.density_ratio = Some(dr);
                    let bb = self.base.a * ba;
                    let e = Ellipsoid {
                        a: self.base.a,
                        b: bb,
                        c: bb * cb,
                        rho_s: dr * self.base.rho_f,
                        rho_f: self.base.rho_f,
                    };
                    (Some(e), Body::ellipsoid(e).map_err(|e| e.to_string())?)
                }
                AtlasGrid::Tensors(d) => {
                    let mut v = [0.0; 6];
                    let mut rem = index;
                    for k in (0..6).rev() {
                        v[k] = d[k][rem % d[k].len()];
                        rem /= d[k].len();
                    }
                    let body = Body::diagonal([v[0], v[1], v[2]], [v[3], v[4], v[5]])
                        .map_err(|e| e.to_string())?;
                    (None, body)
                }
                AtlasGrid::None => unreachable!("an empty grid has no index"),
            }
        } else {
            let mut k = index - n_grid;
            let f = self
                .families
                .iter()
                .find(|f| {
                    if k < f.stations.len() {
                        true
                    } else {
                        k -= f.stations.len();
                        false
                    }
                })
                .ok_or_else(|| format!("body {index}: the atlas has {} bodies", self.len()))?;
            let p = f.stations[k];
            b.set = f.name.clone();
            b.p = Some(p);
            let e = self.family_ellipsoid(f.param, p)?;
            b.b_over_a = Some(e.b / e.a);
            b.c_over_b = Some(e.c / e.b);
            b.density_ratio = Some(e.rho_s / e.rho_f);
            (Some(e), Body::ellipsoid(e).map_err(|e| e.to_string())?)
        };
        b.point.ellipsoid = ellipsoid;
        b.point.body = body;
        Ok(b)
    }

    /// A one-body plan for body `b` (what `kirchhoff zones` would run on it alone).
    pub fn body_plan(&self, b: &AtlasBody) -> Plan {
        Plan {
            bodies: vec![b.point.clone()],
            ..self.template.clone()
        }
    }
}

/// Checks that the corners of a shape grid (the extremes of `b/a`, `c/b` and `ρs/ρf`,
/// hence of every derived `b`, `c` and `ρs`) make bodies; an error names the key a
/// derived value came from (`c = b·c_over_b` from `c_over_b`) with the values.
fn check_shape_corners(base: &Ellipsoid, grid: [&Vec<f64>; 3]) -> Result<(), KeyError> {
    let ends = |v: &Vec<f64>| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        [lo, hi]
    };
    let [bas, cbs, drs] = grid.map(ends);
    for ba in bas {
        for cb in cbs {
            for dr in drs {
                let b = base.a * ba;
                let e = Ellipsoid {
                    a: base.a,
                    b,
                    c: b * cb,
                    rho_s: dr * base.rho_f,
                    rho_f: base.rho_f,
                };
                let Err(err) = Body::ellipsoid(e) else {
                    continue;
                };
                let n = crate::error::Num;
                let (key, derived) = match &err {
                    kirchhoff_dynamics::DynamicsError::InvalidParameter { name: "b", .. } => (
                        "b_over_a",
                        format!("b = a·b_over_a = {}·{} = {}", n(base.a), n(ba), n(e.b)),
                    ),
                    kirchhoff_dynamics::DynamicsError::InvalidParameter {
                        name: "rho_s", ..
                    } => (
                        "density_ratio",
                        format!(
                            "rho_s = rho_f·density_ratio = {}·{} = {}",
                            n(base.rho_f),
                            n(dr),
                            n(e.rho_s)
                        ),
                    ),
                    _ => (
                        "c_over_b",
                        format!(
                            "c = b·c_over_b = {}·{} = {} (b = a·b_over_a = {})",
                            n(b),
                            n(cb),
                            n(e.c),
                            n(b)
                        ),
                    ),
                };
                return Err(KeyError::new(
                    Some("atlas"),
                    key,
                    format!("{derived} makes no body: {err}"),
                ));
            }
        }
    }
    Ok(())
}

fn base_ellipsoid(bs: &BodySpec) -> Ellipsoid {
    let e0 = Ellipsoid::default();
    let v = |d: &Option<Dim>, def: f64| match d {
        Some(Dim::Value(x)) => *x,
        _ => def,
    };
    Ellipsoid {
        a: v(&bs.a, e0.a),
        b: v(&bs.b, e0.b),
        c: v(&bs.c, e0.c),
        rho_s: v(&bs.rho_s, e0.rho_s),
        rho_f: v(&bs.rho_f, e0.rho_f),
    }
}

fn tensor_grid(t: &super::spec::TensorSpec) -> Result<AtlasGrid, KeyError> {
    let keys = [
        ("m_a", &t.m_a),
        ("m_b", &t.m_b),
        ("m_c", &t.m_c),
        ("i_a", &t.i_a),
        ("i_b", &t.i_b),
        ("i_c", &t.i_c),
    ];
    if let Some((k, _)) = keys.iter().find(|(_, d)| d.is_none()) {
        return Err(KeyError::new(
            Some("atlas.tensors"),
            k,
            "missing: give all of m_a, m_b, m_c, i_a, i_b, i_c (numbers or grids)",
        ));
    }
    let n = keys
        .iter()
        .try_fold(1u64, |t, (_, d)| t.checked_mul(grid_key_count(d)));
    if n.is_none_or(|n| n > MAX_BODIES) {
        return Err(KeyError::new(
            Some("atlas.tensors"),
            "m_a",
            format!("more than {MAX_BODIES} bodies"),
        ));
    }
    let mut dims: [Vec<f64>; 6] = Default::default();
    for (k, (key, d)) in keys.iter().enumerate() {
        dims[k] = positive_values("atlas.tensors", key, d, 0.0)?;
    }
    Ok(AtlasGrid::Tensors(dims))
}
