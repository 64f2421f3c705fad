//! The chain's discretisation: each material cut into equal segments, each segment's rest
//! length, stiffness EA and strain-rate damping B, and the masses lumped on the nodes.

use super::materials::LineAndCanopy;

/// Per segment k = 1..=N (index 0 unused), and the lumped node masses 0..=N.
pub(super) struct Segments {
    pub l0_m: Vec<f64>,
    pub ea_n: Vec<f64>,
    pub b_ns: Vec<f64>,
    pub material: Vec<u8>,
    pub node_mass_kg: Vec<f64>,
}

impl Segments {
    /// Segments 1..=line_segments are line, the rest canopy. Node 0 carries the payload plus
    /// half of segment 1, every other node half of each adjacent segment (the apex only its
    /// own half: the bag's mass is the deployment's).
    pub(super) fn build(lc: &LineAndCanopy, payload_mass_kg: f64) -> Segments {
        let ns_line = lc.line_segments;
        let ns_canopy = lc.canopy_segments;
        let n = ns_line + ns_canopy;
        let mut seg_l0 = vec![0.0; n + 1];
        let mut seg_ea = vec![0.0; n + 1];
        let mut seg_b = vec![0.0; n + 1];
        let mut seg_mat = vec![0u8; n + 1];
        let mut seg_mass = vec![0.0; n + 1];
        for k in 1..=n {
            let (mat, l0) = if k <= ns_line {
                (0u8, lc.line_length_m / ns_line as f64)
            } else {
                (1u8, lc.canopy_length_m / ns_canopy as f64)
            };
            let m = &lc.materials[mat as usize];
            let mb = m.mu_kgpm * l0;
            seg_l0[k] = l0;
            seg_ea[k] = m.ea_n;
            seg_mass[k] = mb;
            // B = 2 zeta m_b sqrt(EA / mu_l) (docs/model.md, internal forces).
            seg_b[k] = 2.0 * m.damping_ratio * mb * (m.ea_n / m.mu_kgpm).sqrt();
            seg_mat[k] = mat;
        }
        let mut node_mass = vec![0.0; n + 1];
        node_mass[0] = payload_mass_kg + 0.5 * seg_mass[1];
        for i in 1..=n {
            let right = if i < n { seg_mass[i + 1] } else { 0.0 };
            node_mass[i] = 0.5 * (seg_mass[i] + right);
        }
        Segments {
            l0_m: seg_l0,
            ea_n: seg_ea,
            b_ns: seg_b,
            material: seg_mat,
            node_mass_kg: node_mass,
        }
    }
}
