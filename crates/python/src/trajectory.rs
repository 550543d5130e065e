//! `trajectory` (a sampled solution of the full equations, the table of `kirchhoff
//! trajectory`) and `lyapunov` (the largest Lyapunov exponent of one trajectory, the
//! fields of `kirchhoff lyapunov --json`). One trajectory is one sequential integration:
//! these run off the interpreter's lock on a thread of their own (no pool), and Ctrl-C
//! stops them between steps (the integrator's `Cancel`, polled every 256 steps).

use crate::body::PyBody;
use crate::engine::interruptible;
use crate::errors::{positive, rtol as check_rtol, runtime_error, sweep_error, value_error};
use crate::table::PyTable;
use kirchhoff_dynamics::State;
use kirchhoff_dynamics::ode::OdeOptions;
use kirchhoff_dynamics::trajectory::{
    IDENTITY, Lyapunov, LyapunovOptions, TrajectoryError, largest_lyapunov_cancellable,
    sample_body_frame_cancellable,
};
use kirchhoff_sweep::error::Num;
use kirchhoff_sweep::limits::{BODY_FRAME_SAMPLE_BYTES, SAMPLE_BYTES, check_rows};
use kirchhoff_sweep::paper::{Preset, find_preset};
use kirchhoff_sweep::provenance::{base_metadata, body_json};
use kirchhoff_sweep::schema::{push_body_frame_columns, trajectory_table};
use kirchhoff_sweep::table::{Column, Table};
use kirchhoff_sweep::trajectory::{
    Sampled, check_initial_state, ic_metadata, lyapunov_report, sample_trajectory_cancellable,
    trajectory_metadata,
};
use pyo3::prelude::*;
use pyo3::types::PyString;

/// Three finite numbers from a sequence (a list, tuple or numpy array), naming `arg`.
fn vec3(arg: &str, v: &Bound<'_, PyAny>, what: &str) -> PyResult<[f64; 3]> {
    let bad = || value_error(format!("{arg}: expected 3 numbers ({what})"));
    if v.is_instance_of::<PyString>() {
        return Err(bad());
    }
    let x: [f64; 3] = v.extract().map_err(|_| bad())?;
    if let Some(c) = x.iter().find(|c| !c.is_finite()) {
        return Err(value_error(format!("{arg}: {} is not finite", Num(*c))));
    }
    Ok(x)
}

/// The initial state from `p` and `l` or from a caption preset of the paper (`figure`),
/// checked as the command line checks `--p`, `--l` and `--figure`.
pub fn initial_state(
    body: &PyBody,
    p: Option<&Bound<'_, PyAny>>,
    l: Option<&Bound<'_, PyAny>>,
    figure: Option<&str>,
) -> PyResult<(State, Option<&'static Preset>)> {
    let (x0, preset) = match (figure, p, l) {
        (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
            return Err(value_error(
                "figure: give figure or p and l, not both".to_string(),
            ));
        }
        (Some(f), None, None) => {
            let preset = find_preset(f).map_err(sweep_error)?;
            (preset.state(), Some(preset))
        }
        (None, Some(p), Some(l)) => {
            let p = vec3("p", p, "Pa, Pb, Pc")?;
            let l = vec3("l", l, "La, Lb, Lc")?;
            if p.iter().chain(&l).all(|v| *v == 0.0) {
                return Err(value_error(
                    "p, l: the initial condition is all zero (a rest state): give a non-zero P or L",
                ));
            }
            ([p[0], p[1], p[2], l[0], l[1], l[2]], None)
        }
        (None, Some(_), None) => {
            return Err(value_error("l: missing (give p and l, or figure)"));
        }
        (None, None, Some(_)) => {
            return Err(value_error("p: missing (give p and l, or figure)"));
        }
        (None, None, None) => {
            return Err(value_error(
                "p, l: give an initial condition (p=[Pa, Pb, Pc], l=[La, Lb, Lc]) or figure=\"NAME[:LABEL]\"",
            ));
        }
    };
    check_initial_state(&body.body, &x0).map_err(|r| value_error(format!("p, l: {r}")))?;
    Ok((x0, preset))
}

/// A trajectory error: bad input is a `ValueError`, a failed integration a `RuntimeError`.
fn trajectory_error(e: TrajectoryError) -> PyErr {
    match e {
        TrajectoryError::InvalidInput { .. } => value_error(e.to_string()),
        e => runtime_error(&e),
    }
}

/// A trajectory of the full Kirchhoff equations ``Ṗ = P × Ω``, ``L̇ = L × Ω + P × U``
/// (body frame, ``U``, ``Ω`` from ``P``, ``L`` through the body's tensors) from
/// ``P(0) = p``, ``L(0) = l`` — or from a caption initial condition of the paper,
/// ``figure="NAME[:LABEL]"`` (e.g. ``"tcflipreg"``, ``"zone7fol:dark-grey"``) — to
/// ``t_end``, integrated by DOP853 with ``rtol = atol`` and sampled at ``samples`` equally
/// spaced times from 0 to ``t_end``, both included.
///
/// Returns the ``Table`` ``kirchhoff trajectory --out`` writes, bitwise: ``t``, ``p_a``
/// … ``l_c``, the invariants ``energy = ½(U·P + Ω·L)``, ``p_dot_p``, ``l_dot_p``; with
/// ``body_frame=True`` also the orientation quaternion ``q_w … q_z`` (body to lab,
/// ``q(0) = 1``) and the centre of mass ``x, y, z`` in the lab frame (``x(0) = 0``). The
/// metadata holds the initial state, the caption, the tolerances and the invariants'
/// largest relative drift (``max_relative_drift``). One integration, without the
/// interpreter's lock and no thread pool; Ctrl-C stops it between integration steps
/// (``KeyboardInterrupt``).
#[pyfunction]
#[pyo3(signature = (body, p = None, l = None, t_end = None, *, figure = None, rtol = 1e-12, samples = 10001, body_frame = false))]
#[allow(clippy::too_many_arguments)] // (the Python signature)
pub fn trajectory(
    py: Python<'_>,
    body: &Bound<'_, PyBody>,
    p: Option<&Bound<'_, PyAny>>,
    l: Option<&Bound<'_, PyAny>>,
    t_end: Option<f64>,
    figure: Option<&str>,
    rtol: f64,
    samples: usize,
    body_frame: bool,
) -> PyResult<PyTable> {
    let body = body.get();
    let (x0, preset) = initial_state(body, p, l, figure)?;
    let t_end = positive(
        "t_end",
        t_end.ok_or_else(|| value_error("t_end: missing (the end time, > 0)"))?,
    )?;
    let rtol = check_rtol("rtol", rtol)?;
    if samples < 2 {
        return Err(value_error(format!(
            "samples: must be at least 2, got {samples}"
        )));
    }
    let bytes = if body_frame {
        BODY_FRAME_SAMPLE_BYTES
    } else {
        SAMPLE_BYTES
    };
    check_rows(samples as u64, bytes, "samples")
        .map_err(|e| value_error(format!("samples: {e}")))?;
    let b = &body.body;
    let (sampled, frame) = interruptible(py, |stop| -> PyResult<_> {
        if body_frame {
            let times: Vec<f64> = (0..samples)
                .map(|n| t_end * n as f64 / (samples - 1) as f64)
                .collect();
            let opts = OdeOptions {
                rtol,
                atol: rtol,
                ..OdeOptions::default()
            };
            let f = sample_body_frame_cancellable(b, x0, IDENTITY, [0.0; 3], &times, opts, stop)
                .map_err(trajectory_error)?;
            let s = Sampled {
                t: f.t.clone(),
                x: f.x.clone(),
                steps: f.stats.accepted,
            };
            Ok((s, Some(f)))
        } else {
            let s = sample_trajectory_cancellable(b, x0, t_end, rtol, samples, stop)
                .map_err(sweep_error)?;
            Ok((s, None))
        }
    })??;
    let mut table = trajectory_table(b, &sampled);
    if let Some(f) = &frame {
        push_body_frame_columns(&mut table, f);
    }
    let mut meta = base_metadata();
    meta.extend(trajectory_metadata(
        b,
        &x0,
        preset,
        rtol,
        t_end,
        &sampled,
        frame.as_ref(),
    ));
    PyTable::from_table(table, &meta).map_err(sweep_error)
}

/// The largest Lyapunov exponent of one trajectory (``kirchhoff lyapunov --json``).
///
/// ``lambda_max`` is the final estimate ``λ(t_end)`` in 1/time (it scales with the
/// momenta: ``(P, L) → s(P, L)`` multiplies it by ``s``); ``spread_last_half`` is
/// ``max − min`` of the running estimate over ``t ≥ t_end/2`` (how far it has settled),
/// ``lambda_at_half`` the estimate at ``t_end/2``. ``running`` is the running estimate,
/// a ``Table`` with columns ``t`` (the renormalisation times) and ``lambda``.
#[pyclass(name = "LyapunovResult", module = "kirchhoff", frozen)]
pub struct PyLyapunovResult {
    res: Lyapunov,
    report: serde_json::Value,
    /// The running estimate ``λ(t_k)`` at the renormalisation times ``t_k``.
    #[pyo3(get)]
    running: Py<PyTable>,
    /// The state ``(P, L)`` at ``t_end``.
    #[pyo3(get)]
    final_state: [f64; 6],
}

impl PyLyapunovResult {
    fn num(&self, key: &str) -> Option<f64> {
        self.report[key].as_f64()
    }
}

#[pymethods]
impl PyLyapunovResult {
    /// ``λ(t_end)`` (1/time); ``None`` if not a finite number.
    #[getter]
    fn lambda_max(&self) -> Option<f64> {
        self.num("lambda_max")
    }

    /// ``max − min`` of the running estimate over the last half of the run.
    #[getter]
    fn spread_last_half(&self) -> Option<f64> {
        self.num("spread_last_half")
    }

    /// The running estimate at ``t_end/2``.
    #[getter]
    fn lambda_at_half(&self) -> Option<f64> {
        self.num("lambda_at_half")
    }

    /// The length of the run.
    #[getter]
    fn t_end(&self) -> f64 {
        self.num("t_end").unwrap_or(f64::NAN)
    }

    /// The renormalisation interval ``Δt``.
    #[getter]
    fn interval(&self) -> f64 {
        self.num("interval").unwrap_or(f64::NAN)
    }

    /// The integration tolerance (``rtol = atol``).
    #[getter]
    fn rtol(&self) -> f64 {
        self.num("rtol").unwrap_or(f64::NAN)
    }

    /// Accepted steps (all segments).
    #[getter]
    fn steps(&self) -> u64 {
        self.res.stats.accepted
    }

    /// Wall time of the integration in seconds.
    #[getter]
    fn seconds(&self) -> f64 {
        self.num("seconds").unwrap_or(f64::NAN)
    }

    /// The caption's figure, if the initial state is a preset.
    #[getter]
    fn figure(&self) -> Option<String> {
        self.report["figure"].as_str().map(str::to_string)
    }

    /// The caption's curve label, if the initial state is a preset.
    #[getter]
    fn figure_label(&self) -> Option<String> {
        self.report["figure_label"].as_str().map(str::to_string)
    }

    /// The initial state ``(P, L)``.
    #[getter]
    fn initial_state(&self) -> Vec<f64> {
        let s = &self.report["initial_state"];
        s["p"]
            .as_array()
            .into_iter()
            .chain(s["l"].as_array())
            .flatten()
            .filter_map(serde_json::Value::as_f64)
            .collect()
    }

    /// The object ``kirchhoff lyapunov --json`` prints, key for key.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::ic::json_to_python(py, &self.report)
    }

    fn __repr__(&self) -> String {
        format!(
            "kirchhoff.LyapunovResult(lambda_max={:?}, spread_last_half={:?}, t_end={:?}, steps={})",
            self.res.lambda_max,
            self.res.spread_last_half(),
            self.t_end(),
            self.steps()
        )
    }
}

/// The largest Lyapunov exponent of the trajectory from ``P(0) = p``, ``L(0) = l`` (or
/// ``figure="NAME[:LABEL]"``, a caption preset of the paper) by Benettin's method: the
/// variational equations integrated alongside, the tangent vector renormalised every
/// ``interval`` time units up to ``t_end``, ``λ(t) = (1/t)·Σ ln|δ|``. The numbers are
/// bitwise those of ``kirchhoff lyapunov --json``. ``interval`` must give at most 1e8
/// renormalisations. One integration, without the interpreter's lock and no thread
/// pool; Ctrl-C stops it between integration steps (``KeyboardInterrupt``).
#[pyfunction]
#[pyo3(signature = (body, p = None, l = None, t_end = None, *, figure = None, interval = 1.0, rtol = 1e-10))]
#[allow(clippy::too_many_arguments)] // (the Python signature)
pub fn lyapunov(
    py: Python<'_>,
    body: &Bound<'_, PyBody>,
    p: Option<&Bound<'_, PyAny>>,
    l: Option<&Bound<'_, PyAny>>,
    t_end: Option<f64>,
    figure: Option<&str>,
    interval: f64,
    rtol: f64,
) -> PyResult<PyLyapunovResult> {
    let body = body.get();
    let (x0, preset) = initial_state(body, p, l, figure)?;
    let t_end = positive(
        "t_end",
        t_end.ok_or_else(|| value_error("t_end: missing (the length of the run, > 0)"))?,
    )?;
    let interval = positive("interval", interval)?;
    if t_end / interval > 1e8 {
        return Err(value_error(format!(
            "interval: {} gives more than 1e8 renormalisations over t_end = {}",
            Num(interval),
            Num(t_end)
        )));
    }
    let rtol = check_rtol("rtol", rtol)?;
    let opts = LyapunovOptions {
        t_end,
        interval,
        ode: OdeOptions {
            rtol,
            atol: rtol,
            ..OdeOptions::default()
        },
    };
    let b = &body.body;
    let (res, secs) = interruptible(py, |stop| {
        let start = std::time::Instant::now();
        let res = largest_lyapunov_cancellable(b, x0, &opts, stop);
        (res, start.elapsed().as_secs_f64())
    })?;
    let res = res.map_err(trajectory_error)?;
    let report = lyapunov_report(&res, &opts, secs, &x0, preset);
    let mut table = Table::default();
    table.push("t", "time", Column::F64(res.times.clone()));
    table.push(
        "lambda",
        "1/time (running estimate of the largest Lyapunov exponent)",
        Column::F64(res.running.clone()),
    );
    let mut meta = base_metadata();
    meta.extend(ic_metadata(&x0, preset));
    meta.push(("body".into(), body_json(b).to_string()));
    meta.push(("rtol".into(), format!("{rtol:e}")));
    meta.push(("atol".into(), format!("{rtol:e}")));
    meta.push(("t_end".into(), t_end.to_string()));
    meta.push(("interval".into(), interval.to_string()));
    let running = Py::new(py, PyTable::from_table(table, &meta).map_err(sweep_error)?)?;
    Ok(PyLyapunovResult {
        final_state: res.final_state,
        res,
        report,
        running,
    })
}
