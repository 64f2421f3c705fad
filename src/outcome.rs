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
    use super::RunStatus;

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
