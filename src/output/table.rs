//! A small column table and its Parquet writer. Used for traces and campaign parts.
//! Files are written atomically (`output::atomic`): no partial file is ever visible.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use arrow_array::builder::{Float64Builder, ListBuilder};
use arrow_array::{
    ArrayRef, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray, UInt64Array,
};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;
use parquet::format::KeyValue;

use crate::output::atomic;

/// Column values (nullable where it makes sense).
#[derive(Clone, Debug, PartialEq)]
pub enum ColumnData {
    F64(Vec<Option<f64>>),
    I64(Vec<Option<i64>>),
    U64(Vec<u64>),
    Str(Vec<Option<String>>),
    Bool(Vec<Option<bool>>),
    ListF64(Vec<Vec<f64>>),
}

impl ColumnData {
    pub fn len(&self) -> usize {
        match self {
            ColumnData::F64(v) => v.len(),
            ColumnData::I64(v) => v.len(),
            ColumnData::U64(v) => v.len(),
            ColumnData::Str(v) => v.len(),
            ColumnData::Bool(v) => v.len(),
            ColumnData::ListF64(v) => v.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A named column with its unit ("" dimensionless, "-" none) and, in campaign parts, its role.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    pub name: String,
    pub unit: String,
    pub data: ColumnData,
    /// Field metadata `role`: `id`, `input` or `output` (campaign parts); none elsewhere.
    pub role: Option<&'static str>,
}

impl Column {
    pub fn new(name: impl Into<String>, unit: impl Into<String>, data: ColumnData) -> Self {
        Column {
            name: name.into(),
            unit: unit.into(),
            data,
            role: None,
        }
    }

    fn field(&self) -> Field {
        let (dt, nullable) = match &self.data {
            ColumnData::F64(_) => (DataType::Float64, true),
            ColumnData::I64(_) => (DataType::Int64, true),
            ColumnData::U64(_) => (DataType::UInt64, false),
            ColumnData::Str(_) => (DataType::Utf8, true),
            ColumnData::Bool(_) => (DataType::Boolean, true),
            ColumnData::ListF64(_) => (
                DataType::List(Arc::new(Field::new("item", DataType::Float64, true))),
                false,
            ),
        };
        let mut md = HashMap::new();
        md.insert("unit".to_string(), self.unit.clone());
        if let Some(role) = self.role {
            md.insert("role".to_string(), role.to_string());
        }
        // Every row has a run_id: readers may rely on it (a key, a join, Spark's schema).
        let nullable = nullable && self.role != Some("id");
        Field::new(&self.name, dt, nullable).with_metadata(md)
    }

    fn array(&self) -> ArrayRef {
        match &self.data {
            ColumnData::F64(v) => Arc::new(Float64Array::from(v.clone())),
            ColumnData::I64(v) => Arc::new(Int64Array::from(v.clone())),
            ColumnData::U64(v) => Arc::new(UInt64Array::from(v.clone())),
            ColumnData::Str(v) => Arc::new(StringArray::from(
                v.iter().map(|s| s.as_deref()).collect::<Vec<_>>(),
            )),
            ColumnData::Bool(v) => Arc::new(BooleanArray::from(v.clone())),
            ColumnData::ListF64(v) => {
                let mut b = ListBuilder::new(Float64Builder::new());
                for list in v {
                    for x in list {
                        b.values().append_value(*x);
                    }
                    b.append(true);
                }
                Arc::new(b.finish())
            }
        }
    }
}

/// The Arrow schema of `columns` (field metadata: `unit`).
pub fn schema(columns: &[Column], metadata: &[(String, String)]) -> Arc<Schema> {
    let fields: Vec<Field> = columns.iter().map(Column::field).collect();
    let md: HashMap<String, String> = metadata.iter().cloned().collect();
    Arc::new(Schema::new(fields).with_metadata(md))
}

/// One record batch of `columns` (all of equal length).
pub fn record_batch(columns: &[Column], schema: Arc<Schema>) -> std::io::Result<RecordBatch> {
    let arrays: Vec<ArrayRef> = columns.iter().map(Column::array).collect();
    RecordBatch::try_new(schema, arrays).map_err(std::io::Error::other)
}

/// Writer properties: uncompressed, with file-level key-value metadata.
pub fn writer_properties(metadata: &[(String, String)]) -> WriterProperties {
    writer_properties_compressed(metadata, Compression::UNCOMPRESSED)
}

/// Writer properties with the given codec and file-level key-value metadata.
pub fn writer_properties_compressed(
    metadata: &[(String, String)],
    compression: Compression,
) -> WriterProperties {
    WriterProperties::builder()
        .set_compression(compression)
        .set_key_value_metadata(Some(
            metadata
                .iter()
                .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
                .collect(),
        ))
        .build()
}

/// Write `columns` as one uncompressed Parquet file at `path`, atomically (temporary file, then
/// rename).
pub fn write_parquet(
    path: &Path,
    columns: &[Column],
    metadata: &[(String, String)],
) -> std::io::Result<()> {
    write_parquet_compressed(path, columns, metadata, Compression::UNCOMPRESSED)
}

/// [`write_parquet`] with a codec.
pub fn write_parquet_compressed(
    path: &Path,
    columns: &[Column],
    metadata: &[(String, String)],
    compression: Compression,
) -> std::io::Result<()> {
    let schema = schema(columns, metadata);
    let batch = record_batch(columns, schema)?;
    write_batch(path, &batch, metadata, compression)
}

/// Write one record batch as a Parquet file at `path`, atomically ([`atomic::write_file`]: no
/// partial file is ever visible, under its name or another), with `metadata` as the footer's
/// key-value metadata.
pub fn write_batch(
    path: &Path,
    batch: &RecordBatch,
    metadata: &[(String, String)],
    compression: Compression,
) -> std::io::Result<()> {
    atomic::write_file(path, |file| {
        let props = writer_properties_compressed(metadata, compression);
        let mut w = ArrowWriter::try_new(file, batch.schema(), Some(props))
            .map_err(std::io::Error::other)?;
        w.write(batch).map_err(std::io::Error::other)?;
        w.into_inner().map_err(std::io::Error::other)
    })
}

pub use atomic::tmp_path;
