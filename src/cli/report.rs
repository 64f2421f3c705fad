//! `airdrop report DIR --out report.html`: one self-contained HTML report of a campaign (see
//! `crate::plot::report`).

use std::path::PathBuf;

use clap::Args;

use crate::error::Error;
use crate::plot::{self, PlotOptions};

#[derive(Args, Debug)]
pub struct ReportArgs {
    /// A campaign directory (DIR/*.parquet, and DIR.traces/run-*.parquet for the sweep charts).
    pub dir: PathBuf,
    /// The HTML file to write.
    #[arg(long, value_name = "FILE.html")]
    pub out: PathBuf,
    /// Chart width in pixels.
    #[arg(long, default_value_t = 1200)]
    pub width: u32,
    /// Chart height in pixels.
    #[arg(long, default_value_t = 800)]
    pub height: u32,
}

pub fn report(a: &ReportArgs) -> Result<(), Error> {
    let opts = PlotOptions {
        width_px: a.width,
        height_px: a.height,
        ..PlotOptions::default()
    };
    let w = plot::report::report(&a.dir, &a.out, &opts)?;
    for s in &w.notes {
        eprintln!("note: not drawn: {s}");
    }
    println!(
        "{}: {} runs, {} charts",
        a.out.display(),
        w.rows,
        w.charts.len()
    );
    Ok(())
}
