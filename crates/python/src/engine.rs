//! The long-running entry points — `zones`, `sweep` and the evaluation of
//! `floquet_many` — run on a thread of their own with the rayon pool the caller asked
//! for, while the calling thread waits without the interpreter's lock and checks for
//! signals every few milliseconds: Ctrl-C (a notebook's interrupt) sets a flag that the
//! engine polls between batches ([`Progress::cancelled`]), the call returns as soon as
//! the work has stopped, and Python raises `KeyboardInterrupt`. `trajectory` and
//! `lyapunov` wait the same way ([`interruptible`]) for one integration that polls the
//! flag between steps (the integrator's `Cancel`).

use crate::errors::{sweep_error, value_error};
use crate::spec_args::{keyword_spec, spec_from_dict};
use crate::table::{PyTable, record_batch};
use kirchhoff_sweep::evaluate::{Row, check_threads, evaluate_in_phase, with_threads};
use kirchhoff_sweep::plan::{Plan, Point};
use kirchhoff_sweep::provenance::plan_metadata;
use kirchhoff_sweep::schema::{boundaries_table, rows_table, zones_table};
use kirchhoff_sweep::spec::SpecFile;
use kirchhoff_sweep::zones::{check_zone_plan, zone_map_streaming};
use kirchhoff_sweep::{Progress, SweepError, paper};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

/// How often the waiting thread checks for signals.
const SIGNAL_POLL: Duration = Duration::from_millis(20);

/// Rows per record batch of a returned table (the points are evaluated batch by batch,
/// so that memory beyond the table itself stays flat).
pub const BATCH_ROWS: usize = 65_536;

/// The engine's [`Progress`]: asked to stop once a signal was seen.
#[derive(Default)]
pub struct Interrupt(AtomicBool);

impl Progress for Interrupt {
    fn cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

impl kirchhoff_dynamics::ode::Cancel for Interrupt {
    fn cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// Runs `job` on a thread of its own off the interpreter's lock, while this thread
/// checks for signals (`py.check_signals()`) every 20 ms (`SIGNAL_POLL`): a signal that raises
/// in Python (Ctrl-C) sets the [`Interrupt`] that `job` polls (between batches, or
/// between integration steps as the integrators' `Cancel`), and is returned once `job`
/// has stopped (its result dropped).
pub fn interruptible<T: Send>(
    py: Python<'_>,
    job: impl FnOnce(&Interrupt) -> T + Send,
) -> PyResult<T> {
    let stop = Interrupt::default();
    std::thread::scope(|scope| {
        let (tx, mut rx) = mpsc::channel();
        let stop = &stop;
        scope.spawn(move || {
            let _ = tx.send(job(stop));
        });
        loop {
            // (the receiver goes into the detached closure and comes back: it is not Sync)
            let (back, got) = py.detach(move || {
                let got = rx.recv_timeout(SIGNAL_POLL);
                (rx, got)
            });
            rx = back;
            match got {
                Ok(result) => return Ok(result),
                Err(RecvTimeoutError::Timeout) => {
                    if let Err(signal) = py.check_signals() {
                        stop.0.store(true, Ordering::Relaxed);
                        // wait for the engine to stop at its next check; its result
                        // (Interrupted, or complete if it was about to finish) is dropped
                        py.detach(move || drop(rx.recv()));
                        return Err(signal);
                    }
                }
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(pyo3::exceptions::PyRuntimeError::new_err(
                        "internal error: the engine thread ended without a result",
                    ));
                }
            }
        }
    })
}

/// Runs `job` on a pool of `threads` threads (0 = all cores) off the interpreter's lock;
/// a signal that raises in Python (Ctrl-C) stops the job between batches and is
/// returned once the job has stopped ([`interruptible`]). [`SweepError::Interrupted`]
/// otherwise becomes a `KeyboardInterrupt`, other errors as in [`sweep_error`].
pub fn run<T: Send>(
    py: Python<'_>,
    threads: usize,
    job: impl FnOnce(&Interrupt) -> Result<T, SweepError> + Send,
) -> PyResult<T> {
    check_threads(threads).map_err(sweep_error)?;
    interruptible(py, |stop| {
        with_threads(threads, || job(stop)).and_then(|r| r)
    })?
    .map_err(sweep_error)
}

/// Evaluates `points` in batches of [`BATCH_ROWS`] (SIMD lanes and the rayon pool inside
/// each batch), each batch becoming one record batch of the `stability.parquet` schema
/// with `metadata`. Stops with [`SweepError::Interrupted`] when asked between chunks.
pub fn stability_table(
    plan: &Plan,
    points: impl Iterator<Item = Vec<Point>>,
    metadata: &[(String, String)],
    stop: &Interrupt,
) -> Result<PyTable, SweepError> {
    let mut schema = rows_table(&[]).arrow_schema(metadata);
    let mut batches = vec![];
    for chunk in points {
        let rows: Vec<Row> = evaluate_in_phase(plan, &chunk, plan.rtol, stop);
        kirchhoff_sweep::progress::check(stop)?;
        let table = rows_table(&rows);
        if batches.is_empty() {
            // (the units, and so the metadata, are those of the first batch)
            schema = table.arrow_schema(metadata);
        }
        batches.push(record_batch(table, &schema)?);
    }
    Ok(PyTable::new(schema, batches))
}

/// A spec: TOML text with the name it is reported under (in error locations and in the
/// tables' ``spec_path`` metadata). The keys are those of the command line's spec files
/// (README, "Writing a sweep spec").
#[pyclass(name = "Spec", module = "kirchhoff", frozen)]
pub struct PySpec {
    spec: SpecFile,
}

#[pymethods]
impl PySpec {
    /// Parses TOML ``text``; errors are ``ValueError`` with ``name:line:column: key `k`:``.
    #[new]
    #[pyo3(signature = (text, name = "<string>"))]
    fn new(text: String, name: &str) -> PyResult<Self> {
        let spec = SpecFile::parse(&PathBuf::from(name), text).map_err(sweep_error)?;
        Ok(Self { spec })
    }

    /// Reads and parses the spec file at ``path``.
    #[staticmethod]
    fn read(path: PathBuf) -> PyResult<Self> {
        let spec = SpecFile::read(&path).map_err(sweep_error)?;
        Ok(Self { spec })
    }

    /// The paper's eleven-zone diagram, the default of ``zones()``
    /// (``sweeps/zones.toml``).
    #[staticmethod]
    fn paper() -> Self {
        Self {
            spec: paper::zones_spec(),
        }
    }

    /// The TOML text.
    #[getter]
    fn text(&self) -> &str {
        &self.spec.text
    }

    /// The name or path it was read from.
    #[getter]
    fn path(&self) -> String {
        self.spec.path.display().to_string()
    }

    fn __repr__(&self) -> String {
        format!("kirchhoff.Spec(path={:?})", self.path())
    }
}

/// A spec argument: a `Spec`, a dict of the spec file's tables, a path (str or
/// os.PathLike) or None for `default`.
pub(crate) fn spec_arg(
    spec: Option<&Bound<'_, PyAny>>,
    default: impl FnOnce() -> PyResult<SpecFile>,
) -> PyResult<SpecFile> {
    let Some(spec) = spec else {
        return default();
    };
    if let Ok(s) = spec.cast::<PySpec>() {
        return Ok(s.get().spec.clone());
    }
    if let Ok(d) = spec.cast::<PyDict>() {
        return spec_from_dict(d);
    }
    let path: PathBuf = spec.extract().map_err(|_| {
        value_error(
            "spec: expected a kirchhoff.Spec, a path (str or os.PathLike), a dict of the spec's tables or None",
        )
    })?;
    SpecFile::read(&path).map_err(sweep_error)
}

/// The spec of a call that takes a spec or keywords: `spec`, or the spec the keywords
/// `given` spell over the paper's zone spec ([`keyword_spec`]), or `default` when
/// neither is given; both is a `ValueError` naming the first keyword.
pub(crate) fn spec_or_keywords<'py>(
    spec: Option<&Bound<'py, PyAny>>,
    given: Vec<(&'static str, Option<Bound<'py, PyAny>>)>,
    default: impl FnOnce() -> PyResult<SpecFile>,
) -> PyResult<SpecFile> {
    let first = given.iter().find(|(_, v)| v.is_some()).map(|(k, _)| *k);
    match (spec, first) {
        (Some(_), Some(k)) => Err(value_error(format!(
            "{k}: give a spec or keyword arguments (body=, ratio=, …), not both"
        ))),
        (None, Some(_)) => keyword_spec(given),
        (spec, None) => spec_arg(spec, default),
    }
}

/// The zone diagram of one body: the sweep, the boundaries, the zones.
#[pyclass(name = "ZoneMap", module = "kirchhoff", frozen)]
pub struct PyZoneMap {
    /// The zones and fine windows (``zones.parquet``).
    #[pyo3(get)]
    zones: Py<PyTable>,
    /// Every existence limit, transition and stability boundary
    /// (``zone-boundaries.parquet``).
    #[pyo3(get)]
    boundaries: Py<PyTable>,
    /// The sweep, one row per (mode, ``r``) point (``stability.parquet``).
    #[pyo3(get)]
    stability: Py<PyTable>,
    /// What the zone finder noticed and did not act on (the command line's
    /// ``warning:`` lines).
    #[pyo3(get)]
    warnings: Vec<String>,
}

#[pymethods]
impl PyZoneMap {
    fn __repr__(&self) -> String {
        format!(
            "kirchhoff.ZoneMap({} zones and windows, {} boundaries, {} points, {} warnings)",
            self.zones.get().rows(),
            self.boundaries.get().rows(),
            self.stability.get().rows(),
            self.warnings.len()
        )
    }
}

/// The stability diagram of ``kirchhoff zones``: every mode of the spec's body sampled
/// over its existence range, every change of stability (``Tr C = 3`` or ``−1``) located
/// by root finding, the zones numbered in order of ``r = P·P/E``.
///
/// ``spec``: a ``Spec``, a path to a spec file, a dict of its tables
/// (``{"body": {...}, "ratio": {...}}``), or ``None`` for the paper's diagram. Or,
/// instead of ``spec``, the spec's keys as keyword arguments: ``body`` (a ``Body`` or
/// the ``[body]`` table as a dict), ``ratio``, ``tolerances`` (dicts of those tables),
/// ``modes`` (``"all"`` or a list of names), ``energy``, ``name``; each key left out is
/// the paper's zone spec's (``sweeps/zones.toml``: ``ratio = {"existence": 400,
/// "end_points": 400, "end_min": 1e-10}`` …). The keywords are written out as that
/// spec file's TOML (the tables' ``spec`` metadata) and read by the command line's
/// parser, so ``zones(body=b)`` gives bitwise the tables of ``zones(spec)`` for the
/// spec file with that ``[body]``. ``threads``: the size of the thread pool (0 = all
/// cores). ``min_width``: intervals narrower than this in ``r`` are fine windows
/// (default: the spec's ``[zones]`` rule, ``min_width`` or ``min_width_rel``, else 1 %
/// of the narrowest existence range present). The tables are those ``kirchhoff zones``
/// writes, bitwise. Ctrl-C stops the work between batches (``KeyboardInterrupt``).
#[pyfunction]
#[pyo3(signature = (spec = None, threads = 0, min_width = None, *, body = None, ratio = None, modes = None, energy = None, tolerances = None, name = None))]
#[allow(clippy::too_many_arguments)] // (the Python signature)
pub fn zones<'py>(
    py: Python<'py>,
    spec: Option<&Bound<'py, PyAny>>,
    threads: usize,
    min_width: Option<f64>,
    body: Option<Bound<'py, PyAny>>,
    ratio: Option<Bound<'py, PyAny>>,
    modes: Option<Bound<'py, PyAny>>,
    energy: Option<Bound<'py, PyAny>>,
    tolerances: Option<Bound<'py, PyAny>>,
    name: Option<Bound<'py, PyAny>>,
) -> PyResult<PyZoneMap> {
    let given = vec![
        ("body", body),
        ("ratio", ratio),
        ("modes", modes),
        ("energy", energy),
        ("tolerances", tolerances),
        ("name", name),
    ];
    let spec = spec_or_keywords(spec, given, || Ok(paper::zones_spec()))?;
    let plan = Plan::from_spec(&spec, None).map_err(sweep_error)?;
    let spec_min_width = check_zone_plan(&spec, &plan).map_err(sweep_error)?;
    let min_width = match min_width {
        None => spec_min_width,
        Some(w) if w.is_finite() && w >= 0.0 => kirchhoff_sweep::zones::WindowRule::Absolute(w),
        Some(w) => {
            return Err(value_error(format!(
                "min_width: must be a finite number >= 0, got {w}"
            )));
        }
    };
    let (stability, boundaries, zones, warnings) = run(py, threads, |stop| {
        let ms = plan.bodies[0].body.solid_mass();
        let mut meta = plan_metadata(&spec, &plan);
        meta.push(min_width.metadata());
        // the rows become record batches as they are computed (the batches of
        // `kirchhoff zones`' streamed stability.parquet)
        let mut schema = rows_table(&[]).arrow_schema(&meta);
        let mut batches = vec![];
        let map = zone_map_streaming(&plan, min_width, stop, |rows| {
            let t = rows_table(&rows);
            if batches.is_empty() {
                schema = t.arrow_schema(&meta);
            }
            batches.push(record_batch(t, &schema)?);
            Ok(())
        })?;
        let table = |t| PyTable::from_table(t, &meta);
        let warnings = map.warnings.iter().map(ToString::to_string).collect();
        Ok((
            PyTable::new(schema, batches),
            table(boundaries_table(&map, ms))?,
            table(zones_table(&map, ms))?,
            warnings,
        ))
    })?;
    Ok(PyZoneMap {
        zones: Py::new(py, zones)?,
        boundaries: Py::new(py, boundaries)?,
        stability: Py::new(py, stability)?,
        warnings,
    })
}

/// The Floquet sweep of ``kirchhoff sweep``: every body, mode and ratio of the spec's
/// grid, one row per point, in the spec's order (the ``stability.parquet`` schema, the
/// numbers bitwise those of the command line). ``spec``: a ``Spec``, a path or a dict of
/// the spec's tables (``{"body": {...}, "ratio": {"values": [...]}}``);
/// ``threads``: the size of the thread pool (0 = all cores). Ctrl-C stops the work
/// between batches (``KeyboardInterrupt``).
#[pyfunction]
#[pyo3(signature = (spec, threads = 0))]
pub fn sweep(py: Python<'_>, spec: &Bound<'_, PyAny>, threads: usize) -> PyResult<PyTable> {
    let spec = spec_arg(Some(spec), || unreachable!("spec is given"))?;
    let plan = Plan::from_spec(&spec, None).map_err(sweep_error)?;
    if plan.point_count() == 0 {
        return Err(sweep_error(spec.error_at(
            None,
            "modes",
            "no points: none of the modes exists for the body (an empty existence range)",
        )));
    }
    let meta = plan_metadata(&spec, &plan);
    run(py, threads, |stop| {
        stability_table(&plan, plan.point_chunks(BATCH_ROWS), &meta, stop)
    })
}
