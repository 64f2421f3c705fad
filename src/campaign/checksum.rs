//! A checksum of a part's rows, written into its footer (`airdrop.rows_sha256`) and recomputed
//! from the decoded rows whenever the engine reads the part whole (`status`, `merge`, `rerun`,
//! `--resume`), so a bit flip inside a data page, which decodes to another valid value, is
//! caught instead of entering the results.
//!
//! Hand-written because the parquet crate verifies Parquet's page CRCs but does not write them,
//! and the footer cannot hold a hash of the file's bytes it is part of: the hash is over the
//! decoded values instead, which also makes it independent of the codec and of how the reader
//! splits the rows into batches.

use crate::file_metadata as keys;
use std::collections::HashMap;
use std::io;
use std::path::Path;
use std::sync::Arc;

use arrow_array::{
    Array, BooleanArray, Float64Array, Int64Array, ListArray, RecordBatch, StringArray, UInt64Array,
};
use arrow_schema::{DataType, Field, Schema};
use sha2::{Digest, Sha256};

/// A column's type as the checksum names it: a list's item field is named `item` whatever the
/// file calls it, so the rows of a file that pyarrow or Spark rewrote (their lists' items are
/// `element`, Parquet's standard name) hash as the engine's own.
fn type_name(dt: &DataType) -> String {
    match dt {
        DataType::List(item) => DataType::List(Arc::new(Field::new(
            "item",
            item.data_type().clone(),
            item.is_nullable(),
        )))
        .to_string(),
        other => other.to_string(),
    }
}

/// SHA-256 over every column (name, type, then each row's validity and value), fed batch by
/// batch in row order.
pub struct RowsHasher {
    columns: Vec<(String, String, Sha256)>,
    buf: Vec<u8>,
}

impl RowsHasher {
    pub fn new(schema: &Schema) -> RowsHasher {
        RowsHasher {
            columns: schema
                .fields()
                .iter()
                .map(|f| (f.name().clone(), type_name(f.data_type()), Sha256::new()))
                .collect(),
            buf: Vec::new(),
        }
    }

    /// Add the rows of `batch` (its columns in the schema's order).
    pub fn update(&mut self, batch: &RecordBatch) -> io::Result<()> {
        if batch.num_columns() != self.columns.len() {
            return Err(io::Error::other("a batch with another number of columns"));
        }
        for (col, (_, _, h)) in batch.columns().iter().zip(self.columns.iter_mut()) {
            self.buf.clear();
            encode(col.as_ref(), &mut self.buf)?;
            h.update(&self.buf);
        }
        Ok(())
    }

    pub fn finish(self) -> String {
        let mut all = Sha256::new();
        for (name, ty, h) in self.columns {
            all.update(name.as_bytes());
            all.update([0]);
            all.update(ty.as_bytes());
            all.update([0]);
            all.update(h.finalize());
        }
        hex(&all.finalize())
    }
}

/// Each row as one validity byte then its value: 8 little-endian bytes for numbers (doubles by
/// their bits), one byte for booleans, length then bytes for strings and lists.
fn encode(col: &dyn Array, out: &mut Vec<u8>) -> io::Result<()> {
    let any = col.as_any();
    for i in 0..col.len() {
        if col.is_null(i) {
            out.push(0);
            continue;
        }
        out.push(1);
        if let Some(a) = any.downcast_ref::<Float64Array>() {
            out.extend_from_slice(&a.value(i).to_bits().to_le_bytes());
        } else if let Some(a) = any.downcast_ref::<Int64Array>() {
            out.extend_from_slice(&a.value(i).to_le_bytes());
        } else if let Some(a) = any.downcast_ref::<UInt64Array>() {
            out.extend_from_slice(&a.value(i).to_le_bytes());
        } else if let Some(a) = any.downcast_ref::<BooleanArray>() {
            out.push(a.value(i) as u8);
        } else if let Some(a) = any.downcast_ref::<StringArray>() {
            let s = a.value(i).as_bytes();
            out.extend_from_slice(&(s.len() as u64).to_le_bytes());
            out.extend_from_slice(s);
        } else if let Some(a) = any.downcast_ref::<ListArray>() {
            let v = a.value(i);
            let v = v
                .as_any()
                .downcast_ref::<Float64Array>()
                .ok_or_else(|| io::Error::other("a list of non-doubles"))?;
            out.extend_from_slice(&(v.len() as u64).to_le_bytes());
            for j in 0..v.len() {
                if v.is_null(j) {
                    out.push(0);
                } else {
                    out.push(1);
                    out.extend_from_slice(&v.value(j).to_bits().to_le_bytes());
                }
            }
        } else {
            return Err(io::Error::other(format!(
                "no checksum for column type {}",
                col.data_type()
            )));
        }
    }
    Ok(())
}

/// The checksum of one batch (a part is written as one).
pub fn of_batch(batch: &RecordBatch) -> io::Result<String> {
    let mut h = RowsHasher::new(batch.schema().as_ref());
    h.update(batch)?;
    Ok(h.finish())
}

/// Compare the recomputed checksum of `path`'s rows with its footer's. A campaign file (it has
/// `airdrop.schema_version`) without one is refused too: every part and merged file the engine
/// writes has it. The error's kind is `InvalidData`.
pub fn check(path: &Path, footer: &HashMap<String, String>, got: String) -> io::Result<()> {
    let damaged = |what: String| {
        io::Error::new(
            io::ErrorKind::InvalidData,
            format!(
                "{} is damaged: {what}; delete it and continue the campaign with --resume, which \
                 recomputes its runs",
                path.display()
            ),
        )
    };
    match footer.get(keys::ROWS_SHA256) {
        Some(want) if *want == got => Ok(()),
        Some(want) => Err(damaged(format!(
            "its rows do not match the checksum written with them ({} {}..., the rows hash \
             to {}...)",
            keys::ROWS_SHA256,
            &want[..want.len().min(12)],
            &got[..12]
        ))),
        None if footer.contains_key(keys::SCHEMA_VERSION) => {
            Err(damaged(format!("its footer has no {}", keys::ROWS_SHA256)))
        }
        None => Ok(()),
    }
}

/// Is this error a checksum refusal of [`check`]?
pub fn is_damage(e: &io::Error) -> bool {
    e.kind() == io::ErrorKind::InvalidData
}

/// Lower-case hexadecimal of a digest.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use arrow_array::builder::{Float64Builder, ListBuilder};

    fn list_batch(item_name: &str) -> RecordBatch {
        let mut b = ListBuilder::new(Float64Builder::new()).with_field(Arc::new(Field::new(
            item_name,
            DataType::Float64,
            true,
        )));
        b.values().append_value(1.5);
        b.append(true);
        b.append(true);
        let a = b.finish();
        let schema = Schema::new(vec![Field::new("t", a.data_type().clone(), false)]);
        RecordBatch::try_new(Arc::new(schema), vec![Arc::new(a)]).unwrap()
    }

    /// pyarrow and Spark name a list's items `element` (Parquet's standard name), the engine
    /// `item`: the same rows hash alike, and other values do not.
    #[test]
    fn a_list_items_name_does_not_enter_the_checksum() {
        let ours = of_batch(&list_batch("item")).unwrap();
        assert_eq!(of_batch(&list_batch("element")).unwrap(), ours);
        let mut b = ListBuilder::new(Float64Builder::new());
        b.values().append_value(2.5);
        b.append(true);
        b.append(true);
        let a = b.finish();
        let schema = Schema::new(vec![Field::new("t", a.data_type().clone(), false)]);
        let other = RecordBatch::try_new(Arc::new(schema), vec![Arc::new(a)]).unwrap();
        assert_ne!(of_batch(&other).unwrap(), ours);
    }
}
