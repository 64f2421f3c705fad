//! Phase-2 parameters: [`LineModel::build`] validates the scenario once, derives every SI
//! quantity the chain needs (segment rest lengths, EA, damping B, lumped node masses, drag
//! factors) and computes the explicit RK4 stability limit (Gershgorin, docs/model.md Numerics).

use crate::error::{check, InputError};
use crate::model::{steps, EnvModel};
use crate::scenario::{DeploymentMode, LineDragModel, PayloadAeroModel, Scenario};

use super::aero;

/// RK4 stability bound on w_max dt (docs/model.md Numerics): 2 sqrt 2 on the imaginary axis for an
/// undamped chain, 2.6 as the safe bound once strain-rate damping (zeta <= 0.5) is present.
pub const RK4_LIMIT_UNDAMPED: f64 = 2.8;
pub const RK4_LIMIT_DAMPED: f64 = 2.6;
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

/// The payload's aerodynamics (`payload.aero_model`) at the angle of attack `alpha` (rad).
fn payload_aero(s: &Scenario, alpha: f64) -> Result<PayloadAero, InputError> {
    let p = &s.payload;
    Ok(match p.aero_model {
        PayloadAeroModel::DragArea => {
            let a = check::required(
                "payload.drag_area_m2",
                p.drag_area_m2,
                "with payload.aero_model = \"drag_area\"",
            )?;
            PayloadAero::DragArea {
                drag_area_m2: check::non_negative("payload.drag_area_m2", a)?,
            }
        }
        PayloadAeroModel::SlenderBody => {
            let why = "with payload.aero_model = \"slender_body\"";
            let d = check::positive(
                "payload.diameter_m",
                check::required("payload.diameter_m", p.diameter_m, why)?,
            )?;
            let len = check::positive("payload.length_m", p.length_m)?;
            let eta = check::non_negative(
                "payload.crossflow_efficiency",
                check::required("payload.crossflow_efficiency", p.crossflow_efficiency, why)?,
            )?;
            let cdc = check::non_negative(
                "payload.crossflow_drag_coefficient",
                check::required(
                    "payload.crossflow_drag_coefficient",
                    p.crossflow_drag_coefficient,
                    why,
                )?,
            )?;
            let ca = check::non_negative(
                "payload.axial_force_coefficient",
                check::required(
                    "payload.axial_force_coefficient",
                    p.axial_force_coefficient,
                    why,
                )?,
            )?;
            let s_ref = std::f64::consts::PI * d * d / 4.0;
            PayloadAero::SlenderBody {
                s_ref_m2: s_ref,
                normal_coefficient: aero::jorgensen_normal_coefficient(alpha, eta, cdc, d, len),
                axial_coefficient: ca,
            }
        }
    })
}

/// How phase 2 starts (`deployment.mode`): a free deployment with its ejection, or the
/// hand-over from phase 1, whose own inputs must then be absent here.
fn start(s: &Scenario, laid_out_angle_rad: Option<f64>) -> Result<Start, InputError> {
    let (d, b, pl) = (&s.deployment, &s.bridle, &s.pilot);
    Ok(match d.mode {
        DeploymentMode::Free => {
            let why = "for a free deployment";
            // A laid-out line is not ejected (the speed is refused with the angle).
            let v_ej = match laid_out_angle_rad {
                Some(_) => 0.0,
                None => check::non_negative(
                    "deployment.ejection_speed_mps",
                    check::required("deployment.ejection_speed_mps", d.ejection_speed_mps, why)?,
                )?,
            };
            let lb = check::positive(
                "bridle.length_m",
                check::required("bridle.length_m", b.length_m, why)?,
            )?;
            let ca = check::non_negative(
                "pilot.axial_coefficient",
                check::required("pilot.axial_coefficient", pl.axial_coefficient, why)?,
            )?;
            let dp = check::positive(
                "pilot.diameter_m",
                check::required("pilot.diameter_m", pl.diameter_m, why)?,
            )?;
            Start::Free {
                ejection_speed_mps: v_ej,
                bridle_length_m: lb,
                pilot_drag_area_m2: ca * std::f64::consts::PI * dp * dp / 4.0,
            }
        }
        DeploymentMode::AfterExtraction => {
            let rule = "must be absent after extraction (it comes from the hand-over)";
            if let Some(v) = b.length_m {
                return Err(InputError::new("bridle.length_m", v, rule));
            }
            if let Some(v) = pl.axial_coefficient {
                return Err(InputError::new(
                    "pilot.axial_coefficient",
                    v,
                    "must be absent after extraction (the pilot's drag area is the one that set K)",
                ));
            }
            if let Some(v) = pl.diameter_m {
                return Err(InputError::new(
                    "pilot.diameter_m",
                    v,
                    "must be absent after extraction (the pilot's drag area is the one that set K)",
                ));
            }
            let ex = s.extraction.as_ref().ok_or_else(|| {
                InputError::new(
                    "extraction",
                    "(missing)",
                    "is required for deployment.mode = after_extraction",
                )
            })?;
            let nominal = check::positive("extraction.line_length_m", ex.line_length_m)?;
            Start::AfterExtraction {
                nominal_bridle_length_m: nominal,
            }
        }
    })
}

/// `deployment.pinned_nodes` checked against a chain of `n_seg` segments (nodes 0..=N + 2):
/// each a node of the chain, none twice.
fn pinned_nodes(nodes: &[u32], n_seg: usize) -> Result<Vec<usize>, InputError> {
    let mut out: Vec<usize> = Vec::with_capacity(nodes.len());
    for (k, &i) in nodes.iter().enumerate() {
        let path = format!("deployment.pinned_nodes.{k}");
        let i = i as usize;
        if i > n_seg + 2 {
            return Err(InputError::new(
                path,
                i,
                format!(
                    "must be a node of the chain: 0 (payload) to {} (pilot) with {n_seg} segments",
                    n_seg + 2
                ),
            ));
        }
        if out.contains(&i) {
            return Err(InputError::new(path, i, "is pinned twice"));
        }
        out.push(i);
    }
    out.sort_unstable();
    Ok(out)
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

    pub fn build(s: &Scenario, env: &EnvModel) -> Result<Self, InputError> {
        let p = &s.payload;
        let payload_mass_kg = check::positive("payload.mass_kg", p.mass_kg)?;
        let alpha_deg = check::within(
            "payload.angle_of_attack_deg",
            p.angle_of_attack_deg,
            -90.0,
            90.0,
        )?;
        let alpha = alpha_deg.to_radians();
        let payload_aero = payload_aero(s, alpha)?;

        // Lines.
        let l = &s.line;
        if l.count == 0 {
            return Err(InputError::new("line.count", l.count, "must be >= 1"));
        }
        let n_lines = l.count as f64;
        let line_length = check::positive("line.length_m", l.length_m)?;
        let line_mass = check::positive("line.mass_kg", l.mass_kg)?;
        let d0 = check::positive("line.diameter_m", l.diameter_m)?;
        let breaking = check::positive("line.breaking_force_n", l.breaking_force_n)?;
        let ea_one = match l.ea_n {
            Some(ea) => check::positive("line.ea_n", ea)?,
            None => {
                let eps = check::required(
                    "line.breaking_strain",
                    l.breaking_strain,
                    "when line.ea_n is absent (EA = F_r / eps_max)",
                )?;
                breaking / check::positive("line.breaking_strain", eps)?
            }
        };
        let line_zeta = check::within("line.damping_ratio", l.damping_ratio, 0.0, 0.5)?;
        let line_pullout =
            check::non_negative("line.pullout_resistance_n", l.pullout_resistance_n)?;
        if l.segments == 0 {
            return Err(InputError::new("line.segments", l.segments, "must be >= 1"));
        }
        let line_drag = drag_coefficients(
            l.drag_model,
            "line",
            l.normal_drag_coefficient,
            l.tangential_drag_coefficient,
        )?;
        let bundle_ea = n_lines * ea_one;

        // Canopy.
        let c = &s.canopy;
        let canopy_length = check::positive("canopy.length_m", c.length_m)?;
        let canopy_mass = check::positive("canopy.mass_kg", c.mass_kg)?;
        let canopy_pullout =
            check::non_negative("canopy.pullout_resistance_n", c.pullout_resistance_n)?;
        let rho_fabric = check::positive("canopy.fabric_density_kgm3", c.fabric_density_kgm3)?;
        let canopy_mu = canopy_mass / canopy_length;
        let canopy_d = match c.diameter_m {
            Some(d) => check::positive("canopy.diameter_m", d)?,
            None => aero::solid_section_diameter(canopy_mu, rho_fabric),
        };
        let canopy_ea = match c.ea_n {
            Some(ea) => check::positive("canopy.ea_n", ea)?,
            None => bundle_ea,
        };
        let canopy_zeta = match c.damping_ratio {
            Some(z) => check::within("canopy.damping_ratio", z, 0.0, 0.5)?,
            None => line_zeta,
        };
        if c.segments == 0 {
            return Err(InputError::new(
                "canopy.segments",
                c.segments,
                "must be >= 1",
            ));
        }

        let materials = [
            Material {
                diameter_m: aero::bundle_diameter(l.count, d0),
                drag: line_drag,
                mu_kgpm: line_mass / line_length,
                ea_n: bundle_ea,
                damping_ratio: line_zeta,
                pullout_n: line_pullout,
            },
            Material {
                diameter_m: canopy_d,
                // The canopy uses the line's drag model (the seed gives no other).
                drag: line_drag,
                mu_kgpm: canopy_mu,
                ea_n: canopy_ea,
                damping_ratio: canopy_zeta,
                pullout_n: canopy_pullout,
            },
        ];

        let n_total = l.segments as u64 + c.segments as u64;
        if n_total > MAX_SEGMENTS as u64 {
            let (path, value) = if l.segments >= c.segments {
                ("line.segments", l.segments)
            } else {
                ("canopy.segments", c.segments)
            };
            return Err(InputError::new(
                path,
                value,
                format!(
                    "line.segments + canopy.segments = {n_total}: at most {MAX_SEGMENTS} (each \
                     segment is a node of every step; the shipped scenarios use 28 and 69)"
                ),
            ));
        }
        let ns_line = l.segments as usize;
        let ns_canopy = c.segments as usize;
        let n = ns_line + ns_canopy;
        let mut seg_l0 = vec![0.0; n + 1];
        let mut seg_ea = vec![0.0; n + 1];
        let mut seg_b = vec![0.0; n + 1];
        let mut seg_mat = vec![0u8; n + 1];
        let mut seg_mass = vec![0.0; n + 1];
        for k in 1..=n {
            let (mat, l0) = if k <= ns_line {
                (0u8, line_length / ns_line as f64)
            } else {
                (1u8, canopy_length / ns_canopy as f64)
            };
            let m = &materials[mat as usize];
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

        // Bag, bridle, pilot.
        let bag_mass = check::positive("bag.mass_kg", s.bag.mass_kg)?;
        let bag_cds = check::non_negative("bag.drag_area_m2", s.bag.drag_area_m2)?;
        let gap = check::non_negative("bag.gap_m", s.bag.gap_m)?;
        if gap >= line_length + canopy_length {
            return Err(InputError::new(
                "bag.gap_m",
                crate::error::show(gap),
                format!(
                    "must be < line.length_m + canopy.length_m = {} m (the bag starts near the \
                     attachment; one at or beyond the full length has nothing left to deploy)",
                    line_length + canopy_length
                ),
            ));
        }
        let b = &s.bridle;
        let bridle_mass = check::positive("bridle.mass_kg", b.mass_kg)?;
        let bridle_ea = check::positive("bridle.ea_n", b.ea_n)?;
        let bridle_zeta = check::within("bridle.damping_ratio", b.damping_ratio, 0.0, 0.5)?;
        let pl = &s.pilot;
        let pilot_mass = check::positive("pilot.mass_kg", pl.mass_kg)?;
        let fill = check::non_negative("pilot.fill_time_s", pl.fill_time_s)?;

        let d = &s.deployment;
        let after_stretch = check::non_negative("deployment.after_stretch_s", d.after_stretch_s)?;
        let threshold =
            check::non_negative("deployment.line_sail_threshold", d.line_sail_threshold)?;

        let pinned_nodes = pinned_nodes(&d.pinned_nodes, ns_line + ns_canopy)?;
        let laid_out_angle_rad = super::laid_out::laid_out_angle_rad(d)?;

        let start = start(s, laid_out_angle_rad)?;

        let so = &s.solver;
        let requested_dt = check::positive("solver.line_dt_s", so.line_dt_s)?;
        let time_limit = check::positive("solver.line_time_limit_s", so.line_time_limit_s)?;

        let mut model = LineModel {
            start,
            gravity_mps2: env.gravity_mps2,
            payload_mass_kg,
            angle_of_attack_rad: alpha,
            payload_aero,
            line_count: l.count,
            bundle_breaking_force_n: n_lines * breaking,
            line_segments: ns_line,
            canopy_segments: ns_canopy,
            materials,
            seg_l0_m: seg_l0,
            seg_ea_n: seg_ea,
            seg_b_ns: seg_b,
            seg_material: seg_mat,
            node_mass_kg: node_mass,
            full_length_m: line_length + canopy_length,
            bag_mass_kg: bag_mass,
            bag_drag_area_m2: bag_cds,
            bag_gap_m: gap,
            bridle_mass_kg: bridle_mass,
            bridle_ea_n: bridle_ea,
            bridle_damping_ratio: bridle_zeta,
            pilot_mass_kg: pilot_mass,
            pilot_fill_time_s: fill,
            after_stretch_s: after_stretch,
            line_sail_threshold: threshold,
            pinned_nodes,
            laid_out_angle_rad,
            dt_s: requested_dt,
            requested_dt_s: requested_dt,
            reduce_dt: so.reduce_line_dt,
            time_limit_s: time_limit,
            stability: StabilityLimit {
                dt_max_s: f64::INFINITY,
                w_max_rps: 0.0,
                node: 0,
                description: String::new(),
            },
        };
        let bridle_len = match model.start {
            Start::Free {
                bridle_length_m, ..
            } => bridle_length_m,
            Start::AfterExtraction {
                nominal_bridle_length_m,
            } => nominal_bridle_length_m,
        };
        model.stability = model.stability_limit(bridle_len);
        model.dt_s = model.admissible_dt(requested_dt, &model.stability)?;
        let what = if model.dt_s < requested_dt {
            format!(
                "phase 2 (solver.line_time_limit_s, with the step reduced to the stability \
                 limit {:e} s)",
                model.dt_s
            )
        } else {
            "phase 2 (solver.line_time_limit_s)".to_string()
        };
        steps::check_step_count(
            "solver.line_dt_s",
            requested_dt,
            time_limit,
            model.dt_s,
            &what,
        )?;
        Ok(model)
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

fn drag_coefficients(
    model: LineDragModel,
    table: &str,
    normal: Option<f64>,
    tangential: Option<f64>,
) -> Result<DragCoefficients, InputError> {
    Ok(match model {
        LineDragModel::Webster => DragCoefficients::Webster,
        LineDragModel::Constant => {
            let why = format!("with {table}.drag_model = \"constant\"");
            let pn = format!("{table}.normal_drag_coefficient");
            let pt = format!("{table}.tangential_drag_coefficient");
            DragCoefficients::Constant {
                normal: check::non_negative(&pn, check::required(&pn, normal, &why)?)?,
                tangential: check::non_negative(&pt, check::required(&pt, tangential, &why)?)?,
            }
        }
    })
}
