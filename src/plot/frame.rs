//! What each panel of a chart shows on its axes, described as data before anything is drawn.
//!
//! A chart builds every panel through [`super::style::panel`] from two [`Axis`] values: the
//! range the axis spans, the range its data occupy, whether it is a probability and which
//! campaign column it shows. The tick labels are computed from the range the same way plotters
//! places them. While a [`Recorder`] is active on the thread, every panel drawn is recorded, so
//! tests read the axes a chart really drew and check them with [`problems`] (at least three
//! distinct tick labels, probability axes within [0, 1], no fixed input as an axis, the data
//! filling most of each axis) without parsing pixels.

use std::cell::RefCell;

use plotters::coord::ranged1d::{BoldPoints, Ranged};
use plotters::coord::types::RangedCoordf64;

use super::labels::num;

/// One axis of a panel.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The axis description, "name [unit]".
    pub label: String,
    /// The range the axis spans.
    pub range: (f64, f64),
    /// The range of what is drawn on it (`None`: not checked, e.g. a category axis).
    pub data: Option<(f64, f64)>,
    /// A probability or a fraction of runs: must lie within [0, 1].
    pub probability: bool,
    /// The campaign column the axis shows, if it is one.
    pub column: Option<String>,
    /// Tick labels as drawn (filled in when the panel is built).
    pub ticks: Vec<String>,
    /// A category axis (one row per category, no numeric ticks): not checked.
    pub categorical: bool,
}

impl Axis {
    /// An axis spanning `range` for data over `data`.
    pub fn new(label: impl Into<String>, range: (f64, f64), data: (f64, f64)) -> Axis {
        Axis {
            label: label.into(),
            range,
            data: Some(data),
            probability: false,
            column: None,
            ticks: Vec::new(),
            categorical: false,
        }
    }

    /// A probability axis over [0, 1] (or a sub-range of it) for data over `data`.
    pub fn probability(label: impl Into<String>, range: (f64, f64), data: (f64, f64)) -> Axis {
        Axis {
            probability: true,
            ..Axis::new(label, range, data)
        }
    }

    /// The axis shows the campaign column `name`.
    pub fn column(mut self, name: &str) -> Axis {
        self.column = Some(name.to_string());
        self
    }

    /// A category axis with `n` rows (0..n): neither ticks nor fill are checked.
    pub fn categories(label: impl Into<String>, n: usize) -> Axis {
        Axis {
            data: None,
            categorical: true,
            ..Axis::new(label, (0.0, n as f64), (0.0, n as f64))
        }
    }
}

/// The tick labels plotters draws for `range` with at most `n` labels.
pub fn tick_labels(range: (f64, f64), n: usize) -> Vec<String> {
    let r: RangedCoordf64 = (range.0..range.1).into();
    r.key_points(BoldPoints(n)).into_iter().map(num).collect()
}

/// One panel (a plotting area with two axes) of a chart.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    pub caption: String,
    /// The plotting area's size in pixels (for equal-scale checks).
    pub pixels: (u32, u32),
    /// The plotting area's top-left corner in the image, in pixels.
    pub origin: (i32, i32),
    pub x: Axis,
    pub y: Axis,
}

thread_local! {
    static RECORDED: RefCell<Option<Vec<Panel>>> = const { RefCell::new(None) };
}

/// Records the panels drawn on this thread while it lives.
pub struct Recorder(());

impl Recorder {
    pub fn start() -> Recorder {
        RECORDED.with(|r| *r.borrow_mut() = Some(Vec::new()));
        Recorder(())
    }

    /// The panels drawn since the start (or the last take).
    pub fn take(&self) -> Vec<Panel> {
        RECORDED.with(|r| {
            r.borrow_mut()
                .as_mut()
                .map(std::mem::take)
                .unwrap_or_default()
        })
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        RECORDED.with(|r| *r.borrow_mut() = None);
    }
}

pub(crate) fn record(p: &Panel) {
    RECORDED.with(|r| {
        if let Some(v) = r.borrow_mut().as_mut() {
            v.push(p.clone());
        }
    });
}

/// The smallest share of an axis its data must fill. The charts pad their data by at most
/// 10 % of the span on each side and add at most 35 % headroom for a legend, which keeps the
/// data above 60 %; a stray run that stretches an axis, or an equal-scale chart whose other
/// axis was widened, falls below it.
pub const MIN_FILL: f64 = 0.6;

/// What is wrong with a panel's axes (empty: nothing). `fixed` are the campaign's inputs that
/// do not vary (no axis may show one).
pub fn problems(p: &Panel, fixed: &[String]) -> Vec<String> {
    let mut out = Vec::new();
    for (name, a) in [("x", &p.x), ("y", &p.y)] {
        let at = format!("{} axis '{}' of '{}'", name, a.label, p.caption);
        if a.categorical {
            continue;
        }
        let mut distinct = a.ticks.clone();
        distinct.sort();
        distinct.dedup();
        if distinct.len() < 3 {
            out.push(format!(
                "{at}: {} distinct tick labels {:?}",
                distinct.len(),
                a.ticks
            ));
        }
        if a.probability && (a.range.0 < 0.0 || a.range.1 > 1.0) {
            out.push(format!("{at}: probability axis spans {:?}", a.range));
        }
        if let Some(c) = &a.column {
            if fixed.contains(c) {
                out.push(format!("{at}: shows the fixed input {c}"));
            }
        }
        if let Some((lo, hi)) = a.data {
            let span = a.range.1 - a.range.0;
            let fill = (hi.min(a.range.1) - lo.max(a.range.0)) / span;
            // A NaN fill (an empty axis) fails too.
            if fill.is_nan() || fill < MIN_FILL {
                out.push(format!(
                    "{at}: data {:?} fill {:.0} % of the axis {:?}",
                    (lo, hi),
                    100.0 * fill,
                    a.range
                ));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn panel(x: Axis, y: Axis) -> Panel {
        let mut p = Panel {
            caption: "t".into(),
            pixels: (100, 100),
            origin: (0, 0),
            x,
            y,
        };
        p.x.ticks = tick_labels(p.x.range, 10);
        p.y.ticks = tick_labels(p.y.range, 10);
        p
    }

    #[test]
    fn a_good_panel_has_no_problem() {
        let p = panel(
            Axis::new("a", (0.0, 10.0), (0.5, 9.5)),
            Axis::probability("p", (0.0, 1.0), (0.0, 0.9)),
        );
        assert!(problems(&p, &[]).is_empty(), "{:?}", problems(&p, &[]));
    }

    #[test]
    fn each_rule_is_caught() {
        // A constant output: every tick label reads the same.
        let p = panel(
            Axis::new("a", (1.3229999, 1.3230001), (1.323, 1.323)),
            Axis::new("b", (0.0, 1.0), (0.0, 1.0)),
        );
        assert!(problems(&p, &[]).iter().any(|e| e.contains("distinct")));
        // A probability axis above 1.
        let p = panel(
            Axis::new("a", (0.0, 1.0), (0.0, 1.0)),
            Axis::probability("p", (-0.02, 1.32), (0.0, 1.0)),
        );
        assert!(problems(&p, &[]).iter().any(|e| e.contains("probability")));
        // A fixed input.
        let p = panel(
            Axis::new("a", (0.0, 1.0), (0.0, 1.0)).column("wind_gust_band_top_m"),
            Axis::new("b", (0.0, 1.0), (0.0, 1.0)),
        );
        let e = problems(&p, &["wind_gust_band_top_m".to_string()]);
        assert!(e.iter().any(|e| e.contains("fixed")));
        // One run stretching the axis to 30 s while the others end before 3 s.
        let p = panel(
            Axis::new("t", (0.0, 30.0), (0.0, 2.9)),
            Axis::new("b", (0.0, 1.0), (0.0, 1.0)),
        );
        assert!(problems(&p, &[]).iter().any(|e| e.contains("fill")));
    }

    #[test]
    fn tick_labels_follow_plotters() {
        assert_eq!(
            tick_labels((0.0, 1.0), 6),
            ["0", "0.2", "0.4", "0.6", "0.8", "1"]
        );
    }
}
