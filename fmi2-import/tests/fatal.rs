//! FMI 2.0 section 2.1.3 (fmi2Fatal): "the model computations are irreparably corrupted for
//! all FMU instances", and no function of the FMU may be called any more, fmi2FreeInstance
//! included. The tiny FMU (tests/support/tiny.c) logs every call it gets after its fmi2Fatal
//! and, built with FREE_LOG, writes each fmi2FreeInstance to a file, which outlives the
//! instance's own log.

mod support;

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use fmi2_import::{Fmu, FmuError, Instance, StepOutcome};
use support::tiny_fmu;

/// The records of the `log` crate with target "fmu", as the import layer writes them: where
/// an fmi2Warning of a call is reported.
static RECORDS: Mutex<Vec<String>> = Mutex::new(Vec::new());

struct Capture;

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        if record.target() == "fmu" {
            let line = format!("{} {}", record.level(), record.args());
            RECORDS.lock().unwrap().push(line);
        }
    }
    fn flush(&self) {}
}

fn capture_logs() {
    // Once per test binary; a second call fails and changes nothing.
    let _ = log::set_logger(&Capture);
    log::set_max_level(log::LevelFilter::Trace);
}

/// The tiny FMU built with `defines` and FREE_LOG into `dir/free.log` (returned second).
fn fmu_logging_frees(dir: &Path, defines: &[&str]) -> (PathBuf, PathBuf) {
    let free_log = dir.join("free.log");
    let free_define = format!("FREE_LOG=\"{}\"", free_log.display());
    let mut all = defines.to_vec();
    all.push(&free_define);
    (tiny_fmu(dir, "Tiny", "Tiny", &all, true), free_log)
}

fn frees(free_log: &Path) -> Vec<String> {
    std::fs::read_to_string(free_log)
        .unwrap_or_default()
        .lines()
        .map(String::from)
        .collect()
}

/// An instance initialized with fail_at = 0.5: its second step of 0.5 s is fatal with
/// FATAL_AT_FAIL.
fn initialized(fmu: &Fmu, name: &str) -> Instance {
    let mut tiny = fmu.instantiate(name, false).unwrap();
    tiny.setup_experiment(None, 0.0, None).unwrap();
    tiny.enter_initialization_mode().unwrap();
    tiny.set_real(&[5], &[0.5]).unwrap(); // fail_at
    tiny.exit_initialization_mode().unwrap();
    tiny
}

fn assert_refused(e: FmuError, function: &str) {
    assert_eq!(e.function, function);
    assert_eq!(e.status, None, "{e}");
    assert!(
        e.to_string()
            .contains("the FMU returned fmi2Fatal before; it may not be called again"),
        "{e}"
    );
}

fn assert_not_called_after_fatal(tiny: &Instance) {
    let log = tiny.last_log();
    assert!(
        !log.iter()
            .any(|line| line.contains("called after fmi2Fatal")),
        "{log:?}"
    );
}

/// After fmi2Fatal neither a saved state is taken (fmi2GetFMUstate) nor, when the instance
/// is dropped, its states and itself freed (fmi2FreeFMUstate, fmi2FreeInstance); an instance
/// dropped without a fatal is freed, so the file does record frees.
#[test]
fn after_fmi2_fatal_neither_states_nor_the_instance_are_freed() {
    let dir = tempfile::tempdir().unwrap();
    let (path, free_log) = fmu_logging_frees(dir.path(), &["FATAL_AT_FAIL"]);
    let fmu = Fmu::open(&path).unwrap();
    drop(initialized(&fmu, "healthy"));
    assert_eq!(frees(&free_log), ["fmi2FreeInstance healthy"]);

    let mut tiny = initialized(&fmu, "doomed");
    // A saved state, which Drop would free with fmi2FreeFMUstate.
    tiny.get_fmu_state().unwrap();
    assert_eq!(
        tiny.do_step(0.0, 0.5, true).unwrap(),
        StepOutcome::Completed
    );
    let e = tiny.do_step(0.5, 0.5, true).unwrap_err();
    assert_eq!(e.status, Some(fmi2::fmi2Status::fmi2Fatal));
    assert_refused(tiny.get_fmu_state().unwrap_err(), "fmi2GetFMUstate");
    assert_not_called_after_fatal(&tiny);
    drop(tiny);
    assert_eq!(frees(&free_log), ["fmi2FreeInstance healthy"]);
}

/// The fatal flag is the FMU's, not the instance's: after one instance's fmi2Fatal, a second
/// instance of the same `Fmu` is refused on every call off the stepping path, is not freed,
/// and no new instance is made.
#[test]
fn after_fmi2_fatal_of_one_instance_no_other_instance_is_called() {
    let dir = tempfile::tempdir().unwrap();
    let (path, free_log) = fmu_logging_frees(dir.path(), &["FATAL_AT_FAIL"]);
    let fmu = Fmu::open(&path).unwrap();
    let mut doomed = initialized(&fmu, "doomed");
    let mut sibling = initialized(&fmu, "sibling");
    let state = sibling.get_fmu_state().unwrap();
    doomed.do_step(0.0, 0.5, true).unwrap();
    let e = doomed.do_step(0.5, 0.5, true).unwrap_err();
    assert_eq!(e.status, Some(fmi2::fmi2Status::fmi2Fatal));

    assert_refused(sibling.set_fmu_state(state).unwrap_err(), "fmi2SetFMUstate");
    assert_refused(sibling.get_fmu_state().unwrap_err(), "fmi2GetFMUstate");
    assert_refused(sibling.terminate().unwrap_err(), "fmi2Terminate");
    // The refusal also put in the stepping path's stubs: its get, set and step stop too.
    let mut x = [0.0];
    assert_refused(sibling.get_real(&[0], &mut x).unwrap_err(), "fmi2GetReal");
    assert_refused(sibling.do_step(0.0, 0.5, true).unwrap_err(), "fmi2DoStep");
    assert_refused(
        sibling.last_successful_time().unwrap_err(),
        "fmi2GetRealStatus",
    );
    assert_refused(sibling.terminated().unwrap_err(), "fmi2GetBooleanStatus");
    let Err(e) = fmu.instantiate("late", false) else {
        panic!("instantiated after fmi2Fatal");
    };
    assert!(e.to_string().contains("returned fmi2Fatal before"), "{e}");
    assert_not_called_after_fatal(&sibling);
    drop(sibling);
    drop(doomed);
    assert_eq!(frees(&free_log), Vec::<String>::new());
}

/// fmi2GetBooleanStatus and fmi2GetRealStatus map their status as every call does: fmi2Fatal
/// is the query's error (so that a master reports it, not the discard), refuses every later
/// call (here the fmi2SetFMUstate the adaptive algorithm makes after a discard) and frees
/// nothing.
#[test]
fn a_fatal_status_query_refuses_every_later_call() {
    let dir = tempfile::tempdir().unwrap();
    let (path, free_log) = fmu_logging_frees(dir.path(), &["STATUS_ANSWER=fmi2Fatal"]);
    for query in ["fmi2GetBooleanStatus", "fmi2GetRealStatus"] {
        // A binary of its own for each query (another Fmu::open): the flag of one does not
        // reach the other.
        let fmu = Fmu::open(&path).unwrap();
        let mut tiny = initialized(&fmu, query);
        let state = tiny.get_fmu_state().unwrap();
        tiny.do_step(0.0, 0.25, true).unwrap();
        let fatal = if query == "fmi2GetBooleanStatus" {
            tiny.terminated().unwrap_err()
        } else {
            tiny.last_successful_time().unwrap_err()
        };
        assert_eq!(fatal.status, Some(fmi2::fmi2Status::fmi2Fatal), "{fatal}");
        assert_refused(tiny.set_fmu_state(state).unwrap_err(), "fmi2SetFMUstate");
        assert_refused(
            tiny.last_successful_time().unwrap_err(),
            "fmi2GetRealStatus",
        );
        assert_refused(tiny.terminated().unwrap_err(), "fmi2GetBooleanStatus");
        assert_not_called_after_fatal(&tiny);
        let log = tiny.last_log();
        assert!(
            log.iter()
                .any(|l| l.contains(&format!("{query} answers with status 4"))),
            "{log:?}"
        );
    }
    assert_eq!(frees(&free_log), Vec::<String>::new());
}

/// fmi2Warning of a status query: the answer is used and the warning logged (FMI 2.0 section
/// 2.1.3: fmi2Warning means the call did its work).
#[test]
fn a_warning_of_a_status_query_is_logged_and_its_answer_used() {
    capture_logs();
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = fmu_logging_frees(dir.path(), &["STATUS_ANSWER=fmi2Warning"]);
    let fmu = Fmu::open(&path).unwrap();
    let mut tiny = initialized(&fmu, "warned");
    tiny.do_step(0.0, 0.25, true).unwrap();
    assert_eq!(tiny.terminated().unwrap(), Some(true));
    assert_eq!(tiny.last_successful_time().unwrap(), Some(0.25));
    let records = RECORDS.lock().unwrap();
    for function in ["fmi2GetBooleanStatus", "fmi2GetRealStatus"] {
        let warning = format!("WARN [warned] {function} returned fmi2Warning");
        assert!(records.contains(&warning), "{records:?}");
    }
}
