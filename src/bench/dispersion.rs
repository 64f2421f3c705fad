//! The default campaign's own mix as a bench figure: a fixed subset of the built-in
//! heavy-cargo dispersion's draws (gusts and random winds included, whatever the campaign file
//! holds), timed as a campaign evaluates them (model build, both phases), and the split of that
//! time into its parts.

use std::time::Duration;

use crate::campaign::engine::evaluate_physics;
use crate::campaign::CampaignSpec;
use crate::model::extraction;
use crate::model::line::{LineWorkspace, Progress};
use crate::model::wind::WindField;
use crate::model::Model;
use crate::run::Workspace;
use crate::scenario::{paths, Scenario};

use super::clock::{min_time, thread_cpu_time};
use super::Effort;

/// The name of the figure (the built-in campaign's name).
pub const NAME: &str = "heavy-cargo-dispersion";

/// Per-run seconds of the subset's draws (each the best pass over the subset, divided by its
/// size).
#[derive(Clone, Debug, PartialEq)]
pub struct DispersionCost {
    /// Draws in the subset, and how many of them have a wind (gust or random).
    pub draws: usize,
    pub windy_draws: usize,
    /// A whole run as a campaign evaluates it: the model built from the draw, both phases.
    pub run_s: f64,
    /// The same draws with the gust and the random wind set to zero.
    pub calm_run_s: f64,
    /// `Model::build` alone.
    pub build_s: f64,
    /// Phase 1 alone (in the draw's wind).
    pub phase1_s: f64,
    /// The aerodynamics of phase 2 in calm air: per run, the derivative's time with them less
    /// its time without them (`model::line::probe`), times the derivative calls.
    pub aerodynamics_s: f64,
    /// Writing the run's Parquet row (the campaign writer's cost per row, measured apart).
    pub output_s: f64,
}

impl DispersionCost {
    pub fn runs_per_s(&self) -> f64 {
        1.0 / self.run_s
    }

    /// A run's time by part, seconds per run (they add up to `run_s + output_s`): the wind
    /// (the run against the same draw in calm air), the aerodynamics of phase 2 (clocked by
    /// the probes, see [`aerodynamics_s`]), phase 1, the model build, the output row, and the
    /// line model (the rest of phase 2 in calm air: tensions, RK4, deployment bookkeeping).
    pub fn split(&self) -> [(&'static str, f64); 6] {
        let wind = self.run_s - self.calm_run_s;
        let line = self.calm_run_s - self.build_s - self.phase1_s - self.aerodynamics_s;
        [
            ("line_model", line),
            ("wind", wind),
            ("aerodynamics", self.aerodynamics_s),
            ("phase1", self.phase1_s),
            ("model_build", self.build_s),
            ("output", self.output_s),
        ]
    }
}

/// The subset's run ids: `count` ids evenly spread over the campaign's `runs` (the LHS strata
/// of every input are then spread too).
pub fn subset_run_ids(runs: u64, count: u64) -> Vec<u64> {
    let count = count.min(runs).max(1);
    (0..count).map(|i| i * runs / count).collect()
}

/// The subset's scenarios and run seeds (draws the model refuses are left out).
pub fn subset(count: u64) -> Vec<(Scenario, u64)> {
    let spec = CampaignSpec::builtin().expect("the built-in campaign is valid");
    let sampler = spec.sampler();
    let mut inputs = Vec::new();
    subset_run_ids(spec.runs, count)
        .into_iter()
        .filter_map(|id| {
            inputs.clear();
            sampler.inputs(id, &mut inputs);
            let s = spec.scenario_for(&inputs).ok()?;
            Model::build(&s).ok()?;
            Some((s, sampler.run_seed(id)))
        })
        .collect()
}

/// The draw in calm air.
fn calm(s: &Scenario) -> Scenario {
    let s = paths::set_f64(s, "wind.gust_max_mps", 0.0).expect("a valid path");
    paths::set_f64(&s, "wind.random_max_mps", 0.0).expect("a valid path")
}

/// Measure the subset (`output_s`: the writer's cost per row, measured by the caller):
/// `e.quick` 8 draws and 3 passes, else 32 draws and 5 passes; in every
/// pass the four timings alternate, so their minima come from the same stretches of the host.
pub fn dispersion_cost(e: Effort, output_s: f64) -> DispersionCost {
    let draws = subset(e.repeats(8, 32) as u64);
    let calm_draws: Vec<(Scenario, u64)> = draws.iter().map(|(s, k)| (calm(s), *k)).collect();
    let models: Vec<(Model, u64)> = draws
        .iter()
        .map(|(s, k)| (Model::build(s).expect("kept draws build"), *k))
        .collect();
    let windy_draws = models
        .iter()
        .filter(|(m, _)| !m.env.wind_field(0).is_calm())
        .count();
    let mut ws = Workspace::default();
    let mut wind = WindField::calm();
    let evaluate_all = |ws: &mut Workspace, d: &[(Scenario, u64)]| {
        for (s, seed) in d {
            std::hint::black_box(evaluate_physics(s, *seed, ws, None));
        }
    };
    // Warm the workspace's buffers.
    evaluate_all(&mut ws, &draws);
    let mut best = [Duration::MAX; 4];
    for _ in 0..e.repeats(3, 5) {
        best[0] = best[0].min(min_time(1, || evaluate_all(&mut ws, &draws)));
        best[1] = best[1].min(min_time(1, || evaluate_all(&mut ws, &calm_draws)));
        best[2] = best[2].min(min_time(1, || {
            for (s, _) in &draws {
                std::hint::black_box(Model::build(s).ok());
            }
        }));
        best[3] = best[3].min(min_time(1, || {
            for (m, seed) in &models {
                if let Some(ex) = &m.extraction {
                    let horizon = ex.time_limit_s + m.line.time_limit_s;
                    m.env.reset_wind_field(&mut wind, *seed, horizon);
                    std::hint::black_box(extraction::simulate(ex, &wind, &mut ws.extraction, None));
                }
            }
        }));
    }
    let calm_models: Vec<(Model, u64)> = calm_draws
        .iter()
        .map(|(s, k)| (Model::build(s).expect("calm draws build"), *k))
        .collect();
    let aero = aerodynamics_s(&calm_models, &mut ws);
    let per = |d: Duration| d.as_secs_f64() / draws.len().max(1) as f64;
    DispersionCost {
        draws: draws.len(),
        windy_draws,
        run_s: per(best[0]),
        calm_run_s: per(best[1]),
        build_s: per(best[2]),
        phase1_s: per(best[3]),
        aerodynamics_s: aero,
        output_s,
    }
}

/// Steps between two probes of a run's phase 2, and derivative calls per probe and variant.
const PROBE_EVERY: u64 = 25;
const PROBE_CALLS: usize = 10;

/// Seconds per run of phase 2's aerodynamics over `models` (calm draws): every
/// `PROBE_EVERY` steps of each run, the derivative at the chain's state is timed with and
/// without its aerodynamics (`model::line::probe`, on a copy of the chain: the run goes on
/// untouched), the fastest of three alternating rounds of `PROBE_CALLS` calls each; the
/// difference per call counts four times (RK4's stages) for each step up to the next probe.
pub fn aerodynamics_s(models: &[(Model, u64)], ws: &mut Workspace) -> f64 {
    let mut probe = LineWorkspace::default();
    let mut out = Vec::new();
    let mut total = 0.0;
    for (m, seed) in models {
        let horizon = m.extraction.as_ref().map_or(0.0, |e| e.time_limit_s) + m.line.time_limit_s;
        m.env.reset_wind_field(&mut ws.wind, *seed, horizon);
        let handover = match &m.extraction {
            Some(ex) => {
                let out = extraction::simulate(ex, &ws.wind, &mut ws.extraction, None);
                match out.handover {
                    Some(h) => Some(h),
                    None => continue,
                }
            }
            None => None,
        };
        if ws
            .line
            .begin(&m.line, &m.env, &ws.wind, handover.as_ref())
            .is_err()
        {
            continue;
        }
        let (mut steps, mut per_call) = (0u64, 0.0);
        loop {
            if steps.is_multiple_of(PROBE_EVERY) {
                probe.clone_from(&ws.line);
                out.resize(4 * probe.node_count(), 0.0);
                let (mut with, mut without) = (Duration::MAX, Duration::MAX);
                for _ in 0..3 {
                    let t0 = thread_cpu_time();
                    for _ in 0..PROBE_CALLS {
                        probe.probe_derivative(&mut out);
                    }
                    let t1 = thread_cpu_time();
                    for _ in 0..PROBE_CALLS {
                        probe.probe_elastic_derivative(&mut out);
                    }
                    let t2 = thread_cpu_time();
                    with = with.min(t1.saturating_sub(t0));
                    without = without.min(t2.saturating_sub(t1));
                }
                per_call = (with.as_secs_f64() - without.as_secs_f64()) / PROBE_CALLS as f64;
            }
            total += 4.0 * per_call;
            steps += 1;
            if ws.line.step(None) != Progress::Running {
                break;
            }
        }
    }
    (total / models.len().max(1) as f64).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subset_is_spread_over_the_campaign_and_windy() {
        assert_eq!(
            subset_run_ids(3700, 8),
            [0, 462, 925, 1387, 1850, 2312, 2775, 3237]
        );
        assert_eq!(subset_run_ids(5, 8), [0, 1, 2, 3, 4]);
        let d = subset(8);
        assert_eq!(d.len(), 8);
        // The default campaign disperses the gust and the random wind: its draws are windy.
        let windy = d
            .iter()
            .filter(|(s, _)| s.wind.gust_max_mps > 0.0 || s.wind.random_max_mps > 0.0)
            .count();
        assert_eq!(windy, 8);
        // Calm copies differ in the wind only.
        let c = calm(&d[0].0);
        assert_eq!((c.wind.gust_max_mps, c.wind.random_max_mps), (0.0, 0.0));
        assert_eq!(c.bay, d[0].0.bay);
    }

    /// The probes find the aerodynamics a share of phase 2: more than nothing, less than the
    /// whole calm run they are part of (timed here the same way, fastest of three).
    #[test]
    fn aerodynamics_are_a_part_of_a_calm_run() {
        let models: Vec<(Model, u64)> = subset(2)
            .iter()
            .map(|(s, k)| (Model::build(&calm(s)).unwrap(), *k))
            .collect();
        let mut ws = Workspace::default();
        let aero = aerodynamics_s(&models, &mut ws);
        let run = (0..3)
            .map(|_| {
                min_time(1, || {
                    for (m, k) in &models {
                        std::hint::black_box(crate::run::run(m, *k, &mut ws, None));
                    }
                })
                .as_secs_f64()
                    / models.len() as f64
            })
            .fold(f64::INFINITY, f64::min);
        assert!(
            aero > 0.0 && aero < run,
            "aerodynamics {aero} s of a {run} s run"
        );
    }

    #[test]
    fn split_adds_up_to_the_run() {
        let c = DispersionCost {
            draws: 8,
            windy_draws: 8,
            run_s: 10.0,
            calm_run_s: 8.0,
            build_s: 0.5,
            phase1_s: 1.0,
            aerodynamics_s: 1.5,
            output_s: 0.25,
        };
        let parts = c.split();
        let total: f64 = parts.iter().map(|(_, v)| v).sum();
        assert_eq!(total, 10.25);
        assert_eq!(parts[0], ("line_model", 5.0));
        assert_eq!(parts[1], ("wind", 2.0));
        assert_eq!(parts[2], ("aerodynamics", 1.5));
    }
}
