//! The shipped systems (`systems/*.ssd`) with the project's FMUs, end to end. The FMUs are
//! built by `cargo run --release -p fmu-build`; they are looked for in `$THERMOREG_FMU_DIR`,
//! `$CARGO_TARGET_DIR/fmu` and `target/fmu`. When `THERMOREG_FMU_DIR` is set (the test
//! command sets it) a missing FMU fails the tests; otherwise (a bare `cargo test`) they say so
//! and pass without running.

use std::path::Path;

use cosim::{simulate, Algorithm, MemoryObserver, Options, SystemDescription, SystemStructure};

mod project_fmus;
use project_fmus::{fmu_dir, workspace};

fn load(ssd: &str, dir: &Path) -> SystemStructure {
    let description = SystemDescription::open(&workspace().join("systems").join(ssd)).unwrap();
    SystemStructure::load(&description, Some(dir), &[]).unwrap_or_else(|e| panic!("{e}"))
}

fn options(stop: f64, step: f64, algorithm: Algorithm, vars: &[&str]) -> Options {
    Options {
        start: 0.0,
        stop,
        step,
        algorithm,
        output_interval: Some(0.1),
        variables: vars.iter().map(|v| v.to_string()).collect(),
        fmu_logging: false,
    }
}

fn run(system: &SystemStructure, options: Options) -> (MemoryObserver, cosim::Summary) {
    let mut memory = MemoryObserver::default();
    let summary = simulate(system, None, options, &mut memory).unwrap_or_else(|e| panic!("{e}"));
    (memory, summary)
}

fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

#[test]
fn the_shipped_systems_pass_every_check() {
    let Some(dir) = fmu_dir() else { return };
    for ssd in ["thermoregulator.ssd", "thermoregulator-feedback.ssd"] {
        let system = load(ssd, &dir);
        assert!(system.warnings.is_empty(), "{ssd}: {:?}", system.warnings);
        assert_eq!(system.connections.len(), 4);
        let names: Vec<&str> = system.components.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["ambient", "regulator", "plant"]);
        assert_eq!(system.stop_time, Some(800.0));
    }
}

#[test]
fn the_ramp_runs_with_and_without_feedforward() {
    let Some(dir) = fmu_dir() else { return };
    let vars = [
        "ambient.T_amb",
        "plant.T",
        "regulator.u_ff",
        "regulator.V_out",
    ];
    let with = run(
        &load("thermoregulator.ssd", &dir),
        options(100.0, 0.001, Algorithm::Jacobi, &vars),
    )
    .0;
    let without = run(
        &load("thermoregulator-feedback.ssd", &dir),
        options(100.0, 0.001, Algorithm::Jacobi, &vars),
    )
    .0;
    for memory in [&with, &without] {
        assert_eq!(memory.times.len(), 1001);
        let t_amb = memory.column("ambient.T_amb").unwrap();
        // The ramp 0 -> 80 degC over 800 s, sampled every 0.1 s.
        for (t, v) in memory.times.iter().zip(&t_amb) {
            assert!((v - t / 10.0).abs() < 1e-9, "T_amb({t}) = {v}");
        }
        assert_eq!(memory.column("plant.T").unwrap()[0], 20.0);
    }
    // Without feedforward u_ff stays 0; with it, the ambient neurons drive it.
    assert!(without
        .column("regulator.u_ff")
        .unwrap()
        .iter()
        .all(|&u| u == 0.0));
    assert!(with
        .column("regulator.u_ff")
        .unwrap()
        .iter()
        .any(|&u| u.abs() > 0.01));
    assert_ne!(
        with.column("plant.T").unwrap(),
        without.column("plant.T").unwrap()
    );
}

#[test]
fn jacobi_and_gauss_seidel_differ_by_the_one_step_lag() {
    let Some(dir) = fmu_dir() else { return };
    let system = load("thermoregulator.ssd", &dir);
    let (jacobi, js) = run(
        &system,
        options(20.0, 0.001, Algorithm::Jacobi, &["plant.T"]),
    );
    let (gs, gss) = run(
        &system,
        options(20.0, 0.001, Algorithm::GaussSeidel, &["plant.T"]),
    );
    assert_eq!(js.order, ["ambient", "regulator", "plant"]);
    // ambient feeds both; regulator <-> plant is a loop, broken by declaration order: the
    // regulator steps first on T(t_n), the plant then on V_out(t_{n+1}).
    assert_eq!(gss.order, ["ambient", "regulator", "plant"]);
    let (a, b) = (
        jacobi.column("plant.T").unwrap(),
        gs.column("plant.T").unwrap(),
    );
    assert_ne!(
        a, b,
        "Gauss-Seidel removes one lag, so the runs must differ"
    );
    // Both lag by at most a step of 1 ms on a plant with time constant 1/alpha = 0.5 s: the
    // means over the last 10 s agree closely.
    let (ma, mb) = (mean(&a[100..]), mean(&b[100..]));
    assert!((ma - mb).abs() < 0.05, "{ma} vs {mb}");
}

#[test]
fn adaptive_stepping_rolls_back_all_three_fmus() {
    let Some(dir) = fmu_dir() else { return };
    let system = load("thermoregulator.ssd", &dir);
    let (fixed, _) = run(
        &system,
        options(20.0, 0.001, Algorithm::Jacobi, &["plant.T"]),
    );
    let (adaptive, summary) = run(
        &system,
        options(
            20.0,
            0.1,
            Algorithm::Adaptive { tolerance: 1e-3 },
            &["plant.T"],
        ),
    );
    // Rows land on the output grid (t0 + n*q with q = 0.1/2^16 here, t0 + n*0.001 there: the
    // same points up to the last bit of the product).
    assert_eq!(adaptive.times.len(), fixed.times.len());
    for (a, b) in adaptive.times.iter().zip(&fixed.times) {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
    assert!(summary.steps > 200, "at most 0.1 s per step over 20 s");
    assert!(summary.smallest_step < summary.largest_step);
    let (a, b) = (
        fixed.column("plant.T").unwrap(),
        adaptive.column("plant.T").unwrap(),
    );
    let (ma, mb) = (mean(&a[100..]), mean(&b[100..]));
    assert!(
        (ma - mb).abs() < 0.1,
        "{ma} vs {mb} ({} steps, {} rejected)",
        summary.steps,
        summary.rejected_steps
    );
}

#[test]
fn a_packed_ssp_holds_the_three_fmus_and_runs() {
    let Some(dir) = fmu_dir() else { return };
    let out = tempfile::tempdir().unwrap();
    let ssp = out.path().join("thermoregulator.ssp");
    cosim::pack_ssp(
        &workspace().join("systems/thermoregulator.ssd"),
        Some(&dir),
        &ssp,
    )
    .unwrap();
    let description = SystemDescription::open(&ssp).unwrap();
    let system = SystemStructure::load(&description, None, &[]).unwrap();
    let from_ssp = run(
        &system,
        options(1.0, 0.001, Algorithm::Jacobi, &["plant.T"]),
    )
    .0;
    let from_ssd = run(
        &load("thermoregulator.ssd", &dir),
        options(1.0, 0.001, Algorithm::Jacobi, &["plant.T"]),
    )
    .0;
    assert_eq!(from_ssp.rows, from_ssd.rows);
}

/// The plant swapped for one written in Python with pythonfmu, by editing only the system
/// file. Needs `THERMOREG_PYTHON`: a Python with pythonfmu installed (pythonfmu's binary runs
/// the Python that built it and must find libpython, preloaded here from that Python).
#[test]
fn a_pythonfmu_plant_replaces_the_rust_plant() {
    let Some(dir) = fmu_dir() else { return };
    let Some(python) = std::env::var_os("THERMOREG_PYTHON") else {
        eprintln!(
            "skipped: set THERMOREG_PYTHON to a Python with pythonfmu to run the pythonfmu plant"
        );
        return;
    };
    let work = tempfile::tempdir().unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/PyPlant.py");
    let status = std::process::Command::new(&python)
        .args(["-m", "pythonfmu", "build", "-f"])
        .arg(&script)
        .current_dir(work.path())
        .status()
        .unwrap();
    assert!(status.success(), "pythonfmu build failed");
    let out = std::process::Command::new(&python)
        .args(["-c", "import sysconfig, os; print(os.path.join(sysconfig.get_config_var('LIBDIR'), sysconfig.get_config_var('LDLIBRARY')))"])
        .output()
        .unwrap();
    let libpython = String::from_utf8(out.stdout).unwrap();
    cosim::preload_global(Path::new(libpython.trim())).unwrap();

    let text = std::fs::read_to_string(workspace().join("systems/thermoregulator.ssd")).unwrap();
    let edited = text.replace(
        "source=\"../target/fmu/ThermalPlant.fmu\"",
        "source=\"PyPlant.fmu\"",
    );
    let ssd = work.path().join("python-plant.ssd");
    std::fs::write(&ssd, edited).unwrap();
    let description = SystemDescription::open(&ssd).unwrap();
    let python_system =
        SystemStructure::load(&description, Some(&dir), &[]).unwrap_or_else(|e| panic!("{e}"));
    let vars = ["plant.T", "regulator.V_out"];
    let python_run = run(
        &python_system,
        options(5.0, 0.001, Algorithm::Jacobi, &vars),
    )
    .0;
    let rust_run = run(
        &load("thermoregulator.ssd", &dir),
        options(5.0, 0.001, Algorithm::Jacobi, &vars),
    )
    .0;
    for name in vars {
        let (a, b) = (
            python_run.column(name).unwrap(),
            rust_run.column(name).unwrap(),
        );
        let worst = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        // Same equation, same exact step formula; only rounding differs (exp in Python vs Rust).
        assert!(worst < 1e-9, "{name}: largest difference {worst}");
    }
}
