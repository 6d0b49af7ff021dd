//! `thermoreg cosim Model.fmu`: a single FMU runs as fmusim and fmpy run it, without a
//! system file. The project's ThermalPlant (from `$THERMOREG_FMU_DIR`, else `target/fmu`)
//! checks the options and names; the Reference FMUs' Stair (in `../shared/peers`, skipped
//! with a message where absent) checks an FMU that ends the simulation itself.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_thermoreg");
const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

fn plant() -> PathBuf {
    let dir = std::env::var_os("THERMOREG_FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(ROOT).join("target/fmu"));
    let fmu = dir.join("ThermalPlant.fmu");
    assert!(
        fmu.is_file(),
        "no FMUs in {}: run `cargo run --release -p fmu-build` or set THERMOREG_FMU_DIR",
        dir.display()
    );
    fmu
}

fn run(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .env_remove("THERMOREG_FMU_DIR")
        .current_dir(ROOT)
        .output()
        .unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// ThermalPlant alone: T' = -alpha (T - T_amb) + gain V_out, so with V_out = 0 and T_amb = 10
/// from the input file, T(1) = 10 + (T_start - 10) e^(-alpha). The plant's solver is exact
/// for a constant input (its closed form), so only rounding separates the two: 1e-12.
#[test]
fn a_single_fmu_takes_set_input_and_vars_by_variable_name() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.csv");
    std::fs::write(&input, "time,T_amb\n0,10\n1,10\n").unwrap();
    let fmu = plant();
    let output = run(&[
        "cosim",
        fmu.to_str().unwrap(),
        "--stop",
        "1",
        "--step",
        "0.001",
        "--set",
        "T_start=30",
        "--input",
        input.to_str().unwrap(),
        "--vars",
        "T,alpha",
        "--output-interval",
        "0.5",
        "-q",
    ]);
    assert!(output.status.success(), "{}", text(&output.stderr));
    let csv = text(&output.stdout);
    let lines: Vec<&str> = csv.lines().collect();
    // Columns named as fmpy names them: the variable alone.
    assert_eq!(lines[0], "time,T,alpha");
    assert_eq!(lines.len(), 4, "{csv}");
    assert_eq!(lines[1], "0.0,30.0,2.0");
    let last: Vec<f64> = lines[3].split(',').map(|v| v.parse().unwrap()).collect();
    let expected = 10.0 + 20.0 * (-2.0f64).exp();
    assert_eq!(last[0], 1.0);
    assert!(
        (last[1] - expected).abs() < 1e-12,
        "{} vs {expected}",
        last[1]
    );
}

/// Without options the DefaultExperiment decides (ThermalPlant: 0..20 s at 1 ms); the row at
/// the stop is there and its time is the DefaultExperiment's stopTime.
#[test]
fn the_default_experiment_gives_what_the_options_leave_out() {
    let fmu = plant();
    let output = run(&[
        "cosim",
        fmu.to_str().unwrap(),
        "--output-interval",
        "1",
        "-q",
    ]);
    assert!(output.status.success(), "{}", text(&output.stderr));
    let csv = text(&output.stdout);
    assert_eq!(csv.lines().next(), Some("time,T"));
    assert_eq!(csv.lines().count(), 22, "{csv}");
    assert!(csv.lines().last().unwrap().starts_with("20.0,"), "{csv}");
}

/// A start after the DefaultExperiment's stopTime is refused, and the message says where
/// that stop time came from (the FMU's modelDescription.xml), since the user did not give it.
#[test]
fn a_refused_time_from_the_default_experiment_names_the_file() {
    let fmu = plant();
    let output = run(&["cosim", fmu.to_str().unwrap(), "--start", "30", "-q"]);
    assert!(!output.status.success());
    let stderr = text(&output.stderr);
    assert!(
        stderr.contains("modelDescription.xml <DefaultExperiment> stopTime=\"20\""),
        "{stderr}"
    );
    assert!(stderr.contains("ThermalPlant.fmu"), "{stderr}");
    // Given on the command line, the same stop time is the user's: no file is named.
    let output = run(&[
        "cosim",
        fmu.to_str().unwrap(),
        "--start",
        "30",
        "--stop",
        "20",
    ]);
    let stderr = text(&output.stderr);
    assert!(
        !output.status.success() && !stderr.contains("DefaultExperiment"),
        "{stderr}"
    );
}

#[test]
fn options_that_need_a_system_are_refused_for_a_single_fmu() {
    let fmu = plant();
    let fmu = fmu.to_str().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.ssp");
    let e = text(&run(&["cosim", fmu, "--pack", out.to_str().unwrap()]).stderr);
    assert!(
        e.contains("is a single FMU; --pack packs a SystemStructure.ssd"),
        "{e}"
    );
    let e = text(&run(&["cosim", fmu, "--fmu-dir", "/tmp", "--stop", "1"]).stderr);
    assert!(
        e.contains("--fmu-dir tells where a system's FMUs are"),
        "{e}"
    );
    // A name that is no variable of the FMU gets the checker's suggestion.
    let e = text(&run(&["cosim", fmu, "--stop", "1", "--set", "T_strat=1"]).stderr);
    assert!(e.contains("did you mean 'T_start'?"), "{e}");
    // A system still needs its component in --set.
    let e = text(
        &run(&[
            "cosim",
            "systems/thermoregulator.ssd",
            "--step",
            "0.1",
            "--set",
            "K=1",
        ])
        .stderr,
    );
    assert!(e.contains("'K' is not COMPONENT.VARIABLE"), "{e}");
}

/// Stair ends the simulation at 9 s (fmi2Discard, then fmi2GetBooleanStatus(fmi2Terminated)
/// is true: FMI 2.0 section 4.2.3): exit status 0, every row kept, a note, no Discard advice.
#[test]
fn an_fmu_that_ends_the_simulation_ends_the_run_cleanly() {
    let candidates = [
        Path::new(ROOT).join("../shared/peers/reference-fmus-fmi2/Stair.fmu"),
        PathBuf::from("/work/shared/peers/reference-fmus-fmi2/Stair.fmu"),
    ];
    let Some(stair) = candidates.iter().find(|p| p.is_file()) else {
        eprintln!(
            "skipped: the Reference FMUs are absent ({})",
            candidates[0].display()
        );
        return;
    };
    // The adaptive algorithm, which would retry a discarded step shorter, ends there too.
    for algorithm in ["jacobi", "gauss-seidel", "adaptive"] {
        stair_ends_at_9_s(stair, algorithm);
    }
    // Through Model Exchange Stair says it with terminateSimulation at its time event: the
    // note names the call that said it.
    let output = run(&["cosim", stair.to_str().unwrap(), "--interface", "me"]);
    let stderr = text(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(
        stderr.contains("ended the simulation at t = ") && stderr.contains("(terminateSimulation)"),
        "{stderr}"
    );
}

fn stair_ends_at_9_s(stair: &Path, algorithm: &str) {
    let output = run(&["cosim", stair.to_str().unwrap(), "--algorithm", algorithm]);
    let stderr = text(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(
        stderr.contains("component 'Stair' ended the simulation at t = 9 s"),
        "{stderr}"
    );
    assert!(!stderr.contains("smaller --step"), "{stderr}");
    assert!(
        stderr.contains("(fmi2Discard with fmi2Terminated)"),
        "{stderr}"
    );
    let csv = text(&output.stdout);
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "time,counter");
    // Rows every 0.2 s from 0 to 9 s (its DefaultExperiment stepSize), the last one at 9 s.
    assert_eq!(lines.len(), 1 + 46, "{csv}");
    assert_eq!(lines.last(), Some(&"9.0,10"));
}

/// A copy of `fmu` in `dir` under the same file name, its modelDescription.xml changed by
/// `edit`.
fn edited_copy(fmu: &Path, dir: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    use std::io::{Read, Write};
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

/// ThermalPlant through Model Exchange, 1 s at 0.1 s: the CSV on standard output.
fn plant_through_model_exchange(fmu: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "cosim",
        fmu.to_str().unwrap(),
        "--stop",
        "1",
        "--step",
        "0.1",
        "--interface",
        "me",
    ];
    args.extend_from_slice(extra);
    run(&args)
}

#[test]
fn a_model_exchange_only_fmu_runs_with_interface_me_and_is_refused_without() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = plant();
    let me_only = edited_copy(&fmu, dir.path(), |xml| {
        let start = xml.find("<CoSimulation").unwrap();
        let end = start + xml[start..].find("/>").unwrap() + 2;
        format!("{}{}", &xml[..start], &xml[end..])
    });
    let refused = run(&[
        "cosim",
        me_only.to_str().unwrap(),
        "--stop",
        "1",
        "--step",
        "0.1",
    ]);
    assert!(!refused.status.success());
    let e = text(&refused.stderr);
    assert!(
        e.contains("ThermalPlant.fmu")
            && e.contains("no <CoSimulation>")
            && e.contains("--interface me"),
        "{e}"
    );
    let alone = plant_through_model_exchange(&me_only, &[]);
    assert!(alone.status.success(), "{}", text(&alone.stderr));
    let both = plant_through_model_exchange(&fmu, &[]);
    assert!(both.status.success(), "{}", text(&both.stderr));
    // The same binary through the same interface: the same bits.
    assert_eq!(text(&alone.stdout), text(&both.stdout));
    assert_eq!(text(&alone.stdout).lines().count(), 12);
}

#[test]
fn lenient_runs_an_fmu_that_breaks_a_model_exchange_rule() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = plant();
    // der(T) names the fixed parameter T_start (index 6) as its state.
    let broken = edited_copy(&fmu, dir.path(), |xml| {
        xml.replace(r#"derivative="3""#, r#"derivative="6""#)
    });
    let refused = plant_through_model_exchange(&broken, &[]);
    assert!(!refused.status.success());
    let e = text(&refused.stderr);
    assert!(
        e.contains("ThermalPlant.fmu: modelDescription.xml:")
            && e.contains("\"der(T)\" is the derivative of \"T_start\"")
            && e.contains("--lenient"),
        "{e}"
    );
    let lenient = plant_through_model_exchange(&broken, &["--lenient"]);
    assert!(lenient.status.success(), "{}", text(&lenient.stderr));
    let warning = text(&lenient.stderr);
    assert!(
        warning.contains("\"der(T)\" is the derivative of \"T_start\"")
            && warning.contains("--lenient"),
        "{warning}"
    );
    // The state vector is still the one entry of <Derivatives>: the intact FMU's run.
    let intact = plant_through_model_exchange(&fmu, &[]);
    assert_eq!(text(&lenient.stdout), text(&intact.stdout));
}
