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
//!   serialize it whole. A restored engine continues bit-identically (with an exact float
//!   format: serde_json needs its `float_roundtrip` feature for that).
//!
//! Design (step-size invariance). Each neuron is held as a phase anchored where it began
//! (`t_anchor`, `V_anchor`, see [`neuron`]); its next event instant is computed once, from the
//! anchor, when the phase begins, and the voltage at any time is evaluated from the anchor.
//! With the inputs held, anchors only move at events, so event instants are sums of the
//! same per-input durations whatever the step boundaries: spike times and counters are
//! bit-identical for any step size. Only the buffers and the filter are carried across step
//! boundaries (their flow is contracting, so rounding does not accumulate). A change of input
//! re-anchors the neurons that sense it at the current time. Every event with instant
//! `<= time + h` is handled in the `advance` that reaches it, so an event exactly on a step
//! boundary is handled once.
//!
//! Simultaneous events are taken in ascending neuron index (DESIGN.md 3.9: model B's buffer
//! jumps do not commute); in model A a neuron's output switch toggles before its buffer
//! switch, and the order within one instant does not change the state there.
//!
//! Jumps: model B counts one per spike; model A counts every switch toggle, so a spike is four
//! jumps (S_out on, S_b on at V_on; S_out off, S_b off at V_off).

use serde::{Deserialize, Serialize};

use crate::circuit::{self, amplifier, buffer, buffer_of, neuron_present, WARM};
use crate::params::{self, ParamError, RegulatorParams, SpikeModel};
use crate::state::{RegulatorState, SpikeStats};

pub mod closed_form;
mod derived;
pub mod neuron;

pub use derived::HeldInputs;
use derived::{phase_from_state, Derived, RateBounds};
pub use neuron::{NeuronMode, NeuronPhase, NeuronRates};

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
    #[error("input `{name}` = {value} degC is at or below absolute zero (-273.15 degC)")]
    BelowAbsoluteZero { name: &'static str, value: f64 },
    #[error("parameter `{name}` = {value} is not finite")]
    NonFiniteParameter { name: &'static str, value: f64 },
    /// The interval holds more events than one call may handle: a host that asks for a huge
    /// step would otherwise be blocked for hours with no way to cancel.
    #[error(
        "an interval of {interval} s holds about {expected:.3e} events, more than the {limit:.0e} one call handles; use shorter steps"
    )]
    TooManyEvents {
        interval: f64,
        expected: f64,
        limit: f64,
    },
    #[error("step size {0} is negative or not finite")]
    BadStep(f64),
    /// A neuron's inter-event time is below the resolution of the time axis, so the event
    /// loop could not advance (Zeno-like parameters or an enormous time).
    #[error(
        "neuron {neuron} would fire every {interval} s, below the time resolution at this time"
    )]
    EventRateTooHigh { neuron: usize, interval: f64 },
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ExactEngine {
    params: RegulatorParams,
    model: SpikeModel,
    /// The state at `time`; the neuron voltages are re-evaluated from `phases` after each
    /// `advance`.
    state: RegulatorState,
    time: f64,
    stats: SpikeStats,
    /// Jumps of the hybrid model taken so far (model A: switch toggles; model B: spikes).
    jumps: u64,
    /// Each neuron's phase, the authoritative neuron state while the inputs are held.
    phases: [NeuronPhase; 4],
    /// The inputs the phases were anchored for; `None` after a (re)start from a plain state:
    /// the next `advance` anchors the phases at `time` from `state`.
    phase_inputs: Option<HeldInputs>,
    /// Derived quantities for `phase_inputs`, rebuilt when absent (after a restore). Present
    /// only with `phase_inputs`, its `inputs` then the bits of `phase_inputs`: every method
    /// sets the two together or clears `derived` (`set_state`), and a refused advance leaves
    /// both as they were (at most `derived` rebuilt for the same inputs).
    #[serde(skip)]
    derived: Option<Derived>,
}

impl ExactEngine {
    pub fn new(params: RegulatorParams, model: SpikeModel) -> Result<Self, ParamError> {
        params.validate()?;
        let state = RegulatorState::initial(&params);
        Ok(Self {
            phases: std::array::from_fn(|i| phase_from_state(&params, model, &state, i, 0.0)),
            state,
            params,
            model,
            time: 0.0,
            stats: SpikeStats::default(),
            jumps: 0,
            phase_inputs: None,
            derived: None,
        })
    }

    /// Starts at time `t0` from `state` (used by the FMU's initialization and by tests).
    pub fn with_state(mut self, t0: f64, state: RegulatorState) -> Self {
        self.set_state(t0, state);
        self
    }

    /// Restarts at time `t0` from `state`, keeping the counters. The phases are anchored at
    /// `t0` by the next `advance`. In model B the switches are ignored (always off); in model
    /// A a neuron with `s_out` on is discharging, and a buffer switch that contradicts its
    /// neuron's output (paper: jump set D_i,b) toggles at once, counted as a jump.
    pub fn set_state(&mut self, t0: f64, state: RegulatorState) {
        self.time = t0;
        self.state = state;
        self.phase_inputs = None;
        self.derived = None;
    }

    /// Sets the feedforward gain K (tunable in the FMU); the neurons are unaffected.
    pub fn set_k(&mut self, k: f64) -> Result<(), EngineError> {
        if !k.is_finite() {
            return Err(EngineError::NonFiniteParameter {
                name: "K",
                value: k,
            });
        }
        self.params.k = k;
        if let Some(d) = self.derived.as_mut() {
            d.set_weight_ff(if self.params.feedforward { k } else { 0.0 });
        }
        Ok(())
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
    /// Each neuron's current phase (mode and anchor).
    pub fn phases(&self) -> &[NeuronPhase; 4] {
        &self.phases
    }

    pub fn outputs(&self) -> RegulatorOutputs {
        let p = &self.params;
        let (u_fb, u_ff, u) = circuit::control(p, self.state.v_fb, self.state.v_ff);
        RegulatorOutputs {
            u_fb,
            u_ff,
            u,
            v_out: amplifier::v_out(p, self.state.v_lp),
        }
    }

    /// Advances by `h >= 0` seconds with the inputs held; every event inside is located in
    /// closed form. Returns the number of jumps taken in this call.
    pub fn advance(&mut self, t_core: f64, t_amb: f64, h: f64) -> Result<u64, EngineError> {
        if !(h.is_finite() && h >= 0.0) {
            return Err(EngineError::BadStep(h));
        }
        let t_end = self.time + h;
        if !t_end.is_finite() {
            return Err(EngineError::BadStep(h));
        }
        self.advance_to(t_core, t_amb, t_end)
    }

    /// Advances to the absolute time `t_end >= time()` with the inputs held. A master that
    /// knows its communication points (`t_n = t_0 + n dt`) should prefer this to
    /// [`advance`](Self::advance): time then does not drift by the rounding of `time + h`.
    pub fn advance_to(&mut self, t_core: f64, t_amb: f64, t_end: f64) -> Result<u64, EngineError> {
        // The checks of `check_input` (finite, above absolute zero) and of `t_end` (finite,
        // not before `time`) as six comparisons, NaN failing each; the errors out of line.
        // `t_end` is finite where `t_end - t_end` is not NaN (it is 0 then), which is one
        // comparison of that difference with itself (`abs() < inf` becomes an integer test of
        // the bits with two 64-bit constants).
        let above = -params::KELVIN_OFFSET;
        #[allow(clippy::eq_op)]
        let zero_if_finite = t_end - t_end;
        #[allow(clippy::eq_op)]
        if !(t_core > above
            && t_core < f64::INFINITY
            && t_amb > above
            && t_amb < f64::INFINITY
            && t_end >= self.time
            && zero_if_finite == zero_if_finite)
        {
            return Err(self.advance_error(t_core, t_amb, t_end));
        }
        let jumps_before = self.jumps;
        self.prepare(HeldInputs { t_core, t_amb }, t_end)?;
        match self.model {
            SpikeModel::B => self.run_b(t_end),
            SpikeModel::A => self.run_a(t_end),
        }
        Ok(self.jumps - jumps_before)
    }

    /// The error [`Self::advance_to`] returns for inputs its checks refuse.
    #[cold]
    #[inline(never)]
    fn advance_error(&self, t_core: f64, t_amb: f64, t_end: f64) -> EngineError {
        check_input("T_core", t_core)
            .and(check_input("T_amb", t_amb))
            .err()
            .unwrap_or(EngineError::BadStep(t_end - self.time))
    }

    /// The instant of the next event if the inputs were held at `(t_core, t_amb)` from now on
    /// (infinite if none); the engine is not changed.
    pub fn next_event_time(&self, t_core: f64, t_amb: f64) -> Result<f64, EngineError> {
        check_input("T_core", t_core)?;
        check_input("T_amb", t_amb)?;
        let mut probe = self.clone();
        probe.prepare(HeldInputs { t_core, t_amb }, self.time)?;
        Ok(probe.derived.as_ref().map_or(f64::INFINITY, |d| {
            d.t_event.iter().copied().fold(f64::INFINITY, f64::min)
        }))
    }

    /// Brings `phases` and `derived` in line with `inputs`, checking that the event loop can
    /// reach `t_end`. On error nothing observable has changed (at most `derived` was rebuilt
    /// for the old inputs, which gives the same bits).
    ///
    /// The common cases inline: the inputs held (only the event-rate check), and in model B
    /// a changed input on an interval that [`Derived::input_bounds`] admits for every rate,
    /// where the new rates cannot fail the check and are written in place. Everything else
    /// (a first advance, a restore, model A's changes, huge intervals) goes to
    /// [`Self::prepare_full`].
    #[inline(always)]
    fn prepare(&mut self, inputs: HeldInputs, t_end: f64) -> Result<(), EngineError> {
        if let Some(d) = self.derived.as_mut() {
            // `derived` is present only with `phase_inputs`, for its bits (the field's doc).
            let old = d.inputs;
            debug_assert!(self.phase_inputs.is_some_and(|p| {
                p.t_core.to_bits() == old.t_core.to_bits()
                    && p.t_amb.to_bits() == old.t_amb.to_bits()
            }));
            let p = &self.params;
            let changed_core = old.t_core.to_bits() != inputs.t_core.to_bits();
            let changed_amb = p.feedforward && old.t_amb.to_bits() != inputs.t_amb.to_bits();
            if !(changed_core || changed_amb) {
                // `check_event_rate` with the references to the rates taken only on its
                // cold path.
                if !(d.input_bounds.admits(self.time, t_end) || d.bounds.admits(self.time, t_end)) {
                    check_event_rate_exact(p, self.model, self.time, d.rates.each_ref(), t_end)?;
                }
                return Ok(());
            }
            if d.input_bounds.admits(self.time, t_end) {
                // Model B (the only model with input bounds): the same rates, re-anchoring
                // and event instants as `prepare_full` computes, without its staging copy.
                let (time, v, phases) = (self.time, &self.state.v, &mut self.phases);
                if changed_core {
                    d.reanchor_b(inputs.t_core, 0, time, v, phases);
                }
                if changed_amb {
                    d.reanchor_b(inputs.t_amb, 2, time, v, phases);
                }
                // Not recomputed for the new rates: never admits, so that a later check
                // that the input bounds do not decide runs in full.
                d.bounds = RateBounds::NONE;
                d.inputs = inputs;
                self.phase_inputs = Some(inputs);
                return Ok(());
            }
        }
        self.prepare_full(inputs, t_end)
    }

    /// [`Self::prepare`] in every case: stages the new rates, checks them, then commits.
    #[inline(never)]
    fn prepare_full(&mut self, inputs: HeldInputs, t_end: f64) -> Result<(), EngineError> {
        // Borrowed, not copied: the fields below are disjoint from `params`.
        let p = &self.params;
        match self.phase_inputs {
            Some(old) => {
                let d: &mut Derived = match &mut self.derived {
                    Some(d)
                        if d.inputs.t_core.to_bits() == old.t_core.to_bits()
                            && d.inputs.t_amb.to_bits() == old.t_amb.to_bits() =>
                    {
                        d
                    }
                    slot => {
                        slot.insert(Derived::new(p, self.model, old, &self.phases, &self.state))
                    }
                };
                // Re-anchor only the neurons whose sensed input changed (bitwise): T for
                // neurons 1, 2, T_amb for neurons 3, 4 (if present).
                let changed_core = old.t_core.to_bits() != inputs.t_core.to_bits();
                let changed_amb = p.feedforward && old.t_amb.to_bits() != inputs.t_amb.to_bits();
                if changed_core || changed_amb {
                    let core = changed_core.then(|| d.rates_for(inputs.t_core, 0));
                    let amb = changed_amb.then(|| d.rates_for(inputs.t_amb, 2));
                    let rates = d.rates_with(&core, &amb);
                    let bounds = RateBounds::new(p, self.model, rates);
                    check_event_rate(
                        p,
                        self.model,
                        self.time,
                        rates,
                        [&d.input_bounds, &bounds],
                        t_end,
                    )?;
                    for (first, pair) in [(0, &core), (2, &amb)] {
                        if let Some(pair) = pair {
                            for i in first..first + 2 {
                                // The voltage at `time` is `state.v[i]`: `finish` evaluated
                                // it there, from this phase and these rates, at the end of the
                                // last advance (the only way into this branch), so it is the
                                // same bits without a second evaluation.
                                self.phases[i].t_anchor = self.time;
                                self.phases[i].v_anchor = self.state.v[i];
                            }
                            d.commit_pair(first, pair, &self.phases);
                        }
                    }
                    d.inputs = inputs;
                    d.bounds = bounds;
                    self.phase_inputs = Some(inputs);
                } else {
                    check_event_rate(
                        p,
                        self.model,
                        self.time,
                        d.rates.each_ref(),
                        [&d.input_bounds, &d.bounds],
                        t_end,
                    )?;
                }
            }
            None => {
                let mut state = self.state;
                let mut fixups = 0;
                match self.model {
                    SpikeModel::B => {
                        state.s_out = [false; 4];
                        state.s_b = [false; 4];
                    }
                    SpikeModel::A => {
                        for i in (0..4).filter(|&i| neuron_present(p, i)) {
                            let v_out = if state.s_out[i] { state.v[i] } else { 0.0 };
                            if toggle_buffer_switch(&mut state.s_b[i], v_out, p.v_switch) {
                                fixups += 1;
                            }
                        }
                    }
                }
                let phases =
                    std::array::from_fn(|i| phase_from_state(p, self.model, &state, i, self.time));
                let cand = Derived::new(p, self.model, inputs, &phases, &state);
                check_event_rate(
                    p,
                    self.model,
                    self.time,
                    cand.rates.each_ref(),
                    [&cand.input_bounds, &cand.bounds],
                    t_end,
                )?;
                self.state = state;
                self.jumps += fixups;
                self.phases = phases;
                self.derived = Some(cand);
                self.phase_inputs = Some(inputs);
            }
        }
        Ok(())
    }

    /// Model B's event loop: flow in closed form to the next spike, apply the jump map
    /// G_i (V_i = V_off, buffer jump V_b), repeat; then flow to `t_end`.
    #[inline(always)]
    fn run_b(&mut self, t_end: f64) {
        let Some(d) = self.derived.as_mut() else {
            return;
        };
        let p = &self.params;
        let v_off = p.v_off;
        let mut v = [self.state.v_fb, self.state.v_ff];
        let mut v_lp = self.state.v_lp;
        let mut t_flow = self.time;
        loop {
            let (k, tk) = earliest(&d.t_event);
            // Event instants are never NaN (finite anchors, non-negative durations).
            if tk > t_end {
                break;
            }
            if tk > t_flow {
                d.flow(&mut v, &mut v_lp, tk - t_flow);
                t_flow = tk;
            }
            self.stats.record(k, tk);
            self.jumps += 1;
            self.phases[k] = NeuronPhase {
                mode: NeuronMode::Charging,
                t_anchor: tk,
                v_anchor: v_off,
            };
            d.t_event[k] = tk + d.rates[k].charge_from_off;
            let j = buffer_of(k);
            v[j] = buffer::jump_b(p, v[j], d.jump_ratio[k], WARM[k]);
        }
        if t_end > t_flow {
            flow_to_end(d, &mut v, &mut v_lp, t_end, t_flow, self.time);
        }
        self.state.v_fb = v[0];
        self.state.v_ff = v[1];
        self.state.v_lp = v_lp;
        self.time = t_end;
        finish(&mut self.state.v, &self.phases, &d.rates, t_end);
    }

    /// Model A's event loop: S_out on when V_i reaches V_on (and S_b on with it, V_out = V_on
    /// being above the switch threshold), S_out off when the discharge reaches V_off (and
    /// S_b off with it, V_out = 0). The buffers switch between their affine flows.
    fn run_a(&mut self, t_end: f64) {
        let Some(d) = self.derived.as_mut() else {
            return;
        };
        let p = &self.params;
        let mut v = [self.state.v_fb, self.state.v_ff];
        let mut v_lp = self.state.v_lp;
        let mut t_flow = self.time;
        loop {
            let (k, tk) = earliest(&d.t_event);
            if tk > t_end {
                break;
            }
            if tk > t_flow {
                d.flow(&mut v, &mut v_lp, tk - t_flow);
                t_flow = tk;
            }
            let ph = self.phases[k];
            let (mode, v_event, s_out, v_out) = match ph.mode {
                NeuronMode::Charging => {
                    // The spike instant: V_i reaches V_on (or starts above it).
                    self.stats.record(k, tk);
                    let v_event = ph.v_anchor.max(p.v_on);
                    (NeuronMode::Discharging, v_event, true, v_event)
                }
                NeuronMode::Discharging => {
                    (NeuronMode::Charging, ph.v_anchor.min(p.v_off), false, 0.0)
                }
                NeuronMode::Absent => {
                    d.t_event[k] = f64::INFINITY;
                    continue;
                }
            };
            self.state.s_out[k] = s_out;
            self.jumps += 1;
            if toggle_buffer_switch(&mut self.state.s_b[k], v_out, p.v_switch) {
                self.jumps += 1;
                d.update_coef(&self.state, buffer_of(k));
            }
            self.phases[k] = NeuronPhase {
                mode,
                t_anchor: tk,
                v_anchor: v_event,
            };
            d.t_event[k] = neuron::phase_end(&self.phases[k], &d.rates[k], p.v_on, p.v_off);
        }
        if t_end > t_flow {
            flow_to_end(d, &mut v, &mut v_lp, t_end, t_flow, self.time);
        }
        self.state.v_fb = v[0];
        self.state.v_ff = v[1];
        self.state.v_lp = v_lp;
        self.time = t_end;
        finish(&mut self.state.v, &self.phases, &d.rates, t_end);
    }
}

/// The flow from `t_flow` to `t_end`, the last of an advance that began at `time`: through the
/// flow's memo when no event lay after `time` (the interval is then the whole step, which
/// repeats; an event exactly at `time` leaves it whole),
/// directly otherwise (an interval from an event instant rarely does, and would evict one
/// that will).
#[inline(always)]
fn flow_to_end(
    d: &mut Derived,
    v: &mut [f64; 2],
    v_lp: &mut f64,
    t_end: f64,
    t_flow: f64,
    time: f64,
) {
    if t_flow == time {
        d.flow_memo(v, v_lp, t_end - t_flow);
    } else {
        d.flow(v, v_lp, t_end - t_flow);
    }
}

/// The end of an advance: each neuron's voltage at `t_end` from its phase.
#[inline(always)]
fn finish(v: &mut [f64; 4], phases: &[NeuronPhase; 4], rates: &[NeuronRates; 4], t_end: f64) {
    for i in 0..4 {
        // The commonest mode (model B's only one) with one comparison, the others out of line.
        let ph = &phases[i];
        if ph.mode == NeuronMode::Charging {
            v[i] = neuron::charging_voltage(ph, &rates[i], t_end - ph.t_anchor);
        } else {
            finish_other(&mut v[i], ph, &rates[i], t_end);
        }
    }
}

/// [`finish`] for a neuron that is not charging: an absent one keeps its voltage.
#[cold]
#[inline(never)]
fn finish_other(v: &mut f64, ph: &NeuronPhase, r: &NeuronRates, t_end: f64) {
    if ph.mode != NeuronMode::Absent {
        *v = neuron::voltage(ph, r, t_end);
    }
}

/// The most events one `advance` handles: about 2 to 4 s of computing on this project's
/// machine (25 to 50 M events/s), so an FMU host asking for an enormous step gets an error
/// at once instead of a call that cannot be cancelled.
pub const MAX_EVENTS_PER_ADVANCE: f64 = 1e8;

/// [`check_event_rate_exact`], its common case decided by `bounds` (each a [`RateBounds`]
/// that holds for `rates`: the input bounds, those of `rates` themselves): the same result
/// for every input.
#[inline(always)]
fn check_event_rate(
    p: &RegulatorParams,
    model: SpikeModel,
    time: f64,
    rates: [&NeuronRates; 4],
    bounds: [&RateBounds; 2],
    t_end: f64,
) -> Result<(), EngineError> {
    if bounds[0].admits(time, t_end) || bounds[1].admits(time, t_end) {
        Ok(())
    } else {
        check_event_rate_exact(p, model, time, rates, t_end)
    }
}

/// Refuses an advance whose events could not move time forward: `t + interval == t`
/// somewhere on `[time, t_end]` would make the event loop spin in place; and one with more
/// than [`MAX_EVENTS_PER_ADVANCE`] events (each neuron's shortest cycle bounds its count).
#[inline(never)]
fn check_event_rate_exact(
    p: &RegulatorParams,
    model: SpikeModel,
    time: f64,
    rates: [&NeuronRates; 4],
    t_end: f64,
) -> Result<(), EngineError> {
    let m = time.abs().max(t_end.abs());
    let mut expected = 0.0;
    for i in (0..4).filter(|&i| neuron_present(p, i)) {
        let r = rates[i];
        // Shortest time between two events of neuron i under these inputs.
        let interval = match model {
            SpikeModel::B => r.charge_from_off,
            SpikeModel::A => r.charge_from_off.min(r.discharge_from_on),
        };
        if (m + interval).partial_cmp(&m) != Some(std::cmp::Ordering::Greater) {
            return Err(EngineError::EventRateTooHigh {
                neuron: i + 1,
                interval,
            });
        }
        // A full cycle: model B charges V_off -> V_on and jumps once; model A also discharges
        // and takes four jumps (S_out and S_b, on and off).
        let (cycle, jumps) = match model {
            SpikeModel::B => (r.charge_from_off, 1.0),
            SpikeModel::A => (r.charge_from_off + r.discharge_from_on, 4.0),
        };
        expected += jumps * (1.0 + (t_end - time) / cycle);
    }
    if expected > MAX_EVENTS_PER_ADVANCE {
        return Err(EngineError::TooManyEvents {
            interval: t_end - time,
            expected,
            limit: MAX_EVENTS_PER_ADVANCE,
        });
    }
    Ok(())
}

fn check_input(name: &'static str, value: f64) -> Result<(), EngineError> {
    if !value.is_finite() {
        Err(EngineError::NonFiniteInput { name, value })
    } else if !params::above_absolute_zero(value) {
        // The thermistor's beta model is finite there but meaningless.
        Err(EngineError::BelowAbsoluteZero { name, value })
    } else {
        Ok(())
    }
}

/// The neuron with the earliest event; ties go to the lowest index (the documented order).
#[inline]
fn earliest(t_event: &[f64; 4]) -> (usize, f64) {
    let mut k = 0;
    let mut tk = t_event[0];
    for (i, &t) in t_event.iter().enumerate().skip(1) {
        if t < tk {
            k = i;
            tk = t;
        }
    }
    (k, tk)
}

/// Model A's buffer input switch (paper: jump set D_i,b): on once V_i,out >= threshold, off
/// once V_i,out <= threshold. Returns whether it toggled.
#[inline]
fn toggle_buffer_switch(s_b: &mut bool, v_out: f64, v_switch: f64) -> bool {
    let toggle = if *s_b {
        v_out <= v_switch
    } else {
        v_out >= v_switch
    };
    if toggle {
        *s_b = !*s_b;
    }
    toggle
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The in-place path of `prepare` (model B, input bounds admitting) leaves the engine
    /// with the bits of the staged path of `prepare_full`: two engines over 20 s of 1 ms
    /// steps with both temperatures moving (every fourth step held, every seventh with only
    /// one changed), one of them with its input bounds removed so that it always stages,
    /// agree on the state, the phases, the counters, the rates and the event instants after
    /// every step, with and without feedforward, and with spikes among the steps; also
    /// where the paths switch on one engine (comment in the loop).
    #[test]
    fn the_in_place_path_has_the_bits_of_the_staged_one() {
        for feedforward in [false, true] {
            let p = RegulatorParams {
                feedforward,
                k: 0.9,
                ..RegulatorParams::default()
            };
            let mut fast = ExactEngine::new(p, SpikeModel::B).unwrap();
            let mut staged = fast.clone();
            let (mut in_place, mut jumps) = (0, 0);
            let (mut t_core, mut t_amb) = (37.0, 25.0);
            let view = |e: &ExactEngine| {
                let d = e.derived.as_ref().unwrap();
                format!(
                    "{:?}",
                    (e.time, e.state, e.phases, e.stats, e.jumps, d.rates, d.t_event)
                )
            };
            // Where the paths switch on one engine: a held advance of 100 s (beyond the input
            // bounds' span, so the full check runs with the bounds the in-place path left
            // unset) and a changed input with such a long advance (the staged path from
            // there), a new K (the flow's plan), and a save and restore through serde.
            let mut offset = 0.0;
            for n in 0..20_000u32 {
                let t = f64::from(n) * 1e-3;
                if n % 4 != 0 {
                    t_core = 37.0 + 6.0 * (t / 3.0).sin();
                    if n % 7 != 0 {
                        t_amb = 25.0 + 20.0 * (t / 5.0).cos();
                    }
                }
                let t_end = offset + f64::from(n + 1) * 1e-3;
                if n % 1000 == 500 || n % 1000 == 900 {
                    offset += 100.0;
                    let long = t_end + 100.0;
                    let held = n % 1000 == 500;
                    let t_c = if held { t_core } else { t_core + 0.5 };
                    jumps += fast.advance_to(t_c, t_amb, long).unwrap();
                    staged.advance_to(t_c, t_amb, long).unwrap();
                    assert_eq!(view(&fast), view(&staged), "long advance at step {n}");
                    continue;
                }
                if n % 3000 == 1500 {
                    let k = 0.9 + f64::from(n) * 1e-4;
                    fast.set_k(k).unwrap();
                    staged.set_k(k).unwrap();
                }
                if n % 5000 == 2500 {
                    let saved = serde_json::to_string(&fast).unwrap();
                    fast = serde_json::from_str(&saved).unwrap();
                }
                jumps += fast.advance_to(t_core, t_amb, t_end).unwrap();
                if let Some(d) = staged.derived.as_mut() {
                    d.input_bounds = RateBounds::NONE;
                }
                staged.advance_to(t_core, t_amb, t_end).unwrap();
                assert_eq!(view(&fast), view(&staged), "step {n}");
                if !fast.derived.as_ref().unwrap().bounds.admits(0.0, 0.0) {
                    in_place += 1;
                }
            }
            assert!(in_place > 10_000, "{in_place}");
            assert!(jumps > 1_000, "{jumps}");
        }
    }

    /// The fast decision of [`check_event_rate`] never differs from the full check: over rates
    /// from far below to far above the time resolution (zero, subnormal, infinite, NaN among
    /// them), times from 0 to 1e300 and intervals from 0 to beyond 1e6 cycles, both models,
    /// with and without feedforward, the two return the same `Result`.
    #[test]
    fn the_fast_event_rate_check_decides_as_the_full_one() {
        // A small deterministic generator (xorshift), so that the cases are reproducible.
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let specials = [
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            5e-324,
            1e-300,
            f64::INFINITY,
            f64::NAN,
            f64::MAX,
        ];
        let value = |scale_lo: i32, scale_hi: i32, next: &mut dyn FnMut() -> u64| {
            let r = next();
            if r.is_multiple_of(10) {
                specials[(r / 10 % specials.len() as u64) as usize]
            } else {
                let e = scale_lo + (r >> 8) as i32 % (scale_hi - scale_lo);
                (1.0 + (r >> 11) as f64 / (1u64 << 53) as f64) * 10f64.powi(e)
            }
        };
        let mut fast_passes = 0;
        let mut cases = 0;
        for feedforward in [false, true] {
            let p = RegulatorParams {
                feedforward,
                ..RegulatorParams::default()
            };
            for model in [SpikeModel::A, SpikeModel::B] {
                for _ in 0..50_000 {
                    let rates: [NeuronRates; 4] = std::array::from_fn(|_| NeuronRates {
                        slope: 1.0,
                        charge_from_off: value(-320, 10, &mut next),
                        v_inf: 0.0,
                        tau: 1.0,
                        discharge_from_on: value(-320, 10, &mut next),
                    });
                    let time = value(-3, 300, &mut next).abs();
                    let time = if time.is_finite() { time } else { 0.0 };
                    let dt = match next() % 3 {
                        0 => 0.0,
                        1 => value(-20, 20, &mut next).abs(),
                        _ => value(-5, 5, &mut next).abs() * 1e6,
                    };
                    let t_end = time + if dt.is_finite() { dt } else { 1.0 };
                    if !t_end.is_finite() {
                        continue;
                    }
                    let refs = rates.each_ref();
                    let bounds = RateBounds::new(&p, model, refs);
                    let full = check_event_rate_exact(&p, model, time, refs, t_end);
                    let none = RateBounds::NONE;
                    let both = check_event_rate(&p, model, time, refs, [&none, &bounds], t_end);
                    assert_eq!(
                        format!("{both:?}"),
                        format!("{full:?}"),
                        "{model:?}, feedforward {feedforward}, time {time}, t_end {t_end}, {rates:?}"
                    );
                    cases += 1;
                    if bounds.admits(time, t_end) {
                        fast_passes += 1;
                    }
                }
            }
        }
        // Both branches are exercised.
        assert!(
            fast_passes > cases / 200 && fast_passes < cases,
            "{fast_passes} of {cases}"
        );
    }
}
