//! The discrete Fréchet distance (Eiter & Mannila, 1994) between two point sequences.
//!
//! It is the smallest "leash length" over all monotone couplings of the two sequences: both
//! walkers start at their first points, end at their last points, and at each step one or both
//! advance by one point. Computed by the usual dynamic programme in O(n m) time, keeping one row
//! (O(m) memory), iteratively so long curves cannot overflow the stack.
//!
//! Used on pitch histories as 1-D sequences (degrees, the parameter being the normalised time):
//! the distance then measures the levels and extremes a curve passes through (start, peaks,
//! overshoot, end) and forgives a timing shift; see docs/surrogate.md.

/// Discrete Fréchet distance between `p` and `q` under the ground metric `dist`.
/// `None` when either sequence is empty.
pub fn discrete_frechet_by<T>(p: &[T], q: &[T], dist: impl Fn(&T, &T) -> f64) -> Option<f64> {
    if p.is_empty() || q.is_empty() {
        return None;
    }
    // row[j] = coupling distance of p[..=i] with q[..=j].
    let mut row = vec![0.0_f64; q.len()];
    for (i, pi) in p.iter().enumerate() {
        let mut diag = 0.0; // row[j - 1] of the previous i
        for (j, qj) in q.iter().enumerate() {
            let d = dist(pi, qj);
            let up = row[j]; // (i - 1, j)
            let best_prev = match (i, j) {
                (0, 0) => 0.0,
                (0, _) => row[j - 1],
                (_, 0) => up,
                _ => up.min(diag).min(row[j - 1]),
            };
            diag = up;
            row[j] = d.max(best_prev);
        }
    }
    Some(row[q.len() - 1])
}

/// Discrete Fréchet distance between two scalar sequences (|a - b| metric).
pub fn discrete_frechet_1d(p: &[f64], q: &[f64]) -> Option<f64> {
    discrete_frechet_by(p, q, |a, b| (a - b).abs())
}

/// Discrete Fréchet distance between two planar polylines (Euclidean metric).
pub fn discrete_frechet_2d(p: &[[f64; 2]], q: &[[f64; 2]]) -> Option<f64> {
    discrete_frechet_by(p, q, |a, b| (a[0] - b[0]).hypot(a[1] - b[1]))
}
