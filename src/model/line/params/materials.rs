//! The two line materials (the suspension-line bundle and the stowed canopy): their lengths,
//! masses, stiffness (EA), damping ratios, pull-out resistance, diameters and drag
//! coefficients, and how many segments each is cut into.

use crate::error::{check, InputError};
use crate::scenario::{LineDragModel, Scenario};

use super::super::aero;
use super::{DragCoefficients, Material, MAX_SEGMENTS};

/// The line and the canopy, validated: materials [0] lines, [1] canopy.
pub(super) struct LineAndCanopy {
    pub materials: [Material; 2],
    pub line_count: u32,
    /// Breaking force of the bundle N_lines F_r.
    pub bundle_breaking_force_n: f64,
    pub line_length_m: f64,
    pub canopy_length_m: f64,
    pub line_segments: usize,
    pub canopy_segments: usize,
}

impl LineAndCanopy {
    pub(super) fn build(s: &Scenario) -> Result<LineAndCanopy, InputError> {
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
        Ok(LineAndCanopy {
            materials,
            line_count: l.count,
            bundle_breaking_force_n: n_lines * breaking,
            line_length_m: line_length,
            canopy_length_m: canopy_length,
            line_segments: l.segments as usize,
            canopy_segments: c.segments as usize,
        })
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
