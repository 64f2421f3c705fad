//! `airdrop plot`: every chart an input supports, as PNG or SVG (plotters).
//!
//! - A trace file (`simulate --trace`): the bay with payload outlines, CG path and danger-point
//!   paths; pitch, pitch rate and pitch acceleration with the status changes; the phase plane;
//!   line shapes during straightening with the bow marked; attachment tension; overloads.
//! - A campaign directory (`DIR/*.parquet` parts): histograms and empirical CDFs of the key
//!   outputs, scatters of outputs against inputs, line-sail probability against binned inputs;
//!   with `DIR.traces/run-*.parquet`, the sweep family charts (pitch, phase plane, CG paths)
//!   coloured by the swept input.
//!
//! Every input is checked (columns, instants, options) before the first file is written; each
//! file is rendered under a temporary name and renamed into place. See docs/plots.md.

pub mod analysis;
pub mod campaign;
pub mod convergence;
pub mod data;
pub mod frame;
pub mod geometry;
pub mod labels;
pub mod outcome;
pub mod report;
pub mod single;
pub mod stats;
pub mod style;
pub mod sweep;
pub mod tornado;
pub mod trace_data;

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{Error, InputError};

/// Image format of the charts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Format {
    #[default]
    Png,
    Svg,
}

impl Format {
    pub fn extension(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Svg => "svg",
        }
    }
}

/// The frame line shapes are drawn in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LineFrame {
    /// Positions relative to the payload node at each instant (the shape, without the drift).
    #[default]
    Payload,
    /// Ground-frame positions as traced.
    Ground,
}

/// What to draw and how (the `plot` command's options).
#[derive(Clone, Debug, PartialEq)]
pub struct PlotOptions {
    pub format: Format,
    pub width_px: u32,
    pub height_px: u32,
    /// Phase-1 instants for the payload outlines in the bay (empty: each status change and the
    /// last instant).
    pub instants_s: Vec<f64>,
    /// Phase-2 instants for the line shapes (empty: eight evenly spaced).
    pub line_instants_s: Vec<f64>,
    pub line_frame: LineFrame,
    /// Histogram bins (`None`: the square-root rule, 5 to 40).
    pub bins: Option<usize>,
    /// Bins of the input for the line-sail probability.
    pub sail_bins: usize,
    /// (output column, input column) pairs for scatters (empty: each key output against the
    /// first dispersed input).
    pub scatter: Vec<(String, String)>,
    /// Inputs to bin for the line-sail probability (empty: every dispersed input).
    pub sail_inputs: Vec<String>,
    /// Campaign column that colours the sweep charts (default `extraction_traction_ratio`,
    /// else the first dispersed input).
    pub colour_by: Option<String>,
}

impl Default for PlotOptions {
    fn default() -> Self {
        PlotOptions {
            format: Format::Png,
            width_px: 1200,
            height_px: 800,
            instants_s: Vec::new(),
            line_instants_s: Vec::new(),
            line_frame: LineFrame::Payload,
            bins: None,
            sail_bins: 8,
            scatter: Vec::new(),
            sail_inputs: Vec::new(),
            colour_by: None,
        }
    }
}

/// One chart: a file stem and a drawing on a backend-independent area.
pub trait Chart {
    /// File name without extension (e.g. `bay`, `hist_max_pitch_deg`).
    fn name(&self) -> String;
    fn draw_png(&self, area: &DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), Error>;
    fn draw_svg(&self, area: &DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), Error>;
}

/// Implement [`Chart`] for a type with `fn name(&self) -> String` and a generic
/// `fn draw<DB: DrawingBackend>(&self, &DrawingArea<DB, Shift>)`.
macro_rules! impl_chart {
    ($t:ty) => {
        impl $crate::plot::Chart for $t {
            fn name(&self) -> String {
                self.file_name()
            }
            fn draw_png(
                &self,
                area: &plotters::drawing::DrawingArea<
                    plotters::backend::BitMapBackend<'_>,
                    plotters::coord::Shift,
                >,
            ) -> Result<(), $crate::error::Error> {
                self.draw(area)
            }
            fn draw_svg(
                &self,
                area: &plotters::drawing::DrawingArea<
                    plotters::backend::SVGBackend<'_>,
                    plotters::coord::Shift,
                >,
            ) -> Result<(), $crate::error::Error> {
                self.draw(area)
            }
        }
    };
}
pub(crate) use impl_chart;

/// What `plot` did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Report {
    pub written: Vec<PathBuf>,
    /// Charts the input does not support, with the reason.
    pub skipped: Vec<String>,
}

/// The charts planned for an input, before anything is drawn.
pub struct Plan {
    pub charts: Vec<Box<dyn Chart>>,
    pub skipped: Vec<String>,
}

/// Plan the charts for `input` (a trace file or a campaign directory), checking every option.
pub fn plan(input: &Path, opts: &PlotOptions) -> Result<Plan, Error> {
    check_options(opts)?;
    if input.is_dir() {
        refuse_options(
            &[
                ("--at", !opts.instants_s.is_empty()),
                ("--line-at", !opts.line_instants_s.is_empty()),
                ("--ground-frame", opts.line_frame != LineFrame::Payload),
            ],
            "applies to a trace file, not to a campaign directory",
        )?;
        let mut plan = campaign::plan(input, opts)?;
        let convergence = convergence::plan(input)?;
        plan.charts.extend(convergence.charts);
        plan.skipped.extend(convergence.skipped);
        Ok(plan)
    } else if input.is_file() {
        let d = PlotOptions::default();
        refuse_options(
            &[
                ("--bins", opts.bins.is_some()),
                ("--sail-bins", opts.sail_bins != d.sail_bins),
                ("--scatter", !opts.scatter.is_empty()),
                ("--sail-input", !opts.sail_inputs.is_empty()),
                ("--colour-by", opts.colour_by.is_some()),
            ],
            "applies to a campaign directory, not to a trace file",
        )?;
        single::plan(input, opts)
    } else {
        Err(InputError::new(
            "INPUT",
            input.display(),
            "must be a trace file (simulate --trace) or a campaign directory",
        )
        .into())
    }
}

/// An option given for the other kind of input is refused rather than silently ignored.
fn refuse_options(given: &[(&str, bool)], rule: &str) -> Result<(), Error> {
    match given.iter().find(|(_, g)| *g) {
        Some((name, _)) => Err(InputError::new(*name, "(given)", rule).into()),
        None => Ok(()),
    }
}

/// The most bins of a histogram or of the line-sail probability.
pub const MAX_BINS: usize = 1000;

fn check_options(opts: &PlotOptions) -> Result<(), Error> {
    // Below ~300 px the label areas eat the plot; above 10000 px a PNG is over 300 MB.
    for (name, v) in [("--width", opts.width_px), ("--height", opts.height_px)] {
        if !(300..=10_000).contains(&v) {
            return Err(InputError::new(name, v, "must be in [300, 10000] pixels").into());
        }
    }
    // Each bin is a bar on a chart of at most 10000 px: more are not drawable, and the
    // counts are allocated per bin.
    for (name, v) in [
        ("--bins", opts.bins.unwrap_or(1)),
        ("--sail-bins", opts.sail_bins),
    ] {
        if !(1..=MAX_BINS).contains(&v) {
            return Err(InputError::new(name, v, format!("must lie in [1, {MAX_BINS}]")).into());
        }
    }
    for (name, list) in [
        ("--at", &opts.instants_s),
        ("--line-at", &opts.line_instants_s),
    ] {
        if let Some(t) = list.iter().find(|t| !t.is_finite()) {
            return Err(InputError::new(name, t, "must be a finite time in seconds").into());
        }
    }
    Ok(())
}

/// Draw every chart `input` supports into `out_dir` (created if needed).
pub fn plot(input: &Path, out_dir: &Path, opts: &PlotOptions) -> Result<Report, Error> {
    let plan = plan(input, opts)?;
    std::fs::create_dir_all(out_dir).map_err(|e| Error::io("creating", out_dir, e))?;
    let mut report = Report {
        written: Vec::new(),
        skipped: plan.skipped,
    };
    for chart in &plan.charts {
        report.written.push(render(chart.as_ref(), out_dir, opts)?);
    }
    Ok(report)
}

/// Render one chart to `DIR/NAME.EXT` through a temporary file, so a failed drawing leaves no
/// partial image under the final name.
pub fn render(chart: &dyn Chart, out_dir: &Path, opts: &PlotOptions) -> Result<PathBuf, Error> {
    style::ensure_fonts();
    let ext = opts.format.extension();
    let name = chart.name();
    let path = out_dir.join(format!("{name}.{ext}"));
    // The extension stays last: the PNG encoder picks the format from it.
    let tmp = out_dir.join(format!("{name}.tmp-{}.{ext}", std::process::id()));
    let size = (opts.width_px, opts.height_px);
    let result = (|| match opts.format {
        Format::Png => {
            let root = BitMapBackend::new(&tmp, size).into_drawing_area();
            root.fill(&WHITE).map_err(style::draw_err)?;
            chart.draw_png(&root)?;
            root.present().map_err(style::draw_err)
        }
        Format::Svg => {
            let root = SVGBackend::new(&tmp, size).into_drawing_area();
            root.fill(&WHITE).map_err(style::draw_err)?;
            chart.draw_svg(&root)?;
            root.present().map_err(style::draw_err)
        }
    })();
    let result = result
        .and_then(|()| std::fs::rename(&tmp, &path).map_err(|e| Error::io("writing", &path, e)));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map(|()| path)
}

/// Draw `chart` in memory at the options' size and return the panels it drew (their axes
/// as computed; see `frame`), for the axis checks.
pub fn panels_of(chart: &dyn Chart, opts: &PlotOptions) -> Result<Vec<frame::Panel>, Error> {
    style::ensure_fonts();
    let (w, h) = (opts.width_px, opts.height_px);
    let rec = frame::Recorder::start();
    let mut buf = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(style::draw_err)?;
        chart.draw_png(&root)?;
        root.present().map_err(style::draw_err)?;
    }
    Ok(rec.take())
}

/// A file-name-safe version of a column name.
pub(crate) fn slug(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}
