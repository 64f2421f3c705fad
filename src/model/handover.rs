//! The joint between the phases: phase 1's end state, as phase 2 needs it.

/// State at the end of phase 1 (bay frame: x aft from the forward end of the floor, y up).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HandOver {
    /// Time since the start of extraction (phase 2 starts its own clock at 0 here; the wind keeps
    /// this offset so both phases see one wind history).
    pub t_s: f64,
    /// Payload CG position, bay frame.
    pub cg_bay_m: [f64; 2],
    /// Payload CG velocity relative to the aircraft, bay frame.
    pub cg_velocity_bay_mps: [f64; 2],
    /// Extraction chute position, bay frame (it becomes the pilot parachute).
    pub chute_bay_m: [f64; 2],
    /// The extraction chute's drag area (CA)_e = K m g / q, which set K.
    pub chute_drag_area_m2: f64,
}
