//! The master against foreign FMUs: the tiny C FMU of fmi2-import's test support, compiled
//! here, wired by SSP files written by the tests.

#[path = "../../fmi2-import/tests/support/mod.rs"]
mod support;

use std::path::{Path, PathBuf};

use cosim::{
    simulate, Algorithm, InputTable, MemoryObserver, Options, Override, RunError,
    SystemDescription, SystemStructure,
};

const HEAD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="loop">
  <ssd:System name="loop">
"#;

/// A directory with Tiny.fmu and a system file `loop.ssd` whose `<ssd:System>` body is `body`.
struct Fixture {
    dir: tempfile::TempDir,
    ssd: PathBuf,
}

fn fixture(body: &str) -> Fixture {
    let dir = tempfile::tempdir().unwrap();
    support::tiny_fmu(dir.path(), "Tiny", "Tiny", &[], true);
    let ssd = dir.path().join("loop.ssd");
    std::fs::write(
        &ssd,
        format!("{HEAD}{body}  </ssd:System>\n</ssd:SystemStructureDescription>\n"),
    )
    .unwrap();
    Fixture { dir, ssd }
}

fn component(name: &str, parameters: &str) -> String {
    let bindings = if parameters.is_empty() {
        String::new()
    } else {
        format!(
            "        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version=\"1.0\" name=\"p\"><ssv:Parameters>\n{parameters}        </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>\n"
        )
    };
    format!(
        "      <ssd:Component name=\"{name}\" type=\"application/x-fmu-sharedlibrary\" source=\"Tiny.fmu\">\n        <ssd:Connectors><ssd:Connector name=\"x\" kind=\"output\"><ssc:Real unit=\"degC\"/></ssd:Connector><ssd:Connector name=\"u\" kind=\"input\"><ssc:Real/></ssd:Connector></ssd:Connectors>\n{bindings}      </ssd:Component>\n"
    )
}

fn real(name: &str, value: f64) -> String {
    format!(
        "          <ssv:Parameter name=\"{name}\"><ssv:Real value=\"{value}\"/></ssv:Parameter>\n"
    )
}

fn connection(from: &str, to: &str) -> String {
    let (se, sc) = from.split_once('.').unwrap();
    let (ee, ec) = to.split_once('.').unwrap();
    format!("      <ssd:Connection startElement=\"{se}\" startConnector=\"{sc}\" endElement=\"{ee}\" endConnector=\"{ec}\"/>\n")
}

/// integrator (x' = u, x(0) = 1) and gain (y = -u) in a loop: x' = -x.
fn feedback_loop(integrator_extra: &str) -> String {
    format!(
        "    <ssd:Elements>\n{}{}    </ssd:Elements>\n    <ssd:Connections>\n{}{}    </ssd:Connections>\n",
        component("integrator", &format!("{}{integrator_extra}", real("x0", 1.0))),
        component("gain", &real("k", -1.0)),
        connection("integrator.x", "gain.u"),
        connection("gain.y", "integrator.u"),
    )
}

fn load(f: &Fixture) -> Result<SystemStructure, String> {
    let d = SystemDescription::open(&f.ssd).map_err(|e| e.to_string())?;
    SystemStructure::load(&d, None, &[]).map_err(|e| e.to_string())
}

fn options(stop: f64, step: f64, algorithm: Algorithm) -> Options {
    Options {
        start: 0.0,
        stop,
        step,
        algorithm,
        output_interval: None,
        variables: vec![
            "integrator.x".into(),
            "gain.y".into(),
            "integrator.n".into(),
        ],
        fmu_logging: false,
    }
}

fn run(system: &SystemStructure, options: Options) -> (MemoryObserver, cosim::Summary) {
    let mut memory = MemoryObserver::default();
    let summary = simulate(system, None, options, &mut memory).unwrap();
    (memory, summary)
}

fn label(f: &Fixture) -> String {
    f.ssd.display().to_string()
}

#[test]
fn gauss_seidel_is_explicit_euler_and_jacobi_lags_one_more_step() {
    let f = fixture(&feedback_loop(""));
    let system = load(&f).unwrap();
    let h = 0.1;
    // Gauss–Seidel: the integrator steps first (the loop is broken at gain -> integrator by
    // declaration order) with u = -x_n, the gain then sees x_{n+1}: explicit Euler.
    let (gs, summary) = run(&system, options(1.0, h, Algorithm::GaussSeidel));
    assert_eq!(summary.order, ["integrator", "gain"]);
    assert_eq!(summary.steps, 10);
    let x = gs.column("integrator.x").unwrap();
    for (n, &xn) in x.iter().enumerate() {
        assert!((xn - (1.0 - h).powi(n as i32)).abs() < 1e-14, "n={n}: {xn}");
    }
    // Jacobi: the gain's output at t_n was computed from x_{n-1}, so x_{n+1} = x_n - h x_{n-1}.
    let (jacobi, _) = run(&system, options(1.0, h, Algorithm::Jacobi));
    let xj = jacobi.column("integrator.x").unwrap();
    let mut expected = vec![1.0, 1.0 - h];
    for n in 1..10 {
        expected.push(expected[n] - h * expected[n - 1]);
    }
    for (n, (a, b)) in xj.iter().zip(&expected).enumerate() {
        assert!((a - b).abs() < 1e-14, "n={n}: {a} vs {b}");
    }
    assert!(
        (xj[10] - x[10]).abs() > 1e-3,
        "the two algorithms should differ"
    );
    // Integer outputs are recorded too: steps done so far.
    assert_eq!(jacobi.column("integrator.n").unwrap()[10], 10.0);
    // Communication points are t0 + n*h, not a running sum (which would give 0.9999999999999999).
    assert_eq!(jacobi.times[10], 1.0);
    assert_eq!(jacobi.times[3], 3.0 * 0.1);
}

#[test]
fn adaptive_meets_its_tolerance_on_a_known_answer() {
    let f = fixture(&feedback_loop(""));
    let system = load(&f).unwrap();
    // The exact solution of the continuous loop is x = exp(-t); the coupled system's only
    // error is the coupling error, which step doubling estimates.
    let mut worst = Vec::new();
    for tolerance in [1e-3, 1e-4, 1e-5] {
        let (memory, summary) = run(
            &system,
            options(2.0, 0.5, Algorithm::Adaptive { tolerance }),
        );
        assert!(
            summary.rejected_steps > 0,
            "a first step of 0.5 must be rejected at tolerance {tolerance}"
        );
        assert!(summary.smallest_step < summary.largest_step);
        let x = memory.column("integrator.x").unwrap();
        let error = memory
            .times
            .iter()
            .zip(&x)
            .map(|(t, x)| (x - (-t).exp()).abs())
            .fold(0.0, f64::max);
        // Local errors below tol per step add up over the steps taken; the global error must
        // stay within steps * tol, and it must shrink with the tolerance.
        assert!(
            error <= summary.steps as f64 * tolerance,
            "tolerance {tolerance}: error {error}, {} steps",
            summary.steps
        );
        worst.push(error);
    }
    assert!(worst[1] < worst[0] && worst[2] < worst[1], "{worst:?}");
}

#[test]
fn adaptive_treats_a_discarded_step_as_rejected() {
    let f = fixture(&feedback_loop(&real("max_step", 0.05)));
    let system = load(&f).unwrap();
    let (_, summary) = run(
        &system,
        options(1.0, 0.2, Algorithm::Adaptive { tolerance: 1.0 }),
    );
    assert!(summary.rejected_steps > 0);
    assert!(summary.largest_step <= 0.05, "{}", summary.largest_step);

    let mut memory = MemoryObserver::default();
    let e = simulate(
        &system,
        None,
        options(1.0, 0.2, Algorithm::Jacobi),
        &mut memory,
    )
    .unwrap_err();
    let message = e.to_string();
    assert!(
        message.starts_with("at t = 0 s: component 'integrator' discarded the step of 0.2 s (fmi2Discard); the fixed-step jacobi algorithm cannot shorten a step"),
        "{message}"
    );
    assert!(
        message.contains("step 0.2 longer than max_step 0.05"),
        "{message}"
    );
}

#[test]
fn adaptive_needs_every_fmu_to_roll_back() {
    let f = fixture(&feedback_loop(""));
    support::tiny_fmu(f.dir.path(), "Tiny", "Tiny", &[], false);
    let system = load(&f).unwrap();
    let mut memory = MemoryObserver::default();
    let e = simulate(
        &system,
        None,
        options(1.0, 0.1, Algorithm::Adaptive { tolerance: 1e-3 }),
        &mut memory,
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "the adaptive algorithm rolls every FMU back, but integrator (Tiny.fmu), gain (Tiny.fmu) cannot (canGetAndSetFMUstate is not declared or the state functions are missing); use --algorithm jacobi or gauss-seidel"
    );
}

#[test]
fn adaptive_needs_every_fmu_to_accept_variable_steps() {
    let f = fixture(&feedback_loop(""));
    let description = support::tiny_model_description("Tiny", true)
        .replace(" canHandleVariableCommunicationStepSize=\"true\"", "");
    support::tiny_fmu_with_description(f.dir.path(), "Tiny", "Tiny", &[], &description);
    let system = load(&f).unwrap();
    let mut memory = MemoryObserver::default();
    let e = simulate(
        &system,
        None,
        options(1.0, 0.1, Algorithm::Adaptive { tolerance: 1e-3 }),
        &mut memory,
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "the adaptive algorithm changes the step size, but integrator (Tiny.fmu), gain (Tiny.fmu) cannot (canHandleVariableCommunicationStepSize is not declared); use --algorithm jacobi or gauss-seidel"
    );
}

#[test]
fn an_fmu_error_mid_run_keeps_the_rows_so_far_on_disk() {
    let f = fixture(&feedback_loop(&real("fail_at", 0.5)));
    let system = load(&f).unwrap();
    let csv = f.dir.path().join("out.csv");
    let mut observer = cosim::CsvObserver::new(std::fs::File::create(&csv).unwrap());
    let e = simulate(
        &system,
        None,
        options(1.0, 0.1, Algorithm::Jacobi),
        &mut observer,
    )
    .unwrap_err();
    let message = e.to_string();
    assert!(matches!(e, RunError::Fmu { .. }));
    assert!(
        message.starts_with("at t = 0.5 s, component 'integrator' failed: Tiny.fmu (instance 'integrator'): fmi2DoStep returned fmi2Error; its last log messages:"),
        "{message}"
    );
    assert!(
        message.contains(
            "[fmi2Error] error: integrator fails on purpose at t=0.5 (fail_at=0.5), 100% sure"
        ),
        "{message}"
    );
    assert!(
        message.ends_with("(6 output rows up to the failure were written)"),
        "{message}"
    );
    drop(observer);
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "time,integrator.x,gain.y,integrator.n");
    assert_eq!(lines.len(), 7, "{text}");
    assert!(lines[6].starts_with("0.5,"), "{text}");
}

#[test]
fn names_an_unknown_variable_and_component() {
    let body = feedback_loop("")
        .replace("startConnector=\"y\"", "startConnector=\"yy\"")
        .replace("endElement=\"gain\"", "endElement=\"gian\"");
    let f = fixture(&body);
    let message = load(&f).unwrap_err();
    let file = label(&f);
    assert_eq!(
        message,
        format!(
            "{file}:19: <ssd:Connection integrator.x -> gian.u>: the system has no component 'gian' (components: integrator, gain)\n\
             {file}:20: <ssd:Connection gain.yy -> integrator.u>: component 'gain' (Tiny.fmu) has no variable 'yy' (did you mean 'y'?)"
        )
    );
}

#[test]
fn refuses_an_input_connected_twice() {
    let body = feedback_loop("").replace(
        "    </ssd:Connections>",
        &format!(
            "{}    </ssd:Connections>",
            connection("integrator.x", "integrator.u")
        ),
    );
    let f = fixture(&body);
    assert_eq!(
        load(&f).unwrap_err(),
        format!(
            "{}:21: <ssd:Connection integrator.x -> integrator.u>: the input integrator.u is connected twice (it is already fed from gain.y on line 20)",
            label(&f)
        )
    );
}

#[test]
fn refuses_a_causality_mismatch() {
    let body = feedback_loop("").replace("startConnector=\"y\"", "startConnector=\"k\"");
    let f = fixture(&body);
    assert_eq!(
        load(&f).unwrap_err(),
        format!(
            "{}:20: <ssd:Connection gain.k -> integrator.u>: gain.k is a parameter, not an output: a connection must go from an output (or a system input) to an input",
            label(&f)
        )
    );
}

#[test]
fn refuses_a_type_mismatch() {
    let body = feedback_loop("").replace("startConnector=\"y\"", "startConnector=\"n\"");
    let f = fixture(&body);
    assert_eq!(
        load(&f).unwrap_err(),
        format!(
            "{}:20: <ssd:Connection gain.n -> integrator.u>: type mismatch: gain.n is Integer but integrator.u is Real",
            label(&f)
        )
    );
}

#[test]
fn warns_about_a_unit_mismatch() {
    // integrator.x is in degC (its declared type), gain.u in V.
    let f = fixture(&feedback_loop(""));
    let system = load(&f).unwrap();
    let warnings: Vec<String> = system.warnings.iter().map(|w| w.to_string()).collect();
    assert_eq!(
        warnings,
        [format!(
            "{}:19: <ssd:Connection integrator.x -> gain.u>: unit mismatch: integrator.x is in degC but gain.u is in V (no conversion is applied)",
            label(&f)
        )]
    );
}

#[test]
fn refuses_an_unconnected_input_without_start_value() {
    let dir = tempfile::tempdir().unwrap();
    let description = support::tiny_model_description("Tiny", true)
        .replace("<Real start=\"0\" unit=\"V\"/>", "<Real unit=\"V\"/>");
    support::tiny_fmu_with_description(dir.path(), "Tiny", "Tiny", &[], &description);
    let ssd = dir.path().join("one.ssd");
    let body = format!(
        "    <ssd:Elements>\n{}    </ssd:Elements>\n",
        component("lonely", "")
    );
    std::fs::write(
        &ssd,
        format!("{HEAD}{body}  </ssd:System>\n</ssd:SystemStructureDescription>\n"),
    )
    .unwrap();
    let d = SystemDescription::open(&ssd).unwrap();
    let e = SystemStructure::load(&d, None, &[]).err().unwrap();
    assert_eq!(
        e.to_string(),
        format!("{}:5: <ssd:Component name=\"lonely\">: the input u is not connected and has no start value", ssd.display())
    );
}

#[test]
fn connectors_must_match_the_fmu() {
    let body = feedback_loop("").replacen(
        "<ssd:Connector name=\"u\" kind=\"input\">",
        "<ssd:Connector name=\"u\" kind=\"output\">",
        1,
    );
    let f = fixture(&body);
    assert_eq!(
        load(&f).unwrap_err(),
        format!(
            "{}:6: <ssd:Connector name=\"u\"> of component 'integrator': kind=\"output\" but the FMU's variable is an input",
            label(&f)
        )
    );
}

#[test]
fn parameters_from_ssv_files_and_the_command_line() {
    let body = feedback_loop("").replace(
        "<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version=\"1.0\" name=\"p\"><ssv:Parameters>\n          <ssv:Parameter name=\"k\"><ssv:Real value=\"-1\"/></ssv:Parameter>\n        </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>",
        "<ssd:ParameterBindings><ssd:ParameterBinding source=\"gain.ssv\" prefix=\"gain_\"/></ssd:ParameterBindings>",
    );
    assert!(body.contains("gain.ssv"));
    let f = fixture(&body);
    std::fs::write(
        f.dir.path().join("gain.ssv"),
        "<?xml version=\"1.0\"?>\n<ssv:ParameterSet xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" version=\"1.0\" name=\"g\">\n  <ssv:Parameters>\n    <ssv:Parameter name=\"gain_k\"><ssv:Real value=\"-2\"/></ssv:Parameter>\n  </ssv:Parameters>\n</ssv:ParameterSet>\n",
    )
    .unwrap();
    let system = load(&f).unwrap();
    let (memory, _) = run(&system, options(0.1, 0.1, Algorithm::GaussSeidel));
    // x1 = 1 - 0.1*2*1 with k = -2 from the .ssv.
    assert!((memory.column("integrator.x").unwrap()[1] - 0.8).abs() < 1e-15);

    let d = SystemDescription::open(&f.ssd).unwrap();
    let overrides: Vec<Override> = vec!["gain.k=-3".parse().unwrap()];
    let system = SystemStructure::load(&d, None, &overrides).unwrap();
    let (memory, _) = run(&system, options(0.1, 0.1, Algorithm::GaussSeidel));
    assert!((memory.column("integrator.x").unwrap()[1] - 0.7).abs() < 1e-15);

    let bad: Vec<Override> = vec![
        "gain.kk=1".parse().unwrap(),
        "gian.k=1".parse().unwrap(),
        "gain.k=abc".parse().unwrap(),
    ];
    let e = SystemStructure::load(&d, None, &bad).err().unwrap();
    assert_eq!(
        e.to_string(),
        "command line: parameter gain.kk: component 'gain' (Tiny.fmu) has no variable 'kk' (did you mean 'k'?)\n\
         command line: --set gian.k=1: the system has no component 'gian' (components: integrator, gain)\n\
         command line: parameter gain.k: 'abc' is not a Real"
    );
}

#[test]
fn top_level_inputs_come_from_a_csv_file() {
    let body = format!(
        "    <ssd:Connectors><ssd:Connector name=\"drive\" kind=\"input\"><ssc:Real/></ssd:Connector></ssd:Connectors>\n    <ssd:Elements>\n{}    </ssd:Elements>\n    <ssd:Connections>\n      <ssd:Connection startConnector=\"drive\" endElement=\"integrator\" endConnector=\"u\"/>\n    </ssd:Connections>\n",
        component("integrator", "")
    );
    let f = fixture(&body);
    let system = load(&f).unwrap();
    // u(t) = t, sampled at the start of each step (held over the step): x_n = sum h * t_k.
    let table = InputTable::parse("time,drive\n0,0\n1,1\n", "in.csv").unwrap();
    let mut memory = MemoryObserver::default();
    let mut o = options(1.0, 0.25, Algorithm::Jacobi);
    o.variables = vec!["integrator.x".into()];
    simulate(&system, Some(&table), o, &mut memory).unwrap();
    let x = memory.column("integrator.x").unwrap();
    assert_eq!(x, [0.0, 0.0, 0.0625, 0.1875, 0.375]);
}

#[test]
fn a_packed_ssp_runs_like_its_ssd() {
    let f = fixture(&feedback_loop(""));
    let elsewhere = tempfile::tempdir().unwrap();
    let ssp = elsewhere.path().join("loop.ssp");
    cosim::pack_ssp(&f.ssd, None, &ssp).unwrap();
    // The archive holds the system file and the FMU under resources/.
    let mut zip = zip::ZipArchive::new(std::fs::File::open(&ssp).unwrap()).unwrap();
    let names: Vec<String> = (0..zip.len())
        .map(|i| zip.by_index(i).unwrap().name().to_string())
        .collect();
    assert_eq!(names, ["SystemStructure.ssd", "resources/Tiny.fmu"]);
    let mut text = String::new();
    std::io::Read::read_to_string(&mut zip.by_name("SystemStructure.ssd").unwrap(), &mut text)
        .unwrap();
    assert!(text.contains("source=\"resources/Tiny.fmu\""));

    let from_ssd = run(&load(&f).unwrap(), options(1.0, 0.1, Algorithm::Jacobi)).0;
    let d = SystemDescription::open(&ssp).unwrap();
    let system = SystemStructure::load(&d, None, &[]).unwrap();
    let from_ssp = run(&system, options(1.0, 0.1, Algorithm::Jacobi)).0;
    assert_eq!(from_ssd.rows, from_ssp.rows);
}

#[test]
fn fmu_dir_is_searched_first() {
    let f = fixture(
        &feedback_loop("").replace("source=\"Tiny.fmu\"", "source=\"../nowhere/Tiny.fmu\""),
    );
    let d = SystemDescription::open(&f.ssd).unwrap();
    let e = SystemStructure::load(&d, None, &[])
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("component 'integrator' (source \"../nowhere/Tiny.fmu\", opened as "),
        "{e}"
    );
    assert!(SystemStructure::load(&d, Some(f.dir.path()), &[]).is_ok());
    let _: &Path = f.dir.path();
}

#[test]
fn malformed_system_files_are_reported_with_their_line() {
    let f = fixture(&feedback_loop("").replace("</ssd:Connections>", "</ssd:Connection>"));
    let message = load(&f).unwrap_err();
    assert!(
        message.starts_with(&format!("{}:21: malformed XML: ", label(&f))),
        "{message}"
    );

    let f = fixture(&feedback_loop("").replacen(" startConnector=\"x\"", "", 1));
    assert_eq!(
        load(&f).unwrap_err(),
        format!(
            "{}:19: <ssd:Connection> lacks the required attribute startConnector",
            label(&f)
        )
    );
}

#[test]
fn a_system_input_without_a_column_keeps_the_start_value_or_is_refused() {
    let body = format!(
        "    <ssd:Connectors><ssd:Connector name=\"drive\" kind=\"input\"><ssc:Real/></ssd:Connector></ssd:Connectors>\n    <ssd:Elements>\n{}    </ssd:Elements>\n    <ssd:Connections>\n      <ssd:Connection startConnector=\"drive\" endElement=\"integrator\" endConnector=\"u\"/>\n    </ssd:Connections>\n",
        component("integrator", "")
    );
    let f = fixture(&body);
    let system = load(&f).unwrap();
    // No input file: u keeps its start value 0, so x stays at x0 = 0.
    let mut memory = MemoryObserver::default();
    let mut o = options(1.0, 0.5, Algorithm::Jacobi);
    o.variables = vec!["integrator.x".into()];
    simulate(&system, None, o.clone(), &mut memory).unwrap();
    assert_eq!(memory.column("integrator.x").unwrap(), [0.0, 0.0, 0.0]);

    let description = support::tiny_model_description("Tiny", true)
        .replace("<Real start=\"0\" unit=\"V\"/>", "<Real unit=\"V\"/>");
    support::tiny_fmu_with_description(f.dir.path(), "Tiny", "Tiny", &[], &description);
    let system = load(&f).unwrap();
    let e = simulate(&system, None, o, &mut memory).unwrap_err();
    assert_eq!(
        e.to_string(),
        "system input 'drive' feeds integrator.u, which has no start value, but no input file column is named 'drive'"
    );
}

#[test]
fn a_linear_transformation_converts_on_the_way_and_silences_the_unit_warning() {
    // integrator.x [degC] -> gain.u [V] through factor 2, offset 1: gain.y = k * (2x + 1).
    let body = feedback_loop("").replace(
        "<ssd:Connection startElement=\"integrator\" startConnector=\"x\" endElement=\"gain\" endConnector=\"u\"/>",
        "<ssd:Connection startElement=\"integrator\" startConnector=\"x\" endElement=\"gain\" endConnector=\"u\"><ssc:LinearTransformation factor=\"2\" offset=\"1\"/></ssd:Connection>",
    );
    assert!(body.contains("LinearTransformation"));
    let f = fixture(&body);
    let system = load(&f).unwrap();
    assert!(system.warnings.is_empty(), "{:?}", system.warnings);
    let (memory, _) = run(&system, options(0.1, 0.1, Algorithm::Jacobi));
    // At t0: x = 1, so gain.u = 3 and gain.y = -3.
    assert_eq!(memory.column("gain.y").unwrap()[0], -3.0);
}

/// Times that could never end, or that are not a whole number of steps, are refused before
/// anything is instantiated, with the numbers in the message.
#[test]
fn impossible_stop_times_are_refused() {
    let f = fixture(&feedback_loop(""));
    let system = load(&f).unwrap();
    let cases = [
        (
            f64::INFINITY,
            0.1,
            "must be finite, stop after start (start 0, stop inf)",
        ),
        // 1e300, not 301 digits.
        (
            1e300,
            0.1,
            "a step of 0.1 s from 0 to 1e300 s makes 1e301 steps",
        ),
        (1000.0004, 0.001, "is not a whole number of steps 0.001"),
    ];
    for (stop, step, expected) in cases {
        let mut memory = MemoryObserver::default();
        let e = simulate(
            &system,
            None,
            options(stop, step, Algorithm::Jacobi),
            &mut memory,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains(expected), "stop {stop}, step {step}: {e}");
    }
    // A long run that is a whole number of steps up to rounding is accepted (not run here:
    // 800 s of 1 ms steps is checked by the end-to-end tests).
}

/// An input file with a non-finite number names the file and the line.
#[test]
fn non_finite_input_values_are_refused_with_file_and_line() {
    for (text, line) in [("time,u\n0,1\nnan,2\n", 3), ("time,u\n0,1\n1,inf\n", 3)] {
        let e = InputTable::parse(text, "inputs.csv").unwrap_err();
        assert!(
            e.starts_with(&format!("inputs.csv:{line}: ")) && e.contains("is not a finite number"),
            "{e}"
        );
    }
}

/// Jacobi after a discard that ends the run (fmi2Terminated): the slaves after the one that
/// discarded step but are not read, as no slave was read after a discard before the
/// exchange, stepping and reading became one pass. Here the reader's fmi2GetReal fails from
/// the end of the first step on (GET_REAL_FAILS_FROM), and the ender discards that step
/// (longer than its max_step) and says it terminated (STATUS_ANSWER=fmi2OK): the run ends
/// cleanly at t = 0 instead of failing on the read.
#[test]
fn jacobi_reads_no_slave_after_a_discard_that_ends_the_run() {
    let dir = tempfile::tempdir().unwrap();
    support::tiny_fmu(
        dir.path(),
        "Ender",
        "Ender",
        &["STATUS_ANSWER=fmi2OK"],
        true,
    );
    support::tiny_fmu(
        dir.path(),
        "Reader",
        "Reader",
        &["GET_REAL_FAILS_FROM=0.05"],
        true,
    );
    let tiny = |name: &str, source: &str, parameters: &str| {
        component(name, parameters).replace("Tiny.fmu", source)
    };
    let body = format!(
        "    <ssd:Elements>\n{}{}    </ssd:Elements>\n    <ssd:Connections>\n{}{}    </ssd:Connections>\n",
        tiny("ender", "Ender.fmu", &real("max_step", 0.05)),
        tiny("reader", "Reader.fmu", ""),
        connection("ender.x", "reader.u"),
        connection("reader.x", "ender.u"),
    );
    let ssd = dir.path().join("ends.ssd");
    std::fs::write(
        &ssd,
        format!("{HEAD}{body}  </ssd:System>\n</ssd:SystemStructureDescription>\n"),
    )
    .unwrap();
    let d = SystemDescription::open(&ssd).unwrap();
    let system = SystemStructure::load(&d, None, &[]).unwrap();
    let mut options = options(1.0, 0.1, Algorithm::Jacobi);
    options.variables = vec!["ender.x".into(), "reader.x".into()];
    let (memory, summary) = run(&system, options);
    let ended = summary.ended.expect("the ender ends the simulation");
    assert_eq!((ended.component.as_str(), ended.time), ("ender", 0.0));
    assert_eq!(ended.how, cosim::EndedBy::DiscardTerminated);
    assert_eq!(memory.rows.len(), 1, "the row at t = 0 only");
}

/// A discard whose status query answers fmi2Fatal is reported as that FMU's failure, not as
/// a discard to be cured by a smaller step: the FMU is dead (FMI 2.0 section 2.1.3), and the
/// adaptive algorithm could not restore it either.
#[test]
fn a_fatal_status_query_after_a_discard_is_the_error() {
    let dir = tempfile::tempdir().unwrap();
    support::tiny_fmu(
        dir.path(),
        "Dying",
        "Dying",
        &["STATUS_ANSWER=fmi2Fatal"],
        true,
    );
    let body = format!(
        "    <ssd:Elements>\n{}    </ssd:Elements>\n",
        component("dying", &real("max_step", 0.05)).replace("Tiny.fmu", "Dying.fmu"),
    );
    let ssd = dir.path().join("dying.ssd");
    std::fs::write(
        &ssd,
        format!("{HEAD}{body}  </ssd:System>\n</ssd:SystemStructureDescription>\n"),
    )
    .unwrap();
    let d = SystemDescription::open(&ssd).unwrap();
    for algorithm in [Algorithm::Jacobi, Algorithm::GaussSeidel] {
        // Loaded for each run: after fmi2Fatal no instance of the loaded FMU may be made.
        let system = SystemStructure::load(&d, None, &[]).unwrap();
        let mut memory = MemoryObserver::default();
        let mut options = options(1.0, 0.1, algorithm);
        options.variables = vec!["dying.x".into()];
        let error = simulate(&system, None, options, &mut memory)
            .expect_err("a dead FMU ends the run with an error");
        match &error {
            RunError::Fmu {
                component, error, ..
            } => {
                assert_eq!(component, "dying");
                assert_eq!(format!("{:?}", error.status), "Some(fmi2Fatal)", "{error}");
            }
            other => panic!("{algorithm:?}: {other}"),
        }
    }
}
