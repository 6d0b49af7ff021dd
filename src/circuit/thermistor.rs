//! NTC thermistor R_NTC(T) (paper: NTCLE100E3 series; DESIGN.md 3.1 fixes the beta model).

use crate::params::{Thermistor, KELVIN_OFFSET};

/// Beta model: `R(T) = R25 exp(B (1/T - 1/T_ref))` with T, T_ref in kelvin; `t_c` in degC.
pub fn r_ntc(th: &Thermistor, t_c: f64) -> f64 {
    let t_k = t_c + KELVIN_OFFSET;
    let t_ref_k = th.t_ref_c + KELVIN_OFFSET;
    th.r25 * (th.b * (1.0 / t_k - 1.0 / t_ref_k)).exp()
}
