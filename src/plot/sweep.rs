//! Family charts of a sweep (a `grid` campaign with traces kept): one curve per run, coloured
//! by the swept input (the seed's Figures 7-9).

use std::path::PathBuf;
use std::sync::Arc;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::data::Table;
use super::frame::Axis;
use super::geometry;
use super::labels::{self, axis, pretty};
use super::style::{self, draw_err, Fonts, FAMILY};
use super::trace_data::TraceData;
use super::{impl_chart, Chart, Plan, PlotOptions};
use crate::error::Error;
use crate::error::InputError;
use crate::scenario::{paths, Bay};

/// The sweep variable the seed's figures use.
pub const DEFAULT_COLOUR_BY: &str = "extraction_traction_ratio";

/// One traced run of the sweep with its value of the colouring input.
pub struct SweepRun {
    pub run_id: u64,
    pub value: f64,
    pub trace: TraceData,
}

pub struct Sweep {
    pub column: String,
    pub unit: String,
    pub runs: Vec<SweepRun>,
    pub bay: Option<Bay>,
}

/// `run-<id>.parquet` -> id.
fn run_id_of(p: &std::path::Path) -> Option<u64> {
    p.file_name()?
        .to_str()?
        .strip_prefix("run-")?
        .strip_suffix(".parquet")?
        .parse()
        .ok()
}

/// The value of a campaign column in a trace's own scenario: the column is the dotted path
/// with `.` replaced by `_`.
fn value_from_scenario(t: &TraceData, column: &str) -> Option<f64> {
    let s = t.scenario.as_ref()?;
    paths::numeric_paths(s)
        .into_iter()
        .find(|p| p.replace('.', "_") == column)
        .and_then(|p| paths::get_f64(s, &p).ok())
}

pub fn plan(
    traces: &[PathBuf],
    table: &Table,
    inputs: &[String],
    opts: &PlotOptions,
) -> Result<Plan, Error> {
    let mut skipped = Vec::new();
    let column = match &opts.colour_by {
        Some(c) => c.clone(),
        None if table.column(DEFAULT_COLOUR_BY).is_some() || table.rows == 0 => {
            DEFAULT_COLOUR_BY.to_string()
        }
        None => inputs
            .first()
            .cloned()
            .unwrap_or_else(|| DEFAULT_COLOUR_BY.to_string()),
    };
    let by_run: Vec<(u64, f64)> = match (table.f64("run_id"), table.f64(&column)) {
        (Some(ids), Some(vals)) => ids
            .iter()
            .zip(&vals)
            .filter_map(|(i, v)| Some((i.map(|i| i as u64)?, (*v)?)))
            .collect(),
        _ => Vec::new(),
    };
    let mut runs = Vec::new();
    for p in traces {
        let Some(id) = run_id_of(p) else {
            skipped.push(format!("{}: not named run-<id>.parquet", p.display()));
            continue;
        };
        let trace = TraceData::read(p)?;
        let value = by_run
            .iter()
            .find(|(i, _)| *i == id)
            .map(|(_, v)| *v)
            .or_else(|| value_from_scenario(&trace, &column));
        match value {
            Some(value) => runs.push(SweepRun {
                run_id: id,
                value,
                trace,
            }),
            None => {
                if opts.colour_by.is_some() {
                    return Err(InputError::new(
                        "--colour-by",
                        &column,
                        format!(
                            "must be a campaign column or a scenario path (as a_b_c) with a value \
                             for every traced run; run {id} has none"
                        ),
                    )
                    .into());
                }
                skipped.push(format!(
                    "run {id}: no value of {column}, left out of sweep_*"
                ));
            }
        }
    }
    runs.sort_by(|a, b| a.value.total_cmp(&b.value).then(a.run_id.cmp(&b.run_id)));
    if runs.is_empty() {
        skipped.push("sweep_*: no traced run could be placed on the colour scale".into());
        return Ok(Plan {
            charts: Vec::new(),
            skipped,
        });
    }
    let bay = runs
        .iter()
        .find_map(|r| r.trace.scenario.as_ref().and_then(|s| s.bay.clone()));
    let unit = if table.column(&column).is_some() {
        table.unit(&column)
    } else {
        labels::unit_from_name(&column).to_string()
    };
    let sweep = Arc::new(Sweep {
        column,
        unit,
        runs,
        bay,
    });
    let mut charts: Vec<Box<dyn Chart>> = Vec::new();
    if sweep.runs.iter().all(|r| r.trace.phase1.is_empty()) {
        skipped.push("sweep_*: the traces have no phase-1 rows".into());
    } else {
        for kind in [Kind::Pitch, Kind::PhasePlane, Kind::Cg] {
            charts.push(Box::new(SweepChart {
                sweep: sweep.clone(),
                kind,
            }));
        }
    }
    Ok(Plan { charts, skipped })
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Pitch,
    PhasePlane,
    Cg,
}

struct SweepChart {
    sweep: Arc<Sweep>,
    kind: Kind,
}

impl SweepChart {
    fn file_name(&self) -> String {
        match self.kind {
            Kind::Pitch => "sweep_pitch",
            Kind::PhasePlane => "sweep_phase_plane",
            Kind::Cg => "sweep_cg",
        }
        .into()
    }

    fn curve(&self, t: &TraceData) -> Vec<(f64, f64)> {
        t.phase1
            .iter()
            .map(|r| match self.kind {
                Kind::Pitch => (r.t_s, r.theta_deg),
                Kind::PhasePlane => (r.pitch_rate_dps, r.theta_deg),
                Kind::Cg => (r.x_m, r.y_m),
            })
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect()
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), Error> {
        let f = Fonts::of(area);
        let s = &self.sweep;
        let (w, _) = area.dim_in_pixel();
        let bar_w = (f.tick * 10).min(w / 4);
        let (main, bar) = area.split_horizontally(w - bar_w);
        let curves: Vec<(f64, Vec<(f64, f64)>)> = s
            .runs
            .iter()
            .map(|r| (r.value, self.curve(&r.trace)))
            .collect();
        // A run that never left the bay (no phase 2) sits on the floor until the time limit:
        // the axes are those of the runs that left, and the others are cut to them (counted
        // in the title).
        let left: Vec<bool> = s.runs.iter().map(|r| !r.trace.phase2.is_empty()).collect();
        let scale_all = !left.iter().any(|&l| l);
        let stayed = left.iter().filter(|&&l| !l).count();
        let mut xs: Vec<f64> = Vec::new();
        let mut ys: Vec<f64> = Vec::new();
        for (c, &l) in curves.iter().zip(&left) {
            if l || scale_all {
                xs.extend(c.1.iter().map(|p| p.0));
                ys.extend(c.1.iter().map(|p| p.1));
            }
        }
        if let (Kind::Cg, Some(bay)) = (self.kind, &s.bay) {
            xs.extend(bay.floor_x_m.iter().chain(&bay.ceiling_x_m));
            ys.extend(bay.floor_y_m.iter().chain(&bay.ceiling_y_m));
        }
        let xd = geometry::min_max(&xs).unwrap_or((0.0, 1.0));
        let yd = geometry::min_max(&ys).unwrap_or((0.0, 1.0));
        let xr = geometry::padded(xd.0, xd.1, 0.03);
        let yr = geometry::padded(yd.0, yd.1, 0.06);
        let yr = if self.kind == Kind::Cg {
            // Room for the legend above the bay.
            (yr.0, yr.1 + 0.35 * (yr.1 - yr.0))
        } else {
            yr
        };
        let curves: Vec<(f64, Vec<(f64, f64)>)> = curves
            .into_iter()
            .map(|(v, pts)| {
                let inside = pts
                    .into_iter()
                    .filter(|p| (xr.0..=xr.1).contains(&p.0) && (yr.0..=yr.1).contains(&p.1))
                    .collect();
                (v, inside)
            })
            .collect();
        let (lo, hi) = (
            s.runs.first().map_or(0.0, |r| r.value),
            s.runs.last().map_or(1.0, |r| r.value),
        );
        let var = pretty(&s.column);
        let n = s.runs.len();
        let cut = if stayed > 0 && !scale_all {
            format!(", {stayed} no_exit cut")
        } else {
            String::new()
        };
        let (title, xl, yl) = match self.kind {
            Kind::Pitch => (
                format!("Pitch against time, {n} runs{cut}"),
                axis("time t", "s"),
                axis("pitch angle", "deg"),
            ),
            Kind::PhasePlane => (
                format!("Phase planes, {n} runs{cut}"),
                axis("pitch rate", "deg/s"),
                axis("pitch angle", "deg"),
            ),
            Kind::Cg => (
                format!("CG trajectories, {n} runs{cut}"),
                axis("bay x (aft)", "m"),
                axis("bay y (up)", "m"),
            ),
        };
        let main = main.titled(&title, (FAMILY, f.title)).map_err(draw_err)?;
        // The CG paths at equal scale, as in the bay chart.
        let main = if self.kind == Kind::Cg {
            style::equal_scale_split(&main, f, xr, yr).0
        } else {
            main
        };
        let mut ctx = style::panel(&main, f, "", Axis::new(xl, xr, xd), Axis::new(yl, yr, yd))?;
        if let (Kind::Cg, Some(bay)) = (self.kind, &s.bay) {
            let floor = geometry::points(&bay.floor_x_m, &bay.floor_y_m);
            let ceiling = geometry::points(&bay.ceiling_x_m, &bay.ceiling_y_m);
            let grey = RGBColor(120, 120, 120);
            ctx.draw_series(LineSeries::new(floor, BLACK.stroke_width(3)))
                .map_err(draw_err)?
                .label("floor and ramp")
                .legend(style::line_glyph(BLACK, 3));
            ctx.draw_series(LineSeries::new(ceiling, grey.stroke_width(3)))
                .map_err(draw_err)?
                .label("ceiling")
                .legend(style::line_glyph(grey, 3));
        }
        for (v, pts) in &curves {
            let c = style::scale_colour(*v, lo, hi);
            ctx.draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
                .map_err(draw_err)?;
        }
        if self.kind == Kind::Cg && s.bay.is_some() {
            style::legend(&mut ctx, f, SeriesLabelPosition::LowerLeft)?;
        }
        // The colour bar is the legend of the family.
        style::colour_bar(&bar, f, &axis(&var, &s.unit), lo, hi)
    }
}
impl_chart!(SweepChart);
