//! Finds an initial condition on the constraint manifold of given `P·P`, `E` and `L·P`
//! with the crate's exact solver [`solve_ic`], and checks it.
//!
//! ```text
//! cargo run --release -p kirchhoff-dynamics --example initial_condition
//! ```
//!
//! The problem is the caption of the paper's figure zone7fol (dark grey orbit):
//! `P·P = 446.3902`, `E = 85.6795`, `L·P = 0` with `P = (0, P_b, 0)`, `P_b < 0`, and
//! `L = (L_a, 0, 0.02)`, `L_a > 0`; the caption prints `P_b = −21.1279`, `L_a = 2.9133`.

use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::trajectory::{
    COMPONENT_NAMES, IcProblem, Sign, Targets, Unknown, solve_ic,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let body = Body::paper();
    let targets = Targets {
        p_dot_p: Some(446.3902),
        energy: Some(85.6795),
        l_dot_p: Some(0.0),
    };
    let problem = IcProblem {
        // The fixed components; the entries of the unknowns (P_b, L_a) are ignored.
        base: [0.0, 0.0, 0.0, 0.0, 0.0, 0.02],
        unknowns: vec![
            Unknown::component(1, Sign::Negative)?, // P_b ≤ 0
            Unknown::component(3, Sign::Positive)?, // L_a ≥ 0
        ],
        targets,
    };
    let solutions = solve_ic(&body, &problem)?;
    println!("{} solution(s)", solutions.len());
    for s in &solutions {
        for (name, x) in COMPONENT_NAMES.iter().zip(s.state) {
            print!("{name} = {x:.4}  ");
        }
        println!();
        // Check: the invariants of the state, recomputed from scratch, hit the targets.
        let inv = body.invariants(&s.state);
        for (target, value) in targets.list() {
            let achieved = target.of(&inv);
            let rel = (achieved - value).abs() / value.abs().max(1.0);
            println!("  {target} = {achieved:.10} (target {value}, relative error {rel:.1e})");
            assert!(rel <= 1e-12, "{target} misses its target");
        }
    }
    let s = &solutions[0];
    assert!((s.values[0] - -21.1279).abs() <= 0.5e-4 && (s.values[1] - 2.9133).abs() <= 0.5e-4);
    println!("matches the caption's P_b = -21.1279, L_a = 2.9133 to its 4 decimals");
    Ok(())
}
