//! Golden outputs: the results of the shipped scenarios and campaigns, recorded in
//! `tests/fixtures/golden.json`, must not move by a bit unless a change means them to.
//!
//! - `simulate --json` of each shipped scenario at several traction ratios, angles of attack and
//!   winds: every recorded key must print the same value (keys added later are ignored).
//! - A campaign of each shipped spec (the heavy-cargo default cut to 500 runs, the missile and
//!   sweep designs whole): one SHA-256 per recorded column over its cells sorted by run_id
//!   (columns added later are ignored; a recorded column that disappears fails).
//!
//! A change that moves results on purpose regenerates the fixture with
//! `AIRDROP_GOLDEN_WRITE=1 cargo test --release --test golden` and says in its commit message
//! what moved, why and by how much.

mod campaign_common;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use airdrop_mc::campaign::output::Cell;
use campaign_common::*;
use serde_json::{json, Value};
use sha2::{Digest, Sha256};

const BIN: &str = env!("CARGO_BIN_EXE_airdrop");

/// The default campaign's kind of wind (gust on its plateau, a cross direction, random wind).
const WINDY: [&str; 4] = [
    "wind.gust_max_mps=6",
    "wind.gust_band_top_m=1200",
    "wind.gust_direction_deg=40",
    "wind.random_max_mps=0.8",
];

struct SimCase {
    name: String,
    scenario: Option<&'static str>,
    sets: Vec<String>,
    seed: u64,
}

fn sim_cases() -> Vec<SimCase> {
    let mut v = Vec::new();
    for k in ["0.1", "0.2", "0.6", "1.0", "1.5", "2.5", "4.0"] {
        v.push(SimCase {
            name: format!("heavy-cargo K={k}"),
            scenario: None,
            sets: vec![format!("extraction.traction_ratio={k}")],
            seed: 0,
        });
    }
    for k in ["0.3", "0.6"] {
        let mut sets = vec![format!("extraction.traction_ratio={k}")];
        sets.extend(WINDY.iter().map(|s| s.to_string()));
        v.push(SimCase {
            name: format!("heavy-cargo windy K={k}"),
            scenario: None,
            sets,
            seed: 7,
        });
    }
    for aoa in ["0", "10", "20", "30"] {
        v.push(SimCase {
            name: format!("missile aoa={aoa}"),
            scenario: Some("missile-line-sail.toml"),
            sets: vec![format!("payload.angle_of_attack_deg={aoa}")],
            seed: 0,
        });
    }
    v.push(SimCase {
        name: "missile windy aoa=20".into(),
        scenario: Some("missile-line-sail.toml"),
        sets: vec![
            "wind.gust_max_mps=6".into(),
            "wind.gust_band_top_m=2000".into(),
            "wind.gust_direction_deg=40".into(),
            "wind.random_max_mps=0.8".into(),
        ],
        seed: 3,
    });
    v
}

fn simulate(c: &SimCase) -> BTreeMap<String, Value> {
    let mut cmd = Command::new(BIN);
    cmd.arg("simulate");
    if let Some(s) = c.scenario {
        cmd.arg(campaigns_dir().join(s));
    }
    for s in &c.sets {
        cmd.args(["--set", s]);
    }
    cmd.args(["--seed", &c.seed.to_string(), "--json"]);
    let o = cmd.output().unwrap();
    assert!(
        o.status.success(),
        "{}: {}",
        c.name,
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{}: {e}", c.name))
}

struct CampaignCase {
    file: &'static str,
    runs: Option<u64>,
}

const CAMPAIGNS: [CampaignCase; 3] = [
    CampaignCase {
        file: "heavy-cargo-dispersion.toml",
        runs: Some(500),
    },
    CampaignCase {
        file: "missile-line-sail-dispersion.toml",
        runs: None,
    },
    CampaignCase {
        file: "traction-sweep.toml",
        runs: None,
    },
];

/// The shipped spec with its scenario path made absolute, its run count cut to `runs`, and no
/// traces kept (the table is what is compared).
fn campaign_text(c: &CampaignCase) -> String {
    let text = std::fs::read_to_string(campaigns_dir().join(c.file)).unwrap();
    text.lines()
        .map(|l| {
            let key = l.split('=').next().unwrap_or("").trim();
            match key {
                "scenario" => {
                    let rel = l.split('"').nth(1).unwrap();
                    format!(
                        "scenario = {:?}",
                        campaigns_dir().join(rel).display().to_string()
                    )
                }
                "runs" if c.runs.is_some() => format!("runs = {}", c.runs.unwrap()),
                "keep_traces" | "trace_every_steps" => String::new(),
                _ => l.to_string(),
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Row count, and column name -> SHA-256 of its cells in run_id order.
type ColumnHashes = (usize, BTreeMap<String, String>);

fn column_hashes(dir: &Path) -> ColumnHashes {
    let (names, rows) = read_dir_table(dir);
    let mut out = BTreeMap::new();
    for (j, name) in names.iter().enumerate() {
        let mut h = Sha256::new();
        for r in &rows {
            let cell: &Cell = &r[j];
            h.update(format!("{cell:?}\n").as_bytes());
        }
        let hex: String = h.finalize().iter().map(|b| format!("{b:02x}")).collect();
        out.insert(name.clone(), hex);
    }
    (rows.len(), out)
}

fn run_campaign(c: &CampaignCase) -> ColumnHashes {
    let dir = fresh_dir(&format!("golden-{}", c.file));
    column_hashes(&run_spec_text(&dir, &campaign_text(c)))
}

fn fixture_path() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/golden.json")
}

#[test]
fn shipped_results_match_the_golden_record() {
    let sims: Vec<(String, BTreeMap<String, Value>)> = sim_cases()
        .iter()
        .map(|c| (c.name.clone(), simulate(c)))
        .collect();
    let camps: Vec<(&str, ColumnHashes)> = CAMPAIGNS
        .iter()
        .map(|c| (c.file, run_campaign(c)))
        .collect();

    if std::env::var_os("AIRDROP_GOLDEN_WRITE").is_some() {
        let rec = json!({
            "simulate": sims.iter().map(|(n, s)| (n.clone(), json!(s))).collect::<BTreeMap<_, _>>(),
            "campaigns": camps.iter().map(|(f, (rows, cols))| {
                (f.to_string(), json!({ "rows": rows, "columns": cols }))
            }).collect::<BTreeMap<_, _>>(),
        });
        std::fs::write(
            fixture_path(),
            serde_json::to_string_pretty(&rec).unwrap() + "\n",
        )
        .unwrap();
        return;
    }

    let rec: Value = serde_json::from_str(
        &std::fs::read_to_string(fixture_path()).expect("tests/fixtures/golden.json"),
    )
    .unwrap();
    let mut moved = Vec::new();
    for (name, got) in &sims {
        let want = rec["simulate"][name]
            .as_object()
            .unwrap_or_else(|| panic!("no golden record for {name}"));
        for (key, w) in want {
            match got.get(key) {
                Some(g) if g == w => {}
                g => moved.push(format!("simulate {name}: {key} recorded {w}, now {g:?}")),
            }
        }
    }
    for (file, (rows, cols)) in &camps {
        let want = &rec["campaigns"][*file];
        assert_eq!(
            want["rows"].as_u64(),
            Some(*rows as u64),
            "{file}: row count"
        );
        for (col, w) in want["columns"].as_object().unwrap() {
            match cols.get(col) {
                Some(g) if g == w.as_str().unwrap() => {}
                Some(_) => moved.push(format!("campaign {file}: column {col} changed")),
                None => moved.push(format!("campaign {file}: column {col} is gone")),
            }
        }
    }
    assert!(moved.is_empty(), "results moved:\n{}", moved.join("\n"));
}
