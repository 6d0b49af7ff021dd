//! The FMI 2.0 conformance checks of fmi2-export, run on SpikingRegulator through its C
//! functions, plus the regulator's own refusals (parameter validation, non-finite inputs).

use fmi2_export::fmi2::fmi2Status::{fmi2Error, fmi2OK};
use fmi2_export::testing::{self, Recorder, Slave};
use fmi2_export::{description, fmu_api};
use spiking_regulator::{vr, SpikingRegulator, MODEL_A, MODEL_B};

#[test]
fn state_machine_refuses_every_illegal_call() {
    testing::check_state_machine::<SpikingRegulator>(&fmu_api!(spiking_regulator));
}

fn prepare_feedforward(s: &Slave) {
    assert_eq!(s.set_boolean(vr::FEEDFORWARD, true), fmi2OK);
    assert_eq!(s.set_real(vr::K, 0.9), fmi2OK);
    assert_eq!(s.init(0.0), fmi2OK);
}

/// Inputs that change every step, around T_set, so neurons 1 and 2 both spike.
fn drive(s: &Slave, k: usize) {
    assert_eq!(
        s.set_real(vr::T_CORE, 39.5 + 0.5 * (k as f64 / 10.0).sin()),
        fmi2OK
    );
    assert_eq!(s.set_real(vr::T_AMB, 20.0 + 0.01 * k as f64), fmi2OK);
}

#[test]
fn saved_and_serialized_states_continue_bit_for_bit_model_b() {
    testing::check_state_round_trip::<SpikingRegulator>(
        &fmu_api!(spiking_regulator),
        prepare_feedforward,
        drive,
        1e-2,
        100,
    );
}

#[test]
fn saved_and_serialized_states_continue_bit_for_bit_model_a() {
    let prepare = |s: &Slave| {
        assert_eq!(s.set_integer(vr::MODEL, MODEL_A), fmi2OK);
        prepare_feedforward(s);
    };
    testing::check_state_round_trip::<SpikingRegulator>(
        &fmu_api!(spiking_regulator),
        prepare,
        drive,
        1e-2,
        50,
    );
}

#[test]
fn instances_on_threads_do_not_interfere() {
    let prepare = |s: &Slave, id: usize| {
        assert_eq!(
            s.set_integer(vr::MODEL, if id & 1 == 0 { MODEL_A } else { MODEL_B }),
            fmi2OK
        );
        assert_eq!(s.set_boolean(vr::FEEDFORWARD, matches!(id, 0 | 3)), fmi2OK);
        assert_eq!(s.init(0.0), fmi2OK);
    };
    let drive = |s: &Slave, id: usize, k: usize| {
        assert_eq!(
            s.set_real(vr::T_CORE, 38.0 + id as f64 + 0.001 * k as f64),
            fmi2OK
        );
    };
    testing::check_threads::<SpikingRegulator>(
        &fmu_api!(spiking_regulator),
        4,
        prepare,
        drive,
        1e-3,
        1000,
    );
}

#[test]
fn model_description_file_is_up_to_date() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../modelDescription/SpikingRegulator.xml");
    testing::check_model_description_file::<SpikingRegulator>(&path);
}

fn slave<'a>(api: &'a testing::Api, rec: &Recorder, logging: bool) -> Slave<'a> {
    let guid = description::guid::<SpikingRegulator>().expect("guid");
    Slave::instantiate(api, "regulator", &guid, rec, logging).expect("instantiate")
}

#[test]
fn parameters_are_validated_at_exit_initialization_mode() {
    let api = fmu_api!(spiking_regulator);
    let rec = Recorder::new();
    let s = slave(&api, &rec, false);
    // DESIGN.md 3.3: the buffer switch threshold must lie below V_off.
    assert_eq!(s.set_real(vr::V_SWITCH, 1.5), fmi2OK);
    assert_eq!(s.setup(0.0), fmi2OK);
    assert_eq!(s.enter_init(), fmi2OK);
    assert_eq!(s.exit_init(), fmi2Error);
    rec.expect_error(&["fmi2ExitInitializationMode", "V_switch", "below V_off"]);
    assert_eq!(s.reset(), fmi2OK);
    assert_eq!(s.set_real(vr::C1, 0.0), fmi2OK);
    assert_eq!(s.setup(0.0), fmi2OK);
    assert_eq!(s.enter_init(), fmi2OK);
    assert_eq!(s.exit_init(), fmi2Error);
    rec.expect_error(&["C1", "outside its range", "[1e-15, 10] F"]);
    assert_eq!(s.reset(), fmi2OK);
    // The model code is checked as it is set.
    assert_eq!(s.set_integer(vr::MODEL, 2), fmi2Error);
    rec.expect_error(&["fmi2SetInteger", "model = 2"]);
    assert_eq!(s.reset(), fmi2OK);
    assert_eq!(s.init(0.0), fmi2OK);
}

#[test]
fn non_finite_input_is_refused_and_the_state_kept() {
    let api = fmu_api!(spiking_regulator);
    let rec = Recorder::new();
    let s = slave(&api, &rec, false);
    assert_eq!(s.init(0.0), fmi2OK);
    assert_eq!(s.set_real(vr::T_CORE, 39.83), fmi2OK);
    assert_eq!(s.do_step(0.0, 0.5), fmi2OK);
    let saved = s.get_state().expect("state");
    let before = testing::output_bits::<SpikingRegulator>(&s);
    assert_eq!(s.set_real(vr::T_CORE, f64::INFINITY), fmi2OK);
    assert_eq!(s.do_step(0.5, 0.5), fmi2Error);
    rec.expect_error(&["fmi2DoStep", "T_core", "not finite"]);
    assert_eq!(testing::output_bits::<SpikingRegulator>(&s), before);
    assert_eq!(s.set_state(saved), fmi2OK);
    assert_eq!(s.set_real(vr::T_CORE, 39.83), fmi2OK);
    assert_eq!(s.do_step(0.5, 0.5), fmi2OK);
    assert_eq!(s.free_state(saved), fmi2OK);
}

#[test]
fn k_is_tunable_between_steps_and_changes_u() {
    let api = fmu_api!(spiking_regulator);
    let rec = Recorder::new();
    let s = slave(&api, &rec, false);
    assert_eq!(s.set_boolean(vr::FEEDFORWARD, true), fmi2OK);
    assert_eq!(s.init(0.0), fmi2OK);
    assert_eq!(s.set_real(vr::T_AMB, 5.0), fmi2OK); // cold ambient: the feedforward buffer moves
    assert_eq!(s.do_step(0.0, 1.0), fmi2OK);
    assert_eq!(s.set_real(vr::K, 0.9), fmi2OK);
    let [u, u_fb, u_ff] = s
        .get_reals(&[vr::U, vr::U_FB, vr::U_FF])
        .expect("u")
        .try_into()
        .expect("three");
    assert!(
        u_ff.abs() > 1e-3,
        "u_ff = {u_ff}: the test needs a moving feedforward buffer"
    );
    assert!((u - (u_fb + 0.9 * u_ff)).abs() < 1e-15, "u = u_fb + K u_ff");
    assert_eq!(s.do_step(1.0, 1.0), fmi2OK);
    // A fixed parameter cannot be changed while stepping.
    assert_eq!(s.set_real(vr::R1, 1e3), fmi2Error);
    rec.expect_error(&["fmi2SetReal", "R1", "may not be set"]);
}

#[test]
fn spikes_are_logged_under_log_events_only_when_asked() {
    let api = fmu_api!(spiking_regulator);
    let rec = Recorder::new();
    let s = slave(&api, &rec, false);
    assert_eq!(s.init(0.0), fmi2OK);
    assert_eq!(s.set_real(vr::T_CORE, 39.83), fmi2OK);
    assert_eq!(s.do_step(0.0, 0.5), fmi2OK);
    assert!(rec.take().is_empty(), "nothing is logged with logging off");
    assert_eq!(s.set_debug_logging(true, &["logEvents"]), fmi2OK);
    assert_eq!(s.do_step(0.5, 0.5), fmi2OK);
    let logged = rec.take();
    assert!(
        logged
            .iter()
            .any(|r| r.category == "logEvents" && r.message.contains("event(s) in (0.5, 1]")),
        "{logged:?}"
    );
    assert!(
        logged.iter().all(|r| r.category == "logEvents"),
        "only the asked category: {logged:?}"
    );
    assert_eq!(s.set_debug_logging(true, &[]), fmi2OK);
    assert_eq!(s.do_step(1.0, 0.5), fmi2OK);
    assert!(rec
        .take()
        .iter()
        .any(|r| r.category == "logAll" && r.message.starts_with("fmi2DoStep")));
    assert_eq!(s.set_debug_logging(false, &[]), fmi2OK);
    rec.take(); // the trace of that very call
    assert_eq!(s.do_step(1.5, 0.5), fmi2OK);
    assert!(rec.take().is_empty());
}

#[test]
fn model_exchange_state_machine_refuses_every_illegal_call() {
    fmi2_export::testing_me::check_state_machine::<SpikingRegulator>(
        &fmu_api!(spiking_regulator),
        &fmi2_export::fmu_me_api!(spiking_regulator),
    );
}
