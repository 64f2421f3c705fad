//! `airdrop merge DIR --out FILE.parquet`: every part of a campaign directory (any set of parts,
//! also gathered from several machines) into one file sorted by run_id, metadata kept.

use std::path::PathBuf;

use clap::Args;

use super::status::collect_error;
use super::CliError;
use crate::campaign::collect::{completeness, find_parts, merge as merge_parts};

#[derive(Args, Debug)]
pub struct MergeArgs {
    /// Campaign output directory.
    pub dir: PathBuf,
    /// The merged Parquet file to write (atomically).
    #[arg(long, value_name = "FILE.parquet")]
    pub out: PathBuf,
}

pub fn merge(a: &MergeArgs) -> Result<(), CliError> {
    let parts = find_parts(&a.dir).map_err(collect_error)?;
    let (c, _) = completeness(&parts).map_err(collect_error)?;
    let n = merge_parts(&parts, &a.out).map_err(collect_error)?;
    println!(
        "merged {} part file(s) of campaign {} into {} ({} rows sorted by run_id)",
        parts.files.len(),
        parts.campaign_name,
        a.out.display(),
        n
    );
    if !c.complete {
        eprintln!(
            "warning: the campaign is incomplete ({} of {} run_ids missing); see `airdrop status`",
            c.missing_run_ids.len(),
            c.runs
        );
    }
    Ok(())
}
