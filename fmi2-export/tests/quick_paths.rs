//! The quick paths of `fmi2SetReal` (one or two plain fields, no panic guard) and
//! `fmi2GetReal` (one value) against the full path they stand in for: the same values
//! written and read, every check still made (an unknown or unsettable value reference, NULL,
//! a wrong state, logging on), nothing written when a check fails, a setter still called
//! where the variable has one, and a panic in a getter still caught.

use fmi2_export::fmi2::fmi2Status::{fmi2Error, fmi2Fatal, fmi2OK};
use fmi2_export::testing::{known, Recorder, Slave};
use fmi2_export::{description, fmu_api, real, Model, StepError, StepReport, Value, Variable};
use serde::{Deserialize, Serialize};

/// Inputs `a`, `b` (plain fields), `boxed` (behind a `Box`: outside the model's own bytes, so
/// it has a setter), `checked` (a setter that refuses negative values), the
/// parameter `p` and the outputs `sum = a + b` and `fragile` (its getter panics while
/// `a` is 13).
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Quick {
    a: f64,
    b: f64,
    boxed: Box<f64>,
    checked: f64,
    p: f64,
}

mod vr {
    pub const A: u32 = 0;
    pub const B: u32 = 1;
    pub const BOXED: u32 = 2;
    pub const CHECKED: u32 = 3;
    pub const P: u32 = 4;
    pub const SUM: u32 = 5;
    pub const FRAGILE: u32 = 6;
}

impl Model for Quick {
    const MODEL_IDENTIFIER: &'static str = "Quick";
    const DESCRIPTION: &'static str = "quick paths";
    const VARIABLES: &'static [Variable<Self>] = &[
        Variable::input("a", vr::A, real!(Quick, |m| m.a)),
        Variable::input("b", vr::B, real!(Quick, |m| m.b)),
        // Behind a pointer: `real!` refuses it (its doc test), so it has a setter.
        Variable::input(
            "boxed",
            vr::BOXED,
            Value::real_with_setter(
                |m: &Quick| *m.boxed,
                |m: &mut Quick, x: f64| {
                    *m.boxed = x;
                    Ok(())
                },
            ),
        ),
        Variable::input(
            "checked",
            vr::CHECKED,
            Value::real_with_setter(
                |m: &Quick| m.checked,
                |m: &mut Quick, x: f64| {
                    if x < 0.0 {
                        return Err(format!("{x} is negative"));
                    }
                    m.checked = x;
                    Ok(())
                },
            ),
        ),
        Variable::parameter("p", vr::P, real!(Quick, |m| m.p)),
        Variable::output("sum", vr::SUM, Value::real(|m: &Quick| m.a + m.b)),
        Variable::output(
            "fragile",
            vr::FRAGILE,
            Value::real(|m: &Quick| {
                assert!(m.a != 13.0, "fragile read at a = 13");
                m.a
            }),
        ),
    ];
    fn instantiate() -> Self {
        Self {
            a: 1.0,
            b: 2.0,
            boxed: Box::new(3.0),
            checked: 4.0,
            p: 5.0,
        }
    }
    fn exit_initialization_mode(&mut self, _: f64) -> Result<(), String> {
        Ok(())
    }
    fn do_step(&mut self, _t: f64, _h: f64) -> Result<StepReport, StepError> {
        Ok(StepReport::default())
    }
}

fmi2_export::export_fmu!(Quick);

fn set(s: &Slave, vrs: &[u32], xs: &[f64]) -> fmi2_export::fmi2::fmi2Status {
    assert_eq!(vrs.len(), xs.len());
    let raw = unsafe { (s.api.set_real)(s.c, vrs.as_ptr(), vrs.len(), xs.as_ptr()) };
    known(raw)
}

/// Every message logged so far, one string each.
fn messages(rec: &Recorder) -> Vec<String> {
    rec.take().into_iter().map(|r| r.message).collect()
}

fn stepping<'a>(api: &'a fmi2_export::testing::Api, rec: &Recorder, logging: bool) -> Slave<'a> {
    let guid = description::guid::<Quick>().expect("guid");
    let s = Slave::instantiate(api, "quick", &guid, rec, logging).expect("instantiate");
    assert_eq!(s.init(0.0), fmi2OK);
    s
}

#[test]
fn one_and_two_plain_fields_are_written_and_read_back() {
    let api = fmu_api!(crate);
    let rec = Recorder::new();
    let s = stepping(&api, &rec, false);
    assert_eq!(set(&s, &[vr::A], &[10.5]), fmi2OK);
    assert_eq!(s.get_real(vr::A), Ok(10.5));
    assert_eq!(set(&s, &[vr::B, vr::A], &[-0.25, 7.0]), fmi2OK);
    assert_eq!(
        s.get_reals(&[vr::A, vr::B, vr::SUM]),
        Ok(vec![7.0, -0.25, 6.75])
    );
    // The same value reference twice: written in order, the last one stays.
    assert_eq!(set(&s, &[vr::A, vr::A], &[1.0, 2.0]), fmi2OK);
    assert_eq!(s.get_real(vr::A), Ok(2.0));
    // Bits, not just values: NaN payloads and signed zeros pass through unchanged.
    let odd = f64::from_bits(0x7ff8_0000_dead_beef);
    assert_eq!(set(&s, &[vr::A, vr::B], &[odd, -0.0]), fmi2OK);
    let back = s.get_reals(&[vr::A, vr::B]).expect("get");
    assert_eq!(back[0].to_bits(), odd.to_bits());
    assert_eq!(back[1].to_bits(), (-0.0f64).to_bits());
    // A value behind a Box and a setter with a check: through the setter.
    assert_eq!(set(&s, &[vr::BOXED, vr::A], &[8.5, 3.0]), fmi2OK);
    assert_eq!(s.get_reals(&[vr::BOXED, vr::A]), Ok(vec![8.5, 3.0]));
    assert_eq!(set(&s, &[vr::A, vr::CHECKED], &[4.0, 9.0]), fmi2OK);
    assert_eq!(s.get_reals(&[vr::A, vr::CHECKED]), Ok(vec![4.0, 9.0]));
    assert_eq!(messages(&rec), Vec::<String>::new());
}

#[test]
fn a_refused_value_reference_writes_nothing_and_says_why() {
    let api = fmu_api!(crate);
    for (vrs, expected) in [
        (
            vec![vr::A, vr::P],
            "`p` (causality parameter, variability fixed) may not be set",
        ),
        (
            vec![vr::P, vr::A],
            "`p` (causality parameter, variability fixed) may not be set",
        ),
        (vec![vr::A, 60000], "unknown Real value reference 60000"),
        (vec![vr::A, vr::SUM], "`sum` (causality output"),
    ] {
        let rec = Recorder::new();
        let s = stepping(&api, &rec, false);
        assert_eq!(set(&s, &vrs, &[100.0, 200.0]), fmi2Error, "{vrs:?}");
        let logged = messages(&rec);
        assert_eq!(logged.len(), 1, "{logged:?}");
        assert!(logged[0].starts_with("fmi2SetReal: "), "{logged:?}");
        assert!(logged[0].contains(expected), "{vrs:?}: {logged:?}");
        // After fmi2Error the values can still be read (FMI 2.0 section 4.2.4): unchanged.
        assert_eq!(s.get_reals(&[vr::A, vr::P]), Ok(vec![1.0, 5.0]), "{vrs:?}");
    }
    // A setter's refusal stops the loop there: the value before it is written.
    let rec = Recorder::new();
    let s = stepping(&api, &rec, false);
    assert_eq!(set(&s, &[vr::A, vr::CHECKED], &[6.0, -1.0]), fmi2Error);
    assert_eq!(
        messages(&rec),
        vec!["fmi2SetReal: `checked`: -1 is negative".to_string()]
    );
    assert_eq!(s.get_reals(&[vr::A, vr::CHECKED]), Ok(vec![6.0, 4.0]));
}

#[test]
fn null_arguments_states_and_logging_take_the_full_path() {
    let api = fmu_api!(crate);
    let rec = Recorder::new();
    let s = stepping(&api, &rec, false);
    let x = [1.0, 2.0];
    let v = [vr::A, vr::B];
    let null_vr = unsafe { (api.set_real)(s.c, std::ptr::null(), 2, x.as_ptr()) };
    assert_eq!(null_vr, fmi2Error);
    let logged = messages(&rec);
    assert!(logged[0].contains("NULL"), "{logged:?}");
    let rec = Recorder::new();
    let s = stepping(&api, &rec, false);
    let null_value = unsafe { (api.set_real)(s.c, v.as_ptr(), 2, std::ptr::null()) };
    assert_eq!(null_value, fmi2Error);
    assert!(messages(&rec)[0].contains("NULL"));
    // A fresh instance, so that the NULL is the only reason to refuse.
    let rec = Recorder::new();
    let s = stepping(&api, &rec, false);
    let mut out = [0.0];
    let null_out = unsafe { (api.get_real)(s.c, v.as_ptr(), 1, std::ptr::null_mut()) };
    assert_eq!(null_out, fmi2Error);
    assert!(messages(&rec)[0].contains("NULL"));
    let null_c = unsafe { (api.set_real)(std::ptr::null_mut(), v.as_ptr(), 2, x.as_ptr()) };
    assert_eq!(null_c, fmi2Error);
    let null_c = unsafe { (api.get_real)(std::ptr::null_mut(), v.as_ptr(), 1, out.as_mut_ptr()) };
    assert_eq!(null_c, fmi2Error);

    // Terminated: no set (FMI 2.0 section 4.2.4), a get still answers.
    let rec = Recorder::new();
    let s = stepping(&api, &rec, false);
    assert_eq!(s.terminate(), fmi2OK);
    assert_eq!(set(&s, &[vr::A], &[9.0]), fmi2Error);
    let logged = messages(&rec);
    assert!(
        logged[0].contains("not allowed in state terminated"),
        "{logged:?}"
    );
    assert_eq!(s.get_real(vr::A), Ok(1.0));

    // With logging on, each call leaves its trace line and still writes.
    let rec = Recorder::new();
    let s = stepping(&api, &rec, true);
    let _ = rec.take();
    assert_eq!(set(&s, &[vr::A, vr::B], &[3.0, 4.0]), fmi2OK);
    assert_eq!(s.get_real(vr::SUM), Ok(7.0));
    assert_eq!(
        messages(&rec),
        vec![
            "fmi2SetReal (state stepComplete)".to_string(),
            "fmi2GetReal (state stepComplete)".to_string()
        ]
    );
}

#[test]
fn a_panic_in_a_getter_is_fatal_and_logged() {
    let api = fmu_api!(crate);
    let rec = Recorder::new();
    let s = stepping(&api, &rec, false);
    assert_eq!(s.get_real(vr::FRAGILE), Ok(1.0));
    assert_eq!(set(&s, &[vr::A], &[13.0]), fmi2OK);
    assert_eq!(s.get_real(vr::FRAGILE), Err(fmi2Fatal));
    let logged = rec.take();
    assert_eq!(logged.len(), 1, "{logged:?}");
    assert_eq!(logged[0].status, fmi2Fatal as std::os::raw::c_int);
    assert!(
        logged[0]
            .message
            .starts_with("fmi2GetReal: internal error (panic): fragile read at a = 13"),
        "{logged:?}"
    );
    // Fatal: nothing more is allowed.
    assert_eq!(set(&s, &[vr::A], &[1.0]), fmi2Error);
}

/// `fmi2DoStep` compares the end of a step with a stop limit kept beside the snapshot: it
/// follows the stop time through fmi2SetupExperiment, fmi2Reset and fmi2SetFMUstate (a state
/// saved under stopTime = 1 refuses a step past 1 after a reset to no stop time, also after
/// fmi2SerializeFMUstate and fmi2DeSerializeFMUstate; a state saved without one accepts it).
/// Each phase starts from a limit other than the one it must set, so each assignment of the
/// limit is needed.
#[test]
fn the_stop_time_follows_setup_reset_and_restore() {
    let api = fmu_api!(crate);
    let rec = Recorder::new();
    let guid = description::guid::<Quick>().expect("guid");
    let s = Slave::instantiate(&api, "quick", &guid, &rec, false).expect("instantiate");
    let past_stop = |rec: &Recorder| {
        messages(rec)
            .iter()
            .any(|m| m.contains("past stopTime = 1"))
    };
    assert_eq!(setup(&api, &s, 0.0, Some(1.0)), fmi2OK);
    assert_eq!(s.enter_init(), fmi2OK);
    assert_eq!(s.exit_init(), fmi2OK);
    assert_eq!(s.do_step(0.0, 0.5), fmi2OK);
    let saved = s.get_state().expect("state");
    let bytes = s.serialize(saved).expect("serialize");
    // Up to the stop time, within its tolerance, and not past it.
    assert_eq!(s.do_step(0.5, 0.5 + 1e-13), fmi2OK);
    assert_eq!(s.set_state(saved), fmi2OK);
    assert_eq!(s.do_step(0.5, 0.6), fmi2Error);
    assert!(past_stop(&rec));

    // Reset (from the limit of stopTime = 1): no stop time, straight into initialization
    // without fmi2SetupExperiment.
    assert_eq!(s.reset(), fmi2OK);
    assert_eq!(s.enter_init(), fmi2OK);
    assert_eq!(s.exit_init(), fmi2OK);
    assert_eq!(s.do_step(0.0, 5.0), fmi2OK);
    let unlimited = s.get_state().expect("state");
    // The saved state brings its stop time back.
    assert_eq!(s.set_state(saved), fmi2OK);
    assert_eq!(s.do_step(0.5, 0.6), fmi2Error);
    assert!(past_stop(&rec));
    assert_eq!(s.set_state(saved), fmi2OK);
    assert_eq!(s.do_step(0.5, 0.5), fmi2OK);
    // A state without a stop time takes the limit of stopTime = 1 away.
    assert_eq!(s.set_state(unlimited), fmi2OK);
    assert_eq!(s.do_step(5.0, 1.0), fmi2OK);
    // So does the serialized state, read back while the instance has no limit.
    assert_eq!(s.reset(), fmi2OK);
    assert_eq!(s.enter_init(), fmi2OK);
    assert_eq!(s.exit_init(), fmi2OK);
    let read_back = s.deserialize(&bytes).expect("deserialize");
    assert_eq!(s.set_state(read_back), fmi2OK);
    assert_eq!(s.do_step(0.5, 0.6), fmi2Error);
    assert!(past_stop(&rec));
    for state in [saved, unlimited, read_back] {
        assert_eq!(s.free_state(state), fmi2OK);
    }
}

/// fmi2SetupExperiment with `startTime` and, if given, `stopTime`.
fn setup(
    api: &fmi2_export::testing::Api,
    s: &Slave,
    start: f64,
    stop: Option<f64>,
) -> fmi2_export::fmi2::fmi2Status {
    let (defined, stop) = match stop {
        Some(t) => (fmi2_export::fmi2::fmi2True, t),
        None => (fmi2_export::fmi2::fmi2False, 0.0),
    };
    known(unsafe {
        (api.setup_experiment)(s.c, fmi2_export::fmi2::fmi2False, 0.0, start, defined, stop)
    })
}

/// A step whose end `t + h` overflows to infinity is refused (fmi2Error), with no stop time
/// as with the largest ones: accepting it would put the instance at t = inf, where the time
/// check `|t - inf| <= tol * inf` holds for any `t`, -inf included.
#[test]
fn a_step_that_ends_at_infinity_is_refused() {
    let api = fmu_api!(crate);
    let guid = description::guid::<Quick>().expect("guid");
    for stop in [None, Some(f64::MAX), Some(f64::INFINITY)] {
        let rec = Recorder::new();
        let s = Slave::instantiate(&api, "quick", &guid, &rec, false).expect("instantiate");
        assert_eq!(setup(&api, &s, 1.7e308, stop), fmi2OK, "{stop:?}");
        assert_eq!(s.enter_init(), fmi2OK);
        assert_eq!(s.exit_init(), fmi2OK);
        // Up to a finite end: 1.7e308 + 1e307 = 1.8e308 > f64::MAX overflows, 1e306 not.
        assert_eq!(s.do_step(1.7e308, 1e306), fmi2OK, "{stop:?}");
        let t: f64 = 1.7e308 + 1e306;
        assert!(t.is_finite() && (t + 1.7e308).is_infinite());
        assert_eq!(s.do_step(t, 1.7e308), fmi2Error, "{stop:?}");
        let logged = messages(&rec);
        assert_eq!(logged.len(), 1, "{stop:?}: {logged:?}");
        let why = if stop.is_some() {
            "past stopTime"
        } else {
            "past the largest finite time"
        };
        assert!(logged[0].contains(why), "{stop:?}: {logged:?}");
    }
}
