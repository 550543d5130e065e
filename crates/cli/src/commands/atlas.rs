//! `kirchhoff atlas SPEC`: the zone diagram of every body of a grid over shape and
//! density and of 1-parameter families through a base body, as tables and figures
//! (what `make atlas` runs).

use crate::atlas_plot::{FamilyFigure, GridMaps};
use crate::html::Svg;
use crate::progress::Bar;
use anyhow::Result;
use kirchhoff_sweep::atlas::curves::{TracedFamily, curves_table, events_table};
use kirchhoff_sweep::atlas::shard::{ShardSummary, split_items, traced_families};
use kirchhoff_sweep::atlas::{
    AtlasGrid, AtlasPaths, AtlasPlan, AtlasSummary, FamilyDef, FamilyParam, run_atlas_range,
};
use kirchhoff_sweep::evaluate::{check_threads, with_threads};
use kirchhoff_sweep::output::OutputPlan;
use kirchhoff_sweep::provenance::plan_metadata;
use kirchhoff_sweep::shard::{check_shard_count, parse_shards};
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
    /// Skip the figures (not with --shards: `kirchhoff merge` writes the figures).
    #[arg(long, conflicts_with = "shards")]
    pub no_plot: bool,
    /// Split the atlas into this many shards (a sharded run: the output folder becomes
    /// the run folder; see `kirchhoff status` and `kirchhoff merge`, which writes the
    /// figures and the report).
    #[arg(long, requires = "shard", allow_hyphen_values = true, value_parser = crate::args::count::<usize>)]
    pub shards: Option<usize>,
    /// The shard(s) to compute: an index (0-based), a range A-B or a list like 0,3-5.
    #[arg(long, requires = "shards", allow_hyphen_values = true)]
    pub shard: Option<String>,
}

/// The atlas's tables, in the order they are declared.
pub const TABLES: [&str; 5] = [
    "atlas-bodies.parquet",
    "atlas-zones.parquet",
    "atlas-boundaries.parquet",
    "atlas-curves.parquet",
    "atlas-events.parquet",
];

/// The handles of an atlas's output set.
struct Handles {
    tables: Vec<usize>,
    figures: Vec<(usize, usize, Fig)>,
    report: usize,
}

/// Declares the atlas's tables, figures and report in `dir`.
fn declare(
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
fn atlas_meta(spec: &SpecFile, plan: &AtlasPlan) -> Vec<(String, String)> {
    let mut meta = plan_metadata(spec, &plan.template);
    meta.push(plan.rule.metadata());
    meta.push(("atlas_bodies".into(), plan.len().to_string()));
    meta
}

/// Traces the curves of the families `fams` (indices into `plan.families`), one family
/// at a time (the continuation fans its own work across the pool), printing their notes
/// and warnings.
fn trace(
    plan: &AtlasPlan,
    fams: &[usize],
    threads: usize,
) -> Result<Vec<(String, kirchhoff_sweep::continuation::FamilyCurves)>> {
    let mut curves = vec![];
    for f in fams.iter().map(|&k| &plan.families[k]) {
        let started = std::time::Instant::now();
        let fc = with_threads(threads, || {
            kirchhoff_sweep::atlas::curves::family_curves(plan, f, &Bar::new())
        })??;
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
    Ok(curves)
}

/// Runs `kirchhoff atlas`.
pub fn run(args: Args) -> Result<()> {
    crate::signals::graceful();
    check_threads(args.threads.threads)?;
    let spec = SpecFile::read(&args.spec)?;
    let plan = AtlasPlan::from_spec(&spec, args.out.clone())?;
    if let (Some(k), Some(sel)) = (args.shards, &args.shard) {
        return run_shards(&args, &spec, &plan, k, sel);
    }
    let dir = plan.template.out_dir.clone();
    let out_arg = if args.out.is_some() {
        "--out"
    } else {
        "the spec's output.dir"
    };
    let (outputs, h) = declare(&plan, &dir, out_arg, args.no_plot, "atlas")?;
    let set = crate::args::open_outputs(outputs)?;
    let mut meta = atlas_meta(&spec, &plan);
    meta.push(set.metadata());
    let started = std::time::Instant::now();
    let paths = AtlasPaths {
        bodies: set.staged(h.tables[0]),
        zones: set.staged(h.tables[1]),
        boundaries: set.staged(h.tables[2]),
    };
    let summary = with_threads(args.threads.threads, || {
        run_atlas_range(&plan, 0..plan.len(), paths, &meta, &Bar::new())
    })?
    .map_err(|e| set.write_error(h.tables[0], e))?;
    for w in &summary.warnings {
        eprintln!("warning: {w}");
    }
    let curves = trace(&plan, &traced_families(&plan), args.threads.threads).map_err(|e| {
        match e.downcast::<kirchhoff_sweep::SweepError>() {
            Ok(e) => set.write_error(h.tables[3], e).into(),
            Err(e) => e,
        }
    })?;
    set.write_table(h.tables[3], &curves_table(&curves), &meta)?;
    set.write_table(h.tables[4], &events_table(&curves), &meta)?;
    let traced: Vec<TracedFamily> = curves
        .iter()
        .map(|(n, fc)| TracedFamily::new(n, fc))
        .collect();
    figures_and_report(&set, &h, &plan, &summary, &traced, &spec, &meta)?;
    crate::args::commit_outputs(set)?;
    let secs = started.elapsed().as_secs_f64();
    println!(
        "{} bodies ({} failed{}) in {:.2} s ({:.1} ms per body): {} structure classes, {} zone \
         rows, {} boundary rows; written to {}",
        summary.bodies.len(),
        summary.failed,
        partial_text(summary.partial),
        secs,
        1e3 * secs / summary.bodies.len().max(1) as f64,
        summary.classes.len(),
        summary.zone_rows,
        summary.boundary_rows,
        dir.display()
    );
    Ok(())
}

/// Draws the figures and writes the report (an unsharded run, or the merge of a sharded
/// one).
fn figures_and_report(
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
    let report = crate::atlas_report::atlas_report(plan, summary, spec, meta, inline, extra);
    set.write_file(h.report, report.to_html().as_bytes())?;
    Ok(())
}

/// `--shards K --shard SEL`: the selected shards' bodies and traced families into the
/// run folder (see [`kirchhoff_sweep::atlas::shard`]).
fn run_shards(args: &Args, spec: &SpecFile, plan: &AtlasPlan, k: usize, sel: &str) -> Result<()> {
    check_shard_count(k)?;
    let selected = parse_shards(sel, k)?;
    let info = kirchhoff_sweep::atlas::shard::run_info(plan, &spec.text, k);
    let run = plan.template.out_dir.clone();
    crate::commands::shards::run_shards(&run, &info, &selected, |_, items, out| {
        let (bodies, fams) = split_items(plan, items);
        let mut meta = atlas_meta(spec, plan);
        meta.extend(out.meta.iter().cloned());
        let set = out.set;
        let p = &out.parts;
        let paths = AtlasPaths {
            bodies: set.staged(p[0]),
            zones: set.staged(p[1]),
            boundaries: set.staged(p[2]),
        };
        let summary = with_threads(args.threads.threads, || {
            run_atlas_range(plan, bodies, paths, &meta, &Bar::new())
        })?
        .map_err(|e| set.write_error(p[0], e))?;
        for w in &summary.warnings {
            eprintln!("warning: {w}");
        }
        let curves = trace(plan, &fams, args.threads.threads)?;
        set.write_table(p[3], &curves_table(&curves), &meta)?;
        set.write_table(p[4], &events_table(&curves), &meta)?;
        let side = ShardSummary {
            summary,
            families: curves
                .iter()
                .map(|(n, fc)| TracedFamily::new(n, fc))
                .collect(),
        };
        set.write_file(out.side[0], serde_json::to_string(&side)?.as_bytes())?;
        Ok(())
    })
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

/// `, N partial` for the bodies whose stability is unknown somewhere (none: nothing).
fn partial_text(n: usize) -> String {
    if n == 0 {
        String::new()
    } else {
        format!(", {n} partial: stability unknown somewhere, no class")
    }
}
