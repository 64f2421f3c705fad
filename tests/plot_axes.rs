//! The charts of real engine runs checked on the axes they computed (`plot::frame`): every
//! numeric axis shows at least three distinct tick labels, probability axes lie within [0, 1],
//! no fixed input is an axis, the data fill most of each axis; and one test per defect an
//! analyst found, named after it.
//!
//! The inputs are made here with the built binary: the default campaign cut to 300 runs, the
//! traction sweep with its traces, the missile dispersion, and one traced run of each shipped
//! scenario.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use airdrop_mc::error::Error;
use airdrop_mc::outcome::RunStatus;
use airdrop_mc::plot::campaign::split_inputs;
use airdrop_mc::plot::data::Table;
use airdrop_mc::plot::frame::{problems, Panel};
use airdrop_mc::plot::outcome::{outcomes, Outcome};
use airdrop_mc::plot::{self, panels_of, Format, PlotOptions};

const BIN: &str = env!("CARGO_BIN_EXE_airdrop");

fn run(args: &[&str], dir: &Path) {
    let out = Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The engine's outputs, made once per test process.
fn data() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("airdrop-plot-axes-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let campaigns = Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns");
        for f in std::fs::read_dir(&campaigns).unwrap() {
            let p = f.unwrap().path();
            std::fs::copy(&p, dir.join(p.file_name().unwrap())).unwrap();
        }
        let spec = dir.join("heavy-cargo-dispersion.toml");
        let text = std::fs::read_to_string(&spec).unwrap();
        assert!(text.contains("runs = 3700"));
        std::fs::write(&spec, text.replace("runs = 3700", "runs = 300")).unwrap();
        run(
            &[
                "run",
                "heavy-cargo-dispersion.toml",
                "--out",
                "hc300",
                "--quiet",
            ],
            &dir,
        );
        run(
            &["run", "traction-sweep.toml", "--out", "sweep", "--quiet"],
            &dir,
        );
        run(
            &[
                "run",
                "missile-line-sail-dispersion.toml",
                "--out",
                "ms",
                "--quiet",
            ],
            &dir,
        );
        run(
            &[
                "simulate",
                "--set",
                "extraction.traction_ratio=1.5",
                "--trace",
                "hc.parquet",
                "--trace-every",
                "5",
            ],
            &dir,
        );
        run(
            &[
                "simulate",
                "missile-line-sail.toml",
                "--trace",
                "ms.parquet",
                "--trace-every",
                "20",
            ],
            &dir,
        );
        dir
    })
}

fn table(dir: &Path) -> Table {
    let mut parts: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "parquet"))
        .collect();
    parts.sort();
    Table::concat(parts.iter().map(|p| Table::read(p).unwrap()).collect())
}

/// Every chart of `input` with the panels it drew.
fn charts(input: &str) -> Vec<(String, Vec<Panel>)> {
    let opts = PlotOptions::default();
    let plan = plot::plan(&data().join(input), &opts).unwrap();
    plan.charts
        .iter()
        .map(|c| (c.name(), panels_of(c.as_ref(), &opts).unwrap()))
        .collect()
}

fn chart(input: &str, name: &str) -> Vec<Panel> {
    charts(input)
        .into_iter()
        .find(|c| c.0 == name)
        .unwrap_or_else(|| panic!("{input} has no chart {name}"))
        .1
}

#[test]
fn every_chart_of_real_runs_passes_the_axis_checks() {
    let mut failures = Vec::new();
    let mut count = 0;
    for input in ["hc300", "sweep", "ms", "hc.parquet", "ms.parquet"] {
        let fixed = if input.ends_with(".parquet") {
            Vec::new()
        } else {
            split_inputs(&table(&data().join(input))).1
        };
        for (name, panels) in charts(input) {
            count += 1;
            if panels.is_empty() {
                failures.push(format!("{input}/{name}: no panel recorded"));
            }
            for p in &panels {
                failures.extend(
                    problems(p, &fixed)
                        .into_iter()
                        .map(|e| format!("{input}/{name}: {e}")),
                );
            }
        }
    }
    assert!(count >= 60, "only {count} charts");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn hist_danger_clearance_constant_output_gets_a_note() {
    let plan = plot::plan(&data().join("hc300"), &PlotOptions::default()).unwrap();
    assert!(!plan
        .charts
        .iter()
        .any(|c| c.name().contains("danger_clearance")));
    assert!(
        plan.skipped
            .iter()
            .any(|s| s.starts_with("hist_danger_clearance_m")
                && s.ends_with("all 298 runs: 1.323 m")),
        "{:?}",
        plan.skipped
    );
}

#[test]
fn line_sail_vs_wind_gust_band_top_fixed_input_is_never_an_axis() {
    let t = table(&data().join("hc300"));
    let (varying, fixed) = split_inputs(&t);
    assert_eq!(fixed, ["wind_gust_band_top_m"]);
    assert!(varying.contains(&"extraction_traction_ratio".to_string()));
    let plan = plot::plan(&data().join("hc300"), &PlotOptions::default()).unwrap();
    assert!(!plan
        .charts
        .iter()
        .any(|c| c.name().contains("gust_band_top")));
    // Asked for by name, it is refused (exit code 2), not drawn.
    let opts = PlotOptions {
        sail_inputs: vec!["wind_gust_band_top_m".into()],
        ..PlotOptions::default()
    };
    match plot::plan(&data().join("hc300"), &opts) {
        Err(Error::Input(e)) => assert!(e.to_string().contains("fixed input")),
        other => panic!("not refused: {:?}", other.map(|p| p.skipped)),
    }
}

#[test]
fn probability_charts_axis_within_zero_one_and_counts_apart_from_the_caps() {
    // The missile campaign sails in most bins: the intervals reach p = 1.
    let panels = chart("ms", "line_sail_vs_payload_angle_of_attack_deg");
    assert_eq!(
        panels.len(),
        1,
        "the run counts are not written inside the plotting area"
    );
    let y = &panels[0].y;
    assert!(y.probability);
    assert_eq!(y.range, (0.0, 1.0));
    // Every "n=" label lies below the plotting area, where no interval cap can be.
    let text = svg("ms", "line_sail_vs_payload_angle_of_attack_deg");
    let bottom = panels[0].origin.1 + panels[0].pixels.1 as i32;
    let mut labels = 0;
    for element in text.split("<text").skip(1) {
        let (tag, body) = element.split_once('>').unwrap();
        if !body.trim_start().starts_with("n=") {
            continue;
        }
        let y: f64 = tag
            .split(" y=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(
            y > f64::from(bottom),
            "n= label at y = {y} inside the plot (bottom {bottom})"
        );
        labels += 1;
    }
    assert_eq!(labels, 8, "one run count per bin");
    // No line sail in the default campaign: the axis is cut to the intervals, still from 0.
    let y = &chart("hc300", "line_sail_vs_extraction_traction_ratio")[0].y;
    assert!(y.range.0 == 0.0 && y.range.1 <= 0.2, "{:?}", y.range);
}

#[test]
fn default_scatter_takes_the_strongest_input_not_the_first() {
    let names: Vec<String> = charts("hc300").into_iter().map(|c| c.0).collect();
    assert!(
        names.contains(&"scatter_max_pitch_deg_vs_extraction_traction_ratio".to_string()),
        "{names:?}"
    );
    assert!(!names
        .iter()
        .any(|n| n.starts_with("scatter_") && n.ends_with("_vs_bay_friction")));
}

#[test]
fn no_exit_runs_are_labelled_by_their_status() {
    let o = outcomes(&table(&data().join("hc300")));
    let o = o.unwrap();
    assert_eq!(
        o.iter()
            .filter(|s| **s == Outcome::Not(RunStatus::NoExit))
            .count(),
        2
    );
    assert!(!o.contains(&Outcome::Unknown));
}

/// Render `input`'s charts as SVG and return the text of `name`.
fn svg(input: &str, name: &str) -> String {
    let out = data().join(format!("svg-{input}"));
    let opts = PlotOptions {
        format: Format::Svg,
        ..PlotOptions::default()
    };
    plot::plot(&data().join(input), &out, &opts).unwrap();
    std::fs::read_to_string(out.join(format!("{name}.svg"))).unwrap()
}

fn summary_of(trace: &str) -> serde_json::Value {
    let t = Table::read(&data().join(trace)).unwrap();
    serde_json::from_str(&t.metadata["airdrop.summary"]).unwrap()
}

#[test]
fn line_shapes_title_agrees_with_the_summary_line_sail_index() {
    let s = summary_of("ms.parquet");
    let index = s["line_sail_index"].as_f64().unwrap();
    let stretch = s["line_stretch_time_s"].as_f64().unwrap();
    let text = svg("ms.parquet", "line_shapes");
    let num = airdrop_mc::plot::labels::num;
    assert!(
        text.contains(&format!(
            "line sail index {} to stretch at {} s",
            num(index),
            num(stretch)
        )),
        "title without the summary's figures"
    );
    assert!(text.contains("(line stretch)"), "line stretch not marked");
    // Scaled to the line: the y axis spans the shapes, not an equal-scale strip around them.
    let p = &chart("ms.parquet", "line_shapes")[0];
    let (lo, hi) = p.y.data.unwrap();
    assert!((hi - lo) / (p.y.range.1 - p.y.range.0) > 0.8);
}

#[test]
fn line_tension_shows_the_breaking_strength_in_kn() {
    let text = svg("ms.parquet", "line_tension");
    // The missile scenario: 28 lines of 12 kN.
    assert!(
        text.contains("bundle breaking strength 336 kN"),
        "no breaking strength line"
    );
    let p = &chart("ms.parquet", "line_tension")[0];
    assert!(p.y.label.contains("[kN]"));
    assert!(
        p.y.ticks.iter().all(|t| !t.contains('e')),
        "{:?}",
        p.y.ticks
    );
    // The peak's label is in the legend, not over the curve.
    assert!(text.matches("peak ").count() == 1);
}

#[test]
fn overload_panels_share_one_time_axis() {
    let p = chart("ms.parquet", "overload");
    assert_eq!(p.len(), 2);
    assert_eq!(p[0].x.range, p[1].x.range);
    // The payload panel is the larger one.
    assert!(p[0].pixels.1 > p[1].pixels.1);
    // The first node's axis is its central 98 %, so its spikes do not set the scale.
    let (lo, hi) = p[1].y.data.unwrap();
    assert!(hi < 6000.0 && lo > -2700.0, "{lo} {hi}");
}

/// Metres per pixel on x over metres per pixel on y.
fn aspect(p: &Panel) -> f64 {
    ((p.x.range.1 - p.x.range.0) / f64::from(p.pixels.0))
        / ((p.y.range.1 - p.y.range.0) / f64::from(p.pixels.1))
}

#[test]
fn bay_axes_fit_the_bay_at_equal_scale() {
    let p = &chart("hc.parquet", "bay")[0];
    // A 3.4 m bay: the y axis spans the data (about -1 to 4 m), not -11 to 12 m.
    assert!(p.y.range.1 - p.y.range.0 < 7.0, "{:?}", p.y.range);
    assert!((aspect(p) - 1.0).abs() < 0.03, "aspect {}", aspect(p));
}

#[test]
fn bay_outline_colours_are_spread_by_order() {
    let c = airdrop_mc::plot::style::ordered_colours(6);
    for i in 0..c.len() {
        for j in i + 1..c.len() {
            let d = ((f64::from(c[i].0) - f64::from(c[j].0)).powi(2)
                + (f64::from(c[i].1) - f64::from(c[j].1)).powi(2)
                + (f64::from(c[i].2) - f64::from(c[j].2)).powi(2))
            .sqrt();
            assert!(
                d > 30.0,
                "outlines {i} and {j} nearly the same colour ({d})"
            );
        }
    }
}

#[test]
fn sweep_pitch_no_exit_run_does_not_stretch_the_time_axis() {
    let p = &chart("sweep", "sweep_pitch")[0];
    assert!(p.x.range.1 < 10.0, "time axis to {} s", p.x.range.1);
}

#[test]
fn sweep_cg_is_at_equal_scale() {
    let p = &chart("sweep", "sweep_cg")[0];
    assert!((aspect(p) - 1.0).abs() < 0.03, "aspect {}", aspect(p));
}

#[test]
fn ecdf_has_its_dkw_band_and_the_event_threshold() {
    let text = svg("ms", "cdf_line_sail_index");
    // 256 runs: eps = sqrt(ln(40) / 512) = 0.08488.
    assert!(text.contains("95 % DKW band (+-0.08488)"), "no DKW band");
    assert!(text.contains("line sail above"), "no threshold");
}

#[test]
fn status_sequences_count_every_run() {
    let text = svg("hc300", "status_sequences");
    assert!(text.contains("11 distinct in 300 runs"));
    assert!(text.contains("FLAT_FLOOR: 2 (0.7 %)"), "{text}");
}
