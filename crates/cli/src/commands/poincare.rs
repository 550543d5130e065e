//! `kirchhoff poincare`: crossings of a plane `coordinate = value` in `(P, L)` space by a
//! trajectory of the full system (event location on the dense output), to a Parquet
//! table and a scatter plot of two chosen coordinates.

use crate::args::{BodyArgs, positive};
use crate::plot::render;
use crate::shared::ic::{IcArgs, check_rtol, check_state, describe, ic_metadata};
use crate::shared::section::{coordinate, default_axes, parse_direction, parse_plane};
use crate::usage;
use anyhow::Result;
use kirchhoff_dynamics::ode::OdeOptions;
use kirchhoff_dynamics::trajectory::{Plane, poincare_section};
use kirchhoff_figures::plot_trajectory::SectionFigure;
use kirchhoff_sweep::provenance::base_metadata;
use kirchhoff_sweep::provenance::body_json;
use kirchhoff_sweep::schema::{STATE_COLUMNS as COLUMNS, section_table};
use std::path::PathBuf;

/// Arguments of `kirchhoff poincare`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The initial condition.
    #[command(flatten)]
    pub ic: IcArgs,
    /// End time (> 0).
    #[arg(long = "t-end", allow_hyphen_values = true)]
    pub t_end: f64,
    /// The section plane COORDINATE=VALUE, e.g. l_a=0 (coordinates p_a … l_c).
    #[arg(long)]
    pub plane: String,
    /// Which crossings: rising (the coordinate increases), falling, or both.
    #[arg(long, default_value = "rising")]
    pub direction: String,
    /// Relative (and absolute) tolerance, 1e-14 ≤ rtol ≤ 1e-3.
    #[arg(long, default_value_t = 1e-12, allow_hyphen_values = true)]
    pub rtol: f64,
    /// Output Parquet file of the crossings.
    #[arg(long)]
    pub out: PathBuf,
    /// Scatter plot (.svg, .png or .pdf: vector, fonts embedded).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// The two plotted coordinates X,Y of --plot (default: the other two components of
    /// the plane's vector).
    #[arg(long)]
    pub axes: Option<String>,
    /// The ellipsoid (defaults: the paper's body).
    #[command(flatten)]
    pub body: BodyArgs,
}

/// Runs `kirchhoff poincare`.
pub fn run(args: Args) -> Result<()> {
    if args.axes.is_some() && args.plot.is_none() {
        return Err(usage(
            "--axes: chooses the coordinates of the --plot figure: give --plot FILE.svg, .png or .pdf",
        ));
    }
    let body = args.body.body()?;
    let (x0, preset) = args.ic.resolve()?;
    check_state(&body, &x0)?;
    let t_end = positive("--t-end", args.t_end)?;
    let (k, value) = parse_plane(&args.plane)?;
    let direction = parse_direction(&args.direction)?;
    let rtol = check_rtol("--rtol", args.rtol)?;
    let (ax, ay) = match &args.axes {
        Some(s) => {
            let parts: Vec<&str> = s.split(',').collect();
            if parts.len() != 2 {
                return Err(usage(format!(
                    "--axes: expected two coordinates like l_b,l_c, got '{s}'"
                )));
            }
            (
                coordinate("--axes", parts[0])?,
                coordinate("--axes", parts[1])?,
            )
        }
        None => default_axes(k),
    };
    let outputs = crate::args::check_outputs("poincare", &args.out, args.plot.as_deref())?;
    let opts = OdeOptions {
        rtol,
        atol: rtol,
        ..OdeOptions::default()
    };
    let plane = Plane::coordinate(k, value).map_err(|e| usage(format!("--plane: {e}")))?;
    let set = crate::args::open_outputs(outputs.plan)?;
    let (cr, stats) = poincare_section(&body, x0, t_end, &plane, direction, opts)?;
    let t = section_table(&body, &cr);
    let mut meta = base_metadata();
    meta.push(set.metadata());
    meta.extend(ic_metadata(&x0, preset));
    meta.push(("body".into(), body_json(&body).to_string()));
    meta.push(("plane".into(), format!("{} = {value}", COLUMNS[k])));
    meta.push(("direction".into(), args.direction.clone()));
    meta.push(("rtol".into(), format!("{rtol:e}")));
    meta.push(("atol".into(), format!("{rtol:e}")));
    meta.push(("t_end".into(), t_end.to_string()));
    meta.push(("steps".into(), stats.accepted.to_string()));
    println!("{}", describe(&body, &x0, preset));
    set.write_table(outputs.table, &t, &meta)?;
    if let Some(h) = outputs.plot {
        let pick = |rising: bool| {
            cr.iter()
                .filter(|c| c.rising == rising)
                .map(|c| (c.y[ax], c.y[ay]))
                .collect::<Vec<_>>()
        };
        let fig = SectionFigure {
            title: format!(
                "Poincaré section {} = {value} ({}), t ≤ {t_end}: {} crossings",
                COLUMNS[k],
                args.direction,
                cr.len()
            ),
            x_name: COLUMNS[ax].into(),
            y_name: COLUMNS[ay].into(),
            rising: pick(true),
            falling: pick(false),
        };
        render(&set, h, (900, 800), &fig)?;
    }
    crate::args::commit_outputs(set)?;
    println!(
        "wrote {} crossings of {} = {value} to {} ({} steps)",
        cr.len(),
        COLUMNS[k],
        args.out.display(),
        stats.accepted
    );
    if let Some(path) = &args.plot {
        println!("wrote {}", path.display());
    }
    Ok(())
}
