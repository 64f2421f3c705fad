//! The scenario: every input of one run, as a typed serde struct read from TOML.
//!
//! This is the single source of truth for input names. Keys carry their unit as a suffix
//! (`mass_kg`, `airspeed_kmh`); dimensionless keys have none. Every struct refuses unknown keys.
//! Values are *not* checked for physical sense here: that happens once, when the model is built
//! from the scenario (`crate::model::Model::build`), so a scenario edited by `--set` or by a
//! campaign sampler passes through the same rules.
//!
//! A dotted path (`bay.friction`) addresses any numeric field; see [`paths`].

pub mod paths;

use serde::{Deserialize, Serialize};

use crate::error::InputError;

/// The built-in default scenario (the seed paper's heavy cargo drop).
pub const HEAVY_CARGO_TOML: &str = include_str!("../../campaigns/heavy-cargo.toml");
/// The seed paper's airdropped missile (phase 2 only).
pub const MISSILE_LINE_SAIL_TOML: &str = include_str!("../../campaigns/missile-line-sail.toml");

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short identifier, e.g. `heavy-cargo`.
    pub name: String,
    pub environment: Environment,
    pub payload: Payload,
    /// Cargo bay geometry and contact parameters (phase 1). Required when
    /// `deployment.mode = "after_extraction"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bay: Option<Bay>,
    /// Extraction parachute and line (phase 1). Required with `bay`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extraction: Option<Extraction>,
    pub wind: Wind,
    /// Suspension-line bundle (phase 2).
    pub line: Line,
    /// The stowed main canopy, treated as a line (phase 2).
    pub canopy: Canopy,
    /// Deployment bag (phase 2).
    pub bag: Bag,
    /// Bridle between bag and pilot parachute (phase 2).
    pub bridle: Bridle,
    /// Pilot (traction) parachute (phase 2).
    pub pilot: Pilot,
    pub deployment: Deployment,
    pub solver: Solver,
    /// An analytic test function evaluated instead of the drop (see `crate::analytic`). A
    /// scenario with `[analytic]` may omit the physics sections: they are then the built-in heavy
    /// cargo's, built and validated but never run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub analytic: Option<Analytic>,
}

/// The analytic test functions (closed-form answers for the statistical methods' tests).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum AnalyticFunction {
    /// Ishigami and Homma: 3 inputs, U(-pi, pi); parameters `a` (default 7) and `b` (0.1).
    Ishigami,
    /// Sobol's G-function: one input per `coefficients` entry (its a_i), U(0, 1).
    GFunction,
    /// y = sum of `coefficients[i] * x[i]`.
    Linear,
    /// Limit state y = `beta` - (x_0 + ... + x_{d-1}) / sqrt(d), for x ~ N(0, I).
    LimitLinear,
    /// The two-input four-branch series system, branch offset `k` (default 7).
    FourBranch,
}

impl AnalyticFunction {
    pub fn as_str(self) -> &'static str {
        match self {
            AnalyticFunction::Ishigami => "ishigami",
            AnalyticFunction::GFunction => "g_function",
            AnalyticFunction::Linear => "linear",
            AnalyticFunction::LimitLinear => "limit_linear",
            AnalyticFunction::FourBranch => "four_branch",
        }
    }
}

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Analytic {
    pub function: AnalyticFunction,
    /// The inputs (dotted paths `analytic.x.0`, `analytic.x.1`, ...).
    pub x: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b: Option<f64>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub coefficients: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beta: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k: Option<f64>,
}

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Environment {
    /// Height of the release (the bay floor) above the ground.
    pub drop_altitude_m: f64,
    /// Aircraft (or missile) true airspeed. Exactly one of `airspeed_kmh` and `mach` is given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub airspeed_kmh: Option<f64>,
    /// Airspeed as a Mach number, with the US 1976 speed of sound at the drop altitude.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mach: Option<f64>,
    /// Aircraft pitch attitude ("flying angle"); tilts gravity in the bay frame.
    pub flying_angle_deg: f64,
    /// Gravitational acceleration (standard: 9.80665).
    pub gravity_mps2: f64,
}

/// Phase-2 aerodynamic model of the payload.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum PayloadAeroModel {
    /// Drag along the relative wind: `payload.drag_area_m2`.
    DragArea,
    /// Jorgensen slender body: normal force and axial force on `payload.diameter_m` x `length_m`.
    SlenderBody,
}

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DangerPoint {
    pub name: String,
    /// Body frame: origin at the trailing bottom corner, x towards the leading face.
    pub x_m: f64,
    /// Body frame: y up from the bottom face.
    pub y_m: f64,
}

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Payload {
    pub mass_kg: f64,
    /// Length of the payload (box length in the bay; body length for a slender body).
    pub length_m: f64,
    /// Box height (phase 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height_m: Option<f64>,
    /// Box width (inertia only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width_m: Option<f64>,
    /// Body diameter (slender body).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diameter_m: Option<f64>,
    /// CG distance behind the leading face, as a fraction of `length_m` (phase 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cg_factor: Option<f64>,
    /// Pitch inertia about the CG; absent: uniform box m (L^2 + H^2) / 12.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pitch_inertia_kgm2: Option<f64>,
    /// Bay-frame x of the leading (aft-most) face at t = 0 (phase 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub installation_position_m: Option<f64>,
    /// Points whose clearance to the ceiling is watched (phase 1).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub danger_points: Vec<DangerPoint>,
    /// Attitude held relative to the relative wind during line straightening (nose-up positive).
    pub angle_of_attack_deg: f64,
    pub aero_model: PayloadAeroModel,
    /// `drag_area` model: C_D S.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drag_area_m2: Option<f64>,
    /// `slender_body` model: Jorgensen's crossflow efficiency eta.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crossflow_efficiency: Option<f64>,
    /// `slender_body` model: crossflow drag coefficient C_dc.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crossflow_drag_coefficient: Option<f64>,
    /// `slender_body` model: axial force coefficient C_A on the reference area pi d^2 / 4.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axial_force_coefficient: Option<f64>,
}

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Bay {
    /// Floor polyline, bay frame (x aft from the forward end of the floor, y up), strictly
    /// increasing x. Its last vertex is the sill.
    pub floor_x_m: Vec<f64>,
    pub floor_y_m: Vec<f64>,
    /// Ceiling / exit structure polyline (danger-point clearance only), strictly increasing x.
    pub ceiling_x_m: Vec<f64>,
    pub ceiling_y_m: Vec<f64>,
    /// Kinetic Coulomb friction coefficient mu.
    pub friction: f64,
    /// Static friction coefficient mu_s >= mu.
    pub static_friction: f64,
    /// Normal restitution of impacts (0: plastic, the seed's eq. 14).
    pub restitution: f64,
}

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Extraction {
    /// K = F0 / (m g) at the nominal airspeed with no wind.
    pub traction_ratio: f64,
    /// Distance of the extraction chute aft of the sill, along the bay x axis.
    pub line_length_m: f64,
    /// Bay-frame height of the chute; absent: the attachment point's initial height.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chute_height_m: Option<f64>,
}

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Wind {
    /// Plateau speed of the 1-cosine directional gust.
    pub gust_max_mps: f64,
    /// Where the gust comes from, from the flight direction: 0 = headwind, 180 = tailwind.
    pub gust_direction_deg: f64,
    /// Top H of the gust band above ground; absent: the drop altitude.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gust_band_top_m: Option<f64>,
    /// Bound of the random wind's amplitude (uniform in [0, bound) at each knot).
    pub random_max_mps: f64,
    /// Time between random-wind knots.
    pub random_knot_spacing_s: f64,
}

/// Line drag coefficients.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum LineDragModel {
    /// C_N, C_T from the Reynolds number (Webster form).
    Webster,
    /// Constant `line.normal_drag_coefficient` and `line.tangential_drag_coefficient`.
    Constant,
}

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Line {
    /// Number of suspension lines N_lines in the bundle.
    pub count: u32,
    /// Length of the lines (payload attachment to canopy skirt).
    pub length_m: f64,
    /// Mass of the whole bundle.
    pub mass_kg: f64,
    /// Diameter d0 of one line.
    pub diameter_m: f64,
    /// EA of one line. Absent: breaking_force_n / breaking_strain.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ea_n: Option<f64>,
    /// Breaking force of one line.
    pub breaking_force_n: f64,
    /// Breaking strain of one line (used only when `ea_n` is absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub breaking_strain: Option<f64>,
    /// Damping ratio zeta in [0, 0.5] (the seed's B0).
    pub damping_ratio: f64,
    /// Pull-out resistance of the bundle (not per line).
    pub pullout_resistance_n: f64,
    /// Number of segments of the line.
    pub segments: u32,
    pub drag_model: LineDragModel,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal_drag_coefficient: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tangential_drag_coefficient: Option<f64>,
}

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Canopy {
    /// Length of the stowed canopy laid out as a line.
    pub length_m: f64,
    pub mass_kg: f64,
    pub pullout_resistance_n: f64,
    /// Fabric density, for the default diameter sqrt(4 mu_c / (pi rho_fabric)).
    pub fabric_density_kgm3: f64,
    /// Diameter; absent: the solid round section of the fabric density.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diameter_m: Option<f64>,
    /// EA of the canopy as a whole; absent: the bundle's (the radials continue the lines).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ea_n: Option<f64>,
    /// Damping ratio; absent: the line's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_ratio: Option<f64>,
    pub segments: u32,
}

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Bag {
    pub mass_kg: f64,
    pub drag_area_m2: f64,
    /// Initial gap between the line attachment and the bag.
    pub gap_m: f64,
}

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Bridle {
    /// Rest length; absent after extraction (it is the bag-to-pilot distance at hand-over).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length_m: Option<f64>,
    pub mass_kg: f64,
    pub ea_n: f64,
    pub damping_ratio: f64,
}

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Pilot {
    pub mass_kg: f64,
    /// Axial force coefficient C_A on the nominal area pi D0^2 / 4 (free deployment). After
    /// extraction the drag area is the one that set K and these two are absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axial_coefficient: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diameter_m: Option<f64>,
    /// Linear ramp of the drag area from zero (0: fully open at the start).
    pub fill_time_s: f64,
}

#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum DeploymentMode {
    /// Phase 1 (extraction), then phase 2 from its end state.
    AfterExtraction,
    /// Phase 2 only: the payload flies at the airspeed, the bag is ejected along its axis.
    Free,
}

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Deployment {
    pub mode: DeploymentMode,
    /// Ejection speed of bag and pilot relative to the payload (free deployment).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ejection_speed_mps: Option<f64>,
    /// Phase 2 goes on this long after line stretch (for the snatch peak).
    pub after_stretch_s: f64,
    /// Bow ratio above which a run has line sail.
    pub line_sail_threshold: f64,
    /// Phase-2 nodes held fixed in the ground frame where the run starts them, at rest
    /// (0 payload, 1..=N line then canopy, N + 1 bag, N + 2 pilot); empty in airdrops. For
    /// anchored set-ups such as a line hanging from a fixed point.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pinned_nodes: Vec<u32>,
    /// Free deployment only: start with the line and canopy out of the bag, laid straight at
    /// their rest lengths from the payload in this direction (degrees above the forward
    /// horizontal), the bag on the apex and the bridle beyond it (line stretch at t = 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub laid_out_angle_deg: Option<f64>,
}

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Solver {
    /// Phase-1 RK4 step.
    pub dt_s: f64,
    /// Phase-1 time limit (a payload still aboard then gets status `no_exit`).
    pub time_limit_s: f64,
    /// Phase-1 end: this long after CLEAR (the seed's "line straightened").
    pub after_clear_s: f64,
    /// Phase-2 RK4 step.
    pub line_dt_s: f64,
    /// Phase-2 time limit.
    pub line_time_limit_s: f64,
    /// Reduce `line_dt_s` to the stability limit instead of refusing it.
    pub reduce_line_dt: bool,
}

impl Scenario {
    /// Parse a scenario from TOML text. `origin` names the source in messages.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Scenario, InputError> {
        // A physics scenario in one typed pass (a value tree first costs a third more, every
        // `simulate` and campaign start); an analytic one, or any refusal, by the table below.
        if let Ok(s @ Scenario { analytic: None, .. }) = toml::from_str::<Scenario>(text) {
            return Ok(s);
        }
        let mut table: toml::Table =
            toml::from_str(text).map_err(|e| InputError::parse(origin, text, &e))?;
        let analytic = Scenario::add_placeholder_physics(&mut table);
        toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| {
                // A value tree has no positions: a physics scenario's refusal is read again
                // from the text, for the message with its line and column.
                match analytic {
                    false => match toml::from_str::<Scenario>(text) {
                        Err(positioned) => InputError::parse(origin, text, &positioned),
                        Ok(_) => InputError::parse(origin, text, &e),
                    },
                    true => InputError::parse(origin, text, &e),
                }
            })
    }

    /// Read a scenario from a TOML value (a campaign's inline `[scenario]`), with the same rule
    /// for analytic scenarios as [`Scenario::from_toml_str`].
    pub fn from_toml_value(v: toml::Value) -> Result<Scenario, toml::de::Error> {
        match v {
            toml::Value::Table(mut t) => {
                Scenario::add_placeholder_physics(&mut t);
                toml::Value::Table(t).try_into()
            }
            other => other.try_into(),
        }
    }

    /// For a table with `[analytic]`: add the sections it omits, taken from the built-in heavy
    /// cargo (never run, only there because a `Scenario` always has its physics), and say so. A
    /// physics scenario is left as it is: it must give every section itself.
    fn add_placeholder_physics(table: &mut toml::Table) -> bool {
        if !table.contains_key("analytic") {
            return false;
        }
        let base: toml::Table =
            toml::from_str(HEAVY_CARGO_TOML).expect("the built-in scenario parses");
        for (k, v) in base {
            table.entry(k).or_insert(v);
        }
        true
    }

    /// The built-in heavy-cargo scenario.
    pub fn heavy_cargo() -> Scenario {
        Scenario::from_toml_str(HEAVY_CARGO_TOML, "built-in heavy-cargo.toml")
            .expect("the built-in scenario parses")
    }

    /// The built-in missile scenario.
    pub fn missile_line_sail() -> Scenario {
        Scenario::from_toml_str(MISSILE_LINE_SAIL_TOML, "built-in missile-line-sail.toml")
            .expect("the built-in scenario parses")
    }

    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("a scenario always serializes")
    }
}
