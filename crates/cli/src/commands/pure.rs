//! `kirchhoff pure`: linear stability of a pure mode.

use crate::args::{BodyArgs, positive};
use crate::usage;
use anyhow::Result;
use kirchhoff_floquet::pure::analyse;
use kirchhoff_sweep::error::Num;

/// Arguments of `kirchhoff pure`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Axis of translation and rotation: a, b or c (or `all` with --range).
    #[arg(long)]
    pub axis: String,
    /// L/P along the axis (finite; any sign).
    #[arg(long, allow_hyphen_values = true, required_unless_present = "range")]
    pub ratio: Option<f64>,
    /// A sweep instead of one ratio: START,STOP,N equally spaced values of L/P
    /// (with --out, and optionally --plot).
    #[arg(
        long,
        conflicts_with = "ratio",
        requires = "out",
        allow_hyphen_values = true
    )]
    pub range: Option<String>,
    /// Output Parquet table of the sweep (with --range).
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
    /// Figure of max Re λ against L/P, like the paper's Fig. PmodeB (.svg, .png or .pdf).
    #[arg(long)]
    pub plot: Option<std::path::PathBuf>,
    /// Linear momentum P (> 0); eigenvalues scale with it.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub p: f64,
    /// Print one JSON object (of one ratio; a --range writes a table).
    #[arg(long, conflicts_with = "range")]
    pub json: bool,
    /// The ellipsoid (defaults: the paper's body).
    #[command(flatten)]
    pub body: BodyArgs,
}

/// Runs `kirchhoff pure`.
pub fn run(args: Args) -> Result<()> {
    // the table and the figure are those of a --range sweep: without one they would be
    // accepted and never written
    if args.range.is_none() {
        for (flag, given) in [
            ("--out", args.out.is_some()),
            ("--plot", args.plot.is_some()),
        ] {
            if given {
                return Err(usage(format!(
                    "{flag}: writes the table or figure of a --range sweep: give --range \
                     START,STOP,N (one --ratio prints its result)"
                )));
            }
        }
    }
    let body = args.body.body()?;
    if let Some(range) = &args.range {
        return run_range(&args, &body, range);
    }
    let axis = match args.axis.as_str() {
        "a" => 0,
        "b" => 1,
        "c" => 2,
        other => return Err(usage(format!("--axis: must be a, b or c, got '{other}'"))),
    };
    let ratio = args.ratio.unwrap_or(f64::NAN);
    if !ratio.is_finite() {
        return Err(usage(format!(
            "--ratio: must be a finite number, got {}",
            Num(ratio)
        )));
    }
    let p = positive("--p", args.p)?;
    let r = analyse(&body, axis, ratio, p).map_err(|e| usage(format!("--ratio, --p: {e}")))?;
    let crit = if axis == 0 {
        kirchhoff_dynamics::pure::paper_critical_ratio_sq(&body).map(f64::sqrt)
    } else {
        None
    };
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "axis": args.axis, "l_over_p": ratio, "p": p,
                "eigenvalues": r.eigenvalues, "numeric_eigenvalues": r.numeric_eigenvalues,
                "max_re_lambda": r.max_re_lambda, "stable": r.stable,
                "closed_vs_numeric": r.closed_vs_numeric, "critical_l_over_p": crit,
            })
        );
    } else {
        println!(
            "pure {}-axis mode at L/P = {} (P = {p}): {}",
            args.axis,
            ratio,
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

/// `--range START,STOP,N`: the eigenvalues over a grid of `L/P`, as a table and a figure.
fn run_range(args: &Args, body: &kirchhoff_dynamics::Body, range: &str) -> Result<()> {
    let axes: Vec<usize> = match args.axis.as_str() {
        "a" => vec![0],
        "b" => vec![1],
        "c" => vec![2],
        "all" => vec![0, 1, 2],
        other => {
            return Err(usage(format!(
                "--axis: must be a, b, c or all, got '{other}'"
            )));
        }
    };
    let parts: Vec<&str> = range.split(',').map(str::trim).collect();
    let bad = || {
        usage(format!(
            "--range: expected START,STOP,N with START < STOP and N >= 2, got '{range}'"
        ))
    };
    if parts.len() != 3 {
        return Err(bad());
    }
    let (a, b) = (
        parts[0].parse::<f64>().map_err(|_| bad())?,
        parts[1].parse::<f64>().map_err(|_| bad())?,
    );
    let n = parts[2].parse::<usize>().map_err(|_| bad())?;
    if !(a.is_finite() && b.is_finite() && a < b && (2..=10_000_000).contains(&n)) {
        return Err(bad());
    }
    kirchhoff_sweep::limits::check_rows(
        (axes.len() * n) as u64,
        kirchhoff_sweep::limits::PURE_ROW_BYTES,
        "rows",
    )
    .map_err(|e| usage(format!("--range: {e}")))?;
    let p = positive("--p", args.p)?;
    let out = args
        .out
        .clone()
        .ok_or_else(|| usage("--out: missing (--range writes a table: give --out FILE.parquet)"))?;
    let outputs = crate::args::check_outputs("pure", &out, args.plot.as_deref())?;
    let mut rows = vec![];
    for &axis in &axes {
        for k in 0..n {
            let ratio = a + (b - a) * k as f64 / (n - 1) as f64;
            rows.push(
                analyse(body, axis, ratio, p).map_err(|e| usage(format!("--range, --p: {e}")))?,
            );
        }
    }
    let set = crate::args::open_outputs(outputs.plan)?;
    let t = kirchhoff_sweep::schema::pure_table(&rows);
    let mut meta = kirchhoff_sweep::provenance::base_metadata();
    meta.push(set.metadata());
    meta.push((
        "body".into(),
        kirchhoff_sweep::provenance::body_json(body).to_string(),
    ));
    meta.push(("p".into(), p.to_string()));
    set.write_table(outputs.table, &t, &meta)?;
    if let Some(h) = outputs.plot {
        let fig = kirchhoff_figures::pure_plot::PureFigure {
            rows: &rows,
            axes: &axes,
        };
        crate::plot::render(&set, h, (1200, 380 * axes.len() as u32), &fig)?;
    }
    crate::args::commit_outputs(set)?;
    let worst = rows
        .iter()
        .map(|r| r.closed_vs_numeric)
        .fold(0.0f64, f64::max);
    println!(
        "wrote {} rows to {}; largest |closed form − faer| = {worst:.2e}",
        rows.len(),
        out.display()
    );
    Ok(())
}
