//! The thermoregulator closed loop through the three FMUs' Model Exchange interface
//! (`systems/thermoregulator.ssd`, `cosim::model_exchange`) against the monolithic model
//! (`thermoreg::models`, the same DOPRI5 and event location with the same tolerances, no FMI):
//! model B (the FMUs' default) and model A (regulator `model` = 0, when the FMU offers it
//! through Model Exchange; skipped with a message while it refuses), and a failure mid-run
//! that keeps the rows written. The FMUs are those of `cargo run --release -p fmu-build`
//! (`$THERMOREG_FMU_DIR`, else `target/fmu`); absent, the tests say so and pass, unless
//! `THERMOREG_FMU_DIR` names a folder without them.

use std::path::{Path, PathBuf};

use cosim::system_structure::Override;
use cosim::{model_exchange, Algorithm, MemoryObserver, ModelExchangeOptions, Options, RunError};
use thermoreg::models::SolverOptions;
use thermoreg::scenarios::{closed_loop, ramp_t_amb, RAMP_T0};
use thermoreg::{PlantParams, RegulatorParams, SpikeModel};

const FMUS: [&str; 3] = [
    "AmbientProfile.fmu",
    "SpikingRegulator.fmu",
    "ThermalPlant.fmu",
];

fn fmu_dir() -> Option<PathBuf> {
    let env = std::env::var_os("THERMOREG_FMU_DIR").map(PathBuf::from);
    let dir = env
        .clone()
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/fmu"));
    if FMUS.iter().all(|f| dir.join(f).is_file()) {
        return Some(dir);
    }
    if env.is_some() {
        panic!("THERMOREG_FMU_DIR={} lacks {FMUS:?}", dir.display());
    }
    eprintln!("skipped: the project's FMUs are not built (cargo run --release -p fmu-build)");
    None
}

fn system(dir: &Path, overrides: &[&str]) -> cosim::SystemStructure {
    let overrides: Vec<Override> = overrides.iter().map(|o| o.parse().unwrap()).collect();
    cosim::loading::load_system(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../systems/thermoregulator.ssd"),
        Some(dir),
        &overrides,
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

const VARS: [&str; 5] = [
    "plant.T",
    "regulator.spikes1",
    "regulator.spikes2",
    "regulator.spikes3",
    "regulator.spikes4",
];

fn options(stop: f64) -> Options {
    Options {
        start: 0.0,
        stop,
        step: 0.1,
        algorithm: Algorithm::Jacobi,
        output_interval: None,
        variables: VARS.iter().map(|v| v.to_string()).collect(),
        fmu_logging: false,
    }
}

/// The solver options of the monolithic models, as the ME master's defaults are, and one
/// absolute tolerance for every state as there: the monolithic models have no nominals,
/// while the plant declares 10 for T (with its default scaling, the ME master's atol for T
/// is ten times theirs).
fn same_solver() -> ModelExchangeOptions {
    let m = SolverOptions::default();
    let o = ModelExchangeOptions::default();
    assert_eq!(
        (o.rtol, o.atol, o.max_step, o.event_tol),
        (m.rtol, m.atol, m.max_step, m.event_tol)
    );
    ModelExchangeOptions {
        nominals: false,
        ..o
    }
}

/// The monolithic model of thermoregulator.ssd: K and feedforward of its regulator binding,
/// T(0) = 20 degC, the 800 s ramp of T_amb from 0 to 80 degC.
fn monolithic(model: SpikeModel, stop: f64) -> thermoreg::scenarios::Run {
    monolithic_with(model, stop, SolverOptions::default())
}

fn monolithic_with(
    model: SpikeModel,
    stop: f64,
    solver: SolverOptions,
) -> thermoreg::scenarios::Run {
    let ssd = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../systems/thermoregulator.ssd"),
    )
    .unwrap();
    const KEY: &str = r#"<ssv:Parameter name="K"><ssv:Real value=""#;
    let at = ssd.find(KEY).unwrap() + KEY.len();
    let k: f64 = ssd[at..at + ssd[at..].find('"').unwrap()].parse().unwrap();
    let reg = RegulatorParams {
        k,
        feedforward: true,
        ..RegulatorParams::default()
    };
    closed_loop(
        model,
        &reg,
        &PlantParams::default(),
        RAMP_T0,
        &ramp_t_amb,
        stop,
        0.1,
        &solver,
        &mut |_| {},
    )
    .unwrap()
}

struct Compared {
    worst_t: f64,
    spikes_equal_rows: usize,
    rows: usize,
}

fn compare(me: &MemoryObserver, mono: &thermoreg::scenarios::Run) -> Compared {
    assert_eq!(me.times.len(), mono.samples.len());
    let t = me.column("plant.T").unwrap();
    let spikes: Vec<Vec<f64>> = (1..=4)
        .map(|i| me.column(&format!("regulator.spikes{i}")).unwrap())
        .collect();
    let mut worst_t: f64 = 0.0;
    let mut spikes_equal_rows = 0;
    for (k, s) in mono.samples.iter().enumerate() {
        assert!((me.times[k] - s.t).abs() < 1e-9);
        worst_t = worst_t.max((t[k] - s.t_core).abs());
        if (0..4).all(|i| spikes[i][k] == s.spikes[i] as f64) {
            spikes_equal_rows += 1;
        }
    }
    Compared {
        worst_t,
        spikes_equal_rows,
        rows: mono.samples.len(),
    }
}

#[test]
fn model_b_through_model_exchange_matches_the_monolithic_model() {
    let Some(dir) = fmu_dir() else {
        return;
    };
    let stop = 10.0;
    let mut me = MemoryObserver::default();
    model_exchange::simulate(
        &system(&dir, &[]),
        None,
        options(stop),
        same_solver(),
        &mut me,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let c = compare(&me, &monolithic(SpikeModel::B, stop));
    eprintln!(
        "model B, {stop} s: max |T_ME - T_mono| = {:e} degC, spike counts equal in {} of {} rows",
        c.worst_t, c.spikes_equal_rows, c.rows
    );
    // The same spikes: every count equal at every row of the first seconds (a spike time
    // moves by the integrators' differences, ~1e-9 s, far from a row 0.1 s apart).
    assert_eq!(c.spikes_equal_rows, c.rows);
    // T follows the same equations with the same step control: the difference is rounding
    // (the FMUs order the arithmetic differently) carried by the error control; it stays
    // within one step's local tolerance, rtol |T| = 1e-8 * 25 degC (measured: 1e-11).
    assert!(c.worst_t <= 2.5e-7, "{:e}", c.worst_t);
}

#[test]
fn model_a_through_model_exchange_matches_the_monolithic_model_within_tolerance() {
    let Some(dir) = fmu_dir() else {
        return;
    };
    let stop = 25.0;
    let mut me = MemoryObserver::default();
    let result = model_exchange::simulate(
        &system(&dir, &["regulator.model=0"]),
        None,
        options(stop),
        same_solver(),
        &mut me,
    );
    if let Err(e) = &result {
        let text = e.to_string();
        if text.contains("model A") {
            eprintln!("skipped: the regulator FMU does not offer model A through Model Exchange yet ({text})");
            return;
        }
    }
    result.unwrap_or_else(|e| panic!("{e}"));
    let mono = monolithic(SpikeModel::A, stop);
    let c = compare(&me, &mono);
    // The monolithic run's own global error at these tolerances, against one at 1000 times
    // tighter ones.
    let tight = monolithic_with(
        SpikeModel::A,
        stop,
        SolverOptions {
            rtol: 1e-11,
            atol: 1e-13,
            ..SolverOptions::default()
        },
    );
    let global = mono
        .samples
        .iter()
        .zip(&tight.samples)
        .map(|(a, b)| (a.t_core - b.t_core).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "model A, {stop} s: max |T_ME - T_mono| = {:e} degC (global error of the monolithic run {global:e}), spike counts equal in {} of {} rows",
        c.worst_t, c.spikes_equal_rows, c.rows
    );
    // Model A's trajectories depend continuously on the data (docs/coupling.md): once a
    // rounding difference flips a step's acceptance the two runs take different steps, and
    // each is off the exact solution by its global error. So they agree within twice the
    // monolithic run's global error (measured against rtol 1e-11: about 9e-7 degC); the
    // Co-Simulation master at 1 ms is 0.043 degC off. The spikes are the same.
    assert!(
        c.worst_t <= 2.0 * global,
        "{:e} > 2 x {global:e}",
        c.worst_t
    );
    assert_eq!(c.spikes_equal_rows, c.rows);
}

#[test]
fn an_fmu_error_mid_run_keeps_the_rows_written() {
    let Some(dir) = fmu_dir() else {
        return;
    };
    // A negative actuator gain turns the regulator's feedback into a runaway: T falls below
    // the regulator's rated -55 degC at t = 0.27 s, where it refuses its input T_core
    // with fmi2Error.
    let system = system(&dir, &["plant.gain=-50"]);
    let mut me = MemoryObserver::default();
    let e =
        model_exchange::simulate(&system, None, options(20.0), same_solver(), &mut me).unwrap_err();
    let RunError::Fmu {
        time,
        component,
        rows,
        ..
    } = &e
    else {
        panic!("{e}");
    };
    assert_eq!(component, "regulator", "{e}");
    assert!((0.2..0.3).contains(time), "{e}");
    // Every row before the failure reached the observer, and the error says how many.
    assert_eq!(*rows as usize, me.times.len(), "{e}");
    assert_eq!(me.times.len(), 3, "{e}");
    let text = e.to_string();
    assert!(
        text.contains("3 output rows up to the failure were written"),
        "{text}"
    );
    assert!(
        text.contains("fmi2SetReal returned fmi2Error") && text.contains("T_core"),
        "{text}"
    );
}

/// A copy of `fmu` without its `<ModelExchange>` element, in `dir`: a Co-Simulation-only FMU.
fn without_model_exchange(fmu: &Path, dir: &Path) {
    use std::io::{Read, Write};
    let out = dir.join(fmu.file_name().unwrap());
    let mut archive = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut writer = zip::ZipWriter::new(std::fs::File::create(out).unwrap());
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).unwrap();
        let name = entry.name().to_string();
        if entry.is_dir() {
            writer
                .add_directory(name, zip::write::SimpleFileOptions::default())
                .unwrap();
            continue;
        }
        let mut bytes = Vec::new();
        entry.read_to_end(&mut bytes).unwrap();
        if name == "modelDescription.xml" {
            let xml = String::from_utf8(bytes).unwrap();
            let start = xml.find("<ModelExchange").unwrap();
            let end = start + xml[start..].find("/>").unwrap() + 2;
            bytes = format!("{}{}", &xml[..start], &xml[end..]).into_bytes();
        }
        writer
            .start_file(name, zip::write::SimpleFileOptions::default())
            .unwrap();
        writer.write_all(&bytes).unwrap();
    }
    writer.finish().unwrap();
}

#[test]
fn a_co_simulation_component_is_stepped_beside_the_model_exchange_ones() {
    let Some(dir) = fmu_dir() else {
        return;
    };
    let mixed = tempfile::tempdir().unwrap();
    without_model_exchange(&dir.join("AmbientProfile.fmu"), mixed.path());
    for f in ["SpikingRegulator.fmu", "ThermalPlant.fmu"] {
        std::fs::copy(dir.join(f), mixed.path().join(f)).unwrap();
    }
    let stop = 5.0;
    let mut options = options(stop);
    options.step = 1e-3;
    options.output_interval = Some(0.1);
    options.variables.push("ambient.T_amb".into());
    let mut all_me = MemoryObserver::default();
    model_exchange::simulate(
        &system(&dir, &[]),
        None,
        options.clone(),
        same_solver(),
        &mut all_me,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let mut with_cs = MemoryObserver::default();
    let summary = model_exchange::simulate(
        &system(mixed.path(), &[]),
        None,
        options,
        same_solver(),
        &mut with_cs,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(summary.order, ["regulator", "plant"]);
    assert_eq!(with_cs.times, all_me.times);
    // The CS ambient's T_amb on the rows is the ramp at the row's time, as the ME one's.
    let (a, b) = (
        all_me.column("ambient.T_amb").unwrap(),
        with_cs.column("ambient.T_amb").unwrap(),
    );
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() <= 1e-12, "{x} {y}");
    }
    // Between communication points the ME part sees T_amb held from the last point: late by
    // at most one step of the 0.1 degC/s ramp, 1e-4 degC. The plant (eq. 1, alpha = 2) and
    // the feedforward neurons pass that on with a gain of order 1.
    let (t1, t2) = (
        all_me.column("plant.T").unwrap(),
        with_cs.column("plant.T").unwrap(),
    );
    let worst = t1
        .iter()
        .zip(&t2)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    eprintln!("mixed vs all ME: max |dT| = {worst:e} degC");
    assert!(worst > 0.0 && worst <= 1e-3, "{worst:e}");
}

#[test]
fn the_command_line_chooses_the_interface_and_checks_the_solver_options() {
    let dahlquist = Path::new("/work/shared/peers/reference-fmus-fmi2/Dahlquist.fmu");
    if !dahlquist.is_file() {
        eprintln!("skipped: {} is absent", dahlquist.display());
        return;
    }
    let thermoreg = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_thermoreg"))
            .arg("cosim")
            .arg(dahlquist)
            .args(args)
            .output()
            .unwrap()
    };
    let out = thermoreg(&["--interface", "me", "--rtol", "1e-9", "-q"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = String::from_utf8(out.stdout).unwrap();
    let last = csv.lines().last().unwrap();
    let x: f64 = last.split(',').nth(1).unwrap().parse().unwrap();
    // x(10) = exp(-10), to the solver's tolerance.
    assert!(
        last.starts_with("10.0,") && (x - (-10f64).exp()).abs() < 1e-9,
        "{last}"
    );
    let out = thermoreg(&["--rtol", "1e-9"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--rtol is an option of the Model Exchange solver"),
        "{err}"
    );
    let out = thermoreg(&["--interface", "me", "--algorithm", "gauss-seidel"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("--algorithm gauss-seidel is for --interface cs"),
        "{err}"
    );
}
