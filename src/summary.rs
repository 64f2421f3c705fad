//! The run summary and the single table of its fields.
//!
//! `summary_fields!` declares each field once (name, kind, unit, meaning) and generates the
//! `Summary` struct and the `SUMMARY_FIELDS` table from it. The JSON keys of `simulate --json`,
//! the Parquet columns of campaigns and the schema table in `docs/campaigns.md` are all produced
//! from `SUMMARY_FIELDS`, so they cannot drift apart.

use crate::outcome::RunStatus;

/// The type of a summary column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FieldKind {
    /// A double; `None` (null) where the quantity does not apply (e.g. phase 1 of a missile run).
    F64,
    /// A boolean; `None` where it does not apply.
    Bool,
    /// A string; `None` where it does not apply.
    Str,
    /// The run status ([`RunStatus`]), always set; a string column in the files.
    Status,
    /// A list of doubles.
    ListF64,
}

/// One row of the summary table.
#[derive(Clone, Copy, Debug)]
pub struct FieldSpec {
    pub name: &'static str,
    pub kind: FieldKind,
    /// SI unit, "" for dimensionless, "-" for non-numeric.
    pub unit: &'static str,
    pub meaning: &'static str,
}

/// A borrowed value of one summary field.
#[derive(Clone, Debug, PartialEq)]
pub enum FieldValue<'a> {
    F64(Option<f64>),
    Bool(Option<bool>),
    Str(Option<&'a str>),
    Status(RunStatus),
    ListF64(&'a [f64]),
}

macro_rules! kind_type {
    (F64) => { Option<f64> };
    (Bool) => { Option<bool> };
    (Str) => { Option<String> };
    (Status) => { RunStatus };
    (ListF64) => { Vec<f64> };
}

macro_rules! kind_value {
    (F64, $e:expr) => {
        FieldValue::F64($e)
    };
    (Bool, $e:expr) => {
        FieldValue::Bool($e)
    };
    (Str, $e:expr) => {
        FieldValue::Str($e.as_deref())
    };
    (Status, $e:expr) => {
        FieldValue::Status($e)
    };
    (ListF64, $e:expr) => {
        FieldValue::ListF64(&$e)
    };
}

macro_rules! summary_fields {
    ($( $name:ident : $kind:ident, $unit:literal, $meaning:literal; )*) => {
        /// What one run (phase 1, then phase 2) returns. Field meanings: see `SUMMARY_FIELDS`.
        #[derive(Clone, Debug, Default, PartialEq)]
        pub struct Summary {
            $( pub $name: kind_type!($kind), )*
        }

        /// The summary table: one entry per field of [`Summary`], in column order.
        pub const SUMMARY_FIELDS: &[FieldSpec] = &[
            $( FieldSpec {
                name: stringify!($name),
                kind: FieldKind::$kind,
                unit: $unit,
                meaning: $meaning,
            }, )*
        ];

        impl Summary {
            /// The values in the order of [`SUMMARY_FIELDS`].
            pub fn values(&self) -> Vec<FieldValue<'_>> {
                vec![ $( kind_value!($kind, self.$name), )* ]
            }
        }
    };
}

summary_fields! {
    status: Status, "-", "Run status: ok, no_exit (payload never left within the phase-1 time limit), no_stretch (the line never stretched within the phase-2 time limit), diverged (non-finite state, a state outside the model's domain, or a step budget exhausted), failed (the run's inputs were refused; see error). Always set.";
    error: Str, "-", "Why the run did not finish ok (null when status is ok).";
    status_sequence: Str, "-", "Phase-1 status names in order, joined by '>' (e.g. FLAT_FLOOR>TIP_BREAK>...>CLEAR), up to where phase 1 ended, whatever the status. Null when phase 1 did not run (failed, or no phase 1).";
    status_change_times_s: ListF64, "s", "Time at which each status of status_sequence began, from the start of extraction (empty when status_sequence is null).";
    departure_time_s: F64, "s", "Last contact of the payload with the aircraft, from the start of extraction. Null unless phase 1 ended ok (also null for no_exit, a phase-1 diverged, failed, and with no phase 1).";
    max_pitch_deg: F64, "deg", "Largest |pitch| over phase 1 (the 0.2 s after CLEAR included). Null unless phase 1 ended ok.";
    pitch_at_departure_deg: F64, "deg", "Pitch angle at departure (positive: leading end up). Null unless phase 1 ended ok.";
    max_pitch_rate_dps: F64, "deg/s", "Largest |pitch rate| over phase 1. Null unless phase 1 ended ok.";
    exit_velocity_mps: F64, "m/s", "CG speed relative to the aircraft at CLEAR. Null unless phase 1 ended ok.";
    danger_clearance_m: F64, "m", "Smallest distance of any danger point to the ceiling polyline over phase 1; negative is a strike. Null unless phase 1 ended ok (a stuck payload's clearance is no extraction's).";
    danger_point: Str, "-", "Name of the danger point that set danger_clearance_m (null when it is null).";
    danger_time_s: F64, "s", "Time of danger_clearance_m, from the start of extraction (null when it is null).";
    line_stretch_time_s: F64, "s", "Line stretch (bag stripped off the canopy), from the start of phase 2. Null unless status is ok (this and every phase-2 field below: null for no_exit, no_stretch, diverged and failed).";
    peak_line_tension_n: F64, "N", "Peak tension at the payload attachment over phase 2 (the snatch force). Null unless status is ok.";
    tension_margin: F64, "", "Bundle breaking force over peak_line_tension_n, minus one (negative: the lines break). Null unless status is ok.";
    peak_line_overload_g: F64, "g", "Peak attachment tension over the payload's weight. Null unless status is ok.";
    peak_payload_overload_g: F64, "g", "Peak magnitude of the payload node's specific force (a - g) / g over phase 2. Null unless status is ok.";
    line_sail_index: F64, "", "Largest bow ratio of the deployed line (perpendicular distance from the payload-bag chord over the chord) up to line stretch. Null unless status is ok.";
    line_sail: Bool, "-", "The run has line sail: line_sail_index above the threshold, or a node passed the bag by more than a segment. Null unless status is ok.";
    analytic_y: F64, "", "Value of the analytic test function of an [analytic] scenario (null for a drop).";
}

impl Summary {
    /// The summary as one JSON object whose keys are exactly the `SUMMARY_FIELDS` names.
    pub fn to_json(&self) -> serde_json::Value {
        let mut map = serde_json::Map::new();
        for (spec, value) in SUMMARY_FIELDS.iter().zip(self.values()) {
            let v = match value {
                FieldValue::F64(Some(x)) if x.is_finite() => serde_json::json!(x),
                FieldValue::F64(_) => serde_json::Value::Null,
                FieldValue::Bool(b) => b.map_or(serde_json::Value::Null, serde_json::Value::Bool),
                FieldValue::Str(s) => s.map_or(serde_json::Value::Null, |s| s.into()),
                FieldValue::Status(s) => s.as_str().into(),
                FieldValue::ListF64(l) => serde_json::json!(l),
            };
            map.insert(spec.name.to_string(), v);
        }
        serde_json::Value::Object(map)
    }

    /// A human-readable multi-line rendering (the `simulate` default output).
    pub fn to_text(&self) -> String {
        let mut out = String::new();
        for (spec, value) in SUMMARY_FIELDS.iter().zip(self.values()) {
            let v = match value {
                FieldValue::F64(Some(x)) => format!("{x:.6}"),
                FieldValue::F64(None) | FieldValue::Bool(None) | FieldValue::Str(None) => {
                    "-".to_string()
                }
                FieldValue::Bool(Some(b)) => b.to_string(),
                FieldValue::Str(Some(s)) => s.to_string(),
                FieldValue::Status(s) => s.as_str().to_string(),
                FieldValue::ListF64(l) => format!(
                    "[{}]",
                    l.iter()
                        .map(|x| format!("{x:.6}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            };
            let unit = if spec.unit == "-" || spec.unit.is_empty() {
                String::new()
            } else {
                format!(" {}", spec.unit)
            };
            out.push_str(&format!("{:<24} {}{}\n", spec.name, v, unit));
        }
        out
    }
}

/// Markdown table of the summary fields (for docs/campaigns.md; a test keeps the doc current).
pub fn markdown_table() -> String {
    let mut s = String::from("| column | type | unit | meaning |\n| --- | --- | --- | --- |\n");
    for f in SUMMARY_FIELDS {
        let ty = match f.kind {
            FieldKind::F64 => "double",
            FieldKind::Bool => "boolean",
            FieldKind::Str | FieldKind::Status => "string",
            FieldKind::ListF64 => "list<double>",
        };
        s.push_str(&format!(
            "| `{}` | {} | {} | {} |\n",
            f.name, ty, f.unit, f.meaning
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_keys_are_exactly_the_table() {
        let s = Summary::default();
        let j = s.to_json();
        let keys: Vec<&str> = j.as_object().unwrap().keys().map(|k| k.as_str()).collect();
        let mut expected: Vec<&str> = SUMMARY_FIELDS.iter().map(|f| f.name).collect();
        expected.sort();
        let mut keys_sorted = keys.clone();
        keys_sorted.sort();
        assert_eq!(keys_sorted, expected);
    }

    #[test]
    fn issue_keys_are_present() {
        let names: Vec<&str> = SUMMARY_FIELDS.iter().map(|f| f.name).collect();
        for k in [
            "status",
            "error",
            "status_sequence",
            "status_change_times_s",
            "departure_time_s",
            "max_pitch_deg",
            "pitch_at_departure_deg",
            "max_pitch_rate_dps",
            "exit_velocity_mps",
            "danger_clearance_m",
            "danger_point",
            "danger_time_s",
            "line_stretch_time_s",
            "peak_line_tension_n",
            "tension_margin",
            "peak_line_overload_g",
            "peak_payload_overload_g",
            "line_sail_index",
            "line_sail",
        ] {
            assert!(names.contains(&k), "missing {k}");
        }
    }
}
