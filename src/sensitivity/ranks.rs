//! Ranks with ties averaged (the convention of Spearman's coefficient, scipy's `rankdata`).

/// 1-based ranks of `x`; tied values share the mean of their ranks. `x` must hold no NaN.
pub fn average_ranks(x: &[f64]) -> Vec<f64> {
    let mut order: Vec<u32> = (0..x.len() as u32).collect();
    order.sort_unstable_by(|&a, &b| x[a as usize].total_cmp(&x[b as usize]));
    let mut ranks = vec![0.0; x.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i + 1;
        while j < order.len() && x[order[j] as usize] == x[order[i] as usize] {
            j += 1;
        }
        // Positions i..j (0-based) share ranks i+1..=j: their mean is (i + j + 1) / 2.
        let r = (i + j + 1) as f64 / 2.0;
        for &k in &order[i..j] {
            ranks[k as usize] = r;
        }
        i = j;
    }
    ranks
}

/// Whether every value is the same (no variance: no correlation is defined).
pub fn is_constant(x: &[f64]) -> bool {
    x.windows(2).all(|w| w[0] == w[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ties_share_their_mean_rank() {
        // scipy.stats.rankdata([3, 1, 4, 1, 5]) = [3, 1.5, 4, 1.5, 5].
        assert_eq!(
            average_ranks(&[3.0, 1.0, 4.0, 1.0, 5.0]),
            vec![3.0, 1.5, 4.0, 1.5, 5.0]
        );
        assert_eq!(average_ranks(&[2.0, 2.0, 2.0]), vec![2.0, 2.0, 2.0]);
        assert!(average_ranks(&[]).is_empty());
    }

    #[test]
    fn constant_detection() {
        assert!(is_constant(&[1.0, 1.0]));
        assert!(is_constant(&[1.0]));
        assert!(!is_constant(&[1.0, 1.0 + f64::EPSILON]));
    }
}
