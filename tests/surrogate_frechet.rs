//! The discrete Fréchet distance against hand-computed cases and against a second formulation
//! (brute-force enumeration of every monotone coupling).

use airdrop_mc::surrogate::frechet::{discrete_frechet_1d, discrete_frechet_2d};
use rand::{Rng, SeedableRng};

fn d2(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Second formulation: the minimum over every coupling path (each step advances p, q or both)
/// of the largest distance on it, by exhaustive recursion. Exponential: small curves only.
fn brute_force(p: &[[f64; 2]], q: &[[f64; 2]]) -> f64 {
    fn walk(p: &[[f64; 2]], q: &[[f64; 2]], i: usize, j: usize, so_far: f64) -> f64 {
        let here = so_far.max(d2(p[i], q[j]));
        if i + 1 == p.len() && j + 1 == q.len() {
            return here;
        }
        let mut best = f64::INFINITY;
        if i + 1 < p.len() {
            best = best.min(walk(p, q, i + 1, j, here));
        }
        if j + 1 < q.len() {
            best = best.min(walk(p, q, i, j + 1, here));
        }
        if i + 1 < p.len() && j + 1 < q.len() {
            best = best.min(walk(p, q, i + 1, j + 1, here));
        }
        best
    }
    walk(p, q, 0, 0, 0.0)
}

#[test]
fn identical_curves_are_at_zero() {
    let p: Vec<[f64; 2]> = (0..50)
        .map(|i| {
            let t = i as f64 / 49.0;
            [t, (7.0 * t).sin() * 20.0]
        })
        .collect();
    assert_eq!(discrete_frechet_2d(&p, &p), Some(0.0));
    let y: Vec<f64> = p.iter().map(|v| v[1]).collect();
    assert_eq!(discrete_frechet_1d(&y, &y), Some(0.0));
}

#[test]
fn a_translated_curve_is_at_the_shift() {
    // The first points are always coupled, so F >= |v|; the diagonal coupling gives F <= |v|.
    // Tolerance: the shifted points are rounded once (|coordinates| <= 25, so an error of a
    // few ulps of 25, about 1e-14).
    let v = [0.3, -4.0];
    let p: Vec<[f64; 2]> = (0..40)
        .map(|i| {
            let t = i as f64 / 39.0;
            [t, 20.0 * (5.0 * t).cos()]
        })
        .collect();
    let q: Vec<[f64; 2]> = p.iter().map(|a| [a[0] + v[0], a[1] + v[1]]).collect();
    let f = discrete_frechet_2d(&p, &q).unwrap();
    assert!((f - v[0].hypot(v[1])).abs() < 1e-13, "{f}");
    // 1-D: a pitch history offset by 2.5 deg.
    let y: Vec<f64> = p.iter().map(|a| a[1]).collect();
    let y2: Vec<f64> = y.iter().map(|a| a + 2.5).collect();
    let f = discrete_frechet_1d(&y, &y2).unwrap();
    assert!((f - 2.5).abs() < 1e-13, "{f}");
}

#[test]
fn crossing_diagonals_of_a_square() {
    // P runs (0,0)->(2,2), Q runs (0,2)->(2,0); they cross at (1,1). Both pairs of end points
    // are 2 apart and the middles coincide: F = 2 (hand computed).
    let p = [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]];
    let q = [[0.0, 2.0], [1.0, 1.0], [2.0, 0.0]];
    assert_eq!(discrete_frechet_2d(&p, &q), Some(2.0));
}

#[test]
fn crossing_waves_of_opposite_phase() {
    // 0,1,0,-1,0 against 0,-1,0,1,0: pointwise they differ by 2 at two points, but the coupling
    // (p0,q0) (p0,q1) (p0,q2) (p1,q3) (p2,q4) (p3,q4) (p4,q4) never exceeds 1, and no coupling
    // does better, since q1 = -1 must meet some p while P is still at 0 or beyond (hand
    // computed): F = 1.
    let p = [0.0, 1.0, 0.0, -1.0, 0.0];
    let q = [0.0, -1.0, 0.0, 1.0, 0.0];
    assert_eq!(discrete_frechet_1d(&p, &q), Some(1.0));
}

#[test]
fn unequal_lengths_spikes_and_time_shifts() {
    // [0,1,2,3] against [0,3]: 1 and 2 must be coupled with 0 or 3: F = 1.
    assert_eq!(
        discrete_frechet_1d(&[0.0, 1.0, 2.0, 3.0], &[0.0, 3.0]),
        Some(1.0)
    );
    // A spike must be matched by some point of the other curve: F = its height.
    assert_eq!(
        discrete_frechet_1d(&[0.0, 0.0, 10.0, 0.0, 0.0], &[0.0; 5]),
        Some(10.0)
    );
    // A step one sample later: the coupling re-times it, F = 0 (the distance forgives timing;
    // docs/surrogate.md says so and eval reports the pointwise error beside it).
    assert_eq!(
        discrete_frechet_1d(&[0.0, 0.0, 1.0, 1.0, 1.0], &[0.0, 0.0, 0.0, 1.0, 1.0]),
        Some(0.0)
    );
    assert_eq!(discrete_frechet_1d(&[], &[1.0]), None);
    assert_eq!(discrete_frechet_1d(&[4.0], &[1.0, 2.0]), Some(3.0));
}

#[test]
fn dynamic_programme_equals_brute_force_and_obeys_its_bounds() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
    for _ in 0..300 {
        let n = rng.random_range(1..=6);
        let m = rng.random_range(1..=6);
        let mut pt = || [rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0)];
        let p: Vec<[f64; 2]> = (0..n).map(|_| pt()).collect();
        let q: Vec<[f64; 2]> = (0..m).map(|_| pt()).collect();
        let f = discrete_frechet_2d(&p, &q).unwrap();
        // Same distances, same max/min operations: equal to the last bit.
        assert_eq!(f, brute_force(&p, &q));
        assert_eq!(f, discrete_frechet_2d(&q, &p).unwrap(), "symmetric");
        assert!(f >= d2(p[0], q[0]) && f >= d2(p[n - 1], q[m - 1]));
        if n == m {
            let diag = (0..n).map(|i| d2(p[i], q[i])).fold(0.0, f64::max);
            assert!(f <= diag);
        }
    }
}
