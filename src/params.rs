//! Every component value of the paper in one validated parameter set.
//!
//! Defaults are Table I of the paper plus the values of section V (`A(V) = 2 V`, `alpha = 2`,
//! `V_on = 7.4`, `V_off = 1`, `Kp = 5e-6`, `V_th = 0.7`) and the thermistor of DESIGN.md 3.1
//! (NTCLE100E3 470 kOhm part, beta model). The parameter set is validated once, by
//! [`RegulatorParams::validate`] / [`PlantParams::validate`]; every engine assumes a validated
//! set.

use serde::{Deserialize, Serialize};

/// A parameter that breaks a rule: names the parameter and the rule.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid parameter `{name}` = {value}: {rule}")]
pub struct ParamError {
    pub name: &'static str,
    pub value: f64,
    pub rule: String,
}

/// degC to kelvin. Temperatures are degC at every interface and kelvin only inside the
/// thermistor's beta model (DESIGN.md 3.1), so this is the crate's one conversion constant.
pub const KELVIN_OFFSET: f64 = 273.15;

/// Whether a finite temperature `t_c` (degC) lies above absolute zero. The one check for both
/// the thermistor's reference temperature ([`RegulatorParams::validate`]) and the engine's
/// inputs: the beta model is finite at or below absolute zero, but meaningless there.
pub fn above_absolute_zero(t_c: f64) -> bool {
    t_c > -KELVIN_OFFSET
}

/// The beta model of an NTC thermistor: `R(T) = R25 * exp(B * (1/T - 1/T_ref))`, T in kelvin.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Thermistor {
    /// Resistance at the reference temperature (Ohm). DESIGN.md 3.1: 470 kOhm.
    pub r25: f64,
    /// Beta constant B25/85 (K). DESIGN.md 3.1: 4570 K.
    pub b: f64,
    /// Reference temperature (degC) at which the resistance is `r25`.
    pub t_ref_c: f64,
}

impl Default for Thermistor {
    fn default() -> Self {
        Self {
            r25: 470e3,
            b: 4570.0,
            t_ref_c: 25.0,
        }
    }
}

/// Which of the paper's two hybrid models the regulator runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
pub enum SpikeModel {
    /// Hybrid model A: spikes as fast continuous discharges through R5 (paper eq. systemA).
    A,
    /// Hybrid model B: instantaneous spikes with the buffer jump ratio (paper eq. systemB).
    #[default]
    B,
}

/// The regulator: neurons, buffers, low-pass filter and amplifier (paper section II, Table I).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RegulatorParams {
    /// Resistances R1..R10 of Table I (Ohm), in the paper's numbering: `r[n - 1]` is R_n. The
    /// physics reads them by name ([`r1`](Self::r1) .. [`r10`](Self::r10)). R6 is listed in
    /// Table I but used by no equation (DESIGN.md 3.4); it is kept, validated, and otherwise
    /// unused, so it has no accessor.
    pub r: [f64; 10],
    /// Neuron capacitances C1..C4 (F). Table I gives C1 and C2; the ambient neurons are
    /// "chosen identically" to their core counterparts (paper IV-B), so C3 = C1, C4 = C2.
    pub c: [f64; 4],
    /// Feedback buffer capacitance C_fb (F).
    pub c_fb: f64,
    /// Feedforward buffer capacitance C_ff (F).
    pub c_ff: f64,
    /// Low-pass filter capacitance C_LP (F).
    pub c_lp: f64,
    /// Supply voltage Vcc (V); also the MOSFET source voltage V_S (paper, after eq. gate4).
    pub vcc: f64,
    /// Buffer upper limit V_A (V); the buffers' neutral position is V_A/2.
    pub v_a: f64,
    /// V_B of Table I (V): used by no equation (DESIGN.md 3.4), kept for completeness.
    pub v_b: f64,
    /// Neuron output switch turns on at V_i >= V_on (V).
    pub v_on: f64,
    /// Neuron output switch turns off at V_i <= V_off (V).
    pub v_off: f64,
    /// MOSFET transconductance Kp (A/V^2), eq. ifet.
    pub kp: f64,
    /// MOSFET threshold voltage V_th (V), eq. ifet.
    pub v_th: f64,
    /// Buffer input-switch threshold (V): S_i,b is on while V_i,out is above it. The paper calls
    /// it V_th too (DESIGN.md 3.3); it must lie below V_off for model B's jump ratio to hold.
    pub v_switch: f64,
    /// The NTC thermistor of all four neurons.
    pub thermistor: Thermistor,
    /// Feedforward gain K in `u = u_fb + K u_ff`.
    pub k: f64,
    /// Whether the ambient neurons 3, 4 and the feedforward buffer are present.
    pub feedforward: bool,
}

impl Default for RegulatorParams {
    fn default() -> Self {
        Self {
            r: [39e3, 100e3, 470e3, 10e3, 1e3, 200e3, 82e3, 1.0, 1e6, 10e6],
            c: [0.047e-6; 4],
            c_fb: 0.047e-6,
            c_ff: 0.047e-6,
            c_lp: 0.47e-6,
            vcc: 10.0,
            v_a: 2.0,
            v_b: 1.0,
            v_on: 7.4,
            v_off: 1.0,
            kp: 5e-6,
            v_th: 0.7,
            v_switch: 0.7,
            thermistor: Thermistor::default(),
            k: 0.0,
            feedforward: false,
        }
    }
}

/// The thermal plant, eq. 1: `dT/dt = alpha (T_amb - T) - A(V_out)`, `A(V) = gain V`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantParams {
    /// Heat exchange with the surroundings alpha (1/s).
    pub alpha: f64,
    /// Actuator gain (K/(s V)): A(V_out) = gain * V_out.
    pub gain: f64,
}

impl Default for PlantParams {
    fn default() -> Self {
        Self {
            alpha: 2.0,
            gain: 2.0,
        }
    }
}

const R_NAMES: [&str; 10] = ["R1", "R2", "R3", "R4", "R5", "R6", "R7", "R8", "R9", "R10"];
const C_NAMES: [&str; 4] = ["C1", "C2", "C3", "C4"];

fn finite(name: &'static str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ParamError {
            name,
            value,
            rule: "must be finite".into(),
        })
    }
}

fn positive(name: &'static str, value: f64) -> Result<(), ParamError> {
    finite(name, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(ParamError {
            name,
            value,
            rule: "must be positive".into(),
        })
    }
}

/// Table I's resistors by name, so that the physics reads as the paper's equations
/// (`1 + R4/R5`, not `1 + r[3]/r[4]`).
impl RegulatorParams {
    /// R1: gate divider of the warm neurons, eqs. gate1 / gate3.
    #[inline]
    pub const fn r1(&self) -> f64 {
        self.r[0]
    }
    /// R2: in the gate dividers of all four neurons, eqs. gate1..gate4.
    #[inline]
    pub const fn r2(&self) -> f64 {
        self.r[1]
    }
    /// R3: gate divider of the warm neurons, eqs. gate1 / gate3.
    #[inline]
    pub const fn r3(&self) -> f64 {
        self.r[2]
    }
    /// R4: the buffers' switched path (eqs. bufferfb / bufferff), model B's jump ratio and the
    /// amplifier gain `1 + R4/R5` (eq. vout).
    #[inline]
    pub const fn r4(&self) -> f64 {
        self.r[3]
    }
    /// R5: the neurons' discharge path (eq. neuron), model B's spike duration and the
    /// amplifier gain `1 + R4/R5` (eq. vout).
    #[inline]
    pub const fn r5(&self) -> f64 {
        self.r[4]
    }
    /// R7: gate divider of the cold neurons, eqs. gate2 / gate4.
    #[inline]
    pub const fn r7(&self) -> f64 {
        self.r[6]
    }
    /// R8: in series with the thermistor of the cold neurons, eqs. gate2 / gate4.
    #[inline]
    pub const fn r8(&self) -> f64 {
        self.r[7]
    }
    /// R9: gate divider of the cold neurons (eqs. gate2 / gate4) and the low-pass filter's
    /// input resistor (eq. lowpass).
    #[inline]
    pub const fn r9(&self) -> f64 {
        self.r[8]
    }
    /// R10: the buffers' leak towards V_A/2 (eqs. bufferfb / bufferff) and the low-pass
    /// filter's leak (eq. lowpass).
    #[inline]
    pub const fn r10(&self) -> f64 {
        self.r[9]
    }
    /// R_n in the paper's numbering (1..=10), for callers that change one resistor by number.
    pub fn r_mut(&mut self, n: usize) -> &mut f64 {
        &mut self.r[n - 1]
    }
}

impl RegulatorParams {
    /// Checks every rule once; the engines assume a set that passed.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (name, &value) in R_NAMES.iter().zip(&self.r) {
            positive(name, value)?;
        }
        for (name, &value) in C_NAMES.iter().zip(&self.c) {
            positive(name, value)?;
        }
        positive("C_fb", self.c_fb)?;
        positive("C_ff", self.c_ff)?;
        positive("C_LP", self.c_lp)?;
        positive("Vcc", self.vcc)?;
        positive("V_A", self.v_a)?;
        finite("V_B", self.v_b)?;
        finite("V_on", self.v_on)?;
        positive("V_off", self.v_off)?;
        if self.v_off >= self.v_on {
            return Err(ParamError {
                name: "V_off",
                value: self.v_off,
                rule: format!("must be below V_on = {}", self.v_on),
            });
        }
        positive("Kp", self.kp)?;
        finite("V_th", self.v_th)?;
        finite("V_switch", self.v_switch)?;
        if self.v_switch >= self.v_off {
            return Err(ParamError {
                name: "V_switch",
                value: self.v_switch,
                rule: format!(
                    "the buffer input-switch threshold must lie below V_off = {} (DESIGN.md 3.3)",
                    self.v_off
                ),
            });
        }
        positive("R25", self.thermistor.r25)?;
        positive("B", self.thermistor.b)?;
        finite("T_ref", self.thermistor.t_ref_c)?;
        if !above_absolute_zero(self.thermistor.t_ref_c) {
            return Err(ParamError {
                name: "T_ref",
                value: self.thermistor.t_ref_c,
                rule: "must be above absolute zero (-273.15 degC)".into(),
            });
        }
        finite("K", self.k)?;
        Ok(())
    }
}

impl PlantParams {
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("alpha", self.alpha)?;
        finite("gain", self.gain)?;
        Ok(())
    }
}
