//! The file-metadata keys: docs/campaigns.md carries the table generated from
//! `file_metadata::ALL`, the docs name no key outside it, and every key a campaign, a kept
//! trace and a merged file really carry is in it.

mod campaign_common;
use campaign_common::*;

use airdrop_mc::file_metadata::{markdown_table, ALL};
use std::collections::BTreeSet;
use std::path::Path;

fn known() -> BTreeSet<&'static str> {
    ALL.iter().map(|k| k.key).collect()
}

#[test]
fn docs_carry_the_generated_key_table() {
    let doc =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/campaigns.md")).unwrap();
    let table = markdown_table();
    assert!(
        doc.contains(&table),
        "docs/campaigns.md must contain the generated file-metadata table:\n{table}"
    );
}

/// Every `airdrop.<key>` the docs and the README mention is a key of the table, so the docs cannot describe a key the program does not write.
#[test]
fn docs_name_no_key_outside_the_table() {
    let known = known();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<_> = std::fs::read_dir(root.join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    files.push(root.join("README.md"));
    let mut unknown = Vec::new();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        for (i, _) in text.match_indices("airdrop.") {
            let key: String = text[i..]
                .chars()
                .take_while(|c| {
                    c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_' || *c == '.'
                })
                .collect();
            let key = key.trim_end_matches('.');
            // A key is `airdrop.` and one snake_case word (`airdrop.x.y` would be a file name).
            let word = &key["airdrop.".len()..];
            if word.is_empty() || word.contains('.') {
                continue;
            }
            if !known.contains(key) {
                unknown.push(format!("{}: {key}", f.display()));
            }
        }
    }
    assert!(
        unknown.is_empty(),
        "keys in the docs but not in file_metadata::ALL: {unknown:?}"
    );
}

fn footer_keys(path: &Path) -> Vec<String> {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    let r = SerializedFileReader::new(std::fs::File::open(path).unwrap()).unwrap();
    r.metadata()
        .file_metadata()
        .key_value_metadata()
        .map(|kv| kv.iter().map(|k| k.key.clone()).collect())
        .unwrap_or_default()
}

#[test]
fn every_key_written_is_in_the_table() {
    let known = known();
    let dir = fresh_dir("file-metadata-keys");
    let spec = format!(
        r#"
[campaign]
name = "keys"
seed = 3
sampler = "saltelli"
base_points = 4
scenario = {:?}

[output]
keep_traces = true

[dispersion]
"extraction.traction_ratio" = {{ dist = "uniform", low = 0.8, high = 1.2 }}
"bay.friction" = {{ dist = "uniform", low = 0.05, high = 0.1 }}
"#,
        Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns/heavy-cargo.toml")
    );
    let out = run_spec_text(&dir, &spec);
    let merged = dir.join("merged.parquet");
    airdrop_ok(&[
        "merge",
        out.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    let sens = dir.join("sens.parquet");
    airdrop_ok(&[
        "sensitivity",
        out.to_str().unwrap(),
        "--out",
        sens.to_str().unwrap(),
    ]);
    let mut files = vec![merged, sens];
    for e in std::fs::read_dir(&out).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "parquet") {
            files.push(p);
        }
    }
    let traces = out.with_file_name("out.traces");
    for e in std::fs::read_dir(&traces).unwrap() {
        files.push(e.unwrap().path());
    }
    let mut seen = BTreeSet::new();
    for f in &files {
        for k in footer_keys(f) {
            if k == "ARROW:schema" {
                continue;
            }
            assert!(
                known.contains(k.as_str()),
                "{} carries {k}, not in the table",
                f.display()
            );
            seen.insert(k);
        }
    }
    // The campaign, its traces, its merge and its analysis between them carry every key but the
    // rerun trace's (same keys as a kept trace) and the ones other samplers write.
    assert!(seen.len() >= 20, "only {} keys seen: {seen:?}", seen.len());
}
