//! `airdrop report DIR --out report.html` on a real 300-run default campaign: one
//! self-contained file (no network reference), the campaign's identity, counts by status, the
//! event probabilities with their Wilson intervals, the summary, and every chart `plot` draws
//! embedded. The browser check (chromium) is `scripts/report-check.sh` in `.ci/run`.

use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_airdrop");

fn run(args: &[&str], dir: &Path) -> std::process::Output {
    Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

#[test]
fn report_is_self_contained_and_holds_every_chart() {
    let dir = std::env::temp_dir().join(format!("airdrop-report-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let campaigns = Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns");
    for f in ["heavy-cargo-dispersion.toml", "heavy-cargo.toml"] {
        std::fs::copy(campaigns.join(f), dir.join(f)).unwrap();
    }
    let spec = dir.join("heavy-cargo-dispersion.toml");
    let text = std::fs::read_to_string(&spec).unwrap();
    std::fs::write(&spec, text.replace("runs = 3700", "runs = 300")).unwrap();
    assert!(run(
        &[
            "run",
            "heavy-cargo-dispersion.toml",
            "--out",
            "hc",
            "--quiet"
        ],
        &dir
    )
    .status
    .success());
    let out = run(&["report", "hc", "--out", "report.html"], &dir);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    // No network: no http(s) source, link or stylesheet.
    for bad in ["src=\"http", "href=\"http", "<link", "@import"] {
        assert!(!html.contains(bad), "refers to the network: {bad}");
    }
    // Identity, status counts, events with intervals.
    for want in [
        "heavy-cargo-dispersion",
        "20231905",
        "lhs",
        "<td class=\"l\">no_exit</td><td>2</td>",
        "<td class=\"l\">ok</td><td>298</td>",
        "line sail (line_sail)</td><td>0</td><td>298</td><td>0.0000</td><td>[0.0000, 0.0127]",
        "95 % interval of the mean",
        "all 298 runs: 1.323 m",
    ] {
        assert!(html.contains(want), "missing {want}");
    }
    // Every chart `plot` draws of the same directory is embedded, as an SVG data URI.
    let plots = run(&["plot", "hc", "--out", "charts"], &dir);
    let names: Vec<String> = String::from_utf8_lossy(&plots.stdout)
        .lines()
        .map(|l| {
            Path::new(l)
                .file_stem()
                .unwrap()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    assert!(names.len() > 15);
    for n in &names {
        assert!(
            html.contains(&format!(
                "<figure id=\"{n}\"><img class=\"chart\" alt=\"{n}\""
            )),
            "chart {n} missing"
        );
    }
    assert_eq!(
        html.matches("src=\"data:image/svg+xml;base64,").count(),
        names.len()
    );
    // A directory without parts is refused with exit code 2, nothing written.
    std::fs::create_dir_all(dir.join("empty")).unwrap();
    let out = run(&["report", "empty", "--out", "empty.html"], &dir);
    assert_eq!(out.status.code(), Some(2));
    assert!(!dir.join("empty.html").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
