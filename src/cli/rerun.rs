//! `airdrop rerun DIR RUN_ID`: rerun one case of a campaign from its recorded inputs (base
//! scenario and dispersed paths from the file metadata, values and seed from its row) and check
//! that it reproduces the recorded row.

use crate::file_metadata as keys;
use std::path::PathBuf;

use clap::Args;

use crate::campaign::engine::evaluate_physics;
use crate::campaign::naming::Kind;
use crate::campaign::output::{self, Cell, Row};
use crate::campaign::spec::apply;
use crate::campaign::{Engine, Physics};
use crate::error::Error;
use crate::error::InputError;
use crate::run::{RunRecorder, RunTrace, Workspace};
use crate::scenario::Scenario;
use crate::surrogate::spec::SurrogateSpec;

#[derive(Args, Debug)]
pub struct RerunArgs {
    /// Campaign output directory.
    pub dir: PathBuf,
    /// The run to repeat.
    pub run_id: u64,
    /// Write the time history of both phases to this Parquet file.
    #[arg(long, value_name = "FILE.parquet")]
    pub trace: Option<PathBuf>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// The recorded row of `run_id`: (file, column names, cells, file metadata).
pub type Recorded = (
    PathBuf,
    Vec<String>,
    Vec<Cell>,
    std::collections::HashMap<String, String>,
);

pub fn find_row(dir: &std::path::Path, run_id: u64) -> Result<Recorded, Error> {
    let listing =
        crate::campaign::listing::list_dir(dir).map_err(|e| Error::io("reading", dir, e))?;
    for (path, pn) in &listing.parts {
        if pn.kind != Kind::Runs {
            continue;
        }
        let io = |e| Error::io("reading", path, e);
        let ids = output::read_run_ids(path).map_err(io)?;
        if let Some(i) = ids.iter().position(|id| *id == run_id) {
            let (names, mut rows) = output::read_cells(path).map_err(io)?;
            let md = output::read_metadata(path).map_err(io)?;
            return Ok((path.clone(), names, rows.swap_remove(i), md));
        }
    }
    Err(InputError::new(
        "RUN_ID",
        run_id,
        format!("no part in {} holds this run", dir.display()),
    )
    .into())
}

pub fn rerun(a: &RerunArgs) -> Result<(), Error> {
    let (path, names, cells, md) = find_row(&a.dir, a.run_id)?;
    let bad = |what: &str| Error::BadCampaign(format!("{}: {what}", path.display()));
    let base_text = md
        .get(keys::BASE_SCENARIO)
        .ok_or_else(|| bad("no airdrop.base_scenario metadata"))?;
    let base = Scenario::from_toml_str(base_text, "recorded base scenario")?;
    let dispersed: Vec<serde_json::Value> = serde_json::from_str(
        md.get(keys::DISPERSED)
            .ok_or_else(|| bad("no airdrop.dispersed metadata"))?,
    )
    .map_err(|e| bad(&format!("airdrop.dispersed: {e}")))?;
    let cell = |name: &str| names.iter().position(|n| n == name).map(|i| &cells[i]);
    let seed = match cell("seed") {
        Some(Cell::U64(s)) => *s,
        _ => return Err(bad("no seed column")),
    };
    let mut dims = Vec::new();
    let mut inputs = Vec::new();
    for d in &dispersed {
        let path_ = d["path"].as_str().ok_or_else(|| bad("dispersed path"))?;
        let column = d["column"]
            .as_str()
            .ok_or_else(|| bad("dispersed column"))?;
        let v = cell(column)
            .and_then(Cell::f64)
            .ok_or_else(|| bad(&format!("no input column {column}")))?;
        dims.push(crate::campaign::dim::Dim {
            path: path_.to_string(),
            column: column.to_string(),
            unit: d["unit"].as_str().unwrap_or("").to_string(),
            dist: crate::campaign::dist::Distribution::Fixed { value: v },
        });
        inputs.push(v);
    }
    // The campaign's pitch-history option, so the rerun row has the same columns.
    let pitch_points = match md.get(keys::CAMPAIGN_SPEC) {
        Some(text) => {
            SurrogateSpec::from_campaign_toml(text, keys::CAMPAIGN_SPEC)?.pitch_history_points
        }
        None => None,
    };
    let mut ws = Workspace::default();
    let mut trace = a.trace.as_ref().map(|_| RunTrace::new(1));
    let scenario = apply(&base, dims.iter().map(|d| d.path.as_str()), &inputs);
    let mut pitch_history_deg = Vec::new();
    let summary = match &scenario {
        Ok(s) => {
            let summary = evaluate_physics(s, seed, &mut ws, trace.as_mut());
            if pitch_points.is_some() {
                // A second, recorded run of the same case for the history (the summary of
                // either is the same: tracing only reads the state).
                let mut rec = RunRecorder::new(pitch_points, None);
                Physics.evaluate_recorded(s, seed, &mut ws, &mut rec);
                if rec.has_pitch {
                    pitch_history_deg = rec.pitch_history_deg.clone();
                }
            }
            summary
        }
        Err(e) => crate::campaign::engine::failed_summary(e.to_string()),
    };
    if let (Some(tp), Some(trace), Ok(s)) = (&a.trace, &trace, &scenario) {
        let extra = [
            (keys::RUN_ID.to_string(), a.run_id.to_string()),
            crate::output::trace::summary_metadata(&summary),
        ];
        crate::output::trace::write_run_trace(tp, trace, s, seed, &extra)
            .map_err(|e| Error::io("writing trace", tp, e))?;
    }
    let row = Row {
        run_id: a.run_id,
        seed,
        inputs,
        summary: summary.clone(),
        pitch_history_deg,
        rare: None,
    };
    let events = match md.get(keys::CAMPAIGN_SPEC) {
        Some(text) => crate::campaign::events::from_campaign_toml(text, keys::CAMPAIGN_SPEC)?,
        None => Vec::new(),
    };
    let fresh = output::row_cells(&dims, &events, &row, Kind::Runs, pitch_points.is_some());
    let mut diffs = Vec::new();
    for (name, c) in &fresh {
        match cell(name) {
            Some(old) if old == c => {}
            Some(old) => diffs.push(format!("  {name}: recorded {old}, rerun {c}")),
            None => diffs.push(format!("  {name}: not recorded, rerun {c}")),
        }
    }
    if a.json {
        println!("{}", summary.to_json());
    } else {
        print!("{}", summary.to_text());
    }
    if diffs.is_empty() {
        eprintln!(
            "run {} rerun from {}: identical to the recorded row",
            a.run_id,
            path.display()
        );
        Ok(())
    } else {
        Err(Error::Check(format!(
            "run {} rerun differs from the recorded row in {}:\n{}",
            a.run_id,
            path.display(),
            diffs.join("\n")
        )))
    }
}
