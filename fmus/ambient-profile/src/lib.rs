//! `AmbientProfile`: the ambient temperature of a co-simulated system, as a small FMI 2.0
//! Co-Simulation FMU with one output `T_amb` (degC), so that the systems in `systems/` are
//! self-contained and run in any SSP tool: the ambient temperature is a component of the
//! system, not a top-level input that each tool would have to supply in its own way.
//!
//! The profile is chosen by the Integer parameter `mode`:
//!
//! | mode | profile | parameters |
//! |------|---------|------------|
//! | 0 | constant `T_start` | `T_start` |
//! | 1 | ramp: `T_start` until `t_start`, linear to `T_end` at `t_end`, `T_end` after | `T_start`, `T_end`, `t_start`, `t_end` |
//! | 2 | steps: piecewise constant through the points of `table`, right-continuous (the value of point k holds on `[t_k, t_k+1)`), the first value before the first point | `table` |
//! | 3 | table: piecewise linear through the points of `table`, held constant before the first and after the last point | `table` |
//!
//! `table` is a String of `time:value` pairs separated by `;`, times strictly increasing, e.g.
//! `"0:20; 100:30; 200:25"`. After each `fmi2DoStep(t, h)` the output is the profile at
//! `t + h`; during initialization it is the profile at the start time. The paper's `ramp`
//! scenario (section V) is `mode = 1`, `T_start = 0`, `T_end = 80`, `t_start = 0`,
//! `t_end = 800`.
//!
//! Model Exchange ([`me`]): no continuous state; the output is the profile at the importer's
//! time, and the profile's steps and breakpoints are time events (`nextEventTime`).

// The documentation is written for the maintainers too: it links private items, which
// `cargo doc --document-private-items` resolves (a link from public docs to a private
// item is then wanted, not a mistake).
#![allow(rustdoc::private_intra_doc_links)]

mod me;

use fmi2_export::variables::SetResult;
use fmi2_export::{real, DefaultExperiment, Model, ModelExchangeInfo, StepReport, Value, Variable};
use serde::{Deserialize, Serialize};
use thermoreg::params::{show, Range};

pub const MODE_CONSTANT: i32 = 0;
pub const MODE_RAMP: i32 = 1;
pub const MODE_STEPS: i32 = 2;
pub const MODE_TABLE: i32 = 3;

/// Value references, fixed here once.
pub mod vr {
    pub const T_AMB: u32 = 0;
    pub const MODE: u32 = 1;
    pub const T_START: u32 = 2;
    pub const T_END: u32 = 3;
    pub const TIME_START: u32 = 4;
    pub const TIME_END: u32 = 5;
    pub const TABLE: u32 = 6;
}

// The documented ranges, with the physics crate's `Range` (its messages and their wording).

/// `T_start`, `T_end` and the table's values (degC): an ambient temperature is above absolute
/// zero, and 1000 degC is far beyond any ambient of the bodies the paper regulates (its ramp:
/// 0..80 degC, section V); the plants take the same range (ThermalPlant) or a narrower one.
pub const TEMPERATURE: Range = Range::above(
    -273.15,
    1000.0,
    "degC",
    "above absolute zero; the paper's ramp spans 0..80 degC",
);
/// `t_start`, `t_end` and the table's times (s): +-1e12 s (31,700 years) holds any
/// experiment's time axis and keeps `t_end - t_start` and the ramp's interpolation finite (at
/// +-1e308 the difference overflowed and the ramp silently read `T_start` throughout).
pub const TIME: Range = Range::closed(
    -1e12,
    1e12,
    "s",
    "any experiment's time axis; keeps the ramp's interpolation finite",
);

/// A validated profile: what `T_amb(t)` is.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
pub enum Profile {
    Constant(f64),
    Ramp {
        t_start: f64,
        t_end: f64,
        v_start: f64,
        v_end: f64,
    },
    Steps(Vec<(f64, f64)>),
    Table(Vec<(f64, f64)>),
}

/// Parses `"t:value; t:value; ..."`: finite numbers, strictly increasing times, at least one
/// point.
pub fn parse_table(text: &str) -> Result<Vec<(f64, f64)>, String> {
    let mut points: Vec<(f64, f64)> = Vec::new();
    for (k, item) in text
        .split(';')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .enumerate()
    {
        let (t, v) = item
            .split_once(':')
            .ok_or_else(|| format!("table entry {} `{item}` is not `time:value`", k + 1))?;
        let number = |s: &str, what: &str| -> Result<f64, String> {
            let x: f64 = s.trim().parse().map_err(|_| {
                format!(
                    "table entry {} `{item}`: {what} `{}` is not a number",
                    k + 1,
                    s.trim()
                )
            })?;
            if x.is_finite() {
                Ok(x)
            } else {
                Err(format!(
                    "table entry {} `{item}`: {what} is not finite",
                    k + 1
                ))
            }
        };
        let (t, v) = (number(t, "time")?, number(v, "value")?);
        for (what, x, range) in [("time", t, TIME), ("value", v, TEMPERATURE)] {
            if !range.contains(x) {
                return Err(format!(
                    "table entry {} `{item}`: {what} {} is outside the range {} ({})",
                    k + 1,
                    show(x),
                    range.describe(),
                    range.why
                ));
            }
        }
        if let Some(&(t_prev, _)) = points.last() {
            if t <= t_prev {
                return Err(format!(
                    "table entry {} `{item}`: times must increase strictly ({t} after {t_prev})",
                    k + 1
                ));
            }
        }
        points.push((t, v));
    }
    if points.is_empty() {
        return Err("table is empty: give at least one `time:value` pair".into());
    }
    Ok(points)
}

impl Profile {
    /// The value at time `t`. Inline: the step of every communication point reads it.
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        match self {
            Self::Constant(v) => *v,
            Self::Ramp {
                t_start,
                t_end,
                v_start,
                v_end,
            } => {
                if t <= *t_start {
                    *v_start
                } else if t >= *t_end {
                    *v_end
                } else {
                    v_start + (v_end - v_start) * (t - t_start) / (t_end - t_start)
                }
            }
            Self::Steps(points) => {
                // The last point at or before t; the first one before all of them.
                let k = points.partition_point(|&(tk, _)| tk <= t);
                points[k.saturating_sub(1)].1
            }
            Self::Table(points) => {
                let k = points.partition_point(|&(tk, _)| tk <= t);
                if k == 0 {
                    points[0].1
                } else if k == points.len() {
                    points[k - 1].1
                } else {
                    let (t0, v0) = points[k - 1];
                    let (t1, v1) = points[k];
                    v0 + (v1 - v0) * (t - t0) / (t1 - t0)
                }
            }
        }
    }

    /// Breakpoints in `(t0, t1]`: the events of a step, for the `logEvents` category.
    ///
    /// Every step counts them (the glue logs them only with `logEvents` on): a ramp tests first
    /// that the step lies after its start and before its end, the case of most steps, where
    /// neither is inside; a table counts by two binary searches (its times increase
    /// strictly), not by a pass over all its points.
    #[inline]
    pub fn breakpoints_in(&self, t0: f64, t1: f64) -> u64 {
        let inside = |t: f64| t > t0 && t <= t1;
        match self {
            Self::Constant(_) => 0,
            Self::Ramp { t_start, t_end, .. } => {
                if t0 >= *t_start && t1 < *t_end {
                    0
                } else {
                    inside(*t_start) as u64 + inside(*t_end) as u64
                }
            }
            Self::Steps(p) | Self::Table(p) => points_in(p, t0, t1),
        }
    }
}

/// How many of the `points` (times strictly increasing) lie in `(t0, t1]`, by two binary
/// searches; out of line, so that the ramp's test stays small enough to inline.
#[inline(never)]
fn points_in(points: &[(f64, f64)], t0: f64, t1: f64) -> u64 {
    let up_to = |t: f64| points.partition_point(|&(tk, _)| tk <= t);
    up_to(t1).saturating_sub(up_to(t0)) as u64
}

// `clone_from` reuses the points' buffer, so that an in-place state save (`fmi2GetFMUstate`
// into an existing state, an adaptive master's rollback point) allocates nothing once warm.
impl Clone for Profile {
    fn clone(&self) -> Self {
        match self {
            Self::Constant(v) => Self::Constant(*v),
            &Self::Ramp {
                t_start,
                t_end,
                v_start,
                v_end,
            } => Self::Ramp {
                t_start,
                t_end,
                v_start,
                v_end,
            },
            Self::Steps(p) => Self::Steps(p.clone()),
            Self::Table(p) => Self::Table(p.clone()),
        }
    }

    fn clone_from(&mut self, source: &Self) {
        match (self, source) {
            (Self::Steps(to), Self::Steps(from)) | (Self::Table(to), Self::Table(from)) => {
                to.clone_from(from)
            }
            (to, from) => *to = from.clone(),
        }
    }
}

/// Parameters, the validated profile and the current output.
///
/// The output `T_amb` as `fmi2GetReal` reads it is a field of its own, `t_amb_out`, equal at
/// every moment to [`AmbientProfile::output`] of the other fields, so that the read of every
/// communication step is one load ([`Value::output_field`]). The fields it depends on are
/// private and every write of them goes through a method that sets `t_amb_out` after it: the
/// setters of the parameters, fmi2EnterInitializationMode (`start_time`), initialization, the
/// step, and Model Exchange's fmi2SetTime and fmi2NewDiscreteStates; a reset instantiates
/// afresh, a restored FMU state is a clone, and a deserialized one recomputes it
/// ([`Saved`]). The serialized form is the one without it.
#[derive(Debug, Serialize, Deserialize)]
#[serde(from = "Saved")]
pub struct AmbientProfile {
    mode: i32,
    v_start: f64,
    v_end: f64,
    t_start: f64,
    t_end: f64,
    table: String,
    /// The experiment's start time, known from fmi2EnterInitializationMode.
    start_time: f64,
    /// Built at fmi2ExitInitializationMode.
    profile: Option<Profile>,
    /// The profile at the time reached (once built).
    t_amb: f64,
    /// The output: [`Self::output`], kept by every write of the fields above.
    #[serde(skip_serializing)]
    t_amb_out: f64,
}

/// The serialized form of [`AmbientProfile`]: its fields without the derived output, which
/// deserializing computes.
#[derive(Deserialize)]
struct Saved {
    mode: i32,
    v_start: f64,
    v_end: f64,
    t_start: f64,
    t_end: f64,
    table: String,
    start_time: f64,
    profile: Option<Profile>,
    t_amb: f64,
}

impl From<Saved> for AmbientProfile {
    fn from(s: Saved) -> Self {
        let mut m = AmbientProfile {
            mode: s.mode,
            v_start: s.v_start,
            v_end: s.v_end,
            t_start: s.t_start,
            t_end: s.t_end,
            table: s.table,
            start_time: s.start_time,
            profile: s.profile,
            t_amb: s.t_amb,
            t_amb_out: 0.0,
        };
        m.set_output();
        m
    }
}

/// Equal as models: every field, the derived output's bits too, so that a comparison after a
/// restore also catches a stale output.
impl PartialEq for AmbientProfile {
    fn eq(&self, other: &Self) -> bool {
        self.mode == other.mode
            && self.v_start == other.v_start
            && self.v_end == other.v_end
            && self.t_start == other.t_start
            && self.t_end == other.t_end
            && self.table == other.table
            && self.start_time == other.start_time
            && self.profile == other.profile
            && self.t_amb == other.t_amb
            && self.t_amb_out.to_bits() == other.t_amb_out.to_bits()
    }
}

// Written out for `clone_from`: the derived one would allocate the `table` String and the
// profile's points anew on every in-place state save; this one copies into the buffers the
// saved state already has (`String::clone_from` and `Vec::clone_from` reuse their capacity).
impl Clone for AmbientProfile {
    fn clone(&self) -> Self {
        Self {
            mode: self.mode,
            v_start: self.v_start,
            v_end: self.v_end,
            t_start: self.t_start,
            t_end: self.t_end,
            table: self.table.clone(),
            start_time: self.start_time,
            profile: self.profile.clone(),
            t_amb: self.t_amb,
            t_amb_out: self.t_amb_out,
        }
    }

    fn clone_from(&mut self, source: &Self) {
        self.mode = source.mode;
        self.v_start = source.v_start;
        self.v_end = source.v_end;
        self.t_start = source.t_start;
        self.t_end = source.t_end;
        self.table.clone_from(&source.table);
        self.start_time = source.start_time;
        self.profile.clone_from(&source.profile);
        self.t_amb = source.t_amb;
        self.t_amb_out = source.t_amb_out;
    }
}

impl AmbientProfile {
    /// Checks the parameters of the chosen mode and builds the profile.
    pub fn build_profile(&self) -> Result<Profile, String> {
        let temperature = |name, x| TEMPERATURE.check(name, x).map(|()| x);
        let time = |name, x| TIME.check(name, x).map(|()| x);
        match self.mode {
            MODE_CONSTANT => Ok(Profile::Constant(temperature("T_start", self.v_start)?)),
            MODE_RAMP => {
                let p = Profile::Ramp {
                    t_start: time("t_start", self.t_start)?,
                    t_end: time("t_end", self.t_end)?,
                    v_start: temperature("T_start", self.v_start)?,
                    v_end: temperature("T_end", self.v_end)?,
                };
                if self.t_end <= self.t_start {
                    return Err(format!(
                        "invalid parameter `t_end` = {}: a ramp needs t_end > t_start = {}",
                        self.t_end, self.t_start
                    ));
                }
                Ok(p)
            }
            MODE_STEPS => Ok(Profile::Steps(
                parse_table(&self.table).map_err(|e| format!("parameter `table`: {e}"))?,
            )),
            MODE_TABLE => Ok(Profile::Table(
                parse_table(&self.table).map_err(|e| format!("parameter `table`: {e}"))?,
            )),
            other => Err(format!(
                "invalid parameter `mode` = {other}: 0 constant, 1 ramp, 2 steps, 3 table"
            )),
        }
    }

    /// The output `T_amb` (degC); during initialization the profile at the start time as the
    /// parameters stand. While they do not form a valid profile (also after a refused
    /// fmi2ExitInitializationMode, where FMI 2.0 allows getters), the start value of a fresh
    /// instance: no output is computed from parameters that failed validation (T_amb read NaN
    /// there).
    pub fn output(&self) -> f64 {
        match &self.profile {
            Some(_) => self.t_amb,
            None => self
                .build_profile()
                .map_or(START_T_AMB, |p| p.value(self.start_time)),
        }
    }

    /// `t_amb_out` from the fields it depends on.
    fn set_output(&mut self) {
        self.t_amb_out = self.output();
    }

    /// The profile at time `t` (once built) and, with it, the output.
    fn set_time_reached(&mut self, t: f64) {
        if let Some(profile) = &self.profile {
            self.t_amb = profile.value(t);
        }
        self.set_output();
    }

    /// A parameter set by `fmi2SetReal`, `fmi2SetInteger` or `fmi2SetString` (any value;
    /// checked at initialization), and with it the output it gives before initialization.
    fn set_parameter(&mut self, write: impl FnOnce(&mut Self)) -> SetResult {
        write(self);
        self.set_output();
        Ok(())
    }

    /// The output `T_amb` as `fmi2GetReal` reads it: [`Self::output`].
    pub fn reported(&self) -> f64 {
        self.t_amb_out
    }

    /// The profile, once built at fmi2ExitInitializationMode.
    pub fn profile(&self) -> Option<&Profile> {
        self.profile.as_ref()
    }
}

/// `T_amb` of a fresh instance, what it reads while the parameters do not form a profile.
const START_T_AMB: f64 = 20.0;

type A = AmbientProfile;

impl Model for AmbientProfile {
    const MODEL_IDENTIFIER: &'static str = "AmbientProfile";
    const DESCRIPTION: &'static str =
        "Ambient temperature profile T_amb(t): constant, ramp, steps or table, set by parameters";
    const DEFAULT_EXPERIMENT: Option<DefaultExperiment> = Some(DefaultExperiment {
        start_time: 0.0,
        stop_time: 800.0,
        step_size: 0.1,
    });
    const DOCUMENTATION_HTML: &'static str = r#"<h2>Profile</h2>
<table>
<tr><th>mode</th><th>T_amb(t)</th></tr>
<tr><td>0</td><td>constant <code>T_start</code></td></tr>
<tr><td>1</td><td>ramp: <code>T_start</code> until <code>t_start</code>, linear to <code>T_end</code> at <code>t_end</code> (t_end &gt; t_start), <code>T_end</code> after</td></tr>
<tr><td>2</td><td>steps: piecewise constant through the points of <code>table</code>; point k's value holds on [t_k, t_k+1); the first value before the first point</td></tr>
<tr><td>3</td><td>table: piecewise linear through the points of <code>table</code>, held constant before the first and after the last point</td></tr>
</table>
<p><code>table</code> is a String of <code>time:value</code> pairs separated by <code>;</code>, with strictly increasing times, e.g. <code>0:20; 100:30; 200:25</code>.
After each <code>fmi2DoStep(t, h)</code> the output is the profile at <code>t + h</code>; during initialization, at the start time.
The <code>ramp</code> scenario of the paper (section V: T_amb rising linearly from 0 to 80 degC over 800 s) is mode 1 with T_start = 0, T_end = 80, t_start = 0, t_end = 800.
Parameters are checked at <code>fmi2ExitInitializationMode</code>: temperatures (T_start, T_end, the table's values) in (-273.15, 1000] degC, times (t_start, t_end, the table's times) in [-1e12, 1e12] s, t_end &gt; t_start for a ramp, a table that parses; a violation is logged, naming the parameter (or table entry), its value and the range, and returns <code>fmi2Error</code>.
Until the parameters form a valid profile, <code>T_amb</code> reads its start value, 20 degC.</p>
"#;

    const VARIABLES: &'static [Variable<Self>] = &[
        Variable::output("T_amb", vr::T_AMB, Value::output_field(real!(A, |m| m.t_amb_out)))
            .unit("degC")
            .describe("Ambient temperature T_amb at the time reached"),
        Variable::parameter(
            "mode",
            vr::MODE,
            Value::Integer {
                get: |m: &A| m.mode,
                set: Some(|m: &mut A, x: i32| m.set_parameter(|m| m.mode = x)),
            },
        )
            .describe("Profile: 0 constant, 1 ramp, 2 steps, 3 table"),
        Variable::parameter("T_start", vr::T_START, Value::real_with_setter(|m: &A| m.v_start, |m: &mut A, x: f64| m.set_parameter(|m| m.v_start = x)))
            .unit("degC")
            .describe("Constant value (mode 0); ramp value up to t_start (mode 1); range (-273.15, 1000] degC"),
        Variable::parameter("T_end", vr::T_END, Value::real_with_setter(|m: &A| m.v_end, |m: &mut A, x: f64| m.set_parameter(|m| m.v_end = x)))
            .unit("degC")
            .describe("Ramp value from t_end on (mode 1); range (-273.15, 1000] degC"),
        Variable::parameter("t_start", vr::TIME_START, Value::real_with_setter(|m: &A| m.t_start, |m: &mut A, x: f64| m.set_parameter(|m| m.t_start = x)))
            .unit("s")
            .describe("Ramp start time (mode 1); range [-1e12, 1e12] s"),
        Variable::parameter("t_end", vr::TIME_END, Value::real_with_setter(|m: &A| m.t_end, |m: &mut A, x: f64| m.set_parameter(|m| m.t_end = x)))
            .unit("s")
            .describe("Ramp end time (mode 1); range [-1e12, 1e12] s"),
        Variable::parameter(
            "table",
            vr::TABLE,
            Value::String {
                get: |m: &A| m.table.as_str(),
                set: Some(|m: &mut A, s: &str| m.set_parameter(|m| m.table = s.to_string())),
            },
        )
        .describe("Points `time:value; time:value; ...` for modes 2 (steps) and 3 (table); times in [-1e12, 1e12] s, values in (-273.15, 1000] degC"),
    ];

    /// No continuous state and no state event: the breakpoints are time events.
    const MODEL_EXCHANGE: Option<ModelExchangeInfo> = Some(ModelExchangeInfo {
        number_of_event_indicators: 0,
    });

    fn instantiate() -> Self {
        Saved {
            mode: MODE_CONSTANT,
            v_start: 20.0,
            v_end: 80.0,
            t_start: 0.0,
            t_end: 800.0,
            table: "0:20".to_string(),
            start_time: 0.0,
            profile: None,
            t_amb: START_T_AMB,
        }
        .into()
    }

    fn enter_initialization_mode(&mut self, start_time: f64) {
        self.start_time = start_time;
        self.set_output();
    }

    fn exit_initialization_mode(&mut self, start_time: f64) -> Result<(), String> {
        let profile = self.build_profile()?;
        self.t_amb = profile.value(start_time);
        self.profile = Some(profile);
        self.set_output();
        Ok(())
    }

    /// A restored state (`fmi2SetFMUstate`, `fmi2DeSerializeFMUstate`) passes the parameters'
    /// checks, and a profile it carries is the one its parameters build: the step counts
    /// events and reads values on the profile alone (a hand-made state with `table = "0:20"`
    /// and other points, or none, would otherwise be stepped on them).
    fn validate(&self, start_time: f64) -> Result<(), String> {
        self.clone().exit_initialization_mode(start_time)?;
        match &self.profile {
            Some(profile) if *profile != self.build_profile()? => Err(
                "the state's profile is not the one its parameters (mode, table, ramp) build"
                    .into(),
            ),
            _ => Ok(()),
        }
    }

    // Inline into fmi2DoStep (as it was before a table's binary searches made it larger): a
    // call of its own costs a frame and the spills around it, more than the ramp's step.
    #[inline]
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepReport, fmi2_export::StepError> {
        let Some(profile) = &self.profile else {
            return Err("the profile is missing (not initialized)".into());
        };
        let t_amb = profile.value(t + h);
        let events = profile.breakpoints_in(t, t + h);
        // The profile is built: the output is the profile's value (`output`).
        self.t_amb = t_amb;
        self.t_amb_out = t_amb;
        Ok(StepReport { events })
    }
}

fmi2_export::export_fmu!(AmbientProfile, ModelExchange);

#[cfg(test)]
mod tests {
    use super::*;

    /// A restored state whose profile is not the one its parameters build is refused by
    /// `validate` (the step would count events and read values on the carried profile);
    /// the built profile, and no profile before initialization, pass.
    #[test]
    fn a_restored_profile_must_be_the_one_its_parameters_build() {
        let mut m = AmbientProfile::instantiate();
        m.mode = MODE_STEPS;
        m.table = "0:20; 5:30".to_string();
        assert_eq!(m.validate(0.0), Ok(()), "no profile yet");
        m.exit_initialization_mode(0.0).unwrap();
        assert_eq!(m.validate(0.0), Ok(()), "the built profile");
        for carried in [
            Profile::Steps(vec![(5.0, 30.0), (1.0, 20.0)]),
            Profile::Steps(vec![]),
            Profile::Table(vec![(0.0, 20.0), (5.0, 30.0)]),
            Profile::Constant(20.0),
        ] {
            let mut tampered = m.clone();
            tampered.profile = Some(carried);
            let refused = tampered.validate(0.0).unwrap_err();
            assert!(refused.contains("profile"), "{refused}");
        }
    }
}
