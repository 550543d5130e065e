//! `kirchhoff poincare`: crossings of a plane `coordinate = value` in `(P, L)` space by a
//! trajectory of the full system (event location on the dense output), to a Parquet
//! table and a scatter plot of two chosen coordinates.

use crate::args::{BodyArgs, positive};
use crate::commands::integrate::check_rtol;
use crate::commands::trajectory::{IcArgs, describe, ic_metadata};
use crate::plot::render;
use crate::plot_trajectory::SectionFigure;
use crate::usage;
use anyhow::Result;
use kirchhoff_dynamics::ode::{Direction, OdeOptions};
use kirchhoff_dynamics::trajectory::{Plane, poincare_section};
use kirchhoff_sweep::error::Num;
use kirchhoff_sweep::provenance::base_metadata;
use kirchhoff_sweep::provenance::body_json;
use kirchhoff_sweep::schema::{STATE_COLUMNS as COLUMNS, section_table};
use std::path::PathBuf;

/// The index of a coordinate name (`p_a` … `l_c`, case-insensitive, `P_a` too).
pub fn coordinate(arg: &str, name: &str) -> Result<usize> {
    let n = name.trim().to_ascii_lowercase();
    COLUMNS.iter().position(|c| *c == n).ok_or_else(|| {
        usage(format!(
            "{arg}: unknown coordinate '{name}' (one of {})",
            COLUMNS.join(", ")
        ))
    })
}

/// Parses `coordinate=value`, e.g. `l_a=0`.
pub fn parse_plane(s: &str) -> Result<(usize, f64)> {
    let (c, v) = s.split_once('=').ok_or_else(|| {
        usage(format!(
            "--plane: expected COORDINATE=VALUE like l_a=0, got '{s}'"
        ))
    })?;
    let k = coordinate("--plane", c)?;
    let v: f64 = v
        .trim()
        .parse()
        .map_err(|_| usage(format!("--plane: '{}' is not a number", v.trim())))?;
    if !v.is_finite() {
        return Err(usage(format!("--plane: {} is not finite", Num(v))));
    }
    Ok((k, v))
}

/// Parses `rising|falling|both`.
pub fn parse_direction(s: &str) -> Result<Direction> {
    match s {
        "rising" => Ok(Direction::Rising),
        "falling" => Ok(Direction::Falling),
        "both" => Ok(Direction::Both),
        _ => Err(usage(format!(
            "--direction: expected rising, falling or both, got '{s}'"
        ))),
    }
}

/// The default plot axes for a plane through coordinate `k`: the other two components
/// of the same vector.
pub fn default_axes(k: usize) -> (usize, usize) {
    let base = if k < 3 { 0 } else { 3 };
    let others: Vec<usize> = (base..base + 3).filter(|&j| j != k).collect();
    (others[0], others[1])
}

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
    /// Scatter plot (.svg or .png).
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
            "--axes: chooses the coordinates of the --plot figure: give --plot FILE.svg or .png",
        ));
    }
    let body = args.body.body()?;
    let (x0, preset) = args.ic.resolve()?;
    crate::commands::integrate::check_state(&body, &x0)?;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse() {
        assert_eq!(parse_plane("l_a=0").unwrap(), (3, 0.0));
        assert_eq!(parse_plane(" P_c = -1.5").unwrap(), (2, -1.5));
        assert!(parse_plane("l_d=0").is_err());
        assert!(parse_plane("l_a").is_err());
        assert!(parse_plane("l_a=nan").is_err());
        assert!(parse_direction("up").is_err());
        assert_eq!(default_axes(3), (4, 5));
        assert_eq!(default_axes(1), (0, 2));
    }
}
