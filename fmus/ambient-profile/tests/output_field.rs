//! The output `T_amb` is a field of the model that `fmi2GetReal` reads by one load
//! (`Value::output_field`): on every path that changes what it depends on (the parameters and
//! the start time before initialization, the profile and the time reached after) it must equal
//! what `AmbientProfile::output` computes from the model, bit for bit, read through the quick
//! path (logging off) and the full path (logging on, several values).

use ambient_profile::{vr, AmbientProfile, MODE_CONSTANT, MODE_RAMP, MODE_STEPS, MODE_TABLE};
use fmi2_export::fmi2::fmi2Status::{fmi2Error, fmi2OK};
use fmi2_export::testing::{Api, Recorder, Slave};
use fmi2_export::testing_me::{self, Me};
use fmi2_export::{description, fmu_api, fmu_me_api};

/// `fmi2GetReal` of `T_amb` (alone, the quick path; with `T_start`, the full path) has the
/// bits of `output()` of the model behind the instance; returns the value.
fn agrees(s: &Slave, what: &str) -> f64 {
    // SAFETY: `s` is an instance of this crate's FMU, AmbientProfile.
    let formula = unsafe { s.model::<AmbientProfile>() }.output();
    let quick = s
        .get_real(vr::T_AMB)
        .unwrap_or_else(|e| panic!("{what}: T_amb: {e:?}"));
    let full = s
        .get_reals(&[vr::T_START, vr::T_AMB])
        .expect("T_start, T_amb")[1];
    assert_eq!(quick.to_bits(), formula.to_bits(), "{what}: quick path");
    assert_eq!(full.to_bits(), formula.to_bits(), "{what}: full path");
    quick
}

fn slave<'a>(api: &'a Api, rec: &Recorder, logging_on: bool) -> Slave<'a> {
    let guid = description::guid::<AmbientProfile>().expect("guid");
    Slave::instantiate(api, "ambient", &guid, rec, logging_on).expect("instantiate")
}

/// Every parameter set in initialization mode moves the output before initialization: the
/// profile of the parameters as they stand at the start time, or 20 while they form none.
#[test]
fn t_amb_follows_every_parameter_and_the_start_time() {
    let api = fmu_api!(ambient_profile);
    let rec = Recorder::new();
    for logging_on in [false, true] {
        let s = slave(&api, &rec, logging_on);
        assert_eq!(s.set_real(vr::T_START, 30.0), fmi2OK);
        // The start time 100 s: the ramp below is read at 100 s.
        assert_eq!(s.setup(100.0), fmi2OK);
        assert_eq!(s.enter_init(), fmi2OK);
        assert_eq!(agrees(&s, "constant T_start"), 30.0);
        assert_eq!(s.set_integer(vr::MODE, MODE_RAMP), fmi2OK);
        // Ramp 30 -> 80 degC over [0, 800] s, at 100 s: 30 + 50 * 100 / 800 = 36.25.
        assert_eq!(agrees(&s, "mode ramp"), 36.25);
        assert_eq!(s.set_real(vr::T_END, 70.0), fmi2OK);
        assert_eq!(agrees(&s, "T_end"), 35.0);
        assert_eq!(s.set_real(vr::TIME_START, 50.0), fmi2OK);
        assert_eq!(agrees(&s, "t_start"), 30.0 + 40.0 * 50.0 / 750.0);
        assert_eq!(s.set_real(vr::TIME_END, 60.0), fmi2OK);
        assert_eq!(agrees(&s, "t_end"), 70.0);
        // t_end before t_start: no ramp, the start value.
        assert_eq!(s.set_real(vr::TIME_END, 10.0), fmi2OK);
        assert_eq!(agrees(&s, "t_end < t_start"), 20.0);
        assert_eq!(s.set_integer(vr::MODE, MODE_STEPS), fmi2OK);
        assert_eq!(agrees(&s, "mode steps, table 0:20"), 20.0);
        assert_eq!(s.set_string(vr::TABLE, "0:21; 90:22; 110:23"), fmi2OK);
        assert_eq!(agrees(&s, "table"), 22.0);
        assert_eq!(s.set_integer(vr::MODE, MODE_TABLE), fmi2OK);
        assert_eq!(agrees(&s, "mode table"), 22.5);
        assert_eq!(s.set_string(vr::TABLE, "not a table"), fmi2OK);
        assert_eq!(agrees(&s, "a table that does not parse"), 20.0);
        assert_eq!(s.set_integer(vr::MODE, 7), fmi2OK);
        assert_eq!(agrees(&s, "unknown mode"), 20.0);
        // A refused initialization keeps reading the start value.
        assert_eq!(s.exit_init(), fmi2Error);
        assert_eq!(agrees(&s, "refused initialization"), 20.0);
        // A reset reads the fresh instance's, and a new start time moves the ramp.
        assert_eq!(s.reset(), fmi2OK);
        assert_eq!(s.set_integer(vr::MODE, MODE_RAMP), fmi2OK);
        assert_eq!(s.setup(400.0), fmi2OK);
        assert_eq!(s.enter_init(), fmi2OK);
        assert_eq!(agrees(&s, "reset, ramp at 400 s"), 50.0);
        assert_eq!(s.exit_init(), fmi2OK);
        assert_eq!(agrees(&s, "initialized"), 50.0);
        assert_eq!(s.set_integer(vr::MODE, MODE_CONSTANT), fmi2Error);
        assert_eq!(agrees(&s, "refused parameter"), 50.0);
    }
}

/// The step, a restored and a deserialized FMU state, and states saved before initialization.
#[test]
fn t_amb_follows_steps_and_restored_states() {
    let api = fmu_api!(ambient_profile);
    let rec = Recorder::new();
    let s = slave(&api, &rec, false);
    assert_eq!(s.set_integer(vr::MODE, MODE_RAMP), fmi2OK);
    assert_eq!(s.set_real(vr::T_START, 0.0), fmi2OK);
    assert_eq!(s.init(0.0), fmi2OK);
    let mut t = 0.0;
    for _ in 0..10 {
        assert_eq!(s.do_step(t, 8.0), fmi2OK);
        t += 8.0;
        // The ramp 0 -> 80 degC over 800 s: t / 10, up to the rounding of t.
        assert!((agrees(&s, "step") - t / 10.0).abs() < 1e-12);
    }
    let saved = s.get_state().expect("state");
    let bytes = s.serialize(saved).expect("serialize");
    let at_save = agrees(&s, "saved");
    assert_eq!(s.do_step(t, 100.0), fmi2OK);
    assert_ne!(agrees(&s, "after the save"), at_save);
    assert_eq!(s.set_state(saved), fmi2OK);
    assert_eq!(agrees(&s, "restored").to_bits(), at_save.to_bits());
    assert_eq!(s.do_step(t, 100.0), fmi2OK);
    let restored = s.deserialize(&bytes).expect("deserialize");
    assert_eq!(s.set_state(restored), fmi2OK);
    assert_eq!(agrees(&s, "deserialized").to_bits(), at_save.to_bits());
    // Saved in initialization mode: the output of the parameters as they were.
    assert_eq!(s.reset(), fmi2OK);
    assert_eq!(s.setup(0.0), fmi2OK);
    assert_eq!(s.enter_init(), fmi2OK);
    assert_eq!(s.set_real(vr::T_START, 33.0), fmi2OK);
    let early = s.get_state().expect("state");
    let early_bytes = s.serialize(early).expect("serialize");
    assert_eq!(s.set_real(vr::T_START, 34.0), fmi2OK);
    assert_eq!(agrees(&s, "changed after the save"), 34.0);
    assert_eq!(s.set_state(early), fmi2OK);
    assert_eq!(agrees(&s, "restored before initialization"), 33.0);
    assert_eq!(s.set_real(vr::T_START, 34.0), fmi2OK);
    let early_again = s.deserialize(&early_bytes).expect("deserialize");
    assert_eq!(s.set_state(early_again), fmi2OK);
    assert_eq!(agrees(&s, "deserialized before initialization"), 33.0);
    for st in [saved, restored, early, early_again] {
        assert_eq!(s.free_state(st), fmi2OK);
    }
}

/// The serialized FMU state leaves out the derived output (CBOR writes a struct as a map
/// keyed by field name), so states serialized before the field existed read back.
#[test]
fn the_serialized_state_leaves_out_the_derived_output() {
    let api = fmu_api!(ambient_profile);
    let rec = Recorder::new();
    let s = slave(&api, &rec, false);
    assert_eq!(s.init(0.0), fmi2OK);
    let st = s.get_state().expect("state");
    let bytes = s.serialize(st).expect("serialize");
    let has = |name: &str| bytes.windows(name.len()).any(|w| w == name.as_bytes());
    assert!(has("start_time") && has("profile") && has("t_amb"));
    assert!(!has("t_amb_out"));
    assert_eq!(s.free_state(st), fmi2OK);
}

/// Model Exchange: fmi2SetTime and fmi2NewDiscreteStates move the output.
#[test]
fn t_amb_follows_the_time_model_exchange_sets() {
    let api = fmu_api!(ambient_profile);
    let me = fmu_me_api!(ambient_profile);
    let guid = description::guid::<AmbientProfile>().expect("guid");
    let rec = Recorder::new();
    let s = testing_me::instantiate(&api, "ambient", &guid, &rec, false).expect("instantiate");
    let m = Me { me: &me, s: &s };
    assert_eq!(s.set_integer(vr::MODE, MODE_STEPS), fmi2OK);
    assert_eq!(s.set_string(vr::TABLE, "0:20; 10:30; 20:25"), fmi2OK);
    assert_eq!(s.init(0.0), fmi2OK);
    assert_eq!(agrees(&s, "ME initialized"), 20.0);
    m.event_iteration().expect("event iteration");
    assert_eq!(m.enter_continuous_time_mode(), fmi2OK);
    assert_eq!(m.set_time(5.0), fmi2OK);
    assert_eq!(agrees(&s, "ME time 5"), 20.0);
    assert_eq!(m.set_time(10.0), fmi2OK);
    assert_eq!(agrees(&s, "ME time 10"), 30.0);
    assert_eq!(m.enter_event_mode(), fmi2OK);
    assert_eq!(m.set_time(20.0), fmi2OK);
    m.event_iteration().expect("event iteration");
    assert_eq!(agrees(&s, "ME event at 20"), 25.0);
}
