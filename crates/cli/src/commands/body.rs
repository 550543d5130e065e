//! `kirchhoff body`: the tensors of an ellipsoid in a fluid.

use crate::args::BodyArgs;
use anyhow::Result;

/// Arguments of `kirchhoff body`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The ellipsoid (defaults: the paper's body).
    #[command(flatten)]
    pub body: BodyArgs,
    /// Print one JSON object with keys M, I, M_s, alpha_beta_gamma.
    #[arg(long)]
    pub json: bool,
}

/// Runs `kirchhoff body`.
pub fn run(args: Args) -> Result<()> {
    let body = args.body.body()?;
    let (m, i) = (body.m_diag(), body.i_diag());
    let abg = body.lamb_abg().unwrap_or([f64::NAN; 3]);
    let ms = body.solid_mass().unwrap_or(f64::NAN);
    if args.json {
        let mut o = serde_json::json!({
            "M": m,
            "I": i,
            "M_s": ms,
            "alpha_beta_gamma": abg,
        });
        if body.s().iter().flatten().any(|v| *v != 0.0) {
            o["S"] = serde_json::json!(body.s());
        }
        println!("{o}");
    } else {
        let b = &args.body;
        println!(
            "ellipsoid a, b, c = {}, {}, {}; rho_s = {}, rho_f = {}",
            b.a, b.b, b.c, b.rho_s, b.rho_f
        );
        println!("M   = ({:.10}, {:.10}, {:.10})", m[0], m[1], m[2]);
        println!("I   = ({:.10}, {:.10}, {:.10})", i[0], i[1], i[2]);
        println!("M_s = {ms:.10}");
        println!(
            "alpha, beta, gamma = ({:.12}, {:.12}, {:.12}), sum = {:.15}",
            abg[0],
            abg[1],
            abg[2],
            abg.iter().sum::<f64>()
        );
    }
    Ok(())
}
