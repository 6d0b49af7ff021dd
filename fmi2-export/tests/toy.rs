//! The glue on a toy model whose step can panic, and the table checks of the generator.

use fmi2_export::fmi2::fmi2Status::{fmi2Discard, fmi2Error, fmi2Fatal, fmi2OK};
use fmi2_export::fmi2::{fmi2False, fmi2StatusKind};
use fmi2_export::testing::{self, Recorder, Slave};
use fmi2_export::{
    boolean, description, fmu_api, real, Model, StepError, StepReport, Value, Variable,
};
use serde::{Deserialize, Serialize};

/// Steps this long are discarded (as the regulator discards a step with too many events).
const TOY_MAX_STEP: f64 = 1e3;

/// x' = -x with a trigger input that makes the step panic.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Toy {
    x: f64,
    trigger: bool,
    label: String,
}

impl Model for Toy {
    const MODEL_IDENTIFIER: &'static str = "Toy";
    const DESCRIPTION: &'static str = "toy";
    const VARIABLES: &'static [Variable<Self>] = &[
        Variable::output("x", 0, Value::real(|m: &Toy| m.x)).unit("V"),
        Variable::input("trigger", 1, boolean!(Toy, |m| m.trigger)),
        Variable::parameter("x0", 2, real!(Toy, |m| m.x))
            .unit("V")
            .describe("start <&> \"value\""),
        Variable::parameter(
            "label",
            3,
            Value::String {
                get: |m: &Toy| m.label.as_str(),
                set: Some(|m: &mut Toy, s: &str| {
                    if s.ends_with('!') {
                        return Err(format!("refused `{s}`"));
                    }
                    m.label = s.to_string();
                    Ok(())
                }),
            },
        ),
    ];
    fn instantiate() -> Self {
        Self {
            x: 1.0,
            trigger: false,
            label: "100% <toy>".into(),
        }
    }
    fn exit_initialization_mode(&mut self, _: f64) -> Result<(), String> {
        Ok(())
    }
    fn do_step(&mut self, _t: f64, h: f64) -> Result<StepReport, StepError> {
        if self.trigger {
            panic!("the trigger was pulled");
        }
        if h >= TOY_MAX_STEP {
            return Err(StepError::Discard(format!(
                "h = {h} is too long for the toy"
            )));
        }
        self.x *= (-h).exp();
        Ok(StepReport::default())
    }
}

fmi2_export::export_fmu!(Toy);

#[test]
fn a_panic_becomes_fmi2_fatal_and_the_process_lives_on() {
    let api = fmu_api!(crate);
    let rec = Recorder::new();
    let guid = description::guid::<Toy>().expect("guid");
    let s = Slave::instantiate(&api, "toy", &guid, &rec, false).expect("instantiate");
    let other = Slave::instantiate(&api, "other", &guid, &rec, false).expect("instantiate");
    assert_eq!(s.init(0.0), fmi2OK);
    assert_eq!(other.init(0.0), fmi2OK);
    assert_eq!(s.set_boolean(1, true), fmi2OK);
    assert_eq!(s.do_step(0.0, 0.1), fmi2Fatal);
    let logged = rec.take();
    assert!(
        logged.iter().any(|r| r.status == fmi2Fatal as i32
            && r.message.contains("fmi2DoStep")
            && r.message.contains("the trigger was pulled")),
        "{logged:?}"
    );
    // After fmi2Fatal nothing but fmi2FreeInstance is accepted.
    assert_eq!(s.reset(), fmi2Error);
    assert!(s.get_real(0).is_err());
    // The other instance is unaffected.
    assert_eq!(other.do_step(0.0, 0.1), fmi2OK);
    assert_eq!(other.get_real(0), Ok((-0.1f64).exp()));
}

#[test]
fn a_discarded_step_leaves_the_instance_at_the_last_communication_point() {
    // FMI 2.0 sections 4.2.2 to 4.2.4: fmi2Discard, then fmi2LastSuccessfulTime is where the slave is,
    // fmi2Terminated is false (a shorter step may do), and a redo goes through
    // fmi2SetFMUstate (fmi2DoStep is not allowed in stepFailed, section 4.2.4).
    let api = fmu_api!(crate);
    let rec = Recorder::new();
    let guid = description::guid::<Toy>().expect("guid");
    let s = Slave::instantiate(&api, "toy", &guid, &rec, true).expect("instantiate");
    assert_eq!(s.init(0.0), fmi2OK);
    assert_eq!(s.do_step(0.0, 0.5), fmi2OK);
    let saved = s.get_state().expect("state");
    let x = s.get_real(0).expect("x");
    assert_eq!(s.do_step(0.5, TOY_MAX_STEP), fmi2Discard);
    assert!(rec.take().iter().any(|r| r.status == fmi2Discard as i32
        && r.category == "logStatusDiscard"
        && r.message.contains("too long for the toy")),);
    let mut last = f64::NAN;
    let status =
        unsafe { (api.get_real_status)(s.c, fmi2StatusKind::fmi2LastSuccessfulTime, &mut last) };
    assert_eq!(status, fmi2OK);
    assert_eq!(last, 0.5);
    let mut terminated = -1;
    let status =
        unsafe { (api.get_boolean_status)(s.c, fmi2StatusKind::fmi2Terminated, &mut terminated) };
    assert_eq!(status, fmi2OK);
    assert_eq!(terminated, fmi2False);
    assert_eq!(s.get_real(0), Ok(x), "the model is unchanged");
    assert_eq!(s.do_step(0.5, 0.5), fmi2Error, "stepFailed: restore first");
    rec.expect_error(&["fmi2DoStep", "stepFailed"]);
    assert_eq!(s.set_state(saved), fmi2OK);
    assert_eq!(s.do_step(0.5, 0.5), fmi2OK);
    assert_eq!(s.get_real(0), Ok(x * (-0.5f64).exp()));
    assert_eq!(s.free_state(saved), fmi2OK);
}

#[test]
fn percent_signs_reach_the_logger_as_written() {
    let api = fmu_api!(crate);
    let rec = Recorder::new();
    let guid = description::guid::<Toy>().expect("guid");
    let s = Slave::instantiate(&api, "toy", &guid, &rec, false).expect("instantiate");
    assert_eq!(s.init(0.0), fmi2OK);
    assert_eq!(s.get_strings(&[3]), Ok(vec!["100% <toy>".to_string()]));
    assert_eq!(s.reset(), fmi2OK);
    assert_eq!(s.set_string(3, "50%s %d!"), fmi2Error);
    // The message is passed as a printf format with every '%' doubled, so a C logger that
    // formats it prints the text as written and reads no argument.
    let r = rec.expect_error(&["fmi2SetString", "refused `50%s %d!`"]);
    assert!(r.raw.contains("refused `50%%s %%d!`"), "{r:?}");
}

#[test]
fn conformance() {
    let api = fmu_api!(crate);
    testing::check_state_machine::<Toy>(&api);
    testing::check_state_round_trip::<Toy>(
        &api,
        |s| assert_eq!(s.init(0.0), fmi2OK),
        |_, _| {},
        0.1,
        10,
    );
}

#[test]
fn xml_escapes_text_and_the_guid_follows_the_content() {
    let xml = description::model_description::<Toy>().expect("xml");
    assert!(
        xml.contains(r#"description="start &lt;&amp;&gt; &quot;value&quot;""#),
        "{xml}"
    );
    assert!(
        xml.contains(r#"<String start="100% &lt;toy&gt;"/>"#),
        "{xml}"
    );
    let guid = description::guid::<Toy>().expect("guid");
    assert!(xml.contains(&format!(r#"guid="{guid}""#)));
    // {8-4-4-4-12} hex.
    let parts: Vec<usize> = guid
        .trim_matches(|c| c == '{' || c == '}')
        .split('-')
        .map(str::len)
        .collect();
    assert_eq!(parts, [8, 4, 4, 4, 12]);
    // Same table, other start value: other GUID.
    assert_ne!(description::guid::<Toy2>().expect("guid"), guid);
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct Toy2(Toy);
impl Model for Toy2 {
    const MODEL_IDENTIFIER: &'static str = "Toy";
    const DESCRIPTION: &'static str = "toy";
    const VARIABLES: &'static [Variable<Self>] = &[
        Variable::output("x", 0, Value::real(|m: &Toy2| m.0.x)).unit("V"),
        Variable::input("trigger", 1, boolean!(Toy2, |m| m.0.trigger)),
        Variable::parameter("x0", 2, real!(Toy2, |m| m.0.x))
            .unit("V")
            .describe("start <&> \"value\""),
    ];
    fn instantiate() -> Self {
        Self(Toy {
            x: 2.0,
            ..Toy::instantiate()
        })
    }
    fn exit_initialization_mode(&mut self, _: f64) -> Result<(), String> {
        Ok(())
    }
    fn do_step(&mut self, _: f64, _: f64) -> Result<StepReport, StepError> {
        Ok(StepReport::default())
    }
}

/// A model whose table is `$vars`, for the generator's refusals.
macro_rules! bad_model {
    ($name:ident, $vars:expr) => {
        #[derive(Debug, Clone, Serialize, Deserialize)]
        struct $name(f64);
        impl Model for $name {
            const MODEL_IDENTIFIER: &'static str = stringify!($name);
            const DESCRIPTION: &'static str = "";
            const VARIABLES: &'static [Variable<Self>] = $vars;
            fn instantiate() -> Self {
                Self(0.0)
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

bad_model!(
    SameName,
    &[
        Variable::output("y", 0, Value::real(|m: &SameName| m.0)),
        Variable::output("y", 1, Value::real(|m: &SameName| m.0)),
    ]
);
bad_model!(
    SameRef,
    &[
        Variable::output("y", 0, Value::real(|m: &SameRef| m.0)),
        Variable::output("z", 0, Value::real(|m: &SameRef| m.0)),
    ]
);
bad_model!(
    BadUnit,
    &[Variable::output("y", 0, Value::real(|m: &BadUnit| m.0)).unit("furlong")]
);
bad_model!(
    ReadOnlyParameter,
    &[Variable::parameter(
        "p",
        0,
        Value::real(|m: &ReadOnlyParameter| m.0)
    )]
);
bad_model!(
    BadDependency,
    &[Variable::output("y", 0, Value::real(|m: &BadDependency| m.0)).depends_on(&["nope"]),]
);
bad_model!(
    DependsOnOutput,
    &[
        Variable::output("y", 0, Value::real(|m: &DependsOnOutput| m.0)).depends_on(&["z"]),
        Variable::output("z", 1, Value::real(|m: &DependsOnOutput| m.0)),
    ]
);

#[test]
fn the_generator_refuses_broken_tables() {
    let err = |r: Result<String, String>| r.expect_err("a broken table must be refused");
    assert!(err(description::model_description::<SameName>()).contains("declared twice"));
    assert!(err(description::model_description::<SameRef>()).contains("already used by `y`"));
    assert!(err(description::model_description::<BadUnit>()).contains("unknown unit `furlong`"));
    assert!(err(description::model_description::<ReadOnlyParameter>())
        .contains("not a legal FMI 2.0 combination"));
    assert!(
        err(description::model_description::<BadDependency>()).contains("`nope` is not a variable")
    );
    assert!(err(description::model_description::<DependsOnOutput>()).contains("not an input"));
}

#[test]
fn reals_are_written_so_that_they_parse_back_bit_for_bit() {
    // A deterministic spread over magnitudes and mantissas (xorshift), plus edge values.
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut values = vec![
        0.0,
        -0.0,
        1.0,
        0.047e-6,
        470e3,
        1e-4,
        1e15,
        273.15,
        f64::MIN_POSITIVE,
        f64::MAX,
    ];
    for _ in 0..10_000 {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        let v = f64::from_bits(x);
        if v.is_finite() {
            values.push(v);
        }
    }
    for v in values {
        let text = description::format_real(v);
        let back: f64 = text.parse().expect("parses");
        assert_eq!(back.to_bits(), v.to_bits(), "{v:e} written as {text}");
    }
}

/// Set in the child process that [`no_panic_text_reaches_stderr`] starts.
const PANIC_CHILD: &str = "FMI2_EXPORT_TOY_PANIC_CHILD";

/// The child of [`no_panic_text_reaches_stderr`] (a no-op when run as an ordinary test):
/// four threads, each with an instance whose step panics and one that steps normally, and one
/// panic outside any FMU call. Prints what each logger received.
#[test]
fn panic_child() {
    if std::env::var_os(PANIC_CHILD).is_none() {
        return;
    }
    let api = fmu_api!(crate);
    let guid = description::guid::<Toy>().expect("guid");
    let logged: Vec<Vec<String>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..4)
            .map(|k| {
                let (api, guid) = (&api, &guid);
                scope.spawn(move || {
                    let rec = Recorder::new();
                    let name = format!("toy{k}");
                    let s = Slave::instantiate(api, &name, guid, &rec, false).expect("instantiate");
                    let calm = Slave::instantiate(api, "calm", guid, &rec, false).expect("calm");
                    assert_eq!(s.init(0.0), fmi2OK);
                    assert_eq!(calm.init(0.0), fmi2OK);
                    assert_eq!(s.set_boolean(1, true), fmi2OK);
                    for _ in 0..50 {
                        assert_eq!(calm.do_step(calm_time(&calm), 0.01), fmi2OK);
                    }
                    assert_eq!(s.do_step(0.0, 0.1), fmi2Fatal);
                    assert_eq!(calm.do_step(calm_time(&calm), 0.01), fmi2OK);
                    rec.take()
                        .into_iter()
                        .map(|r| format!("{} {} {}", r.instance, r.status, r.message))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("thread"))
            .collect()
    });
    for (k, lines) in logged.iter().enumerate() {
        for line in lines {
            println!("LOGGED thread {k}: {line}");
        }
    }
    // Not inside an FMU call: the hook that was there before reports it as usual.
    let outside = std::panic::catch_unwind(|| panic!("a panic outside any FMU call"));
    assert!(outside.is_err());
}

fn calm_time(s: &Slave) -> f64 {
    let mut t = f64::NAN;
    let api = s.api;
    let status =
        unsafe { (api.get_real_status)(s.c, fmi2StatusKind::fmi2LastSuccessfulTime, &mut t) };
    assert_eq!(status, fmi2OK);
    t
}

#[test]
fn no_panic_text_reaches_stderr() {
    // FMI hosts are C programs: a panic caught inside an FMU call goes to the instance's logger
    // (fmi2Fatal), not to the host's stderr. Run in a child process, whose stderr is the one
    // the panic hook would print to (--nocapture: no test-harness capture in between).
    let out = std::process::Command::new(std::env::current_exe().expect("test binary"))
        .args(["--exact", "panic_child", "--nocapture", "--test-threads=1"])
        .env(PANIC_CHILD, "1")
        .env("RUST_BACKTRACE", "1")
        .output()
        .expect("run the child");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "child failed:\n{stdout}\n{stderr}");
    assert!(
        !stderr.contains("trigger") && !stderr.contains("fmi2DoStep"),
        "panic text on stderr:\n{stderr}"
    );
    assert_eq!(
        stderr.matches("panicked").count(),
        1,
        "only the panic outside any FMU call is reported on stderr:\n{stderr}"
    );
    assert!(stderr.contains("a panic outside any FMU call"), "{stderr}");
    for k in 0..4 {
        let mine: Vec<&str> = stdout
            .lines()
            // (libtest's "test panic_child ... " may precede the first line)
            .filter(|l| l.contains(&format!("LOGGED thread {k}: ")))
            .collect();
        // Exactly one message per thread: its own instance's panic, with status fmi2Fatal, the
        // function, the panic message and where it happened.
        assert_eq!(mine.len(), 1, "{stdout}");
        let line = mine[0];
        assert!(
            line.contains(&format!(
                "toy{k} {} fmi2DoStep: internal error (panic): the trigger was pulled (at ",
                fmi2Fatal as i32
            )) && line.contains("toy.rs:"),
            "{line}"
        );
    }
}
