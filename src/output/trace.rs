//! `simulate --trace FILE.parquet`: the time history of both phases in one long table.
//!
//! Rows with `phase` = 1 are the payload's CG in the bay frame (x aft, y up), one per traced
//! instant (every N-th step, and every event with `event` = true), with its velocity;
//! rows with `phase` = 2 are line nodes in the ground frame (x forward, y up), one per node per
//! traced instant. Columns that do not apply to a row are null.

use crate::file_metadata as keys;
use std::path::Path;

use arrow_array::RecordBatch;

use crate::output::table::{record_batch, schema, write_parquet, Column, ColumnData};
use crate::run::RunTrace;
use crate::scenario::Scenario;

pub fn write_trace(
    path: &Path,
    trace: &RunTrace,
    danger_names: &[String],
    metadata: &[(String, String)],
) -> std::io::Result<()> {
    write_parquet(path, &trace_columns(trace, danger_names), metadata)
}

/// The trace's columns (the schema of the module doc), danger-point columns named after
/// `danger_names`.
fn trace_columns(trace: &RunTrace, danger_names: &[String]) -> Vec<Column> {
    let p1 = &trace.extraction.rows;
    let p2 = &trace.line.rows;
    let n = p1.len() + p2.len();
    let mut t = Vec::with_capacity(n);
    let mut phase = Vec::with_capacity(n);
    let mut node = Vec::with_capacity(n);
    let mut x = Vec::with_capacity(n);
    let mut y = Vec::with_capacity(n);
    let mut vx = Vec::with_capacity(n);
    let mut vy = Vec::with_capacity(n);
    let mut event = Vec::with_capacity(n);
    let mut theta = Vec::with_capacity(n);
    let mut rate = Vec::with_capacity(n);
    let mut accel = Vec::with_capacity(n);
    let mut status = Vec::with_capacity(n);
    let mut tension = Vec::with_capacity(n);
    let mut ox = Vec::with_capacity(n);
    let mut oy = Vec::with_capacity(n);
    type XyColumns = (Vec<Option<f64>>, Vec<Option<f64>>);
    let mut danger: Vec<XyColumns> =
        vec![(Vec::with_capacity(n), Vec::with_capacity(n)); danger_names.len()];
    for r in p1 {
        t.push(Some(r.t_s));
        phase.push(Some(1));
        node.push(None);
        x.push(Some(r.x_m));
        y.push(Some(r.y_m));
        vx.push(Some(r.vx_mps));
        vy.push(Some(r.vy_mps));
        event.push(Some(r.event));
        theta.push(Some(r.theta_deg));
        rate.push(Some(r.pitch_rate_dps));
        accel.push(Some(r.pitch_accel_dps2));
        status.push(Some(r.status.to_string()));
        tension.push(None);
        ox.push(None);
        oy.push(None);
        for (k, d) in danger.iter_mut().enumerate() {
            let p = r.danger_points_m.get(k);
            d.0.push(p.map(|p| p[0]));
            d.1.push(p.map(|p| p[1]));
        }
    }
    for r in p2 {
        t.push(Some(r.t_s));
        phase.push(Some(2));
        node.push(Some(r.node as i64));
        x.push(Some(r.x_m));
        y.push(Some(r.y_m));
        vx.push(None);
        vy.push(None);
        event.push(None);
        theta.push(None);
        rate.push(None);
        accel.push(None);
        status.push(None);
        tension.push(Some(r.tension_n));
        ox.push(Some(r.overload_x_g));
        oy.push(Some(r.overload_y_g));
        for d in danger.iter_mut() {
            d.0.push(None);
            d.1.push(None);
        }
    }
    let mut cols = vec![
        Column::new("t_s", "s", ColumnData::F64(t)),
        Column::new("phase", "", ColumnData::I64(phase)),
        Column::new("node", "", ColumnData::I64(node)),
        Column::new("x_m", "m", ColumnData::F64(x)),
        Column::new("y_m", "m", ColumnData::F64(y)),
        Column::new("vx_mps", "m/s", ColumnData::F64(vx)),
        Column::new("vy_mps", "m/s", ColumnData::F64(vy)),
        Column::new("event", "-", ColumnData::Bool(event)),
        Column::new("theta_deg", "deg", ColumnData::F64(theta)),
        Column::new("pitch_rate_dps", "deg/s", ColumnData::F64(rate)),
        Column::new("pitch_accel_dps2", "deg/s^2", ColumnData::F64(accel)),
        Column::new("status", "-", ColumnData::Str(status)),
        Column::new("tension_n", "N", ColumnData::F64(tension)),
        Column::new("overload_x_g", "g", ColumnData::F64(ox)),
        Column::new("overload_y_g", "g", ColumnData::F64(oy)),
    ];
    for (name, (dx, dy)) in danger_names.iter().zip(danger) {
        cols.push(Column::new(
            format!("danger_{name}_x_m"),
            "m",
            ColumnData::F64(dx),
        ));
        cols.push(Column::new(
            format!("danger_{name}_y_m"),
            "m",
            ColumnData::F64(dy),
        ));
    }
    cols
}

/// Write the trace of one run of `scenario` with `seed`: the danger-point columns named from the
/// scenario, and the scenario, seed and engine version in the file metadata (what `airdrop plot`
/// reads), followed by `extra` metadata. The one writer behind `simulate --trace`,
/// `rerun --trace` and the traces a campaign keeps.
/// The run's summary as file metadata `airdrop.summary` (its `simulate --json` object), so
/// the charts of a trace can quote the summary's own figures.
pub fn summary_metadata(summary: &crate::summary::Summary) -> (String, String) {
    (keys::SUMMARY.to_string(), summary.to_json().to_string())
}

pub fn write_run_trace(
    path: &Path,
    trace: &RunTrace,
    scenario: &Scenario,
    seed: u64,
    extra: &[(String, String)],
) -> std::io::Result<()> {
    let (names, md) = run_trace_metadata(scenario, seed, extra);
    write_trace(path, trace, &names, &md)
}

/// Danger-point names and file metadata of a run's trace.
fn run_trace_metadata(
    scenario: &Scenario,
    seed: u64,
    extra: &[(String, String)],
) -> (Vec<String>, Vec<(String, String)>) {
    let names: Vec<String> = scenario
        .payload
        .danger_points
        .iter()
        .map(|d| d.name.clone())
        .collect();
    let mut md = vec![
        (keys::SCENARIO.to_string(), scenario.to_toml_string()),
        (keys::SEED.to_string(), seed.to_string()),
        (
            keys::ENGINE_VERSION.to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
    ];
    md.extend_from_slice(extra);
    (names, md)
}

/// The trace of one run as an Arrow record batch, the columns and metadata of
/// [`write_run_trace`] (the Python package hands it to pyarrow without a file).
pub fn run_trace_batch(
    trace: &RunTrace,
    scenario: &Scenario,
    seed: u64,
) -> std::io::Result<RecordBatch> {
    let (names, md) = run_trace_metadata(scenario, seed, &[]);
    let cols = trace_columns(trace, &names);
    record_batch(&cols, schema(&cols, &md))
}
