//! `floquet` (one point) and `floquet_many` (many points in SIMD lanes on the rayon
//! pool, a table of the `stability.parquet` schema).

use crate::body::PyBody;
use crate::engine::{BATCH_ROWS, run, stability_table};
use crate::errors::{positive, rtol as check_rtol, runtime_error, value_error};
use crate::table::PyTable;
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_floquet::{FloquetOptions, FloquetResult, evaluate};
use kirchhoff_sweep::plan::{BodyPoint, Plan, Point, RatioGrid};
use kirchhoff_sweep::provenance::{base_metadata, body_json, jnum};
use pyo3::buffer::PyBuffer;
use pyo3::prelude::*;
use pyo3::types::{PyComplex, PyString};
use std::path::PathBuf;

/// The Floquet stability of one planar mode at one ``r = P·P/E`` (the fields of
/// ``kirchhoff floquet --json``; ``to_dict()`` gives that object exactly).
///
/// ``trace`` is ``Tr C`` of the out-of-plane monodromy (``±inf`` beyond the float
/// range; ``mu`` stays finite); stable iff ``−1 ≤ Tr C ≤ 3`` within ``trace_tolerance``.
/// ``multipliers`` are ``1, ℓ, 1/ℓ`` with ``|ℓ| ≥ 1``, ``mu = ln|ℓ|`` the growth per
/// period (independent of ``E``), ``lambda_ = mu/period`` the exponent (scales with
/// ``√E``). ``k`` is the elliptic modulus, ``m = k²`` the Jacobi parameter.
#[pyclass(name = "FloquetResult", module = "kirchhoff", frozen)]
pub struct PyFloquetResult {
    /// The mode's name (``T_a`` … ``F_ac``).
    #[pyo3(get)]
    mode: &'static str,
    /// ``r = P·P/E`` (the old name of :attr:`r`, kept).
    #[pyo3(get)]
    ratio: f64,
    /// ``r / M_s`` (the old name of :attr:`r_over_ms`, kept).
    #[pyo3(get)]
    ratio_over_ms: Option<f64>,
    /// The energy ``E``.
    #[pyo3(get)]
    energy: f64,
    /// The open interval of ``r`` where the mode exists.
    #[pyo3(get)]
    exists_for: (f64, f64),
    /// ``tumble`` or ``flutter``.
    #[pyo3(get)]
    family: &'static str,
    /// The elliptic modulus ``k``.
    #[pyo3(get)]
    k: Option<f64>,
    /// The Jacobi parameter ``m = k²``.
    #[pyo3(get)]
    m: Option<f64>,
    /// The period ``τ``.
    #[pyo3(get)]
    period: Option<f64>,
    /// ``Tr C``.
    #[pyo3(get)]
    trace: Option<f64>,
    multipliers: Option<[[f64; 2]; 3]>,
    cubic_roots: Option<[[f64; 2]; 3]>,
    /// ``μ = ln|ℓ|`` per period.
    #[pyo3(get)]
    mu: Option<f64>,
    /// ``λ = μ/τ`` (``lambda`` in ``to_dict()``).
    #[pyo3(get, name = "lambda_")]
    lambda: Option<f64>,
    /// ``stable``, ``unstable`` (``ℓ > 1``) or ``unstable_flip`` (``ℓ < −1``).
    #[pyo3(get)]
    stability: Option<&'static str>,
    /// ``|det C − 1|``.
    #[pyo3(get)]
    det_residual: Option<f64>,
    /// Drift of the linear first integral ``δ(L·P)``.
    #[pyo3(get)]
    first_integral_drift: Option<f64>,
    /// Base-orbit error against the closed form.
    #[pyo3(get)]
    closure_error: Option<f64>,
    /// Number of integration segments.
    #[pyo3(get)]
    segments: Option<u32>,
    /// The integration covered ``period / symmetry_fold`` (1, 2 or 4).
    #[pyo3(get)]
    symmetry_fold: Option<u32>,
    /// The uncertainty of ``Tr C`` used to classify.
    #[pyo3(get)]
    trace_tolerance: Option<f64>,
    /// Accepted steps.
    #[pyo3(get)]
    steps: Option<u64>,
    /// Rejected steps.
    #[pyo3(get)]
    rejected_steps: Option<u64>,
    /// Right-hand-side evaluations.
    #[pyo3(get)]
    rhs_evals: Option<u64>,
    /// The integration tolerance.
    #[pyo3(get)]
    rtol: f64,
}

fn complex3<'py>(py: Python<'py>, z: &[[f64; 2]; 3]) -> Vec<Bound<'py, PyComplex>> {
    z.iter()
        .map(|z| PyComplex::from_doubles(py, z[0], z[1]))
        .collect()
}

fn json3(z: &[[f64; 2]; 3]) -> Vec<[serde_json::Value; 2]> {
    z.iter().map(|z| [jnum(z[0]), jnum(z[1])]).collect()
}

#[pymethods]
impl PyFloquetResult {
    /// ``r = P·P/E``, the name every table and command uses (also ``ratio``).
    #[getter]
    fn r(&self) -> f64 {
        self.ratio
    }

    /// ``r / M_s`` (``None`` for a body from tensors; also ``ratio_over_ms``).
    #[getter]
    fn r_over_ms(&self) -> Option<f64> {
        self.ratio_over_ms
    }

    /// Whether the mode exists at ``ratio`` (``ratio`` inside ``exists_for``). When it
    /// does not, as ``kirchhoff floquet`` answers ``exists: false``, only ``mode``,
    /// ``ratio``, ``ratio_over_ms``, ``energy``, ``exists_for``, ``family`` and ``rtol``
    /// are set and every computed field is ``None``.
    #[getter]
    fn exists(&self) -> bool {
        self.stability.is_some()
    }

    /// The multipliers ``1, ℓ, 1/ℓ`` from the reduced form (``None`` if the mode does
    /// not exist at ``ratio``).
    #[getter]
    fn multipliers<'py>(&self, py: Python<'py>) -> Option<Vec<Bound<'py, PyComplex>>> {
        self.multipliers.as_ref().map(|z| complex3(py, z))
    }

    /// The roots of the paper's cubic (eq. cubic) from ``C``: NaN when ``C`` is kept
    /// scaled (near separatrices, where its coefficients overflow); ``None`` if the mode
    /// does not exist at ``ratio``.
    #[getter]
    fn cubic_roots<'py>(&self, py: Python<'py>) -> Option<Vec<Bound<'py, PyComplex>>> {
        self.cubic_roots.as_ref().map(|z| complex3(py, z))
    }

    /// The object ``kirchhoff floquet --json`` prints, key for key (non-finite numbers
    /// as ``None``, complex numbers as ``[re, im]``, ``lambda`` under its own name); for
    /// a mode that does not exist at ``ratio``, its short form (``mode, ratio, energy,
    /// exists: False, family, exists_for``).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (Some(multipliers), Some(cubic_roots)) = (&self.multipliers, &self.cubic_roots) else {
            let o = serde_json::json!({
                "mode": self.mode, "r": self.ratio, "ratio": self.ratio, "energy": self.energy,
                "exists": false, "family": self.family,
                "exists_for": [self.exists_for.0, self.exists_for.1],
            });
            return crate::ic::json_to_python(py, &o);
        };
        let num = |v: Option<f64>| v.map_or(serde_json::Value::Null, jnum);
        let o = serde_json::json!({
            "mode": self.mode, "r": self.ratio, "r_over_ms": self.ratio_over_ms,
            "ratio": self.ratio, "ratio_over_ms": self.ratio_over_ms,
            "energy": self.energy, "exists": true,
            "exists_for": [self.exists_for.0, self.exists_for.1],
            "family": self.family, "k": self.k, "m": self.m, "period": self.period,
            "trace": num(self.trace), "multipliers": json3(multipliers),
            "cubic_roots": json3(cubic_roots),
            "mu": self.mu, "lambda": self.lambda, "stability": self.stability,
            "det_residual": self.det_residual,
            "first_integral_drift": self.first_integral_drift,
            "closure_error": self.closure_error,
            "segments": self.segments, "symmetry_fold": self.symmetry_fold,
            "trace_tolerance": num(self.trace_tolerance), "steps": self.steps,
            "rejected_steps": self.rejected_steps, "rhs_evals": self.rhs_evals,
            "rtol": self.rtol,
        });
        py.import("json")?
            .call_method1("loads", (PyString::new(py, &o.to_string()),))
    }

    fn __repr__(&self) -> String {
        match self.stability {
            Some(stability) => format!(
                "kirchhoff.FloquetResult(mode={:?}, ratio={:?}, stability={:?}, trace={:?}, mu={:?}, lambda_={:?})",
                self.mode,
                self.ratio,
                stability,
                self.trace.unwrap_or(f64::NAN),
                self.mu.unwrap_or(f64::NAN),
                self.lambda.unwrap_or(f64::NAN)
            ),
            None => format!(
                "kirchhoff.FloquetResult(mode={:?}, ratio={:?}, exists=False, exists_for={:?})",
                self.mode, self.ratio, self.exists_for
            ),
        }
    }
}

impl PyFloquetResult {
    /// The answer for a mode that does not exist at `ratio` (`exists = False`).
    fn absent(body: &PyBody, mode: Mode, ratio: f64, energy: f64, rtol: f64) -> Self {
        Self {
            mode: mode.label(&body.body),
            ratio,
            ratio_over_ms: body.body.solid_mass().map(|m| ratio / m),
            energy,
            exists_for: mode.existence(&body.body),
            family: mode.family.as_str(),
            k: None,
            m: None,
            period: None,
            trace: None,
            multipliers: None,
            cubic_roots: None,
            mu: None,
            lambda: None,
            stability: None,
            det_residual: None,
            first_integral_drift: None,
            closure_error: None,
            segments: None,
            symmetry_fold: None,
            trace_tolerance: None,
            steps: None,
            rejected_steps: None,
            rhs_evals: None,
            rtol,
        }
    }

    fn new(body: &PyBody, mode: Mode, res: &FloquetResult, rtol: f64) -> Self {
        let o = &res.orbit;
        Self {
            mode: mode.label(&body.body),
            ratio: o.ratio,
            ratio_over_ms: body.body.solid_mass().map(|m| o.ratio / m),
            energy: o.energy,
            exists_for: mode.existence(&body.body),
            family: mode.family.as_str(),
            k: Some(o.k()),
            m: Some(o.m),
            period: Some(o.period),
            trace: Some(res.trace),
            multipliers: Some(res.multipliers),
            cubic_roots: Some(res.cubic_roots()),
            mu: Some(res.mu),
            lambda: Some(res.lambda),
            stability: Some(res.stability.as_str()),
            det_residual: Some(res.det_residual),
            first_integral_drift: Some(res.first_integral_drift),
            closure_error: Some(res.closure_error),
            segments: Some(res.segments),
            symmetry_fold: Some(res.symmetry_fold),
            trace_tolerance: Some(res.trace_tolerance),
            steps: Some(res.stats.accepted),
            rejected_steps: Some(res.stats.rejected),
            rhs_evals: Some(res.stats.rhs_evals),
            rtol,
        }
    }
}

/// Whether `mode` exists at `ratio`: inside its open existence interval.
fn exists_at(body: &PyBody, mode: Mode, ratio: f64) -> bool {
    let (lo, hi) = mode.existence(&body.body);
    ratio > lo && ratio < hi
}

/// A mode's existence check: `ValueError` naming `arg` outside `(lo, hi)`.
fn check_exists(arg: &str, body: &PyBody, mode: Mode, ratio: f64) -> PyResult<()> {
    if exists_at(body, mode, ratio) {
        Ok(())
    } else {
        let (lo, hi) = mode.existence(&body.body);
        Err(value_error(format!(
            "{arg}: {} does not exist at r = {ratio}: it exists for {lo} < r < {hi}",
            mode.label(&body.body)
        )))
    }
}

/// The Floquet stability of the planar ``mode`` (``T_a`` … ``F_ac``) of ``body`` at
/// ``ratio = r = P·P/E`` and energy ``E``, integrated to the relative tolerance ``rtol``
/// (``1e-14 ≤ rtol ≤ 1e-3``): what ``kirchhoff floquet --json`` prints, bitwise.
/// A ratio outside the mode's existence range is not an error, as on the command line:
/// the result has ``exists = False``, its ``exists_for`` and no computed fields. An
/// unknown mode or a bad number is a ``ValueError`` naming the argument.
#[pyfunction]
#[pyo3(signature = (body, mode, ratio, energy = 1.0, rtol = 1e-10))]
pub fn floquet(
    py: Python<'_>,
    body: &Bound<'_, PyBody>,
    mode: &str,
    ratio: f64,
    energy: f64,
    rtol: f64,
) -> PyResult<PyFloquetResult> {
    let body = body.get();
    let m = body.mode("mode", mode)?;
    let ratio = positive("ratio", ratio)?;
    let energy = positive("energy", energy)?;
    let rtol = check_rtol("rtol", rtol)?;
    if !exists_at(body, m, ratio) {
        return Ok(PyFloquetResult::absent(body, m, ratio, energy, rtol));
    }
    let b = &body.body;
    let res = py
        .detach(|| evaluate(b, m, ratio, energy, &FloquetOptions::with_rtol(rtol)))
        .map_err(|e| runtime_error(&e))?;
    Ok(PyFloquetResult::new(body, m, &res, rtol))
}

/// Floats from a 1-D buffer of doubles (a numpy float64 array: one copy) or any iterable
/// of numbers.
fn floats(py: Python<'_>, arg: &str, v: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    if let Ok(buf) = PyBuffer::<f64>::get(v)
        && buf.dimensions() == 1
    {
        return buf.to_vec(py);
    }
    let bad = || {
        value_error(format!(
            "{arg}: expected a 1-D array or a sequence of numbers"
        ))
    };
    if v.is_instance_of::<PyString>() {
        return Err(bad());
    }
    v.try_iter()
        .map_err(|_| bad())?
        .map(|x| x.and_then(|x| x.extract::<f64>()).map_err(|_| bad()))
        .collect()
}

/// The Floquet stability of many points of one body: ``modes[n]`` (or one mode name for
/// all) at ``ratios[n]``, all at energy ``E`` and tolerance ``rtol``. The points run in
/// SIMD lanes on a pool of ``threads`` threads (0 = all cores); each row's numbers are
/// bitwise those of ``floquet()`` for the same point, whatever the thread count.
///
/// Returns a ``Table`` with the columns of ``stability.parquet`` (``index`` = position
/// in the input, ``body_index`` = 0); a ratio outside its mode's range is a row with
/// ``status = "absent"``, a failed evaluation one with ``status = "failed"`` and its
/// ``error``. ``ratios`` may be a numpy array or any sequence of numbers, each finite and
/// ``> 0``. Ctrl-C stops the work between batches (``KeyboardInterrupt``).
#[pyfunction]
#[pyo3(signature = (body, modes, ratios, energy = 1.0, rtol = 1e-10, threads = 0))]
pub fn floquet_many(
    py: Python<'_>,
    body: &Bound<'_, PyBody>,
    modes: &Bound<'_, PyAny>,
    ratios: &Bound<'_, PyAny>,
    energy: f64,
    rtol: f64,
    threads: usize,
) -> PyResult<PyTable> {
    let body = body.get();
    let ratios = floats(py, "ratios", ratios)?;
    if let Some((n, r)) = ratios
        .iter()
        .enumerate()
        .find(|(_, r)| !(r.is_finite() && **r > 0.0))
    {
        return Err(value_error(format!(
            "ratios[{n}]: r = P·P/E must be a finite number > 0, got {r}"
        )));
    }
    let energy = positive("energy", energy)?;
    let rtol = check_rtol("rtol", rtol)?;
    let modes: Vec<Mode> = if let Ok(name) = modes.cast::<PyString>() {
        vec![body.mode("modes", name.to_str()?)?; ratios.len()]
    } else {
        let bad = || value_error("modes: expected a mode name or a sequence of mode names");
        let names: Vec<String> = modes
            .try_iter()
            .map_err(|_| bad())?
            .map(|x| x.and_then(|x| x.extract::<String>()).map_err(|_| bad()))
            .collect::<PyResult<_>>()?;
        if names.len() != ratios.len() {
            return Err(value_error(format!(
                "modes: {} names for {} ratios (give one name, or one per ratio)",
                names.len(),
                ratios.len()
            )));
        }
        names
            .iter()
            .enumerate()
            .map(|(n, name)| body.mode(&format!("modes[{n}]"), name))
            .collect::<PyResult<_>>()?
    };
    let mut distinct = modes.clone();
    distinct.sort();
    distinct.dedup();
    let plan = Plan {
        name: "floquet_many".into(),
        bodies: vec![BodyPoint {
            index: 0,
            ellipsoid: body.body.ellipsoid_params(),
            body: body.body.clone(),
            modes: distinct,
        }],
        energy,
        ratio: RatioGrid::Global(vec![]),
        rtol,
        // (not used: no root finding here)
        boundary_rtol: rtol,
        boundary_r_tol: kirchhoff_sweep::plan::RTol::BOUNDARY_DEFAULT,
        out_dir: PathBuf::new(),
    };
    let mut meta = base_metadata();
    meta.push(("name".into(), plan.name.clone()));
    meta.push((
        "bodies".into(),
        serde_json::Value::Array(vec![body_json(&body.body)]).to_string(),
    ));
    meta.push(("energy".into(), energy.to_string()));
    meta.push(("rtol".into(), rtol.to_string()));
    let points: Vec<Point> = modes
        .iter()
        .zip(&ratios)
        .enumerate()
        .map(|(index, (&mode, &ratio))| Point {
            index,
            body: 0,
            mode,
            ratio,
        })
        .collect();
    run(py, threads, |stop| {
        let chunks = points.chunks(BATCH_ROWS).map(<[Point]>::to_vec);
        stability_table(&plan, chunks, &meta, stop)
    })
}

/// For the benchmarks (``bench/python``): the Rust call that ``floquet()`` wraps,
/// ``evaluate`` of the same point, timed inside Rust like ``timeit.repeat``: ``repeat``
/// timings, each the mean seconds per call over ``number`` calls. The difference to
/// ``timeit`` of ``floquet()`` on the same point is the per-call overhead of Python.
#[pyfunction]
#[pyo3(signature = (body, mode, ratio, energy = 1.0, rtol = 1e-10, repeat = 7, number = 1000))]
#[allow(clippy::too_many_arguments)] // (the Python signature)
pub fn _time_floquet(
    py: Python<'_>,
    body: &Bound<'_, PyBody>,
    mode: &str,
    ratio: f64,
    energy: f64,
    rtol: f64,
    repeat: usize,
    number: usize,
) -> PyResult<Vec<f64>> {
    let body = body.get();
    let m = body.mode("mode", mode)?;
    check_exists("ratio", body, m, ratio)?;
    let opts = FloquetOptions::with_rtol(check_rtol("rtol", rtol)?);
    let b = &body.body;
    py.detach(|| {
        (0..repeat)
            .map(|_| {
                let start = std::time::Instant::now();
                for _ in 0..number.max(1) {
                    let r = evaluate(b, m, std::hint::black_box(ratio), energy, &opts);
                    std::hint::black_box(r).map_err(|e| runtime_error(&e))?;
                }
                Ok(start.elapsed().as_secs_f64() / number.max(1) as f64)
            })
            .collect()
    })
}
