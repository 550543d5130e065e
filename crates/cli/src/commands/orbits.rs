//! `kirchhoff orbits [SPEC]` (every branch switch along a body's zone diagram): the
//! families as `orbits.parquet`, their events as `orbit-events.parquet`, the branch
//! diagram as `orbit-branches.svg` (with the zone numbers of the body's zone map), the
//! `L`-space views of the elliptic regions (`orbit-zone2.svg`, `orbit-zone7.svg`,
//! [`kirchhoff_figures::orbit_views`]) and `orbits-report.html` (`kirchhoff_floquet::orbit::{continue_family, orbit_diagram}`).

use crate::shared::orbits::{
    check_segments, events_table, family_json, metadata, opts_error, orbits_table, warn_limits,
};
use crate::usage;
use anyhow::Result;
use kirchhoff_figures::html::Svg;
use kirchhoff_figures::orbit_views::VIEWS;
use kirchhoff_figures::orbits_report::{BRANCH_SIZE, REPORT_FILE, VIEW_SIZE, orbits_report};
use kirchhoff_floquet::orbit::{ContinuationOptions, DiagramOptions, orbit_diagram};
use kirchhoff_sweep::error::Num;
use kirchhoff_sweep::output::OutputPlan;
use kirchhoff_sweep::paper;
use kirchhoff_sweep::plan::Plan;
use kirchhoff_sweep::provenance::plan_metadata;
use kirchhoff_sweep::spec::SpecFile;
use kirchhoff_sweep::zones::{check_zone_plan, zone_map};
use serde_json::json;
use std::path::PathBuf;

/// Arguments of `kirchhoff orbits`.
#[derive(clap::Args, Debug)]
pub struct OrbitsArgs {
    /// The spec (TOML) whose body is used, and whose zone map (as `kirchhoff zones`
    /// computes it) numbers the zones; default: the paper's diagram (sweeps/zones.toml).
    pub spec: Option<PathBuf>,
    /// Output folder (overrides `[output] dir`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Shooting segments per period of the planar families.
    #[arg(long, default_value_t = 4, allow_hyphen_values = true, value_parser = crate::args::count::<usize>)]
    pub segments: usize,
    /// Points per family at most (≥ 2).
    #[arg(long = "max-points", default_value_t = 400, allow_hyphen_values = true, value_parser = crate::args::count::<usize>)]
    pub max_points: usize,
    /// The fraction of each existence range left out at each end, 0 < edge < 0.5.
    #[arg(long, default_value_t = 0.02, allow_hyphen_values = true)]
    pub edge: f64,
    /// Generations of switched families (≥ 1): 1 switches at the planar modes' branch
    /// points and period doublings only, 2 also at those of the families found, and so
    /// on. Default: until no new family (within --max-families).
    #[arg(long, allow_hyphen_values = true, value_parser = crate::args::count::<usize>)]
    pub depth: Option<usize>,
    /// Families at most, the planar modes included (≥ 1): a bound on the work of the
    /// tree. Events left by it are listed (`not_switched = budget`) and warned about.
    #[arg(long = "max-families", default_value_t = 64, allow_hyphen_values = true, value_parser = crate::args::count::<usize>)]
    pub max_families: usize,
    /// Skip the figures (orbit-branches.svg, orbit-zone*.svg; the report is still written).
    #[arg(long)]
    pub no_plot: bool,
}

/// Runs `kirchhoff orbits`.
pub fn orbits_cmd(a: OrbitsArgs) -> Result<()> {
    let spec = match &a.spec {
        Some(p) => SpecFile::read(p)?,
        None => paper::zones_spec(),
    };
    crate::shared::spec::refuse_atlas(&spec, "orbits")?;
    let plan = Plan::from_spec(&spec, a.out.clone())?;
    if plan.bodies.len() != 1 {
        return Err(usage(format!(
            "SPEC: the body grid has {} bodies; orbits takes one",
            plan.bodies.len()
        )));
    }
    let body = plan.bodies[0].body.clone();
    if !body.is_diagonal() {
        return Err(usage(
            "SPEC: orbits needs a body with diagonal M, I and S = 0 (planar modes)",
        ));
    }
    let rule = check_zone_plan(&spec, &plan)?;
    let opts = DiagramOptions {
        continuation: ContinuationOptions {
            max_points: a.max_points,
            ..ContinuationOptions::default()
        },
        segments: a.segments,
        edge: a.edge,
        depth: a.depth.unwrap_or(usize::MAX),
        max_families: a.max_families,
        ..DiagramOptions::default()
    };
    check_segments(a.segments)?;
    if !(a.edge > 0.0 && a.edge < 0.5) {
        return Err(usage(format!(
            "--edge: {} (allowed 0 < edge < 0.5)",
            Num(a.edge)
        )));
    }
    opts.continuation.validate().map_err(opts_error)?;
    let out_arg = if a.out.is_some() {
        "--out"
    } else {
        "the spec's output.dir"
    };
    let mut outputs = OutputPlan::new("orbits");
    let h_o = outputs.file_in(&plan.out_dir, "orbits.parquet", out_arg)?;
    let h_e = outputs.file_in(&plan.out_dir, "orbit-events.parquet", out_arg)?;
    let h_report = outputs.file_in(&plan.out_dir, REPORT_FILE, out_arg)?;
    let h_fig = if a.no_plot {
        None
    } else {
        let views = VIEWS
            .iter()
            .map(|v| outputs.file_in(&plan.out_dir, v.file, out_arg))
            .collect::<Result<Vec<_>, _>>()?;
        Some((
            outputs.file_in(&plan.out_dir, "orbit-branches.svg", out_arg)?,
            views,
        ))
    };
    let map = zone_map(&plan, rule)?;
    let families = orbit_diagram(&body, &opts).map_err(opts_error)?;
    warn_limits(&families);
    let report = json!({
        "families": families.iter().map(family_json).collect::<Vec<_>>(),
    });
    let set = crate::args::open_outputs(outputs)?;
    let mut meta = metadata(&body, &set, &report);
    meta.extend(
        plan_metadata(&spec, &plan)
            .into_iter()
            .filter(|(k, _)| k == "spec" || k == "name"),
    );
    let events = events_table(&body, &families);
    set.write_table(h_o, &orbits_table(&body, &families), &meta)?;
    set.write_table(h_e, &events, &meta)?;
    let (mut views, mut branch, mut view_svgs) = (Vec::new(), None, Vec::new());
    if let Some((h, hv)) = h_fig {
        let fig =
            kirchhoff_figures::orbits_plot::BranchFigure::new(&families, &body).with_zones(&map);
        crate::plot::render(&set, h, BRANCH_SIZE, &fig)?;
        branch = Some(Svg::render(BRANCH_SIZE, &fig)?);
        for (spec_v, h) in VIEWS.iter().zip(hv) {
            let v = kirchhoff_figures::orbit_views::compute(&body, &families, &map, *spec_v)?;
            crate::plot::render(&set, h, VIEW_SIZE, &v)?;
            view_svgs.push(Svg::render(VIEW_SIZE, &v)?);
            views.push(v);
        }
    }
    let html = orbits_report(
        &families,
        &body,
        &spec,
        &meta,
        &events,
        &views,
        branch,
        view_svgs,
        plan.out_dir.join("report.html").is_file(),
    );
    set.write_file(h_report, html.to_html().as_bytes())?;
    crate::args::commit_outputs(set)?;
    for v in &views {
        match &v.orbit {
            Some(o) => println!(
                "{}: {} at r = {:.10} (period {:.6}, {}), closure {:.1e}",
                v.spec.file,
                o.family,
                o.point.r,
                o.point.period,
                o.point.multipliers.stability.as_str(),
                o.closure
            ),
            None => println!("{}: no bridge family through r = {}", v.spec.file, v.spec.r),
        }
    }
    for f in &families {
        match &f.result {
            Ok(fam) => println!(
                "{:<36} {:>4} points  r {:>9.6} … {:<9.6}  {}",
                f.name,
                fam.points.len(),
                fam.points.first().map_or(f64::NAN, |p| p.r),
                fam.points.last().map_or(f64::NAN, |p| p.r),
                f.end().unwrap_or_default()
            ),
            Err(e) => println!("{:<36} failed: {e}", f.name),
        }
    }
    println!("wrote {}", plan.out_dir.join("orbits.parquet").display());
    Ok(())
}
