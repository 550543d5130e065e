//! `kirchhoff pure`: linear stability of a pure mode.

use crate::usage;
use crate::util::{BodyArgs, positive};
use anyhow::Result;
use kirchhoff_floquet::pure::analyse;

/// Arguments of `kirchhoff pure`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Axis of translation and rotation: a, b or c.
    #[arg(long)]
    pub axis: String,
    /// L/P along the axis (finite; any sign).
    #[arg(long, allow_negative_numbers = true)]
    pub ratio: f64,
    /// Linear momentum P (> 0); eigenvalues scale with it.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub p: f64,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// The ellipsoid (defaults: the paper's body).
    #[command(flatten)]
    pub body: BodyArgs,
}

/// Runs `kirchhoff pure`.
pub fn run(args: Args) -> Result<()> {
    let body = args.body.body()?;
    let axis = match args.axis.as_str() {
        "a" => 0,
        "b" => 1,
        "c" => 2,
        other => return Err(usage(format!("--axis: must be a, b or c, got '{other}'"))),
    };
    if !args.ratio.is_finite() {
        return Err(usage(format!(
            "--ratio: must be a finite number, got {}",
            args.ratio
        )));
    }
    let p = positive("--p", args.p)?;
    let r = analyse(&body, axis, args.ratio, p).map_err(|e| usage(e.to_string()))?;
    let crit = if axis == 0 {
        kirchhoff_dynamics::pure::paper_critical_ratio_sq(&body).map(f64::sqrt)
    } else {
        None
    };
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "axis": args.axis, "ratio": args.ratio, "p": p,
                "eigenvalues": r.eigenvalues, "numeric_eigenvalues": r.numeric_eigenvalues,
                "max_re_lambda": r.max_re_lambda, "stable": r.stable,
                "closed_vs_numeric": r.closed_vs_numeric, "critical_ratio": crit,
            })
        );
    } else {
        println!(
            "pure {}-axis mode at L/P = {} (P = {p}): {}",
            args.axis,
            args.ratio,
            if r.stable {
                "stable (marginally)"
            } else {
                "unstable"
            }
        );
        for l in &r.eigenvalues {
            println!("  lambda {:+.12e} {:+.12e}i", l[0], l[1]);
        }
        println!("  max Re lambda = {:.12e}", r.max_re_lambda);
        if let Some(c) = crit {
            println!("  critical L/P (paper §3.1) = {c:.12}");
        }
    }
    Ok(())
}
