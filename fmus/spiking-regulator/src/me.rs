//! `SpikingRegulator` as an FMI 2.0 Model Exchange model: hybrid model B of the paper as the
//! importer's hybrid ODE.
//!
//! - Continuous states: V1..V4, V_fb, V_ff, V_LP (the regulator's part of the paper's state;
//!   T is the input `T_core`). Without feedforward neurons 3, 4 are absent: their derivatives
//!   are 0 and they never spike.
//! - Flow map: the derivatives are [`thermoreg::models::ModelB`]'s flow (the one the hybrid
//!   integrator of `src/models` uses), at the states and inputs the importer set.
//! - Jump set: event indicator i is `V_on - V_i` (model B: neuron i spikes at `V_i >= V_on`).
//! - Jump map, in `fmi2NewDiscreteStates`: every neuron with `V_i >= V_on`, in neuron order
//!   (the documented order of simultaneous spikes, DESIGN.md 3.9, as `src/models` applies
//!   it), jumps by [`ModelB`]'s jump (`V_i <- V_off`, its buffer by the ratio `a`), and its
//!   spike is recorded at the event time: the counters `spikes1..4` and the rates `f1..4` are
//!   discrete variables that change only there. `valuesOfContinuousStatesChanged` is set when a
//!   neuron jumped.
//!
//! The states live in the exact engine's [`RegulatorState`] (`ExactEngine::set_state`), so
//! every output getter of the Co-Simulation table reads them unchanged; the spike statistics of
//! Model Exchange are kept here ([`MeRecord`]), since the engine counts only its own spikes.
//! Model A (switch conditions as event indicators) is not offered through Model Exchange yet:
//! `fmi2NewDiscreteStates` refuses it with a message.

use fmi2_export::{EventUpdate, ModelExchange};
use serde::{Deserialize, Serialize};
use thermoreg::hybrid::HybridSystem;
use thermoreg::models::{ModelA, ModelB, Regulator, Switches, NX, T, V, V_FB, V_FF, V_LP};
use thermoreg::state::{RegulatorState, SpikeStats};

use crate::{SpikingRegulator, MODEL_B};

/// Where each ME state sits in the paper's state vector x = (T, V1..V4, V_fb, V_ff, V_LP).
pub const STATE_INDEX: [usize; 7] = [V[0], V[1], V[2], V[3], V_FB, V_FF, V_LP];

/// What Model Exchange keeps beyond the engine's state: the time the importer set last and
/// the spikes located by the importer's event iteration.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MeRecord {
    pub time: f64,
    pub stats: SpikeStats,
}

impl SpikingRegulator {
    /// The paper's state vector with T = `T_core` (held: the plant is another FMU).
    fn paper_state(&self) -> [f64; NX] {
        let s = self.state();
        let mut x = [0.0; NX];
        x[T] = self.t_core;
        for i in 0..4 {
            x[V[i]] = s.v[i];
        }
        x[V_FB] = s.v_fb;
        x[V_FF] = s.v_ff;
        x[V_LP] = s.v_lp;
        x
    }

    /// The flow map at the current state and inputs: model B's, or in model A (read in
    /// Co-Simulation) model A's with the engine's switches.
    fn flow(&self) -> [f64; NX] {
        let p = self.output_params();
        let t_amb = self.t_amb;
        let ambient = move |_t: f64| t_amb;
        let regulator = Regulator::new(&p, None, &ambient);
        let x = self.paper_state();
        if self.model == MODEL_B {
            ModelB::new(regulator).flow(0.0, &x, &())
        } else {
            let s = self.state();
            let switches = Switches {
                s_out: s.s_out,
                s_b: s.s_b,
            };
            ModelA(regulator).flow(0.0, &x, &switches)
        }
    }

    /// `der(<state k>)` (V/s), k in the order of [`STATE_INDEX`].
    pub fn derivative(&self, k: usize) -> f64 {
        self.flow()[STATE_INDEX[k]]
    }

    /// Writes the paper's state vector back into the engine's state at time `t`.
    fn store(&mut self, x: &[f64; NX], t: f64) -> Result<(), String> {
        let Some(engine) = &mut self.engine else {
            return Err("the regulator is not initialized".into());
        };
        let mut s: RegulatorState = *engine.state();
        for i in 0..4 {
            s.v[i] = x[V[i]];
        }
        s.v_fb = x[V_FB];
        s.v_ff = x[V_FF];
        s.v_lp = x[V_LP];
        engine.set_state(t, s);
        Ok(())
    }

    pub(crate) fn me_stats(&self) -> Option<SpikeStats> {
        self.me.map(|r| r.stats)
    }
}

impl ModelExchange for SpikingRegulator {
    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), String> {
        let mut full = self.paper_state();
        for (k, &i) in STATE_INDEX.iter().enumerate() {
            full[i] = x[k];
        }
        let t = self.me.map_or(0.0, |r| r.time);
        self.store(&full, t)
    }

    fn set_time(&mut self, t: f64) {
        let mut record = self.me.unwrap_or_default();
        record.time = t;
        self.me = Some(record);
    }

    fn event_indicators(&self, z: &mut [f64]) {
        let p = self.output_params();
        let s = self.state();
        for (i, zi) in z.iter_mut().enumerate() {
            *zi = p.v_on - s.v[i];
        }
    }

    fn update_discrete_states(&mut self, t: f64) -> Result<EventUpdate, String> {
        if self.model != MODEL_B {
            return Err(
                "Model Exchange implements hybrid model B (model = 1); model A is offered \
                 through Co-Simulation only"
                    .into(),
            );
        }
        let p = self.output_params();
        let mut record = self.me.unwrap_or_default();
        record.time = t;
        let mut x = self.paper_state();
        let neurons = if p.feedforward { 4 } else { 2 };
        let ambient = |_t: f64| 0.0;
        let system = ModelB::new(Regulator::new(&p, None, &ambient));
        let mut jumped = false;
        // Neuron order for simultaneous spikes (DESIGN.md 3.9, as src/models does). A jump
        // changes V_i and its buffer only, so no neuron's condition changes: one pass is the
        // whole event iteration.
        for i in 0..neurons {
            if x[V[i]] >= p.v_on {
                system.jump(i, t, &mut x, &mut ());
                record.stats.record(i, t);
                jumped = true;
            }
        }
        self.me = Some(record);
        if jumped {
            self.store(&x, t)?;
        }
        Ok(EventUpdate {
            values_of_continuous_states_changed: jumped,
            ..EventUpdate::default()
        })
    }
}
