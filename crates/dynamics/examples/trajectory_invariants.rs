//! Integrates a trajectory of the paper's body and prints how far the three invariants
//! `E`, `P·P` and `L·P` drift from their initial values.
//!
//! ```text
//! cargo run --release -p kirchhoff-dynamics --example trajectory_invariants
//! ```
//!
//! The initial state is the dark grey orbit of the paper's figure zone7fol,
//! `P = (0, −21.1279, 0)`, `L = (2.9133, 0, 0.02)` (see the `initial_condition` example).

use kirchhoff_dynamics::ode::{Dop853, OdeOptions, integrate_sampled};
use kirchhoff_dynamics::{Body, State};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let body = Body::paper();
    let x0: State = [0.0, -21.1279, 0.0, 2.9133, 0.0, 0.02];
    let tol = 1e-12;
    let solver = Dop853::new(OdeOptions {
        rtol: tol,
        atol: tol,
        ..OdeOptions::default()
    })?;
    // The Kirchhoff equations as an ODE system y' = f(t, y).
    let rhs = |_t: f64, x: &State, dx: &mut State| *dx = body.rhs(x);
    let times: Vec<f64> = (0..=10).map(|n| 50.0 * n as f64).collect();
    let (states, stats) = integrate_sampled(&solver, &rhs, 0.0, x0, &times)?;

    let inv0 = body.invariants(&x0);
    // L·P vanishes here: measure its drift against |P|·|L|.
    let norm = |v: &[f64]| v.iter().map(|c| c * c).sum::<f64>().sqrt();
    let lp_scale = norm(&x0[..3]) * norm(&x0[3..]);
    println!(
        "E = {:.6}, P·P = {:.6}, L·P = {:.3e} at t = 0 (rtol = atol = {tol:e})",
        inv0.energy, inv0.p_dot_p, inv0.l_dot_p
    );
    println!(
        "{:>6}  {:>10}  {:>10}  {:>10}",
        "t", "ΔE/E", "Δ(P·P)/P·P", "Δ(L·P)/|P||L|"
    );
    let mut worst = [0.0f64; 3];
    for (t, x) in times.iter().zip(&states) {
        let d = inv0.drift(&body.invariants(x), lp_scale);
        for (w, v) in worst.iter_mut().zip(d) {
            *w = w.max(v);
        }
        println!("{t:>6}  {:>10.2e}  {:>10.2e}  {:>10.2e}", d[0], d[1], d[2]);
    }
    println!(
        "largest drifts {:.2e}, {:.2e}, {:.2e}; {} accepted and {} rejected steps, {} RHS \
         evaluations",
        worst[0], worst[1], worst[2], stats.accepted, stats.rejected, stats.rhs_evals
    );
    Ok(())
}
