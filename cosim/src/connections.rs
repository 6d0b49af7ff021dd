//! Routing: which value goes where at each exchange, decided from the system before any FMU
//! is instantiated. A connection becomes a [`Route`] from an output buffer to an input buffer;
//! a system input becomes an [`ExternalRoute`] from a column of the input table; an observed
//! variable becomes a [`Probe`] into the buffer it is read into. The edges between slaves give
//! the Gauss–Seidel order.
//!
//! Direct feedthrough (docs/master.md, "Direct feedthrough"): an observed output that depends
//! on an input the master sets during the run ([`Component::input_dependencies`]) is read
//! for its row after that input was set to its value at the row's time, so that the row
//! holds y(t) = f(x(t), u(t)) and not the value fmi2DoStep left, computed with the inputs of
//! the step's start. It is read into the observed batch (a copy, when the output also feeds
//! a connection: connections keep the value after the step, as Jacobi defines it).

use fmi2_import::{Causality, Value, VariableType};

use crate::error::RunError;
use crate::input::InputTable;
use crate::options::Options;
use crate::slave::Batch;
use crate::ssd::LinearTransformation;
use crate::system_structure::{Component, Connection, Source, SystemStructure};

/// A value copied from one buffer to another at each exchange.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Route {
    pub(crate) ty: VariableType,
    pub(crate) transformation: Option<LinearTransformation>,
    pub(crate) from_slave: usize,
    pub(crate) from_index: usize,
    pub(crate) to_index: usize,
}

/// A system input fed from the input table.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ExternalRoute {
    pub(crate) ty: VariableType,
    /// Interpolated linearly between the table's rows: a continuous Real input. Others hold
    /// the last row's value: FMI 2.0 section 2.2.7 lets a discrete variable change only at
    /// events, and fmpy holds discrete Real inputs too.
    pub(crate) interpolate: bool,
    pub(crate) transformation: Option<LinearTransformation>,
    pub(crate) column: usize,
    pub(crate) to_index: usize,
}

/// (output, inputs it depends on directly) by value reference, of one component
/// ([`Component::input_dependencies`]).
type Dependencies = Vec<(u32, Vec<u32>)>;

/// Where an observed variable's value is read from at each output row.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Probe {
    pub(crate) slave: usize,
    pub(crate) ty: VariableType,
    pub(crate) index: usize,
    /// In the slave's coupled outputs (read every step) or its observed batch (read per row).
    pub(crate) coupled: bool,
    /// A direct-feedthrough output: before it is read for a row, the slave's inputs are set
    /// to their values at the row's time.
    pub(crate) feedthrough: bool,
}

/// The Gauss–Seidel order of `n` slaves given edges `from -> to`: a topological sort that,
/// when every remaining slave has an unfinished predecessor (an algebraic loop, where one edge
/// must lag), takes the one with the fewest inputs from the remaining slaves, ties by
/// declaration order, so that the order is deterministic.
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

/// The buffers and routes of a run, decided before any FMU is instantiated.
pub(crate) struct Layout {
    pub(crate) outputs: Vec<Batch>,
    pub(crate) inputs: Vec<Batch>,
    pub(crate) observed: Vec<Batch>,
    pub(crate) routes: Vec<Vec<Route>>,
    pub(crate) external: Vec<Vec<ExternalRoute>>,
    /// `from -> to` between slaves, for the Gauss–Seidel order.
    pub(crate) edges: Vec<(usize, usize)>,
    /// (slave, index) of the Real outputs that feed connections: the adaptive error norm.
    pub(crate) coupled: Vec<(usize, usize)>,
    pub(crate) probes: Vec<Probe>,
    pub(crate) columns: Vec<String>,
}

impl Layout {
    pub(crate) fn new(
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
            let to_index = inputs_batches[c.component].index(c.ty, c.vr);
            match &c.from {
                Source::Output { component, vr, .. } => {
                    let from_index = outputs[*component].index(c.ty, *vr);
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
                    if c.ty == VariableType::String {
                        if let Some(table) = inputs.filter(|_| column.is_some()) {
                            return Err(text_column(&table.file, name));
                        }
                        let text = start_text(system, c, name)?;
                        inputs_batches[c.component].string[to_index] = text;
                        continue;
                    }
                    match column {
                        Some(column) => external[c.component].push(ExternalRoute {
                            ty: c.ty,
                            interpolate: continuous_real(system, c.component, &c.variable),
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
            if v.causality != Causality::Input {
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
            if v.ty == VariableType::String {
                return Err(text_column(&table.file, name));
            }
            let to_index = self.inputs[s].index(v.ty, v.value_reference);
            self.external[s].push(ExternalRoute {
                ty: v.ty,
                interpolate: continuous_real(system, s, &v.name),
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
                        .filter(|v| v.causality == Causality::Output)
                        .map(move |v| format!("{}.{}", c.name, v.name))
                })
                .collect()
        } else {
            options.variables.clone()
        };
        // Every unknown or repeated name at once (a CSV with a repeated column cannot be
        // read back by fmpy); names are trimmed (`--vars "a.x, b.y"`).
        let wanted: Vec<String> = wanted.iter().map(|n| n.trim().to_string()).collect();
        let mut problems = Vec::new();
        let mut found = Vec::with_capacity(wanted.len());
        for (i, name) in wanted.iter().enumerate() {
            if wanted[..i].contains(name) {
                if !problems
                    .iter()
                    .any(|p: &String| p.starts_with(&format!("'{name}' is")))
                {
                    problems.push(format!("'{name}' is given more than once"));
                }
                continue;
            }
            match system.find_variable(name) {
                Ok(found_variable) => found.push((name, found_variable)),
                Err(e) => problems.push(e),
            }
        }
        if !problems.is_empty() {
            return Err(RunError::Setup(format!(
                "--vars {}",
                problems.join("\n--vars ")
            )));
        }
        let mut dependencies: Vec<Option<Dependencies>> = vec![None; system.components.len()];
        for (name, (s, v)) in found {
            let feedthrough = v.causality == Causality::Output
                && self.set_inputs_reach(
                    &system.components[s],
                    s,
                    v.value_reference,
                    &mut dependencies,
                );
            // Outputs that feed a connection are read every step anyway; the others only
            // when a row is written (every 100th step of the ramp at 1 ms and 0.1 s), and so
            // are direct-feedthrough outputs, after the inputs are set (module doc).
            let coupled = self.outputs[s].position(v.ty, v.value_reference);
            let (index, coupled) = match coupled {
                Some(index) if !feedthrough => (index, true),
                _ => (self.observed[s].index(v.ty, v.value_reference), false),
            };
            self.probes.push(Probe {
                slave: s,
                ty: v.ty,
                index,
                coupled,
                feedthrough,
            });
            self.columns.push(name.clone());
        }
        Ok(())
    }
}

impl Layout {
    /// Whether output `vr` of component `s` depends directly on an input that the master
    /// sets during the run (one of its input batch); an input that keeps its start value
    /// changes nothing between fmi2DoStep and the row. The component's dependencies are read
    /// once, into `cache`.
    fn set_inputs_reach(
        &self,
        component: &Component,
        s: usize,
        vr: u32,
        cache: &mut [Option<Dependencies>],
    ) -> bool {
        let inputs = &self.inputs[s];
        if inputs.is_empty() {
            return false;
        }
        if cache[s].is_none() {
            cache[s] = Some(component.input_dependencies());
        }
        let set = |input: &u32| {
            [
                &inputs.real_vrs,
                &inputs.integer_vrs,
                &inputs.boolean_vrs,
                &inputs.string_vrs,
            ]
            .iter()
            .any(|vrs| vrs.contains(input))
        };
        match cache[s].iter().flatten().find(|(output, _)| *output == vr) {
            Some((_, on)) => on.iter().any(set),
            // Not listed in ModelStructure (a model description run with --lenient): it may
            // depend on anything.
            None => true,
        }
    }
}

/// An input file holds numbers (fmpy's format); a String input takes its value from a
/// connection, a parameter binding or `--set`.
fn text_column(file: &str, name: &str) -> RunError {
    RunError::Setup(format!(
        "{file}: column '{name}' feeds a String input; an input file holds numbers only (set a String with --set, a parameter binding or a connection)"
    ))
}

/// Whether variable `name` of component `s` is a continuous Real (an input file interpolates
/// it; see [`ExternalRoute::interpolate`]).
fn continuous_real(system: &SystemStructure, s: usize, name: &str) -> bool {
    system.components[s]
        .fmu
        .model_description()
        .variable(name)
        .is_some_and(|v| {
            v.ty == VariableType::Real && v.variability == fmi2_import::Variability::Continuous
        })
}

/// The start value of the input a system input feeds, when the input file has no column
/// for it.
fn start_value(system: &SystemStructure, c: &Connection, name: &str) -> Result<f64, RunError> {
    let component = &system.components[c.component];
    let start = component
        .fmu
        .model_description()
        .variable(&c.variable)
        .and_then(|v| v.start.as_ref());
    match start {
        Some(start) => {
            let value = value_as_f64(start);
            // A warning, not info: a user who forgot `--input` would otherwise see a plausible
            // run on a constant input and not know it.
            log::warn!(
                "system input '{name}' has no column in the input file (or no --input was given); {}.{} keeps its start value {value} for the whole run",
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

/// The start value of the String input a system input feeds (a system input is fed from the
/// input file, which holds no Strings).
fn start_text(system: &SystemStructure, c: &Connection, name: &str) -> Result<String, RunError> {
    let component = &system.components[c.component];
    let start = component
        .fmu
        .model_description()
        .variable(&c.variable)
        .and_then(|v| v.start.as_ref());
    // A setting wins over the start value: it is set before initialization, and the input
    // batch sets this value again at every step.
    let set = system
        .settings
        .iter()
        .rev()
        .find(|s| s.component == c.component && s.vr == c.vr)
        .map(|s| &s.value);
    match set.or(start) {
        Some(Value::String(text)) => Ok(text.clone()),
        _ => Err(RunError::Setup(format!(
            "system input '{name}' feeds the String input {}.{}, which has no start value; an input file holds numbers only, so give it one with --set or a parameter binding",
            component.name, c.variable
        ))),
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
