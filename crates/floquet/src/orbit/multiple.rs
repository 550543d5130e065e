//! Multiple shooting: Newton on the segmented unfolded system of
//! [`system`](super::system). Single shooting converges only within about `1/|ℓ|` of an
//! unstable orbit (its linearization over the whole period is only that accurate);
//! with `m` segments each linearization spans `T/m` and the basin grows to about
//! `|ℓ|^{−1/m}`.

use super::flow::ode_options;
use super::linalg::{max_norm, norm};
use super::multipliers::gradients;
use super::shoot::check_transversal;
use super::system::{Eval, Layout, Targets, evaluate, solve_dense};
use super::{OrbitError, OrbitGuess, OrbitOptions, PeriodicOrbit, Section, analyse, first_return};
use super::{targets, validate_guess};
use kirchhoff_dynamics::ode::Dop853;
use kirchhoff_dynamics::{Body, State};

/// A periodic orbit from multiple shooting, with its segment states.
#[derive(Clone, Debug, PartialEq)]
pub struct MultiOrbit {
    /// The orbit (its `closure_residual` is the largest mismatch between a segment's
    /// end and the next segment's start, relative to `‖x₀‖∞`; its `monodromy` is the
    /// product of the segments').
    pub orbit: PeriodicOrbit,
    /// The segments' initial states `x₀ … x_{m−1}` (`x₀ = orbit.x0`).
    pub states: Vec<State>,
    /// The segments' fractions of the period.
    pub fractions: Vec<f64>,
}

/// The segment states `x(tᵢ)`, `tᵢ = (θ₀ + … + θ_{i−1})T`, of the trajectory of `x`,
/// taken as periodic: forward from `x` for `tᵢ ≤ T/2`, backward (to `tᵢ − T`) beyond,
/// so that no state is more than half a period of divergence away from the guess.
pub(crate) fn segment_states(
    body: &Body,
    x: &State,
    period: f64,
    layout: &Layout,
    opts: &OrbitOptions,
) -> Result<Vec<State>, OrbitError> {
    let sys = |_t: f64, y: &State, dy: &mut State| *dy = body.rhs(y);
    let mut out = vec![*x];
    let mut t = 0.0;
    for i in 0..layout.m() - 1 {
        t += layout.theta[i] * period;
        let span = if t <= 0.5 * period { t } else { t - period };
        out.push(
            Dop853::new(ode_options(opts))?
                .integrate(&sys, 0.0, *x, span)?
                .y,
        );
    }
    Ok(out)
}

/// Like [`find_orbit`](super::find_orbit) with `segments ≥ 1` shooting segments of
/// equal duration (1 is single shooting in the segmented formulation). The guess's
/// trajectory from its first crossing of the section supplies the segment states; the
/// period guess is [`OrbitGuess::period`] or the time to the
/// [`OrbitOptions::returns`]-th return. Newton with a backtracking line search stops at
/// [`OrbitOptions::newton_tol`]; an error carries the residual reached.
pub fn find_orbit_multiple(
    body: &Body,
    start: &OrbitGuess,
    section: &Section,
    segments: usize,
    opts: &OrbitOptions,
) -> Result<MultiOrbit, OrbitError> {
    opts.validate()?;
    if !(1..=1000).contains(&segments) {
        return Err(OrbitError::InvalidInput {
            name: "segments",
            reason: format!("{segments} (allowed 1 ≤ segments ≤ 1000)"),
        });
    }
    let want = validate_guess(body, start)?;
    let g = targets(&want);
    let (x_start, t_guess, mut stats) = first_return(body, &start.state, section, opts)?;
    let period = start.period.unwrap_or(t_guess);
    let layout = Layout::equal(segments);
    let states = segment_states(body, &x_start, period, &layout, opts)?;
    let mut z: Vec<f64> = states.iter().flatten().copied().collect();
    z.extend([period, 0.0, 0.0, 0.0]);
    let tg = Targets::Fixed(g);
    let eval = |z: &[f64]| evaluate(body, &layout, z, &section.plane, &tg, opts);
    let mut ev: Eval = eval(&z)?;
    stats += ev.stats();
    let mut best = ev.residual;
    let mut iterations = 0;
    let fail = |iterations, residual, best, reason: String| OrbitError::NoConvergence {
        iterations,
        residual,
        best,
        wanted: opts.newton_tol,
        reason,
    };
    while ev.residual > opts.newton_tol {
        if iterations >= opts.max_iterations {
            return Err(fail(
                iterations,
                ev.residual,
                best,
                format!("max_iterations = {} reached", opts.max_iterations),
            ));
        }
        iterations += 1;
        let rhs: Vec<f64> = ev.f.iter().map(|v| -v).collect();
        let Some(dz) = solve_dense(ev.jac.clone(), rhs) else {
            return Err(fail(
                iterations,
                ev.residual,
                best,
                "singular Newton matrix (a multiplier at 1, or the section tangent to the orbit)"
                    .into(),
            ));
        };
        let mut lambda = 1.0;
        let next = loop {
            let zt: Vec<f64> = z.iter().zip(&dz).map(|(a, d)| a + lambda * d).collect();
            if let Ok(t) = eval(&zt) {
                stats += t.stats();
                if t.residual < ev.residual || lambda == 1.0 && t.residual < 2.0 * ev.residual {
                    break Some((zt, t));
                }
            }
            lambda *= 0.5;
            if lambda < 1.0 / 64.0 {
                break None;
            }
        };
        let Some((zn, en)) = next else {
            return Err(fail(
                iterations,
                ev.residual,
                best,
                "the line search found no step that lowers the residual".into(),
            ));
        };
        (z, ev) = (zn, en);
        best = best.min(ev.residual);
    }
    finish(
        body, &layout, &z, ev, want, section, iterations, stats, opts,
    )
}

/// The orbit at a solved `z`: the checks and the multipliers.
#[allow(clippy::too_many_arguments)]
pub(crate) fn finish(
    body: &Body,
    layout: &Layout,
    z: &[f64],
    ev: Eval,
    want: kirchhoff_dynamics::Invariants,
    section: &Section,
    iterations: u32,
    stats: kirchhoff_dynamics::ode::OdeStats,
    opts: &OrbitOptions,
) -> Result<MultiOrbit, OrbitError> {
    let ti = layout.t();
    let x0 = layout.state(z, 0);
    let xs = max_norm(&x0);
    if ev.closure > opts.max_closure {
        return Err(OrbitError::NoConvergence {
            iterations,
            residual: ev.closure,
            best: ev.closure,
            wanted: opts.max_closure,
            reason: format!(
                "the segments close to {:e} only with the unfolding β = {:?} (max_closure = \
                 {:e}): a spurious root, not a periodic orbit",
                ev.closure,
                &z[ti + 1..ti + 4],
                opts.max_closure
            ),
        });
    }
    let transversality = check_transversal(body, section, &x0)?;
    let grads = gradients(body, &x0);
    let unfolding = std::array::from_fn(|i| z[ti + 1 + i].abs() * norm(&grads[i]) / xs);
    let mono = ev.monodromy();
    let multipliers = analyse(body, &x0, &mono, opts.rtol)?;
    Ok(MultiOrbit {
        orbit: PeriodicOrbit {
            x0,
            period: z[ti],
            targets: want,
            invariants: body.invariants(&x0),
            closure_residual: ev.closure,
            residual: ev.residual,
            unfolding,
            transversality,
            iterations,
            monodromy: mono,
            multipliers,
            stats,
        },
        states: (0..layout.m()).map(|i| layout.state(z, i)).collect(),
        fractions: layout.theta.clone(),
    })
}
