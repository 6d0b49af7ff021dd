//! Every component value of the paper in one validated parameter set.
//!
//! Defaults are Table I of the paper plus the values of section V (`A(V) = 2 V`, `alpha = 2`,
//! `V_on = 7.4`, `V_off = 1`, `Kp = 5e-6`, `V_th = 0.7`) and the thermistor of DESIGN.md 3.1
//! (NTCLE100E3 470 kOhm part, beta model). The parameter set is validated once, by
//! [`RegulatorParams::validate`] / [`PlantParams::validate`]; every engine assumes a validated
//! set.

use serde::{Deserialize, Serialize};

/// A parameter that breaks a rule: names the parameter, its value and the rule (for a range:
/// the range, its unit and why it is there).
#[derive(Debug, Clone, PartialEq)]
pub struct ParamError {
    pub name: &'static str,
    pub value: f64,
    pub rule: String,
}

impl std::fmt::Display for ParamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "invalid parameter `{}` = {}: {}",
            self.name,
            show(self.value),
            self.rule
        )
    }
}

impl std::error::Error for ParamError {}

/// The message, for the FMU crates whose rules return `Result<_, String>` (`?` converts).
impl From<ParamError> for String {
    fn from(e: ParamError) -> Self {
        e.to_string()
    }
}

/// A value as a message shows it: plain decimal from 1e-4 to below 1e6, `1e155` style beyond
/// (Rust's `{}` would print 1e155 with 156 digits).
pub fn show(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e6).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// The next f64 above `x` (`f64::next_up` is newer than the workspace's rust-version), for the
/// edges of a [`Range`].
pub fn next_up(x: f64) -> f64 {
    if x == 0.0 {
        f64::from_bits(1)
    } else if x > 0.0 {
        f64::from_bits(x.to_bits() + 1)
    } else {
        f64::from_bits(x.to_bits() - 1)
    }
}

/// The next f64 below `x`.
pub fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

/// The documented physical range of one parameter or input (outside it a model's
/// results are not meaningful, or not computable in f64, so the value is refused rather than
/// computed with). Every bound carries its reason in `why`, which the refusal message quotes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    pub min: f64,
    /// `min` itself excluded: a quantity that must be positive, a temperature above absolute
    /// zero.
    pub min_open: bool,
    pub max: f64,
    pub unit: &'static str,
    pub why: &'static str,
}

impl Range {
    /// `[min, max]`.
    pub const fn closed(min: f64, max: f64, unit: &'static str, why: &'static str) -> Self {
        Self {
            min,
            min_open: false,
            max,
            unit,
            why,
        }
    }

    /// `(min, max]`.
    pub const fn above(min: f64, max: f64, unit: &'static str, why: &'static str) -> Self {
        Self {
            min,
            min_open: true,
            max,
            unit,
            why,
        }
    }

    /// Whether `x` lies in the range (NaN and the infinities never do).
    pub fn contains(&self, x: f64) -> bool {
        let above_min = if self.min_open {
            x > self.min
        } else {
            x >= self.min
        };
        // NaN fails both comparisons, and with finite ends so do the infinities: the test of
        // `x` itself (an integer classification of its bits) is needed only for a range with
        // an infinite end, and folds away for the constant ranges of the inputs, whose test
        // runs on every communication step.
        above_min
            && x <= self.max
            && ((self.min.is_finite() && self.max.is_finite()) || x.is_finite())
    }

    /// The smallest and the largest value the range admits: its ends, or after an open `min`
    /// the next f64.
    pub fn ends(&self) -> [f64; 2] {
        let low = if self.min_open {
            next_up(self.min)
        } else {
            self.min
        };
        [low, self.max]
    }

    /// The f64s next to the ends outside the range, which it refuses.
    pub fn beyond(&self) -> [f64; 2] {
        let low = if self.min_open {
            self.min
        } else {
            next_down(self.min)
        };
        [low, next_up(self.max)]
    }

    /// `"(0, 20] V"`.
    pub fn describe(&self) -> String {
        let open = if self.min_open { "(" } else { "[" };
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        format!("{open}{}, {}]{unit}", show(self.min), show(self.max))
    }

    /// The rule a value outside the range breaks, for [`ParamError::rule`] and input messages.
    pub fn violation(&self, x: f64) -> Option<String> {
        if self.contains(x) {
            None
        } else if !x.is_finite() {
            Some(format!(
                "must be finite, in {} ({})",
                self.describe(),
                self.why
            ))
        } else {
            Some(format!(
                "outside its range {} ({})",
                self.describe(),
                self.why
            ))
        }
    }

    /// Checks parameter `name`.
    pub fn check(&self, name: &'static str, value: f64) -> Result<(), ParamError> {
        match self.violation(value) {
            None => Ok(()),
            Some(rule) => Err(ParamError { name, value, rule }),
        }
    }

    /// Checks input `name` at a communication step: `input `T_core` = inf is not finite ...`
    /// or `input `T_core` = 1e300 degC is outside its range ...`. Called on every `fmi2DoStep`:
    /// inline, so the common case is the range test alone, with the message out of line.
    #[inline]
    pub fn check_input(&self, name: &str, value: f64) -> Result<(), String> {
        if self.contains(value) {
            Ok(())
        } else {
            Err(self.input_refusal(name, value))
        }
    }

    #[cold]
    #[inline(never)]
    fn input_refusal(&self, name: &str, value: f64) -> String {
        if !value.is_finite() {
            format!(
                "input `{name}` = {} is not finite (range {}: {})",
                show(value),
                self.describe(),
                self.why
            )
        } else {
            format!(
                "input `{name}` = {} {} is outside its range {} ({})",
                show(value),
                self.unit,
                self.describe(),
                self.why
            )
        }
    }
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

// The documented ranges. Each is as wide as the physics allows and as narrow as
// keeps every formula of the circuit meaningful and finite in f64; Table I and section V of the
// paper, the systems in `systems/` and every test lie well inside.

/// R1..R10 and the thermistor's R25 (Ohm).
pub const RESISTANCE: Range = Range::closed(
    1e-3,
    1e12,
    "Ohm",
    "a discrete resistor, from a milliohm shunt to a teraohm part; Table I spans 1 Ohm (R8) to 10 MOhm (R10)",
);
/// C1..C4, C_fb, C_ff, C_LP (F).
pub const CAPACITANCE: Range = Range::closed(
    1e-15,
    10.0,
    "F",
    "a discrete capacitor, from a femtofarad to a 10 F supercapacitor; Table I: 47 nF and 470 nF",
);
/// Vcc (V). Eq. ifet takes the MOSFET's source at V_S = Vcc (DESIGN.md 1) and the paper's
/// MOSFET is the Si7137DP, a 20 V part: beyond its drain-source rating the square law is no
/// model of it (and at Vcc >= 1e155 the square overflowed to a silent V_out = 0).
pub const SUPPLY_VOLTAGE: Range = Range::above(
    0.0,
    20.0,
    "V",
    "the supply of the Si7137DP MOSFET of eq. ifet, a 20 V part; Table I: 10 V",
);
/// V_A, V_on, V_off (V): node voltages of a circuit supplied with at most 20 V.
pub const NODE_VOLTAGE: Range = Range::above(
    0.0,
    20.0,
    "V",
    "a node voltage of the circuit, whose supply is at most 20 V; Table I and section V: V_A = 2, V_on = 7.4, V_off = 1",
);
/// V_B, V_th (V): voltages of either sign within the supply's rating.
pub const SIGNED_VOLTAGE: Range = Range::closed(
    -20.0,
    20.0,
    "V",
    "a voltage of the circuit, whose supply is at most 20 V; section V: V_th = 0.7, Table I: V_B = 1",
);
/// V_switch (V), and below V_off (DESIGN.md 3.3). Above 0 V because a neuron's output is 0 V
/// while its output switch is off (paper section II): a threshold at or below 0 V would keep
/// the buffer's input switch on between spikes, which the buffer equations exclude.
pub const SWITCH_THRESHOLD: Range = Range::above(
    0.0,
    20.0,
    "V",
    "above the 0 V a neuron outputs between spikes, within the 20 V supply; default 0.7",
);
/// Kp (A/V^2). A discrete MOSFET's Kp is below about 100 A/V^2 (section V: 5e-6), but no
/// physical bound is needed for a meaningful result: the exact engine refuses a spike rate it
/// cannot resolve (`EngineError::EventRateTooHigh`, which `tests/exact_engine.rs` provokes with
/// Kp = 1e30). The bound keeps `Kp (V_G - Vcc - V_th)^2 <= 1e30 * 60^2` finite.
pub const TRANSCONDUCTANCE: Range = Range::above(
    0.0,
    1e30,
    "A/V2",
    "positive; the engine refuses spike rates it cannot resolve, the bound keeps I_FET finite; section V: 5e-6",
);
/// B (K). With T and T_ref in [`SENSED_TEMPERATURE`], `B |1/T - 1/T_ref| <= 1e5 * 2.2e-3 = 222`,
/// so `R_NTC = R25 exp(...)` stays finite.
pub const BETA: Range = Range::closed(
    100.0,
    1e5,
    "K",
    "NTC beta constants are a few thousand kelvin (NTCLE100E3 470 kOhm part: 4570 K, DESIGN.md 3.1)",
);
/// T_core, T_amb (the regulator's inputs) and T_ref (degC). The circuit's parts are rated for
/// -55..150 degC (Si7137DP junction) and -40..125 degC (NTCLE100E3); the paper assumes the
/// MOSFETs saturated for 0..100 degC (after eq. gate4). Beyond this the beta model and eq. ifet
/// are extrapolations, and far beyond R_NTC no longer depends on T (T_core = 1e300 degC
/// gave the outputs of 1000 degC).
pub const SENSED_TEMPERATURE: Range = Range::closed(
    -55.0,
    150.0,
    "degC",
    "the rated range of the circuit's MOSFETs (-55..150 degC) and around the thermistor's (-40..125 degC)",
);
/// K (dimensionless, tunable).
pub const FEEDFORWARD_GAIN: Range = Range::closed(
    -100.0,
    100.0,
    "",
    "the paper's tuned K is 0.9 (section V); |K| = 100 weighs the ambient neurons a hundredfold over the core's",
);
/// The plant's alpha (1/s), eq. 1.
pub const HEAT_EXCHANGE_RATE: Range = Range::closed(
    1e-6,
    1e6,
    "1/s",
    "time constants 1/alpha from 1 us to 11.6 days; the paper: 2 1/s",
);
/// The plant's actuator gain (K/(s V)), A(V) = gain V, of either sign.
pub const ACTUATOR_GAIN: Range = Range::closed(
    -1e6,
    1e6,
    "K/(s.V)",
    "A(V) = gain V of a cooler (> 0) or a heater (< 0), as many decades as alpha; the paper: 2",
);
/// The plant's temperatures T_start, T_amb (degC). Eq. 1 is linear and holds for any body
/// above absolute zero; 1000 degC is far above any body the paper regulates (near 40 degC).
pub const PLANT_TEMPERATURE: Range = Range::above(
    -KELVIN_OFFSET,
    1000.0,
    "degC",
    "above absolute zero; eq. 1 models a body regulated near 40 degC (paper section II)",
);
/// The plant's input V_out (V). The regulator's amplifier output `(1 + R4/R5) V_LP` (eq. vout)
/// stays within some ten volts; 1000 V admits other controllers and refuses absurd values.
pub const ACTUATOR_VOLTAGE: Range = Range::closed(
    -1000.0,
    1000.0,
    "V",
    "the regulator's amplifier output (eq. vout) stays within some ten volts",
);

fn below(
    name: &'static str,
    value: f64,
    limit_name: &str,
    limit: f64,
    why: &str,
) -> Result<(), ParamError> {
    if value < limit {
        Ok(())
    } else {
        Err(ParamError {
            name,
            value,
            rule: format!("must be below {limit_name} = {}{why}", show(limit)),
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
    /// Checks every rule once, naming the first parameter that breaks its rule; the engines
    /// assume a set that passed.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (name, &value) in R_NAMES.iter().zip(&self.r) {
            RESISTANCE.check(name, value)?;
        }
        for (name, &value) in C_NAMES.iter().zip(&self.c) {
            CAPACITANCE.check(name, value)?;
        }
        CAPACITANCE.check("C_fb", self.c_fb)?;
        CAPACITANCE.check("C_ff", self.c_ff)?;
        CAPACITANCE.check("C_LP", self.c_lp)?;
        SUPPLY_VOLTAGE.check("Vcc", self.vcc)?;
        NODE_VOLTAGE.check("V_A", self.v_a)?;
        SIGNED_VOLTAGE.check("V_B", self.v_b)?;
        NODE_VOLTAGE.check("V_on", self.v_on)?;
        NODE_VOLTAGE.check("V_off", self.v_off)?;
        below("V_off", self.v_off, "V_on", self.v_on, "")?;
        TRANSCONDUCTANCE.check("Kp", self.kp)?;
        SIGNED_VOLTAGE.check("V_th", self.v_th)?;
        SWITCH_THRESHOLD.check("V_switch", self.v_switch)?;
        below(
            "V_switch",
            self.v_switch,
            "V_off",
            self.v_off,
            " (DESIGN.md 3.3: model B's jump ratio needs the buffer's input switch on for the whole discharge)",
        )?;
        RESISTANCE.check("R25", self.thermistor.r25)?;
        BETA.check("B", self.thermistor.b)?;
        SENSED_TEMPERATURE.check("T_ref", self.thermistor.t_ref_c)?;
        Self::check_k(self.k)?;
        Ok(())
    }

    /// The rule of the feedforward gain K alone: the FMU checks it also when K is tuned
    /// between steps.
    pub fn check_k(k: f64) -> Result<(), ParamError> {
        FEEDFORWARD_GAIN.check("K", k)
    }

    /// The rule of the regulator's inputs `T_core`, `T_amb` at a step (degC): refused outside
    /// [`SENSED_TEMPERATURE`], not clamped, because a clamped temperature would give
    /// silently wrong outputs.
    #[inline]
    pub fn check_input_temperature(name: &str, t_c: f64) -> Result<(), String> {
        SENSED_TEMPERATURE.check_input(name, t_c)
    }
}

impl PlantParams {
    pub fn validate(&self) -> Result<(), ParamError> {
        HEAT_EXCHANGE_RATE.check("alpha", self.alpha)?;
        ACTUATOR_GAIN.check("gain", self.gain)?;
        Ok(())
    }
}
