//! `airdrop sensitivity DIR`: which inputs drive each output (Spearman, PRCC, SRRC, SRC; Sobol'
//! indices from a complete Saltelli design) and which inputs lead to an event (`--event`:
//! two-sample KS), each with a seeded bootstrap 95 % interval. See docs/sensitivity.md.

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::Args;

use super::status::collect_error;
use crate::error::Error;
use crate::error::InputError;
use crate::sensitivity::analysis::{analyze, Analysis};
use crate::sensitivity::{bootstrap, data, table, Options};

#[derive(Args, Debug)]
pub struct SensitivityArgs {
    /// Campaign output directory, or a merged .parquet file.
    pub dir: PathBuf,
    /// Outputs to analyse, comma-separated (default: the main metrics the campaign defines,
    /// and analytic_y).
    #[arg(long, value_delimiter = ',')]
    pub outputs: Option<Vec<String>>,
    /// An event for regional sensitivity: a boolean column (line_sail), a name of the
    /// campaign's [events], or an expression ("danger_clearance_m < 0.2", "status != 'ok'").
    #[arg(long)]
    pub event: Option<String>,
    /// Refuse unless the Sobol' indices can be computed (a complete Saltelli design).
    #[arg(long)]
    pub sobol: bool,
    /// Bootstrap replicates per interval.
    #[arg(long, default_value_t = bootstrap::DEFAULT_REPLICATES)]
    pub bootstrap: usize,
    /// Seed of the bootstrap (the intervals are the same for a seed whatever the thread count).
    #[arg(long, default_value_t = bootstrap::DEFAULT_SEED)]
    pub bootstrap_seed: u64,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Also write the table (input, output, measure, value, low, high, n, excluded, note) as Parquet.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The analysis of a campaign directory (the Python package calls this too).
pub fn sensitivity_of(
    dir: &Path,
    outputs: Option<&[String]>,
    event: Option<&str>,
    require_sobol: bool,
    opts: Options,
) -> Result<Analysis, Error> {
    if !(10..=100_000).contains(&opts.replicates) {
        return Err(InputError::new(
            "--bootstrap",
            opts.replicates,
            "must lie in [10, 100000] (a 95 % percentile interval needs replicates in both tails)",
        )
        .into());
    }
    let d = data::read(dir, outputs, event).map_err(collect_error)?;
    analyze(&d, opts, require_sobol)
        .map_err(|why| InputError::new("DIR", dir.display(), why).into())
}

pub fn sensitivity(a: &SensitivityArgs) -> Result<(), Error> {
    if let Some(out) = &a.out {
        if out.extension().and_then(|e| e.to_str()) != Some("parquet") {
            return Err(
                InputError::new("--out", out.display(), "must name a .parquet file").into(),
            );
        }
    }
    let opts = Options {
        replicates: a.bootstrap,
        seed: a.bootstrap_seed,
    };
    let analysis = sensitivity_of(
        &a.dir,
        a.outputs.as_deref(),
        a.event.as_deref(),
        a.sobol,
        opts,
    )?;
    if let Some(out) = &a.out {
        table::write(out, &analysis).map_err(|e| Error::io("writing", out, e))?;
    }
    let text = if a.json {
        serde_json::to_string_pretty(&analysis)
            .map_err(|e| Error::json("writing the analysis", e))?
            + "\n"
    } else {
        table::render(&analysis)
    };
    let mut stdout = std::io::stdout().lock();
    match stdout.write_all(text.as_bytes()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => r.map_err(|e| Error::io("writing", "standard output", e)),
    }
}
