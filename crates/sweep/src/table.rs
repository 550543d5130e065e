//! Column tables written as Parquet (ZSTD, `snake_case` columns, provenance and units in
//! the file's key-value metadata), always to a temporary file in the destination folder
//! that is renamed into place on success: an interrupted run never leaves a truncated
//! table.

use crate::error::{Result, SweepError, usage};
use std::fs::File;
use std::path::{Path, PathBuf};

/// One column's data.
#[derive(Clone, Debug, PartialEq)]
pub enum Column {
    /// Non-null floats.
    F64(Vec<f64>),
    /// Nullable floats.
    OptF64(Vec<Option<f64>>),
    /// Non-null 64-bit integers.
    I64(Vec<i64>),
    /// Nullable 64-bit integers.
    OptI64(Vec<Option<i64>>),
    /// Non-null strings.
    Str(Vec<String>),
    /// Nullable strings.
    OptStr(Vec<Option<String>>),
    /// Non-null booleans.
    Bool(Vec<bool>),
    /// Non-null lists of strings (each possibly empty: a list of no modes), written as
    /// Arrow `List(Utf8)` (Parquet `LIST` of `UTF8`).
    StrList(Vec<Vec<String>>),
    /// Strings from a few distinct values (mode names, statuses), as indices into
    /// `names` (`u32::MAX` = null, allowed only if `nullable`); written as ordinary
    /// strings, built without a string per row.
    Cat {
        /// The distinct values.
        names: Vec<String>,
        /// Per row: index into `names`, or `u32::MAX` for null.
        codes: Vec<u32>,
        /// Whether the column is nullable.
        nullable: bool,
    },
}

impl Column {
    /// A [`Column::Cat`] from per-row values (`None` = null, allowed if `nullable`).
    pub fn categories<'a>(values: impl Iterator<Item = Option<&'a str>>, nullable: bool) -> Self {
        let mut names: Vec<String> = Vec::new();
        let codes = values
            .map(|v| match v {
                None => u32::MAX,
                Some(v) => match names.iter().position(|n| n == v) {
                    Some(i) => i as u32,
                    None => {
                        names.push(v.to_string());
                        (names.len() - 1) as u32
                    }
                },
            })
            .collect();
        Column::Cat {
            names,
            codes,
            nullable,
        }
    }
}

impl Column {
    /// Number of rows.
    pub fn len(&self) -> usize {
        match self {
            Column::F64(v) => v.len(),
            Column::OptF64(v) => v.len(),
            Column::I64(v) => v.len(),
            Column::OptI64(v) => v.len(),
            Column::Str(v) => v.len(),
            Column::OptStr(v) => v.len(),
            Column::Bool(v) => v.len(),
            Column::StrList(v) => v.len(),
            Column::Cat { codes, .. } => codes.len(),
        }
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A named column with its unit (empty for dimensionless or none).
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    /// `snake_case` name.
    pub name: String,
    /// Unit or meaning, recorded in the metadata key `units`.
    pub unit: String,
    /// The data.
    pub data: Column,
}

/// A table: columns of equal length.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    /// The columns in output order.
    pub fields: Vec<Field>,
}

impl Table {
    /// Appends a column.
    pub fn push(&mut self, name: &str, unit: &str, data: Column) -> &mut Self {
        self.fields.push(Field {
            name: name.into(),
            unit: unit.into(),
            data,
        });
        self
    }

    /// Number of rows (0 for no columns).
    pub fn rows(&self) -> usize {
        self.fields.first().map_or(0, |f| f.data.len())
    }

    /// The units as a JSON object `{column: unit}`.
    pub fn units_json(&self) -> String {
        let map: serde_json::Map<String, serde_json::Value> = self
            .fields
            .iter()
            .map(|f| (f.name.clone(), serde_json::Value::String(f.unit.clone())))
            .collect();
        serde_json::Value::Object(map).to_string()
    }
}

/// The temporary sibling of `path` a table is first written to:
/// `.kirchhoff-tmp-PID-HASH`, short whatever the length of the name (a legal 255-byte
/// name stays writable), and recognised as debris by [`crate::output`] once the run is
/// gone.
pub fn temp_path(path: &Path) -> PathBuf {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    path.file_name().hash(&mut h);
    path.with_file_name(format!(
        "{}{}-{:016x}",
        crate::output::TEMP_PREFIX,
        std::process::id(),
        h.finish()
    ))
}

/// Checks up front that a table can be written at `path` (its folder exists and is
/// writable), so that bad output paths fail before any work. Creates nothing.
pub fn check_writable(path: &Path, arg: &str) -> Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if path.file_name().is_none() || path.is_dir() {
        return Err(usage(format!(
            "{arg}: '{}' is not a file path",
            path.display()
        )));
    }
    let meta = std::fs::metadata(&dir)
        .map_err(|_| usage(format!("{arg}: folder '{}' does not exist", dir.display())))?;
    if !meta.is_dir() || meta.permissions().readonly() {
        return Err(usage(format!(
            "{arg}: folder '{}' is not writable",
            dir.display()
        )));
    }
    // permissions() does not see every case (e.g. root-owned dirs for another user):
    // probe with a temporary file that is removed at once.
    let probe = dir.join(format!(".kirchhoff-probe-{}", std::process::id()));
    match File::create(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(usage(format!(
            "{arg}: folder '{}' is not writable ({e})",
            dir.display()
        ))),
    }
}

/// `metadata` with the key [`SCHEMA_VERSION_KEY`](crate::schema::SCHEMA_VERSION_KEY) set to
/// [`SCHEMA_VERSION`](crate::schema::SCHEMA_VERSION) unless it has the key already (a merge
/// of parts keeps the version they were written with): the metadata of every table
/// written or handed over.
pub fn with_schema_version(metadata: &[(String, String)]) -> Vec<(String, String)> {
    use crate::schema::{SCHEMA_VERSION, SCHEMA_VERSION_KEY};
    let mut kv = metadata.to_vec();
    if !kv.iter().any(|(k, _)| k == SCHEMA_VERSION_KEY) {
        kv.push((SCHEMA_VERSION_KEY.into(), SCHEMA_VERSION.to_string()));
    }
    kv
}

/// The Arrow form of tables (feature `arrow`, part of `parquet`): the columns' Arrow types
/// and record batches with the provenance in the schema metadata, for callers that hand
/// tables over in memory (the Python module) rather than as files.
#[cfg(feature = "arrow")]
mod arrow {
    use super::*;
    use arrow_array::builder::{ListBuilder, StringBuilder};
    use arrow_array::{ArrayRef, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray};
    use arrow_schema::{ArrowError, DataType, Field as AField, Schema, SchemaRef};
    use std::collections::HashMap;
    use std::sync::Arc;

    impl Column {
        /// The Arrow type and nullability the column is written with (categories as
        /// plain strings, as in the Parquet files).
        pub fn arrow_type(&self) -> (DataType, bool) {
            match self {
                Column::F64(_) => (DataType::Float64, false),
                Column::OptF64(_) => (DataType::Float64, true),
                Column::I64(_) => (DataType::Int64, false),
                Column::OptI64(_) => (DataType::Int64, true),
                Column::Str(_) => (DataType::Utf8, false),
                Column::OptStr(_) => (DataType::Utf8, true),
                Column::Bool(_) => (DataType::Boolean, false),
                // (the item field as Arrow's builders and pyarrow's `pa.list_` name it)
                Column::StrList(_) => (
                    DataType::List(Arc::new(AField::new_list_field(DataType::Utf8, true))),
                    false,
                ),
                Column::Cat { nullable, .. } => (DataType::Utf8, *nullable),
            }
        }

        /// The column as an Arrow array (copies the data).
        pub fn to_arrow(&self) -> ArrayRef {
            match self {
                Column::F64(v) => Arc::new(Float64Array::from(v.clone())),
                Column::OptF64(v) => Arc::new(Float64Array::from_iter(v.iter().copied())),
                Column::I64(v) => Arc::new(Int64Array::from(v.clone())),
                Column::OptI64(v) => Arc::new(Int64Array::from_iter(v.iter().copied())),
                Column::Str(v) => Arc::new(StringArray::from_iter_values(v.iter())),
                Column::OptStr(v) => {
                    Arc::new(v.iter().map(Option::as_deref).collect::<StringArray>())
                }
                Column::Bool(v) => Arc::new(BooleanArray::from(v.clone())),
                Column::StrList(v) => {
                    let items = v.iter().map(Vec::len).sum::<usize>();
                    let mut b = ListBuilder::with_capacity(
                        StringBuilder::with_capacity(items, items * 4),
                        v.len(),
                    );
                    for list in v {
                        for s in list {
                            b.values().append_value(s);
                        }
                        b.append(true);
                    }
                    Arc::new(b.finish())
                }
                Column::Cat { names, codes, .. } => Arc::new(
                    codes
                        .iter()
                        .map(|&c| names.get(c as usize).map(String::as_str))
                        .collect::<StringArray>(),
                ),
            }
        }

        /// The column as an Arrow array, moving the non-null number columns into Arrow
        /// buffers without a copy (the layouts of the others differ: validity bitmaps,
        /// string offsets; they are converted).
        pub fn into_arrow(self) -> ArrayRef {
            match self {
                Column::F64(v) => Arc::new(Float64Array::from(v)),
                Column::I64(v) => Arc::new(Int64Array::from(v)),
                other => other.to_arrow(),
            }
        }
    }

    impl Table {
        /// The Arrow fields of the columns, in order.
        pub fn arrow_fields(&self) -> Vec<AField> {
            self.fields
                .iter()
                .map(|f| {
                    let (t, nullable) = f.data.arrow_type();
                    AField::new(&f.name, t, nullable)
                })
                .collect()
        }

        /// The Arrow schema of the table with `metadata`, the key `units` (the
        /// columns' units as JSON) and the schema version ([`with_schema_version`]) as
        /// its metadata: the key-value metadata a Parquet file of the table carries
        /// ([`write_parquet`]).
        pub fn arrow_schema(&self, metadata: &[(String, String)]) -> SchemaRef {
            let mut kv: HashMap<String, String> =
                with_schema_version(metadata).into_iter().collect();
            kv.insert("units".into(), self.units_json());
            Arc::new(Schema::new_with_metadata(self.arrow_fields(), kv))
        }

        /// The table as one record batch of `schema` (from [`Table::arrow_schema`] of this
        /// table or of another batch of the same table), moving the number columns
        /// without a copy. Fails if the columns do not match the schema.
        pub fn into_record_batch(self, schema: &SchemaRef) -> Result<RecordBatch, ArrowError> {
            let cols: Vec<ArrayRef> = self
                .fields
                .into_iter()
                .map(|f| f.data.into_arrow())
                .collect();
            RecordBatch::try_new(schema.clone(), cols)
        }
    }
}

#[cfg(feature = "parquet")]
mod sink {
    use super::*;
    use arrow_array::{ArrayRef, RecordBatch};
    use arrow_schema::{DataType, Schema};
    use parquet::arrow::ArrowWriter;
    use parquet::arrow::arrow_writer::{
        ArrowColumnChunk, ArrowColumnWriter, ArrowRowGroupWriterFactory, compute_leaves,
    };
    use parquet::basic::{Compression, ZstdLevel};
    use parquet::file::metadata::KeyValue;
    use parquet::file::properties::WriterProperties;
    use parquet::file::writer::SerializedFileWriter;
    use std::sync::Arc;

    /// Rows per row group.
    const ROW_GROUP_ROWS: usize = 131_072;

    /// Writes tables batch by batch (memory stays flat), then renames into place. The
    /// columns of a row group are encoded and compressed in parallel (rayon) unless the
    /// sink was made with `parallel = false`.
    pub struct ParquetSink {
        renamed: bool,
        path: PathBuf,
        tmp: PathBuf,
        schema: Arc<Schema>,
        writer: Option<SerializedFileWriter<File>>,
        factory: ArrowRowGroupWriterFactory,
        row_groups: usize,
        /// The column writers of the open row group and its rows so far.
        open: Option<Vec<ArrowColumnWriter>>,
        group_rows: usize,
        parallel: bool,
        rows: usize,
    }

    impl ParquetSink {
        /// Starts a table at `path` with the columns (names, types) of `first` and the
        /// key-value metadata (provenance and the units of `first`); columns encoded in
        /// parallel.
        pub fn create(path: &Path, first: &Table, metadata: &[(String, String)]) -> Result<Self> {
            Self::create_with(path, first, metadata, true)
        }

        /// As [`ParquetSink::create`]; `parallel = false` encodes on the calling thread
        /// (for a writer that already runs beside the computation).
        pub fn create_with(
            path: &Path,
            first: &Table,
            metadata: &[(String, String)],
            parallel: bool,
        ) -> Result<Self> {
            // (the metadata goes into the file's key-value metadata, not the schema)
            let schema = Arc::new(Schema::new(first.arrow_fields()));
            let mut kv = metadata.to_vec();
            kv.push(("units".to_string(), first.units_json()));
            Self::create_parts(path, schema, &kv, parallel)
        }

        /// A sink with the Arrow `schema` and exactly the key-value metadata `metadata`
        /// (e.g. a merge of tables this writer wrote, whose `units` entry is in
        /// `metadata`); columns encoded in parallel.
        pub fn create_arrow(
            path: &Path,
            schema: Arc<Schema>,
            metadata: &[(String, String)],
        ) -> Result<Self> {
            Self::create_parts(path, schema, metadata, true)
        }

        fn create_parts(
            path: &Path,
            schema: Arc<Schema>,
            metadata: &[(String, String)],
            parallel: bool,
        ) -> Result<Self> {
            let kv: Vec<KeyValue> = with_schema_version(metadata)
                .into_iter()
                .map(|(k, v)| KeyValue::new(k, v))
                .collect();
            // dictionary encoding only for the string columns (mode names, statuses):
            // for floats it costs hashing every value and rarely pays
            let mut builder = WriterProperties::builder()
                .set_compression(Compression::ZSTD(ZstdLevel::try_new(3)?))
                .set_dictionary_enabled(false)
                .set_key_value_metadata(Some(kv));
            for f in schema.fields() {
                if matches!(f.data_type(), DataType::Utf8 | DataType::Dictionary(..)) {
                    builder = builder.set_column_dictionary_enabled(
                        parquet::schema::types::ColumnPath::from(f.name().as_str()),
                        true,
                    );
                }
            }
            let props = builder.build();
            let tmp = temp_path(path);
            let file = File::create(&tmp)
                .map_err(|e| SweepError::io(format!("cannot create '{}'", tmp.display()), e))?;
            // The high-level writer sets up the Parquet schema and the embedded Arrow
            // schema; its low-level parts then let the columns be encoded in parallel.
            let parts = ArrowWriter::try_new(file, schema.clone(), Some(props))
                .and_then(ArrowWriter::into_serialized_writer);
            let (writer, factory) = match parts {
                Ok(p) => p,
                Err(e) => {
                    let _ = std::fs::remove_file(&tmp);
                    return Err(SweepError::from(e).while_writing(path));
                }
            };
            Ok(Self {
                renamed: false,
                path: path.to_path_buf(),
                tmp,
                schema,
                writer: Some(writer),
                factory,
                row_groups: 0,
                open: None,
                group_rows: 0,
                parallel,
                rows: 0,
            })
        }

        /// Appends a batch with the same columns as the first: encodes it into the open
        /// row group (a column per task), which is closed once it has
        /// `ROW_GROUP_ROWS` rows.
        pub fn write(&mut self, t: &Table) -> Result<()> {
            crate::schema::check_finite(t)?;
            self.write_batch(t).map_err(|e| e.while_writing(&self.path))
        }

        fn write_batch(&mut self, t: &Table) -> Result<()> {
            let cols: Vec<ArrayRef> = t.fields.iter().map(|f| f.data.to_arrow()).collect();
            let batch = RecordBatch::try_new(self.schema.clone(), cols)?;
            self.write_arrow_batch(batch)
        }

        /// Appends Arrow columns with the same names and types as the first table's (e.g.
        /// read back from a table this sink's schema wrote: a shard being merged).
        pub fn write_arrow(&mut self, batch: &RecordBatch) -> Result<()> {
            let batch = RecordBatch::try_new(self.schema.clone(), batch.columns().to_vec())?;
            self.write_arrow_batch(batch)
                .map_err(|e| e.while_writing(&self.path))
        }

        fn write_arrow_batch(&mut self, batch: RecordBatch) -> Result<()> {
            let n = batch.num_rows();
            if self.open.is_none() {
                self.open = Some(self.factory.create_column_writers(self.row_groups)?);
            }
            let writers = self.open.as_mut().expect("row group open");
            let fields = self.schema.fields();
            let encode = |(c, w): (usize, &mut ArrowColumnWriter)| -> Result<()> {
                for leaf in compute_leaves(&fields[c], batch.column(c))? {
                    w.write(&leaf)?;
                }
                Ok(())
            };
            if self.parallel {
                use rayon::prelude::*;
                writers.par_iter_mut().enumerate().try_for_each(encode)?;
            } else {
                writers.iter_mut().enumerate().try_for_each(encode)?;
            }
            self.rows += n;
            self.group_rows += n;
            if self.group_rows >= ROW_GROUP_ROWS {
                self.close_row_group()?;
            }
            Ok(())
        }

        /// Closes the open row group (compressing the columns' last pages in parallel)
        /// and appends it to the file.
        fn close_row_group(&mut self) -> Result<()> {
            let Some(writers) = self.open.take() else {
                return Ok(());
            };
            let close = |w: ArrowColumnWriter| -> Result<ArrowColumnChunk> { Ok(w.close()?) };
            let chunks: Vec<Result<ArrowColumnChunk>> = if self.parallel {
                use rayon::prelude::*;
                writers.into_par_iter().map(close).collect()
            } else {
                writers.into_iter().map(close).collect()
            };
            let writer = self.writer.as_mut().expect("writer open until finish");
            let mut rg = writer.next_row_group()?;
            for chunk in chunks {
                chunk?.append_to_row_group(&mut rg)?;
            }
            rg.close()?;
            self.row_groups += 1;
            self.group_rows = 0;
            Ok(())
        }

        /// Closes the file and renames it into place; returns the number of rows.
        pub fn finish(mut self) -> Result<usize> {
            let path = self.path.clone();
            self.close_row_group().map_err(|e| e.while_writing(&path))?;
            let w = self.writer.take().expect("finish once");
            w.close()
                .map_err(|e| SweepError::from(e).while_writing(&path))?;
            std::fs::rename(&self.tmp, &self.path).map_err(|e| {
                SweepError::io(format!("cannot rename into '{}'", self.path.display()), e)
            })?;
            self.renamed = true;
            Ok(self.rows)
        }
    }

    impl Drop for ParquetSink {
        fn drop(&mut self) {
            // removes the temporary file unless it was renamed into place (also when
            // closing or renaming failed)
            if !self.renamed {
                let _ = std::fs::remove_file(&self.tmp);
            }
        }
    }
}

#[cfg(feature = "parquet")]
pub use sink::ParquetSink;

/// Writes one table to `path` (temporary file, then rename).
#[cfg(feature = "parquet")]
pub fn write_parquet(path: &Path, table: &Table, metadata: &[(String, String)]) -> Result<usize> {
    let mut sink = ParquetSink::create(path, table, metadata)?;
    sink.write(table)?;
    sink.finish()
}

/// Without the `parquet` feature, tables cannot be written.
#[cfg(not(feature = "parquet"))]
pub fn write_parquet(
    _path: &Path,
    _table: &Table,
    _metadata: &[(String, String)],
) -> Result<usize> {
    Err(SweepError::NoParquet)
}

#[cfg(all(test, feature = "parquet"))]
mod tests {
    use super::*;

    #[test]
    fn roundtrip_and_atomic() {
        use parquet::file::reader::{FileReader, SerializedFileReader};
        let dir = std::env::temp_dir().join(format!("kirchhoff-table-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.parquet");
        let mut t = Table::default();
        t.push("x", "1", Column::F64(vec![1.0, 2.0]))
            .push("name", "", Column::Str(vec!["a".into(), "b".into()]))
            .push("e", "", Column::OptStr(vec![None, Some("bad".into())]));
        let n = write_parquet(&path, &t, &[("k".into(), "v".into())]).unwrap();
        assert_eq!(n, 2);
        assert!(!temp_path(&path).exists());
        let r = SerializedFileReader::new(File::open(&path).unwrap()).unwrap();
        assert_eq!(r.metadata().file_metadata().num_rows(), 2);
        let kv = r.metadata().file_metadata().key_value_metadata().unwrap();
        assert!(
            kv.iter()
                .any(|k| k.key == "k" && k.value.as_deref() == Some("v"))
        );
        assert!(kv.iter().any(|k| k.key == "units"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn record_batch_moves_numbers_and_carries_metadata() {
        use arrow_array::{Array, Float64Array, StringArray};
        let mut t = Table::default();
        t.push("x", "1", Column::F64(vec![1.0, 2.0]))
            .push("n", "", Column::OptI64(vec![None, Some(3)]))
            .push(
                "mode",
                "",
                Column::categories([Some("T_a"), None].into_iter(), true),
            );
        let Column::F64(x) = &t.fields[0].data else {
            unreachable!()
        };
        let x_ptr = x.as_ptr();
        let schema = t.arrow_schema(&[("k".into(), "v".into())]);
        assert_eq!(schema.metadata()["k"], "v");
        assert_eq!(schema.metadata()["units"], t.units_json());
        assert!(!schema.field(0).is_nullable() && schema.field(1).is_nullable());
        let copies: Vec<_> = t.fields.iter().map(|f| f.data.to_arrow()).collect();
        let batch = t.into_record_batch(&schema).unwrap();
        for (moved, copied) in batch.columns().iter().zip(&copies) {
            assert_eq!(moved.to_data(), copied.to_data());
        }
        let x = batch
            .column(0)
            .as_any()
            .downcast_ref::<Float64Array>()
            .unwrap();
        assert_eq!(x.values().as_ptr(), x_ptr, "the floats were copied");
        let mode = batch
            .column(2)
            .as_any()
            .downcast_ref::<StringArray>()
            .unwrap();
        assert_eq!((mode.value(0), mode.is_null(1)), ("T_a", true));
        assert_eq!(batch.column(1).null_count(), 1);
        // a table whose columns differ from the schema is refused
        let mut other = Table::default();
        other.push("x", "1", Column::Str(vec!["a".into(), "b".into()]));
        assert!(other.into_record_batch(&schema).is_err());
    }

    #[test]
    fn regress_a_string_list_column_is_written_as_a_list_of_strings() {
        // the zone tables' mode lists were comma-joined strings ("" for none); they are
        // Arrow list<string>, the empty list for none, and read back as written
        use arrow_array::Array;
        use arrow_array::cast::AsArray;
        use arrow_schema::DataType;
        let dir = std::env::temp_dir().join(format!("kirchhoff-list-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.parquet");
        let lists: Vec<Vec<String>> = vec![
            vec!["T_b".into()],
            vec![],
            vec!["T_a".into(), "F_bc".into(), "T_c".into()],
        ];
        let mut t = Table::default();
        t.push("modes", "", Column::StrList(lists.clone()));
        let (ty, nullable) = t.fields[0].data.arrow_type();
        assert!(!nullable);
        let DataType::List(item) = &ty else {
            panic!("{ty:?}")
        };
        assert_eq!(item.data_type(), &DataType::Utf8);
        write_parquet(&path, &t, &[]).unwrap();
        let f = File::open(&path).unwrap();
        let reader = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(f)
            .unwrap()
            .build()
            .unwrap();
        let batches: Vec<_> = reader.map(|b| b.unwrap()).collect();
        assert_eq!(batches[0].schema().field(0).data_type(), &ty);
        let col = batches[0].column(0).as_list::<i32>();
        let back: Vec<Vec<String>> = (0..col.len())
            .map(|k| {
                let v = col.value(k);
                v.as_string::<i32>()
                    .iter()
                    .map(|s| s.unwrap().to_string())
                    .collect()
            })
            .collect();
        assert_eq!(back, lists);
        assert_eq!(col.null_count(), 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn invariant_every_table_carries_the_schema_version() {
        use crate::schema::{SCHEMA_VERSION, SCHEMA_VERSION_KEY};
        use parquet::file::reader::{FileReader, SerializedFileReader};
        let dir = std::env::temp_dir().join(format!("kirchhoff-version-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut t = Table::default();
        t.push("x", "", Column::F64(vec![1.0]));
        let version = |path: &Path| -> Vec<String> {
            let r = SerializedFileReader::new(File::open(path).unwrap()).unwrap();
            let kv = r.metadata().file_metadata().key_value_metadata().unwrap();
            kv.iter()
                .filter(|k| k.key == SCHEMA_VERSION_KEY)
                .map(|k| k.value.clone().unwrap())
                .collect()
        };
        // a file written by the sink, whatever metadata its writer gives
        let path = dir.join("t.parquet");
        write_parquet(&path, &t, &[("k".into(), "v".into())]).unwrap();
        assert_eq!(version(&path), [SCHEMA_VERSION.to_string()]);
        // a merge of parts passes their metadata on: the key once, the parts' version
        let merged = dir.join("m.parquet");
        let kv = [(SCHEMA_VERSION_KEY.to_string(), "1".to_string())];
        write_parquet(&merged, &t, &kv).unwrap();
        assert_eq!(version(&merged), ["1"]);
        // the Arrow schema of a table handed over in memory (the Python module)
        let schema = t.arrow_schema(&[]);
        assert_eq!(
            schema.metadata()[SCHEMA_VERSION_KEY],
            SCHEMA_VERSION.to_string()
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
