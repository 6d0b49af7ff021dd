//! `PeltierPlant`: a second plant for the spiking regulator, of a different structure than
//! `ThermalPlant`, as an FMI 2.0 Co-Simulation FMU.
//!
//! A core mass cooled or heated by a Peltier module whose hot side sits on a heat sink
//! ([`physics`]: two states, Seebeck, Joule and conduction terms, a current driver with a
//! voltage limit). Interface identical to ThermalPlant's (DESIGN.md 5), so a system file swaps
//! one for the other by changing only the plant component: inputs `V_out` (V), `T_amb` (degC);
//! output `T` (degC). Its own parameters are listed in [`Model::VARIABLES`] below; extra
//! outputs `T_hs` (heat-sink temperature) and `I` (module current).
//!
//! With the inputs held over a communication step the balances are linear, and each step
//! applies their exact solution ([`physics::advance_exact`]): results do not depend on the
//! communication step size beyond rounding.

// The documentation is written for the maintainers too: it links private items, which
// `cargo doc --document-private-items` resolves (a link from public docs to a private
// item is then wanted, not a mistake).
#![allow(rustdoc::private_intra_doc_links)]

//!
//! Model Exchange ([`me`]): the states `T`, `T_hs` with their derivatives `der(T)`, `der(T_hs)`.

mod me;
pub mod physics;

use fmi2_export::{real, DefaultExperiment, Model, ModelExchangeInfo, StepReport, Value, Variable};
use physics::{advance_exact, PeltierParams, PlantState, TEMPERATURE, V_OUT};
use serde::{Deserialize, Serialize};

/// The plant's parameters, inputs and state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PeltierPlant {
    pub params: PeltierParams,
    /// Core temperature at the start time (degC).
    pub t_start: f64,
    /// Heat-sink temperature at the start time (degC).
    pub t_hs_start: f64,
    /// Input: regulator output V_out (V), held over a step.
    pub v_out: f64,
    /// Input: ambient temperature T_amb (degC), held over a step.
    pub t_amb: f64,
    /// State; `None` until initialization is done, while the outputs read the start values.
    pub state: Option<PlantState>,
}

/// Value references, fixed here once.
pub mod vr {
    pub const V_OUT: u32 = 0;
    pub const T_AMB: u32 = 1;
    pub const T: u32 = 2;
    pub const S: u32 = 3;
    pub const R_PE: u32 = 4;
    pub const K_TH: u32 = 5;
    pub const R_EL: u32 = 6;
    pub const V_MAX: u32 = 7;
    pub const C_CORE: u32 = 8;
    pub const ALPHA_AMB: u32 = 9;
    pub const C_HS: u32 = 10;
    pub const G_HS: u32 = 11;
    pub const T_START: u32 = 12;
    pub const T_HS_START: u32 = 13;
    pub const T_HS: u32 = 14;
    pub const I: u32 = 15;
    pub const DER_T: u32 = 16;
    pub const DER_T_HS: u32 = 17;
}

impl PeltierPlant {
    /// Every parameter rule, in one place: [`PeltierParams::validate`] and the start
    /// temperatures' range.
    pub fn validate(&self) -> Result<(), String> {
        self.params.validate()?;
        TEMPERATURE.check("T_start", self.t_start)?;
        TEMPERATURE.check("T_hs_start", self.t_hs_start)?;
        Ok(())
    }

    /// What the outputs are computed from (never from parameters that failed
    /// validation; FMI 2.0 allows getters after a refused fmi2ExitInitializationMode, where
    /// `f64::clamp` panicked with V_max < 0). Once initialized, the validated parameters and
    /// the state; before, the set as it stands if it passes [`Self::validate`], otherwise the
    /// start values, so that the outputs read as those of a fresh instance.
    fn output_basis(&self) -> (PeltierParams, PlantState) {
        if let Some(state) = self.state {
            return (self.params, state);
        }
        let m = if self.validate().is_ok() {
            self.clone()
        } else {
            <Self as Model>::instantiate()
        };
        (
            m.params,
            PlantState {
                t: m.t_start,
                t_hs: m.t_hs_start,
            },
        )
    }

    fn current_state(&self) -> PlantState {
        self.output_basis().1
    }

    /// Output T: core temperature (degC).
    pub fn temperature(&self) -> f64 {
        self.current_state().t
    }

    /// Output T_hs: heat-sink temperature (degC).
    pub fn sink_temperature(&self) -> f64 {
        self.current_state().t_hs
    }

    /// Output I: the module current the driver makes of the present V_out (A).
    pub fn current(&self) -> f64 {
        self.output_basis().0.current(self.v_out)
    }
}

impl Model for PeltierPlant {
    const MODEL_IDENTIFIER: &'static str = "PeltierPlant";
    const DESCRIPTION: &'static str =
        "Core mass with a Peltier module and a heat sink (Seebeck, Joule and conduction terms, current driver with a voltage limit), a drop-in replacement for ThermalPlant; integrated exactly over each step";
    const DEFAULT_EXPERIMENT: Option<DefaultExperiment> = Some(DefaultExperiment {
        start_time: 0.0,
        stop_time: 20.0,
        step_size: 1e-3,
    });
    const DOCUMENTATION_HTML: &'static str = r#"<h2>Model</h2>
<p>A core mass (temperature <code>T</code>) bonded to the cold plate of a Peltier module whose hot plate sits on a heat sink (temperature <code>T_hs</code>).
The regulator's <code>V_out</code> drives the module through a current driver: <code>I = clamp(V_out, -V_max, V_max) / R_el</code>.
Module heat flows (temperatures in kelvin inside the Seebeck terms, <code>T_c = T</code>, <code>T_h = T_hs</code>):</p>
<pre>
Q_c = S I T_c - R_pe I^2 / 2 - K_th (T_h - T_c)    heat drawn from the core
Q_h = S I T_h + R_pe I^2 / 2 - K_th (T_h - T_c)    heat released into the sink
C_core dT/dt    = alpha_amb (T_amb - T)    - Q_c
C_hs   dT_hs/dt = G_hs      (T_amb - T_hs) + Q_h
</pre>
<p>Same sign convention as ThermalPlant: <code>V_out &gt; 0</code> cools the core. With <code>V_out</code> and <code>T_amb</code> held over a step the balances are linear with constant coefficients;
the FMU applies their exact solution (2x2 matrix exponential in closed form), so results do not depend on the step size beyond rounding.</p>
<h2>Defaults</h2>
<p>A 127-couple module (S = 0.05 V/K, R_pe = 2 Ohm, K_th = 0.5 W/K) on a 12 V / 6 A driver (R_el = 2 Ohm). Holding T = 39.8 degC takes V_out = -2.4 V at T_amb = 20 degC
and +3.0 V at 60 degC, inside the regulator's feedback range; the static gain is 7.6 K/V (the paper plant: 1 K/V). The core time constant
C_core / (alpha_amb + K_th) = 7.5 s low-passes the spike-quantization noise of the regulator's V_out.</p>
<p>Every parameter and input has a documented physical range (in its description): S in [0, 1] V/K, R_pe in [1 mOhm, 1 kOhm], K_th in [0, 1000] W/K, R_el in [1 mOhm, 1 MOhm], V_max in (0, 1000] V,
C_core and C_hs in [1 mJ/K, 1 GJ/K], alpha_amb and G_hs in [1 uW/K, 1 MW/K], the temperatures T_start, T_hs_start and T_amb in [-100, 200] degC (where a Bi2Te3 module's S, R_pe and K_th can be taken constant), V_out in [-1000, 1000] V.
Parameters are checked at <code>fmi2ExitInitializationMode</code> (their ranges, then the balances must be stable at the driver's current limit, otherwise the Seebeck term would make the model run away), inputs at <code>fmi2DoStep</code>;
a value outside its range (NaN and the infinities included) is refused with <code>fmi2Error</code> and a message naming the variable, its value and the range, and the state is left unchanged. Inputs are refused, not clamped (V_out beyond V_max but inside its range is limited by the driver, as modelled).
Until the parameters have passed, the outputs read as those of the start values.</p>
"#;

    const VARIABLES: &'static [Variable<Self>] = &[
        Variable::input("V_out", vr::V_OUT, real!(PeltierPlant, |m| m.v_out))
            .unit("V")
            .describe("Regulator output V_out: the driver makes the module current I = clamp(V_out, -V_max, V_max) / R_el of it; range [-1000, 1000] V"),
        Variable::input("T_amb", vr::T_AMB, real!(PeltierPlant, |m| m.t_amb))
            .unit("degC")
            .describe("Ambient temperature T_amb; range [-100, 200] degC"),
        Variable::output("T", vr::T, Value::real(PeltierPlant::temperature))
            .unit("degC")
            .describe("Core temperature T (the module's cold side)")
            .initially_depends_on(&["T_start"]),
        // S, K_th, C_core, alpha_amb, C_hs and G_hs carry their unit in the description only:
        // V/K, W/K and J/K are not among fmi2_export::units::UNITS.
        Variable::parameter("S", vr::S, real!(PeltierPlant, |m| m.params.seebeck))
            .unit("V/K")
            .describe("Seebeck coefficient S of the module, all couples together; range [0, 1] V/K"),
        Variable::parameter("R_pe", vr::R_PE, real!(PeltierPlant, |m| m.params.r_pe))
            .unit("Ohm")
            .describe("Electrical resistance R_pe of the module (Joule term R_pe I^2 / 2 on each side); range [0.001, 1000] Ohm"),
        Variable::parameter("K_th", vr::K_TH, real!(PeltierPlant, |m| m.params.k_th))
            .unit("W/K")
            .describe("Thermal conductance K_th of the module between its plates; range [0, 1000] W/K"),
        Variable::parameter("R_el", vr::R_EL, real!(PeltierPlant, |m| m.params.r_el))
            .unit("Ohm")
            .describe("Transresistance R_el of the current driver: I = clamp(V_out, -V_max, V_max) / R_el; range [0.001, 1e6] Ohm"),
        Variable::parameter("V_max", vr::V_MAX, real!(PeltierPlant, |m| m.params.v_max))
            .unit("V")
            .describe("Voltage limit V_max of the driver input; range (0, 1000] V"),
        Variable::parameter("C_core", vr::C_CORE, real!(PeltierPlant, |m| m.params.c_core))
            .unit("J/K")
            .describe("Heat capacity C_core of the core; range [0.001, 1e9] J/K"),
        Variable::parameter("alpha_amb", vr::ALPHA_AMB, real!(PeltierPlant, |m| m.params.alpha_amb))
            .unit("W/K")
            .describe("Thermal conductance alpha_amb between core and ambient; range [1e-6, 1e6] W/K"),
        Variable::parameter("C_hs", vr::C_HS, real!(PeltierPlant, |m| m.params.c_hs))
            .unit("J/K")
            .describe("Heat capacity C_hs of the heat sink; range [0.001, 1e9] J/K"),
        Variable::parameter("G_hs", vr::G_HS, real!(PeltierPlant, |m| m.params.g_hs))
            .unit("W/K")
            .describe("Thermal conductance G_hs between heat sink and ambient; range [1e-6, 1e6] W/K"),
        Variable::parameter("T_start", vr::T_START, real!(PeltierPlant, |m| m.t_start))
            .unit("degC")
            .describe("Core temperature T at the start time; range [-100, 200] degC"),
        Variable::parameter("T_hs_start", vr::T_HS_START, real!(PeltierPlant, |m| m.t_hs_start))
            .unit("degC")
            .describe("Heat-sink temperature T_hs at the start time; range [-100, 200] degC"),
        Variable::output("T_hs", vr::T_HS, Value::real(PeltierPlant::sink_temperature))
            .unit("degC")
            .describe("Heat-sink temperature T_hs (the module's hot side)")
            .initially_depends_on(&["T_hs_start"]),
        Variable::output("I", vr::I, Value::real(PeltierPlant::current))
            .unit("A")
            .describe("Module current I = clamp(V_out, -V_max, V_max) / R_el (direct feedthrough of V_out)")
            .depends_on(&["V_out"])
            .initially_depends_on(&["V_out", "R_el", "V_max"]),
        Variable::local("der(T)", vr::DER_T, Value::real(PeltierPlant::der_t))
            .unit("K/s")
            .describe("Model Exchange: dT/dt, the core's energy balance")
            .derivative_of("T"),
        Variable::local("der(T_hs)", vr::DER_T_HS, Value::real(PeltierPlant::der_t_hs))
            .unit("K/s")
            .describe("Model Exchange: dT_hs/dt, the heat sink's energy balance")
            .derivative_of("T_hs"),
    ];

    const MODEL_EXCHANGE: Option<ModelExchangeInfo> = Some(ModelExchangeInfo {
        number_of_event_indicators: 0,
    });

    fn instantiate() -> Self {
        Self {
            params: PeltierParams::default(),
            t_start: 25.0,
            t_hs_start: 25.0,
            v_out: 0.0,
            t_amb: 20.0,
            state: None,
        }
    }

    fn exit_initialization_mode(&mut self, _start_time: f64) -> Result<(), String> {
        self.validate()?;
        self.state = Some(PlantState {
            t: self.t_start,
            t_hs: self.t_hs_start,
        });
        Ok(())
    }

    fn do_step(&mut self, _t: f64, h: f64) -> Result<StepReport, fmi2_export::StepError> {
        // Refused, not clamped: an input outside its range is a master's mistake.
        // (V_out beyond +-V_max inside the range is not: the driver limits it, as modelled.)
        V_OUT.check_input("V_out", self.v_out)?;
        TEMPERATURE.check_input("T_amb", self.t_amb)?;
        let next = advance_exact(
            &self.params,
            self.current_state(),
            self.t_amb,
            self.v_out,
            h,
        );
        if !(next.t.is_finite() && next.t_hs.is_finite()) {
            return Err(format!(
                "T, T_hs would become {}, {} (inputs too large for f64)",
                next.t, next.t_hs
            )
            .into());
        }
        self.state = Some(next);
        Ok(StepReport::default())
    }
}

fmi2_export::export_fmu!(PeltierPlant, ModelExchange);
