//! The outcome types of a run, which both phases write and the run, the summary and the
//! campaign read: a leaf module, so that `model` depends on nothing above it.

/// Run status, as written to the summary's `status` field (a string column in the files:
/// [`RunStatus::as_str`] writes it, [`RunStatus::parse`] reads it back).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum RunStatus {
    Ok,
    /// The payload never left the aircraft within the phase-1 time limit.
    NoExit,
    /// The line never stretched within the phase-2 time limit: no snatch load, no result.
    NoStretch,
    /// A non-finite state, a state outside the model's domain, or a step budget exhausted.
    Diverged,
    /// The run's inputs were refused (a campaign draw outside a model rule, say). The
    /// default: a summary nobody filled in is no result.
    #[default]
    Failed,
}

impl RunStatus {
    /// Every status, in declaration order (event expressions name them; see
    /// `campaign::events`). A new variant goes here too: `all_statuses_are_listed` checks it.
    pub const ALL: &'static [RunStatus] = &[
        RunStatus::Ok,
        RunStatus::NoExit,
        RunStatus::NoStretch,
        RunStatus::Diverged,
        RunStatus::Failed,
    ];

    /// The status named `name` (as written in the `status` column).
    pub fn from_name(name: &str) -> Option<RunStatus> {
        RunStatus::ALL.iter().copied().find(|s| s.as_str() == name)
    }

    /// The status named `name`, or a refusal naming it and the statuses there are (for a
    /// `status` value read from a file).
    pub fn parse(name: &str) -> Result<RunStatus, String> {
        RunStatus::from_name(name).ok_or_else(|| {
            format!(
                "unknown run status '{name}' (statuses: {})",
                RunStatus::ALL
                    .iter()
                    .map(|s| s.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
    }

    /// A `status` cell read from a file: a known status name (a null or unknown one is
    /// refused: every run's row has its status).
    pub fn parse_cell(cell: Option<&str>) -> Result<RunStatus, String> {
        match cell {
            Some(name) => RunStatus::parse(name),
            None => Err("a null run status (every run's row has one)".to_string()),
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            RunStatus::Ok => "ok",
            RunStatus::NoExit => "no_exit",
            RunStatus::NoStretch => "no_stretch",
            RunStatus::Diverged => "diverged",
            RunStatus::Failed => "failed",
        }
    }

    /// A run the engine could not carry out (refused inputs, a non-finite state), as the
    /// progress bar's "failed" and `status`'s "failed runs" count it. `no_exit` and
    /// `no_stretch` are not: they are outcomes within the time limits (the payload stayed
    /// aboard, the line never stretched), counted by status.
    pub fn is_failure(self) -> bool {
        matches!(self, RunStatus::Failed | RunStatus::Diverged)
    }
}

impl std::fmt::Display for RunStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl serde::Serialize for RunStatus {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

/// Phase-1 contact status: which contact set holds the payload (docs/model.md, the status
/// table). Written by name in `status_sequence` and in a trace's `status` column.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Phase1Status {
    /// Flat on a horizontal floor segment.
    FlatFloor,
    /// Flat on the inclined ramp.
    FlatRamp,
    /// On one bottom corner over a floor vertex that is not the sill (a break of the floor).
    TipBreak,
    /// On one bottom corner over the sill (the floor's last vertex).
    TipSill,
    /// On the trailing bottom corner alone.
    Heel,
    /// On the leading bottom corner alone.
    Toe,
    /// Two contacts that are neither one flat face nor one corner.
    Bridge,
    /// No contact, a bottom corner still over the floor.
    Airborne,
    /// No contact and both bottom corners aft of the sill: the payload has left.
    Clear,
}

impl Phase1Status {
    /// Every status, in declaration order.
    pub const ALL: &'static [Phase1Status] = &[
        Phase1Status::FlatFloor,
        Phase1Status::FlatRamp,
        Phase1Status::TipBreak,
        Phase1Status::TipSill,
        Phase1Status::Heel,
        Phase1Status::Toe,
        Phase1Status::Bridge,
        Phase1Status::Airborne,
        Phase1Status::Clear,
    ];

    /// The name written in `status_sequence` and in a trace.
    pub fn as_str(self) -> &'static str {
        match self {
            Phase1Status::FlatFloor => "FLAT_FLOOR",
            Phase1Status::FlatRamp => "FLAT_RAMP",
            Phase1Status::TipBreak => "TIP_BREAK",
            Phase1Status::TipSill => "TIP_SILL",
            Phase1Status::Heel => "HEEL",
            Phase1Status::Toe => "TOE",
            Phase1Status::Bridge => "BRIDGE",
            Phase1Status::Airborne => "AIRBORNE",
            Phase1Status::Clear => "CLEAR",
        }
    }

    /// A sequence as written in `status_sequence`: the names joined by '>'.
    pub fn sequence_name(seq: &[Phase1Status]) -> String {
        seq.iter()
            .map(|st| st.as_str())
            .collect::<Vec<_>>()
            .join(">")
    }

    /// The status named `name`.
    pub fn from_name(name: &str) -> Option<Phase1Status> {
        Phase1Status::ALL
            .iter()
            .copied()
            .find(|s| s.as_str() == name)
    }
}

impl std::fmt::Display for Phase1Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A time-history recorder: keeps every `every_steps`-th step (and every event).
#[derive(Clone, Debug)]
pub struct Trace<R> {
    pub every_steps: usize,
    pub rows: Vec<R>,
}

impl<R> Trace<R> {
    pub fn new(every_steps: usize) -> Self {
        Trace {
            every_steps: every_steps.max(1),
            rows: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Phase1Status, RunStatus};

    #[test]
    fn every_phase1_status_name_parses_back() {
        for &s in Phase1Status::ALL {
            assert_eq!(Phase1Status::from_name(s.as_str()), Some(s));
        }
        assert_eq!(Phase1Status::from_name("flat_floor"), None);
    }

    #[test]
    fn all_statuses_are_listed() {
        // An exhaustive match: a new variant fails to compile here until it is placed in ALL.
        let position = |s: RunStatus| match s {
            RunStatus::Ok => 0,
            RunStatus::NoExit => 1,
            RunStatus::NoStretch => 2,
            RunStatus::Diverged => 3,
            RunStatus::Failed => 4,
        };
        for (i, s) in RunStatus::ALL.iter().enumerate() {
            assert_eq!(position(*s), i);
            assert_eq!(RunStatus::from_name(s.as_str()), Some(*s));
        }
        assert_eq!(RunStatus::ALL.len(), 5);
        assert_eq!(RunStatus::from_name("OK"), None);
    }

    #[test]
    fn an_unknown_status_is_refused_by_name() {
        assert_eq!(RunStatus::parse("no_stretch"), Ok(RunStatus::NoStretch));
        let e = RunStatus::parse("stuck").unwrap_err();
        assert!(e.contains("'stuck'"), "{e}");
        assert!(
            e.contains("ok, no_exit, no_stretch, diverged, failed"),
            "{e}"
        );
    }
}
