//! The exact engine: the regulator alone (neurons, buffers, low-pass, amplifier) with its
//! inputs T and T_amb held constant over an interval. Between events every state evolves in
//! closed form, so spike times and states carry no step-size error. This is what the
//! `SpikingRegulator` FMU runs inside `fmi2DoStep`.
//!
//! API contract (used by the FMU crate; keep it stable):
//! - [`ExactEngine::new`] validates the parameters and starts from [`RegulatorState::initial`].
//! - [`ExactEngine::advance`] moves time forward by `h` with `t_core`, `t_amb` held and handles
//!   every event inside; on error the engine is left exactly as it was.
//! - The engine is `Clone + Serialize + Deserialize`, so an FMU can save, restore and
//!   serialize it whole.

use serde::{Deserialize, Serialize};

use crate::params::{ParamError, RegulatorParams, SpikeModel};

/// Continuous and discrete state of the regulator (paper eq. x without T, plus the switches).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RegulatorState {
    /// Neuron capacitor voltages V1..V4 (V); index 0 is neuron 1.
    pub v: [f64; 4],
    /// Output switches S_i,out (model A; always off in model B).
    pub s_out: [bool; 4],
    /// Buffer input switches S_i,b (model A; always off in model B).
    pub s_b: [bool; 4],
    /// Feedback buffer voltage V_fb (V).
    pub v_fb: f64,
    /// Feedforward buffer voltage V_ff (V).
    pub v_ff: f64,
    /// Low-pass filter voltage V_LP (V).
    pub v_lp: f64,
}

impl RegulatorState {
    /// DESIGN.md 4: V_i = V_off, V_fb = V_ff = V_A/2, V_LP = 0, all switches off.
    pub fn initial(p: &RegulatorParams) -> Self {
        Self {
            v: [p.v_off; 4],
            s_out: [false; 4],
            s_b: [false; 4],
            v_fb: 0.5 * p.v_a,
            v_ff: 0.5 * p.v_a,
            v_lp: 0.0,
        }
    }
}

/// Spike bookkeeping: counts, last spike instants and the last inter-spike interval, from which
/// the spike frequency `f_i = 1 / (last interval)` of DESIGN.md 4 follows.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SpikeStats {
    pub count: [u64; 4],
    pub last_spike: [Option<f64>; 4],
    pub last_interval: [Option<f64>; 4],
}

impl SpikeStats {
    /// `f_i` (Hz); 0 until neuron i has spiked twice.
    pub fn frequency(&self, i: usize) -> f64 {
        self.last_interval[i].map_or(0.0, |dt| 1.0 / dt)
    }
}

/// Outputs derived from the state (paper: u_j = V_j - V_A/2, u = u_fb + K u_ff, eq. vout).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegulatorOutputs {
    pub u_fb: f64,
    pub u_ff: f64,
    pub u: f64,
    pub v_out: f64,
}

/// Why an `advance` was refused. The engine is unchanged when one is returned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EngineError {
    #[error("input `{name}` = {value} is not finite")]
    NonFiniteInput { name: &'static str, value: f64 },
    #[error("step size {0} is negative or not finite")]
    BadStep(f64),
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ExactEngine {
    params: RegulatorParams,
    model: SpikeModel,
    state: RegulatorState,
    time: f64,
    stats: SpikeStats,
    /// Jumps of the hybrid model taken so far (model A: switch toggles; model B: spikes).
    jumps: u64,
}

impl ExactEngine {
    pub fn new(params: RegulatorParams, model: SpikeModel) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self {
            state: RegulatorState::initial(&params),
            params,
            model,
            time: 0.0,
            stats: SpikeStats::default(),
            jumps: 0,
        })
    }

    /// Starts at time `t0` from `state` (used by the FMU's initialization and by tests).
    pub fn with_state(mut self, t0: f64, state: RegulatorState) -> Self {
        self.time = t0;
        self.state = state;
        self
    }

    pub fn params(&self) -> &RegulatorParams {
        &self.params
    }
    pub fn model(&self) -> SpikeModel {
        self.model
    }
    pub fn time(&self) -> f64 {
        self.time
    }
    pub fn state(&self) -> &RegulatorState {
        &self.state
    }
    pub fn stats(&self) -> &SpikeStats {
        &self.stats
    }
    pub fn jumps(&self) -> u64 {
        self.jumps
    }

    pub fn outputs(&self) -> RegulatorOutputs {
        let p = &self.params;
        let u_fb = crate::circuit::buffer::control(p, self.state.v_fb);
        let u_ff = if p.feedforward { crate::circuit::buffer::control(p, self.state.v_ff) } else { 0.0 };
        let u = u_fb + if p.feedforward { p.k * u_ff } else { 0.0 };
        RegulatorOutputs { u_fb, u_ff, u, v_out: crate::circuit::amplifier::v_out(p, self.state.v_lp) }
    }

    /// Advances by `h >= 0` seconds with the inputs held; every event inside is located in
    /// closed form. Returns the number of jumps taken in this call.
    pub fn advance(&mut self, t_core: f64, t_amb: f64, h: f64) -> Result<u64, EngineError> {
        let _ = (t_core, t_amb, h);
        unimplemented!("exact engine: being written")
    }
}
