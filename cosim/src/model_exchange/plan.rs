//! Which components run through Model Exchange, where their states and event indicators sit
//! in the one hybrid ODE, and in which order a right-hand-side evaluation propagates outputs
//! to inputs; decided from the model descriptions before any FMU is instantiated.
//!
//! An output feeds through when `<ModelStructure><Outputs>` says it depends on an input
//! (FMI 2.0 section 2.2.8; no `dependencies` attribute means it may depend on every input).
//! A cycle of connections in which every output feeds through from the input the cycle
//! enters by is an algebraic loop: its value at one instant is the solution of an equation
//! this master does not solve, so it is refused, naming the loop's variables.

use std::ops::Range;

use fmi2_import::{Causality, ModelDescription, Variability, VariableType};

use crate::connections::gauss_seidel_order;
use crate::error::RunError;
use crate::input::InputTable;
use crate::slave::Batch;
use crate::system_structure::{Source, SystemStructure};

/// The layout of a Model Exchange run.
#[derive(Debug, Clone)]
pub(crate) struct Plan {
    /// Per component: whether it runs through Model Exchange.
    pub(crate) me: Vec<bool>,
    /// Per component: its continuous states in the ODE's state vector (empty for CS).
    pub(crate) states: Vec<Range<usize>>,
    /// Per component: the names of its continuous states, in order (for messages).
    pub(crate) state_names: Vec<Vec<String>>,
    /// Per component: its event indicators in the vector of all indicators.
    pub(crate) indicators: Vec<Range<usize>>,
    pub(crate) nx: usize,
    pub(crate) nz: usize,
    /// The Model Exchange components in the order a right-hand-side evaluation sets their
    /// inputs and reads their outputs.
    pub(crate) order: Vec<usize>,
    /// Passes of `order` per evaluation: 1 when the order follows every feedthrough
    /// connection, else the number of ME components (enough to carry a value along any
    /// chain; no algebraic loop means the chain ends).
    pub(crate) sweeps: usize,
    /// Per component: whether an output of it that feeds a connection depends on one of its
    /// connected inputs, so that it must be read again after its inputs are set.
    pub(crate) feeds_through: Vec<bool>,
    /// Per component: whether fmi2CompletedIntegratorStep must be called
    /// (`completedIntegratorStepNotNeeded` is not declared).
    pub(crate) completed_step_needed: Vec<bool>,
    /// Per ME component whose connected inputs are not all continuous Reals: the ones that
    /// are ([`ContinuousReals`]); `None` where every input may be set in continuous-time
    /// mode (filled by [`Plan::split_inputs`] once the exchange buffers exist).
    pub(crate) continuous_inputs: Vec<Option<ContinuousReals>>,
    /// The times at which an input-table column held into an ME component's discrete
    /// input changes value, in order: time events of the system (module doc).
    pub(crate) input_events: Vec<f64>,
    /// Per ME component whose connected outputs are not all continuous Reals: the ones that
    /// are ([`ContinuousReals`]); `None` where all are (filled by [`Plan::split_outputs`]).
    pub(crate) continuous_outputs: Vec<Option<ContinuousReals>>,
    /// Per component `s`: the ME components whose outputs reach the inputs of `s` (directly,
    /// or through components whose outputs feed through from their inputs): what must be at
    /// the point for `s`'s event indicators to be current. `s` itself only when it feeds
    /// itself.
    pub(crate) upstream: Vec<Vec<bool>>,
}

/// The part of one component's batch of Reals that is exchanged between events, when it is
/// not the whole batch: the connected outputs that may change between events (the Reals of
/// variability continuous: FMI 2.0 section 2.2.7, a discrete variable changes only at
/// events), or the inputs that may be set in continuous-time mode (FMI 2.0 section 3.2.3:
/// only Reals of causality input and variability continuous; discrete inputs, Integers,
/// Booleans, Strings and tunable parameters only in event mode).
#[derive(Debug, Clone)]
pub(crate) struct ContinuousReals {
    /// Their positions in the component's batch of Reals.
    pub(crate) index: Vec<usize>,
    /// Their value references, in the same order.
    pub(crate) vrs: Vec<u32>,
}

impl ContinuousReals {
    /// The Reals of `batch` that `continuous` accepts, or None when they are the whole batch
    /// (then the batch's own calls serve).
    fn of(batch: &Batch, continuous: impl Fn(u32) -> bool) -> Option<Self> {
        let index: Vec<usize> = (0..batch.real_vrs.len())
            .filter(|&i| continuous(batch.real_vrs[i]))
            .collect();
        let all = index.len() == batch.real_vrs.len()
            && batch.integer_vrs.is_empty()
            && batch.boolean_vrs.is_empty()
            && batch.string_vrs.is_empty();
        (!all).then(|| {
            let vrs = index.iter().map(|&i| batch.real_vrs[i]).collect();
            ContinuousReals { index, vrs }
        })
    }
}

/// The 0-based index of variable `name` in `ModelVariables`.
fn index_of(md: &ModelDescription, name: &str) -> Option<usize> {
    md.variables.iter().position(|v| v.name == name)
}

/// Whether output `output` of `md` depends on input `input` (section 2.2.8).
fn feeds_through(md: &ModelDescription, output: &str, input: &str) -> bool {
    let (Some(o), Some(i)) = (index_of(md, output), index_of(md, input)) else {
        return true;
    };
    match md.outputs.iter().find(|u| u.index == o) {
        // Not listed (a violation checked elsewhere): assume the worst.
        None => true,
        Some(u) => u.dependencies.as_ref().map_or(true, |d| d.contains(&i)),
    }
}

impl Plan {
    /// The plan of `system`; `lenient`: the Model Exchange violations of the FMUs are
    /// warnings, not errors ([`crate::ModelExchangeOptions::lenient`]).
    pub(crate) fn new(system: &SystemStructure, lenient: bool) -> Result<Plan, RunError> {
        let n = system.components.len();
        let me: Vec<bool> = system
            .components
            .iter()
            .map(|c| c.fmu.has_model_exchange())
            .collect();
        if !me.iter().any(|&m| m) {
            let names: Vec<String> = system
                .components
                .iter()
                .map(|c| format!("'{}' ({})", c.name, c.fmu.label()))
                .collect();
            return Err(RunError::Setup(format!(
                "--interface me: no component offers Model Exchange (no <ModelExchange> in the modelDescription.xml of {}); run it with --interface cs",
                names.join(", ")
            )));
        }
        let mut problems = Vec::new();
        for (c, _) in system.components.iter().zip(&me).filter(|(_, &m)| m) {
            for v in &c.fmu.model_description().model_exchange_violations {
                let line = v.line.map(|l| format!(":{l}")).unwrap_or_default();
                problems.push(format!(
                    "{}: modelDescription.xml{line}: component '{}': {}",
                    c.fmu.label(),
                    c.name,
                    v.message
                ));
            }
        }
        if lenient {
            for problem in &problems {
                log::warn!("{problem} (run anyway: --lenient)");
            }
        } else if !problems.is_empty() {
            return Err(RunError::Setup(format!(
                "{}\n(violations of FMI 2.0 Model Exchange; the FMU cannot be integrated through --interface me; --lenient runs it anyway)",
                problems.join("\n")
            )));
        }
        let (mut states, mut indicators) = (Vec::with_capacity(n), Vec::with_capacity(n));
        let (mut nx, mut nz) = (0, 0);
        for (c, &m) in system.components.iter().zip(&me) {
            let md = c.fmu.model_description();
            let (dx, dz) = if m {
                (
                    md.number_of_continuous_states,
                    md.number_of_event_indicators,
                )
            } else {
                (0, 0)
            };
            states.push(nx..nx + dx);
            indicators.push(nz..nz + dz);
            nx += dx;
            nz += dz;
        }
        check_algebraic_loops(system, &me)?;
        // Component edges a -> b: a connection from an output of a that feeds through from a
        // connected input of a, into b. Outputs that depend on states and time only are
        // current as soon as the states and the time are set.
        let mut edges = Vec::new();
        let mut through = vec![false; n];
        for c in &system.connections {
            let Source::Output {
                component: a,
                variable,
                ..
            } = &c.from
            else {
                continue;
            };
            let (a, b) = (*a, c.component);
            if !me[a] {
                continue;
            }
            let md = system.components[a].fmu.model_description();
            let fed = system
                .connections
                .iter()
                .filter(|d| d.component == a)
                .any(|d| feeds_through(md, variable, &d.variable));
            through[a] |= fed;
            if fed && me[b] && a != b {
                edges.push((a, b));
            }
        }
        // Every connection between ME components, feedthrough or not: whose outputs an
        // FMU's event indicators wait for.
        let mut sources = vec![Vec::new(); n];
        for c in &system.connections {
            if let Source::Output { component: a, .. } = &c.from {
                if me[*a] && me[c.component] {
                    sources[c.component].push(*a);
                }
            }
        }
        let upstream = (0..n)
            .map(|s| {
                let mut reach = vec![false; n];
                let mut stack = sources[s].clone();
                while let Some(a) = stack.pop() {
                    if !reach[a] {
                        reach[a] = true;
                        if through[a] {
                            stack.extend(&sources[a]);
                        }
                    }
                }
                reach
            })
            .collect();
        let order: Vec<usize> = gauss_seidel_order(n, &edges)
            .into_iter()
            .filter(|&s| me[s])
            .collect();
        let position = |s: usize| order.iter().position(|&o| o == s);
        let sorted = edges.iter().all(|&(a, b)| position(a) < position(b));
        let completed_step_needed = system
            .components
            .iter()
            .zip(&me)
            .map(|(c, &m)| {
                m && !c
                    .fmu
                    .model_description()
                    .model_exchange
                    .as_ref()
                    .is_some_and(|e| e.completed_integrator_step_not_needed)
            })
            .collect();
        let state_names = system
            .components
            .iter()
            .map(|c| {
                let md = c.fmu.model_description();
                md.continuous_states
                    .iter()
                    .map(|&i| format!("\"{}\"", md.variables[i].name))
                    .collect()
            })
            .collect();
        Ok(Plan {
            state_names,
            sweeps: if sorted { 1 } else { order.len() },
            feeds_through: through,
            me,
            states,
            indicators,
            nx,
            nz,
            order,
            completed_step_needed,
            continuous_inputs: vec![None; n],
            input_events: Vec::new(),
            continuous_outputs: vec![None; n],
            upstream,
        })
    }

    /// Splits each ME component's connected inputs (its input batch `inputs[s]`) into those
    /// that may be set in continuous-time mode and the others, and lists the input table's
    /// time events: the rows where a column held into an ME component changes.
    pub(crate) fn split_inputs(
        &mut self,
        system: &SystemStructure,
        inputs: &[&Batch],
        held_columns: &[Vec<usize>],
        table: Option<&InputTable>,
    ) {
        for (s, batch) in inputs.iter().enumerate() {
            if !self.me[s] {
                continue;
            }
            let md = system.components[s].fmu.model_description();
            let continuous = |vr: u32| {
                md.variables.iter().any(|v| {
                    v.value_reference == vr
                        && v.ty == VariableType::Real
                        && v.causality == Causality::Input
                        && v.variability == Variability::Continuous
                })
            };
            self.continuous_inputs[s] = ContinuousReals::of(batch, continuous);
        }
        let Some(table) = table else { return };
        let mut events = Vec::new();
        for (s, columns) in held_columns.iter().enumerate() {
            if !self.me[s] {
                continue;
            }
            for &j in columns {
                let column = &table.columns[j];
                for i in 1..table.times.len() {
                    if column[i].to_bits() != column[i - 1].to_bits() {
                        events.push(table.times[i]);
                    }
                }
            }
        }
        events.sort_by(f64::total_cmp);
        events.dedup();
        self.input_events = events;
    }

    /// Splits each ME component's connected outputs (its output batch `outputs[s]`) into the
    /// continuous Reals, read at every evaluation of the right-hand side, and the others,
    /// read in event mode only ([`ContinuousReals`]).
    pub(crate) fn split_outputs(&mut self, system: &SystemStructure, outputs: &[&Batch]) {
        for (s, batch) in outputs.iter().enumerate() {
            if !self.me[s] {
                continue;
            }
            let md = system.components[s].fmu.model_description();
            let continuous = |vr: u32| {
                md.variables.iter().any(|v| {
                    v.value_reference == vr
                        && v.ty == VariableType::Real
                        && v.variability == Variability::Continuous
                })
            };
            self.continuous_outputs[s] = ContinuousReals::of(batch, continuous);
        }
    }

    /// The first input-table event after `t` ([`Plan::input_events`]).
    pub(crate) fn next_input_event(&self, t: f64) -> Option<f64> {
        let i = self.input_events.partition_point(|&te| te <= t);
        self.input_events.get(i).copied()
    }
}

/// Refuses a cycle of feedthrough between Model Exchange components (module doc). Nodes are
/// the connections (each enters an input); connection c1 into `a.i` leads to connection c2
/// out of `a.o` when `a.o` depends on `a.i`.
fn check_algebraic_loops(system: &SystemStructure, me: &[bool]) -> Result<(), RunError> {
    let connections: Vec<_> = system
        .connections
        .iter()
        .filter(|c| {
            matches!(&c.from, Source::Output { component, .. } if me[*component]) && me[c.component]
        })
        .collect();
    let next: Vec<Vec<usize>> = connections
        .iter()
        .map(|c1| {
            let a = c1.component;
            let md = system.components[a].fmu.model_description();
            connections
                .iter()
                .enumerate()
                .filter(|(_, c2)| {
                    matches!(&c2.from, Source::Output { component, variable, .. }
                        if *component == a && feeds_through(md, variable, &c1.variable))
                })
                .map(|(k, _)| k)
                .collect()
        })
        .collect();
    // Depth-first search with colours: 1 on the stack, 2 done.
    let mut colour = vec![0u8; connections.len()];
    let mut stack: Vec<usize> = Vec::new();
    fn visit(
        k: usize,
        next: &[Vec<usize>],
        colour: &mut [u8],
        stack: &mut Vec<usize>,
    ) -> Option<Vec<usize>> {
        colour[k] = 1;
        stack.push(k);
        for &j in &next[k] {
            if colour[j] == 1 {
                let at = stack.iter().position(|&s| s == j).unwrap_or(0);
                return Some(stack[at..].to_vec());
            }
            if colour[j] == 0 {
                if let Some(cycle) = visit(j, next, colour, stack) {
                    return Some(cycle);
                }
            }
        }
        stack.pop();
        colour[k] = 2;
        None
    }
    for k in 0..connections.len() {
        if colour[k] != 0 {
            continue;
        }
        if let Some(cycle) = visit(k, &next, &mut colour, &mut stack) {
            let name = |c: usize| &system.components[c].name;
            let mut path = Vec::new();
            for &k in &cycle {
                let c = connections[k];
                if let Source::Output {
                    component,
                    variable,
                    ..
                } = &c.from
                {
                    path.push(format!("{}.{variable}", name(*component)));
                }
                path.push(format!("{}.{}", name(c.component), c.variable));
            }
            // Close the loop on the first variable named.
            if let Some(first) = path.first().cloned() {
                path.push(first);
            }
            return Err(RunError::Setup(format!(
                "--interface me: algebraic loop between Model Exchange components: {} (each output depends directly on the input before it, FMI 2.0 section 2.2.8 <ModelStructure><Outputs> dependencies); this master does not solve algebraic loops: run it with --interface cs, or break the loop",
                path.join(" -> ")
            )));
        }
    }
    Ok(())
}
