//! The analytic scenario kind: a closed-form function run through the same campaign machinery
//! as the physics (samplers, dotted paths, runner, Parquet rows), checked against moments known
//! in closed form.

mod campaign_common;

use airdrop_mc::campaign::output::Cell;
use campaign_common::{airdrop_ok, fresh_dir, read_dir_table, run_spec_text, uniform_inputs};

const PI: f64 = std::f64::consts::PI;

fn column(dir: &std::path::Path, name: &str) -> Vec<f64> {
    let (names, rows) = read_dir_table(dir);
    let i = names.iter().position(|n| n == name).unwrap();
    rows.iter()
        .map(|r| match r[i] {
            Cell::F64(bits) => f64::from_bits(bits),
            ref c => panic!("{name}: {c:?}"),
        })
        .collect()
}

/// Mean, variance and the standard errors of both from the sample itself (the variance's from
/// the fourth central moment: Var(s^2) ~ (m4 - s^4) / n).
fn moments(y: &[f64]) -> (f64, f64, f64, f64) {
    let n = y.len() as f64;
    let mean = y.iter().sum::<f64>() / n;
    let var = y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    let m4 = y.iter().map(|v| (v - mean).powi(4)).sum::<f64>() / n;
    (mean, var, (var / n).sqrt(), ((m4 - var * var) / n).sqrt())
}

fn spec(name: &str, analytic: &str, dispersion: &str, runs: u64) -> String {
    format!(
        "[campaign]\nname = \"{name}\"\nseed = 11\nsampler = \"random\"\nruns = {runs}\n\n\
         [scenario]\nname = \"{name}\"\n[scenario.analytic]\n{analytic}\n\n[dispersion]\n{dispersion}"
    )
}

#[test]
fn ishigami_campaign_has_the_closed_form_mean_and_variance() {
    // With x_i ~ U(-pi, pi): E y = a / 2, Var y = a^2 / 8 + b pi^4 / 5 + b^2 pi^8 / 18 + 1 / 2.
    let (a, b) = (7.0, 0.1);
    let mean_exact = a / 2.0;
    let var_exact = a * a / 8.0 + b * PI.powi(4) / 5.0 + b * b * PI.powi(8) / 18.0 + 0.5;
    let dir = fresh_dir("analytic-ishigami");
    let text = spec(
        "ishigami",
        "function = \"ishigami\"\nx = [0.0, 0.0, 0.0]",
        &uniform_inputs(3, -PI, PI),
        4000,
    );
    let out = run_spec_text(&dir, &text);
    let y = column(&out, "analytic_y");
    assert_eq!(y.len(), 4000);
    let (mean, var, se_mean, se_var) = moments(&y);
    // 4 standard errors: a false alarm about once in 16,000 seeds, fixed here by the seed.
    assert!(
        (mean - mean_exact).abs() < 4.0 * se_mean,
        "mean {mean} vs {mean_exact} (se {se_mean})"
    );
    assert!(
        (var - var_exact).abs() < 4.0 * se_var,
        "var {var} vs {var_exact} (se {se_var})"
    );
    // The rows' inputs reproduce the rows' outputs (the column is the function of the row).
    let x0 = column(&out, "analytic_x_0");
    let x1 = column(&out, "analytic_x_1");
    let x2 = column(&out, "analytic_x_2");
    for i in 0..y.len() {
        let f = x0[i].sin() + a * x1[i].sin().powi(2) + b * x2[i].powi(4) * x0[i].sin();
        assert_eq!(f.to_bits(), y[i].to_bits(), "row {i}");
    }
}

#[test]
fn g_function_campaign_has_the_closed_form_variance() {
    // E y = 1; Var y = prod (1 + V_i) - 1 with V_i = 1 / (3 (1 + a_i)^2).
    let a = [0.0, 1.0, 4.5, 9.0, 99.0, 99.0];
    let var_exact = a
        .iter()
        .map(|ai| 1.0 + 1.0 / (3.0 * (1.0 + ai) * (1.0 + ai)))
        .product::<f64>()
        - 1.0;
    let dir = fresh_dir("analytic-g-function");
    let text = spec(
        "g-function",
        &format!(
            "function = \"g_function\"\nx = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]\ncoefficients = {a:?}"
        ),
        &uniform_inputs(6, 0.0, 1.0),
        4000,
    );
    let y = column(&run_spec_text(&dir, &text), "analytic_y");
    let (mean, var, se_mean, se_var) = moments(&y);
    assert!(
        (mean - 1.0).abs() < 4.0 * se_mean,
        "mean {mean} (se {se_mean})"
    );
    assert!(
        (var - var_exact).abs() < 4.0 * se_var,
        "var {var} vs {var_exact} (se {se_var})"
    );
}

#[test]
fn simulate_evaluates_an_analytic_scenario_file_and_refuses_bad_parameters() {
    let dir = fresh_dir("analytic-simulate");
    let f = dir.join("limit.toml");
    std::fs::write(
        &f,
        "name = \"limit\"\n[analytic]\nfunction = \"limit_linear\"\nbeta = 3.0\nx = [1.0, 1.0, 1.0, 1.0]\n",
    )
    .unwrap();
    let o = airdrop_ok(&[
        "simulate",
        f.to_str().unwrap(),
        "--json",
        "--set",
        "analytic.x.3=3",
    ]);
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // 3 - (1 + 1 + 1 + 3) / 2 = 0
    assert_eq!(j["analytic_y"], serde_json::json!(0.0));
    assert_eq!(j["status"], "ok");
    assert!(j["peak_line_tension_n"].is_null());
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_airdrop"))
        .args(["simulate", f.to_str().unwrap(), "--set", "analytic.k=2"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("analytic.k") && err.contains("limit_linear"),
        "{err}"
    );
}

#[test]
fn a_drop_has_no_analytic_value() {
    let o = airdrop_ok(&["simulate", "--json"]);
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(j["analytic_y"].is_null());
    assert_eq!(j["status"], "ok");
}
