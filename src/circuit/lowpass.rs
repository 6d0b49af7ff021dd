//! Low-pass filter, eq. lowpass: `dV_LP/dt = (u - V_LP)/(C_LP R9) - V_LP/(C_LP R10)`.

use crate::params::RegulatorParams;

pub fn dv(p: &RegulatorParams, u: f64, v_lp: f64) -> f64 {
    (u - v_lp) / (p.c_lp * p.r9()) - v_lp / (p.c_lp * p.r10())
}

/// The filter as `dV_LP/dt = lambda V_LP + b u`: returns `(lambda, b)`.
pub fn coefficients(p: &RegulatorParams) -> (f64, f64) {
    let b = 1.0 / (p.c_lp * p.r9());
    (-(b + 1.0 / (p.c_lp * p.r10())), b)
}

/// DC gain of the filter, `R10 / (R9 + R10)`: the steady state V_LP for a constant u.
pub fn dc_gain(p: &RegulatorParams) -> f64 {
    let (lambda, b) = coefficients(p);
    -b / lambda
}
