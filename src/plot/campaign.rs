//! Charts of a campaign: distributions of the key outputs, outputs against inputs, and the
//! line-sail probability against binned inputs.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::data::Table;
use super::geometry::{self, Z_95};
use super::style::{self, axis, capital, draw_err, num, pretty, Fonts};
use super::{impl_chart, slug, sweep, Chart, Plan, PlotError, PlotOptions};
use crate::error::InputError;
use crate::summary::SUMMARY_FIELDS;

/// The outputs whose histograms and CDFs are drawn (issue #7).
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
        .map(str::to_string)
        .collect()
}

/// Part files `DIR/*.parquet` (temporary files of a writer excluded), in name order.
fn parquet_files(dir: &Path, prefix: &str) -> Result<Vec<PathBuf>, PlotError> {
    let rd = match std::fs::read_dir(dir) {
        Ok(rd) => rd,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(PlotError::Io(format!("reading {}: {e}", dir.display()))),
    };
    let mut v: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            p.is_file()
                && name.ends_with(".parquet")
                && name.starts_with(prefix)
                && !name.contains(".tmp-")
        })
        .collect();
    v.sort();
    Ok(v)
}

fn need_numeric(t: &Table, option: &str, name: &str) -> Result<(), PlotError> {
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

pub fn plan(dir: &Path, opts: &PlotOptions) -> Result<Plan, PlotError> {
    let parts = parquet_files(dir, "")?;
    let traces = parquet_files(&dir.join("traces"), "run-")?;
    if parts.is_empty() && traces.is_empty() {
        return Err(InputError::new(
            "INPUT",
            dir.display(),
            "a campaign directory must hold *.parquet part files or traces/run-*.parquet",
        )
        .into());
    }
    let tables = parts
        .iter()
        .map(|p| Table::read(p))
        .collect::<Result<Vec<_>, _>>()?;
    let table = Table::concat(tables);
    let inputs = dispersed_inputs(&table);

    // Every named column is checked before anything is drawn.
    for (y, x) in &opts.scatter {
        need_numeric(&table, "--scatter", y)?;
        need_numeric(&table, "--scatter", x)?;
    }
    for x in &opts.sail_inputs {
        need_numeric(&table, "--sail-input", x)?;
    }

    let mut charts: Vec<Box<dyn Chart>> = Vec::new();
    let mut skipped = Vec::new();
    if !parts.is_empty() {
        for field in KEY_OUTPUTS {
            let values = table.f64(field).map(|v| finite(&v)).unwrap_or_default();
            if values.is_empty() {
                skipped.push(format!("hist_{field}, cdf_{field}: no non-null values"));
                continue;
            }
            let dist = Distribution {
                field: field.to_string(),
                unit: table.unit(field),
                values,
                rows: table.rows,
            };
            charts.push(Box::new(Histogram {
                bins: opts.bins,
                dist: dist.clone(),
            }));
            charts.push(Box::new(Cdf { dist }));
        }

        let pairs: Vec<(String, String)> = if opts.scatter.is_empty() {
            match inputs.first() {
                Some(x) => KEY_OUTPUTS
                    .iter()
                    .filter(|y| table.f64(y).is_some_and(|v| !finite(&v).is_empty()))
                    .map(|y| (y.to_string(), x.clone()))
                    .collect(),
                None => {
                    skipped.push("scatter: the campaign has no dispersed input column".into());
                    Vec::new()
                }
            }
        } else {
            opts.scatter.clone()
        };
        let sail = table.bool("line_sail");
        for (y, x) in pairs {
            let xs = table.f64(&x).expect("checked numeric");
            let ys = table.f64(&y).expect("checked numeric");
            let points = xs
                .iter()
                .zip(&ys)
                .enumerate()
                .filter_map(|(i, (a, b))| match (a, b) {
                    (Some(a), Some(b)) if a.is_finite() && b.is_finite() => {
                        Some((*a, *b, sail.as_ref().and_then(|s| s[i])))
                    }
                    _ => None,
                })
                .collect::<Vec<_>>();
            if points.is_empty() {
                skipped.push(format!("scatter_{y}_vs_{x}: no row with both values"));
                continue;
            }
            charts.push(Box::new(Scatter {
                x_unit: table.unit(&x),
                y_unit: table.unit(&y),
                x,
                y,
                points,
            }));
        }

        let sail_inputs = if opts.sail_inputs.is_empty() {
            inputs.clone()
        } else {
            opts.sail_inputs.clone()
        };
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
            }
            _ => skipped.push("line_sail_vs_*: no non-null line_sail column".into()),
        }
    }

    if traces.is_empty() {
        skipped.push("sweep_*: no traces/run-*.parquet in the campaign directory".into());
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

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let f = Fonts::of(area);
        let d = &self.dist;
        let bins = self
            .bins
            .unwrap_or_else(|| geometry::default_bins(d.values.len()));
        let (edges, w, counts) = geometry::histogram(&d.values, bins)
            .ok_or_else(|| PlotError::Draw("histogram of no values".into()))?;
        let top = *counts.iter().max().unwrap_or(&1) as f64;
        let xr = (edges[0], edges[edges.len() - 1] + w);
        let xr = geometry::padded(xr.0, xr.1, 0.02);
        let title = format!(
            "{}: histogram ({})",
            capital(&pretty(&d.field)),
            d.subtitle()
        );
        let mut ctx = style::build(area, f, &title, xr, (0.0, top * 1.1))?;
        style::mesh(
            &mut ctx,
            f,
            &axis(&pretty(&d.field), &d.unit),
            "runs per bin",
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
}

/// Empirical quantile: the smallest value whose ECDF reaches `p`.
fn quantile(sorted: &[(f64, f64)], p: f64) -> Option<f64> {
    sorted
        .iter()
        .find(|(_, f)| *f >= p - 1e-12)
        .map(|(x, _)| *x)
}

impl Cdf {
    fn file_name(&self) -> String {
        format!("cdf_{}", slug(&self.dist.field))
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let f = Fonts::of(area);
        let d = &self.dist;
        let e = geometry::ecdf(&d.values);
        let (lo, hi) = geometry::min_max(&d.values).unwrap_or((0.0, 1.0));
        let xr = geometry::padded(lo, hi, 0.03);
        let title = format!(
            "{}: empirical CDF ({})",
            capital(&pretty(&d.field)),
            d.subtitle()
        );
        let mut ctx = style::build(area, f, &title, xr, (0.0, 1.02))?;
        style::mesh(
            &mut ctx,
            f,
            &axis(&pretty(&d.field), &d.unit),
            "fraction of runs at or below [-]",
        )?;
        // A right-continuous step function: flat, then a jump at each sorted value.
        let mut pts = vec![(xr.0, 0.0)];
        let mut prev = 0.0;
        for &(x, fx) in &e {
            pts.push((x, prev));
            pts.push((x, fx));
            prev = fx;
        }
        pts.push((xr.1, prev));
        let c = style::SERIES[0];
        ctx.draw_series(LineSeries::new(pts, c.stroke_width(2)))
            .map_err(draw_err)?
            .label("empirical CDF")
            .legend(style::line_glyph(c, 2));
        let m = style::SERIES[3];
        let qs: Vec<(f64, f64, f64)> = [0.05, 0.5, 0.95]
            .iter()
            .filter_map(|&p| quantile(&e, p).map(|x| (p, x, p)))
            .collect();
        let label = format!(
            "5 / 50 / 95 % quantiles: {}",
            qs.iter().map(|q| num(q.1)).collect::<Vec<_>>().join(" / ")
        );
        ctx.draw_series(
            qs.iter()
                .map(|&(_, x, p)| Circle::new((x, p), 6, m.filled())),
        )
        .map_err(draw_err)?
        .label(label)
        .legend(style::dot_glyph(m));
        style::legend(&mut ctx, f, SeriesLabelPosition::LowerRight)
    }
}
impl_chart!(Cdf);

struct Scatter {
    x: String,
    y: String,
    x_unit: String,
    y_unit: String,
    /// (x, y, line sail if known)
    points: Vec<(f64, f64, Option<bool>)>,
}

impl Scatter {
    fn file_name(&self) -> String {
        format!("scatter_{}_vs_{}", slug(&self.y), slug(&self.x))
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let f = Fonts::of(area);
        let xs: Vec<f64> = self.points.iter().map(|p| p.0).collect();
        let ys: Vec<f64> = self.points.iter().map(|p| p.1).collect();
        let (x0, x1) = geometry::min_max(&xs).unwrap_or((0.0, 1.0));
        let (y0, y1) = geometry::min_max(&ys).unwrap_or((0.0, 1.0));
        let title = format!(
            "{} against {} ({} runs)",
            capital(&pretty(&self.y)),
            pretty(&self.x),
            self.points.len()
        );
        let mut ctx = style::build(area, f, &title, geometry::padded(x0, x1, 0.04), {
            // Headroom above the points for the legend.
            let (a, b) = geometry::padded(y0, y1, 0.06);
            (a, b + 0.15 * (b - a))
        })?;
        style::mesh(
            &mut ctx,
            f,
            &axis(&pretty(&self.x), &self.x_unit),
            &axis(&pretty(&self.y), &self.y_unit),
        )?;
        // Coloured by line sail where the campaign knows it: the usual first question.
        let groups: [(Option<bool>, &str, RGBColor); 3] = [
            (Some(false), "no line sail", style::SERIES[0]),
            (Some(true), "line sail", style::SERIES[3]),
            (None, "line sail unknown", style::SERIES[7]),
        ];
        let present: Vec<_> = groups
            .iter()
            .filter(|g| self.points.iter().any(|p| p.2 == g.0))
            .collect();
        for (key, label, c) in &present {
            let c = *c;
            let s = ctx
                .draw_series(
                    self.points
                        .iter()
                        .filter(|p| p.2 == *key)
                        .map(|p| Circle::new((p.0, p.1), 4, c.mix(0.8).filled())),
                )
                .map_err(draw_err)?;
            if present.len() > 1 {
                s.label(*label).legend(style::dot_glyph(c));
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

impl SailProbability {
    fn file_name(&self) -> String {
        format!("line_sail_vs_{}", slug(&self.x))
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let f = Fonts::of(area);
        let lo = self.bins.first().map_or(0.0, |b| b.lo);
        let hi = self.bins.last().map_or(1.0, |b| b.hi);
        let runs: usize = self.bins.iter().map(|b| b.runs).sum();
        let title = format!(
            "Line-sail probability against {} ({runs} runs)",
            pretty(&self.x)
        );
        let mut ctx = style::build(
            area,
            f,
            &title,
            geometry::padded(lo, hi, 0.03),
            // Above 1: room for the legend and the run counts over the intervals.
            (-0.02, 1.32),
        )?;
        style::mesh(
            &mut ctx,
            f,
            &axis(&pretty(&self.x), &self.unit),
            "line-sail probability [-]",
        )?;
        let c = style::SERIES[0];
        let e = style::SERIES[3];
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
        .map_err(draw_err)?
        .label("95 % Wilson interval")
        .legend(style::line_glyph(e, 2));
        ctx.draw_series(self.bins.iter().map(|b| {
            let x = 0.5 * (b.lo + b.hi);
            Circle::new((x, b.sails as f64 / b.runs as f64), 6, c.filled())
        }))
        .map_err(draw_err)?
        .label("fraction of runs with line sail")
        .legend(style::dot_glyph(c));
        ctx.draw_series(self.bins.iter().map(|b| {
            let x = 0.5 * (b.lo + b.hi);
            Text::new(
                format!("n={}", b.runs),
                (x - cap, b.interval.1 + 0.02),
                style::text_style(f.note, RGBColor(60, 60, 60)),
            )
        }))
        .map_err(draw_err)?;
        style::legend(&mut ctx, f, SeriesLabelPosition::UpperLeft)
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
