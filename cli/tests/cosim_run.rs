//! `thermoreg cosim` as a process: a crashing FMU, signals, absurd runs, the CSV it writes.
//! The project's FMUs come from `$THERMOREG_FMU_DIR`
//! (else `target/fmu`: `cargo run --release -p fmu-build`); the tiny C FMU of fmi2-import's
//! test support is compiled here.

#[path = "../../fmi2-import/tests/support/mod.rs"]
mod support;

use std::io::Read;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_thermoreg");
const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

fn fmu_dir() -> PathBuf {
    let dir = std::env::var_os("THERMOREG_FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(ROOT).join("target/fmu"));
    assert!(
        dir.join("ThermalPlant.fmu").is_file(),
        "no FMUs in {}: run `cargo run --release -p fmu-build` or set THERMOREG_FMU_DIR",
        dir.display()
    );
    dir
}

fn thermoreg(args: &[&str], tmp: &Path) -> Command {
    let mut command = Command::new(BIN);
    command
        .args(args)
        .env("THERMOREG_FMU_DIR", fmu_dir())
        .env("TMPDIR", tmp)
        .current_dir(ROOT);
    command
}

fn run(args: &[&str], tmp: &Path) -> Output {
    thermoreg(args, tmp).output().unwrap()
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// A system of one tiny C FMU (x' = u with u = 1 from its start value), `fail_at` set.
fn tiny_system(dir: &Path, defines: &[&str], fail_at: f64) -> PathBuf {
    support::tiny_fmu(dir, "Tiny", "Tiny", defines, false);
    let ssd = dir.join("tiny.ssd");
    std::fs::write(
        &ssd,
        format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="tiny">
  <ssd:System name="tiny">
    <ssd:Elements>
      <ssd:Component name="tiny" type="application/x-fmu-sharedlibrary" source="Tiny.fmu">
        <ssd:Connectors><ssd:Connector name="x" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
          <ssv:Parameter name="u"><ssv:Real value="1"/></ssv:Parameter>
          <ssv:Parameter name="fail_at"><ssv:Real value="{fail_at}"/></ssv:Parameter>
        </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>
</ssd:SystemStructureDescription>
"#
        ),
    )
    .unwrap();
    ssd
}

fn extraction_dirs(tmp: &Path) -> Vec<String> {
    std::fs::read_dir(tmp)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("fmi2-import-"))
        .collect()
}

/// An FMU that segfaults mid-run. Its steps take 2 ms, so each row is written out
/// as it is recorded (docs/master.md, "Output"): every row up to the crash is in the file.
#[test]
fn rows_up_to_a_segfault_are_in_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let ssd = tiny_system(dir.path(), &["CRASH_AT_FAIL", "STEP_SLEEP_US=2000"], 0.5);
    let csv = dir.path().join("out.csv");
    let out = run(
        &[
            "cosim",
            ssd.to_str().unwrap(),
            "--stop",
            "1",
            "--step",
            "0.01",
            "--vars",
            "tiny.x,tiny.n",
            "-o",
            csv.to_str().unwrap(),
            "--fmu-dir",
            dir.path().to_str().unwrap(),
        ],
        dir.path(),
    );
    assert_eq!(out.status.signal(), Some(11), "{}", stderr(&out));
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    // The header and the rows at t = 0, 0.01, ..., 0.5 (the step from 0.5 crashed).
    assert_eq!(lines.len(), 52, "{text}");
    assert_eq!(lines[0], "time,tiny.x,tiny.n");
    // Time on the grid, n an integer (x is a sum of steps: float noise is its own).
    let fields = |i: usize| -> (String, String) {
        let f: Vec<&str> = lines[i].split(',').collect();
        (f[0].to_string(), f[2].to_string())
    };
    assert_eq!(fields(8), ("0.07".into(), "7".into()), "{}", lines[8]);
    assert_eq!(fields(51), ("0.5".into(), "50".into()), "{}", lines[51]);
    assert!(text.ends_with('\n'));
}

/// Fast steps: rows are written out at least every 50 ms of wall time. Each step
/// sleeps 50 us, so at most 50 ms / 50 us = 1000 rows are recorded in any 50 ms: a crash
/// after 10000 rows finds all but at most the last 1001 on disk (a 64 KiB buffer alone
/// would hold some 2200 of these rows back).
#[test]
fn rows_of_a_fast_run_reach_the_disk_every_50_ms() {
    let dir = tempfile::tempdir().unwrap();
    let ssd = tiny_system(dir.path(), &["CRASH_AT_FAIL", "STEP_SLEEP_US=50"], 10.0);
    let csv = dir.path().join("out.csv");
    let out = run(
        &[
            "cosim",
            ssd.to_str().unwrap(),
            "--stop",
            "100",
            "--step",
            "0.001",
            "--vars",
            "tiny.x",
            "-o",
            csv.to_str().unwrap(),
            "--fmu-dir",
            dir.path().to_str().unwrap(),
        ],
        dir.path(),
    );
    assert_eq!(out.status.signal(), Some(11), "{}", stderr(&out));
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows = text.lines().count() - 1;
    // Rows t = 0 .. 10 were recorded (the step from t = 10 crashed).
    assert!(
        (10001 - 1001..=10002).contains(&rows),
        "{rows} rows in the file"
    );
    assert!(text.ends_with('\n'), "whole lines only");
}

/// SIGINT ends the run after the current step: the CSV is complete up to there,
/// the FMUs' directories are removed, the summary says where the run stopped, status 130.
#[test]
fn sigint_ends_the_run_with_a_summary_and_status_130() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("ramp.csv");
    let mut child = thermoreg(
        &[
            "cosim",
            "systems/thermoregulator.ssd",
            "--step",
            "1e-4",
            "--output-interval",
            "0.01",
            "-o",
            csv.to_str().unwrap(),
        ],
        dir.path(),
    )
    .stderr(Stdio::piped())
    .spawn()
    .unwrap();
    // Wait for the first rows (the FMUs are loaded and stepping).
    let deadline = Instant::now() + Duration::from_secs(60);
    while std::fs::metadata(&csv).map_or(0, |m| m.len()) < 2000 {
        assert!(Instant::now() < deadline, "no rows after 60 s");
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(extraction_dirs(dir.path()).len(), 3, "three FMUs extracted");
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert_eq!(status.code(), Some(130), "{err}");
    let line = err
        .lines()
        .find(|l| l.starts_with("thermoreg: interrupted at t = "))
        .unwrap_or_else(|| panic!("no interruption line in {err}"));
    let (t, rest) = line["thermoreg: interrupted at t = ".len()..]
        .split_once(" s, ")
        .unwrap();
    let t: f64 = t.parse().unwrap();
    let rows: usize = rest.split_once(' ').unwrap().0.parse().unwrap();
    assert!(
        rest.ends_with(&format!("rows in {}", csv.display())),
        "{line}"
    );
    assert!(t > 0.0 && t < 800.0, "{line}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), rows + 1, "{line}");
    assert!(text.ends_with('\n'));
    let last: f64 = text
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        last <= t && t - last < 0.01 + 1e-9,
        "last row {last}, stopped at {t}"
    );
    assert!(
        extraction_dirs(dir.path()).is_empty(),
        "{:?}",
        extraction_dirs(dir.path())
    );
}

/// The directories a killed run left behind are removed by the next run.
#[test]
fn a_killed_runs_directories_are_removed_by_the_next_run() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = thermoreg(
        &[
            "cosim",
            "systems/thermoregulator.ssd",
            "--step",
            "1e-4",
            "-o",
            "/dev/null",
        ],
        dir.path(),
    )
    .stderr(Stdio::null())
    .spawn()
    .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    while extraction_dirs(dir.path()).len() < 3 {
        assert!(Instant::now() < deadline, "no extraction after 60 s");
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(200));
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(extraction_dirs(dir.path()).len(), 3, "SIGKILL leaves them");
    let out = run(
        &[
            "cosim",
            "systems/thermoregulator.ssd",
            "--step",
            "0.1",
            "--stop",
            "1",
            "-q",
            "-o",
            "/dev/null",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        extraction_dirs(dir.path()).is_empty(),
        "{:?}",
        extraction_dirs(dir.path())
    );
}

fn error_of(args: &[&str]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let out = run(args, dir.path());
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(err.starts_with("thermoreg: error: "), "{err}");
    err
}

/// Runs that cannot be meant are refused before they write anything.
#[test]
fn absurd_runs_are_refused() {
    let e = error_of(&[
        "cosim",
        "systems/thermoregulator.ssd",
        "--step",
        "1e-9",
        "--stop",
        "1",
    ]);
    assert!(e.contains("1000000001 output rows"), "{e}");
    assert!(
        e.contains("--output-interval") && e.contains("--force"),
        "{e}"
    );
    assert!(e.contains("GB"), "{e}");
    let e = error_of(&["cosim", "systems/thermoregulator.ssd", "--step", "1e20"]);
    assert!(e.contains("the step 1e20 s is longer than the run"), "{e}");
    assert!(e.contains("systems/thermoregulator.ssd"), "{e}");
    let e = error_of(&[
        "cosim",
        "systems/thermoregulator.ssd",
        "--step",
        "0.1",
        "--fmu-dir",
        "/nonexistent/fmus",
    ]);
    assert!(e.contains("/nonexistent/fmus: the FMU folder"), "{e}");
}

/// A top-level input left unfed says which start value it runs on; fed from the example CSV
/// it says nothing of the kind.
#[test]
fn an_unfed_system_input_names_its_start_value() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("day.csv");
    let base = [
        "cosim",
        "systems/thermoregulator-day.ssd",
        "--step",
        "0.01",
        "--stop",
        "1",
        "-o",
        csv.to_str().unwrap(),
    ];
    let unfed = run(&base, tmp.path());
    assert!(unfed.status.success(), "{}", stderr(&unfed));
    let e = stderr(&unfed);
    assert!(
        e.contains("system input 'T_amb' has no column in the input file")
            && e.contains("keeps its start value"),
        "{e}"
    );
    let mut fed = base.to_vec();
    fed.extend(["--input", "systems/ambient-day.csv"]);
    let fed = run(&fed, tmp.path());
    assert!(fed.status.success(), "{}", stderr(&fed));
    assert!(
        !stderr(&fed).contains("keeps its start value"),
        "{}",
        stderr(&fed)
    );
}

/// Numbers in messages print in their shortest form.
#[test]
fn numbers_in_messages_are_short() {
    let e = error_of(&["cosim", "systems/thermoregulator.ssd", "--step", "5e-324"]);
    assert!(
        e.contains("a step of 5e-324 s") && !e.contains("inf steps"),
        "{e}"
    );
    let e = error_of(&[
        "cosim",
        "systems/thermoregulator.ssd",
        "--step",
        "1",
        "--stop",
        "1e300",
    ]);
    assert!(e.contains("1e300") && !e.contains("000000000000"), "{e}");
}

/// One prefix for clap's errors and the program's; --pack refuses what it would
/// drop; --tolerance belongs to the adaptive algorithm; --vars reports every problem.
#[test]
fn command_line_mistakes_get_one_clear_message() {
    let e = error_of(&["cosim", "--no-such-option"]);
    assert!(
        e.starts_with("thermoreg: error: unexpected argument"),
        "{e}"
    );
    let e = error_of(&[
        "cosim",
        "systems/thermoregulator.ssd",
        "--pack",
        "x.ssp",
        "--set",
        "regulator.K=1",
        "--step",
        "0.1",
    ]);
    assert!(e.contains("--set, --step would be lost"), "{e}");
    let e = error_of(&["cosim", "systems/thermoregulator.ssp", "--pack", "x.ssp"]);
    assert!(e.contains("is already an .ssp archive"), "{e}");
    let e = error_of(&[
        "cosim",
        "systems/thermoregulator.ssd",
        "--step",
        "0.1",
        "--tolerance",
        "1e-3",
    ]);
    assert!(
        e.contains("--tolerance is the error tolerance of --algorithm adaptive"),
        "{e}"
    );
    let e = error_of(&[
        "cosim",
        "systems/thermoregulator.ssd",
        "--step",
        "0.1",
        "--vars",
        "plant.T, regulator.Kff,plant.T,plant.Tx",
    ]);
    assert!(
        e.contains("'regulator.Kff'") && e.contains("(did you mean 'K'?)"),
        "{e}"
    );
    assert!(e.contains("'plant.T' is given more than once"), "{e}");
    assert!(e.contains("'plant.Tx'"), "{e}");
}

/// `| head` closes the pipe; the master ends quietly with status 0.
#[test]
fn a_closed_pipe_ends_quietly() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = thermoreg(
        &["cosim", "systems/thermoregulator.ssd", "--step", "1e-3"],
        dir.path(),
    )
    .stdout(Stdio::piped())
    .stderr(Stdio::piped())
    .spawn()
    .unwrap();
    let mut stdout = child.stdout.take().unwrap();
    let mut first = [0u8; 100];
    stdout.read_exact(&mut first).unwrap();
    drop(stdout);
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(out.stderr.is_empty(), "{}", stderr(&out));
}

/// `reproduce --out FILE` and `paper` away from the repository say what is wrong
/// before any work.
#[test]
fn study_commands_name_a_wrong_out_or_systems_folder() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("results.txt");
    std::fs::write(&file, "x").unwrap();
    let e = error_of(&["reproduce", "--out", file.to_str().unwrap()]);
    assert!(e.contains("is a file; --out takes a directory"), "{e}");
    let out = dir.path().join("out");
    let e = error_of(&[
        "paper",
        "--out",
        out.to_str().unwrap(),
        "--systems",
        dir.path().to_str().unwrap(),
    ]);
    assert!(
        e.contains("holds no thermoregulator.ssd") && e.contains("--systems"),
        "{e}"
    );
}

/// A second signal ends the process at once, without waiting for the step. Each
/// step of this FMU takes 3 s: the first SIGINT waits for it, the second does not.
#[test]
fn a_second_sigint_exits_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let ssd = tiny_system(dir.path(), &["STEP_SLEEP_US=3000000"], 1e300);
    let mut child = thermoreg(
        &[
            "cosim",
            ssd.to_str().unwrap(),
            "--stop",
            "100",
            "--step",
            "1",
            "-o",
            dir.path().join("out.csv").to_str().unwrap(),
            "--fmu-dir",
            dir.path().to_str().unwrap(),
        ],
        dir.path(),
    )
    .stderr(Stdio::piped())
    .spawn()
    .unwrap();
    let deadline = Instant::now() + Duration::from_secs(30);
    while extraction_dirs(dir.path()).is_empty() {
        assert!(Instant::now() < deadline);
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(300));
    let pid = child.id().to_string();
    let signal = || {
        assert!(Command::new("kill")
            .args(["-INT", &pid])
            .status()
            .unwrap()
            .success());
    };
    signal();
    std::thread::sleep(Duration::from_millis(100));
    let second = Instant::now();
    signal();
    let status = child.wait().unwrap();
    let waited = second.elapsed();
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert_eq!(status.code(), Some(130), "{err}");
    assert!(waited < Duration::from_millis(1500), "{waited:?}");
    assert!(!err.contains("interrupted at"), "{err}");
}

/// An fmi2GetReal that fails after the step to t = 1 is reported at t = 1, not at
/// the start of that step; the FMU's log line appears once.
#[test]
fn a_failing_get_after_a_step_is_reported_at_its_end() {
    let dir = tempfile::tempdir().unwrap();
    let ssd = tiny_system(dir.path(), &["GET_REAL_FAILS_FROM=0.95"], 1e300);
    let out = run(
        &[
            "cosim",
            ssd.to_str().unwrap(),
            "--stop",
            "2",
            "--step",
            "0.1",
            "-o",
            dir.path().join("out.csv").to_str().unwrap(),
            "--fmu-dir",
            dir.path().to_str().unwrap(),
        ],
        dir.path(),
    );
    let err = stderr(&out);
    assert!(
        err.starts_with("thermoreg: error: at t = 1 s, component 'tiny' failed"),
        "{err}"
    );
    assert!(err.contains("fmi2GetReal returned fmi2Error"), "{err}");
    assert_eq!(
        err.matches("fmi2GetReal fails on purpose").count(),
        1,
        "{err}"
    );
    assert!(
        err.contains("(10 output rows up to the failure were written)"),
        "{err}"
    );
}

/// A failure at initialization prints the FMU's log line once and claims no rows
/// (no output file was created).
#[test]
fn a_failure_at_initialization_claims_no_rows() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    let out = run(
        &[
            "cosim",
            "systems/thermoregulator.ssd",
            "--step",
            "0.1",
            "--set",
            "regulator.R5=-1",
            "-o",
            csv.to_str().unwrap(),
        ],
        dir.path(),
    );
    let err = stderr(&out);
    assert!(
        err.starts_with("thermoreg: error: at t = 0 s, component 'regulator'"),
        "{err}"
    );
    assert!(
        err.contains("fmi2ExitInitializationMode returned fmi2Error"),
        "{err}"
    );
    assert_eq!(err.matches("invalid parameter `R5`").count(), 1, "{err}");
    assert!(!err.contains("rows"), "{err}");
    assert!(!csv.exists());
}

/// `--units` adds a second header line with the units.
#[test]
fn units_header_behind_an_option() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("units.csv");
    let args = [
        "cosim",
        "systems/thermoregulator.ssd",
        "--step",
        "0.1",
        "--stop",
        "1",
        "--vars",
        "plant.T,regulator.spikes1",
        "-q",
        "-o",
        csv.to_str().unwrap(),
    ];
    let out = run(&[&args[..], &["--units"]].concat(), dir.path());
    assert!(out.status.success(), "{}", stderr(&out));
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "time,plant.T,regulator.spikes1");
    assert_eq!(lines[1], "s,degC,");
    assert_eq!(lines.len(), 13);
    assert!(run(&args, dir.path()).status.success());
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(
        text.lines().nth(1).unwrap().starts_with("0.0,20.0,0"),
        "{text}"
    );
}
