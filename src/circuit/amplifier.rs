//! Output amplifier, eq. vout: `V_out = (1 + R4/R5) V_LP`.

use crate::params::RegulatorParams;

pub fn gain(p: &RegulatorParams) -> f64 {
    1.0 + p.r4() / p.r5()
}

pub fn v_out(p: &RegulatorParams, v_lp: f64) -> f64 {
    gain(p) * v_lp
}
