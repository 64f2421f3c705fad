//! What the deployment needs besides the line: the bag, the bridle and the pilot chute, how
//! phase 2 starts (after extraction, ejected, or laid out), the nodes held fixed, and when the
//! run ends after line stretch.

use crate::error::{check, InputError};
use crate::scenario::{Deployment, DeploymentMode, Scenario};

use super::Start;

/// The bag, the bridle and the pilot chute, validated.
pub(super) struct BagBridlePilot {
    pub bag_mass_kg: f64,
    pub bag_drag_area_m2: f64,
    pub bag_gap_m: f64,
    pub bridle_mass_kg: f64,
    pub bridle_ea_n: f64,
    pub bridle_damping_ratio: f64,
    pub pilot_mass_kg: f64,
    pub pilot_fill_time_s: f64,
}

impl BagBridlePilot {
    /// The line and canopy lengths bound the bag's starting gap.
    pub(super) fn build(
        s: &Scenario,
        line_length_m: f64,
        canopy_length_m: f64,
    ) -> Result<BagBridlePilot, InputError> {
        let bag_mass = check::positive("bag.mass_kg", s.bag.mass_kg)?;
        let bag_cds = check::non_negative("bag.drag_area_m2", s.bag.drag_area_m2)?;
        let gap = check::non_negative("bag.gap_m", s.bag.gap_m)?;
        if gap >= line_length_m + canopy_length_m {
            return Err(InputError::new(
                "bag.gap_m",
                crate::error::show(gap),
                format!(
                    "must be < line.length_m + canopy.length_m = {} m (the bag starts near the \
                     attachment; one at or beyond the full length has nothing left to deploy)",
                    line_length_m + canopy_length_m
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
        Ok(BagBridlePilot {
            bag_mass_kg: bag_mass,
            bag_drag_area_m2: bag_cds,
            bag_gap_m: gap,
            bridle_mass_kg: bridle_mass,
            bridle_ea_n: bridle_ea,
            bridle_damping_ratio: bridle_zeta,
            pilot_mass_kg: pilot_mass,
            pilot_fill_time_s: fill,
        })
    }
}

/// The `[deployment]` table, validated against a chain of `n_seg` segments.
pub(super) struct DeploymentParams {
    pub after_stretch_s: f64,
    pub line_sail_threshold: f64,
    pub pinned_nodes: Vec<usize>,
    pub laid_out_angle_rad: Option<f64>,
    pub start: Start,
}

impl DeploymentParams {
    pub(super) fn build(s: &Scenario, n_seg: usize) -> Result<DeploymentParams, InputError> {
        let d = &s.deployment;
        let after_stretch = check::non_negative("deployment.after_stretch_s", d.after_stretch_s)?;
        let threshold =
            check::non_negative("deployment.line_sail_threshold", d.line_sail_threshold)?;
        let pinned_nodes = pinned_nodes(&d.pinned_nodes, n_seg)?;
        let laid_out_angle_rad = laid_out_angle_rad(d)?;
        let start = start(s, laid_out_angle_rad)?;
        Ok(DeploymentParams {
            after_stretch_s: after_stretch,
            line_sail_threshold: threshold,
            pinned_nodes,
            laid_out_angle_rad,
            start,
        })
    }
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

/// `deployment.laid_out_angle_deg` in radians: a free deployment only (after extraction the
/// line starts in the bag by definition), finite, within [-180, 180] degrees.
fn laid_out_angle_rad(d: &Deployment) -> Result<Option<f64>, InputError> {
    let path = "deployment.laid_out_angle_deg";
    let Some(a) = d.laid_out_angle_deg else {
        return Ok(None);
    };
    if d.mode != DeploymentMode::Free {
        return Err(InputError::new(
            path,
            crate::error::show(a),
            "needs deployment.mode = \"free\" (after extraction the line starts in the bag)",
        ));
    }
    if let Some(v) = d.ejection_speed_mps {
        return Err(InputError::new(
            "deployment.ejection_speed_mps",
            crate::error::show(v),
            "must be absent with deployment.laid_out_angle_deg (a laid-out line is not ejected)",
        ));
    }
    Ok(Some(check::within(path, a, -180.0, 180.0)?.to_radians()))
}
