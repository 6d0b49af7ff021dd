//! `modelDescription.xml` of FMI 2.0, read with quick-xml and serde.
//!
//! Strict where the standard requires something of a Co-Simulation FMU (the attributes
//! `fmiVersion="2.0"`, `modelName`, `guid`; a `CoSimulation` element with a
//! `modelIdentifier`; each `ScalarVariable` with a unique `name`, a `valueReference` and
//! exactly one type element; valid `causality`/`variability`/`initial` values), lenient about
//! everything else: vendor annotations, unknown elements and attributes are ignored, so this
//! master is never stricter than the standard. The rules a file can break and still be read
//! (the combinations of causality, variability and initial, start values, the outputs of
//! `ModelStructure`) are collected as [`ModelDescription::violations`], for the master to
//! refuse or, when asked to be lenient, to warn about; `InitialUnknowns`, which some
//! exporters (pythonfmu) write imperfectly and a co-simulation master does not use, are not
//! checked.
//!
//! Model Exchange (FMI 2.0 chapter 3) is read beside: the `<ModelExchange>` element and its
//! capability flags, `numberOfEventIndicators`, the `derivative` attribute of Reals and
//! `<ModelStructure><Derivatives>`, from which the continuous states follow (the variables
//! the derivatives are derivatives of, in the order of `<Derivatives>`, section 3.2). Its
//! rules are collected apart, as [`ModelDescription::model_exchange_violations`], so a
//! Co-Simulation run is never refused for them.
//!
//! Reading happens in three passes. A quick-xml event pass checks that the document is well
//! formed and records the line of every `ScalarVariable`; serde then maps the document onto
//! permissive structs (every attribute an optional string); the last pass checks and converts
//! them, so every problem is reported with the line of the element it concerns.

use std::collections::HashMap;

use quick_xml::events::Event;
use serde::Deserialize;

use crate::error::ImportError;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// The type element of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VariableType {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

impl VariableType {
    pub fn name(self) -> &'static str {
        match self {
            Self::Real => "Real",
            Self::Integer => "Integer",
            Self::Boolean => "Boolean",
            Self::String => "String",
            Self::Enumeration => "Enumeration",
        }
    }
}

/// A start value, typed like its variable (Enumeration values are Integers).
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl Value {
    /// Parses `text` as a value of type `ty` (FMI/XSD lexical forms: `true`/`false`/`1`/`0`
    /// for booleans).
    pub fn parse(ty: VariableType, text: &str) -> Result<Value, String> {
        let text_trim = text.trim();
        match ty {
            VariableType::Real => text_trim
                .parse::<f64>()
                .map(Value::Real)
                .map_err(|_| format!("'{text}' is not a Real")),
            VariableType::Integer | VariableType::Enumeration => text_trim
                .parse::<i32>()
                .map(Value::Integer)
                .map_err(|_| format!("'{text}' is not an Integer")),
            VariableType::Boolean => match text_trim {
                "true" | "1" => Ok(Value::Boolean(true)),
                "false" | "0" => Ok(Value::Boolean(false)),
                _ => Err(format!("'{text}' is not a Boolean (true, false, 1 or 0)")),
            },
            VariableType::String => Ok(Value::String(text.to_string())),
        }
    }
}

#[derive(Debug, Clone)]
pub struct ScalarVariable {
    pub name: String,
    pub value_reference: u32,
    pub description: Option<String>,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub ty: VariableType,
    pub start: Option<Value>,
    /// The unit of a Real, its own or that of its declared type.
    pub unit: Option<String>,
    /// Line of the `ScalarVariable` element in modelDescription.xml.
    pub line: usize,
    /// An Enumeration's items (name, value) from its declared type in `TypeDefinitions`
    /// (FMI 2.0 section 2.2.3); empty for other types. An SSP `ssv:Enumeration` value names
    /// an item.
    pub items: Vec<(String, i32)>,
    /// The `derivative` attribute of a Real: the 0-based index in `ModelVariables` of the
    /// state this variable is the derivative of (the file gives it 1-based).
    pub derivative: Option<usize>,
}

#[derive(Debug, Clone)]
pub struct CoSimulation {
    pub model_identifier: String,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub can_handle_variable_communication_step_size: bool,
    pub can_interpolate_inputs: bool,
    pub needs_execution_tool: bool,
}

/// The `<ModelExchange>` element (FMI 2.0 section 3.3).
#[derive(Debug, Clone)]
pub struct ModelExchange {
    pub model_identifier: String,
    pub needs_execution_tool: bool,
    pub completed_integrator_step_not_needed: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivative: bool,
}

/// An `<Unknown>` of `<ModelStructure>` (section 2.2.8): a variable and what it depends on.
#[derive(Debug, Clone, PartialEq)]
pub struct Unknown {
    /// 0-based index in `ModelVariables`.
    pub index: usize,
    /// 0-based indices of the knowns it depends on; `None` when the attribute is absent,
    /// which means it may depend on all of them (section 2.2.8).
    pub dependencies: Option<Vec<usize>>,
}

#[derive(Debug, Clone, Default)]
pub struct DefaultExperiment {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub step_size: Option<f64>,
}

#[derive(Debug, Clone)]
pub struct ModelDescription {
    pub fmi_version: String,
    pub model_name: String,
    pub guid: String,
    pub description: Option<String>,
    pub generation_tool: Option<String>,
    /// `<CoSimulation>`, when the FMU offers Co-Simulation; an FMU offers at least one of
    /// the two interfaces (FMI 2.0 section 2.2.1).
    pub co_simulation: Option<CoSimulation>,
    /// `<ModelExchange>`, when the FMU offers Model Exchange.
    pub model_exchange: Option<ModelExchange>,
    /// `numberOfEventIndicators` (0 when absent).
    pub number_of_event_indicators: usize,
    /// `<ModelStructure><Outputs>` as read (entries with a bad index left out; they are
    /// [`violations`](Self::violations)).
    pub outputs: Vec<Unknown>,
    /// `<ModelStructure><Derivatives>`, in order (entries with a bad index left out).
    pub derivatives: Vec<Unknown>,
    /// The continuous states: for each derivative in `derivatives`, the 0-based index of the
    /// variable it is the derivative of (its `derivative` attribute); the order of
    /// `fmi2GetContinuousStates` (section 3.2.2).
    pub continuous_states: Vec<usize>,
    /// The number of continuous states `nx`: the number of `<Derivatives><Unknown>` elements
    /// (section 2.2.8), as fmpy counts them; equal to `continuous_states.len()` unless the
    /// file breaks a Model Exchange rule ([`model_exchange_violations`](Self::model_exchange_violations)),
    /// when it is still the length of the FMU's state vector.
    pub number_of_continuous_states: usize,
    /// What FMI 2.0 forbids in the Model Exchange parts of this file (the derivatives and
    /// their states, `numberOfEventIndicators`): refused by a master that runs the FMU
    /// through Model Exchange, ignored for Co-Simulation.
    pub model_exchange_violations: Vec<Violation>,
    pub default_experiment: Option<DefaultExperiment>,
    pub variables: Vec<ScalarVariable>,
    /// What FMI 2.0 forbids in this file but does not stop a master from running it
    /// (FMI 2.0 sections 2.2.7 and 2.2.8): a master refuses these unless asked to be lenient.
    pub violations: Vec<Violation>,
    by_name: HashMap<String, usize>,
}

/// A rule of FMI 2.0 that a model description breaks, with the line of the element.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    pub line: Option<usize>,
    pub message: String,
}

impl ModelDescription {
    /// The variable called `name`, if there is one.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.by_name.get(name).map(|&i| &self.variables[i])
    }

    /// The modelIdentifier of Co-Simulation, else of Model Exchange: the name of the binary
    /// a master loads first (and the instance name fmpy gives a single FMU).
    pub fn model_identifier(&self) -> &str {
        match (&self.co_simulation, &self.model_exchange) {
            (Some(cs), _) => &cs.model_identifier,
            (None, Some(me)) => &me.model_identifier,
            // parse() refuses a file with neither.
            (None, None) => "",
        }
    }

    /// Parses the text of a modelDescription.xml; `file` names it in errors (e.g.
    /// `ThermalPlant.fmu: modelDescription.xml`).
    pub fn parse(xml: &str, file: &str) -> Result<ModelDescription, ImportError> {
        let err = |line: Option<usize>, problem: String| ImportError::ModelDescription {
            file: file.to_string(),
            line,
            problem,
        };
        // A UTF-8 byte order mark is allowed before the XML declaration.
        let xml = xml.strip_prefix('\u{feff}').unwrap_or(xml);
        let index = scan(xml).map_err(|(line, problem)| err(Some(line), problem))?;
        let raw: RawModelDescription = quick_xml::de::from_str(xml).map_err(|e| {
            err(
                None,
                format!("does not have the structure of an FMI 2.0 model description ({e})"),
            )
        })?;
        let root_line = Some(index.root_line);
        if index.root_name != "fmiModelDescription" {
            return Err(err(
                root_line,
                format!(
                    "the root element is <{}>, not <fmiModelDescription>",
                    index.root_name
                ),
            ));
        }
        let required =
            |value: Option<String>, attribute: &str, element: &str, line: Option<usize>| {
                value.filter(|v| !v.trim().is_empty()).ok_or_else(|| {
                    err(
                        line,
                        format!("<{element}> lacks the required attribute {attribute}"),
                    )
                })
            };
        let fmi_version = required(
            raw.fmi_version,
            "fmiVersion",
            "fmiModelDescription",
            root_line,
        )?;
        if fmi_version.trim() != "2.0" {
            return Err(err(
                root_line,
                format!("fmiVersion is \"{fmi_version}\"; this master imports FMI 2.0 FMUs only"),
            ));
        }
        let model_name = required(
            raw.model_name,
            "modelName",
            "fmiModelDescription",
            root_line,
        )?;
        let guid = required(raw.guid, "guid", "fmiModelDescription", root_line)?;

        if raw.co_simulation.is_none() && raw.model_exchange.is_none() {
            return Err(err(
                root_line,
                "has neither <CoSimulation> nor <ModelExchange>: an FMU offers at least one of the two interfaces (FMI 2.0 section 2.2.1)".into(),
            ));
        }
        let cs_line = index.co_simulation_line;
        let co_simulation = match raw.co_simulation {
            None => None,
            Some(cs) => {
                let model_identifier = required(
                    cs.model_identifier,
                    "modelIdentifier",
                    "CoSimulation",
                    cs_line,
                )?;
                // The identifier becomes a file name (binaries/linux64/<id>.so) and C symbol prefix:
                // only a C identifier is allowed, which also keeps it from naming another directory.
                let is_c_identifier = model_identifier
                    .chars()
                    .next()
                    .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
                    && model_identifier
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_');
                if !is_c_identifier {
                    return Err(err(
                        cs_line,
                        format!("modelIdentifier \"{model_identifier}\" is not a C identifier"),
                    ));
                }
                let flag = |value: Option<String>, attribute: &str| -> Result<bool, ImportError> {
                    match value.as_deref().map(str::trim) {
                        None | Some("false") | Some("0") => Ok(false),
                        Some("true") | Some("1") => Ok(true),
                        Some(other) => Err(err(
                            cs_line,
                            format!(
                                "<CoSimulation> attribute {attribute}=\"{other}\" is not a boolean"
                            ),
                        )),
                    }
                };
                Some(CoSimulation {
                    model_identifier,
                    can_get_and_set_fmu_state: flag(
                        cs.can_get_and_set_fmu_state,
                        "canGetAndSetFMUstate",
                    )?,
                    can_serialize_fmu_state: flag(
                        cs.can_serialize_fmu_state,
                        "canSerializeFMUstate",
                    )?,
                    can_handle_variable_communication_step_size: flag(
                        cs.can_handle_variable_communication_step_size,
                        "canHandleVariableCommunicationStepSize",
                    )?,
                    can_interpolate_inputs: flag(
                        cs.can_interpolate_inputs,
                        "canInterpolateInputs",
                    )?,
                    needs_execution_tool: flag(cs.needs_execution_tool, "needsExecutionTool")?,
                })
            }
        };

        let me_line = index.model_exchange_line;
        let model_exchange = match raw.model_exchange {
            None => None,
            Some(me) => {
                let me_identifier = required(
                    me.model_identifier,
                    "modelIdentifier",
                    "ModelExchange",
                    me_line,
                )?;
                let is_c = me_identifier
                    .chars()
                    .next()
                    .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
                    && me_identifier
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_');
                if !is_c {
                    return Err(err(
                        me_line,
                        format!("modelIdentifier \"{me_identifier}\" is not a C identifier"),
                    ));
                }
                let flag = |value: Option<String>, attribute: &str| -> Result<bool, ImportError> {
                    match value.as_deref().map(str::trim) {
                        None | Some("false") | Some("0") => Ok(false),
                        Some("true") | Some("1") => Ok(true),
                        Some(other) => Err(err(
                            me_line,
                            format!(
                                "<ModelExchange> attribute {attribute}=\"{other}\" is not a boolean"
                            ),
                        )),
                    }
                };
                Some(ModelExchange {
                    model_identifier: me_identifier,
                    needs_execution_tool: flag(me.needs_execution_tool, "needsExecutionTool")?,
                    completed_integrator_step_not_needed: flag(
                        me.completed_integrator_step_not_needed,
                        "completedIntegratorStepNotNeeded",
                    )?,
                    can_get_and_set_fmu_state: flag(
                        me.can_get_and_set_fmu_state,
                        "canGetAndSetFMUstate",
                    )?,
                    can_serialize_fmu_state: flag(
                        me.can_serialize_fmu_state,
                        "canSerializeFMUstate",
                    )?,
                    provides_directional_derivative: flag(
                        me.provides_directional_derivative,
                        "providesDirectionalDerivative",
                    )?,
                })
            }
        };
        let number_of_event_indicators = match raw.number_of_event_indicators.as_deref() {
            None => 0,
            Some(text) => text.trim().parse::<usize>().map_err(|_| {
                err(
                    root_line,
                    format!("numberOfEventIndicators=\"{text}\" is not an unsigned integer"),
                )
            })?,
        };

        let real_number = |value: Option<String>,
                           attribute: &str,
                           line: Option<usize>|
         -> Result<Option<f64>, ImportError> {
            value
                .map(|v| {
                    v.trim()
                        .parse::<f64>()
                        .map_err(|_| err(line, format!("{attribute}=\"{v}\" is not a number")))
                })
                .transpose()
        };
        let default_experiment = match raw.default_experiment {
            None => None,
            Some(de) => {
                let line = index.default_experiment_line;
                Some(DefaultExperiment {
                    start_time: real_number(de.start_time, "DefaultExperiment startTime", line)?,
                    stop_time: real_number(de.stop_time, "DefaultExperiment stopTime", line)?,
                    tolerance: real_number(de.tolerance, "DefaultExperiment tolerance", line)?,
                    step_size: real_number(de.step_size, "DefaultExperiment stepSize", line)?,
                })
            }
        };

        let simple_types = raw
            .type_definitions
            .map(|t| t.simple_types)
            .unwrap_or_default();
        let type_items: HashMap<String, Vec<(String, i32)>> = simple_types
            .iter()
            .filter_map(|t| {
                let items = t
                    .enumeration
                    .first()?
                    .items
                    .iter()
                    .filter_map(|i| {
                        Some((i.name.clone()?, i.value.as_deref()?.trim().parse().ok()?))
                    })
                    .collect();
                Some((t.name.clone()?, items))
            })
            .collect();
        let type_units: HashMap<String, String> = simple_types
            .into_iter()
            .filter_map(|t| Some((t.name?, t.real.first()?.unit.clone()?)))
            .collect();

        let raw_variables = raw.model_variables.map(|m| m.variables).unwrap_or_default();
        if raw_variables.len() != index.variable_lines.len() {
            return Err(err(
                None,
                format!(
                    "has {} <ScalarVariable> elements, {} of them inside <ModelVariables>",
                    index.variable_lines.len(),
                    raw_variables.len()
                ),
            ));
        }
        let mut variables = Vec::with_capacity(raw_variables.len());
        let mut by_name = HashMap::with_capacity(raw_variables.len());
        for (raw_var, &line) in raw_variables.into_iter().zip(&index.variable_lines) {
            let variable = convert_variable(raw_var, line, &type_units, &type_items)
                .map_err(|p| err(Some(line), p))?;
            if let Some(&first) = by_name.get(&variable.name) {
                let first: &ScalarVariable = &variables[first];
                return Err(err(
                    Some(line),
                    format!(
                        "variable \"{}\" is declared twice (first on line {})",
                        variable.name, first.line
                    ),
                ));
            }
            by_name.insert(variable.name.clone(), variables.len());
            variables.push(variable);
        }
        let outputs = raw.model_structure.as_ref().map(|m| {
            m.outputs
                .as_ref()
                .map(|o| o.unknowns.iter().map(|u| u.index.clone()).collect())
                .unwrap_or_default()
        });
        let violations = validate(&variables, outputs, &index);
        let structure = raw.model_structure.as_ref();
        let read_unknowns = |unknowns: Option<&RawUnknowns>| -> Vec<Unknown> {
            unknowns
                .map(|u| {
                    u.unknowns
                        .iter()
                        .filter_map(|u| unknown(u, variables.len()))
                        .collect()
                })
                .unwrap_or_default()
        };
        let outputs = read_unknowns(structure.and_then(|m| m.outputs.as_ref()));
        let raw_derivatives: Vec<&RawUnknown> = structure
            .and_then(|m| m.derivatives.as_ref())
            .map(|d| d.unknowns.iter().collect())
            .unwrap_or_default();
        let number_of_continuous_states = raw_derivatives.len();
        let (derivatives, continuous_states, model_exchange_violations) =
            validate_model_exchange(&variables, &raw_derivatives, &index);
        Ok(ModelDescription {
            violations,
            model_exchange,
            number_of_event_indicators,
            outputs,
            derivatives,
            continuous_states,
            number_of_continuous_states,
            model_exchange_violations,
            fmi_version,
            model_name,
            guid,
            description: raw.description,
            generation_tool: raw.generation_tool,
            co_simulation,
            default_experiment,
            variables,
            by_name,
        })
    }
}

fn convert_variable(
    raw: RawScalarVariable,
    line: usize,
    type_units: &HashMap<String, String>,
    type_items: &HashMap<String, Vec<(String, i32)>>,
) -> Result<ScalarVariable, String> {
    let name = raw
        .name
        .filter(|n| !n.is_empty())
        .ok_or("<ScalarVariable> lacks the required attribute name")?;
    let value_reference = raw.value_reference.ok_or_else(|| {
        format!("variable \"{name}\" lacks the required attribute valueReference")
    })?;
    let value_reference: u32 = value_reference.trim().parse().map_err(|_| {
        format!(
            "variable \"{name}\": valueReference=\"{value_reference}\" is not an unsigned integer"
        )
    })?;
    let causality = match raw.causality.as_deref() {
        None | Some("local") => Causality::Local,
        Some("parameter") => Causality::Parameter,
        Some("calculatedParameter") => Causality::CalculatedParameter,
        Some("input") => Causality::Input,
        Some("output") => Causality::Output,
        Some("independent") => Causality::Independent,
        Some(other) => {
            return Err(format!(
                "variable \"{name}\": causality=\"{other}\" is not an FMI 2.0 causality"
            ))
        }
    };
    let variability = match raw.variability.as_deref() {
        None | Some("continuous") => Variability::Continuous,
        Some("constant") => Variability::Constant,
        Some("fixed") => Variability::Fixed,
        Some("tunable") => Variability::Tunable,
        Some("discrete") => Variability::Discrete,
        Some(other) => {
            return Err(format!(
                "variable \"{name}\": variability=\"{other}\" is not an FMI 2.0 variability"
            ))
        }
    };
    let initial = match raw.initial.as_deref() {
        None => None,
        Some("exact") => Some(Initial::Exact),
        Some("approx") => Some(Initial::Approx),
        Some("calculated") => Some(Initial::Calculated),
        Some(other) => {
            return Err(format!(
                "variable \"{name}\": initial=\"{other}\" is not an FMI 2.0 initial"
            ))
        }
    };
    let mut types: Vec<(VariableType, RawType)> = Vec::with_capacity(1);
    types.extend(raw.real.into_iter().map(|t| (VariableType::Real, t)));
    types.extend(raw.integer.into_iter().map(|t| (VariableType::Integer, t)));
    types.extend(raw.boolean.into_iter().map(|t| (VariableType::Boolean, t)));
    types.extend(raw.string.into_iter().map(|t| (VariableType::String, t)));
    types.extend(
        raw.enumeration
            .into_iter()
            .map(|t| (VariableType::Enumeration, t)),
    );
    if types.len() != 1 {
        return Err(format!(
            "variable \"{name}\" has {} type elements (Real, Integer, Boolean, String or Enumeration); FMI 2.0 requires exactly one",
            types.len()
        ));
    }
    let (ty, raw_type) = types.remove(0);
    let start = raw_type
        .start
        .as_deref()
        .map(|s| Value::parse(ty, s))
        .transpose()
        .map_err(|e| format!("variable \"{name}\": start value {e}"))?;
    let declared_type = raw_type.declared_type.clone();
    // A derivative attribute that is no 1-based index is taken as absent: it matters to Model
    // Exchange only, whose checks then report the listed derivative without one
    // (`validate_model_exchange`), so a Co-Simulation run is not refused for it.
    let derivative = match raw_type.derivative.as_deref() {
        Some(text) if ty == VariableType::Real => match text.trim().parse::<usize>() {
            Ok(i) if i >= 1 => Some(i - 1),
            _ => None,
        },
        _ => None,
    };
    let unit = if ty == VariableType::Real {
        raw_type.unit.or_else(|| {
            raw_type
                .declared_type
                .as_ref()
                .and_then(|t| type_units.get(t).cloned())
        })
    } else {
        None
    };
    Ok(ScalarVariable {
        name,
        value_reference,
        description: raw.description,
        causality,
        variability,
        initial,
        ty,
        start,
        unit,
        line,
        items: if ty == VariableType::Enumeration {
            declared_type
                .and_then(|t| type_items.get(&t).cloned())
                .unwrap_or_default()
        } else {
            Vec::new()
        },
        derivative,
    })
}

/// An `<Unknown>` with a valid 1-based index, converted to 0-based (dependencies too). A
/// `dependencies` list with an entry that is not the index of a variable is taken as absent:
/// the unknown may depend on every known (section 2.2.8), the safe side for a master that
/// orders evaluations by it.
fn unknown(raw: &RawUnknown, variables: usize) -> Option<Unknown> {
    let index = raw.index.as_deref()?.trim().parse::<usize>().ok()?;
    if !(1..=variables).contains(&index) {
        return None;
    }
    let dependencies = raw.dependencies.as_deref().and_then(|d| {
        d.split_whitespace()
            .map(|i| match i.parse::<usize>() {
                Ok(i) if (1..=variables).contains(&i) => Some(i - 1),
                _ => None,
            })
            .collect::<Option<Vec<usize>>>()
    });
    Some(Unknown {
        index: index - 1,
        dependencies,
    })
}

/// The Model Exchange rules of FMI 2.0 (as fmpy's validation checks them): each
/// `<Derivatives><Unknown>` names a Real variable with a `derivative` attribute, once; that
/// attribute names a continuous Real (the state), each state is the state of one derivative;
/// every variable with a `derivative` attribute is listed (section 2.2.8). Returns the valid
/// derivatives, their states in order, and the violations.
fn validate_model_exchange(
    variables: &[ScalarVariable],
    raw: &[&RawUnknown],
    index: &Index,
) -> (Vec<Unknown>, Vec<usize>, Vec<Violation>) {
    let mut found = Vec::new();
    let mut derivatives = Vec::new();
    let mut states = Vec::new();
    let mut listed = vec![false; variables.len()];
    for (k, u) in raw.iter().enumerate() {
        let line = index
            .derivative_lines
            .get(k)
            .copied()
            .or(index.model_structure_line);
        let mut say = |message: String| found.push(Violation { line, message });
        let text = u.index.as_deref().unwrap_or("");
        let Some(d) = unknown(u, variables.len()) else {
            say(format!(
                "<ModelStructure><Derivatives><Unknown index=\"{text}\">: not the 1-based index of one of the {} ScalarVariables (FMI 2.0 section 2.2.8)",
                variables.len()
            ));
            continue;
        };
        let v = &variables[d.index];
        let Some(state) = v.derivative else {
            say(format!(
                "<ModelStructure><Derivatives><Unknown index=\"{text}\">: variable \"{}\" has no derivative attribute that is a 1-based variable index (FMI 2.0 section 2.2.8)",
                v.name
            ));
            continue;
        };
        if std::mem::replace(&mut listed[d.index], true) {
            say(format!(
                "<ModelStructure><Derivatives>: \"{}\" is listed twice (FMI 2.0 section 2.2.8)",
                v.name
            ));
            continue;
        }
        let Some(s) = variables.get(state) else {
            say(format!(
                "variable \"{}\": derivative=\"{}\" is not the index of one of the {} ScalarVariables (FMI 2.0 section 2.2.7)",
                v.name,
                state + 1,
                variables.len()
            ));
            continue;
        };
        if s.ty != VariableType::Real || s.variability != Variability::Continuous {
            say(format!(
                "variable \"{}\" is the derivative of \"{}\", which is not a continuous Real (FMI 2.0 section 2.2.7)",
                v.name, s.name
            ));
            continue;
        }
        if states.contains(&state) {
            say(format!(
                "\"{}\" is the state of two derivatives (FMI 2.0 section 2.2.8)",
                s.name
            ));
            continue;
        }
        states.push(state);
        derivatives.push(d);
    }
    for (i, v) in variables.iter().enumerate() {
        if v.derivative.is_some() && !listed[i] {
            found.push(Violation {
                line: Some(v.line),
                message: format!(
                    "variable \"{}\" has a derivative attribute but <ModelStructure><Derivatives> does not list it (index {}; FMI 2.0 section 2.2.8)",
                    v.name,
                    i + 1
                ),
            });
        }
    }
    (derivatives, states, found)
}

/// The rules of FMI 2.0 that the parser does not need to read the file but a master must not
/// ignore, checked as fmpy's validation checks them (its messages name the same rules):
/// - section 2.2.7, the table of causality and variability: which combinations are allowed
///   (only a Real may be continuous; a parameter is fixed or tunable; an input is discrete or
///   continuous; the independent variable is continuous);
/// - the same section's table of `initial` for each combination, and the start value that an
///   `initial` asks for (exact and approx need one, calculated must have none; an input needs
///   one);
/// - section 2.2.8: `<ModelStructure>` is required, and its `<Outputs>` lists every output
///   exactly once, by its 1-based index in `<ModelVariables>`.
///
/// `InitialUnknowns` are not checked: exporters (pythonfmu) write them imperfectly and a
/// co-simulation master does not use them.
fn validate(
    variables: &[ScalarVariable],
    outputs: Option<Vec<Option<String>>>,
    index: &Index,
) -> Vec<Violation> {
    use Causality as C;
    use Variability as V;
    let mut found = Vec::new();
    for v in variables {
        let mut say = |message: String| {
            found.push(Violation {
                line: Some(v.line),
                message: format!("variable \"{}\": {message}", v.name),
            })
        };
        if v.variability == V::Continuous && v.ty != VariableType::Real {
            say(format!(
                "{} variables cannot be continuous; only Real ones can (FMI 2.0 section 2.2.7)",
                v.ty.name()
            ));
        }
        let allowed = match (v.causality, v.variability) {
            (C::Parameter | C::CalculatedParameter, V::Fixed | V::Tunable) => true,
            (C::Parameter | C::CalculatedParameter, _) => false,
            (C::Input, V::Discrete | V::Continuous) => true,
            (C::Input, _) => false,
            (C::Output, V::Constant | V::Discrete | V::Continuous) => true,
            (C::Output, _) => false,
            (C::Local, _) => true,
            (C::Independent, V::Continuous) => true,
            (C::Independent, _) => false,
        };
        if !allowed {
            say(format!(
                "causality=\"{}\" with variability=\"{}\" is not allowed (FMI 2.0 section 2.2.7)",
                causality_text(v.causality),
                variability_text(v.variability)
            ));
            continue;
        }
        // The initial values allowed for the combination, and the default (FMI 2.0 section
        // 2.2.7, second table); empty: initial must not be given.
        let (permitted, default): (&[Initial], Option<Initial>) = match (v.causality, v.variability)
        {
            // FMI 2.0 gives an input no initial; fmpy takes it as "exact" and accepts that.
            (C::Input, _) => (&[Initial::Exact], Some(Initial::Exact)),
            (C::Independent, _) => (&[], None),
            (_, V::Constant) | (C::Parameter, _) => (&[Initial::Exact], Some(Initial::Exact)),
            (C::CalculatedParameter, _) | (C::Local, V::Fixed | V::Tunable) => (
                &[Initial::Calculated, Initial::Approx],
                Some(Initial::Calculated),
            ),
            _ => (
                &[Initial::Exact, Initial::Approx, Initial::Calculated],
                Some(Initial::Calculated),
            ),
        };
        match v.initial {
            Some(i) if !permitted.contains(&i) => {
                say(format!(
                    "initial=\"{}\" is not allowed with causality=\"{}\" and variability=\"{}\" (FMI 2.0 section 2.2.7)",
                    initial_text(i),
                    causality_text(v.causality),
                    variability_text(v.variability)
                ));
                continue;
            }
            _ => {}
        }
        match (v.causality, v.initial.or(default), v.start.is_some()) {
            (C::Input, _, false) => {
                say("an input needs a start value (FMI 2.0 section 2.2.7)".into())
            }
            (C::Independent, _, true) => say(
                "the independent variable must not have a start value (FMI 2.0 section 2.2.7)"
                    .into(),
            ),
            (_, Some(i @ (Initial::Exact | Initial::Approx)), false) => say(format!(
                "initial=\"{}\" needs a start value (FMI 2.0 section 2.2.7)",
                initial_text(i)
            )),
            (_, Some(Initial::Calculated), true) => say(
                "initial=\"calculated\" must not have a start value (FMI 2.0 section 2.2.7)".into(),
            ),
            _ => {}
        }
    }
    let Some(outputs) = outputs else {
        found.push(Violation {
            line: Some(index.root_line),
            message: "has no <ModelStructure>, which FMI 2.0 section 2.2.8 requires".into(),
        });
        return found;
    };
    let mut listed = vec![false; variables.len()];
    for (k, text) in outputs.iter().enumerate() {
        let line = index
            .output_lines
            .get(k)
            .copied()
            .or(index.model_structure_line);
        let mut say = |message: String| found.push(Violation { line, message });
        let Some(text) = text else {
            say(
                "<ModelStructure><Outputs><Unknown> lacks its index (FMI 2.0 section 2.2.8)".into(),
            );
            continue;
        };
        let i = match text.trim().parse::<usize>() {
            Ok(i) if (1..=variables.len()).contains(&i) => i - 1,
            _ => {
                say(format!(
                    "<ModelStructure><Outputs><Unknown index=\"{text}\">: not the 1-based index of one of the {} ScalarVariables (FMI 2.0 section 2.2.8)",
                    variables.len()
                ));
                continue;
            }
        };
        let v = &variables[i];
        if v.causality != C::Output {
            say(format!(
                "<ModelStructure><Outputs><Unknown index=\"{text}\">: variable \"{}\" is not an output (FMI 2.0 section 2.2.8)",
                v.name
            ));
        } else if std::mem::replace(&mut listed[i], true) {
            say(format!(
                "<ModelStructure><Outputs>: output \"{}\" (index {text}) is listed twice (FMI 2.0 section 2.2.8)",
                v.name
            ));
        }
    }
    for (i, v) in variables.iter().enumerate() {
        if v.causality == C::Output && !listed[i] {
            found.push(Violation {
                line: index.model_structure_line,
                message: format!(
                    "<ModelStructure><Outputs> does not list the output \"{}\" (index {}; FMI 2.0 section 2.2.8)",
                    v.name,
                    i + 1
                ),
            });
        }
    }
    found
}

fn causality_text(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
        Causality::Independent => "independent",
    }
}

fn variability_text(v: Variability) -> &'static str {
    match v {
        Variability::Constant => "constant",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

fn initial_text(i: Initial) -> &'static str {
    match i {
        Initial::Exact => "exact",
        Initial::Approx => "approx",
        Initial::Calculated => "calculated",
    }
}

/// What the event pass learns: lines of the elements the checks report on.
struct Index {
    root_name: String,
    root_line: usize,
    co_simulation_line: Option<usize>,
    model_exchange_line: Option<usize>,
    default_experiment_line: Option<usize>,
    variable_lines: Vec<usize>,
    model_structure_line: Option<usize>,
    /// Lines of the `<Unknown>` elements of `<ModelStructure><Outputs>`.
    output_lines: Vec<usize>,
    /// Lines of the `<Unknown>` elements of `<ModelStructure><Derivatives>`.
    derivative_lines: Vec<usize>,
}

/// 1-based lines of byte offsets in a text, for offsets met in increasing order (as a parser
/// meets its events): each call counts only the newlines since the previous offset, so a
/// whole document costs one pass over it. (Counting from byte 0 at every event made parsing
/// quadratic: 33 s for 80,000 elements.) An offset before the previous one recounts from the
/// start, which a parser does at most once, for its error.
#[derive(Debug, Clone)]
pub struct Lines<'a> {
    text: &'a [u8],
    pos: usize,
    line: usize,
    scanned: usize,
}

impl<'a> Lines<'a> {
    pub fn new(text: &'a str) -> Lines<'a> {
        Lines {
            text: text.as_bytes(),
            pos: 0,
            line: 1,
            scanned: 0,
        }
    }

    /// The 1-based line of byte offset `pos` (the end of the text if beyond it).
    pub fn at(&mut self, pos: usize) -> usize {
        let pos = pos.min(self.text.len());
        if pos < self.pos {
            self.pos = 0;
            self.line = 1;
        }
        let newlines = self.text[self.pos..pos].iter().filter(|&&b| b == b'\n');
        self.line += newlines.count();
        self.scanned += pos - self.pos;
        self.pos = pos;
        self.line
    }

    /// Bytes examined so far, over all calls: the work the line numbers cost.
    pub fn scanned(&self) -> usize {
        self.scanned
    }
}

/// The well-formedness pass: every syntax error is returned with its line.
fn scan(xml: &str) -> Result<Index, (usize, String)> {
    let mut reader = quick_xml::Reader::from_str(xml);
    reader.config_mut().check_end_names = true;
    let mut index = Index {
        root_name: String::new(),
        root_line: 1,
        co_simulation_line: None,
        model_exchange_line: None,
        default_experiment_line: None,
        variable_lines: Vec::new(),
        model_structure_line: None,
        output_lines: Vec::new(),
        derivative_lines: Vec::new(),
    };
    let mut open: Vec<(String, usize)> = Vec::new();
    let mut lines = Lines::new(xml);
    loop {
        let start = reader.buffer_position() as usize;
        let event = reader.read_event().map_err(|e| {
            let pos = reader.error_position() as usize;
            (lines.at(pos), format!("malformed XML: {e}"))
        })?;
        let (element, is_empty) = match &event {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                open.pop();
                continue;
            }
            Event::Eof => break,
            Event::Text(text) if open.is_empty() && !text.iter().all(u8::is_ascii_whitespace) => {
                return Err((
                    lines.at(start),
                    "malformed XML: text outside the root element".into(),
                ));
            }
            _ => continue,
        };
        let line = lines.at(start);
        for attribute in element.attributes() {
            attribute.map_err(|e| (line, format!("malformed XML attribute: {e}")))?;
        }
        let name = String::from_utf8_lossy(element.name().as_ref()).into_owned();
        if open.is_empty() {
            if !index.root_name.is_empty() {
                return Err((
                    line,
                    format!("a second root element <{name}> follows the first"),
                ));
            }
            index.root_name = name.clone();
            index.root_line = line;
        }
        match name.as_str() {
            "ScalarVariable" => index.variable_lines.push(line),
            "CoSimulation" if open.len() == 1 => index.co_simulation_line = Some(line),
            "ModelExchange" if open.len() == 1 => index.model_exchange_line = Some(line),
            "DefaultExperiment" if open.len() == 1 => index.default_experiment_line = Some(line),
            "ModelStructure" if open.len() == 1 => index.model_structure_line = Some(line),
            "Unknown"
                if open.len() == 3 && open[1].0 == "ModelStructure" && open[2].0 == "Outputs" =>
            {
                index.output_lines.push(line)
            }
            "Unknown"
                if open.len() == 3
                    && open[1].0 == "ModelStructure"
                    && open[2].0 == "Derivatives" =>
            {
                index.derivative_lines.push(line)
            }
            _ => {}
        }
        if !is_empty {
            open.push((name, line));
        }
    }
    if let Some((name, line)) = open.last() {
        return Err((
            lines.at(xml.len()),
            format!("malformed XML: the document ends inside <{name}> opened on line {line}"),
        ));
    }
    if index.root_name.is_empty() {
        return Err((1, "the document has no root element".into()));
    }
    Ok(index)
}

// The permissive serde mirror of the document: every attribute optional and a string, so the
// checks above can report a missing or bad value with its line instead of serde's message.

#[derive(Deserialize)]
struct RawModelDescription {
    #[serde(rename = "@fmiVersion")]
    fmi_version: Option<String>,
    #[serde(rename = "@modelName")]
    model_name: Option<String>,
    #[serde(rename = "@guid")]
    guid: Option<String>,
    #[serde(rename = "@description")]
    description: Option<String>,
    #[serde(rename = "@generationTool")]
    generation_tool: Option<String>,
    #[serde(rename = "@numberOfEventIndicators")]
    number_of_event_indicators: Option<String>,
    #[serde(rename = "CoSimulation")]
    co_simulation: Option<RawCoSimulation>,
    #[serde(rename = "ModelExchange")]
    model_exchange: Option<RawModelExchange>,
    #[serde(rename = "TypeDefinitions")]
    type_definitions: Option<RawTypeDefinitions>,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: Option<RawDefaultExperiment>,
    #[serde(rename = "ModelVariables")]
    model_variables: Option<RawModelVariables>,
    #[serde(rename = "ModelStructure")]
    model_structure: Option<RawModelStructure>,
}

#[derive(Deserialize)]
struct RawModelStructure {
    #[serde(rename = "Outputs")]
    outputs: Option<RawUnknowns>,
    #[serde(rename = "Derivatives")]
    derivatives: Option<RawUnknowns>,
}

#[derive(Deserialize)]
struct RawUnknowns {
    #[serde(rename = "Unknown", default)]
    unknowns: Vec<RawUnknown>,
}

#[derive(Deserialize)]
struct RawUnknown {
    #[serde(rename = "@index")]
    index: Option<String>,
    #[serde(rename = "@dependencies")]
    dependencies: Option<String>,
}

#[derive(Deserialize)]
struct RawModelExchange {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: Option<String>,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: Option<String>,
    #[serde(rename = "@completedIntegratorStepNotNeeded")]
    completed_integrator_step_not_needed: Option<String>,
    #[serde(rename = "@canGetAndSetFMUstate")]
    can_get_and_set_fmu_state: Option<String>,
    #[serde(rename = "@canSerializeFMUstate")]
    can_serialize_fmu_state: Option<String>,
    #[serde(rename = "@providesDirectionalDerivative")]
    provides_directional_derivative: Option<String>,
}

#[derive(Deserialize)]
struct RawCoSimulation {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: Option<String>,
    #[serde(rename = "@canGetAndSetFMUstate")]
    can_get_and_set_fmu_state: Option<String>,
    #[serde(rename = "@canSerializeFMUstate")]
    can_serialize_fmu_state: Option<String>,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    can_handle_variable_communication_step_size: Option<String>,
    #[serde(rename = "@canInterpolateInputs")]
    can_interpolate_inputs: Option<String>,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: Option<String>,
}

#[derive(Deserialize)]
struct RawTypeDefinitions {
    #[serde(rename = "SimpleType", default)]
    simple_types: Vec<RawSimpleType>,
}

#[derive(Deserialize)]
struct RawSimpleType {
    #[serde(rename = "@name")]
    name: Option<String>,
    #[serde(rename = "Real", default)]
    real: Vec<RawType>,
    #[serde(rename = "Enumeration", default)]
    enumeration: Vec<RawEnumerationType>,
}

#[derive(Deserialize)]
struct RawEnumerationType {
    #[serde(rename = "Item", default)]
    items: Vec<RawItem>,
}

#[derive(Deserialize)]
struct RawItem {
    #[serde(rename = "@name")]
    name: Option<String>,
    #[serde(rename = "@value")]
    value: Option<String>,
}

#[derive(Deserialize)]
struct RawDefaultExperiment {
    #[serde(rename = "@startTime")]
    start_time: Option<String>,
    #[serde(rename = "@stopTime")]
    stop_time: Option<String>,
    #[serde(rename = "@tolerance")]
    tolerance: Option<String>,
    #[serde(rename = "@stepSize")]
    step_size: Option<String>,
}

#[derive(Deserialize)]
struct RawModelVariables {
    #[serde(rename = "ScalarVariable", default)]
    variables: Vec<RawScalarVariable>,
}

#[derive(Deserialize)]
struct RawScalarVariable {
    #[serde(rename = "@name")]
    name: Option<String>,
    #[serde(rename = "@valueReference")]
    value_reference: Option<String>,
    #[serde(rename = "@description")]
    description: Option<String>,
    #[serde(rename = "@causality")]
    causality: Option<String>,
    #[serde(rename = "@variability")]
    variability: Option<String>,
    #[serde(rename = "@initial")]
    initial: Option<String>,
    #[serde(rename = "Real", default)]
    real: Vec<RawType>,
    #[serde(rename = "Integer", default)]
    integer: Vec<RawType>,
    #[serde(rename = "Boolean", default)]
    boolean: Vec<RawType>,
    #[serde(rename = "String", default)]
    string: Vec<RawType>,
    #[serde(rename = "Enumeration", default)]
    enumeration: Vec<RawType>,
}

#[derive(Deserialize)]
struct RawType {
    #[serde(rename = "@start")]
    start: Option<String>,
    #[serde(rename = "@unit")]
    unit: Option<String>,
    #[serde(rename = "@declaredType")]
    declared_type: Option<String>,
    #[serde(rename = "@derivative")]
    derivative: Option<String>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_numbers_cost_one_pass() {
        let text = format!(
            "<fmiModelDescription>\n{}</fmiModelDescription>\n",
            "<Tool name=\"t\"/>\n".repeat(10_000)
        );
        let mut lines = Lines::new(&text);
        let mut reader = quick_xml::Reader::from_str(&text);
        let mut last = 0;
        loop {
            let start = reader.buffer_position() as usize;
            if reader.read_event().unwrap() == Event::Eof {
                break;
            }
            last = lines.at(start);
        }
        assert_eq!(last, 10_002);
        assert!(lines.scanned() <= text.len(), "{}", lines.scanned());
        // Backwards recounts from the start, and still right.
        assert_eq!(lines.at(0), 1);
        assert_eq!(lines.at(text.len()), 10_003);
    }
}
