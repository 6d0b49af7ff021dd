//! The regulator's state and spike bookkeeping, shared by the hybrid models A and B
//! ([`crate::models`]) and the exact engine ([`crate::exact`]): both start from the same
//! initial state (DESIGN.md 4) and count spikes and frequencies the same way.

use serde::{Deserialize, Serialize};

use crate::params::RegulatorParams;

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

    /// Records a spike of neuron `i` (0-based) at time `t`, the instant V_i reaches V_on.
    #[inline]
    pub fn record(&mut self, i: usize, t: f64) {
        if let Some(prev) = self.last_spike[i] {
            self.last_interval[i] = Some(t - prev);
        }
        self.last_spike[i] = Some(t);
        self.count[i] += 1;
    }
}
