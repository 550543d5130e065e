//! Sampled trajectories of the full system and their invariants' drift.
//!
//! Every number these produce is finite or the computation is an error: an initial state
//! whose invariants overflow `f64` is refused up front ([`check_initial_state`]), a sample
//! whose invariants are not finite fails the trajectory (with its `t`), and a drift that
//! cannot be computed is NaN, never a silent 0 ([`max_drift`]).

use crate::error::{Result, SweepError, usage};
use crate::paper::Preset;
use crate::provenance::{body_json, jnum};
use kirchhoff_dynamics::ode::{Cancel, Dop853, Never, OdeOptions, integrate_sampled_cancellable};
use kirchhoff_dynamics::trajectory::{BodyFrameSamples, Lyapunov, LyapunovOptions};
use kirchhoff_dynamics::{Body, State};

/// Why the state `x` cannot start a trajectory whose invariants are reported: `E`, `P·P`,
/// `L·P` or the scale `|P|·|L|` of the `L·P` drift is not a finite `f64` (or `x` is not
/// finite). The equations scale, `(P, L) → s(P, L)` with `t → t/s`, so such a state is a
/// scaled copy of one that can be computed. `Ok` for every state these can be reported for.
pub fn check_initial_state(body: &Body, x: &State) -> std::result::Result<(), String> {
    let fmt = |v: &[f64]| {
        let parts: Vec<String> = v.iter().map(|c| format!("{c:e}")).collect();
        format!("({})", parts.join(", "))
    };
    if !x.iter().all(|v| v.is_finite()) {
        return Err(format!(
            "P = {}, L = {} is not finite",
            fmt(&x[..3]),
            fmt(&x[3..])
        ));
    }
    let inv = body.invariants(x);
    let norm = |v: &[f64]| v.iter().map(|c| c * c).sum::<f64>().sqrt();
    let scale = norm(&x[..3]) * norm(&x[3..]);
    if [inv.energy, inv.p_dot_p, inv.l_dot_p, scale]
        .iter()
        .all(|v| v.is_finite())
    {
        return Ok(());
    }
    Err(format!(
        "P = {}, L = {}: its invariants overflow (E = {:e}, P·P = {:e}, L·P = {:e}, |P||L| = \
         {scale:e}); allowed are states whose E, P·P, L·P and |P||L| are finite numbers (the \
         equations scale: (P, L) → s(P, L) with t → t/s gives the same motion)",
        fmt(&x[..3]),
        fmt(&x[3..]),
        inv.energy,
        inv.p_dot_p,
        inv.l_dot_p
    ))
}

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
/// times from 0 to `t_end`, both included. An initial state whose invariants overflow is
/// bad input ([`check_initial_state`]); a sample whose invariants are not finite fails
/// the trajectory.
pub fn sample_trajectory(
    body: &Body,
    x0: State,
    t_end: f64,
    rtol: f64,
    samples: usize,
) -> Result<Sampled> {
    sample_trajectory_cancellable(body, x0, t_end, rtol, samples, &Never)
}

/// [`sample_trajectory`] polling `cancel` between steps: it ends with
/// [`OdeError::Cancelled`](kirchhoff_dynamics::ode::OdeError::Cancelled) (in
/// [`SweepError::Ode`]) once `cancel` asks to stop; never
/// cancelled, the same steps and samples.
pub fn sample_trajectory_cancellable<C: Cancel + ?Sized>(
    body: &Body,
    x0: State,
    t_end: f64,
    rtol: f64,
    samples: usize,
    cancel: &C,
) -> Result<Sampled> {
    check_initial_state(body, &x0).map_err(|r| usage(format!("initial state: {r}")))?;
    let solver = Dop853::new(OdeOptions {
        rtol,
        atol: rtol,
        ..OdeOptions::default()
    })?;
    let times: Vec<f64> = (0..samples)
        .map(|n| t_end * n as f64 / (samples - 1) as f64)
        .collect();
    let sys = |_t: f64, y: &State, dy: &mut State| *dy = body.rhs(y);
    let (x, stats) = integrate_sampled_cancellable(&solver, &sys, 0.0, x0, &times, cancel)?;
    check_samples(body, &times, &x)?;
    Ok(Sampled {
        t: times,
        x,
        steps: stats.accepted,
    })
}

/// Fails a trajectory at its first sample whose state or invariants are not finite
/// (states stay finite while the invariants are conserved; one that runs away is a
/// failure, not a result).
pub fn check_samples(body: &Body, t: &[f64], xs: &[State]) -> Result<()> {
    for (t, x) in t.iter().zip(xs) {
        let inv = body.invariants(x);
        if !(x.iter().all(|v| v.is_finite())
            && [inv.energy, inv.p_dot_p, inv.l_dot_p]
                .iter()
                .all(|v| v.is_finite()))
        {
            return Err(SweepError::Ode(
                kirchhoff_dynamics::ode::OdeError::NonFiniteState { t: *t },
            ));
        }
    }
    Ok(())
}

/// Largest relative drift of `E`, `P·P`, `L·P` over the samples (`L·P` relative to
/// `max(|L·P|, |P||L|)` at `t = 0`); NaN for an invariant whose drift is not a number
/// (a non-finite invariant: `f64::max` would drop the NaN and report 0). An empty
/// slice has no drift (zeros).
pub fn max_drift(body: &Body, xs: &[State]) -> [f64; 3] {
    let Some(x0) = xs.first() else {
        return [0.0; 3];
    };
    let i0 = body.invariants(x0);
    let pn = (x0[0] * x0[0] + x0[1] * x0[1] + x0[2] * x0[2]).sqrt();
    let ln = (x0[3] * x0[3] + x0[4] * x0[4] + x0[5] * x0[5]).sqrt();
    let mut d = [0.0f64; 3];
    for x in xs {
        let dr = i0.drift(&body.invariants(x), pn * ln);
        for n in 0..3 {
            d[n] = if dr[n].is_nan() || d[n].is_nan() {
                f64::NAN
            } else {
                d[n].max(dr[n])
            };
        }
    }
    d
}

/// Provenance entries describing an initial condition: `initial_state` (JSON `{p, l}`)
/// and, for a caption preset of the paper, `figure`, `figure_label` and `caption` (its
/// printed zone and invariants).
pub fn ic_metadata(x0: &State, preset: Option<&Preset>) -> Vec<(String, String)> {
    let mut m = vec![(
        "initial_state".to_string(),
        serde_json::json!({"p": &x0[..3], "l": &x0[3..]}).to_string(),
    )];
    if let Some(p) = preset {
        m.push(("figure".into(), p.figure.clone()));
        m.push(("figure_label".into(), p.label.clone()));
        m.push((
            "caption".into(),
            serde_json::json!({
                "zone": p.zone, "p_dot_p": p.p_dot_p, "l_dot_p": p.l_dot_p,
                "energy": p.energy, "ratio": p.ratio, "note": p.note,
            })
            .to_string(),
        ));
    }
    m
}

/// The provenance of a trajectory table (what follows the tool's and the run's entries):
/// the initial condition ([`ic_metadata`]), the body, the tolerances, `t_end`, the
/// number of samples and steps, the invariants' largest relative drift and, with the
/// body's motion in space, the quaternion's defect and the frame's conventions. The
/// command line's `trajectory` and the Python module's `trajectory()` both write these.
pub fn trajectory_metadata(
    body: &Body,
    x0: &State,
    preset: Option<&Preset>,
    rtol: f64,
    t_end: f64,
    sampled: &Sampled,
    frame: Option<&BodyFrameSamples>,
) -> Vec<(String, String)> {
    let drift = max_drift(body, &sampled.x);
    let mut meta = ic_metadata(x0, preset);
    meta.push(("body".into(), body_json(body).to_string()));
    meta.push(("rtol".into(), format!("{rtol:e}")));
    meta.push(("atol".into(), format!("{rtol:e}")));
    meta.push(("t_end".into(), t_end.to_string()));
    meta.push(("samples".into(), sampled.t.len().to_string()));
    meta.push(("steps".into(), sampled.steps.to_string()));
    meta.push((
        "max_relative_drift".into(),
        serde_json::json!({"energy": jnum(drift[0]), "p_dot_p": jnum(drift[1]), "l_dot_p": jnum(drift[2])})
            .to_string(),
    ));
    if let Some(f) = frame {
        meta.push((
            "max_quaternion_defect".into(),
            f.max_quat_defect.to_string(),
        ));
        meta.push((
            "body_frame".into(),
            "orientation q: body to lab, q(0) = 1; centre of mass x(0) = 0; q' = q (0, Omega)/2, x' = R U".into(),
        ));
    }
    meta
}

/// The report of a largest-Lyapunov-exponent run (what `kirchhoff lyapunov --json`
/// prints and the Python module's `lyapunov()` holds): the final estimate, the spread of
/// the running estimate over the last half, the estimate at `t_end / 2`, the options,
/// the steps, the wall time `seconds`, the preset and the initial state.
pub fn lyapunov_report(
    res: &Lyapunov,
    opts: &LyapunovOptions,
    seconds: f64,
    x0: &State,
    preset: Option<&Preset>,
) -> serde_json::Value {
    serde_json::json!({
        "lambda_max": jnum(res.lambda_max),
        "spread_last_half": jnum(res.spread_last_half()),
        "lambda_at_half": res.estimate_at(0.5 * opts.t_end).map(jnum),
        "t_end": opts.t_end,
        "interval": opts.interval,
        "rtol": opts.ode.rtol,
        "steps": res.stats.accepted,
        "seconds": seconds,
        "figure": preset.map(|p| p.figure.clone()),
        "figure_label": preset.map(|p| p.label.clone()),
        "initial_state": {"p": &x0[..3], "l": &x0[3..]},
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regress_drift_of_non_finite_invariants_is_nan_not_zero() {
        // f64::max drops a NaN: inf − inf gave a drift of 0.
        let body = Body::paper();
        let x = [1e200, 0.0, 0.0, 1e200, 0.0, 0.0];
        let d = max_drift(&body, &[x, x]);
        assert!(d.iter().all(|v| v.is_nan()), "{d:?}");
        let x = [1.0, 0.0, 0.1, 0.2, 0.0, 1.0];
        assert_eq!(max_drift(&body, &[x, x]), [0.0; 3]);
        assert_eq!(max_drift(&body, &[]), [0.0; 3]);
    }

    #[test]
    fn regress_initial_states_whose_invariants_overflow_are_refused() {
        let body = Body::paper();
        let err = sample_trajectory(&body, [1e200, 0.0, 0.0, 1e200, 0.0, 0.0], 1.0, 1e-10, 3)
            .unwrap_err();
        assert!(err.is_usage(), "{err}");
        let msg = err.to_string();
        assert!(
            msg.starts_with("initial state: P = (1e200, 0e0, 0e0)") && msg.contains("E = inf"),
            "{msg}"
        );
        // |P||L| overflows although E, P·P and L·P do not (P ⟂ L, a large I)
        let heavy = Body::diagonal([1.0; 3], [1e6; 3]).unwrap();
        let x = [1e153, 0.0, 0.0, 0.0, 1e157, 0.0];
        let inv = heavy.invariants(&x);
        assert!(inv.p_dot_p.is_finite() && inv.energy.is_finite());
        assert!(
            check_initial_state(&heavy, &x)
                .unwrap_err()
                .contains("|P||L| = inf")
        );
        let bad = [f64::NAN, 0.0, 0.0, 1.0, 0.0, 0.0];
        assert!(check_initial_state(&body, &bad).is_err());
        // large but representable: integrated, finite samples
        let s =
            sample_trajectory(&body, [1e150, 0.0, 0.0, 1e150, 0.0, 0.0], 1.0, 1e-10, 3).unwrap();
        assert!(max_drift(&body, &s.x).iter().all(|d| d.is_finite()));
    }
}
