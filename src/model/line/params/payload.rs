//! The payload as phase 2 sees it: its mass, its angle of attack and its aerodynamics.

use crate::error::{check, InputError};
use crate::scenario::{PayloadAeroModel, Scenario};

use super::super::aero;
use super::PayloadAero;

/// The payload's inputs of phase 2, validated.
pub(super) struct Payload {
    pub mass_kg: f64,
    pub angle_of_attack_rad: f64,
    pub aero: PayloadAero,
}

impl Payload {
    pub(super) fn build(s: &Scenario) -> Result<Payload, InputError> {
        let p = &s.payload;
        let mass_kg = check::positive("payload.mass_kg", p.mass_kg)?;
        let alpha_deg = check::within(
            "payload.angle_of_attack_deg",
            p.angle_of_attack_deg,
            -90.0,
            90.0,
        )?;
        let alpha = alpha_deg.to_radians();
        Ok(Payload {
            mass_kg,
            angle_of_attack_rad: alpha,
            aero: payload_aero(s, alpha)?,
        })
    }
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
