//! Charts of one run, from a trace file (`simulate --trace`).

use std::path::Path;
use std::sync::Arc;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::frame::Axis;
use super::geometry::{self, Bow, PayloadBox};
use super::labels::{axis, num};
use super::style::{self, draw_err, Fonts, Glyph, FAMILY};
use super::trace_data::{P1Row, P2Frame, TraceData};
use super::{impl_chart, Chart, LineFrame, Plan, PlotOptions};
use crate::error::Error;
use crate::error::InputError;
use crate::scenario::Bay;

/// At most this many payload outlines or line shapes by default (more crowd the legend).
const DEFAULT_INSTANTS: usize = 8;

pub fn plan(path: &Path, opts: &PlotOptions) -> Result<Plan, Error> {
    let data = Arc::new(TraceData::read(path)?);
    plan_trace(data, opts)
}

/// The single-run charts a trace supports.
pub fn plan_trace(data: Arc<TraceData>, opts: &PlotOptions) -> Result<Plan, Error> {
    let mut charts: Vec<Box<dyn Chart>> = Vec::new();
    let mut skipped = Vec::new();
    let title_tag = data
        .scenario
        .as_ref()
        .map(|s| format!(" ({})", s.name))
        .unwrap_or_default();

    let p1_times: Vec<f64> = data.phase1.iter().map(|r| r.t_s).collect();
    let instants = pick_instants(
        "--at",
        &p1_times,
        &opts.instants_s,
        default_p1_instants(&data),
    )?;
    if data.phase1.is_empty() {
        skipped.push("bay, pitch, phase_plane: the trace has no phase-1 rows".to_string());
    } else {
        match bay_geometry(&data) {
            Ok((bay, pbox)) => charts.push(Box::new(BayChart {
                data: data.clone(),
                bay,
                pbox,
                rows: instants,
                title: format!("Extraction: payload in the bay{title_tag}"),
            })),
            Err(why) => skipped.push(format!("bay: {why}")),
        }
        charts.push(Box::new(PitchChart {
            data: data.clone(),
            title: format!("Pitch during extraction{title_tag}"),
        }));
        charts.push(Box::new(PhasePlaneChart {
            data: data.clone(),
            title: format!("Phase plane of the pitch motion{title_tag}"),
        }));
    }

    let p2_times: Vec<f64> = data.phase2.iter().map(|f| f.t_s).collect();
    // Straightening ends at line stretch: the default shapes span the deployment up to it
    // (the whole trace when the trace does not say when it came).
    let stretch = data.summary_f64("line_stretch_time_s");
    let until = stretch.map_or(p2_times.len(), |ts| {
        p2_times.iter().filter(|&&t| t <= ts).count().max(1)
    });
    let default_frames = evenly(until, DEFAULT_INSTANTS);
    let frames = pick_instants(
        "--line-at",
        &p2_times,
        &opts.line_instants_s,
        default_frames,
    )?;
    if data.phase2.is_empty() {
        skipped
            .push("line_shapes, line_tension, overload: the trace has no phase-2 rows".to_string());
    } else {
        let full_line_m = data
            .scenario
            .as_ref()
            .map(|s| s.line.length_m + s.canopy.length_m);
        charts.push(Box::new(LineShapesChart {
            data: data.clone(),
            frames,
            frame: opts.line_frame,
            full_line_m,
            title: format!("Line shapes{title_tag}"),
        }));
        charts.push(Box::new(TensionChart {
            data: data.clone(),
            title: format!("Tension at the payload attachment{title_tag}"),
        }));
        charts.push(Box::new(OverloadChart {
            data,
            title: format!("Overloads{title_tag}"),
        }));
    }
    Ok(Plan { charts, skipped })
}

fn bay_geometry(data: &TraceData) -> Result<(Bay, PayloadBox), String> {
    let s = data
        .scenario
        .as_ref()
        .ok_or("the trace has no scenario metadata (airdrop.scenario)")?;
    let bay = s.bay.clone().ok_or("the scenario has no [bay]")?;
    let (Some(h), Some(cg)) = (s.payload.height_m, s.payload.cg_factor) else {
        return Err("the scenario has no payload.height_m or payload.cg_factor".into());
    };
    Ok((
        bay,
        PayloadBox {
            length_m: s.payload.length_m,
            height_m: h,
            cg_factor: cg,
        },
    ))
}

/// Default outline instants: where each status begins, and the last instant (at most
/// [`DEFAULT_INSTANTS`], evenly thinned).
fn default_p1_instants(data: &TraceData) -> Vec<usize> {
    let mut idx: Vec<usize> = Vec::new();
    for (i, r) in data.phase1.iter().enumerate() {
        if i == 0 || data.phase1[i - 1].status != r.status {
            idx.push(i);
        }
    }
    if let Some(last) = data.phase1.len().checked_sub(1) {
        if idx.last() != Some(&last) {
            idx.push(last);
        }
    }
    if idx.len() > DEFAULT_INSTANTS {
        let keep = evenly(idx.len(), DEFAULT_INSTANTS);
        idx = keep.into_iter().map(|k| idx[k]).collect();
    }
    idx
}

/// `k` indices evenly spread over `0..n`, first and last included.
fn evenly(n: usize, k: usize) -> Vec<usize> {
    if n == 0 {
        return Vec::new();
    }
    if n <= k || k < 2 {
        return (0..n.min(k.max(1))).collect();
    }
    let mut v: Vec<usize> = (0..k)
        .map(|i| ((i as f64) * (n - 1) as f64 / (k - 1) as f64).round() as usize)
        .collect();
    v.dedup();
    v
}

/// Row indices for the requested instants (nearest traced instant), or the default. An instant
/// outside the traced time range is refused.
fn pick_instants(
    option: &str,
    times: &[f64],
    requested: &[f64],
    default: Vec<usize>,
) -> Result<Vec<usize>, Error> {
    if requested.is_empty() {
        return Ok(default);
    }
    let (Some(&t0), Some(&t1)) = (times.first(), times.last()) else {
        return Err(InputError::new(
            option,
            format!("{requested:?}"),
            "this trace has no rows of that phase",
        )
        .into());
    };
    // Half a trace interval of slack: asking for the end time of a run rounded to a few digits
    // must not be refused.
    let slack = if times.len() > 1 {
        0.5 * (t1 - t0) / (times.len() - 1) as f64
    } else {
        0.0
    };
    let mut out = Vec::new();
    for &t in requested {
        if t < t0 - slack || t > t1 + slack {
            return Err(InputError::new(
                option,
                t,
                format!("must lie within the traced time range [{t0}, {t1}] s"),
            )
            .into());
        }
        let i = times.partition_point(|&x| x < t);
        let i = match i {
            0 => 0,
            i if i >= times.len() => times.len() - 1,
            i if (times[i] - t) < (t - times[i - 1]) => i,
            i => i - 1,
        };
        out.push(i);
    }
    Ok(out)
}

/// The closest approach of any danger point to the ceiling over the traced instants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Approach {
    /// Phase-1 row index.
    pub row: usize,
    /// Danger point index (scenario order).
    pub point: usize,
    /// Clearance (negative: above the ceiling).
    pub clearance_m: f64,
    pub at_m: [f64; 2],
    /// The nearest point of the ceiling.
    pub ceiling_m: [f64; 2],
}

pub fn closest_approach(rows: &[P1Row], ceiling_x: &[f64], ceiling_y: &[f64]) -> Option<Approach> {
    let mut best: Option<Approach> = None;
    for (row, r) in rows.iter().enumerate() {
        for (point, p) in r.danger_m.iter().enumerate() {
            let Some(p) = p else { continue };
            if let Some((c, q)) = geometry::ceiling_nearest(ceiling_x, ceiling_y, *p) {
                if best.is_none_or(|b| c < b.clearance_m) {
                    best = Some(Approach {
                        row,
                        point,
                        clearance_m: c,
                        at_m: *p,
                        ceiling_m: q,
                    });
                }
            }
        }
    }
    best
}

fn finite_range(it: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let v: Vec<f64> = it.collect();
    geometry::min_max(&v)
}

fn pair(p: [f64; 2]) -> (f64, f64) {
    (p[0], p[1])
}

// ---------------------------------------------------------------------------------------------

struct BayChart {
    data: Arc<TraceData>,
    bay: Bay,
    pbox: PayloadBox,
    rows: Vec<usize>,
    title: String,
}

impl BayChart {
    fn file_name(&self) -> String {
        "bay".into()
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), Error> {
        let f = Fonts::of(area);
        let d = &self.data;
        let bay = &self.bay;
        let outlines: Vec<(f64, &str, [[f64; 2]; 5])> = self
            .rows
            .iter()
            .map(|&i| {
                let r = &d.phase1[i];
                (
                    r.t_s,
                    r.status.as_str(),
                    self.pbox.outline([r.x_m, r.y_m], r.theta_deg),
                )
            })
            .collect();
        let red = RGBColor(214, 39, 40);
        let mark = RGBColor(200, 0, 0);
        let grey = RGBColor(120, 120, 120);
        let closest = closest_approach(&d.phase1, &bay.ceiling_x_m, &bay.ceiling_y_m);
        let closest_label = closest.map(|a| {
            let (i, c) = (a.row, a.clearance_m);
            let name = d.danger_names.get(a.point).map_or("?", |s| s.as_str());
            format!(
                "closest approach: {name}, {} m at {} s",
                num(c),
                num(d.phase1[i].t_s)
            )
        });
        let mut entries = vec![
            ("floor and ramp".to_string(), Glyph::Line(BLACK, 3)),
            ("ceiling".to_string(), Glyph::Line(grey, 3)),
        ];
        let colours = style::ordered_colours(outlines.len());
        for ((t, status, _), c) in outlines.iter().zip(&colours) {
            entries.push((
                format!("payload at {} s ({status})", num(*t)),
                Glyph::Line(*c, 2),
            ));
        }
        entries.push(("CG path".to_string(), Glyph::Line(red, 2)));
        for (k, name) in d.danger_names.iter().enumerate() {
            entries.push((
                format!("danger point {name} path"),
                Glyph::Line(style::series_colour(k + 4), 2),
            ));
        }
        if let Some(l) = &closest_label {
            entries.push((l.clone(), Glyph::Cross(mark)));
        }
        let area = &area
            .titled(&self.title, (FAMILY, f.title))
            .map_err(draw_err)?;
        let xs = bay
            .floor_x_m
            .iter()
            .chain(&bay.ceiling_x_m)
            .copied()
            .chain(outlines.iter().flat_map(|o| o.2.iter().map(|p| p[0])))
            .chain(d.phase1.iter().map(|r| r.x_m))
            .chain(
                d.phase1
                    .iter()
                    .flat_map(|r| r.danger_m.iter().flatten().map(|p| p[0])),
            );
        let ys = bay
            .floor_y_m
            .iter()
            .chain(&bay.ceiling_y_m)
            .copied()
            .chain(outlines.iter().flat_map(|o| o.2.iter().map(|p| p[1])))
            .chain(d.phase1.iter().map(|r| r.y_m))
            .chain(
                d.phase1
                    .iter()
                    .flat_map(|r| r.danger_m.iter().flatten().map(|p| p[1])),
            );
        let (Some(xd), Some(yd)) = (finite_range(xs), finite_range(ys)) else {
            return Err(Error::Draw("bay: no finite coordinates".into()));
        };
        // Room above the data for the closest-approach label.
        let xr = geometry::padded(xd.0, xd.1, 0.03);
        let yr = geometry::padded(yd.0, yd.1, 0.06);
        let yr = (yr.0, yr.1 + 0.12 * (yr.1 - yr.0));
        // Equal scale: the chart takes the size the bay's proportions give it, the legend
        // the space left over.
        let (chart, rest, side) = style::equal_scale_split(area, f, xr, yr);
        style::draw_legend(
            &rest,
            f,
            &entries,
            if side == style::Rest::Below { 3 } else { 1 },
        )?;
        let area = &chart;
        let mut ctx = style::panel(
            area,
            f,
            "",
            Axis::new(axis("bay x (aft)", "m"), xr, xd),
            Axis::new(axis("bay y (up)", "m"), yr, yd),
        )?;

        let floor = geometry::points(&bay.floor_x_m, &bay.floor_y_m);
        ctx.draw_series(LineSeries::new(floor, BLACK.stroke_width(3)))
            .map_err(draw_err)?;
        let ceiling = geometry::points(&bay.ceiling_x_m, &bay.ceiling_y_m);
        ctx.draw_series(LineSeries::new(ceiling, grey.stroke_width(3)))
            .map_err(draw_err)?;

        for ((_, _, o), c) in outlines.iter().zip(&colours) {
            ctx.draw_series(LineSeries::new(
                o.iter().map(|p| pair(*p)),
                c.stroke_width(2),
            ))
            .map_err(draw_err)?;
        }

        ctx.draw_series(DashedLineSeries::new(
            d.phase1.iter().map(|r| (r.x_m, r.y_m)),
            8,
            5,
            red.stroke_width(2),
        ))
        .map_err(draw_err)?;

        for (k, _) in d.danger_names.iter().enumerate() {
            let c = style::series_colour(k + 4);
            let path: Vec<(f64, f64)> = d
                .phase1
                .iter()
                .filter_map(|r| r.danger_m.get(k).copied().flatten().map(pair))
                .collect();
            ctx.draw_series(LineSeries::new(path, c.stroke_width(2)))
                .map_err(draw_err)?;
        }

        // The closest approach's figures are in the legend (beside the cross they would hide
        // the paths).
        if let Some(a) = closest {
            let (p, q) = (a.at_m, a.ceiling_m);
            ctx.draw_series(std::iter::once(PathElement::new(
                vec![pair(p), pair(q)],
                mark.stroke_width(2),
            )))
            .map_err(draw_err)?;
            ctx.draw_series(std::iter::once(Cross::new(
                pair(p),
                9,
                mark.stroke_width(3),
            )))
            .map_err(draw_err)?;
        }
        Ok(())
    }
}
impl_chart!(BayChart);

// ---------------------------------------------------------------------------------------------

/// Vertical status-change lines on a panel, with the names written when `names` is set.
fn status_lines<DB: DrawingBackend>(
    ctx: &mut style::Ctx<'_, DB>,
    f: Fonts,
    changes: &[(f64, String)],
    yr: (f64, f64),
    names: bool,
) -> Result<(), Error> {
    let c = RGBColor(90, 90, 90);
    for (k, (t, name)) in changes.iter().enumerate() {
        ctx.draw_series(DashedLineSeries::new(
            [(*t, yr.0), (*t, yr.1)],
            6,
            4,
            c.stroke_width(1),
        ))
        .map_err(draw_err)?;
        if names {
            // Three staggered rows, so names of statuses that last only milliseconds do not
            // print over each other.
            let row = (k % 3) as f64;
            let y = yr.1 - (0.04 + 0.09 * row) * (yr.1 - yr.0);
            ctx.draw_series(std::iter::once(Text::new(
                format!(" {name}"),
                (*t, y),
                style::text_style(f.note, RGBColor(40, 40, 40)),
            )))
            .map_err(draw_err)?;
        }
    }
    Ok(())
}

struct PitchChart {
    data: Arc<TraceData>,
    title: String,
}

impl PitchChart {
    fn file_name(&self) -> String {
        "pitch".into()
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), Error> {
        let f = Fonts::of(area);
        let d = &self.data;
        let area = area
            .titled(&self.title, (FAMILY, f.title))
            .map_err(draw_err)?;
        let panels = area.split_evenly((3, 1));
        let changes = d.status_changes();
        let td = finite_range(d.phase1.iter().map(|r| r.t_s)).unwrap_or((0.0, 1.0));
        let tr = geometry::padded(td.0, td.1, 0.01);
        type Get = fn(&P1Row) -> f64;
        let series: [(&str, &str, &str, Get, RGBColor); 3] = [
            (
                "Pitch angle",
                "pitch angle",
                "deg",
                |r| r.theta_deg,
                style::SERIES[0],
            ),
            (
                "Pitch rate",
                "pitch rate",
                "deg/s",
                |r| r.pitch_rate_dps,
                style::SERIES[1],
            ),
            (
                "Pitch acceleration",
                "pitch acceleration",
                "deg/s^2",
                |r| r.pitch_accel_dps2,
                style::SERIES[2],
            ),
        ];
        for (k, (panel, (caption, desc, unit, get, colour))) in
            panels.iter().zip(series).enumerate()
        {
            let yd = finite_range(d.phase1.iter().map(get)).unwrap_or((-1.0, 1.0));
            let yr = geometry::padded(yd.0, yd.1, 0.08);
            // Room above the data for the status names in the top panel.
            let yr = if k == 0 {
                (yr.0, yr.1 + 0.3 * (yr.1 - yr.0))
            } else {
                yr
            };
            let small = Fonts {
                title: f.label,
                ..f
            };
            // The time axis is shared: described once, under the bottom panel.
            let x_desc = if k == 2 {
                axis("time t", "s")
            } else {
                String::new()
            };
            let mut ctx = style::panel(
                panel,
                small,
                caption,
                Axis::new(x_desc, tr, td),
                Axis::new(axis(desc, unit), yr, yd),
            )?;
            ctx.draw_series(LineSeries::new(
                d.phase1
                    .iter()
                    .map(|r| (r.t_s, get(r)))
                    .filter(|p| p.1.is_finite()),
                colour.stroke_width(2),
            ))
            .map_err(draw_err)?;
            // One series per panel (named by the panel's caption); the status lines are
            // named where they stand, in the top panel.
            status_lines(&mut ctx, f, &changes, yr, k == 0)?;
        }
        Ok(())
    }
}
impl_chart!(PitchChart);

struct PhasePlaneChart {
    data: Arc<TraceData>,
    title: String,
}

impl PhasePlaneChart {
    fn file_name(&self) -> String {
        "phase_plane".into()
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), Error> {
        let f = Fonts::of(area);
        let d = &self.data;
        let pts: Vec<(f64, f64)> = d
            .phase1
            .iter()
            .map(|r| (r.pitch_rate_dps, r.theta_deg))
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        let xd = finite_range(pts.iter().map(|p| p.0)).unwrap_or((-1.0, 1.0));
        let yd = finite_range(pts.iter().map(|p| p.1)).unwrap_or((-1.0, 1.0));
        let xr = geometry::padded(xd.0, xd.1, 0.08);
        let yr = geometry::padded(yd.0, yd.1, 0.08);
        // Headroom for the legend above the trajectory.
        let yr = (yr.0, yr.1 + 0.25 * (yr.1 - yr.0));
        let mut ctx = style::panel(
            area,
            f,
            &self.title,
            Axis::new(axis("pitch rate", "deg/s"), xr, xd),
            Axis::new(axis("pitch angle", "deg"), yr, yd),
        )?;
        let c = style::SERIES[0];
        ctx.draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
            .map_err(draw_err)?
            .label("trajectory")
            .legend(style::line_glyph(c, 2));
        if let Some(&p) = pts.first() {
            let g = style::SERIES[2];
            ctx.draw_series(std::iter::once(Circle::new(p, 7, g.filled())))
                .map_err(draw_err)?
                .label("start")
                .legend(style::dot_glyph(g));
        }
        let m = style::SERIES[3];
        let mut marks = Vec::new();
        for (i, r) in d.phase1.iter().enumerate() {
            if i > 0 && d.phase1[i - 1].status != r.status {
                marks.push((r.pitch_rate_dps, r.theta_deg, r.status.clone()));
            }
        }
        if !marks.is_empty() {
            ctx.draw_series(
                marks
                    .iter()
                    .map(|(x, y, _)| TriangleMarker::new((*x, *y), 8, m.filled())),
            )
            .map_err(draw_err)?
            .label("status change")
            .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 6, m.filled()));
            ctx.draw_series(marks.iter().map(|(x, y, name)| {
                Text::new(
                    format!(" {name}"),
                    (*x, *y),
                    style::text_style(f.note, RGBColor(40, 40, 40)),
                )
            }))
            .map_err(draw_err)?;
        }
        style::legend(&mut ctx, f, SeriesLabelPosition::UpperLeft)
    }
}
impl_chart!(PhasePlaneChart);

// ---------------------------------------------------------------------------------------------

/// The bow of one frame, when its chord is long enough for the line-sail rule (at least 10 % of
/// the full line-plus-canopy length, docs/model.md).
pub fn frame_bow(frame: &P2Frame, full_line_m: Option<f64>) -> Option<Bow> {
    let bag = frame.bag_index()?;
    let pts: Vec<[f64; 2]> = frame.nodes.iter().map(|n| [n.x_m, n.y_m]).collect();
    let chord = ((pts[bag][0] - pts[0][0]).powi(2) + (pts[bag][1] - pts[0][1]).powi(2)).sqrt();
    if let Some(full) = full_line_m {
        if chord < 0.1 * full {
            return None;
        }
    }
    geometry::largest_bow(&pts, bag)
}

struct LineShapesChart {
    data: Arc<TraceData>,
    frames: Vec<usize>,
    frame: LineFrame,
    full_line_m: Option<f64>,
    title: String,
}

impl LineShapesChart {
    fn file_name(&self) -> String {
        "line_shapes".into()
    }

    fn shift(&self, f: &P2Frame) -> [f64; 2] {
        match (self.frame, f.nodes.first()) {
            (LineFrame::Payload, Some(n)) => [n.x_m, n.y_m],
            _ => [0.0, 0.0],
        }
    }

    /// The bow of a frame as the summary's `line_sail_index` counts it: only up to line
    /// stretch (when the trace says when that was), and only with a long enough chord.
    fn counted_bow(&self, fr: &P2Frame) -> Option<Bow> {
        match self.data.summary_f64("line_stretch_time_s") {
            Some(ts) if fr.t_s > ts => None,
            _ => frame_bow(fr, self.full_line_m),
        }
    }

    /// The title's figure: the summary's `line_sail_index` when the trace carries the
    /// summary, else the largest counted bow over every traced frame; with its time.
    pub fn largest_bow(&self) -> Option<(f64, Option<f64>)> {
        let traced = self
            .data
            .phase2
            .iter()
            .filter_map(|fr| self.counted_bow(fr).map(|b| (fr.t_s, b.ratio)))
            .max_by(|a, b| a.1.total_cmp(&b.1));
        match self.data.summary_f64("line_sail_index") {
            Some(index) => Some((index, None)),
            None => traced.map(|(t, r)| (r, Some(t))),
        }
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), Error> {
        let f = Fonts::of(area);
        let d = &self.data;
        let stretch = d.summary_f64("line_stretch_time_s");
        // Payload to bag only: the pilot flies a bridle length ahead and would squash the
        // shape to a few pixels.
        let shapes: Vec<(f64, Vec<[f64; 2]>, Option<Bow>)> = self
            .frames
            .iter()
            .map(|&i| {
                let fr = &d.phase2[i];
                let s = self.shift(fr);
                let end = fr.bag_index().map_or(fr.nodes.len(), |b| b + 1);
                let pts = fr.nodes[..end]
                    .iter()
                    .map(|n| [n.x_m - s[0], n.y_m - s[1]])
                    .collect();
                let bow = self.counted_bow(fr).map(|b| Bow {
                    foot_m: [b.foot_m[0] - s[0], b.foot_m[1] - s[1]],
                    ..b
                });
                (fr.t_s, pts, bow)
            })
            .collect();
        let title = match (self.largest_bow(), stretch) {
            (Some((r, None)), Some(ts)) => format!(
                "{}: line sail index {} to stretch at {} s",
                self.title,
                num(r),
                num(ts)
            ),
            (Some((r, Some(t))), _) => {
                format!("{} - largest bow {} at {} s", self.title, num(r), num(t))
            }
            (Some((r, None)), None) => format!("{} - line sail index {}", self.title, num(r)),
            (None, _) => self.title.clone(),
        };
        let colours = style::ordered_colours(shapes.len());
        let bag_c = RGBColor(60, 60, 60);
        let bow_c = RGBColor(200, 0, 0);
        // The frame nearest line stretch is the one marked.
        let stretch_frame = stretch.and_then(|ts| {
            (0..shapes.len()).min_by(|&a, &b| {
                (shapes[a].0 - ts)
                    .abs()
                    .total_cmp(&(shapes[b].0 - ts).abs())
            })
        });
        let mut entries: Vec<(String, Glyph)> = shapes
            .iter()
            .enumerate()
            .map(|(k, (t, _, bow))| {
                let mut label = match bow {
                    Some(b) => format!("{} s, bow {}", num(*t), num(b.ratio)),
                    None => format!("{} s", num(*t)),
                };
                if stretch_frame == Some(k) {
                    label.push_str(" (line stretch)");
                } else if stretch.is_some_and(|ts| *t > ts) {
                    label.push_str(" (after stretch)");
                }
                let w = if stretch_frame == Some(k) { 4 } else { 2 };
                (label, Glyph::Line(colours[k], w))
            })
            .collect();
        entries.push(("bag".into(), Glyph::Dot(bag_c)));
        if shapes.iter().any(|s| s.2.is_some()) {
            entries.push((
                "payload-bag chord, largest bow".into(),
                Glyph::Line(bow_c, 2),
            ));
        }
        let area = &area.titled(&title, (FAMILY, f.title)).map_err(draw_err)?;
        let area = &style::with_side_legend(area, f, &entries)?;
        let xd = finite_range(shapes.iter().flat_map(|s| s.1.iter().map(|p| p[0])))
            .unwrap_or((-1.0, 1.0));
        let yd = finite_range(shapes.iter().flat_map(|s| s.1.iter().map(|p| p[1])))
            .unwrap_or((-1.0, 1.0));
        // Scaled to the line on both axes (not to equal scale: a bow of 1 % of a 30 m line
        // would be a few pixels); the exaggeration is given on the y axis.
        let xr = geometry::padded(xd.0, xd.1, 0.05);
        let yr = geometry::padded(yd.0, yd.1, 0.1);
        let ((pw, ph), _) = style::plot_box(area.dim_in_pixel(), f);
        let exaggeration = ((xr.1 - xr.0) / pw) / ((yr.1 - yr.0) / ph);
        let (xl, yl) = match self.frame {
            LineFrame::Payload => ("x from the payload (forward)", "y from the payload (up)"),
            LineFrame::Ground => ("ground x (forward)", "height y (up)"),
        };
        let yl = if exaggeration > 1.5 {
            format!("{}, scale x{:.0}", axis(yl, "m"), exaggeration)
        } else {
            axis(yl, "m")
        };
        let mut ctx = style::panel(
            area,
            f,
            "",
            Axis::new(axis(xl, "m"), xr, xd),
            Axis::new(yl, yr, yd),
        )?;
        for (k, (_, pts, _)) in shapes.iter().enumerate() {
            let w = if stretch_frame == Some(k) { 4 } else { 2 };
            ctx.draw_series(LineSeries::new(
                pts.iter().map(|p| pair(*p)),
                colours[k].stroke_width(w),
            ))
            .map_err(draw_err)?;
        }
        ctx.draw_series(
            shapes
                .iter()
                .filter(|s| s.1.len() >= 2)
                .map(|s| Circle::new(pair(*s.1.last().expect("non-empty")), 5, bag_c.filled())),
        )
        .map_err(draw_err)?;

        for (_, pts, bow) in &shapes {
            let Some(b) = bow else { continue };
            let chord = [pair(pts[0]), pair(*pts.last().expect("non-empty"))];
            ctx.draw_series(DashedLineSeries::new(
                chord,
                5,
                4,
                bow_c.mix(0.6).stroke_width(1),
            ))
            .map_err(draw_err)?;
            ctx.draw_series(std::iter::once(PathElement::new(
                vec![pair(pts[b.node]), pair(b.foot_m)],
                bow_c.stroke_width(2),
            )))
            .map_err(draw_err)?;
        }
        Ok(())
    }
}
impl_chart!(LineShapesChart);

struct TensionChart {
    data: Arc<TraceData>,
    title: String,
}

impl TensionChart {
    fn file_name(&self) -> String {
        "line_tension".into()
    }

    /// The bundle's breaking force (line count times one line's), from the trace's scenario.
    pub fn breaking_force_n(&self) -> Option<f64> {
        let s = self.data.scenario.as_ref()?;
        Some(f64::from(s.line.count) * s.line.breaking_force_n)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), Error> {
        let f = Fonts::of(area);
        // In kN: line tensions are tens to hundreds of kN.
        let s: Vec<(f64, f64)> = self
            .data
            .node_series(0)
            .into_iter()
            .map(|(t, n)| (t, n.tension_n / 1e3))
            .filter(|p| p.1.is_finite())
            .collect();
        let breaking = self.breaking_force_n().map(|b| b / 1e3);
        let xd = finite_range(s.iter().map(|p| p.0)).unwrap_or((0.0, 1.0));
        let yd =
            finite_range(s.iter().map(|p| p.1).chain([0.0]).chain(breaking)).unwrap_or((0.0, 1.0));
        let xr = geometry::padded(xd.0, xd.1, 0.01);
        // Headroom above the curve for the legend.
        let yr = (yd.0, yd.1 + 0.2 * (yd.1 - yd.0).max(1.0));
        let mut ctx = style::panel(
            area,
            f,
            &self.title,
            Axis::new(axis("phase-2 time t", "s"), xr, xd),
            Axis::new(axis("tension", "kN"), yr, yd),
        )?;
        let c = style::SERIES[0];
        ctx.draw_series(LineSeries::new(s.iter().copied(), c.stroke_width(2)))
            .map_err(draw_err)?
            .label("attachment tension")
            .legend(style::line_glyph(c, 2));
        if let Some(b) = breaking {
            let r = RGBColor(200, 0, 0);
            ctx.draw_series(DashedLineSeries::new(
                [(xr.0, b), (xr.1, b)],
                10,
                6,
                r.stroke_width(2),
            ))
            .map_err(draw_err)?
            .label(format!("bundle breaking strength {} kN", num(b)))
            .legend(style::line_glyph(r, 2));
        }
        if let Some(&peak) = s.iter().max_by(|a, b| a.1.total_cmp(&b.1)) {
            // The peak's figures go in the legend, not beside the curve they would cover.
            let m = style::SERIES[3];
            let label = format!("peak {} kN at {} s", num(peak.1), num(peak.0));
            ctx.draw_series(std::iter::once(Circle::new(peak, 7, m.filled())))
                .map_err(draw_err)?
                .label(label)
                .legend(style::dot_glyph(m));
        }
        style::legend(&mut ctx, f, SeriesLabelPosition::UpperRight)
    }
}
impl_chart!(TensionChart);

struct OverloadChart {
    data: Arc<TraceData>,
    title: String,
}

impl OverloadChart {
    fn file_name(&self) -> String {
        "overload".into()
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), Error> {
        let f = Fonts::of(area);
        let area = area
            .titled(&self.title, (FAMILY, f.title))
            .map_err(draw_err)?;
        // The payload's overload is what the cargo feels: the larger panel. The first line
        // node rings at thousands of g on a much finer time scale; its axis covers the middle
        // 98 % of its samples (the peaks beyond are given in its caption).
        let (_, h) = area.dim_in_pixel();
        let (top, bottom) = area.split_vertically(h * 3 / 5);
        let series = |node: i64| {
            let s = self.data.node_series(node);
            let xs: Vec<(f64, f64)> = s
                .iter()
                .map(|(t, n)| (*t, n.overload_x_g))
                .filter(|p| p.1.is_finite())
                .collect();
            let ys: Vec<(f64, f64)> = s
                .iter()
                .map(|(t, n)| (*t, n.overload_y_g))
                .filter(|p| p.1.is_finite())
                .collect();
            (xs, ys)
        };
        let nodes = [series(0), series(1)];
        // One time axis for both panels.
        let td = finite_range(
            nodes
                .iter()
                .flat_map(|(a, b)| a.iter().chain(b).map(|p| p.0)),
        )
        .unwrap_or((0.0, 1.0));
        let tr = geometry::padded(td.0, td.1, 0.01);
        let small = Fonts {
            title: f.label,
            ..f
        };
        for (k, (panel, (xs, ys))) in [&top, &bottom].into_iter().zip(nodes).enumerate() {
            let values: Vec<f64> = xs.iter().chain(&ys).map(|p| p.1).collect();
            let (lo, hi) = if k == 0 {
                geometry::min_max(&values).unwrap_or((-1.0, 1.0))
            } else {
                geometry::central_range(&values, 0.98).unwrap_or((-1.0, 1.0))
            };
            let (lo, hi) = (lo.min(0.0), hi.max(0.0));
            let caption = if k == 0 {
                "Payload".to_string()
            } else {
                let (a, b) = geometry::min_max(&values).unwrap_or((lo, hi));
                if a < lo || b > hi {
                    format!(
                        "First line node (extremes {} g and {} g beyond the axis)",
                        num(a),
                        num(b)
                    )
                } else {
                    "First line node".to_string()
                }
            };
            let yd = (lo, hi);
            let yr = geometry::padded(lo, hi, 0.06);
            // Headroom for the legend above the curves.
            let yr = (yr.0, yr.1 + 0.3 * (yr.1 - yr.0));
            let mut ctx = style::panel(
                panel,
                small,
                &caption,
                Axis::new(axis("phase-2 time t", "s"), tr, td),
                Axis::new(axis("overload", "g"), yr, yd),
            )?;
            for (c_k, (pts, lab)) in [(xs, "x (forward)"), (ys, "y (up)")]
                .into_iter()
                .enumerate()
            {
                let c = style::series_colour(c_k);
                let pts: Vec<(f64, f64)> = pts
                    .into_iter()
                    .map(|(t, v)| (t, v.clamp(yr.0, yr.1)))
                    .collect();
                ctx.draw_series(LineSeries::new(pts, c.stroke_width(2)))
                    .map_err(draw_err)?
                    .label(format!("overload {lab}"))
                    .legend(style::line_glyph(c, 2));
            }
            style::legend(&mut ctx, f, SeriesLabelPosition::UpperRight)?;
        }
        Ok(())
    }
}
impl_chart!(OverloadChart);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evenly_spreads_and_keeps_ends() {
        assert_eq!(evenly(3, 8), vec![0, 1, 2]);
        assert_eq!(evenly(11, 3), vec![0, 5, 10]);
        assert!(evenly(0, 3).is_empty());
    }

    fn row(t: f64, danger: Vec<Option<[f64; 2]>>) -> P1Row {
        P1Row {
            t_s: t,
            x_m: 0.0,
            y_m: 0.0,
            theta_deg: 0.0,
            pitch_rate_dps: 0.0,
            pitch_accel_dps2: 0.0,
            status: "FLAT_FLOOR".into(),
            danger_m: danger,
        }
    }

    #[test]
    fn closest_approach_is_the_smallest_clearance_over_rows_and_points() {
        // Ceiling at 3.4 m: point 1 reaches 3.3 m at row 1 (clearance 0.1), point 0 never
        // above 3.0 m; a null point is ignored.
        let rows = vec![
            row(0.0, vec![Some([5.0, 3.0]), Some([6.0, 2.0])]),
            row(0.1, vec![Some([5.0, 2.9]), Some([6.0, 3.3])]),
            row(0.2, vec![None, Some([6.0, 3.2])]),
        ];
        let a = closest_approach(&rows, &[0.0, 17.0], &[3.4, 3.4]).unwrap();
        assert_eq!((a.row, a.point), (1, 1));
        assert!((a.clearance_m - 0.1).abs() < 1e-12);
        assert_eq!(a.ceiling_m, [6.0, 3.4]);
        assert!(closest_approach(&rows, &[], &[]).is_none());
    }

    fn frame(points: &[[f64; 2]]) -> P2Frame {
        P2Frame {
            t_s: 0.0,
            nodes: points
                .iter()
                .enumerate()
                .map(|(i, p)| super::super::trace_data::P2Node {
                    node: i as i64,
                    x_m: p[0],
                    y_m: p[1],
                    tension_n: 0.0,
                    overload_x_g: 0.0,
                    overload_y_g: 0.0,
                })
                .collect(),
        }
    }

    #[test]
    fn frame_bow_skips_the_pilot_and_short_chords() {
        // payload, two line nodes, bag at 2 m, pilot far off the chord (must not count).
        let f = frame(&[
            [0.0, 0.0],
            [-0.5, 0.1],
            [-1.0, 0.3],
            [-2.0, 0.0],
            [-9.0, 5.0],
        ]);
        let b = frame_bow(&f, None).unwrap();
        assert_eq!(b.node, 2);
        assert!((b.ratio - 0.15).abs() < 1e-12);
        // Full line 25 m: the 2 m chord is under 10 % of it, so no bow is counted yet.
        assert!(frame_bow(&f, Some(25.0)).is_none());
        assert!(frame_bow(&f, Some(20.0)).is_some());
    }

    #[test]
    fn instants_pick_nearest_and_refuse_outside() {
        let t = [0.0, 0.1, 0.2, 0.3];
        assert_eq!(
            pick_instants("--at", &t, &[0.12, 0.29], vec![]).unwrap(),
            vec![1, 3]
        );
        assert_eq!(pick_instants("--at", &t, &[], vec![2]).unwrap(), vec![2]);
        let e = pick_instants("--at", &t, &[0.5], vec![]).unwrap_err();
        assert!(e.to_string().contains("--at"), "{e}");
        assert!(pick_instants("--line-at", &[], &[0.1], vec![]).is_err());
    }
}
