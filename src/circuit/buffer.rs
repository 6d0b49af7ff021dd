//! The two buffers, eqs. bufferfb / bufferff, and model B's jump ratio.

use crate::params::RegulatorParams;

/// Buffer capacitance of buffer `j` (0 = feedback from neurons 1, 2; 1 = feedforward from 3, 4).
pub fn capacitance(p: &RegulatorParams, j: usize) -> f64 {
    if j == 0 {
        p.c_fb
    } else {
        p.c_ff
    }
}

/// Right-hand side of eq. bufferfb / bufferff for buffer `j`:
/// `dV/dt = -(2V - V_A)/(C R10) + (V_A - V)/(C R4) S_warm - V/(C R4) S_cold`.
pub fn dv(p: &RegulatorParams, j: usize, v: f64, s_warm: bool, s_cold: bool) -> f64 {
    let c = capacitance(p, j);
    let mut d = -(2.0 * v - p.v_a) / (c * p.r10());
    if s_warm {
        d += (p.v_a - v) / (c * p.r4());
    }
    if s_cold {
        d -= v / (c * p.r4());
    }
    d
}

/// The buffer ODE is affine in V with constant coefficients while the switches hold:
/// `dV/dt = lambda (V - V_eq)`. Returns `(lambda, V_eq)`, used by the exact engine.
pub fn affine(p: &RegulatorParams, j: usize, s_warm: bool, s_cold: bool) -> (f64, f64) {
    let c = capacitance(p, j);
    let g_leak = 2.0 / (c * p.r10());
    let g_sw = 1.0 / (c * p.r4());
    let mut rate = g_leak;
    let mut drive = p.v_a / (c * p.r10());
    if s_warm {
        rate += g_sw;
        drive += p.v_a * g_sw;
    }
    if s_cold {
        rate += g_sw;
    }
    (-rate, drive / rate)
}

/// Model B's jump ratio `a = exp(-tau / (C_b R4))` of buffer `j` for a spike of neuron `i`,
/// `tau = -C_i R5 ln(V_off/V_on)`. The paper writes C_fb for both buffers; for the feedforward
/// buffer its own capacitance C_ff is the one its equation uses.
pub fn jump_ratio(p: &RegulatorParams, i: usize, j: usize) -> f64 {
    let tau = super::neuron::spike_duration_b(p, i);
    (-tau / (capacitance(p, j) * p.r4())).exp()
}

/// Model B's jump map V_b (paper, after eq. systemB): a warm spike moves the buffer a fraction
/// `1 - a` of the way to V_A, a cold spike a fraction `1 - a` of the way to 0.
pub fn jump_b(p: &RegulatorParams, v: f64, a: f64, warm: bool) -> f64 {
    if warm {
        a * v + (1.0 - a) * p.v_a
    } else {
        a * v
    }
}

/// The control signal of a buffer: `u_j = V_j - V_A/2`.
pub fn control(p: &RegulatorParams, v: f64) -> f64 {
    v - 0.5 * p.v_a
}
