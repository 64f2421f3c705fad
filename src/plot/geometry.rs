//! The small computations behind the charts: payload outline, ceiling clearance, line bow,
//! histogram bins, empirical CDF and binomial confidence intervals. Pure functions, each
//! tested against a hand computation.

/// Payload geometry for drawing its outline in the bay frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PayloadBox {
    pub length_m: f64,
    pub height_m: f64,
    /// CG distance behind the leading (aft, +x body) face as a fraction of the length.
    pub cg_factor: f64,
}

impl PayloadBox {
    /// The CG in the body frame (origin at the trailing bottom corner, x towards the leading
    /// face, y up): cg_factor * L behind the leading face, H / 2 above the bottom.
    pub fn cg_body_m(&self) -> [f64; 2] {
        [self.length_m * (1.0 - self.cg_factor), self.height_m / 2.0]
    }

    /// A body-frame point in the bay frame, for the CG at `cg` and pitch `theta_deg`
    /// (counter-clockwise positive: leading end up).
    pub fn to_bay(&self, cg: [f64; 2], theta_deg: f64, p_body: [f64; 2]) -> [f64; 2] {
        let c = self.cg_body_m();
        let (s, co) = theta_deg.to_radians().sin_cos();
        let dx = p_body[0] - c[0];
        let dy = p_body[1] - c[1];
        [cg[0] + co * dx - s * dy, cg[1] + s * dx + co * dy]
    }

    /// The four corners in the bay frame, closed (the first repeated): trailing bottom,
    /// leading bottom, leading top, trailing top.
    pub fn outline(&self, cg: [f64; 2], theta_deg: f64) -> [[f64; 2]; 5] {
        let (l, h) = (self.length_m, self.height_m);
        let b = [[0.0, 0.0], [l, 0.0], [l, h], [0.0, h], [0.0, 0.0]];
        b.map(|p| self.to_bay(cg, theta_deg, p))
    }
}

/// Clearance of point `p` to the ceiling polyline (docs/model.md): the Euclidean distance to its
/// nearest point, negative while the point is above the ceiling within the ceiling's x-range.
/// Returns `None` for an empty polyline.
pub fn ceiling_clearance_m(xs: &[f64], ys: &[f64], p: [f64; 2]) -> Option<f64> {
    ceiling_nearest(xs, ys, p).map(|(c, _)| c)
}

/// The clearance (as [`ceiling_clearance_m`]) and the nearest point of the ceiling.
pub fn ceiling_nearest(xs: &[f64], ys: &[f64], p: [f64; 2]) -> Option<(f64, [f64; 2])> {
    let n = xs.len().min(ys.len());
    if n == 0 {
        return None;
    }
    let mut best = (f64::INFINITY, [xs[0], ys[0]]);
    for i in 0..n {
        let a = [xs[i], ys[i]];
        let b = if i + 1 < n { [xs[i + 1], ys[i + 1]] } else { a };
        let (d2, q) = nearest_on_segment(a, b, p);
        if d2 < best.0 {
            best = (d2, q);
        }
    }
    let d = best.0.sqrt();
    let above = (0..n.saturating_sub(1)).any(|i| {
        let (x0, x1) = (xs[i], xs[i + 1]);
        if p[0] < x0 || p[0] > x1 || x1 <= x0 {
            return false;
        }
        let y = ys[i] + (ys[i + 1] - ys[i]) * (p[0] - x0) / (x1 - x0);
        p[1] > y
    });
    Some((if above { -d } else { d }, best.1))
}

/// Squared distance from `p` to segment `ab`, and the nearest point.
fn nearest_on_segment(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> (f64, [f64; 2]) {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let ap = [p[0] - a[0], p[1] - a[1]];
    let l2 = ab[0] * ab[0] + ab[1] * ab[1];
    let s = if l2 > 0.0 {
        ((ap[0] * ab[0] + ap[1] * ab[1]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let q = [a[0] + s * ab[0], a[1] + s * ab[1]];
    let d = [q[0] - p[0], q[1] - p[1]];
    (d[0] * d[0] + d[1] * d[1], q)
}

/// The largest bow of a line shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bow {
    /// Index of the point farthest from the chord.
    pub node: usize,
    /// Its perpendicular distance from the chord line.
    pub distance_m: f64,
    /// The foot of the perpendicular on the chord line.
    pub foot_m: [f64; 2],
    /// distance / chord length (the model's (docs/model.md) bow ratio).
    pub ratio: f64,
}

/// For the chord from `points[0]` (payload) to `points[bag]`, the interior point farthest from
/// the chord line; `None` when the chord is degenerate or there is no interior point.
pub fn largest_bow(points: &[[f64; 2]], bag: usize) -> Option<Bow> {
    if bag < 2 || bag >= points.len() {
        return None;
    }
    let a = points[0];
    let b = points[bag];
    let c = [b[0] - a[0], b[1] - a[1]];
    let len = (c[0] * c[0] + c[1] * c[1]).sqrt();
    if len <= 0.0 || !len.is_finite() {
        return None;
    }
    let u = [c[0] / len, c[1] / len];
    let mut best: Option<(usize, f64, [f64; 2])> = None;
    for (i, p) in points.iter().enumerate().take(bag).skip(1) {
        let ap = [p[0] - a[0], p[1] - a[1]];
        let along = ap[0] * u[0] + ap[1] * u[1];
        let perp = (ap[0] * u[1] - ap[1] * u[0]).abs();
        if best.is_none_or(|(_, d, _)| perp > d) {
            best = Some((i, perp, [a[0] + along * u[0], a[1] + along * u[1]]));
        }
    }
    best.map(|(node, distance_m, foot_m)| Bow {
        node,
        distance_m,
        foot_m,
        ratio: distance_m / len,
    })
}

/// The range holding the middle `share` of the finite values (from the (1 - share) / 2 to the
/// (1 + share) / 2 empirical quantile, as the nearest ranks); `None` if there are none.
pub fn central_range(values: &[f64], share: f64) -> Option<(f64, f64)> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let tail = (1.0 - share.clamp(0.0, 1.0)) / 2.0;
    let k = ((tail * n as f64).floor() as usize).min(n - 1);
    Some((v[k], v[n - 1 - k]))
}

/// Equal-width histogram of `values` over [min, max] with `bins` bins (the maximum falls in
/// the last bin). Returns (lower edges, bin width, counts); `None` if there are no values.
/// All-equal values get one unit-wide bin centred on them.
pub fn histogram(values: &[f64], bins: usize) -> Option<(Vec<f64>, f64, Vec<usize>)> {
    let (lo, hi) = min_max(values)?;
    let bins = bins.max(1);
    if hi <= lo {
        return Some((vec![lo - 0.5], 1.0, vec![values.len()]));
    }
    let w = (hi - lo) / bins as f64;
    let mut counts = vec![0usize; bins];
    for &v in values {
        let k = (((v - lo) / w).floor() as usize).min(bins - 1);
        counts[k] += 1;
    }
    let edges = (0..bins).map(|k| lo + k as f64 * w).collect();
    Some((edges, w, counts))
}

/// Default number of histogram bins: the square-root rule, clamped to [5, 40] so that small
/// campaigns still show a shape and large ones stay readable.
pub fn default_bins(n: usize) -> usize {
    ((n as f64).sqrt().ceil() as usize).clamp(5, 40)
}

/// The empirical CDF as a step function: sorted values with F = i / n after the i-th.
pub fn ecdf(values: &[f64]) -> Vec<(f64, f64)> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    let n = v.len() as f64;
    v.into_iter()
        .enumerate()
        .map(|(i, x)| (x, (i + 1) as f64 / n))
        .collect()
}

/// Wilson score interval for `k` successes out of `n` at the normal quantile `z`
/// (z = 1.959964 for 95 %). Chosen over the Wald interval because it stays inside [0, 1] and
/// is not degenerate at k = 0 or k = n, which small Monte Carlo bins often hit.
pub fn wilson_interval(k: usize, n: usize, z: f64) -> Option<(f64, f64)> {
    // The campaign summary's implementation, so the chart and the printed summary agree.
    crate::campaign::stats::wilson(k as u64, n as u64, z)
}

/// The 97.5 % quantile of the standard normal distribution (two-sided 95 % intervals).
pub const Z_95: f64 = 1.959_963_984_540_054;

/// Smallest and largest finite value.
pub fn min_max(values: &[f64]) -> Option<(f64, f64)> {
    let mut it = values.iter().copied().filter(|x| x.is_finite());
    let first = it.next()?;
    Some(it.fold((first, first), |(lo, hi), x| (lo.min(x), hi.max(x))))
}

/// Range padded by `frac` of its width on both sides (a unit pad if it is empty), so that data
/// on the edge stays visible.
pub fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    let w = hi - lo;
    if w > 0.0 && w.is_finite() {
        (lo - frac * w, hi + frac * w)
    } else {
        let pad = if lo.abs() > 0.0 { lo.abs() * 0.1 } else { 1.0 };
        (lo - pad, hi + pad)
    }
}

/// A polyline given as separate x and y lists (as scenarios store them), as points.
pub fn points(xs: &[f64], ys: &[f64]) -> Vec<(f64, f64)> {
    xs.iter().zip(ys).map(|(x, y)| (*x, *y)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn payload_outline_level_and_rotated() {
        // 5.4 x 2.2 box, CG 0.467 L behind the leading face: body CG = (0.533 L, 1.1).
        let b = PayloadBox {
            length_m: 5.4,
            height_m: 2.2,
            cg_factor: 0.467,
        };
        let cg = [10.0, 1.1];
        let o = b.outline(cg, 0.0);
        // Level: trailing bottom corner 0.533 L forward (-x) of the CG, on the floor.
        assert!((o[0][0] - (10.0 - 0.533 * 5.4)).abs() < 1e-12);
        assert!(o[0][1].abs() < 1e-12);
        // Leading face 0.467 L aft of the CG.
        assert!((o[1][0] - (10.0 + 0.467 * 5.4)).abs() < 1e-12);
        // +90 deg (CCW): the leading face points up, so the leading bottom corner is 0.467 L
        // above the CG and the bottom face is H/2 aft of it (+x).
        let r = b.outline(cg, 90.0);
        assert!((r[1][0] - (10.0 + 1.1)).abs() < 1e-12);
        assert!((r[1][1] - (1.1 + 0.467 * 5.4)).abs() < 1e-12);
        // Rotation keeps the side lengths.
        let side =
            |p: [f64; 2], q: [f64; 2]| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
        let t = b.outline(cg, 23.0);
        assert!((side(t[0], t[1]) - 5.4).abs() < 1e-12);
        assert!((side(t[1], t[2]) - 2.2).abs() < 1e-12);
    }

    #[test]
    fn ceiling_clearance_cases() {
        // Ceiling at 3.4 m from x = 0 to 17.446 m (the reference bay).
        let xs = [0.0, 17.446];
        let ys = [3.4, 3.4];
        assert_eq!(ceiling_clearance_m(&xs, &ys, [5.0, 3.0]), Some(3.4 - 3.0));
        // Above the ceiling inside its x-range: negative.
        let c = ceiling_clearance_m(&xs, &ys, [5.0, 3.5]).unwrap();
        assert!((c + 0.1).abs() < 1e-12);
        // Aft of the end: distance to the door edge (3-4-5 triangle).
        let c = ceiling_clearance_m(&xs, &ys, [17.446 + 3.0, 3.4 + 4.0]).unwrap();
        assert!((c - 5.0).abs() < 1e-12);
        let (_, q) = ceiling_nearest(&xs, &ys, [17.446 + 3.0, 3.4 + 4.0]).unwrap();
        assert_eq!(q, [17.446, 3.4]);
        // A sloped ceiling: from (0, 3) to (4, 7), the point (4, 3) is 2 sqrt 2 below it.
        let c = ceiling_clearance_m(&[0.0, 4.0], &[3.0, 7.0], [4.0, 3.0]).unwrap();
        assert!((c - 2.0 * 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(ceiling_clearance_m(&[], &[], [0.0, 0.0]), None);
    }

    #[test]
    fn bow_of_a_triangle() {
        // Chord (0,0)-(10,0), interior points at heights 1 and 3: the bow is 3 at x = 6.
        let pts = [
            [0.0, 0.0],
            [3.0, 1.0],
            [6.0, -3.0],
            [10.0, 0.0],
            [12.0, 0.0],
        ];
        let b = largest_bow(&pts, 3).unwrap();
        assert_eq!(b.node, 2);
        assert!((b.distance_m - 3.0).abs() < 1e-12);
        assert!((b.foot_m[0] - 6.0).abs() < 1e-12 && b.foot_m[1].abs() < 1e-12);
        assert!((b.ratio - 0.3).abs() < 1e-12);
        // A tilted chord gives the same bow (rotation by 30 deg about the payload).
        let (sn, cs) = 30f64.to_radians().sin_cos();
        let rot: Vec<[f64; 2]> = pts
            .iter()
            .map(|p| [cs * p[0] - sn * p[1], sn * p[0] + cs * p[1]])
            .collect();
        let r = largest_bow(&rot, 3).unwrap();
        assert_eq!(r.node, 2);
        assert!((r.ratio - 0.3).abs() < 1e-12);
        assert!(largest_bow(&pts, 1).is_none());
    }

    #[test]
    fn histogram_counts_and_edges() {
        let v = [0.0, 0.1, 0.5, 0.99, 1.0];
        let (edges, w, counts) = histogram(&v, 2).unwrap();
        assert_eq!(edges, vec![0.0, 0.5]);
        assert!((w - 0.5).abs() < 1e-15);
        // 0.5 opens the second bin; the maximum falls in the last.
        assert_eq!(counts, vec![2, 3]);
        assert_eq!(counts.iter().sum::<usize>(), v.len());
        assert_eq!(histogram(&[2.0, 2.0], 4).unwrap().2, vec![2]);
        assert!(histogram(&[], 3).is_none());
    }

    #[test]
    fn ecdf_steps() {
        let e = ecdf(&[3.0, 1.0, f64::NAN, 2.0]);
        assert_eq!(e, vec![(1.0, 1.0 / 3.0), (2.0, 2.0 / 3.0), (3.0, 1.0)]);
    }

    #[test]
    fn wilson_matches_hand_values() {
        // k = 5, n = 10, z = 1.96: centre 0.5, half-width
        // 1.96 / 1.38416 * sqrt(0.025 + 0.009604) = 0.263410 (hand computation).
        let (lo, hi) = wilson_interval(5, 10, 1.96).unwrap();
        assert!((lo - (0.5 - 0.263_410)).abs() < 1e-6, "{lo}");
        assert!((hi - (0.5 + 0.263_410)).abs() < 1e-6, "{hi}");
        // k = 0: lower bound 0, upper z^2 / (n + z^2) (closed form at p = 0).
        let (lo, hi) = wilson_interval(0, 20, Z_95).unwrap();
        assert_eq!(lo, 0.0);
        assert!((hi - Z_95 * Z_95 / (20.0 + Z_95 * Z_95)).abs() < 1e-12);
        assert!(wilson_interval(0, 0, Z_95).is_none());
    }
}
