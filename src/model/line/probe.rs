//! Timing probes of the line model's derivative for `airdrop bench`: the full derivative at a
//! chain's current state, and its elastic part alone (the same segment pass, node sums,
//! bridle and gravity, no air), so that the bench can split the aerodynamics' share out of the
//! line model's time. The aerodynamics (the relative air velocity split along each node's
//! tangent, the drag coefficients and their exact fallback, the payload's, bag's and pilot's
//! forces) run in the same pass as the tensions, so they have no time of their own to clock.
//! Nothing here is on a run's path.

use super::chain::{self, blocks, bridle, deployed_tensions, ChainParams, Kernel, Scratch};
use super::LineWorkspace;

impl LineWorkspace {
    /// The full derivative at the current state into `out` (4 `node_count()` long; the state
    /// is unchanged, the scratch holds this evaluation's diagnostics).
    pub fn probe_derivative(&mut self, out: &mut [f64]) {
        let LineWorkspace { p, s, y, t_s, .. } = self;
        chain::derivative(p, s, *t_s, y, out);
    }

    /// The derivative without the air at the current state into `out`.
    pub fn probe_elastic_derivative(&mut self, out: &mut [f64]) {
        let LineWorkspace { p, s, y, .. } = self;
        elastic_derivative(p, s, y, out);
    }
}

/// The derivative with every aerodynamic force left out, compiled like
/// [`chain::derivative`] (the same kernel choice).
pub fn elastic_derivative(p: &ChainParams, s: &mut Scratch, y: &[f64], dy: &mut [f64]) {
    match p.kernel() {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `ChainParams` holds Avx2 only when the CPU has AVX2 and FMA.
        Kernel::Avx2 => unsafe { elastic_avx2(p, s, y, dy) },
        _ => elastic_body(p, s, y, dy),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn elastic_avx2(p: &ChainParams, s: &mut Scratch, y: &[f64], dy: &mut [f64]) {
    elastic_body(p, s, y, dy)
}

#[inline(always)]
fn elastic_body(p: &ChainParams, s: &mut Scratch, y: &[f64], dy: &mut [f64]) {
    let n = p.n_nodes;
    assert!(y.len() == 4 * n && dy.len() == 4 * n && s.seg_len.len() == n);
    let ([px, py, vx, vy], [dpx, dpy, fx, fy]) = blocks(y, dy, n);
    let nd = p.n_dep.min(p.n_seg);
    let (bag, pilot, g) = (p.n_seg + 1, p.n_seg + 2, p.gravity);
    deployed_tensions(p, s, [px, py, vx, vy], nd);
    for i in 0..=nd {
        fx[i] = s.seg_gx[i + 1] - s.seg_gx[i];
        fy[i] = s.seg_gy[i + 1] - s.seg_gy[i];
    }
    fx[bag] = 0.0;
    fy[bag] = 0.0;
    fx[pilot] = 0.0;
    fy[pilot] = 0.0;
    s.bridle_tension = bridle(p, [px, py, vx, vy], fx, fy);
    if p.stretched {
        let a = p.n_seg;
        let (sx, sy) = (fx[a] + fx[bag], fy[a] + fy[bag]);
        (fx[a], fy[a], fx[bag], fy[bag]) = (sx, sy, sx, sy);
    }
    for i in (0..=nd).chain([bag, pilot]) {
        fx[i] *= p.inv_mass[i];
        fy[i] = fy[i] * p.inv_mass[i] - g;
    }
    for i in (nd + 1)..=p.n_seg {
        (dpx[i], dpy[i], fx[i], fy[i]) = (0.0, 0.0, 0.0, 0.0);
    }
    for &i in &p.pins {
        (dpx[i], dpy[i], fx[i], fy[i]) = (0.0, 0.0, 0.0, 0.0);
    }
}

#[cfg(test)]
mod tests {
    use crate::model::line::{LineModel, LineWorkspace, Progress};
    use crate::model::wind::WindField;
    use crate::model::EnvModel;
    use crate::scenario::{LineDragModel, Scenario};

    /// In air of zero density the full derivative is the elastic one: what the probe leaves
    /// out is the aerodynamics and nothing else. Checked mid-deployment (pull-out, some nodes
    /// stowed) and after line stretch (the bag on the apex).
    #[test]
    fn without_air_the_full_derivative_is_the_elastic_one() {
        let mut s = Scenario::missile_line_sail();
        s.line.drag_model = LineDragModel::Constant;
        s.line.normal_drag_coefficient = Some(1.1);
        s.line.tangential_drag_coefficient = Some(0.01);
        let env = EnvModel::build(&s).unwrap();
        let m = LineModel::build(&s, &env).unwrap();
        let mut ws = LineWorkspace::default();
        ws.begin(&m, &env, &WindField::calm(), None).unwrap();
        let mut checked = [false, false];
        while !checked[1] {
            assert_eq!(ws.step(None), Progress::Running);
            let stage = usize::from(ws.is_stretched());
            if checked[stage] || (stage == 0 && ws.n_deployed() < 5) {
                continue;
            }
            let mut a = ws.clone();
            a.p.half_rho = 0.0;
            a.p.mat_half_rho_d = [0.0, 0.0];
            let mut b = a.clone();
            let len = 4 * ws.node_count();
            let (mut fa, mut fb, mut fc) = (vec![0.0; len], vec![0.0; len], vec![0.0; len]);
            a.probe_derivative(&mut fa);
            b.probe_elastic_derivative(&mut fb);
            assert_eq!(fa, fb, "stretched: {}", stage == 1);
            // With air they differ (the probe does leave something out).
            ws.clone().probe_derivative(&mut fc);
            assert_ne!(fc, fb);
            checked[stage] = true;
        }
    }
}
