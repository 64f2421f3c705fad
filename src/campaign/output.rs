//! A campaign's rows: Parquet part files (one row per run, written atomically), their columns and
//! file metadata, and reading them back (resume, rerun, summary, tests).
//!
//! Part names: `part-<hash8>-s<K>of<N>-<first_run_id>.parquet` (dry runs: `inputs-...`; see
//! [`crate::campaign::naming`]), rows sorted by run_id inside a part. Each part is written
//! atomically (`output::atomic`: unnamed until complete), so a name ending in `.parquet` is
//! always a complete file; every dataset reader opens DIR whole.

use crate::file_metadata as keys;
use std::collections::HashMap;
use std::fs::File;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::{
    Array, BooleanArray, Float64Array, Int64Array, ListArray, RecordBatch, StringArray, UInt64Array,
};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::ProjectionMask;

use crate::campaign::checksum::{self, RowsHasher};
use crate::campaign::dim::Dim;
use crate::campaign::events::Event;
use crate::campaign::naming::{Kind, PartName, Shard};
use crate::campaign::spec::{CampaignSpec, Compression, SCHEMA_VERSION};
use crate::outcome::RunStatus;
use crate::output::table::{self, Column, ColumnData};
use crate::summary::{FieldKind, FieldValue, Summary, SUMMARY_FIELDS};

/// The engine version written into every file.
pub const ENGINE_VERSION: &str = env!("CARGO_PKG_VERSION");
/// The git revision the binary was built from (see build.rs).
pub const GIT_REVISION: &str = env!("AIRDROP_GIT_REVISION");

/// The result of one run, as written.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    pub run_id: u64,
    pub seed: u64,
    pub inputs: Vec<f64>,
    /// For dry runs only `status` (null) and `error` (the builder's refusal) are used.
    pub summary: Summary,
    /// Phase 1's pitch on the campaign's tau grid (`[surrogate] pitch_history_points`); empty
    /// when the run has no phase 1 (refused inputs, a scenario without extraction).
    pub pitch_history_deg: Vec<f64>,
    /// A rare-event campaign's columns (`sampler = "subset"` or `"importance"`).
    pub rare: Option<crate::rare::columns::RareCells>,
}

/// The columns of a part: run_id, seed, status, error, the dispersed inputs, then (runs only)
/// every other summary field in `SUMMARY_FIELDS` order, one boolean `event_<name>` per event
/// (evaluated on the row's summary), and `pitch_history_deg` when `pitch_history` (the
/// campaign keeps it). Each carries the field metadata `role`: `id` (run_id, seed), `input`
/// (the dispersed inputs) or `output` (everything the run produced, events included), so a
/// reader tells inputs from outputs by metadata, never by a name pattern.
pub fn columns(
    dims: &[Dim],
    events: &[Event],
    rows: &[Row],
    kind: Kind,
    pitch_history: bool,
) -> Vec<Column> {
    let mut cols = untagged_columns(dims, events, rows, kind, pitch_history);
    for c in &mut cols {
        c.role = Some(if c.name == "run_id" || c.name == "seed" {
            "id"
        } else if dims.iter().any(|d| d.column == c.name) {
            "input"
        } else {
            "output"
        });
    }
    crate::rare::columns::append(dims, rows.iter().map(|r| r.rare.as_ref()), &mut cols);
    cols
}

fn untagged_columns(
    dims: &[Dim],
    events: &[Event],
    rows: &[Row],
    kind: Kind,
    pitch_history: bool,
) -> Vec<Column> {
    let mut cols = vec![
        Column::new(
            "run_id",
            "",
            ColumnData::I64(rows.iter().map(|r| Some(r.run_id as i64)).collect()),
        ),
        Column::new(
            "seed",
            "",
            ColumnData::U64(rows.iter().map(|r| r.seed).collect()),
        ),
    ];
    if kind == Kind::Runs {
        cols.push(Column::new(
            "status",
            "-",
            ColumnData::Str(
                rows.iter()
                    .map(|r| Some(r.summary.status.as_str().to_string()))
                    .collect(),
            ),
        ));
    }
    cols.push(Column::new(
        "error",
        "-",
        ColumnData::Str(rows.iter().map(|r| r.summary.error.clone()).collect()),
    ));
    for (d, dim) in dims.iter().enumerate() {
        cols.push(Column::new(
            &dim.column,
            &dim.unit,
            ColumnData::F64(rows.iter().map(|r| Some(r.inputs[d])).collect()),
        ));
    }
    if kind == Kind::Inputs {
        return cols;
    }
    let values: Vec<Vec<FieldValue<'_>>> = rows.iter().map(|r| r.summary.values()).collect();
    for (f, spec_f) in SUMMARY_FIELDS.iter().enumerate() {
        if spec_f.kind == FieldKind::Status || spec_f.name == "error" {
            continue;
        }
        let data = match spec_f.kind {
            FieldKind::F64 => ColumnData::F64(
                values
                    .iter()
                    .map(|v| match v[f] {
                        FieldValue::F64(x) => x,
                        _ => unreachable!("the summary table fixes the kind"),
                    })
                    .collect(),
            ),
            FieldKind::Bool => ColumnData::Bool(
                values
                    .iter()
                    .map(|v| match v[f] {
                        FieldValue::Bool(x) => x,
                        _ => unreachable!("the summary table fixes the kind"),
                    })
                    .collect(),
            ),
            FieldKind::Str => ColumnData::Str(
                values
                    .iter()
                    .map(|v| match &v[f] {
                        FieldValue::Str(x) => x.map(str::to_string),
                        _ => unreachable!("the summary table fixes the kind"),
                    })
                    .collect(),
            ),
            FieldKind::Status => unreachable!("the status column is written before the inputs"),
            FieldKind::ListF64 => ColumnData::ListF64(
                values
                    .iter()
                    .map(|v| match &v[f] {
                        FieldValue::ListF64(x) => x.to_vec(),
                        _ => unreachable!("the summary table fixes the kind"),
                    })
                    .collect(),
            ),
        };
        cols.push(Column::new(spec_f.name, spec_f.unit, data));
    }
    for e in events {
        let data = values.iter().map(|v| e.eval_values(v)).collect();
        cols.push(Column::new(&e.column, "-", ColumnData::Bool(data)));
    }
    if pitch_history {
        cols.push(Column::new(
            crate::pitch_history::PITCH_COLUMN,
            "deg",
            ColumnData::ListF64(rows.iter().map(|r| r.pitch_history_deg.clone()).collect()),
        ));
    }
    cols
}

/// One row as (column name, cell), exactly as `columns` would write it (rerun compares these).
pub fn row_cells(
    dims: &[Dim],
    events: &[Event],
    row: &Row,
    kind: Kind,
    pitch_history: bool,
) -> Vec<(String, Cell)> {
    columns(dims, events, std::slice::from_ref(row), kind, pitch_history)
        .into_iter()
        .map(|c| {
            let cell = match c.data {
                ColumnData::F64(v) => v[0].map_or(Cell::Null, |x| Cell::F64(x.to_bits())),
                ColumnData::I64(v) => v[0].map_or(Cell::Null, Cell::I64),
                ColumnData::U64(v) => Cell::U64(v[0]),
                ColumnData::Str(v) => v[0].clone().map_or(Cell::Null, Cell::Str),
                ColumnData::Bool(v) => v[0].map_or(Cell::Null, Cell::Bool),
                ColumnData::ListF64(v) => Cell::ListF64(v[0].iter().map(|x| x.to_bits()).collect()),
            };
            (c.name, cell)
        })
        .collect()
}

/// File-level metadata of every part (and the manifest's header).
pub fn file_metadata(spec: &CampaignSpec, kind: Kind, shard: Shard) -> Vec<(String, String)> {
    let dispersed: Vec<serde_json::Value> = spec
        .dims
        .iter()
        .map(|d| {
            serde_json::json!({
                "path": d.path, "column": d.column, "unit": d.unit,
                "distribution": d.dist.describe(),
            })
        })
        .collect();
    let mut md: Vec<(String, String)> = vec![
        (keys::SCHEMA_VERSION.into(), SCHEMA_VERSION.to_string()),
        (keys::KIND.into(), kind.as_str().into()),
        (keys::CAMPAIGN_NAME.into(), spec.name.clone()),
        (keys::CAMPAIGN_ORIGIN.into(), spec.origin.clone()),
        (keys::CAMPAIGN_SPEC.into(), spec.text.clone()),
        (keys::SPEC_HASH.into(), spec.hash.clone()),
        (keys::BASE_SCENARIO.into(), spec.base.to_toml_string()),
        (
            keys::DISPERSED.into(),
            serde_json::Value::Array(dispersed).to_string(),
        ),
        (keys::SAMPLER.into(), spec.sampler.as_str().into()),
        (keys::RUNS.into(), spec.runs.to_string()),
        (
            keys::OVERRIDES.into(),
            serde_json::to_string(&spec.overrides).expect("plain data serializes"),
        ),
        (keys::SEED.into(), spec.seed.to_string()),
        (keys::SHARD.into(), shard.to_string()),
        (keys::ENGINE_VERSION.into(), ENGINE_VERSION.into()),
        (keys::GIT_REVISION.into(), GIT_REVISION.into()),
    ];
    // The Saltelli design's structure: the analysis refuses anything but the complete design.
    if let Some(design) = spec.sampler().saltelli() {
        md.push((keys::SALTELLI.into(), design.metadata_json().to_string()));
    }
    md
}

/// Write one part (rows sorted by run_id) atomically and make the rename durable.
pub fn write_part(
    dir: &Path,
    spec: &CampaignSpec,
    kind: Kind,
    shard: Shard,
    rows: &mut [Row],
) -> io::Result<PathBuf> {
    rows.sort_by_key(|r| r.run_id);
    let name = PartName {
        kind,
        hash8: spec.hash8().to_string(),
        shard,
        first_run_id: rows[0].run_id,
    };
    let path = dir.join(name.file_name());
    let pitch = kind == Kind::Runs && spec.pitch_history_points.is_some();
    let cols = columns(&spec.dims, &spec.events, rows, kind, pitch);
    let mut md = file_metadata(spec, kind, shard);
    let batch = table::record_batch(&cols, table::schema(&cols, &md))?;
    md.push((keys::ROWS_SHA256.into(), checksum::of_batch(&batch)?));
    table::write_batch(&path, &batch, &md, codec(spec))?;
    sync_dir(dir);
    Ok(path)
}

/// The Parquet codec of `[output] compression`.
pub(crate) fn codec(spec: &CampaignSpec) -> parquet::basic::Compression {
    match spec.output.compression {
        Compression::Zstd => parquet::basic::Compression::ZSTD(Default::default()),
        Compression::None => parquet::basic::Compression::UNCOMPRESSED,
    }
}

/// fsync a directory so a rename survives a power cut (best effort: not every OS allows it).
pub fn sync_dir(dir: &Path) {
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// What a failed write in `dir` did not say itself. The Parquet writer can hide the OS error
/// (disk full comes out as "transport error"), so when `e` carries no OS error a small probe
/// write in the directory names the cause: ` (the directory refuses writes: ...)`, or nothing.
pub fn write_probe_note(e: &std::io::Error, dir: &Path) -> String {
    let mut msg = String::new();
    if e.raw_os_error().is_none() {
        let probe = dir.join(format!(".probe-{}", std::process::id()));
        let r = (|| {
            use std::io::Write;
            let mut f = File::create(&probe)?;
            f.write_all(&[0u8; 1 << 20])?;
            f.sync_all()
        })();
        let _ = std::fs::remove_file(&probe);
        if let Err(pe) = r {
            msg.push_str(&format!(" (the directory refuses writes: {pe})"));
        }
    }
    msg
}

/// Key-value metadata of a Parquet file.
pub fn read_metadata(path: &Path) -> io::Result<HashMap<String, String>> {
    let b =
        ParquetRecordBatchReaderBuilder::try_new(File::open(path)?).map_err(io::Error::other)?;
    Ok(footer_kv(&b))
}

fn footer_kv(b: &ParquetRecordBatchReaderBuilder<File>) -> HashMap<String, String> {
    let mut out = HashMap::new();
    if let Some(kv) = b.metadata().file_metadata().key_value_metadata() {
        for e in kv {
            out.insert(e.key.clone(), e.value.clone().unwrap_or_default());
        }
    }
    out
}

/// The run_ids of a part after checking every row against the part's checksum (`--resume`
/// trusts what it keeps); a damaged part is an `InvalidData` error.
pub fn read_run_ids_verified(path: &Path) -> io::Result<Vec<u64>> {
    let (names, rows) = read_cells(path)?;
    let idx = names
        .iter()
        .position(|n| n == "run_id")
        .ok_or_else(|| io::Error::other(format!("{} has no run_id column", path.display())))?;
    rows.iter()
        .map(|r| match r[idx] {
            Cell::I64(v) if v >= 0 => Ok(v as u64),
            ref other => Err(io::Error::other(format!(
                "{}: run_id {other} is not a run id",
                path.display()
            ))),
        })
        .collect()
}

/// The run_id column of a part (only that column is decoded).
pub fn read_run_ids(path: &Path) -> io::Result<Vec<u64>> {
    let b =
        ParquetRecordBatchReaderBuilder::try_new(File::open(path)?).map_err(io::Error::other)?;
    let idx = b
        .schema()
        .index_of("run_id")
        .map_err(|_| io::Error::other(format!("{} has no run_id column", path.display())))?;
    let mask = ProjectionMask::roots(b.parquet_schema(), [idx]);
    let reader = b.with_projection(mask).build().map_err(io::Error::other)?;
    let mut out = Vec::new();
    for batch in reader {
        let batch = batch.map_err(io::Error::other)?;
        let col = batch
            .column(0)
            .as_any()
            .downcast_ref::<Int64Array>()
            .ok_or_else(|| io::Error::other("run_id is not Int64"))?;
        out.extend(col.values().iter().map(|v| *v as u64));
    }
    Ok(out)
}

/// One decoded cell (f64 kept as bits, so comparisons and hashes are exact).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Cell {
    Null,
    I64(i64),
    U64(u64),
    F64(u64),
    Bool(bool),
    Str(String),
    ListF64(Vec<u64>),
}

/// A cell as a person reads it: numbers as values (shortest round-trip form, which tells two
/// different bit patterns apart), not bits. (`Debug` stays the bit-exact form that content
/// hashes use.)
impl std::fmt::Display for Cell {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Cell::Null => write!(f, "null"),
            Cell::I64(v) => write!(f, "{v}"),
            Cell::U64(v) => write!(f, "{v}"),
            Cell::F64(b) => write!(f, "{:?}", f64::from_bits(*b)),
            Cell::Bool(v) => write!(f, "{v}"),
            Cell::Str(v) => write!(f, "{v:?}"),
            Cell::ListF64(v) => {
                let items: Vec<String> = v
                    .iter()
                    .map(|b| format!("{:?}", f64::from_bits(*b)))
                    .collect();
                write!(f, "[{}]", items.join(", "))
            }
        }
    }
}

impl Cell {
    pub fn f64(&self) -> Option<f64> {
        match self {
            Cell::F64(b) => Some(f64::from_bits(*b)),
            _ => None,
        }
    }
}

fn field_names(b: &ParquetRecordBatchReaderBuilder<File>) -> Vec<String> {
    b.schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect()
}

/// The column names of a Parquet file (only its footer is read).
pub fn column_names(path: &Path) -> io::Result<Vec<String>> {
    let b =
        ParquetRecordBatchReaderBuilder::try_new(File::open(path)?).map_err(io::Error::other)?;
    Ok(field_names(&b))
}

/// All rows of a part: column names and cells, checked against the part's checksum (see
/// [`checksum`]; a damaged part is an `InvalidData` error naming it).
pub fn read_cells(path: &Path) -> io::Result<(Vec<String>, Vec<Vec<Cell>>)> {
    let b =
        ParquetRecordBatchReaderBuilder::try_new(File::open(path)?).map_err(io::Error::other)?;
    let names = field_names(&b);
    let footer = footer_kv(&b);
    let mut hasher = RowsHasher::new(b.schema());
    let reader = b.build().map_err(io::Error::other)?;
    let mut rows = Vec::new();
    for batch in reader {
        let batch = batch.map_err(io::Error::other)?;
        hasher.update(&batch)?;
        append_cells(&batch, &mut rows)?;
    }
    checksum::check(path, &footer, hasher.finish())?;
    Ok((names, rows))
}

fn append_cells(batch: &RecordBatch, rows: &mut Vec<Vec<Cell>>) -> io::Result<()> {
    let start = rows.len();
    for _ in 0..batch.num_rows() {
        rows.push(Vec::with_capacity(batch.num_columns()));
    }
    for col in batch.columns() {
        let any = col.as_any();
        for i in 0..batch.num_rows() {
            let cell = if col.is_null(i) {
                Cell::Null
            } else if let Some(a) = any.downcast_ref::<Int64Array>() {
                Cell::I64(a.value(i))
            } else if let Some(a) = any.downcast_ref::<UInt64Array>() {
                Cell::U64(a.value(i))
            } else if let Some(a) = any.downcast_ref::<Float64Array>() {
                Cell::F64(a.value(i).to_bits())
            } else if let Some(a) = any.downcast_ref::<BooleanArray>() {
                Cell::Bool(a.value(i))
            } else if let Some(a) = any.downcast_ref::<StringArray>() {
                Cell::Str(a.value(i).to_string())
            } else if let Some(a) = any.downcast_ref::<ListArray>() {
                let v = a.value(i);
                let v = v
                    .as_any()
                    .downcast_ref::<Float64Array>()
                    .ok_or_else(|| io::Error::other("list of non-doubles"))?;
                Cell::ListF64(v.values().iter().map(|x| x.to_bits()).collect())
            } else {
                return Err(io::Error::other(format!(
                    "unexpected column type {}",
                    col.data_type()
                )));
            };
            rows[start + i].push(cell);
        }
    }
    Ok(())
}

/// Feed every row of a part into the statistics (only the needed columns are decoded).
pub fn accumulate_stats(
    path: &Path,
    stats: &mut crate::campaign::stats::CampaignStats,
) -> io::Result<u64> {
    accumulate_stats_below(path, stats, None)
}

/// [`accumulate_stats`] over the rows whose run_id is below `limit` (a stopped campaign's
/// result), or every row.
pub fn accumulate_stats_below(
    path: &Path,
    stats: &mut crate::campaign::stats::CampaignStats,
    limit: Option<u64>,
) -> io::Result<u64> {
    let b =
        ParquetRecordBatchReaderBuilder::try_new(File::open(path)?).map_err(io::Error::other)?;
    let schema = b.schema().clone();
    let want: Vec<&str> = ["run_id", "status", "line_sail", "danger_clearance_m"]
        .into_iter()
        .chain(crate::campaign::stats::MAIN_METRICS.iter().copied())
        .collect();
    let event_columns: Vec<String> = schema
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .filter(|n| n.starts_with(crate::campaign::events::COLUMN_PREFIX))
        .collect();
    let mut idx: Vec<usize> = want
        .iter()
        .copied()
        .chain(event_columns.iter().map(String::as_str))
        .filter_map(|n| schema.index_of(n).ok())
        .collect();
    idx.sort();
    idx.dedup();
    let mask = ProjectionMask::roots(b.parquet_schema(), idx);
    let reader = b.with_projection(mask).build().map_err(io::Error::other)?;
    let mut n = 0;
    for batch in reader {
        let mut batch = batch.map_err(io::Error::other)?;
        if let Some(limit) = limit {
            let ids = batch
                .column_by_name("run_id")
                .and_then(|c| c.as_any().downcast_ref::<Int64Array>().cloned())
                .ok_or_else(|| io::Error::other("no Int64 run_id column"))?;
            let keep: arrow_array::BooleanArray = ids
                .iter()
                .map(|id| Some(id.is_some_and(|v| (v as u64) < limit)))
                .collect();
            batch = arrow_select::filter::filter_record_batch(&batch, &keep)
                .map_err(io::Error::other)?;
        }
        n += batch.num_rows() as u64;
        stats.rows += batch.num_rows() as u64;
        let col = |name: &str| batch.column_by_name(name).cloned();
        if let Some(c) = col("status") {
            let a = c
                .as_any()
                .downcast_ref::<StringArray>()
                .map(|a| a.to_owned());
            if let Some(a) = a {
                for i in 0..a.len() {
                    let status = RunStatus::parse_cell((!a.is_null(i)).then(|| a.value(i)))
                        .map_err(|e| io::Error::other(format!("{}: {e}", path.display())))?;
                    *stats
                        .status_counts
                        .entry(status.as_str().to_string())
                        .or_insert(0) += 1;
                }
            }
        }
        if let Some(c) = col("line_sail") {
            if let Some(a) = c.as_any().downcast_ref::<BooleanArray>() {
                for i in 0..a.len() {
                    stats.line_sail.add((!a.is_null(i)).then(|| a.value(i)));
                }
            }
        }
        for name in &event_columns {
            let p = stats.event_mut(name);
            if let Some(a) = col(name)
                .as_ref()
                .and_then(|c| c.as_any().downcast_ref::<BooleanArray>())
            {
                for i in 0..a.len() {
                    p.add((!a.is_null(i)).then(|| a.value(i)));
                }
            }
        }
        let f64s = |c: Option<Arc<dyn Array>>| -> Vec<Option<f64>> {
            match c {
                Some(c) => match c.as_any().downcast_ref::<Float64Array>() {
                    Some(a) => (0..a.len())
                        .map(|i| (!a.is_null(i)).then(|| a.value(i)))
                        .collect(),
                    None => Vec::new(),
                },
                None => Vec::new(),
            }
        };
        for v in f64s(col("danger_clearance_m")) {
            stats
                .danger_strike
                .add(v.filter(|x| x.is_finite()).map(|x| x < 0.0));
        }
        for (name, sk) in stats.metrics.iter_mut() {
            for x in f64s(col(name)).into_iter().flatten() {
                sk.add(x);
            }
        }
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::Cell;

    #[test]
    fn rerun_mismatch_shows_values_not_bits() {
        let bits = 4613588847309030652u64;
        assert_eq!(
            Cell::F64(bits).to_string(),
            format!("{:?}", f64::from_bits(bits))
        );
        assert_eq!(Cell::F64(0.1f64.to_bits()).to_string(), "0.1");
        assert_eq!(Cell::ListF64(vec![1.5f64.to_bits()]).to_string(), "[1.5]");
        assert_eq!(Cell::Null.to_string(), "null");
        assert_eq!(Cell::Str("ok".into()).to_string(), "\"ok\"");
    }
}

#[cfg(test)]
mod status_tests {
    use crate::campaign::stats::CampaignStats;
    use crate::output::table::{write_parquet, Column, ColumnData};

    /// A part whose status column holds `status` (one row).
    fn part_with_status(status: Option<&str>) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!(
            "airdrop-status-{}-{}",
            std::process::id(),
            status.unwrap_or("null")
        ));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("part.parquet");
        let cols = [
            Column::new("run_id", "", ColumnData::I64(vec![Some(0)])),
            Column::new(
                "status",
                "-",
                ColumnData::Str(vec![status.map(str::to_string)]),
            ),
        ];
        write_parquet(&path, &cols, &[]).unwrap();
        path
    }

    #[test]
    fn a_part_with_an_unknown_or_null_status_is_refused() {
        let path = part_with_status(Some("no_exit"));
        let mut stats = CampaignStats::default();
        super::accumulate_stats(&path, &mut stats).unwrap();
        assert_eq!(stats.status_counts.get("no_exit"), Some(&1));
        for (bad, said) in [
            (Some("stuck"), "unknown run status 'stuck'"),
            (None, "null"),
        ] {
            let path = part_with_status(bad);
            let e = super::accumulate_stats(&path, &mut CampaignStats::default()).unwrap_err();
            let e = e.to_string();
            assert!(e.contains(said) && e.contains("part.parquet"), "{e}");
        }
    }
}
