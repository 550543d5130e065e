//! The outputs of an atlas as `kirchhoff atlas` and `kirchhoff merge` (of a sharded
//! atlas run) write them: the five tables, the figures and `report.html`.

use crate::progress::Bar;
use anyhow::Result;
use kirchhoff_figures::atlas_plot::{FamilyFigure, GridMaps};
use kirchhoff_figures::html::Svg;
use kirchhoff_sweep::atlas::curves::TracedFamily;
use kirchhoff_sweep::atlas::shard::ShardSummary;
use kirchhoff_sweep::atlas::{AtlasGrid, AtlasPlan, AtlasSummary, FamilyDef, FamilyParam};
use kirchhoff_sweep::output::OutputPlan;
use kirchhoff_sweep::provenance::plan_metadata;
use kirchhoff_sweep::spec::SpecFile;

/// The atlas's tables, in the order they are declared.
pub const TABLES: [&str; 5] = [
    "atlas-bodies.parquet",
    "atlas-zones.parquet",
    "atlas-boundaries.parquet",
    "atlas-curves.parquet",
    "atlas-events.parquet",
];

/// The handles of an atlas's output set.
pub struct Handles {
    /// The tables, in the order of [`TABLES`].
    pub tables: Vec<usize>,
    /// The figures: the `.svg` and `.png` files and what they hold.
    pub figures: Vec<(usize, usize, Fig)>,
    /// `report.html`.
    pub report: usize,
}

/// Declares the atlas's tables, figures and report in `dir`.
pub fn declare(
    plan: &AtlasPlan,
    dir: &std::path::Path,
    out_arg: &str,
    no_plot: bool,
    command: &str,
) -> Result<(OutputPlan, Handles)> {
    let mut outputs = OutputPlan::new(command);
    let tables: Vec<usize> = TABLES
        .iter()
        .map(|t| outputs.file_in(dir, t, out_arg))
        .collect::<Result<_, _>>()?;
    let figures = if no_plot {
        vec![]
    } else {
        figure_files(plan)
            .into_iter()
            .map(|(stem, fig)| -> Result<_> {
                Ok((
                    outputs.file_in(dir, &format!("{stem}.svg"), out_arg)?,
                    outputs.file_in(dir, &format!("{stem}.png"), out_arg)?,
                    fig,
                ))
            })
            .collect::<Result<Vec<_>>>()?
    };
    let report = outputs.file_in(dir, "report.html", out_arg)?;
    Ok((
        outputs,
        Handles {
            tables,
            figures,
            report,
        },
    ))
}

/// The provenance of every atlas table (before the run's own entries).
pub fn atlas_meta(spec: &SpecFile, plan: &AtlasPlan) -> Vec<(String, String)> {
    let mut meta = plan_metadata(spec, &plan.template);
    meta.push(plan.rule.metadata());
    meta.push(("atlas_bodies".into(), plan.len().to_string()));
    meta
}

/// Draws the figures and writes the report (an unsharded run, or the merge of a sharded
/// one).
pub fn figures_and_report(
    set: &kirchhoff_sweep::output::OutputSet,
    h: &Handles,
    plan: &AtlasPlan,
    summary: &AtlasSummary,
    traced: &[TracedFamily],
    spec: &SpecFile,
    meta: &[(String, String)],
) -> Result<()> {
    let mut inline = vec![];
    for (svg, png, fig) in &h.figures {
        inline.push(draw(set, plan, summary, traced, *svg, *png, fig)?);
    }
    let extra = vec![(
        "Codimension-2 events".to_string(),
        kirchhoff_sweep::atlas::curves::traced_events_table(traced),
    )];
    let report =
        kirchhoff_figures::atlas_report::atlas_report(plan, summary, spec, meta, inline, extra);
    set.write_file(h.report, report.to_html().as_bytes())?;
    Ok(())
}

/// `kirchhoff merge RUN` of a complete atlas run: the five tables (each the
/// concatenation of the shards' parts), the figures and the report into `out`, as an
/// unsharded run writes them.
pub fn merge(
    run: &std::path::Path,
    st: &kirchhoff_sweep::shard::RunStatus,
    out: &std::path::Path,
    no_plot: bool,
) -> Result<()> {
    use kirchhoff_sweep::shard::{SHARD_KEYS, merge_table, parquet_metadata, read_side_files};
    let spec = SpecFile::parse(
        &run.join(kirchhoff_sweep::shard::RUN_FILE),
        st.info.spec.clone(),
    )?;
    let plan = AtlasPlan::from_spec(&spec, Some(out.to_path_buf()))?;
    let (outputs, h) = declare(&plan, out, "--out", no_plot, "merge")?;
    let set = crate::args::open_outputs(outputs)?;
    let mut merge_meta: Vec<(String, String)> = kirchhoff_sweep::provenance::base_metadata()
        .into_iter()
        .filter(|(k, _)| k == "created" || k == "command_line")
        .collect();
    merge_meta.push(set.metadata());
    let mut rows = vec![];
    for (t, table) in st.info.tables.iter().enumerate() {
        let n = merge_table(
            run,
            st,
            table,
            set.staged(h.tables[t]),
            &merge_meta,
            &Bar::new(),
        )
        .map_err(|e| set.write_error(h.tables[t], e))?;
        rows.push(n);
    }
    let mut side = ShardSummary::default();
    for text in read_side_files(run, st, kirchhoff_sweep::atlas::shard::SUMMARY_FILE)? {
        let s: ShardSummary = serde_json::from_str(&text)
            .map_err(|e| crate::usage(format!("RUN: a shard's summary cannot be read ({e})")))?;
        side.extend(s);
    }
    if side.summary.bodies.len() != plan.len() {
        return Err(crate::usage(format!(
            "RUN: the shards describe {} bodies, the spec has {}",
            side.summary.bodies.len(),
            plan.len()
        )));
    }
    // the provenance the tables carry (the first shard's, without its shard entries)
    let part0 = kirchhoff_sweep::shard::shard_dir(run, &st.info.tables[0], 0)
        .join(kirchhoff_sweep::shard::PART_FILE);
    let mut meta: Vec<(String, String)> = parquet_metadata(&part0)?
        .into_iter()
        .filter(|(k, _)| !SHARD_KEYS.contains(&k.as_str()) && k != "units")
        .collect();
    meta.extend(merge_meta);
    figures_and_report(&set, &h, &plan, &side.summary, &side.families, &spec, &meta)?;
    crate::args::commit_outputs(set)?;
    println!(
        "merged {} shards: {} bodies, {} zone rows, {} boundary rows, {} curve points, {} \
         events written to {}",
        st.info.shards,
        rows[0],
        rows[1],
        rows[2],
        rows[3],
        rows[4],
        out.display()
    );
    Ok(())
}

/// Which figure a file pair holds.
#[derive(Clone, Debug)]
pub enum Fig {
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
    curves: &[TracedFamily],
    svg: usize,
    png: usize,
    fig: &Fig,
) -> Result<(String, Svg)> {
    /// Writes the figure's two files and returns it for the report.
    fn put(
        set: &kirchhoff_sweep::output::OutputSet,
        (svg, png): (usize, usize),
        size: (u32, u32),
        fig: &impl kirchhoff_figures::plot::Figure,
    ) -> Result<Svg> {
        crate::plot::render(set, svg, size, fig)?;
        crate::plot::render(set, png, size, fig)?;
        Ok(Svg::render(size, fig)?)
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
