//! MOSFET gate voltages of the four neurons, eqs. gate1..gate4.

use crate::params::RegulatorParams;

/// Warmth-sensitive neurons 1 and 3, eqs. gate1 / gate3 (the paper's sentence after eq. ifet
/// cites gate1/gate2 here: DESIGN.md 3.5):
/// `V_G = Vcc / (1 + R1/2 (1/R3 + 1/(R_NTC + R2)))`. Decreases as the temperature rises.
pub fn v_g_warm(p: &RegulatorParams, r_ntc: f64) -> f64 {
    p.vcc / (1.0 + 0.5 * p.r1() * (1.0 / p.r3() + 1.0 / (r_ntc + p.r2())))
}

/// Cold-sensitive neurons 2 and 4, eqs. gate2 / gate4:
/// `V_G = Vcc R9 / (R9 + ((R2 + R7)^-1 + (R8 + R_NTC)^-1)^-1)`. Increases as the temperature
/// rises.
pub fn v_g_cold(p: &RegulatorParams, r_ntc: f64) -> f64 {
    let parallel = 1.0 / (1.0 / (p.r2() + p.r7()) + 1.0 / (p.r8() + r_ntc));
    p.vcc * p.r9() / (p.r9() + parallel)
}
