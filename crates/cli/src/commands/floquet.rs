//! `kirchhoff floquet`: Floquet stability of one planar mode.

use crate::args::{BodyArgs, positive};
use crate::shared::ic::check_rtol;
use crate::usage;
use anyhow::Result;
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_floquet::{FloquetOptions, evaluate};
use kirchhoff_sweep::provenance::JsonFloats;

/// Arguments of `kirchhoff floquet`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The mode: T_a, T_b, T_c, F_bc, F_cb, F_ac (for the paper's body).
    #[arg(long)]
    pub mode: String,
    /// r = P·P/E (> 0).
    #[arg(long, allow_hyphen_values = true)]
    pub ratio: f64,
    /// Energy E (> 0); the trace and μ do not depend on it, λ scales with √E.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub energy: f64,
    /// Integration tolerance, 1e-14 ≤ rtol ≤ 1e-3.
    #[arg(long, default_value_t = 1e-10, allow_hyphen_values = true)]
    pub rtol: f64,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// The ellipsoid (defaults: the paper's body).
    #[command(flatten)]
    pub body: BodyArgs,
}

/// Runs `kirchhoff floquet`.
pub fn run(args: Args) -> Result<()> {
    let body = args.body.body()?;
    let mode = Mode::parse(&args.mode, &body).map_err(|e| usage(format!("--mode: {e}")))?;
    let ratio = positive("--ratio", args.ratio)?;
    let energy = positive("--energy", args.energy)?;
    let rtol = check_rtol("--rtol", args.rtol)?;
    let ms = body.solid_mass();
    let (lo, hi) = mode.existence(&body);
    let name = mode.name(&body);
    if !(ratio > lo && ratio < hi) {
        if args.json {
            println!(
                "{}",
                serde_json::json!({
                    "mode": name, "r": ratio, "ratio": ratio, "energy": energy, "exists": false,
                    "family": mode.family.as_str(), "exists_for": [lo, hi],
                })
            );
        } else {
            println!("{name} does not exist at r = {ratio}: it exists for {lo} < r < {hi}");
        }
        return Ok(());
    }
    let res = evaluate(&body, mode, ratio, energy, &FloquetOptions::with_rtol(rtol))?;
    let o = &res.orbit;
    if args.json {
        // every float finite, or null with its reason under "non_finite"
        let mut n = JsonFloats::default();
        let overflow = "beyond the f64 range (mu = ln|multiplier| holds its size)";
        let mults: Vec<[serde_json::Value; 2]> = res
            .multipliers
            .iter()
            .map(|z| [0, 1].map(|c| n.num("multipliers", z[c], overflow)))
            .collect();
        let scaled = "not computed while C is kept scaled (entries beyond 1e100: the \
                      cubic's coefficients overflow)";
        let cubic: Vec<[serde_json::Value; 2]> = res
            .cubic_roots()
            .iter()
            .map(|z| [0, 1].map(|c| n.num("cubic_roots", z[c], scaled)))
            .collect();
        let mut f = |key: &str, v: f64| n.num(key, v, "not a finite number");
        let mut o_json = serde_json::json!({
            "mode": name, "r": ratio, "r_over_ms": ms.map(|m| ratio / m),
            "ratio": ratio, "ratio_over_ms": ms.map(|m| ratio / m),
            "energy": energy, "exists": true, "exists_for": [lo, hi],
            "family": mode.family.as_str(), "k": f("k", o.k()), "m": f("m", o.m),
            "period": f("period", o.period), "multipliers": mults, "cubic_roots": cubic,
            "mu": f("mu", res.mu), "lambda": f("lambda", res.lambda),
            "stability": res.stability.as_str(),
            "det_residual": f("det_residual", res.det_residual),
            "first_integral_drift": f("first_integral_drift", res.first_integral_drift),
            "closure_error": f("closure_error", res.closure_error),
            "segments": res.segments, "symmetry_fold": res.symmetry_fold,
            "steps": res.stats.accepted,
            "rejected_steps": res.stats.rejected, "rhs_evals": res.stats.rhs_evals,
            "rtol": rtol,
        });
        o_json["trace"] = n.num("trace", res.trace, overflow);
        o_json["trace_tolerance"] = n.num("trace_tolerance", res.trace_tolerance, overflow);
        n.finish(&mut o_json);
        println!("{o_json}");
    } else {
        println!(
            "{name} at r = P·P/E = {ratio:?} (E = {energy:?}): {}",
            res.stability.as_str()
        );
        println!(
            "  family {}, k = {:.10}, period = {:.10}",
            mode.family.as_str(),
            o.k(),
            o.period
        );
        println!(
            "  Tr C = {:.12e}, mu = {:.12e}, lambda = {:.12e}",
            res.trace, res.mu, res.lambda
        );
        for z in &res.multipliers {
            println!("  multiplier {:+.12e} {:+.12e}i", z[0], z[1]);
        }
        println!(
            "  |det C - 1| = {:.2e}, first-integral drift = {:.2e}, closure error = {:.2e}, trace tolerance = {:.2e}",
            res.det_residual, res.first_integral_drift, res.closure_error, res.trace_tolerance
        );
        println!(
            "  {} steps in {} segment(s) over 1/{} of the period",
            res.stats.accepted, res.segments, res.symmetry_fold
        );
    }
    Ok(())
}
