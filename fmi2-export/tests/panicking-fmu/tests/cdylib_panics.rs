//! A panic inside a real FMU binary: the `cdylib` of this crate, loaded with dlopen through
//! `fmi2-import` (the master's own importer), with its own copy of the standard library, where
//! the glue's panic hook is quiet about every panic and the calls keep no thread-local depth
//! (module documentation of `fmi2_export::ffi`). The unit and integration tests of
//! fmi2-export link its rlib, which shares the standard library with the test program: this
//! is the only test of the other case.
//!
//! The scenario runs in a child process (this test binary run again with [`CHILD`] set), whose
//! stderr is the one a panic hook prints to. For each panic (fmi2DoStep and fmi2SetReal with a
//! `String` payload, the quick path of fmi2GetReal and fmi2GetDerivatives with a `&str`) the
//! child checks that the call returns fmi2Fatal and that the instance's logger received, in
//! category logStatusFatal, the function, the panic's message and its location in the source.
//! Other instances of the same binary in the same process go on working, before, between and
//! after the panics. Last the child itself panics, outside any FMU call; the parent checks
//! that this panic, and only it, reached stderr: the host's hook is still the host's.
#![cfg(target_os = "linux")]

use std::path::{Path, PathBuf};
use std::process::Command;

use fmi2_export::fmi2::fmi2Status;
use fmi2_import::{Fmu, FmuError, Instance};
use panicking_fmu::{
    vr, Panicking, PANIC_IN_DERIVATIVES, PANIC_IN_GETTER, PANIC_IN_STEP, SOURCE_FILE, U_PANICS_AT,
};

/// Set in the child process that [`no_panic_of_the_fmu_reaches_stderr`] starts.
const CHILD: &str = "PANICKING_FMU_CHILD";
/// The host's own panic, outside any FMU call.
const HOST_PANIC: &str = "the host panicked after the FMU was loaded";
/// Printed by the child when every check of the scenario passed.
const CHILD_DONE: &str = "PANICKING_FMU_CHILD_DONE";

/// The cdylib cargo built with this test: `lib<name>.so` in the directory of the test binary
/// (`target/<profile>/deps`), or the one above it (where cargo copies it too).
fn cdylib() -> PathBuf {
    let exe = std::env::current_exe().expect("the path of the test binary");
    let name = format!(
        "{}panicking_fmu{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    );
    let deps = exe.parent().expect("the directory of the test binary");
    let found = [Some(deps), deps.parent()]
        .into_iter()
        .flatten()
        .map(|dir| dir.join(&name))
        .find(|p| p.is_file())
        .unwrap_or_else(|| {
            panic!(
                "{name} is neither in {} nor above it (cargo builds it with this test: \
                 crate-type cdylib)",
                deps.display()
            )
        });
    found
}

/// An extracted FMU in `dir`: the model description of the crate's table (the GUID the
/// binary checks at fmi2Instantiate comes from the same table) and the cdylib as its binary.
fn write_fmu(dir: &Path) {
    let xml = fmi2_export::description::model_description::<Panicking>()
        .expect("the model description of Panicking");
    std::fs::write(dir.join("modelDescription.xml"), xml).expect("write modelDescription.xml");
    let binaries = dir.join("binaries/linux64");
    std::fs::create_dir_all(&binaries).expect("create binaries/linux64");
    std::fs::copy(cdylib(), binaries.join("Panicking.so")).expect("copy the cdylib");
}

/// The 1-based line of the source file of the FMU that holds `text` (once).
fn line_of(text: &str) -> usize {
    let source = include_str!("../src/lib.rs");
    let lines: Vec<usize> = source
        .lines()
        .enumerate()
        .filter(|(_, l)| l.contains(text))
        .map(|(i, _)| i + 1)
        .collect();
    assert_eq!(lines.len(), 1, "`{text}` in src/lib.rs: lines {lines:?}");
    lines[0]
}

/// `e` is fmi2Fatal from `function`, and the instance's last log line is the glue's report of
/// the panic: status fmi2Fatal, category logStatusFatal, the function, the message (`message`
/// formatted, `written` the text of the `panic!` in the source) and where it happened.
fn assert_panic_report(e: &FmuError, function: &str, message: &str, written: &str) {
    assert_eq!(e.status, Some(fmi2Status::fmi2Fatal), "{e:?}");
    assert_eq!(e.function, function, "{e:?}");
    let expected = format!(
        "[fmi2Fatal] logStatusFatal: {function}: internal error (panic): {message} (at {SOURCE_FILE}:{}:",
        line_of(written)
    );
    let last = e.last_log.last().expect("a log line");
    assert!(
        last.starts_with(&expected) && last.ends_with(')'),
        "logged:\n{last}\nexpected it to start with:\n{expected}"
    );
    // Exactly one report of the panic (no second one from a nested guard).
    let reports = e.last_log.iter().filter(|l| l.contains("(panic)")).count();
    assert_eq!(reports, 1, "{:?}", e.last_log);
}

/// A Co-Simulation instance in stepComplete at t = 0, logging off.
fn stepping(fmu: &Fmu, name: &str) -> Instance {
    let mut s = fmu.instantiate(name, false).expect("instantiate");
    s.setup_experiment(None, 0.0, None).expect("setup");
    s.enter_initialization_mode().expect("enter initialization");
    s.exit_initialization_mode().expect("exit initialization");
    s
}

fn get(s: &mut Instance, vr: u32) -> f64 {
    let mut value = [f64::NAN];
    s.get_real(&[vr], &mut value).expect("fmi2GetReal");
    value[0]
}

/// The exact step of x' = u - x (the model's own closed form, computed here independently
/// with the same operations, so equal to the last bit).
fn exact_step(x: f64, u: f64, h: f64) -> f64 {
    u + (x - u) * (-h).exp()
}

/// The scenario of the child process (a no-op when run as an ordinary test).
#[test]
fn child_scenario() {
    if std::env::var_os(CHILD).is_none() {
        return;
    }
    let dir = tempfile::tempdir().expect("a temporary directory");
    write_fmu(dir.path());
    // Each instance through an `Fmu` of its own: after fmi2Fatal the importer calls no
    // instance of that `Fmu` again (FMI 2.0 section 2.1.3), while this test checks what the
    // FMU itself keeps for its other instances. The one library is loaded once per process,
    // so the instances share its code and globals all the same.
    let fmu = || Fmu::from_directory(dir.path()).expect("load the FMU");

    // An instance that never panics, stepped before, between and after the others' panics.
    let mut calm = stepping(&fmu(), "calm");
    let (mut x, u) = (1.0, 2.0);
    calm.set_real(&[vr::U], &[u]).expect("set u");
    let mut t = 0.0;
    let mut calm_step = |calm: &mut Instance| {
        calm.do_step(t, 0.25, true)
            .expect("the calm instance steps");
        t += 0.25;
        x = exact_step(x, u, 0.25);
        assert_eq!(get(calm, vr::X), x);
        assert_eq!(get(calm, vr::Y), x);
    };
    calm_step(&mut calm);

    // fmi2DoStep, a `String` payload.
    let mut s = stepping(&fmu(), "step");
    s.set_real(&[vr::PANIC_IN], &[PANIC_IN_STEP])
        .expect("set panic_in");
    let e = s.do_step(0.0, 0.5, true).expect_err("the step panics");
    assert_panic_report(
        &e,
        "fmi2DoStep",
        "do_step panicked on demand at t = 0",
        "do_step panicked on demand at t = {t}",
    );
    calm_step(&mut calm);

    // The quick path of fmi2GetReal (one value), a `&str` payload; on another thread, whose
    // thread-locals (the stored message) are its own.
    std::thread::scope(|scope| {
        scope
            .spawn(|| {
                let mut s = stepping(&fmu(), "getter");
                assert_eq!(get(&mut s, vr::Y), 1.0);
                s.set_real(&[vr::PANIC_IN], &[PANIC_IN_GETTER])
                    .expect("set panic_in");
                let mut y = [f64::NAN];
                let e = s.get_real(&[vr::Y], &mut y).expect_err("the getter panics");
                let text = "the getter of y panicked on demand";
                assert_panic_report(&e, "fmi2GetReal", text, text);
            })
            .join()
            .expect("the getter thread");
    });
    calm_step(&mut calm);

    // fmi2SetReal of an input with a setter, a `String` payload.
    let mut s = stepping(&fmu(), "setter");
    let e = s
        .set_real(&[vr::U], &[U_PANICS_AT])
        .expect_err("the setter panics");
    assert_panic_report(
        &e,
        "fmi2SetReal",
        "the setter of u panicked on demand at u = 13",
        "the setter of u panicked on demand at u = {u}",
    );
    calm_step(&mut calm);

    // fmi2GetDerivatives of a Model Exchange instance, a `&str` payload.
    let mut me = fmu()
        .instantiate_model_exchange("derivatives", false)
        .expect("instantiate Model Exchange");
    me.setup_experiment(None, 0.0, None).expect("setup");
    me.enter_initialization_mode()
        .expect("enter initialization");
    me.exit_initialization_mode().expect("exit initialization");
    me.new_discrete_states().expect("new discrete states");
    me.enter_continuous_time_mode()
        .expect("enter continuous time mode");
    let mut dx = [f64::NAN];
    me.get_derivatives(&mut dx).expect("the derivatives");
    assert_eq!(dx, [0.0 - 1.0], "u - x at the start values");
    me.set_real(&[vr::PANIC_IN], &[PANIC_IN_DERIVATIVES])
        .expect("set panic_in");
    let e = me
        .get_derivatives(&mut dx)
        .expect_err("the derivatives panic");
    let text = "the derivatives panicked on demand";
    assert_panic_report(&e, "fmi2GetDerivatives", text, text);

    // The process goes on: the calm instance, and a new one instantiated after the panics.
    calm_step(&mut calm);
    let mut late = stepping(&fmu(), "late");
    late.do_step(0.0, 0.5, true).expect("a new instance steps");
    assert_eq!(get(&mut late, vr::X), exact_step(1.0, 0.0, 0.5));
    println!("{CHILD_DONE}");

    // Not inside an FMU call: the host's own hook (the default one) reports it on stderr.
    let host = std::panic::catch_unwind(|| panic!("{HOST_PANIC}"));
    assert!(host.is_err());
}

#[test]
fn no_panic_of_the_fmu_reaches_stderr() {
    // FMI hosts are mostly C programs: a panic caught inside an FMU call goes to the
    // instance's logger (fmi2Fatal), never to the host's stderr. --nocapture: the child's
    // stderr is the process's own, with no capture of the test harness in between.
    let out = Command::new(std::env::current_exe().expect("the test binary"))
        .args([
            "--exact",
            "child_scenario",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD, "1")
        .env("RUST_BACKTRACE", "1")
        .output()
        .expect("run the child");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() && stdout.contains(CHILD_DONE),
        "the child failed:\n{stdout}\n{stderr}"
    );
    assert!(
        !stderr.contains("on demand"),
        "a panic of the FMU reached stderr:\n{stderr}"
    );
    assert_eq!(
        stderr.matches("panicked at").count(),
        1,
        "only the host's own panic is reported on stderr:\n{stderr}"
    );
    assert!(
        stderr.contains(HOST_PANIC) && stderr.contains("cdylib_panics.rs:"),
        "the host's panic, by the host's hook:\n{stderr}"
    );
}
