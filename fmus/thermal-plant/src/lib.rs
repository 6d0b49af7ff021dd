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
use thermoreg::circuit::plant::advance_exact;
use thermoreg::params::{ACTUATOR_VOLTAGE, PLANT_TEMPERATURE};
use thermoreg::PlantParams;

/// The plant's parameters, inputs and state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ThermalPlant {
    pub params: PlantParams,
    /// Temperature at the start time (degC), DESIGN.md 4: 25 degC for the `models` scenario.
    pub t_start: f64,
    /// Input: amplifier output V_out (V), held over a step.
    pub v_out: f64,
    /// Input: ambient temperature T_amb (degC), held over a step.
    pub t_amb: f64,
    /// State: temperature T (degC); `None` until initialization is done, while `T` reads as
    /// `T_start`.
    pub t: Option<f64>,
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
        Variable::output("T", vr::T, Value::real(ThermalPlant::temperature))
            .unit("degC")
            .describe("Plant (core) temperature T")
            .initially_depends_on(&["T_start"]),
        Variable::parameter("alpha", vr::ALPHA, real!(ThermalPlant, |m| m.params.alpha))
            .unit("1/s")
            .describe("Heat exchange coefficient alpha with the surroundings; range [1e-6, 1e6] 1/s"),
        Variable::parameter("gain", vr::GAIN, real!(ThermalPlant, |m| m.params.gain))
            .unit("K/(s.V)")
            .describe("Actuator gain: A(V_out) = gain V_out; range [-1e6, 1e6] K/(s.V)"),
        Variable::parameter("T_start", vr::T_START, real!(ThermalPlant, |m| m.t_start))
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
        Self {
            params: PlantParams::default(),
            t_start: 25.0,
            v_out: 0.0,
            t_amb: 20.0,
            t: None,
        }
    }

    fn exit_initialization_mode(&mut self, _start_time: f64) -> Result<(), String> {
        self.params.validate().map_err(|e| e.to_string())?;
        PLANT_TEMPERATURE
            .check("T_start", self.t_start)
            .map_err(|e| e.to_string())?;
        self.t = Some(self.t_start);
        Ok(())
    }

    fn do_step(&mut self, _t: f64, h: f64) -> Result<StepReport, fmi2_export::StepError> {
        // Refused, not clamped: an input outside its range is a master's mistake, and
        // computing with a clamped value would hide it behind a plausible result.
        ACTUATOR_VOLTAGE.check_input("V_out", self.v_out)?;
        PLANT_TEMPERATURE.check_input("T_amb", self.t_amb)?;
        let t0 = self.temperature();
        let t1 = advance_exact(&self.params, t0, self.t_amb, self.v_out, h);
        if !t1.is_finite() {
            return Err(format!("T would become {t1} (inputs too large for f64)").into());
        }
        self.t = Some(t1);
        Ok(StepReport::default())
    }
}

fmi2_export::export_fmu!(ThermalPlant, ModelExchange);
