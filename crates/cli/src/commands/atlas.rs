//! `kirchhoff atlas SPEC`: the zone diagram of every body of a grid over shape and
//! density and of 1-parameter families through a base body, as tables and figures
//! (what `make atlas` runs).

use crate::atlas_plot::{FamilyFigure, GridMaps};
use crate::html::Svg;
use crate::progress::Bar;
use anyhow::Result;
use kirchhoff_sweep::atlas::{
    AtlasGrid, AtlasPaths, AtlasPlan, AtlasSummary, FamilyDef, FamilyParam, run_atlas_range,
};
use kirchhoff_sweep::evaluate::{check_threads, with_threads};
use kirchhoff_sweep::output::OutputPlan;
use kirchhoff_sweep::provenance::plan_metadata;
use kirchhoff_sweep::spec::SpecFile;
use std::path::PathBuf;

/// Arguments of `kirchhoff atlas`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The atlas spec (TOML with an `[atlas]` table; see sweeps/atlas.toml).
    pub spec: PathBuf,
    /// Output folder (overrides `[output] dir`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads.
    #[command(flatten)]
    pub threads: crate::args::ThreadsArg,
    /// Skip the figures.
    #[arg(long)]
    pub no_plot: bool,
}

/// The atlas's tables, in the order they are declared.
pub const TABLES: [&str; 5] = [
    "atlas-bodies.parquet",
    "atlas-zones.parquet",
    "atlas-boundaries.parquet",
    "atlas-curves.parquet",
    "atlas-events.parquet",
];

/// Runs `kirchhoff atlas`.
pub fn run(args: Args) -> Result<()> {
    crate::signals::graceful();
    check_threads(args.threads.threads)?;
    let spec = SpecFile::read(&args.spec)?;
    let plan = AtlasPlan::from_spec(&spec, args.out.clone())?;
    let dir = plan.template.out_dir.clone();
    let out_arg = if args.out.is_some() {
        "--out"
    } else {
        "the spec's output.dir"
    };
    let mut outputs = OutputPlan::new("atlas");
    let h: Vec<usize> = TABLES
        .iter()
        .map(|t| outputs.file_in(&dir, t, out_arg))
        .collect::<Result<_, _>>()?;
    let figures = if args.no_plot {
        vec![]
    } else {
        figure_files(&plan)
            .into_iter()
            .map(|(stem, fig)| -> Result<_> {
                Ok((
                    outputs.file_in(&dir, &format!("{stem}.svg"), out_arg)?,
                    outputs.file_in(&dir, &format!("{stem}.png"), out_arg)?,
                    fig,
                ))
            })
            .collect::<Result<Vec<_>>>()?
    };
    let h_report = outputs.file_in(&dir, "report.html", out_arg)?;
    let set = crate::args::open_outputs(outputs)?;
    let mut meta = plan_metadata(&spec, &plan.template);
    meta.push(plan.rule.metadata());
    meta.push(("atlas_bodies".into(), plan.len().to_string()));
    meta.push(set.metadata());
    let started = std::time::Instant::now();
    let paths = AtlasPaths {
        bodies: set.staged(h[0]),
        zones: set.staged(h[1]),
        boundaries: set.staged(h[2]),
    };
    let summary = with_threads(args.threads.threads, || {
        run_atlas_range(&plan, 0..plan.len(), paths, &meta, &Bar::new())
    })?
    .map_err(|e| set.write_error(h[0], e))?;
    for w in &summary.warnings {
        eprintln!("warning: {w}");
    }
    // boundary curves of the families that ask for them, one family at a time (the
    // continuation fans its own work across the pool)
    let mut curves = vec![];
    for f in plan.families.iter().filter(|f| f.curves) {
        let started = std::time::Instant::now();
        let fc = with_threads(args.threads.threads, || {
            kirchhoff_sweep::atlas::curves::family_curves(&plan, f, &Bar::new())
        })?
        .map_err(|e| set.write_error(h[3], e))?;
        for n in &fc.notes {
            eprintln!("note: family {}: {n}", f.name);
        }
        for w in &fc.warnings {
            eprintln!("warning: family {}: {w}", f.name);
        }
        println!(
            "family {}: {} boundary curves, {} codimension-2 events in {:.1} s",
            f.name,
            fc.curves.len(),
            fc.events.len(),
            started.elapsed().as_secs_f64()
        );
        curves.push((f.name.clone(), fc));
    }
    let curves_t = kirchhoff_sweep::atlas::curves::curves_table(&curves);
    let events_t = kirchhoff_sweep::atlas::curves::events_table(&curves);
    set.write_table(h[3], &curves_t, &meta)?;
    set.write_table(h[4], &events_t, &meta)?;
    let mut inline = vec![];
    for (svg, png, fig) in &figures {
        inline.push(draw(&set, &plan, &summary, &curves, *svg, *png, fig)?);
    }
    let extra = vec![("Codimension-2 events".to_string(), events_t)];
    let report = crate::atlas_report::atlas_report(&plan, &summary, &spec, &meta, inline, extra);
    set.write_file(h_report, report.to_html().as_bytes())?;
    crate::args::commit_outputs(set)?;
    let secs = started.elapsed().as_secs_f64();
    println!(
        "{} bodies ({} failed) in {:.2} s ({:.1} ms per body): {} structure classes, {} zone \
         rows, {} boundary rows; written to {}",
        summary.bodies.len(),
        summary.failed,
        secs,
        1e3 * secs / summary.bodies.len().max(1) as f64,
        summary.classes.len(),
        summary.zone_rows,
        summary.boundary_rows,
        dir.display()
    );
    Ok(())
}

/// Which figure a file pair holds.
#[derive(Clone, Debug)]
enum Fig {
    /// The family with this index.
    Family(usize),
    /// The shape maps at the density ratio with this index.
    Map(usize),
}

/// The figures of an atlas: `atlas-NAME` per family, `atlas-map` (or `atlas-map-K` per
/// density ratio) for a shape grid.
fn figure_files(plan: &AtlasPlan) -> Vec<(String, Fig)> {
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
fn limits(plan: &AtlasPlan, f: &FamilyDef) -> Vec<(f64, [f64; 3])> {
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

fn draw(
    set: &kirchhoff_sweep::output::OutputSet,
    plan: &AtlasPlan,
    summary: &AtlasSummary,
    curves: &[(String, kirchhoff_sweep::continuation::FamilyCurves)],
    svg: usize,
    png: usize,
    fig: &Fig,
) -> Result<(String, Svg)> {
    /// Writes the figure's two files and returns it for the report.
    fn put(
        set: &kirchhoff_sweep::output::OutputSet,
        (svg, png): (usize, usize),
        size: (u32, u32),
        fig: &impl crate::plot::Figure,
    ) -> Result<Svg> {
        crate::plot::render(set, svg, size, fig)?;
        crate::plot::render(set, png, size, fig)?;
        Svg::render(size, fig)
    }
    match *fig {
        Fig::Family(k) => {
            let f = &plan.families[k];
            let b = plan.base;
            let p0 = match f.param {
                FamilyParam::B => b.b,
                FamilyParam::C => b.c,
                FamilyParam::DensityRatio => b.rho_s / b.rho_f,
            };
            let traced = curves.iter().find(|c| c.0 == f.name).map(|c| &c.1);
            let fig = FamilyFigure {
                family: f,
                stations: summary.bodies.iter().filter(|s| s.set == f.name).collect(),
                limits: limits(plan, f),
                curves: traced.map_or(vec![], |fc| {
                    fc.curves
                        .iter()
                        .map(|c| {
                            let pts = c.points.iter().map(|q| (q.p, q.r)).collect();
                            (c.mode_name.to_string(), c.level, pts)
                        })
                        .collect()
                }),
                events: traced.map_or(vec![], |fc| {
                    fc.events
                        .iter()
                        .filter_map(|e| e.r.map(|r| (e.p, r, e.kind.as_str().to_string())))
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
            Ok((caption, put(set, (svg, png), (1400, 900), &fig)?))
        }
        Fig::Map(k) => {
            let AtlasGrid::Shape {
                b_over_a,
                c_over_b,
                density_ratio,
            } = &plan.grid
            else {
                unreachable!("map figures exist only for a shape grid");
            };
            let d = density_ratio[k];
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
            Ok((caption, put(set, (svg, png), (1600, 1150), &fig)?))
        }
    }
}
