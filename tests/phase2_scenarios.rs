//! Phase 2 on the shipped scenarios: line sail against the angle of attack, refinement,
//! step halving, the stability refusal, traces.

mod phase2_common;
use phase2_common::*;

use airdrop_mc::scenario::Scenario;

#[test]
#[ignore]
fn explore() {
    let s = Scenario::heavy_cargo();
    let (env, _m) = build(&s);
    let h = heavy_handover(&s, &env);
    for dt in [1e-4, 5e-5, 2.5e-5] {
        let o = run_heavy(&with(&s, &[("solver.line_dt_s", dt)]), &h);
        println!("heavy dt {dt}: {o:?}");
    }
    let s = Scenario::missile_line_sail();
    for dt in [4e-4, 2e-4, 1e-4, 5e-5] {
        let o = run_free(&with(&s, &[("solver.line_dt_s", dt)]));
        println!("missile dt {dt}: {o:?}");
    }
}

/// Heavy-cargo ensemble: `runs` runs whose start velocity differs by k * 1e-12 m/s (far below
/// any physical meaning), at step `dt`. Returns (peak tensions, stretch times).
fn heavy_ensemble(dt: f64, runs: usize) -> (Vec<f64>, Vec<f64>) {
    let o = heavy_outcomes(dt, runs);
    (
        o.iter().map(|o| o.peak_line_tension_n).collect(),
        o.iter().map(|o| o.line_stretch_time_s.unwrap()).collect(),
    )
}

fn heavy_outcomes(dt: f64, runs: usize) -> Vec<airdrop_mc::model::line::LineOutcome> {
    let s = with(&Scenario::heavy_cargo(), &[("solver.line_dt_s", dt)]);
    let (env, _) = build(&s);
    let h0 = heavy_handover(&s, &env);
    (0..runs)
        .map(|k| {
            let mut h = h0;
            h.cg_velocity_bay_mps[0] += k as f64 * 1e-12;
            run_heavy(&s, &h)
        })
        .collect()
}

/// The step study behind `solver.line_dt_s` in both campaign files (docs/model.md):
/// `cargo test --release --test phase2_scenarios step_study -- --ignored --nocapture`.
#[test]
#[ignore]
fn step_study() {
    for dt in [2e-4, 1e-4, 5e-5, 2.5e-5, 1.25e-5] {
        let (mut p, mut st) = heavy_ensemble(dt, 16);
        let lo = p.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = p.iter().cloned().fold(0.0, f64::max);
        println!(
            "heavy dt {dt:e}: median peak {:.1} N (single-run spread {:.1}..{:.1}, {:.1}%), median stretch {:.6} s",
            median(&mut p),
            lo,
            hi,
            100.0 * (hi - lo) / lo,
            median(&mut st)
        );
    }
    let s = Scenario::missile_line_sail();
    for dt in [6.4e-4, 4e-4, 2e-4, 1e-4, 5e-5] {
        let o = run_free(&with(&s, &[("solver.line_dt_s", dt)]));
        println!(
            "missile dt {dt:e}: stretch {:.6} peak {:.1} margin {:.5} line_g {:.4} payload_g {:.4} sail {:.6}",
            o.line_stretch_time_s.unwrap(),
            o.peak_line_tension_n,
            o.tension_margin,
            o.peak_line_overload_g,
            o.peak_payload_overload_g,
            o.line_sail_index
        );
    }
}

#[test]
#[ignore]
fn explore_history() {
    use airdrop_mc::model::line::{LineWorkspace, Progress};
    use airdrop_mc::model::wind::WindField;
    let which = std::env::var("WHICH").unwrap_or_default();
    let s = if which == "missile" { Scenario::missile_line_sail() } else { Scenario::heavy_cargo() };
    let (env, m) = build(&s);
    let h = heavy_handover(&s, &env);
    let mut ws = LineWorkspace::default();
    let start = if which == "missile" { None } else { Some(&h) };
    ws.begin(&m, &env, &WindField::calm(), start).unwrap();
    let mut k = 0;
    let mut tmax = 0.0f64;
    let mut last = 0usize;
    loop {
        let p = ws.step(None);
        tmax = tmax.max(ws.attachment_tension_n());
        k += 1;
        if k % 100 == 0 || ws.n_deployed() != last {
            let n = ws.node_count();
            let b = n - 2;
            println!("t {:.5} ndep {} str {} T {:.0} Tmax100 {:.0} vrel {:.2} pilot v {:.1} bag v {:.1} payload v {:.1}",
              ws.t_s(), ws.n_deployed(), ws.is_stretched(), ws.attachment_tension_n(), tmax,
              ((ws.vx_mps()[b]-ws.vx_mps()[0]).powi(2)+(ws.vy_mps()[b]-ws.vy_mps()[0]).powi(2)).sqrt(),
              ws.vx_mps()[n-1], ws.vx_mps()[b], ws.vx_mps()[0]);
            if k % 100 == 0 { tmax = 0.0; }
            last = ws.n_deployed();
        }
        if p != Progress::Running { break; }
    }
}

#[test]
#[ignore]
fn explore_spread() {
    let sets = std::env::var("SETS").unwrap_or_default();
    let mut s = Scenario::heavy_cargo();
    for a in sets.split(',').filter(|a| !a.is_empty()) {
        let (p, v) = a.split_once('=').unwrap();
        s = with(&s, &[(p, v.parse().unwrap())]);
    }
    let (env, _) = build(&s);
    let h0 = heavy_handover(&s, &env);
    for dt in [1e-4, 5e-5, 2.5e-5] {
        let s = with(&s, &[("solver.line_dt_s", dt)]);
        let mut p = Vec::new();
        for k in 0..16 {
            let mut h = h0;
            h.cg_velocity_bay_mps[0] += k as f64 * 1e-12;
            p.push(run_heavy(&s, &h).peak_line_tension_n);
        }
        let lo = p.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = p.iter().cloned().fold(0.0, f64::max);
        println!("{sets} dt {dt:e}: median {:.0} spread {:.1}%", median(&mut p), 100.0 * (hi - lo) / lo);
    }
}

#[test]
#[ignore]
fn explore_big_ensemble() {
    let mut prev: Option<Vec<f64>> = None;
    for dt in [2e-4, 1e-4, 5e-5, 2.5e-5, 1.25e-5] {
        let (p, st) = heavy_ensemble(dt, 64);
        let mean = p.iter().sum::<f64>() / 64.0;
        let sd = (p.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 63.0).sqrt();
        let m16: Vec<f64> = (0..4).map(|b| median(&mut p[b * 16..b * 16 + 16].to_vec())).collect();
        let mut pc = p.clone();
        let mut stc = st.clone();
        println!("dt {dt:e}: median64 {:.0} mean {:.0} sd {:.1}% medians16 {:?} stretch {:.6}", median(&mut pc), mean, 100.0 * sd / mean, m16.iter().map(|x| x.round()).collect::<Vec<_>>(), median(&mut stc));
        if let Some(q) = prev {
            let d: Vec<f64> = p.iter().zip(&q).map(|(a, b)| (a - b) / b).collect();
            let md = d.iter().sum::<f64>() / 64.0;
            println!("   paired rel diff mean {:.2}%", 100.0 * md);
        }
        prev = Some(p);
    }
}

#[test]
#[ignore]
fn explore_fields() {
    for dt in [2e-4, 1e-4, 5e-5] {
        let o = heavy_outcomes(dt, 64);
        let f = |g: &dyn Fn(&airdrop_mc::model::line::LineOutcome) -> f64| median(&mut o.iter().map(g).collect::<Vec<_>>());
        println!("dt {dt:e}: stretch {:.6} peak {:.0} margin {:.4} line_g {:.4} payload_g {:.4} sail {:.6}",
            f(&|o| o.line_stretch_time_s.unwrap()), f(&|o| o.peak_line_tension_n), f(&|o| o.tension_margin),
            f(&|o| o.peak_line_overload_g), f(&|o| o.peak_payload_overload_g), f(&|o| o.line_sail_index));
    }
}
