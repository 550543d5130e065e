//! `kirchhoff trajectory`: one trajectory of the full system from `--p`/`--l` or from a
//! figure caption of the paper (`--figure NAME[:LABEL]`), to a Parquet time series
//! (momenta, invariants and, with `--body-frame`, the orientation quaternion and the
//! centre of mass in the lab frame) and optionally a figure like the paper's.
//!
//! The caption presets are [`kirchhoff_sweep::paper`]'s: every initial condition printed
//! in the paper's captions, with its figure label, colour label, zone and the printed
//! invariants. It is the one source of truth for `--figure`.

use crate::args::{BodyArgs, positive};
use crate::plot::render;
use crate::shared::ic::{IcArgs, check_rtol, check_samples, check_state, describe};
use crate::usage;
use anyhow::Result;
use kirchhoff_dynamics::ode::OdeOptions;
use kirchhoff_dynamics::trajectory::{IDENTITY, sample_body_frame};
use kirchhoff_figures::plot_trajectory::TrajectoryFigure;
use kirchhoff_sweep::paper::presets;
use kirchhoff_sweep::provenance::base_metadata;
use kirchhoff_sweep::schema::{push_body_frame_columns, trajectory_table};
use kirchhoff_sweep::trajectory::{Sampled, max_drift, sample_trajectory, trajectory_metadata};
use std::path::PathBuf;

/// Prints the caption presets.
pub fn list_figures() {
    println!("figure:label  zone  P  L  (printed E, P·P, L·P)");
    for p in presets() {
        println!(
            "{}  {}  P = {:?}  L = {:?}  (E = {}, P·P = {}, L·P = {})",
            p.id(),
            p.zone.map_or("-".to_string(), |z| z.to_string()),
            p.p,
            p.l,
            p.energy,
            p.p_dot_p,
            p.l_dot_p
        );
    }
}

/// Arguments of `kirchhoff trajectory`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The initial condition.
    #[command(flatten)]
    pub ic: IcArgs,
    /// Print the caption presets usable with --figure and exit (alone: it computes
    /// nothing).
    #[arg(
        long = "list-figures",
        conflicts_with_all = ["p", "l", "figure", "t_end", "rtol", "samples", "body_frame", "out", "plot", "a", "b", "c", "rho_s", "rho_f"]
    )]
    pub list_figures: bool,
    /// End time (> 0).
    #[arg(long = "t-end", allow_hyphen_values = true)]
    pub t_end: Option<f64>,
    /// Relative (and absolute) tolerance, 1e-14 ≤ rtol ≤ 1e-3.
    #[arg(long, default_value_t = 1e-12, allow_hyphen_values = true)]
    pub rtol: f64,
    /// Number of equally spaced output samples including t = 0 and t_end (≥ 2).
    #[arg(long, default_value_t = 10001, allow_hyphen_values = true, value_parser = crate::args::count::<usize>)]
    pub samples: usize,
    /// Also integrate the body's orientation (quaternion q_w..q_z) and its centre of
    /// mass x, y, z in the lab frame (body starts at the origin, axes along the lab's).
    #[arg(long = "body-frame")]
    pub body_frame: bool,
    /// Output Parquet file.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Figure (.svg, .png or .pdf): L and P space, time series, motion in space.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// The ellipsoid (defaults: the paper's body).
    #[command(flatten)]
    pub body: BodyArgs,
}

/// Runs `kirchhoff trajectory`.
pub fn run(args: Args) -> Result<()> {
    if args.list_figures {
        list_figures();
        return Ok(());
    }
    let body = args.body.body()?;
    let (x0, preset) = args.ic.resolve()?;
    check_state(&body, &x0)?;
    let t_end = positive(
        "--t-end",
        args.t_end
            .ok_or_else(|| usage("--t-end: missing (the end time, > 0)"))?,
    )?;
    let rtol = check_rtol("--rtol", args.rtol)?;
    let samples = check_samples(
        args.samples,
        if args.body_frame {
            kirchhoff_sweep::limits::BODY_FRAME_SAMPLE_BYTES
        } else {
            kirchhoff_sweep::limits::SAMPLE_BYTES
        },
    )?;
    let out = args
        .out
        .as_ref()
        .ok_or_else(|| usage("--out: missing (the output Parquet file)"))?;
    let outputs = crate::args::check_outputs("trajectory", out, args.plot.as_deref())?;
    let set = crate::args::open_outputs(outputs.plan)?;
    let opts = OdeOptions {
        rtol,
        atol: rtol,
        ..OdeOptions::default()
    };
    let (sampled, frame) = if args.body_frame {
        let times: Vec<f64> = (0..samples)
            .map(|n| t_end * n as f64 / (samples - 1) as f64)
            .collect();
        let f = sample_body_frame(&body, x0, IDENTITY, [0.0; 3], &times, opts)?;
        let s = Sampled {
            t: f.t.clone(),
            x: f.x.clone(),
            steps: f.stats.accepted,
        };
        (s, Some(f))
    } else {
        (sample_trajectory(&body, x0, t_end, rtol, samples)?, None)
    };
    let mut table = trajectory_table(&body, &sampled);
    if let Some(f) = &frame {
        push_body_frame_columns(&mut table, f);
    }
    let drift = max_drift(&body, &sampled.x);
    let mut meta = base_metadata();
    meta.push(set.metadata());
    meta.extend(trajectory_metadata(
        &body,
        &x0,
        preset,
        rtol,
        t_end,
        &sampled,
        frame.as_ref(),
    ));
    println!("{}", describe(&body, &x0, preset));
    set.write_table(outputs.table, &table, &meta)?;
    if let Some(h) = outputs.plot {
        let title = match preset {
            Some(p) => format!("Figure {} ({}), t ∈ [0, {t_end}]", p.figure, p.label),
            None => format!("P = {:?}, L = {:?}, t ∈ [0, {t_end}]", &x0[..3], &x0[3..]),
        };
        let fig = TrajectoryFigure {
            title,
            t: &sampled.t,
            x: &sampled.x,
            body_frame: frame.as_ref().map(|f| (f.q.as_slice(), f.r.as_slice())),
        };
        render(&set, h, fig.size(), &fig)?;
    }
    crate::args::commit_outputs(set)?;
    println!(
        "wrote {} samples to {} ({} steps)",
        sampled.t.len(),
        out.display(),
        sampled.steps
    );
    println!(
        "max relative drift: energy {:.3e}, p_dot_p {:.3e}, l_dot_p {:.3e}",
        drift[0], drift[1], drift[2]
    );
    if let Some(f) = &frame {
        println!(
            "max quaternion defect | |q| - 1 |: {:.3e} (steps), {:.3e} (dense output, normalised on output)",
            f.max_quat_defect, f.max_sample_defect
        );
    }
    if let Some(path) = &args.plot {
        println!("wrote {}", path.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use kirchhoff_dynamics::Body;
    use kirchhoff_sweep::paper::find_preset;

    #[test]
    fn presets_parse_and_resolve() {
        let all = presets();
        assert_eq!(all.len(), 47);
        let p = find_preset("tcflipreg").unwrap();
        assert_eq!(p.p, [2.0, 0.0, 0.0001]);
        let p = find_preset("zone7fol:dark-grey").unwrap();
        assert_eq!(p.l, [2.9133, 0.0, 0.02]);
        let p = find_preset("zone7fol:upper").unwrap();
        assert_eq!(p.p[0], -11.4025);
        let p = find_preset("zone2fol:(a) black").unwrap();
        assert_eq!(p.l, [0.0, -0.01, 3.38]);
        for bad in ["nosuch", "zone7fol", "zone7fol:grey", "zone7fol:nosuch"] {
            assert!(find_preset(bad).is_err(), "{bad}");
        }
        // ids are unique
        let mut ids: Vec<String> = all.iter().map(|p| p.id()).collect();
        ids.sort();
        let n = ids.len();
        ids.dedup();
        assert_eq!(ids.len(), n);
    }

    #[test]
    fn invariant_every_preset_with_body_frame() {
        // Acceptance: the invariants of every caption preset stay within 1e-9
        // (relative; L·P relative to |P||L|) over t = 1000 at rtol 1e-12, and the
        // integrated quaternion stays unit to 1e-12.
        let body = Body::paper();
        let opts = OdeOptions {
            rtol: 1e-12,
            atol: 1e-12,
            ..OdeOptions::default()
        };
        let times: Vec<f64> = (0..=1000).map(|n| n as f64).collect();
        let mut worst = (0.0f64, 0.0f64, String::new());
        for p in presets() {
            let f = sample_body_frame(&body, p.state(), IDENTITY, [0.0; 3], &times, opts).unwrap();
            let d = max_drift(&body, &f.x);
            let m = d.iter().fold(0.0f64, |a, v| a.max(*v));
            assert!(m <= 1e-9, "{}: drift {d:?}", p.id());
            assert!(
                f.max_quat_defect <= 1e-12,
                "{}: {}",
                p.id(),
                f.max_quat_defect
            );
            if m > worst.0 {
                worst = (m, f.max_quat_defect, p.id());
            }
        }
        println!(
            "worst drift {:e} ({}), its quaternion defect {:e}",
            worst.0, worst.2, worst.1
        );
    }
}
