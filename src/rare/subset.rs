//! Subset simulation (Au and Beck 2001): the failure probability `P(g < 0)` as a product of
//! conditional probabilities of nested domains `g <= b_1 <= b_2 ... <= 0`.
//!
//! - Level 0: `N` independent standard normal points.
//! - After each level, its states are sorted by `g`; the next threshold `b` is the midpoint of
//!   the `Nc`-th and `(Nc + 1)`-th smallest values, `Nc = p0 N`. When `b <= 0` the failure
//!   domain is reached: the level's states with `g < 0` give the last conditional probability.
//! - Otherwise the `Nc` smallest states seed `Nc` chains of `Ns = N / Nc` modified Metropolis
//!   steps ([`crate::rare::metropolis`]) conditioned on `g <= b`: the next level's `N` states.
//! - Up to `max_levels` levels (level 0 included); a failed run (no `g`) counts as outside
//!   every domain at level 0 and as a rejected proposal in a chain.
//!
//! Every evaluation has a run_id fixed by its place: level `L` holds run_ids `L N .. (L+1) N`,
//! chain `c` of it `L N + c Ns ..`, and a step draws its numbers from its run_id's stream. So
//! the whole computation is a function of (seed, g): the chains of a level run in parallel with
//! any thread count, and a driver handed the `g` of runs already done replays them without
//! evaluating and continues where they end (the campaign's resume).

use rayon::prelude::*;

use crate::rare::estimate::{self, Estimate, LevelEstimate};
use crate::rare::metropolis;
use crate::rare::normal_space::standard_normal;
use crate::rng;

/// Subset simulation's parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    /// `N`: states per level.
    pub runs_per_level: u64,
    /// `p0`: the target conditional probability of each level.
    pub p0: f64,
    /// Most levels, level 0 included.
    pub max_levels: u32,
    /// Width of the uniform component proposal.
    pub proposal_width: f64,
}

impl Config {
    /// `Nc = p0 N`, the chains of a level.
    pub fn chains(&self) -> u64 {
        (self.p0 * self.runs_per_level as f64).round() as u64
    }
    /// `Ns = N / Nc`, the steps of a chain.
    pub fn steps(&self) -> u64 {
        self.runs_per_level / self.chains()
    }
    /// Why the parameters cannot run, as (key, rule): `p0 N` whole and at least 1, `N` a
    /// multiple of it, `p0` in (0, 0.5].
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        if !(self.p0 > 0.0 && self.p0 <= 0.5) {
            return Err(("p0", "must lie in (0, 0.5]".into()));
        }
        let nc = self.p0 * self.runs_per_level as f64;
        if self.runs_per_level < 2 || nc < 1.0 || (nc - nc.round()).abs() > 1e-9 {
            return Err((
                "runs_per_level",
                format!("p0 * runs_per_level must be a whole number >= 1 (the chains of a level; p0 = {})", self.p0),
            ));
        }
        if !self.runs_per_level.is_multiple_of(self.chains()) {
            return Err((
                "runs_per_level",
                format!(
                    "must be a multiple of p0 * runs_per_level = {} (each chain has the same number of steps)",
                    self.chains()
                ),
            ));
        }
        if !(1..=64).contains(&self.max_levels) {
            return Err(("max_levels", "must lie in [1, 64]".into()));
        }
        if !(self.proposal_width > 0.0 && self.proposal_width <= 20.0) {
            return Err(("proposal_width", "must lie in (0, 20]".into()));
        }
        Ok(())
    }
    /// The run_id of step `step` (0-based) of chain `chain` of `level` (level 0: point `step`
    /// of chain 0).
    pub fn run_id(&self, level: u32, chain: u64, step: u64) -> u64 {
        level as u64 * self.runs_per_level + chain * self.steps() + step
    }
    /// The largest number of runs (every level).
    pub fn max_runs(&self) -> u64 {
        self.runs_per_level * self.max_levels as u64
    }
}

/// Where one evaluation sits: what a row records besides its run.
#[derive(Clone, Debug, PartialEq)]
pub struct Place<'a> {
    pub run_id: u64,
    pub level: u32,
    /// `None` at level 0 (independent draws).
    pub chain: Option<u64>,
    /// 1-based step of the chain (`None` at level 0).
    pub step: Option<u64>,
    /// The point in standard normal space.
    pub u: &'a [f64],
    /// The level's domain `g <= threshold` (infinite at level 0).
    pub threshold: f64,
}

/// The limit state of one run: `Ok(Some(g))`, `Ok(None)` for a failed run, `Err` to stop
/// (e.g. a write error), which the driver returns.
pub type Evaluate<'f> = dyn Fn(&Place<'_>) -> Result<Option<f64>, String> + Sync + 'f;

/// A state of a level: its point and its `g` (`None`: a failed run, outside every domain).
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    pub u: Vec<f64>,
    pub g: Option<f64>,
}

/// What a subset simulation found.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Outcome {
    pub levels: Vec<LevelEstimate>,
    pub estimate: Estimate,
    /// The last level reached the failure domain (`b <= 0`); false: stopped at `max_levels`.
    pub converged: bool,
    /// Runs evaluated (rows).
    pub runs: u64,
    /// Failed runs (no limit-state value): outside the domain at level 0, rejected proposals
    /// in chains.
    pub failed_runs: u64,
    /// Chain steps whose candidate was accepted, of all chain steps.
    pub accepted_steps: u64,
    pub chain_steps: u64,
    /// The failing state closest to the origin (the most likely failure point found): the
    /// design point an importance-sampling proposal can be centred on.
    pub design_point: Option<Vec<f64>>,
}

fn sort_key(g: Option<f64>) -> f64 {
    g.unwrap_or(f64::INFINITY)
}

/// Run subset simulation in `dim` dimensions with `seed`, calling `eval` for every run in a
/// deterministic place (in parallel on the current rayon pool).
pub fn run(cfg: &Config, dim: usize, seed: u64, eval: &Evaluate<'_>) -> Result<Outcome, String> {
    let n = cfg.runs_per_level;
    let nc = cfg.chains() as usize;
    let ns = cfg.steps() as usize;
    let stream = |run_id: u64| {
        rng::xoshiro(rng::derive_seed(
            rng::run_seed(seed, run_id),
            rng::stream::SAMPLER,
        ))
    };
    let mut failed_runs = 0u64;
    let mut accepted_steps = 0u64;
    let mut chain_steps = 0u64;

    // Level 0: independent draws, one chain of one state each for the estimator.
    let mut states: Vec<State> = (0..n)
        .into_par_iter()
        .map(|i| {
            let mut s = stream(i);
            let u: Vec<f64> = (0..dim).map(|_| standard_normal(&mut s)).collect();
            let g = eval(&Place {
                run_id: i,
                level: 0,
                chain: None,
                step: None,
                u: &u,
                threshold: f64::INFINITY,
            })?;
            Ok(State { u, g })
        })
        .collect::<Result<_, String>>()?;
    failed_runs += states.iter().filter(|s| s.g.is_none()).count() as u64;
    let mut chain_len = 1usize;
    let mut levels = Vec::new();
    let converged;
    let mut level = 0u32;
    loop {
        let mut order: Vec<usize> = (0..states.len()).collect();
        order.sort_by(|&a, &b| {
            sort_key(states[a].g)
                .total_cmp(&sort_key(states[b].g))
                .then(a.cmp(&b))
        });
        let gs = |k: usize| sort_key(states[order[k]].g);
        let b = 0.5 * (gs(nc - 1) + gs(nc));
        let chains_of = |pred: &dyn Fn(&State) -> bool| -> Vec<Vec<bool>> {
            states
                .chunks(chain_len)
                .map(|c| c.iter().map(pred).collect())
                .collect()
        };
        let last = b <= 0.0 || level + 1 >= cfg.max_levels || !gs(nc - 1).is_finite();
        if last {
            converged = b <= 0.0;
            let ind = chains_of(&|s: &State| s.g.is_some_and(|g| g < 0.0));
            levels.push(estimate::level_estimate(level, 0.0, &ind));
            break;
        }
        let ind = chains_of(&|s: &State| s.g.is_some_and(|g| g <= b));
        levels.push(estimate::level_estimate(level, b, &ind));
        level += 1;
        let seeds: Vec<State> = order[..nc].iter().map(|&k| states[k].clone()).collect();
        let chains: Vec<(Vec<State>, u64, u64)> = seeds
            .into_par_iter()
            .enumerate()
            .map(|(c, seed_state)| {
                let mut cur = seed_state;
                let mut out = Vec::with_capacity(ns);
                let (mut failed, mut accepted) = (0u64, 0u64);
                let mut cand = Vec::with_capacity(dim);
                for s in 0..ns {
                    let run_id = cfg.run_id(level, c as u64, s as u64);
                    metropolis::candidate(
                        &cur.u,
                        cfg.proposal_width,
                        &mut stream(run_id),
                        &mut cand,
                    );
                    let g = eval(&Place {
                        run_id,
                        level,
                        chain: Some(c as u64),
                        step: Some(s as u64 + 1),
                        u: &cand,
                        threshold: b,
                    })?;
                    failed += g.is_none() as u64;
                    if g.is_some_and(|g| g <= b) {
                        accepted += 1;
                        cur = State { u: cand.clone(), g };
                    }
                    out.push(cur.clone());
                }
                Ok((out, failed, accepted))
            })
            .collect::<Result<_, String>>()?;
        states.clear();
        for (c, f, a) in chains {
            states.extend(c);
            failed_runs += f;
            accepted_steps += a;
            chain_steps += ns as u64;
        }
        chain_len = ns;
    }
    let design_point = states
        .iter()
        .filter(|s| s.g.is_some_and(|g| g < 0.0))
        .min_by(|a, b| {
            let r = |s: &State| s.u.iter().map(|x| x * x).sum::<f64>();
            r(a).total_cmp(&r(b))
        })
        .map(|s| s.u.clone());
    Ok(Outcome {
        estimate: estimate::combine(&levels),
        runs: n * (level as u64 + 1),
        levels,
        converged,
        failed_runs,
        accepted_steps,
        chain_steps,
        design_point,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::normal::normal_sf;

    fn cfg(n: u64) -> Config {
        Config {
            runs_per_level: n,
            p0: 0.1,
            max_levels: 20,
            proposal_width: metropolis::DEFAULT_PROPOSAL_WIDTH,
        }
    }

    fn linear(beta: f64) -> impl Fn(&Place<'_>) -> Result<Option<f64>, String> + Sync {
        move |p: &Place<'_>| {
            let d = p.u.len() as f64;
            Ok(Some(beta - p.u.iter().sum::<f64>() / d.sqrt()))
        }
    }

    #[test]
    fn the_config_is_checked() {
        assert!(cfg(1000).check().is_ok());
        assert_eq!(cfg(1005).check().unwrap_err().0, "runs_per_level");
        assert_eq!(cfg(5).check().unwrap_err().0, "runs_per_level");
        assert_eq!(
            Config {
                p0: 0.7,
                ..cfg(1000)
            }
            .check()
            .unwrap_err()
            .0,
            "p0"
        );
    }

    /// The linear limit state with beta = 3 in 2-d: P = Phi(-3); the estimate lies within 3
    /// of its reported CoVs, with the levels' thresholds decreasing to 0.
    #[test]
    fn linear_limit_state_within_three_cov() {
        let out = run(&cfg(1000), 2, 1, &linear(3.0)).unwrap();
        let truth = normal_sf(3.0);
        let p = out.estimate.probability;
        let cov = out.estimate.cov.unwrap();
        assert!(out.converged);
        assert!(
            (p - truth).abs() <= 3.0 * cov * truth,
            "p {p} truth {truth} cov {cov}"
        );
        // log(1.35e-3) / log(0.1) = 2.9: three or four levels.
        assert!((3..=4).contains(&out.levels.len()), "{:?}", out.levels);
        assert!(out
            .levels
            .windows(2)
            .all(|w| w[0].threshold > w[1].threshold));
        assert_eq!(out.runs, 1000 * out.levels.len() as u64);
        let dp = out.design_point.unwrap();
        // The design point of the linear state is (beta / sqrt 2)(1, 1): the failing state
        // nearest the origin lies just beyond it.
        let r = dp.iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!((3.0..3.6).contains(&r), "{dp:?}");
    }

    /// The same rows and estimate whatever the thread count, and a driver handed the g of
    /// the first runs (a resume) evaluates only the others and finds the same outcome.
    #[test]
    fn deterministic_across_threads_and_replay() {
        let record = |threads: usize| {
            let rows = std::sync::Mutex::new(Vec::new());
            let g = linear(3.5);
            let eval = |p: &Place<'_>| {
                let v = g(p)?;
                rows.lock().unwrap().push((p.run_id, p.u.to_vec(), v));
                Ok(v)
            };
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let out = pool.install(|| run(&cfg(500), 3, 9, &eval)).unwrap();
            let mut rows = rows.into_inner().unwrap();
            rows.sort_by_key(|r| r.0);
            (out, rows)
        };
        let (a, ra) = record(1);
        let (b, rb) = record(2);
        assert_eq!(a, b);
        assert_eq!(ra.len(), rb.len());
        for (x, y) in ra.iter().zip(&rb) {
            assert_eq!(x.0, y.0);
            assert!(x
                .1
                .iter()
                .zip(&y.1)
                .all(|(p, q)| p.to_bits() == q.to_bits()));
        }
        // Replay the first 1234 runs from the record.
        let evaluated = std::sync::atomic::AtomicU64::new(0);
        let g = linear(3.5);
        let eval = |p: &Place<'_>| {
            if p.run_id < 1234 {
                let r = &ra[p.run_id as usize];
                assert_eq!(r.1, p.u, "replayed point of run {}", p.run_id);
                return Ok(r.2);
            }
            evaluated.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            g(p)
        };
        let c = run(&cfg(500), 3, 9, &eval).unwrap();
        assert_eq!(c, a);
        assert_eq!(evaluated.into_inner(), a.runs - 1234);
    }

    /// Failed runs are rejected proposals: counted, never a seed, never in the domain.
    #[test]
    fn failed_runs_are_rejected_and_counted() {
        let g = linear(3.0);
        let eval = |p: &Place<'_>| {
            if p.run_id % 7 == 3 {
                return Ok(None);
            }
            g(p)
        };
        let out = run(&cfg(1000), 2, 5, &eval).unwrap();
        let expected = (0..out.runs).filter(|i| i % 7 == 3).count() as u64;
        assert_eq!(out.failed_runs, expected);
        // Random failures independent of u thin every level by 1/7 at level 0 only (chains
        // repeat their state): the estimate stays within 3 CoV of (6/7) Phi(-3) .. Phi(-3).
        let p = out.estimate.probability;
        let cov = out.estimate.cov.unwrap();
        let truth = normal_sf(3.0);
        assert!(
            p > truth * 6.0 / 7.0 * (1.0 - 3.0 * cov) && p < truth * (1.0 + 3.0 * cov),
            "{p}"
        );
    }

    #[test]
    fn stops_at_max_levels() {
        let out = run(
            &Config {
                max_levels: 2,
                ..cfg(200)
            },
            2,
            1,
            &linear(6.0),
        )
        .unwrap();
        assert!(!out.converged);
        assert_eq!(out.levels.len(), 2);
        assert_eq!(out.runs, 400);
    }
}
