//! `airdrop run`: a Monte Carlo campaign (or one shard of it) into a directory of Parquet parts.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Duration;

use clap::Args;

use super::CliError;
use crate::campaign::{run_campaign, CampaignError, CampaignSpec, Options, Physics, Shard};
use crate::error::InputError;

/// Test hook: milliseconds to sleep after each run, so a test can kill a campaign mid-way.
pub const RUN_DELAY_ENV: &str = "AIRDROP_TEST_RUN_DELAY_MS";

#[derive(Args, Debug)]
pub struct RunArgs {
    /// Campaign TOML file (default: the built-in heavy-cargo dispersion).
    pub campaign: Option<PathBuf>,
    /// Output directory (default: [output] dir of the campaign, else out/<campaign name>;
    /// with --dry-run, that name plus "-dry-run").
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Run only shard K of N (run_ids with run_id % N == K - 1); shards share a directory.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Continue a campaign in DIR: run the run_ids of this shard that no part holds yet.
    #[arg(long)]
    pub resume: bool,
    /// Write only the sampled inputs (and whether the model accepts them); run nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// No progress bar and no summary (errors still go to stderr).
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(a: &RunArgs) -> Result<(), CliError> {
    let spec = match &a.campaign {
        Some(p) => CampaignSpec::from_file(p)?,
        None => CampaignSpec::builtin()?,
    };
    let shard = match &a.shard {
        None => Shard::WHOLE,
        Some(s) => Shard::parse(s).map_err(|rule| InputError::new("--shard", s, rule))?,
    };
    if a.threads == Some(0) {
        return Err(InputError::new("--threads", 0, "must be >= 1").into());
    }
    let out = a.out.clone().unwrap_or_else(|| {
        let d = spec.default_out_dir();
        if a.dry_run {
            let mut name = d.file_name().unwrap_or_default().to_os_string();
            name.push("-dry-run");
            d.with_file_name(name)
        } else {
            d
        }
    });
    let run_delay = match std::env::var(RUN_DELAY_ENV) {
        Ok(v) => Duration::from_millis(
            v.parse()
                .map_err(|_| InputError::new(RUN_DELAY_ENV, &v, "must be whole milliseconds"))?,
        ),
        Err(_) => Duration::ZERO,
    };
    let opts = Options {
        out_dir: out,
        threads: a.threads,
        shard,
        resume: a.resume,
        dry_run: a.dry_run,
        progress: !a.quiet && std::io::stderr().is_terminal(),
        run_delay,
        fail_writing_part: None,
    };
    let report = run_campaign(&spec, &opts, &Physics).map_err(|e| match e {
        CampaignError::Refused(e) => CliError::Input(e),
        CampaignError::Io(s) => CliError::Io(s),
    })?;
    for w in &report.warnings {
        eprintln!("{w}");
    }
    if !a.quiet {
        print!("{}", report.render());
    }
    Ok(())
}
