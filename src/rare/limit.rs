//! The limit state of a rare-event campaign: `limit = "FIELD < VALUE"` (or `>`, `<=`, `>=`) on
//! a continuous summary field, as `g = FIELD - VALUE` (`<`) or `g = VALUE - FIELD` (`>`), so
//! that the event is `g < 0` and `g` measures how far a run is from it.

use crate::error::InputError;
use crate::summary::{FieldKind, FieldValue, Summary, SUMMARY_FIELDS};

#[derive(Clone, Debug, PartialEq)]
pub struct Limit {
    /// The expression as written.
    pub text: String,
    /// Index of the field in `SUMMARY_FIELDS`.
    field: usize,
    pub field_name: &'static str,
    /// The event is `field < value` (true) or `field > value`.
    below: bool,
    pub value: f64,
}

impl Limit {
    /// Parse `FIELD < VALUE`; refusals name `key`.
    pub fn parse(key: &str, text: &str) -> Result<Limit, InputError> {
        let rule = "must read FIELD < VALUE or FIELD > VALUE (also <=, >=) with FIELD a numeric summary field, e.g. \"danger_clearance_m < 0.05\"";
        let bad = |why: String| InputError::new(key, text, why);
        let (op_at, op) = ["<=", ">=", "<", ">"]
            .iter()
            .find_map(|op| text.find(op).map(|i| (i, *op)))
            .ok_or_else(|| bad(rule.to_string()))?;
        let name = text[..op_at].trim();
        let value_text = text[op_at + op.len()..].trim();
        let (field, spec) = SUMMARY_FIELDS
            .iter()
            .enumerate()
            .find(|(_, f)| f.name == name)
            .ok_or_else(|| bad(format!("{name:?} is not a summary field; {rule}")))?;
        if spec.kind != FieldKind::F64 {
            return Err(bad(format!("{name} is not a continuous field; {rule}")));
        }
        let value: f64 = value_text
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())
            .ok_or_else(|| bad(format!("{value_text:?} is not a finite number; {rule}")))?;
        Ok(Limit {
            text: text.to_string(),
            field,
            field_name: spec.name,
            below: op.starts_with('<'),
            value,
        })
    }

    /// `g` of a run: `None` when the run failed (its status a failure) or has no finite value.
    pub fn g(&self, s: &Summary) -> Option<f64> {
        if s.status.is_failure() {
            return None;
        }
        match s.values()[self.field] {
            FieldValue::F64(Some(x)) if x.is_finite() => Some(if self.below {
                x - self.value
            } else {
                self.value - x
            }),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_refuses() {
        let l = Limit::parse("subset.limit", "danger_clearance_m < 0.05").unwrap();
        assert_eq!(l.field_name, "danger_clearance_m");
        assert!(l.below);
        let l = Limit::parse("subset.limit", "tension_margin >= 1").unwrap();
        assert!(!l.below && l.value == 1.0);
        for bad in [
            "danger_clearance_m",
            "nope < 1",
            "status < 1",
            "danger_clearance_m < x",
        ] {
            let e = Limit::parse("subset.limit", bad).unwrap_err();
            assert_eq!(e.path, "subset.limit", "{bad}");
        }
    }
}
