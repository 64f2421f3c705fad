//! `airdrop status DIR`: is the campaign complete (every run_id exactly once)? Which run_ids are
//! missing, duplicated or failed; and the campaign summary. Works on any directory of parts
//! (one process, shards, or parts gathered from several machines) and on a merged file.
//! Exit code 0 when complete, 1 when not (or a part is damaged: its rows do not match its
//! checksum), 2 when DIR is not a campaign.

use std::path::PathBuf;

use clap::Args;

use crate::campaign::collect::{completeness_exact, find_parts, Completeness};
use crate::error::Error;

#[derive(Args, Debug)]
pub struct StatusArgs {
    /// Campaign output directory, or a merged .parquet file.
    pub dir: PathBuf,
    /// Print one JSON object: completeness, missing, failed, content hash, and under "summary"
    /// the whole end summary (counts by status, every event's probability with both intervals,
    /// exact percentiles of every numeric output).
    #[arg(long)]
    pub json: bool,
}

/// A directory that is not a campaign is refused as `DIR` (exit code 2); a damaged part or a
/// read failure is not (exit code 1: the campaign is not whole).
pub(crate) fn collect_error(e: Error) -> Error {
    e.refusing_input_as("DIR")
}

/// [`collect_error`] for commands that write from the parts (`merge`): a damaged part is
/// refused input too (exit code 2), not a read failure.
pub(crate) fn collect_error_refusing_damage(e: Error) -> Error {
    e.refusing_damage_as("DIR")
}

/// Show at most this many ids per list in the text output (all of them are in --json).
const SHOW: usize = 20;

fn list(ids: &[u64]) -> String {
    if ids.is_empty() {
        return "none".into();
    }
    let mut s: Vec<String> = ids.iter().take(SHOW).map(|i| i.to_string()).collect();
    if ids.len() > SHOW {
        s.push(format!("... ({} in all)", ids.len()));
    }
    s.join(", ")
}

fn list_missing(c: &Completeness) -> String {
    if c.missing_count == 0 {
        return "none".into();
    }
    let mut s: Vec<String> = c
        .missing_run_ids
        .iter()
        .take(SHOW)
        .map(|i| i.to_string())
        .collect();
    if c.missing_count > SHOW as u64 {
        s.push(format!("... ({} in all)", c.missing_count));
    }
    s.join(", ")
}

/// What `status --json` prints (the Python package's `status` returns it too).
pub fn status_json(dir: &std::path::Path) -> Result<serde_json::Value, Error> {
    let parts = find_parts(dir).map_err(collect_error)?;
    let (c, stats, exact) = completeness_exact(&parts).map_err(collect_error)?;
    completeness_json(&c, &stats, &exact)
}

fn completeness_json(
    c: &Completeness,
    stats: &crate::campaign::stats::CampaignStats,
    exact: &crate::campaign::stats::ExactValues,
) -> Result<serde_json::Value, Error> {
    let mut j = serde_json::to_value(c).map_err(|e| Error::json("the completeness", e))?;
    j["summary"] = stats.to_json(exact);
    j["summary"]["stop"] =
        serde_json::to_value(&c.stop).map_err(|e| Error::json("the stop rule's state", e))?;
    Ok(j)
}

pub fn status(a: &StatusArgs) -> Result<(), Error> {
    let parts = find_parts(&a.dir).map_err(collect_error)?;
    let (c, stats, exact) = completeness_exact(&parts).map_err(collect_error)?;
    if a.json {
        println!("{}", completeness_json(&c, &stats, &exact)?);
    } else {
        let title = format!(
            "campaign {} (spec {}) in {}: {} part file(s), {} row(s) for {} runs\n\
             complete: {}\nmissing run_ids: {}\nduplicate run_ids: {}\nunexpected run_ids: {}\n\
             failed runs (status failed or diverged; no_exit and no_stretch are outcomes, counted below): {}{}\n\
             content sha256: {}",
            c.campaign_name,
            &c.spec_hash[..8.min(c.spec_hash.len())],
            a.dir.display(),
            c.parts,
            c.rows,
            c.runs,
            if c.complete { "yes" } else { "no" },
            list_missing(&c),
            list(&c.duplicate_run_ids),
            list(&c.unexpected_run_ids),
            c.failed.len(),
            c.failed
                .iter()
                .take(SHOW)
                .map(|f| format!(
                    "\n  run {}: {}{}",
                    f.run_id,
                    f.status,
                    f.error
                        .as_deref()
                        .map(|e| format!(" ({e})"))
                        .unwrap_or_default()
                ))
                .collect::<String>(),
            c.content_sha256
        );
        print!("{}", stats.render(&title));
        if let Some(st) = &c.stop {
            print!("{}", crate::campaign::report::render_stop(st));
            if c.outside_result_rows > 0 {
                println!(
                    "{} row(s) past the stop point are in the parts, outside the result",
                    c.outside_result_rows
                );
            }
        }
    }
    if c.complete {
        Ok(())
    } else {
        Err(Error::Check(format!(
            "campaign incomplete: {} missing, {} duplicated, {} unexpected run_ids",
            c.missing_count,
            c.duplicate_run_ids.len(),
            c.unexpected_run_ids.len()
        )))
    }
}
