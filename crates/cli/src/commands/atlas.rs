//! `kirchhoff atlas SPEC`: the zone diagram of every body of a grid over shape and
//! density and of 1-parameter families through a base body, as tables and figures
//! (what `make atlas` runs).

use crate::progress::Bar;
use crate::shared::atlas_outputs::{atlas_meta, declare, figures_and_report};
use anyhow::Result;
use kirchhoff_sweep::atlas::curves::{TracedFamily, curves_table, events_table};
use kirchhoff_sweep::atlas::shard::{ShardSummary, split_items, traced_families};
use kirchhoff_sweep::atlas::{AtlasPaths, AtlasPlan, run_atlas_range};
use kirchhoff_sweep::evaluate::{check_threads, with_threads};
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

/// Traces the structure diagram of `[atlas.structure]` (the event curves of the grid's
/// plane), printing a summary, its warnings and the untraced events.
fn structure(
    plan: &AtlasPlan,
    sd: &kirchhoff_sweep::atlas::StructureDef,
    threads: usize,
) -> std::result::Result<kirchhoff_sweep::structure::Structure, kirchhoff_sweep::SweepError> {
    use kirchhoff_sweep::structure::{CurveKind, StructureOptions, trace_structure};
    let started = std::time::Instant::now();
    let mut opts = StructureOptions {
        lines: sd.lines,
        ..StructureOptions::default()
    };
    opts.curve = kirchhoff_sweep::atlas::curves::template_curve_options(plan);
    opts.curve.discovery_p = sd.discovery_p;
    let modes = kirchhoff_dynamics::planar::Mode::ALL;
    let s = with_threads(threads, || {
        trace_structure(&sd.plane, &modes, &opts, &Bar::new())
    })??;
    for w in &s.warnings {
        eprintln!("warning: structure: {w}");
    }
    for (what, n) in &s.untraced {
        eprintln!("note: structure: {n} events not traced ({what})");
    }
    let count = |k: CurveKind| s.curves.iter().filter(|c| c.spec.kind == k).count();
    println!(
        "structure of the {} x {} plane: {} event curves ({} folds, {} crossings, {} limit \
         crossings, {} range ends), {} points, from {} discovery lines, in {:.1} s",
        sd.plane.axes[0].as_str(),
        sd.plane.axes[1].as_str(),
        s.curves.len(),
        count(CurveKind::Fold),
        count(CurveKind::Crossing),
        count(CurveKind::Limit),
        count(CurveKind::End),
        s.curves.iter().map(|c| c.points.len()).sum::<usize>(),
        2 * sd.lines,
        started.elapsed().as_secs_f64()
    );
    Ok(s)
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
    let structure = match &plan.structure {
        Some(sd) => {
            let s = structure(&plan, sd, args.threads.threads)
                .map_err(|e| set.write_error(h.tables[5], e))?;
            set.write_table(
                h.tables[5],
                &kirchhoff_sweep::structure::structure_table(&sd.plane, &s),
                &meta,
            )?;
            Some(s)
        }
        None => None,
    };
    let traced: Vec<TracedFamily> = curves
        .iter()
        .map(|(n, fc)| TracedFamily::new(n, fc))
        .collect();
    figures_and_report(
        &set,
        &h,
        &plan,
        &summary,
        &traced,
        structure.as_ref(),
        &spec,
        &meta,
    )?;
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

/// `--shards K --shard SEL`: the selected shards' bodies and traced families into the
/// run folder (see [`kirchhoff_sweep::atlas::shard`]).
fn run_shards(args: &Args, spec: &SpecFile, plan: &AtlasPlan, k: usize, sel: &str) -> Result<()> {
    check_shard_count(k)?;
    plan.check_shardable(spec)?;
    let selected = parse_shards(sel, k)?;
    let info = kirchhoff_sweep::atlas::shard::run_info(plan, &spec.text, k);
    let run = plan.template.out_dir.clone();
    crate::shared::shards::run_shards(&run, &info, &selected, |_, items, out| {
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

/// `, N partial` for the bodies whose stability is unknown somewhere (none: nothing).
fn partial_text(n: usize) -> String {
    if n == 0 {
        String::new()
    } else {
        format!(", {n} partial: stability unknown somewhere, no class")
    }
}
