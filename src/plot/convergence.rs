//! Convergence charts of a campaign directory: each event's probability with its 95 % Wilson
//! interval against the number of runs (the prefix of run_ids 0..n), and quantiles with their
//! distribution-free 95 % interval likewise; the stop point of a `[stop]` campaign is marked.
//! They answer "was the campaign large enough?" at a glance.

use crate::file_metadata as keys;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::campaign::collect::{find_parts, stop_state};
use crate::campaign::events::COLUMN_PREFIX;
use crate::campaign::output::{read_cells, Cell};
use crate::campaign::stats::{exact_quantile, wilson, Z95};
use crate::campaign::stop::quantile_interval;
use crate::error::Error;
use crate::plot::frame::Axis;
use crate::plot::labels::{axis, num, pretty};
use crate::plot::style::{self, draw_err, Fonts};
use crate::plot::{impl_chart, slug, Chart, Plan};

/// Number of points along each curve.
const POINTS: usize = 120;

/// Quantiles drawn when the campaign has no quantile stop target: (field, q).
const DEFAULT_QUANTILES: &[(&str, f64)] =
    &[("peak_line_tension_n", 0.99), ("danger_clearance_m", 0.01)];

/// One curve: the estimate and its interval at increasing prefix lengths.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    /// (runs, estimate, low, high).
    pub points: Vec<(f64, f64, f64, f64)>,
}

/// The prefix lengths: POINTS evenly spaced counts up to `n` (every count when fewer).
fn prefix_lengths(n: usize) -> Vec<usize> {
    if n <= POINTS {
        return (1..=n).collect();
    }
    let mut v: Vec<usize> = (1..=POINTS).map(|i| i * n / POINTS).collect();
    v.dedup();
    v
}

/// The running proportion of `values` (in run_id order) with its Wilson interval.
pub fn proportion_curve(values: &[Option<bool>]) -> Curve {
    let mut points = Vec::new();
    let (mut hits, mut known, mut at) = (0u64, 0u64, 0usize);
    for n in prefix_lengths(values.len()) {
        for v in values[at..n].iter().flatten() {
            known += 1;
            hits += *v as u64;
        }
        at = n;
        if let Some((lo, hi)) = wilson(hits, known, Z95) {
            points.push((n as f64, hits as f64 / known as f64, lo, hi));
        }
    }
    Curve { points }
}

/// The running q-quantile of `values` with its order-statistic interval (where it exists).
pub fn quantile_curve(values: &[Option<f64>], q: f64) -> Curve {
    let mut points = Vec::new();
    for n in prefix_lengths(values.len()) {
        let mut v: Vec<f64> = values[..n].iter().flatten().copied().collect();
        v.sort_by(f64::total_cmp);
        if let (Some(e), Some((lo, hi))) = (exact_quantile(&v, q), quantile_interval(&v, q)) {
            points.push((n as f64, e, lo, hi));
        }
    }
    Curve { points }
}

struct Convergence {
    file: String,
    title: String,
    y_label: String,
    curve: Curve,
    stop_at: Option<u64>,
    probability: bool,
}

impl Convergence {
    fn file_name(&self) -> String {
        self.file.clone()
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), Error> {
        let f = Fonts::of(area);
        let pts = &self.curve.points;
        let (first, last) = match (pts.first(), pts.last()) {
            (Some(a), Some(b)) => (*a, *b),
            _ => return Ok(()),
        };
        let (mut lo, mut hi) = pts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.2), b.max(p.3))
            });
        if self.probability {
            // The first runs' intervals are wide: keep the final interval readable (a few of
            // its widths above it), and let the early band run off the top.
            hi = hi
                .min(last.3 + 4.0 * (last.3 - last.2))
                .max(last.3 * 1.5)
                .min(1.0);
            lo = lo.max(0.0);
        }
        if hi - lo <= 0.0 {
            let d = if lo == 0.0 { 1e-3 } else { 1e-3 * lo.abs() };
            (lo, hi) = (lo - d, hi + d);
        }
        let pad = 0.08 * (hi - lo);
        let mut y_range = (lo - pad, hi + 2.5 * pad);
        if self.probability {
            y_range = (y_range.0.max(0.0), y_range.1.min(1.0));
        }
        let x_span = (last.0 - first.0).max(1.0);
        let x_range = (first.0 - 0.02 * x_span, last.0 + 0.02 * x_span);
        let x = Axis::new("runs (prefix of run_ids 0..n)", x_range, (first.0, last.0));
        let y = if self.probability {
            Axis::probability(self.y_label.clone(), y_range, (lo, hi))
        } else {
            Axis::new(self.y_label.clone(), y_range, (lo, hi))
        };
        let y = (y_range, y);
        let mut ctx = style::panel(area, f, &self.title, x, y.1)?;
        let (y, x_hi) = (y.0, last.0);
        let band = style::SERIES[0];
        let poly: Vec<(f64, f64)> = pts
            .iter()
            .map(|p| (p.0, p.3))
            .chain(pts.iter().rev().map(|p| (p.0, p.2)))
            .collect();
        ctx.draw_series(std::iter::once(Polygon::new(poly, band.mix(0.25).filled())))
            .map_err(draw_err)?
            .label("95 % interval")
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 5), (x + 20, y + 5)], band.mix(0.25).filled())
            });
        ctx.draw_series(LineSeries::new(
            pts.iter().map(|p| (p.0, p.1)),
            band.stroke_width(3),
        ))
        .map_err(draw_err)?
        .label("estimate")
        .legend(style::line_glyph(band, 3));
        {
            let c = RGBColor(90, 90, 90);
            ctx.draw_series(DashedLineSeries::new(
                vec![(first.0, last.1), (x_hi, last.1)],
                8,
                6,
                c.stroke_width(1),
            ))
            .map_err(draw_err)?
            .label(format!("final estimate {}", num(last.1)))
            .legend(style::line_glyph(c, 1));
        }
        if let Some(n) = self.stop_at {
            let c = style::SERIES[3];
            ctx.draw_series(std::iter::once(PathElement::new(
                vec![(n as f64, y.0), (n as f64, y.1)],
                c.stroke_width(2),
            )))
            .map_err(draw_err)?
            .label(format!("stop point ({n} runs)"))
            .legend(style::line_glyph(c, 2));
        }
        // Away from the curve: below it when the estimate sits high.
        let pos = if self.probability && last.1 > 0.5 {
            SeriesLabelPosition::LowerRight
        } else {
            SeriesLabelPosition::UpperRight
        };
        style::legend(&mut ctx, f, pos)
    }
}
impl_chart!(Convergence);

/// The convergence charts of a campaign directory (none when it holds no result parts), and
/// what was skipped with the reason.
pub fn plan(dir: &Path) -> Result<Plan, Error> {
    let Ok(parts) = find_parts(dir) else {
        return Ok(Plan {
            charts: Vec::new(),
            skipped: vec!["convergence_*: no result parts".into()],
        });
    };
    let stop = stop_state(&parts)?;
    let stop_at = stop.as_ref().and_then(|s| s.stop_at);
    // Every row in run_id order; the curves use the leading run_ids present (and no further
    // than the stop point).
    let mut names: Vec<String> = Vec::new();
    let mut rows: Vec<(u64, Vec<Cell>)> = Vec::new();
    for f in &parts.files {
        let (n, r) = read_cells(f).map_err(|e| Error::reading_part(f, e))?;
        let id = n.iter().position(|c| c == "run_id").unwrap_or(0);
        if names.is_empty() {
            names = n;
        }
        rows.extend(r.into_iter().filter_map(|c| match c[id] {
            Cell::I64(v) => Some((v as u64, c)),
            _ => None,
        }));
    }
    rows.sort_by_key(|r| r.0);
    let prefix = rows
        .iter()
        .enumerate()
        .take_while(|(i, r)| r.0 == *i as u64)
        .count();
    let prefix = stop_at.map_or(prefix, |n| prefix.min(n as usize));
    let rows = &rows[..prefix];
    let col = |name: &str| names.iter().position(|c| c == name);
    let mut charts: Vec<Box<dyn Chart>> = Vec::new();
    let mut skipped = Vec::new();
    for (c, name) in names
        .iter()
        .enumerate()
        .filter(|(_, n)| n.starts_with(COLUMN_PREFIX))
    {
        let values: Vec<Option<bool>> = rows
            .iter()
            .map(|r| match r.1[c] {
                Cell::Bool(b) => Some(b),
                _ => None,
            })
            .collect();
        let curve = proportion_curve(&values);
        if curve.points.is_empty() {
            skipped.push(format!("convergence_{name}: no run defines it"));
            continue;
        }
        let event = &name[COLUMN_PREFIX.len()..];
        charts.push(Box::new(Convergence {
            file: format!("convergence_{name}"),
            title: format!("P({event}) against the number of runs"),
            y_label: format!("P({event}) [-]"),
            curve,
            stop_at,
            probability: true,
        }));
    }
    let targets: Vec<(String, f64)> = match stop.as_ref() {
        Some(_) => {
            let text = parts
                .metadata
                .get(keys::CAMPAIGN_SPEC)
                .cloned()
                .unwrap_or_default();
            crate::campaign::stop::from_campaign_toml(&text, keys::CAMPAIGN_SPEC, None)
                .ok()
                .flatten()
                .map(|r| r.quantiles.iter().map(|q| (q.field.clone(), q.q)).collect())
                .unwrap_or_default()
        }
        None => Vec::new(),
    };
    let targets = if targets.is_empty() {
        DEFAULT_QUANTILES
            .iter()
            .map(|(f, q)| (f.to_string(), *q))
            .collect()
    } else {
        targets
    };
    for (field, q) in targets {
        let Some(c) = col(&field) else {
            skipped.push(format!("convergence_{field}: no such column"));
            continue;
        };
        let values: Vec<Option<f64>> = rows
            .iter()
            .map(|r| r.1[c].f64().filter(|x| x.is_finite()))
            .collect();
        let curve = quantile_curve(&values, q);
        if curve.points.is_empty() {
            skipped.push(format!(
                "convergence_{field}_q{q}: too few values for a 95 % interval of the q{q} quantile"
            ));
            continue;
        }
        let unit = crate::summary::SUMMARY_FIELDS
            .iter()
            .find(|f| f.name == field)
            .map_or("", |f| f.unit);
        charts.push(Box::new(Convergence {
            file: format!("convergence_{}_q{}", slug(&field), slug(&q.to_string())),
            title: format!(
                "{} quantile q = {q} against the number of runs",
                pretty(&field)
            ),
            y_label: axis(&format!("{} q{q}", pretty(&field)), unit),
            curve,
            stop_at,
            probability: false,
        }));
    }
    Ok(Plan { charts, skipped })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curves_are_the_running_estimates() {
        let v: Vec<Option<bool>> = (0..10)
            .map(|i| if i == 3 { None } else { Some(i % 2 == 0) })
            .collect();
        let c = proportion_curve(&v);
        assert_eq!(c.points.len(), 10);
        // After 5 runs: 0, 1, 2, 4 known; 0, 2, 4 hits -> 3 of 4.
        let p = c.points[4];
        assert_eq!(p.0, 5.0);
        assert_eq!(p.1, 0.75);
        assert_eq!((p.2, p.3), wilson(3, 4, Z95).unwrap());
        let x: Vec<Option<f64>> = (0..300).map(|i| Some(i as f64)).collect();
        let q = quantile_curve(&x, 0.5);
        let last = q.points.last().unwrap();
        assert_eq!(last.0, 300.0);
        assert_eq!(last.1, 149.0);
        assert!(last.2 < 149.0 && last.3 > 149.0);
        assert_eq!(prefix_lengths(1000).len(), POINTS);
    }
}
