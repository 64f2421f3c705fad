//! The outcome that colours a campaign's points: a run's status, and for `ok` runs whether the
//! line sailed. One colour and one order for every chart that shows it.

use plotters::prelude::*;

use super::data::Table;
use super::style;

/// What colours a campaign's points: the run's status, and for `ok` runs whether the line
/// sailed where the campaign knows it.
pub fn outcome_of(status: Option<&str>, sail: Option<bool>) -> String {
    match (status, sail) {
        (Some("ok") | None, Some(true)) => "ok, line sail".into(),
        (Some("ok") | None, Some(false)) => "ok, no line sail".into(),
        (Some(s), _) => s.to_string(),
        (None, None) => "status unknown".into(),
    }
}

/// The outcome of every row (see [`outcome_of`]).
pub fn outcomes(t: &Table) -> Vec<String> {
    let status = t.str("status");
    let sail = t.bool("line_sail");
    (0..t.rows)
        .map(|i| {
            outcome_of(
                status.as_ref().and_then(|s| s[i].as_deref()),
                sail.as_ref().and_then(|s| s[i]),
            )
        })
        .collect()
}

/// The colour of an outcome (see [`outcome_of`]): the same in every chart.
pub fn outcome_colour(outcome: &str) -> RGBColor {
    match outcome {
        "ok, no line sail" | "ok" => style::SERIES[0],
        "ok, line sail" => style::SERIES[3],
        "no_exit" => style::SERIES[1],
        "diverged" => style::SERIES[4],
        "failed" => style::SERIES[7],
        _ => style::SERIES[5],
    }
}

/// The distinct outcomes present, in a fixed order (ok first).
pub fn outcome_order<'a>(outcomes: impl Iterator<Item = &'a str>) -> Vec<String> {
    let mut v: Vec<String> = outcomes.map(str::to_string).collect();
    v.sort_by_key(|o| (!o.starts_with("ok"), o.clone()));
    v.dedup();
    v
}
