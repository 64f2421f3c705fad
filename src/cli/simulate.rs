//! `airdrop simulate`: one deterministic run.

use std::path::PathBuf;

use clap::Args;

use super::load_scenario;
use crate::error::Error;
use crate::model::Model;
use crate::run::{run, RunTrace, Workspace};

#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// Scenario TOML file (default: the built-in heavy-cargo scenario).
    pub scenario: Option<PathBuf>,
    /// Override a scenario field by dotted path, e.g. --set bay.friction=0.2 (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
    /// Run seed (random wind).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Write the time history of both phases to this Parquet file.
    #[arg(long, value_name = "FILE.parquet")]
    pub trace: Option<PathBuf>,
    /// Keep every N-th step in the trace (events are always kept).
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub trace_every: usize,
}

pub fn simulate(a: &SimulateArgs) -> Result<(), Error> {
    let scenario = load_scenario(a.scenario.as_deref(), &a.set)?;
    let model = Model::build(&scenario)?;
    if a.trace_every == 0 {
        return Err(crate::error::InputError::new("--trace-every", 0, "must be >= 1").into());
    }
    let mut ws = Workspace::default();
    let mut trace = a.trace.as_ref().map(|_| RunTrace::new(a.trace_every));
    let summary = run(&model, a.seed, &mut ws, trace.as_mut());
    if let (Some(path), Some(trace)) = (&a.trace, &trace) {
        crate::output::trace::write_run_trace(
            path,
            trace,
            &scenario,
            a.seed,
            &[crate::output::trace::summary_metadata(&summary)],
        )
        .map_err(|e| Error::io("writing trace", path, e))?;
    }
    if a.json {
        println!("{}", summary.to_json());
    } else {
        print!("{}", summary.to_text());
    }
    Ok(())
}
