//! Phase-2 parameters: [`LineModel::build`] validates the scenario once, derives every SI
//! quantity the chain needs and computes the explicit RK4 stability limit. One file per part
//! of the chain:
//!
//! - [`payload`]: the payload's mass, angle of attack and aerodynamics;
//! - [`materials`]: the line bundle and the canopy (lengths, EA, damping, drag, segment counts);
//! - [`segments`]: the discretisation: rest lengths, EA and damping B per segment, lumped
//!   node masses;
//! - [`deployment`]: the bag, bridle and pilot chute, how phase 2 starts (after extraction,
//!   ejected or laid out), pinned nodes, the end after line stretch;
//! - [`stability`]: the Gershgorin stability limit (docs/model.md Numerics) and the step used.

mod deployment;
mod materials;
mod payload;
mod segments;
mod stability;

pub use stability::{StabilityLimit, RK4_LIMIT_DAMPED, RK4_LIMIT_UNDAMPED};

use crate::error::{check, InputError};
use crate::model::EnvModel;
use crate::scenario::Scenario;

use deployment::{BagBridlePilot, DeploymentParams};
use materials::LineAndCanopy;
use payload::Payload;
use segments::Segments;

/// The most line-plus-canopy segments, checked before any buffer is sized.
pub const MAX_SEGMENTS: usize = 1000;

/// Drag coefficients of one line material.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum DragCoefficients {
    #[default]
    Webster,
    Constant {
        normal: f64,
        tangential: f64,
    },
}

/// A line material: the suspension-line bundle (0) or the stowed canopy (1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Aerodynamic diameter (the bundle's equivalent diameter with shading, or the canopy's).
    pub diameter_m: f64,
    pub drag: DragCoefficients,
    /// Mass per length.
    pub mu_kgpm: f64,
    /// EA of the whole bundle (or canopy).
    pub ea_n: f64,
    pub damping_ratio: f64,
    /// Pull-out resistance of this material, bundle value.
    pub pullout_n: f64,
}

/// Payload aerodynamics in phase 2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PayloadAero {
    /// F = 1/2 rho |v| v C_D S.
    DragArea { drag_area_m2: f64 },
    /// Jorgensen: normal force q S_ref C_N(alpha) on the nose-up side, axial q S_ref C_A along
    /// -e_b. C_N is constant because alpha is held constant.
    SlenderBody {
        s_ref_m2: f64,
        normal_coefficient: f64,
        axial_coefficient: f64,
    },
}

/// How phase 2 starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    /// From phase 1's hand-over; the bridle rest length and the pilot's drag area come from it.
    AfterExtraction {
        /// Nominal bridle length for the build-time stability check (the extraction line).
        nominal_bridle_length_m: f64,
    },
    /// Free deployment: payload at the airspeed along x, bag and pilot ejected along -e_b.
    Free {
        ejection_speed_mps: f64,
        bridle_length_m: f64,
        pilot_drag_area_m2: f64,
    },
}

/// Validated phase-2 parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct LineModel {
    pub start: Start,
    pub gravity_mps2: f64,
    pub payload_mass_kg: f64,
    pub angle_of_attack_rad: f64,
    pub payload_aero: PayloadAero,
    pub line_count: u32,
    /// Breaking force of the bundle N_lines F_r.
    pub bundle_breaking_force_n: f64,
    pub line_segments: usize,
    pub canopy_segments: usize,
    /// Materials: [0] lines, [1] canopy.
    pub materials: [Material; 2],
    /// Per segment k = 1..=N (index 0 unused): rest length, EA, damping B, material.
    pub seg_l0_m: Vec<f64>,
    pub seg_ea_n: Vec<f64>,
    pub seg_b_ns: Vec<f64>,
    pub seg_material: Vec<u8>,
    /// Lumped masses of nodes 0..=N when deployed: payload plus half of segment 1, then half of
    /// each adjacent segment.
    pub node_mass_kg: Vec<f64>,
    /// Full line-plus-canopy length.
    pub full_length_m: f64,
    pub bag_mass_kg: f64,
    pub bag_drag_area_m2: f64,
    pub bag_gap_m: f64,
    pub bridle_mass_kg: f64,
    pub bridle_ea_n: f64,
    pub bridle_damping_ratio: f64,
    pub pilot_mass_kg: f64,
    pub pilot_fill_time_s: f64,
    pub after_stretch_s: f64,
    pub line_sail_threshold: f64,
    /// Nodes held fixed where the run starts them (`deployment.pinned_nodes`), ascending.
    pub pinned_nodes: Vec<usize>,
    /// Free deployment laid out along this angle (`deployment.laid_out_angle_deg`), see
    /// [`super::laid_out`].
    pub laid_out_angle_rad: Option<f64>,
    /// The step in use (reduced to the limit when `solver.reduce_line_dt`).
    pub dt_s: f64,
    /// The step the scenario asked for.
    pub requested_dt_s: f64,
    pub reduce_dt: bool,
    pub time_limit_s: f64,
    /// Stability limit of the full chain with the emptiest bag (bridle at its nominal length
    /// after extraction; re-checked with the real length when the run starts).
    pub stability: StabilityLimit,
}

impl LineModel {
    /// Number of line-plus-canopy segments N (nodes 1..=N).
    pub fn segments(&self) -> usize {
        self.line_segments + self.canopy_segments
    }

    /// Bridle damping B = 2 zeta m_b sqrt(EA / mu) for rest length `l_m`.
    pub fn bridle_b(&self, l_m: f64) -> f64 {
        if self.bridle_mass_kg <= 0.0 {
            return 0.0;
        }
        let mu = self.bridle_mass_kg / l_m;
        2.0 * self.bridle_damping_ratio * self.bridle_mass_kg * (self.bridle_ea_n / mu).sqrt()
    }

    /// Validate the scenario's phase-2 inputs once and derive everything the chain needs.
    /// Fields are checked in the order of the scenario file (payload, line, canopy, bag,
    /// bridle, pilot, deployment, solver): the first bad one is the error.
    pub fn build(s: &Scenario, env: &EnvModel) -> Result<Self, InputError> {
        let payload = Payload::build(s)?;
        let lc = LineAndCanopy::build(s)?;
        let seg = Segments::build(&lc, payload.mass_kg);
        let ends = BagBridlePilot::build(s, lc.line_length_m, lc.canopy_length_m)?;
        let dep = DeploymentParams::build(s, lc.line_segments + lc.canopy_segments)?;
        let so = &s.solver;
        let requested_dt = check::positive("solver.line_dt_s", so.line_dt_s)?;
        let time_limit = check::positive("solver.line_time_limit_s", so.line_time_limit_s)?;

        let mut model = LineModel {
            start: dep.start,
            gravity_mps2: env.gravity_mps2,
            payload_mass_kg: payload.mass_kg,
            angle_of_attack_rad: payload.angle_of_attack_rad,
            payload_aero: payload.aero,
            line_count: lc.line_count,
            bundle_breaking_force_n: lc.bundle_breaking_force_n,
            line_segments: lc.line_segments,
            canopy_segments: lc.canopy_segments,
            materials: lc.materials,
            seg_l0_m: seg.l0_m,
            seg_ea_n: seg.ea_n,
            seg_b_ns: seg.b_ns,
            seg_material: seg.material,
            node_mass_kg: seg.node_mass_kg,
            full_length_m: lc.line_length_m + lc.canopy_length_m,
            bag_mass_kg: ends.bag_mass_kg,
            bag_drag_area_m2: ends.bag_drag_area_m2,
            bag_gap_m: ends.bag_gap_m,
            bridle_mass_kg: ends.bridle_mass_kg,
            bridle_ea_n: ends.bridle_ea_n,
            bridle_damping_ratio: ends.bridle_damping_ratio,
            pilot_mass_kg: ends.pilot_mass_kg,
            pilot_fill_time_s: ends.pilot_fill_time_s,
            after_stretch_s: dep.after_stretch_s,
            line_sail_threshold: dep.line_sail_threshold,
            pinned_nodes: dep.pinned_nodes,
            laid_out_angle_rad: dep.laid_out_angle_rad,
            dt_s: requested_dt,
            requested_dt_s: requested_dt,
            reduce_dt: so.reduce_line_dt,
            time_limit_s: time_limit,
            stability: StabilityLimit::unset(),
        };
        model.choose_step()?;
        Ok(model)
    }
}
