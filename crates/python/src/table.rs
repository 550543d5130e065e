//! `Table`: record batches handed to pyarrow, polars, DuckDB and anything else that reads
//! the Arrow PyCapsule interface (`__arrow_c_stream__`): the consumer takes the buffers
//! as they are, no copy is made.

use arrow_array::cast::AsArray;
use arrow_array::ffi_stream::FFI_ArrowArrayStream;
use arrow_array::types::{Float64Type, Int64Type};
use arrow_array::{Array, RecordBatch, RecordBatchIterator};
use arrow_schema::DataType;
use arrow_schema::SchemaRef;
use kirchhoff_sweep::SweepError;
use kirchhoff_sweep::schema::check_finite;
use kirchhoff_sweep::table::Table;
use pyo3::exceptions::PyImportError;
use pyo3::prelude::*;
use pyo3::types::PyCapsule;
use std::collections::BTreeMap;

/// An Arrow table computed by the engine: the columns of the command line's Parquet
/// table of the same name, the provenance (``tool_version``, ``git_commit``,
/// ``created``, the spec, the bodies, the tolerances, ``units``) in the schema metadata.
///
/// Read it with ``pyarrow.table(t)``, ``polars.DataFrame(t)`` or
/// ``duckdb.sql("SELECT … FROM t")``: they take its buffers through the Arrow PyCapsule
/// interface without copying them. ``t.to_pandas()`` and ``t.to_polars()`` do the
/// conversion for you; pandas ≥ 3 also reads it as ``pandas.DataFrame.from_arrow(t)``
/// (``pandas.DataFrame(t)`` does not: pandas' constructor ignores the interface).
#[pyclass(name = "Table", module = "kirchhoff", frozen)]
pub struct PyTable {
    schema: SchemaRef,
    batches: Vec<RecordBatch>,
}

impl PyTable {
    /// A table of `batches` (each of `schema`).
    pub fn new(schema: SchemaRef, batches: Vec<RecordBatch>) -> Self {
        Self { schema, batches }
    }

    /// One engine table with `metadata`, its number columns moved into Arrow buffers.
    pub fn from_table(table: Table, metadata: &[(String, String)]) -> Result<Self, SweepError> {
        let schema = table.arrow_schema(metadata);
        let batch = record_batch(table, &schema)?;
        Ok(Self::new(schema, vec![batch]))
    }

    /// The number of rows.
    pub fn rows(&self) -> usize {
        self.batches.iter().map(RecordBatch::num_rows).sum()
    }

    /// Row `row` of column `col` as text (`null` for a null).
    fn cell(&self, col: usize, mut row: usize) -> String {
        let Some(batch) = self.batches.iter().find(|b| {
            let inside = row < b.num_rows();
            if !inside {
                row -= b.num_rows();
            }
            inside
        }) else {
            return String::new();
        };
        let a = batch.column(col);
        if a.is_null(row) {
            return "null".into();
        }
        match a.data_type() {
            DataType::Float64 => {
                let v = a.as_primitive::<Float64Type>().value(row);
                if v == 0.0 || (1e-4..1e7).contains(&v.abs()) || !v.is_finite() {
                    format!("{v:.6}")
                } else {
                    format!("{v:.6e}")
                }
            }
            DataType::Int64 => a.as_primitive::<Int64Type>().value(row).to_string(),
            DataType::Utf8 => a.as_string::<i32>().value(row).to_string(),
            DataType::Boolean => a.as_boolean().value(row).to_string(),
            // a list of mode names: comma separated, the empty list as the reports show it
            DataType::List(_) => {
                let items = a.as_list::<i32>().value(row);
                let items = items.as_string::<i32>();
                if items.is_empty() {
                    "none".into()
                } else {
                    let v: Vec<&str> = items.iter().map(|s| s.unwrap_or("null")).collect();
                    v.join(",")
                }
            }
            other => format!("<{other}>"),
        }
    }

    /// The table as aligned text: every row up to 20, else the first and last 10.
    fn text(&self) -> String {
        let n = self.rows();
        let shown: Vec<Option<usize>> = if n <= 20 {
            (0..n).map(Some).collect()
        } else {
            (0..10)
                .map(Some)
                .chain([None])
                .chain((n - 10..n).map(Some))
                .collect()
        };
        let columns: Vec<Vec<String>> = self
            .schema
            .fields()
            .iter()
            .enumerate()
            .map(|(c, f)| {
                std::iter::once(f.name().clone())
                    .chain(
                        shown
                            .iter()
                            .map(|r| r.map_or("…".into(), |r| self.cell(c, r))),
                    )
                    .collect()
            })
            .collect();
        let widths: Vec<usize> = columns
            .iter()
            .map(|c| c.iter().map(|s| s.chars().count()).max().unwrap_or(0))
            .collect();
        let mut out = format!("kirchhoff.Table: {n} rows × {} columns\n", columns.len());
        for line in 0..=shown.len() {
            let cells: Vec<String> = columns
                .iter()
                .zip(&widths)
                .map(|(c, &w)| format!("{:<w$}", c[line]))
                .collect();
            out.push_str(cells.join("  ").trim_end());
            out.push('\n');
        }
        out
    }
}

/// An engine table as a record batch of `schema`, held to the rule the Parquet sink
/// enforces: every float finite or null ([`check_finite`]).
pub fn record_batch(table: Table, schema: &SchemaRef) -> Result<RecordBatch, SweepError> {
    check_finite(&table)?;
    table
        .into_record_batch(schema)
        .map_err(|e| SweepError::Internal(format!("building an Arrow batch: {e}")))
}

/// Imports `module` for `Table.method()`: a missing module is an `ImportError` that says
/// which method needs it and what to `pip install`.
fn optional_import<'py>(
    py: Python<'py>,
    module: &str,
    method: &str,
    install: &str,
) -> PyResult<Bound<'py, PyModule>> {
    py.import(module).map_err(|e| {
        if e.is_instance_of::<PyImportError>(py) {
            let err = PyImportError::new_err(format!(
                "Table.{method}() needs {module}, which cannot be imported ({}): \
                 pip install {install}",
                e.value(py)
            ));
            err.set_cause(py, Some(e));
            err
        } else {
            e
        }
    })
}

#[pymethods]
impl PyTable {
    /// The Arrow PyCapsule stream of the record batches (a capsule named
    /// ``arrow_array_stream``). ``requested_schema`` is accepted and ignored: the table
    /// comes in its own schema, which consumers may cast.
    #[pyo3(signature = (requested_schema = None))]
    fn __arrow_c_stream__<'py>(
        &self,
        py: Python<'py>,
        requested_schema: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyCapsule>> {
        let _ = requested_schema;
        // cloning a batch clones the references to its buffers, not the data
        let reader = RecordBatchIterator::new(
            self.batches.clone().into_iter().map(Ok),
            self.schema.clone(),
        );
        let stream = FFI_ArrowArrayStream::new(Box::new(reader));
        PyCapsule::new_with_value(py, stream, c"arrow_array_stream")
    }

    /// The table as a ``pandas.DataFrame`` (through ``pyarrow.table(self).to_pandas()``;
    /// the same as ``pandas.DataFrame.from_arrow(self)`` in pandas ≥ 3). pandas and
    /// pyarrow are imported only now: without them this raises ``ImportError`` saying
    /// what to install.
    fn to_pandas<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        optional_import(py, "pandas", "to_pandas", "pandas pyarrow")?;
        optional_import(py, "pyarrow", "to_pandas", "pandas pyarrow")?
            .call_method1("table", (slf,))?
            .call_method0("to_pandas")
    }

    /// The table as a ``polars.DataFrame`` (``polars.DataFrame(self)``: polars takes the
    /// buffers without a copy). polars is imported only now: without it this raises
    /// ``ImportError`` saying what to install.
    fn to_polars<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        optional_import(slf.py(), "polars", "to_polars", "polars")?
            .getattr("DataFrame")?
            .call1((slf,))
    }

    /// The number of rows.
    #[getter]
    fn num_rows(&self) -> usize {
        self.rows()
    }

    /// The number of columns.
    #[getter]
    fn num_columns(&self) -> usize {
        self.schema.fields().len()
    }

    /// The column names, in order.
    #[getter]
    fn column_names(&self) -> Vec<String> {
        self.schema
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect()
    }

    /// The schema metadata: the provenance the command line writes into its Parquet
    /// files, ``units`` (JSON ``{column: unit}``) among it.
    #[getter]
    fn metadata(&self) -> BTreeMap<String, String> {
        self.schema
            .metadata()
            .iter()
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect()
    }

    /// The rows as aligned text (all up to 20, else the first and last 10).
    fn __str__(&self) -> String {
        self.text()
    }

    fn __len__(&self) -> usize {
        self.rows()
    }

    fn __repr__(&self) -> String {
        format!(
            "kirchhoff.Table({} rows × {} columns: {})",
            self.rows(),
            self.num_columns(),
            self.column_names().join(", ")
        )
    }
}
