//! The circuit of the paper, section II, one module per part. Pure functions of the
//! parameters and the state: the solvers (`hybrid`, `exact`) and the averaged model build on
//! these and on nothing else of the physics.

pub mod actuator;
pub mod amplifier;
pub mod buffer;
pub mod gate;
pub mod lowpass;
pub mod mosfet;
pub mod neuron;
pub mod plant;
pub mod thermistor;

use crate::params::RegulatorParams;

/// Which temperature neuron `i` (0-based: neurons 1..4 of the paper are 0..3) senses.
/// Neurons 1, 2 sense the core temperature T, neurons 3, 4 the ambient temperature T_amb.
pub const SENSES_AMBIENT: [bool; 4] = [false, false, true, true];
/// Odd neurons (1, 3) are warmth-sensitive, even ones (2, 4) cold-sensitive.
pub const WARM: [bool; 4] = [true, false, true, false];

/// The buffer neuron `i` feeds: 0 (feedback, eq. bufferfb) for neurons 1, 2; 1 (feedforward,
/// eq. bufferff) for neurons 3, 4.
#[inline]
pub fn buffer_of(i: usize) -> usize {
    i / 2
}

/// Whether neuron `i` is part of the circuit: the ambient neurons 3, 4 only with feedforward.
#[inline]
pub fn neuron_present(p: &RegulatorParams, i: usize) -> bool {
    p.feedforward || !SENSES_AMBIENT[i]
}

/// Charge currents I_FET(V_G,i) of the four neurons (A) at core temperature `t_core` and
/// ambient temperature `t_amb` (degC): eqs. gate1..gate4 and ifet.
pub fn charge_currents(p: &RegulatorParams, t_core: f64, t_amb: f64) -> [f64; 4] {
    let r_core = thermistor::r_ntc(&p.thermistor, t_core);
    let r_amb = thermistor::r_ntc(&p.thermistor, t_amb);
    let g_warm_core = gate::v_g_warm(p, r_core);
    let g_cold_core = gate::v_g_cold(p, r_core);
    let g_warm_amb = gate::v_g_warm(p, r_amb);
    let g_cold_amb = gate::v_g_cold(p, r_amb);
    [g_warm_core, g_cold_core, g_warm_amb, g_cold_amb].map(|v_g| mosfet::i_fet(p, v_g))
}

/// The control signals `(u_fb, u_ff, u)`: `u_j = V_j - V_A/2` and `u = u_fb + K u_ff` (paper,
/// after eq. bufferff). Without feedforward the ambient buffer is absent: `u_ff = 0`, `u = u_fb`.
///
/// Without feedforward `u` is `u_fb` itself, not `u_fb + K * 0`: the two agree for every finite
/// K, and a K that is not finite yet (the FMU's, before its parameters are validated) then
/// leaves `u` finite.
pub fn control(p: &RegulatorParams, v_fb: f64, v_ff: f64) -> (f64, f64, f64) {
    let u_fb = buffer::control(p, v_fb);
    if p.feedforward {
        let u_ff = buffer::control(p, v_ff);
        (u_fb, u_ff, u_fb + p.k * u_ff)
    } else {
        (u_fb, 0.0, u_fb)
    }
}
