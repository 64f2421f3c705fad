//! Charts of a campaign: distributions of the key outputs, outputs against inputs, and the
//! line-sail probability against binned inputs.

use crate::file_metadata as keys;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::data::Table;
use super::frame::Axis;
use super::geometry::{self, Z_95};
use super::labels::{self, axis, capital, num, pretty};
use super::outcome::{outcome_order, outcomes, Outcome};
use super::stats::strongest_input;
use super::style::{self, draw_err, Fonts, Glyph, FAMILY};
use super::{impl_chart, slug, sweep, Chart, Plan, PlotOptions};
use crate::error::Error;
use crate::error::InputError;
use crate::summary::SUMMARY_FIELDS;

/// The outputs whose histograms and CDFs are drawn.
pub const KEY_OUTPUTS: [&str; 5] = [
    "departure_time_s",
    "max_pitch_deg",
    "danger_clearance_m",
    "peak_line_tension_n",
    "line_sail_index",
];

/// Columns of a campaign part that are neither inputs nor summary fields.
const BOOKKEEPING: [&str; 4] = ["run_id", "seed", "status", "error"];

/// The dispersed inputs: numeric columns that are not bookkeeping nor summary fields.
pub fn dispersed_inputs(t: &Table) -> Vec<String> {
    t.numeric_names()
        .into_iter()
        .filter(|n| !BOOKKEEPING.contains(n) && !SUMMARY_FIELDS.iter().any(|f| f.name == *n))
        // Event columns are outputs (booleans of the summary fields), not inputs.
        .filter(|n| !n.starts_with(crate::campaign::events::COLUMN_PREFIX))
        .map(str::to_string)
        .collect()
}

/// The directory's `*.parquet` files and its kept traces, in name order (a directory that does
/// not exist holds neither).
fn campaign_files(dir: &Path) -> Result<(Vec<PathBuf>, Vec<PathBuf>), Error> {
    match crate::campaign::listing::list_dir(dir) {
        Ok(l) => Ok((
            l.parquet_files(),
            l.traces.into_iter().map(|(p, _)| p).collect(),
        )),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok((Vec::new(), Vec::new())),
        Err(e) => Err(Error::io("reading", dir, e)),
    }
}

fn need_numeric(t: &Table, option: &str, name: &str) -> Result<(), Error> {
    if t.f64(name).is_some() {
        return Ok(());
    }
    let avail = t.numeric_names().join(", ");
    Err(InputError::new(
        option,
        name,
        format!("must name a numeric column of the campaign (one of: {avail})"),
    )
    .into())
}

fn finite(v: &[Option<f64>]) -> Vec<f64> {
    v.iter()
        .flatten()
        .copied()
        .filter(|x| x.is_finite())
        .collect()
}

/// The dispersed inputs split into those that vary over the campaign's rows and those that
/// do not (a `fixed` distribution, or a single run): a fixed input is never a chart's axis.
pub fn split_inputs(t: &Table) -> (Vec<String>, Vec<String>) {
    dispersed_inputs(t).into_iter().partition(|n| {
        let v = t.f64(n).map(|v| finite(&v)).unwrap_or_default();
        geometry::min_max(&v).is_some_and(|(lo, hi)| hi > lo)
    })
}

/// The one-line note that replaces the histogram and CDF of an output that is constant to the
/// four significant digits the axes print ("all 300 runs: 1.323 m").
pub fn constant_note(values: &[f64], unit: &str) -> Option<String> {
    let (lo, hi) = geometry::min_max(values)?;
    if num(lo) != num(hi) {
        return None;
    }
    let unit = match unit {
        "" | "-" => String::new(),
        u => format!(" {}", labels::unit_display(u)),
    };
    let n = values.len();
    let all = if n == 1 {
        "the one run".to_string()
    } else {
        format!("all {n} runs")
    };
    Some(format!("{all}: {}{unit}", num(lo)))
}

/// The thresholds where the engine declares an event on a key output, for the CDFs.
fn thresholds(t: &Table, field: &str) -> Vec<(f64, String)> {
    match field {
        "danger_clearance_m" => vec![(0.0, "danger strike below 0 m".into())],
        "line_sail_index" => t
            .metadata
            .get(keys::BASE_SCENARIO)
            .and_then(|text| crate::scenario::Scenario::from_toml_str(text, "base").ok())
            .map(|s| {
                let v = s.deployment.line_sail_threshold;
                vec![(v, format!("line sail above {}", num(v)))]
            })
            .unwrap_or_default(),
        _ => Vec::new(),
    }
}

/// Every part of a campaign directory, concatenated by column name.
pub fn read_campaign(dir: &Path) -> Result<Table, Error> {
    let tables = campaign_files(dir)?
        .0
        .iter()
        .map(|p| Table::read(p))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Table::concat(tables))
}

pub fn plan(dir: &Path, opts: &PlotOptions) -> Result<Plan, Error> {
    let (parts, traces) = campaign_files(dir)?;
    if parts.is_empty() && traces.is_empty() {
        return Err(InputError::new(
            "INPUT",
            dir.display(),
            "a campaign directory must hold *.parquet part files, or DIR.traces/run-*.parquet beside it",
        )
        .into());
    }
    let tables = parts
        .iter()
        .map(|p| Table::read(p))
        .collect::<Result<Vec<_>, _>>()?;
    let table = Table::concat(tables);
    let (inputs, fixed) = split_inputs(&table);

    // Every named column is checked before anything is drawn.
    for (y, x) in &opts.scatter {
        need_numeric(&table, "--scatter", y)?;
        need_numeric(&table, "--scatter", x)?;
    }
    for x in &opts.sail_inputs {
        need_numeric(&table, "--sail-input", x)?;
    }
    for x in opts.scatter.iter().map(|p| &p.1).chain(&opts.sail_inputs) {
        if fixed.contains(x) {
            return Err(InputError::new(
                "--scatter / --sail-input",
                x,
                "is a fixed input of this campaign (one value in every run), not an axis",
            )
            .into());
        }
    }

    let mut charts: Vec<Box<dyn Chart>> = Vec::new();
    let mut skipped = Vec::new();
    let outcome = outcomes(&table)?;
    let mut varying_outputs = Vec::new();
    if !parts.is_empty() {
        for field in KEY_OUTPUTS {
            let values = table.f64(field).map(|v| finite(&v)).unwrap_or_default();
            if values.is_empty() {
                skipped.push(format!("hist_{field}, cdf_{field}: no non-null values"));
                continue;
            }
            let unit = table.unit(field);
            if let Some(note) = constant_note(&values, &unit) {
                skipped.push(format!("hist_{field}, cdf_{field}: {note}"));
                continue;
            }
            varying_outputs.push(field.to_string());
            let dist = Distribution {
                field: field.to_string(),
                unit,
                values,
                rows: table.rows,
            };
            charts.push(Box::new(Histogram {
                bins: opts.bins,
                dist: dist.clone(),
            }));
            charts.push(Box::new(Cdf {
                thresholds: thresholds(&table, field),
                dist,
            }));
        }

        let pairs: Vec<(String, String)> = if opts.scatter.is_empty() {
            if inputs.is_empty() {
                skipped.push("scatter: the campaign has no varying input column".into());
            }
            varying_outputs
                .iter()
                .filter_map(|y| strongest_input(&table, &inputs, y).map(|(x, _)| (y.clone(), x)))
                .collect()
        } else {
            opts.scatter.clone()
        };
        for (y, x) in pairs {
            let xs = table.f64(&x).expect("checked numeric");
            let ys = table.f64(&y).expect("checked numeric");
            let points = xs
                .iter()
                .zip(&ys)
                .enumerate()
                .filter_map(|(i, (a, b))| match (a, b) {
                    (Some(a), Some(b)) if a.is_finite() && b.is_finite() => {
                        Some((*a, *b, outcome[i]))
                    }
                    _ => None,
                })
                .collect::<Vec<_>>();
            if points.is_empty() {
                skipped.push(format!("scatter_{y}_vs_{x}: no row with both values"));
                continue;
            }
            let (a, b): (Vec<f64>, Vec<f64>) = points.iter().map(|p| (p.0, p.1)).unzip();
            charts.push(Box::new(Scatter {
                x_unit: table.unit(&x),
                y_unit: table.unit(&y),
                rho: super::stats::spearman(&a, &b),
                x,
                y,
                points,
            }));
        }

        if !inputs.is_empty() && !varying_outputs.is_empty() {
            charts.push(Box::new(super::analysis::ScatterMatrix::new(
                &table,
                &inputs,
                &varying_outputs,
                &outcome,
            )));
        }
        match super::analysis::StatusSequences::new(&table) {
            Some(c) => charts.push(Box::new(c)),
            None => skipped.push("status_sequences: no status_sequence column".into()),
        }

        let sail_inputs = if opts.sail_inputs.is_empty() {
            inputs.clone()
        } else {
            opts.sail_inputs.clone()
        };
        let sail = table.bool("line_sail");
        match &sail {
            Some(s) if s.iter().any(Option::is_some) => {
                for x in sail_inputs {
                    let xs = table.f64(&x).expect("checked numeric");
                    let pairs: Vec<(f64, bool)> = xs
                        .iter()
                        .zip(s)
                        .filter_map(|(a, b)| match (a, b) {
                            (Some(a), Some(b)) if a.is_finite() => Some((*a, *b)),
                            _ => None,
                        })
                        .collect();
                    match sail_bins(&pairs, opts.sail_bins) {
                        Some(bins) => charts.push(Box::new(SailProbability {
                            unit: table.unit(&x),
                            x,
                            bins,
                        })),
                        None => skipped.push(format!("line_sail_vs_{x}: no run with both values")),
                    }
                }
                match super::analysis::OutcomeMap::line_sail(&table, &inputs) {
                    Some(m) => charts.push(Box::new(m)),
                    None => {
                        skipped.push("outcome_map_line_sail: fewer than two varying inputs".into())
                    }
                }
            }
            _ => skipped
                .push("line_sail_vs_*, outcome_map_line_sail: no non-null line_sail column".into()),
        }
    }

    // Tornado charts of the Sobol' indices: a Saltelli design only (its metadata says so).
    if !parts.is_empty() {
        if table.metadata.contains_key(keys::SALTELLI) {
            match super::tornado::plan(dir) {
                Ok(t) => charts.extend(t.into_iter().map(|c| Box::new(c) as Box<dyn Chart>)),
                Err(why) => skipped.push(format!("tornado_*: {why}")),
            }
        } else {
            skipped.push("tornado_*: not a Saltelli design (no Sobol' indices)".into());
        }
    }

    if traces.is_empty() {
        skipped.push("sweep_*: no DIR.traces/run-*.parquet beside the campaign directory".into());
    } else {
        let sw = sweep::plan(&traces, &table, &inputs, opts)?;
        charts.extend(sw.charts);
        skipped.extend(sw.skipped);
    }
    Ok(Plan { charts, skipped })
}

/// One bin of the line-sail probability: its input range, runs, runs with line sail and the
/// 95 % Wilson interval.
#[derive(Clone, Debug, PartialEq)]
pub struct SailBin {
    pub lo: f64,
    pub hi: f64,
    pub runs: usize,
    pub sails: usize,
    pub interval: (f64, f64),
}

/// Equal-width bins of the input with the line-sail count in each (empty bins dropped).
pub fn sail_bins(pairs: &[(f64, bool)], bins: usize) -> Option<Vec<SailBin>> {
    let xs: Vec<f64> = pairs.iter().map(|p| p.0).collect();
    let (edges, w, _) = geometry::histogram(&xs, bins)?;
    let nb = edges.len();
    let lo = edges[0];
    let mut runs = vec![0usize; nb];
    let mut sails = vec![0usize; nb];
    for &(x, s) in pairs {
        let k = if nb == 1 {
            0
        } else {
            (((x - lo) / w).floor() as usize).min(nb - 1)
        };
        runs[k] += 1;
        sails[k] += usize::from(s);
    }
    Some(
        (0..nb)
            .filter(|&k| runs[k] > 0)
            .map(|k| SailBin {
                lo: edges[k],
                hi: edges[k] + w,
                runs: runs[k],
                sails: sails[k],
                interval: geometry::wilson_interval(sails[k], runs[k], Z_95).expect("runs > 0"),
            })
            .collect(),
    )
}

#[derive(Clone, Debug)]
struct Distribution {
    field: String,
    unit: String,
    values: Vec<f64>,
    rows: usize,
}

impl Distribution {
    fn subtitle(&self) -> String {
        let n = self.values.len();
        if n == self.rows {
            format!("{n} runs")
        } else {
            format!("{n} of {} runs", self.rows)
        }
    }
}

struct Histogram {
    dist: Distribution,
    bins: Option<usize>,
}

impl Histogram {
    fn file_name(&self) -> String {
        format!("hist_{}", slug(&self.dist.field))
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), Error> {
        let f = Fonts::of(area);
        let d = &self.dist;
        let bins = self
            .bins
            .unwrap_or_else(|| geometry::default_bins(d.values.len()));
        let (edges, w, counts) = geometry::histogram(&d.values, bins)
            .ok_or_else(|| Error::Draw("histogram of no values".into()))?;
        let top = *counts.iter().max().unwrap_or(&1) as f64;
        let xd = (edges[0], edges[edges.len() - 1] + w);
        let xr = geometry::padded(xd.0, xd.1, 0.02);
        let title = format!(
            "{}: histogram ({})",
            capital(&pretty(&d.field)),
            d.subtitle()
        );
        let mut ctx = style::panel(
            area,
            f,
            &title,
            Axis::new(axis(&pretty(&d.field), &d.unit), xr, xd).column(&d.field),
            Axis::new("runs per bin", (0.0, top * 1.1), (0.0, top)),
        )?;
        let c = style::SERIES[0];
        ctx.draw_series(
            edges.iter().zip(&counts).map(|(&e, &n)| {
                Rectangle::new([(e, 0.0), (e + w, n as f64)], c.mix(0.75).filled())
            }),
        )
        .map_err(draw_err)?;
        ctx.draw_series(
            edges.iter().zip(&counts).map(|(&e, &n)| {
                Rectangle::new([(e, 0.0), (e + w, n as f64)], BLACK.stroke_width(1))
            }),
        )
        .map_err(draw_err)?;
        Ok(())
    }
}
impl_chart!(Histogram);

struct Cdf {
    dist: Distribution,
    /// Where an event is declared on this output, with its name.
    thresholds: Vec<(f64, String)>,
}

/// Empirical quantile: the smallest value whose ECDF reaches `p`.
fn quantile(sorted: &[(f64, f64)], p: f64) -> Option<f64> {
    sorted
        .iter()
        .find(|(_, f)| *f >= p - 1e-12)
        .map(|(x, _)| *x)
}

/// A right-continuous step function through the ECDF points `e`, shifted by `shift` and
/// clipped to [0, 1], from `x0` to `x1`.
fn steps(e: &[(f64, f64)], shift: f64, x0: f64, x1: f64) -> Vec<(f64, f64)> {
    let clip = |v: f64| v.clamp(0.0, 1.0);
    let mut pts = vec![(x0, clip(shift))];
    let mut prev = clip(shift);
    for &(x, fx) in e {
        pts.push((x, prev));
        prev = clip(fx + shift);
        pts.push((x, prev));
    }
    pts.push((x1, prev));
    pts
}

impl Cdf {
    fn file_name(&self) -> String {
        format!("cdf_{}", slug(&self.dist.field))
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), Error> {
        let f = Fonts::of(area);
        let d = &self.dist;
        let e = geometry::ecdf(&d.values);
        let xd = geometry::min_max(&d.values).unwrap_or((0.0, 1.0));
        let xr = geometry::padded(xd.0, xd.1, 0.03);
        let eps = super::stats::dkw_half_width(d.values.len(), 0.05);
        let title = format!(
            "{}: empirical CDF ({})",
            capital(&pretty(&d.field)),
            d.subtitle()
        );
        let mut ctx = style::panel(
            area,
            f,
            &title,
            Axis::new(axis(&pretty(&d.field), &d.unit), xr, xd).column(&d.field),
            Axis::probability("fraction of runs at or below [-]", (0.0, 1.0), (0.0, 1.0)),
        )?;
        // The DKW band: the true CDF lies inside it everywhere with 95 % confidence.
        let band = RGBColor(31, 119, 180).mix(0.18);
        let lower = steps(&e, -eps, xr.0, xr.1);
        let upper = steps(&e, eps, xr.0, xr.1);
        let polygon: Vec<(f64, f64)> = upper.iter().chain(lower.iter().rev()).copied().collect();
        ctx.draw_series(std::iter::once(Polygon::new(polygon, band.filled())))
            .map_err(draw_err)?
            .label(format!("95 % DKW band (+-{})", num(eps)))
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], band.filled()));
        let c = style::SERIES[0];
        ctx.draw_series(LineSeries::new(
            steps(&e, 0.0, xr.0, xr.1),
            c.stroke_width(2),
        ))
        .map_err(draw_err)?
        .label("empirical CDF")
        .legend(style::line_glyph(c, 2));
        let m = style::SERIES[3];
        let qs: Vec<(f64, f64)> = [0.05, 0.5, 0.95]
            .iter()
            .filter_map(|&p| quantile(&e, p).map(|x| (x, p)))
            .collect();
        let label = format!(
            "5 / 50 / 95 % quantiles: {}",
            qs.iter().map(|q| num(q.0)).collect::<Vec<_>>().join(" / ")
        );
        ctx.draw_series(qs.iter().map(|&q| Circle::new(q, 6, m.filled())))
            .map_err(draw_err)?
            .label(label)
            .legend(style::dot_glyph(m));
        let t_c = RGBColor(200, 0, 0);
        for (v, name) in &self.thresholds {
            if (xr.0..=xr.1).contains(v) {
                let below = e.iter().filter(|p| p.0 < *v).count();
                ctx.draw_series(DashedLineSeries::new(
                    [(*v, 0.0), (*v, 1.0)],
                    8,
                    5,
                    t_c.stroke_width(2),
                ))
                .map_err(draw_err)?
                .label(format!("{name} ({below} runs below)"))
                .legend(style::line_glyph(t_c, 2));
            } else {
                // Outside the data: named, not drawn (it would squash the data to a sliver).
                let side = if *v > xr.1 { "above" } else { "below" };
                ctx.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                    .map_err(draw_err)?
                    .label(format!(
                        "{name}: every run {} it",
                        if side == "above" { "below" } else { "above" }
                    ))
                    .legend(style::line_glyph(t_c, 2));
            }
        }
        style::legend(&mut ctx, f, SeriesLabelPosition::LowerRight)
    }
}
impl_chart!(Cdf);

struct Scatter {
    x: String,
    y: String,
    x_unit: String,
    y_unit: String,
    /// Spearman's rank correlation of the points.
    rho: Option<f64>,
    /// (x, y, outcome)
    points: Vec<(f64, f64, Outcome)>,
}

impl Scatter {
    fn file_name(&self) -> String {
        format!("scatter_{}_vs_{}", slug(&self.y), slug(&self.x))
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), Error> {
        let f = Fonts::of(area);
        let xs: Vec<f64> = self.points.iter().map(|p| p.0).collect();
        let ys: Vec<f64> = self.points.iter().map(|p| p.1).collect();
        let xd = geometry::min_max(&xs).unwrap_or((0.0, 1.0));
        let yd = geometry::min_max(&ys).unwrap_or((0.0, 1.0));
        let rho = self
            .rho
            .map(|r| format!(", rank correlation {:.2}", r))
            .unwrap_or_default();
        let title = format!(
            "{} against {} ({} runs{rho})",
            capital(&pretty(&self.y)),
            pretty(&self.x),
            self.points.len()
        );
        // Headroom above the points for the legend.
        let (a, b) = geometry::padded(yd.0, yd.1, 0.06);
        let mut ctx = style::panel(
            area,
            f,
            &title,
            Axis::new(
                axis(&pretty(&self.x), &self.x_unit),
                geometry::padded(xd.0, xd.1, 0.04),
                xd,
            )
            .column(&self.x),
            Axis::new(
                axis(&pretty(&self.y), &self.y_unit),
                (a, b + 0.15 * (b - a)),
                yd,
            )
            .column(&self.y),
        )?;
        let present = outcome_order(self.points.iter().map(|p| p.2));
        for o in &present {
            let c = o.colour();
            let n = self.points.iter().filter(|p| p.2 == *o).count();
            let s = ctx
                .draw_series(
                    self.points
                        .iter()
                        .filter(|p| p.2 == *o)
                        .map(|p| Circle::new((p.0, p.1), 4, c.mix(0.8).filled())),
                )
                .map_err(draw_err)?;
            if present.len() > 1 {
                s.label(format!("{o} ({n})")).legend(style::dot_glyph(c));
            }
        }
        if present.len() > 1 {
            style::legend(&mut ctx, f, SeriesLabelPosition::UpperRight)?;
        }
        Ok(())
    }
}
impl_chart!(Scatter);

struct SailProbability {
    x: String,
    unit: String,
    bins: Vec<SailBin>,
}

/// The top of a probability axis for intervals reaching `upper`: [0, 1] when they come near
/// 1, else cut to the intervals (10 % headroom, rounded up to a twentieth) so small
/// probabilities stay readable.
pub fn probability_top(upper: f64) -> f64 {
    if upper > 0.6 {
        1.0
    } else {
        ((upper * 1.1 * 20.0).ceil() / 20.0).clamp(0.05, 1.0)
    }
}

impl SailProbability {
    fn file_name(&self) -> String {
        format!("line_sail_vs_{}", slug(&self.x))
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), Error> {
        let f = Fonts::of(area);
        let lo = self.bins.first().map_or(0.0, |b| b.lo);
        let hi = self.bins.last().map_or(1.0, |b| b.hi);
        let runs: usize = self.bins.iter().map(|b| b.runs).sum();
        let title = format!(
            "Line-sail probability against {} ({runs} runs)",
            pretty(&self.x)
        );
        let c = style::SERIES[0];
        let e = style::SERIES[3];
        // Title, then the legend on a row of its own, the chart, and the run counts on a
        // strip under it: nothing is written inside the plotting area.
        let area = area.titled(&title, (FAMILY, f.title)).map_err(draw_err)?;
        let (_, h) = area.dim_in_pixel();
        let (legend_row, rest) = area.split_vertically(f.legend * 3);
        style::draw_legend(
            &legend_row,
            f,
            &[
                ("fraction of runs with line sail".into(), Glyph::Dot(c)),
                ("95 % Wilson interval".into(), Glyph::Line(e, 2)),
            ],
            2,
        )?;
        let (main, strip) = rest.split_vertically(h - f.legend * 3 - f.note * 2);
        let top = probability_top(self.bins.iter().map(|b| b.interval.1).fold(0.0, f64::max));
        let xr = geometry::padded(lo, hi, 0.03);
        let pd = self.bins.iter().fold((1.0f64, 0.0f64), |(a, b), s| {
            (a.min(s.interval.0), b.max(s.interval.1))
        });
        let mut ctx = style::panel(
            &main,
            f,
            "",
            Axis::new(axis(&pretty(&self.x), &self.unit), xr, (lo, hi)).column(&self.x),
            Axis::probability(
                "line-sail probability [-]",
                (0.0, top),
                (0.0, pd.1.max(pd.0)),
            ),
        )?;
        let cap = 0.15 * (hi - lo) / self.bins.len().max(1) as f64;
        ctx.draw_series(self.bins.iter().flat_map(|b| {
            let x = 0.5 * (b.lo + b.hi);
            let (l, u) = b.interval;
            [
                PathElement::new(vec![(x, l), (x, u)], e.stroke_width(2)),
                PathElement::new(vec![(x - cap, l), (x + cap, l)], e.stroke_width(2)),
                PathElement::new(vec![(x - cap, u), (x + cap, u)], e.stroke_width(2)),
            ]
        }))
        .map_err(draw_err)?;
        ctx.draw_series(self.bins.iter().map(|b| {
            let x = 0.5 * (b.lo + b.hi);
            Circle::new((x, b.sails as f64 / b.runs as f64), 6, c.filled())
        }))
        .map_err(draw_err)?;
        // The counts strip: the same x mapping as the chart (same margins and label area).
        let (w, sh) = strip.dim_in_pixel();
        let mut b = ChartBuilder::on(&strip);
        b.margin_left(f.tick)
            .margin_right(f.tick)
            .y_label_area_size((f.tick * 5).min(w / 4));
        let mut sctx = b
            .build_cartesian_2d(xr.0..xr.1, 0.0..1.0)
            .map_err(draw_err)?;
        let mut t = style::text_style(f.note, RGBColor(60, 60, 60));
        t.pos = plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Center,
        );
        let _ = sh;
        sctx.draw_series(self.bins.iter().map(|b| {
            Text::new(
                format!("n={}", b.runs),
                (0.5 * (b.lo + b.hi), 0.5),
                t.clone(),
            )
        }))
        .map_err(draw_err)?;
        Ok(())
    }
}
impl_chart!(SailProbability);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sail_bins_count_and_interval() {
        // Input 0..1 in two bins: [0, 0.5) has 1 sail in 2 runs, [0.5, 1] has 2 in 2.
        let pairs = [(0.0, false), (0.4, true), (0.6, true), (1.0, true)];
        let b = sail_bins(&pairs, 2).unwrap();
        assert_eq!(b.len(), 2);
        assert_eq!((b[0].runs, b[0].sails), (2, 1));
        assert_eq!((b[1].runs, b[1].sails), (2, 2));
        assert_eq!(b[1].interval.1, 1.0);
        assert!(b[0].interval.0 < 0.5 && b[0].interval.1 > 0.5);
        // Empty bins are dropped.
        let b = sail_bins(&[(0.0, false), (1.0, true)], 5).unwrap();
        assert_eq!(b.len(), 2);
    }

    #[test]
    fn quantiles_of_a_known_sample() {
        let e = geometry::ecdf(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(quantile(&e, 0.5), Some(2.0));
        assert_eq!(quantile(&e, 0.95), Some(4.0));
        assert_eq!(quantile(&e, 0.05), Some(1.0));
    }
}
