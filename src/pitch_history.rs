//! A run's phase-1 pitch history on a fixed grid of normalised time, as a campaign keeps it in
//! the column [`PITCH_COLUMN`] (the surrogate's training input): P points at
//! tau_i = i / (P - 1), tau = t / t_end, over phase 1, resampled from the samples (steps and
//! events) the run recorded.

/// The campaign column of the resampled pitch history.
pub const PITCH_COLUMN: &str = "pitch_history_deg";

/// The most points of a kept pitch history (the shipped sweep keeps 64).
pub const MAX_PITCH_HISTORY_POINTS: usize = 10_000;

/// Linear interpolation of the samples (`t_s`, `pitch_deg`) at t = tau_i t_end_s into `out`
/// (cleared first, so a reused buffer allocates only when it grows).
///
/// `t_s` must be non-decreasing (an event repeats a time: the later sample wins, i.e. the
/// value just after the event). Outside the sampled span the end values are held.
/// Returns false (and leaves `out` empty) when the input cannot be resampled: no samples,
/// lengths that differ, `points` < 2, or a non-positive or non-finite `t_end_s`.
pub fn resample_onto_tau(
    t_s: &[f64],
    pitch_deg: &[f64],
    t_end_s: f64,
    points: usize,
    out: &mut Vec<f64>,
) -> bool {
    out.clear();
    if t_s.is_empty() || t_s.len() != pitch_deg.len() || points < 2 {
        return false;
    }
    if !(t_end_s.is_finite() && t_end_s > 0.0) {
        return false;
    }
    let n = t_s.len();
    let mut k = 0; // t_s[k] <= t < t_s[k + 1], advanced monotonically
    for i in 0..points {
        // The last point is t_end itself: t_end * (points - 1) / (points - 1) can round below
        // it, which interpolated a few ulps short of the final pitch.
        let t = if i == points - 1 {
            t_end_s
        } else {
            t_end_s * i as f64 / (points - 1) as f64
        };
        while k + 1 < n && t_s[k + 1] <= t {
            k += 1;
        }
        let v = if t <= t_s[0] && k == 0 {
            pitch_deg[0]
        } else if k + 1 == n {
            pitch_deg[n - 1]
        } else {
            let (t0, t1) = (t_s[k], t_s[k + 1]);
            let w = (t - t0) / (t1 - t0); // t1 > t0 here: t0 <= t < t1
            pitch_deg[k] + w * (pitch_deg[k + 1] - pitch_deg[k])
        };
        out.push(v);
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression (campaign_keep, run 7, 24 points): t_end * 23 / 23 can round below t_end,
    /// and the last point then came out a few ulps from the final pitch.
    #[test]
    fn the_last_point_is_the_final_sample_exactly() {
        let t_end = 2.8973913743529676;
        assert!(t_end * 23.0 / 23.0 < t_end, "the case this guards");
        let t = [0.0, 2.84, t_end];
        let p = [0.0, -4.886471721433562, -4.787134044223384];
        let mut out = Vec::new();
        assert!(resample_onto_tau(&t, &p, t_end, 24, &mut out));
        assert_eq!(out[23].to_bits(), p[2].to_bits());
        assert_eq!(out[0].to_bits(), p[0].to_bits());
    }

    #[test]
    fn a_linear_history_is_resampled_exactly() {
        // Linear interpolation reproduces a linear function; irregular steps do not matter.
        // Tolerance: a few roundings of values of order 10 (1e-12 is ~100 ulps).
        let t: Vec<f64> = [0.0, 0.013, 0.2, 0.21, 0.5, 0.77, 1.3, 2.0].to_vec();
        let p: Vec<f64> = t.iter().map(|t| 3.0 - 4.5 * t).collect();
        let mut out = Vec::new();
        assert!(resample_onto_tau(&t, &p, 2.0, 11, &mut out));
        assert_eq!(out.len(), 11);
        for (i, v) in out.iter().enumerate() {
            let ti = 2.0 * i as f64 / 10.0;
            assert!((v - (3.0 - 4.5 * ti)).abs() < 1e-12, "tau {i}: {v}");
        }
        assert_eq!(out[0], 3.0);
        assert_eq!(out[10], 3.0 - 9.0);
    }

    #[test]
    fn events_hold_ends_and_refusals() {
        // A jump at an event time (t = 1 twice): the later sample is the value from t = 1 on.
        let t = [0.0, 1.0, 1.0, 2.0];
        let p = [0.0, 1.0, 5.0, 5.0];
        let mut out = Vec::new();
        assert!(resample_onto_tau(&t, &p, 2.0, 5, &mut out));
        assert_eq!(out, [0.0, 0.5, 5.0, 5.0, 5.0]);
        // t_end beyond the last sample: the last value is held.
        assert!(resample_onto_tau(&t, &p, 4.0, 3, &mut out));
        assert_eq!(out, [0.0, 5.0, 5.0]);
        assert!(!resample_onto_tau(&[], &[], 1.0, 4, &mut out) && out.is_empty());
        assert!(!resample_onto_tau(&t, &p, 0.0, 4, &mut out));
        assert!(!resample_onto_tau(&t, &p, 1.0, 1, &mut out));
        assert!(!resample_onto_tau(&t, &p[..3], 1.0, 4, &mut out));
    }
}
