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

/// The trace's fixed columns, in file order (the danger-point columns
/// `danger_<name>_x_m` / `_y_m` follow them): one table for the writer, the readers
/// (`plot::trace_data`) and the docs.
macro_rules! trace_columns {
    ($($name:ident = $col:literal, $unit:literal, $meaning:literal;)*) => {
        /// The names of the trace's fixed columns.
        pub mod col {
            $(
                #[doc = $meaning]
                pub const $name: &str = $col;
            )*
        }
        /// Every fixed column: (name, unit, meaning), in file order.
        pub const TRACE_COLUMNS: &[(&str, &str, &str)] = &[$(($col, $unit, $meaning)),*];
    };
}

trace_columns! {
    T_S = "t_s", "s", "Time from the start of the row's phase.";
    PHASE = "phase", "", "1 (extraction: the payload's CG) or 2 (line straightening: one line node).";
    NODE = "node", "", "Phase 2: the node's index from the payload (0). Null in phase 1.";
    X_M = "x_m", "m", "Phase 1: CG x in the bay frame (aft); phase 2: node x in the ground frame (forward).";
    Y_M = "y_m", "m", "Phase 1: CG y in the bay frame (up); phase 2: node y in the ground frame (up).";
    VX_MPS = "vx_mps", "m/s", "Phase 1: CG velocity x in the bay frame.";
    VY_MPS = "vy_mps", "m/s", "Phase 1: CG velocity y in the bay frame.";
    EVENT = "event", "-", "Phase 1: the row is an event (a status change or an impact), not a grid step.";
    THETA_DEG = "theta_deg", "deg", "Phase 1: pitch.";
    PITCH_RATE_DPS = "pitch_rate_dps", "deg/s", "Phase 1: pitch rate.";
    PITCH_ACCEL_DPS2 = "pitch_accel_dps2", "deg/s^2", "Phase 1: pitch acceleration.";
    STATUS = "status", "-", "Phase 1: the contact status (FLAT_FLOOR, TIP_BREAK, ..., CLEAR).";
    TENSION_N = "tension_n", "N", "Phase 2: tension of the segment from the node towards the pilot (0 for the pilot).";
    OVERLOAD_X_G = "overload_x_g", "g", "Phase 2: the node's specific force x over g.";
    OVERLOAD_Y_G = "overload_y_g", "g", "Phase 2: the node's specific force y over g.";
}

/// The docs table of the trace's columns (docs/plots.md contains it verbatim).
pub fn markdown_table() -> String {
    let mut s = String::from("| column | unit | value |\n|---|---|---|\n");
    for (name, unit, meaning) in TRACE_COLUMNS {
        s.push_str(&format!("| `{name}` | {unit} | {meaning} |\n"));
    }
    s.push_str(
        "| `danger_<name>_x_m`, `danger_<name>_y_m` | m | Phase 1: each danger point in the bay frame. |\n",
    );
    s
}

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
    // In the order of TRACE_COLUMNS.
    let data = [
        ColumnData::F64(t),
        ColumnData::I64(phase),
        ColumnData::I64(node),
        ColumnData::F64(x),
        ColumnData::F64(y),
        ColumnData::F64(vx),
        ColumnData::F64(vy),
        ColumnData::Bool(event),
        ColumnData::F64(theta),
        ColumnData::F64(rate),
        ColumnData::F64(accel),
        ColumnData::Str(status),
        ColumnData::F64(tension),
        ColumnData::F64(ox),
        ColumnData::F64(oy),
    ];
    const _: () = assert!(TRACE_COLUMNS.len() == 15);
    let mut cols: Vec<Column> = TRACE_COLUMNS
        .iter()
        .zip(data)
        .map(|(&(name, unit, _), d)| Column::new(name, unit, d))
        .collect();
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
