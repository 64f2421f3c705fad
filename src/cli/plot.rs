//! `airdrop plot INPUT --out DIR`: every chart INPUT supports (see `crate::plot`).

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use crate::error::Error;
use crate::error::InputError;
use crate::plot::{self, Format, LineFrame, PlotOptions};

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    Png,
    Svg,
}

#[derive(Args, Debug)]
pub struct PlotArgs {
    /// A trace file (`simulate --trace`) or a campaign directory (DIR/*.parquet, and
    /// DIR.traces/run-*.parquet for the sweep charts).
    pub input: PathBuf,
    /// Directory the charts are written to (created if needed).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Image format.
    #[arg(long, value_enum, default_value_t = FormatArg::Png)]
    pub format: FormatArg,
    /// Phase-1 instants (s) of the payload outlines in the bay; repeatable or comma-separated
    /// (default: where each status begins, and the end).
    #[arg(long = "at", value_name = "T_S", value_delimiter = ',')]
    pub at: Vec<f64>,
    /// Phase-2 instants (s) of the line shapes; repeatable or comma-separated (default: eight
    /// evenly spaced).
    #[arg(long = "line-at", value_name = "T_S", value_delimiter = ',')]
    pub line_at: Vec<f64>,
    /// Draw line shapes in the ground frame instead of relative to the payload.
    #[arg(long)]
    pub ground_frame: bool,
    /// Histogram bins (default: the square-root rule, 5 to 40).
    #[arg(long, value_name = "N")]
    pub bins: Option<usize>,
    /// Bins of the input for the line-sail probability.
    #[arg(long, value_name = "N", default_value_t = 8)]
    pub sail_bins: usize,
    /// Scatter of an output against an input, by column names; repeatable (default: each key
    /// output against the varying input most rank-correlated with it).
    #[arg(long, value_name = "OUTPUT:INPUT")]
    pub scatter: Vec<String>,
    /// Input column to bin for the line-sail probability; repeatable (default: every varying
    /// input).
    #[arg(long, value_name = "COLUMN")]
    pub sail_input: Vec<String>,
    /// Column that colours the sweep charts (default: extraction_traction_ratio).
    #[arg(long, alias = "color-by", value_name = "COLUMN")]
    pub colour_by: Option<String>,
    /// Image width in pixels.
    #[arg(long, default_value_t = 1200)]
    pub width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 800)]
    pub height: u32,
}

impl PlotArgs {
    pub fn options(&self) -> Result<PlotOptions, InputError> {
        let scatter = self
            .scatter
            .iter()
            .map(|s| match s.split_once(':') {
                Some((y, x)) if !y.is_empty() && !x.is_empty() => {
                    Ok((y.to_string(), x.to_string()))
                }
                _ => Err(InputError::new(
                    "--scatter",
                    s,
                    "must be OUTPUT:INPUT (two column names)",
                )),
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(PlotOptions {
            format: match self.format {
                FormatArg::Png => Format::Png,
                FormatArg::Svg => Format::Svg,
            },
            width_px: self.width,
            height_px: self.height,
            instants_s: self.at.clone(),
            line_instants_s: self.line_at.clone(),
            line_frame: if self.ground_frame {
                LineFrame::Ground
            } else {
                LineFrame::Payload
            },
            bins: self.bins,
            sail_bins: self.sail_bins,
            scatter,
            sail_inputs: self.sail_input.clone(),
            colour_by: self.colour_by.clone(),
        })
    }
}

pub fn plot(a: &PlotArgs) -> Result<(), Error> {
    let opts = a.options()?;
    let report = plot::plot(&a.input, &a.out, &opts)?;
    for s in &report.skipped {
        eprintln!("note: not drawn: {s}");
    }
    if report.written.is_empty() {
        // Nothing drawable (parts of a foreign schema, say): not a success.
        let rule = match foreign_part(&a.input) {
            Some(why) => format!("holds nothing any chart can be drawn from: {why}"),
            None => "holds nothing any chart can be drawn from (see the notes above)".into(),
        };
        return Err(Error::Input(InputError::new(
            "INPUT",
            a.input.display(),
            rule,
        )));
    }
    for p in &report.written {
        println!("{}", p.display());
    }
    Ok(())
}

/// The first `*.parquet` of a directory that is not a campaign part (no `run_id` or `status`
/// column), described with its columns.
fn foreign_part(dir: &std::path::Path) -> Option<String> {
    let files = crate::campaign::listing::list_dir(dir)
        .ok()?
        .parquet_files();
    files.into_iter().find_map(|p| {
        let names = crate::campaign::output::column_names(&p).ok()?;
        let has = |n: &str| names.iter().any(|x| x == n);
        (!(has("run_id") && has("status"))).then(|| {
            let shown: Vec<&str> = names.iter().take(8).map(String::as_str).collect();
            format!(
                "{} is not a part of a campaign (it has no run_id and status columns; its \
                 columns: {}{})",
                p.display(),
                shown.join(", "),
                if names.len() > 8 { ", ..." } else { "" }
            )
        })
    })
}
