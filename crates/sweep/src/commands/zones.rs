//! `kirchhoff zones [SPEC]`: the stability diagram, its boundaries and zones, as tables
//! and figures (what `make zones` runs).

use crate::commands::sweep::{plan_metadata, prepare_out_dir};
use crate::plan::{Plan, RatioGrid};
use crate::run::{rows_table, with_threads};
use crate::spec::SpecFile;
use crate::table::{Column, Table, write_parquet};
use crate::zones::{ZoneMap, zone_map};
use anyhow::Result;
use std::path::PathBuf;

/// The default spec, compiled in, used when no SPEC is given.
pub const DEFAULT_SPEC: &str = include_str!("../../../../sweeps/zones.toml");

/// Arguments of `kirchhoff zones`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The spec (TOML); default: the paper's diagram (sweeps/zones.toml).
    pub spec: Option<PathBuf>,
    /// Output folder (overrides `[output] dir`; default results/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Skip the figures.
    #[arg(long)]
    pub no_plot: bool,
}

/// The boundaries as a table.
pub fn boundaries_table(map: &ZoneMap, ms: Option<f64>) -> Table {
    let b = &map.boundaries;
    let mut t = Table::default();
    t.push(
        "mode",
        "",
        Column::Str(b.iter().map(|x| x.mode.clone()).collect()),
    );
    t.push("r", "P.P/E", Column::F64(b.iter().map(|x| x.r).collect()));
    t.push(
        "r_over_ms",
        "P.P/(E M_s)",
        Column::OptF64(b.iter().map(|x| ms.map(|m| x.r / m)).collect()),
    );
    t.push(
        "kind",
        "existence | transition | stability",
        Column::Str(b.iter().map(|x| x.kind.to_string()).collect()),
    );
    t.push(
        "level",
        "Tr C at the boundary",
        Column::OptF64(b.iter().map(|x| x.level).collect()),
    );
    t.push(
        "bracket",
        "final bracket width in r",
        Column::OptF64(b.iter().map(|x| x.bracket).collect()),
    );
    t.push(
        "check_offset",
        "h in r",
        Column::OptF64(b.iter().map(|x| x.check_offset).collect()),
    );
    t.push(
        "check_below",
        "Tr C - level at r - h",
        Column::OptF64(b.iter().map(|x| x.check_below).collect()),
    );
    t.push(
        "check_above",
        "Tr C - level at r + h",
        Column::OptF64(b.iter().map(|x| x.check_above).collect()),
    );
    t
}

/// The zones as a table.
pub fn zones_table(map: &ZoneMap, ms: Option<f64>) -> Table {
    let z = &map.zones;
    let mut t = Table::default();
    t.push(
        "zone",
        "",
        Column::Str(z.iter().map(|x| x.zone.clone()).collect()),
    );
    t.push(
        "number",
        "",
        Column::I64(z.iter().map(|x| i64::from(x.number)).collect()),
    );
    t.push(
        "fine_window",
        "fine window (sub-zone)",
        Column::Bool(z.iter().map(|x| x.window).collect()),
    );
    t.push(
        "r_lo",
        "P.P/E",
        Column::F64(z.iter().map(|x| x.r_lo).collect()),
    );
    t.push(
        "r_hi",
        "P.P/E",
        Column::F64(z.iter().map(|x| x.r_hi).collect()),
    );
    t.push(
        "r_lo_over_ms",
        "",
        Column::OptF64(z.iter().map(|x| ms.map(|m| x.r_lo / m)).collect()),
    );
    t.push(
        "r_hi_over_ms",
        "",
        Column::OptF64(z.iter().map(|x| ms.map(|m| x.r_hi / m)).collect()),
    );
    t.push(
        "modes_present",
        "comma separated",
        Column::Str(z.iter().map(|x| x.present.join(",")).collect()),
    );
    t.push(
        "modes_unstable",
        "comma separated",
        Column::Str(z.iter().map(|x| x.unstable.join(",")).collect()),
    );
    t
}

/// Prints the zone table.
pub fn print_zones(map: &ZoneMap, ms: Option<f64>) {
    println!(
        "{:<6} {:>14} {:>14} {:>10} {:>10}  unstable (present)",
        "zone", "r_lo", "r_hi", "r_lo/M_s", "r_hi/M_s"
    );
    for z in &map.zones {
        let (a, b) = ms.map_or((f64::NAN, f64::NAN), |m| (z.r_lo / m, z.r_hi / m));
        println!(
            "{:<6} {:>14.10} {:>14.10} {:>10.5} {:>10.5}  {} ({})",
            z.zone,
            z.r_lo,
            z.r_hi,
            a,
            b,
            if z.unstable.is_empty() {
                "none".to_string()
            } else {
                z.unstable.join(" ")
            },
            z.present.join(" ")
        );
    }
}

/// Runs `kirchhoff zones`.
pub fn run(args: Args) -> Result<()> {
    crate::run::check_threads(args.threads)?;
    let spec = match &args.spec {
        Some(p) => SpecFile::read(p)?,
        None => SpecFile::parse(
            std::path::Path::new("sweeps/zones.toml (built in)"),
            DEFAULT_SPEC.to_string(),
        )?,
    };
    let plan = Plan::from_spec(&spec, args.out.clone())?;
    if plan.bodies.len() != 1 {
        return Err(spec.error_at(
            Some("body"),
            crate::spec::first_grid_key(&spec.spec),
            format!("zones needs one body, the spec has {}", plan.bodies.len()),
        ));
    }
    if !matches!(plan.ratio, RatioGrid::Existence { .. }) {
        return Err(spec.error_at(
            Some("ratio"),
            "existence",
            "zones samples every mode over its existence range: use existence = n",
        ));
    }
    let min_width = spec
        .spec
        .zones
        .as_ref()
        .and_then(|z| z.min_width)
        .unwrap_or(0.01);
    if !(min_width.is_finite() && min_width >= 0.0) {
        return Err(spec.error_at(
            Some("zones"),
            "min_width",
            format!("{min_width}: must be a finite number >= 0"),
        ));
    }
    let bp = &plan.bodies[0];
    if bp.modes.iter().all(|m| {
        let (lo, hi) = m.existence(&bp.body);
        hi <= lo
    }) {
        return Err(spec.error_at(
            None,
            "modes",
            "none of the modes exists for this body (empty existence ranges)",
        ));
    }
    prepare_out_dir(&plan.out_dir)?;
    let started = std::time::Instant::now();
    let map = with_threads(args.threads, || zone_map(&plan, min_width))??;
    let map_secs = started.elapsed().as_secs_f64();
    let ms = plan.bodies[0].body.solid_mass();
    let mut meta = plan_metadata(&spec, &plan);
    meta.push(("min_width".into(), min_width.to_string()));
    let dir = &plan.out_dir;
    // the large sweep table is written alongside the small tables and the figures
    let (sweep, rest) = with_threads(args.threads, || {
        rayon::join(
            || {
                write_parquet(
                    &dir.join("stability.parquet"),
                    &rows_table(&map.rows),
                    &meta,
                )
            },
            || -> Result<()> {
                write_parquet(
                    &dir.join("zone-boundaries.parquet"),
                    &boundaries_table(&map, ms),
                    &meta,
                )?;
                write_parquet(&dir.join("zones.parquet"), &zones_table(&map, ms), &meta)?;
                if !args.no_plot {
                    let fig = crate::zones_plot::ZoneFigure::new(&map, &plan.bodies[0].body);
                    crate::plot::render(&dir.join("zones.svg"), (1400, 800), &fig)?;
                    crate::plot::render(&dir.join("zones.png"), (1400, 800), &fig)?;
                }
                Ok(())
            },
        )
    })?;
    sweep?;
    rest?;
    print_zones(&map, ms);
    let n_zones = map.zones.iter().filter(|z| !z.window).count();
    let n_windows = map.zones.len() - n_zones;
    println!(
        "{} zones, {} fine windows, {} boundaries from {} points in {:.2} s (zone map {:.2} s, \
         tables and figures {:.2} s); written to {}",
        n_zones,
        n_windows,
        map.boundaries.len(),
        map.rows.len(),
        started.elapsed().as_secs_f64(),
        map_secs,
        started.elapsed().as_secs_f64() - map_secs,
        dir.display()
    );
    Ok(())
}
