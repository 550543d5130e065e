//! `EnsembleSpec` and `ensemble`: families of initial conditions on the constraint
//! manifold integrated in parallel, the table of `kirchhoff ensemble`.

use crate::engine::run;
use crate::errors::{sweep_error, value_error};
use crate::table::PyTable;
use kirchhoff_dynamics::Body;
use kirchhoff_sweep::ensemble::{EnsembleSpec, ensemble_metadata, parse_spec, plan, run_members};
use kirchhoff_sweep::progress::check;
use kirchhoff_sweep::provenance::base_metadata;
use kirchhoff_sweep::schema::ensemble_table;
use kirchhoff_sweep::spec::read_spec;
use pyo3::prelude::*;
use std::path::PathBuf;

/// An ensemble spec (TOML, the keys of ``kirchhoff ensemble`` specs: ``t_end``,
/// ``rtol``, ``samples``, ``lyapunov…``, ``[body]``, ``[targets]`` with ``p_dot_p``,
/// ``energy``, ``l_dot_p``, and ``[[member]]`` entries whose ``p``/``l`` mark unknowns
/// with ``?``, ``+?``, ``-?``), with the name it is reported under. Parsed and checked on
/// construction: errors are ``ValueError`` with ``name:line:column: key `k`:``.
#[pyclass(name = "EnsembleSpec", module = "kirchhoff", frozen)]
pub struct PyEnsembleSpec {
    path: PathBuf,
    text: String,
    spec: EnsembleSpec,
    body: Body,
    name: String,
}

impl PyEnsembleSpec {
    fn parse(path: PathBuf, text: String) -> PyResult<Self> {
        let spec = parse_spec(&path, &text).map_err(sweep_error)?;
        spec.validate(&path, &text).map_err(sweep_error)?;
        let body = spec.body(&path, &text).map_err(sweep_error)?;
        let name = spec.output_name(&path, &text).map_err(sweep_error)?;
        Ok(Self {
            path,
            text,
            spec,
            body,
            name,
        })
    }
}

#[pymethods]
impl PyEnsembleSpec {
    /// Parses TOML ``text`` reported under ``name``.
    #[new]
    #[pyo3(signature = (text, name = "<string>"))]
    fn new(text: String, name: &str) -> PyResult<Self> {
        Self::parse(PathBuf::from(name), text)
    }

    /// Reads and parses the ensemble spec file at ``path``.
    #[staticmethod]
    fn read(path: PathBuf) -> PyResult<Self> {
        let text = read_spec(&path).map_err(sweep_error)?;
        Self::parse(path, text)
    }

    /// The TOML text.
    #[getter]
    fn text(&self) -> &str {
        &self.text
    }

    /// The name or path it was read from.
    #[getter]
    fn path(&self) -> String {
        self.path.display().to_string()
    }

    /// The output stem (``name``, else the file's stem): what the command line names
    /// its table ``NAME.parquet`` after.
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    fn __repr__(&self) -> String {
        format!(
            "kirchhoff.EnsembleSpec(path={:?}, name={:?})",
            self.path(),
            self.name
        )
    }
}

/// The ensemble of ``kirchhoff ensemble``: every member of the spec (its initial
/// condition solved on the manifold of the targets ``P·P``, ``E``, ``L·P``), integrated
/// to ``t_end`` and sampled, with its largest Lyapunov exponent; members run in parallel
/// on a pool of ``threads`` threads (0 = all cores), rows in the spec's order whatever
/// the count.
///
/// ``spec``: an ``EnsembleSpec`` or a path. Returns the long ``Table`` the command line
/// writes (``NAME.parquet``, bitwise): one row per sample of every member, columns
/// ``trajectory`` (member index), ``label``, ``status``, ``error``, ``t``, ``p_a`` …
/// ``l_c``, the invariants, ``lambda_max``, ``lambda_spread`` and the members' drifts; a
/// member whose targets cannot be reached is one row with ``status = "failed"``. Ctrl-C
/// stops the work between members (``KeyboardInterrupt``).
#[pyfunction]
#[pyo3(signature = (spec, threads = 0))]
pub fn ensemble(py: Python<'_>, spec: &Bound<'_, PyAny>, threads: usize) -> PyResult<PyTable> {
    let owned;
    let s: &PyEnsembleSpec = if let Ok(s) = spec.cast::<PyEnsembleSpec>() {
        s.get()
    } else {
        let path: PathBuf = spec.extract().map_err(|_| {
            value_error("spec: expected a kirchhoff.EnsembleSpec or a path (str or os.PathLike)")
        })?;
        owned = PyEnsembleSpec::read(path)?;
        &owned
    };
    let planned = plan(&s.path, &s.text, &s.spec, &s.body).map_err(sweep_error)?;
    run(py, threads, |stop| {
        let results = run_members(&s.body, &s.spec, &planned, stop);
        check(stop)?;
        let mut meta = base_metadata();
        meta.extend(ensemble_metadata(
            &s.path, &s.text, &s.spec, &s.body, &results,
        ));
        PyTable::from_table(ensemble_table(&s.body, &results), &meta)
    })
}
