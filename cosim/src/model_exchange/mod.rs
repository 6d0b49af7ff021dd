//! The Model Exchange master: every component that offers FMI 2.0 Model Exchange is
//! integrated together with the others as one hybrid ODE, by the Dormand–Prince 5(4) pair,
//! its dense output and the Illinois event location of package thermoreg-hybrid (the ones the
//! paper's monolithic models use). Components without Model Exchange are stepped through
//! Co-Simulation at the communication points (a mixed system).
//!
//! # The hybrid ODE
//! - **State**: the continuous states of every ME component, concatenated in declaration
//!   order (`fmi2GetContinuousStates` order within each; [`plan`]).
//! - **Right-hand side** f(t, x): `fmi2SetTime(t)` and `fmi2SetContinuousStates` on each ME
//!   FMU, then the connections propagate outputs to inputs in the order of the feedthrough
//!   dependencies (`fmi2SetReal/...` of the inputs, `fmi2GetReal/...` of the outputs; an
//!   algebraic loop is refused before the run), then `fmi2GetDerivatives`. Only continuous
//!   Real inputs are set here: FMI 2.0 section 3.2.3 allows no other input to be set in
//!   continuous-time mode. Likewise only the continuous Real outputs are read here: a
//!   discrete output changes only at events (section 2.2.7), where all are read. Discrete inputs take their values in event mode: in the event
//!   iteration, at the time events where a held column of the input table changes, and at a
//!   communication point where a Co-Simulation output that feeds one changed.
//! - **Guards**: the event indicators of every ME FMU. An FMI event is a change of sign of an
//!   indicator, in either direction (FMI 2.0 section 3.1): an indicator that was positive at
//!   the start of a step triggers when it becomes <= 0, one that was <= 0 when it becomes
//!   positive. Written as a guard >= 0 of the hybrid integrator (jump set `g >= 0`, flow set
//!   `g < 0` at the step's start), located on the dense output to `event_tol`; the event time
//!   is the bracket's right end, where the indicator has changed sign. The indicators that
//!   changed sign in a step are bracketed earliest estimated crossing first (the secant
//!   between the step's ends), each on what is left of the step before the earliest event
//!   located so far, so that usually one bracket per step is needed. Then every other
//!   indicator is tested at the event found: one whose sign is back at the step's end
//!   (two crossings in the step) but crossed before the event is bracketed there too, and
//!   moves the event earlier (an indicator that crosses an even number of times within a
//!   step, with no other event in it, is not seen: the solver's step is the resolution of
//!   the sign test, as in CVode and the hybrid crate). A probe of the
//!   bracket sets the point only on the FMU that has the indicator and on the FMUs whose
//!   outputs reach its inputs ([`plan::Plan::upstream`]), and reads that FMU's indicators.
//! - **Events** (FMI 2.0 section 3.2.2): state events (an indicator), time events (the
//!   earliest `nextEventTime` of the FMUs, a step ends exactly there) and step events
//!   (`fmi2CompletedIntegratorStep` returns `enterEventMode`). At an event every ME FMU gets
//!   `fmi2EnterEventMode`; then `fmi2NewDiscreteStates` on all, the connections propagated
//!   again, until no FMU sets `newDiscreteStatesNeeded` (at most `max_event_iterations`
//!   rounds, else an error); the states of an FMU that sets
//!   `valuesOfContinuousStatesChanged` are read back; `fmi2EnterContinuousTimeMode` on all.
//!   `terminateSimulation` ends the run there (not an error, as in Co-Simulation).
//! - **Inputs that jump** (a mixed system, below): at a communication point the indicators
//!   are evaluated before and after the Co-Simulation outputs reach the ME inputs; a sign
//!   change is an event there (section 3.2.2: after setting inputs that change the discrete
//!   behaviour, the importer enters event mode and iterates).
//! - In the event iteration a round is repeated while it changes an ME FMU's inputs (a
//!   discrete output of one feeding another): each FMU computes its discrete states from the
//!   inputs of the event instant whatever the order of the components.
//! - After each accepted step, `fmi2CompletedIntegratorStep(noSetFMUStatePriorToCurrentPoint
//!   = true)` on each ME FMU that does not declare `completedIntegratorStepNotNeeded`.
//! - Step-size control as in the monolithic models: Hairer's PI controller (the step loop of
//!   package thermoreg-hybrid, `attempt`), and after an event a fresh starting step when the
//!   flow became more than 4 times faster. A step cut short to land on a time event or on
//!   the end of an interval is followed by the step proposed before the cut (or the
//!   controller's, if larger), not by one grown from the cut step.
//! - A step allocates nothing once the run is warm (the stages, the dense output, the
//!   indicator and input buffers are kept between steps; `tests/allocations_model_exchange.rs`).
//!   An FMU without continuous states (a time-event source) is integrated with one dummy
//!   state whose derivative is 0, so that the same loop locates its indicators and time
//!   events.
//!
//! # Scaled states
//! FMI 2.0 section 3.2.2 suggests the nominals of `fmi2GetNominalsOfContinuousStates` for
//! the absolute tolerances, atol_i = atol * nominal_i, and fmpy's CVode does so. The
//! integrator has one atol, so the solver's state is x_i / nominal_i (and its right-hand side
//! f_i / nominal_i): the error norm of DOPRI5 weighs err_i by 1 / (atol * nominal_i +
//! rtol |x_i|), which is that tolerance. Nominals of 1 change no bit (a product and a
//! quotient by 1 are exact). They are read after the initial event iteration and again from
//! an FMU that sets `nominalsOfContinuousStatesChanged`; one that is not > 0 is an error.
//! The project's plants declare 10 for their temperatures (degC), the regulator 1 for its
//! voltages; [`ModelExchangeOptions::nominals`] `= false` gives every state `atol`, as the
//! monolithic models do.
//!
//! # Initialization (FMI 2.0 section 3.2.4)
//! `fmi2Instantiate` (fmi2ModelExchange, or fmi2CoSimulation for the others),
//! `fmi2SetupExperiment(no tolerance, start, stop)`, the settings, `fmi2EnterInitializationMode`,
//! the exchange of initial values (N Gauss–Seidel sweeps, as the Co-Simulation master),
//! `fmi2ExitInitializationMode`, then the initial event iteration of the ME FMUs
//! (`fmi2NewDiscreteStates` until none needs more), `fmi2EnterContinuousTimeMode`, and
//! `fmi2GetContinuousStates`: the initial state.
//!
//! # Communication and output
//! Without Co-Simulation components the ODE is integrated in one go from start to stop; the
//! rows lie on the communication grid t0 + n*step (every `output_interval`) and are taken from
//! the dense output (the FMUs are set to the interpolated state at the row's time and their
//! outputs read): a row at an event instant shows the values after the event, as in the
//! monolithic models. With Co-Simulation components, at each communication point t_n: the
//! CS components take their inputs from the outputs at t_n and step to t_{n+1} (Jacobi); the
//! ME part is integrated over [t_n, t_{n+1}] with the CS outputs of t_n held; then the CS
//! outputs at t_{n+1} are read, and the ME integration restarts there (its inputs jumped).
//! The CSV and the observers are the Co-Simulation master's; a failure keeps the rows written.

mod plan;

use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

use fmi2_import::{FmuError, Instance, StepOutcome};
use thermoreg_hybrid::{attempt, control, dopri5, root, Accepted, AttemptError};

use crate::algorithm::{end_here, Grid, PROGRESS_EVERY};
use crate::connections::{gauss_seidel_order, Layout, Probe};
use crate::coupling::Coupling;
use crate::error::RunError;
use crate::execution::Summary;
use crate::input::InputTable;
use crate::number::number;
use crate::observer::{Observer, Recorder, TimeGrid};
use crate::options::{self, Algorithm, ModelExchangeOptions, Options};
use crate::slave::{Batch, FmuSlave, Slave};
use crate::system_structure::SystemStructure;
use plan::Plan;

/// A prepared Model Exchange run: instances made and initialized (module doc).
pub struct Execution<'a> {
    coupling: Coupling<'a, FmuSlave>,
    plan: Plan,
    options: Options,
    solver: ModelExchangeOptions,
    probes: Vec<Probe>,
    columns: Vec<String>,
    row: Vec<f64>,
    /// The state after initialization, scaled (module doc, "Scaled states").
    x0: Vec<f64>,
    /// The nominal of each state after initialization (1 when not scaled).
    nominal: Vec<f64>,
    next_event: Option<f64>,
    stop: Option<Arc<AtomicBool>>,
    /// The ME FMU that asked to terminate in the initial event iteration.
    ended_at_start: Option<usize>,
}

/// The hybrid ODE over the coupling: evaluations of the right-hand side and the indicators.
struct Ode<'c, 'a> {
    coupling: &'c mut Coupling<'a, FmuSlave>,
    plan: &'c Plan,
    /// The time whose point the FMUs hold (set and propagated), if known.
    at: Option<f64>,
    /// The time and the FMU of the last probe ([`Ode::indicators_of`]) when the FMUs hold
    /// that FMU's point and no full one.
    probed: Option<(f64, usize)>,
    /// Whether the states are scaled by their nominals ([`ModelExchangeOptions::nominals`]).
    scaled: bool,
    /// The nominal of each state (module doc, "Scaled states"); 1 when not scaled.
    nominal: Vec<f64>,
    /// The FMUs' states of the point being set: the solver's scaled states times the
    /// nominals (kept, so that an evaluation does not allocate).
    unscaled: Vec<f64>,
    /// The values of one component's continuous inputs ([`plan::ContinuousReals`]), kept
    /// for the same reason.
    continuous: Vec<f64>,
    /// The values of one component's continuous outputs ([`plan::ContinuousReals`]).
    outputs: Vec<f64>,
    /// The event iteration's buffers, kept so that an event allocates nothing once warm:
    /// per component whether its states are to be read back, the components asking for
    /// another round, the inputs before and after a round.
    changed: Vec<bool>,
    asking: Vec<usize>,
    before: Vec<InputValues>,
    after: Vec<InputValues>,
}

impl<'c, 'a> Ode<'c, 'a> {
    fn new(
        coupling: &'c mut Coupling<'a, FmuSlave>,
        plan: &'c Plan,
        nominal: Vec<f64>,
        scaled: bool,
    ) -> Self {
        Ode {
            plan,
            at: None,
            probed: None,
            scaled,
            unscaled: vec![0.0; nominal.len()],
            nominal,
            continuous: Vec::with_capacity(
                plan.continuous_inputs
                    .iter()
                    .flatten()
                    .map(|c| c.vrs.len())
                    .max()
                    .unwrap_or(0),
            ),
            outputs: vec![
                0.0;
                plan.continuous_outputs
                    .iter()
                    .flatten()
                    .map(|c| c.vrs.len())
                    .max()
                    .unwrap_or(0)
            ],
            changed: vec![false; coupling.simulators().len()],
            asking: Vec::with_capacity(coupling.simulators().len()),
            before: Vec::new(),
            after: Vec::new(),
            coupling,
        }
    }
}

impl Ode<'_, '_> {
    fn fmu(&self, t: f64, s: usize, e: FmuError) -> RunError {
        self.coupling.fmu_error(t, s, e)
    }

    /// Sets time and states (the solver's `x` times the nominals) of every ME FMU and
    /// propagates the connections.
    fn set_point(&mut self, t: f64, x: &[f64]) -> Result<(), RunError> {
        self.set_point_for(t, x, None)
    }

    /// [`Ode::set_point`]; with `only = Some(s)` just what the event indicators of FMU `s`
    /// need ([`Plan::upstream`]): time and states of `s` and of the FMUs upstream of it, their
    /// outputs and `s`'s inputs. The others keep the point they had, so the FMUs then hold
    /// no one point (`at` is `None`).
    fn set_point_for(&mut self, t: f64, x: &[f64], only: Option<usize>) -> Result<(), RunError> {
        for (u, (x, n)) in self.unscaled.iter_mut().zip(x.iter().zip(&self.nominal)) {
            *u = x * n;
        }
        let plan = self.plan;
        for k in 0..plan.order.len() {
            let s = plan.order[k];
            if only.is_some_and(|o| s != o && !plan.upstream[o][s]) {
                continue;
            }
            let range = self.plan.states[s].clone();
            let instance = &mut self.coupling.slave_mut(s).instance;
            let unscaled = &self.unscaled;
            let result = instance.set_time(t).and_then(|()| {
                if range.is_empty() {
                    Ok(())
                } else {
                    instance.set_continuous_states(&unscaled[range])
                }
            });
            result.map_err(|e| self.fmu(t, s, e))?;
        }
        self.propagate(t, Mode::ContinuousTime, only)?;
        self.at = if only.is_none() { Some(t) } else { None };
        self.probed = only.map(|s| (t, s));
        Ok(())
    }

    /// Outputs to inputs among the ME FMUs (CS outputs are held): first every ME FMU's
    /// outputs, current for those that depend on the time and the states only; then, in the
    /// plan's order, each FMU's inputs, and the outputs again of an FMU whose connected
    /// outputs feed through from its inputs.
    /// In continuous-time mode only the continuous Real inputs reach the FMUs (FMI 2.0
    /// section 3.2.3); the others are fed to the exchange buffers and set at the next event.
    /// And only the continuous Real outputs are read there: the others change at events only.
    /// `only = Some(s)`: the outputs of the FMUs upstream of `s`, and the inputs of `s` and
    /// of those of them whose outputs feed through ([`Ode::set_point_for`]).
    fn propagate(&mut self, t: f64, mode: Mode, only: Option<usize>) -> Result<(), RunError> {
        let plan = self.plan;
        let read = |s: usize| only.map_or(true, |o| plan.upstream[o][s]);
        let set = |s: usize| {
            only.map_or(true, |o| {
                s == o || (plan.upstream[o][s] && plan.feeds_through[s])
            })
        };
        for k in 0..plan.order.len() {
            let s = plan.order[k];
            if read(s) {
                self.get_outputs(s, t, mode)?;
            }
        }
        for _ in 0..plan.sweeps {
            for k in 0..plan.order.len() {
                let s = plan.order[k];
                if !set(s) {
                    continue;
                }
                self.coupling.feed(s, t);
                self.set_inputs(s, t, mode)?;
                if plan.feeds_through[s] && read(s) {
                    self.get_outputs(s, t, mode)?;
                }
            }
        }
        Ok(())
    }

    /// Reads component `s`'s connected outputs into its exchange buffer: all of them in
    /// event mode, the continuous Reals only in continuous-time mode.
    fn get_outputs(&mut self, s: usize, t: f64, mode: Mode) -> Result<(), RunError> {
        let Some(c) = self.plan.continuous_outputs[s].as_ref() else {
            return self.coupling.get_outputs(s, t);
        };
        if mode == Mode::Event {
            return self.coupling.get_outputs(s, t);
        }
        if c.vrs.is_empty() {
            return Ok(());
        }
        let (slave, outputs) = self.coupling.real_outputs_mut(s);
        let values = &mut self.outputs[..c.vrs.len()];
        let result = slave.instance.get_real(&c.vrs, values);
        for (&i, &v) in c.index.iter().zip(values.iter()) {
            outputs[i] = v;
        }
        result.map_err(|e| self.fmu(t, s, e))
    }

    /// Sets component `s`'s connected inputs from its exchange buffer: all of them in event
    /// mode, the continuous Reals only in continuous-time mode.
    fn set_inputs(&mut self, s: usize, t: f64, mode: Mode) -> Result<(), RunError> {
        let Some(c) = self.plan.continuous_inputs[s].as_ref() else {
            return self.coupling.set_inputs(s, t);
        };
        if mode == Mode::Event {
            return self.coupling.set_inputs(s, t);
        }
        if c.vrs.is_empty() {
            return Ok(());
        }
        let inputs = self.coupling.simulators()[s].inputs();
        self.continuous.clear();
        self.continuous
            .extend(c.index.iter().map(|&i| inputs.real[i]));
        let result = self
            .coupling
            .slave_mut(s)
            .instance
            .set_real(&c.vrs, &self.continuous);
        result.map_err(|e| self.fmu(t, s, e))
    }

    /// Whether a value fed into an input that only event mode may set (a discrete input) is
    /// not the one `before` holds ([`Ode::input_values`]).
    fn discrete_inputs_changed(&self, before: &[InputValues]) -> bool {
        self.plan.order.iter().zip(before).any(|(&s, b)| {
            let Some(c) = self.plan.continuous_inputs[s].as_ref() else {
                return false;
            };
            let now = &self.coupling.simulators()[s].inputs();
            let held_real = |i: &usize| !c.index.contains(i);
            now.integer != b.integer
                || now.boolean != b.boolean
                || now.string != b.string
                || (0..now.real.len())
                    .filter(held_real)
                    .any(|i| now.real[i].to_bits() != b.real[i])
        })
    }

    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), RunError> {
        self.set_point(t, x)?;
        self.derivatives_here(t, dx)
    }

    /// The derivatives at the point the FMUs hold (`at`), scaled.
    fn derivatives_here(&mut self, t: f64, dx: &mut [f64]) -> Result<(), RunError> {
        for k in 0..self.plan.order.len() {
            let s = self.plan.order[k];
            let range = self.plan.states[s].clone();
            if range.is_empty() {
                continue;
            }
            let instance = &mut self.coupling.slave_mut(s).instance;
            instance
                .get_derivatives(&mut dx[range])
                .map_err(|e| self.fmu(t, s, e))?;
        }
        for (d, n) in dx.iter_mut().zip(&self.nominal) {
            *d /= n;
        }
        // The dummy state of a system without states (module doc).
        if self.plan.nx == 0 {
            dx[0] = 0.0;
        }
        Ok(())
    }

    fn indicators(&mut self, t: f64, x: &[f64], z: &mut [f64]) -> Result<(), RunError> {
        if self.at != Some(t) {
            self.set_point(t, x)?;
        }
        for k in 0..self.plan.order.len() {
            let s = self.plan.order[k];
            let range = self.plan.indicators[s].clone();
            if range.is_empty() {
                continue;
            }
            let instance = &mut self.coupling.slave_mut(s).instance;
            instance
                .get_event_indicators(&mut z[range])
                .map_err(|e| self.fmu(t, s, e))?;
        }
        Ok(())
    }

    /// The event indicators of FMU `s` alone at `(t, x)`, into its part of `z`: the point
    /// set only as far as they need it ([`Ode::set_point_for`]).
    fn indicators_of(
        &mut self,
        t: f64,
        x: &[f64],
        s: usize,
        z: &mut [f64],
    ) -> Result<(), RunError> {
        if self.at != Some(t) && self.probed != Some((t, s)) {
            self.set_point_for(t, x, Some(s))?;
        }
        let range = self.plan.indicators[s].clone();
        let instance = &mut self.coupling.slave_mut(s).instance;
        instance
            .get_event_indicators(&mut z[range])
            .map_err(|e| self.fmu(t, s, e))
    }

    /// The FMUs' states or inputs changed: they hold no point the solver knows.
    fn forget(&mut self) {
        self.at = None;
        self.probed = None;
    }

    /// The component whose event indicators include number `k` of all.
    fn owner(&self, k: usize) -> usize {
        (0..self.plan.indicators.len())
            .find(|&s| self.plan.indicators[s].contains(&k))
            .unwrap_or(0)
    }

    /// Where in (t, upper] indicator `k` crosses zero, its guard being g0 at t and g1 >= 0 at
    /// upper (`state_at` gives the state anywhere in the step): a bracket whose probes set
    /// only the point the FMU of indicator k needs, and read only its indicators into `z`.
    #[allow(clippy::too_many_arguments)]
    fn locate(
        &mut self,
        k: usize,
        z0k: f64,
        (t, upper): (f64, f64),
        (g0, g1): (f64, f64),
        event_tol: f64,
        state_at: &impl Fn(f64, &mut Vec<f64>),
        probe: &mut Vec<f64>,
        z: &mut [f64],
    ) -> Result<f64, RunError> {
        let owner = self.owner(k);
        let mut failure = None;
        let (_, te) = root::bracket(
            |s| {
                if failure.is_some() {
                    return 0.0;
                }
                state_at(s, probe);
                match self.indicators_of(s, probe, owner, z) {
                    Ok(()) => guard(z0k, z[k]),
                    Err(e) => {
                        failure = Some(e);
                        0.0
                    }
                }
            },
            t,
            upper,
            g0,
            g1,
            event_tol,
        );
        failure.map_or(Ok(te), Err)
    }

    /// The error for indicator `k` (of all) being NaN at `t`: its sign, and so its events,
    /// would be lost.
    fn nan_indicator(&self, t: f64, k: usize) -> RunError {
        let s = self.owner(k);
        RunError::Step {
            time: t,
            message: format!(
                "component '{}': fmi2GetEventIndicators gives indicator {} (of its {}) NaN, so its state events cannot be located",
                self.coupling.slave(s).name,
                k - self.plan.indicators[s].start + 1,
                self.plan.indicators[s].len()
            ),
            rows: 0,
        }
    }

    /// `fmi2GetContinuousStates` of FMU `s` into its part of the solver's `x`, scaled.
    fn read_states(&mut self, t: f64, s: usize, x: &mut [f64]) -> Result<(), RunError> {
        let range = self.plan.states[s].clone();
        if range.is_empty() {
            return Ok(());
        }
        self.coupling
            .slave_mut(s)
            .instance
            .get_continuous_states(&mut x[range.clone()])
            .map_err(|e| self.fmu(t, s, e))?;
        for (x, n) in x[range.clone()].iter_mut().zip(&self.nominal[range]) {
            *x /= n;
        }
        Ok(())
    }

    /// `fmi2GetNominalsOfContinuousStates` of FMU `s`; FMI 2.0 section 3.2.2 requires each to
    /// be > 0 (a finite one, to scale by).
    fn read_nominals(&mut self, t: f64, s: usize) -> Result<(), RunError> {
        let range = self.plan.states[s].clone();
        if range.is_empty() {
            return Ok(());
        }
        let nominal = &mut self.nominal[range.clone()];
        self.coupling
            .slave_mut(s)
            .instance
            .get_nominals_of_continuous_states(nominal)
            .map_err(|e| self.coupling.fmu_error(t, s, e))?;
        if let Some(i) = nominal.iter().position(|n| !(*n > 0.0 && n.is_finite())) {
            let md = self.coupling.slave(s).name.clone();
            let state = self.plan.state_names[s]
                .get(i)
                .cloned()
                .unwrap_or_else(|| format!("number {}", i + 1));
            return Err(RunError::Step {
                time: t,
                message: format!(
                    "component '{md}': fmi2GetNominalsOfContinuousStates gives the state {state} the nominal {}; FMI 2.0 section 3.2.2 requires a nominal > 0",
                    number(nominal[i])
                ),
                rows: 0,
            });
        }
        Ok(())
    }

    /// The values last set on the ME FMUs' inputs (Reals by their bits, so that a NaN
    /// equals itself), to tell whether a propagation changed any; into `out`, whose
    /// buffers are reused.
    fn input_values(&self, out: &mut Vec<InputValues>) {
        out.resize_with(self.plan.order.len(), InputValues::default);
        for (o, &s) in out.iter_mut().zip(&self.plan.order) {
            let b = &self.coupling.simulators()[s].inputs();
            o.real.clear();
            o.real.extend(b.real.iter().map(|v| v.to_bits()));
            o.integer.clone_from(&b.integer);
            o.boolean.clone_from(&b.boolean);
            o.string.clone_from(&b.string);
        }
    }

    /// Calls `f` on every ME FMU in order.
    fn each(
        &mut self,
        t: f64,
        mut f: impl FnMut(&mut Instance) -> Result<(), FmuError>,
    ) -> Result<(), RunError> {
        for k in 0..self.plan.order.len() {
            let s = self.plan.order[k];
            f(&mut self.coupling.slave_mut(s).instance).map_err(|e| self.fmu(t, s, e))?;
        }
        Ok(())
    }

    /// The event iteration at `t` (module doc) from event mode: updates `x` where the FMUs
    /// changed their states; returns the earliest next time event and whether an FMU asked
    /// to terminate (which). Leaves every ME FMU in continuous-time mode unless it terminates.
    fn event_iteration(
        &mut self,
        t: f64,
        x: &mut [f64],
        max_iterations: u32,
    ) -> Result<(Option<f64>, Option<usize>), RunError> {
        let mut changed = std::mem::take(&mut self.changed);
        changed.fill(false);
        let mut asking = std::mem::take(&mut self.asking);
        let mut before = std::mem::take(&mut self.before);
        let mut after = std::mem::take(&mut self.after);
        let result = self.event_rounds(
            t,
            x,
            max_iterations,
            &mut changed,
            &mut asking,
            &mut before,
            &mut after,
        );
        self.changed = changed;
        self.asking = asking;
        self.before = before;
        self.after = after;
        result
    }

    /// [`Ode::event_iteration`] with its buffers.
    #[allow(clippy::too_many_arguments)]
    fn event_rounds(
        &mut self,
        t: f64,
        x: &mut [f64],
        max_iterations: u32,
        changed: &mut [bool],
        asking: &mut Vec<usize>,
        before: &mut Vec<InputValues>,
        after: &mut Vec<InputValues>,
    ) -> Result<(Option<f64>, Option<usize>), RunError> {
        let mut next_event: Option<f64>;
        let mut rounds = 0;
        // Discrete inputs fed in continuous-time mode reached the buffers only (section
        // 3.2.3): they are set now, before the first fmi2NewDiscreteStates computes from them.
        if self.plan.continuous_inputs.iter().any(Option::is_some) {
            self.propagate(t, Mode::Event, None)?;
        }
        loop {
            rounds += 1;
            // The FMUs that ask for another round: by newDiscreteStatesNeeded, or by inputs
            // that changed in this one.
            asking.clear();
            self.input_values(before);
            next_event = None;
            for k in 0..self.plan.order.len() {
                let s = self.plan.order[k];
                let info = self
                    .coupling
                    .slave_mut(s)
                    .instance
                    .new_discrete_states()
                    .map_err(|e| self.fmu(t, s, e))?;
                if info.new_discrete_states_needed {
                    asking.push(s);
                }
                // New nominals rescale the solver's states: read them again too.
                let rescaled = self.scaled && info.nominals_of_continuous_states_changed;
                changed[s] |= info.values_of_continuous_states_changed || rescaled;
                if rescaled {
                    self.read_nominals(t, s)?;
                }
                if info.terminate_simulation {
                    log::info!(
                        "component '{}' ended the simulation (terminateSimulation) at t = {} s",
                        self.coupling.slave(s).name,
                        number(t)
                    );
                    return Ok((None, Some(s)));
                }
                if let Some(te) = info.next_event_time {
                    next_event = Some(next_event.map_or(te, |n: f64| n.min(te)));
                }
            }
            // Discrete outputs may have changed: the inputs of the others with them. An FMU
            // whose inputs changed in event mode computes its discrete states again
            // (fmi2NewDiscreteStates, FMI 2.0 section 3.2.2), so the round is repeated; the
            // order of the components within a round does not matter then.
            self.propagate(t, Mode::Event, None)?;
            self.input_values(after);
            for (k, (b, a)) in before.iter().zip(after.iter()).enumerate() {
                let s = self.plan.order[k];
                if a != b && !asking.contains(&s) {
                    asking.push(s);
                }
            }
            if asking.is_empty() {
                break;
            }
            if rounds >= max_iterations {
                let names: Vec<String> = asking
                    .iter()
                    .map(|&s| format!("'{}'", self.coupling.slave(s).name))
                    .collect();
                return Err(RunError::Step {
                    time: t,
                    message: format!(
                        "the event iteration did not end after {max_iterations} rounds of fmi2NewDiscreteStates: component {} still set newDiscreteStatesNeeded or had its inputs changed in the last round",
                        names.join(", ")
                    ),
                    rows: 0,
                });
            }
        }
        self.each(t, |i| i.enter_continuous_time_mode())?;
        // Whether the FMUs hold exactly the point (t, x): the last round propagated every
        // output to the inputs and changed none, and x has the states they have, except
        // where a state was read back over a nominal other than 1: (S / n) * n need not be
        // S, and the next set_point would give the FMU (S / n) * n. Then the point is set
        // again, so that the restart evaluates what every later stage evaluates.
        let mut exact = true;
        for k in 0..self.plan.order.len() {
            let s = self.plan.order[k];
            if changed[s] {
                self.read_states(t, s, x)?;
                exact &= self.nominal[self.plan.states[s].clone()]
                    .iter()
                    .all(|&n| n == 1.0);
            }
        }
        self.at = exact.then_some(t);
        self.probed = None;
        Ok((next_event.filter(|&te| te > t), None))
    }
}

/// The mode the ME FMUs are in when inputs are set (FMI 2.0 section 3.2.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    ContinuousTime,
    Event,
}

/// A copy of one FMU's input values ([`Ode::input_values`]).
#[derive(PartialEq, Default)]
struct InputValues {
    real: Vec<u64>,
    integer: Vec<i32>,
    boolean: Vec<i32>,
    string: Vec<String>,
}

/// The earlier of two time events.
fn earliest(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

/// Whether an indicator changed sign from `before` to `after`: FMI 2.0 section 3.1 separates
/// the domains z > 0 and z <= 0.
fn sign_changed(before: f64, after: f64) -> bool {
    (before > 0.0) != (after > 0.0)
}

/// The sign-change guard of indicator value `z`, which was `z0` at the step's start (module
/// doc): negative while the sign has not changed, >= 0 once it has.
#[inline]
fn guard(z0: f64, z: f64) -> f64 {
    if z0 > 0.0 {
        -z
    } else if z > 0.0 {
        z
    } else {
        z.min(-f64::MIN_POSITIVE)
    }
}

/// What a run's stepping did, for the summary.
#[derive(Default)]
struct Counts {
    accepted: u64,
    rejected: u64,
    smallest: f64,
    largest: f64,
    events: u64,
}

/// The integrator's state between calls of [`Solver::advance`].
struct Solver {
    t: f64,
    /// The state at `t`, scaled by the nominals (module doc, "Scaled states").
    x: Vec<f64>,
    /// The right-hand side at (`t`, `x`): DOPRI5's first stage (first same as last).
    k1: Vec<f64>,
    /// The event indicators at (`t`, `x`): the signs the next step's changes are taken from.
    z0: Vec<f64>,
    /// The next step's size.
    h: f64,
    /// The PI controller's memory of the last accepted error.
    facold: f64,
    /// The earliest time event ahead (`nextEventTime`).
    next_event: Option<f64>,
    counts: Counts,
    /// Output rows: the next one is at `grid.time(next_row * grid.every)`.
    next_row: u64,
    /// The last step and its stages: buffers kept between steps, as are the ones below,
    /// so that a step allocates nothing.
    step: dopri5::Step<Vec<f64>>,
    stages: dopri5::Stages<Vec<f64>>,
    /// A state on the step's dense output (a bracket's probe, a row).
    probe: Vec<f64>,
    /// The indicators at the step's end, at the located event, at a bracket's probe.
    z1: Vec<f64>,
    z_event: Vec<f64>,
    z: Vec<f64>,
    /// The indicators that changed sign in the step, with their estimated crossing (the
    /// fraction of the step).
    crossed: Vec<(f64, usize)>,
}

/// Why [`Solver::advance`] returned before its end time.
enum Stopped {
    /// An FMU asked to terminate at this time.
    Terminated(f64, usize),
    /// Interrupted (`stop_on`); the recorder knows when.
    Interrupted,
}

impl<'a> Execution<'a> {
    /// Instantiates every component (Model Exchange where offered), applies the settings and
    /// initializes them (module doc).
    pub fn new(
        system: &'a SystemStructure,
        inputs: Option<&'a InputTable>,
        options: Options,
        solver: ModelExchangeOptions,
    ) -> Result<Self, RunError> {
        options::check_times(&options)?;
        solver.check()?;
        if options.algorithm != Algorithm::Jacobi {
            return Err(RunError::Setup(format!(
                "--interface me integrates the Model Exchange components together and steps the others by Jacobi; --algorithm {} is for --interface cs",
                options.algorithm.name()
            )));
        }
        let plan = Plan::new(system, solver.lenient)?;
        let mut layout = Layout::new(system, inputs, &options)?;
        let n = system.components.len();
        let sweep_order = gauss_seidel_order(n, &layout.edges);
        let setup = |name: &str, e: FmuError| RunError::Fmu {
            time: options.start,
            component: name.into(),
            error: e,
            rows: 0,
        };
        let mut units = Vec::with_capacity(n);
        for (c, &me) in system.components.iter().zip(&plan.me) {
            let instance = if me {
                c.fmu
                    .instantiate_model_exchange(&c.name, options.fmu_logging)
            } else {
                log::info!(
                    "component '{}' ({}) has no Model Exchange: stepped through Co-Simulation",
                    c.name,
                    c.fmu.label()
                );
                c.fmu.instantiate(&c.name, options.fmu_logging)
            }
            .map_err(|e| setup(&c.name, e))?;
            // The Co-Simulation master's slave: its batches move every type, Strings too.
            units.push(FmuSlave::new(c.name.clone(), instance));
        }
        let coupling = Coupling::new(units, &mut layout, inputs, sweep_order);
        let mut plan = plan;
        let batches: Vec<&Batch> = coupling.simulators().iter().map(|u| u.inputs()).collect();
        let held: Vec<Vec<usize>> = (0..n).map(|s| coupling.held_columns(s)).collect();
        plan.split_inputs(system, &batches, &held, coupling.input_table());
        let outputs: Vec<&Batch> = coupling.simulators().iter().map(|u| u.outputs()).collect();
        plan.split_outputs(system, &outputs);
        let mut execution = Execution {
            coupling,
            row: vec![0.0; layout.probes.len()],
            probes: layout.probes,
            columns: layout.columns,
            x0: vec![0.0; plan.nx.max(1)],
            nominal: vec![1.0; plan.nx.max(1)],
            plan,
            options,
            solver,
            next_event: None,
            stop: None,
            ended_at_start: None,
        };
        execution.initialize(system)?;
        Ok(execution)
    }

    fn initialize(&mut self, system: &SystemStructure) -> Result<(), RunError> {
        let options = &self.options;
        let fail = |component: &str, error: FmuError| {
            crate::execution::setup_failure(options, component, error)
        };
        crate::execution::enter_initialization(&mut self.coupling, system, options)?;
        let t0 = options.start;
        self.coupling.sweep(t0)?;
        for s in self.coupling.slaves_mut() {
            s.instance
                .exit_initialization_mode()
                .map_err(|e| fail(&s.name, e))?;
        }
        // Every output at t0, the CS components' too, exchanged again now that the ME FMUs
        // are in event mode, where they take every input (section 3.2.3); after the event
        // iteration they take continuous inputs only.
        self.coupling.sweep(t0)?;
        // The ME FMUs are in event mode now: the initial event iteration (section 3.2.4).
        let nx = self.plan.nx.max(1);
        let mut ode = Ode::new(
            &mut self.coupling,
            &self.plan,
            vec![1.0; nx],
            self.solver.nominals,
        );
        let mut x = vec![0.0; nx];
        let (next_event, terminated) =
            ode.event_iteration(t0, &mut x, self.solver.max_event_iterations)?;
        for k in 0..self.plan.order.len() {
            let s = self.plan.order[k];
            if ode.scaled {
                ode.read_nominals(t0, s)?;
            }
            ode.read_states(t0, s, &mut x)?;
        }
        self.nominal = ode.nominal;
        self.x0 = x;
        self.next_event = earliest(next_event, self.plan.next_input_event(t0));
        self.ended_at_start = terminated;
        Ok(())
    }

    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// The ME components in the order an evaluation propagates them.
    pub fn order(&self) -> Vec<String> {
        self.plan
            .order
            .iter()
            .map(|&s| self.coupling.slave(s).name.clone())
            .collect()
    }

    /// As [`crate::Execution::stop_on`]: the run ends after the step during which `stop`
    /// becomes true.
    pub fn stop_on(&mut self, stop: Arc<AtomicBool>) {
        self.stop = Some(stop);
    }

    /// Runs to the stop time (module doc), telling `observer`, and terminates the FMUs. On
    /// failure the observer is finished too, so the rows so far are on disk.
    pub fn run(&mut self, observer: &mut dyn Observer) -> Result<Summary, RunError> {
        let wall = Instant::now();
        let mut recorder = Recorder::new(observer, &self.probes, &mut self.row);
        recorder.stop_on(self.stop.as_deref());
        let grid = Grid::new(&self.options);
        let mut solver = Solver {
            t: self.options.start,
            x: self.x0.clone(),
            k1: vec![0.0; self.x0.len()],
            z0: vec![0.0; self.plan.nz],
            h: self.solver.max_step,
            facold: control::FACOLD_START,
            next_event: self.next_event,
            counts: Counts {
                smallest: f64::INFINITY,
                ..Counts::default()
            },
            next_row: 0,
            step: dopri5::Step::zeros_like(&self.x0),
            stages: dopri5::Stages::zeros_like(&self.x0),
            probe: vec![0.0; self.x0.len()],
            z1: vec![0.0; self.plan.nz],
            z_event: vec![0.0; self.plan.nz],
            z: vec![0.0; self.plan.nz],
            crossed: Vec::with_capacity(self.plan.nz),
        };
        let result = run(
            &mut self.coupling,
            &self.plan,
            &self.solver,
            &mut recorder,
            &self.columns,
            grid,
            &mut solver,
            self.ended_at_start,
            &self.nominal,
        );
        let result = result.map_err(|e| e.after_rows(recorder.rows));
        let rows = recorder.rows;
        let interrupted_at = recorder.interrupted_at;
        let ended = recorder.ended.take();
        let finished = observer.finish();
        result?;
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
        let c = &solver.counts;
        log::info!(
            "Model Exchange: {} steps, {} rejected, {} events",
            c.accepted,
            c.rejected,
            c.events
        );
        Ok(Summary {
            algorithm: "model-exchange (dopri5)",
            order: self.order(),
            steps: c.accepted,
            rejected_steps: c.rejected,
            rows,
            smallest_step: if c.accepted == 0 { 0.0 } else { c.smallest },
            largest_step: c.largest,
            simulated_time: t - self.options.start,
            wall_time: wall.elapsed(),
            interrupted_at,
            ended,
        })
    }
}

/// Runs `system` through Model Exchange from start to stop: instantiate, initialize,
/// integrate, terminate.
pub fn simulate(
    system: &SystemStructure,
    inputs: Option<&InputTable>,
    options: Options,
    solver: ModelExchangeOptions,
    observer: &mut dyn Observer,
) -> Result<Summary, RunError> {
    let mut execution = Execution::new(system, inputs, options, solver)?;
    execution.run(observer)
}

/// The row at t0, then the integration (and the CS components' steps) to the stop.
#[allow(clippy::too_many_arguments)]
fn run(
    coupling: &mut Coupling<'_, FmuSlave>,
    plan: &Plan,
    options: &ModelExchangeOptions,
    recorder: &mut Recorder<'_>,
    columns: &[String],
    grid: Grid,
    solver: &mut Solver,
    ended_at_start: Option<usize>,
    nominal: &[f64],
) -> Result<(), RunError> {
    let types = recorder.types();
    recorder.observer.layout(
        &types,
        TimeGrid {
            start: grid.t0,
            step: grid.h,
        },
    );
    recorder
        .observer
        .start(columns)
        .map_err(|error| RunError::Output {
            time: grid.t0,
            error,
            rows: 0,
        })?;
    recorder.record_mixed(coupling, grid.t0, &plan.me)?;
    solver.next_row = 1;
    if let Some(s) = ended_at_start {
        recorder.ended = Some(crate::execution::Ended {
            component: coupling.slave(s).name.clone(),
            time: grid.t0,
            how: crate::execution::EndedBy::TerminateSimulation,
        });
        return Ok(());
    }
    let cs: Vec<usize> = (0..coupling.simulators().len())
        .filter(|&s| !plan.me[s])
        .collect();
    let mut ode = Ode::new(coupling, plan, nominal.to_vec(), options.nominals);
    solver.restart(&mut ode, options, true)?;
    let stop = grid.time(grid.steps);
    let outcome = if cs.is_empty() {
        let outcome = solver.advance(&mut ode, options, recorder, grid, stop)?;
        if outcome.is_none() {
            ode.set_point(stop, &solver.x)?;
            recorder.record_mixed(ode.coupling, stop, &ode.plan.me)?;
        }
        outcome
    } else {
        let mut outcome = None;
        for n in 0..grid.steps {
            let (t, t1) = (grid.time(n), grid.time(n + 1));
            // The CS components: inputs from the outputs at t_n, one step (Jacobi). The
            // restart's trial evaluations may have left the ME FMUs elsewhere.
            if ode.at != Some(t) {
                ode.set_point(t, &solver.x)?;
            }
            for &s in &cs {
                ode.coupling.feed(s, t);
                ode.coupling.set_inputs(s, t)?;
            }
            for &s in &cs {
                match ode.coupling.slave_mut(s).do_step(t, grid.h, true) {
                    Ok(StepOutcome::Completed) => {}
                    Ok(StepOutcome::Discarded) => {
                        let status = ode
                            .coupling
                            .slave_mut(s)
                            .after_discard()
                            .map_err(|e| ode.coupling.fmu_error(t, s, e))?;
                        if status.terminated {
                            end_here(ode.coupling, recorder, s, t, status)?;
                            return Ok(());
                        }
                        return Err(RunError::Step {
                            time: t,
                            message: format!(
                                "component '{}' discarded the step of {} s (fmi2Discard); a Model Exchange run steps its Co-Simulation components with a fixed step and cannot shorten it: use a smaller --step",
                                ode.coupling.slave(s).name,
                                number(grid.h)
                            ),
                            rows: 0,
                        });
                    }
                    Err(e) => return Err(ode.coupling.fmu_error(t, s, e)),
                }
            }
            outcome = solver.advance(&mut ode, options, recorder, grid, t1)?;
            if outcome.is_some() {
                break;
            }
            if let Some(s) = solver.inputs_jump(&mut ode, options, &cs, t1)? {
                outcome = Some(Stopped::Terminated(t1, s));
                break;
            }
            if (n + 1) % grid.every == 0 || n + 1 == grid.steps {
                // The restart's trial evaluations left the FMUs elsewhere.
                if ode.at != Some(t1) {
                    ode.set_point(t1, &solver.x)?;
                }
                recorder.record_mixed(ode.coupling, t1, &ode.plan.me)?;
                solver.next_row += 1;
            }
            if recorder.interrupted(t1) {
                return Ok(());
            }
        }
        outcome
    };
    match outcome {
        Some(Stopped::Terminated(t, s)) => {
            // The FMUs hold the point at t (the event iteration or the step's end set it);
            // fmi2SetContinuousStates is not allowed in event mode. An FMU that ended the
            // run in the middle of an event iteration may have changed its outputs since
            // they were last read (fmi2Get* is allowed in event mode).
            for k in 0..ode.plan.order.len() {
                ode.coupling.get_outputs(ode.plan.order[k], t)?;
            }
            recorder.record_mixed(ode.coupling, t, &ode.plan.me)?;
            recorder.ended = Some(crate::execution::Ended {
                component: ode.coupling.slave(s).name.clone(),
                time: t,
                how: crate::execution::EndedBy::TerminateSimulation,
            });
        }
        Some(Stopped::Interrupted) | None => {}
    }
    Ok(())
}

impl Solver {
    /// At communication point `t1` of a mixed system: the Co-Simulation outputs at `t1` are
    /// read, so the ME inputs they feed jump. FMI 2.0 section 3.2.2: after setting inputs
    /// that change the discrete behaviour, the importer enters event mode and iterates; the
    /// sign of every indicator is compared before and after the jump, and a change is an
    /// event at `t1`, handled as a state event. Then the integration restarts at `t1`.
    /// `Some(s)`: FMU `s` asked to terminate in that event iteration.
    fn inputs_jump(
        &mut self,
        ode: &mut Ode<'_, '_>,
        options: &ModelExchangeOptions,
        cs: &[usize],
        t1: f64,
    ) -> Result<Option<usize>, RunError> {
        let (before, after) = (&mut self.z, &mut self.z_event);
        ode.indicators(t1, &self.x, before)?;
        let mut inputs_before = std::mem::take(&mut ode.before);
        ode.input_values(&mut inputs_before);
        for &s in cs {
            ode.coupling.get_outputs(s, t1)?;
        }
        ode.forget();
        ode.indicators(t1, &self.x, after)?;
        // A discrete input that changed can only be set in event mode (section 3.2.3).
        let jumped = before
            .iter()
            .zip(after.iter())
            .any(|(&b, &a)| sign_changed(b, a))
            || ode.discrete_inputs_changed(&inputs_before);
        ode.before = inputs_before;
        if jumped {
            self.counts.events += 1;
            ode.each(t1, |i| i.enter_event_mode())?;
            let (next, terminated) =
                ode.event_iteration(t1, &mut self.x, options.max_event_iterations)?;
            if let Some(s) = terminated {
                return Ok(Some(s));
            }
            self.next_event = earliest(
                next.or(self.next_event.filter(|&te| te > t1)),
                ode.plan.next_input_event(t1),
            );
        }
        self.restart(ode, options, false)?;
        Ok(None)
    }

    /// The first stage, the indicators' signs and (at the start, or when the flow became
    /// much faster) a starting step at the current point, as after the jumps of the
    /// monolithic integrator.
    fn restart(
        &mut self,
        ode: &mut Ode<'_, '_>,
        options: &ModelExchangeOptions,
        first: bool,
    ) -> Result<(), RunError> {
        let (rtol, atol) = (options.rtol, options.atol);
        let before = control::weighted_rms(&self.k1, &self.x, rtol, atol);
        // After an event iteration, or after the inputs' jump at a communication point, the
        // FMUs hold the point already.
        if ode.at == Some(self.t) {
            ode.derivatives_here(self.t, &mut self.k1)?;
        } else {
            ode.derivatives(self.t, &self.x, &mut self.k1)?;
        }
        ode.indicators(self.t, &self.x, &mut self.z0)?;
        self.facold = control::FACOLD_START;
        let after = control::weighted_rms(&self.k1, &self.x, rtol, atol);
        if first || after > control::RESTART_RATIO * before {
            let h = self.initial_step(ode, options)?;
            self.h = if first { h } else { self.h.min(h) };
        }
        Ok(())
    }

    fn initial_step(
        &mut self,
        ode: &mut Ode<'_, '_>,
        options: &ModelExchangeOptions,
    ) -> Result<f64, RunError> {
        dopri5::initial_step_in(
            &mut |t, x: &Vec<f64>, dx: &mut Vec<f64>| ode.derivatives(t, x, dx),
            self.t,
            &self.x,
            &self.k1,
            options.rtol,
            options.atol,
            options.max_step,
            &mut self.stages,
        )
    }

    /// Integrates to `t_end`, recording the rows that fall before it from the dense output
    /// and handling every event on the way; `Some` when the run ends before `t_end`.
    fn advance(
        &mut self,
        ode: &mut Ode<'_, '_>,
        options: &ModelExchangeOptions,
        recorder: &mut Recorder<'_>,
        grid: Grid,
        t_end: f64,
    ) -> Result<Option<Stopped>, RunError> {
        let ModelExchangeOptions {
            rtol,
            atol,
            max_step,
            event_tol,
            max_event_iterations,
            ..
        } = *options;
        let nz = ode.plan.nz;
        while self.t < t_end {
            let t = self.t;
            // A time event ends a step exactly, as the end of the interval does.
            let target = self.next_event.filter(|&te| te < t_end).unwrap_or(t_end);
            let proposal = self.h.min(max_step);
            let accepted = attempt(
                &mut |s, x: &Vec<f64>, dx: &mut Vec<f64>| ode.derivatives(s, x, dx),
                t,
                &self.x,
                &self.k1,
                target,
                proposal,
                rtol,
                atol,
                &mut self.facold,
                &mut self.step,
                &mut self.stages,
            );
            let Accepted {
                h,
                t1,
                last,
                h_next,
                rejected,
            } = match accepted {
                Ok(a) => a,
                Err(AttemptError::Flow(e)) => return Err(e),
                Err(AttemptError::StepTooSmall { t, h, rejected }) => {
                    self.counts.rejected += rejected;
                    return Err(RunError::Step {
                        time: t,
                        message: format!(
                            "the Model Exchange step fell to {} s (states or derivatives not finite, or the system too stiff for rtol {} and atol {})",
                            number(h),
                            number(rtol),
                            number(atol)
                        ),
                        rows: 0,
                    });
                }
            };
            self.counts.rejected += rejected;
            self.counts.accepted += 1;
            self.counts.smallest = self.counts.smallest.min(h);
            self.counts.largest = self.counts.largest.max(h);

            // Event location: the earliest sign change of any indicator in (t, t1]. The
            // state at the step's end is the RK solution itself, elsewhere the dense output.
            let step = &self.step;
            let state_at = |s: f64, x: &mut Vec<f64>| {
                if s == t1 {
                    x.copy_from_slice(&step.y1);
                } else {
                    step.dense.eval_into(s, x);
                }
            };
            let mut event: Option<f64> = None;
            if nz > 0 {
                ode.indicators(t1, &step.y1, &mut self.z1)?;
                if let Some(k) = self.z1.iter().position(|z| z.is_nan()) {
                    return Err(ode.nan_indicator(t1, k));
                }
                // The indicators that changed sign, earliest estimated crossing first (the
                // secant between the step's ends): once the earliest crossing is located,
                // the others are seen not to have crossed yet at it and need no bracket.
                let crossed = &mut self.crossed;
                crossed.clear();
                for k in 0..nz {
                    let g1 = guard(self.z0[k], self.z1[k]);
                    if g1 >= 0.0 {
                        let g0 = guard(self.z0[k], self.z0[k]);
                        crossed.push((g0 / (g0 - g1), k));
                    }
                }
                crossed.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                for &(_, k) in crossed.iter() {
                    let upper = event.unwrap_or(t1);
                    let zk = if event.is_some() {
                        self.z_event[k]
                    } else {
                        self.z1[k]
                    };
                    let g1 = guard(self.z0[k], zk);
                    if g1.is_nan() || g1 < 0.0 {
                        continue;
                    }
                    let g0 = guard(self.z0[k], self.z0[k]);
                    let (z0k, owner) = (self.z0[k], ode.owner(k));
                    let te = ode.locate(
                        k,
                        z0k,
                        (t, upper),
                        (g0, g1),
                        event_tol,
                        &state_at,
                        &mut self.probe,
                        &mut self.z,
                    )?;
                    // The indicators at the event so far, for the guards after k. When te
                    // was the bracket's last probe, the FMU of indicator k holds its point
                    // there and each FMU's indicators are read as a probe reads them (a
                    // later guard may locate an earlier event; the event's full point is set
                    // once it is known); else the full point is set, as the event needs.
                    state_at(te, &mut self.probe);
                    if ode.probed == Some((te, owner)) {
                        for s in 0..ode.plan.indicators.len() {
                            if !ode.plan.indicators[s].is_empty() {
                                ode.indicators_of(te, &self.probe, s, &mut self.z_event)?;
                            }
                        }
                    } else {
                        ode.indicators(te, &self.probe, &mut self.z_event)?;
                    }
                    event = Some(te);
                }
                // An indicator whose sign is back at t1 (two crossings in the step) is not
                // in `crossed`, yet may have crossed before the event found: every one is
                // tested at the event, and a crossing before it moves the event earlier
                // (each pass moves it strictly earlier, so this ends).
                while let Some(te) = event {
                    let Some(k) = (0..nz).find(|&k| {
                        guard(self.z0[k], self.z_event[k]) >= 0.0
                            && !self.crossed.iter().any(|&(_, c)| c == k)
                    }) else {
                        break;
                    };
                    let z0k = self.z0[k];
                    let (g0, g1) = (guard(z0k, z0k), guard(z0k, self.z_event[k]));
                    let earlier = ode.locate(
                        k,
                        z0k,
                        (t, te),
                        (g0, g1),
                        event_tol,
                        &state_at,
                        &mut self.probe,
                        &mut self.z,
                    )?;
                    state_at(earlier, &mut self.probe);
                    ode.indicators(earlier, &self.probe, &mut self.z_event)?;
                    self.crossed.push((0.0, k));
                    event = Some(earlier);
                }
            }
            let t_seg = event.unwrap_or(t1);
            // Rows before the segment's end, from the dense output.
            loop {
                let n = self.next_row * grid.every;
                if n >= grid.steps {
                    break;
                }
                let tr = grid.time(n);
                if tr >= t_seg {
                    break;
                }
                step.dense.eval_into(tr, &mut self.probe);
                ode.set_point(tr, &self.probe)?;
                recorder.record_mixed(ode.coupling, tr, &ode.plan.me)?;
                self.next_row += 1;
            }
            // The step's start state is no longer needed: the state at the segment's end
            // takes its place.
            state_at(t_seg, &mut self.x);
            if ode.at != Some(t_seg) {
                ode.set_point(t_seg, &self.x)?;
            }
            let mut step_event = false;
            for k in 0..ode.plan.order.len() {
                let s = ode.plan.order[k];
                if !ode.plan.completed_step_needed[s] {
                    continue;
                }
                let done = ode
                    .coupling
                    .slave_mut(s)
                    .instance
                    .completed_integrator_step(true)
                    .map_err(|e| ode.fmu(t_seg, s, e))?;
                if done.terminate_simulation {
                    self.t = t_seg;
                    return Ok(Some(Stopped::Terminated(t_seg, s)));
                }
                step_event |= done.enter_event_mode;
            }
            self.t = t_seg;
            let time_event = self.next_event == Some(t_seg);
            if event.is_some() || time_event || step_event {
                self.counts.events += 1;
                ode.each(t_seg, |i| i.enter_event_mode())?;
                let (next, terminated) =
                    ode.event_iteration(t_seg, &mut self.x, max_event_iterations)?;
                if let Some(s) = terminated {
                    return Ok(Some(Stopped::Terminated(t_seg, s)));
                }
                self.next_event = earliest(
                    next.or(self.next_event.filter(|&te| te > t_seg)),
                    ode.plan.next_input_event(t_seg),
                );
                // A step cut to land on a time event says little about the next one, as
                // below; after a state event (even inside a step so cut) the controller's
                // proposal stands (the monolithic integrator's rule).
                self.h = if last && event.is_none() {
                    h_next.max(proposal)
                } else {
                    h_next
                };
                self.restart(ode, options, false)?;
            } else {
                std::mem::swap(&mut self.k1, &mut self.step.k7);
                // No sign changed: the indicators at the step's end are those the next
                // step's bracket starts from (the guards' values g0 at its left end).
                if nz > 0 {
                    self.z0.copy_from_slice(&self.z1);
                }
                // A step shortened to land on t_end says little about the next one.
                self.h = if last { h_next.max(proposal) } else { h_next };
            }
            if self.counts.accepted % PROGRESS_EVERY == 0 {
                recorder.progress(self.t);
            }
            if recorder.interrupted(self.t) {
                return Ok(Some(Stopped::Interrupted));
            }
        }
        Ok(None)
    }
}
