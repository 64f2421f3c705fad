//! Samplers and distributions, statistically: each distribution's mean, variance (or
//! frequencies) and bounds under each sampler, with tolerances derived from the sample size;
//! LHS strata each hit once; Sobol points balanced (one per elementary interval).
//!
//! Tolerances: 5 standard errors (a false alarm has probability below 1e-6 per check, and the
//! seeds are fixed, so the test is deterministic). Standard errors are those of simple random
//! sampling, sigma / sqrt(n) for the mean and sqrt((m4 - s^4) / n) for the variance (m4 the
//! sample's fourth central moment), times a design factor: 1 for random; sqrt(n / (n - 1)) for
//! LHS (Owen 1997: an LHS mean has at most n / (n - 1) times the variance of random sampling);
//! sqrt(3) for scrambled Sobol (Owen 1997: a scrambled (0, m, 1)-net in base 2 has at most
//! b^t ((b + 1) / (b - 1))^s = 3 times it, s = 1 per coordinate). Plain Sobol puts one point in
//! each of the n strata of every coordinate, a stratified sample, whose error is below the same.

use airdrop_mc::campaign::dist::Distribution;
use airdrop_mc::campaign::normal::normal_pdf;
use airdrop_mc::campaign::sampling::{Sampler, SamplerKind};

const N: u64 = 4096;

fn dists() -> Vec<Distribution> {
    vec![
        Distribution::Uniform {
            low: -2.0,
            high: 3.0,
        },
        Distribution::Normal {
            mean: 10.0,
            sigma: 2.0,
        },
        Distribution::TruncatedNormal {
            mean: 0.08,
            sigma: 0.015,
            low: Some(0.05),
            high: Some(0.1),
        },
        Distribution::TruncatedNormal {
            mean: 1.0,
            sigma: 1.0,
            low: Some(2.5),
            high: None,
        },
        Distribution::Lognormal {
            mu: 9.66,
            sigma: 0.3,
        },
        Distribution::Triangular {
            low: 0.1,
            mode: 0.11,
            high: 0.14,
        },
        Distribution::Choice {
            values: vec![0.45, 0.467, 0.48],
            weights: Some(vec![1.0, 2.0, 1.0]),
        },
        Distribution::Fixed { value: 1200.0 },
    ]
}

/// The distributions under made-up paths `input_0`, `input_1`, ... (a sampler keys its draws by
/// path).
fn named(ds: &[Distribution]) -> Vec<(String, Distribution)> {
    ds.iter()
        .enumerate()
        .map(|(d, x)| (format!("input_{d}"), x.clone()))
        .collect()
}

fn design_factor(kind: SamplerKind, scramble: bool) -> f64 {
    match (kind, scramble) {
        (SamplerKind::Random, _) => 1.0,
        (SamplerKind::Lhs, _) => (N as f64 / (N as f64 - 1.0)).sqrt(),
        (SamplerKind::Sobol, _) => 3f64.sqrt(),
        (
            SamplerKind::Grid
            | SamplerKind::Saltelli
            | SamplerKind::Subset
            | SamplerKind::Importance,
            _,
        ) => unreachable!(),
    }
}

fn columns(s: &Sampler, dims: usize) -> Vec<Vec<f64>> {
    let mut cols = vec![Vec::with_capacity(N as usize); dims];
    let mut x = Vec::new();
    for id in 0..N {
        s.inputs(id, &mut x);
        for (d, v) in x.iter().enumerate() {
            cols[d].push(*v);
        }
    }
    cols
}

#[test]
fn moments_and_bounds_under_every_sampler() {
    let ds = dists();
    for (kind, scramble) in [
        (SamplerKind::Random, false),
        (SamplerKind::Lhs, false),
        (SamplerKind::Sobol, true),
        (SamplerKind::Sobol, false),
    ] {
        let s = Sampler::new(kind, N, 2024, scramble, named(&ds));
        let f = design_factor(kind, scramble);
        let n = N as f64;
        for (d, xs) in columns(&s, ds.len()).iter().enumerate() {
            let tag = format!("{kind:?} scramble={scramble} {}", ds[d].describe());
            let (lo, hi) = ds[d].support();
            assert!(
                xs.iter().all(|x| x.is_finite() && *x >= lo && *x <= hi),
                "{tag}: bounds"
            );
            if let Distribution::Choice { values, weights } = &ds[d] {
                let w = weights.clone().unwrap();
                let total: f64 = w.iter().sum();
                assert!(
                    xs.iter().all(|x| values.contains(x)),
                    "{tag}: only the values"
                );
                for (v, wi) in values.iter().zip(&w) {
                    let p = wi / total;
                    let freq = xs.iter().filter(|x| *x == v).count() as f64 / n;
                    let tol = 5.0 * f * (p * (1.0 - p) / n).sqrt();
                    assert!(
                        (freq - p).abs() <= tol,
                        "{tag}: P({v}) {freq} vs {p} (tol {tol})"
                    );
                }
                continue;
            }
            let (mu, var) = ds[d].moments().unwrap();
            let mean = xs.iter().sum::<f64>() / n;
            let s2 = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
            let m4 = xs.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n;
            if var == 0.0 {
                assert!(xs.iter().all(|x| *x == mu), "{tag}: constant");
                continue;
            }
            let tol_mean = 5.0 * f * (var / n).sqrt();
            assert!(
                (mean - mu).abs() <= tol_mean,
                "{tag}: mean {mean} vs {mu} (tol {tol_mean})"
            );
            let tol_var = 5.0 * f * ((m4 - s2 * s2).max(0.0) / n).sqrt();
            assert!(
                (s2 - var).abs() <= tol_var,
                "{tag}: var {s2} vs {var} (tol {tol_var})"
            );
        }
    }
}

/// The closed-form truncated-normal moments used above, against Simpson integration of the
/// density (an independent formulation); tolerance: Simpson's h^4 error at 20000 panels.
#[test]
fn truncated_normal_moments_match_integration() {
    for (mean, sigma, low, high) in [
        (0.08, 0.015, 0.05, 0.1),
        (1.0, 1.0, 2.5, 12.0),
        (0.0, 2.0, -1.0, 5.0),
    ] {
        let d = Distribution::TruncatedNormal {
            mean,
            sigma,
            low: Some(low),
            high: Some(high),
        };
        let (m, v) = d.moments().unwrap();
        let k = 20000;
        let h = (high - low) / k as f64;
        let pdf = |x: f64| normal_pdf((x - mean) / sigma);
        let simpson = |g: &dyn Fn(f64) -> f64| {
            let mut s = g(low) + g(high);
            for i in 1..k {
                let x = low + i as f64 * h;
                s += if i % 2 == 1 { 4.0 } else { 2.0 } * g(x);
            }
            s * h / 3.0
        };
        let z = simpson(&|x| pdf(x));
        let m_num = simpson(&|x| x * pdf(x)) / z;
        let v_num = simpson(&|x| (x - m_num).powi(2) * pdf(x)) / z;
        assert!((m - m_num).abs() < 1e-9 * (1.0 + m.abs()), "{m} vs {m_num}");
        assert!((v - v_num).abs() < 1e-9 * v, "{v} vs {v_num}");
    }
}

#[test]
fn lhs_strata_each_hit_once() {
    let ds = vec![
        Distribution::Uniform {
            low: 0.0,
            high: 1.0
        };
        4
    ];
    for n in [1u64, 2, 7, 64, 1000, 4097] {
        for seed in [0u64, 99] {
            let s = Sampler::new(SamplerKind::Lhs, n, seed, false, named(&ds));
            let mut u = vec![0.0; ds.len()];
            let mut hits = vec![vec![0u32; n as usize]; ds.len()];
            for id in 0..n {
                s.unit_point(id, &mut u);
                for d in 0..ds.len() {
                    assert!(u[d] > 0.0 && u[d] < 1.0);
                    hits[d][(u[d] * n as f64) as usize] += 1;
                }
            }
            for (d, h) in hits.iter().enumerate() {
                assert!(h.iter().all(|c| *c == 1), "n {n} seed {seed} dim {d}");
            }
            if n >= 64 {
                // Dimensions use different permutations (no diagonal design).
                let same = (0..n)
                    .filter(|id| {
                        s.unit_point(*id, &mut u);
                        (u[0] * n as f64) as u64 == (u[1] * n as f64) as u64
                    })
                    .count();
                assert!(same < 10, "n {n}: {same} runs share strata in dims 0 and 1");
            }
        }
    }
}

#[test]
fn sobol_points_are_balanced() {
    let ds = vec![
        Distribution::Uniform {
            low: 0.0,
            high: 1.0
        };
        6
    ];
    let m = 10u32;
    let n = 1u64 << m;
    for scramble in [true, false] {
        let s = Sampler::new(SamplerKind::Sobol, n, 5, scramble, named(&ds));
        let mut pts = Vec::new();
        let mut u = vec![0.0; ds.len()];
        for id in 0..n {
            s.unit_point(id, &mut u);
            pts.push(u.clone());
        }
        // Every prefix of 2^k points has one point per interval of width 2^-k in every coordinate.
        for k in [4u32, m] {
            let nk = 1usize << k;
            for d in 0..ds.len() {
                let mut hits = vec![0; nk];
                for p in &pts[..nk] {
                    hits[(p[d] * nk as f64) as usize] += 1;
                }
                assert!(
                    hits.iter().all(|c| *c == 1),
                    "scramble {scramble} k {k} dim {d}"
                );
            }
        }
        // The first two coordinates form a (0, m, 2)-net: one point per elementary box.
        for a in 0..=m {
            let b = m - a;
            let mut hits = vec![0; n as usize];
            for p in &pts {
                let i = (p[0] * (1u64 << a) as f64) as usize;
                let j = (p[1] * (1u64 << b) as f64) as usize;
                hits[(i << b) | j] += 1;
            }
            assert!(
                hits.iter().all(|c| *c == 1),
                "scramble {scramble}: boxes 2^{a} x 2^{b}"
            );
        }
    }
    // Scrambling depends on the campaign seed; plain Sobol does not.
    let mut a = vec![0.0; 6];
    let mut b = vec![0.0; 6];
    Sampler::new(SamplerKind::Sobol, n, 5, true, named(&ds)).unit_point(3, &mut a);
    Sampler::new(SamplerKind::Sobol, n, 6, true, named(&ds)).unit_point(3, &mut b);
    assert_ne!(a, b);
}

#[test]
fn grid_is_the_full_factorial_first_axis_slowest() {
    let ds = vec![
        Distribution::Linspace {
            start: 0.1,
            stop: 4.0,
            num: 40,
        },
        Distribution::Choice {
            values: vec![1.0, 2.0, 3.0],
            weights: None,
        },
        Distribution::Fixed { value: 7.0 },
    ];
    let s = Sampler::new(SamplerKind::Grid, 120, 0, false, named(&ds));
    let mut seen = std::collections::BTreeSet::new();
    let mut x = Vec::new();
    for id in 0..120 {
        s.inputs(id, &mut x);
        assert_eq!(x[2], 7.0);
        assert!(
            seen.insert((x[0].to_bits(), x[1].to_bits())),
            "duplicate at {id}"
        );
        if id == 0 {
            assert_eq!(&x[..2], &[0.1, 1.0]);
        }
        if id == 1 {
            assert_eq!(&x[..2], &[0.1, 2.0]);
        }
    }
    assert_eq!(seen.len(), 120);
    s.inputs(119, &mut x);
    assert_eq!(&x[..2], &[4.0, 3.0]);
}

/// Inputs depend only on (campaign seed, runs, run_id), not on the order of evaluation.
#[test]
fn inputs_are_a_function_of_seed_and_run_id() {
    let ds = dists();
    for kind in [SamplerKind::Random, SamplerKind::Lhs, SamplerKind::Sobol] {
        let a = Sampler::new(kind, 100, 42, true, named(&ds));
        let b = Sampler::new(kind, 100, 42, true, named(&ds));
        let c = Sampler::new(kind, 100, 43, true, named(&ds));
        let (mut x, mut y, mut z) = (Vec::new(), Vec::new(), Vec::new());
        for id in (0..100).rev() {
            a.inputs(id, &mut x);
            b.inputs(99 - id, &mut y);
            b.inputs(id, &mut y);
            c.inputs(id, &mut z);
            assert_eq!(x, y);
            assert_ne!(x, z, "{kind:?}: another campaign seed gives other inputs");
        }
    }
}
