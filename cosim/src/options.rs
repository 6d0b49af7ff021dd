//! What a user asks of a run, and the checks that it fits the system before any FMU is
//! instantiated.

use crate::error::RunError;
use crate::number::number;
use crate::system_structure::SystemStructure;

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Algorithm {
    Jacobi,
    GaussSeidel,
    Adaptive { tolerance: f64 },
}

impl Algorithm {
    pub fn name(&self) -> &'static str {
        match self {
            Algorithm::Jacobi => "jacobi",
            Algorithm::GaussSeidel => "gauss-seidel",
            Algorithm::Adaptive { .. } => "adaptive",
        }
    }
}

#[derive(Debug, Clone)]
pub struct Options {
    pub start: f64,
    pub stop: f64,
    /// Fixed step, or the largest step of the adaptive algorithm.
    pub step: f64,
    pub algorithm: Algorithm,
    /// Time between output rows (a whole multiple of `step`); `None`: every step.
    pub output_interval: Option<f64>,
    /// `component.variable` to record; empty: every output of every component.
    pub variables: Vec<String>,
    /// The FMUs' `loggingOn`.
    pub fmu_logging: bool,
}

impl Options {
    /// The number of steps of `step` from start to stop (checked to be whole).
    pub(crate) fn steps(&self) -> u64 {
        ((self.stop - self.start) / self.step).round() as u64
    }

    /// Steps between output rows: 1 without an output interval.
    pub(crate) fn steps_per_row(&self) -> u64 {
        self.output_interval
            .map_or(1, |dt| (dt / self.step).round() as u64)
    }

    /// The number of output rows a run writes, the row at the start included: exact for the
    /// fixed-step algorithms and for the adaptive one with an output interval; without one
    /// the adaptive algorithm writes a row at each accepted step, at least one per `step`
    /// (the largest step), which this counts. Infinite or NaN for options that fail
    /// [`check`]'s time checks.
    pub fn expected_rows(&self) -> f64 {
        let steps = (self.stop - self.start) / self.step;
        let every = self
            .output_interval
            .map_or(1.0, |dt| (dt / self.step).round());
        (steps / every).ceil() + 1.0
    }
}

/// The most communication steps one run takes (about ten hours at this master's speed).
const MAX_STEPS: f64 = 1e11;

/// Checks the options against each other and the system, before anything is instantiated.
pub(crate) fn check(system: &SystemStructure, options: &Options) -> Result<(), RunError> {
    check_times(options)?;
    check_co_simulation(system)?;
    if let Algorithm::Adaptive { tolerance } = options.algorithm {
        check_adaptive(system, tolerance)?;
    }
    Ok(())
}

/// Refuses, before any is instantiated, the components whose FMU offers Model Exchange only
/// (no `<CoSimulation>`, FMI 2.0 section 2.2.1): this master integrates those itself
/// ([`crate::model_exchange`]), when asked to.
fn check_co_simulation(system: &SystemStructure) -> Result<(), RunError> {
    let me_only: Vec<String> = system
        .components
        .iter()
        .filter(|c| !c.fmu.has_co_simulation())
        .map(|c| format!("'{}' ({})", c.name, c.fmu.label()))
        .collect();
    if me_only.is_empty() {
        return Ok(());
    }
    Err(RunError::Setup(format!(
        "component {}: the modelDescription.xml has no <CoSimulation>, only <ModelExchange>; a Model Exchange FMU needs --interface me, where this master integrates it",
        me_only.join(", ")
    )))
}

/// The checks of start, stop, step and output interval against each other (also run by
/// [`Execution::new`](crate::Execution::new)), for callers that name where the times came from.
pub fn check_times(options: &Options) -> Result<(), RunError> {
    let (start, stop, step) = (
        number(options.start),
        number(options.stop),
        number(options.step),
    );
    if !(options.step > 0.0 && options.step.is_finite()) {
        return Err(RunError::Setup(format!(
            "the step must be positive and finite, not {step}"
        )));
    }
    if !(options.stop.is_finite() && options.start.is_finite()) || options.stop <= options.start {
        return Err(RunError::Setup(format!(
            "the start and stop times must be finite, stop after start (start {start}, stop {stop})"
        )));
    }
    let duration = options.stop - options.start;
    if options.step > duration {
        return Err(RunError::Setup(format!(
            "the step {step} s is longer than the run ({start} to {stop} s, {} s): choose a step of at most {} s",
            number(duration),
            number(duration)
        )));
    }
    let steps = duration / options.step;
    // The step counter is an integer and every communication point is start + n * step: more
    // steps than a float counts exactly would neither end in reasonable time nor be exact.
    if steps.is_nan() || steps > MAX_STEPS {
        let steps = if steps.is_finite() {
            format!("{} steps", number(steps.round()))
        } else {
            "too many steps to count".into()
        };
        return Err(RunError::Setup(format!(
            "a step of {step} s from {start} to {stop} s makes {steps}, more than the {MAX_STEPS:e} this master takes in one run"
        )));
    }
    // A whole number of steps up to the rounding of (stop - start) / step, a few ulps of
    // `steps`, so that the last communication point is the stop time itself.
    if (steps - steps.round()).abs() > 4.0 * f64::EPSILON * steps + 1e-9 {
        return Err(RunError::Setup(format!(
            "the stop time {stop} is not a whole number of steps {step} from the start {start}"
        )));
    }
    if let Some(dt) = options.output_interval {
        let ratio = dt / options.step;
        if dt.is_nan()
            || dt <= 0.0
            || ratio.round() < 1.0
            || (ratio - ratio.round()).abs() > 1e-6 * ratio.max(1.0)
        {
            return Err(RunError::Setup(format!(
                "the output interval {} is not a whole multiple of the step {step}",
                number(dt)
            )));
        }
    }
    Ok(())
}

/// The adaptive algorithm rolls every FMU back and changes the step size: each FMU must
/// declare that it can.
fn check_adaptive(system: &SystemStructure, tolerance: f64) -> Result<(), RunError> {
    if tolerance.is_nan() || tolerance <= 0.0 {
        return Err(RunError::Setup(format!(
            "the tolerance must be positive, not {}",
            number(tolerance)
        )));
    }
    let lacking = |can: &dyn Fn(&fmi2_import::Fmu) -> bool| -> Vec<String> {
        system
            .components
            .iter()
            .filter(|c| !can(&c.fmu))
            .map(|c| format!("{} ({})", c.name, c.fmu.label()))
            .collect()
    };
    let stuck = lacking(&|fmu| fmu.can_get_and_set_state());
    if !stuck.is_empty() {
        return Err(RunError::Setup(format!(
            "the adaptive algorithm rolls every FMU back, but {} cannot (canGetAndSetFMUstate is not declared or the state functions are missing); use --algorithm jacobi or gauss-seidel",
            stuck.join(", ")
        )));
    }
    let fixed = lacking(&|fmu| {
        fmu.model_description()
            .co_simulation
            .as_ref()
            .is_some_and(|cs| cs.can_handle_variable_communication_step_size)
    });
    if !fixed.is_empty() {
        return Err(RunError::Setup(format!(
            "the adaptive algorithm changes the step size, but {} cannot (canHandleVariableCommunicationStepSize is not declared); use --algorithm jacobi or gauss-seidel",
            fixed.join(", ")
        )));
    }
    Ok(())
}

/// The solver of a Model Exchange run ([`crate::model_exchange`]): Dormand–Prince 5(4) with
/// event location, shared with the paper's monolithic models (package thermoreg-hybrid).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelExchangeOptions {
    /// Relative tolerance of each step (Hairer's error norm).
    pub rtol: f64,
    /// Absolute tolerance of each step, for a state of nominal 1: with
    /// [`nominals`](Self::nominals), state i gets `atol * nominal_i`.
    pub atol: f64,
    /// Largest step (s).
    pub max_step: f64,
    /// Width of the final bracket of an event time (s); at least 4 ulp of t.
    pub event_tol: f64,
    /// More `fmi2NewDiscreteStates` rounds than this at one event is an error.
    pub max_event_iterations: u32,
    /// Run FMUs whose Model Exchange parts break a rule of FMI 2.0
    /// ([`fmi2_import::ModelDescription::model_exchange_violations`]) with a warning for each
    /// instead of refusing them, as `--lenient` does for the rules of
    /// [`crate::loading::check_model_descriptions`]; the state vector is then as long as
    /// `<ModelStructure><Derivatives>` (the FMU's `nx`).
    pub lenient: bool,
    /// Scale each state's absolute tolerance by its nominal (`atol_i = atol * nominal_i`,
    /// from `fmi2GetNominalsOfContinuousStates`), as FMI 2.0 section 3.2.2 suggests and
    /// fmpy's CVode does (with `atol = rtol`); without it every state gets `atol`, as in the
    /// monolithic models, which have no nominals.
    pub nominals: bool,
}

impl Default for ModelExchangeOptions {
    /// Those of the monolithic models (`thermoreg_hybrid::Options::default()`): rtol 1e-8,
    /// atol 1e-10, max_step 0.1 s, event_tol 1e-14 s; at most 100 event iterations; strict; atol scaled by the nominals.
    fn default() -> Self {
        let h = thermoreg_hybrid::Options::default();
        ModelExchangeOptions {
            rtol: h.rtol,
            atol: h.atol,
            max_step: h.max_step,
            event_tol: h.event_tol,
            max_event_iterations: 100,
            lenient: false,
            nominals: true,
        }
    }
}

impl ModelExchangeOptions {
    pub fn check(&self) -> Result<(), RunError> {
        let h = thermoreg_hybrid::Options {
            rtol: self.rtol,
            atol: self.atol,
            max_step: self.max_step,
            event_tol: self.event_tol,
            ..thermoreg_hybrid::Options::default()
        };
        h.validate()
            .map_err(|e| RunError::Setup(format!("Model Exchange solver: {e}")))?;
        if self.max_event_iterations == 0 {
            return Err(RunError::Setup(
                "Model Exchange solver: at least one event iteration is needed".into(),
            ));
        }
        Ok(())
    }
}
