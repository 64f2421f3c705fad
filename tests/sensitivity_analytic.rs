//! Sensitivity analysis verified through the campaign machinery: analytic scenarios (Ishigami,
//! G-function, linear) run by `airdrop run` with the saltelli and random samplers, analysed by
//! the same code as `airdrop sensitivity`, against their indices known in closed form.

#![allow(clippy::needless_range_loop)]

mod campaign_common;

use std::path::{Path, PathBuf};

use airdrop_mc::cli::sensitivity::sensitivity_of;
use airdrop_mc::sensitivity::analysis::Analysis;
use airdrop_mc::sensitivity::sobol::analytic::{g_function_indices, ishigami_indices};
use airdrop_mc::sensitivity::{Measure, Options, Row};
use campaign_common::{airdrop_ok, fresh_dir, run_spec_text, uniform_inputs};

const PI: f64 = std::f64::consts::PI;

fn saltelli_spec(
    name: &str,
    seed: u64,
    n: u64,
    second: bool,
    analytic: &str,
    dispersion: &str,
) -> String {
    format!(
        "[campaign]\nname = \"{name}\"\nseed = {seed}\nsampler = \"saltelli\"\nbase_points = {n}\nsecond_order = {second}\n\n\
         [output]\nrows_per_part = 8192\n\n\
         [scenario]\nname = \"{name}\"\n[scenario.analytic]\n{analytic}\n\n[dispersion]\n{dispersion}"
    )
}

fn ishigami(dir: &Path, seed: u64, n: u64) -> PathBuf {
    run_spec_text(
        dir,
        &saltelli_spec(
            "ishigami",
            seed,
            n,
            true,
            "function = \"ishigami\"\nx = [0.0, 0.0, 0.0]",
            &uniform_inputs(3, -PI, PI),
        ),
    )
}

fn analyse(dir: &Path, replicates: usize, seed: u64) -> Analysis {
    sensitivity_of(dir, None, None, true, Options { replicates, seed })
        .unwrap_or_else(|e| panic!("{e:?}"))
}

fn row<'a>(a: &'a Analysis, input: &str, m: Measure) -> &'a Row {
    a.rows
        .iter()
        .find(|r| r.input == input && r.measure == m && r.output == "analytic_y")
        .unwrap_or_else(|| panic!("no row {input} {m:?}"))
}

/// The estimate is within its own 95 % interval's reach of the analytic value, and the interval
/// is narrow enough to mean something: the analytic value lies in the interval widened by half
/// its width on each side (about 4 bootstrap standard errors), and the interval is under 0.1 wide.
fn check(r: &Row, exact: f64) {
    let (v, lo, hi) = (r.value.unwrap(), r.low.unwrap(), r.high.unwrap());
    let w = hi - lo;
    assert!(
        lo <= v && v <= hi,
        "{} {:?}: {v} outside [{lo}, {hi}]",
        r.input,
        r.measure
    );
    assert!(
        w < 0.1,
        "{} {:?}: interval [{lo}, {hi}] too wide",
        r.input,
        r.measure
    );
    assert!(
        lo - w / 2.0 <= exact && exact <= hi + w / 2.0,
        "{} {:?}: {v} [{lo}, {hi}] vs exact {exact}",
        r.input,
        r.measure
    );
}

#[test]
fn ishigami_campaign_gives_the_analytic_sobol_indices() {
    let dir = fresh_dir("sens-ishigami");
    let out = ishigami(&dir, 3, 4096);
    let a = analyse(&out, 200, 1);
    assert!(a.sobol);
    let (s1, st, s13) = ishigami_indices(7.0, 0.1);
    // The published values (Saltelli et al. 2010; a = 7, b = 0.1).
    for (x, y) in s1.iter().zip([0.3139, 0.4424, 0.0]) {
        assert!((x - y).abs() < 5e-5);
    }
    for (x, y) in st.iter().zip([0.5576, 0.4424, 0.2437]) {
        assert!((x - y).abs() < 5e-5);
    }
    for i in 0..3 {
        let name = format!("analytic_x_{i}");
        check(row(&a, &name, Measure::SobolFirst), s1[i]);
        check(row(&a, &name, Measure::SobolTotal), st[i]);
    }
    check(
        row(&a, "analytic_x_0,analytic_x_2", Measure::SobolSecond),
        s13,
    );
    check(
        row(&a, "analytic_x_0,analytic_x_1", Measure::SobolSecond),
        0.0,
    );
    check(
        row(&a, "analytic_x_1,analytic_x_2", Measure::SobolSecond),
        0.0,
    );
    assert_eq!(row(&a, "analytic_x_0", Measure::SobolFirst).n, 4096);
}

#[test]
fn g_function_campaign_gives_the_analytic_sobol_indices() {
    let coeffs = [0.0, 1.0, 4.5, 9.0, 99.0, 99.0];
    let dir = fresh_dir("sens-gfunction");
    let out = run_spec_text(
        &dir,
        &saltelli_spec(
            "gfunction",
            8,
            4096,
            false,
            &format!("function = \"g_function\"\nx = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]\ncoefficients = {coeffs:?}"),
            &uniform_inputs(6, 0.0, 1.0),
        ),
    );
    let a = analyse(&out, 200, 2);
    let (s1, st) = g_function_indices(&coeffs);
    // By hand: V_i = 1 / (3 (1 + a_i)^2) = 1/3, 1/12, 0.011019, 0.003333, 3.4e-5, 3.4e-5;
    // V = prod(1 + V_i) - 1 = 0.46533, so S_0 = 0.7163, S_1 = 0.1791.
    assert!(
        (s1[0] - 0.7163).abs() < 1e-4 && (s1[1] - 0.1791).abs() < 1e-4,
        "{s1:?}"
    );
    for i in 0..6 {
        let name = format!("analytic_x_{i}");
        check(row(&a, &name, Measure::SobolFirst), s1[i]);
        check(row(&a, &name, Measure::SobolTotal), st[i]);
    }
}

/// y = 1 x0 + 2 x1 + 3 x2 + 0 x3, inputs uniform on [0, 1]: SRC_i^2 = c_i^2 / sum c^2 exactly,
/// and the linear model's R2 is 1. A Latin hypercube of 4000 runs makes each input's sample
/// variance exact to about 1e-6 relative; what remains is the sample correlation between inputs
/// (about 1/sqrt(4000) = 0.016), which moves a share by at most 2 c_i c_j 0.016 / 14, under 0.01.
#[test]
fn linear_campaign_src_squares_are_the_variance_shares() {
    let c = [1.0, 2.0, 3.0, 0.0];
    let dir = fresh_dir("sens-linear");
    let text = format!(
        "[campaign]\nname = \"linear\"\nseed = 4\nsampler = \"lhs\"\nruns = 4000\n\n\
         [scenario]\nname = \"linear\"\n[scenario.analytic]\nfunction = \"linear\"\nx = [0.0, 0.0, 0.0, 0.0]\ncoefficients = {c:?}\n\n\
         [dispersion]\n{}",
        uniform_inputs(4, 0.0, 1.0)
    );
    let out = run_spec_text(&dir, &text);
    let a = sensitivity_of(
        &out,
        None,
        None,
        false,
        Options {
            replicates: 200,
            seed: 3,
        },
    )
    .unwrap();
    assert!(!a.sobol);
    let total: f64 = c.iter().map(|c| c * c).sum();
    for i in 0..4 {
        let r = row(&a, &format!("analytic_x_{i}"), Measure::Src);
        let share = c[i] * c[i] / total;
        let v = r.value.unwrap();
        assert!(
            (v * v - share).abs() < 0.01,
            "x{i}: src^2 {} vs {share}",
            v * v
        );
        assert!(r.low.unwrap() <= v && v <= r.high.unwrap());
    }
    let r2 = row(&a, "*", Measure::SrcR2).value.unwrap();
    assert!((r2 - 1.0).abs() < 1e-9, "R2 {r2}");
}

/// Over 50 seeded Ishigami campaigns (N = 512, second order), the 95 % bootstrap interval of
/// every index covers the analytic value in at least 85 % of them. With a true coverage of 95 %,
/// fewer than 43 of 50 has a probability below 1e-3 (binomial), so the bound holds a working
/// interval and fails one that covers 80 % or less most of the time.
#[test]
fn ishigami_intervals_cover_the_analytic_indices_over_50_campaigns() {
    let (s1, st, s13) = ishigami_indices(7.0, 0.1);
    let mut truth: Vec<(String, Measure, f64)> = Vec::new();
    for i in 0..3 {
        truth.push((format!("analytic_x_{i}"), Measure::SobolFirst, s1[i]));
        truth.push((format!("analytic_x_{i}"), Measure::SobolTotal, st[i]));
    }
    truth.push((
        "analytic_x_0,analytic_x_1".into(),
        Measure::SobolSecond,
        0.0,
    ));
    truth.push((
        "analytic_x_0,analytic_x_2".into(),
        Measure::SobolSecond,
        s13,
    ));
    truth.push((
        "analytic_x_1,analytic_x_2".into(),
        Measure::SobolSecond,
        0.0,
    ));
    let reps = 50;
    let mut covered = vec![0u32; truth.len()];
    for rep in 0..reps {
        let dir = fresh_dir(&format!("sens-coverage-{rep}"));
        let out = ishigami(&dir, 100 + rep, 512);
        let a = analyse(&out, 200, rep);
        for (t, c) in truth.iter().zip(covered.iter_mut()) {
            let r = row(&a, &t.0, t.1);
            if r.low.unwrap() <= t.2 && t.2 <= r.high.unwrap() {
                *c += 1;
            }
        }
        std::fs::remove_dir_all(&dir).ok();
    }
    let mut report = String::new();
    for (t, c) in truth.iter().zip(&covered) {
        report.push_str(&format!("{} {:?}: {c}/{reps}\n", t.0, t.1));
    }
    eprintln!("coverage of the 95 % intervals:\n{report}");
    for c in &covered {
        assert!(
            *c as f64 >= 0.85 * reps as f64,
            "coverage below 85 %:\n{report}"
        );
    }
}

#[test]
fn incomplete_or_foreign_designs_are_refused_naming_what_is_missing() {
    let dir = fresh_dir("sens-incomplete");
    let text = saltelli_spec(
        "ishigami-small",
        1,
        64,
        false,
        "function = \"ishigami\"\nx = [0.0, 0.0, 0.0]",
        &uniform_inputs(3, -PI, PI),
    )
    .replace("rows_per_part = 8192", "rows_per_part = 100");
    let out = run_spec_text(&dir, &text);
    // Complete: 64 * 5 = 320 runs.
    let a = analyse(&out, 50, 1);
    assert_eq!(a.runs, 320);
    // Remove the second part (run_ids 100..199).
    let mut parts = campaign_common::parquet_files(&out);
    parts.retain(|p| p.starts_with("part-"));
    std::fs::remove_file(out.join(&parts[1])).unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_airdrop"))
        .args(["sensitivity", out.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("complete Saltelli design")
            && err.contains("100 of its 320 runs are missing (run_id "),
        "{err}"
    );

    // A random design: correlations yes, Sobol' indices refused when asked for.
    let dir = fresh_dir("sens-foreign");
    let rnd = format!(
        "[campaign]\nname = \"rnd\"\nseed = 4\nsampler = \"random\"\nruns = 100\n\n\
         [scenario]\nname = \"rnd\"\n[scenario.analytic]\nfunction = \"ishigami\"\nx = [0.0, 0.0, 0.0]\n\n[dispersion]\n{}",
        uniform_inputs(3, -PI, PI)
    );
    let out = run_spec_text(&dir, &rnd);
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_airdrop"))
        .args(["sensitivity", out.to_str().unwrap(), "--sobol"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("sampler = \"random\"") && err.contains("need a Saltelli design"),
        "{err}"
    );
    airdrop_ok(&["sensitivity", out.to_str().unwrap()]);
}

#[test]
fn intervals_are_bit_identical_whatever_the_thread_count() {
    let dir = fresh_dir("sens-threads");
    let out = ishigami(&dir, 9, 256);
    let json = |threads: &str| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_airdrop"))
            .args([
                "sensitivity",
                out.to_str().unwrap(),
                "--json",
                "--event",
                "analytic_y < 0",
            ])
            .env("RAYON_NUM_THREADS", threads)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        o.stdout
    };
    let one = json("1");
    assert_eq!(one, json("3"));
    let v: serde_json::Value = serde_json::from_slice(&one).unwrap();
    assert_eq!(v["event"], "analytic_y < 0");
    assert!(v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .any(|r| r["measure"] == "ks_distance"));
}

#[test]
fn the_parquet_table_holds_every_row() {
    let dir = fresh_dir("sens-parquet");
    let out = ishigami(&dir, 9, 64);
    let table = dir.join("sens.parquet");
    let o = airdrop_ok(&[
        "sensitivity",
        out.to_str().unwrap(),
        "--json",
        "--out",
        table.to_str().unwrap(),
    ]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows = v["rows"].as_array().unwrap();
    let t = airdrop_mc::plot::data::Table::read(&table).unwrap();
    let names: Vec<&str> = t.columns.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        ["input", "output", "measure", "value", "low", "high", "n", "excluded", "note"]
    );
    assert_eq!(t.rows, rows.len());
    let value = t.f64("value").unwrap();
    let measure = t.str("measure").unwrap();
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(measure[i].as_deref(), r["measure"].as_str());
        assert_eq!(value[i], r["value"].as_f64());
    }
}

/// In a Saltelli design of the drop, the runs of one base point share the random wind: the AB_i
/// run of a fixed input repeats the A run bit for bit (outputs and all), so a fixed input's
/// indices are exactly zero and the other inputs' differences are theirs alone.
#[test]
fn runs_of_a_base_point_share_the_random_wind() {
    let dir = fresh_dir("sens-shared-wind");
    let scenario = campaign_common::campaigns_dir().join("heavy-cargo.toml");
    let text = format!(
        "[campaign]\nname = \"shared-wind\"\nseed = 3\nsampler = \"saltelli\"\nbase_points = 4\nscenario = {:?}\n\n\
         [dispersion]\n\"extraction.traction_ratio\" = {{ dist = \"uniform\", low = 0.3, high = 1.0 }}\n\
         \"wind.gust_band_top_m\" = {{ dist = \"fixed\", value = 1200.0 }}\n\
         \"wind.random_max_mps\" = {{ dist = \"uniform\", low = 0.5, high = 1.0 }}\n",
        scenario.display().to_string()
    );
    let out = run_spec_text(&dir, &text);
    let (names, rows) = campaign_common::read_dir_table(&out);
    let id = names.iter().position(|n| n == "run_id").unwrap();
    let mut rows = rows;
    rows.sort_by_key(|r| match r[id] {
        airdrop_mc::campaign::output::Cell::I64(v) => v,
        _ => unreachable!(),
    });
    // 3 inputs: stride 5 (A, AB_traction, AB_gust_band_top, AB_random_max, B); the fixed input
    // sorts second by path (wind.gust_band_top_m after extraction.traction_ratio).
    assert_eq!(rows.len(), 20);
    for k in 0..4 {
        let without_id = |r: &Vec<airdrop_mc::campaign::output::Cell>| {
            let mut r = r.clone();
            r.remove(id);
            r
        };
        let a = without_id(&rows[5 * k]);
        assert_eq!(
            a,
            without_id(&rows[5 * k + 2]),
            "base point {k}: A and AB of the fixed input differ"
        );
        assert_ne!(a, without_id(&rows[5 * k + 1]));
    }
}
