//! `airdrop compare DIR_A DIR_B [--json]`: the paired difference B - A of every output of two
//! campaigns whose designs pair (same seed, sampler and run_ids; common random numbers), and the
//! share of runs whose status sequence changed. Designs that do not pair are refused (exit 2)
//! with the reason.

use std::path::PathBuf;

use clap::Args;

use crate::campaign::compare::{compare as compare_dirs, render};
use crate::error::Error;

#[derive(Args, Debug)]
pub struct CompareArgs {
    /// The reference campaign's directory (A).
    pub dir_a: PathBuf,
    /// The changed campaign's directory (B); differences are B - A.
    pub dir_b: PathBuf,
    /// Print one JSON object: the pairing (shared inputs, inputs of one side only), per output
    /// n, the means, the mean difference and its 95 % paired-t interval, and the share of runs
    /// whose status sequence (and status) changed with a Wilson interval.
    #[arg(long)]
    pub json: bool,
}

/// What `compare --json` prints (the Python package's `compare` returns it too).
pub fn compare_json(a: &std::path::Path, b: &std::path::Path) -> Result<serde_json::Value, Error> {
    compare_dirs(a, b).map_err(|e| e.refusing_damage_as("DIR_A DIR_B"))
}

pub fn compare(a: &CompareArgs) -> Result<(), Error> {
    let j = compare_json(&a.dir_a, &a.dir_b)?;
    if a.json {
        println!("{j}");
    } else {
        print!("{}", render(&j));
    }
    Ok(())
}
