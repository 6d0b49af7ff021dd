//! A run, after libcosim's `execution`: the FMUs instantiated and initialized, then stepped by
//! the chosen algorithm while the observer is told each row, then terminated.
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
//! 5. Jacobi, per step: every FMU in declaration order gets its inputs from the outputs at
//!    t_n (`fmi2Set*`, all copied from the outputs before the first call), does
//!    `fmi2DoStep(t_n, h)` and has its coupled outputs read (`fmi2Get*`); the FMUs are
//!    independent, so this order gives the values of "all set, all step, all get";
//! 6. at the end: `fmi2Terminate`, `fmi2FreeInstance`.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};

use fmi2_import::{FmuError, Value};

use crate::adaptive;
use crate::algorithm::{self, Grid, Steps};
use crate::connections::{gauss_seidel_order, Layout, Probe};
use crate::coupling::Coupling;
use crate::error::RunError;
use crate::input::InputTable;
use crate::observer::{Observer, Recorder, TimeGrid};
use crate::options::{self, Algorithm, Options};
use crate::slave::{FmuSlave, Slave};
use crate::system_structure::SystemStructure;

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
    /// The time the run reached when it was interrupted ([`Execution::stop_on`]), if it was.
    pub interrupted_at: Option<f64>,
    /// The FMU that ended the simulation before the stop time, if one did.
    pub ended: Option<Ended>,
}

/// An FMU ended the simulation: it discarded a step and answered
/// `fmi2GetBooleanStatus(fmi2Terminated)` with true (FMI 2.0 section 4.2.3). The run stops
/// there without an error, as fmpy's and fmusim's do.
#[derive(Debug, Clone, PartialEq)]
pub struct Ended {
    pub component: String,
    /// The time of the last row: the FMU's `fmi2LastSuccessfulTime` when it is the only
    /// component, else the last communication point every component completed.
    pub time: f64,
    /// How it said so.
    pub how: EndedBy,
}

/// How an FMU ended the simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EndedBy {
    /// Co-Simulation: `fmi2DoStep` returned `fmi2Discard` and `fmi2GetBooleanStatus
    /// (fmi2Terminated)` said true (FMI 2.0 section 4.2.3).
    DiscardTerminated,
    /// Model Exchange: `terminateSimulation` from `fmi2NewDiscreteStates` or
    /// `fmi2CompletedIntegratorStep` (section 3.2.2).
    TerminateSimulation,
}

impl EndedBy {
    /// The FMI calls that said it, for messages.
    pub fn calls(self) -> &'static str {
        match self {
            EndedBy::DiscardTerminated => "fmi2Discard with fmi2Terminated",
            EndedBy::TerminateSimulation => "terminateSimulation",
        }
    }
}

impl Summary {
    /// Simulated time over wall time.
    pub fn real_time_factor(&self) -> f64 {
        self.simulated_time / self.wall_time.as_secs_f64().max(1e-12)
    }
}

/// A prepared run: slaves instantiated and initialized, buffers and routes laid out.
pub struct Execution<'a> {
    // The coupling first: its slaves are dropped (freed) before anything they might point into.
    coupling: Coupling<'a, FmuSlave>,
    system: &'a SystemStructure,
    options: Options,
    probes: Vec<Probe>,
    columns: Vec<String>,
    row: Vec<f64>,
    /// The stepping order: the Gauss–Seidel order for Gauss–Seidel, else declaration order.
    order: Vec<usize>,
    stop: Option<Arc<AtomicBool>>,
}

impl<'a> Execution<'a> {
    /// Instantiates every component, applies the settings, runs the initialization mode
    /// with an exchange of the initial values in Gauss–Seidel order; `run` records t0.
    pub fn new(
        system: &'a SystemStructure,
        inputs: Option<&'a InputTable>,
        options: Options,
    ) -> Result<Self, RunError> {
        options::check(system, &options)?;
        let mut layout = Layout::new(system, inputs, &options)?;
        let n = system.components.len();
        let sweep_order = gauss_seidel_order(n, &layout.edges);
        let order = match options.algorithm {
            Algorithm::GaussSeidel => sweep_order.clone(),
            _ => (0..n).collect(),
        };
        let mut slaves = Vec::with_capacity(n);
        for c in &system.components {
            let instance = c
                .fmu
                .instantiate(&c.name, options.fmu_logging)
                .map_err(|e| setup_failure(&options, &c.name, e))?;
            let mut slave = FmuSlave::new(c.name.clone(), instance);
            slave.can_roll_back = c.fmu.can_get_and_set_state();
            slaves.push(slave);
        }
        let mut execution = Execution {
            coupling: Coupling::new(slaves, &mut layout, inputs, sweep_order),
            system,
            row: vec![0.0; layout.probes.len()],
            options,
            probes: layout.probes,
            columns: layout.columns,
            order,
            stop: None,
        };
        execution.initialize()?;
        Ok(execution)
    }

    /// fmi2SetupExperiment, the settings, and the initialization mode with the exchange of
    /// initial values (the call sequence of the module doc, steps 1 to 4).
    fn initialize(&mut self) -> Result<(), RunError> {
        let options = &self.options;
        let fail = |component: &str, error: FmuError| setup_failure(options, component, error);
        enter_initialization(&mut self.coupling, self.system, options)?;
        // Exchange initial values.
        self.coupling.sweep(options.start)?;
        for s in self.coupling.slaves_mut() {
            s.instance
                .exit_initialization_mode()
                .map_err(|e| fail(&s.name, e))?;
        }
        // Exchange again at t0 in step mode: an FMU that computes its outputs only when it
        // leaves initialization (allowed by the standard) gave stale values above.
        self.coupling.sweep(options.start)
    }

    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// The stepping order (component names).
    pub fn order(&self) -> Vec<String> {
        self.order
            .iter()
            .map(|&i| self.coupling.slave(i).name.clone())
            .collect()
    }

    /// Ends the run after the step during which `stop` becomes true (e.g. set by a SIGINT
    /// handler): the rows so far are flushed, the FMUs terminated, and the summary says where
    /// the run stopped ([`Summary::interrupted_at`]).
    pub fn stop_on(&mut self, stop: Arc<AtomicBool>) {
        self.stop = Some(stop);
    }

    /// The system this execution runs.
    pub fn system(&self) -> &SystemStructure {
        self.system
    }

    /// Runs to the stop time, telling `observer`, and terminates the slaves. On failure the
    /// observer is finished too, so the rows so far are on disk; no FMU is called again (after
    /// fmi2Error the standard allows little more than fmi2FreeInstance), and the instances
    /// are freed when the execution is dropped.
    pub fn run(&mut self, observer: &mut dyn Observer) -> Result<Summary, RunError> {
        let wall = Instant::now();
        let mut recorder = Recorder::new(observer, &self.probes, &mut self.row);
        recorder.stop_on(self.stop.as_deref());
        let result = step(
            &mut self.coupling,
            &mut recorder,
            &self.columns,
            &self.options,
        );
        let rows = recorder.rows;
        let interrupted_at = recorder.interrupted_at;
        let ended = recorder.ended.take();
        let finished = observer.finish();
        let steps = result?;
        finished.map_err(|error| RunError::Output {
            time: self.options.stop,
            error,
            rows,
        })?;
        let t = interrupted_at
            .or(ended.as_ref().map(|e| e.time))
            .unwrap_or(self.options.stop);
        for s in 0..self.coupling.simulators().len() {
            self.coupling
                .slave_mut(s)
                .instance
                .terminate()
                .map_err(|e| self.coupling.fmu_error(t, s, e).after_rows(rows))?;
        }
        Ok(Summary {
            algorithm: self.options.algorithm.name(),
            order: self.order(),
            steps: steps.accepted,
            rejected_steps: steps.rejected,
            rows,
            smallest_step: steps.smallest,
            largest_step: steps.largest,
            simulated_time: t - self.options.start,
            wall_time: wall.elapsed(),
            interrupted_at,
            ended,
        })
    }
}

/// The row at t0, then the algorithm to the stop: the part of a run that any [`Slave`] can
/// go through (the unit tests run it on mock slaves). A failure carries the rows written.
pub(crate) fn step<S: Slave>(
    coupling: &mut Coupling<'_, S>,
    recorder: &mut Recorder<'_>,
    columns: &[String],
    options: &Options,
) -> Result<Steps, RunError> {
    let result = start_and_step(coupling, recorder, columns, options);
    result.map_err(|e| e.after_rows(recorder.rows))
}

fn start_and_step<S: Slave>(
    coupling: &mut Coupling<'_, S>,
    recorder: &mut Recorder<'_>,
    columns: &[String],
    options: &Options,
) -> Result<Steps, RunError> {
    // Rows lie on t0 + n*h, and on t0 + n*q for the adaptive algorithm without an output
    // interval, which writes a row at every accepted step (q: its quantum).
    let grid_step = match options.algorithm {
        Algorithm::Adaptive { .. } if options.output_interval.is_none() => {
            options.step / (1u64 << crate::step_size::LEVELS) as f64
        }
        _ => options.step,
    };
    let types = recorder.types();
    recorder.observer.layout(
        &types,
        TimeGrid {
            start: options.start,
            step: grid_step,
        },
    );
    recorder
        .observer
        .start(columns)
        .map_err(|error| RunError::Output {
            time: options.start,
            error,
            rows: 0,
        })?;
    recorder.record(coupling, options.start)?;
    let grid = Grid::new(options);
    match options.algorithm {
        Algorithm::Jacobi => algorithm::fixed_step(coupling, recorder, grid, false),
        Algorithm::GaussSeidel => algorithm::fixed_step(coupling, recorder, grid, true),
        Algorithm::Adaptive { tolerance } => adaptive::run(coupling, recorder, grid, tolerance),
    }
}

/// A failure before the first step.
/// fmi2SetupExperiment on every instance, the system's settings, fmi2EnterInitializationMode
/// on every instance (FMI 2.0 sections 3.2.4 and 4.2.4, the same for both interfaces).
pub(crate) fn enter_initialization(
    coupling: &mut Coupling<'_, FmuSlave>,
    system: &SystemStructure,
    options: &Options,
) -> Result<(), RunError> {
    let fail = |component: &str, error: FmuError| setup_failure(options, component, error);
    for s in coupling.slaves_mut() {
        s.instance
            .setup_experiment(None, options.start, Some(options.stop))
            .map_err(|e| fail(&s.name, e))?;
    }
    for setting in &system.settings {
        let s = coupling.slave_mut(setting.component);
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
    for s in coupling.slaves_mut() {
        s.instance
            .enter_initialization_mode()
            .map_err(|e| fail(&s.name, e))?;
    }
    Ok(())
}

pub(crate) fn setup_failure(options: &Options, component: &str, error: FmuError) -> RunError {
    RunError::Fmu {
        time: options.start,
        component: component.into(),
        error,
        rows: 0,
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
