//! Model Exchange import: the model description's ME parts and the ME calls, on the Reference
//! FMUs (BouncingBall: h' = v, v' = g, one event indicator h; FMI 2.0 chapter 3) and on
//! model descriptions written here.

use std::path::{Path, PathBuf};

use fmi2_import::{Fmu, ModelDescription};

fn reference(name: &str) -> Option<PathBuf> {
    let path = Path::new("/work/shared/peers/reference-fmus-fmi2").join(format!("{name}.fmu"));
    if path.is_file() {
        Some(path)
    } else {
        eprintln!("skipped: {} is absent", path.display());
        None
    }
}

#[test]
fn bouncing_ball_through_model_exchange_calls() {
    let Some(path) = reference("BouncingBall") else {
        return;
    };
    let fmu = Fmu::open(&path).unwrap();
    let md = fmu.model_description();
    let me = md.model_exchange.as_ref().unwrap();
    assert_eq!(me.model_identifier, "BouncingBall");
    assert!(me.can_get_and_set_fmu_state);
    assert_eq!(md.number_of_event_indicators, 1);
    // States h and v (indices 2 and 4, 1-based), in the order of <Derivatives>.
    let names: Vec<&str> = md
        .continuous_states
        .iter()
        .map(|&i| md.variables[i].name.as_str())
        .collect();
    assert_eq!(names, ["h", "v"]);
    assert_eq!(md.derivatives.len(), 2);
    assert_eq!(md.variables[md.derivatives[1].index].name, "der(v)");
    assert_eq!(md.derivatives[1].dependencies, Some(vec![5]));
    assert!(md.model_exchange_violations.is_empty());

    let mut ball = fmu.instantiate_model_exchange("ball", false).unwrap();
    assert!(ball.is_model_exchange());
    ball.setup_experiment(None, 0.0, Some(3.0)).unwrap();
    ball.enter_initialization_mode().unwrap();
    ball.exit_initialization_mode().unwrap();
    let info = ball.new_discrete_states().unwrap();
    assert!(!info.new_discrete_states_needed && !info.terminate_simulation);
    ball.enter_continuous_time_mode().unwrap();
    let mut x = [0.0; 2];
    ball.get_continuous_states(&mut x).unwrap();
    assert_eq!(x, [1.0, 0.0]);
    ball.set_time(0.1).unwrap();
    ball.set_continuous_states(&[0.5, -1.0]).unwrap();
    let mut dx = [0.0; 2];
    ball.get_derivatives(&mut dx).unwrap();
    assert_eq!(dx, [-1.0, -9.81]);
    let mut z = [0.0];
    ball.get_event_indicators(&mut z).unwrap();
    assert_eq!(z, [0.5]);
    let mut nominal = [0.0; 2];
    ball.get_nominals_of_continuous_states(&mut nominal)
        .unwrap();
    assert!(nominal.iter().all(|&n| n > 0.0));
    let done = ball.completed_integrator_step(true).unwrap();
    assert!(!done.enter_event_mode && !done.terminate_simulation);
    // Below the floor and falling: the event iteration bounces the ball.
    ball.set_continuous_states(&[-1e-9, -2.0]).unwrap();
    ball.enter_event_mode().unwrap();
    let info = ball.new_discrete_states().unwrap();
    assert!(info.values_of_continuous_states_changed);
    ball.get_continuous_states(&mut x).unwrap();
    assert!((x[1] - 0.7 * 2.0).abs() < 1e-12, "{x:?}");
}

#[test]
fn a_co_simulation_instance_refuses_model_exchange_calls() {
    let Some(path) = reference("Dahlquist") else {
        return;
    };
    let fmu = Fmu::open(&path).unwrap();
    let mut cs = fmu.instantiate("cs", false).unwrap();
    let e = cs.set_time(0.0).unwrap_err().to_string();
    assert!(
        e.contains("fmi2SetTime") && e.contains("not of type fmi2ModelExchange"),
        "{e}"
    );
}

const HEAD: &str = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g" numberOfEventIndicators="2">
<ModelExchange modelIdentifier="m" completedIntegratorStepNotNeeded="true"/>
<CoSimulation modelIdentifier="m"/>
<ModelVariables>
<ScalarVariable name="x" valueReference="0" causality="output" initial="exact"><Real start="1"/></ScalarVariable>
<ScalarVariable name="der(x)" valueReference="1"><Real derivative="1"/></ScalarVariable>
<ScalarVariable name="k" valueReference="2" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>
<ScalarVariable name="der(k)" valueReference="3"><Real derivative="3"/></ScalarVariable>
</ModelVariables>
<ModelStructure><Outputs><Unknown index="1"/></Outputs>
"#;

fn parse(derivatives: &str) -> ModelDescription {
    let xml = format!(
        "{HEAD}<Derivatives>{derivatives}</Derivatives></ModelStructure></fmiModelDescription>"
    );
    ModelDescription::parse(&xml, "m.fmu: modelDescription.xml").unwrap()
}

#[test]
fn derivatives_and_their_states_are_validated() {
    let md = parse(r#"<Unknown index="2" dependencies="1"/>"#);
    assert_eq!(md.number_of_event_indicators, 2);
    assert!(
        md.model_exchange
            .as_ref()
            .unwrap()
            .completed_integrator_step_not_needed
    );
    assert_eq!(md.continuous_states, [0]);
    assert_eq!(
        md.outputs[0].dependencies, None,
        "no attribute: may depend on every known"
    );
    // der(k) is not listed, and its state k is a fixed parameter.
    let messages: Vec<&str> = md
        .model_exchange_violations
        .iter()
        .map(|v| v.message.as_str())
        .collect();
    assert_eq!(messages.len(), 1, "{messages:?}");
    assert!(
        messages[0].contains("\"der(k)\" has a derivative attribute"),
        "{messages:?}"
    );
    // Model Exchange rules never reach the Co-Simulation violations.
    assert!(md.violations.iter().all(|v| !v.message.contains("der(")));

    let md = parse(
        r#"<Unknown index="2"/><Unknown index="4"/><Unknown index="1"/><Unknown index="9"/>"#,
    );
    let messages: Vec<String> = md
        .model_exchange_violations
        .iter()
        .map(|v| format!("{:?}: {}", v.line, v.message))
        .collect();
    assert_eq!(md.continuous_states, [0], "{messages:?}");
    assert_eq!(messages.len(), 3, "{messages:?}");
    assert!(
        messages[0]
            .contains("\"der(k)\" is the derivative of \"k\", which is not a continuous Real"),
        "{messages:?}"
    );
    assert!(
        messages[1].contains("variable \"x\" has no derivative attribute"),
        "{messages:?}"
    );
    assert!(messages[2].contains("index=\"9\""), "{messages:?}");
    assert!(
        messages.iter().all(|m| m.starts_with("Some(12)")),
        "{messages:?}"
    );
}

#[test]
fn output_dependencies_are_read_and_an_unreadable_list_means_every_known() {
    let with = |dependencies: &str| {
        let xml = HEAD.replace(
            r#"<Outputs><Unknown index="1"/>"#,
            &format!(r#"<Outputs><Unknown index="1" dependencies="{dependencies}"/>"#),
        );
        let xml = format!("{xml}</ModelStructure></fmiModelDescription>");
        ModelDescription::parse(&xml, "m.fmu: modelDescription.xml")
            .unwrap()
            .outputs
    };
    // 1-based in the file, 0-based once read.
    assert_eq!(with("3 2")[0].dependencies, Some(vec![2, 1]));
    assert_eq!(with("")[0].dependencies, Some(vec![]), "depends on nothing");
    // An entry that names no variable: no list can be trusted, so every known.
    assert_eq!(with("3 9")[0].dependencies, None);
    assert_eq!(with("3 x")[0].dependencies, None);
}

/// A `derivative` attribute that is no 1-based index breaks a Model Exchange rule only: the
/// description still parses (a Co-Simulation run is not refused for it), and the listed
/// derivative is reported as having no usable attribute.
#[test]
fn a_malformed_derivative_attribute_is_a_model_exchange_violation_only() {
    let xml = format!(
        "{}<Derivatives><Unknown index=\"2\"/></Derivatives></ModelStructure></fmiModelDescription>",
        HEAD.replace(r#"<Real derivative="1"/>"#, r#"<Real derivative="x1"/>"#)
    );
    let md = ModelDescription::parse(&xml, "m.fmu: modelDescription.xml").unwrap();
    assert!(md.variables[1].derivative.is_none());
    assert!(md.continuous_states.is_empty());
    assert!(
        md.model_exchange_violations.iter().any(|v| v
            .message
            .contains("\"der(x)\" has no derivative attribute that is a 1-based variable index")),
        "{:?}",
        md.model_exchange_violations
    );
    assert!(md
        .violations
        .iter()
        .all(|v| !v.message.contains("derivative")));
}
