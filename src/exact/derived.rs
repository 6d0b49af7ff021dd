//! Quantities the engine derives from the parameters and the held inputs. They are never
//! serialized: each is a deterministic function of what is (parameters, inputs, phases,
//! switches), so recomputing them after a restore gives the same bits and the run continues
//! bit-identically.

use super::closed_form::{self, Affine, LowPass};
use super::neuron::{phase_end, NeuronMode, NeuronPhase, NeuronRates};
use crate::circuit::{self, buffer, buffer_of, lowpass, neuron_present};
use crate::params::{RegulatorParams, SpikeModel};
use crate::state::RegulatorState;

/// The inputs held over an `advance`, T and T_amb (degC).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HeldInputs {
    pub t_core: f64,
    pub t_amb: f64,
}

impl HeldInputs {
    /// The input neuron `i` senses (neurons 1, 2: T; 3, 4: T_amb).
    pub fn sensed(&self, i: usize) -> f64 {
        if circuit::SENSES_AMBIENT[i] {
            self.t_amb
        } else {
            self.t_core
        }
    }
}

/// Index into a buffer's coefficient table: bit 0 = warm switch, bit 1 = cold switch.
pub fn switch_index(s_warm: bool, s_cold: bool) -> usize {
    usize::from(s_warm) | (usize::from(s_cold) << 1)
}

/// The rates of the neurons whose sensed temperature changed, `[warm, cold]` of T (neurons 1,
/// 2) and of T_amb (neurons 3, 4); `None` where it did not change.
#[derive(Debug, Clone, Copy)]
pub struct NewRates {
    pub core: Option<[NeuronRates; 2]>,
    pub amb: Option<[NeuronRates; 2]>,
}

#[derive(Debug, Clone)]
pub struct Derived {
    /// The inputs `rates` were computed for.
    pub inputs: HeldInputs,
    pub rates: [NeuronRates; 4],
    /// Next event instant of each neuron (infinite: none), kept current by the event loop.
    pub t_event: [f64; 4],
    /// Model B's jump ratio of neuron i on its own buffer.
    pub jump_ratio: [f64; 4],
    /// Affine coefficients of buffer j for each switch combination ([`switch_index`]).
    pub table: [[Affine; 4]; 2],
    /// Current coefficients of each buffer (from the switches S_b).
    pub coef: [Affine; 2],
    /// Weights of the buffers in `u = u_fb + K u_ff`.
    pub weight: [f64; 2],
    /// Whether each buffer exists (the feedforward one only with feedforward).
    pub present: [bool; 2],
    pub lp: LowPass,
    pub half_va: f64,
}

impl Derived {
    pub fn new(
        p: &RegulatorParams,
        model: SpikeModel,
        inputs: HeldInputs,
        phases: &[NeuronPhase; 4],
        state: &RegulatorState,
    ) -> Self {
        let core = sensor_currents(p, inputs.t_core);
        let amb = sensor_currents(p, inputs.t_amb);
        let rates = std::array::from_fn(|i| {
            let pair = if circuit::SENSES_AMBIENT[i] {
                amb
            } else {
                core
            };
            NeuronRates::for_model(
                p,
                model,
                i,
                if circuit::WARM[i] { pair[0] } else { pair[1] },
            )
        });
        let t_event = std::array::from_fn(|i| phase_end(&phases[i], &rates[i], p.v_on, p.v_off));
        let jump_ratio = std::array::from_fn(|i| buffer::jump_ratio(p, i, buffer_of(i)));
        let table = std::array::from_fn(|j| {
            std::array::from_fn(|k| {
                let (lambda, v_eq) = buffer::affine(p, j, k & 1 != 0, k & 2 != 0);
                Affine { lambda, v_eq }
            })
        });
        let (lambda, b) = lowpass::coefficients(p);
        let mut d = Self {
            inputs,
            rates,
            t_event,
            jump_ratio,
            table,
            coef: [table[0][0], table[1][0]],
            weight: [1.0, if p.feedforward { p.k } else { 0.0 }],
            present: [true, p.feedforward],
            lp: LowPass { lambda, b },
            half_va: 0.5 * p.v_a,
        };
        for j in 0..2 {
            d.update_coef(state, j);
        }
        d
    }

    /// The neuron rates for new inputs (DESIGN.md 1: eqs. gate1..gate4, ifet, neuron): the
    /// thermistor, gates and MOSFET are evaluated once per temperature that changed
    /// (`changed_core`: T, neurons 1, 2; `changed_amb`: T_amb, neurons 3, 4, if present), and
    /// only those neurons' rates are computed; nothing else of `self` (coefficient tables,
    /// filter) depends on the inputs, so nothing else is recomputed or copied. The operations
    /// per rate are those of [`Self::new`], so the bits are the same. The caller checks the
    /// result (through [`Self::rates_with`]) before it [`commit`](Self::commit_inputs)s it,
    /// which keeps a refused advance free of side effects.
    #[inline]
    pub fn rates_for(
        &self,
        p: &RegulatorParams,
        model: SpikeModel,
        inputs: HeldInputs,
        changed_core: bool,
        changed_amb: bool,
    ) -> NewRates {
        let pair = |t: f64, first: usize| {
            let [warm, cold] = sensor_currents(p, t);
            [
                NeuronRates::for_model(p, model, first, warm),
                NeuronRates::for_model(p, model, first + 1, cold),
            ]
        };
        NewRates {
            core: changed_core.then(|| pair(inputs.t_core, 0)),
            amb: changed_amb.then(|| pair(inputs.t_amb, 2)),
        }
    }

    /// Each neuron's rates with `new` taken in: the new ones where a temperature changed,
    /// the current ones elsewhere (references, so nothing is copied).
    #[inline]
    pub fn rates_with<'a>(&'a self, new: &'a NewRates) -> [&'a NeuronRates; 4] {
        std::array::from_fn(|i| match (i, &new.core, &new.amb) {
            (0 | 1, Some(r), _) => &r[i],
            (2 | 3, _, Some(r)) => &r[i - 2],
            _ => &self.rates[i],
        })
    }

    /// Takes `new` (from [`Self::rates_for`]) for `inputs`; the neurons sensing a changed
    /// temperature were re-anchored in `phases`, so their next event instants are recomputed
    /// from the new anchors.
    #[inline]
    pub fn commit_inputs(
        &mut self,
        p: &RegulatorParams,
        inputs: HeldInputs,
        new: &NewRates,
        phases: &[NeuronPhase; 4],
    ) {
        self.inputs = inputs;
        for (first, pair) in [(0, &new.core), (2, &new.amb)] {
            if let Some(pair) = pair {
                for (k, r) in pair.iter().enumerate() {
                    let i = first + k;
                    self.rates[i] = *r;
                    self.t_event[i] = phase_end(&phases[i], r, p.v_on, p.v_off);
                }
            }
        }
    }

    /// Advances the buffers `v` and the filter `v_lp` by `t` under the current switches
    /// ([`closed_form::flow`]).
    #[inline]
    pub fn flow(&self, v: &mut [f64; 2], v_lp: &mut f64, t: f64) {
        closed_form::flow(
            v,
            v_lp,
            &self.coef,
            &self.weight,
            &self.present,
            &self.lp,
            self.half_va,
            t,
        );
    }

    /// Re-reads buffer j's coefficients from the switches S_b of its warm and cold neuron.
    pub fn update_coef(&mut self, state: &RegulatorState, j: usize) {
        self.coef[j] = self.table[j][switch_index(state.s_b[2 * j], state.s_b[2 * j + 1])];
    }
}

/// Charge currents `[warm, cold]` of the two neurons sensing temperature `t` (degC): eqs.
/// gate1/gate2 (or gate3/gate4) and ifet, exactly as [`circuit::charge_currents`] composes
/// them. The only place the engine evaluates them, so every path gives the same bits.
fn sensor_currents(p: &RegulatorParams, t: f64) -> [f64; 2] {
    let r = circuit::thermistor::r_ntc(&p.thermistor, t);
    [circuit::gate::v_g_warm(p, r), circuit::gate::v_g_cold(p, r)]
        .map(|v_g| circuit::mosfet::i_fet(p, v_g))
}

/// The phase a neuron starts in when the engine is (re)started from a plain state.
pub fn phase_from_state(
    p: &RegulatorParams,
    model: SpikeModel,
    state: &RegulatorState,
    i: usize,
    t: f64,
) -> NeuronPhase {
    let mode = if !neuron_present(p, i) {
        NeuronMode::Absent
    } else if model == SpikeModel::A && state.s_out[i] {
        NeuronMode::Discharging
    } else {
        NeuronMode::Charging
    };
    NeuronPhase {
        mode,
        t_anchor: t,
        v_anchor: state.v[i],
    }
}
