//! Reading Parquet files (traces and campaign parts) into a small column table for plotting.
//!
//! Only the types the engine writes are kept (doubles, integers, strings, booleans); other
//! columns (lists) are skipped. Units come from the field metadata `unit` that
//! `crate::output::table` writes.

use std::collections::HashMap;
use std::fs::File;
use std::path::Path;

use arrow_array::{
    Array, BooleanArray, Float32Array, Float64Array, Int32Array, Int64Array, LargeStringArray,
    StringArray, UInt32Array, UInt64Array,
};
use arrow_schema::DataType;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

use crate::error::Error;

/// One column's values; nulls are `None`.
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    F64(Vec<Option<f64>>),
    I64(Vec<Option<i64>>),
    Str(Vec<Option<String>>),
    Bool(Vec<Option<bool>>),
}

impl Values {
    fn len(&self) -> usize {
        match self {
            Values::F64(v) => v.len(),
            Values::I64(v) => v.len(),
            Values::Str(v) => v.len(),
            Values::Bool(v) => v.len(),
        }
    }

    fn nulls(kind: &Values, n: usize) -> Values {
        match kind {
            Values::F64(_) => Values::F64(vec![None; n]),
            Values::I64(_) => Values::I64(vec![None; n]),
            Values::Str(_) => Values::Str(vec![None; n]),
            Values::Bool(_) => Values::Bool(vec![None; n]),
        }
    }

    fn append(&mut self, other: Values) {
        match (self, other) {
            (Values::F64(a), Values::F64(b)) => a.extend(b),
            (Values::I64(a), Values::I64(b)) => a.extend(b),
            (Values::Str(a), Values::Str(b)) => a.extend(b),
            (Values::Bool(a), Values::Bool(b)) => a.extend(b),
            // Parts of one campaign share a schema; a column whose type differs between parts
            // is read as numbers where both sides are numeric, else dropped to nulls.
            (a, b) => {
                let n = b.len();
                match (a.as_f64(), b.as_f64()) {
                    (Some(mut x), Some(y)) => {
                        x.extend(y);
                        *a = Values::F64(x);
                    }
                    _ => {
                        let extra = Values::nulls(a, n);
                        a.append(extra);
                    }
                }
            }
        }
    }

    /// Numeric view (integers and booleans as numbers); `None` for strings.
    pub fn as_f64(&self) -> Option<Vec<Option<f64>>> {
        match self {
            Values::F64(v) => Some(v.iter().map(|x| x.filter(|x| !x.is_nan())).collect()),
            Values::I64(v) => Some(v.iter().map(|x| x.map(|x| x as f64)).collect()),
            Values::Bool(v) => Some(
                v.iter()
                    .map(|x| x.map(|b| f64::from(u8::from(b))))
                    .collect(),
            ),
            Values::Str(_) => None,
        }
    }
}

/// A named column with its unit ("" dimensionless, "-" none, as written by the engine).
#[derive(Clone, Debug, PartialEq)]
pub struct DataColumn {
    pub name: String,
    pub unit: String,
    pub values: Values,
}

/// Columns of equal length plus the file's key-value metadata.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    pub columns: Vec<DataColumn>,
    pub metadata: HashMap<String, String>,
    pub rows: usize,
}

impl Table {
    /// Read a whole Parquet file.
    pub fn read(path: &Path) -> Result<Table, Error> {
        let parquet = |source| Error::Parquet {
            action: "reading",
            path: path.to_path_buf(),
            source,
        };
        let file = File::open(path).map_err(|e| Error::io("", path, e))?;
        let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| {
            Error::Input(crate::error::InputError::new(
                path.display().to_string(),
                "",
                format!("is not a readable Parquet file: {e}"),
            ))
        })?;
        let mut metadata = HashMap::new();
        if let Some(kv) = builder.metadata().file_metadata().key_value_metadata() {
            for k in kv {
                if let Some(v) = &k.value {
                    metadata.insert(k.key.clone(), v.clone());
                }
            }
        }
        let schema = builder.schema().clone();
        let mut columns: Vec<Option<DataColumn>> = schema
            .fields()
            .iter()
            .map(|f| {
                let values = match f.data_type() {
                    DataType::Float64 | DataType::Float32 => Values::F64(Vec::new()),
                    DataType::Int64 | DataType::Int32 | DataType::UInt64 | DataType::UInt32 => {
                        Values::I64(Vec::new())
                    }
                    DataType::Utf8 | DataType::LargeUtf8 => Values::Str(Vec::new()),
                    DataType::Boolean => Values::Bool(Vec::new()),
                    _ => return None,
                };
                Some(DataColumn {
                    name: f.name().clone(),
                    unit: f.metadata().get("unit").cloned().unwrap_or_default(),
                    values,
                })
            })
            .collect();
        let reader = builder.build().map_err(parquet)?;
        let mut rows = 0;
        for batch in reader {
            let batch = batch.map_err(|e| Error::Arrow {
                what: format!("reading {}", path.display()),
                source: e,
            })?;
            rows += batch.num_rows();
            for (i, col) in columns.iter_mut().enumerate() {
                if let Some(col) = col {
                    append_array(&mut col.values, batch.column(i).as_ref());
                }
            }
        }
        Ok(Table {
            columns: columns.into_iter().flatten().collect(),
            metadata,
            rows,
        })
    }

    /// Concatenate tables row-wise, matching columns by name; a column missing from a part is
    /// null there. Metadata is taken from the first table.
    pub fn concat(parts: Vec<Table>) -> Table {
        let mut out = Table::default();
        for (k, part) in parts.into_iter().enumerate() {
            if k == 0 {
                out.metadata = part.metadata.clone();
            }
            let n = part.rows;
            let mut seen = vec![false; out.columns.len()];
            for col in part.columns {
                match out.columns.iter().position(|c| c.name == col.name) {
                    Some(i) => {
                        out.columns[i].values.append(col.values);
                        seen[i] = true;
                    }
                    None => {
                        let mut values = Values::nulls(&col.values, out.rows);
                        values.append(col.values);
                        out.columns.push(DataColumn {
                            name: col.name,
                            unit: col.unit,
                            values,
                        });
                    }
                }
            }
            for (i, s) in seen.into_iter().enumerate() {
                if !s {
                    let extra = Values::nulls(&out.columns[i].values, n);
                    out.columns[i].values.append(extra);
                }
            }
            out.rows += n;
        }
        out
    }

    pub fn column(&self, name: &str) -> Option<&DataColumn> {
        self.columns.iter().find(|c| c.name == name)
    }

    /// A column as numbers (`None` if absent or not numeric).
    pub fn f64(&self, name: &str) -> Option<Vec<Option<f64>>> {
        self.column(name).and_then(|c| c.values.as_f64())
    }

    pub fn str(&self, name: &str) -> Option<Vec<Option<String>>> {
        match &self.column(name)?.values {
            Values::Str(v) => Some(v.clone()),
            _ => None,
        }
    }

    pub fn bool(&self, name: &str) -> Option<Vec<Option<bool>>> {
        match &self.column(name)?.values {
            Values::Bool(v) => Some(v.clone()),
            _ => None,
        }
    }

    /// The unit of a column, from its metadata, else from its name's suffix.
    pub fn unit(&self, name: &str) -> String {
        match self.column(name) {
            Some(c) if !c.unit.is_empty() => c.unit.clone(),
            _ => super::labels::unit_from_name(name).to_string(),
        }
    }

    /// Names of the numeric columns, in file order.
    pub fn numeric_names(&self) -> Vec<&str> {
        self.columns
            .iter()
            .filter(|c| !matches!(c.values, Values::Str(_)))
            .map(|c| c.name.as_str())
            .collect()
    }
}

fn append_array(values: &mut Values, a: &dyn Array) {
    let any = a.as_any();
    macro_rules! push_prim {
        ($v:expr, $ty:ty, $conv:expr) => {
            if let Some(arr) = any.downcast_ref::<$ty>() {
                $v.extend((0..arr.len()).map(|i| {
                    if arr.is_null(i) {
                        None
                    } else {
                        Some($conv(arr.value(i)))
                    }
                }));
                return;
            }
        };
    }
    match values {
        Values::F64(v) => {
            push_prim!(v, Float64Array, |x: f64| x);
            push_prim!(v, Float32Array, f64::from);
        }
        Values::I64(v) => {
            push_prim!(v, Int64Array, |x: i64| x);
            push_prim!(v, Int32Array, i64::from);
            push_prim!(v, UInt32Array, i64::from);
            // Run ids and seeds beyond i64::MAX wrap; they are only labels here.
            push_prim!(v, UInt64Array, |x: u64| x as i64);
        }
        Values::Str(v) => {
            push_prim!(v, StringArray, |s: &str| s.to_string());
            push_prim!(v, LargeStringArray, |s: &str| s.to_string());
        }
        Values::Bool(v) => {
            push_prim!(v, BooleanArray, |b: bool| b);
        }
    }
    // A type the schema promised but the batch does not carry: keep lengths aligned.
    let n = a.len();
    let extra = Values::nulls(values, n);
    values.append(extra);
}
