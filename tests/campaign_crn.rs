//! Common random numbers: under the `random` and `lhs` samplers a run's value of a dispersed
//! input depends on (campaign seed, runs, run_id, that input's path) alone. Adding, removing or
//! reordering other `[dispersion]` entries leaves every other input of every run bit-identical,
//! so two campaigns that differ by one entry are paired run by run.
//!
//! What holds for the other designs (docs/campaigns.md): under `sobol` an input's dimension is
//! its rank in path order, so entries whose paths sort after it do not move it; under `grid` a
//! `fixed` entry is an axis of length 1 and moves nothing.

mod campaign_common;

use std::collections::BTreeMap;

use campaign_common::*;

const EXTRA_FIXED: &str = r#""wind.gust_band_top_m" = { dist = "fixed", value = 1200.0 }"#;
/// Sorts first among the paths (before `bay.static_friction`).
const EXTRA_FIRST: &str = r#""bay.restitution" = { dist = "uniform", low = 0.0, high = 0.2 }"#;
/// Sorts between `bay.*` and `extraction.*`.
const EXTRA_MIDDLE: &str =
    r#""environment.airspeed_kmh" = { dist = "uniform", low = 300.0, high = 340.0 }"#;

/// The campaign text with its `[dispersion]` lines edited by `edit`.
fn edited(text: &str, edit: impl Fn(Vec<String>) -> Vec<String>) -> String {
    let (head, disp) = text.split_once("[dispersion]\n").unwrap();
    let lines: Vec<String> = disp
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(String::from)
        .collect();
    format!("{head}[dispersion]\n{}\n", edit(lines).join("\n"))
}

/// The variants of a campaign: entries added (fixed, dispersed first and in the middle of the
/// path order), removed (the first and a middle one) and reordered.
fn variants(text: &str) -> Vec<(&'static str, String)> {
    let add = |extra: &'static str| {
        move |mut l: Vec<String>| {
            l.push(extra.to_string());
            l
        }
    };
    let remove = |path: &'static str| {
        move |l: Vec<String>| {
            let key = format!("\"{path}\"");
            assert!(l.iter().any(|x| x.starts_with(&key)), "{path} is dispersed");
            l.into_iter().filter(|x| !x.starts_with(&key)).collect()
        }
    };
    vec![
        ("add a fixed entry", edited(text, add(EXTRA_FIXED))),
        ("add an entry sorting first", edited(text, add(EXTRA_FIRST))),
        (
            "add an entry in the middle",
            edited(text, add(EXTRA_MIDDLE)),
        ),
        (
            "remove the first entry",
            edited(text, remove("bay.friction")),
        ),
        ("remove a middle entry", edited(text, remove("line.ea_n"))),
        (
            "reorder the entries",
            edited(text, |mut l| {
                l.reverse();
                l.rotate_left(2);
                l
            }),
        ),
        (
            "add, remove and reorder",
            edited(text, |mut l| {
                l.retain(|x| !x.starts_with("\"payload.cg_factor\""));
                l.insert(0, EXTRA_MIDDLE.to_string());
                l.push(EXTRA_FIRST.to_string());
                l.reverse();
                l
            }),
        ),
    ]
}

/// Every run's inputs by path, as bits.
fn draws(text: &str) -> Vec<BTreeMap<String, u64>> {
    let s = spec(text);
    let sampler = s.sampler();
    let mut x = Vec::new();
    (0..s.runs)
        .map(|id| {
            sampler.inputs(id, &mut x);
            s.dims
                .iter()
                .zip(&x)
                .map(|(d, v)| (d.path.clone(), v.to_bits()))
                .collect()
        })
        .collect()
}

/// The inputs of every run that both campaigns disperse are bit-identical; returns how many
/// (run, input) pairs were compared.
fn assert_shared_inputs_identical(tag: &str, a: &str, b: &str) -> usize {
    let (da, db) = (draws(a), draws(b));
    assert_eq!(da.len(), db.len(), "{tag}: run counts");
    let mut compared = 0;
    for (id, (ra, rb)) in da.iter().zip(&db).enumerate() {
        for (path, bits) in ra {
            if let Some(other) = rb.get(path) {
                assert_eq!(
                    bits,
                    other,
                    "{tag}: run {id} input {path}: {} then {}",
                    f64::from_bits(*bits),
                    f64::from_bits(*other)
                );
                compared += 1;
            }
        }
    }
    compared
}

#[test]
fn random_and_lhs_inputs_do_not_depend_on_the_other_entries() {
    for sampler in ["random", "lhs"] {
        let base = heavy_spec_text("crn", 300, sampler, 64);
        for (what, text) in variants(&base) {
            let tag = format!("{sampler}: {what}");
            let n = assert_shared_inputs_identical(&tag, &base, &text);
            // At least 5 of the 7 inputs are shared by every variant.
            assert!(n >= 5 * 300, "{tag}: only {n} inputs compared");
        }
    }
}

/// The default campaign (LHS, its own run count) with a `fixed` entry added and an input
/// removed: the other inputs of all 3700 runs stay.
#[test]
fn default_campaign_inputs_stay_when_entries_change() {
    let text = std::fs::read_to_string(campaigns_dir().join("heavy-cargo-dispersion.toml"))
        .unwrap()
        .replace(
            "scenario = \"heavy-cargo.toml\"",
            &format!(
                "scenario = {:?}",
                campaigns_dir()
                    .join("heavy-cargo.toml")
                    .display()
                    .to_string()
            ),
        );
    let without_fixed = text
        .lines()
        .filter(|l| !l.starts_with("\"wind.gust_band_top_m\""))
        .collect::<Vec<_>>()
        .join("\n");
    let without_ea = text
        .lines()
        .filter(|l| !l.starts_with("\"line.ea_n\""))
        .collect::<Vec<_>>()
        .join("\n");
    assert_ne!(without_fixed, text);
    assert_ne!(without_ea, text);
    let n = assert_shared_inputs_identical("default: fixed removed", &text, &without_fixed);
    assert_eq!(n, 3700 * 8);
    let n = assert_shared_inputs_identical("default: line.ea_n removed", &text, &without_ea);
    assert_eq!(n, 3700 * 8);
}

/// Two campaigns that differ in their seed share no continuous draw: the pairing is by seed too
/// (`payload.cg_factor`, a choice of three values, is left out: equal picks are common).
#[test]
fn another_seed_moves_every_input() {
    let base = heavy_spec_text("crn", 50, "random", 64);
    let other = base.replace("seed = 77", "seed = 78");
    let (da, db) = (draws(&base), draws(&other));
    for (ra, rb) in da.iter().zip(&db) {
        for (path, bits) in ra.iter().filter(|(p, _)| *p != "payload.cg_factor") {
            assert_ne!(bits, &rb[path], "{path}");
        }
    }
}

/// Sobol: removing the entry whose path sorts last leaves the others alone (their dimensions are
/// unchanged).
/// Grid: a `fixed` entry (an axis of length 1) leaves every run's point alone.
#[test]
fn sobol_and_grid_keep_what_the_docs_promise() {
    let base = heavy_spec_text("crn", 256, "sobol", 64);
    let n = assert_shared_inputs_identical(
        "sobol: entry sorting last removed",
        &base,
        &edited(&base, |l| {
            l.into_iter()
                .filter(|x| !x.starts_with("\"wind.random_max_mps\""))
                .collect()
        }),
    );
    assert_eq!(n, 256 * 6);
    let grid = format!(
        r#"[campaign]
name = "crn-grid"
runs = 12
seed = 1
sampler = "grid"
scenario = {:?}

[dispersion]
"extraction.traction_ratio" = {{ dist = "linspace", start = 0.2, stop = 1.0, num = 4 }}
"payload.cg_factor" = {{ dist = "choice", values = [0.45, 0.467, 0.48] }}
"#,
        campaigns_dir()
            .join("heavy-cargo.toml")
            .display()
            .to_string()
    );
    let with_fixed = edited(&grid, |mut l| {
        l.insert(
            0,
            r#""bay.restitution" = { dist = "fixed", value = 0.1 }"#.into(),
        );
        l
    });
    let n = assert_shared_inputs_identical("grid: fixed added", &grid, &with_fixed);
    assert_eq!(n, 12 * 2);
}

/// End to end: the Parquet input columns of two small campaigns that differ by one added entry
/// hold the same values, run by run.
#[test]
fn campaign_rows_keep_their_inputs_when_an_entry_is_added() {
    let base = heavy_spec_text("crn-rows", 12, "lhs", 64);
    let more = edited(&base, |mut l| {
        l.push(EXTRA_MIDDLE.to_string());
        l
    });
    let (na, ra) = read_dir_table(&run_spec_text(&fresh_dir("crn-rows-a"), &base));
    let (nb, rb) = read_dir_table(&run_spec_text(&fresh_dir("crn-rows-b"), &more));
    let s = spec(&base);
    assert_eq!(ra.len(), 12);
    for d in &s.dims {
        let ja = na.iter().position(|n| *n == d.column).unwrap();
        let jb = nb.iter().position(|n| *n == d.column).unwrap();
        for (a, b) in ra.iter().zip(&rb) {
            assert_eq!(
                format!("{:?}", a[ja]),
                format!("{:?}", b[jb]),
                "{}",
                d.column
            );
        }
    }
    assert!(nb.iter().any(|n| n == "environment_airspeed_kmh"));
}
