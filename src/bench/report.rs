//! Everything `airdrop bench` reports: the measurement as a whole, its text and JSON forms, and
//! the regression check against a committed baseline.

use crate::campaign::Physics;
use crate::error::Error;
use crate::model::line::chain::Kernel;
use crate::model::Model;
use crate::run::{self, Workspace};
use crate::scenario::Scenario;

use super::clock::reference_s;
use super::dispersion::{self, DispersionCost};
use super::machine::{cpu_model, hardware_threads};
use super::parallel::{measure_parallel, ParallelReport};
use super::workloads::{
    campaign_times, ns_per_node_step, parquet_s_per_row, reference_scenarios, scenario_cost,
    FixedEngine, ScenarioCost,
};
use super::Effort;

/// Everything `airdrop bench` reports.
#[derive(Clone, Debug)]
pub struct BenchReport {
    pub cpu: String,
    pub threads: usize,
    pub quick: bool,
    pub reference_s: f64,
    /// (segments, ns per node per RK4 step), with the kernel the CPU gets.
    pub line_ns: Vec<(u32, f64)>,
    /// That kernel, and the generic one's figure at 50 segments (the build's baseline).
    pub kernel: Kernel,
    pub line_ns_generic_50: f64,
    pub scenarios: Vec<ScenarioCost>,
    /// A fixed subset of the default campaign's draws, winds included (None: not measured).
    pub dispersion: Option<DispersionCost>,
    /// The heavy-cargo campaign on 1 thread and on all (ABBA quartets).
    pub parallel: ParallelReport,
    /// Per-row cost of writing Parquet parts over the per-run cost of a campaign run (one
    /// thread of CPU each).
    pub writer_over_run: f64,
    /// Per-row cost of a campaign without physics (sampling, the scenario built from the draw,
    /// the channel, the writer) over the per-run cost of the real one.
    pub overhead_over_run: f64,
}

impl BenchReport {
    pub fn ns_per_node_step_50(&self) -> f64 {
        self.line_ns
            .iter()
            .find(|(n, _)| *n == 50)
            .map(|(_, v)| *v)
            .unwrap_or(f64::NAN)
    }
    pub fn parallel_speedup(&self) -> f64 {
        self.parallel.speedup()
    }

    /// Time-like figures divided by the reference time (dimensionless; larger is slower).
    pub fn normalised(&self) -> Vec<(String, f64)> {
        let r = self.reference_s;
        let mut v = vec![(
            "line_node_step_50".to_string(),
            self.ns_per_node_step_50() * 1e-9 / r,
        )];
        for s in &self.scenarios {
            v.push((format!("run_{}", s.name), s.run_s / r));
        }
        if let Some(d) = &self.dispersion {
            v.push((format!("run_{}", dispersion::NAME), d.run_s / r));
        }
        v.push((
            "campaign_run_1thread".to_string(),
            self.parallel.best_one_cpu_s() / self.parallel.campaign_runs as f64 / r,
        ));
        v
    }

    pub fn to_json(&self) -> serde_json::Value {
        use serde_json::{json, Map, Value};
        let mut rps = Map::new();
        let mut p1 = Map::new();
        for s in &self.scenarios {
            rps.insert(s.name.to_string(), json!(s.runs_per_s()));
            if let Some(f) = s.phase1_over_phase2() {
                p1.insert(s.name.to_string(), json!(f));
            }
        }
        let mut split = Map::new();
        if let Some(d) = &self.dispersion {
            rps.insert(dispersion::NAME.to_string(), json!(d.runs_per_s()));
            for (k, v) in d.split() {
                split.insert(k.to_string(), json!(v));
            }
            split.insert("draws".to_string(), json!(d.draws));
            split.insert("windy_draws".to_string(), json!(d.windy_draws));
        }
        let mut line = Map::new();
        for (n, v) in &self.line_ns {
            line.insert(n.to_string(), json!(v));
        }
        let mut norm = Map::new();
        for (k, v) in self.normalised() {
            norm.insert(k, json!(v));
        }
        let mut out = json!({
            "cpu": self.cpu,
            "threads": self.threads,
            "quick": self.quick,
            "reference_ns": self.reference_s * 1e9,
            "ns_per_node_step": self.ns_per_node_step_50(),
            "kernel": format!("{:?}", self.kernel).to_lowercase(),
            "ns_per_node_step_generic": self.line_ns_generic_50,
            "ns_per_node_step_by_segments": Value::Object(line),
            "runs_per_s_per_core": Value::Object(rps),
            "heavy_cargo_dispersion_split_s": Value::Object(split),
            "phase1_over_phase2": Value::Object(p1),
            "writer_over_run": self.writer_over_run,
            "overhead_over_run": self.overhead_over_run,
            "normalised": Value::Object(norm),
        });
        if let (Some(o), Value::Object(par)) = (out.as_object_mut(), self.parallel.to_json()) {
            o.extend(par);
        }
        out
    }

    pub fn to_text(&self) -> String {
        let mut o = String::new();
        o.push_str(&format!(
            "machine: {} ({} hardware threads){}\n",
            self.cpu,
            self.threads,
            if self.quick { ", quick form" } else { "" }
        ));
        o.push_str(&format!(
            "reference computation: {:.1} us\n",
            self.reference_s * 1e6
        ));
        let kernel = format!("{:?}", self.kernel).to_lowercase();
        for (n, v) in &self.line_ns {
            o.push_str(&format!(
                "line model, {n:>3} segments: {v:6.1} ns per node per RK4 step ({kernel} kernel)\n"
            ));
        }
        if self.kernel != Kernel::Generic {
            o.push_str(&format!(
                "line model,  50 segments: {:6.1} ns per node per RK4 step (generic kernel, bit-identical results)\n",
                self.line_ns_generic_50
            ));
        }
        for s in &self.scenarios {
            o.push_str(&format!(
                "{}: {:.1} runs/s per core ({:.2} ms per run)",
                s.name,
                s.runs_per_s(),
                s.run_s * 1e3
            ));
            if let Some(f) = s.phase1_over_phase2() {
                o.push_str(&format!(", phase 1 = {:.1} % of phase 2", f * 100.0));
            }
            o.push('\n');
        }
        if let Some(d) = &self.dispersion {
            o.push_str(&format!(
                "{} ({} of its draws, {} windy): {:.1} runs/s per core ({:.2} ms per run); split:",
                dispersion::NAME,
                d.draws,
                d.windy_draws,
                d.runs_per_s(),
                d.run_s * 1e3
            ));
            for (k, v) in d.split() {
                o.push_str(&format!(" {} {:.3} ms,", k.replace('_', " "), v * 1e3));
            }
            o.pop();
            o.push('\n');
        }
        o.push_str(&self.parallel.to_text());
        o.push_str(&format!(
            "Parquet writing per row: {:.2} % of a run; everything but the physics (sampling, \
             scenario from the draw, channel, writer): {:.2} %\n",
            self.writer_over_run * 100.0,
            self.overhead_over_run * 100.0
        ));
        o
    }
}

/// Measure everything.
pub fn measure(e: Effort) -> Result<BenchReport, Error> {
    let threads = hardware_threads();
    let reference = reference_s(e);
    let segs: &[u32] = if e.quick { &[50] } else { &[20, 50, 100, 200] };
    let kernel = Kernel::detect();
    let line_ns = segs
        .iter()
        .map(|&n| (n, ns_per_node_step(n, kernel, e)))
        .collect();
    let line_ns_generic_50 = if kernel == Kernel::Generic {
        f64::NAN
    } else {
        ns_per_node_step(50, Kernel::Generic, e)
    };
    let scenarios = reference_scenarios()
        .iter()
        .map(|(n, s)| scenario_cost(n, s, e))
        .collect();
    let parallel = measure_parallel(e.parallel_campaign_runs(), e.parallel_quartets(), &Physics)?;
    // A real, fully filled row for the writer measurement.
    let model = Model::build(&Scenario::heavy_cargo()).expect("heavy cargo builds");
    let row = run::run(&model, 0, &mut Workspace::default(), None);
    let fixed_runs = if e.quick { 2000 } else { 20000 };
    let fixed = FixedEngine(row);
    let mut writer = f64::MAX;
    for _ in 0..e.repeats(2, 3) {
        writer = writer.min(campaign_times(fixed_runs, 1, &fixed)?.1);
    }
    let run_cpu_s = parallel.best_one_cpu_s() / parallel.campaign_runs as f64;
    let overhead_over_run = (writer / fixed_runs as f64) / run_cpu_s;
    let writer_s_per_row = parquet_s_per_row(&fixed.0, e)?;
    let writer_over_run = writer_s_per_row / run_cpu_s;
    let dispersion = Some(dispersion::dispersion_cost(e, writer_s_per_row));
    Ok(BenchReport {
        cpu: cpu_model(),
        threads,
        quick: e.quick,
        reference_s: reference,
        line_ns,
        kernel,
        line_ns_generic_50,
        scenarios,
        dispersion,
        parallel,
        writer_over_run,
        overhead_over_run,
    })
}
/// Compare the normalised figures with a baseline (the `normalised` object of a committed
/// `airdrop bench --json` output). Returns the figures more than `factor` times slower.
pub fn regressions(
    report: &BenchReport,
    baseline: &serde_json::Value,
    factor: f64,
) -> Result<Vec<String>, String> {
    let base = baseline
        .get("normalised")
        .and_then(|v| v.as_object())
        .ok_or("baseline has no \"normalised\" object")?;
    let mut bad = Vec::new();
    for (k, now) in report.normalised() {
        let Some(was) = base.get(&k).and_then(|v| v.as_f64()) else {
            return Err(format!("baseline has no normalised figure {k:?}"));
        };
        if now.is_nan() || now > factor * was {
            bad.push(format!(
                "{k}: {now:.4} reference units, baseline {was:.4} ({:.2}x, limit {factor}x)",
                now / was
            ));
        }
    }
    Ok(bad)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::parallel::Quartet;

    fn report(reference_s: f64, line_ns: f64, run_s: f64) -> BenchReport {
        BenchReport {
            cpu: "test".into(),
            threads: 2,
            quick: true,
            reference_s,
            line_ns: vec![(50, line_ns)],
            kernel: Kernel::Generic,
            line_ns_generic_50: f64::NAN,
            scenarios: vec![ScenarioCost {
                name: "heavy-cargo",
                run_s,
                phase1_s: Some(run_s / 4.0),
            }],
            dispersion: None,
            parallel: ParallelReport {
                threads: 2,
                campaign_runs: 10,
                quartets: vec![Quartet {
                    one_s: [10.0 * run_s; 2],
                    all_s: [5.0 * run_s; 2],
                    one_cpu_s: [10.0 * run_s; 2],
                    all_cpu_s: [10.0 * run_s; 2],
                }],
            },
            writer_over_run: 0.001,
            overhead_over_run: 0.002,
        }
    }

    /// The check compares ratios to the reference: a machine twice as slow everywhere passes,
    /// one figure 2.5x slower at the same reference fails, and names that figure only.
    #[test]
    fn regression_check_is_relative_to_the_reference() {
        let base = report(1e-4, 40.0, 0.01).to_json();
        let slow_machine = report(2e-4, 80.0, 0.02);
        assert_eq!(
            regressions(&slow_machine, &base, 2.0).unwrap(),
            Vec::<String>::new()
        );
        let slow_line = report(1e-4, 100.0, 0.01);
        let bad = regressions(&slow_line, &base, 2.0).unwrap();
        assert_eq!(bad.len(), 1, "{bad:?}");
        assert!(bad[0].starts_with("line_node_step_50"), "{bad:?}");
        // A NaN figure (a broken measurement) is a failure, not a pass.
        let broken = report(1e-4, f64::NAN, 0.01);
        assert_eq!(regressions(&broken, &base, 2.0).unwrap().len(), 1);
        // A baseline missing a figure is refused rather than silently passed.
        let mut partial = base.clone();
        partial["normalised"]
            .as_object_mut()
            .unwrap()
            .remove("run_heavy-cargo");
        assert!(regressions(&slow_machine, &partial, 2.0).is_err());
    }

    #[test]
    fn derived_figures() {
        let r = report(1e-4, 40.0, 0.01);
        assert_eq!(r.parallel_speedup(), 2.0);
        assert_eq!(r.scenarios[0].runs_per_s(), 100.0);
        // phase 1 = run/4, so phase 2 = 3 run/4.
        assert!((r.scenarios[0].phase1_over_phase2().unwrap() - 1.0 / 3.0).abs() < 1e-15);
    }
}
