//! The engine's one error type, [`Error`], and the bad-input refusal it carries, [`InputError`].
//!
//! Every refusal of input names the field, the value and the rule and ends the program with exit
//! code 2; every other failure (I/O, Parquet, a check that did not pass) with exit code 1. The
//! code is decided in one place, [`Error::exit_code`]. A failure keeps what caused it as its
//! `source()` (the `io::Error`, the Parquet error, ...), and [`Error::report`] writes the whole
//! chain on one line, as the command line prints it.

use std::fmt;
use std::io;
use std::path::{Path, PathBuf};

/// Exit code for bad input (usage, unknown keys, non-physical values, a directory that is not a
/// campaign).
pub const EXIT_BAD_INPUT: i32 = 2;

/// Exit code for every other failure.
pub const EXIT_FAILURE: i32 = 1;

/// `Result` with the engine's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Why a command (or a library call) failed. The message of a variant says what was being done;
/// its cause is its `source()`, not part of the message ([`Error::report`] joins both).
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input, refused before anything runs or is written: exit code 2.
    #[error(transparent)]
    Input(#[from] InputError),
    /// An input a command refuses because of what is wrong with it (a directory that is not a
    /// campaign, campaigns that do not pair, a damaged part given to `merge`): exit code 2.
    /// `arg` names the argument (`DIR`, `DIR_A DIR_B`).
    #[error("invalid input in {arg}")]
    Refused {
        arg: String,
        #[source]
        source: Box<Error>,
    },
    /// Two campaigns whose designs do not pair (`compare`): exit code 2.
    #[error("the campaigns do not pair: {0}")]
    Unpaired(String),
    /// Files refused as one campaign's results (no parts, foreign files, parts of several
    /// campaigns, metadata not written by `airdrop run`, a column a command needs missing):
    /// exit code 2.
    #[error("{0}")]
    BadCampaign(String),
    /// A part whose rows do not match the checksum written with them (the `io::Error`, kind
    /// `InvalidData`, names the part and says what to do): exit code 1, the campaign is not
    /// whole.
    #[error("damaged part")]
    Damaged {
        /// The part, or the campaign directory, being read when the damage was found.
        path: PathBuf,
        #[source]
        source: io::Error,
    },
    /// Reading or writing `path` failed: exit code 1.
    #[error("{}", action_on(action, path))]
    Io {
        /// What was being done (`reading`, `writing`; empty when the path says enough).
        action: &'static str,
        path: PathBuf,
        #[source]
        source: io::Error,
    },
    /// Writing a campaign's results failed part-way (a full disk, say): exit code 1. `what`
    /// names what was being written and how to continue; the `io::Error` is the cause.
    #[error("{what}")]
    Write {
        what: String,
        #[source]
        source: io::Error,
    },
    /// The worker threads could not be started: exit code 1.
    #[error("cannot start {threads} threads")]
    Threads {
        threads: usize,
        #[source]
        source: rayon::ThreadPoolBuildError,
    },
    /// The Parquet library failed on `path`: exit code 1.
    #[error("{}", action_on(action, path))]
    Parquet {
        action: &'static str,
        path: PathBuf,
        #[source]
        source: parquet::errors::ParquetError,
    },
    /// Arrow failed building or converting a table: exit code 1.
    #[error("{what}")]
    Arrow {
        what: String,
        #[source]
        source: arrow_schema::ArrowError,
    },
    /// JSON could not be written or read: exit code 1.
    #[error("{what}")]
    Json {
        what: String,
        #[source]
        source: serde_json::Error,
    },
    /// A chart could not be drawn (plotters' error, or nothing to draw): exit code 1.
    #[error("drawing failed")]
    Draw(#[source] Box<dyn std::error::Error + Send + Sync>),
    /// The neural network library failed: exit code 1.
    #[error("neural network")]
    Network(#[source] candle_core::Error),
    /// A numerical failure outside a run (a run's own is recorded on its row): exit code 1.
    #[error("{0}")]
    Numerical(String),
    /// A check the command makes did not pass (a campaign is incomplete, a rerun differs from
    /// its recorded row, a throughput floor is missed): exit code 1.
    #[error("{0}")]
    Check(String),
}

fn action_on(action: &str, path: &Path) -> String {
    if action.is_empty() {
        path.display().to_string()
    } else {
        format!("{action} {}", path.display())
    }
}

impl Error {
    /// The process exit code this error ends a command with.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Input(_)
            | Error::Refused { .. }
            | Error::BadCampaign(_)
            | Error::Unpaired(_) => EXIT_BAD_INPUT,
            Error::Damaged { .. }
            | Error::Io { .. }
            | Error::Write { .. }
            | Error::Threads { .. }
            | Error::Parquet { .. }
            | Error::Arrow { .. }
            | Error::Json { .. }
            | Error::Draw(_)
            | Error::Network(_)
            | Error::Numerical(_)
            | Error::Check(_) => EXIT_FAILURE,
        }
    }

    /// A bad input refused as `arg` of a command (exit code 2), keeping this error as the cause.
    pub fn refused_as(self, arg: impl Into<String>) -> Error {
        match self {
            e @ (Error::Input(_) | Error::Refused { .. }) => e,
            e => Error::Refused {
                arg: arg.into(),
                source: Box::new(e),
            },
        }
    }

    /// [`Error::refused_as`] for what a command refuses as input (a directory that is not a
    /// campaign); any other failure is returned as it is.
    pub fn refusing_input_as(self, arg: impl Into<String>) -> Error {
        if self.exit_code() == EXIT_BAD_INPUT {
            self.refused_as(arg)
        } else {
            self
        }
    }

    /// [`Error::refusing_input_as`] for commands that compute from a campaign's parts (`merge`,
    /// `compare`): a damaged part is refused input too.
    pub fn refusing_damage_as(self, arg: impl Into<String>) -> Error {
        match self {
            e @ Error::Damaged { .. } => e.refused_as(arg),
            e => e.refusing_input_as(arg),
        }
    }

    /// The refusal as field, value and rule, when this is bad input (exit code 2): what the
    /// Python package raises `InputError` with.
    pub fn as_input(&self) -> Option<InputError> {
        match self {
            Error::Input(e) => Some(e.clone()),
            Error::Refused { arg, source } => {
                Some(InputError::new(arg.clone(), "", source.report()))
            }
            Error::BadCampaign(_) | Error::Unpaired(_) => {
                Some(InputError::new("", "", self.to_string()))
            }
            _ => None,
        }
    }

    /// `Reading or writing `path` failed`, with the `io::Error` as the cause.
    pub fn io(action: &'static str, path: impl Into<PathBuf>, source: io::Error) -> Error {
        Error::Io {
            action,
            path: path.into(),
            source,
        }
    }

    /// A read of a campaign file failed: [`Error::Damaged`] when the checksum refused its rows,
    /// else [`Error::Io`].
    pub fn reading_part(path: impl Into<PathBuf>, source: io::Error) -> Error {
        if crate::campaign::checksum::is_damage(&source) {
            Error::Damaged {
                path: path.into(),
                source,
            }
        } else {
            Error::io("", path, source)
        }
    }

    /// The Parquet library failed `action` (`reading`, `writing`) on `path`.
    pub fn parquet(
        action: &'static str,
        path: impl Into<PathBuf>,
        source: parquet::errors::ParquetError,
    ) -> Error {
        Error::Parquet {
            action,
            path: path.into(),
            source,
        }
    }

    pub fn arrow(what: impl Into<String>, source: arrow_schema::ArrowError) -> Error {
        Error::Arrow {
            what: what.into(),
            source,
        }
    }

    pub fn json(what: impl Into<String>, source: serde_json::Error) -> Error {
        Error::Json {
            what: what.into(),
            source,
        }
    }

    /// The message and every cause, joined with `: ` (what the command line prints after
    /// `error: `).
    pub fn report(&self) -> String {
        report(self)
    }
}

/// `e`'s message followed by each of its causes (`source()`), joined with `: `. A cause whose
/// text the message before it already ends with (an error that prints its source itself) is
/// not repeated.
pub fn report(e: &dyn std::error::Error) -> String {
    let mut out = e.to_string();
    let mut last = out.clone();
    let mut cause = e.source();
    while let Some(c) = cause {
        let text = c.to_string();
        if !text.is_empty() && !last.ends_with(&text) {
            if out.is_empty() {
                out = text.clone();
            } else {
                out.push_str(": ");
                out.push_str(&text);
            }
        }
        last = text;
        cause = c.source();
    }
    out
}

/// A refused input. `path` is the dotted path of the field (or the file), `value` what was
/// given, `rule` what it must satisfy.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    pub path: String,
    pub value: String,
    pub rule: String,
}

impl InputError {
    pub fn new(path: impl Into<String>, value: impl fmt::Display, rule: impl Into<String>) -> Self {
        InputError {
            path: path.into(),
            value: value.to_string(),
            rule: rule.into(),
        }
    }

    /// A TOML parse or schema error (unknown key, missing key, wrong type) in `text`. A schema
    /// error shows the key's line (the crate's message); a syntax error gives the position
    /// (line, column) and the message but quotes nothing of the file: a file that is not TOML
    /// at all (`/etc/shadow`, say) must not be echoed.
    pub fn parse(origin: &str, text: &str, e: &toml::de::Error) -> Self {
        if text.parse::<toml::Table>().is_ok() {
            // Valid TOML that fails the schema: the crate's message shows the key's line,
            // which is the user's own TOML.
            return InputError {
                path: origin.to_string(),
                value: String::new(),
                rule: e.to_string().trim_end().to_string(),
            };
        }
        let at = match e.span() {
            Some(span) => {
                let before = &text.as_bytes()[..span.start.min(text.len())];
                let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
                let col = before.iter().rev().take_while(|&&b| b != b'\n').count() + 1;
                format!("line {line}, column {col}: ")
            }
            None => String::new(),
        };
        InputError {
            path: origin.to_string(),
            value: String::new(),
            rule: format!("{at}{}", e.message().trim_end()),
        }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.path.is_empty() {
            write!(f, "invalid input: {}", self.rule)
        } else if self.value.is_empty() {
            write!(f, "invalid input in {}: {}", self.path, self.rule)
        } else {
            write!(
                f,
                "invalid input: {} = {}: {}",
                self.path, self.value, self.rule
            )
        }
    }
}

impl std::error::Error for InputError {}

/// A number as a refusal shows it: shortest round-trip form, with an exponent when it is very
/// large or very small (`1e-300`, not three hundred zeros).
pub fn show(v: f64) -> String {
    if v != 0.0 && v.is_finite() && (v.abs() >= 1e15 || v.abs() < 1e-4) {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

/// Checks used by model builders; each returns an [`InputError`] naming `path`.
pub mod check {
    use super::{show, InputError};

    pub fn finite(path: &str, v: f64) -> Result<f64, InputError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(InputError::new(path, show(v), "must be a finite number"))
        }
    }
    pub fn positive(path: &str, v: f64) -> Result<f64, InputError> {
        finite(path, v)?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(InputError::new(path, show(v), "must be > 0"))
        }
    }
    pub fn non_negative(path: &str, v: f64) -> Result<f64, InputError> {
        finite(path, v)?;
        if v >= 0.0 {
            Ok(v)
        } else {
            Err(InputError::new(path, show(v), "must be >= 0"))
        }
    }
    /// Closed interval [lo, hi].
    pub fn within(path: &str, v: f64, lo: f64, hi: f64) -> Result<f64, InputError> {
        finite(path, v)?;
        if (lo..=hi).contains(&v) {
            Ok(v)
        } else {
            Err(InputError::new(
                path,
                show(v),
                format!("must lie in [{lo}, {hi}]"),
            ))
        }
    }
    /// Open interval (lo, hi).
    pub fn open(path: &str, v: f64, lo: f64, hi: f64) -> Result<f64, InputError> {
        finite(path, v)?;
        if v > lo && v < hi {
            Ok(v)
        } else {
            Err(InputError::new(
                path,
                show(v),
                format!("must lie in ({lo}, {hi})"),
            ))
        }
    }
    /// A value that is required in this configuration.
    pub fn required<T: Copy>(path: &str, v: Option<T>, why: &str) -> Result<T, InputError> {
        v.ok_or_else(|| InputError::new(path, "(missing)", format!("is required {why}")))
    }
}

#[cfg(test)]
mod tests {
    use std::error::Error as _;

    use super::*;

    fn not_found() -> io::Error {
        io::Error::new(io::ErrorKind::NotFound, "No such file or directory")
    }

    #[test]
    fn an_io_error_keeps_the_io_error_as_its_source() {
        let e = Error::io("writing", "/no/such/dir/a.parquet", not_found());
        assert_eq!(e.to_string(), "writing /no/such/dir/a.parquet");
        let source = e.source().expect("the io::Error is the source");
        let io = source.downcast_ref::<io::Error>().expect("an io::Error");
        assert_eq!(io.kind(), io::ErrorKind::NotFound);
        assert_eq!(
            e.report(),
            "writing /no/such/dir/a.parquet: No such file or directory"
        );
        assert_eq!(e.exit_code(), EXIT_FAILURE);
    }

    #[test]
    fn a_parquet_error_keeps_the_parquet_error_as_its_source() {
        let p = parquet::errors::ParquetError::General("bad footer".into());
        let e = Error::parquet("reading", "x.parquet", p);
        let source = e.source().unwrap();
        assert!(source
            .downcast_ref::<parquet::errors::ParquetError>()
            .is_some());
        assert_eq!(
            e.report(),
            "reading x.parquet: Parquet error: bad footer",
            "{e:?}"
        );
    }

    #[test]
    fn a_refusal_keeps_its_cause_and_shows_it_as_the_rule() {
        let cause = Error::BadCampaign("d: holds no result parts".into());
        let e = cause.refused_as("DIR");
        assert_eq!(e.exit_code(), EXIT_BAD_INPUT);
        let source = e.source().unwrap().downcast_ref::<Box<Error>>().unwrap();
        assert!(matches!(**source, Error::BadCampaign(_)));
        // The text the command line printed before there was one error type.
        assert_eq!(e.report(), "invalid input in DIR: d: holds no result parts");
        let input = e.as_input().unwrap();
        assert_eq!((input.path.as_str(), input.value.as_str()), ("DIR", ""));
        assert_eq!(input.rule, "d: holds no result parts");
        assert_eq!(input.to_string(), e.report());
    }

    #[test]
    fn a_read_failure_is_refused_only_when_it_is_bad_input() {
        let e = Error::io("reading", "d", not_found()).refusing_input_as("DIR");
        assert!(matches!(e, Error::Io { .. }), "{e:?}");
        let e = Error::BadCampaign("x".into()).refusing_input_as("DIR");
        assert!(
            matches!(&e, Error::Refused { arg, .. } if arg == "DIR"),
            "{e:?}"
        );
        // An input error is already a refusal naming its own field.
        let e = Error::from(InputError::new("--out", "x", "must be a directory")).refused_as("DIR");
        assert!(matches!(&e, Error::Input(i) if i.path == "--out"), "{e:?}");
    }

    #[test]
    fn a_damaged_part_fails_status_and_is_refused_by_merge() {
        let damage = || {
            io::Error::new(
                io::ErrorKind::InvalidData,
                "p.parquet is damaged: its rows do not match the checksum written with them",
            )
        };
        let e = Error::reading_part("p.parquet", damage());
        assert!(matches!(e, Error::Damaged { .. }), "{e:?}");
        assert_eq!(e.exit_code(), EXIT_FAILURE);
        assert_eq!(
            e.report(),
            "damaged part: p.parquet is damaged: its rows do not match the checksum written with them"
        );
        // `status` keeps exit code 1; `merge` and `compare` refuse the input.
        let status = Error::reading_part("p.parquet", damage()).refusing_input_as("DIR");
        assert_eq!(status.exit_code(), EXIT_FAILURE);
        let merge = Error::reading_part("p.parquet", damage()).refusing_damage_as("DIR");
        assert_eq!(merge.exit_code(), EXIT_BAD_INPUT);
        let cause = merge
            .source()
            .unwrap()
            .downcast_ref::<Box<Error>>()
            .unwrap();
        assert!(matches!(**cause, Error::Damaged { .. }));
        // Any other read failure of a part is an I/O error.
        let e = Error::reading_part("p.parquet", not_found());
        assert!(matches!(e, Error::Io { .. }), "{e:?}");
    }

    #[test]
    fn exit_codes_per_variant() {
        let io = || Error::io("", "f", not_found());
        let json = || serde_json::from_str::<u8>("x").unwrap_err();
        let arrow = || arrow_schema::ArrowError::ComputeError("c".into());
        let candle = || candle_core::Error::Msg("m".into());
        let cases: Vec<(Error, i32)> = vec![
            (InputError::new("a.b", 1, "must be > 1").into(), 2),
            (Error::BadCampaign("b".into()).refused_as("DIR"), 2),
            (Error::BadCampaign("b".into()), 2),
            (Error::Unpaired("seed 1 against 2".into()), 2),
            (
                Error::Damaged {
                    path: "p".into(),
                    source: not_found(),
                },
                1,
            ),
            (io(), 1),
            (
                Error::Write {
                    what: "writing a part".into(),
                    source: not_found(),
                },
                1,
            ),
            (
                Error::parquet(
                    "reading",
                    "f",
                    parquet::errors::ParquetError::General("g".into()),
                ),
                1,
            ),
            (Error::arrow("joining", arrow()), 1),
            (Error::json("writing", json()), 1),
            (Error::Draw("nothing to draw".into()), 1),
            (Error::Network(candle()), 1),
            (Error::Numerical("training diverged".into()), 1),
            (Error::Check("campaign incomplete".into()), 1),
        ];
        for (e, code) in &cases {
            assert_eq!(e.exit_code(), *code, "{e:?}");
            // Exit code 2 is exactly what the Python package raises InputError for.
            assert_eq!(e.as_input().is_some(), *code == EXIT_BAD_INPUT, "{e:?}");
        }
    }

    #[test]
    fn the_report_does_not_repeat_a_cause_the_message_already_shows() {
        #[derive(Debug)]
        struct Shows(io::Error);
        impl fmt::Display for Shows {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "outer: {}", self.0)
            }
        }
        impl std::error::Error for Shows {
            fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
                Some(&self.0)
            }
        }
        assert_eq!(
            report(&Shows(not_found())),
            "outer: No such file or directory"
        );
    }

    #[test]
    fn input_messages_are_unchanged() {
        assert_eq!(
            Error::from(InputError::new("bay.friction", -1, "must be >= 0")).report(),
            "invalid input: bay.friction = -1: must be >= 0"
        );
        assert_eq!(
            Error::from(InputError::new("spec.toml", "", "cannot be read")).report(),
            "invalid input in spec.toml: cannot be read"
        );
    }
}
