//! The run count from the command line and campaigns that grow: `--runs N` and `--set PATH=VALUE`
//! recorded in the metadata; random and Sobol campaigns extended with `--resume --runs 2N` keep
//! their first N rows bit for bit and equal a 2N campaign run from the start; LHS and grid refuse.

mod campaign_common;

use std::path::Path;
use std::process::Command;

use airdrop_mc::campaign::output::read_metadata;
use airdrop_mc::campaign::spec::Overrides;
use airdrop_mc::campaign::{run_campaign, CampaignSpec, Options, Physics};
use airdrop_mc::error::Error;
use campaign_common::*;

const BIN: &str = env!("CARGO_BIN_EXE_airdrop");

fn with_runs(text: &str, runs: u64) -> CampaignSpec {
    CampaignSpec::parse_with(
        text,
        "test spec",
        Some(&campaigns_dir()),
        &Overrides {
            runs: Some(runs),
            set: Vec::new(),
        },
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

fn run(spec: &CampaignSpec, dir: &Path, resume: bool) -> Result<(), Error> {
    let mut o = Options::new(dir);
    o.threads = Some(2);
    o.resume = resume;
    run_campaign(spec, &o, &Physics).map(|_| ())
}

#[test]
fn random_and_sobol_campaigns_grow_bit_identically() {
    for sampler in ["random", "sobol"] {
        let text = heavy_spec_text(&format!("grow-{sampler}"), 16, sampler, 7);
        let grown = fresh_dir(&format!("grow-{sampler}-grown"));
        run(&with_runs(&text, 16), &grown, false).unwrap();
        let (names, first) = read_dir_table(&grown);
        let files_before = parquet_files(&grown);
        let bytes_before: Vec<Vec<u8>> = files_before
            .iter()
            .map(|f| std::fs::read(grown.join(f)).unwrap())
            .collect();
        // Without --resume the larger count is refused (the directory holds part of it).
        let e = run(&with_runs(&text, 32), &grown, false).unwrap_err();
        assert!(e.to_string().contains("--resume"), "{e}");
        run(&with_runs(&text, 32), &grown, true).unwrap();
        // The first parts are untouched, byte for byte; the new rows are run_ids 16..32.
        for (f, b) in files_before.iter().zip(&bytes_before) {
            assert_eq!(
                &std::fs::read(grown.join(f)).unwrap(),
                b,
                "{sampler}: {f} changed"
            );
        }
        let (names2, all) = read_dir_table(&grown);
        assert_eq!(names, names2);
        assert_eq!(&all[..16], &first[..], "{sampler}: the first rows moved");
        assert_eq!(run_ids(&grown), (0..32).collect::<Vec<i64>>());
        // The whole equals a 32-run campaign from the start.
        let fresh = fresh_dir(&format!("grow-{sampler}-fresh"));
        run(&with_runs(&text, 32), &fresh, false).unwrap();
        assert_eq!(table_hash(&grown), table_hash(&fresh), "{sampler}");
        // Shrinking is refused.
        let e = run(&with_runs(&text, 20), &grown, true).unwrap_err();
        assert!(e.to_string().contains("does not shrink"), "{e}");
        // status sees the grown count.
        let o = Command::new(BIN)
            .args(["status", grown.to_str().unwrap(), "--json"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(j["runs"], 32);
        assert_eq!(j["complete"], true);
    }
}

#[test]
fn lhs_and_grid_refuse_to_grow_saying_why() {
    let text = heavy_spec_text("grow-lhs", 8, "lhs", 8);
    let dir = fresh_dir("grow-lhs");
    run(&with_runs(&text, 8), &dir, false).unwrap();
    let e = run(&with_runs(&text, 16), &dir, true).unwrap_err();
    assert!(matches!(e, Error::Input(_)), "{e:?}");
    let msg = e.to_string();
    assert!(msg.contains("with 8 runs, not 16"), "{msg}");
    assert!(msg.contains("LHS campaign cannot grow"), "{msg}");
    // A grid's count is its axes' product: --runs other than that is refused at load.
    let grid = "[campaign]\nname = \"g\"\nseed = 1\nsampler = \"grid\"\nscenario = \"heavy-cargo.toml\"\n\
                [dispersion]\n\"extraction.traction_ratio\" = { dist = \"linspace\", start = 0.5, stop = 1.0, num = 3 }\n";
    let e = CampaignSpec::parse_with(
        grid,
        "t",
        Some(&campaigns_dir()),
        &Overrides {
            runs: Some(6),
            set: Vec::new(),
        },
    )
    .unwrap_err();
    assert!(e.rule.contains("exactly the product"), "{e}");
    assert!(with_runs(&text, 8).why_not_grow().is_some());
    assert!(with_runs(grid, 3).why_not_grow().unwrap().contains("grid"));
}

#[test]
fn runs_and_set_from_the_command_line_are_recorded() {
    let base = fresh_dir("grow-cli");
    let spec = base.join("spec.toml");
    std::fs::write(&spec, heavy_spec_text("grow-cli", 50, "random", 100)).unwrap();
    let out = base.join("out");
    let o = Command::new(BIN)
        .args([
            "run",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--runs",
            "3",
            "--set",
            "environment.airspeed_kmh=300",
            "--quiet",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(run_ids(&out), vec![0, 1, 2]);
    let f = out.join(&parquet_files(&out)[0]);
    let md = read_metadata(&f).unwrap();
    assert_eq!(md["airdrop.runs"], "3");
    let ov: Overrides = serde_json::from_str(&md["airdrop.overrides"]).unwrap();
    assert_eq!(ov.runs, Some(3));
    assert_eq!(ov.set, vec!["environment.airspeed_kmh=300".to_string()]);
    assert!(md["airdrop.base_scenario"].contains("airspeed_kmh = 300.0"));
    // The set value is part of what was run: rerun reproduces the row from the metadata.
    let o = Command::new(BIN)
        .args(["rerun", out.to_str().unwrap(), "1"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // --set campaign.runs=N is --runs N.
    let out2 = base.join("out2");
    let o = Command::new(BIN)
        .args([
            "run",
            spec.to_str().unwrap(),
            "--out",
            out2.to_str().unwrap(),
            "--set",
            "campaign.runs=2",
            "--quiet",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(run_ids(&out2), vec![0, 1]);
    // Refusals: exit 2 naming the path, the value and the rule; nothing written.
    for (args, needle) in [
        (
            vec!["--set", "bay.friction=0.2"],
            "is dispersed by this campaign",
        ),
        (vec!["--set", "bay.frictoin=0.2"], "bay.frictoin"),
        (vec!["--set", "campaign.seed=3"], "only campaign.runs"),
        (vec!["--runs", "0"], "campaign.runs"),
        (
            vec!["--runs", "3", "--set", "campaign.runs=4"],
            "contradicts --runs",
        ),
    ] {
        let bad = base.join("bad");
        let mut full = vec![
            "run",
            spec.to_str().unwrap(),
            "--out",
            bad.to_str().unwrap(),
        ];
        full.extend(args.iter().copied());
        let o = Command::new(BIN).args(&full).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!bad.exists(), "{args:?} wrote something");
    }
}
