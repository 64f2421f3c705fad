//! A free deployment that starts laid out (`deployment.laid_out_angle_deg`): the line and
//! canopy already out of the bag and straight, for set-ups where the deployment itself is not
//! the question (an anchored line swinging under an end mass, a towed stretched line). The
//! angle is validated with the other deployment inputs (`params/deployment.rs`).

use super::params::LineModel;
use super::LineWorkspace;

impl LineWorkspace {
    /// Lay the chain out from the payload along `angle_rad` (from the forward horizontal,
    /// upwards positive): node i at the sum of the rest lengths of segments 1..=i, the bag on
    /// the apex, the pilot one bridle rest length beyond it, every node with the payload's
    /// velocity and every line and canopy node's mass out of the bag (line stretch at t = 0).
    /// Called by [`LineWorkspace::begin`] after the payload is placed and the bag's mass set.
    pub(super) fn lay_out(&mut self, m: &LineModel, angle_rad: f64) {
        let n = self.p.n_nodes;
        let big_n = self.p.n_seg;
        let (uy, ux) = angle_rad.sin_cos();
        let y = &mut self.y;
        let (x0, y0, vx0, vy0) = (y[0], y[n], y[2 * n], y[3 * n]);
        let mut put = |i: usize, s: f64| {
            y[i] = x0 + s * ux;
            y[n + i] = y0 + s * uy;
            y[2 * n + i] = vx0;
            y[3 * n + i] = vy0;
        };
        let mut s = 0.0;
        for i in 1..=big_n {
            s += m.seg_l0_m[i];
            put(i, s);
        }
        put(big_n + 1, s);
        put(big_n + 2, s + self.p.bridle_l0);
        for i in 1..big_n {
            self.p.inv_mass[i] = 1.0 / self.node_mass[i];
        }
        // The stripped bag rides the apex: one body, as after a line stretch in flight.
        let inv = 1.0 / (self.node_mass[big_n] + self.bag_body_mass);
        self.p.inv_mass[big_n] = inv;
        self.p.inv_mass[big_n + 1] = inv;
        self.p.n_dep = big_n;
        self.p.stretched = true;
    }
}
