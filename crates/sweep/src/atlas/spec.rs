//! The `[atlas]` table of a spec: the bodies of a stability atlas.
//!
//! ```toml
//! [body]                       # the base body: families vary one of its parameters,
//! a = 1.0                      # the shape grid keeps its a and rho_f
//! b = 0.8
//! c = 0.6
//! rho_s = 1.0
//! rho_f = 1.0
//!
//! [atlas]                      # a grid over shape (and density), row-major
//! b_over_a = { linspace = [0.04, 0.98, 48] }
//! c_over_b = { linspace = [0.04, 0.98, 48] }
//! density_ratio = 1.0          # rho_s / rho_f; default the base body's
//!
//! [atlas.families.b]           # a 1-parameter family through the base body
//! param = "b"                  # "b", "c" or "density_ratio"
//! linspace = [0.61, 0.99, 39]  # its stations (a full zone map at each)
//!
//! # or, instead of the shape grid, diagonal tensors (any ordering of the axes):
//! # [atlas.tensors]
//! # m_a = { linspace = [2.0, 4.0, 8] }  m_b = 2.9  m_c = 3.6  i_a = 0.43  i_b = 0.64  i_c = 0.68
//! ```

use crate::plan::expand;
use crate::spec::{Dim, GridSpec, KeyError};
use serde::Deserialize;
use std::collections::BTreeMap;

/// The `[atlas]` table.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AtlasSpec {
    /// `b/a` of the shape grid (`a` is the base body's).
    pub b_over_a: Option<Dim>,
    /// `c/b` of the shape grid.
    pub c_over_b: Option<Dim>,
    /// `ρs/ρf` of the grid (`ρf` is the base body's); default the base body's ratio.
    pub density_ratio: Option<Dim>,
    /// A grid of diagonal tensors instead of the shape grid.
    pub tensors: Option<TensorSpec>,
    /// 1-parameter families through the base body, by name.
    #[serde(default)]
    pub families: BTreeMap<String, FamilySpec>,
    /// The structure diagram of the grid's plane: where the zone structure changes.
    pub structure: Option<StructureSpec>,
}

/// `[atlas.structure]`: the event curves of the grid's plane (`kirchhoff_sweep::structure`).
///
/// ```toml
/// [atlas.structure]
/// axes = ["b_over_a", "c_over_b"]   # default: the grid's two axes with more than one value
/// lines = 4                         # discovery lines per axis
/// discovery_p = 32                  # columns of each line's discovery grid
/// ```
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StructureSpec {
    /// The plane's axes, two of `b_over_a`, `c_over_b`, `density_ratio`.
    pub axes: Option<Vec<String>>,
    /// Discovery lines per axis (default 4).
    pub lines: Option<u64>,
    /// Columns of each discovery line's grid (default 32).
    pub discovery_p: Option<u64>,
}

/// `[atlas.tensors]`: the diagonals of `M` and `I`, each a number or a grid.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TensorSpec {
    /// `M_a`.
    pub m_a: Option<Dim>,
    /// `M_b`.
    pub m_b: Option<Dim>,
    /// `M_c`.
    pub m_c: Option<Dim>,
    /// `I_a`.
    pub i_a: Option<Dim>,
    /// `I_b`.
    pub i_b: Option<Dim>,
    /// `I_c`.
    pub i_c: Option<Dim>,
}

/// `[atlas.families.NAME]`: which parameter of the base body varies, and its stations.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FamilySpec {
    /// `"b"`, `"c"` or `"density_ratio"`.
    pub param: Option<String>,
    /// Stations, equally spaced.
    pub linspace: Option<(f64, f64, u64)>,
    /// Stations, geometric.
    pub logspace: Option<(f64, f64, u64)>,
    /// Stations, explicit.
    pub values: Option<Vec<f64>>,
    /// Whether to trace the stability boundaries through the stations as continued
    /// curves in `(p, r)` (`atlas-curves`, `atlas-events`); default false.
    pub curves: Option<bool>,
    /// Columns in `p` of the curves' discovery grid (default 64; the stations are added).
    pub discovery_p: Option<u64>,
}

/// The parameter a family varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FamilyParam {
    /// The semiaxis `b` (`a`, `c` and the densities fixed).
    B,
    /// The semiaxis `c`.
    C,
    /// `ρs/ρf` (`ρf` fixed).
    DensityRatio,
}

impl FamilyParam {
    /// The spec's name: `b`, `c` or `density_ratio`.
    pub fn as_str(&self) -> &'static str {
        match self {
            FamilyParam::B => "b",
            FamilyParam::C => "c",
            FamilyParam::DensityRatio => "density_ratio",
        }
    }

    fn parse(s: &str) -> Option<Self> {
        match s {
            "b" => Some(FamilyParam::B),
            "c" => Some(FamilyParam::C),
            "density_ratio" => Some(FamilyParam::DensityRatio),
            _ => None,
        }
    }
}

/// A family, checked: its name, parameter and stations.
#[derive(Clone, Debug, PartialEq)]
pub struct FamilyDef {
    /// The name (the spec's table name).
    pub name: String,
    /// What varies.
    pub param: FamilyParam,
    /// The stations, increasing.
    pub stations: Vec<f64>,
    /// Whether the stations are geometric (`logspace`): figures use a log axis.
    pub log: bool,
    /// Whether boundary curves are traced through the stations.
    pub curves: bool,
    /// Columns in `p` of the discovery grid of the curves.
    pub discovery_p: usize,
}

/// The values of an atlas key, each a finite number > 0; errors name `table.key`.
pub fn positive_values(
    table: &str,
    key: &str,
    d: &Option<Dim>,
    default: f64,
) -> Result<Vec<f64>, KeyError> {
    let v = match d {
        None => vec![default],
        Some(Dim::Value(x)) => vec![*x],
        Some(Dim::Grid(g)) => expand(table, key, g)?,
    };
    if let Some(x) = v.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
        return Err(KeyError::new(
            Some(table),
            key,
            format!("{}: must be a finite number > 0", crate::error::Num(*x)),
        ));
    }
    Ok(v)
}

/// The families of `spec`, checked, in name order.
pub fn families(spec: &AtlasSpec) -> Result<Vec<FamilyDef>, KeyError> {
    let mut out = vec![];
    for (name, f) in &spec.families {
        let table = format!("atlas.families.{name}");
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(KeyError::new(
                Some("atlas.families"),
                name,
                "family names are letters, digits, '_' and '-'",
            ));
        }
        let param = match f.param.as_deref() {
            None => {
                return Err(KeyError::new(
                    Some(&table),
                    "param",
                    "missing: give param = \"b\", \"c\" or \"density_ratio\"",
                ));
            }
            Some(p) => FamilyParam::parse(p).ok_or_else(|| {
                KeyError::new(
                    Some(&table),
                    "param",
                    format!("'{p}': allowed \"b\", \"c\", \"density_ratio\""),
                )
            })?,
        };
        let key = if f.linspace.is_some() {
            "linspace"
        } else if f.logspace.is_some() {
            "logspace"
        } else {
            "values"
        };
        let g = GridSpec {
            linspace: f.linspace,
            logspace: f.logspace,
            values: f.values.clone(),
        };
        let stations = positive_values(&table, key, &Some(Dim::Grid(g)), 0.0)?;
        if stations.windows(2).any(|w| w[1] <= w[0]) {
            return Err(KeyError::new(
                Some(&table),
                key,
                "stations must increase strictly",
            ));
        }
        let discovery_p = f.discovery_p.unwrap_or(64);
        if !(2..=100_000).contains(&discovery_p) {
            return Err(KeyError::new(
                Some(&table),
                "discovery_p",
                format!("{discovery_p}: allowed 2 ..= 100000"),
            ));
        }
        if f.curves == Some(true) && stations.len() < 2 {
            return Err(KeyError::new(
                Some(&table),
                "curves",
                "curves need a family of at least two stations (the range they are traced over)",
            ));
        }
        out.push(FamilyDef {
            name: name.clone(),
            param,
            stations,
            log: f.logspace.is_some(),
            curves: f.curves.unwrap_or(false),
            discovery_p: discovery_p as usize,
        });
    }
    Ok(out)
}
