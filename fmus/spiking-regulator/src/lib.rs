//! `SpikingRegulator`: the regulator of the paper (four integrate-and-fire neurons, feedback
//! and feedforward buffers, low-pass filter, amplifier) as an FMI 2.0 Co-Simulation FMU, and
//! as a Model Exchange FMU of either hybrid model ([`me`]).
//!
//! Inside `fmi2DoStep` it runs [`thermoreg::exact::ExactEngine`]: with the inputs `T_core` and
//! `T_amb` held over the step, every spike is located in closed form, so outputs and spike
//! counters do not depend on how the master cuts time into steps. Hybrid model A or B is chosen
//! by the Integer parameter `model` (0 = A, 1 = B), the feedforward path by the Boolean
//! `feedforward`, its gain by the tunable `K` (DESIGN.md 5).

// The documentation is written for the maintainers too: it links private items, which
// `cargo doc --document-private-items` resolves (a link from public docs to a private
// item is then wanted, not a mistake).
#![allow(rustdoc::private_intra_doc_links)]

mod me;

use fmi2_export::{
    boolean, real, DefaultExperiment, Model, ModelExchangeInfo, StepReport, Value, Variable,
};
use serde::{Deserialize, Serialize};
use thermoreg::circuit::{self, amplifier};
use thermoreg::exact::ExactEngine;
use thermoreg::params::SENSED_TEMPERATURE;
use thermoreg::state::{RegulatorState, SpikeStats};
use thermoreg::{RegulatorParams, SpikeModel};

/// Parameters, inputs and (after initialization) the engine of one regulator instance.
///
/// The output `V_out`, which the master reads every communication step, is kept in a field of
/// its own, `v_out_kept`, equal at every moment to [`SpikingRegulator::v_out`], so that
/// `fmi2GetReal` of it is one load ([`Value::output_field`]). Once the engine exists it is
/// `(1 + R4/R5) V_LP` of the engine's parameters and state, and the engine is private: every
/// write of it goes through a method that sets `v_out_kept` after it (initialization, the
/// step, `K`'s setter, [`SpikingRegulator::set_engine_state`], which Model Exchange's state
/// and event updates use); a reset instantiates afresh, a restored FMU state is a clone, and a
/// deserialized one recomputes it ([`Saved`]; the serialized form is the one without it).
/// Before the engine exists, `v_out` is `(1 + R4/R5) 0` of a parameter set that passed
/// validation (all resistances positive and finite), `+0.0` whatever the parameters are, so
/// the setters of the parameters leave the field as it is (the tests set R4 and R5 there and
/// compare).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(from = "Saved")]
pub struct SpikingRegulator {
    pub params: RegulatorParams,
    /// The `model` parameter: 0 = hybrid model A, 1 = hybrid model B.
    pub model: i32,
    /// Input: core temperature T (degC), sensed by neurons 1, 2.
    pub t_core: f64,
    /// Input: ambient temperature T_amb (degC), sensed by neurons 3, 4.
    pub t_amb: f64,
    /// The exact engine, built at fmi2ExitInitializationMode from the validated parameters.
    engine: Option<ExactEngine>,
    /// Model Exchange only ([`me`]): the importer's time and the spikes its events located.
    #[serde(default)]
    pub me: Option<me::MeRecord>,
    /// The output V_out: [`Self::v_out`], kept by every write of the engine.
    #[serde(skip_serializing)]
    v_out_kept: f64,
}

/// The serialized form of [`SpikingRegulator`]: its fields without the derived output, which
/// deserializing computes.
#[derive(Deserialize)]
struct Saved {
    params: RegulatorParams,
    model: i32,
    t_core: f64,
    t_amb: f64,
    engine: Option<ExactEngine>,
    #[serde(default)]
    me: Option<me::MeRecord>,
}

impl From<Saved> for SpikingRegulator {
    fn from(s: Saved) -> Self {
        let mut m = SpikingRegulator {
            params: s.params,
            model: s.model,
            t_core: s.t_core,
            t_amb: s.t_amb,
            engine: s.engine,
            me: s.me,
            v_out_kept: 0.0,
        };
        m.set_output();
        m
    }
}

/// Value references, fixed here once: inputs 0-1, outputs 2-20, parameters from 100.
pub mod vr {
    pub const T_CORE: u32 = 0;
    pub const T_AMB: u32 = 1;
    pub const V_OUT: u32 = 2;
    pub const U: u32 = 3;
    pub const U_FB: u32 = 4;
    pub const U_FF: u32 = 5;
    pub const V_FB: u32 = 6;
    pub const V_FF: u32 = 7;
    pub const V_LP: u32 = 8;
    /// V1..V4 are `V1 + i`.
    pub const V1: u32 = 9;
    /// f1..f4 are `F1 + i`.
    pub const F1: u32 = 13;
    /// spikes1..spikes4 (Integer) are `SPIKES1 + i`.
    pub const SPIKES1: u32 = 17;
    /// R1..R10 are `R1 + i`.
    pub const R1: u32 = 100;
    /// C1..C4 are `C1 + i`.
    pub const C1: u32 = 110;
    pub const C_FB: u32 = 114;
    pub const C_FF: u32 = 115;
    pub const C_LP: u32 = 116;
    pub const VCC: u32 = 117;
    pub const V_A: u32 = 118;
    pub const V_B: u32 = 119;
    pub const V_ON: u32 = 120;
    pub const V_OFF: u32 = 121;
    pub const KP: u32 = 122;
    pub const V_TH: u32 = 123;
    pub const V_SWITCH: u32 = 124;
    pub const R25: u32 = 125;
    pub const B: u32 = 126;
    pub const T_REF: u32 = 127;
    pub const K: u32 = 128;
    pub const FEEDFORWARD: u32 = 129;
    pub const MODEL: u32 = 130;
    /// Model Exchange: der(V1)..der(V4), der(V_fb), der(V_ff), der(V_LP) are `DER + k`.
    pub const DER: u32 = 200;
}

/// The `model` parameter's values.
pub const MODEL_A: i32 = 0;
pub const MODEL_B: i32 = 1;

fn spike_model(code: i32) -> Result<SpikeModel, String> {
    match code {
        MODEL_A => Ok(SpikeModel::A),
        MODEL_B => Ok(SpikeModel::B),
        other => Err(format!(
            "model = {other}: use 0 for hybrid model A or 1 for hybrid model B"
        )),
    }
}

fn model_code(m: SpikeModel) -> i32 {
    match m {
        SpikeModel::A => MODEL_A,
        SpikeModel::B => MODEL_B,
    }
}

impl SpikingRegulator {
    /// The parameters every output is computed with (no output is computed
    /// with parameters that failed validation). After initialization, the engine's, validated
    /// when it was built (`K`, the one tunable, is checked when it is set). Before, and after a
    /// refused `fmi2ExitInitializationMode` (FMI 2.0 allows getters in the error state), the
    /// set as it stands if it passes [`RegulatorParams::validate`], otherwise the start values:
    /// the outputs then read as those of a freshly instantiated regulator.
    pub fn output_params(&self) -> RegulatorParams {
        match &self.engine {
            Some(e) => *e.params(),
            None if self.params.validate().is_ok() => self.params,
            None => RegulatorParams::default(),
        }
    }

    /// The regulator state: the engine's, or before initialization the initial state of
    /// DESIGN.md 4 for [`Self::output_params`].
    pub fn state(&self) -> RegulatorState {
        match &self.engine {
            Some(e) => *e.state(),
            None => RegulatorState::initial(&self.output_params()),
        }
    }

    /// The spike statistics: under Model Exchange those of the importer's events, otherwise
    /// the engine's.
    fn stats(&self) -> SpikeStats {
        if let Some(stats) = self.me_stats() {
            return stats;
        }
        self.engine.as_ref().map(|e| *e.stats()).unwrap_or_default()
    }

    /// `f(params, state)` with [`Self::output_params`] and [`Self::state`], borrowed from the
    /// engine once it exists: a getter on the stepping path (V_out, every step) then copies
    /// neither the parameter set nor the state.
    #[inline]
    fn view<T>(&self, f: impl FnOnce(&RegulatorParams, &RegulatorState) -> T) -> T {
        match &self.engine {
            Some(e) => f(e.params(), e.state()),
            None => {
                let p = self.output_params();
                f(&p, &RegulatorState::initial(&p))
            }
        }
    }

    /// `(u_fb, u_ff, u)` from the buffer voltages, by the circuit's [`circuit::control`] (the
    /// engine's outputs are the same function), with [`Self::output_params`].
    fn control(&self) -> (f64, f64, f64) {
        self.view(|p, s| circuit::control(p, s.v_fb, s.v_ff))
    }

    /// `u_fb` (V): paper, `u_j = V_j - V_A/2`.
    pub fn u_fb(&self) -> f64 {
        self.control().0
    }

    /// `u_ff` (V); 0 without the feedforward path.
    pub fn u_ff(&self) -> f64 {
        self.control().1
    }

    /// `u = u_fb + K u_ff` (V).
    pub fn u(&self) -> f64 {
        self.control().2
    }

    /// `V_out = (1 + R4/R5) V_LP` (V), eq. vout.
    pub fn v_out(&self) -> f64 {
        self.view(|p, s| amplifier::v_out(p, s.v_lp))
    }

    /// The output `V_out` as `fmi2GetReal` reads it: [`Self::v_out`].
    pub fn reported_v_out(&self) -> f64 {
        self.v_out_kept
    }

    /// `v_out_kept` from the engine (or, before it exists, the parameters).
    fn set_output(&mut self) {
        self.v_out_kept = self.v_out();
    }

    /// The exact engine, once built at fmi2ExitInitializationMode.
    pub fn engine(&self) -> Option<&ExactEngine> {
        self.engine.as_ref()
    }

    /// Sets the engine's time and state ([`ExactEngine::set_state`]; Model Exchange's state
    /// and event updates, a test's made-up state) and, with them, the output. `Err` before
    /// initialization, when there is no engine.
    pub fn set_engine_state(&mut self, t: f64, state: RegulatorState) -> Result<(), String> {
        let Some(engine) = &mut self.engine else {
            return Err("the regulator is not initialized".into());
        };
        engine.set_state(t, state);
        self.set_output();
        Ok(())
    }

    fn v(&self, i: usize) -> f64 {
        self.view(|_, s| s.v[i])
    }

    fn f(&self, i: usize) -> f64 {
        self.stats().frequency(i)
    }

    fn spikes(&self, i: usize) -> i32 {
        i32::try_from(self.stats().count[i]).unwrap_or(i32::MAX)
    }

    /// The input `T_core`. Co-Simulation checks its range at `fmi2DoStep`, with the inputs
    /// of the step; Model Exchange, which has no step, here (me.rs), with the same message.
    fn set_t_core(&mut self, x: f64) -> Result<(), String> {
        if self.in_model_exchange() {
            RegulatorParams::check_input_temperature("T_core", x)?;
        }
        self.t_core = x;
        Ok(())
    }

    /// The input `T_amb`, checked as [`Self::set_t_core`].
    fn set_t_amb(&mut self, x: f64) -> Result<(), String> {
        if self.in_model_exchange() {
            RegulatorParams::check_input_temperature("T_amb", x)?;
        }
        self.t_amb = x;
        Ok(())
    }

    /// `K` is tunable: its range is checked here, between steps, by the rule
    /// [`RegulatorParams::validate`] applies at initialization.
    fn set_k(&mut self, k: f64) -> Result<(), String> {
        RegulatorParams::check_k(k).map_err(|e| e.to_string())?;
        if let Some(e) = &mut self.engine {
            e.set_k(k).map_err(|e| e.to_string())?;
        }
        self.params.k = k;
        // V_out does not depend on K, but every write of the engine keeps the output.
        self.set_output();
        Ok(())
    }
}

const DOC: &str = r#"<h2>Model</h2>
<p>Rosito, Petri, Steur, Heemels, <em>Design, Modelling and Analysis of a Bio-inspired Spiking Temperature Regulator</em>, section II:
four integrate-and-fire neurons charge their capacitors with MOSFET currents <code>I_FET = Kp (V_G - V_S - V_th)^2</code> set by NTC thermistors (neurons 1, 2 sense <code>T_core</code>, neurons 3, 4 sense <code>T_amb</code>; odd ones are warmth-, even ones cold-sensitive).
A neuron spikes when its voltage reaches <code>V_on</code> and discharges through R5 to <code>V_off</code>. Spikes of neurons 1, 2 move the feedback buffer V_fb, those of 3, 4 the feedforward buffer V_ff;
<code>u_j = V_j - V_A/2</code>, <code>u = u_fb + K u_ff</code>; a low-pass filter <code>dV_LP/dt = (u - V_LP)/(C_LP R9) - V_LP/(C_LP R10)</code> and the amplifier <code>V_out = (1 + R4/R5) V_LP</code> give the output.</p>
<p><code>model</code> = 0 runs hybrid model A (spikes as fast continuous discharges, eight switches), 1 runs hybrid model B (instantaneous spikes, buffer jump ratio <code>a = exp(-tau/(C_fb R4))</code>, <code>tau = -C_i R5 ln(V_off/V_on)</code>).
Inside each <code>fmi2DoStep</code> the inputs are held and the exact engine of the <code>thermoreg</code> library advances in closed form, locating every spike exactly: the result does not depend on the communication step size.
Initial state (the paper gives none): <code>V_i = V_off</code>, <code>V_fb = V_ff = V_A/2</code>, <code>V_LP = 0</code>, all switches off. <code>f_i</code> is 1 / (last inter-spike interval of neuron i), 0 until the neuron has spiked twice.</p>
<h2>Errata and choices (DESIGN.md 3)</h2>
<ul>
<li>Thermistor: the paper names the NTCLE100E3 series only; a beta model with <code>R25</code> = 470 kOhm, <code>B</code> = 4570 K at <code>T_ref</code> = 25 degC puts the crossing of V_G1 and V_G2 at 39.83 degC, the paper's T_set = 39.84 degC. All three are parameters.</li>
<li><code>V_th</code> names two things in the paper: the MOSFET threshold (parameter <code>V_th</code>) and the buffer input-switch threshold (parameter <code>V_switch</code>, which must lie below <code>V_off</code> for model B's jump ratio to hold).</li>
<li>Table I lists <code>V_B</code> and <code>R6</code>, which no equation uses; they are parameters and otherwise unused.</li>
<li>The warm neurons use eqs. gate1/gate3 (the text after eq. ifet cites gate1/gate2).</li>
<li>C3 = C1 and C4 = C2 (paper IV-B: the ambient neurons are chosen identically).</li>
<li>The paper's tuned K = 0.9 is not hard-coded: <code>K</code> defaults to 0 and is tunable between steps.</li>
<li>Model B's jump map does not commute: exactly simultaneous spikes are taken in ascending neuron index.</li>
</ul>
<p>Parameters are validated at <code>fmi2ExitInitializationMode</code> with the rules of <code>RegulatorParams::validate</code>: each lies in its documented physical range (given in its description: resistances in [1 mOhm, 1 TOhm], capacitances in [1 fF, 10 F], voltages within the 20 V rating of the Si7137DP MOSFET, B in [100, 100000] K, T_ref in [-55, 150] degC, K in [-100, 100]), <code>V_off &lt; V_on</code> and <code>V_switch &lt; V_off</code>; a violation is logged, naming the parameter, its value and the range, and returns <code>fmi2Error</code>. Until a parameter set has passed, the outputs read as those of the start values. The inputs <code>T_core</code>, <code>T_amb</code> must lie in [-55, 150] degC (the circuit's rated range): a non-finite or out-of-range input at <code>fmi2DoStep</code> returns <code>fmi2Error</code> with a message and leaves the state unchanged (refused, not clamped: a clamped temperature would be a silently wrong result). Under Model Exchange, which has no step, <code>fmi2SetReal</code> refuses such an input with the same message (and <code>fmi2NewDiscreteStates</code> one set before initialization).</p>
<h2>Hybrid models A and B through Model Exchange</h2>
<p>Continuous states <code>V1</code>..<code>V4</code>, <code>V_fb</code>, <code>V_ff</code>, <code>V_LP</code> (T is the input <code>T_core</code>); <code>der(...)</code> is the flow map of the chosen model (model A: with the switches as they stand). Eight event indicators, each minus a guard of the hybrid model, so that it is positive in the flow set and crosses zero exactly where the guard becomes <code>&gt;= 0</code> (FMI 2.0 section 3.1):
<code>z_i</code> (neuron i) is <code>V_on - V_i</code> while the output switch S_i,out is off (model B: always), <code>V_i - V_off</code> while it is on (model A's discharge); <code>z_{4+i}</code> is model A's buffer-switch guard, <code>V_switch - V_i,out</code> while S_i,b is off, <code>V_i,out - V_switch</code> while on (<code>V_i,out = V_i S_i,out</code>), and 1 in model B and for absent neurons.
In <code>fmi2NewDiscreteStates</code> the guard with the lowest index that holds jumps, then all guards are evaluated again, until none holds (the order of DESIGN.md 3.9): model A toggles its switches (a spike is S_out and S_b on at V_on, both off at V_off; the continuous states do not jump, <code>valuesOfContinuousStatesChanged</code> is false), model B resets <code>V_i</code> to <code>V_off</code> and moves its buffer by <code>a</code> (<code>valuesOfContinuousStatesChanged</code> true). The whole iteration runs in one call (<code>newDiscreteStatesNeeded</code> false). The counters <code>spikes1..4</code> and rates <code>f1..4</code> change at those events only. The eight switches are part of every saved or serialized FMU state; a restored state whose switches the models cannot reach (model B with a switch on, S_b different from S_out, an absent neuron's switch on) is refused.</p>
"#;

/// Writes the variable table with each indexed family declared once. Plain rows are
/// `Variable` expressions as they are. A family
/// `family "V" |I, NAME, DESC| { 1 => "doc of V1", 2 => ... } => row` expands `row` once per
/// member `n`, in the order listed, with the constants `I = n - 1` (the 0-based index of the
/// physics and of the value reference), `NAME = "V" n` and `DESC` (the member's description)
/// in scope. Getters stay plain function pointers: `I` is a constant, not a captured variable.
macro_rules! variable_table {
    (@rows [$($row:expr,)*]) => { &[$($row),*] };
    (@rows [$($row:expr,)*]
        family $prefix:literal |$i:ident, $name:ident, $desc:ident| {
            $($n:literal => $d:literal),+ $(,)?
        } => $make:expr
        $(, $($rest:tt)*)?
    ) => {
        variable_table!(@rows [$($row,)* $({
            const $i: usize = $n - 1;
            const $name: &str = concat!($prefix, $n);
            const $desc: &str = $d;
            $make
        },)+] $($($rest)*)?)
    };
    (@rows [$($row:expr,)*] $next:expr $(, $($rest:tt)*)?) => {
        variable_table!(@rows [$($row,)* $next,] $($($rest)*)?)
    };
    ($($body:tt)*) => { variable_table!(@rows [] $($body)*) };
}

type R = SpikingRegulator;

impl Model for SpikingRegulator {
    const MODEL_IDENTIFIER: &'static str = "SpikingRegulator";
    const DESCRIPTION: &'static str =
        "Bio-inspired spiking temperature regulator (Rosito et al.): neurons, buffers, low-pass filter and amplifier, hybrid model A or B, spikes located exactly inside each step";
    const DEFAULT_EXPERIMENT: Option<DefaultExperiment> = Some(DefaultExperiment {
        start_time: 0.0,
        stop_time: 20.0,
        step_size: 1e-3,
    });
    const DOCUMENTATION_HTML: &'static str = DOC;

    const VARIABLES: &'static [Variable<Self>] = variable_table![
        // Inputs.
        Variable::input("T_core", vr::T_CORE, Value::real_checked_in_model_exchange(real!(R, |m| m.t_core), R::set_t_core))
            .unit("degC")
            .describe("Core temperature T sensed by neurons 1 (warm) and 2 (cold); range [-55, 150] degC (the circuit's rated range), outside it fmi2DoStep (Model Exchange: fmi2SetReal) returns fmi2Error"),
        Variable::input("T_amb", vr::T_AMB, Value::real_checked_in_model_exchange(real!(R, |m| m.t_amb), R::set_t_amb))
            .unit("degC")
            .describe("Ambient temperature T_amb sensed by neurons 3 (warm) and 4 (cold); range [-55, 150] degC (the circuit's rated range), outside it fmi2DoStep (Model Exchange: fmi2SetReal) returns fmi2Error"),
        // Outputs: functions of the state only (no direct feedthrough from the inputs).
        Variable::output("V_out", vr::V_OUT, Value::output_field(real!(R, |m| m.v_out_kept)))
            .unit("V")
            .describe("Amplifier output V_out = (1 + R4/R5) V_LP (eq. vout)"),
        Variable::output("u", vr::U, Value::real(R::u)).unit("V").describe("Control signal u = u_fb + K u_ff"),
        Variable::output("u_fb", vr::U_FB, Value::real(R::u_fb)).unit("V").describe("Feedback control u_fb = V_fb - V_A/2"),
        Variable::output("u_ff", vr::U_FF, Value::real(R::u_ff))
            .unit("V")
            .describe("Feedforward control u_ff = V_ff - V_A/2 (0 without feedforward)"),
        Variable::output("V_fb", vr::V_FB, Value::real(|m: &R| m.view(|_, s| s.v_fb))).unit("V").describe("Feedback buffer voltage V_fb"),
        Variable::output("V_ff", vr::V_FF, Value::real(|m: &R| m.view(|_, s| s.v_ff))).unit("V").describe("Feedforward buffer voltage V_ff"),
        Variable::output("V_LP", vr::V_LP, Value::real(|m: &R| m.view(|_, s| s.v_lp))).unit("V").describe("Low-pass filter voltage V_LP"),
        // One row per neuron: V1..V4, f1..f4, spikes1..spikes4.
        family "V" |I, NAME, DESC| {
            1 => "Capacitor voltage of neuron 1 (warm, core)",
            2 => "Capacitor voltage of neuron 2 (cold, core)",
            3 => "Capacitor voltage of neuron 3 (warm, ambient)",
            4 => "Capacitor voltage of neuron 4 (cold, ambient)",
        } => Variable::output(NAME, vr::V1 + I as u32, Value::real(|m: &R| m.v(I))).unit("V").describe(DESC),
        family "f" |I, NAME, DESC| {
            1 => "Spike frequency of neuron 1: 1 / last inter-spike interval",
            2 => "Spike frequency of neuron 2",
            3 => "Spike frequency of neuron 3",
            4 => "Spike frequency of neuron 4",
        } => Variable::output(NAME, vr::F1 + I as u32, Value::real(|m: &R| m.f(I))).discrete().unit("Hz").describe(DESC),
        family "spikes" |I, NAME, DESC| {
            1 => "Number of spikes of neuron 1 so far",
            2 => "Number of spikes of neuron 2 so far",
            3 => "Number of spikes of neuron 3 so far",
            4 => "Number of spikes of neuron 4 so far",
        } => Variable::output(NAME, vr::SPIKES1 + I as u32, Value::integer(|m: &R| m.spikes(I))).describe(DESC),
        // Parameters: Table I of the paper. R_n is `params.r[n - 1]`, C_n is `params.c[n - 1]`.
        family "R" |I, NAME, DESC| {
            1 => "R1 (Table I); range [0.001, 1e12] Ohm",
            2 => "R2 (Table I); range [0.001, 1e12] Ohm",
            3 => "R3 (Table I); range [0.001, 1e12] Ohm",
            4 => "R4 (Table I): buffers, amplifier gain 1 + R4/R5; range [0.001, 1e12] Ohm",
            5 => "R5 (Table I): neuron discharge resistor; range [0.001, 1e12] Ohm",
            6 => "R6 (Table I): used by no equation (DESIGN.md 3.4); range [0.001, 1e12] Ohm",
            7 => "R7 (Table I); range [0.001, 1e12] Ohm",
            8 => "R8 (Table I); range [0.001, 1e12] Ohm",
            9 => "R9 (Table I): low-pass input resistor; range [0.001, 1e12] Ohm",
            10 => "R10 (Table I): low-pass leak resistor; range [0.001, 1e12] Ohm",
        } => Variable::parameter(NAME, vr::R1 + I as u32, real!(R, |m| m.params.r[I])).unit("Ohm").describe(DESC),
        family "C" |I, NAME, DESC| {
            1 => "Capacitance of neuron 1 (Table I); range [1e-15, 10] F",
            2 => "Capacitance of neuron 2 (Table I); range [1e-15, 10] F",
            3 => "Capacitance of neuron 3 (= C1, paper IV-B); range [1e-15, 10] F",
            4 => "Capacitance of neuron 4 (= C2, paper IV-B); range [1e-15, 10] F",
        } => Variable::parameter(NAME, vr::C1 + I as u32, real!(R, |m| m.params.c[I])).unit("F").describe(DESC),
        Variable::parameter("C_fb", vr::C_FB, real!(R, |m| m.params.c_fb)).unit("F").describe("Feedback buffer capacitance; range [1e-15, 10] F"),
        Variable::parameter("C_ff", vr::C_FF, real!(R, |m| m.params.c_ff)).unit("F").describe("Feedforward buffer capacitance; range [1e-15, 10] F"),
        Variable::parameter("C_LP", vr::C_LP, real!(R, |m| m.params.c_lp)).unit("F").describe("Low-pass filter capacitance; range [1e-15, 10] F"),
        Variable::parameter("Vcc", vr::VCC, real!(R, |m| m.params.vcc)).unit("V").describe("Supply voltage, also the MOSFET source voltage V_S; range (0, 20] V (the Si7137DP is a 20 V part)"),
        Variable::parameter("V_A", vr::V_A, real!(R, |m| m.params.v_a)).unit("V").describe("Buffer upper limit; neutral position V_A/2; range (0, 20] V"),
        Variable::parameter("V_B", vr::V_B, real!(R, |m| m.params.v_b)).unit("V").describe("V_B of Table I: used by no equation (DESIGN.md 3.4); range [-20, 20] V"),
        Variable::parameter("V_on", vr::V_ON, real!(R, |m| m.params.v_on)).unit("V").describe("Neuron output switch turns on at V_i >= V_on; range (0, 20] V"),
        Variable::parameter("V_off", vr::V_OFF, real!(R, |m| m.params.v_off)).unit("V").describe("Neuron output switch turns off at V_i <= V_off; range (0, 20] V, below V_on"),
        Variable::parameter("Kp", vr::KP, real!(R, |m| m.params.kp)).unit("A/V2").describe("MOSFET transconductance (eq. ifet); range (0, 1e30] A/V2"),
        Variable::parameter("V_th", vr::V_TH, real!(R, |m| m.params.v_th)).unit("V").describe("MOSFET threshold voltage (eq. ifet); range [-20, 20] V"),
        Variable::parameter("V_switch", vr::V_SWITCH, real!(R, |m| m.params.v_switch))
            .unit("V")
            .describe("Buffer input-switch threshold, below V_off (the paper's second V_th, DESIGN.md 3.3); range (0, 20] V"),
        Variable::parameter("R25", vr::R25, real!(R, |m| m.params.thermistor.r25))
            .unit("Ohm")
            .describe("Thermistor resistance at T_ref (NTCLE100E3 470 kOhm part, DESIGN.md 3.1); range [0.001, 1e12] Ohm"),
        Variable::parameter("B", vr::B, real!(R, |m| m.params.thermistor.b)).unit("K").describe("Thermistor beta constant B25/85; range [100, 100000] K"),
        Variable::parameter("T_ref", vr::T_REF, real!(R, |m| m.params.thermistor.t_ref_c))
            .unit("degC")
            .describe("Thermistor reference temperature; range [-55, 150] degC"),
        Variable::parameter(
            "K",
            vr::K,
            Value::real_with_setter(|m: &R| m.params.k, |m: &mut R, k: f64| m.set_k(k)),
        )
        .tunable()
        .describe("Feedforward gain K in u = u_fb + K u_ff (tunable; the paper's tuned value is 0.9); range [-100, 100]"),
        Variable::parameter("feedforward", vr::FEEDFORWARD, boolean!(R, |m| m.params.feedforward))
            .describe("Whether the ambient neurons 3, 4 and the feedforward buffer are present"),
        Variable::parameter(
            "model",
            vr::MODEL,
            Value::Integer {
                get: |m: &R| m.model,
                set: Some(|m: &mut R, code: i32| {
                    spike_model(code)?;
                    m.model = code;
                    Ok(())
                }),
            },
        )
        .describe("Hybrid model: 0 = model A (continuous discharges), 1 = model B (instantaneous spikes)"),
        // Model Exchange: the derivatives of the continuous states (the flow map, me.rs).
        Variable::local("der(V1)", vr::DER, Value::real(|m: &R| m.derivative(0)))
            .unit("V/s")
            .describe("dV1/dt (eq. neuron)")
            .derivative_of("V1")
            .depends_on(&["T_core", "V1"]),
        Variable::local("der(V2)", vr::DER + 1, Value::real(|m: &R| m.derivative(1)))
            .unit("V/s")
            .describe("dV2/dt (eq. neuron)")
            .derivative_of("V2")
            .depends_on(&["T_core", "V2"]),
        Variable::local("der(V3)", vr::DER + 2, Value::real(|m: &R| m.derivative(2)))
            .unit("V/s")
            .describe("dV3/dt (eq. neuron)")
            .derivative_of("V3")
            .depends_on(&["T_amb", "V3"]),
        Variable::local("der(V4)", vr::DER + 3, Value::real(|m: &R| m.derivative(3)))
            .unit("V/s")
            .describe("dV4/dt (eq. neuron)")
            .derivative_of("V4")
            .depends_on(&["T_amb", "V4"]),
        Variable::local("der(V_fb)", vr::DER + 4, Value::real(|m: &R| m.derivative(4)))
            .unit("V/s")
            .describe("dV_fb/dt (eq. bufferfb)")
            .derivative_of("V_fb")
            .depends_on(&["V_fb"]),
        Variable::local("der(V_ff)", vr::DER + 5, Value::real(|m: &R| m.derivative(5)))
            .unit("V/s")
            .describe("dV_ff/dt (eq. bufferff)")
            .derivative_of("V_ff")
            .depends_on(&["V_ff"]),
        Variable::local("der(V_LP)", vr::DER + 6, Value::real(|m: &R| m.derivative(6)))
            .unit("V/s")
            .describe("dV_LP/dt = (u - V_LP)/(C_LP R9) - V_LP/(C_LP R10)")
            .derivative_of("V_LP")
            .depends_on(&["V_fb", "V_ff", "V_LP"]),
    ];

    /// The jump sets as event indicators: per neuron an output-switch and a buffer-switch
    /// guard (model A), model B using the first four (me.rs).
    const MODEL_EXCHANGE: Option<ModelExchangeInfo> = Some(ModelExchangeInfo {
        number_of_event_indicators: me::EVENT_INDICATORS,
    });

    fn instantiate() -> Self {
        Saved {
            params: RegulatorParams::default(),
            model: model_code(SpikeModel::default()),
            t_core: 25.0,
            t_amb: 20.0,
            engine: None,
            me: None,
        }
        .into()
    }

    fn exit_initialization_mode(&mut self, start_time: f64) -> Result<(), String> {
        let model = spike_model(self.model)?;
        let engine = ExactEngine::new(self.params, model).map_err(|e| e.to_string())?;
        let state = RegulatorState::initial(&self.params);
        self.engine = Some(engine.with_state(start_time, state));
        self.me = None;
        self.set_output();
        Ok(())
    }

    /// Model Exchange has no step to check the inputs at: they are checked now (a value set
    /// during initialization) and, from now on, as they are set (me.rs).
    fn model_exchange_initialized(&mut self, start_time: f64) -> Result<(), String> {
        self.check_inputs()?;
        self.me = Some(me::MeRecord {
            time: start_time,
            ..me::MeRecord::default()
        });
        Ok(())
    }

    /// A restored state: the rules of exit_initialization_mode (run on a copy), and those of
    /// the parameters for the engine's own copy of them.
    fn validate(&self, start_time: f64) -> Result<(), String> {
        self.clone().exit_initialization_mode(start_time)?;
        if let Some(engine) = &self.engine {
            engine
                .params()
                .validate()
                .map_err(|e| format!("engine: {e}"))?;
        }
        self.check_switches()
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<StepReport, fmi2_export::StepError> {
        let Some(engine) = &mut self.engine else {
            return Err(not_initialized());
        };
        // Refused, not clamped: a sensed temperature outside the circuit's rated range
        // is a master's mistake, and a clamped one gives silently wrong outputs (T_core =
        // 1e300 degC read as 1000 degC). The test of `check_input_temperature` here, its
        // message out of line (`refuse_inputs`).
        if !(SENSED_TEMPERATURE.contains(self.t_core) && SENSED_TEMPERATURE.contains(self.t_amb)) {
            return Err(refuse_inputs(self.t_core, self.t_amb));
        }
        // advance_to the master's communication point t + h, so that the engine's clock and
        // the master's cannot drift apart by rounding.
        let events = match engine.advance_to(self.t_core, self.t_amb, t + h) {
            Ok(events) => events,
            Err(e) => return Err(step_error(e)),
        };
        // The output of the engine just advanced: `v_out`'s formula (`view` with the engine).
        self.v_out_kept = amplifier::v_out(engine.params(), engine.state().v_lp);
        Ok(StepReport { events })
    }
}

#[cold]
#[inline(never)]
fn not_initialized() -> fmi2_export::StepError {
    "the engine is missing (not initialized)".into()
}

/// Why the step refuses its inputs: `check_input_temperature`'s message of the first input
/// outside the range.
#[cold]
#[inline(never)]
fn refuse_inputs(t_core: f64, t_amb: f64) -> fmi2_export::StepError {
    let checked = RegulatorParams::check_input_temperature("T_core", t_core)
        .and_then(|()| RegulatorParams::check_input_temperature("T_amb", t_amb));
    match checked {
        Err(reason) => reason.into(),
        Ok(()) => "the inputs are outside their ranges".into(),
    }
}

/// A step the engine refused. More events in (t, t + h] than one call handles (the engine's
/// event cap) is a step a shorter one would manage: fmi2Discard (FMI 2.0 section 4.2.2); every
/// other refusal is fmi2Error.
#[cold]
#[inline(never)]
fn step_error(e: thermoreg::exact::EngineError) -> fmi2_export::StepError {
    match e {
        thermoreg::exact::EngineError::TooManyEvents { .. } => {
            fmi2_export::StepError::Discard(e.to_string())
        }
        _ => fmi2_export::StepError::Error(e.to_string()),
    }
}

fmi2_export::export_fmu!(SpikingRegulator, ModelExchange);
