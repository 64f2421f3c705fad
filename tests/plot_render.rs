//! `airdrop plot` renders every chart kind from small synthetic fixtures (written with the
//! engine's own trace and table writers, so the tests do not depend on the physics): each file
//! must be a valid image of the requested size with non-blank content.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use airdrop_mc::error::Error;
use airdrop_mc::model::extraction::ExtractionTraceRow;
use airdrop_mc::model::line::LineTraceRow;
use airdrop_mc::output::table::{write_parquet, Column, ColumnData};
use airdrop_mc::output::trace::write_trace;
use airdrop_mc::plot::data::Table;
use airdrop_mc::plot::geometry::PayloadBox;
use airdrop_mc::plot::trace_data::TraceData;
use airdrop_mc::plot::{self, Format, PlotOptions};
use airdrop_mc::run::RunTrace;
use airdrop_mc::scenario::Scenario;

/// A fresh, empty directory for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("airdrop-plot-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    let _ = std::fs::remove_dir_all(airdrop_mc::campaign::naming::traces_dir(&d));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A synthetic run of the heavy-cargo geometry: the payload slides aft, tips over the floor
/// break and the ramp, leaves; then a line of 22 nodes pays out with a bow. Traction ratio `k`
/// scales the acceleration and the pitch so that sweep curves differ.
fn synthetic_trace(k: f64) -> (RunTrace, Vec<String>, Scenario) {
    let s = Scenario::heavy_cargo();
    let pbox = PayloadBox {
        length_m: s.payload.length_m,
        height_m: s.payload.height_m.unwrap(),
        cg_factor: s.payload.cg_factor.unwrap(),
    };
    let danger = &s.payload.danger_points;
    let mut tr = RunTrace::new(1);
    let x0 = s.payload.installation_position_m.unwrap() - pbox.cg_factor * pbox.length_m;
    let statuses = [
        (0.0, "FLAT_FLOOR"),
        (1.0, "TIP_BREAK"),
        (1.5, "FLAT_RAMP"),
        (2.0, "TIP_SILL"),
        (2.4, "AIRBORNE"),
        (2.6, "CLEAR"),
    ];
    let a = 4.0 * k; // m/s^2 along the floor
    let n1 = 281;
    for i in 0..n1 {
        let t = i as f64 * 0.01;
        let tip = (t - 1.0).max(0.0);
        let theta = -12.0 * k * (1.0 - (-tip * 2.0).exp()) * (1.0 + 0.3 * (6.0 * tip).sin());
        // Zero until the tip starts at the floor break (t = 1 s).
        let on = if t >= 1.0 { 1.0 } else { 0.0 };
        let rate = -24.0 * k * (-tip * 2.0).exp() * on;
        let accel = 48.0 * k * (-tip * 2.0).exp() * on;
        let x = x0 + 0.5 * a * t * t;
        let y = pbox.height_m / 2.0 - 0.5 * tip * tip;
        let status = statuses.iter().rev().find(|(t0, _)| t >= *t0).unwrap().1;
        let danger_points_m = danger
            .iter()
            .map(|d| pbox.to_bay([x, y], theta, [d.x_m, d.y_m]))
            .collect();
        tr.extraction.rows.push(ExtractionTraceRow {
            t_s: t,
            x_m: x,
            y_m: y,
            theta_deg: theta,
            pitch_rate_dps: rate,
            pitch_accel_dps2: accel,
            vx_mps: 0.0,
            vy_mps: 0.0,
            status: airdrop_mc::outcome::Phase1Status::from_name(status).unwrap(),
            event: false,
            danger_points_m,
        });
    }
    let nodes = 24u32; // payload, 21 line/canopy nodes, bag, pilot
    for i in 0..51 {
        let t = i as f64 * 0.01;
        let payload = [88.0 * t, 597.0 - 4.9 * t * t];
        let laid = 0.2 + 4.6 * (t / 0.5); // chord length grows to the full line
        for n in 0..nodes {
            let (x, y) = if n == nodes - 1 {
                (payload[0] - laid - 30.0, payload[1] + 0.5)
            } else {
                let s = n as f64 / (nodes - 2) as f64;
                let bow = 0.15 * laid * (std::f64::consts::PI * s).sin();
                (payload[0] - laid * s, payload[1] + bow)
            };
            let tension = if n == 0 {
                2000.0 + 40_000.0 * (-(t - 0.45).powi(2) / 0.001).exp()
            } else {
                1000.0
            };
            tr.line.rows.push(LineTraceRow {
                t_s: t,
                node: n,
                x_m: x,
                y_m: y,
                tension_n: tension,
                overload_x_g: -0.5 - 3.0 * (-(t - 0.45).powi(2) / 0.001).exp() + n as f64 * 0.1,
                overload_y_g: 1.0 + 0.2 * (40.0 * t).sin(),
            });
        }
    }
    let names = danger.iter().map(|d| d.name.clone()).collect();
    let mut s = s;
    s.extraction.as_mut().unwrap().traction_ratio = k;
    (tr, names, s)
}

fn write_synthetic_trace(path: &Path, k: f64) {
    let (tr, names, s) = synthetic_trace(k);
    let md = vec![("airdrop.scenario".to_string(), s.to_toml_string())];
    write_trace(path, &tr, &names, &md).unwrap();
}

/// A campaign of `n` runs in two part files: two dispersed inputs, the summary outputs (a few
/// nulls, as failed runs leave), a line-sail flag that grows with the gust.
fn write_campaign(dir: &Path, n: usize) {
    let half = n / 2;
    for (part, range) in [(0, 0..half), (1, half..n)] {
        let ids: Vec<u64> = range.clone().map(|i| i as u64).collect();
        let f = |g: &dyn Fn(f64) -> f64| -> Vec<Option<f64>> {
            ids.iter()
                .map(|&i| {
                    let u = (i as f64 * 0.618_034).fract();
                    (i % 17 != 5).then(|| g(u))
                })
                .collect()
        };
        let k: Vec<Option<f64>> = ids
            .iter()
            .map(|&i| Some(0.1 + 0.05 * (i % 8) as f64))
            .collect();
        let gust: Vec<Option<f64>> = ids
            .iter()
            .map(|&i| Some(10.0 * (i as f64 * 0.618_034).fract()))
            .collect();
        let sail: Vec<Option<bool>> = ids
            .iter()
            .map(|&i| (i % 23 != 3).then(|| (i as f64 * 0.618_034).fract() > 0.6 || i % 7 == 0))
            .collect();
        let cols = vec![
            Column::new("run_id", "-", ColumnData::U64(ids.clone())),
            Column::new(
                "seed",
                "-",
                ColumnData::U64(ids.iter().map(|i| i * 7 + 1).collect()),
            ),
            Column::new(
                "status",
                "-",
                ColumnData::Str(ids.iter().map(|_| Some("ok".to_string())).collect()),
            ),
            Column::new(
                "error",
                "-",
                ColumnData::Str(ids.iter().map(|_| None).collect()),
            ),
            Column::new("extraction_traction_ratio", "", ColumnData::F64(k)),
            Column::new("wind_gust_max_mps", "m/s", ColumnData::F64(gust)),
            Column::new("departure_time_s", "s", ColumnData::F64(f(&|u| 2.0 + u))),
            Column::new(
                "max_pitch_deg",
                "deg",
                ColumnData::F64(f(&|u| 10.0 + 20.0 * u * u)),
            ),
            Column::new(
                "danger_clearance_m",
                "m",
                ColumnData::F64(f(&|u| 0.5 - 0.6 * u)),
            ),
            Column::new(
                "peak_line_tension_n",
                "N",
                ColumnData::F64(f(&|u| 3.0e4 + 2.0e4 * u)),
            ),
            Column::new("line_sail_index", "", ColumnData::F64(f(&|u| 0.1 * u))),
            Column::new("line_sail", "-", ColumnData::Bool(sail)),
            Column::new(
                "status_change_times_s",
                "s",
                ColumnData::ListF64(ids.iter().map(|_| vec![0.0, 1.0]).collect()),
            ),
        ];
        write_parquet(&dir.join(format!("part-{part:04}.parquet")), &cols, &[]).unwrap();
    }
}

/// Decode a PNG; check its size and that it is not blank: a real chart has a few per cent of
/// its pixels inked (axes, text, curves) and anti-aliased text alone gives dozens of colours.
/// A blank or failed render is pure white (one colour, no ink).
fn check_png(path: &Path, w: u32, h: u32) {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{} does not decode: {e}", path.display()))
        .to_rgb8();
    assert_eq!(img.dimensions(), (w, h), "{}", path.display());
    let mut colours = HashSet::new();
    let mut inked = 0usize;
    for p in img.pixels() {
        colours.insert(p.0);
        if p.0 != [255, 255, 255] {
            inked += 1;
        }
    }
    let frac = inked as f64 / (w * h) as f64;
    assert!(
        colours.len() > 20,
        "{}: {} colours",
        path.display(),
        colours.len()
    );
    assert!(
        frac > 0.01,
        "{}: {:.4} of pixels inked",
        path.display(),
        frac
    );
    // A chart that painted everything (a coloured canvas, say) is broken too: the caption and
    // the label areas take more than 10 % of the image and stay white but for their text.
    assert!(
        frac < 0.9,
        "{}: {:.4} of pixels inked",
        path.display(),
        frac
    );
}

/// With `AIRDROP_README_PLOTS=DIR` set, copy the named charts there (how the README's images
/// are made: see docs/plots.md).
fn export_for_readme(charts: &Path, names: &[&str]) {
    if let Some(dir) = std::env::var_os("AIRDROP_README_PLOTS") {
        let dir = PathBuf::from(dir);
        std::fs::create_dir_all(&dir).unwrap();
        for n in names {
            std::fs::copy(charts.join(n), dir.join(n)).unwrap();
        }
    }
}

fn stems(paths: &[PathBuf]) -> Vec<String> {
    paths
        .iter()
        .map(|p| p.file_stem().unwrap().to_str().unwrap().to_string())
        .collect()
}

/// The trace reader gives back exactly what the trace writer was given.
#[test]
fn trace_round_trip() {
    let dir = scratch("roundtrip");
    let path = dir.join("trace.parquet");
    let (tr, names, s) = synthetic_trace(0.3);
    let md = vec![("airdrop.scenario".to_string(), s.to_toml_string())];
    write_trace(&path, &tr, &names, &md).unwrap();
    let back = TraceData::read(&path).unwrap();
    assert_eq!(back.danger_names, names);
    assert_eq!(back.scenario.as_ref(), Some(&s));
    assert_eq!(back.phase1.len(), tr.extraction.rows.len());
    for (a, b) in back.phase1.iter().zip(&tr.extraction.rows) {
        assert_eq!(
            (a.t_s, a.x_m, a.y_m, a.theta_deg),
            (b.t_s, b.x_m, b.y_m, b.theta_deg)
        );
        assert_eq!(
            (a.pitch_rate_dps, a.pitch_accel_dps2),
            (b.pitch_rate_dps, b.pitch_accel_dps2)
        );
        assert_eq!(a.status, b.status.as_str());
        let d: Vec<[f64; 2]> = a.danger_m.iter().map(|p| p.unwrap()).collect();
        assert_eq!(d, b.danger_points_m);
    }
    let changes: Vec<String> = back.status_changes().into_iter().map(|c| c.1).collect();
    assert_eq!(
        changes,
        [
            "FLAT_FLOOR",
            "TIP_BREAK",
            "FLAT_RAMP",
            "TIP_SILL",
            "AIRBORNE",
            "CLEAR"
        ]
    );
    // 51 instants of 24 nodes, each frame ordered payload .. pilot.
    assert_eq!(back.phase2.len(), 51);
    let mut rows = tr.line.rows.iter();
    for f in &back.phase2 {
        assert_eq!(f.nodes.len(), 24);
        for (k, n) in f.nodes.iter().enumerate() {
            let r = rows.next().unwrap();
            assert_eq!(n.node, k as i64);
            assert_eq!(
                (f.t_s, n.node as u32, n.x_m, n.y_m),
                (r.t_s, r.node, r.x_m, r.y_m)
            );
            assert_eq!(
                (n.tension_n, n.overload_x_g, n.overload_y_g),
                (r.tension_n, r.overload_x_g, r.overload_y_g)
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Campaign parts are concatenated by column name; a column missing from a part is null there.
#[test]
fn campaign_parts_concatenate_by_name() {
    let dir = scratch("concat");
    let a = vec![
        Column::new("run_id", "-", ColumnData::U64(vec![0, 1])),
        Column::new(
            "max_pitch_deg",
            "deg",
            ColumnData::F64(vec![Some(1.0), None]),
        ),
    ];
    let b = vec![
        Column::new("run_id", "-", ColumnData::U64(vec![2])),
        Column::new("line_sail", "-", ColumnData::Bool(vec![Some(true)])),
        Column::new("max_pitch_deg", "deg", ColumnData::F64(vec![Some(3.0)])),
    ];
    write_parquet(&dir.join("part-0.parquet"), &a, &[]).unwrap();
    write_parquet(&dir.join("part-1.parquet"), &b, &[]).unwrap();
    let t = Table::concat(vec![
        Table::read(&dir.join("part-0.parquet")).unwrap(),
        Table::read(&dir.join("part-1.parquet")).unwrap(),
    ]);
    assert_eq!(t.rows, 3);
    assert_eq!(
        t.f64("run_id").unwrap(),
        vec![Some(0.0), Some(1.0), Some(2.0)]
    );
    assert_eq!(
        t.f64("max_pitch_deg").unwrap(),
        vec![Some(1.0), None, Some(3.0)]
    );
    assert_eq!(t.bool("line_sail").unwrap(), vec![None, None, Some(true)]);
    assert_eq!(t.unit("max_pitch_deg"), "deg");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn single_run_charts_render_as_png() {
    let dir = scratch("single");
    let trace = dir.join("trace.parquet");
    write_synthetic_trace(&trace, 0.3);
    let out = dir.join("charts");
    let opts = PlotOptions::default();
    let r = plot::plot(&trace, &out, &opts).unwrap();
    let names = stems(&r.written);
    for want in [
        "bay",
        "pitch",
        "phase_plane",
        "line_shapes",
        "line_tension",
        "overload",
    ] {
        assert!(
            names.contains(&want.to_string()),
            "missing {want}: {names:?}"
        );
    }
    assert!(r.skipped.is_empty(), "{:?}", r.skipped);
    for p in &r.written {
        check_png(p, 1200, 800);
    }
    // No temporary file is left behind.
    let left: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.contains(".tmp-"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    export_for_readme(&out, &["bay.png"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn single_run_charts_render_as_svg_at_a_chosen_size() {
    let dir = scratch("svg");
    let trace = dir.join("trace.parquet");
    write_synthetic_trace(&trace, 0.3);
    let out = dir.join("charts");
    let opts = PlotOptions {
        format: Format::Svg,
        width_px: 900,
        height_px: 600,
        instants_s: vec![0.0, 1.2, 2.8],
        line_instants_s: vec![0.1, 0.3, 0.5],
        line_frame: plot::LineFrame::Ground,
        ..PlotOptions::default()
    };
    let r = plot::plot(&trace, &out, &opts).unwrap();
    assert_eq!(r.written.len(), 6);
    for p in &r.written {
        assert_eq!(p.extension().unwrap(), "svg");
        let s = std::fs::read_to_string(p).unwrap();
        assert!(s.starts_with("<svg"), "{}", p.display());
        assert!(s.contains(r#"width="900""#) && s.contains(r#"height="600""#));
        assert!(s.trim_end().ends_with("</svg>"));
        // Text (title, labels) and drawn series.
        assert!(s.matches("<text").count() > 10, "{}", p.display());
        assert!(
            s.matches("<polyline").count() + s.matches("<path").count() >= 3,
            "{}",
            p.display()
        );
    }
    // The chosen instants appear in the bay legend.
    let bay = std::fs::read_to_string(out.join("bay.svg")).unwrap();
    assert!(bay.contains("payload at 1.2 s (TIP_BREAK)"), "bay legend");
    assert!(bay.contains("closest approach"), "closest approach marked");
    let shapes = std::fs::read_to_string(out.join("line_shapes.svg")).unwrap();
    assert!(shapes.contains("largest bow"), "bow in the title");
    assert!(shapes.contains("ground x (forward)"), "ground frame axis");
    for t in ["0.1 s, bow", "0.3 s, bow", "0.5 s, bow"] {
        assert!(shapes.contains(t), "line shape at {t}");
    }
    let pitch = std::fs::read_to_string(out.join("pitch.svg")).unwrap();
    for st in [
        "FLAT_FLOOR",
        "TIP_BREAK",
        "FLAT_RAMP",
        "TIP_SILL",
        "AIRBORNE",
        "CLEAR",
    ] {
        assert!(pitch.contains(st), "status {st} named on the pitch chart");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn campaign_and_sweep_charts_render() {
    let dir = scratch("campaign");
    write_campaign(&dir, 120);
    std::fs::create_dir_all(airdrop_mc::campaign::naming::traces_dir(&dir)).unwrap();
    // The sweep's traces: run ids 0..4 have K = 0.1 + 0.05 i in the campaign table.
    for i in 0..4u64 {
        write_synthetic_trace(
            &airdrop_mc::campaign::naming::traces_dir(&dir).join(format!("run-{i}.parquet")),
            0.1 + 0.05 * i as f64,
        );
    }
    let out = dir.join("charts");
    let opts = PlotOptions {
        scatter: vec![("max_pitch_deg".into(), "wind_gust_max_mps".into())],
        ..PlotOptions::default()
    };
    let r = plot::plot(&dir, &out, &opts).unwrap();
    let names = stems(&r.written);
    let mut want: Vec<String> = Vec::new();
    for f in [
        "departure_time_s",
        "max_pitch_deg",
        "danger_clearance_m",
        "peak_line_tension_n",
        "line_sail_index",
    ] {
        want.push(format!("hist_{f}"));
        want.push(format!("cdf_{f}"));
    }
    want.push("scatter_max_pitch_deg_vs_wind_gust_max_mps".into());
    want.push("line_sail_vs_extraction_traction_ratio".into());
    want.push("line_sail_vs_wind_gust_max_mps".into());
    // The synthetic table has no status_sequence column: no status_sequences chart.
    want.extend(["scatter_matrix", "outcome_map_line_sail"].map(String::from));
    want.extend(["sweep_pitch", "sweep_phase_plane", "sweep_cg"].map(String::from));
    for w in &want {
        assert!(names.contains(w), "missing {w}: {names:?}");
    }
    assert_eq!(names.len(), want.len(), "{names:?}");
    for p in &r.written {
        check_png(p, 1200, 800);
    }
    export_for_readme(&out, &["sweep_pitch.png"]);
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(airdrop_mc::campaign::naming::traces_dir(&dir));
}

/// Traces without campaign parts: the sweep variable comes from each trace's own scenario.
#[test]
fn sweep_from_traces_alone() {
    let dir = scratch("traces-only");
    std::fs::create_dir_all(airdrop_mc::campaign::naming::traces_dir(&dir)).unwrap();
    for (i, k) in [(7u64, 0.4), (9, 0.8)] {
        write_synthetic_trace(
            &airdrop_mc::campaign::naming::traces_dir(&dir).join(format!("run-{i}.parquet")),
            k,
        );
    }
    let out = dir.join("charts");
    let r = plot::plot(&dir, &out, &PlotOptions::default()).unwrap();
    assert_eq!(
        stems(&r.written),
        ["sweep_pitch", "sweep_phase_plane", "sweep_cg"]
    );
    for p in &r.written {
        check_png(p, 1200, 800);
    }
    // A colour column that neither the campaign nor the scenario has is refused.
    let opts = PlotOptions {
        colour_by: Some("no_such_input".into()),
        ..PlotOptions::default()
    };
    match plot::plot(&dir, &dir.join("other"), &opts) {
        Err(Error::Input(e)) => assert_eq!(e.path, "--colour-by"),
        other => panic!("expected an input error, got {other:?}"),
    }
    assert!(!dir.join("other").exists());
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(airdrop_mc::campaign::naming::traces_dir(&dir));
}

#[test]
fn bad_inputs_are_refused_before_anything_is_written() {
    let dir = scratch("refuse");
    write_campaign(&dir, 20);
    let out = dir.join("charts");
    let opts = PlotOptions {
        scatter: vec![("max_pitch_deg".into(), "no_such_column".into())],
        ..PlotOptions::default()
    };
    match plot::plot(&dir, &out, &opts) {
        Err(Error::Input(e)) => {
            assert_eq!(e.path, "--scatter");
            assert_eq!(e.value, "no_such_column");
            assert!(
                e.rule.contains("wind_gust_max_mps"),
                "lists the columns: {e}"
            );
        }
        other => panic!("expected an input error, got {other:?}"),
    }
    assert!(!out.exists(), "nothing may be written for a refused input");

    let trace = dir.join("trace.parquet");
    write_synthetic_trace(&trace, 0.2);
    let opts = PlotOptions {
        instants_s: vec![99.0],
        ..PlotOptions::default()
    };
    match plot::plot(&trace, &out, &opts) {
        Err(Error::Input(e)) => assert_eq!(e.path, "--at"),
        other => panic!("expected an input error, got {other:?}"),
    }
    assert!(!out.exists());
    // An option for the other kind of input is refused, not ignored.
    let opts = PlotOptions {
        bins: Some(10),
        ..PlotOptions::default()
    };
    match plot::plot(&trace, &out, &opts) {
        Err(Error::Input(e)) => assert_eq!(e.path, "--bins"),
        other => panic!("expected an input error, got {other:?}"),
    }
    let opts = PlotOptions {
        line_instants_s: vec![0.1],
        ..PlotOptions::default()
    };
    match plot::plot(&dir, &out, &opts) {
        Err(Error::Input(e)) => assert_eq!(e.path, "--line-at"),
        other => panic!("expected an input error, got {other:?}"),
    }
    assert!(!out.exists());
    let empty = scratch("refuse-empty");
    assert!(matches!(
        plot::plot(&empty, &out, &PlotOptions::default()),
        Err(Error::Input(_))
    ));
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&empty);
}

#[test]
fn cli_plot_exit_codes() {
    let dir = scratch("cli");
    let trace = dir.join("trace.parquet");
    write_synthetic_trace(&trace, 0.2);
    let out = dir.join("charts");
    let bin = env!("CARGO_BIN_EXE_airdrop");
    let ok = std::process::Command::new(bin)
        .args([
            "plot",
            trace.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args([
            "--format", "png", "--width", "640", "--height", "480", "--at", "0,2.5",
        ])
        .output()
        .unwrap();
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let listed = String::from_utf8(ok.stdout).unwrap();
    assert_eq!(listed.lines().count(), 6, "{listed}");
    check_png(&out.join("bay.png"), 640, 480);
    let bad = std::process::Command::new(bin)
        .args([
            "plot",
            trace.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--width", "10"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--width"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The image check rejects what a failed render looks like: a blank canvas, or the wrong size.
#[test]
fn image_check_rejects_blank_and_wrong_size() {
    let dir = scratch("blank");
    let blank = dir.join("blank.png");
    image::RgbImage::from_pixel(1200, 800, image::Rgb([255, 255, 255]))
        .save(&blank)
        .unwrap();
    assert!(std::panic::catch_unwind(|| check_png(&blank, 1200, 800)).is_err());
    let trace = dir.join("trace.parquet");
    write_synthetic_trace(&trace, 0.3);
    let r = plot::plot(&trace, &dir.join("charts"), &PlotOptions::default()).unwrap();
    assert!(std::panic::catch_unwind(|| check_png(&r.written[0], 1000, 800)).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}
