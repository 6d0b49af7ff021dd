//! ThermalPlant against independent computations of eq. 1.

use fmi2_export::fmi2::fmi2Status::{fmi2Error, fmi2OK};
use fmi2_export::testing::{Recorder, Slave};
use fmi2_export::{description, fmu_api};
use thermal_plant::{vr, ThermalPlant};

fn slave<'a>(api: &'a fmi2_export::testing::Api, rec: &Recorder) -> Slave<'a> {
    let guid = description::guid::<ThermalPlant>().expect("guid");
    Slave::instantiate(api, "plant", &guid, rec, false).expect("instantiate")
}

#[test]
fn constant_inputs_follow_the_closed_form_of_eq_1() {
    let api = fmu_api!(thermal_plant);
    let rec = Recorder::new();
    let s = slave(&api, &rec);
    assert_eq!(s.set_real(vr::T_START, 25.0), fmi2OK);
    assert_eq!(s.set_real(vr::ALPHA, 2.0), fmi2OK);
    assert_eq!(s.set_real(vr::GAIN, 2.0), fmi2OK);
    assert_eq!(s.init(0.0), fmi2OK);
    assert_eq!(s.get_real(vr::T), Ok(25.0));
    assert_eq!(s.set_real(vr::V_OUT, 1.5), fmi2OK);
    assert_eq!(s.set_real(vr::T_AMB, 20.0), fmi2OK);
    // 1000 steps of 1 ms to t = 1 s. Independent solution: T_eq = T_amb - gain V_out / alpha
    // = 18.5, T(1) = 18.5 + 6.5 e^{-2}. Each step's exact composition only adds rounding:
    // 1000 steps of a few ulps of 25 stay far below 1e-12.
    for k in 0..1000 {
        assert_eq!(s.do_step(k as f64 * 1e-3, 1e-3), fmi2OK);
    }
    let expected = 18.5 + 6.5 * (-2.0f64).exp();
    let t = s.get_real(vr::T).expect("T");
    assert!((t - expected).abs() < 1e-12, "T = {t}, expected {expected}");
}

#[test]
fn result_does_not_depend_on_the_step_size() {
    let api = fmu_api!(thermal_plant);
    let rec = Recorder::new();
    let run = |n: usize| {
        let s = slave(&api, &rec);
        assert_eq!(s.init(0.0), fmi2OK);
        assert_eq!(s.set_real(vr::V_OUT, 0.8), fmi2OK);
        let h = 2.0 / n as f64;
        for k in 0..n {
            assert_eq!(s.do_step(k as f64 * h, h), fmi2OK);
        }
        s.get_real(vr::T).expect("T")
    };
    let one = run(1);
    for n in [10, 1000, 20000] {
        assert!((run(n) - one).abs() < 1e-11, "n = {n}");
    }
}

#[test]
fn invalid_parameters_and_inputs_are_refused_with_a_message() {
    let api = fmu_api!(thermal_plant);
    let rec = Recorder::new();
    let s = slave(&api, &rec);
    assert_eq!(s.set_real(vr::ALPHA, -1.0), fmi2OK);
    assert_eq!(s.setup(0.0), fmi2OK);
    assert_eq!(s.enter_init(), fmi2OK);
    assert_eq!(s.exit_init(), fmi2Error);
    rec.expect_error(&["fmi2ExitInitializationMode", "alpha", "outside its range"]);
    assert_eq!(s.reset(), fmi2OK);
    assert_eq!(s.init(0.0), fmi2OK);
    assert_eq!(s.do_step(0.0, 0.5), fmi2OK);
    let saved = s.get_state().expect("state");
    let before = s.get_real(vr::T).expect("T");
    assert_eq!(s.set_real(vr::V_OUT, f64::NAN), fmi2OK);
    assert_eq!(s.do_step(0.5, 0.5), fmi2Error);
    rec.expect_error(&["fmi2DoStep", "V_out", "not finite"]);
    // The state is as it was; a restore brings the instance back to stepping.
    assert_eq!(s.get_real(vr::T), Ok(before));
    assert_eq!(s.set_state(saved), fmi2OK);
    assert_eq!(s.set_real(vr::V_OUT, 0.0), fmi2OK);
    assert_eq!(s.do_step(0.5, 0.5), fmi2OK);
    assert_eq!(s.free_state(saved), fmi2OK);
}
