//! `ThermalPlant`: the plant of the paper as an FMI 2.0 Co-Simulation and Model Exchange FMU.
//!
//! Eq. 1 of the paper, `dT/dt = alpha (T_amb - T) - A(V_out)` with `A(V) = gain V` (the sign of
//! eq. simpleT is a typo, DESIGN.md 3.2). With the inputs `V_out` and `T_amb` held over a
//! communication step the solution is closed form
//! ([`thermoreg::circuit::plant::advance_exact`]), so the result does not depend on how the
//! master cuts time into steps.
//!
//! Interface (DESIGN.md 5): inputs `V_out` (V), `T_amb` (degC); output `T` (degC); parameters
//! `alpha` (1/s), `gain` (K/(s V)), `T_start` (degC). Any other plant FMU with these names can
//! take its place.
//!
//! Model Exchange ([`me`]): the continuous state `T` with its derivative `der(T)`, declared in
//! the same variable table.

// The documentation is written for the maintainers too: it links private items, which
// `cargo doc --document-private-items` resolves (a link from public docs to a private
// item is then wanted, not a mistake).
#![allow(rustdoc::private_intra_doc_links)]

mod me;

use fmi2_export::{real, DefaultExperiment, Model, ModelExchangeInfo, StepReport, Value, Variable};
use serde::{Deserialize, Serialize};
use thermoreg::circuit::plant::{advance_exact_with, StepFactor};
use thermoreg::params::{ACTUATOR_VOLTAGE, PLANT_TEMPERATURE};
use thermoreg::PlantParams;

/// The plant's parameters, inputs and state.
///
/// The output `T` is kept in a field of its own, `t_out`, equal at every moment to
/// [`ThermalPlant::temperature`] of `t` and `t_start` (the only two fields it depends on), so
/// that `fmi2GetReal` of `T`, every communication step, is one load
/// ([`Value::output_field`]). The two are private and every write of them goes through a
/// method that sets `t_out` after it: `T_start`'s setter, initialization, the step and Model
/// Exchange's `fmi2SetContinuousStates`; a reset instantiates afresh, a restored FMU state is
/// a clone, and a deserialized one recomputes it ([`Saved`]). The serialized form is the one
/// without it, so FMU states serialized before read back unchanged.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(from = "Saved")]
pub struct ThermalPlant {
    pub params: PlantParams,
    /// Temperature at the start time (degC), DESIGN.md 4: 25 degC for the `models` scenario.
    t_start: f64,
    /// Input: amplifier output V_out (V), held over a step.
    pub v_out: f64,
    /// Input: ambient temperature T_amb (degC), held over a step.
    pub t_amb: f64,
    /// State: temperature T (degC); `None` until initialization is done, while `T` reads as
    /// `T_start`.
    t: Option<f64>,
    /// The output T: [`Self::temperature`], kept by every write of `t` and `t_start`.
    #[serde(skip_serializing)]
    t_out: f64,
    /// The factor of the exact step for the last `alpha` and `h` (every step of a fixed-step
    /// master has the same): not state, its bits are those of a fresh computation.
    #[serde(skip_serializing)]
    factor: StepFactor,
}

/// The serialized form of [`ThermalPlant`]: its state without the fields derived from it,
/// which deserializing computes.
#[derive(Deserialize)]
struct Saved {
    params: PlantParams,
    t_start: f64,
    v_out: f64,
    t_amb: f64,
    t: Option<f64>,
}

impl From<Saved> for ThermalPlant {
    fn from(s: Saved) -> Self {
        let mut plant = ThermalPlant {
            params: s.params,
            t_start: s.t_start,
            v_out: s.v_out,
            t_amb: s.t_amb,
            t: s.t,
            t_out: 0.0,
            factor: StepFactor::default(),
        };
        plant.set_output();
        plant
    }
}

/// Equal as models: the state, and the output `t_out` too, so that a comparison after a
/// restore also catches a stale output; the factor's cache (which only saves work) is left
/// out.
impl PartialEq for ThermalPlant {
    fn eq(&self, other: &Self) -> bool {
        self.params == other.params
            && self.t_start == other.t_start
            && self.v_out == other.v_out
            && self.t_amb == other.t_amb
            && self.t == other.t
            && self.t_out.to_bits() == other.t_out.to_bits()
    }
}

/// Value references, fixed here once.
pub mod vr {
    pub const V_OUT: u32 = 0;
    pub const T_AMB: u32 = 1;
    pub const T: u32 = 2;
    pub const ALPHA: u32 = 3;
    pub const GAIN: u32 = 4;
    pub const T_START: u32 = 5;
    pub const DER_T: u32 = 6;
}

/// The start value of `T_start` (degC), what `T` reads while the set `T_start` is not valid.
const DEFAULT_T_START: f64 = 25.0;

impl ThermalPlant {
    /// The output T (degC): the state once initialized; before, `T_start` if it lies in its
    /// range, otherwise its start value, so that no getter reports a temperature that failed
    /// validation (getters are allowed after a refused
    /// fmi2ExitInitializationMode).
    pub fn temperature(&self) -> f64 {
        match self.t {
            Some(t) => t,
            None if PLANT_TEMPERATURE.contains(self.t_start) => self.t_start,
            None => DEFAULT_T_START,
        }
    }

    /// The state T (degC), `None` before initialization.
    pub fn state(&self) -> Option<f64> {
        self.t
    }

    /// The parameter `T_start` (degC) as set.
    pub fn t_start(&self) -> f64 {
        self.t_start
    }

    /// The output `T` as `fmi2GetReal` reads it: [`Self::temperature`].
    pub fn output(&self) -> f64 {
        self.t_out
    }

    /// Sets the state T and, with it, the output.
    fn set_state(&mut self, t: f64) {
        self.t = Some(t);
        self.set_output();
    }

    /// The parameter `T_start` (any value; checked at initialization) and, with it, the
    /// output it gives before initialization.
    fn set_t_start(&mut self, t_start: f64) -> fmi2_export::variables::SetResult {
        self.t_start = t_start;
        self.set_output();
        Ok(())
    }

    /// `t_out` from the fields it depends on.
    fn set_output(&mut self) {
        self.t_out = self.temperature();
    }
}

impl Model for ThermalPlant {
    const MODEL_IDENTIFIER: &'static str = "ThermalPlant";
    const DESCRIPTION: &'static str =
        "Thermal plant of the spiking temperature regulator (Rosito et al., eq. 1): dT/dt = alpha (T_amb - T) - gain V_out, integrated exactly over each step";
    const DEFAULT_EXPERIMENT: Option<DefaultExperiment> = Some(DefaultExperiment {
        start_time: 0.0,
        stop_time: 20.0,
        step_size: 1e-3,
    });
    const DOCUMENTATION_HTML: &'static str = r#"<h2>Model</h2>
<p>Eq. 1 of Rosito, Petri, Steur, Heemels, <em>Design, Modelling and Analysis of a Bio-inspired Spiking Temperature Regulator</em>:
<code>dT/dt = alpha (T_amb - T) - A(V_out)</code>, <code>A(V) = gain V</code> (paper: alpha = 2 1/s, A(V) = 2 V).
With <code>V_out</code> and <code>T_amb</code> held over a step of length h the FMU applies the exact solution
<code>T(h) = T_eq + (T(0) - T_eq) exp(-alpha h)</code>, <code>T_eq = T_amb - gain V_out / alpha</code>, so results do not depend on the step size.</p>
<h2>Model Exchange</h2>
<p>The same binary is a Model Exchange FMU: one continuous state <code>T</code> with the derivative <code>der(T)</code> = <code>alpha (T_amb - T) - gain V_out</code>, evaluated at the states and inputs the importer sets; no event indicators, no time events. The importer's integrator replaces the exact step, so its tolerance sets the accuracy. A state outside (-273.15, 1000] degC is refused by <code>fmi2SetContinuousStates</code>; the nominal of <code>T</code> is 10 degC.</p>
<h2>Errata applied</h2>
<ul><li>Eq. simpleT of the paper writes <code>-alpha (T_amb - T)</code>; eq. 1 and the error dynamics use <code>+alpha (T_amb - T)</code>, which is what this FMU integrates.</li>
<li>Temperatures are in degC at the interface.</li></ul>
<p>Every parameter and input has a documented physical range (in its description): alpha in [1e-6, 1e6] 1/s, gain in [-1e6, 1e6] K/(s.V), T_start and T_amb in (-273.15, 1000] degC (above absolute zero), V_out in [-1000, 1000] V.
Parameters are checked at <code>fmi2ExitInitializationMode</code>, inputs at <code>fmi2DoStep</code>; a value outside its range (NaN and the infinities included) is refused with <code>fmi2Error</code> and a message naming the variable, its value and the range, and the state is left unchanged. Inputs are refused, not clamped: a clamped input would be a silently wrong result.
Until the parameters have passed, <code>T</code> reads <code>T_start</code> if it is in its range, otherwise its start value 25 degC.</p>
"#;

    const VARIABLES: &'static [Variable<Self>] = &[
        Variable::input("V_out", vr::V_OUT, real!(ThermalPlant, |m| m.v_out))
            .unit("V")
            .describe("Amplifier output voltage V_out driving the actuator A(V_out) = gain V_out; range [-1000, 1000] V"),
        Variable::input("T_amb", vr::T_AMB, real!(ThermalPlant, |m| m.t_amb))
            .unit("degC")
            .describe("Ambient temperature T_amb; range (-273.15, 1000] degC"),
        Variable::output("T", vr::T, Value::output_field(real!(ThermalPlant, |m| m.t_out)))
            .unit("degC")
            .describe("Plant (core) temperature T")
            .initially_depends_on(&["T_start"]),
        Variable::parameter("alpha", vr::ALPHA, real!(ThermalPlant, |m| m.params.alpha))
            .unit("1/s")
            .describe("Heat exchange coefficient alpha with the surroundings; range [1e-6, 1e6] 1/s"),
        Variable::parameter("gain", vr::GAIN, real!(ThermalPlant, |m| m.params.gain))
            .unit("K/(s.V)")
            .describe("Actuator gain: A(V_out) = gain V_out; range [-1e6, 1e6] K/(s.V)"),
        Variable::parameter("T_start", vr::T_START, Value::real_with_setter(ThermalPlant::t_start, ThermalPlant::set_t_start))
            .unit("degC")
            .describe("Temperature T at the start time; range (-273.15, 1000] degC"),
        Variable::local("der(T)", vr::DER_T, Value::real(ThermalPlant::derivative))
            .unit("K/s")
            .describe("Model Exchange: dT/dt = alpha (T_amb - T) - gain V_out (eq. 1)")
            .derivative_of("T"),
    ];

    const MODEL_EXCHANGE: Option<ModelExchangeInfo> = Some(ModelExchangeInfo {
        number_of_event_indicators: 0,
    });

    fn instantiate() -> Self {
        Saved {
            params: PlantParams::default(),
            t_start: DEFAULT_T_START,
            v_out: 0.0,
            t_amb: 20.0,
            t: None,
        }
        .into()
    }

    fn exit_initialization_mode(&mut self, _start_time: f64) -> Result<(), String> {
        self.params.validate().map_err(|e| e.to_string())?;
        PLANT_TEMPERATURE
            .check("T_start", self.t_start)
            .map_err(|e| e.to_string())?;
        self.set_state(self.t_start);
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<StepReport, fmi2_export::StepError> {
        // Refused, not clamped: an input outside its range is a master's mistake, and
        // computing with a clamped value would hide it behind a plausible result. The test
        // of `check_input` here, its message out of line (`refuse_inputs`), so that the step
        // calls nothing.
        if !(ACTUATOR_VOLTAGE.contains(self.v_out) && PLANT_TEMPERATURE.contains(self.t_amb)) {
            return self.refuse_inputs();
        }
        // The output is the temperature (`t_out`); the exact step of eq. 1 with the factor
        // of this alpha and h, computed once for a fixed-step master (its bits are those of
        // `advance_exact`; a new alpha or h computes it out of line and steps again).
        let Some(factor) = self.factor.kept(self.params.alpha, h) else {
            return self.step_with_new_factor(t, h);
        };
        let t1 = advance_exact_with(&self.params, self.t_out, self.t_amb, self.v_out, factor);
        if !t1.is_finite() {
            return not_finite(t1);
        }
        self.set_state(t1);
        Ok(StepReport::default())
    }
}

// The step's ways out other than a step taken, out of line and each the whole result, so that
// the step itself keeps no frame of its own (they are tail calls).
impl ThermalPlant {
    /// Why the step refuses its inputs: `check_input`'s message of the first input outside
    /// its range.
    #[cold]
    #[inline(never)]
    fn refuse_inputs(&self) -> Result<StepReport, fmi2_export::StepError> {
        ACTUATOR_VOLTAGE
            .check_input("V_out", self.v_out)
            .and_then(|()| PLANT_TEMPERATURE.check_input("T_amb", self.t_amb))
            .and(Err("the inputs are outside their ranges".to_string()))
            .map_err(Into::into)
    }

    /// The step with the factor of a new alpha or h (the first step, a changed step size):
    /// computed and kept, then the step.
    #[cold]
    #[inline(never)]
    fn step_with_new_factor(
        &mut self,
        t: f64,
        h: f64,
    ) -> Result<StepReport, fmi2_export::StepError> {
        self.factor.get(self.params.alpha, h);
        self.do_step(t, h)
    }
}

/// A step whose result overflowed.
#[cold]
#[inline(never)]
fn not_finite(t1: f64) -> Result<StepReport, fmi2_export::StepError> {
    Err(format!("T would become {t1} (inputs too large for f64)").into())
}

fmi2_export::export_fmu!(ThermalPlant, ModelExchange);
