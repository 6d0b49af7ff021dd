//! The output `T` is a field of the model that `fmi2GetReal` reads by one load
//! (`Value::output_field`): on every path that changes what it depends on (`T_start` before
//! initialization, the state `T`) it must equal what `ThermalPlant::temperature` computes from
//! the model, bit for bit, read through the quick path (logging off) and the full path
//! (logging on, several values).

use fmi2_export::fmi2::fmi2Status::{self, fmi2Error, fmi2OK};
use fmi2_export::testing::{Recorder, Slave};
use fmi2_export::testing_me::{self, Me};
use fmi2_export::{description, fmu_api, fmu_me_api};
use thermal_plant::{vr, ThermalPlant};

/// `fmi2GetReal` of `T` (alone, the quick path; with `T_start`, the full path) has the bits
/// of `temperature()` of the model behind the instance; returns the value.
fn agrees(s: &Slave, what: &str) -> f64 {
    // SAFETY: `s` is an instance of this crate's FMU, ThermalPlant.
    let formula = unsafe { s.model::<ThermalPlant>() }.temperature();
    let quick = s
        .get_real(vr::T)
        .unwrap_or_else(|e| panic!("{what}: T: {e:?}"));
    let full = s.get_reals(&[vr::T_START, vr::T]).expect("T_start, T")[1];
    assert_eq!(quick.to_bits(), formula.to_bits(), "{what}: quick path");
    assert_eq!(full.to_bits(), formula.to_bits(), "{what}: full path");
    quick
}

fn slave<'a>(api: &'a fmi2_export::testing::Api, rec: &Recorder) -> Slave<'a> {
    let guid = description::guid::<ThermalPlant>().expect("guid");
    Slave::instantiate(api, "plant", &guid, rec, false).expect("instantiate")
}

#[test]
fn t_follows_t_start_initialization_steps_restores_and_resets() {
    let api = fmu_api!(thermal_plant);
    let rec = Recorder::new();
    let s = slave(&api, &rec);
    // fmi2GetReal is not allowed in instantiated (FMI 2.0 section 4.2.4): T_start set there
    // is read in initialization mode.
    assert_eq!(s.set_real(vr::T_START, 31.5), fmi2OK);
    assert_eq!(s.setup(0.0), fmi2OK);
    assert_eq!(s.enter_init(), fmi2OK);
    assert_eq!(agrees(&s, "T_start set when instantiated"), 31.5);
    // T_start before initialization: T reads it if it lies in its range, else 25.
    for (t_start, reads) in [
        (-300.0, 25.0f64),
        (f64::NAN, 25.0),
        (40.0, 40.0),
        (1000.5, 25.0),
    ] {
        assert_eq!(s.set_real(vr::T_START, t_start), fmi2OK);
        assert_eq!(agrees(&s, "T_start set").to_bits(), reads.to_bits());
    }
    assert_eq!(s.set_real(vr::T_START, 12.0), fmi2OK);
    assert_eq!(agrees(&s, "T_start in initialization mode"), 12.0);
    assert_eq!(s.exit_init(), fmi2OK);
    assert_eq!(agrees(&s, "initialized"), 12.0);
    // T_start is fixed: refused after initialization, T unchanged.
    assert_eq!(s.set_real(vr::T_START, 50.0), fmi2Error);
    assert_eq!(agrees(&s, "refused T_start"), 12.0);
    assert_eq!(s.reset(), fmi2OK);
    assert_eq!(s.setup(0.0), fmi2OK);
    assert_eq!(s.enter_init(), fmi2OK);
    assert_eq!(agrees(&s, "reset"), 25.0);
    assert_eq!(s.exit_init(), fmi2OK);
    assert_eq!(s.set_real(vr::V_OUT, 1.5), fmi2OK);
    assert_eq!(s.set_real(vr::T_AMB, 20.0), fmi2OK);
    // Steps: the independent closed form of eq. 1 (default alpha = gain = 2: T_eq = 18.5),
    // composed step by step as the FMU does, up to rounding.
    let mut t = 0.0;
    for k in 0..10 {
        assert_eq!(s.do_step(t, 0.1), fmi2OK);
        t += 0.1;
        let expected = 18.5 + 6.5 * (-2.0 * 0.1 * (k + 1) as f64).exp();
        assert!((agrees(&s, "step") - expected).abs() < 1e-13);
    }
    // Restore an FMU state, in memory and serialized.
    let saved = s.get_state().expect("state");
    let bytes = s.serialize(saved).expect("serialize");
    let at_save = agrees(&s, "saved");
    assert_eq!(s.do_step(t, 0.5), fmi2OK);
    assert_ne!(agrees(&s, "after the save"), at_save);
    assert_eq!(s.set_state(saved), fmi2OK);
    assert_eq!(agrees(&s, "restored").to_bits(), at_save.to_bits());
    assert_eq!(s.do_step(t, 0.5), fmi2OK);
    let restored = s.deserialize(&bytes).expect("deserialize");
    assert_eq!(s.set_state(restored), fmi2OK);
    assert_eq!(agrees(&s, "deserialized").to_bits(), at_save.to_bits());
    // A refused step leaves T (state and output) as it was.
    assert_eq!(s.set_real(vr::V_OUT, f64::INFINITY), fmi2OK);
    assert_eq!(s.do_step(t, 0.5), fmi2Error);
    assert_eq!(agrees(&s, "refused step").to_bits(), at_save.to_bits());
    // A state saved before initialization restores the T of its T_start.
    assert_eq!(s.reset(), fmi2OK);
    assert_eq!(s.setup(0.0), fmi2OK);
    assert_eq!(s.enter_init(), fmi2OK);
    assert_eq!(s.set_real(vr::T_START, 33.0), fmi2OK);
    let early = s.get_state().expect("state");
    let early_bytes = s.serialize(early).expect("serialize");
    assert_eq!(s.set_real(vr::T_START, 34.0), fmi2OK);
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

#[test]
fn a_refused_initialization_reads_the_start_value() {
    let api = fmu_api!(thermal_plant);
    let rec = Recorder::new();
    let s = slave(&api, &rec);
    assert_eq!(s.set_real(vr::T_START, 2000.0), fmi2OK);
    assert_eq!(s.setup(0.0), fmi2OK);
    assert_eq!(s.enter_init(), fmi2OK);
    assert_eq!(s.exit_init(), fmi2Error);
    assert_eq!(agrees(&s, "refused initialization"), 25.0);
}

/// The serialized FMU state is the one without the derived field: it names the model's five
/// fields and not `t_out` (CBOR writes a struct as a map keyed by field name), so a state
/// serialized before the field existed reads back.
#[test]
fn the_serialized_state_leaves_out_the_derived_output() {
    let api = fmu_api!(thermal_plant);
    let rec = Recorder::new();
    let s = slave(&api, &rec);
    assert_eq!(s.init(0.0), fmi2OK);
    let st = s.get_state().expect("state");
    let bytes = s.serialize(st).expect("serialize");
    let has = |name: &str| bytes.windows(name.len()).any(|w| w == name.as_bytes());
    for name in ["params", "t_start", "v_out", "t_amb"] {
        assert!(has(name), "{name} missing");
    }
    assert!(!has("t_out") && !has("factor"));
    assert_eq!(s.free_state(st), fmi2OK);
}

#[test]
fn t_follows_the_states_model_exchange_sets() {
    let api = fmu_api!(thermal_plant);
    let me = fmu_me_api!(thermal_plant);
    let guid = description::guid::<ThermalPlant>().expect("guid");
    let rec = Recorder::new();
    let s = testing_me::instantiate(&api, "plant", &guid, &rec, false).expect("instantiate");
    let m = Me { me: &me, s: &s };
    assert_eq!(s.set_real(vr::T_START, 30.0), fmi2OK);
    assert_eq!(s.init(0.0), fmi2OK);
    assert_eq!(agrees(&s, "ME initialized"), 30.0);
    m.event_iteration().expect("event iteration");
    assert_eq!(m.enter_continuous_time_mode(), fmi2OK);
    assert_eq!(m.set_time(0.25), fmi2OK);
    assert_eq!(agrees(&s, "ME time set"), 30.0);
    assert_eq!(m.set_states(&[27.5]), fmi2OK);
    assert_eq!(agrees(&s, "ME state set"), 27.5);
    assert_eq!(m.states(1), Ok(vec![27.5]));
    // A state below absolute zero is refused and changes nothing.
    assert_eq!(m.set_states(&[-300.0]), fmi2Error);
    assert_eq!(agrees(&s, "ME state refused"), 27.5);
}

/// With logging on, `fmi2GetReal` takes the full path; it reads the same field.
#[test]
fn t_reads_the_same_with_logging_on() {
    let api = fmu_api!(thermal_plant);
    let rec = Recorder::new();
    let guid = description::guid::<ThermalPlant>().expect("guid");
    let s = Slave::instantiate(&api, "plant", &guid, &rec, true).expect("instantiate");
    assert_eq!(s.setup(0.0), fmi2OK);
    assert_eq!(s.enter_init(), fmi2OK);
    assert_eq!(s.set_real(vr::T_START, 21.0), fmi2OK);
    assert_eq!(agrees(&s, "logging on"), 21.0);
    assert_eq!(s.exit_init(), fmi2OK);
    assert_eq!(s.do_step(0.0, 1.0), fmi2OK);
    let _ = agrees(&s, "logging on, stepped");
    let status: fmi2Status = s.set_debug_logging(false, &[]);
    assert_eq!(status, fmi2OK);
    let _ = agrees(&s, "logging off again");
}
