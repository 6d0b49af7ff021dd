//! How the slaves are stepped and connected.
//!
//! - **Jacobi** (fixed step h): at each communication point t_n = t0 + n*h, every slave gets
//!   its inputs from the outputs all slaves had at t_n, then all step to t_{n+1}. Every
//!   coupling is delayed by one step (zero-order hold), whatever the order.
//! - **Gauss–Seidel** (fixed step h): the slaves step one after another in an order taken
//!   from the connection graph; a slave takes the outputs of the slaves before it at
//!   t_{n+1}, of those after it at t_n. In an algebraic loop (here regulator <-> plant) one
//!   edge must lag: the order comes from a topological sort that, when every remaining slave
//!   has an unfinished predecessor, takes the one with the fewest inputs from the remaining
//!   slaves, ties by declaration order, so it is deterministic and printed.
//! - **Adaptive** (step doubling with rollback): from t, the system takes one Jacobi step H
//!   and, after restoring every slave (fmi2SetFMUstate), two Jacobi steps H/2. The estimate
//!   of the coupling error is the largest difference of the coupled Real outputs,
//!   `err = max |y_H - y_H/2| / (tol * (1 + |y_H/2|))`. With err <= 1 the step is accepted
//!   and the (more accurate) two-half-step result is kept; otherwise the slaves are restored
//!   and H shrinks. The coupling error of a Jacobi step with held inputs is O(H^2) locally,
//!   so err scales like H^2: H doubles when err < 1/4 and shrinks by 2^ceil(log2(sqrt(err)))
//!   on rejection. Steps are whole multiples of a quantum q = h_max / 2^16 and time is
//!   t0 + n*q with n an integer, so every communication point is exact. A step an FMU
//!   discards (fmi2Discard) counts as a rejection. It needs every FMU to declare
//!   canGetAndSetFMUstate and export the state functions.
//!
//! Communication points are always t0 + n*h from an integer counter, never a running sum.
//!
//! fmi2Discard: after a discarded step FMI 2.0 allows no further fmi2DoStep until a saved
//! state is restored (the "stepFailed" state), so a step can be shortened only by an
//! algorithm that saved the states before it: the adaptive one treats the discard as a
//! rejection and retries with half the step. The fixed-step algorithms, which save no state
//! (that would cost every step), stop with a message naming the FMU and its last log line.
//!
//! The FMI call sequence, so that another master (e.g. a Python loop over fmpy) can
//! reproduce a run exactly:
//! 1. every FMU: `fmi2Instantiate`, `fmi2SetupExperiment(no tolerance, start, stop)`;
//! 2. the settings (system file, `.ssv`, command line, in that order) with `fmi2Set*`;
//! 3. every FMU: `fmi2EnterInitializationMode`; then N sweeps (N = number of FMUs) in the
//!    Gauss–Seidel order, each FMU: set its connected inputs from the current outputs, get
//!    its outputs;
//! 4. every FMU: `fmi2ExitInitializationMode`; the same N sweeps again (an FMU may compute
//!    its outputs only on leaving initialization); the row at t0 is written;
//! 5. Jacobi, per step: set every FMU's inputs from the outputs at t_n, `fmi2DoStep(t_n, h)`
//!    for every FMU in declaration order, get every FMU's coupled outputs;
//! 6. at the end: `fmi2Terminate`, `fmi2FreeInstance`.
//!
//! Inputs from an input file are sampled at the start of each step (t_n) and held.

use std::time::{Duration, Instant};

use fmi2_import::{FmuError, StepOutcome, Value, VariableType};

use crate::input::InputTable;
use crate::observer::Observer;
use crate::slave::{Batch, Slave};
use crate::system_structure::{Source, SystemStructure};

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

/// What a run did.
#[derive(Debug, Clone)]
pub struct Summary {
    pub algorithm: &'static str,
    /// The Gauss–Seidel order (component names), or the declaration order.
    pub order: Vec<String>,
    pub steps: u64,
    pub rejected_steps: u64,
    pub rows: u64,
    pub smallest_step: f64,
    pub largest_step: f64,
    pub simulated_time: f64,
    pub wall_time: Duration,
}

impl Summary {
    /// Simulated time over wall time.
    pub fn real_time_factor(&self) -> f64 {
        self.simulated_time / self.wall_time.as_secs_f64().max(1e-12)
    }
}

/// Why a run stopped early.
#[derive(Debug)]
pub enum RunError {
    /// An FMI call failed.
    Fmu {
        time: f64,
        component: String,
        error: FmuError,
        rows: u64,
    },
    /// A step was discarded where the algorithm cannot shorten it, or the adaptive step
    /// fell below its smallest size.
    Step {
        time: f64,
        message: String,
        rows: u64,
    },
    /// The options do not fit the system.
    Setup(String),
    /// An observer could not write.
    Output {
        time: f64,
        error: std::io::Error,
        rows: u64,
    },
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunError::Fmu { time, component, error, rows } => write!(
                f,
                "at t = {time} s, component '{component}' failed: {error}\n({rows} output rows up to the failure were written)"
            ),
            RunError::Step { time, message, rows } => {
                write!(f, "at t = {time} s: {message}\n({rows} output rows up to the failure were written)")
            }
            RunError::Setup(message) => write!(f, "{message}"),
            RunError::Output { time, error, rows } => write!(f, "at t = {time} s: cannot write the output ({error}); {rows} rows written"),
        }
    }
}

impl std::error::Error for RunError {}

/// A value copied from one buffer to another at each exchange.
#[derive(Debug, Clone, Copy)]
struct Route {
    ty: VariableType,
    transformation: Option<crate::ssd::LinearTransformation>,
    from_slave: usize,
    from_index: usize,
    to_index: usize,
}

/// A system input fed from the input table.
#[derive(Debug, Clone, Copy)]
struct ExternalRoute {
    ty: VariableType,
    transformation: Option<crate::ssd::LinearTransformation>,
    column: usize,
    to_index: usize,
}

#[derive(Debug, Clone, Copy)]
struct Probe {
    slave: usize,
    ty: VariableType,
    index: usize,
    /// In the slave's coupled outputs (read every step) or its observed batch (read per row).
    coupled: bool,
}

/// Quanta per largest step of the adaptive algorithm.
const ADAPTIVE_LEVELS: u32 = 16;

/// The Gauss–Seidel order of `n` slaves given edges `from -> to` (see the module doc).
pub fn gauss_seidel_order(n: usize, edges: &[(usize, usize)]) -> Vec<usize> {
    let mut done = vec![false; n];
    let mut order = Vec::with_capacity(n);
    while order.len() < n {
        // Inputs each remaining slave still waits for.
        let waiting = |s: usize, done: &[bool]| {
            edges
                .iter()
                .filter(|&&(from, to)| to == s && from != s && !done[from])
                .count()
        };
        let next = (0..n)
            .filter(|&s| !done[s])
            .min_by_key(|&s| (waiting(s, &done), s))
            .unwrap_or(0);
        done[next] = true;
        order.push(next);
    }
    order
}

/// A prepared run: slaves instantiated and initialized, buffers and routes laid out.
pub struct Execution<'a> {
    // Slaves first: dropped (freed) before anything they might point into.
    slaves: Vec<Slave>,
    system: &'a SystemStructure,
    inputs: Option<&'a InputTable>,
    options: Options,
    /// routes[s]: the values copied into slave s's inputs.
    routes: Vec<Vec<Route>>,
    external: Vec<Vec<ExternalRoute>>,
    probes: Vec<Probe>,
    columns: Vec<String>,
    row: Vec<f64>,
    order: Vec<usize>,
    /// The Gauss–Seidel order, used for the exchange of initial values.
    sweep_order: Vec<usize>,
    /// (slave, index) of the Real outputs that feed connections: the adaptive error norm.
    coupled: Vec<(usize, usize)>,
    rows: u64,
}

/// The most communication steps one run takes (about ten hours at this master's speed).
const MAX_STEPS: f64 = 1e11;

/// Checks the options against each other and the system, before anything is instantiated.
fn check_options(system: &SystemStructure, options: &Options) -> Result<(), RunError> {
    if !(options.step > 0.0 && options.step.is_finite()) {
        return Err(RunError::Setup(format!(
            "the step must be positive, not {}",
            options.step
        )));
    }
    if !(options.stop.is_finite() && options.start.is_finite()) || options.stop <= options.start {
        return Err(RunError::Setup(format!(
            "the start and stop times must be finite, stop after start (start {}, stop {})",
            options.start, options.stop
        )));
    }
    let steps = (options.stop - options.start) / options.step;
    // The step counter is an integer and every communication point is start + n * step: more
    // steps than a float counts exactly would neither end in reasonable time nor be exact.
    if steps > MAX_STEPS {
        return Err(RunError::Setup(format!(
            "{steps:.3e} steps of {} s from {} to {}: more than {MAX_STEPS:.0e}",
            options.step, options.start, options.stop
        )));
    }
    // A whole number of steps up to the rounding of (stop - start) / step, a few ulps of
    // `steps`, so that the last communication point is the stop time itself.
    if (steps - steps.round()).abs() > 4.0 * f64::EPSILON * steps + 1e-9 {
        return Err(RunError::Setup(format!(
            "the stop time {} is not a whole number of steps {} from the start {}",
            options.stop, options.step, options.start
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
                "the output interval {dt} is not a whole multiple of the step {}",
                options.step
            )));
        }
    }
    if let Algorithm::Adaptive { tolerance } = options.algorithm {
        if tolerance.is_nan() || tolerance <= 0.0 {
            return Err(RunError::Setup(format!(
                "the tolerance must be positive, not {tolerance}"
            )));
        }
        let stuck: Vec<String> = system
            .components
            .iter()
            .filter(|c| !c.fmu.can_get_and_set_state())
            .map(|c| format!("{} ({})", c.name, c.fmu.label()))
            .collect();
        if !stuck.is_empty() {
            return Err(RunError::Setup(format!(
                    "the adaptive algorithm rolls every FMU back, but {} cannot (canGetAndSetFMUstate is not declared or the state functions are missing); use --algorithm jacobi or gauss-seidel",
                    stuck.join(", ")
                )));
        }
        let fixed: Vec<String> = system
            .components
            .iter()
            .filter(|c| {
                !c.fmu
                    .model_description()
                    .co_simulation
                    .can_handle_variable_communication_step_size
            })
            .map(|c| format!("{} ({})", c.name, c.fmu.label()))
            .collect();
        if !fixed.is_empty() {
            return Err(RunError::Setup(format!(
                    "the adaptive algorithm changes the step size, but {} cannot (canHandleVariableCommunicationStepSize is not declared); use --algorithm jacobi or gauss-seidel",
                    fixed.join(", ")
                )));
        }
    }

    Ok(())
}

/// The buffers and routes of a run, decided before any FMU is instantiated.
struct Layout {
    outputs: Vec<Batch>,
    inputs: Vec<Batch>,
    observed: Vec<Batch>,
    routes: Vec<Vec<Route>>,
    external: Vec<Vec<ExternalRoute>>,
    /// `from -> to` between slaves, for the Gauss–Seidel order.
    edges: Vec<(usize, usize)>,
    coupled: Vec<(usize, usize)>,
    probes: Vec<Probe>,
    columns: Vec<String>,
}

fn string_refused(what: &str) -> RunError {
    RunError::Setup(format!(
        "{what} is a String; the master exchanges and records Real, Integer and Boolean values only"
    ))
}

impl Layout {
    fn new(
        system: &SystemStructure,
        inputs: Option<&InputTable>,
        options: &Options,
    ) -> Result<Layout, RunError> {
        let n = system.components.len();
        let mut layout = Layout {
            outputs: vec![Batch::default(); n],
            inputs: vec![Batch::default(); n],
            observed: vec![Batch::default(); n],
            routes: vec![Vec::new(); n],
            external: vec![Vec::new(); n],
            edges: Vec::new(),
            coupled: Vec::new(),
            probes: Vec::new(),
            columns: Vec::new(),
        };
        layout.connect(system, inputs)?;
        if let Some(table) = inputs {
            layout.feed_columns(system, table)?;
        }
        layout.coupled = layout
            .routes
            .iter()
            .flatten()
            .filter(|r| r.ty == VariableType::Real)
            .map(|r| (r.from_slave, r.from_index))
            .collect();
        layout.coupled.sort_unstable();
        layout.coupled.dedup();
        layout.observe(system, options)?;
        Ok(layout)
    }

    /// Routes of the connections; system inputs come from the input table's columns.
    fn connect(
        &mut self,
        system: &SystemStructure,
        inputs: Option<&InputTable>,
    ) -> Result<(), RunError> {
        let Layout {
            outputs,
            inputs: inputs_batches,
            routes,
            external,
            edges,
            ..
        } = self;
        for c in &system.connections {
            let to_index = inputs_batches[c.component]
                .index(c.ty, c.vr)
                .ok_or_else(|| string_refused(&c.variable))?;
            match &c.from {
                Source::Output {
                    component,
                    vr,
                    variable,
                } => {
                    let from_index = outputs[*component]
                        .index(c.ty, *vr)
                        .ok_or_else(|| string_refused(variable))?;
                    routes[c.component].push(Route {
                        ty: c.ty,
                        transformation: c.transformation,
                        from_slave: *component,
                        from_index,
                        to_index,
                    });
                    edges.push((*component, c.component));
                }
                Source::SystemInput { name } => {
                    let column = inputs.and_then(|t| t.column(name));
                    match column {
                        Some(column) => external[c.component].push(ExternalRoute {
                            ty: c.ty,
                            transformation: c.transformation,
                            column,
                            to_index,
                        }),
                        None => {
                            // No column: the input keeps its start value for the whole run.
                            let value = start_value(system, c, name)?;
                            inputs_batches[c.component].set(c.ty, to_index, value);
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// Input-file columns named `component.variable` feed that input directly.
    fn feed_columns(
        &mut self,
        system: &SystemStructure,
        table: &InputTable,
    ) -> Result<(), RunError> {
        for (column, name) in table.names.iter().enumerate() {
            if system
                .connections
                .iter()
                .any(|c| matches!(&c.from, Source::SystemInput { name: n } if n == name))
            {
                continue;
            }
            let (s, v) = system
                .find_variable(name)
                .map_err(|e| RunError::Setup(format!("{}: column {e}", table.file)))?;
            if v.causality != fmi2_import::Causality::Input {
                return Err(RunError::Setup(format!(
                    "{}: column '{name}' is not an input",
                    table.file
                )));
            }
            if system
                .connections
                .iter()
                .any(|c| c.component == s && c.vr == v.value_reference)
            {
                return Err(RunError::Setup(format!(
                    "{}: column '{name}' feeds an input that is already connected",
                    table.file
                )));
            }
            let to_index = self.inputs[s]
                .index(v.ty, v.value_reference)
                .ok_or_else(|| string_refused(name))?;
            self.external[s].push(ExternalRoute {
                ty: v.ty,
                transformation: None,
                column,
                to_index,
            });
        }
        Ok(())
    }

    /// The observed variables: every output of every component unless `--vars` chose some.
    fn observe(&mut self, system: &SystemStructure, options: &Options) -> Result<(), RunError> {
        let wanted: Vec<String> = if options.variables.is_empty() {
            system
                .components
                .iter()
                .flat_map(|c| {
                    c.fmu
                        .model_description()
                        .variables
                        .iter()
                        .filter(|v| {
                            v.causality == fmi2_import::Causality::Output
                                && v.ty != VariableType::String
                        })
                        .map(move |v| format!("{}.{}", c.name, v.name))
                })
                .collect()
        } else {
            options.variables.clone()
        };
        for name in &wanted {
            let (s, v) = system
                .find_variable(name)
                .map_err(|e| RunError::Setup(format!("--vars {e}")))?;
            // Outputs that feed a connection are read every step anyway; the others only
            // when a row is written (every 100th step of the ramp at 1 ms and 0.1 s).
            let (index, coupled) = match self.outputs[s].position(v.ty, v.value_reference) {
                Some(index) => (index, true),
                None => (
                    self.observed[s]
                        .index(v.ty, v.value_reference)
                        .ok_or_else(|| string_refused(name))?,
                    false,
                ),
            };
            self.probes.push(Probe {
                slave: s,
                ty: v.ty,
                index,
                coupled,
            });
            self.columns.push(name.clone());
        }
        Ok(())
    }
}

impl<'a> Execution<'a> {
    /// Instantiates every component, applies the settings, runs the initialization mode
    /// with an exchange of the initial values in Gauss–Seidel order; `run` records t0.
    pub fn new(
        system: &'a SystemStructure,
        inputs: Option<&'a InputTable>,
        options: Options,
    ) -> Result<Self, RunError> {
        check_options(system, &options)?;
        let mut layout = Layout::new(system, inputs, &options)?;
        let n = system.components.len();
        let sweep_order = gauss_seidel_order(n, &layout.edges);
        let order = match options.algorithm {
            Algorithm::GaussSeidel => sweep_order.clone(),
            _ => (0..n).collect(),
        };
        let mut slaves = Vec::with_capacity(n);
        for (i, c) in system.components.iter().enumerate() {
            let instance = c
                .fmu
                .instantiate(&c.name, options.fmu_logging)
                .map_err(|e| setup_failure(&options, &c.name, e))?;
            slaves.push(Slave {
                name: c.name.clone(),
                instance,
                outputs: std::mem::take(&mut layout.outputs[i]),
                inputs: std::mem::take(&mut layout.inputs[i]),
                observed: std::mem::take(&mut layout.observed[i]),
                state: None,
            });
        }
        let mut execution = Execution {
            slaves,
            system,
            inputs,
            row: vec![0.0; layout.probes.len()],
            options,
            routes: layout.routes,
            external: layout.external,
            probes: layout.probes,
            columns: layout.columns,
            order,
            sweep_order,
            coupled: layout.coupled,
            rows: 0,
        };
        execution.initialize()?;
        Ok(execution)
    }

    /// fmi2SetupExperiment, the settings, and the initialization mode with the exchange of
    /// initial values (the call sequence of the module doc, steps 1 to 4).
    fn initialize(&mut self) -> Result<(), RunError> {
        let options = &self.options;
        let fail = |component: &str, error: FmuError| setup_failure(options, component, error);
        let slaves = &mut self.slaves;
        for s in slaves.iter_mut() {
            s.instance
                .setup_experiment(None, options.start, Some(options.stop))
                .map_err(|e| fail(&s.name, e))?;
        }
        let system = self.system;
        for setting in &system.settings {
            let s = &mut slaves[setting.component];
            let vr = [setting.vr];
            let result = match &setting.value {
                Value::Real(v) => s.instance.set_real(&vr, &[*v]),
                Value::Integer(v) => s.instance.set_integer(&vr, &[*v]),
                Value::Boolean(v) => s.instance.set_boolean(&vr, &[i32::from(*v)]),
                Value::String(v) => s.instance.set_string(&vr, &[v.as_str()]),
            };
            result.map_err(|mut e| {
                e.detail = Some(format!(
                    "setting {}={:?} from {}",
                    setting.variable, setting.value, setting.origin
                ));
                fail(&s.name, e)
            })?;
        }
        for s in slaves.iter_mut() {
            s.instance
                .enter_initialization_mode()
                .map_err(|e| fail(&s.name, e))?;
        }
        // Exchange initial values: as many Gauss–Seidel sweeps as slaves, enough to carry a
        // value along any chain of direct dependencies.
        self.sweep()?;
        for s in self.slaves.iter_mut() {
            s.instance
                .exit_initialization_mode()
                .map_err(|e| setup_failure(&self.options, &s.name, e))?;
        }
        // Exchange again at t0 in step mode: an FMU that computes its outputs only when it
        // leaves initialization (allowed by the standard) gave stale values above.
        self.sweep()
    }

    /// N Gauss–Seidel sweeps at the start time: set inputs, get outputs.
    fn sweep(&mut self) -> Result<(), RunError> {
        let start = self.options.start;
        for _ in 0..self.slaves.len().max(1) {
            for k in 0..self.sweep_order.len() {
                let s = self.sweep_order[k];
                self.feed(s, start);
                let slave = &mut self.slaves[s];
                let result = slave.write_inputs().and_then(|()| slave.read_outputs());
                result.map_err(|e| setup_failure(&self.options, &self.slaves[s].name, e))?;
            }
        }
        Ok(())
    }

    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// The stepping order (component names).
    pub fn order(&self) -> Vec<String> {
        self.order
            .iter()
            .map(|&i| self.slaves[i].name.clone())
            .collect()
    }

    /// Copies the current outputs (and the input table at `t`) into slave `s`'s inputs.
    fn feed(&mut self, s: usize, t: f64) {
        // Disjoint borrows of the fields: no copies of the route lists.
        let slaves = &mut self.slaves;
        for r in &self.routes[s] {
            if r.ty == VariableType::Real {
                // The common case, without the conversions through f64 of `Batch::get/set`.
                let mut value = slaves[r.from_slave].outputs.real[r.from_index];
                if let Some(t) = r.transformation {
                    value = t.factor * value + t.offset;
                }
                slaves[s].inputs.real[r.to_index] = value;
            } else {
                let value = slaves[r.from_slave].outputs.get(r.ty, r.from_index);
                slaves[s].inputs.set(r.ty, r.to_index, value);
            }
        }
        if let Some(table) = self.inputs {
            for r in &self.external[s] {
                let mut value = table.value(r.column, t, r.ty == VariableType::Real);
                if let Some(tr) = r.transformation {
                    value = tr.factor * value + tr.offset;
                }
                slaves[s].inputs.set(r.ty, r.to_index, value);
            }
        }
    }

    fn record(&mut self, observer: &mut dyn Observer, t: f64) -> Result<(), RunError> {
        for s in 0..self.slaves.len() {
            if !self.slaves[s].observed.is_empty() {
                self.slaves[s]
                    .read_observed()
                    .map_err(|e| self.fmu_error(t, s, e))?;
            }
        }
        for (value, p) in self.row.iter_mut().zip(&self.probes) {
            let slave = &self.slaves[p.slave];
            let batch = if p.coupled {
                &slave.outputs
            } else {
                &slave.observed
            };
            *value = batch.get(p.ty, p.index);
        }
        observer
            .record(t, &self.row)
            .map_err(|error| RunError::Output {
                time: t,
                error,
                rows: self.rows,
            })?;
        self.rows += 1;
        Ok(())
    }

    fn fmu_error(&self, t: f64, s: usize, error: FmuError) -> RunError {
        RunError::Fmu {
            time: t,
            component: self.slaves[s].name.clone(),
            error,
            rows: self.rows,
        }
    }

    /// One Jacobi step from t: all inputs from the outputs at t, then all slaves step.
    /// Returns the slave that discarded the step, if one did.
    fn jacobi_step(&mut self, t: f64, h: f64, no_prior: bool) -> Result<Option<usize>, RunError> {
        for s in 0..self.slaves.len() {
            self.feed(s, t);
        }
        for s in 0..self.slaves.len() {
            self.slaves[s]
                .write_inputs()
                .map_err(|e| self.fmu_error(t, s, e))?;
        }
        let mut discarded = None;
        for s in 0..self.slaves.len() {
            match self.slaves[s]
                .do_step(t, h, no_prior)
                .map_err(|e| self.fmu_error(t, s, e))?
            {
                StepOutcome::Completed => {}
                StepOutcome::Discarded => discarded = discarded.or(Some(s)),
            }
        }
        if discarded.is_some() {
            return Ok(discarded);
        }
        for s in 0..self.slaves.len() {
            self.slaves[s]
                .read_outputs()
                .map_err(|e| self.fmu_error(t, s, e))?;
        }
        Ok(None)
    }

    /// One Gauss–Seidel step from t, in `self.order`.
    fn gauss_seidel_step(&mut self, t: f64, h: f64) -> Result<Option<usize>, RunError> {
        for k in 0..self.order.len() {
            let s = self.order[k];
            self.feed(s, t);
            self.slaves[s]
                .write_inputs()
                .map_err(|e| self.fmu_error(t, s, e))?;
            match self.slaves[s]
                .do_step(t, h, true)
                .map_err(|e| self.fmu_error(t, s, e))?
            {
                StepOutcome::Completed => {}
                StepOutcome::Discarded => return Ok(Some(s)),
            }
            self.slaves[s]
                .read_outputs()
                .map_err(|e| self.fmu_error(t, s, e))?;
        }
        Ok(None)
    }

    /// Runs to the stop time, telling `observer`, and terminates the slaves. On failure the
    /// observer is finished too, so the rows so far are on disk; no FMU is called again (after
    /// fmi2Error the standard allows little more than fmi2FreeInstance), and the instances
    /// are freed when the execution is dropped.
    pub fn run(&mut self, observer: &mut dyn Observer) -> Result<Summary, RunError> {
        let wall = Instant::now();
        let result = self.run_inner(observer);
        let finished = observer.finish();
        let mut summary = result?;
        finished.map_err(|error| RunError::Output {
            time: self.options.stop,
            error,
            rows: self.rows,
        })?;
        for s in 0..self.slaves.len() {
            let t = self.options.stop;
            self.slaves[s]
                .instance
                .terminate()
                .map_err(|e| self.fmu_error(t, s, e))?;
        }
        summary.wall_time = wall.elapsed();
        Ok(summary)
    }

    fn run_inner(&mut self, observer: &mut dyn Observer) -> Result<Summary, RunError> {
        observer
            .start(&self.columns)
            .map_err(|error| RunError::Output {
                time: self.options.start,
                error,
                rows: 0,
            })?;
        let (t0, h) = (self.options.start, self.options.step);
        self.record(observer, t0)?;
        let mut summary = Summary {
            algorithm: self.options.algorithm.name(),
            order: self.order(),
            steps: 0,
            rejected_steps: 0,
            rows: 0,
            smallest_step: h,
            largest_step: h,
            simulated_time: self.options.stop - t0,
            wall_time: Duration::ZERO,
        };
        let steps = ((self.options.stop - t0) / h).round() as u64;
        let every = self
            .options
            .output_interval
            .map_or(1, |dt| (dt / h).round() as u64);
        match self.options.algorithm {
            Algorithm::Jacobi | Algorithm::GaussSeidel => {
                let jacobi = self.options.algorithm == Algorithm::Jacobi;
                for n in 0..steps {
                    let t = t0 + n as f64 * h;
                    let discarded = if jacobi {
                        self.jacobi_step(t, h, true)?
                    } else {
                        self.gauss_seidel_step(t, h)?
                    };
                    if let Some(s) = discarded {
                        return Err(RunError::Step {
                            time: t,
                            message: format!(
                                "component '{}' discarded the step of {h} s (fmi2Discard); the fixed-step {} algorithm cannot shorten a step: use --algorithm adaptive or a smaller --step{}",
                                self.slaves[s].name,
                                self.options.algorithm.name(),
                                self.slaves[s].instance.last_log().last().map(|l| format!(" (its last log message: {l})")).unwrap_or_default()
                            ),
                            rows: self.rows,
                        });
                    }
                    summary.steps += 1;
                    if (n + 1) % every == 0 || n + 1 == steps {
                        self.record(observer, t0 + (n + 1) as f64 * h)?;
                    }
                    if n % 4096 == 0 {
                        observer.progress(t);
                    }
                }
            }
            Algorithm::Adaptive { tolerance } => {
                self.run_adaptive(observer, tolerance, steps, every, &mut summary)?
            }
        }
        summary.rows = self.rows;
        Ok(summary)
    }

    fn save_all(&mut self, t: f64) -> Result<(), RunError> {
        for s in 0..self.slaves.len() {
            self.slaves[s]
                .save_state()
                .map_err(|e| self.fmu_error(t, s, e))?;
        }
        Ok(())
    }

    fn restore_all(&mut self, t: f64, saved_outputs: &[Batch]) -> Result<(), RunError> {
        for (s, b) in saved_outputs.iter().enumerate() {
            self.slaves[s]
                .restore_state()
                .map_err(|e| self.fmu_error(t, s, e))?;
            let o = &mut self.slaves[s].outputs;
            o.real.copy_from_slice(&b.real);
            o.integer.copy_from_slice(&b.integer);
            o.boolean.copy_from_slice(&b.boolean);
        }
        Ok(())
    }

    fn run_adaptive(
        &mut self,
        observer: &mut dyn Observer,
        tolerance: f64,
        steps: u64,
        every: u64,
        summary: &mut Summary,
    ) -> Result<(), RunError> {
        let t0 = self.options.start;
        let quanta_per_step = 1u64 << ADAPTIVE_LEVELS;
        let q = self.options.step / quanta_per_step as f64;
        let total = steps * quanta_per_step;
        let output_quanta = if self.options.output_interval.is_some() {
            every * quanta_per_step
        } else {
            0
        };
        // Buffers for the rollback and the error estimate, allocated once.
        let mut saved: Vec<Batch> = self.slaves.iter().map(|s| s.outputs.clone()).collect();
        let mut y_full = vec![0.0; self.coupled.len()];
        let mut level = ADAPTIVE_LEVELS; // step = q * 2^level
        let mut n: u64 = 0;
        summary.smallest_step = f64::INFINITY;
        summary.largest_step = 0.0;
        let mut attempts: u64 = 0;
        while n < total {
            let t = t0 + n as f64 * q;
            let mut count = (1u64 << level).min(total - n);
            if output_quanta > 0 {
                count = count.min(output_quanta - n % output_quanta);
            }
            // count is even: every bound is a multiple of 2 quanta (level >= 1).
            let half = count / 2;
            let big = count as f64 * q;
            let t_mid = t0 + (n + half) as f64 * q;
            for (b, s) in saved.iter_mut().zip(&self.slaves) {
                b.real.copy_from_slice(&s.outputs.real);
                b.integer.copy_from_slice(&s.outputs.integer);
                b.boolean.copy_from_slice(&s.outputs.boolean);
            }
            self.save_all(t)?;
            let mut discarded = self.jacobi_step(t, big, false)?.is_some();
            let mut error = 0.0f64;
            if !discarded {
                for (y, &(s, i)) in y_full.iter_mut().zip(&self.coupled) {
                    *y = self.slaves[s].outputs.real[i];
                }
                self.restore_all(t, &saved)?;
                let h_half = half as f64 * q;
                discarded = self.jacobi_step(t, h_half, false)?.is_some()
                    || self
                        .jacobi_step(t_mid, (count - half) as f64 * q, false)?
                        .is_some();
                if !discarded {
                    for (y, &(s, i)) in y_full.iter().zip(&self.coupled) {
                        let fine = self.slaves[s].outputs.real[i];
                        error = error.max((y - fine).abs() / (tolerance * (1.0 + fine.abs())));
                    }
                    // NaN never compares below 1: treat it as a rejection.
                    if error.is_nan() {
                        error = f64::INFINITY;
                    }
                }
            }
            attempts += 1;
            if !discarded && error <= 1.0 {
                n += count;
                summary.steps += 1;
                summary.smallest_step = summary.smallest_step.min(big);
                summary.largest_step = summary.largest_step.max(big);
                let at_output = output_quanta == 0 || n % output_quanta == 0 || n == total;
                if at_output {
                    self.record(observer, t0 + n as f64 * q)?;
                }
                if error < 0.25 && level < ADAPTIVE_LEVELS && count == 1u64 << level {
                    level += 1;
                }
            } else {
                summary.rejected_steps += 1;
                self.restore_all(t, &saved)?;
                let shrink = if discarded {
                    1
                } else {
                    (error.sqrt().log2().ceil() as u32).clamp(1, ADAPTIVE_LEVELS)
                };
                if level <= shrink || count <= 2 {
                    return Err(RunError::Step {
                        time: t,
                        message: format!(
                            "the adaptive step fell below its smallest size {} s ({}); tolerance {tolerance} cannot be met",
                            2.0 * q,
                            if discarded { "an FMU discards every step".to_string() } else { format!("error estimate {error:.3e} x tolerance") }
                        ),
                        rows: self.rows,
                    });
                }
                level = (level - shrink).min(63 - (count - 1).leading_zeros());
            }
            if attempts % 4096 == 0 {
                observer.progress(t);
            }
        }
        Ok(())
    }

    /// The system this execution runs.
    pub fn system(&self) -> &SystemStructure {
        self.system
    }
}

/// The start value of the input a system input feeds, when the input file has no column
/// for it.
fn start_value(
    system: &SystemStructure,
    c: &crate::system_structure::Connection,
    name: &str,
) -> Result<f64, RunError> {
    let component = &system.components[c.component];
    let start = component
        .fmu
        .model_description()
        .variable(&c.variable)
        .and_then(|v| v.start.as_ref());
    match start {
        Some(start) => {
            let value = value_as_f64(start);
            log::info!(
                "system input '{name}' has no column in the input file; {}.{} keeps its start value {value}",
                component.name,
                c.variable
            );
            Ok(value)
        }
        None => Err(RunError::Setup(format!(
            "system input '{name}' feeds {}.{}, which has no start value, but no input file column is named '{name}'",
            component.name, c.variable
        ))),
    }
}

/// A failure before the first step.
fn setup_failure(options: &Options, component: &str, error: FmuError) -> RunError {
    RunError::Fmu {
        time: options.start,
        component: component.into(),
        error,
        rows: 0,
    }
}

fn value_as_f64(v: &Value) -> f64 {
    match v {
        Value::Real(x) => *x,
        Value::Integer(i) => f64::from(*i),
        Value::Boolean(b) => f64::from(i32::from(*b)),
        Value::String(_) => f64::NAN,
    }
}

/// Runs `system` from start to stop: instantiate, initialize, step, terminate.
pub fn simulate(
    system: &SystemStructure,
    inputs: Option<&InputTable>,
    options: Options,
    observer: &mut dyn Observer,
) -> Result<Summary, RunError> {
    let mut execution = Execution::new(system, inputs, options)?;
    execution.run(observer)
}
