//! The outputs of an atlas as `kirchhoff atlas` and `kirchhoff merge` (of a sharded
//! atlas run) write them: the five tables, the figures and `report.html`.

use crate::progress::Bar;
use anyhow::Result;
use kirchhoff_figures::atlas_figures::{Fig, atlas_figure, figure_files};
use kirchhoff_figures::html::Svg;
use kirchhoff_sweep::atlas::curves::TracedFamily;
use kirchhoff_sweep::atlas::shard::ShardSummary;
use kirchhoff_sweep::atlas::{AtlasPlan, AtlasSummary};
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

/// The structure diagram's table, written after [`TABLES`] by an atlas with
/// `[atlas.structure]`.
pub const STRUCTURE_TABLE: &str = "atlas-structure.parquet";

/// The handles of an atlas's output set.
pub struct Handles {
    /// The tables, in the order of [`TABLES`], then [`STRUCTURE_TABLE`] if traced.
    pub tables: Vec<usize>,
    /// The figures: the `.svg` and `.png` files and what they hold.
    pub figures: Vec<(usize, usize, Fig)>,
    /// `report.html`.
    pub report: usize,
    /// `atlas-structure.svg` and `.png` (with `[atlas.structure]`, unless `--no-plot`).
    pub structure_figure: Option<(usize, usize)>,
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
    let mut tables: Vec<usize> = TABLES
        .iter()
        .map(|t| outputs.file_in(dir, t, out_arg))
        .collect::<Result<_, _>>()?;
    if plan.structure.is_some() {
        tables.push(outputs.file_in(dir, STRUCTURE_TABLE, out_arg)?);
    }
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
    let structure_figure = if no_plot || plan.structure.is_none() {
        None
    } else {
        Some((
            outputs.file_in(dir, "atlas-structure.svg", out_arg)?,
            outputs.file_in(dir, "atlas-structure.png", out_arg)?,
        ))
    };
    let report = outputs.file_in(dir, "report.html", out_arg)?;
    Ok((
        outputs,
        Handles {
            tables,
            figures,
            report,
            structure_figure,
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
    structure: Option<&kirchhoff_sweep::structure::Structure>,
    spec: &SpecFile,
    meta: &[(String, String)],
) -> Result<()> {
    let mut inline = vec![];
    for (svg, png, fig) in &h.figures {
        inline.push(draw(set, plan, summary, traced, *svg, *png, fig)?);
    }
    let mut extra = vec![(
        "Codimension-2 events".to_string(),
        kirchhoff_sweep::atlas::curves::traced_events_table(traced),
    )];
    if let (Some(s), Some(sd)) = (structure, &plan.structure) {
        if let Some((svg, png)) = h.structure_figure {
            // the spec's base body (the plane's own base holds the grid's other values)
            let b = plan.base;
            let base = [
                ("b_over_a", b.b / b.a),
                ("c_over_b", b.c / b.b),
                ("density_ratio", b.rho_s / b.rho_f),
            ];
            let at = |k: usize| {
                base.iter()
                    .find(|x| x.0 == sd.plane.axes[k].as_str())
                    .map_or(f64::NAN, |x| x.1)
            };
            let fig = kirchhoff_figures::structure_plot::StructureFigure {
                plane: &sd.plane,
                curves: &s.curves,
                mark: Some([at(0), at(1)]).filter(|m| m.iter().all(|v| v.is_finite())),
            };
            let size = (1300, 900);
            crate::plot::render(set, svg, size, &fig)?;
            crate::plot::render(set, png, size, &fig)?;
            inline.push((
                format!(
                    "The structure of the {} × {} plane: the event curves where the zone \
                     structure changes, one colour per set of equations (solid: two modes' \
                     boundaries cross; dashed: a boundary meets another mode's limit 2M_i; \
                     dotted: a window opens or closes), traced from the events of {} \
                     discovery lines; the base body marked.",
                    sd.plane.axes[0].as_str(),
                    sd.plane.axes[1].as_str(),
                    2 * sd.lines
                ),
                Svg::render(size, &fig)?,
            ));
        }
        extra.push((
            "Event curves of the structure diagram".to_string(),
            kirchhoff_sweep::structure::curves_summary_table(s),
        ));
    }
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
    figures_and_report(
        &set,
        &h,
        &plan,
        &side.summary,
        &side.families,
        None,
        &spec,
        &meta,
    )?;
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

fn draw(
    set: &kirchhoff_sweep::output::OutputSet,
    plan: &AtlasPlan,
    summary: &AtlasSummary,
    traced: &[TracedFamily],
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
    let (caption, size, fig) = atlas_figure(plan, summary, traced, fig)?;
    Ok((caption, put(set, (svg, png), size, &fig)?))
}
