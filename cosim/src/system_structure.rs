//! The checked system: a [`SystemDescription`] resolved against the FMUs' model
//! descriptions. Everything the master needs to run is decided here, before any FMU is
//! instantiated: value references, types, who feeds whom, parameter values. All problems are
//! collected and reported together, each naming the system file, the line and the element.

use std::collections::HashMap;
use std::path::Path;

use fmi2_import::{Causality, Fmu, Initial, ScalarVariable, Value, Variability, VariableType};

use crate::problem::{Problem, SystemError};
use crate::ssd::{ComponentDescription, SystemDescription};

/// One component: its name in the system and its opened FMU.
#[derive(Debug)]
pub struct Component {
    pub name: String,
    pub fmu: Fmu,
}

impl Component {
    /// The inputs that each output depends on directly (value references of the output, then
    /// of those inputs), from `<ModelStructure><Outputs>` (FMI 2.0 section 2.2.8) as
    /// `fmi2-import` read it ([`fmi2_import::ModelDescription::outputs`]): an output whose
    /// dependencies name an input is direct feedthrough, its value changes when that input
    /// is set. An `<Unknown>` without `dependencies` depends on every known (section 2.2.8),
    /// so on every input, and so does one with an unreadable dependency (the safe side; the
    /// parser keeps no partial list). An output missing from the list (a violation the
    /// validation reports) is missing here too, which the caller takes the same way.
    pub fn input_dependencies(&self) -> Vec<(u32, Vec<u32>)> {
        let md = self.fmu.model_description();
        let is_input = |i: &usize| md.variables[*i].causality == Causality::Input;
        let inputs: Vec<u32> = (0..md.variables.len())
            .filter(is_input)
            .map(|i| md.variables[i].value_reference)
            .collect();
        md.outputs
            .iter()
            .map(|output| {
                let on = match &output.dependencies {
                    None => inputs.clone(),
                    Some(list) => list
                        .iter()
                        .filter(|i| is_input(i))
                        .map(|&i| md.variables[i].value_reference)
                        .collect(),
                };
                (md.variables[output.index].value_reference, on)
            })
            .collect()
    }
}

/// Where a connection takes its value.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// An output of a component.
    Output {
        component: usize,
        variable: String,
        vr: u32,
    },
    /// A connector of the system itself: a top-level input, fed from the input CSV.
    SystemInput { name: String },
}

#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    pub from: Source,
    /// Applied to Real values on the way (`ssc:LinearTransformation`).
    pub transformation: Option<crate::ssd::LinearTransformation>,
    /// Receiving component and input.
    pub component: usize,
    pub variable: String,
    pub vr: u32,
    pub ty: VariableType,
    pub line: usize,
}

/// A value set before initialization: from the system file, a `.ssv`, or the command line.
#[derive(Debug, Clone, PartialEq)]
pub struct Setting {
    pub component: usize,
    pub variable: String,
    pub vr: u32,
    pub value: Value,
    /// Where the value came from, for messages.
    pub origin: String,
}

/// A checked, runnable system.
#[derive(Debug)]
pub struct SystemStructure {
    pub name: String,
    pub file: String,
    pub components: Vec<Component>,
    pub connections: Vec<Connection>,
    pub settings: Vec<Setting>,
    pub warnings: Vec<Problem>,
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
}

/// A `component.variable=value` given on the command line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Override {
    pub component: String,
    pub variable: String,
    pub value: String,
}

impl std::str::FromStr for Override {
    type Err = String;
    fn from_str(text: &str) -> Result<Override, String> {
        let (target, value) = text
            .split_once('=')
            .ok_or_else(|| format!("'{text}' is not COMPONENT.VARIABLE=VALUE"))?;
        let (component, variable) = target
            .split_once('.')
            .ok_or_else(|| format!("'{target}' is not COMPONENT.VARIABLE"))?;
        if component.is_empty() || variable.is_empty() {
            return Err(format!("'{target}' is not COMPONENT.VARIABLE"));
        }
        Ok(Override {
            component: component.into(),
            variable: variable.into(),
            value: value.into(),
        })
    }
}

impl SystemStructure {
    /// Opens the FMU of every component and checks the system.
    pub fn load(
        description: &SystemDescription,
        fmu_dir: Option<&Path>,
        overrides: &[Override],
    ) -> Result<SystemStructure, SystemError> {
        let mut components = Vec::with_capacity(description.components.len());
        let mut problems = Vec::new();
        for c in &description.components {
            let path = description.fmu_path(c, fmu_dir);
            log::info!("component '{}': FMU {}", c.name, path.display());
            match Fmu::open(&path) {
                Ok(fmu) => components.push(Component {
                    name: c.name.clone(),
                    fmu,
                }),
                Err(e) => problems.push(Problem {
                    file: description.file.clone(),
                    line: Some(c.line),
                    message: format!(
                        "component '{}' (source \"{}\", opened as {}): {e}",
                        c.name,
                        c.source,
                        path.display()
                    ),
                }),
            }
        }
        if !problems.is_empty() {
            return Err(SystemError { problems });
        }
        Self::check(description, components, overrides)
    }

    /// Checks `description` against already opened FMUs (one per component, in order).
    pub fn check(
        description: &SystemDescription,
        components: Vec<Component>,
        overrides: &[Override],
    ) -> Result<SystemStructure, SystemError> {
        let mut checker = Checker {
            d: description,
            components: &components,
            problems: Vec::new(),
            warnings: Vec::new(),
        };
        let index: HashMap<&str, usize> = components
            .iter()
            .enumerate()
            .map(|(i, c)| (c.name.as_str(), i))
            .collect();
        let mut seen_names: HashMap<&str, usize> = HashMap::new();
        for c in &description.components {
            if let Some(first) = seen_names.insert(&c.name, c.line) {
                checker.error(c.line, format!("<ssd:Component name=\"{}\">: the name is used twice (first on line {first})", c.name));
            }
        }
        for (i, c) in description.components.iter().enumerate() {
            checker.connectors(i, c);
        }

        let mut connections = Vec::new();
        let mut fed: HashMap<(usize, u32), (String, usize)> = HashMap::new();
        for c in &description.connections {
            let what = format!("<ssd:Connection {} -> {}>", c.start_name(), c.end_name());
            let from = match &c.start_element {
                None => match description.connectors.iter().find(|s| s.name == c.start_connector) {
                    Some(s) if s.kind == "input" || s.kind == "inout" => Some((Source::SystemInput { name: s.name.clone() }, s.ty, s.unit.clone())),
                    Some(s) => {
                        checker.error(c.line, format!("{what}: the system connector '{}' is an {}, but a connection must start at an output of a component or an input of the system", s.name, s.kind));
                        None
                    }
                    None => {
                        checker.error(c.line, format!("{what}: the system has no connector '{}'", c.start_connector));
                        None
                    }
                },
                Some(element) => checker.variable(c.line, &what, &index, element, &c.start_connector).and_then(|(i, v)| {
                    if v.causality == Causality::Output {
                        Some((Source::Output { component: i, variable: v.name.clone(), vr: v.value_reference }, Some(v.ty), v.unit.clone()))
                    } else {
                        checker.error(c.line, format!(
                            "{what}: {element}.{} is {}, not an output: a connection must go from an output (or a system input) to an input",
                            v.name, causality_name(v.causality)
                        ));
                        None
                    }
                }),
            };
            let to = match &c.end_element {
                None => {
                    // A system output: nothing to set; its value is the component output's.
                    if !description.connectors.iter().any(|s| s.name == c.end_connector && (s.kind == "output" || s.kind == "inout")) {
                        checker.error(c.line, format!("{what}: the system has no output connector '{}'", c.end_connector));
                    }
                    continue;
                }
                Some(element) => checker.variable(c.line, &what, &index, element, &c.end_connector).and_then(|(i, v)| {
                    if v.causality == Causality::Input {
                        Some((i, v))
                    } else {
                        checker.error(c.line, format!(
                            "{what}: {element}.{} is {}, not an input: a connection must go from an output (or a system input) to an input",
                            v.name, causality_name(v.causality)
                        ));
                        None
                    }
                }),
            };
            let (Some((from, from_ty, from_unit)), Some((component, input))) = (from, to) else {
                continue;
            };
            if let Some(from_ty) = from_ty {
                if from_ty != input.ty {
                    checker.error(
                        c.line,
                        format!(
                            "{what}: type mismatch: {} is {} but {} is {}",
                            c.start_name(),
                            from_ty.name(),
                            c.end_name(),
                            input.ty.name()
                        ),
                    );
                    continue;
                }
            }
            if c.transformation.is_some() && input.ty != VariableType::Real {
                checker.error(
                    c.line,
                    format!(
                        "{what}: a linear transformation needs Real values, not {}",
                        input.ty.name()
                    ),
                );
                continue;
            }
            // A linear transformation is how SSP converts units: with one, differing units are
            // intended.
            if let (Some(a), Some(b), None) = (&from_unit, &input.unit, &c.transformation) {
                if a != b {
                    checker.warning(c.line, format!(
                        "{what}: unit mismatch: {} is in {a} but {} is in {b} (no conversion is applied)",
                        c.start_name(), c.end_name()
                    ));
                }
            }
            if let Some((first, line)) = fed.get(&(component, input.value_reference)) {
                checker.error(c.line, format!(
                    "{what}: the input {} is connected twice (it is already fed from {first} on line {line})",
                    c.end_name()
                ));
                continue;
            }
            fed.insert((component, input.value_reference), (c.start_name(), c.line));
            connections.push(Connection {
                from,
                transformation: c.transformation,
                component,
                variable: input.name.clone(),
                vr: input.value_reference,
                ty: input.ty,
                line: c.line,
            });
        }

        let mut settings = Vec::new();
        for (i, c) in description.components.iter().enumerate() {
            for p in &c.parameters {
                let origin = format!("{}:{}", p.file, p.line);
                if let Some(s) =
                    checker.setting(i, &p.name, p.ty, &p.value, &origin, Some((&p.file, p.line)))
                {
                    settings.push(s);
                }
            }
        }
        for p in &description.parameters {
            let origin = format!("{}:{}", p.file, p.line);
            match p.name.split_once('.').and_then(|(c, v)| index.get(c).map(|&i| (i, v))) {
                Some((i, variable)) => {
                    if let Some(s) = checker.setting(i, variable, p.ty, &p.value, &origin, Some((&p.file, p.line))) {
                        settings.push(s);
                    }
                }
                None => checker.problems.push(Problem {
                    file: p.file.clone(),
                    line: Some(p.line),
                    message: format!("system parameter \"{}\" does not name COMPONENT.VARIABLE of a component of the system", p.name),
                }),
            }
        }
        for o in overrides {
            let origin = format!("--set {}.{}={}", o.component, o.variable, o.value);
            match index.get(o.component.as_str()) {
                Some(&i) => {
                    let ty = components[i]
                        .fmu
                        .model_description()
                        .variable(&o.variable)
                        .map(|v| v.ty);
                    if let Some(s) = checker.setting(
                        i,
                        &o.variable,
                        ty.unwrap_or(VariableType::Real),
                        &o.value,
                        &origin,
                        None,
                    ) {
                        settings.push(s);
                    }
                }
                None => checker.problems.push(Problem {
                    file: "command line".into(),
                    line: None,
                    message: format!(
                        "{origin}: the system has no component '{}' (components: {})",
                        o.component,
                        names(&components)
                    ),
                }),
            }
        }

        // Every input needs a value: a connection, a setting or a start value.
        for (i, component) in components.iter().enumerate() {
            for v in &component.fmu.model_description().variables {
                let set = settings
                    .iter()
                    .any(|s| s.component == i && s.vr == v.value_reference);
                if v.causality == Causality::Input
                    && v.start.is_none()
                    && !set
                    && !fed.contains_key(&(i, v.value_reference))
                {
                    checker.error(description.components[i].line, format!(
                        "<ssd:Component name=\"{}\">: the input {} is not connected and has no start value",
                        component.name, v.name
                    ));
                }
            }
        }

        let Checker {
            problems, warnings, ..
        } = checker;
        if !problems.is_empty() {
            return Err(SystemError { problems });
        }
        for w in &warnings {
            log::warn!("{w}");
        }
        Ok(SystemStructure {
            name: description.name.clone(),
            file: description.file.clone(),
            components,
            connections,
            settings,
            warnings,
            start_time: description.start_time,
            stop_time: description.stop_time,
        })
    }

    pub fn component_index(&self, name: &str) -> Option<usize> {
        self.components.iter().position(|c| c.name == name)
    }

    /// `component.variable` to (component, variable), or a message naming what is unknown.
    pub fn find_variable(&self, qualified: &str) -> Result<(usize, &ScalarVariable), String> {
        let (component, variable) = qualified
            .split_once('.')
            .ok_or_else(|| format!("'{qualified}' is not COMPONENT.VARIABLE"))?;
        let i = self.component_index(component).ok_or_else(|| {
            format!(
                "'{qualified}': the system has no component '{component}' (components: {})",
                names(&self.components)
            )
        })?;
        let fmu = &self.components[i].fmu;
        let v = fmu.model_description().variable(variable).ok_or_else(|| {
            format!(
                "'{qualified}': component '{component}' ({}) has no variable '{variable}'{}",
                fmu.label(),
                suggestion(fmu, variable)
            )
        })?;
        Ok((i, v))
    }
}

fn names(components: &[Component]) -> String {
    components
        .iter()
        .map(|c| c.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "a parameter",
        Causality::CalculatedParameter => "a calculated parameter",
        Causality::Input => "an input",
        Causality::Output => "an output",
        Causality::Local => "a local variable",
        Causality::Independent => "the independent variable",
    }
}

/// " (did you mean 'T_amb'?)" when a variable of the FMU differs only in case or by at most
/// two edits (the closest one).
fn suggestion(fmu: &Fmu, wanted: &str) -> String {
    let close = fmu
        .model_description()
        .variables
        .iter()
        .map(|v| {
            let distance = if v.name.eq_ignore_ascii_case(wanted) {
                0
            } else {
                edit_distance(&v.name, wanted)
            };
            // Ties: a name that is a prefix of the other (`K` for `Kff`), then the closer
            // length, then the name.
            let prefix = !(v.name.starts_with(wanted) || wanted.starts_with(v.name.as_str()));
            let length = v.name.len().abs_diff(wanted.len());
            (distance, prefix, length, &v.name)
        })
        .filter(|(d, ..)| *d <= 2)
        .min();
    close
        .map(|(.., n)| format!(" (did you mean '{n}'?)"))
        .unwrap_or_default()
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut previous = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let current = row[j + 1];
            row[j + 1] = (previous + usize::from(ca != cb))
                .min(row[j] + 1)
                .min(row[j + 1] + 1);
            previous = current;
        }
    }
    row[b.len()]
}

struct Checker<'a> {
    d: &'a SystemDescription,
    components: &'a [Component],
    problems: Vec<Problem>,
    warnings: Vec<Problem>,
}

impl<'a> Checker<'a> {
    fn error(&mut self, line: usize, message: String) {
        self.problems.push(Problem {
            file: self.d.file.clone(),
            line: Some(line),
            message,
        });
    }

    fn warning(&mut self, line: usize, message: String) {
        self.warnings.push(Problem {
            file: self.d.file.clone(),
            line: Some(line),
            message,
        });
    }

    /// Resolves `element.connector` of a connection.
    fn variable(
        &mut self,
        line: usize,
        what: &str,
        index: &HashMap<&str, usize>,
        element: &str,
        connector: &str,
    ) -> Option<(usize, &'a ScalarVariable)> {
        let components = self.components;
        let Some(&i) = index.get(element) else {
            self.error(
                line,
                format!(
                    "{what}: the system has no component '{element}' (components: {})",
                    names(components)
                ),
            );
            return None;
        };
        let fmu = &components[i].fmu;
        match fmu.model_description().variable(connector) {
            Some(v) => Some((i, v)),
            None => {
                self.error(
                    line,
                    format!(
                        "{what}: component '{element}' ({}) has no variable '{connector}'{}",
                        fmu.label(),
                        suggestion(fmu, connector)
                    ),
                );
                None
            }
        }
    }

    /// The declared connectors of a component must match its FMU.
    fn connectors(&mut self, i: usize, c: &ComponentDescription) {
        let Some(component) = self.components.get(i) else {
            return;
        };
        let fmu = &component.fmu;
        for k in &c.connectors {
            let what = format!(
                "<ssd:Connector name=\"{}\"> of component '{}'",
                k.name, c.name
            );
            let Some(v) = fmu.model_description().variable(&k.name) else {
                self.error(
                    k.line,
                    format!(
                        "{what}: {} has no variable '{}'{}",
                        fmu.label(),
                        k.name,
                        suggestion(fmu, &k.name)
                    ),
                );
                continue;
            };
            let expected = match v.causality {
                Causality::Input => "input",
                Causality::Output => "output",
                Causality::Parameter => "parameter",
                Causality::CalculatedParameter => "calculatedParameter",
                Causality::Local | Causality::Independent => "",
            };
            if k.kind != expected
                && !(k.kind == "inout"
                    && matches!(v.causality, Causality::Input | Causality::Output))
            {
                self.error(
                    k.line,
                    format!(
                        "{what}: kind=\"{}\" but the FMU's variable is {}",
                        k.kind,
                        causality_name(v.causality)
                    ),
                );
            }
            if let Some(ty) = k.ty {
                if ty != v.ty {
                    self.error(k.line, format!("{what}: type mismatch: the connector is {} but the FMU's variable is {}", ty.name(), v.ty.name()));
                }
            }
            if let (Some(a), Some(b)) = (&k.unit, &v.unit) {
                if a != b {
                    self.warning(k.line, format!("{what}: unit mismatch: the connector is in {a} but the FMU's variable is in {b}"));
                }
            }
        }
    }

    fn setting(
        &mut self,
        i: usize,
        variable: &str,
        ty: VariableType,
        text: &str,
        origin: &str,
        at: Option<(&str, usize)>,
    ) -> Option<Setting> {
        let components = self.components;
        let component = &components[i];
        let mut fail = |message: String| {
            let (file, line) = match at {
                Some((f, l)) => (f.to_string(), Some(l)),
                None => ("command line".to_string(), None),
            };
            self.problems.push(Problem {
                file,
                line,
                message,
            });
            None
        };
        let fmu = &component.fmu;
        let Some(v) = fmu.model_description().variable(variable) else {
            return fail(format!(
                "parameter {}.{variable}: component '{}' ({}) has no variable '{variable}'{}",
                component.name,
                component.name,
                fmu.label(),
                suggestion(fmu, variable)
            ));
        };
        // FMI 2.0 section 2.2.7 (table of fmi2SetXXX calls): before initialization a master
        // may set a non-constant variable that is a parameter or an input, or that has
        // initial="exact" or "approx" (a state's start value, e.g. BouncingBall's h; fmpy's
        // start_values set those too).
        let settable = v.variability != Variability::Constant
            && (matches!(v.causality, Causality::Parameter | Causality::Input)
                || matches!(v.initial, Some(Initial::Exact | Initial::Approx)));
        if !settable {
            return fail(format!(
                "parameter {}.{variable}: the variable is {}, which cannot be set",
                component.name,
                causality_name(v.causality)
            ));
        }
        let compatible =
            ty == v.ty || (v.ty == VariableType::Enumeration && ty == VariableType::Integer);
        if !compatible {
            return fail(format!(
                "parameter {}.{variable}: type mismatch: a {} value for a {} variable",
                component.name,
                ty.name(),
                v.ty.name()
            ));
        }
        // An SSP ssv:Enumeration value is the item's name (SSP 1.0 SystemStructureParameter
        // Values schema); a --set value may be the name too. An Integer is the item's value.
        let item = (v.ty == VariableType::Enumeration)
            .then(|| v.items.iter().find(|(name, _)| name == text.trim()))
            .flatten();
        if let Some((_, value)) = item {
            return Some(Setting {
                component: i,
                variable: v.name.clone(),
                vr: v.value_reference,
                value: Value::Integer(*value),
                origin: origin.into(),
            });
        }
        if v.ty == VariableType::Enumeration && ty == VariableType::Enumeration {
            if let Err(e) = Value::parse(v.ty, text) {
                let names: Vec<String> = v
                    .items
                    .iter()
                    .map(|(n, k)| format!("\"{n}\" ({k})"))
                    .collect();
                return fail(format!(
                    "parameter {}.{variable}: {e} nor an item of its enumeration ({})",
                    component.name,
                    if names.is_empty() {
                        "none declared".to_string()
                    } else {
                        names.join(", ")
                    }
                ));
            }
        }
        match Value::parse(v.ty, text) {
            Ok(value) => Some(Setting {
                component: i,
                variable: v.name.clone(),
                vr: v.value_reference,
                value,
                origin: origin.into(),
            }),
            Err(e) => fail(format!("parameter {}.{variable}: {e}", component.name)),
        }
    }
}
