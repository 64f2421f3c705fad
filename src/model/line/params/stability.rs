//! The explicit RK4 step of phase 2 against its stability limit (Gershgorin over the full
//! chain, docs/model.md Numerics): the limit, the step used, and the step count it implies.

use crate::error::InputError;
use crate::model::steps;

use super::LineModel;

/// RK4 stability bound on w_max dt (docs/model.md Numerics): 2 sqrt 2 on the imaginary axis for an
/// undamped chain, 2.6 as the safe bound once strain-rate damping (zeta <= 0.5) is present.
pub const RK4_LIMIT_UNDAMPED: f64 = 2.8;
pub const RK4_LIMIT_DAMPED: f64 = 2.6;

/// The node that sets the stability limit, and the limit.
#[derive(Clone, Debug, PartialEq)]
pub struct StabilityLimit {
    pub dt_max_s: f64,
    pub w_max_rps: f64,
    /// Node index in the full chain (0 payload, 1..=N line/canopy, N+1 bag, N+2 pilot).
    pub node: usize,
    /// Human-readable: which node, which segments, k and m.
    pub description: String,
}

impl StabilityLimit {
    /// No limit yet (before [`LineModel::choose_step`]).
    pub(super) fn unset() -> StabilityLimit {
        StabilityLimit {
            dt_max_s: f64::INFINITY,
            w_max_rps: 0.0,
            node: 0,
            description: String::new(),
        }
    }
}

impl LineModel {
    /// Set the stability limit with the bridle at its build-time length (the free
    /// deployment's, or the nominal extraction line's), the step in use against it, and check
    /// the step count the time limit implies.
    pub(super) fn choose_step(&mut self) -> Result<(), InputError> {
        let requested_dt = self.requested_dt_s;
        let bridle_len = match self.start {
            super::Start::Free {
                bridle_length_m, ..
            } => bridle_length_m,
            super::Start::AfterExtraction {
                nominal_bridle_length_m,
            } => nominal_bridle_length_m,
        };
        self.stability = self.stability_limit(bridle_len);
        self.dt_s = self.admissible_dt(requested_dt, &self.stability)?;
        let what = if self.dt_s < requested_dt {
            format!(
                "phase 2 (solver.line_time_limit_s, with the step reduced to the stability \
                 limit {:e} s)",
                self.dt_s
            )
        } else {
            "phase 2 (solver.line_time_limit_s)".to_string()
        };
        steps::check_step_count(
            "solver.line_dt_s",
            requested_dt,
            self.time_limit_s,
            self.dt_s,
            &what,
        )?;
        Ok(())
    }

    /// The step to use given `limit`: `requested` if stable, the limit if reduction is allowed,
    /// else an error on `solver.line_dt_s` naming the node and segments that set the limit.
    pub fn admissible_dt(&self, requested: f64, limit: &StabilityLimit) -> Result<f64, InputError> {
        if requested <= limit.dt_max_s {
            Ok(requested)
        } else if self.reduce_dt {
            Ok(limit.dt_max_s)
        } else {
            Err(InputError::new(
                "solver.line_dt_s",
                requested,
                format!(
                    "exceeds the RK4 stability limit {:.6e} s of the line (w_max = {:.6e} rad/s, \
                     Gershgorin over the full chain with the emptiest bag) set by {}; use a step \
                     <= {:.6e} s or set solver.reduce_line_dt = true",
                    limit.dt_max_s, limit.w_max_rps, limit.description, limit.dt_max_s
                ),
            ))
        }
    }

    /// Gershgorin bound over the full chain with the emptiest bag (docs/model.md Numerics):
    /// w_max^2 <= max_i 2 (sum of k = EA / l0 at node i) / m_i, the bag sitting on the apex.
    pub fn stability_limit(&self, bridle_length_m: f64) -> StabilityLimit {
        let n = self.segments();
        let k_seg = |k: usize| self.seg_ea_n[k] / self.seg_l0_m[k];
        let k_bridle = self.bridle_ea_n / bridle_length_m;
        let seg_name = |k: usize| {
            format!(
                "segment {k} ({}, k = {:.4e} N/m)",
                if self.seg_material[k] == 0 {
                    "line"
                } else {
                    "canopy"
                },
                k_seg(k)
            )
        };
        let mut best = (0.0f64, 0usize, String::new());
        let mut consider = |w2: f64, node: usize, desc: String| {
            if w2 > best.0 {
                best = (w2, node, desc);
            }
        };
        // Payload node.
        let m0 = self.node_mass_kg[0];
        consider(
            2.0 * k_seg(1) / m0,
            0,
            format!("node 0 (payload, m = {m0:.4e} kg) on {}", seg_name(1)),
        );
        for i in 1..=n {
            let (m, ks, desc) = if i < n {
                (
                    self.node_mass_kg[i],
                    k_seg(i) + k_seg(i + 1),
                    format!("{} and {}", seg_name(i), seg_name(i + 1)),
                )
            } else {
                (
                    self.node_mass_kg[i] + self.bag_mass_kg + 0.5 * self.bridle_mass_kg,
                    k_seg(i) + k_bridle,
                    format!(
                        "{} and the bridle (k = {k_bridle:.4e} N/m), with the empty bag on the apex",
                        seg_name(i)
                    ),
                )
            };
            consider(
                2.0 * ks / m,
                i,
                format!("node {i} (m = {m:.4e} kg) between {desc}"),
            );
        }
        let mp = self.pilot_mass_kg + 0.5 * self.bridle_mass_kg;
        consider(
            2.0 * k_bridle / mp,
            n + 2,
            format!(
                "node {} (pilot, m = {mp:.4e} kg) on the bridle (k = {k_bridle:.4e} N/m)",
                n + 2
            ),
        );
        let damped =
            self.materials.iter().any(|m| m.damping_ratio > 0.0) || self.bridle_damping_ratio > 0.0;
        let c = if damped {
            RK4_LIMIT_DAMPED
        } else {
            RK4_LIMIT_UNDAMPED
        };
        let w = best.0.sqrt();
        StabilityLimit {
            dt_max_s: c / w,
            w_max_rps: w,
            node: best.1,
            description: best.2,
        }
    }
}
