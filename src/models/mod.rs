//! Hybrid models A and B of the paper (section III), run by the general integrator
//! [`crate::hybrid`]. The physics is that of [`crate::circuit`]; nothing is re-derived here.
//!
//! # Model A (paper eq. systemA): spikes as fast continuous discharges
//! Continuous state `x = (T, V1, V2, V3, V4, V_fb, V_ff, V_LP)` (indices [`T`], [`V`],
//! [`V_FB`], [`V_FF`], [`V_LP`]); discrete state `S = (S_out[4], S_b[4])` ([`Switches`]).
//! Flow map: eq. 1 (or `T' = 0` when the core temperature is held, see [`CoreTemperature`]),
//! eq. neuron with the output switch, eqs. bufferfb/bufferff with the input switches,
//! eq. lowpass driven by `u = u_fb + K u_ff`, `V_out` by eq. vout. Guards, in this order
//! (which is also the order of simultaneous jumps, lowest first):
//! - `k = i` (`i` over the present neurons): `D_i,out`, i.e. `V_i - V_on >= 0` while
//!   `S_i,out = 0`, `V_off - V_i >= 0` while `S_i,out = 1`; the jump toggles `S_i,out`;
//! - `k = n + i`: `D_i,b` with `V_i,out = V_i S_i,out`: `V_i,out - V_switch >= 0` while
//!   `S_i,b = 0`, `V_switch - V_i,out >= 0` while `S_i,b = 1`; the jump toggles `S_i,b`.
//!
//! The paper's `V_th` of `D_i,b` is the separate parameter `v_switch` (DESIGN.md 3.3). Since
//! `V_switch < V_off`, `V_i,out` only crosses it when `S_i,out` toggles: right after `S_i,out`
//! turns on, `V_i,out = V_on > V_switch` and `S_i,b` turns on at the same instant, as a second
//! jump; right after `S_i,out` turns off at `V_off`, `V_i,out = 0` and `S_i,b` turns off at the
//! same instant. A spike of model A is therefore 4 jumps at 2 instants.
//!
//! # Model B (paper eq. systemB): instantaneous spikes
//! State `x` only, all switches off in the flow (`f(x, 0)`). Guard `k = i`: `V_i - V_on >= 0`;
//! jump: `V_i <- V_off` and the neuron's buffer moves by the ratio
//! [`circuit::buffer::jump_ratio`] ([`circuit::buffer::jump_b`]). One spike is one jump.
//! Spikes at exactly the same instant are applied in neuron order (DESIGN.md 3.9).
//!
//! In both models a spike time is the instant `V_i` reaches `V_on`. Without feedforward
//! (`RegulatorParams::feedforward == false`, the K = 0 scenario) neurons 3 and 4 are absent:
//! they have no guards, their voltages stay at their initial value, `u_ff` is reported as 0.
//!
//! # Entry point
//! [`simulate`] runs one model from the initial state of DESIGN.md 4
//! ([`RegulatorState::initial`], shared with the exact engine) and reports samples on a uniform grid and every
//! spike. The systems [`ModelA`] and [`ModelB`] are public for callers that want to drive the
//! [`Integrator`] themselves.

use crate::circuit::{self, buffer_of, WARM};
use crate::hybrid::{self, HybridError, HybridSystem, Integrator, Observer, Segment};
use crate::params::{ParamError, PlantParams, RegulatorParams, SpikeModel};
use crate::state::{RegulatorState, SpikeStats};

/// Index of the core temperature T in the state vector.
pub const T: usize = 0;
/// Indices of V1..V4.
pub const V: [usize; 4] = [1, 2, 3, 4];
pub const V_FB: usize = 5;
pub const V_FF: usize = 6;
pub const V_LP: usize = 7;
/// Dimension of the continuous state (paper: n_x = 8).
pub const NX: usize = 8;

/// How the core temperature T evolves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CoreTemperature {
    /// T is a state driven by the plant, eq. 1, from `T(0) = t0` (degC).
    Plant { t0: f64, plant: PlantParams },
    /// T is held at this value (degC) throughout: the `ubar` scenario and cross-checks with
    /// the exact engine.
    Held(f64),
}

/// Solver options of [`simulate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverOptions {
    /// Relative tolerance of the flow.
    pub rtol: f64,
    /// Absolute tolerance of the flow (V, degC).
    pub atol: f64,
    /// Largest flow step (s).
    pub max_step: f64,
    /// Width of the final bracket around each spike/switch instant (s); see
    /// [`hybrid::Options::event_tol`].
    pub event_tol: f64,
}

impl Default for SolverOptions {
    /// rtol 1e-8, atol 1e-10, max_step 0.1 s, event_tol 1e-14 s. Halving rtol and atol moves
    /// the 1 s means of T in scenario `models` by at most 4e-8 degC (model A) and 2e-9 degC
    /// (model B), six orders below the 0.05 degC of the A-B comparison
    /// (`tests/models_compare.rs`); over the 800 s ramp (model B, K = 0.9) by at most 4e-8
    /// degC.
    fn default() -> Self {
        let h = hybrid::Options::default();
        Self {
            rtol: h.rtol,
            atol: h.atol,
            max_step: h.max_step,
            event_tol: h.event_tol,
        }
    }
}

impl SolverOptions {
    fn to_hybrid(self) -> hybrid::Options {
        hybrid::Options {
            rtol: self.rtol,
            atol: self.atol,
            max_step: self.max_step,
            event_tol: self.event_tol,
            ..hybrid::Options::default()
        }
    }
}

/// One output sample, at `t = k * output_interval` or at the stop time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub t: f64,
    /// Core temperature T (degC).
    pub t_core: f64,
    /// Ambient temperature T_amb (degC).
    pub t_amb: f64,
    /// Neuron capacitor voltages V1..V4 (V).
    pub v: [f64; 4],
    pub v_fb: f64,
    pub v_ff: f64,
    pub v_lp: f64,
    /// `u_fb = V_fb - V_A/2`.
    pub u_fb: f64,
    /// `u_ff = V_ff - V_A/2`; 0 without feedforward.
    pub u_ff: f64,
    /// `u = u_fb + K u_ff`.
    pub u: f64,
    /// `V_out = (1 + R4/R5) V_LP`.
    pub v_out: f64,
    /// Spike frequencies: 1 / the last inter-spike interval (Hz), 0 before two spikes.
    pub f: [f64; 4],
    /// Spikes so far.
    pub spikes: [u64; 4],
}

/// Counts of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RunStats {
    /// Jumps of the hybrid model: model A every switch toggle (4 per spike), model B every
    /// spike.
    pub jumps: u64,
    pub spikes: [u64; 4],
    pub accepted_steps: u64,
    pub rejected_steps: u64,
    /// Distinct instants with one or more jumps (model A: 2 per spike, the instants at which
    /// the discharge starts and ends; model B: one per spike time). In scenario `models` this
    /// gives A 3624 instants (7248 toggles) and B 1821 jumps. The paper's 1405 (A) and 705 (B)
    /// have the ratio 2 of instants to spikes, as if its model A toggled S_out and S_b in one
    /// jump; its absolute counts are about 2.6 times below the spike rates that Table I gives
    /// here (f1 = 31 Hz, f2 = 59 Hz at T = 22.5 degC).
    pub jump_instants: u64,
    /// Evaluations of the flow map.
    pub flow_evals: u64,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error(transparent)]
    Hybrid(#[from] HybridError),
    #[error("invalid argument `{name}` = {value}: {rule}")]
    BadArgument {
        name: &'static str,
        value: f64,
        rule: &'static str,
    },
}

/// The switches of model A: `S = (S_out[4], S_b[4])`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Switches {
    pub s_out: [bool; 4],
    pub s_b: [bool; 4],
}

/// What both models share: parameters, the plant (or none when T is held), T_amb(t), and how
/// many neurons are present (2 without feedforward, 4 with).
#[derive(Clone, Copy)]
pub struct Regulator<'a> {
    pub params: &'a RegulatorParams,
    /// `None`: T is held (its derivative is 0).
    pub plant: Option<PlantParams>,
    pub t_amb: &'a dyn Fn(f64) -> f64,
    neurons: usize,
}

impl<'a> Regulator<'a> {
    /// The parameters are assumed validated.
    pub fn new(
        params: &'a RegulatorParams,
        plant: Option<PlantParams>,
        t_amb: &'a dyn Fn(f64) -> f64,
    ) -> Self {
        Self {
            params,
            plant,
            t_amb,
            neurons: if params.feedforward { 4 } else { 2 },
        }
    }

    /// Number of neurons present: 4 with feedforward, 2 without.
    pub fn neurons(&self) -> usize {
        self.neurons
    }

    /// `(u_fb, u_ff, u)` from the buffer voltages; `u_ff = 0` without feedforward.
    pub fn control(&self, v_fb: f64, v_ff: f64) -> (f64, f64, f64) {
        circuit::control(self.params, v_fb, v_ff)
    }

    /// The flow map `f(x, S)` of the paper.
    #[inline]
    fn flow(&self, t: f64, x: &[f64; NX], s: &Switches) -> [f64; NX] {
        let p = self.params;
        let t_amb = (self.t_amb)(t);
        let i_fet = circuit::charge_currents(p, x[T], t_amb);
        let mut dx = [0.0; NX];
        for i in 0..self.neurons {
            dx[V[i]] = circuit::neuron::dv(p, i, i_fet[i], x[V[i]], s.s_out[i]);
        }
        dx[V_FB] = circuit::buffer::dv(p, 0, x[V_FB], s.s_b[0], s.s_b[1]);
        dx[V_FF] = circuit::buffer::dv(p, 1, x[V_FF], s.s_b[2], s.s_b[3]);
        let (_, _, u) = self.control(x[V_FB], x[V_FF]);
        dx[V_LP] = circuit::lowpass::dv(p, u, x[V_LP]);
        if let Some(plant) = &self.plant {
            dx[T] = circuit::plant::dt(plant, x[T], t_amb, circuit::amplifier::v_out(p, x[V_LP]));
        }
        dx
    }
}

/// Hybrid model A on the general integrator.
#[derive(Clone, Copy)]
pub struct ModelA<'a>(pub Regulator<'a>);

impl HybridSystem<NX> for ModelA<'_> {
    type Discrete = Switches;

    fn flow(&self, t: f64, x: &[f64; NX], s: &Switches) -> [f64; NX] {
        self.0.flow(t, x, s)
    }

    fn guard_count(&self) -> usize {
        2 * self.0.neurons
    }

    fn guard(&self, k: usize, _t: f64, x: &[f64; NX], s: &Switches) -> f64 {
        let p = self.0.params;
        let n = self.0.neurons;
        if k < n {
            let v = x[V[k]];
            if s.s_out[k] {
                p.v_off - v
            } else {
                v - p.v_on
            }
        } else {
            let i = k - n;
            let v_out = if s.s_out[i] { x[V[i]] } else { 0.0 };
            if s.s_b[i] {
                p.v_switch - v_out
            } else {
                v_out - p.v_switch
            }
        }
    }

    fn jump(&self, k: usize, _t: f64, _x: &mut [f64; NX], s: &mut Switches) {
        let n = self.0.neurons;
        if k < n {
            s.s_out[k] = !s.s_out[k];
        } else {
            s.s_b[k - n] = !s.s_b[k - n];
        }
    }
}

/// Hybrid model B on the general integrator.
#[derive(Clone, Copy)]
pub struct ModelB<'a> {
    pub regulator: Regulator<'a>,
    /// Jump ratio `a` of each neuron's spike on its buffer.
    ratio: [f64; 4],
}

impl<'a> ModelB<'a> {
    pub fn new(regulator: Regulator<'a>) -> Self {
        let p = regulator.params;
        let ratio = std::array::from_fn(|i| circuit::buffer::jump_ratio(p, i, buffer_of(i)));
        Self { regulator, ratio }
    }
}

const ALL_OFF: Switches = Switches {
    s_out: [false; 4],
    s_b: [false; 4],
};

impl HybridSystem<NX> for ModelB<'_> {
    type Discrete = ();

    fn flow(&self, t: f64, x: &[f64; NX], _d: &()) -> [f64; NX] {
        self.regulator.flow(t, x, &ALL_OFF)
    }

    fn guard_count(&self) -> usize {
        self.regulator.neurons
    }

    fn guard(&self, k: usize, _t: f64, x: &[f64; NX], _d: &()) -> f64 {
        x[V[k]] - self.regulator.params.v_on
    }

    fn jump(&self, k: usize, _t: f64, x: &mut [f64; NX], _d: &mut ()) {
        let p = self.regulator.params;
        x[V[k]] = p.v_off;
        let b = [V_FB, V_FF][buffer_of(k)];
        x[b] = circuit::buffer::jump_b(p, x[b], self.ratio[k], WARM[k]);
    }
}

/// Which neuron, if any, a jump makes spike.
trait Spiking: HybridSystem<NX> {
    fn spike(&self, guard: usize, before: &Self::Discrete) -> Option<usize>;
}

impl Spiking for ModelA<'_> {
    fn spike(&self, guard: usize, before: &Switches) -> Option<usize> {
        (guard < self.0.neurons && !before.s_out[guard]).then_some(guard)
    }
}

impl Spiking for ModelB<'_> {
    fn spike(&self, guard: usize, _before: &()) -> Option<usize> {
        Some(guard)
    }
}

/// Turns the integrator's flow segments and jumps into samples and spikes.
struct Recorder<'r, 'a, S> {
    system: S,
    regulator: Regulator<'a>,
    dt: f64,
    /// Grid points `k dt` below this are sampled from the flow; the last sample is at `stop`.
    grid_end: f64,
    next_k: u64,
    spikes: SpikeStats,
    on_sample: &'r mut dyn FnMut(&Sample),
    on_spike: &'r mut dyn FnMut(usize, f64),
}

impl<'r, 'a, S> Recorder<'r, 'a, S> {
    fn new(
        system: S,
        regulator: Regulator<'a>,
        stop: f64,
        dt: f64,
        on_sample: &'r mut dyn FnMut(&Sample),
        on_spike: &'r mut dyn FnMut(usize, f64),
    ) -> Self {
        Self {
            system,
            regulator,
            dt,
            // A grid point within a billionth of an interval of `stop` is the stop sample.
            grid_end: stop - 1e-9 * dt,
            next_k: 0,
            spikes: SpikeStats::default(),
            on_sample,
            on_spike,
        }
    }

    fn emit(&mut self, t: f64, x: &[f64; NX]) {
        let r = &self.regulator;
        let (u_fb, u_ff, u) = r.control(x[V_FB], x[V_FF]);
        let sample = Sample {
            t,
            t_core: x[T],
            t_amb: (r.t_amb)(t),
            v: [x[V[0]], x[V[1]], x[V[2]], x[V[3]]],
            v_fb: x[V_FB],
            v_ff: x[V_FF],
            v_lp: x[V_LP],
            u_fb,
            u_ff,
            u,
            v_out: circuit::amplifier::v_out(r.params, x[V_LP]),
            f: std::array::from_fn(|i| self.spikes.frequency(i)),
            spikes: self.spikes.count,
        };
        (self.on_sample)(&sample);
    }
}

impl<S: Spiking> Observer<NX, S::Discrete> for Recorder<'_, '_, S> {
    fn flow(&mut self, segment: &Segment<'_, NX>, _d: &S::Discrete) {
        loop {
            let t = self.next_k as f64 * self.dt;
            if t >= segment.t_end || t >= self.grid_end {
                break;
            }
            self.emit(t, &segment.eval(t));
            self.next_k += 1;
        }
    }

    fn jump(
        &mut self,
        t: f64,
        guard: usize,
        before: (&[f64; NX], &S::Discrete),
        _after: (&[f64; NX], &S::Discrete),
    ) {
        if let Some(i) = self.system.spike(guard, before.1) {
            self.spikes.record(i, t);
            (self.on_spike)(i, t);
        }
    }
}

fn run<S: Spiking + Copy>(
    system: S,
    x0: [f64; NX],
    d0: S::Discrete,
    stop: f64,
    options: &SolverOptions,
    mut recorder: Recorder<'_, '_, S>,
) -> Result<RunStats, SimError> {
    let mut integrator = Integrator::new(system, 0.0, x0, d0, options.to_hybrid())?;
    integrator.advance_to(stop, &mut recorder)?;
    recorder.emit(stop, integrator.state());
    let s = integrator.stats();
    Ok(RunStats {
        jumps: s.jumps,
        spikes: recorder.spikes.count,
        accepted_steps: s.accepted_steps,
        rejected_steps: s.rejected_steps,
        jump_instants: s.jump_instants,
        flow_evals: s.flow_evals,
    })
}

/// Runs hybrid model `model` from t = 0 to `stop` (s).
///
/// - Initial state: DESIGN.md 4 ([`RegulatorState::initial`]); T(0) is `t0` of
///   [`CoreTemperature::Plant`] or the held value.
/// - `t_amb(t)`: the ambient temperature (degC) at time t (s).
/// - `on_sample` is called at `t = k * output_interval` (computed as a product, not
///   accumulated) for every such `t < stop`, then once at `t = stop`, from the dense output. A
///   sample at an instant with jumps shows the state after them.
/// - `on_spike(i, t)` is called for every spike of neuron `i` (0-based), at the instant `V_i`
///   reaches `V_on`, in time order (neuron order for simultaneous spikes).
///
/// Parameters, the plant and the arguments are validated first.
#[allow(clippy::too_many_arguments)]
pub fn simulate(
    model: SpikeModel,
    regulator: &RegulatorParams,
    core: CoreTemperature,
    t_amb: &dyn Fn(f64) -> f64,
    stop: f64,
    output_interval: f64,
    options: &SolverOptions,
    on_sample: &mut dyn FnMut(&Sample),
    on_spike: &mut dyn FnMut(usize, f64),
) -> Result<RunStats, SimError> {
    regulator.validate()?;
    let bad = |name, value, rule| Err(SimError::BadArgument { name, value, rule });
    if !(stop.is_finite() && stop >= 0.0) {
        return bad("stop", stop, "must be finite and non-negative");
    }
    if !(output_interval.is_finite() && output_interval > 0.0) {
        return bad(
            "output_interval",
            output_interval,
            "must be finite and positive",
        );
    }
    let (t0, plant) = match core {
        CoreTemperature::Plant { t0, plant } => {
            plant.validate()?;
            (t0, Some(plant))
        }
        CoreTemperature::Held(t) => (t, None),
    };
    if !t0.is_finite() {
        return bad("T(0)", t0, "must be finite");
    }
    let init = RegulatorState::initial(regulator);
    let x0 = [
        t0, init.v[0], init.v[1], init.v[2], init.v[3], init.v_fb, init.v_ff, init.v_lp,
    ];
    let reg = Regulator::new(regulator, plant, t_amb);
    match model {
        SpikeModel::A => {
            let d0 = Switches {
                s_out: init.s_out,
                s_b: init.s_b,
            };
            let system = ModelA(reg);
            let recorder = Recorder::new(system, reg, stop, output_interval, on_sample, on_spike);
            run(system, x0, d0, stop, options, recorder)
        }
        SpikeModel::B => {
            let system = ModelB::new(reg);
            let recorder = Recorder::new(system, reg, stop, output_interval, on_sample, on_spike);
            run(system, x0, (), stop, options, recorder)
        }
    }
}
