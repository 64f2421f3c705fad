//! The `airdrop` command line. Every bad input exits with code 2 and a message naming the field,
//! the value and the rule; nothing is written before the inputs are accepted.

pub mod bench;
pub mod compare;
pub mod merge;
pub mod plot;
pub mod report;
pub mod rerun;
pub mod run;
pub mod sensitivity;
pub mod simulate;
pub mod status;
pub mod surrogate;

use clap::{Parser, Subcommand};

use crate::error::{InputError, EXIT_BAD_INPUT};

#[derive(Parser, Debug)]
#[command(
    name = "airdrop",
    version,
    about = "Monte Carlo dispersion campaigns of cargo airdrops"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Simulate one run (phase 1, then phase 2) and print its summary.
    Simulate(simulate::SimulateArgs),
    /// Draw every chart a trace file or a campaign directory supports (PNG or SVG).
    Plot(plot::PlotArgs),
    /// One self-contained HTML report of a campaign: identity, summary with intervals, every chart.
    Report(report::ReportArgs),
    /// Run a Monte Carlo campaign (or one shard of it) into a directory of Parquet parts.
    Run(run::RunArgs),
    /// Rerun one case of a campaign from its recorded inputs and check it gives the same row.
    Rerun(rerun::RerunArgs),
    /// Is a campaign complete? Missing, duplicated and failed run_ids, and its summary.
    Status(status::StatusArgs),
    /// Paired difference of every output of two campaigns whose designs pair (common random numbers).
    Compare(compare::CompareArgs),
    /// Which inputs drive each output (rank correlations, PRCC, SRRC, Sobol' indices) and an event (KS).
    Sensitivity(sensitivity::SensitivityArgs),
    /// Merge a campaign's parts into one Parquet file sorted by run_id.
    Merge(merge::MergeArgs),
    /// Throughput figures (ns per node-step, runs/s per core, parallel speedup); --check for CI.
    Bench(bench::BenchArgs),
    /// Status recogniser and pitch-history surrogate: train, eval, predict.
    Surrogate(surrogate::SurrogateArgs),
}

/// Run the CLI; returns the process exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { EXIT_BAD_INPUT } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    let result = match cli.command {
        Command::Simulate(a) => simulate::simulate(&a),
        Command::Plot(a) => plot::plot(&a),
        Command::Report(a) => report::report(&a),
        Command::Run(a) => run::run(&a),
        Command::Rerun(a) => rerun::rerun(&a),
        Command::Status(a) => status::status(&a),
        Command::Compare(a) => compare::compare(&a),
        Command::Merge(a) => merge::merge(&a),
        Command::Sensitivity(a) => sensitivity::sensitivity(&a),
        Command::Surrogate(a) => surrogate::surrogate(&a),
        Command::Bench(a) => bench::bench(&a),
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            // The message and every cause behind it, on one line.
            eprintln!("error: {}", e.report());
            e.exit_code()
        }
    }
}

/// Load a scenario file, or the built-in default, and apply `--set` assignments in order.
pub fn load_scenario(
    file: Option<&std::path::Path>,
    sets: &[String],
) -> Result<crate::scenario::Scenario, InputError> {
    use crate::scenario::{paths, Scenario};
    let mut s = match file {
        None => Scenario::heavy_cargo(),
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| {
                InputError::new(p.display().to_string(), "", format!("cannot be read: {e}"))
            })?;
            Scenario::from_toml_str(&text, &p.display().to_string())?
        }
    };
    for a in sets {
        let (path, value) = paths::split_assignment(a)?;
        s = paths::set_from_str(&s, path, value)?;
    }
    Ok(s)
}
