//! Campaign charts across inputs and outcomes: the scatter matrix of the varying inputs
//! against the key outputs, the frequencies of the phase-1 status sequences, and the outcome
//! map (an event's probability over two inputs, with counts).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::data::Table;
use super::frame::Axis;
use super::geometry::{self, Z_95};
use super::impl_chart;
use super::labels::{axis, capital, pretty};
use super::outcome::{outcome_order, Outcome};
use super::stats::strongest_input;
use super::style::{self, draw_err, Fonts, Glyph, FAMILY};
use crate::error::Error;

/// Row-aligned values of a column (`None` where null or not finite).
fn column(t: &Table, name: &str) -> Vec<Option<f64>> {
    t.f64(name)
        .unwrap_or_else(|| vec![None; t.rows])
        .into_iter()
        .map(|v| v.filter(|x| x.is_finite()))
        .collect()
}

/// One row of the scatter matrix: input values, output values, outcome.
type MatrixRow = (Vec<Option<f64>>, Vec<Option<f64>>, Outcome);

/// Every varying input against every key output, one small panel each, the points coloured
/// by the run's outcome (status, and line sail for ok runs).
pub struct ScatterMatrix {
    inputs: Vec<(String, String)>,
    outputs: Vec<(String, String)>,
    /// Per row: input values, output values, outcome.
    rows: Vec<MatrixRow>,
}

impl ScatterMatrix {
    pub fn new(t: &Table, inputs: &[String], outputs: &[String], outcome: &[Outcome]) -> Self {
        let ic: Vec<_> = inputs.iter().map(|n| column(t, n)).collect();
        let oc: Vec<_> = outputs.iter().map(|n| column(t, n)).collect();
        let rows = (0..t.rows)
            .map(|i| {
                (
                    ic.iter().map(|c| c[i]).collect(),
                    oc.iter().map(|c| c[i]).collect(),
                    outcome[i],
                )
            })
            .collect();
        ScatterMatrix {
            inputs: inputs.iter().map(|n| (n.clone(), t.unit(n))).collect(),
            outputs: outputs.iter().map(|n| (n.clone(), t.unit(n))).collect(),
            rows,
        }
    }

    fn file_name(&self) -> String {
        "scatter_matrix".into()
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), Error> {
        let f = Fonts::of(area);
        let title = format!(
            "Varying inputs against key outputs ({} runs)",
            self.rows.len()
        );
        let area = area.titled(&title, (FAMILY, f.title)).map_err(draw_err)?;
        let present = outcome_order(self.rows.iter().map(|r| r.2));
        let entries: Vec<(String, Glyph)> = present
            .iter()
            .map(|o| {
                let n = self.rows.iter().filter(|r| r.2 == *o).count();
                (format!("{o} ({n})"), Glyph::Dot(o.colour()))
            })
            .collect();
        let (legend_row, grid) = area.split_vertically(f.legend * 3);
        style::draw_legend(&legend_row, f, &entries, entries.len().max(1))?;
        let small = Fonts {
            title: 12,
            label: 12,
            tick: 11,
            legend: 12,
            note: 11,
        };
        let cells = grid.split_evenly((self.outputs.len(), self.inputs.len()));
        for (k, cell) in cells.iter().enumerate() {
            let (r, c) = (k / self.inputs.len(), k % self.inputs.len());
            let (xn, xu) = &self.inputs[c];
            let (yn, yu) = &self.outputs[r];
            let pts: Vec<(f64, f64, Outcome)> = self
                .rows
                .iter()
                .filter_map(|row| Some((row.0[c]?, row.1[r]?, row.2)))
                .collect();
            let xs: Vec<f64> = pts.iter().map(|p| p.0).collect();
            let ys: Vec<f64> = pts.iter().map(|p| p.1).collect();
            let xd = geometry::min_max(&xs).unwrap_or((0.0, 1.0));
            let yd = geometry::min_max(&ys).unwrap_or((0.0, 1.0));
            // Names only on the outer cells: inputs under the bottom row, outputs left of
            // the first column.
            let xl = if r + 1 == self.outputs.len() {
                axis(&pretty(xn), xu)
            } else {
                String::new()
            };
            let yl = if c == 0 {
                axis(&pretty(yn), yu)
            } else {
                String::new()
            };
            let mut ctx = style::panel(
                cell,
                small,
                "",
                Axis::new(xl, geometry::padded(xd.0, xd.1, 0.06), xd).column(xn),
                Axis::new(yl, geometry::padded(yd.0, yd.1, 0.06), yd).column(yn),
            )?;
            for o in &present {
                let col = o.colour();
                ctx.draw_series(
                    pts.iter()
                        .filter(|p| p.2 == *o)
                        .map(|p| Circle::new((p.0, p.1), 2, col.mix(0.7).filled())),
                )
                .map_err(draw_err)?;
            }
        }
        Ok(())
    }
}
impl_chart!(ScatterMatrix);

/// How often each phase-1 status sequence occurs, most frequent first.
pub struct StatusSequences {
    /// (sequence, runs)
    pub counts: Vec<(String, usize)>,
    pub rows: usize,
}

impl StatusSequences {
    pub fn new(t: &Table) -> Option<Self> {
        let seq = t.str("status_sequence")?;
        let status = t.str("status");
        let mut counts: Vec<(String, usize)> = Vec::new();
        for (i, s) in seq.iter().enumerate() {
            let key = match s.as_deref() {
                Some(s) if !s.is_empty() => s.replace('>', " > "),
                _ => format!(
                    "(no sequence: {})",
                    status
                        .as_ref()
                        .and_then(|v| v[i].clone())
                        .unwrap_or_else(|| "status unknown".into())
                ),
            };
            match counts.iter_mut().find(|c| c.0 == key) {
                Some(c) => c.1 += 1,
                None => counts.push((key, 1)),
            }
        }
        counts.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        Some(StatusSequences {
            counts,
            rows: t.rows,
        })
    }

    fn file_name(&self) -> String {
        "status_sequences".into()
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), Error> {
        let f = Fonts::of(area);
        let k = self.counts.len();
        let top = self.counts.first().map_or(1, |c| c.1) as f64;
        let title = format!(
            "Phase-1 status sequences ({} distinct in {} runs)",
            k, self.rows
        );
        let x = Axis::new("runs", (0.0, top * 1.08), (0.0, top));
        let mut ctx = style::category_panel(area, f, &title, x, k)?;
        // Row i from the top: a bar in its lower half, the sequence and count above it.
        let c = style::SERIES[0];
        let kf = k as f64;
        ctx.draw_series(self.counts.iter().enumerate().map(|(i, (_, n))| {
            let y0 = kf - i as f64 - 0.9;
            Rectangle::new([(0.0, y0), (*n as f64, y0 + 0.4)], c.mix(0.8).filled())
        }))
        .map_err(draw_err)?;
        let mut t = style::text_style(f.note, RGBColor(30, 30, 30));
        t.pos = plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Left,
            plotters::style::text_anchor::VPos::Center,
        );
        ctx.draw_series(self.counts.iter().enumerate().map(|(i, (s, n))| {
            let pct = 100.0 * *n as f64 / self.rows.max(1) as f64;
            Text::new(
                format!("{s}: {n} ({pct:.1} %)"),
                (top * 0.005, kf - i as f64 - 0.25),
                t.clone(),
            )
        }))
        .map_err(draw_err)?;
        Ok(())
    }
}
impl_chart!(StatusSequences);

/// One cell of the outcome map.
#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    pub x: (f64, f64),
    pub y: (f64, f64),
    pub runs: usize,
    pub hits: usize,
    pub interval: (f64, f64),
}

/// An event's probability over two inputs, on a grid of equal-width bins, with the runs and
/// hits in each cell.
pub struct OutcomeMap {
    pub event: String,
    pub x: (String, String),
    pub y: (String, String),
    pub cells: Vec<Cell>,
}

/// Bins per input of the outcome map: 6 x 6 cells hold about 8 runs each in a 300-run
/// campaign, enough for a count to mean something.
pub const MAP_BINS: usize = 6;

/// Count runs and hits on a `bins` x `bins` grid over the ranges of x and y.
pub fn grid(points: &[(f64, f64, bool)], bins: usize) -> Vec<Cell> {
    let xs: Vec<f64> = points.iter().map(|p| p.0).collect();
    let ys: Vec<f64> = points.iter().map(|p| p.1).collect();
    let (Some((x0, x1)), Some((y0, y1))) = (geometry::min_max(&xs), geometry::min_max(&ys)) else {
        return Vec::new();
    };
    let (wx, wy) = ((x1 - x0) / bins as f64, (y1 - y0) / bins as f64);
    let idx = |v: f64, lo: f64, w: f64| {
        if w > 0.0 {
            (((v - lo) / w).floor() as usize).min(bins - 1)
        } else {
            0
        }
    };
    let mut runs = vec![0usize; bins * bins];
    let mut hits = vec![0usize; bins * bins];
    for &(x, y, h) in points {
        let k = idx(y, y0, wy) * bins + idx(x, x0, wx);
        runs[k] += 1;
        hits[k] += usize::from(h);
    }
    (0..bins * bins)
        .filter(|&k| runs[k] > 0)
        .map(|k| {
            let (i, j) = (k % bins, k / bins);
            Cell {
                x: (x0 + i as f64 * wx, x0 + (i + 1) as f64 * wx),
                y: (y0 + j as f64 * wy, y0 + (j + 1) as f64 * wy),
                runs: runs[k],
                hits: hits[k],
                interval: geometry::wilson_interval(hits[k], runs[k], Z_95).expect("runs > 0"),
            }
        })
        .collect()
}

impl OutcomeMap {
    /// The line-sail map over the two varying inputs most rank-correlated with line sail
    /// (with the line-sail index when no run sails); `None` with fewer than two inputs.
    pub fn line_sail(t: &Table, inputs: &[String]) -> Option<Self> {
        if inputs.len() < 2 {
            return None;
        }
        let sail = t.bool("line_sail")?;
        let as_num: Vec<f64> = sail
            .iter()
            .flatten()
            .map(|&b| f64::from(u8::from(b)))
            .collect();
        let key = if as_num.iter().any(|&v| v > 0.0) && as_num.contains(&0.0) {
            "line_sail"
        } else {
            "line_sail_index"
        };
        let first = strongest_input(t, inputs, key)
            .map(|p| p.0)
            .unwrap_or_else(|| inputs[0].clone());
        let rest: Vec<String> = inputs.iter().filter(|n| **n != first).cloned().collect();
        let second = strongest_input(t, &rest, key)
            .map(|p| p.0)
            .unwrap_or_else(|| rest[0].clone());
        let xs = column(t, &first);
        let ys = column(t, &second);
        let points: Vec<(f64, f64, bool)> = (0..t.rows)
            .filter_map(|i| Some((xs[i]?, ys[i]?, sail[i]?)))
            .collect();
        if points.is_empty() {
            return None;
        }
        Some(OutcomeMap {
            event: "line_sail".into(),
            x: (first.clone(), t.unit(&first)),
            y: (second.clone(), t.unit(&second)),
            cells: grid(&points, MAP_BINS),
        })
    }

    fn file_name(&self) -> String {
        format!("outcome_map_{}", self.event)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), Error> {
        let f = Fonts::of(area);
        let runs: usize = self.cells.iter().map(|c| c.runs).sum();
        let hits: usize = self.cells.iter().map(|c| c.hits).sum();
        let title = format!(
            "{} probability over {} and {} ({hits} of {runs} runs)",
            capital(&pretty(&self.event)),
            pretty(&self.x.0),
            pretty(&self.y.0)
        );
        let area = area.titled(&title, (FAMILY, f.title)).map_err(draw_err)?;
        let (w, _) = area.dim_in_pixel();
        let bar_w = (f.tick * 10).min(w / 4);
        let (main, bar) = area.split_horizontally(w - bar_w);
        let xd = self
            .cells
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), c| {
                (a.min(c.x.0), b.max(c.x.1))
            });
        let yd = self
            .cells
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), c| {
                (a.min(c.y.0), b.max(c.y.1))
            });
        let mut ctx = style::panel(
            &main,
            f,
            "",
            Axis::new(
                axis(&pretty(&self.x.0), &self.x.1),
                geometry::padded(xd.0, xd.1, 0.01),
                xd,
            )
            .column(&self.x.0),
            Axis::new(
                axis(&pretty(&self.y.0), &self.y.1),
                geometry::padded(yd.0, yd.1, 0.01),
                yd,
            )
            .column(&self.y.0),
        )?;
        ctx.draw_series(self.cells.iter().map(|c| {
            let p = c.hits as f64 / c.runs as f64;
            Rectangle::new(
                [(c.x.0, c.y.0), (c.x.1, c.y.1)],
                style::scale_colour(p, 0.0, 1.0).filled(),
            )
        }))
        .map_err(draw_err)?;
        ctx.draw_series(
            self.cells
                .iter()
                .map(|c| Rectangle::new([(c.x.0, c.y.0), (c.x.1, c.y.1)], WHITE.stroke_width(1))),
        )
        .map_err(draw_err)?;
        let mut t = style::text_style(f.note, WHITE);
        t.pos = plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Center,
        );
        ctx.draw_series(self.cells.iter().map(|c| {
            let p = c.hits as f64 / c.runs as f64;
            // Dark text on the light end of the scale.
            let mut t = t.clone();
            if p > 0.6 {
                t.color = BLACK.to_backend_color();
            }
            Text::new(
                format!("{}/{}", c.hits, c.runs),
                (0.5 * (c.x.0 + c.x.1), 0.5 * (c.y.0 + c.y.1)),
                t,
            )
        }))
        .map_err(draw_err)?;
        style::colour_bar(&bar, f, "probability (hits/runs) [-]", 0.0, 1.0)
    }
}
impl_chart!(OutcomeMap);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_counts_runs_and_hits_per_cell() {
        // Four corners of the unit square on a 2 x 2 grid; the maximum falls in the last bin.
        let pts = [
            (0.0, 0.0, true),
            (1.0, 0.0, false),
            (0.0, 1.0, false),
            (1.0, 1.0, true),
            (0.9, 0.9, true),
        ];
        let g = grid(&pts, 2);
        assert_eq!(g.len(), 4);
        let at = |x: f64, y: f64| {
            g.iter()
                .find(|c| c.x.0 <= x && x <= c.x.1 && c.y.0 <= y && y <= c.y.1)
                .unwrap()
        };
        assert_eq!((at(0.1, 0.1).runs, at(0.1, 0.1).hits), (1, 1));
        assert_eq!((at(0.9, 0.1).runs, at(0.9, 0.1).hits), (1, 0));
        assert_eq!((at(0.9, 0.9).runs, at(0.9, 0.9).hits), (2, 2));
        assert_eq!(g.iter().map(|c| c.runs).sum::<usize>(), 5);
    }
}
