//! Dotted paths into a scenario: `bay.friction`, `line.ea_n`, `bay.floor_y_m.2` (array index).
//!
//! One mechanism serves `--set PATH=VALUE` and the campaign samplers: the scenario is turned into
//! its TOML value tree, the leaf is replaced, and the tree is deserialized back into the typed
//! struct. So a path exists exactly when the struct has that field, and a value of the wrong type
//! is refused by the same serde rules that read scenario files.

use crate::error::InputError;
use crate::scenario::Scenario;

fn to_value(s: &Scenario) -> toml::Value {
    toml::Value::try_from(s).expect("a scenario always serializes")
}

fn from_value(v: toml::Value, path: &str, shown: &str) -> Result<Scenario, InputError> {
    v.try_into().map_err(|e: toml::de::Error| {
        let msg = e.message().to_string();
        if msg.contains("unknown field") {
            InputError::new(path, shown, "unknown path (no such scenario field)")
        } else {
            InputError::new(path, shown, format!("not accepted here: {msg}"))
        }
    })
}

/// Replace the leaf at `path` in the tree. An absent leaf is inserted (optional fields); whether
/// such a field exists is decided by deserialization.
fn replace(
    root: &mut toml::Value,
    path: &str,
    new: toml::Value,
    shown: &str,
) -> Result<(), InputError> {
    let unknown = || InputError::new(path, shown, "unknown path (no such scenario field)");
    let parts: Vec<&str> = path.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(InputError::new(
            path,
            shown,
            "a path is dot-separated field names, e.g. bay.friction",
        ));
    }
    let mut node = root;
    for (i, part) in parts.iter().enumerate() {
        let last = i + 1 == parts.len();
        match node {
            toml::Value::Table(t) => {
                if last {
                    let new = match t.get(*part) {
                        Some(old) => coerce_like(old, new, path, shown)?,
                        None => new,
                    };
                    t.insert(part.to_string(), new);
                    return Ok(());
                }
                node = t.get_mut(*part).ok_or_else(unknown)?;
            }
            toml::Value::Array(a) => {
                let idx: usize = part.parse().map_err(|_| unknown())?;
                let len = a.len();
                let slot = a.get_mut(idx).ok_or_else(|| {
                    InputError::new(path, shown, format!("index out of range (length {len})"))
                })?;
                if last {
                    let new = coerce_like(slot, new, path, shown)?;
                    *slot = new;
                    return Ok(());
                }
                node = slot;
            }
            _ => return Err(unknown()),
        }
    }
    unreachable!("the loop returns at the last part")
}

/// Keep integer fields integer: a sampler draws floats, a whole float goes into an integer field.
fn coerce_like(
    old: &toml::Value,
    new: toml::Value,
    path: &str,
    shown: &str,
) -> Result<toml::Value, InputError> {
    match (old, &new) {
        (toml::Value::Integer(_), toml::Value::Float(f)) => {
            if f.fract() == 0.0 && f.abs() < 9.0e15 {
                Ok(toml::Value::Integer(*f as i64))
            } else {
                Err(InputError::new(path, shown, "must be a whole number"))
            }
        }
        (toml::Value::Float(_), toml::Value::Integer(i)) => Ok(toml::Value::Float(*i as f64)),
        (toml::Value::Table(_), _) | (toml::Value::Array(_), _) => Err(InputError::new(
            path,
            shown,
            "names a table or list, not a value",
        )),
        _ => Ok(new),
    }
}

/// Parse a `--set` value: any TOML value (`0.2`, `40`, `true`, `"free"`); a bare word that is
/// not TOML is taken as a string, so `--set deployment.mode=free` works.
fn parse_value(text: &str) -> toml::Value {
    #[derive(serde::Deserialize)]
    struct Holder {
        v: toml::Value,
    }
    match toml::from_str::<Holder>(&format!("v = {text}")) {
        Ok(h) => h.v,
        Err(_) => toml::Value::String(text.to_string()),
    }
}

/// Set the field at `path` from command-line text.
pub fn set_from_str(s: &Scenario, path: &str, text: &str) -> Result<Scenario, InputError> {
    let mut root = to_value(s);
    replace(&mut root, path, parse_value(text), text)?;
    from_value(root, path, text)
}

/// Parse `PATH=VALUE`.
pub fn split_assignment(arg: &str) -> Result<(&str, &str), InputError> {
    arg.split_once('=')
        .map(|(p, v)| (p.trim(), v.trim()))
        .ok_or_else(|| InputError::new("--set", arg, "expected PATH=VALUE, e.g. bay.friction=0.2"))
}

/// Set a numeric field (the samplers' entry point). Non-numeric fields are refused.
pub fn set_f64(s: &Scenario, path: &str, value: f64) -> Result<Scenario, InputError> {
    let shown = value.to_string();
    if !value.is_finite() {
        return Err(InputError::new(path, shown, "must be a finite number"));
    }
    let mut root = to_value(s);
    if let Some(old) = lookup(&root, path) {
        if !matches!(old, toml::Value::Integer(_) | toml::Value::Float(_)) {
            return Err(InputError::new(path, shown, "is not a numeric field"));
        }
    }
    replace(&mut root, path, toml::Value::Float(value), &shown)?;
    from_value(root, path, &shown)
}

/// Check that `path` names a numeric field of this scenario (present, or an optional numeric
/// field that may be added). Used to validate campaign specs before any run.
pub fn check_numeric_path(s: &Scenario, path: &str) -> Result<(), InputError> {
    let probe = get_f64(s, path).unwrap_or(1.0);
    set_f64(s, path, probe).map(|_| ())
}

fn lookup<'a>(root: &'a toml::Value, path: &str) -> Option<&'a toml::Value> {
    let mut node = root;
    for part in path.split('.') {
        node = match node {
            toml::Value::Table(t) => t.get(part)?,
            toml::Value::Array(a) => a.get(part.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    Some(node)
}

/// Read a numeric field (absent optional fields are an error).
pub fn get_f64(s: &Scenario, path: &str) -> Result<f64, InputError> {
    let root = to_value(s);
    match lookup(&root, path) {
        Some(toml::Value::Float(f)) => Ok(*f),
        Some(toml::Value::Integer(i)) => Ok(*i as f64),
        Some(_) => Err(InputError::new(path, "", "is not a numeric field")),
        None => Err(InputError::new(
            path,
            "(absent)",
            "no such field in this scenario",
        )),
    }
}

/// Every numeric leaf present in the scenario, as dotted paths (for docs and error hints).
pub fn numeric_paths(s: &Scenario) -> Vec<String> {
    fn walk(v: &toml::Value, prefix: &str, out: &mut Vec<String>) {
        match v {
            toml::Value::Table(t) => {
                for (k, v) in t {
                    let p = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(v, &p, out);
                }
            }
            toml::Value::Array(a) => {
                for (i, v) in a.iter().enumerate() {
                    walk(v, &format!("{prefix}.{i}"), out);
                }
            }
            toml::Value::Integer(_) | toml::Value::Float(_) => out.push(prefix.to_string()),
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk(&to_value(s), "", &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_and_get_roundtrip() {
        let s = Scenario::heavy_cargo();
        let s2 = set_f64(&s, "bay.friction", 0.25).unwrap();
        assert_eq!(get_f64(&s2, "bay.friction").unwrap(), 0.25);
        let s3 = set_from_str(&s, "line.segments", "40").unwrap();
        assert_eq!(s3.line.segments, 40);
        let s4 = set_f64(&s, "line.segments", 30.0).unwrap();
        assert_eq!(s4.line.segments, 30);
    }

    #[test]
    fn unknown_path_is_refused() {
        let s = Scenario::heavy_cargo();
        let e = set_f64(&s, "bay.frictoin", 0.2).unwrap_err();
        assert_eq!(e.path, "bay.frictoin");
        assert!(e.rule.contains("unknown path"), "{e}");
        let e = set_f64(&s, "nosuch.table", 0.2).unwrap_err();
        assert!(e.rule.contains("unknown path"), "{e}");
    }

    #[test]
    fn non_integer_into_integer_field_is_refused() {
        let s = Scenario::heavy_cargo();
        let e = set_f64(&s, "line.segments", 20.5).unwrap_err();
        assert!(e.rule.contains("whole number"), "{e}");
    }

    #[test]
    fn optional_numeric_field_can_be_set() {
        let s = Scenario::heavy_cargo();
        let s2 = set_f64(&s, "payload.pitch_inertia_kgm2", 12345.0).unwrap();
        assert_eq!(s2.payload.pitch_inertia_kgm2, Some(12345.0));
    }

    #[test]
    fn string_field_is_not_numeric() {
        let s = Scenario::heavy_cargo();
        assert!(set_f64(&s, "name", 1.0).is_err());
        let s2 = set_from_str(&s, "deployment.mode", "free").unwrap();
        assert_eq!(s2.deployment.mode, crate::scenario::DeploymentMode::Free);
    }

    #[test]
    fn dispersed_paths_of_the_issues_exist() {
        let s = Scenario::heavy_cargo();
        for p in [
            "payload.mass_kg",
            "payload.cg_factor",
            "bay.friction",
            "extraction.traction_ratio",
            "wind.gust_max_mps",
            "wind.random_max_mps",
            "solver.dt_s",
            "line.ea_n",
            "line.segments",
            "payload.angle_of_attack_deg",
        ] {
            check_numeric_path(&s, p).unwrap_or_else(|e| panic!("{p}: {e}"));
        }
    }
}
