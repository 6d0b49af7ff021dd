//! `SpikingRegulator` as an FMI 2.0 Model Exchange model: hybrid model A or B of the paper
//! (section III, `model` = 0 or 1) as the importer's hybrid ODE.
//!
//! - Continuous states: V1..V4, V_fb, V_ff, V_LP (the regulator's part of the paper's state;
//!   T is the input `T_core`). Without feedforward neurons 3, 4 are absent: their derivatives
//!   are 0, they have no guards and they never spike.
//! - Discrete state (model A): the eight switches `S = (S_out[4], S_b[4])` of
//!   [`thermoreg::models::Switches`], kept in the engine's [`RegulatorState`] and changed only
//!   in `fmi2NewDiscreteStates`. Model B has none (its flow has every switch off).
//! - Flow map: the derivatives are [`ModelA`]'s or [`ModelB`]'s flow (the ones the hybrid
//!   integrator of `src/models` uses) at the states, switches and inputs the importer set.
//! - Jump sets as event indicators. `thermoreg::hybrid` (hybrid/src/lib.rs) enters jump set `D_k` when its guard
//!   `g_k >= 0`; FMI 2.0 section 3.1 signals an event when an indicator changes sign between
//!   the domains `z > 0` and `z <= 0`. Each indicator is therefore `z = -g`: positive in the
//!   flow set, `<= 0` exactly where the guard holds, so the importer's sign-change detection
//!   finds the crossings the hybrid integrator locates. Since the guard of model A depends on
//!   the switch, so does the indicator: it is positive again after the jump. Layout
//!   ([`EVENT_INDICATORS`] = 8, the same for both models, since the model description fixes
//!   the number):
//!   - `z[i]`, neuron `i`: model B `V_on - V_i`; model A `V_on - V_i` while `S_i,out = 0`
//!     (the discharge starts at `V_i = V_on`), `V_i - V_off` while `S_i,out = 1` (it ends at
//!     `V_off`);
//!   - `z[4 + i]` (model A): `V_switch - V_i,out` while `S_i,b = 0`, `V_i,out - V_switch` while
//!     `S_i,b = 1`, with `V_i,out = V_i S_i,out`; model B: the constant 1;
//!   - an absent neuron's indicators: the constant 1, which never changes sign.
//! - Jump map, in `fmi2NewDiscreteStates` at the event time `t`: as [`thermoreg::hybrid`]
//!   settles an instant, the guard with the lowest index that holds jumps first, then every
//!   guard is evaluated again on the new state, until none holds (DESIGN.md 3.9, guard order of
//!   `src/models`: the output switches of the present neurons, then their buffer switches).
//!   Model A: a jump toggles its switch, so a spike is S_out and S_b on at the instant V_i
//!   reaches V_on and both off at the instant it falls to V_off; model B: `V_i <- V_off` and
//!   its buffer by the ratio `a`. The whole iteration happens in one call, so
//!   `newDiscreteStatesNeeded` is false; `valuesOfContinuousStatesChanged` is true only when a
//!   continuous state jumped (model B; model A's jumps change switches, i.e. the flow map, not
//!   the states). A spike (model A: `S_i,out` turning on; model B: every jump) is recorded at
//!   the event time: the counters `spikes1..4` and the rates `f1..4` are discrete variables
//!   that change only there. More than [`MAX_JUMPS_PER_INSTANT`] jumps at one instant is
//!   refused (Zeno), with the model unchanged.
//! - Initialization: the state of DESIGN.md 4 (all switches off, `V_i = V_off`) is in the flow
//!   set of both models (`V_off < V_on`, `V_switch < V_off`), so the switches are consistent
//!   with it; the first `fmi2NewDiscreteStates` settles any guard that holds all the same.
//! - Inputs: `T_core`, `T_amb` are checked against their range as in Co-Simulation, with the
//!   same message: `fmi2ExitInitializationMode` refuses one set during initialization, and
//!   from then on `fmi2SetReal` refuses an out-of-range value
//!   (`Model::model_exchange_initialized`); `fmi2NewDiscreteStates` and
//!   `fmi2SetContinuousStates` check them too (a restored state).
//!
//! The states live in the exact engine's [`RegulatorState`] (`ExactEngine::set_state`), so
//! every output getter of the Co-Simulation table reads them unchanged, and an FMU state
//! (`fmi2GetFMUstate`, serialization) carries the switches with them; a restored state is
//! validated ([`SpikingRegulator::check_switches`]). The spike statistics of Model Exchange
//! are kept here ([`MeRecord`]), since the engine counts only its own spikes.

use fmi2_export::{EventUpdate, ModelExchange};
use serde::{Deserialize, Serialize};
use thermoreg::hybrid::HybridSystem;
use thermoreg::models::{ModelA, ModelB, Regulator, Switches, NX, T, V, V_FB, V_FF, V_LP};
use thermoreg::state::{RegulatorState, SpikeStats};
use thermoreg::RegulatorParams;

use crate::{SpikingRegulator, MODEL_B};

/// Where each ME state sits in the paper's state vector x = (T, V1..V4, V_fb, V_ff, V_LP).
pub const STATE_INDEX: [usize; 7] = [V[0], V[1], V[2], V[3], V_FB, V_FF, V_LP];

/// `numberOfEventIndicators`: an output-switch and a buffer-switch guard per neuron.
pub const EVENT_INDICATORS: usize = 8;

/// Jumps at one instant beyond which `fmi2NewDiscreteStates` reports Zeno behaviour, as
/// `thermoreg::hybrid::Options::max_jumps_per_instant` does by default. A spike of model A is
/// two jumps per instant and model B's jumps do not re-enable themselves, so 64 is never
/// reached by the paper's models.
pub const MAX_JUMPS_PER_INSTANT: u32 = 64;

/// What Model Exchange keeps beyond the engine's state: the time the importer set last and
/// the spikes located by the importer's event iteration. `Some` from the first Model Exchange
/// call after initialization on.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MeRecord {
    pub time: f64,
    pub stats: SpikeStats,
}

/// The switches of a regulator state as model A's discrete state.
fn switches(s: &RegulatorState) -> Switches {
    Switches {
        s_out: s.s_out,
        s_b: s.s_b,
    }
}

/// Either hybrid model on the same regulator, as `model` selects.
enum System<'a> {
    A(ModelA<'a>),
    B(ModelB<'a>),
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

    /// Runs `f` on the hybrid system of the current `model` with [`Self::output_params`] and
    /// the held `T_amb`.
    fn with_system<R>(&self, f: impl FnOnce(&System, &RegulatorParams) -> R) -> R {
        let p = self.output_params();
        let t_amb = self.t_amb;
        let ambient = move |_t: f64| t_amb;
        let regulator = Regulator::new(&p, None, &ambient);
        let system = if self.model == MODEL_B {
            System::B(ModelB::new(regulator))
        } else {
            System::A(ModelA(regulator))
        };
        f(&system, &p)
    }

    /// The flow map at the current state, switches and inputs. Model B's flow is the
    /// regulator's with every switch off (`ModelB::flow`), so both models go through
    /// [`ModelA`]'s, which is the regulator's at the given switches: the same function on the
    /// same values, without building model B, whose jump ratios (a `ln` and an `exp` per
    /// neuron) only its jump map needs.
    fn flow(&self) -> [f64; NX] {
        let x = self.paper_state();
        let d = if self.model == MODEL_B {
            Switches {
                s_out: [false; 4],
                s_b: [false; 4],
            }
        } else {
            switches(&self.state())
        };
        let p = self.output_params();
        let t_amb = self.t_amb;
        let ambient = move |_t: f64| t_amb;
        ModelA(Regulator::new(&p, None, &ambient)).flow(0.0, &x, &d)
    }

    /// `der(<state k>)` (V/s), k in the order of [`STATE_INDEX`].
    pub fn derivative(&self, k: usize) -> f64 {
        self.flow()[STATE_INDEX[k]]
    }

    /// The range rule of the inputs, Co-Simulation's (checked there at `fmi2DoStep`).
    pub(crate) fn check_inputs(&self) -> Result<(), String> {
        RegulatorParams::check_input_temperature("T_core", self.t_core)?;
        RegulatorParams::check_input_temperature("T_amb", self.t_amb)
    }

    /// Whether the instance runs Model Exchange past initialization (it has made a Model
    /// Exchange call): its inputs are then checked as they are set.
    pub(crate) fn in_model_exchange(&self) -> bool {
        self.me.is_some()
    }

    /// Writes the paper's state vector and the switches back into the engine at time `t`.
    fn store(&mut self, x: &[f64; NX], d: &Switches, t: f64) -> Result<(), String> {
        let Some(engine) = self.engine() else {
            return Err("the regulator is not initialized".into());
        };
        let mut s: RegulatorState = *engine.state();
        for i in 0..4 {
            s.v[i] = x[V[i]];
        }
        s.v_fb = x[V_FB];
        s.v_ff = x[V_FF];
        s.v_lp = x[V_LP];
        s.s_out = d.s_out;
        s.s_b = d.s_b;
        self.set_engine_state(t, s)
    }

    pub(crate) fn me_stats(&self) -> Option<SpikeStats> {
        self.me.map(|r| r.stats)
    }

    /// The switch combinations the models can reach, for a restored state: model B has no
    /// switches (all off); in model A an absent neuron's are off, and `S_i,b = S_i,out` for
    /// every neuron, since with `V_switch < V_off < V_on` the buffer switch toggles at the
    /// same instant as the output switch and only then (the module documentation of
    /// `thermoreg::models`), both in the exact engine and in `fmi2NewDiscreteStates`.
    pub(crate) fn check_switches(&self) -> Result<(), String> {
        let s = self.state();
        let p = self.output_params();
        let neurons = if p.feedforward { 4 } else { 2 };
        for i in 0..4 {
            let (on, b) = (s.s_out[i], s.s_b[i]);
            let reason = if self.model == MODEL_B && (on || b) {
                "model B has no switches"
            } else if i >= neurons && (on || b) {
                "the neuron is absent (feedforward = false)"
            } else if on != b {
                "model A toggles S_b with S_out"
            } else {
                continue;
            };
            return Err(format!(
                "switches of neuron {}: S_out = {on}, S_b = {b}: {reason}",
                i + 1
            ));
        }
        Ok(())
    }
}

impl ModelExchange for SpikingRegulator {
    /// One evaluation of the flow map for all seven, the values [`Self::derivative`] reads
    /// one at a time.
    fn derivatives(&self, dx: &mut [f64]) {
        let flow = self.flow();
        for (d, &i) in dx.iter_mut().zip(&STATE_INDEX) {
            *d = flow[i];
        }
    }

    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), String> {
        self.check_inputs()?;
        let mut full = self.paper_state();
        for (k, &i) in STATE_INDEX.iter().enumerate() {
            full[i] = x[k];
        }
        let record = self.me.unwrap_or_default();
        let d = switches(&self.state());
        self.store(&full, &d, record.time)?;
        self.me = Some(record);
        Ok(())
    }

    fn set_time(&mut self, t: f64) {
        let mut record = self.me.unwrap_or_default();
        record.time = t;
        self.me = Some(record);
    }

    fn event_indicators(&self, z: &mut [f64]) {
        z.fill(1.0);
        let x = self.paper_state();
        if self.model == MODEL_B {
            // Model B's guard `V_i - V_on` (`ModelB::guard`), without building model B (its
            // jump ratios are for the jump map only).
            let p = self.output_params();
            let neurons = if p.feedforward { 4 } else { 2 };
            for i in 0..neurons {
                z[i] = -(x[V[i]] - p.v_on);
            }
            return;
        }
        let d = switches(&self.state());
        self.with_system(|system, p| {
            let neurons = if p.feedforward { 4 } else { 2 };
            for i in 0..neurons {
                match system {
                    System::A(a) => {
                        z[i] = -a.guard(i, 0.0, &x, &d);
                        z[4 + i] = -a.guard(neurons + i, 0.0, &x, &d);
                    }
                    System::B(b) => z[i] = -b.guard(i, 0.0, &x, &()),
                }
            }
        });
    }

    fn update_discrete_states(&mut self, t: f64) -> Result<EventUpdate, String> {
        self.check_inputs()?;
        let mut record = self.me.unwrap_or_default();
        record.time = t;
        let mut x = self.paper_state();
        let mut d = switches(&self.state());
        let (x0, d0) = (x, d);
        // The event iteration of `thermoreg::hybrid` (hybrid/src/lib.rs) (`Integrator::settle`): lowest guard first, then
        // all guards again, until none holds. Everything is computed on copies, so a refusal
        // leaves the model as it was.
        let outcome = self.with_system(|system, _| {
            let count = match system {
                System::A(a) => a.guard_count(),
                System::B(b) => b.guard_count(),
            };
            let mut jumps = 0u32;
            loop {
                let holds = |k: usize| match system {
                    System::A(a) => a.guard(k, t, &x, &d) >= 0.0,
                    System::B(b) => b.guard(k, t, &x, &()) >= 0.0,
                };
                let Some(k) = (0..count).find(|&k| holds(k)) else {
                    return Ok(());
                };
                jumps += 1;
                if jumps > MAX_JUMPS_PER_INSTANT {
                    return Err(format!(
                        "{MAX_JUMPS_PER_INSTANT} consecutive jumps at t = {t} s (last by \
                         guard {k}): Zeno behaviour"
                    ));
                }
                match system {
                    System::A(a) => {
                        // Guard k < n turning S_k,out on is neuron k's spike (V_k reached V_on).
                        if k < count / 2 && !d.s_out[k] {
                            record.stats.record(k, t);
                        }
                        a.jump(k, t, &mut x, &mut d);
                    }
                    System::B(b) => {
                        record.stats.record(k, t);
                        b.jump(k, t, &mut x, &mut ());
                    }
                }
            }
        });
        outcome?;
        let states_changed = x != x0;
        if states_changed || d != d0 {
            self.store(&x, &d, t)?;
        }
        self.me = Some(record);
        Ok(EventUpdate {
            values_of_continuous_states_changed: states_changed,
            ..EventUpdate::default()
        })
    }
}
