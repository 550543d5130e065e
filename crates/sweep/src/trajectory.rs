//! Sampled trajectories of the full system and their invariants' drift.

use crate::error::Result;
use kirchhoff_dynamics::ode::{Dop853, OdeOptions, integrate_sampled};
use kirchhoff_dynamics::{Body, State};

/// A sampled trajectory of the full system.
#[derive(Clone, Debug, PartialEq)]
pub struct Sampled {
    /// Sample times.
    pub t: Vec<f64>,
    /// States at the sample times.
    pub x: Vec<State>,
    /// Accepted steps.
    pub steps: u64,
}

/// Integrates the full equations (`rtol` = `atol`) and samples `samples` equally spaced
/// times from 0 to `t_end`, both included.
pub fn sample_trajectory(
    body: &Body,
    x0: State,
    t_end: f64,
    rtol: f64,
    samples: usize,
) -> Result<Sampled> {
    let solver = Dop853::new(OdeOptions {
        rtol,
        atol: rtol,
        ..OdeOptions::default()
    })?;
    let times: Vec<f64> = (0..samples)
        .map(|n| t_end * n as f64 / (samples - 1) as f64)
        .collect();
    let sys = |_t: f64, y: &State, dy: &mut State| *dy = body.rhs(y);
    let (x, stats) = integrate_sampled(&solver, &sys, 0.0, x0, &times)?;
    Ok(Sampled {
        t: times,
        x,
        steps: stats.accepted,
    })
}

/// Largest relative drift of `E`, `P·P`, `L·P` over the samples (`L·P` relative to
/// `max(|L·P|, |P||L|)` at `t = 0`).
pub fn max_drift(body: &Body, xs: &[State]) -> [f64; 3] {
    let i0 = body.invariants(&xs[0]);
    let x0 = &xs[0];
    let pn = (x0[0] * x0[0] + x0[1] * x0[1] + x0[2] * x0[2]).sqrt();
    let ln = (x0[3] * x0[3] + x0[4] * x0[4] + x0[5] * x0[5]).sqrt();
    let mut d = [0.0f64; 3];
    for x in xs {
        let dr = i0.drift(&body.invariants(x), pn * ln);
        for n in 0..3 {
            d[n] = d[n].max(dr[n]);
        }
    }
    d
}
