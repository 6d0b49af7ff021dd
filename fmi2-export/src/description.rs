//! `modelDescription.xml` and `documentation/index.html`, generated from a model's variable
//! table ([`Model::VARIABLES`]) and a freshly instantiated model (the start values).

use std::collections::HashMap;
use std::fmt::Write as _;

use quick_xml::escape::escape;
use sha2::{Digest, Sha256};

use crate::logging::LOG_CATEGORIES;
use crate::units;
use crate::variables::{
    continuous_states, Causality, Dependencies, Initial, Value, VarType, Variability, Variable,
};
use crate::Model;

/// Largest value reference a table may use: the glue dispatches through dense per-type
/// lookup vectors indexed by value reference.
pub const MAX_VALUE_REFERENCE: u32 = 65_535;

/// `generationTool` of the model description.
pub const GENERATION_TOOL: &str = concat!("thermoreg fmi2-export ", env!("CARGO_PKG_VERSION"));

/// `version` of every model description: the workspace's version (root Cargo.toml).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
/// `license`: the workspace's SPDX expression (LICENSE-MIT, LICENSE-APACHE).
pub const LICENSE: &str = env!("CARGO_PKG_LICENSE");

/// `generationDateAndTime` (xs:dateTime): fixed in the source, not read from the build's
/// clock, so that the same sources give the same model description, GUID and FMU bytes. Move
/// it to the release date with each release (CHANGELOG.md); it changes every GUID.
pub const GENERATION_DATE_AND_TIME: &str = "2026-12-15T00:00:00Z";

/// `author`: the workspace's authors (Cargo joins several with `:`).
pub fn author() -> String {
    env!("CARGO_PKG_AUTHORS").replace(':', ", ")
}

/// `copyright`: the year of [`GENERATION_DATE_AND_TIME`] and the authors.
pub fn copyright() -> String {
    format!(
        "Copyright (c) {} {}",
        &GENERATION_DATE_AND_TIME[..4],
        author()
    )
}

/// Checks the variable table: unique names, unique value references per type, known units,
/// legal causality/variability/initial combinations (FMI 2.0 section 2.2.7), setters where a
/// master may set, and dependencies that name allowed variables.
pub fn validate_table<M: Model>() -> Result<(), String> {
    let vars = M::VARIABLES;
    let mut names = HashMap::new();
    let mut refs = HashMap::new();
    for (i, v) in vars.iter().enumerate() {
        let what = format!("{}: variable `{}`", M::MODEL_IDENTIFIER, v.name);
        if v.name.is_empty() {
            return Err(format!("{what}: empty name"));
        }
        if names.insert(v.name, i).is_some() {
            return Err(format!("{what}: name declared twice"));
        }
        if v.value_reference > MAX_VALUE_REFERENCE {
            return Err(format!(
                "{what}: value reference above {MAX_VALUE_REFERENCE}"
            ));
        }
        if let Some(other) = refs.insert((v.var_type(), v.value_reference), v.name) {
            return Err(format!(
                "{what}: {} value reference {} already used by `{other}`",
                v.var_type().as_str(),
                v.value_reference
            ));
        }
        if let Some(u) = v.unit {
            if v.var_type() != VarType::Real {
                return Err(format!("{what}: only Real variables have units"));
            }
            if units::lookup(u).is_none() {
                return Err(format!(
                    "{what}: unknown unit `{u}` (add it to fmi2_export::units::UNITS)"
                ));
            }
        }
        let legal = match v.causality {
            Causality::Parameter => {
                matches!(v.variability, Variability::Fixed | Variability::Tunable)
                    && v.initial == Some(Initial::Exact)
                    && v.value.has_setter()
            }
            Causality::CalculatedParameter => {
                matches!(v.variability, Variability::Fixed | Variability::Tunable)
                    && v.initial != Some(Initial::Exact)
            }
            Causality::Input => {
                matches!(
                    v.variability,
                    Variability::Discrete | Variability::Continuous
                ) && v.initial.is_none()
                    && v.value.has_setter()
            }
            Causality::Output | Causality::Local => {
                matches!(
                    v.variability,
                    Variability::Discrete | Variability::Continuous
                ) && v.initial.is_some()
            }
        };
        let continuous_non_real =
            v.variability == Variability::Continuous && v.var_type() != VarType::Real;
        if !legal || continuous_non_real {
            return Err(format!(
                "{what}: causality {} with variability {} and initial {:?} is not a legal FMI 2.0 combination here",
                v.causality.as_str(),
                v.variability.as_str(),
                v.initial.map(Initial::as_str)
            ));
        }
    }
    let states = continuous_states(vars).map_err(|e| format!("{}: {e}", M::MODEL_IDENTIFIER))?;
    if M::MODEL_EXCHANGE.is_none() && !states.is_empty() {
        return Err(format!(
            "{}: derivatives are declared but the model has no Model Exchange interface \
             (Model::MODEL_EXCHANGE is None)",
            M::MODEL_IDENTIFIER
        ));
    }
    for (i, v) in vars.iter().enumerate() {
        let what = format!("{}: variable `{}`", M::MODEL_IDENTIFIER, v.name);
        // FMI 2.0 section 2.2.8: the knowns of an unknown are the inputs and, in Model
        // Exchange, the continuous states. An output of this layer lists inputs only (its
        // direct feedthrough, which a master's loop detection reads); a state derivative lists
        // the inputs and the states its flow map reads.
        let derivative = states.iter().any(|&(_, d)| d == i);
        if let Dependencies::On(deps) = v.dependencies {
            for d in deps {
                let j = *names
                    .get(d)
                    .ok_or_else(|| format!("{what}: dependency `{d}` is not a variable"))?;
                let is_state = states.iter().any(|&(s, _)| s == j);
                if derivative && !(vars[j].causality == Causality::Input || is_state) {
                    return Err(format!(
                        "{what}: derivative dependency `{d}` is neither an input nor a \
                         continuous state"
                    ));
                }
                if !derivative && vars[j].causality != Causality::Input {
                    return Err(format!("{what}: output dependency `{d}` is not an input"));
                }
            }
        }
        if let Dependencies::On(deps) = v.initial_dependencies {
            for d in deps {
                let j = *names
                    .get(d)
                    .ok_or_else(|| format!("{what}: initial dependency `{d}` is not a variable"))?;
                let known = vars[j].causality == Causality::Input
                    || vars[j].initial == Some(Initial::Exact);
                if !known {
                    return Err(format!(
                        "{what}: initial dependency `{d}` is neither an input nor exact-initial"
                    ));
                }
            }
        }
    }
    Ok(())
}

/// Whether the variable has a `start` attribute (FMI 2.0 section 2.2.7: required for inputs
/// and for `initial` exact or approx, forbidden for calculated).
fn has_start<M>(v: &Variable<M>) -> bool {
    v.causality == Causality::Input || matches!(v.initial, Some(Initial::Exact | Initial::Approx))
}

/// An f64 as an `xs:double` that parses back to the same bits (Rust's shortest round-trip
/// formatting), in plain notation where that is readable.
pub fn format_real(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-4..1e15).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// The start value of `v` in the fresh model `m`, as the XML attribute text.
fn start_text<M>(v: &Variable<M>, m: &M) -> String {
    match &v.value {
        Value::Real { get, .. } => format_real(get(m)),
        Value::Integer { get, .. } => get(m).to_string(),
        Value::Boolean { get, .. } => if get(m) { "true" } else { "false" }.to_string(),
        Value::String { get, .. } => get(m).to_string(),
    }
}

fn dependency_list(names: &HashMap<&str, usize>, deps: Dependencies) -> Option<String> {
    match deps {
        Dependencies::All => None,
        Dependencies::On(list) => {
            let mut idx: Vec<usize> = list
                .iter()
                .filter_map(|d| names.get(d).map(|i| i + 1))
                .collect();
            idx.sort_unstable();
            Some(
                idx.iter()
                    .map(usize::to_string)
                    .collect::<Vec<_>>()
                    .join(" "),
            )
        }
    }
}

fn render<M: Model>(guid: &str) -> Result<String, String> {
    validate_table::<M>()?;
    let fresh = M::instantiate();
    let vars = M::VARIABLES;
    let names: HashMap<&str, usize> = vars.iter().enumerate().map(|(i, v)| (v.name, i)).collect();
    // validate_table checked the derivatives.
    let states = continuous_states(vars)?;
    let id = M::MODEL_IDENTIFIER;
    let mut x = String::new();
    // `write!` into a String cannot fail; the results are ignored on purpose.
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{id}" guid="{guid}" description="{}" author="{}" version="{}" copyright="{}" license="{}" generationTool="{}" generationDateAndTime="{}" variableNamingConvention="flat" numberOfEventIndicators="{}">"#,
        escape(M::DESCRIPTION),
        escape(author()),
        escape(VERSION),
        escape(copyright()),
        escape(LICENSE),
        escape(GENERATION_TOOL),
        GENERATION_DATE_AND_TIME,
        M::MODEL_EXCHANGE.map_or(0, |me| me.number_of_event_indicators)
    );
    // FMI 2.0 section 3.3: the Model Exchange capabilities. The importer integrates, so no
    // step to complete (completedIntegratorStepNotNeeded); the FMU-state flags are the
    // Co-Simulation ones (the same glue saves and restores both).
    if M::MODEL_EXCHANGE.is_some() {
        let _ = writeln!(
            x,
            concat!(
                r#"  <ModelExchange modelIdentifier="{}" needsExecutionTool="false" "#,
                r#"completedIntegratorStepNotNeeded="true" "#,
                r#"canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" "#,
                r#"canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>"#
            ),
            id
        );
    }
    let _ = writeln!(
        x,
        concat!(
            r#"  <CoSimulation modelIdentifier="{}" needsExecutionTool="false" "#,
            r#"canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" "#,
            r#"maxOutputDerivativeOrder="0" canRunAsynchronuously="false" "#,
            r#"canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" "#,
            r#"canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>"#
        ),
        id
    );
    let mut used: Vec<&str> = Vec::new();
    for v in vars {
        if let Some(u) = v.unit {
            if !used.contains(&u) {
                used.push(u);
            }
        }
    }
    if !used.is_empty() {
        let _ = writeln!(x, "  <UnitDefinitions>");
        for u in units::UNITS.iter().filter(|u| used.contains(&u.name)) {
            let mut base = String::new();
            for (sym, e) in [("kg", u.kg), ("m", u.m), ("s", u.s), ("A", u.a), ("K", u.k)] {
                if e != 0 {
                    let _ = write!(base, r#" {sym}="{e}""#);
                }
            }
            if u.factor != 1.0 {
                let _ = write!(base, r#" factor="{}""#, format_real(u.factor));
            }
            if u.offset != 0.0 {
                let _ = write!(base, r#" offset="{}""#, format_real(u.offset));
            }
            let _ = writeln!(
                x,
                r#"    <Unit name="{}"><BaseUnit{base}/></Unit>"#,
                escape(u.name)
            );
        }
        let _ = writeln!(x, "  </UnitDefinitions>");
    }
    let _ = writeln!(x, "  <LogCategories>");
    for (name, description) in LOG_CATEGORIES {
        let _ = writeln!(
            x,
            r#"    <Category name="{name}" description="{}"/>"#,
            escape(*description)
        );
    }
    let _ = writeln!(x, "  </LogCategories>");
    if let Some(e) = M::DEFAULT_EXPERIMENT {
        let _ = writeln!(
            x,
            r#"  <DefaultExperiment startTime="{}" stopTime="{}" stepSize="{}"/>"#,
            format_real(e.start_time),
            format_real(e.stop_time),
            format_real(e.step_size)
        );
    }
    let _ = writeln!(x, "  <ModelVariables>");
    for (i, v) in vars.iter().enumerate() {
        let _ = write!(
            x,
            r#"    <!-- index {} -->{}    <ScalarVariable name="{}" valueReference="{}" causality="{}" variability="{}""#,
            i + 1,
            "\n",
            escape(v.name),
            v.value_reference,
            v.causality.as_str(),
            v.variability.as_str()
        );
        if let Some(init) = v.initial {
            let _ = write!(x, r#" initial="{}""#, init.as_str());
        }
        if !v.description.is_empty() {
            let _ = write!(x, r#" description="{}""#, escape(v.description));
        }
        let _ = write!(x, ">\n      <{}", v.var_type().as_str());
        if has_start(v) {
            let _ = write!(x, r#" start="{}""#, escape(start_text(v, &fresh)));
        }
        if let Some(u) = v.unit {
            let _ = write!(x, r#" unit="{}""#, escape(u));
        }
        if let Some(&(state, _)) = states.iter().find(|&&(_, d)| d == i) {
            let _ = write!(x, r#" derivative="{}""#, state + 1);
        }
        let _ = writeln!(x, "/>\n    </ScalarVariable>");
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let _ = writeln!(x, "  <ModelStructure>");
    let unknown = |x: &mut String, i: usize, deps: Dependencies| {
        match dependency_list(&names, deps) {
            Some(list) => {
                let _ = writeln!(
                    x,
                    r#"      <Unknown index="{}" dependencies="{list}"/>"#,
                    i + 1
                );
            }
            None => {
                let _ = writeln!(x, r#"      <Unknown index="{}"/>"#, i + 1);
            }
        };
    };
    let outputs: Vec<usize> = (0..vars.len())
        .filter(|&i| vars[i].causality == Causality::Output)
        .collect();
    if !outputs.is_empty() {
        let _ = writeln!(x, "    <Outputs>");
        for &i in &outputs {
            unknown(&mut x, i, vars[i].dependencies);
        }
        let _ = writeln!(x, "    </Outputs>");
    }
    // FMI 2.0 section 2.2.8: the derivatives of the continuous states, in state order (the
    // order that defines the state vector of Model Exchange).
    if !states.is_empty() {
        let _ = writeln!(x, "    <Derivatives>");
        for &(_, d) in &states {
            unknown(&mut x, d, vars[d].dependencies);
        }
        let _ = writeln!(x, "    </Derivatives>");
    }
    // FMI 2.0 section 2.2.8: the initial unknowns are the outputs with initial approx or
    // calculated, the calculated parameters, and the continuous states and state derivatives
    // with initial approx or calculated, in index order.
    let initial_unknowns: Vec<usize> = (0..vars.len())
        .filter(|&i| {
            let v = &vars[i];
            let state_or_derivative = states.iter().any(|&(s, d)| s == i || d == i);
            ((v.causality == Causality::Output || state_or_derivative)
                && v.initial != Some(Initial::Exact))
                || v.causality == Causality::CalculatedParameter
        })
        .collect();
    if !initial_unknowns.is_empty() {
        let _ = writeln!(x, "    <InitialUnknowns>");
        for &i in &initial_unknowns {
            unknown(&mut x, i, vars[i].initial_dependencies);
        }
        let _ = writeln!(x, "    </InitialUnknowns>");
    }
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    Ok(x)
}

/// The GUID of a model: the first 128 bits of the SHA-256 of its model description rendered
/// with an empty guid, as `{8-4-4-4-12}` hex. Any change to a variable, a start value, a unit
/// or a flag changes it, so a stale `modelDescription.xml` cannot instantiate a newer binary.
pub fn guid<M: Model>() -> Result<String, String> {
    let blank = render::<M>("")?;
    let d = Sha256::digest(blank.as_bytes());
    let h: String = d.iter().take(16).map(|b| format!("{b:02x}")).collect();
    Ok(format!(
        "{{{}-{}-{}-{}-{}}}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..32]
    ))
}

/// The complete `modelDescription.xml` of model `M`.
pub fn model_description<M: Model>() -> Result<String, String> {
    render::<M>(&guid::<M>()?)
}

/// `documentation/index.html`: the model's own text, then one table row per variable
/// (generated from the same table as the XML), then the FMU's behavior at the interface.
pub fn documentation_html<M: Model>() -> Result<String, String> {
    validate_table::<M>()?;
    let fresh = M::instantiate();
    let id = M::MODEL_IDENTIFIER;
    let guid = guid::<M>()?;
    let mut h = String::new();
    let _ = writeln!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head><meta charset=\"utf-8\"><title>{id}</title>"
    );
    let _ = writeln!(
        h,
        "<style>body{{font-family:sans-serif;max-width:60em;margin:auto}}table{{border-collapse:collapse}}td,th{{border:1px solid #999;padding:2px 6px;text-align:left}}code{{background:#eee}}</style></head><body>"
    );
    let interfaces = if M::MODEL_EXCHANGE.is_some() {
        "Co-Simulation and Model Exchange"
    } else {
        "Co-Simulation"
    };
    let _ = writeln!(h, "<h1>{id}</h1>\n<p>{}</p>\n<p>FMI 2.0 {interfaces}, GUID <code>{guid}</code>, generated by {}.</p>", escape(M::DESCRIPTION), escape(GENERATION_TOOL));
    let _ = writeln!(h, "{}", M::DOCUMENTATION_HTML);
    let _ = writeln!(h, "<h2>Variables</h2>\n<table>\n<tr><th>name</th><th>value reference</th><th>type</th><th>causality</th><th>variability</th><th>start</th><th>unit</th><th>description</th></tr>");
    for v in M::VARIABLES {
        let start = if has_start(v) {
            start_text(v, &fresh)
        } else {
            String::new()
        };
        let _ = writeln!(
            h,
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            escape(v.name),
            v.value_reference,
            v.var_type().as_str(),
            v.causality.as_str(),
            v.variability.as_str(),
            escape(&start),
            escape(v.unit.unwrap_or("")),
            escape(v.description)
        );
    }
    let _ = writeln!(h, "</table>");
    let _ = writeln!(h, "{}", INTERFACE_NOTES_HTML);
    if M::MODEL_EXCHANGE.is_some() {
        let _ = writeln!(h, "{}", MODEL_EXCHANGE_NOTES_HTML);
    }
    let _ = writeln!(h, "</body>\n</html>");
    Ok(h)
}

/// The HTML section of `documentation/index.html` on the Model Exchange interface (for models
/// that offer it).
pub const MODEL_EXCHANGE_NOTES_HTML: &str = r#"<h2>Model Exchange</h2>
<ul>
<li>The same binary is an FMI 2.0 Model Exchange FMU (<code>fmuType = fmi2ModelExchange</code>): the continuous states are the variables a <code>der(...)</code> variable names (<code>derivative</code> attribute, <code>ModelStructure/Derivatives</code> in state order); <code>fmi2GetDerivatives</code> returns those variables' values at the time, states and inputs set last.</li>
<li>The state machine of FMI 2.0.4 section 3.2.3 (instantiated, initializationMode, eventMode, continuousTimeMode, terminated, error) is enforced with the Reference FMUs' masks; an illegal call, a wrong array length (<code>nx</code>, <code>ni</code>), a NULL pointer, a non-finite time or state, a Co-Simulation function on a Model Exchange instance (and the reverse), or an FMU state saved under the other interface returns <code>fmi2Error</code> with a logged message.</li>
<li><code>completedIntegratorStepNotNeeded</code>: every event is a state event (event indicators) or a time event (<code>nextEventTime</code> from <code>fmi2NewDiscreteStates</code>); <code>fmi2CompletedIntegratorStep</code> never asks for event mode. Nominals are constant.</li>
</ul>
"#;

/// The HTML section of `documentation/index.html` that describes this glue's behavior.
pub const INTERFACE_NOTES_HTML: &str = r#"<h2>Behavior at the FMI interface</h2>
<ul>
<li>FMI 2.0 Co-Simulation. Capabilities: variable communication step size, get/set and serialize FMU state, any number of instances per process and on several threads (no global state). No directional derivatives, no input interpolation (<code>canInterpolateInputs=false</code>, <code>maxOutputDerivativeOrder=0</code>): <code>fmi2GetDirectionalDerivative</code>, <code>fmi2SetRealInputDerivatives</code> and <code>fmi2GetRealOutputDerivatives</code> return <code>fmi2Error</code> with a message.</li>
<li>The state machine of FMI 2.0.4 section 4.2.4 is enforced: a call not allowed in the current state, a null pointer, an unknown value reference (or one of another type), a wrong GUID, or setting a variable that may not be set in the current state (a fixed parameter after initialization, an output ever) returns <code>fmi2Error</code> (<code>fmi2Instantiate</code>: NULL) and logs a message naming the function and the reason. As the standard says, after <code>fmi2Error</code> the instance is in the <em>error</em> state: only getters, FMU-state functions, <code>fmi2Reset</code> and <code>fmi2FreeInstance</code> remain; <code>fmi2SetFMUstate</code> with a state saved before brings it back.</li>
<li>A panic inside the model never crosses the C boundary: it becomes <code>fmi2Fatal</code> with a log message; afterwards only <code>fmi2FreeInstance</code> is accepted.</li>
<li><code>fmi2DoStep(t, h)</code> requires <code>h &gt; 0</code> (FMI 2.0: the step size must be larger than zero), <code>t</code> equal to the time reached so far within a relative tolerance of 1e-12, and, if <code>fmi2SetupExperiment</code> defined a stopTime, <code>t + h</code> not past it (same tolerance). Inputs are held constant over the step. A step the model cannot take as asked but a shorter one could (the SpikingRegulator: more events in the interval than one call handles) returns <code>fmi2Discard</code> with a <code>logStatusDiscard</code> message and leaves the instance unchanged at <code>t</code> in the <em>stepFailed</em> state: <code>fmi2GetRealStatus(fmi2LastSuccessfulTime)</code> is <code>t</code>, <code>fmi2GetBooleanStatus(fmi2Terminated)</code> is <code>fmi2False</code>, and <code>fmi2SetFMUstate</code> with a state saved before the step lets the master retry a shorter one (FMI 2.0 sections 4.2.2 to 4.2.4).</li>
<li>Logging: errors (<code>logStatusError</code>, <code>logStatusFatal</code>) always reach the logger; the other categories (<code>logEvents</code>, <code>logStatusWarning</code>, <code>logStatusDiscard</code>, <code>logAll</code> = a trace of every call) only after <code>loggingOn</code> at <code>fmi2Instantiate</code> or <code>fmi2SetDebugLogging</code>. Messages are passed as the logger's format string with every <code>%</code> doubled.</li>
<li>Serialized FMU states carry a magic, a format version and the GUID; a state of another model or build is refused.</li>
</ul>
"#;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ModelExchangeInfo, StepError, StepReport};
    use serde::{Deserialize, Serialize};

    /// A table with one state `x`, its derivative depending on `$deps`, an input `u` and an
    /// output `y`.
    macro_rules! one_state {
        ($name:ident, $deps:expr) => {
            #[derive(Debug, Clone, Serialize, Deserialize)]
            struct $name(f64);
            impl Model for $name {
                const MODEL_IDENTIFIER: &'static str = stringify!($name);
                const DESCRIPTION: &'static str = "";
                const VARIABLES: &'static [Variable<Self>] = &[
                    Variable::input("u", 0, crate::real!($name, |m| m.0)),
                    Variable::output("x", 1, Value::real(|m: &$name| m.0)),
                    Variable::output("y", 2, Value::real(|m: &$name| m.0)),
                    Variable::local("der(x)", 3, Value::real(|m: &$name| -m.0))
                        .derivative_of("x")
                        .depends_on($deps),
                ];
                const MODEL_EXCHANGE: Option<ModelExchangeInfo> = Some(ModelExchangeInfo {
                    number_of_event_indicators: 0,
                });
                fn instantiate() -> Self {
                    Self(1.0)
                }
                fn exit_initialization_mode(&mut self, _: f64) -> Result<(), String> {
                    Ok(())
                }
                fn do_step(&mut self, _: f64, _: f64) -> Result<StepReport, StepError> {
                    Ok(StepReport::default())
                }
            }
        };
    }

    one_state!(OnStateAndInput, &["x", "u"]);
    one_state!(OnAnOutput, &["y"]);

    #[test]
    fn a_derivative_lists_the_inputs_and_states_it_depends_on() {
        let xml = model_description::<OnStateAndInput>().expect("a legal table");
        // Indices are 1-based and sorted: u is 1, x is 2.
        assert!(
            xml.contains(
                r#"<Derivatives>
      <Unknown index="4" dependencies="1 2"/>
    </Derivatives>"#
            ),
            "{xml}"
        );
    }

    #[test]
    fn a_derivative_that_depends_on_an_output_is_refused() {
        let e = model_description::<OnAnOutput>().expect_err("y is not a known");
        assert!(
            e.contains("derivative dependency `y` is neither an input nor a continuous state"),
            "{e}"
        );
    }
}
