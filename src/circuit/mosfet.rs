//! MOSFET charge current in saturation, eq. ifet.

use crate::params::RegulatorParams;

/// `I_FET = Kp (V_G - V_S - V_th)^2` with `V_S = Vcc`, taken literally (DESIGN.md 1).
pub fn i_fet(p: &RegulatorParams, v_g: f64) -> f64 {
    let overdrive = v_g - p.vcc - p.v_th;
    p.kp * overdrive * overdrive
}
