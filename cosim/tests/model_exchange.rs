//! The Model Exchange master (`cosim::model_exchange`) on the Modelica Reference FMUs (FMI 2.0
//! builds in /work/shared/peers/reference-fmus-fmi2; the tests skip with a message when that
//! folder is absent), against closed forms and an independent integration:
//! - Dahlquist (x' = -k x, k = 1, x(0) = 1) against exp(-t);
//! - BouncingBall (h' = v, v' = g, bounce v <- -e v at h = 0) against the closed-form bounce
//!   times;
//! - VanDerPol (mu = 1) against a classical Runge–Kutta run with a step of 1e-4 s;
//! - Stair (a counter incremented by time events every second, then terminateSimulation);
//! - the C test FMU of events.c: an indicator crossing twice in a step before another's
//!   event, a state reset read back over a nominal of 10, a state event inside a step cut
//!   for a time event (the step that follows);
//!
//! and the refusals: an FMU without Model Exchange, an algebraic loop.
//! The comparison with fmpy's CVode is tests/python/test_master_model_exchange.py.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use cosim::{
    model_exchange, Algorithm, MemoryObserver, ModelExchangeOptions, Options, RunError,
    SystemDescription, SystemStructure,
};

const REFERENCE: &str = "/work/shared/peers/reference-fmus-fmi2";

fn reference(name: &str) -> Option<PathBuf> {
    let path = Path::new(REFERENCE).join(format!("{name}.fmu"));
    if path.is_file() {
        Some(path)
    } else {
        eprintln!("skipped: {} is absent", path.display());
        None
    }
}

fn single(path: &Path) -> SystemStructure {
    cosim::loading::load_fmu(path, &[]).unwrap_or_else(|e| panic!("{e}"))
}

fn options(stop: f64, step: f64) -> Options {
    Options {
        start: 0.0,
        stop,
        step,
        algorithm: Algorithm::Jacobi,
        output_interval: None,
        variables: Vec::new(),
        fmu_logging: false,
    }
}

/// Tight tolerances: the tests compare with bounds derived from them.
const TIGHT: ModelExchangeOptions = ModelExchangeOptions {
    rtol: 1e-10,
    atol: 1e-12,
    max_step: 0.1,
    event_tol: 1e-12,
    max_event_iterations: 100,
    lenient: false,
    nominals: true,
};

fn run(system: &SystemStructure, options: Options) -> (MemoryObserver, cosim::Summary) {
    let mut memory = MemoryObserver::default();
    let summary = model_exchange::simulate(system, None, options, TIGHT, &mut memory)
        .unwrap_or_else(|e| panic!("{e}"));
    (memory, summary)
}

#[test]
fn dahlquist_follows_its_closed_form() {
    let Some(path) = reference("Dahlquist") else {
        return;
    };
    let (memory, summary) = run(&single(&path), options(10.0, 0.1));
    let x = memory.column("Dahlquist.x").unwrap();
    assert_eq!(memory.times.len(), 101);
    // Each accepted step's local error is within atol + rtol |x| <= atol + rtol (|x| <= 1);
    // x' = -x contracts, so the global error is at most their sum.
    let bound = summary.steps as f64 * (TIGHT.atol + TIGHT.rtol);
    let worst = memory
        .times
        .iter()
        .zip(&x)
        .map(|(t, x)| (x - (-t).exp()).abs())
        .fold(0.0, f64::max);
    eprintln!("Dahlquist: worst error {worst:e}, bound {bound:e}");
    assert!(
        worst <= bound,
        "{worst:e} > {bound:e} ({} steps)",
        summary.steps
    );
    assert!(worst > 0.0 && summary.steps > 10);
}

/// Bounce times of the ball dropped from h0 at rest: free flight h = h0 - g t^2/2 to the
/// floor, then each bounce returns e times the impact speed, and a flight at speed v lasts
/// 2 v / g; a bounce slower than v_min leaves the ball resting (the Reference FMU's model).
fn closed_form_bounces(h0: f64, g: f64, e: f64, v_min: f64, stop: f64) -> Vec<f64> {
    let mut t = (2.0 * h0 / g).sqrt();
    let mut v = g * t;
    let mut times = Vec::new();
    while t < stop {
        times.push(t);
        v *= e;
        if v < v_min {
            break;
        }
        t += 2.0 * v / g;
    }
    times
}

#[test]
fn bouncing_ball_bounces_at_the_closed_form_times() {
    let Some(path) = reference("BouncingBall") else {
        return;
    };
    let (memory, _) = run(&single(&path), options(3.0, 1e-3));
    let h = memory.column("BouncingBall.h").unwrap();
    let v = memory.column("BouncingBall.v").unwrap();
    let g = 9.81;
    // A bounce lies between two rows where v jumps up; the flight from the row before it is
    // a parabola (DOPRI5 integrates it exactly, up to rounding), so its root is the bounce.
    let mut bounces = Vec::new();
    for i in 0..v.len() - 1 {
        if v[i + 1] > v[i] + 1e-9 {
            let tau = (v[i] + (v[i] * v[i] + 2.0 * g * h[i]).sqrt()) / g;
            bounces.push(memory.times[i] + tau);
        }
    }
    let expected = closed_form_bounces(1.0, g, 0.7, 0.1, 3.0);
    assert_eq!(bounces.len(), expected.len(), "{bounces:?}\n{expected:?}");
    // Each event is located at most event_tol late (the bracket's right end), plus a few ulp
    // of the flight's arithmetic. Lateness d at a bounce makes the impact speed g d larger
    // and the next flight 2 e d longer: the lateness of bounce k is at most
    // d (1 + 2e)^k summed over the bounces before it.
    let mut bound = 0.0;
    for (k, (ours, exact)) in bounces.iter().zip(&expected).enumerate() {
        bound = bound * (1.0 + 2.0 * 0.7) + TIGHT.event_tol + 1e-14;
        eprintln!(
            "bounce {k}: {ours} - {exact} = {:e} (bound {bound:e})",
            ours - exact
        );
        assert!(
            (ours - exact).abs() <= bound,
            "bounce {k}: {ours} vs {exact} (bound {bound:e})"
        );
    }
    // The ball rests after the last bounce.
    assert_eq!(*v.last().unwrap(), 0.0);
}

/// y'' = mu (1 - y^2) y' - y as the FMU's x0' = x1, x1' = mu (1 - x0^2) x1 - x0.
fn van_der_pol_rk4(x: [f64; 2], t_end: f64, h: f64) -> [f64; 2] {
    let f = |x: [f64; 2]| [x[1], (1.0 - x[0] * x[0]) * x[1] - x[0]];
    let mut x = x;
    let n = (t_end / h).round() as usize;
    for _ in 0..n {
        let k1 = f(x);
        let k2 = f([x[0] + 0.5 * h * k1[0], x[1] + 0.5 * h * k1[1]]);
        let k3 = f([x[0] + 0.5 * h * k2[0], x[1] + 0.5 * h * k2[1]]);
        let k4 = f([x[0] + h * k3[0], x[1] + h * k3[1]]);
        for i in 0..2 {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    x
}

#[test]
fn van_der_pol_agrees_with_an_independent_integration() {
    let Some(path) = reference("VanDerPol") else {
        return;
    };
    let (memory, summary) = run(&single(&path), options(20.0, 1.0));
    let x0 = memory.column("VanDerPol.x0").unwrap();
    let x1 = memory.column("VanDerPol.x1").unwrap();
    let mut y = [2.0, 0.0];
    for k in 1..memory.times.len() {
        // RK4 at 1e-4 s: global error O(h^4) ~ 1e-13 here.
        y = van_der_pol_rk4(y, 1.0, 1e-4);
        let (t, a, b) = (memory.times[k], x0[k], x1[k]);
        // The local errors (each within rtol |x| + atol, |x| <= 3) add up over the steps; on
        // the limit cycle an error along the orbit is not damped (it is a phase shift), and a
        // phase shift d moves the state by at most d |x'| <= 4 d. Bound: steps * 3 rtol * 4.
        let bound = summary.steps as f64 * 3.0 * TIGHT.rtol * 4.0;
        eprintln!("t = {t}: {:e} {:e} (bound {bound:e})", a - y[0], b - y[1]);
        assert!(
            (a - y[0]).abs() <= bound && (b - y[1]).abs() <= bound,
            "t = {t}: ({a}, {b}) vs ({}, {}), bound {bound:e}",
            y[0],
            y[1]
        );
    }
}

#[test]
fn stair_counts_its_time_events_and_terminates() {
    let Some(path) = reference("Stair") else {
        return;
    };
    let (memory, summary) = run(&single(&path), options(10.0, 0.2));
    let counter = memory.column("Stair.counter").unwrap();
    // A time event every second increments the counter; a row at an event instant shows
    // the value after it. The FMU asks to terminate at t = 9 s, where the rows end.
    for (t, c) in memory.times.iter().zip(&counter) {
        assert_eq!(*c, 1.0 + (t + 1e-9).floor(), "t = {t}");
    }
    assert_eq!(*memory.times.last().unwrap(), 9.0);
    let ended = summary.ended.expect("Stair ends the simulation");
    assert_eq!((ended.component.as_str(), ended.time), ("Stair", 9.0));
}

/// A copy of `fmu` with its modelDescription.xml changed by `edit`, in `dir`.
fn edited_copy(fmu: &Path, dir: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    let out = dir.join(fmu.file_name().unwrap());
    let mut archive = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut writer = zip::ZipWriter::new(std::fs::File::create(&out).unwrap());
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).unwrap();
        let name = entry.name().to_string();
        let mut bytes = Vec::new();
        entry.read_to_end(&mut bytes).unwrap();
        if name == "modelDescription.xml" {
            bytes = edit(String::from_utf8(bytes).unwrap()).into_bytes();
        }
        if entry.is_dir() {
            writer
                .add_directory(name, zip::write::SimpleFileOptions::default())
                .unwrap();
        } else {
            writer
                .start_file(name, zip::write::SimpleFileOptions::default())
                .unwrap();
            writer.write_all(&bytes).unwrap();
        }
    }
    writer.finish().unwrap();
    out
}

#[test]
fn an_fmu_without_model_exchange_is_refused() {
    let Some(path) = reference("Dahlquist") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let cs_only = edited_copy(&path, dir.path(), |xml| {
        let start = xml.find("<ModelExchange").unwrap();
        let end = xml.find("</ModelExchange>").unwrap() + "</ModelExchange>".len();
        format!("{}{}", &xml[..start], &xml[end..])
    });
    let system = single(&cs_only);
    let mut memory = MemoryObserver::default();
    let e = model_exchange::simulate(&system, None, options(1.0, 0.1), TIGHT, &mut memory)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no component offers Model Exchange")
            && e.contains("Dahlquist.fmu")
            && e.contains("--interface cs"),
        "{e}"
    );
}

#[test]
fn an_algebraic_loop_is_refused_naming_its_variables() {
    let Some(path) = reference("Feedthrough") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let component = |name: &str| {
        format!(
            r#"<ssd:Component name="{name}" type="application/x-fmu-sharedlibrary" source="file://{}">
        <ssd:Connectors>
          <ssd:Connector name="Float64_continuous_input" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="Float64_continuous_output" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>"#,
            path.display()
        )
    };
    let connection = |from: &str, to: &str| {
        format!(
            r#"<ssd:Connection startElement="{from}" startConnector="Float64_continuous_output" endElement="{to}" endConnector="Float64_continuous_input"/>"#
        )
    };
    let ssd = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="loop">
  <ssd:System name="loop">
    <ssd:Elements>
      {}
      {}
    </ssd:Elements>
    <ssd:Connections>
      {}
      {}
    </ssd:Connections>
  </ssd:System>
</ssd:SystemStructureDescription>
"#,
        component("a"),
        component("b"),
        connection("a", "b"),
        connection("b", "a")
    );
    let file = dir.path().join("loop.ssd");
    std::fs::write(&file, ssd).unwrap();
    let description = SystemDescription::open(&file).unwrap_or_else(|e| panic!("{e}"));
    let system = SystemStructure::load(&description, None, &[]).unwrap_or_else(|e| panic!("{e}"));
    let mut memory = MemoryObserver::default();
    let e =
        model_exchange::simulate(&system, None, options(1.0, 0.1), TIGHT, &mut memory).unwrap_err();
    assert!(matches!(e, RunError::Setup(_)), "{e}");
    let e = e.to_string();
    assert!(e.contains("algebraic loop"), "{e}");
    assert!(
        e.contains("a.Float64_continuous_output -> b.Float64_continuous_input")
            && e.contains("b.Float64_continuous_output -> a.Float64_continuous_input"),
        "{e}"
    );
    // The same system through Co-Simulation runs: each FMU's outputs of the last point.
    cosim::simulate(&system, None, options(1.0, 0.1), &mut memory).unwrap();
}

#[test]
fn a_model_description_that_breaks_the_model_exchange_rules_is_refused_for_it_only() {
    let Some(path) = reference("Dahlquist") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    // der(x) names the parameter k (index 4) as its state.
    let broken = edited_copy(&path, dir.path(), |xml| {
        xml.replace(r#"<Real derivative="2"/>"#, r#"<Real derivative="4"/>"#)
    });
    let system = single(&broken);
    let mut memory = MemoryObserver::default();
    let e = model_exchange::simulate(&system, None, options(1.0, 0.1), TIGHT, &mut memory)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("Dahlquist.fmu: modelDescription.xml:58")
            && e.contains("\"der(x)\" is the derivative of \"k\", which is not a continuous Real"),
        "{e}"
    );
    // Co-Simulation does not use the derivatives: it runs.
    cosim::simulate(&system, None, options(1.0, 0.1), &mut memory).unwrap();
    // Lenient, Model Exchange runs it too: the state vector is the one <Derivatives> entry,
    // as in the unbroken FMU, whose run it repeats to the bit.
    let lenient = ModelExchangeOptions {
        lenient: true,
        ..TIGHT
    };
    let mut broken_run = MemoryObserver::default();
    model_exchange::simulate(&system, None, options(1.0, 0.1), lenient, &mut broken_run)
        .unwrap_or_else(|e| panic!("{e}"));
    let (intact_run, _) = run(&single(&path), options(1.0, 0.1));
    assert_eq!(broken_run.times, intact_run.times);
    assert_eq!(broken_run.rows, intact_run.rows);
    assert_eq!(broken_run.rows.len(), 11);
}

/// A copy of `fmu` without its `<CoSimulation>` element: a Model-Exchange-only FMU.
fn model_exchange_only(fmu: &Path, dir: &Path) -> PathBuf {
    edited_copy(fmu, dir, |xml| {
        let start = xml.find("<CoSimulation").unwrap();
        let end = xml.find("</CoSimulation>").unwrap() + "</CoSimulation>".len();
        format!("{}{}", &xml[..start], &xml[end..])
    })
}

#[test]
fn a_model_exchange_only_fmu_runs_through_model_exchange_directly_and_in_a_system() {
    let Some(path) = reference("BouncingBall") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let me_only = model_exchange_only(&path, dir.path());
    let system = single(&me_only);
    assert!(!system.components[0].fmu.has_co_simulation());
    assert_eq!(system.components[0].name, "BouncingBall");
    // Co-Simulation is refused before anything is instantiated, naming the file and the cure.
    let mut memory = MemoryObserver::default();
    let e = cosim::simulate(&system, None, options(3.0, 0.01), &mut memory).unwrap_err();
    assert!(matches!(e, RunError::Setup(_)), "{e}");
    let e = e.to_string();
    assert!(
        e.contains("'BouncingBall' (BouncingBall.fmu)")
            && e.contains("no <CoSimulation>")
            && e.contains("--interface me"),
        "{e}"
    );
    // Model Exchange runs it as it runs the FMU with both interfaces, to the bit.
    let (alone, _) = run(&system, options(3.0, 0.01));
    let (both, _) = run(&single(&path), options(3.0, 0.01));
    assert_eq!(alone.columns, both.columns);
    assert_eq!(alone.times, both.times);
    assert_eq!(alone.rows, both.rows);
    assert_eq!(alone.rows.len(), 301);

    // In a system: two balls, the copy and the original, side by side.
    let component = |name: &str, source: &Path| {
        format!(
            r#"<ssd:Component name="{name}" type="application/x-fmu-sharedlibrary" source="file://{}">
        <ssd:Connectors>
          <ssd:Connector name="h" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>"#,
            source.display()
        )
    };
    let ssd = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="balls">
  <ssd:System name="balls">
    <ssd:Elements>
      {}
      {}
    </ssd:Elements>
  </ssd:System>
</ssd:SystemStructureDescription>
"#,
        component("me_only", &me_only),
        component("both", &path),
    );
    let file = dir.path().join("balls.ssd");
    std::fs::write(&file, ssd).unwrap();
    let description = SystemDescription::open(&file).unwrap_or_else(|e| panic!("{e}"));
    let system = SystemStructure::load(&description, None, &[]).unwrap_or_else(|e| panic!("{e}"));
    let options = Options {
        variables: vec!["me_only.h".into(), "both.h".into()],
        ..options(3.0, 0.01)
    };
    let e = cosim::simulate(&system, None, options.clone(), &mut memory)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("'me_only' (BouncingBall.fmu)") && e.contains("--interface me"),
        "{e}"
    );
    let (balls, _) = run(&system, options);
    // One ODE of both balls: equal states, equal evaluations, the same bits.
    let me_only_h = balls.column("me_only.h").unwrap();
    assert_eq!(me_only_h, balls.column("both.h").unwrap());
    // Against the ball alone, whose steps the solver chose for two states instead of four:
    // both are solutions to rtol 1e-10 of heights below 1 m, a few bounces (each located to
    // 1e-12 s at speeds below 5 m/s); 1e-9 m is ten times that.
    let h = both.column("BouncingBall.h").unwrap();
    for (k, (a, b)) in me_only_h.iter().zip(&h).enumerate() {
        assert!((a - b).abs() < 1e-9, "row {k}: {a} vs {b}");
    }
}

#[path = "../../fmi2-import/tests/support/mod.rs"]
mod support;

/// The project's AmbientProfile.fmu (`$THERMOREG_FMU_DIR`, else `target/fmu`), or `None`
/// with a message.
fn ambient_profile() -> Option<PathBuf> {
    project_fmu("AmbientProfile")
}

/// The project's FMU `name` (`$THERMOREG_FMU_DIR`, else `target/fmu`), or `None` with a
/// message; a missing FMU fails where `THERMOREG_FMU_DIR` is set.
fn project_fmu(name: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("THERMOREG_FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/fmu"));
    let path = dir.join(format!("{name}.fmu"));
    if path.is_file() {
        Some(path)
    } else if std::env::var_os("THERMOREG_FMU_DIR").is_some() {
        panic!("{} is absent", path.display());
    } else {
        eprintln!("skipped: the project's FMUs are not built (cargo run --release -p fmu-build)");
        None
    }
}

/// AmbientProfile (steps 0 -> 1 at t = 1 s) feeding the comparator of threshold.c, whose
/// indicator u - 0.5 changes sign when its input jumps, 2 s at 0.25 s (exact binary times).
fn ambient_into_threshold(ambient: &Path, threshold: &Path, dir: &Path) -> SystemStructure {
    let ssd = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="jump">
  <ssd:System name="jump">
    <ssd:Elements>
      <ssd:Component name="ambient" type="application/x-fmu-sharedlibrary" source="file://{}">
        <ssd:Connectors><ssd:Connector name="T_amb" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="threshold" type="application/x-fmu-sharedlibrary" source="file://{}">
        <ssd:Connectors><ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector></ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="ambient" startConnector="T_amb" endElement="threshold" endConnector="u"/>
    </ssd:Connections>
  </ssd:System>
</ssd:SystemStructureDescription>
"#,
        ambient.display(),
        threshold.display()
    );
    let file = dir.join(format!(
        "{}.ssd",
        ambient
            .parent()
            .unwrap()
            .file_name()
            .unwrap()
            .to_string_lossy()
    ));
    std::fs::write(&file, ssd).unwrap();
    let description = SystemDescription::open(&file).unwrap_or_else(|e| panic!("{e}"));
    let overrides: Vec<cosim::system_structure::Override> =
        ["ambient.mode=2", "ambient.table=0:0; 1:1"]
            .iter()
            .map(|o| o.parse().unwrap())
            .collect();
    SystemStructure::load(&description, None, &overrides).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn an_input_jump_from_co_simulation_that_changes_an_indicator_sign_is_an_event() {
    let Some(ambient) = ambient_profile() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let threshold = support::threshold_fmu(dir.path());
    let cs_dir = dir.path().join("cs");
    std::fs::create_dir(&cs_dir).unwrap();
    // The ambient through Co-Simulation: its <ModelExchange> element removed.
    let cs_ambient = edited_copy(&ambient, &cs_dir, |xml| {
        let start = xml.find("<ModelExchange").unwrap();
        let end = start + xml[start..].find("/>").unwrap() + 2;
        format!("{}{}", &xml[..start], &xml[end..])
    });
    let options = Options {
        variables: vec![
            "ambient.T_amb".into(),
            "threshold.above".into(),
            "threshold.x".into(),
        ],
        ..options(2.0, 0.25)
    };
    let run_of = |ambient: &Path| {
        let system = ambient_into_threshold(ambient, &threshold, dir.path());
        run(&system, options.clone())
    };
    // Mixed: the jump of u arrives with the ambient's output at the communication point
    // t = 1 s. All ME: it is the ambient's time event at t = 1 s.
    let (mixed, mixed_summary) = run_of(&cs_ambient);
    let (all_me, _) = run_of(&ambient);
    assert_eq!(mixed.times, all_me.times);
    assert!(
        mixed_summary.order == ["threshold"],
        "{:?}",
        mixed_summary.order
    );
    // x = max(0, t - 1): x' = above is 0 or 1 and the solver integrates a constant exactly;
    // 1e-12 covers the rounding of t - 1 over the steps.
    let (x, above) = (
        mixed.column("threshold.x").unwrap(),
        mixed.column("threshold.above").unwrap(),
    );
    let (x_me, above_me) = (
        all_me.column("threshold.x").unwrap(),
        all_me.column("threshold.above").unwrap(),
    );
    for (k, &t) in mixed.times.iter().enumerate() {
        let expected = (t - 1.0).max(0.0);
        assert!(
            (x[k] - expected).abs() < 1e-12,
            "mixed, t = {t}: x = {}",
            x[k]
        );
        assert!(
            (x_me[k] - expected).abs() < 1e-12,
            "all ME, t = {t}: x = {}",
            x_me[k]
        );
        assert!((x[k] - x_me[k]).abs() < 1e-12, "t = {t}");
        // A row at an event instant shows the values after it.
        let on = if t >= 1.0 { 1.0 } else { 0.0 };
        assert_eq!((above[k], above_me[k]), (on, on), "t = {t}");
    }
    assert_eq!(mixed.times.len(), 9);
}

/// ThermalPlant alone (T' = alpha (T_amb - T) with V_out = 0; alpha = 2 1/s, T_amb = 20 degC,
/// T(0) = 25 degC: T = 20 + 5 e^(-2t)) declares the nominal 10 for T. With rtol 1e-12 the
/// absolute tolerance decides the steps (rtol |T| = 2e-11 against atol 1e-6 or more).
#[test]
fn the_absolute_tolerance_of_a_state_is_scaled_by_its_nominal() {
    let Some(path) = project_fmu("ThermalPlant") else {
        return;
    };
    let system = single(&path);
    let run_with = |atol: f64, nominals: bool| {
        let solver = ModelExchangeOptions {
            rtol: 1e-12,
            atol,
            max_step: 1.0,
            nominals,
            ..TIGHT
        };
        let mut memory = MemoryObserver::default();
        let summary =
            model_exchange::simulate(&system, None, options(5.0, 0.1), solver, &mut memory)
                .unwrap_or_else(|e| panic!("{e}"));
        (memory.column("ThermalPlant.T").unwrap(), summary.steps)
    };
    let (scaled, scaled_steps) = run_with(1e-6, true);
    let (tenfold, tenfold_steps) = run_with(1e-5, false);
    let (unscaled, unscaled_steps) = run_with(1e-6, false);
    // atol 1e-6 for nominal 10 is atol 1e-5 for T: the same steps; the values differ by the
    // rounding of the scaled coordinates only (T / 10 and back), far below 1e-12 degC.
    assert_eq!(scaled_steps, tenfold_steps);
    for (k, (a, b)) in scaled.iter().zip(&tenfold).enumerate() {
        assert!((a - b).abs() < 1e-12, "row {k}: {a} vs {b}");
    }
    // Unscaled, the same atol is ten times tighter for T: more steps.
    assert!(
        unscaled_steps > scaled_steps,
        "{unscaled_steps} vs {scaled_steps}"
    );
    // Each run against the closed form: every step's local error is below its atol (1e-5
    // degC at most) and the decay e^(-2t) damps what earlier steps left; 1e-4 degC bounds
    // their sum over the few dozen steps.
    for (k, (a, b)) in scaled.iter().zip(&unscaled).enumerate() {
        let t = k as f64 * 0.1;
        let exact = 20.0 + 5.0 * (-2.0 * t).exp();
        assert!(
            (a - exact).abs() < 1e-4 && (b - exact).abs() < 1e-4,
            "t = {t}: {a}, {b} vs {exact}"
        );
    }
}

/// The input table of [`discrete_inputs_are_set_in_event_mode_at_the_table_s_times`]: a ramp
/// into the continuous input, steps into the discrete ones (a jump at t = 1, listed twice).
const FEEDTHROUGH_INPUTS: &str = "\
time,Feedthrough.Float64_continuous_input,Feedthrough.Float64_discrete_input,Feedthrough.Int32_input,Feedthrough.Boolean_input
0,0,0.25,0,0
1,2,0.25,0,0
1,2,1.5,3,1
2.5,-1,-2,-7,0
4,-1,-2,-7,0
";

/// FMI 2.0 section 3.2.3 lets an importer set only continuous Real inputs in continuous-time
/// mode; Feedthrough (discrete Real, Integer and Boolean inputs) refuses the others there.
/// The master sets them in event mode, at time events where the table's held columns change
/// (t = 1 and 2.5): every row holds the table's value at its time, computed here by hand:
/// the held columns the last row at or before t, the ramp linearly between rows.
#[test]
fn discrete_inputs_are_set_in_event_mode_at_the_table_s_times() {
    let Some(path) = reference("Feedthrough") else {
        return;
    };
    let system = single(&path);
    let table = cosim::InputTable::parse(FEEDTHROUGH_INPUTS, "inputs.csv").unwrap();
    let mut memory = MemoryObserver::default();
    model_exchange::simulate(
        &system,
        Some(&table),
        options(4.0, 0.125),
        TIGHT,
        &mut memory,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(memory.times.len(), 33);
    let held = |t: f64| -> [f64; 3] {
        if t < 1.0 {
            [0.25, 0.0, 0.0]
        } else if t < 2.5 {
            [1.5, 3.0, 1.0]
        } else {
            [-2.0, -7.0, 0.0]
        }
    };
    let ramp = |t: f64| {
        if t < 1.0 {
            2.0 * t
        } else if t < 2.5 {
            2.0 - 2.0 * (t - 1.0)
        } else {
            -1.0
        }
    };
    let column = |name: &str| {
        memory
            .column(name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", memory.columns))
    };
    let (c, d, i, b) = (
        column("Feedthrough.Float64_continuous_output"),
        column("Feedthrough.Float64_discrete_output"),
        column("Feedthrough.Int32_output"),
        column("Feedthrough.Boolean_output"),
    );
    for (n, &t) in memory.times.iter().enumerate() {
        assert_eq!([d[n], i[n], b[n]], held(t), "row {n}, t = {t}");
        let want = ramp(t);
        assert!(
            (c[n] - want).abs() <= 1e-12,
            "row {n}: {} against {want}",
            c[n]
        );
    }
}

/// Dahlquist and AmbientProfile (steps at 23 irregular times: time events) in one system, not
/// connected: each time event cuts a step of Dahlquist's short. The step after the cut is the
/// one proposed before it (module doc of `model_exchange`), so each event costs at most one
/// step more than Dahlquist alone takes (measured: 244 steps, 221 alone); a step grown again
/// from the cut one (the controller grows a step at most tenfold) costs more wherever the cut
/// is short: 248 steps with that rule. And x still follows exp(-t) within the bound of the
/// test above.
#[test]
fn a_time_event_costs_one_step_and_the_step_before_it_goes_on() {
    let (Some(dahlquist), Some(ambient)) = (reference("Dahlquist"), ambient_profile()) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let ssd = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="events">
  <ssd:System name="events">
    <ssd:Elements>
      <ssd:Component name="ambient" type="application/x-fmu-sharedlibrary" source="file://{}">
        <ssd:Connectors><ssd:Connector name="T_amb" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="Dahlquist" type="application/x-fmu-sharedlibrary" source="file://{}">
        <ssd:Connectors><ssd:Connector name="x" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>
</ssd:SystemStructureDescription>
"#,
        ambient.display(),
        dahlquist.display()
    );
    let file = dir.path().join("events.ssd");
    std::fs::write(&file, ssd).unwrap();
    let description = SystemDescription::open(&file).unwrap_or_else(|e| panic!("{e}"));
    // 23 steps of the table at irregular times (0.4123 s apart and 0.0014 s more each).
    let events: Vec<f64> = (1..=23)
        .map(|k| f64::from(k) * 0.4123 + f64::from(k * k) * 0.0007)
        .collect();
    assert!(events[22] < 10.0);
    let table: Vec<String> = std::iter::once("0:0".to_string())
        .chain(
            events
                .iter()
                .enumerate()
                .map(|(k, t)| format!("{t}:{}", k % 2 + 1)),
        )
        .collect();
    let overrides: Vec<cosim::system_structure::Override> = [
        "ambient.mode=2".to_string(),
        format!("ambient.table={}", table.join("; ")),
    ]
    .iter()
    .map(|o| o.parse().unwrap())
    .collect();
    let system =
        SystemStructure::load(&description, None, &overrides).unwrap_or_else(|e| panic!("{e}"));
    let (memory, summary) = run(&system, options(10.0, 0.1));
    let (_, alone) = run(&single(&dahlquist), options(10.0, 0.1));
    // The table's steps are seen: at least 0.41 s apart, each is a change between rows.
    let t_amb = memory.column("ambient.T_amb").unwrap();
    let changes = t_amb.windows(2).filter(|w| w[0] != w[1]).count();
    assert_eq!(changes, events.len(), "{t_amb:?}");
    eprintln!(
        "Dahlquist alone {} steps, with {} time events {} steps",
        alone.steps,
        events.len(),
        summary.steps
    );
    assert!(
        summary.steps <= alone.steps + events.len() as u64,
        "{} steps with {} time events, {} without",
        summary.steps,
        events.len(),
        alone.steps
    );
    let x = memory.column("Dahlquist.x").unwrap();
    let bound = summary.steps as f64 * (TIGHT.atol + TIGHT.rtol);
    let worst = memory
        .times
        .iter()
        .zip(&x)
        .map(|(t, x)| (x - (-t).exp()).abs())
        .fold(0.0, f64::max);
    assert!(worst <= bound, "{worst:e} > {bound:e}");
}

/// A run of the FMU of events.c (support::events_fmu) alone, its parameters set.
fn events_run(
    fmu: &Path,
    parameters: &[(&str, f64)],
    options: Options,
    solver: ModelExchangeOptions,
) -> (MemoryObserver, cosim::Summary) {
    let settings: Vec<(String, String)> = parameters
        .iter()
        .map(|(name, value)| (name.to_string(), format!("{value:?}")))
        .collect();
    let system = cosim::loading::load_fmu(fmu, &settings).unwrap_or_else(|e| panic!("{e}"));
    let mut memory = MemoryObserver::default();
    let summary = model_exchange::simulate(&system, None, options, solver, &mut memory)
        .unwrap_or_else(|e| panic!("{e}"));
    (memory, summary)
}

/// Long steps: x' = 0 has no error, so the controller grows each step tenfold (its largest
/// factor) up to max_step.
const LONG_STEPS: ModelExchangeOptions = ModelExchangeOptions {
    max_step: 100.0,
    ..TIGHT
};

/// Indicator a = t - 5 crosses once; indicator b = |t - 5| - 2 crosses down at 3 and back up
/// at 7. With x' = 0 the solver steps from 1.111111 s to 11.111111 s (steps 1e-6, 1e-5, ...,
/// 10 s): a's sign changed by the step's end, b's is back. b's first crossing, before a's,
/// is the step's first event all the same: b_time latches there (to event_tol: t - 5 and
/// |t - 5| - 2 are exact near t = 3 and 5, so each latch lies in [root, root + event_tol]).
#[test]
fn an_indicator_that_crosses_twice_in_a_step_before_another_s_event_is_located() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = support::events_fmu(dir.path());
    let options = Options {
        variables: vec!["Events.a_time".into(), "Events.b_time".into()],
        ..options(20.0, 0.5)
    };
    let parameters = [("t_a", 5.0), ("c_b", 5.0), ("r_b", 2.0)];
    let (memory, summary) = events_run(&fmu, &parameters, options, LONG_STEPS);
    let last = |name: &str| *memory.column(name).unwrap().last().unwrap();
    let (a, b) = (last("Events.a_time"), last("Events.b_time"));
    eprintln!("a at {a}, b at {b}: {} steps", summary.steps);
    assert!((3.0..=3.0 + TIGHT.event_tol).contains(&b), "b_time = {b}");
    assert!((5.0..=5.0 + TIGHT.event_tol).contains(&a), "a_time = {a}");
}

/// The time event at 1.05 s resets x' = -0.3 x (nominal 10) to S. The solver's state is
/// S / 10, read back over the nominal; what the FMU is given from then on is (S / 10) * 10,
/// which for S = 0.41 is not S. A reset to S' = (S / 10) * 10 instead has the same solver
/// state (S' / 10 = S / 10), so the two runs are the same run to the bit: the FMU's own S
/// after the event iteration must not enter the integration. So the restart evaluates the
/// derivatives at the point every later stage sets, S' (the FMU's x_restart), not at S.
#[test]
fn after_a_reset_read_back_over_a_nominal_the_restart_is_at_the_solver_s_point() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = support::events_fmu(dir.path());
    let (nominal, k, t_event) = (10.0, 0.3, 1.05);
    let s: f64 = 0.41;
    let scaled = s / nominal;
    let s_back = scaled * nominal;
    // The case: the round trip changes S, keeps the solver's state, and changes the
    // solver's right-hand side f / nominal = -k x / nominal.
    assert_ne!(s_back, s);
    assert_eq!(s_back / nominal, scaled);
    assert_ne!(-k * s_back / nominal, -k * s / nominal);
    let run_with = |x_reset: f64| {
        let parameters = [
            ("k", k),
            ("nominal", nominal),
            ("t_event", t_event),
            ("reset", 1.0),
            ("x_reset", x_reset),
        ];
        let options = Options {
            variables: vec!["Events.x".into(), "Events.x_restart".into()],
            ..options(3.0, 0.1)
        };
        events_run(&fmu, &parameters, options, TIGHT)
    };
    let ((to_s, summary), (to_s_back, _)) = (run_with(s), run_with(s_back));
    let restarts = to_s.column("Events.x_restart").unwrap();
    // Row 0 is recorded before the first restart; then x(0) = 1 until the event.
    for (t, restart) in to_s.times.iter().zip(&restarts).skip(1) {
        let at = if *t < t_event { 1.0 } else { s_back };
        assert_eq!(*restart, at, "t = {t}");
    }
    assert_eq!(to_s.times, to_s_back.times);
    assert_eq!(to_s.rows, to_s_back.rows);
    assert_eq!(to_s.times.len(), 31);
    // And the run is the decay reset at the event: e^(-0.3 t), then S e^(-0.3 (t - 1.05)),
    // to the tolerances: each step's local error is below atol + rtol |x / 10| (x <= 1) in
    // the scaled state, 10 times that in x; x' = -0.3 x contracts, so their sum bounds it.
    let bound = summary.steps as f64 * (TIGHT.atol + TIGHT.rtol * 0.1) * nominal;
    let x = to_s.column("Events.x").unwrap();
    eprintln!("{} steps, bound {bound:e}", summary.steps);
    for (t, x) in to_s.times.iter().zip(&x) {
        let exact = if *t < t_event {
            (-k * t).exp()
        } else {
            s * (-k * (t - t_event)).exp()
        };
        assert!(
            (x - exact).abs() <= bound,
            "t = {t}: {x} vs {exact} (bound {bound:e})"
        );
    }
}

/// The steps of the run below by the master's rule, for x' = 0 (no error: each step
/// proposes ten times itself, the controller's largest growth): from DOPRI5's starting step
/// for a zero right-hand side (1e-6 s, dopri5::initial_step_in), each step is the proposal
/// or, within 1% of the target (the next time event or the stop), the rest of the way. After
/// a step so cut the proposal before the cut stands if larger, unless a state event inside
/// it ended the step (`state_event_keeps_the_cut`: the rule before the fix).
fn steps_by_the_rule(
    state_event: f64,
    time_event: f64,
    stop: f64,
    max_step: f64,
    state_event_keeps_the_cut: bool,
) -> u64 {
    let (mut t, mut h, mut steps) = (0.0_f64, 1e-6_f64, 0);
    while t < stop {
        let target = if time_event > t { time_event } else { stop };
        let proposal = h.min(max_step);
        let last = 1.01 * proposal >= target - t;
        let (size, t1) = if last {
            (target - t, target)
        } else {
            (proposal, t + proposal)
        };
        let h_next = size / 0.1;
        steps += 1;
        let event = t < state_event && state_event <= t1;
        t = if event { state_event } else { t1 };
        h = if last && (!event || state_event_keeps_the_cut) {
            h_next.max(proposal)
        } else {
            h_next
        };
    }
    steps
}

/// A state event at 1.5 s inside the step cut to land on the time event at 2 s (the step from
/// 1.111111 s proposed 10 s): the next step is the controller's proposal for the cut step,
/// 8.89 s, not the 10 s proposed before the cut; from the time event at 2 s on, the step
/// proposed before it (8.89 s) goes on. The run's steps are the rule's count, and the rule
/// before the fix gives another (so the count tells them apart).
#[test]
fn after_a_state_event_inside_a_step_cut_for_a_time_event_the_controller_s_step_follows() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = support::events_fmu(dir.path());
    let (state_event, time_event, stop) = (1.5, 2.0, 11.5);
    let parameters = [("t_a", state_event), ("t_event", time_event)];
    let options = Options {
        variables: vec!["Events.a_time".into()],
        ..options(stop, 0.5)
    };
    let (memory, summary) = events_run(&fmu, &parameters, options, LONG_STEPS);
    let a = *memory.column("Events.a_time").unwrap().last().unwrap();
    assert!(
        (state_event..=state_event + TIGHT.event_tol).contains(&a),
        "a_time = {a}"
    );
    let expected = steps_by_the_rule(state_event, time_event, stop, LONG_STEPS.max_step, false);
    let before = steps_by_the_rule(state_event, time_event, stop, LONG_STEPS.max_step, true);
    eprintln!(
        "{} steps, {} rejected; the rule: {expected}, the rule before the fix: {before}",
        summary.steps, summary.rejected_steps
    );
    assert_ne!(expected, before);
    assert_eq!((summary.steps, summary.rejected_steps), (expected, 0));
}
