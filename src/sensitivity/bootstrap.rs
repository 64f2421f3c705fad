//! The seeded bootstrap: replicate `b` resamples the units (runs, or a Saltelli design's base
//! points) with replacement from its own stream (campaign-independent seed, replicate index), so
//! the replicates and the intervals are the same whatever the thread count; rayon evaluates them
//! in parallel and collects them in replicate order.

use rand::Rng;
use rayon::prelude::*;

use crate::rng;

/// Default number of bootstrap replicates.
pub const DEFAULT_REPLICATES: usize = 300;
/// Default bootstrap seed (`--bootstrap-seed`).
pub const DEFAULT_SEED: u64 = 20_260_101;
/// Level of the intervals.
pub const LEVEL: f64 = 0.95;

/// How many times each of `n` units is drawn in replicate `b` (n draws with replacement).
pub fn counts(n: usize, seed: u64, b: usize, out: &mut Vec<u32>) {
    out.clear();
    out.resize(n, 0);
    if n == 0 {
        return;
    }
    let mut stream = rng::xoshiro(rng::derive_seed(seed, b as u64));
    for _ in 0..n {
        out[stream.random_range(0..n)] += 1;
    }
}

/// `stat` on `reps` replicates of `n` units, in replicate order (parallel, deterministic).
pub fn replicates<T, F>(n: usize, reps: usize, seed: u64, stat: F) -> Vec<T>
where
    T: Send,
    F: Fn(&[u32]) -> T + Sync,
{
    (0..reps)
        .into_par_iter()
        .map_init(Vec::new, |buf, b| {
            counts(n, seed, b, buf);
            stat(buf)
        })
        .collect()
}

/// The q-quantile of sorted values with linear interpolation between order statistics (numpy's
/// default, Hyndman-Fan type 7).
pub fn quantile_sorted(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let h = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

/// The percentile interval at [`LEVEL`] of the finite replicate values (None: fewer than two).
pub fn percentile_interval(values: impl IntoIterator<Item = Option<f64>>) -> Option<(f64, f64)> {
    let mut v: Vec<f64> = values
        .into_iter()
        .flatten()
        .filter(|x| x.is_finite())
        .collect();
    if v.len() < 2 {
        return None;
    }
    v.sort_unstable_by(f64::total_cmp);
    let a = (1.0 - LEVEL) / 2.0;
    Some((quantile_sorted(&v, a)?, quantile_sorted(&v, 1.0 - a)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_draw_n_units() {
        let mut c = Vec::new();
        counts(1000, 7, 3, &mut c);
        assert_eq!(c.iter().map(|&k| k as usize).sum::<usize>(), 1000);
        // About 1/e of the units are left out of a bootstrap resample (0.368 +- 3 sigma).
        let zeros = c.iter().filter(|&&k| k == 0).count() as f64 / 1000.0;
        assert!((zeros - (-1.0f64).exp()).abs() < 3.0 * (0.368 * 0.632 / 1000.0f64).sqrt());
    }

    #[test]
    fn replicates_do_not_depend_on_the_thread_count() {
        let stat = |c: &[u32]| {
            c.iter()
                .enumerate()
                .map(|(i, &k)| i as u64 * k as u64)
                .sum::<u64>()
        };
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let three = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let a = one.install(|| replicates(500, 64, 11, stat));
        let b = three.install(|| replicates(500, 64, 11, stat));
        assert_eq!(a, b);
        assert_ne!(a[0], a[1]);
    }

    #[test]
    fn type_7_quantiles() {
        // numpy.quantile([1, 2, 3, 4], [0.025, 0.5, 0.975]) = [1.075, 2.5, 3.925].
        let v = [1.0, 2.0, 3.0, 4.0];
        assert!((quantile_sorted(&v, 0.025).unwrap() - 1.075).abs() < 1e-12);
        assert_eq!(quantile_sorted(&v, 0.5), Some(2.5));
        assert!((quantile_sorted(&v, 0.975).unwrap() - 3.925).abs() < 1e-12);
        assert_eq!(percentile_interval([Some(1.0), None, Some(f64::NAN)]), None);
    }
}
