//! Which figures an atlas has and how each is built from the plan, the summary and the
//! traced families: what `kirchhoff atlas` and `kirchhoff merge` draw, for any caller.

use crate::atlas_plot::{FamilyFigure, GridMaps};
use crate::plot::Figure;
use crate::{FigureError, Result};
use kirchhoff_sweep::atlas::curves::TracedFamily;
use kirchhoff_sweep::atlas::{AtlasGrid, AtlasPlan, AtlasSummary, FamilyDef, FamilyParam};
use plotters::coord::Shift;
use plotters::prelude::{DrawingArea, DrawingBackend};

/// Which figure of an atlas a file pair holds.
#[derive(Clone, Debug)]
pub enum Fig {
    /// The family with this index.
    Family(usize),
    /// The shape maps at the density ratio with this index.
    Map(usize),
}

/// The figures of an atlas: `atlas-NAME` per family, `atlas-map` (or `atlas-map-K` per
/// density ratio) for a shape grid.
pub fn figure_files(plan: &AtlasPlan) -> Vec<(String, Fig)> {
    let mut v: Vec<(String, Fig)> = plan
        .families
        .iter()
        .enumerate()
        .map(|(k, f)| (format!("atlas-{}", f.name), Fig::Family(k)))
        .collect();
    if let AtlasGrid::Shape { density_ratio, .. } = &plan.grid {
        if density_ratio.len() == 1 {
            v.push(("atlas-map".into(), Fig::Map(0)));
        } else {
            v.extend((0..density_ratio.len()).map(|k| (format!("atlas-map-{k}"), Fig::Map(k))));
        }
    }
    v
}

/// `(p, [2M_a, 2M_b, 2M_c])` at 241 points over the family's stations.
pub fn limits(plan: &AtlasPlan, f: &FamilyDef) -> Vec<(f64, [f64; 3])> {
    let (lo, hi) = (f.stations[0], f.stations[f.stations.len() - 1]);
    (0..=240)
        .filter_map(|k| {
            let t = k as f64 / 240.0;
            let p = if f.log {
                (lo.ln() + t * (hi.ln() - lo.ln())).exp()
            } else {
                lo + t * (hi - lo)
            };
            let e = plan.family_ellipsoid(f.param, p).ok()?;
            let m = kirchhoff_dynamics::Body::ellipsoid(e).ok()?.m_diag();
            Some((p, [2.0 * m[0], 2.0 * m[1], 2.0 * m[2]]))
        })
        .collect()
}

/// A figure of an atlas, ready to draw.
pub enum AtlasFigure<'a> {
    /// A family's figure.
    Family(FamilyFigure<'a>),
    /// The shape maps at one density ratio.
    Map(GridMaps<'a>),
}

impl Figure for AtlasFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        match self {
            AtlasFigure::Family(f) => f.draw(root),
            AtlasFigure::Map(m) => m.draw(root),
        }
    }
}

/// The density ratio of the shape grid's `k`-th map.
fn plan_density(plan: &AtlasPlan, k: usize) -> Option<&f64> {
    match &plan.grid {
        AtlasGrid::Shape { density_ratio, .. } => density_ratio.get(k),
        _ => None,
    }
}

/// The figure `fig` of the atlas `plan` (with its `summary` and traced `curves`): its
/// caption for the report, its size in pixels and the figure. A figure the plan does not
/// have (a family index out of range, a map of a plan without a shape grid) is
/// [`FigureError::NoSuchFigure`].
pub fn atlas_figure<'a>(
    plan: &'a AtlasPlan,
    summary: &'a AtlasSummary,
    curves: &'a [TracedFamily],
    fig: &Fig,
) -> Result<(String, (u32, u32), AtlasFigure<'a>)> {
    match *fig {
        Fig::Family(k) => {
            let Some(f) = plan.families.get(k) else {
                return Err(FigureError::NoSuchFigure {
                    figure: format!("family {k}"),
                });
            };
            let b = plan.base;
            let p0 = match f.param {
                FamilyParam::B => b.b,
                FamilyParam::C => b.c,
                FamilyParam::DensityRatio => b.rho_s / b.rho_f,
            };
            let traced = curves.iter().find(|c| c.name == f.name);
            let fig = FamilyFigure {
                family: f,
                stations: summary.bodies.iter().filter(|s| s.set == f.name).collect(),
                limits: limits(plan, f),
                curves: traced.map_or(vec![], |fc| fc.curves.clone()),
                events: traced.map_or(vec![], |fc| {
                    fc.events
                        .iter()
                        .filter_map(|e| e.r.map(|r| (e.p, r, e.kind.clone())))
                        .collect()
                }),
                p0,
            };
            let caption = format!(
                "Family '{}' ({} varies, {} stations): r = P·P/E against the parameter; \
                 the stations' stability boundaries as dots and the continued boundary curves \
                 (when traced) as lines coloured by mode, codimension-2 points as crosses, the existence \
                 limits and transitions 2M_a, 2M_b, 2M_c dashed, regions shaded by the number \
                 of unstable modes (white: none), the paper's body dotted with its zone numbers.",
                f.name,
                f.param.as_str(),
                f.stations.len()
            );
            Ok((caption, (1400, 900), AtlasFigure::Family(fig)))
        }
        Fig::Map(k) => {
            let (
                AtlasGrid::Shape {
                    b_over_a, c_over_b, ..
                },
                Some(&d),
            ) = (&plan.grid, plan_density(plan, k))
            else {
                return Err(FigureError::NoSuchFigure {
                    figure: format!("atlas-map-{k}"),
                });
            };
            let fig = GridMaps {
                bodies: summary
                    .bodies
                    .iter()
                    .filter(|s| s.set == "grid" && s.density_ratio == Some(d))
                    .collect(),
                summary,
                b_over_a,
                c_over_b,
                density_ratio: d,
                paper: (plan.base.b / plan.base.a, plan.base.c / plan.base.b),
            };
            let caption = format!(
                "The shape grid at ρs/ρf = {d}: the number of zones (left) and the structure \
                 class (right; the legend lists the most frequent classes' zone sequences), the \
                 paper's body marked."
            );
            Ok((caption, (1600, 1150), AtlasFigure::Map(fig)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kirchhoff_sweep::spec::SpecFile;
    use std::path::Path;

    /// The browser check's atlas (tests/browser/atlas.toml): a 3 × 2 shape grid at one
    /// density ratio and a 3-station density family.
    fn plan() -> AtlasPlan {
        let text = include_str!("../../../tests/browser/atlas.toml").to_string();
        let spec = SpecFile::parse(Path::new("atlas.toml"), text).unwrap();
        AtlasPlan::from_spec(&spec, Some("out".into())).unwrap()
    }

    #[test]
    fn regress_figures_of_an_atlas() {
        let plan = plan();
        let files: Vec<String> = figure_files(&plan).into_iter().map(|f| f.0).collect();
        assert_eq!(files, ["atlas-density", "atlas-map"]);
        let summary = AtlasSummary::default();
        let (caption, size, fig) = atlas_figure(&plan, &summary, &[], &Fig::Family(0)).unwrap();
        assert!(caption.starts_with("Family 'density' (density_ratio varies, 3 stations)"));
        assert_eq!(size, (1400, 900));
        assert!(matches!(fig, AtlasFigure::Family(_)));
        let (_, size, fig) = atlas_figure(&plan, &summary, &[], &Fig::Map(0)).unwrap();
        assert_eq!(size, (1600, 1150));
        assert!(matches!(fig, AtlasFigure::Map(_)));
        // the 2M_i(p) limits at 241 points over the family's stations (geometric from 0.5
        // to 2: `logspace = [0.5, 2.0, 3]`), each 2M_a < 2M_b < 2M_c (a > b > c)
        let lim = limits(&plan, &plan.families[0]);
        assert_eq!(lim.len(), 241);
        assert!((lim[0].0 - 0.5).abs() < 1e-12);
        assert!((lim[240].0 - 2.0).abs() < 1e-12);
        assert!(lim.iter().all(|(_, m)| m[0] < m[1] && m[1] < m[2]));
    }

    #[test]
    fn fault_a_figure_the_atlas_does_not_have() {
        let plan = plan();
        let summary = AtlasSummary::default();
        for (fig, name) in [(Fig::Family(1), "family 1"), (Fig::Map(1), "atlas-map-1")] {
            match atlas_figure(&plan, &summary, &[], &fig) {
                Err(FigureError::NoSuchFigure { figure }) => assert_eq!(figure, name),
                other => panic!("{fig:?}: {:?}", other.map(|o| o.0)),
            }
        }
    }
}
