//! Input errors: every refusal names the field, the value and the rule, and maps to exit code 2.

use std::fmt;

/// Exit code for bad input (usage, unknown keys, non-physical values).
pub const EXIT_BAD_INPUT: i32 = 2;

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
        if self.value.is_empty() {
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
