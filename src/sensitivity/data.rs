//! A campaign's inputs, outputs and event read for the analysis: only the needed columns of
//! each part (a projection), part after part, rows put in run_id order.

use crate::file_metadata as keys;
use std::collections::HashMap;
use std::fs::File;
use std::path::Path;

use arrow_array::{Array, BooleanArray, Float64Array, Int64Array, StringArray};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::ProjectionMask;

use crate::campaign::collect::find_parts;
use crate::campaign::events::Event;
use crate::campaign::stats::MAIN_METRICS;
use crate::error::{Error, Result};
use crate::outcome::RunStatus;
use crate::sensitivity::sobol::Layout;
use crate::summary::{FieldKind, FieldValue, SUMMARY_FIELDS};

/// The analytic test model's output (a campaign over an `[analytic]` scenario).
pub const ANALYTIC_OUTPUT: &str = "analytic_y";

/// What the analysis reads.
#[derive(Clone, Debug)]
pub struct CampaignData {
    pub run_ids: Vec<u64>,
    /// Dispersed inputs (column, values) in dimension order.
    pub inputs: Vec<(String, Vec<f64>)>,
    /// Outputs (column, values; None where undefined).
    pub outputs: Vec<(String, Vec<Option<f64>>)>,
    /// Outputs asked for by default but null in every run (named in a note).
    pub all_null: Vec<String>,
    pub event: Option<(String, Vec<Option<bool>>)>,
    pub sampler: String,
    /// The campaign's run count.
    pub runs: u64,
    /// A Saltelli design's structure (`airdrop.saltelli`).
    pub saltelli: Option<(Layout, u64)>,
}

/// How the event is named on the command line.
#[derive(Clone, Debug)]
pub enum EventSource {
    /// A boolean column (`line_sail`, `event_<name>`).
    Column(String),
    /// An expression on summary fields.
    Expr(Event),
}

fn refused(msg: String) -> Error {
    Error::BadCampaign(msg)
}

/// Read `dir` (a campaign directory or merged file). `outputs` None: the main metrics (and
/// `analytic_y`) that the parts hold. `event`: a boolean column name, an `[events]` name, or an
/// expression.
pub fn read(dir: &Path, outputs: Option<&[String]>, event: Option<&str>) -> Result<CampaignData> {
    let parts = find_parts(dir)?;
    let md = &parts.metadata;
    let dispersed: Vec<serde_json::Value> = md
        .get(keys::DISPERSED)
        .and_then(|t| serde_json::from_str(t).ok())
        .ok_or_else(|| refused(format!("{}: no airdrop.dispersed metadata", dir.display())))?;
    let input_names: Vec<String> = dispersed
        .iter()
        .filter_map(|d| d["column"].as_str().map(str::to_string))
        .collect();
    let schema_names = column_names(&parts.files[0])?;
    let has = |c: &str| schema_names.iter().any(|n| n == c);
    let explicit = outputs.is_some();
    let output_names: Vec<String> = match outputs {
        Some(list) => {
            for o in list {
                if !has(o) {
                    return Err(refused(format!(
                        "--outputs: {o} is not a column of {} (outputs are summary fields such as departure_time_s)",
                        dir.display()
                    )));
                }
                if input_names.contains(o) {
                    return Err(refused(format!(
                        "--outputs: {o} is an input of this campaign"
                    )));
                }
            }
            list.to_vec()
        }
        None => MAIN_METRICS
            .iter()
            .copied()
            .chain([ANALYTIC_OUTPUT])
            .filter(|c| has(c))
            .map(str::to_string)
            .collect(),
    };
    let event_source = match event {
        None => None,
        Some(text) => Some(resolve_event(text, md, &schema_names)?),
    };
    let mut wanted: Vec<String> = vec!["run_id".into()];
    wanted.extend(input_names.iter().cloned());
    wanted.extend(output_names.iter().cloned());
    let expr_fields: Vec<usize> = match &event_source {
        Some(EventSource::Column(c)) => {
            wanted.push(c.clone());
            Vec::new()
        }
        Some(EventSource::Expr(e)) => {
            let f = e.fields();
            wanted.extend(f.iter().map(|&i| SUMMARY_FIELDS[i].name.to_string()));
            f
        }
        None => Vec::new(),
    };
    wanted.sort();
    wanted.dedup();

    let mut cols: HashMap<String, Column> = HashMap::new();
    for f in &parts.files {
        read_part(f, &wanted, &mut cols)?;
    }
    let take = |cols: &mut HashMap<String, Column>, name: &str| {
        cols.remove(name)
            .ok_or_else(|| refused(format!("{}: no column {name} in every part", dir.display())))
    };
    let run_ids: Vec<u64> = match take(&mut cols, "run_id")? {
        Column::F64(v) => v.iter().map(|x| x.unwrap_or(-1.0) as u64).collect(),
        _ => return Err(refused("run_id is not an integer column".into())),
    };
    let mut order: Vec<usize> = (0..run_ids.len()).collect();
    order.sort_by_key(|&i| run_ids[i]);
    let numbers = |c: Column, name: &str| -> Result<Vec<Option<f64>>> {
        match c {
            Column::F64(v) => Ok(order
                .iter()
                .map(|&i| v[i].filter(|x| x.is_finite()))
                .collect()),
            _ => Err(refused(format!("{name} is not a numeric column"))),
        }
    };
    let mut inputs = Vec::new();
    for name in &input_names {
        let v = numbers(take(&mut cols, name)?, name)?;
        inputs.push((
            name.clone(),
            v.into_iter()
                .map(|x| x.unwrap_or(f64::NAN))
                .collect::<Vec<f64>>(),
        ));
    }
    if inputs.iter().any(|(_, v)| v.iter().any(|x| x.is_nan())) {
        return Err(refused(format!(
            "{}: an input column holds a null or non-finite value",
            dir.display()
        )));
    }
    let mut outputs = Vec::new();
    let mut all_null = Vec::new();
    for name in &output_names {
        let c = cols
            .get(name)
            .cloned()
            .ok_or_else(|| refused(format!("no column {name}")))?;
        let v = numbers(c, name)?;
        if !explicit && v.iter().all(|x| x.is_none()) {
            all_null.push(name.clone());
            continue;
        }
        outputs.push((name.clone(), v));
    }
    let event = match event_source {
        None => None,
        Some(EventSource::Column(c)) => {
            let v = match cols.remove(&c) {
                Some(Column::Bool(v)) => order.iter().map(|&i| v[i]).collect(),
                _ => return Err(refused(format!("--event: {c} is not a boolean column"))),
            };
            Some((c, v))
        }
        Some(EventSource::Expr(e)) => {
            let n = order.len();
            let field_cols: Vec<(usize, Column)> = expr_fields
                .iter()
                .map(|&f| {
                    (
                        f,
                        cols.get(SUMMARY_FIELDS[f].name)
                            .cloned()
                            .unwrap_or(Column::F64(vec![None; n])),
                    )
                })
                .collect();
            let mut values: Vec<FieldValue<'_>> = SUMMARY_FIELDS
                .iter()
                .map(|f| match f.kind {
                    FieldKind::F64 => FieldValue::F64(None),
                    FieldKind::Bool => FieldValue::Bool(None),
                    FieldKind::Str => FieldValue::Str(None),
                    FieldKind::Status => FieldValue::Status(RunStatus::default()),
                    FieldKind::ListF64 => FieldValue::ListF64(&[]),
                })
                .collect();
            let mut out = Vec::with_capacity(n);
            for &i in &order {
                for (f, c) in &field_cols {
                    values[*f] = match c {
                        Column::F64(v) => FieldValue::F64(v[i]),
                        Column::Bool(v) => FieldValue::Bool(v[i]),
                        Column::Str(v) => FieldValue::Str(v[i].as_deref()),
                        Column::Status(v) => FieldValue::Status(v[i]),
                    };
                }
                out.push(e.eval_values(&values));
            }
            Some((e.text.clone(), out))
        }
    };
    let run_ids: Vec<u64> = order.iter().map(|&i| run_ids[i]).collect();
    let saltelli = md.get(keys::SALTELLI).and_then(|t| {
        let v: serde_json::Value = serde_json::from_str(t).ok()?;
        Some((
            Layout {
                d: v["inputs"].as_u64()? as usize,
                second_order: v["second_order"].as_bool()?,
            },
            v["base_points"].as_u64()?,
        ))
    });
    Ok(CampaignData {
        run_ids,
        inputs,
        outputs,
        all_null,
        event,
        sampler: md.get(keys::SAMPLER).cloned().unwrap_or_default(),
        runs: parts.runs,
        saltelli,
    })
}

/// A boolean column (as named, or `event_<name>` of the campaign's `[events]`), else an
/// expression.
fn resolve_event(
    text: &str,
    md: &HashMap<String, String>,
    schema: &[String],
) -> Result<EventSource> {
    let text = text.trim();
    for c in [
        text.to_string(),
        format!("{}{text}", crate::campaign::events::COLUMN_PREFIX),
    ] {
        if schema.contains(&c) {
            return Ok(EventSource::Column(c));
        }
    }
    let _ = md;
    Event::parse("event", text)
        .map(EventSource::Expr)
        .map_err(|e| refused(format!("--event: {text} is neither a boolean column, an [events] name of the campaign, nor a valid expression: {}", e.rule)))
}

/// Column values as read (integers as doubles).
#[derive(Clone, Debug)]
enum Column {
    F64(Vec<Option<f64>>),
    Bool(Vec<Option<bool>>),
    Str(Vec<Option<String>>),
    /// The `status` column, its names parsed.
    Status(Vec<RunStatus>),
}

fn column_names(path: &Path) -> Result<Vec<String>> {
    let file = File::open(path).map_err(|e| Error::io("reading", path, e))?;
    let b = ParquetRecordBatchReaderBuilder::try_new(file)
        .map_err(|e| Error::parquet("reading", path, e))?;
    Ok(b.schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect())
}

fn read_part(path: &Path, wanted: &[String], cols: &mut HashMap<String, Column>) -> Result<()> {
    let parquet = |e| Error::parquet("reading", path, e);
    let file = File::open(path).map_err(|e| Error::io("reading", path, e))?;
    let b = ParquetRecordBatchReaderBuilder::try_new(file).map_err(parquet)?;
    let schema = b.schema().clone();
    let idx: Vec<usize> = wanted
        .iter()
        .filter_map(|w| schema.index_of(w).ok())
        .collect();
    let mask = ProjectionMask::roots(b.parquet_schema(), idx);
    let reader = b
        .with_batch_size(65_536)
        .with_projection(mask)
        .build()
        .map_err(parquet)?;
    for batch in reader {
        let batch = batch.map_err(|e| Error::arrow(format!("reading {}", path.display()), e))?;
        for (field, array) in batch.schema().fields().iter().zip(batch.columns()) {
            let any = array.as_any();
            let n = array.len();
            let entry = cols.entry(field.name().clone());
            if let Some(a) = any.downcast_ref::<Float64Array>() {
                let e = entry.or_insert_with(|| Column::F64(Vec::new()));
                if let Column::F64(v) = e {
                    v.extend((0..n).map(|i| (!a.is_null(i)).then(|| a.value(i))));
                }
            } else if let Some(a) = any.downcast_ref::<Int64Array>() {
                let e = entry.or_insert_with(|| Column::F64(Vec::new()));
                if let Column::F64(v) = e {
                    v.extend((0..n).map(|i| (!a.is_null(i)).then(|| a.value(i) as f64)));
                }
            } else if let Some(a) = any.downcast_ref::<BooleanArray>() {
                let e = entry.or_insert_with(|| Column::Bool(Vec::new()));
                if let Column::Bool(v) = e {
                    v.extend((0..n).map(|i| (!a.is_null(i)).then(|| a.value(i))));
                }
            } else if let (Some(a), "status") =
                (any.downcast_ref::<StringArray>(), field.name().as_str())
            {
                let e = entry.or_insert_with(|| Column::Status(Vec::new()));
                if let Column::Status(v) = e {
                    for i in 0..n {
                        let cell = (!a.is_null(i)).then(|| a.value(i));
                        v.push(
                            RunStatus::parse_cell(cell)
                                .map_err(|e| refused(format!("{}: {e}", path.display())))?,
                        );
                    }
                }
            } else if let Some(a) = any.downcast_ref::<StringArray>() {
                let e = entry.or_insert_with(|| Column::Str(Vec::new()));
                if let Column::Str(v) = e {
                    v.extend((0..n).map(|i| (!a.is_null(i)).then(|| a.value(i).to_string())));
                }
            }
        }
    }
    Ok(())
}
