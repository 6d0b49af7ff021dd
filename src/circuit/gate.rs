//! MOSFET gate voltages of the four neurons, eqs. gate1..gate4.

use crate::params::RegulatorParams;

/// Warmth-sensitive neurons 1 and 3, eqs. gate1 / gate3 (the paper's sentence after eq. ifet
/// cites gate1/gate2 here: DESIGN.md 3.5):
/// `V_G = Vcc / (1 + R1/2 (1/R3 + 1/(R_NTC + R2)))`. Decreases as the temperature rises.
pub fn v_g_warm(p: &RegulatorParams, r_ntc: f64) -> f64 {
    let [r1, r2, r3, ..] = p.r;
    p.vcc / (1.0 + 0.5 * r1 * (1.0 / r3 + 1.0 / (r_ntc + r2)))
}

/// Cold-sensitive neurons 2 and 4, eqs. gate2 / gate4:
/// `V_G = Vcc R9 / (R9 + ((R2 + R7)^-1 + (R8 + R_NTC)^-1)^-1)`. Increases as the temperature
/// rises.
pub fn v_g_cold(p: &RegulatorParams, r_ntc: f64) -> f64 {
    let r2 = p.r[1];
    let r7 = p.r[6];
    let r8 = p.r[7];
    let r9 = p.r[8];
    let parallel = 1.0 / (1.0 / (r2 + r7) + 1.0 / (r8 + r_ntc));
    p.vcc * r9 / (r9 + parallel)
}
