//! Helpers shared by the campaign tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use airdrop_mc::campaign::output::{read_cells, Cell};
use airdrop_mc::campaign::CampaignSpec;
use sha2::{Digest, Sha256};

pub fn campaigns_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns")
}

/// A fresh, empty directory under the test target dir.
pub fn fresh_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    // Kept traces live beside the directory.
    let _ = std::fs::remove_dir_all(airdrop_mc::campaign::naming::traces_dir(&d));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Parse a spec whose `campaign.scenario` is resolved in `campaigns/`.
pub fn spec(text: &str) -> CampaignSpec {
    CampaignSpec::parse(text, "test spec", Some(&campaigns_dir())).unwrap_or_else(|e| panic!("{e}"))
}

/// A campaign over heavy cargo with a few dispersed inputs of different distributions, all
/// bounded inside the model's domains (an unbounded one would be refused by the probes once the
/// physics bounds its parameter, e.g. line EA by the step's stability limit).
pub fn heavy_spec_text(name: &str, runs: u64, sampler: &str, rows_per_part: u64) -> String {
    format!(
        r#"[campaign]
name = "{name}"
runs = {runs}
seed = 77
sampler = "{sampler}"
scenario = "{scen}"

[output]
rows_per_part = {rows_per_part}

[dispersion]
"extraction.traction_ratio" = {{ dist = "uniform", low = 0.1, high = 1.0 }}
"bay.friction" = {{ dist = "truncated_normal", mean = 0.08, sigma = 0.015, low = 0.05, high = 0.1 }}
"bay.static_friction" = {{ dist = "triangular", low = 0.1, mode = 0.11, high = 0.14 }}
"payload.cg_factor" = {{ dist = "choice", values = [0.45, 0.467, 0.48], weights = [1.0, 2.0, 1.0] }}
"wind.gust_max_mps" = {{ dist = "uniform", low = 0.0, high = 10.0 }}
"wind.random_max_mps" = {{ dist = "uniform", low = 0.0, high = 1.0 }}
"line.ea_n" = {{ dist = "uniform", low = 14500.0, high = 16500.0 }}
"#,
        scen = campaigns_dir().join("heavy-cargo.toml").display()
    )
}

/// All rows of every `*.parquet` in `dir` (as DuckDB's `DIR/*.parquet` sees them), sorted by
/// run_id: (column names, rows).
pub fn read_dir_table(dir: &Path) -> (Vec<String>, Vec<Vec<Cell>>) {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "parquet"))
        .collect();
    files.sort();
    // Every file is read, the zero-row manifests too: they must have the parts' schema.
    let mut names: Option<Vec<String>> = None;
    let mut rows = Vec::new();
    for f in files {
        let (n, r) = read_cells(&f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        if let Some(prev) = &names {
            assert_eq!(prev, &n, "{} has another schema", f.display());
        }
        names = Some(n);
        rows.extend(r);
    }
    let names = names.unwrap_or_default();
    let id = names.iter().position(|n| n == "run_id").unwrap_or(0);
    rows.sort_by_key(|r| match r[id] {
        Cell::I64(v) => v,
        _ => panic!("run_id is not an integer"),
    });
    (names, rows)
}

/// SHA-256 of the sorted table (names and every cell, f64 by bits).
pub fn table_hash(dir: &Path) -> (usize, String) {
    let (names, rows) = read_dir_table(dir);
    let mut h = Sha256::new();
    h.update(format!("{names:?}").as_bytes());
    for r in &rows {
        h.update(format!("{r:?}\n").as_bytes());
    }
    let hex: String = h.finalize().iter().map(|b| format!("{b:02x}")).collect();
    (rows.len(), hex)
}

/// The run_ids of the table, in order.
pub fn run_ids(dir: &Path) -> Vec<i64> {
    let (names, rows) = read_dir_table(dir);
    let id = names.iter().position(|n| n == "run_id").unwrap();
    rows.iter()
        .map(|r| match r[id] {
            Cell::I64(v) => v,
            _ => unreachable!(),
        })
        .collect()
}

/// Names of the data files in `dir`: `*.parquet` but not the zero-row manifests
/// `_manifest-*.parquet` (none if `dir` does not exist yet).
pub fn parquet_files(dir: &Path) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut v: Vec<String> = entries
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".parquet") && !n.starts_with('_'))
        .collect();
    v.sort();
    v
}

/// `airdrop ARGS...` (the binary under test); panics with its stderr unless it succeeds.
pub fn airdrop_ok(args: &[&str]) -> std::process::Output {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_airdrop"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "airdrop {args:?}: exit {:?}: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// Write `text` as `dir/spec.toml` and run it into `dir/out` quietly; returns the output
/// directory.
pub fn run_spec_text(dir: &Path, text: &str) -> PathBuf {
    run_spec_text_with(dir, text, &[])
}

/// [`run_spec_text`] with more arguments of `airdrop run` (`--set PATH=VALUE`, `--runs N`, ...).
pub fn run_spec_text_with(dir: &Path, text: &str, extra: &[&str]) -> PathBuf {
    let spec = dir.join("spec.toml");
    std::fs::write(&spec, text).unwrap();
    let out = dir.join("out");
    let mut args = vec![
        "run",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(extra);
    airdrop_ok(&args);
    out
}

/// `[dispersion]` lines making `analytic.x.0` .. `analytic.x.{d-1}` uniform on [low, high].
pub fn uniform_inputs(d: usize, low: f64, high: f64) -> String {
    (0..d)
        .map(|i| {
            format!(
                "\"analytic.x.{i}\" = {{ dist = \"uniform\", low = {low:?}, high = {high:?} }}\n"
            )
        })
        .collect()
}

/// SIGKILL `child` (a running campaign into `dir`) once `dir` holds at least `min_parts` parts;
/// panics if it finishes first or no parts appear within two minutes.
pub fn kill_once_parts_appear(child: &mut std::process::Child, dir: &Path, min_parts: usize) {
    use std::os::unix::process::ExitStatusExt;
    let t0 = std::time::Instant::now();
    while parquet_files(dir).len() < min_parts {
        assert!(
            t0.elapsed() < std::time::Duration::from_secs(120),
            "no parts appeared"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "finished before the kill"
        );
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL on Unix
    assert_eq!(child.wait().unwrap().signal(), Some(9), "killed by SIGKILL");
}

/// The (first) manifest of `dir`, parsed.
pub fn read_manifest(dir: &Path) -> serde_json::Value {
    let m = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with(airdrop_mc::campaign::naming::MANIFEST_PREFIX)
        })
        .expect("a manifest");
    airdrop_mc::campaign::manifest::read_manifest(&m).unwrap()
}
