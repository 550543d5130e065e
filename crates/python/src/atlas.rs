//! `atlas`: the stability atlas of `kirchhoff atlas` in memory — every body's zone map,
//! bodies in the command line's fixed blocks on the rayon pool, each block's tables
//! moved into Arrow record batches as it is done; then the families' boundary curves.
//! The five tables are the command line's Parquet files (`atlas-bodies`, `atlas-zones`,
//! `atlas-boundaries`, `atlas-curves`, `atlas-events`), with their provenance.

use crate::engine::{run, spec_or_keywords};
use crate::errors::sweep_error;
use crate::table::{PyTable, record_batch};
use arrow_array::RecordBatch;
use arrow_schema::SchemaRef;
use kirchhoff_sweep::atlas::curves::{curves_table, events_table};
use kirchhoff_sweep::atlas::{AtlasPlan, atlas_blocks, atlas_curves, block_tables};
use kirchhoff_sweep::provenance::plan_metadata;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::collections::BTreeMap;

/// A stability atlas: the zone diagram of every body of a grid over shape and density
/// (or over diagonal tensors) and of 1-parameter families through the spec's base body,
/// as the five tables ``kirchhoff atlas`` writes.
#[pyclass(name = "Atlas", module = "kirchhoff", frozen)]
pub struct PyAtlas {
    /// One row per body, in index order: its parameters, tensors, counts, zone
    /// sequence and structure class (``atlas-bodies.parquet``).
    #[pyo3(get)]
    bodies: Py<PyTable>,
    /// Every body's zones and fine windows, the body's columns in front
    /// (``atlas-zones.parquet``).
    #[pyo3(get)]
    zones: Py<PyTable>,
    /// Every body's existence limits, transitions and stability boundaries
    /// (``atlas-boundaries.parquet``).
    #[pyo3(get)]
    boundaries: Py<PyTable>,
    /// The boundary curves of the families with ``curves = true``, one row per traced
    /// point (``atlas-curves.parquet``; no rows with ``curves=False``).
    #[pyo3(get)]
    curves: Py<PyTable>,
    /// The codimension-2 events on those curves (``atlas-events.parquet``).
    #[pyo3(get)]
    events: Py<PyTable>,
    /// Structure class id → its canonical zone sequence, for every class present.
    #[pyo3(get)]
    classes: BTreeMap<String, String>,
    /// What the command line prints as ``warning:`` lines (``body N: …``,
    /// ``family NAME: …``).
    #[pyo3(get)]
    warnings: Vec<String>,
    /// What it prints as ``note:`` lines (``family NAME: …``).
    #[pyo3(get)]
    notes: Vec<String>,
}

#[pymethods]
impl PyAtlas {
    fn __repr__(&self) -> String {
        format!(
            "kirchhoff.Atlas({} bodies, {} structure classes, {} zone rows, {} boundary rows, \
             {} curve points, {} events, {} warnings)",
            self.bodies.get().rows(),
            self.classes.len(),
            self.zones.get().rows(),
            self.boundaries.get().rows(),
            self.curves.get().rows(),
            self.events.get().rows(),
            self.warnings.len()
        )
    }
}

/// The stability atlas of ``kirchhoff atlas SPEC``: for every body of the spec's
/// ``[atlas]`` grid and families, the zone diagram of ``kirchhoff zones`` on that body
/// alone (modes ``T_a … F_ac``, ``r = P·P/E``, stable iff ``−1 ≤ Tr C ≤ 3``), and, for
/// the families with ``curves = true``, their stability boundaries traced through the
/// stations as curves in ``(p, r)`` with the codimension-2 events on them.
///
/// ``spec``: a ``Spec``, a path to a spec file with an ``[atlas]`` table (e.g.
/// ``sweeps/atlas.toml``) or a dict of its tables. Or, instead of ``spec``, keyword
/// arguments: the ``[atlas]`` table's keys ``b_over_a``, ``c_over_b``,
/// ``density_ratio`` (each a number or a grid dict such as ``{"linspace": [0.1, 0.9,
/// 9]}``), ``tensors`` and ``families`` (``{"density": {"param": "density_ratio",
/// "logspace": [0.5, 2.0, 3]}}``), and the base spec's ``body`` (a ``Body`` or a dict),
/// ``ratio``, ``tolerances``, ``modes``, ``energy``, ``name`` as for ``zones()``
/// (left out: the paper's zone spec's); written out as that spec file's TOML and read
/// by the command line's parser, so the tables are bitwise those of the spec file.
/// ``threads``: the size of the thread pool (0 = all cores); the
/// tables do not depend on it. ``curves``: trace the families' curves (``False``: the
/// ``curves`` and ``events`` tables have their columns and no rows). The tables are those
/// the command line writes, bitwise, with its provenance in the schema metadata (less the
/// output folder's ``run_id``). Ctrl-C stops the work between blocks of bodies and inside
/// the continuation (``KeyboardInterrupt``); a bad spec raises ``ValueError`` naming the
/// file, line, column and key.
#[pyfunction]
#[pyo3(signature = (spec = None, threads = 0, curves = true, *, b_over_a = None, c_over_b = None, density_ratio = None, tensors = None, families = None, body = None, ratio = None, modes = None, energy = None, tolerances = None, name = None))]
#[allow(clippy::too_many_arguments)] // (the Python signature)
pub fn atlas<'py>(
    py: Python<'py>,
    spec: Option<&Bound<'py, PyAny>>,
    threads: usize,
    curves: bool,
    b_over_a: Option<Bound<'py, PyAny>>,
    c_over_b: Option<Bound<'py, PyAny>>,
    density_ratio: Option<Bound<'py, PyAny>>,
    tensors: Option<Bound<'py, PyAny>>,
    families: Option<Bound<'py, PyAny>>,
    body: Option<Bound<'py, PyAny>>,
    ratio: Option<Bound<'py, PyAny>>,
    modes: Option<Bound<'py, PyAny>>,
    energy: Option<Bound<'py, PyAny>>,
    tolerances: Option<Bound<'py, PyAny>>,
    name: Option<Bound<'py, PyAny>>,
) -> PyResult<PyAtlas> {
    // the [atlas] table of the keywords given
    let table = PyDict::new(py);
    for (k, v) in [
        ("b_over_a", b_over_a),
        ("c_over_b", c_over_b),
        ("density_ratio", density_ratio),
        ("tensors", tensors),
        ("families", families),
    ] {
        if let Some(v) = v {
            table.set_item(k, v)?;
        }
    }
    let atlas_table = (!table.is_empty()).then(|| table.into_any());
    let given = vec![
        ("atlas", atlas_table),
        ("body", body),
        ("ratio", ratio),
        ("modes", modes),
        ("energy", energy),
        ("tolerances", tolerances),
        ("name", name),
    ];
    let spec = spec_or_keywords(spec, given, || {
        Err(crate::errors::value_error(
            "spec: missing: give a spec (a Spec, a path or a dict) or the [atlas] table's keys \
             (b_over_a=, c_over_b=, density_ratio=, tensors=, families=)",
        ))
    })?;
    let plan = AtlasPlan::from_spec(&spec, None).map_err(sweep_error)?;
    // the command line's metadata (commands/atlas.rs), less the output folder's run_id
    let mut meta = plan_metadata(&spec, &plan.template);
    meta.push(plan.rule.metadata());
    meta.push(("atlas_bodies".into(), plan.len().to_string()));
    let (tables, summary, traced) = run(py, threads, |stop| {
        // the schemas (and so the units in the metadata) of the first block, as the
        // Parquet sink takes them
        let mut schemas: Option<[SchemaRef; 3]> = None;
        let mut batches: [Vec<RecordBatch>; 3] = Default::default();
        let summary = atlas_blocks(&plan, 0..plan.len(), stop, |block| {
            let s = schemas.get_or_insert_with(|| block.each_ref().map(|t| t.arrow_schema(&meta)));
            for ((t, s), b) in block.into_iter().zip(s.iter()).zip(&mut batches) {
                b.push(record_batch(t, s)?);
            }
            Ok(())
        })?;
        let schemas =
            schemas.unwrap_or_else(|| block_tables(&[]).each_ref().map(|t| t.arrow_schema(&meta)));
        let traced = if curves {
            atlas_curves(&plan, stop)?
        } else {
            vec![]
        };
        let [bodies, zones, boundaries] = batches;
        let [sb, sz, sd] = schemas;
        let tables = [
            PyTable::new(sb, bodies),
            PyTable::new(sz, zones),
            PyTable::new(sd, boundaries),
            PyTable::from_table(curves_table(&traced), &meta)?,
            PyTable::from_table(events_table(&traced), &meta)?,
        ];
        Ok((tables, summary, traced))
    })?;
    let mut warnings = summary.warnings;
    let mut notes = vec![];
    for (name, fc) in &traced {
        notes.extend(fc.notes.iter().map(|n| format!("family {name}: {n}")));
        warnings.extend(fc.warnings.iter().map(|w| format!("family {name}: {w}")));
    }
    let [bodies, zones, boundaries, curves, events] = tables.map(|t| Py::new(py, t));
    Ok(PyAtlas {
        bodies: bodies?,
        zones: zones?,
        boundaries: boundaries?,
        curves: curves?,
        events: events?,
        classes: summary.classes,
        warnings,
        notes,
    })
}
