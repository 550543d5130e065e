//! Shooting: the first return of a guess to the section, and Newton on the unfolded
//! square system of the module docs of [`orbit`](crate::orbit).

use super::flow::ode_options;
use super::linalg::{max_norm, norm, solve};
use super::multipliers::gradients;
use super::{
    Monodromy6, OrbitError, OrbitMultipliers, OrbitOptions, Section, analyse, monodromy6, targets,
};
use kirchhoff_dynamics::ode::{Control, Dop853, EventLocator, OdeStats, Step};
use kirchhoff_dynamics::{Body, Invariants, State};

/// The starting point of [`find_orbit`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitGuess {
    /// A state near the orbit (need not be on the section).
    pub state: State,
    /// A period guess (default: the time to the first return to the section).
    pub period: Option<f64>,
    /// The invariants of the orbit (default: those of `state`).
    pub invariants: Option<Invariants>,
}

impl OrbitGuess {
    /// A guess from a state alone.
    pub fn state(state: State) -> Self {
        Self {
            state,
            period: None,
            invariants: None,
        }
    }
}

/// A periodic orbit found by [`find_orbit`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeriodicOrbit {
    /// The initial state on the section.
    pub x0: State,
    /// The period.
    pub period: f64,
    /// The invariants asked for.
    pub targets: Invariants,
    /// The invariants of `x0`.
    pub invariants: Invariants,
    /// `‖φ_T(x₀) − x₀‖∞ / ‖x₀‖∞` of the final integration (with the monodromy).
    pub closure_residual: f64,
    /// The scaled residual of the whole Newton system at `x0` (see
    /// [`OrbitOptions::newton_tol`]).
    pub residual: f64,
    /// The unfolding parameters `β` at the solution, as `|βᵢ|·‖∇Gᵢ‖/‖x₀‖∞` (0 for an exact
    /// orbit; of the order of the integration tolerance here).
    pub unfolding: [f64; 3],
    /// `|n·f(x₀)| / (|n| |f(x₀)|)`: how transversal the section is (1 = orthogonal).
    pub transversality: f64,
    /// Newton iterations.
    pub iterations: u32,
    /// The monodromy at `x0`.
    pub monodromy: Monodromy6,
    /// The multipliers.
    pub multipliers: OrbitMultipliers,
    /// Work of the search (first return, every Newton evaluation).
    pub stats: OdeStats,
}

/// The first crossing of the section by the trajectory of `guess` and the time from it
/// to its `returns`-th return (crossings in the section's direction, located on the
/// dense output).
pub fn first_return(
    body: &Body,
    guess: &State,
    section: &Section,
    opts: &OrbitOptions,
) -> Result<(State, f64, OdeStats), OrbitError> {
    opts.validate()?;
    check_section(section)?;
    let needed = opts.returns as usize + 1;
    let plane = section.plane;
    let mut loc = EventLocator::new(|_t: f64, y: &State| plane.signed(y), section.direction);
    let mut found: Vec<(f64, State)> = Vec::new();
    let mut obs = |s: &Step<'_, 6>| {
        for e in loc.check(s) {
            found.push((e.t, e.y));
        }
        if found.len() >= needed {
            Control::Stop
        } else {
            Control::Continue
        }
    };
    let sys = |_t: f64, y: &State, dy: &mut State| *dy = body.rhs(y);
    let t_end = opts.search_time * time_scale(body, guess);
    let out = Dop853::new(ode_options(opts))?.integrate_with(&sys, 0.0, *guess, t_end, &mut obs)?;
    if found.len() < needed {
        return Err(OrbitError::NoReturn {
            found: found.len(),
            needed,
            returns: opts.returns,
            t_end,
        });
    }
    Ok((found[0].1, found[needed - 1].0 - found[0].0, out.stats))
}

/// The time scale of the motions of `body` at the energy `E` of `x`: `√(i/E)` with `i =
/// I_max/I_max°` ([`BodyScales`](super::BodyScales)): 1 for the paper's body at `E = 1`,
/// `k⁴/√E` under size × `k`, `s` under densities × `s` at the same `(P, L)` (times of the
/// unit body are `√i` shorter at the same energy, and scale as `1/√E`). 1 where `E` is
/// not a positive finite number (a state the search rejects anyway).
pub(super) fn time_scale(body: &Body, x: &State) -> f64 {
    let e = body.invariants(x).energy;
    let t = (super::BodyScales::of(body).inertia / e).sqrt();
    if t.is_finite() && t > 0.0 { t } else { 1.0 }
}

/// The orbit must cross the section at an angle: returns `|n·f(x₀)| / (|n| |f(x₀)|)`
/// if it is above 1e-6.
pub(super) fn check_transversal(
    body: &Body,
    section: &Section,
    x0: &State,
) -> Result<f64, OrbitError> {
    let f0 = body.rhs(x0);
    let transversality = section
        .plane
        .normal
        .iter()
        .zip(&f0)
        .map(|(a, b)| a * b)
        .sum::<f64>()
        .abs()
        / (norm(&section.plane.normal) * norm(&f0));
    if transversality > 1e-6 {
        Ok(transversality)
    } else {
        Err(OrbitError::NotTransversal(transversality))
    }
}

fn check_section(section: &Section) -> Result<(), OrbitError> {
    let p = &section.plane;
    if !(p.normal.iter().all(|v| v.is_finite()) && p.offset.is_finite())
        || p.normal.iter().all(|v| *v == 0.0)
    {
        return Err(OrbitError::InvalidInput {
            name: "section",
            reason: format!("{p:?} is not a finite plane"),
        });
    }
    Ok(())
}

/// One evaluation of the Newton system at `z = (x₀, T, β)`.
struct Eval {
    f: [f64; 10],
    jac: [[f64; 10]; 10],
    mono: Monodromy6,
    closure: f64,
}

/// The residual scales: `‖x‖∞` of the start, `|n|‖x‖∞`, `P·P`, `‖x‖∞²`, `E`.
struct Scales {
    x: f64,
    section: f64,
    inv: [f64; 3],
}

impl Scales {
    fn residual(&self, f: &[f64; 10]) -> f64 {
        let mut r = max_norm(&f[..6]) / self.x;
        r = r.max(f[6].abs() / self.section);
        for i in 0..3 {
            r = r.max(f[7 + i].abs() / self.inv[i]);
        }
        r
    }
}

fn evaluate(
    body: &Body,
    z: &[f64; 10],
    section: &Section,
    g: &[f64; 3],
    scales: &Scales,
    opts: &OrbitOptions,
) -> Result<Eval, OrbitError> {
    let x: State = [z[0], z[1], z[2], z[3], z[4], z[5]];
    let (period, beta) = (z[6], [z[7], z[8], z[9]]);
    let mono = monodromy6(body, &x, period, opts)?;
    let phi = mono.unscaled()?;
    let grads = gradients(body, &x);
    let inv = body.invariants(&x);
    let gx = targets(&inv);
    let mut f = [0.0; 10];
    let mut jac = [[0.0; 10]; 10];
    let fend = body.rhs(&mono.end);
    // Σ βᵢ Hᵢ: H(P·P) = diag(2, 2, 2, 0, 0, 0), H(L·P) = [[0, 1], [1, 0]], H(E) = K⁻¹
    let mut hess = [[0.0; 6]; 6];
    for n in 0..6 {
        let mut e = [0.0; 6];
        e[n] = 1.0;
        let kinv = body.velocities(&e);
        for r in 0..6 {
            hess[r][n] = beta[2] * kinv[r];
        }
        if n < 3 {
            hess[n][n] += 2.0 * beta[0];
            hess[n + 3][n] += beta[1];
        } else {
            hess[n - 3][n] += beta[1];
        }
    }
    for r in 0..6 {
        f[r] = mono.end[r] - x[r] + (0..3).map(|i| beta[i] * grads[i][r]).sum::<f64>();
        for c in 0..6 {
            jac[r][c] = phi[r][c] - if r == c { 1.0 } else { 0.0 } + hess[r][c];
        }
        jac[r][6] = fend[r];
        for i in 0..3 {
            jac[r][7 + i] = grads[i][r];
        }
    }
    f[6] = section.plane.signed(&x);
    jac[6][..6].copy_from_slice(&section.plane.normal);
    for i in 0..3 {
        f[7 + i] = gx[i] - g[i];
        jac[7 + i][..6].copy_from_slice(&grads[i]);
    }
    let closure = (0..6)
        .map(|r| (mono.end[r] - x[r]).abs())
        .fold(0.0f64, f64::max)
        / scales.x;
    if !f.iter().all(|v| v.is_finite()) {
        return Err(OrbitError::Overflow(mono.log_scale));
    }
    Ok(Eval {
        f,
        jac,
        mono,
        closure,
    })
}

/// The invariants a guess asks for, after checking the guess.
pub(crate) fn validate_guess(body: &Body, start: &OrbitGuess) -> Result<Invariants, OrbitError> {
    let (guess, period_guess, invariants) = (&start.state, start.period, start.invariants);
    if let Some(t) = period_guess
        && !(t > 0.0 && t.is_finite())
    {
        return Err(OrbitError::InvalidInput {
            name: "period",
            reason: format!("{t} (allowed: finite > 0)"),
        });
    }
    if !guess.iter().all(|v| v.is_finite()) || guess.iter().all(|v| *v == 0.0) {
        return Err(OrbitError::InvalidInput {
            name: "guess",
            reason: format!("{guess:?} must be finite and not all zero"),
        });
    }
    let want = invariants.unwrap_or_else(|| body.invariants(guess));
    let g = targets(&want);
    if !(want.p_dot_p > 0.0 && want.energy > 0.0 && g.iter().all(|v| v.is_finite())) {
        return Err(OrbitError::InvalidInput {
            name: "invariants",
            reason: format!("{want:?}: P·P and E must be finite and > 0"),
        });
    }
    Ok(want)
}

/// A periodic orbit near `guess` with the invariants [`OrbitGuess::invariants`]
/// (default: those of the guessed state), on `section`: the guess is integrated to its
/// first crossing of the section and its [`OrbitOptions::returns`]-th return (the period
/// guess, unless [`OrbitGuess::period`] is given: give it for unstable orbits, whose
/// nearby trajectories return late or early), then Newton solves the
/// unfolded system of the module docs of [`orbit`](crate::orbit) with a backtracking
/// line search on the scaled residual. An error, never an orbit, when Newton stops above
/// [`OrbitOptions::newton_tol`] or the orbit closes worse than
/// [`OrbitOptions::max_closure`] (both carry the residual reached).
pub fn find_orbit(
    body: &Body,
    start: &OrbitGuess,
    section: &Section,
    opts: &OrbitOptions,
) -> Result<PeriodicOrbit, OrbitError> {
    opts.validate()?;
    let (guess, period_guess) = (&start.state, start.period);
    let want = validate_guess(body, start)?;
    let g = targets(&want);
    let (x_start, t_guess, mut stats) = first_return(body, guess, section, opts)?;
    let xs = max_norm(&x_start);
    let scales = Scales {
        x: xs,
        section: norm(&section.plane.normal) * xs,
        inv: [want.p_dot_p, xs * xs, want.energy],
    };
    let mut z = [0.0; 10];
    z[..6].copy_from_slice(&x_start);
    z[6] = period_guess.unwrap_or(t_guess);
    let mut ev = evaluate(body, &z, section, &g, &scales, opts)?;
    stats += ev.mono.stats;
    let mut res = scales.residual(&ev.f);
    let mut best = res;
    let mut iterations = 0;
    let fail = |iterations, residual, best, reason: String| OrbitError::NoConvergence {
        iterations,
        residual,
        best,
        wanted: opts.newton_tol,
        reason,
    };
    while res > opts.newton_tol {
        if iterations >= opts.max_iterations {
            return Err(fail(
                iterations,
                res,
                best,
                format!("max_iterations = {} reached", opts.max_iterations),
            ));
        }
        iterations += 1;
        let rhs = ev.f.map(|v| -v);
        let Some((dz, _)) = solve(ev.jac, rhs) else {
            return Err(fail(
                iterations,
                res,
                best,
                "singular Newton matrix (a multiplier at 1, or the section tangent to the orbit)"
                    .into(),
            ));
        };
        let mut lambda = 1.0;
        let next = loop {
            let mut zt = z;
            for n in 0..10 {
                zt[n] += lambda * dz[n];
            }
            let trial = if zt[6] > 0.0 {
                evaluate(body, &zt, section, &g, &scales, opts).ok()
            } else {
                None
            };
            if let Some(t) = trial {
                stats += t.mono.stats;
                let r = scales.residual(&t.f);
                if r < res || lambda == 1.0 && r < 2.0 * res {
                    break Some((zt, t, r));
                }
            }
            lambda *= 0.5;
            if lambda < 1.0 / 64.0 {
                break None;
            }
        };
        let Some((zn, en, rn)) = next else {
            return Err(fail(
                iterations,
                res,
                best,
                "the line search found no step that lowers the residual".into(),
            ));
        };
        (z, ev, res) = (zn, en, rn);
        best = best.min(res);
    }
    let x0: State = [z[0], z[1], z[2], z[3], z[4], z[5]];
    if ev.closure > opts.max_closure {
        return Err(fail(
            iterations,
            ev.closure,
            best,
            format!(
                "the unfolded system is solved with the unfolding β = {:?} ≠ 0, so the orbit \
                 closes to {:e} only (max_closure = {:e}): a spurious root far from the guess, \
                 not a periodic orbit",
                [z[7], z[8], z[9]],
                ev.closure,
                opts.max_closure
            ),
        ));
    }
    let transversality = check_transversal(body, section, &x0)?;
    let grads = gradients(body, &x0);
    let unfolding = std::array::from_fn(|i| z[7 + i].abs() * norm(&grads[i]) / scales.x);
    let multipliers = analyse(body, &x0, &ev.mono, opts.rtol)?;
    Ok(PeriodicOrbit {
        x0,
        period: z[6],
        targets: want,
        invariants: body.invariants(&x0),
        closure_residual: ev.closure,
        residual: res,
        unfolding,
        transversality,
        iterations,
        monodromy: ev.mono,
        multipliers,
        stats,
    })
}
