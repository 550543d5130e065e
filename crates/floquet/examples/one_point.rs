//! One Floquet point of the paper's body: the monodromy of a planar mode, its trace, the
//! multipliers, the classification and the residuals that say how far to trust them.
//!
//! Run with `cargo run --release -p kirchhoff-floquet --example one_point [-- MODE RATIO]`
//! (default `T_c 3.9231`, the point of the paper's §3.3 whose 30-digit reference
//! `Tr C = 4.23436945327177` is in tests/data/floquet_reference.json).

use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_floquet::{FloquetOptions, evaluate};

fn main() {
    if let Err(e) = run() {
        eprintln!("one_point: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "T_c".into());
    let ratio: f64 = match args.next() {
        Some(s) => s.parse()?,
        None => 3.9231,
    };

    // The paper's ellipsoid (M, I from its §2), a mode by its name, r = P·P/E at E = 1.
    let body = Body::paper();
    let mode = Mode::parse(&name, &body)?;
    let (lo, hi) = mode.existence(&body);
    let opts = FloquetOptions::default(); // rtol 1e-10, a quarter period by symmetry
    let res = evaluate(&body, mode, ratio, 1.0, &opts)?;

    println!("{name} at r = {ratio} (exists for {lo} < r < {hi}), E = 1");
    println!("  period τ       {:.12}", res.orbit.period);
    println!(
        "  Tr C           {:.12} ± {:.1e}",
        res.trace, res.trace_tolerance
    );
    let [one, l, inv] = res.multipliers;
    let z = |m: [f64; 2]| format!("{:.12} {:+.12}i", m[0], m[1]);
    println!("  multipliers    {}, {}, {}", z(one), z(l), z(inv));
    println!(
        "  stability      {} (stable iff −1 ≤ Tr C ≤ 3)",
        res.stability.as_str()
    );
    println!(
        "  growth         μ = {:.12} per period, λ = μ/τ = {:.12}",
        res.mu, res.lambda
    );
    println!("  residuals      |det Φ − 1| = {:.1e}", res.det_residual);
    println!(
        "                 δ(L·P) drift = {:.1e}",
        res.first_integral_drift
    );
    println!(
        "                 base orbit closure = {:.1e}",
        res.closure_error
    );
    println!(
        "  work           τ/{} integrated in {} segment(s): {} steps ({} rejected), {} RHS evaluations",
        res.symmetry_fold,
        res.segments,
        res.stats.accepted,
        res.stats.rejected,
        res.stats.rhs_evals
    );
    Ok(())
}
