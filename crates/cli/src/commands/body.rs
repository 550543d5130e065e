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
        let v = |x: [f64; 3], n: usize| x.map(|x| sig(x, n)).join(", ");
        println!("M   = ({})", v(m, 11));
        println!("I   = ({})", v(i, 11));
        println!("M_s = {}", sig(ms, 11));
        println!(
            "alpha, beta, gamma = ({}), sum = {}",
            v(abg, 12),
            sig(abg.iter().sum::<f64>(), 16)
        );
    }
    Ok(())
}

/// `x` to `n` significant digits: plain for `1e-4 ≤ |x| < 1e7`, else in exponent form
/// (a thin disk's `M_s = 4.19e-20` is not `0.0000000000`).
fn sig(x: f64, n: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let e = x.abs().log10().floor() as i32;
    if (-4..7).contains(&e) {
        let decimals = (n as i32 - 1 - e).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.*e}", n - 1)
    }
}
