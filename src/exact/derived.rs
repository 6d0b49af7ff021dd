//! Quantities the engine derives from the parameters and the held inputs. They are never
//! serialized: each is a deterministic function of what is (parameters, inputs, phases,
//! switches), so recomputing them after a restore gives the same bits and the run continues
//! bit-identically.

use super::closed_form::{Affine, FlowPlan, LowPass};
use super::neuron::{
    charge_time, discharge_duration, phase_end, phase_end_reanchored, NeuronMode, NeuronPhase,
    NeuronRates,
};
use crate::circuit::{self, buffer, buffer_of, lowpass, neuron_present};
use crate::params::{RegulatorParams, SpikeModel, KELVIN_OFFSET};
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

/// What eqs. thermistor (beta model), gate1..gate4, ifet and neuron need besides the
/// temperature, computed once per parameter set (in [`Derived::new`]) with the operations the
/// `circuit` functions apply to the parameters, so that a rate computed from them
/// ([`Self::rates`]) has the bits of one computed by [`sensor_currents`] and
/// [`NeuronRates::for_model`]: a change of temperature then costs one thermistor evaluation
/// and the arithmetic that depends on it, nothing recomputed from the parameters alone.
#[derive(Debug, Clone, Copy)]
pub struct SensorConstants {
    model: SpikeModel,
    r25: f64,
    b: f64,
    /// `1 / (T_ref + 273.15)` (1/K).
    inv_t_ref_k: f64,
    vcc: f64,
    /// `R1 / 2`, `1 / R3`, R2 of eq. gate1/gate3.
    half_r1: f64,
    inv_r3: f64,
    r2: f64,
    /// `1 / (R2 + R7)`, R8, `Vcc R9`, R9 of eq. gate2/gate4.
    inv_r2_r7: f64,
    r8: f64,
    vcc_r9: f64,
    r9: f64,
    kp: f64,
    v_th: f64,
    c: [f64; 4],
    r5: f64,
    /// `R5 C_i`, the discharge time constant of eq. neuron.
    tau: [f64; 4],
    v_on: f64,
    v_off: f64,
    /// `V_on - V_off`, the charge from a reset ([`NeuronRates::charge_from_off`]).
    span: f64,
}

impl SensorConstants {
    pub fn new(p: &RegulatorParams, model: SpikeModel) -> Self {
        let th = &p.thermistor;
        Self {
            model,
            r25: th.r25,
            b: th.b,
            inv_t_ref_k: 1.0 / (th.t_ref_c + KELVIN_OFFSET),
            vcc: p.vcc,
            half_r1: 0.5 * p.r1(),
            inv_r3: 1.0 / p.r3(),
            r2: p.r2(),
            inv_r2_r7: 1.0 / (p.r2() + p.r7()),
            r8: p.r8(),
            vcc_r9: p.vcc * p.r9(),
            r9: p.r9(),
            kp: p.kp,
            v_th: p.v_th,
            c: p.c,
            r5: p.r5(),
            tau: std::array::from_fn(|i| p.r5() * p.c[i]),
            v_on: p.v_on,
            v_off: p.v_off,
            span: p.v_on - p.v_off,
        }
    }

    /// The rates `[warm, cold]` of neurons `first`, `first + 1` sensing temperature `t`
    /// (degC): [`sensor_currents`] then [`NeuronRates::for_model`], operation for operation.
    #[inline]
    pub fn rates(&self, t: f64, first: usize) -> [NeuronRates; 2] {
        let [warm, cold] = self.currents(t);
        [self.neuron(first, warm), self.neuron(first + 1, cold)]
    }

    /// Model B's [`Self::rates`] written into `rates[first]`, `rates[first + 1]` in place:
    /// only the fields that depend on the temperature (slope, charge time, `V_inf`), with the
    /// same operations, so the same bits; `tau` (`R5 C_i`) and `discharge_from_on` (infinite
    /// in model B) are the same for every temperature and stay as they are. No copy of a
    /// `NeuronRates` on the way: on the ramp both temperatures change at every step.
    #[inline(always)]
    pub fn update_b(&self, t: f64, first: usize, rates: &mut [NeuronRates; 4]) {
        debug_assert_eq!(self.model, SpikeModel::B);
        let [warm, cold] = self.currents(t);
        for (k, i_fet) in [(0, warm), (1, cold)] {
            let i = first + k;
            let r = &mut rates[i];
            r.slope = i_fet / self.c[i];
            r.charge_from_off = charge_time(r.slope, self.span, self.v_off, self.v_on);
            r.v_inf = i_fet * self.r5;
        }
    }

    /// The charge currents `[warm, cold]` at temperature `t` (degC): eqs. thermistor,
    /// gate1..gate4 and ifet, the operations of [`sensor_currents`] in its order.
    #[inline(always)]
    fn currents(&self, t: f64) -> [f64; 2] {
        // circuit::thermistor::r_ntc
        let r = self.r25 * (self.b * (1.0 / (t + KELVIN_OFFSET) - self.inv_t_ref_k)).exp();
        // circuit::gate::v_g_warm, v_g_cold
        let v_warm = self.vcc / (1.0 + self.half_r1 * (self.inv_r3 + 1.0 / (r + self.r2)));
        let parallel = 1.0 / (self.inv_r2_r7 + 1.0 / (self.r8 + r));
        let v_cold = self.vcc_r9 / (self.r9 + parallel);
        // circuit::mosfet::i_fet
        let i_fet = |v_g: f64| {
            let overdrive = v_g - self.vcc - self.v_th;
            self.kp * overdrive * overdrive
        };
        [i_fet(v_warm), i_fet(v_cold)]
    }

    /// Event-rate bounds that hold for the rates of every input temperature (model B; for
    /// model A none, NaN: its check uses the bounds of the current rates). They let an
    /// advance with changed inputs take the new rates in place without first checking them.
    ///
    /// A lower bound of `charge_from_off = (V_on - V_off) / slope` over all T: with every
    /// resistance, `R25`, B, `Kp` and `C_i` positive, each gate voltage of eqs. gate1..gate4
    /// is `Vcc` divided by at least one (`|V_g| <= |Vcc|`; the cold gate within two
    /// roundings of it), so the overdrive of eq. ifet is at most `A = 2|Vcc| + |V_th|` in
    /// magnitude, the current at most `Kp A^2` and the slope at most `Kp A^2 / C_i`, each
    /// within a few roundings (rounding is monotone). Then `charge_from_off >= (V_on - V_off)
    /// C_i / (Kp A^2) (1 - 16 eps)`, and half of that computed (six roundings, each of
    /// relative size eps) is below it. No NaN arises on the way for any T above absolute
    /// zero (a thermistor resistance of 0 or infinity gives finite gate voltages), and the
    /// bound is only used when every intermediate is a normal number (far from underflow, so
    /// each rounding is relative), otherwise it is NaN and never admits.
    pub fn input_bounds(&self) -> RateBounds {
        let none = RateBounds::NONE;
        // Normal numbers far from both ends, so that no product or quotient below leaves the
        // normal range (relative roundings only) and no `0 * inf` can occur.
        let normal = |x: f64| (1e-100..=1e100).contains(&x);
        let constants = [
            self.r25,
            self.b,
            self.half_r1,
            self.inv_r3,
            self.r2,
            self.inv_r2_r7,
            self.r8,
            self.r9,
            self.kp,
            self.span,
        ];
        if self.model != SpikeModel::B
            || !constants.into_iter().chain(self.c).all(normal)
            || !(self.vcc == 0.0 || normal(self.vcc.abs()))
            || !(self.v_th.is_finite() && self.inv_t_ref_k.is_finite())
        {
            return none;
        }
        let a = 2.0 * self.vcc.abs() + self.v_th.abs();
        let i_max = self.kp * a * a;
        if !normal(a) || !normal(i_max) {
            return none;
        }
        let c_min = self.c.into_iter().fold(f64::INFINITY, f64::min);
        let bound = 0.5 * (self.span * c_min / i_max);
        if !normal(bound) {
            return none;
        }
        RateBounds::from_minima(bound, bound)
    }

    /// [`NeuronRates::for_model`] of neuron `i` with its parameter-only parts cached.
    #[inline]
    fn neuron(&self, i: usize, i_fet: f64) -> NeuronRates {
        let slope = i_fet / self.c[i];
        let mut rates = NeuronRates {
            slope,
            charge_from_off: charge_time(slope, self.span, self.v_off, self.v_on),
            v_inf: i_fet * self.r5,
            tau: self.tau[i],
            discharge_from_on: f64::INFINITY,
        };
        if self.model == SpikeModel::A {
            rates.discharge_from_on = discharge_duration(&rates, self.v_on, self.v_off);
        }
        rates
    }
}

#[derive(Debug, Clone)]
pub struct Derived {
    /// The parameter-only parts of the rates.
    pub sensor: SensorConstants,
    /// The inputs `rates` were computed for.
    pub inputs: HeldInputs,
    pub rates: [NeuronRates; 4],
    /// The event-rate bounds of `rates` ([`RateBounds::NONE`] when not recomputed for them).
    pub bounds: RateBounds,
    /// Event-rate bounds that hold for every input ([`SensorConstants::input_bounds`]).
    pub input_bounds: RateBounds,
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
    /// The flow's coefficient-only parts for `coef`, `weight`, `present`, `lp`, `half_va`;
    /// rebuilt ([`Self::refresh_plan`]) whenever one of them changes.
    pub plan: FlowPlan,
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
        let bounds = RateBounds::new(p, model, rates.each_ref());
        let jump_ratio = std::array::from_fn(|i| buffer::jump_ratio(p, i, buffer_of(i)));
        let table = std::array::from_fn(|j| {
            std::array::from_fn(|k| {
                let (lambda, v_eq) = buffer::affine(p, j, k & 1 != 0, k & 2 != 0);
                Affine { lambda, v_eq }
            })
        });
        let (lambda, b) = lowpass::coefficients(p);
        let lp = LowPass { lambda, b };
        let coef: [Affine; 2] =
            std::array::from_fn(|j| table[j][switch_index(state.s_b[2 * j], state.s_b[2 * j + 1])]);
        let weight = [1.0, if p.feedforward { p.k } else { 0.0 }];
        let present = [true, p.feedforward];
        let half_va = 0.5 * p.v_a;
        let sensor = SensorConstants::new(p, model);
        Self {
            input_bounds: sensor.input_bounds(),
            sensor,
            inputs,
            rates,
            bounds,
            t_event,
            jump_ratio,
            table,
            coef,
            weight,
            present,
            lp,
            half_va,
            plan: FlowPlan::new(coef, weight, present, lp, half_va),
        }
    }

    /// The rates `[warm, cold]` of the neurons sensing T (`first` = 0, neurons 1, 2) or
    /// T_amb (`first` = 2, neurons 3, 4) at the new temperature `t` (DESIGN.md 1: eqs.
    /// gate1..gate4, ifet, neuron): one thermistor evaluation ([`SensorConstants::rates`]);
    /// nothing else of `self` (coefficient tables, filter) depends on the inputs. The caller
    /// checks the result (through [`Self::rates_with`]) before it
    /// [`commit`](Self::commit_pair)s it, which keeps a refused advance free of side effects.
    #[inline]
    pub fn rates_for(&self, t: f64, first: usize) -> [NeuronRates; 2] {
        self.sensor.rates(t, first)
    }

    /// Each neuron's rates with the new pairs taken in (`core`: neurons 1, 2; `amb`: 3, 4),
    /// the current ones elsewhere (references, so nothing is copied).
    #[inline]
    pub fn rates_with<'a>(
        &'a self,
        core: &'a Option<[NeuronRates; 2]>,
        amb: &'a Option<[NeuronRates; 2]>,
    ) -> [&'a NeuronRates; 4] {
        let [r0, r1] = match core {
            Some([w, c]) => [w, c],
            None => [&self.rates[0], &self.rates[1]],
        };
        let [r2, r3] = match amb {
            Some([w, c]) => [w, c],
            None => [&self.rates[2], &self.rates[3]],
        };
        [r0, r1, r2, r3]
    }

    /// Takes the pair `rates` (from [`Self::rates_for`]) for neurons `first`, `first + 1`,
    /// which were re-anchored in `phases`, so their next event instants are recomputed from
    /// the new anchors. The caller sets [`Self::inputs`].
    #[inline]
    pub fn commit_pair(
        &mut self,
        first: usize,
        rates: &[NeuronRates; 2],
        phases: &[NeuronPhase; 4],
    ) {
        for (k, r) in rates.iter().enumerate() {
            let i = first + k;
            self.rates[i] = *r;
            self.t_event[i] = phase_end(&phases[i], r, self.sensor.v_on, self.sensor.v_off);
        }
    }

    /// Model B, the held temperature of neurons `first`, `first + 1` changed to `t`: their
    /// rates for `t` ([`SensorConstants::update_b`]), their phases re-anchored at `time` with
    /// the voltages `v` there, and their next event instants from the new anchors, as
    /// [`Self::commit_pair`] computes them.
    #[inline(always)]
    pub fn reanchor_b(
        &mut self,
        t: f64,
        first: usize,
        time: f64,
        v: &[f64; 4],
        phases: &mut [NeuronPhase; 4],
    ) {
        self.sensor.update_b(t, first, &mut self.rates);
        for i in first..first + 2 {
            let ph = &mut phases[i];
            ph.t_anchor = time;
            ph.v_anchor = v[i];
            self.t_event[i] =
                phase_end_reanchored(ph, &self.rates[i], self.sensor.v_on, self.sensor.v_off);
        }
    }

    /// Advances the buffers `v` and the filter `v_lp` by `t` under the current switches
    /// ([`closed_form::flow`](super::closed_form::flow), through [`Self::plan`]).
    #[inline(never)]
    pub fn flow(&self, v: &mut [f64; 2], v_lp: &mut f64, t: f64) {
        self.plan.advance(v, v_lp, t);
    }

    /// [`Self::flow`] through the plan's memo of the last two intervals
    /// ([`FlowPlan::advance_memo`]), the same bits: for the flow over a whole communication
    /// step, whose interval repeats from step to step; an interval that ends at an event
    /// takes [`Self::flow`] and leaves the memo alone.
    #[inline(always)]
    pub fn flow_memo(&mut self, v: &mut [f64; 2], v_lp: &mut f64, t: f64) {
        self.plan.advance_memo(v, v_lp, t);
    }

    /// Re-reads buffer j's coefficients from the switches S_b of its warm and cold neuron.
    pub fn update_coef(&mut self, state: &RegulatorState, j: usize) {
        self.coef[j] = self.table[j][switch_index(state.s_b[2 * j], state.s_b[2 * j + 1])];
        self.refresh_plan();
    }

    /// Sets the weight of the feedforward buffer (K, or 0 without feedforward).
    pub fn set_weight_ff(&mut self, w: f64) {
        self.weight[1] = w;
        self.refresh_plan();
    }

    /// Rebuilds [`Self::plan`] from the flow's coefficients.
    fn refresh_plan(&mut self) {
        self.plan = FlowPlan::new(self.coef, self.weight, self.present, self.lp, self.half_va);
    }
}

/// Charge currents `[warm, cold]` of the two neurons sensing temperature `t` (degC): eqs.
/// gate1/gate2 (or gate3/gate4) and ifet, exactly as [`circuit::charge_currents`] composes
/// them. [`SensorConstants::rates`] repeats its operations with the parameter-only parts
/// cached (a test compares the two bit for bit).
pub fn sensor_currents(p: &RegulatorParams, t: f64) -> [f64; 2] {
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

/// What the engine's event-rate check (`check_event_rate` in the parent module) needs of a
/// set of rates to pass most advances without its divisions: the shortest inter-event
/// interval and the shortest cycle of the present neurons (NaN if any is NaN), and the two
/// limits [`Self::admits`] compares with, computed from them once. Computed when the rates
/// change, kept in [`Derived`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateBounds {
    min_interval: f64,
    min_cycle: f64,
    /// `min_interval 2^51` if `min_interval > 0`, otherwise NaN (never admits).
    time_limit: f64,
    /// `1e6 min_cycle`.
    span_limit: f64,
}

impl RateBounds {
    /// Bounds that admit nothing (NaN), for rates whose bounds were not computed.
    pub const NONE: Self = Self {
        min_interval: f64::NAN,
        min_cycle: f64::NAN,
        time_limit: f64::NAN,
        span_limit: f64::NAN,
    };

    pub fn new(p: &RegulatorParams, model: SpikeModel, rates: [&NeuronRates; 4]) -> Self {
        // Takes a NaN in and keeps it (`x < NaN` is false).
        let nan_min = |min: f64, x: f64| if x < min || x.is_nan() { x } else { min };
        let (mut min_interval, mut min_cycle) = (f64::INFINITY, f64::INFINITY);
        for i in (0..4).filter(|&i| neuron_present(p, i)) {
            let r = rates[i];
            let (interval, cycle) = match model {
                SpikeModel::B => (r.charge_from_off, r.charge_from_off),
                SpikeModel::A => (
                    r.charge_from_off.min(r.discharge_from_on),
                    r.charge_from_off + r.discharge_from_on,
                ),
            };
            min_interval = nan_min(min_interval, interval);
            min_cycle = nan_min(min_cycle, cycle);
        }
        Self::from_minima(min_interval, min_cycle)
    }

    /// The bounds of a shortest interval and a shortest cycle.
    pub fn from_minima(min_interval: f64, min_cycle: f64) -> Self {
        const TWO_51: f64 = (1u64 << 51) as f64;
        Self {
            min_interval,
            min_cycle,
            time_limit: if min_interval > 0.0 {
                min_interval * TWO_51
            } else {
                f64::NAN
            },
            span_limit: 1e6 * min_cycle,
        }
    }

    /// Whether the event-rate check certainly passes on `[time, t_end]`, decided with two
    /// comparisons against the precomputed limits (false: it must run in full, and decides).
    /// - Time moves: for `m >= 0` and `0 < x`, `x 2^51 >= m` gives `x >= 2 ulp(m)` (an ulp of
    ///   a normal m is at most `m 2^-52`; for a subnormal m any positive x is at least one
    ///   ulp), so `m + x` rounds above m; `x 2^51` is exact or overflows to infinity.
    /// - Few events: with `t_end - time <= 1e6` shortest cycles each of at most four neurons
    ///   counts at most `4 (1 + 1e6)` jumps, far below `MAX_EVENTS_PER_ADVANCE` (1e8).
    ///
    /// `m = max(|time|, |t_end|)` is taken with one comparison (one `maxsd`): a NaN `time`
    /// gives a NaN m, which admits nothing, where `f64::max` would ignore it (both are
    /// sound; a NaN `t_end` fails the second test).
    #[inline]
    pub fn admits(&self, time: f64, t_end: f64) -> bool {
        let (a, b) = (t_end.abs(), time.abs());
        let m = if a > b { a } else { b };
        m <= self.time_limit && t_end - time <= self.span_limit
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bits of every rate.
    fn bits(r: &NeuronRates) -> [u64; 5] {
        [
            r.slope,
            r.charge_from_off,
            r.v_inf,
            r.tau,
            r.discharge_from_on,
        ]
        .map(f64::to_bits)
    }

    /// The paper's parameters and a set with every resistor, the thermistor, the capacitances
    /// and the thresholds moved, so that no cached value can stand in for another.
    fn paper_and_moved() -> [RegulatorParams; 2] {
        let paper = RegulatorParams::default();
        let mut moved = paper;
        for (n, r) in moved.r.iter_mut().enumerate() {
            *r *= 1.0 + 0.037 * (n as f64 + 1.0);
        }
        moved.thermistor.r25 *= 0.93;
        moved.thermistor.b *= 1.07;
        moved.thermistor.t_ref_c += 1.3;
        moved.c = [1.1e-6, 0.9e-6, 1.3e-6, 0.7e-6];
        moved.v_on *= 1.02;
        moved.v_off *= 0.97;
        moved.v_th *= 1.05;
        moved.kp *= 0.9;
        [paper, moved]
    }

    /// Temperatures from near absolute zero to far above the range, the steps of the ramp
    /// among them.
    fn temperatures() -> Vec<f64> {
        let mut t: Vec<f64> = (0..=2000).map(|k| -60.0 + 0.1 * k as f64).collect();
        t.extend((0..800).map(|k| k as f64 * 0.1 * (80.0 / 800.0)));
        t.extend([
            -273.0,
            -273.15 + 1e-13,
            -200.0,
            0.0,
            -0.0,
            25.0,
            37.0,
            500.0,
            999.0,
            1e30,
        ]);
        t
    }

    /// Model B's in-place update ([`SensorConstants::update_b`]) leaves every field of the
    /// two neurons with the bits of [`SensorConstants::rates`] and the other two untouched,
    /// starting from the rates of another temperature.
    #[test]
    fn the_in_place_update_has_the_bits_of_the_rates() {
        for p in &paper_and_moved() {
            let sensor = SensorConstants::new(p, SpikeModel::B);
            let temps = temperatures();
            for (k, &t) in temps.iter().enumerate() {
                let before = temps[(k * 7 + 3) % temps.len()];
                let [a, b] = sensor.rates(before, 0);
                let [c, d] = sensor.rates(before, 2);
                let mut rates = [a, b, c, d];
                for first in [0, 2] {
                    let untouched = rates[2 - first..4 - first].to_vec();
                    sensor.update_b(t, first, &mut rates);
                    let want = sensor.rates(t, first);
                    for k in 0..2 {
                        assert_eq!(bits(&rates[first + k]), bits(&want[k]), "T = {t}");
                        assert_eq!(bits(&rates[2 - first + k]), bits(&untouched[k]));
                    }
                }
            }
        }
    }

    /// [`SensorConstants::input_bounds`] bounds the charge time of every neuron from below at
    /// every temperature (from just above absolute zero, where the resistance is infinite,
    /// to 1e30 degC), for the paper's parameters, moved ones, ones with a far larger
    /// transistor gain or supply, and ones where the bound is tight (V_th = 20 V against a
    /// 1 mV supply: the overdrive is then close to `A` at every temperature, and the charge
    /// times are about twice the bound, so a bound a few times too large fails); it admits the 1 ms steps of a run of days and the 10 s advances of the
    /// benchmarks, and it is NaN (admits nothing) for model A and for parameters outside
    /// its proof (a zero or infinite constant).
    #[test]
    fn the_input_bounds_hold_at_every_temperature() {
        let [paper, moved] = paper_and_moved();
        let mut strong = moved;
        strong.kp *= 1e6;
        strong.vcc *= 3.0;
        strong.v_th = -strong.v_th;
        let mut tight = paper;
        tight.v_th = 20.0;
        tight.vcc = 1e-3;
        for (p, within) in [(&paper, 1e4), (&moved, 1e4), (&strong, 1e4), (&tight, 2.5)] {
            let sensor = SensorConstants::new(p, SpikeModel::B);
            let bound = sensor.input_bounds();
            assert!(bound.min_interval > 0.0 && bound.min_interval == bound.min_cycle);
            let mut tightest = f64::INFINITY;
            for &t in &temperatures() {
                for first in [0, 2] {
                    for r in sensor.rates(t, first) {
                        assert!(!r.charge_from_off.is_nan(), "T = {t}");
                        assert!(r.charge_from_off >= bound.min_interval, "T = {t}: {r:?}");
                        tightest = tightest.min(r.charge_from_off / bound.min_interval);
                    }
                }
            }
            // Not vacuous: within a few orders of magnitude of the charge times, and for the
            // tight set within a factor 2.5 (the proof's factor 2 and the rounding).
            assert!(tightest < within, "{tightest}");
        }
        let b = SensorConstants::new(&paper, SpikeModel::B).input_bounds();
        assert!(b.admits(1e6, 1e6 + 1e-3), "{b:?}");
        assert!(b.admits(0.0, 10.0), "{b:?}");
        assert!(!b.admits(0.0, 1e12), "{b:?}");
        let nan = |r: RateBounds| r.min_interval.is_nan() && r.min_cycle.is_nan();
        assert!(nan(
            SensorConstants::new(&paper, SpikeModel::A).input_bounds()
        ));
        for broken in [
            |s: &mut SensorConstants| s.b = 0.0,
            |s: &mut SensorConstants| s.r25 = f64::INFINITY,
            |s: &mut SensorConstants| s.half_r1 = 0.0,
            |s: &mut SensorConstants| s.kp = 1e-300,
            |s: &mut SensorConstants| s.c[2] = 0.0,
            |s: &mut SensorConstants| s.vcc = f64::NAN,
            |s: &mut SensorConstants| s.vcc = 1e-200,
            |s: &mut SensorConstants| s.v_th = f64::INFINITY,
            |s: &mut SensorConstants| s.span = -1.0,
        ] {
            let mut s = SensorConstants::new(&paper, SpikeModel::B);
            broken(&mut s);
            assert!(nan(s.input_bounds()), "{s:?}");
        }
    }

    /// [`SensorConstants::rates`] against the uncached path (`circuit`'s thermistor, gates and
    /// MOSFET, then [`NeuronRates::for_model`]) bit for bit: for both models, the paper's
    /// parameters and perturbed ones (every resistor, the thermistor, the capacitances and the
    /// thresholds moved, so no cached value can stand in for another), and temperatures from
    /// near absolute zero to far above the range, the steps of the ramp among them.
    #[test]
    fn cached_rates_are_the_uncached_ones_bit_for_bit() {
        let [paper, moved] = paper_and_moved();
        let temperatures = temperatures();
        for p in [&paper, &moved] {
            for model in [SpikeModel::A, SpikeModel::B] {
                let sensor = SensorConstants::new(p, model);
                for &t in &temperatures {
                    let [warm, cold] = sensor_currents(p, t);
                    for first in [0, 2] {
                        let cached = sensor.rates(t, first);
                        let direct = [
                            NeuronRates::for_model(p, model, first, warm),
                            NeuronRates::for_model(p, model, first + 1, cold),
                        ];
                        for k in 0..2 {
                            assert_eq!(
                                bits(&cached[k]),
                                bits(&direct[k]),
                                "model {model:?}, neuron {}, T = {t}: {:?} against {:?}",
                                first + k + 1,
                                cached[k],
                                direct[k]
                            );
                        }
                    }
                }
            }
        }
    }

    /// The flow's memo dies with its plan: after a switch of model A changes a buffer's rate
    /// ([`Derived::update_coef`]) and after a new K ([`Derived::set_weight_ff`]), a flow over
    /// an interval the memo held before gives the bits of a plan built afresh from the
    /// current coefficients (a memo, or a plan, kept across the change would give the
    /// factors of the old rate); and a clone's memo is its own.
    #[test]
    fn the_flow_memo_dies_with_the_plan() {
        let p = RegulatorParams {
            feedforward: true,
            k: 0.9,
            ..RegulatorParams::default()
        };
        let mut state = RegulatorState::initial(&p);
        let inputs = HeldInputs {
            t_core: 37.0,
            t_amb: 25.0,
        };
        let phases = std::array::from_fn(|i| phase_from_state(&p, SpikeModel::A, &state, i, 0.0));
        let mut d = Derived::new(&p, SpikeModel::A, inputs, &phases, &state);
        let (t1, t2) = (1e-3, 0.001_000_000_000_000_2);
        let (mut v, mut v_lp) = ([1.0, 2.0], 0.5);
        let check = |d: &mut Derived, v: &mut [f64; 2], v_lp: &mut f64, t: f64| {
            let (mut w, mut w_lp) = (*v, *v_lp);
            d.flow_memo(v, v_lp, t);
            FlowPlan::new(d.coef, d.weight, d.present, d.lp, d.half_va)
                .advance(&mut w, &mut w_lp, t);
            assert_eq!(
                [v[0], v[1], *v_lp].map(f64::to_bits),
                [w[0], w[1], w_lp].map(f64::to_bits),
                "t = {t}"
            );
        };
        for t in [t1, t2, t1, t2] {
            check(&mut d, &mut v, &mut v_lp, t);
        }
        let lambda_before = d.coef[0].lambda;
        state.s_b[0] = true;
        d.update_coef(&state, 0);
        assert_ne!(lambda_before, d.coef[0].lambda);
        for t in [t1, t2] {
            check(&mut d, &mut v, &mut v_lp, t);
        }
        d.set_weight_ff(1.7);
        for t in [t2, t1] {
            check(&mut d, &mut v, &mut v_lp, t);
        }
        let mut e = d.clone();
        state.s_b[3] = true;
        e.update_coef(&state, 1);
        for t in [t1, t2] {
            check(&mut e, &mut v, &mut v_lp, t);
            check(&mut d, &mut v, &mut v_lp, t);
        }
    }
}
