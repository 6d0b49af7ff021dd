//! The output `V_out` is a field of the model that `fmi2GetReal` reads by one load
//! (`Value::output_field`): on every path that changes the engine (initialization, the step,
//! `K`, Model Exchange's state and event updates, restored states, a reset) and before it
//! exists (the parameters as they are set) it must equal what `SpikingRegulator::v_out`
//! computes from the model, bit for bit, read through the quick path (logging off) and the
//! full path (logging on, several values); and it must be `(1 + R4/R5) V_LP`, computed here
//! from what `fmi2GetReal` reports of V_LP, R4 and R5.

use fmi2_export::fmi2::fmi2Status::{fmi2Error, fmi2OK};
use fmi2_export::testing::{Api, Recorder, Slave};
use fmi2_export::testing_me::{self, Me};
use fmi2_export::{description, fmu_api, fmu_me_api};
use spiking_regulator::{vr, SpikingRegulator, MODEL_A, MODEL_B};

const R4: u32 = vr::R1 + 3;
const R5: u32 = vr::R1 + 4;

/// `fmi2GetReal` of `V_out` (alone, the quick path; with `V_LP`, the full path) has the bits
/// of `v_out()` of the model behind the instance; returns the value.
fn agrees(s: &Slave, what: &str) -> f64 {
    // SAFETY: `s` is an instance of this crate's FMU, SpikingRegulator.
    let formula = unsafe { s.model::<SpikingRegulator>() }.v_out();
    let quick = s
        .get_real(vr::V_OUT)
        .unwrap_or_else(|e| panic!("{what}: V_out: {e:?}"));
    let full = s.get_reals(&[vr::V_LP, vr::V_OUT]).expect("V_LP, V_out")[1];
    assert_eq!(quick.to_bits(), formula.to_bits(), "{what}: quick path");
    assert_eq!(full.to_bits(), formula.to_bits(), "{what}: full path");
    quick
}

/// After initialization: `V_out = (1 + R4/R5) V_LP` (eq. vout) of the values reported.
fn is_eq_vout(s: &Slave, what: &str) -> f64 {
    let v_out = agrees(s, what);
    let r = s.get_reals(&[R4, R5, vr::V_LP]).expect("R4, R5, V_LP");
    assert_eq!(
        v_out.to_bits(),
        ((1.0 + r[0] / r[1]) * r[2]).to_bits(),
        "{what}"
    );
    v_out
}

fn slave<'a>(api: &'a Api, rec: &Recorder, logging_on: bool) -> Slave<'a> {
    let guid = description::guid::<SpikingRegulator>().expect("guid");
    Slave::instantiate(api, "regulator", &guid, rec, logging_on).expect("instantiate")
}

/// Before initialization V_out is +0 whatever the parameters (V_LP = 0); then every step,
/// a new K, a restore, a deserialization and a reset.
#[test]
fn v_out_follows_parameters_steps_k_restores_and_resets() {
    let api = fmu_api!(spiking_regulator);
    let rec = Recorder::new();
    for logging_on in [false, true] {
        let s = slave(&api, &rec, logging_on);
        assert_eq!(s.setup(0.0), fmi2OK);
        assert_eq!(s.enter_init(), fmi2OK);
        assert_eq!(
            agrees(&s, "initialization mode").to_bits(),
            0.0f64.to_bits()
        );
        // Valid and invalid R4, R5 (the outputs then read those of the start values).
        for (r4, r5) in [
            (1e12, 1e-3),
            (1e-3, 1e12),
            (-1.0, 5.0),
            (f64::NAN, 1.0),
            (2e5, 3e3),
        ] {
            assert_eq!(s.set_real(R4, r4), fmi2OK);
            assert_eq!(s.set_real(R5, r5), fmi2OK);
            assert_eq!(agrees(&s, "R4, R5 set").to_bits(), 0.0f64.to_bits());
        }
        assert_eq!(s.set_integer(vr::MODEL, MODEL_B), fmi2OK);
        assert_eq!(s.set_boolean(vr::FEEDFORWARD, true), fmi2OK);
        assert_eq!(s.set_real(vr::T_CORE, 38.0), fmi2OK);
        assert_eq!(s.set_real(vr::T_AMB, 20.0), fmi2OK);
        assert_eq!(s.exit_init(), fmi2OK);
        assert_eq!(is_eq_vout(&s, "initialized").to_bits(), 0.0f64.to_bits());
        let mut t = 0.0;
        let h = 1e-3;
        for n in 0..300 {
            if n == 100 {
                assert_eq!(s.set_real(vr::K, 0.9), fmi2OK);
                let _ = is_eq_vout(&s, "K set");
            }
            assert_eq!(s.do_step(t, h), fmi2OK);
            t += h;
            let _ = is_eq_vout(&s, "step");
        }
        assert_ne!(agrees(&s, "stepped"), 0.0, "V_LP moved");
        let saved = s.get_state().expect("state");
        let bytes = s.serialize(saved).expect("serialize");
        let at_save = is_eq_vout(&s, "saved");
        assert_eq!(s.do_step(t, 0.5), fmi2OK);
        assert_ne!(is_eq_vout(&s, "after the save"), at_save);
        assert_eq!(s.set_state(saved), fmi2OK);
        assert_eq!(is_eq_vout(&s, "restored").to_bits(), at_save.to_bits());
        assert_eq!(s.do_step(t, 0.5), fmi2OK);
        let restored = s.deserialize(&bytes).expect("deserialize");
        assert_eq!(s.set_state(restored), fmi2OK);
        assert_eq!(is_eq_vout(&s, "deserialized").to_bits(), at_save.to_bits());
        // A refused step and a refused K leave it as it was.
        assert_eq!(s.set_real(vr::T_CORE, 1e300), fmi2OK);
        assert_eq!(s.do_step(t, 0.5), fmi2Error);
        assert_eq!(is_eq_vout(&s, "refused step").to_bits(), at_save.to_bits());
        assert_eq!(s.set_state(saved), fmi2OK);
        assert_eq!(s.set_real(vr::K, 1e3), fmi2Error);
        assert_eq!(is_eq_vout(&s, "refused K").to_bits(), at_save.to_bits());
        assert_eq!(s.reset(), fmi2OK);
        assert_eq!(s.setup(0.0), fmi2OK);
        assert_eq!(s.enter_init(), fmi2OK);
        assert_eq!(agrees(&s, "reset").to_bits(), 0.0f64.to_bits());
        // A refused initialization reads the start values' V_out.
        assert_eq!(s.set_integer(vr::MODEL, 5), fmi2Error);
        assert_eq!(s.reset(), fmi2OK);
        assert_eq!(s.set_real(R4, -1.0), fmi2OK);
        assert_eq!(s.setup(0.0), fmi2OK);
        assert_eq!(s.enter_init(), fmi2OK);
        assert_eq!(s.exit_init(), fmi2Error);
        assert_eq!(agrees(&s, "refused init").to_bits(), 0.0f64.to_bits());
        for st in [saved, restored] {
            assert_eq!(s.free_state(st), fmi2OK);
        }
    }
}

/// Model Exchange: the states the importer sets (V_LP among them) and the event iteration's
/// jumps move the output.
#[test]
fn v_out_follows_the_states_model_exchange_sets() {
    let api = fmu_api!(spiking_regulator);
    let me = fmu_me_api!(spiking_regulator);
    let guid = description::guid::<SpikingRegulator>().expect("guid");
    let rec = Recorder::new();
    for model in [MODEL_A, MODEL_B] {
        let s = testing_me::instantiate(&api, "me", &guid, &rec, false).expect("ME");
        assert_eq!(s.set_integer(vr::MODEL, model), fmi2OK);
        assert_eq!(s.set_real(vr::T_CORE, 38.0), fmi2OK);
        assert_eq!(s.init(0.0), fmi2OK);
        let m = Me { me: &me, s: &s };
        m.event_iteration().expect("event iteration");
        assert_eq!(m.enter_continuous_time_mode(), fmi2OK);
        let mut x = m.states(7).expect("states");
        // The last state is V_LP (the order of the derivatives in the table).
        x[6] = 0.25;
        assert_eq!(m.set_states(&x), fmi2OK);
        assert_eq!(s.get_real(vr::V_LP), Ok(0.25));
        assert_ne!(is_eq_vout(&s, "ME states set"), 0.0);
        // A state past V_on: the event iteration jumps (model B resets V1 and moves V_fb).
        let v_on = s.get_real(vr::V_ON).expect("V_on");
        x[0] = v_on + 0.01;
        x[6] = -0.125;
        assert_eq!(m.set_states(&x), fmi2OK);
        assert_eq!(m.enter_event_mode(), fmi2OK);
        m.event_iteration().expect("event iteration");
        assert_eq!(s.get_real(vr::V_LP), Ok(-0.125));
        let _ = is_eq_vout(&s, "ME event");
        assert_eq!(m.set_time(0.5), fmi2OK);
        let _ = is_eq_vout(&s, "ME time set");
    }
}
