//! The outcome that colours a campaign's points: a run's status, and for `ok` runs whether the
//! line sailed. One colour and one order for every chart that shows it.

use plotters::prelude::*;

use super::data::Table;
use super::style;
use crate::error::{Error, InputError, Result};
use crate::outcome::RunStatus;

/// What colours a campaign's point: the run's status, and for `ok` runs whether the line
/// sailed where the campaign knows it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// An `ok` run (or a row without a status whose line sail is known), and its line sail.
    Ok { line_sail: Option<bool> },
    /// A run of another status.
    Not(RunStatus),
    /// No status and no line sail.
    Unknown,
}

impl Outcome {
    pub fn of(status: Option<RunStatus>, sail: Option<bool>) -> Outcome {
        match (status, sail) {
            (Some(RunStatus::Ok), line_sail) | (None, line_sail @ Some(_)) => {
                Outcome::Ok { line_sail }
            }
            (Some(s), _) => Outcome::Not(s),
            (None, None) => Outcome::Unknown,
        }
    }

    /// The legend's name of the outcome.
    pub fn label(self) -> &'static str {
        match self {
            Outcome::Ok { line_sail: None } => RunStatus::Ok.as_str(),
            Outcome::Ok {
                line_sail: Some(true),
            } => "ok, line sail",
            Outcome::Ok {
                line_sail: Some(false),
            } => "ok, no line sail",
            Outcome::Not(s) => s.as_str(),
            Outcome::Unknown => "status unknown",
        }
    }

    /// The colour of the outcome: the same in every chart.
    pub fn colour(self) -> RGBColor {
        match self {
            Outcome::Ok {
                line_sail: None | Some(false),
            } => style::SERIES[0],
            Outcome::Ok {
                line_sail: Some(true),
            } => style::SERIES[3],
            Outcome::Not(RunStatus::NoExit) => style::SERIES[1],
            Outcome::Not(RunStatus::Diverged) => style::SERIES[4],
            Outcome::Not(RunStatus::Failed) => style::SERIES[7],
            Outcome::Not(RunStatus::NoStretch | RunStatus::Ok) | Outcome::Unknown => {
                style::SERIES[5]
            }
        }
    }
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.label())
    }
}

/// The outcome of every row (see [`Outcome`]); a status the engine does not write is refused.
pub fn outcomes(t: &Table) -> Result<Vec<Outcome>> {
    let status = t.str("status");
    let sail = t.bool("line_sail");
    (0..t.rows)
        .map(|i| {
            let status = match &status {
                Some(s) => Some(
                    RunStatus::parse_cell(s[i].as_deref())
                        .map_err(|e| Error::Input(InputError::new("status", "", e)))?,
                ),
                None => None,
            };
            Ok(Outcome::of(status, sail.as_ref().and_then(|s| s[i])))
        })
        .collect()
}

/// The distinct outcomes present, in a fixed order (ok first, then by name).
pub fn outcome_order(outcomes: impl Iterator<Item = Outcome>) -> Vec<Outcome> {
    let mut v: Vec<Outcome> = outcomes.collect();
    v.sort_by_key(|o| (!matches!(o, Outcome::Ok { .. }), o.label()));
    v.dedup();
    v
}
