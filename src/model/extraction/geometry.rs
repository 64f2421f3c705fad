//! Phase-1 geometry: the floor and ceiling polylines, the payload rectangle, danger-point
//! clearance. Bay frame: x aft from the forward end of the floor, y up; theta CCW (leading end up).

use nalgebra::Vector2;

pub type V2 = Vector2<f64>;

/// Rotate `v` by +90 deg: the velocity of a point at offset `v` is `omega * perp(v)`.
#[inline]
pub fn perp(v: V2) -> V2 {
    V2::new(-v.y, v.x)
}

/// z-component of a x b.
#[inline]
pub fn cross(a: V2, b: V2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Body axes in the bay frame at pitch `theta`: (t_b towards the leading face, n_b up).
///
/// While the face lies flat on a segment (most of an extraction) the pitch rate is exactly zero,
/// so every RK4 stage, event function and recorder sample of a step asks for the same angle: a
/// one-entry cache per thread (keyed by the angle's bits; the function is pure, so the results
/// are the same bits either way) saves a sine and cosine each time.
#[inline]
pub fn body_axes(theta: f64) -> (V2, V2) {
    thread_local! {
        static LAST: std::cell::Cell<(u64, f64, f64)> = const { std::cell::Cell::new((0, 0.0, 1.0)) };
    }
    // The initial entry is theta = +0 (bits 0): sin 0 = 0, cos 0 = 1.
    let bits = theta.to_bits();
    let (s, c) = LAST.with(|last| {
        let (b, s, c) = last.get();
        if b == bits {
            (s, c)
        } else {
            let (s, c) = theta.sin_cos();
            last.set((bits, s, c));
            (s, c)
        }
    });
    (V2::new(c, s), V2::new(-s, c))
}

/// Bay-frame offset of the body-frame vector `b` at pitch `theta`.
#[inline]
pub fn rotate(theta: f64, b: V2) -> V2 {
    rotate_with(body_axes(theta), b)
}

/// [`rotate`] with the body axes given (`body_axes(theta)`): the points of one state share one
/// sine and cosine.
#[inline]
pub fn rotate_with(axes: (V2, V2), b: V2) -> V2 {
    axes.0 * b.x + axes.1 * b.y
}

/// The cargo floor: a polyline with strictly increasing x; its last vertex is the sill.
#[derive(Clone, Debug, PartialEq)]
pub struct Floor {
    pub points: Vec<V2>,
    /// Unit tangent of segment j (points[j] -> points[j+1]), pointing aft.
    pub tangents: Vec<V2>,
    /// Unit normal of segment j, pointing up (out of the floor): perp(tangent).
    pub normals: Vec<V2>,
    /// Vertex indices that can touch the payload's bottom face: the convex interior vertices
    /// (where the floor turns downwards, like the floor break B) and the aft end (the sill S).
    pub contact_vertices: Vec<usize>,
}

impl Floor {
    /// `points` must already be validated (>= 2 points, x strictly increasing).
    pub fn new(points: Vec<V2>) -> Floor {
        let nseg = points.len() - 1;
        let mut tangents = Vec::with_capacity(nseg);
        let mut normals = Vec::with_capacity(nseg);
        for j in 0..nseg {
            let t = (points[j + 1] - points[j]).normalize();
            tangents.push(t);
            normals.push(perp(t));
        }
        let mut contact_vertices = Vec::new();
        for v in 1..nseg {
            // Convex (a ridge): the direction turns clockwise from segment v-1 to v.
            if cross(tangents[v - 1], tangents[v]) < 0.0 {
                contact_vertices.push(v);
            }
        }
        contact_vertices.push(nseg);
        Floor {
            points,
            tangents,
            normals,
            contact_vertices,
        }
    }

    pub fn segments(&self) -> usize {
        self.points.len() - 1
    }

    /// The sill S (aft end of the floor).
    pub fn sill(&self) -> V2 {
        *self.points.last().expect("a floor has >= 2 points")
    }

    /// The segment is horizontal (up to round-off of the given coordinates).
    pub fn is_horizontal(&self, seg: usize) -> bool {
        self.tangents[seg].y.abs() < 1e-12
    }

    /// Segment containing `x` (clamped to the first/last segment).
    pub fn segment_at(&self, x: f64) -> usize {
        let n = self.segments();
        (0..n).find(|&j| x <= self.points[j + 1].x).unwrap_or(n - 1)
    }
}

/// Signed clearance of the point `p` to the ceiling polyline: the Euclidean distance to its
/// nearest point, negative while `p` is above the ceiling within its x-range. Aft of (or forward
/// of) the ceiling's x-range, the nearest point is its end vertex (the door edge), so the
/// distance to it is returned, always positive.
pub fn clearance(ceiling: &[V2], p: V2) -> f64 {
    clearance_with_gradient(ceiling, p).0
}

/// [`clearance`] and its gradient with respect to `p` (a unit vector: the direction from the
/// nearest ceiling point to `p`, reversed while `p` is above the ceiling). At `p` on the
/// ceiling the gradient is zero (no direction).
pub fn clearance_with_gradient(ceiling: &[V2], p: V2) -> (f64, V2) {
    let mut d2 = f64::INFINITY;
    let mut nearest = ceiling[0];
    for w in ceiling.windows(2) {
        let (a, b) = (w[0], w[1]);
        let ab = b - a;
        let s = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
        let c = a + ab * s;
        let e2 = (c - p).norm_squared();
        if e2 < d2 {
            d2 = e2;
            nearest = c;
        }
    }
    let d = d2.sqrt();
    let grad = if d > 0.0 {
        (p - nearest) / d
    } else {
        V2::zeros()
    };
    let (first, last) = (ceiling[0], ceiling[ceiling.len() - 1]);
    if p.x >= first.x && p.x <= last.x {
        // Height of the ceiling at p.x (linear on the segment containing it).
        let j = ceiling
            .windows(2)
            .position(|w| p.x <= w[1].x)
            .unwrap_or(ceiling.len() - 2);
        let (a, b) = (ceiling[j], ceiling[j + 1]);
        let y_c = a.y + (b.y - a.y) * (p.x - a.x) / (b.x - a.x);
        if p.y > y_c {
            return (-d, -grad);
        }
    }
    (d, grad)
}

/// The payload rectangle and its mass properties.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    pub mass_kg: f64,
    pub inertia_kgm2: f64,
    pub length_m: f64,
    pub height_m: f64,
    pub cg_factor: f64,
    /// Body-frame offsets from the CG of the bottom corners: [trailing, leading].
    pub corners_body_m: [V2; 2],
    /// Body-frame offsets from the CG of the danger points, scenario order.
    pub danger_body_m: Vec<V2>,
}

pub const TRAILING: usize = 0;
pub const LEADING: usize = 1;

impl Body {
    pub fn new(
        mass_kg: f64,
        inertia_kgm2: f64,
        length_m: f64,
        height_m: f64,
        cg_factor: f64,
        danger_from_trailing_corner_m: &[[f64; 2]],
    ) -> Body {
        let aft = (1.0 - cg_factor) * length_m;
        Body {
            mass_kg,
            inertia_kgm2,
            length_m,
            height_m,
            cg_factor,
            corners_body_m: [
                V2::new(-aft, -0.5 * height_m),
                V2::new(cg_factor * length_m, -0.5 * height_m),
            ],
            danger_body_m: danger_from_trailing_corner_m
                .iter()
                .map(|p| V2::new(p[0] - aft, p[1] - 0.5 * height_m))
                .collect(),
        }
    }

    /// Body-x of the trailing face (relative to the CG).
    pub fn s_trailing(&self) -> f64 {
        self.corners_body_m[TRAILING].x
    }

    /// Body-x of the leading face.
    pub fn s_leading(&self) -> f64 {
        self.corners_body_m[LEADING].x
    }

    /// Bay position of a body point at offset `b` for CG `c` and pitch `theta`.
    pub fn point(&self, c: V2, theta: f64, b: V2) -> V2 {
        c + rotate(theta, b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference_ceiling() -> Vec<V2> {
        vec![V2::new(0.0, 3.4), V2::new(17.446, 3.4)]
    }

    /// The gradient against central differences of the clearance, below, above and aft of
    /// the ceiling (step 1e-6 m: truncation ~1e-12, round-off ~1e-10 on 20 m coordinates).
    #[test]
    fn clearance_gradient_matches_finite_differences() {
        let c = reference_ceiling();
        for p in [
            V2::new(5.0, 3.0),
            V2::new(5.0, 3.5),
            V2::new(17.446 + 0.3, 3.1),
            V2::new(17.2, 2.9),
        ] {
            let (_, g) = clearance_with_gradient(&c, p);
            let e = 1e-6;
            let fd = V2::new(
                (clearance(&c, p + V2::new(e, 0.0)) - clearance(&c, p - V2::new(e, 0.0)))
                    / (2.0 * e),
                (clearance(&c, p + V2::new(0.0, e)) - clearance(&c, p - V2::new(0.0, e)))
                    / (2.0 * e),
            );
            assert!((g - fd).norm() < 1e-8, "{p:?}: {g:?} vs {fd:?}");
        }
    }

    /// Below a flat ceiling the clearance is the vertical gap; above it, minus that gap.
    #[test]
    fn clearance_below_and_above_a_flat_ceiling() {
        let c = reference_ceiling();
        assert!((clearance(&c, V2::new(5.0, 3.0)) - 0.4).abs() < 1e-15);
        assert!((clearance(&c, V2::new(5.0, 3.5)) + 0.1).abs() < 1e-14);
    }

    /// Aft of the ceiling's end: the Euclidean distance to the door edge (a 3-4-5 triangle).
    #[test]
    fn clearance_aft_of_the_ceiling_is_the_distance_to_the_door_edge() {
        let c = reference_ceiling();
        let p = V2::new(17.446 + 3.0, 3.4 + 4.0);
        assert!((clearance(&c, p) - 5.0).abs() < 1e-12);
        let p = V2::new(17.446 + 0.3, 3.4 - 0.4);
        assert!((clearance(&c, p) - 0.5).abs() < 1e-12);
    }

    /// A sloped ceiling: the nearest point is the foot of the perpendicular, not the point
    /// straight above (distance = vertical gap * cos(slope)).
    #[test]
    fn clearance_to_a_sloped_ceiling_is_perpendicular() {
        let c = vec![V2::new(0.0, 3.0), V2::new(10.0, 2.0)];
        let p = V2::new(5.0, 2.0);
        let slope = (0.1f64).atan();
        let expected = 0.5 * slope.cos();
        assert!((clearance(&c, p) - expected).abs() < 1e-14);
        assert!((clearance(&c, V2::new(5.0, 3.0)) + expected).abs() < 1e-14);
    }

    #[test]
    fn reference_floor_vertices() {
        let f = Floor::new(vec![
            V2::new(0.0, 0.0),
            V2::new(9.0, 0.0),
            V2::new(17.446, -0.64),
        ]);
        assert_eq!(f.contact_vertices, vec![1, 2]);
        assert!(f.is_horizontal(0) && !f.is_horizontal(1));
        assert!(f.normals[1].y > 0.0 && f.normals[1].x > 0.0);
        // A concave vertex (floor turning up) is not a contact vertex.
        let g = Floor::new(vec![
            V2::new(0.0, 0.0),
            V2::new(5.0, -1.0),
            V2::new(10.0, -1.0),
        ]);
        assert_eq!(g.contact_vertices, vec![2]);
    }

    #[test]
    fn body_corners_and_danger_points() {
        let b = Body::new(1.0, 1.0, 5.4, 2.2, 0.467, &[[4.3, 2.077]]);
        assert!((b.s_leading() - b.s_trailing() - 5.4).abs() < 1e-15);
        assert!((b.s_leading() - 0.467 * 5.4).abs() < 1e-15);
        // The danger point relative to the trailing bottom corner is recovered.
        let d = b.danger_body_m[0] - b.corners_body_m[TRAILING];
        assert!((d.x - 4.3).abs() < 1e-15 && (d.y - 2.077).abs() < 1e-15);
    }
}
