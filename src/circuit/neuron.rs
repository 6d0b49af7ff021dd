//! Integrate-and-fire neuron, eq. neuron: `dV_i/dt = (I_FET - V_i S_i,out / R5) / C_i`.

use crate::params::RegulatorParams;

/// Right-hand side of eq. neuron for neuron `i` (0-based) with charge current `i_fet`.
pub fn dv(p: &RegulatorParams, i: usize, i_fet: f64, v: f64, s_out: bool) -> f64 {
    let discharge = if s_out { v / p.r5() } else { 0.0 };
    (i_fet - discharge) / p.c[i]
}

/// Charging slope (V/s) while the output switch is off: `I_FET / C_i`.
pub fn charge_slope(p: &RegulatorParams, i: usize, i_fet: f64) -> f64 {
    i_fet / p.c[i]
}

/// Model B's spike period at constant temperature: `(V_on - V_off) C_i / I_FET`.
pub fn period_b(p: &RegulatorParams, i: usize, i_fet: f64) -> f64 {
    (p.v_on - p.v_off) * p.c[i] / i_fet
}

/// Model A's discharge, eq. neuron with `S_out = 1`, in closed form: V relaxes to
/// `V_inf = I_FET R5` with time constant `R5 C_i`. Returns `(V_inf, time constant)`.
pub fn discharge_target(p: &RegulatorParams, i: usize, i_fet: f64) -> (f64, f64) {
    (i_fet * p.r5(), p.r5() * p.c[i])
}

/// Model A's discharge time from V_on to V_off (closed form of eq. neuron with S_out = 1):
/// `R5 C_i ln((V_on - V_inf) / (V_off - V_inf))`; infinite when `V_inf >= V_off` (the
/// discharge never ends: the MOSFET current holds the capacitor above V_off).
pub fn discharge_time_a(p: &RegulatorParams, i: usize, i_fet: f64) -> f64 {
    let (v_inf, tc) = discharge_target(p, i, i_fet);
    if v_inf >= p.v_off {
        f64::INFINITY
    } else {
        tc * ((p.v_on - v_inf) / (p.v_off - v_inf)).ln()
    }
}

/// Model A's spike period at constant temperature: charge V_off -> V_on plus discharge.
pub fn period_a(p: &RegulatorParams, i: usize, i_fet: f64) -> f64 {
    period_b(p, i, i_fet) + discharge_time_a(p, i, i_fet)
}

/// Model B's spike duration `tau = -C_i R5 ln(V_off / V_on)` (paper, after eq. systemB),
/// which neglects the MOSFET current during the discharge.
pub fn spike_duration_b(p: &RegulatorParams, i: usize) -> f64 {
    -p.c[i] * p.r5() * (p.v_off / p.v_on).ln()
}
