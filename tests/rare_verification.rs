//! Verification of subset simulation and importance sampling on limit states with known
//! probabilities (in standard normal space, over closures): the linear limit state
//! `g = beta - (u_1 + ... + u_d) / sqrt(d)` (P = Phi(-beta)) in 2 and 10 dimensions and the
//! four-branch series system, whose probability a one-dimensional quadrature gives.
//!
//! Tolerances: a single estimate within 3 of its reported CoVs of the truth; over 50 seeded
//! replications, the mean within 3 standard errors of the replications (plus the method's
//! O(1/N) bias, bounded by 10 % at N = 1000 in Au and Beck's study) and the reported CoV within
//! a factor 1.5 of the CoV observed across replications.

use airdrop_mc::analytic::AnalyticModel;
use airdrop_mc::campaign::normal::{normal_pdf, normal_sf};
use airdrop_mc::rare::importance::{IsAccumulator, Proposal};
use airdrop_mc::rare::metropolis::DEFAULT_PROPOSAL_WIDTH;
use airdrop_mc::rare::subset::{self, Config, Place};
use airdrop_mc::scenario::{Analytic, AnalyticFunction};

fn config() -> Config {
    Config {
        runs_per_level: 1000,
        p0: 0.1,
        max_levels: 20,
        proposal_width: DEFAULT_PROPOSAL_WIDTH,
    }
}

/// An analytic scenario's function as the limit state of the point `u` (its inputs are unit
/// normals, so u is x).
fn analytic(
    function: AnalyticFunction,
    beta: Option<f64>,
    k: Option<f64>,
) -> impl Fn(&Place<'_>) -> Result<Option<f64>, String> + Sync {
    move |p: &Place<'_>| {
        let m = AnalyticModel::build(&Analytic {
            function,
            x: p.u.to_vec(),
            a: None,
            b: None,
            coefficients: Vec::new(),
            beta,
            k,
        })
        .map_err(|e| e.to_string())?;
        Ok(Some(m.evaluate()))
    }
}

fn linear(beta: f64) -> impl Fn(&Place<'_>) -> Result<Option<f64>, String> + Sync {
    analytic(AnalyticFunction::LimitLinear, Some(beta), None)
}

fn four_branch(k: f64) -> impl Fn(&Place<'_>) -> Result<Option<f64>, String> + Sync {
    analytic(AnalyticFunction::FourBranch, None, Some(k))
}

/// The four-branch probability by quadrature: with `a = (x1 + x2)/sqrt 2` and
/// `b = (x1 - x2)/sqrt 2` independent standard normals, failure is `|b| > k/2` or
/// `|a| > 3 + 0.2 b^2`, so `P = 2 Phi(-k/2) + int_{-k/2}^{k/2} phi(b) 2 Phi(-(3 + 0.2 b^2)) db`
/// (composite Simpson, 4000 panels: error far below 1e-9 of P).
fn four_branch_reference(k: f64) -> f64 {
    let n = 4000;
    let (lo, hi) = (-k / 2.0, k / 2.0);
    let h = (hi - lo) / n as f64;
    let f = |b: f64| normal_pdf(b) * 2.0 * normal_sf(3.0 + 0.2 * b * b);
    let mut s = f(lo) + f(hi);
    for i in 1..n {
        s += f(lo + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    2.0 * normal_sf(k / 2.0) + s * h / 3.0
}

struct Replications {
    first: (f64, f64),
    mean: f64,
    observed_cov: f64,
    mean_reported_cov: f64,
}

fn replicate(
    dim: usize,
    g: &(dyn Fn(&Place<'_>) -> Result<Option<f64>, String> + Sync),
) -> Replications {
    let reps: Vec<(f64, f64)> = (1..=50u64)
        .map(|seed| {
            let out = subset::run(&config(), dim, seed, g).unwrap();
            assert!(out.converged, "seed {seed}: {:?}", out.levels);
            (out.estimate.probability, out.estimate.cov.unwrap())
        })
        .collect();
    let n = reps.len() as f64;
    let mean = reps.iter().map(|r| r.0).sum::<f64>() / n;
    let sd = (reps.iter().map(|r| (r.0 - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    Replications {
        first: reps[0],
        mean,
        observed_cov: sd / mean,
        mean_reported_cov: reps.iter().map(|r| r.1).sum::<f64>() / n,
    }
}

fn check(name: &str, truth: f64, r: &Replications) {
    eprintln!(
        "{name}: truth {truth:.4e}; seed 1 {:.4e} (CoV {:.3}); mean of 50 {:.4e}; CoV reported {:.3}, observed {:.3}",
        r.first.0, r.first.1, r.mean, r.mean_reported_cov, r.observed_cov
    );
    let (p, cov) = r.first;
    assert!(
        (p - truth).abs() <= 3.0 * cov * truth,
        "{name}: {p} vs {truth}, CoV {cov}"
    );
    let se_mean = r.observed_cov * r.mean / 50f64.sqrt();
    assert!(
        (r.mean - truth).abs() <= 3.0 * se_mean + 0.1 * truth,
        "{name}: mean {} vs {truth} (se {se_mean})",
        r.mean
    );
    let ratio = r.mean_reported_cov / r.observed_cov;
    assert!(
        (1.0 / 1.5..=1.5).contains(&ratio),
        "{name}: reported/observed CoV {ratio}"
    );
}

#[test]
fn subset_on_the_linear_limit_state() {
    for dim in [2usize, 10] {
        for beta in [3.0, 4.0, 4.75] {
            let r = replicate(dim, &linear(beta));
            check(
                &format!("linear d = {dim}, beta = {beta}"),
                normal_sf(beta),
                &r,
            );
        }
    }
}

#[test]
fn subset_on_the_four_branch_system() {
    let truth = four_branch_reference(7.0);
    // The literature's Monte Carlo value (10^6 runs, Echard et al. 2011): 2.233e-3.
    assert!((truth - 2.233e-3).abs() < 0.05e-3, "{truth}");
    let r = replicate(2, &four_branch(7.0));
    check("four-branch k = 7", truth, &r);
}

#[test]
fn importance_sampling_on_the_linear_limit_state() {
    for dim in [2usize, 10] {
        let beta = 4.0;
        let design = beta / (dim as f64).sqrt();
        let proposal = Proposal {
            shift: vec![design; dim],
            scale: vec![1.0; dim],
        };
        let mut acc = IsAccumulator::default();
        let mut stream = airdrop_mc::rng::xoshiro(17);
        let mut u = Vec::new();
        for _ in 0..10_000 {
            proposal.draw(&mut stream, &mut u);
            let g = beta - u.iter().sum::<f64>() / (dim as f64).sqrt();
            acc.add(proposal.log_weight(&u).exp(), Some(g < 0.0));
        }
        let e = acc.estimate();
        let truth = normal_sf(beta);
        eprintln!(
            "importance d = {dim}: {:.4e} +- {:.2e} (truth {truth:.4e}), ESS {:.0} of {} failing runs",
            e.probability, e.std_error, e.ess, e.failures
        );
        assert!((e.probability - truth).abs() <= 3.0 * e.std_error);
        assert!(e.ess > 100.0);
    }
}
