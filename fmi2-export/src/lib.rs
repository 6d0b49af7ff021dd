//! The FMI 2.0 Co-Simulation and Model Exchange export layer of this project.
//!
//! A model is written in safe Rust: it implements [`Model`] (start values, initialization,
//! one communication step) and lists its variables once in [`Model::VARIABLES`]. A model that
//! also implements [`ModelExchange`] (continuous states, event indicators, the update at an
//! event) and sets [`Model::MODEL_EXCHANGE`] is exported with both interfaces in one binary,
//! `export_fmu!(M, ModelExchange)`. This crate derives the rest from that one table:
//!
//! - [`description::model_description`]: the `modelDescription.xml` text, with a GUID that is
//!   the SHA-256 of the text itself (guid left blank) — [`description::guid`];
//! - [`description::documentation_html`]: `documentation/index.html` of the FMU;
//! - [`export_fmu!`]: every C function a Co-Simulation FMU exports, as `#[no_mangle]` symbols
//!   of the model's `cdylib`, all forwarding to the generic glue of [`ffi`].
//!
//! The glue enforces the FMI 2.0 state machine (a mask of allowed states per function, as the
//! Reference FMUs do), checks every pointer and value reference, logs every refusal through
//! the host's logger naming the function and the reason, catches every panic (a panic becomes
//! `fmi2Fatal` and a message to the instance's logger, never an unwind into C nor text on the
//! host's stderr), and keeps no global state but the panic hook ([`ffi`]): each instance is
//! one heap box behind its `fmi2Component`.
//!
//! Layering: `fmi2` (C types) <- this crate <- `fmus/*` (one model each). The unsafe code of the
//! export side is all in [`ffi`] (and the one call of the host's logger in [`logging`]);
//! [`instance`] is the safe state machine behind it.
//!
//! Modules, each using only those before it (no cycle; `grep -n "use crate::" src/*.rs`):
//!
//! 1. leaves: [`units`] (unit table), [`variables`] (the variable table types), [`machine`]
//!    (the states and call masks of FMI 2.0.4 section 4.2.4), [`logging`] (the log categories
//!    and the host's logger);
//! 2. the crate root: [`Model`], [`StepReport`], [`StepError`] (uses `variables`);
//! 3. [`description`]: `modelDescription.xml`, the GUID and `documentation/index.html` (uses
//!    `logging`, `units`, `variables`, the root);
//! 4. [`state`]: FMU states and their serialized form (uses `machine`, the root);
//! 5. [`instance`]: one instance at work (uses `description`, `logging`, `machine`, `state`,
//!    `variables`, the root); [`exchange`]: its Model Exchange methods (uses `instance`,
//!    `machine`, `variables`, the root);
//! 6. [`ffi`]: the C edge (uses `instance`, `exchange`, `logging`, `machine`, `state`, the root), and
//!    `export_fmu!`, which expands to calls of `ffi` and `description`;
//! 7. `testing` (feature `testing`): drives an FMU through its C symbols (uses `description`,
//!    `variables`, the root).

// The documentation is written for the maintainers too: it links private items, which
// `cargo doc --document-private-items` resolves (a link from public docs to a private
// item is then wanted, not a mistake).
#![allow(rustdoc::private_intra_doc_links)]

pub mod description;
pub mod exchange;
pub mod ffi;
pub mod instance;
pub mod logging;
pub mod machine;
pub mod state;
#[cfg(feature = "testing")]
pub mod testing;
#[cfg(feature = "testing")]
pub mod testing_me;
pub mod units;
pub mod variables;

mod export;

pub use fmi2;
pub use variables::{
    Causality, Dependencies, Initial, Place, SetPhase, Value, VarType, Variability, Variable,
};

use serde::{de::DeserializeOwned, Serialize};

/// `<DefaultExperiment>` of the model description.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
}

/// What a successful communication step reports back to the glue (for the `logEvents`
/// category).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StepReport {
    /// Discrete events (spikes, switch toggles, profile breakpoints) handled inside the step.
    pub events: u64,
}

/// Why [`Model::do_step`] did not complete a step: the two statuses FMI 2.0 section 4.2.2 lets
/// `fmi2DoStep` return for a step that did not happen.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum StepError {
    /// `fmi2Discard`: this step cannot be computed as asked, but the model is sound and a
    /// shorter step from the same communication point may succeed (e.g. more events in the
    /// interval than one call handles). The instance goes to `stepFailed`; the master reads
    /// `fmi2LastSuccessfulTime` (the communication point `t`, where the model still is) and
    /// restores a saved FMU state or terminates.
    Discard(String),
    /// `fmi2Error`: the step is refused (bad input, missing initialization); the instance
    /// goes to the error state.
    Error(String),
}

impl From<String> for StepError {
    fn from(reason: String) -> Self {
        Self::Error(reason)
    }
}

impl From<&str> for StepError {
    fn from(reason: &str) -> Self {
        Self::Error(reason.to_string())
    }
}

/// A model that the glue can run as an FMI 2.0 Co-Simulation slave.
///
/// The whole model value is the FMU state: `fmi2GetFMUstate` clones it and
/// `fmi2SerializeFMUstate` serializes it (with serde), so a model must keep everything that
/// determines its future in its fields — no caches that are not restored, no pointers. A field
/// derived from the others may be left out of the serialized form if deserializing computes it
/// again (ThermalPlant's output `T`), and a cache whose every entry has the bits a fresh
/// computation would give may start empty (ThermalPlant's step factor): neither changes what
/// the model computes next.
pub trait Model: Clone + Send + Serialize + DeserializeOwned + 'static {
    /// `modelName` and `modelIdentifier` (the shared library is `<MODEL_IDENTIFIER>.so`).
    const MODEL_IDENTIFIER: &'static str;
    /// `description` of the model.
    const DESCRIPTION: &'static str;
    /// The single declaration of every variable.
    const VARIABLES: &'static [Variable<Self>];
    /// `<DefaultExperiment>`, if the model suggests one.
    const DEFAULT_EXPERIMENT: Option<DefaultExperiment> = None;
    /// Model-specific HTML for `documentation/index.html` (paper, equations, errata).
    const DOCUMENTATION_HTML: &'static str = "";

    /// A model at its start values (parameters at their defaults, inputs at their starts).
    fn instantiate() -> Self;

    /// `fmi2EnterInitializationMode`: the experiment starts at `start_time`.
    fn enter_initialization_mode(&mut self, start_time: f64) {
        let _ = start_time;
    }

    /// `fmi2ExitInitializationMode`: validate the parameters and set up the state at
    /// `start_time`. An `Err` is logged and returned as `fmi2Error`.
    fn exit_initialization_mode(&mut self, start_time: f64) -> Result<(), String>;

    /// After a successful [`Self::exit_initialization_mode`] of an instance of type
    /// fmi2ModelExchange, before it enters eventMode (FMI 2.0 section 3.2.3): a model that
    /// checks its inputs at `fmi2DoStep` in Co-Simulation has no step in Model Exchange, and
    /// checks them here and from now on as they are set. An `Err` is logged and returned as
    /// `fmi2Error` from `fmi2ExitInitializationMode`.
    fn model_exchange_initialized(&mut self, start_time: f64) -> Result<(), String> {
        let _ = start_time;
        Ok(())
    }

    /// Checks a model value restored by `fmi2DeSerializeFMUstate` in a state past
    /// initialization (stepComplete, stepFailed, stepCanceled, terminated) with the rules of
    /// [`Self::exit_initialization_mode`]; an `Err` refuses the state with `fmi2Error`.
    ///
    /// The default runs `exit_initialization_mode(start_time)` on a copy (so it follows that
    /// function's rules as they change). A model that keeps derived data the default does not
    /// look at (an engine with its own copy of the parameters) overrides it.
    fn validate(&self, start_time: f64) -> Result<(), String> {
        self.clone().exit_initialization_mode(start_time)
    }

    /// `fmi2DoStep`: advance from `t` to `t + h` (`h > 0`) with the inputs held. On `Err` the
    /// model must be left exactly as it was before the call ([`StepError`] says whether the
    /// step is discarded or an error).
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepReport, StepError>;

    /// `Some` for a model that implements [`ModelExchange`] too (and is exported with
    /// `export_fmu!(M, ModelExchange)`, which checks that the two agree): the model
    /// description then declares `<ModelExchange>` next to `<CoSimulation>`.
    const MODEL_EXCHANGE: Option<ModelExchangeInfo> = None;
}

/// What the model description says about a model's Model Exchange interface beyond its
/// variable table (the continuous states are the variables that a table entry declares the
/// derivative of, [`Variable::derivative_of`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ModelExchangeInfo {
    /// `numberOfEventIndicators`: the length of [`ModelExchange::event_indicators`]' slice.
    pub number_of_event_indicators: usize,
}

/// What one event iteration (`fmi2NewDiscreteStates`) reports, FMI 2.0 section 3.2.2
/// `fmi2EventInfo` (`nominalsOfContinuousStatesChanged` is always false here: nominals are
/// constant).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EventUpdate {
    /// Another iteration is needed at the same time instant.
    pub new_discrete_states_needed: bool,
    /// The model asks to stop the simulation.
    pub terminate_simulation: bool,
    /// The jump map changed a continuous state (the importer must read them again).
    pub values_of_continuous_states_changed: bool,
    /// The next time event (a time at which the model must be in event mode), if any.
    pub next_event_time: Option<f64>,
}

/// The Model Exchange part of a model (FMI 2.0 chapter 3): the importer integrates the
/// continuous states, locates the zero crossings of the event indicators and calls the jump
/// map at each event.
///
/// The continuous states are the variables a derivative variable of [`Model::VARIABLES`]
/// names ([`Variable::derivative_of`]), in the order of the derivative variables in the
/// table; the glue reads the states through those variables' getters, so they are declared
/// once. The model accepts new state values ([`Self::set_continuous_states`]) and writes all
/// derivatives at once ([`Self::derivatives`]), in that order.
///
/// The inputs are whatever the importer set last; the time is what [`Self::set_time`] said
/// last (the glue calls it at `fmi2SetTime` and with the start time at
/// `fmi2ExitInitializationMode`).
pub trait ModelExchange: Model {
    /// `fmi2SetContinuousStates`: `x` has one value per state, in table order. On `Err` the
    /// model must be unchanged (the glue logs the reason and returns `fmi2Error`).
    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), String>;

    /// `fmi2GetDerivatives`: `dx` has one value per state, in table order, each bit for bit
    /// what the getter of its derivative variable returns (`fmi2GetReal` of `der(x)` and
    /// `fmi2GetDerivatives` are one quantity, FMI 2.0 section 3.2.2). A method of its own so
    /// that a model evaluates its flow map once per call instead of once per derivative.
    fn derivatives(&self, dx: &mut [f64]);

    /// `fmi2SetTime`: the independent variable (a model whose flow map does not depend on
    /// time ignores it).
    fn set_time(&mut self, t: f64) {
        let _ = t;
    }

    /// `fmi2GetNominalsOfContinuousStates`: a typical magnitude of each state (1 by default).
    fn nominals(&self, nominal: &mut [f64]) {
        nominal.fill(1.0);
    }

    /// `fmi2GetEventIndicators`: `z` has [`ModelExchangeInfo::number_of_event_indicators`]
    /// values; an event happens where one changes sign (FMI 2.0 section 3.1: the domain
    /// `z > 0` and `z <= 0` are distinct).
    fn event_indicators(&self, z: &mut [f64]) {
        let _ = z;
    }

    /// `fmi2NewDiscreteStates`: one iteration of the jump map at time `t` (the glue calls it
    /// once after initialization and once per event iteration). The default: nothing jumps
    /// and no time event is pending.
    fn update_discrete_states(&mut self, t: f64) -> Result<EventUpdate, String> {
        let _ = t;
        Ok(EventUpdate::default())
    }
}
