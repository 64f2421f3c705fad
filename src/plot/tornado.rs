//! Tornado charts of a Saltelli campaign: per output, one row per input (largest total index
//! on top) with its first-order and total Sobol' indices as bars and their 95 % bootstrap
//! intervals as whiskers (`crate::sensitivity`).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::frame::Axis;
use super::impl_chart;
use super::labels::{capital, pretty};
use super::style::{self, draw_err, Fonts};
use crate::error::Error;
use crate::sensitivity::{analysis, data, Measure, Options};

/// (index, low, high) of one measure.
type Estimate = (f64, f64, f64);

/// One output's chart.
pub struct Tornado {
    output: String,
    base_points: u64,
    /// (input, first order, total), sorted by total index, largest first.
    bars: Vec<(String, Estimate, Estimate)>,
}

/// The tornado charts of `dir` if it is a complete Saltelli design (else why not).
pub fn plan(dir: &Path) -> Result<Vec<Tornado>, String> {
    let d = data::read(dir, None, None).map_err(|e| e.report())?;
    if d.saltelli.is_none() {
        return Err(format!(
            "the design is sampler = \"{}\", not saltelli (no Sobol' indices)",
            d.sampler
        ));
    }
    let a = analysis::analyze(&d, Options::default(), true)?;
    let mut charts = Vec::new();
    for o in &a.outputs {
        let get = |input: &str, m: Measure| {
            a.rows
                .iter()
                .find(|r| &r.output == o && r.input == input && r.measure == m)
                .and_then(|r| Some((r.value?, r.low?, r.high?)))
        };
        let mut bars: Vec<(String, Estimate, Estimate)> = a
            .inputs
            .iter()
            .filter_map(|i| {
                Some((
                    i.clone(),
                    get(i, Measure::SobolFirst)?,
                    get(i, Measure::SobolTotal)?,
                ))
            })
            .collect();
        if bars.is_empty() {
            continue;
        }
        bars.sort_by(|x, y| y.2 .0.total_cmp(&x.2 .0));
        let base_points = a
            .rows
            .iter()
            .find(|r| &r.output == o && r.measure == Measure::SobolTotal)
            .map_or(0, |r| r.n);
        charts.push(Tornado {
            output: o.clone(),
            base_points,
            bars,
        });
    }
    Ok(charts)
}

impl Tornado {
    fn file_name(&self) -> String {
        format!("tornado_{}", super::slug(&self.output))
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), Error> {
        let f = Fonts::of(area);
        let k = self.bars.len();
        let lo = self
            .bars
            .iter()
            .map(|b| b.1 .1.min(b.2 .1))
            .fold(0.0f64, f64::min);
        let hi = self
            .bars
            .iter()
            .map(|b| b.1 .2.max(b.2 .2))
            .fold(0.0f64, f64::max);
        // Room on the left of zero for the input names.
        let span = (hi - lo).max(0.05);
        let x_range = (lo - 0.45 * span, hi + 0.05 * span);
        let title = format!(
            "{}: Sobol' indices, 95 % intervals ({} base points)",
            capital(&pretty(&self.output)),
            self.base_points
        );
        let x = Axis::new(
            "Sobol' index (bar: estimate, whisker: 95 % bootstrap interval)",
            x_range,
            (lo, hi),
        );
        let mut ctx = style::category_panel(area, f, &title, x, k)?;
        let kf = k as f64;
        let first = style::SERIES[0];
        let total = style::SERIES[1];
        // Row i from the top: total index in the upper half, first order in the lower half.
        for (i, (_, s1, st)) in self.bars.iter().enumerate() {
            let top = kf - i as f64 - 0.1;
            for (est, c, y0) in [(st, total, top - 0.4), (s1, first, top - 0.8)] {
                ctx.draw_series(std::iter::once(Rectangle::new(
                    [(0.0, y0), (est.0, y0 + 0.35)],
                    c.mix(0.8).filled(),
                )))
                .map_err(draw_err)?;
                let ym = y0 + 0.175;
                ctx.draw_series(std::iter::once(PathElement::new(
                    vec![(est.1, ym), (est.2, ym)],
                    BLACK.stroke_width(2),
                )))
                .map_err(draw_err)?;
                for xe in [est.1, est.2] {
                    ctx.draw_series(std::iter::once(PathElement::new(
                        vec![(xe, ym - 0.1), (xe, ym + 0.1)],
                        BLACK.stroke_width(2),
                    )))
                    .map_err(draw_err)?;
                }
            }
        }
        ctx.draw_series(std::iter::once(PathElement::new(
            vec![(0.0, 0.0), (0.0, kf)],
            BLACK.stroke_width(1),
        )))
        .map_err(draw_err)?;
        let mut t = style::text_style(f.tick, RGBColor(30, 30, 30));
        t.pos = plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Right,
            plotters::style::text_anchor::VPos::Center,
        );
        let label_x = lo - 0.02 * span;
        ctx.draw_series(self.bars.iter().enumerate().map(|(i, (name, _, _))| {
            Text::new(pretty(name), (label_x, kf - i as f64 - 0.5), t.clone())
        }))
        .map_err(draw_err)?;
        // Legend: the two bar colours.
        let mut lt = style::text_style(f.note, RGBColor(30, 30, 30));
        lt.pos = plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Left,
            plotters::style::text_anchor::VPos::Center,
        );
        let lx = hi - 0.3 * span;
        for (j, (c, label)) in [
            (total, "total order (Jansen)"),
            (first, "first order (Saltelli 2010)"),
        ]
        .iter()
        .enumerate()
        {
            let yl = 0.35 + 0.4 * j as f64;
            ctx.draw_series(std::iter::once(Rectangle::new(
                [(lx, yl - 0.1), (lx + 0.03 * span, yl + 0.1)],
                c.mix(0.8).filled(),
            )))
            .map_err(draw_err)?;
            ctx.draw_series(std::iter::once(Text::new(
                label.to_string(),
                (lx + 0.05 * span, yl),
                lt.clone(),
            )))
            .map_err(draw_err)?;
        }
        Ok(())
    }
}
impl_chart!(Tornado);
