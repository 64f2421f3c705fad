//! Shared set-up of the phase-1 tests: the heavy-cargo scenario with dotted-path edits.
#![allow(dead_code)]

use airdrop_mc::model::extraction::{
    self, ExtractionModel, ExtractionOutcome, ExtractionTraceRow, ExtractionWorkspace,
};
use airdrop_mc::model::wind::WindField;
use airdrop_mc::model::EnvModel;
use airdrop_mc::run::Trace;
use airdrop_mc::scenario::{paths, Scenario};

pub fn scenario(edits: &[(&str, f64)]) -> Scenario {
    let mut s = Scenario::heavy_cargo();
    for (p, v) in edits {
        s = paths::set_f64(&s, p, *v).unwrap_or_else(|e| panic!("{p}: {e}"));
    }
    s
}

pub fn build(edits: &[(&str, f64)]) -> (ExtractionModel, EnvModel) {
    let s = scenario(edits);
    let env = EnvModel::build(&s).expect("environment");
    let m = ExtractionModel::build(&s, &env).expect("extraction model");
    (m, env)
}

/// Run phase 1 (calm air) with a trace of every `every`-th step and every event.
pub fn run(m: &ExtractionModel, every: usize) -> (ExtractionOutcome, Vec<ExtractionTraceRow>) {
    let mut ws = ExtractionWorkspace::default();
    let mut tr = Trace::new(every);
    let out = extraction::simulate(m, &WindField::calm(), &mut ws, Some(&mut tr));
    (out, tr.rows)
}

/// Run without trace.
pub fn run_plain(m: &ExtractionModel) -> ExtractionOutcome {
    let mut ws = ExtractionWorkspace::default();
    extraction::simulate(m, &WindField::calm(), &mut ws, None)
}

pub const G: f64 = 9.80665;
