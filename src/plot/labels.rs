//! The text of a chart: numbers as labels print them, units from a column's name, axis labels
//! and readable column names. Plain strings, nothing drawn, so the axis description
//! ([`super::frame`]) and the chart scaffolding ([`super::style`]) both use them.

/// The unit implied by a name's suffix (the engine's key convention), "" when none is known.
pub fn unit_from_name(name: &str) -> &'static str {
    const SUFFIXES: &[(&str, &str)] = &[
        ("_dps2", "deg/s^2"),
        ("_dps", "deg/s"),
        ("_mps2", "m/s^2"),
        ("_mps", "m/s"),
        ("_kmh", "km/h"),
        ("_kgm2", "kg m^2"),
        ("_kgm3", "kg/m^3"),
        ("_kg", "kg"),
        ("_m2", "m^2"),
        ("_deg", "deg"),
        ("_n", "N"),
        ("_g", "g"),
        ("_s", "s"),
        ("_m", "m"),
    ];
    SUFFIXES
        .iter()
        .find(|(s, _)| name.ends_with(s))
        .map_or("", |(_, u)| u)
}

/// A unit as printed on an axis: "-" for dimensionless, powers as superscripts.
pub fn unit_display(unit: &str) -> String {
    if unit.is_empty() || unit == "-" {
        return "-".to_string();
    }
    unit.replace("^2", "\u{b2}").replace("^3", "\u{b3}")
}

/// An axis label: "description [unit]".
pub fn axis(desc: &str, unit: &str) -> String {
    format!("{desc} [{}]", unit_display(unit))
}

/// A column name made readable: the unit suffix dropped, underscores as spaces
/// (`max_pitch_deg` -> `max pitch`, `extraction_traction_ratio` -> `extraction traction ratio`).
pub fn pretty(name: &str) -> String {
    let u = unit_from_name(name);
    let base = if u.is_empty() {
        name
    } else {
        let suffix_len = SUFFIX_LENGTHS
            .iter()
            .find(|s| name.ends_with(*s))
            .map_or(0, |s| s.len());
        &name[..name.len() - suffix_len]
    };
    base.replace('_', " ")
}

const SUFFIX_LENGTHS: &[&str] = &[
    "_dps2", "_dps", "_mps2", "_mps", "_kmh", "_kgm2", "_kgm3", "_kg", "_m2", "_deg", "_n", "_g",
    "_s", "_m",
];

/// `s` with its first letter upper-case (chart titles start with a column's readable name).
pub fn capital(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_uppercase().chain(c).collect(),
        None => String::new(),
    }
}

/// Short number formatting for labels (4 significant digits, trailing zeros dropped).
pub fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v == 0.0 { "0".into() } else { v.to_string() };
    }
    let a = v.abs();
    let trim = |s: String| {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    if (1e-3..1e5).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
        trim(format!("{v:.digits$}"))
    } else {
        let s = format!("{v:.3e}");
        let (m, e) = s.split_once('e').expect("exponent format");
        format!("{}e{e}", trim(m.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_units_and_numbers() {
        assert_eq!(unit_from_name("max_pitch_deg"), "deg");
        assert_eq!(unit_from_name("pitch_accel_dps2"), "deg/s^2");
        assert_eq!(unit_from_name("peak_line_tension_n"), "N");
        assert_eq!(unit_from_name("extraction_traction_ratio"), "");
        assert_eq!(pretty("max_pitch_deg"), "max pitch");
        assert_eq!(pretty("pitch_accel_dps2"), "pitch accel");
        assert_eq!(pretty("line_sail_index"), "line sail index");
        assert_eq!(axis("pitch accel", "deg/s^2"), "pitch accel [deg/s\u{b2}]");
        assert_eq!(axis("ratio", ""), "ratio [-]");
        assert_eq!(num(0.2), "0.2");
        assert_eq!(num(1234.4), "1234");
        assert_eq!(num(-0.0123), "-0.0123");
        assert_eq!(num(2.5e6), "2.5e6");
        assert_eq!(num(10.0), "10");
    }
}
