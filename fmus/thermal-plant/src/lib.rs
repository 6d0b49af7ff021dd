//! `ThermalPlant`: the plant of the paper as an FMI 2.0 Co-Simulation FMU.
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

use fmi2_export::{real, DefaultExperiment, Model, StepReport, Value, Variable};
use serde::{Deserialize, Serialize};
use thermoreg::circuit::plant::advance_exact;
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
}

impl ThermalPlant {
    /// The output T (degC).
    pub fn temperature(&self) -> f64 {
        self.t.unwrap_or(self.t_start)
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
<h2>Errata applied</h2>
<ul><li>Eq. simpleT of the paper writes <code>-alpha (T_amb - T)</code>; eq. 1 and the error dynamics use <code>+alpha (T_amb - T)</code>, which is what this FMU integrates.</li>
<li>Temperatures are in degC at the interface.</li></ul>
<p>Parameters are checked at <code>fmi2ExitInitializationMode</code>: alpha finite and positive, gain finite, T_start finite. A non-finite input at <code>fmi2DoStep</code> is refused with <code>fmi2Error</code> and the state is left unchanged.</p>
"#;

    const VARIABLES: &'static [Variable<Self>] = &[
        Variable::input("V_out", vr::V_OUT, real!(ThermalPlant, |m| m.v_out))
            .unit("V")
            .describe("Amplifier output voltage V_out driving the actuator A(V_out) = gain V_out"),
        Variable::input("T_amb", vr::T_AMB, real!(ThermalPlant, |m| m.t_amb))
            .unit("degC")
            .describe("Ambient temperature T_amb"),
        Variable::output("T", vr::T, Value::real(ThermalPlant::temperature))
            .unit("degC")
            .describe("Plant (core) temperature T")
            .initially_depends_on(&["T_start"]),
        Variable::parameter("alpha", vr::ALPHA, real!(ThermalPlant, |m| m.params.alpha))
            .unit("1/s")
            .describe("Heat exchange coefficient alpha with the surroundings"),
        Variable::parameter("gain", vr::GAIN, real!(ThermalPlant, |m| m.params.gain))
            .unit("K/(s.V)")
            .describe("Actuator gain: A(V_out) = gain V_out"),
        Variable::parameter("T_start", vr::T_START, real!(ThermalPlant, |m| m.t_start))
            .unit("degC")
            .describe("Temperature T at the start time"),
    ];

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
        if !self.t_start.is_finite() {
            return Err(format!(
                "invalid parameter `T_start` = {}: must be finite",
                self.t_start
            ));
        }
        self.t = Some(self.t_start);
        Ok(())
    }

    fn do_step(&mut self, _t: f64, h: f64) -> Result<StepReport, fmi2_export::StepError> {
        for (name, value) in [("V_out", self.v_out), ("T_amb", self.t_amb)] {
            if !value.is_finite() {
                return Err(format!("input `{name}` = {value} is not finite").into());
            }
        }
        let t0 = self.temperature();
        let t1 = advance_exact(&self.params, t0, self.t_amb, self.v_out, h);
        if !t1.is_finite() {
            return Err(format!("T would become {t1} (inputs too large for f64)").into());
        }
        self.t = Some(t1);
        Ok(StepReport::default())
    }
}

fmi2_export::export_fmu!(ThermalPlant);
