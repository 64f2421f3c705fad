//! Fonts, colours, axis labels and the chart scaffolding shared by every chart.

use std::sync::Once;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::frame::{self, Axis, Panel};
use super::labels::num;
use crate::error::Error;

/// DejaVu Sans (Bitstream Vera licence, see assets/fonts/LICENSE-DejaVu.txt), bundled so text
/// renders the same on a headless machine with no system fonts.
static DEJAVU_SANS: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// The font family every chart uses (registered under plotters' default family name).
pub const FAMILY: &str = "sans-serif";

/// Register the bundled font once per process.
pub fn ensure_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        for style in [FontStyle::Normal, FontStyle::Bold] {
            if plotters::style::register_font(FAMILY, style, DEJAVU_SANS).is_err() {
                panic!("the bundled DejaVu Sans font does not parse");
            }
        }
    });
}

/// Font sizes in pixels, scaled with the image so text stays readable at any size. At the
/// default 1200 x 800 the tick labels are 18 px, about 1.5 % of the width (a 10 pt font on an
/// A4-wide figure).
#[derive(Clone, Copy, Debug)]
pub struct Fonts {
    pub title: u32,
    pub label: u32,
    pub tick: u32,
    pub legend: u32,
    pub note: u32,
}

impl Fonts {
    pub fn for_size(w: u32, h: u32) -> Fonts {
        let s = (f64::from(w.min(h * 3 / 2)) / 1200.0).clamp(0.5, 4.0);
        // Never below 12 px: smaller text is hard to read on screen at any image size.
        let px = |v: f64| (v * s).round().max(12.0) as u32;
        Fonts {
            title: px(30.0),
            label: px(22.0),
            tick: px(18.0),
            legend: px(18.0),
            note: px(16.0),
        }
    }

    pub fn of<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>) -> Fonts {
        let (w, h) = area.dim_in_pixel();
        Fonts::for_size(w, h)
    }
}

/// Ten distinguishable series colours (the Tableau 10 palette).
pub const SERIES: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

pub fn series_colour(i: usize) -> RGBColor {
    SERIES[i % SERIES.len()]
}

/// A colour on the viridis scale for `v` in [lo, hi] (perceptually uniform, readable in grey).
pub fn scale_colour(v: f64, lo: f64, hi: f64) -> RGBColor {
    let h = if hi > lo {
        ((v - lo) / (hi - lo)).clamp(0.0, 1.0)
    } else {
        0.5
    };
    // The top of viridis is a pale yellow that vanishes on white: stop at 90 %.
    ViridisRGB::get_color(0.9 * h)
}

/// `n` colours in order along the viridis scale, evenly spaced whatever the instants they stand
/// for (colouring by time gives nearly equal colours to instants close in time).
pub fn ordered_colours(n: usize) -> Vec<RGBColor> {
    (0..n)
        .map(|k| scale_colour(k as f64, 0.0, n.saturating_sub(1).max(1) as f64))
        .collect()
}

pub type Ctx<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A plotters failure as [`Error::Draw`]. The drawing code is generic over the backend, whose
/// error type is not known to be `'static`, so the cause is kept as its message chain.
pub fn draw_err<E: std::error::Error>(e: E) -> Error {
    Error::Draw(crate::error::report(&e).into())
}

/// A chart on `area` with a title and f64 axes over the given ranges.
pub fn build<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    f: Fonts,
    title: &str,
    x: (f64, f64),
    y: (f64, f64),
) -> Result<Ctx<'a, DB>, Error> {
    let (w, h) = area.dim_in_pixel();
    let mut b = ChartBuilder::on(area);
    if !title.is_empty() {
        b.caption(title, (FAMILY, f.title));
    }
    b.margin(f.tick)
        .x_label_area_size((f.label * 3).min(h / 4))
        .y_label_area_size((f.tick * 5).min(w / 4));
    b.build_cartesian_2d(x.0..x.1, y.0..y.1).map_err(draw_err)
}

/// Text in chart coordinates.
pub fn text_style(size: u32, c: RGBColor) -> TextStyle<'static> {
    let mut t = TextStyle::from((FAMILY, size).into_font());
    t.color = c.to_backend_color();
    t
}

/// How many tick labels each axis of a plotting area of `dim` pixels gets: about one per
/// two label heights on y, one per six label heights on x, so short panels are not crowded.
pub fn label_counts(dim: (u32, u32), f: Fonts) -> (usize, usize) {
    let x = (dim.0 / (f.tick * 6)).clamp(3, 11) as usize;
    let y = (dim.1 / (f.tick * 2)).clamp(3, 10) as usize;
    (x, y)
}

/// The smallest label count from `n` up that gives `range` at least three distinct tick
/// labels (plotters picks the roundest step within the count, which can leave two).
pub fn enough_labels(range: (f64, f64), n: usize) -> usize {
    let distinct = |k: usize| {
        let mut t = frame::tick_labels(range, k);
        t.sort();
        t.dedup();
        t.len()
    };
    (n..=n.max(12)).find(|&k| distinct(k) >= 3).unwrap_or(n)
}

/// Grid, ticks and axis descriptions.
pub fn mesh<DB: DrawingBackend>(
    ctx: &mut Ctx<'_, DB>,
    f: Fonts,
    x_desc: &str,
    y_desc: &str,
) -> Result<(usize, usize), Error> {
    let (nx, ny) = label_counts(ctx.plotting_area().dim_in_pixel(), f);
    let (xr, yr) = (ctx.x_range(), ctx.y_range());
    let nx = enough_labels((xr.start, xr.end), nx);
    let ny = enough_labels((yr.start, yr.end), ny);
    ctx.configure_mesh()
        .x_labels(nx)
        .y_labels(ny)
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FAMILY, f.tick))
        .axis_desc_style((FAMILY, f.label))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(200, 200, 200))
        .x_label_formatter(&|v| num(*v))
        .y_label_formatter(&|v| num(*v))
        .draw()
        .map_err(draw_err)?;
    Ok((nx, ny))
}

/// A panel with a title (empty: none), the axes `x` and `y` and its grid, recorded for the
/// axis checks (`frame`).
pub fn panel<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    f: Fonts,
    title: &str,
    mut x: Axis,
    mut y: Axis,
) -> Result<Ctx<'a, DB>, Error> {
    let mut ctx = build(area, f, title, x.range, y.range)?;
    let (nx, ny) = mesh(&mut ctx, f, &x.label, &y.label)?;
    let pixels = ctx.plotting_area().dim_in_pixel();
    x.ticks = frame::tick_labels(x.range, nx);
    y.ticks = frame::tick_labels(y.range, ny);
    frame::record(&Panel {
        caption: title.to_string(),
        pixels,
        origin: ctx.plotting_area().get_base_pixel(),
        x,
        y,
    });
    Ok(ctx)
}

/// A panel of `k` category rows (no y ticks, drawn by the caller) over the numeric axis `x`,
/// recorded for the axis checks.
pub fn category_panel<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    f: Fonts,
    title: &str,
    mut x: Axis,
    k: usize,
) -> Result<Ctx<'a, DB>, Error> {
    let y = Axis::categories("", k);
    let mut ctx = build(area, f, title, x.range, y.range)?;
    let (nx, _) = label_counts(ctx.plotting_area().dim_in_pixel(), f);
    let nx = enough_labels(x.range, nx);
    let span = x.range.1 - x.range.0;
    ctx.configure_mesh()
        .x_labels(nx)
        .y_labels(0)
        .disable_y_mesh()
        .x_desc(x.label.as_str())
        .label_style((FAMILY, f.tick))
        .axis_desc_style((FAMILY, f.label))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(200, 200, 200))
        // A tick at zero computed as -5.6e-17 reads 0.
        .x_label_formatter(&|v| num(if v.abs() < 1e-9 * span { 0.0 } else { *v }))
        .draw()
        .map_err(draw_err)?;
    x.ticks = frame::tick_labels(x.range, nx);
    frame::record(&Panel {
        caption: title.to_string(),
        pixels: ctx.plotting_area().dim_in_pixel(),
        origin: ctx.plotting_area().get_base_pixel(),
        x,
        y,
    });
    Ok(ctx)
}

/// The legend box.
pub fn legend<'a, DB: DrawingBackend + 'a>(
    ctx: &mut Ctx<'a, DB>,
    fonts: Fonts,
    pos: SeriesLabelPosition,
) -> Result<(), Error> {
    ctx.configure_series_labels()
        .position(pos)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FAMILY, fonts.legend))
        .draw()
        .map_err(draw_err)
}

/// Legend glyph for a line series.
pub fn line_glyph(c: RGBColor, width: u32) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(width))
}

/// Legend glyph for a marker series.
pub fn dot_glyph(c: RGBColor) -> impl Fn((i32, i32)) -> Circle<(i32, i32), i32> {
    move |(x, y)| Circle::new((x + 10, y), 5, c.filled())
}

/// A legend entry's glyph.
#[derive(Clone, Copy, Debug)]
pub enum Glyph {
    Line(RGBColor, u32),
    Dot(RGBColor),
    Cross(RGBColor),
}

/// Split `area` into the chart (left) and a legend panel (right) wide enough for `entries`
/// (at most 40 % of the width), and draw the legend there. For charts with many series, where
/// a legend inside the plot would hide data.
pub fn with_side_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    f: Fonts,
    entries: &[(String, Glyph)],
) -> Result<DrawingArea<DB, Shift>, Error> {
    let (w, _) = area.dim_in_pixel();
    let legend_w = (legend_column_width(area, f, entries)? + f.tick).min(w * 2 / 5);
    let (chart, side) = area.split_horizontally(w - legend_w);
    draw_legend(&side, f, entries, 1)?;
    Ok(chart)
}

/// The width in pixels of one legend column holding `entries`.
fn legend_column_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    f: Fonts,
    entries: &[(String, Glyph)],
) -> Result<u32, Error> {
    let font = text_style(f.legend, BLACK);
    let mut text_w = 0u32;
    for (label, _) in entries {
        let (tw, _) = area.estimate_text_size(label, &font).map_err(draw_err)?;
        text_w = text_w.max(tw);
    }
    Ok(text_w + 30 + 2 * f.tick)
}

/// Draw `entries` in a framed legend on `area`, in as many columns as fit (at most
/// `max_columns`, filled top to bottom).
pub fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    f: Fonts,
    entries: &[(String, Glyph)],
    max_columns: usize,
) -> Result<(), Error> {
    if entries.is_empty() {
        return Ok(());
    }
    let (w, _) = area.dim_in_pixel();
    let col_w = legend_column_width(area, f, entries)?;
    let columns = ((w / col_w.max(1)) as usize).clamp(1, max_columns.max(1));
    let per_col = entries.len().div_ceil(columns);
    let font = text_style(f.legend, BLACK);
    let glyph_w = 30;
    let pad = f.tick;
    let row = (f64::from(f.legend) * 1.45).round() as i32;
    let top = if max_columns == 1 {
        (f.title * 2) as i32
    } else {
        pad as i32
    };
    let x0 = 0i32;
    let x1 = ((col_w * columns as u32).min(w) - pad) as i32;
    let y1 = top + row * per_col as i32 + pad as i32;
    area.draw(&Rectangle::new(
        [(x0, top - pad as i32 / 2), (x1, y1)],
        BLACK.stroke_width(1),
    ))
    .map_err(draw_err)?;
    for (i, (label, g)) in entries.iter().enumerate() {
        let y = top + row * (i % per_col) as i32 + row / 2;
        let gx = x0 + pad as i32 / 2 + col_w as i32 * (i / per_col) as i32;
        match *g {
            Glyph::Line(c, width) => area
                .draw(&PathElement::new(
                    vec![(gx, y), (gx + 22, y)],
                    c.stroke_width(width),
                ))
                .map_err(draw_err)?,
            Glyph::Dot(c) => area
                .draw(&Circle::new((gx + 11, y), 5, c.filled()))
                .map_err(draw_err)?,
            Glyph::Cross(c) => area
                .draw(&Cross::new((gx + 11, y), 6, c.stroke_width(3)))
                .map_err(draw_err)?,
        }
        let mut t = font.clone();
        t.pos = plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Left,
            plotters::style::text_anchor::VPos::Center,
        );
        area.draw(&Text::new(label.clone(), (gx + glyph_w, y), t))
            .map_err(draw_err)?;
    }
    Ok(())
}

/// Where the space an equal-scale chart leaves over lies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rest {
    Below,
    Right,
}

/// The plotting area's size in pixels of a chart that [`build`] makes, without a title, on
/// an area of `dim` pixels, and the pixels its label areas and margins take on each axis.
pub fn plot_box(dim: (u32, u32), f: Fonts) -> ((f64, f64), (f64, f64)) {
    let frame_w = f64::from((f.tick * 5).min(dim.0 / 4)) + 2.0 * f64::from(f.tick);
    let frame_h = f64::from((f.label * 3).min(dim.1 / 4)) + 2.0 * f64::from(f.tick);
    (
        (
            (f64::from(dim.0) - frame_w).max(1.0),
            (f64::from(dim.1) - frame_h).max(1.0),
        ),
        (frame_w, frame_h),
    )
}

/// The size in pixels (width, height) of a chart without a title whose plotting area shows
/// `x` by `y` at equal scale, as large as fits in `dim`, and on which side room is left.
pub fn equal_scale_size(
    dim: (u32, u32),
    f: Fonts,
    x: (f64, f64),
    y: (f64, f64),
) -> ((u32, u32), Rest) {
    let ((pw, ph), (fw, fh)) = plot_box(dim, f);
    let (xs, ys) = (
        (x.1 - x.0).max(f64::MIN_POSITIVE),
        (y.1 - y.0).max(f64::MIN_POSITIVE),
    );
    let px_per_m = (pw / xs).min(ph / ys);
    let (w, h) = (xs * px_per_m + fw, ys * px_per_m + fh);
    let rest = if pw / xs <= ph / ys {
        Rest::Below
    } else {
        Rest::Right
    };
    (
        (
            (w.ceil() as u32).clamp(1, dim.0),
            (h.ceil() as u32).clamp(1, dim.1),
        ),
        rest,
    )
}

/// Split `area` into an area for an equal-scale chart of `x` by `y` (see
/// [`equal_scale_size`]) and the space left over (below or to the right).
pub fn equal_scale_split<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    f: Fonts,
    x: (f64, f64),
    y: (f64, f64),
) -> (DrawingArea<DB, Shift>, DrawingArea<DB, Shift>, Rest) {
    let ((w, h), rest) = equal_scale_size(area.dim_in_pixel(), f, x, y);
    let (a, b) = match rest {
        Rest::Below => area.split_vertically(h),
        Rest::Right => area.split_horizontally(w),
    };
    (a, b, rest)
}

/// A vertical colour bar for `lo..hi` on `area`, labelled `desc`.
pub fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    fonts: Fonts,
    desc: &str,
    lo: f64,
    hi: f64,
) -> Result<(), Error> {
    let (lo_r, hi_r) = if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, lo + 0.5)
    };
    let mut b = ChartBuilder::on(area);
    b.margin_top(fonts.title * 2)
        .margin_bottom(fonts.label * 3 + fonts.tick)
        .margin_right(fonts.tick)
        .y_label_area_size(0)
        .right_y_label_area_size(fonts.tick * 5);
    let mut ctx = b
        .build_cartesian_2d(0.0..1.0, lo_r..hi_r)
        .map_err(draw_err)?;
    ctx.configure_mesh()
        .disable_x_mesh()
        .disable_y_mesh()
        .disable_x_axis()
        .y_desc(desc)
        .label_style((FAMILY, fonts.tick))
        .axis_desc_style((FAMILY, fonts.label))
        .y_label_formatter(&|v| num(*v))
        .draw()
        .map_err(draw_err)?;
    let steps = 100;
    ctx.draw_series((0..steps).map(|k| {
        let a = lo_r + (hi_r - lo_r) * k as f64 / steps as f64;
        let b = lo_r + (hi_r - lo_r) * (k + 1) as f64 / steps as f64;
        let c = scale_colour(0.5 * (a + b), lo, hi);
        Rectangle::new([(0.0, a), (1.0, b)], c.filled())
    }))
    .map_err(draw_err)?;
    Ok(())
}
