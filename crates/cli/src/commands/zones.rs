//! `kirchhoff zones [SPEC]`: the stability diagram, its boundaries and zones, as tables
//! and figures, and `report.html` (what `make zones` runs).

use crate::progress::Bar;
use anyhow::Result;
use kirchhoff_figures::html::Svg;
use kirchhoff_figures::zones_report::{FIGURE_SIZE, zones_report};
use kirchhoff_sweep::evaluate::{check_threads, with_threads};
use kirchhoff_sweep::output::OutputPlan;
use kirchhoff_sweep::paper;
use kirchhoff_sweep::pipeline::write_rows;
use kirchhoff_sweep::plan::Plan;
use kirchhoff_sweep::provenance::plan_metadata;
use kirchhoff_sweep::schema::{boundaries_table, rows_table, zones_table};
use kirchhoff_sweep::spec::SpecFile;
use kirchhoff_sweep::table::ParquetSink;
use kirchhoff_sweep::zones::{ZoneMap, check_zone_plan, zone_map_streaming};
use std::path::PathBuf;

/// Arguments of `kirchhoff zones`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The spec (TOML); default: the paper's diagram (sweeps/zones.toml).
    pub spec: Option<PathBuf>,
    /// Output folder (overrides `[output] dir`; default results/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads.
    #[command(flatten)]
    pub threads: crate::args::ThreadsArg,
    /// Skip the figures (report.html is still written, without the diagram).
    #[arg(long)]
    pub no_plot: bool,
    /// The formats of the zone diagram, comma-separated: svg, png, pdf (vector, fonts
    /// embedded), written as zones.svg, zones.png, zones.pdf.
    #[arg(long, default_value = "svg,png")]
    pub format: String,
}

/// A zone's unstable modes, then those of unknown stability marked `?` (`none` if
/// neither).
fn unstable_text(z: &kirchhoff_sweep::zones::Zone) -> String {
    let names: Vec<String> = z
        .unstable
        .iter()
        .map(|s| s.to_string())
        .chain(z.unknown.iter().map(|s| format!("{s}?")))
        .collect();
    if names.is_empty() {
        "none".to_string()
    } else {
        names.join(" ")
    }
}

/// Prints the zone table (`T_c?`: the stability of `T_c` is unknown there; `r/M_s` is
/// "n/a" for a body given by its tensors: it has no solid mass `M_s`).
pub fn print_zones(map: &ZoneMap, ms: Option<f64>) {
    println!(
        "{:<6} {:>14} {:>14} {:>10} {:>10}  unstable, unknown? (present)",
        "zone", "r_lo", "r_hi", "r_lo/M_s", "r_hi/M_s"
    );
    let per_ms = |r: f64| ms.map_or("n/a".to_string(), |m| format!("{:.5}", r / m));
    for z in &map.zones {
        let (a, b) = (per_ms(z.r_lo), per_ms(z.r_hi));
        println!(
            "{:<6} {:>14.10} {:>14.10} {:>10} {:>10}  {} ({})",
            z.zone,
            z.r_lo,
            z.r_hi,
            a,
            b,
            unstable_text(z),
            z.present.join(" ")
        );
    }
}

/// Runs `kirchhoff zones`.
pub fn run(args: Args) -> Result<()> {
    crate::signals::graceful();
    check_threads(args.threads.threads)?;
    let spec = match &args.spec {
        Some(p) => SpecFile::read(p)?,
        None => paper::zones_spec(),
    };
    crate::shared::spec::refuse_atlas(&spec, "zones")?;
    let plan = Plan::from_spec(&spec, args.out.clone())?;
    let min_width = check_zone_plan(&spec, &plan)?;
    let dir = &plan.out_dir;
    // errors name where the folder came from: the flag, or the spec's key
    let out_arg = if args.out.is_some() {
        "--out"
    } else {
        "the spec's output.dir"
    };
    let mut outputs = OutputPlan::new("zones");
    let h_sweep = outputs.file_in(dir, "stability.parquet", out_arg)?;
    let h_bounds = outputs.file_in(dir, "zone-boundaries.parquet", out_arg)?;
    let h_zones = outputs.file_in(dir, "zones.parquet", out_arg)?;
    let h_report = outputs.file_in(dir, "report.html", out_arg)?;
    let formats = crate::plot::formats("--format", &args.format)?;
    let h_figs = if args.no_plot {
        None
    } else {
        Some(
            formats
                .iter()
                .map(|f| {
                    Ok((
                        outputs.file_in(dir, &format!("zones.{}", f.extension()), out_arg)?,
                        *f,
                    ))
                })
                .collect::<Result<Vec<_>>>()?,
        )
    };
    let set = crate::args::open_outputs(outputs)?;
    let started = std::time::Instant::now();
    let ms = plan.bodies[0].body.solid_mass();
    let mut meta = plan_metadata(&spec, &plan);
    meta.push(min_width.metadata());
    meta.push(set.metadata());
    // the large sweep table is streamed to its staged file as it is computed (two batches
    // of rows in memory at a time), the zone finder keeping one small sample per point
    let mut sink = None;
    let staged = set.staged(h_sweep);
    let map = with_threads(args.threads.threads, || {
        zone_map_streaming(&plan, min_width, &Bar::new(), |rows| {
            write_rows(&mut sink, rows, staged, &meta)
        })
    })?
    .map_err(|e| set.write_error(h_sweep, e))?;
    let rows = match sink {
        Some(s) => s.finish(),
        None => ParquetSink::create(staged, &rows_table(&[]), &meta).and_then(|s| s.finish()),
    }
    .map_err(|e| set.write_error(h_sweep, e))?;
    for w in &map.warnings {
        eprintln!("warning: {w}");
    }
    let map_secs = started.elapsed().as_secs_f64();
    set.write_table(h_bounds, &boundaries_table(&map, ms), &meta)?;
    set.write_table(h_zones, &zones_table(&map, ms), &meta)?;
    let body = &plan.bodies[0].body;
    let fig = kirchhoff_figures::zones_plot::ZoneFigure::new(&map, body);
    let inline = match h_figs {
        Some(files) => {
            for (h, format) in files {
                crate::plot::render_format(&set, h, format, FIGURE_SIZE, &fig)?;
            }
            Some(Svg::render(FIGURE_SIZE, &fig)?)
        }
        None => None,
    };
    let orbits = dir
        .join(kirchhoff_figures::orbits_report::REPORT_FILE)
        .is_file();
    let report = zones_report(&map, body, &spec, &meta, inline, orbits);
    set.write_file(h_report, report.to_html().as_bytes())?;
    crate::args::commit_outputs(set)?;
    print_zones(&map, ms);
    let n_zones = map.zones.iter().filter(|z| !z.window).count();
    let n_windows = map.zones.len() - n_zones;
    println!(
        "{} zones, {} fine windows, {} boundaries from {} points in {:.2} s (zone map {:.2} s, \
         tables and figures {:.2} s); written to {}",
        n_zones,
        n_windows,
        map.boundaries.len(),
        rows,
        started.elapsed().as_secs_f64(),
        map_secs,
        started.elapsed().as_secs_f64() - map_secs,
        dir.display()
    );
    Ok(())
}
