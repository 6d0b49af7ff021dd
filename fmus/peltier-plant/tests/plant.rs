//! PeltierPlant through its C functions, against independent computations.

use fmi2_export::fmi2::fmi2Status::{fmi2Error, fmi2OK};
use fmi2_export::testing::{Api, Recorder, Slave};
use fmi2_export::{description, fmu_api};
use peltier_plant::{vr, PeltierPlant};

fn slave<'a>(api: &'a Api, rec: &Recorder) -> Slave<'a> {
    let guid = description::guid::<PeltierPlant>().expect("guid");
    Slave::instantiate(api, "plant", &guid, rec, false).expect("instantiate")
}

/// Runs 0..t_end in `n` equal steps; the inputs are a function of the step's start time,
/// piecewise constant on whole seconds, so every run sees the same input history when `n` is
/// a multiple of `t_end`. Returns (T, T_hs) at t_end.
fn run(api: &Api, rec: &Recorder, t_end: f64, n: usize) -> (f64, f64) {
    let s = slave(api, rec);
    assert_eq!(s.set_real(vr::T_START, 20.0), fmi2OK);
    assert_eq!(s.set_real(vr::T_HS_START, 30.0), fmi2OK);
    assert_eq!(s.init(0.0), fmi2OK);
    let h = t_end / n as f64;
    for k in 0..n {
        // Communication points as start + k h, so no float error accumulates.
        let t = k as f64 * h;
        let second = (t + 1e-9).floor();
        assert_eq!(s.set_real(vr::V_OUT, 14.0 * (0.7 * second).sin()), fmi2OK);
        assert_eq!(s.set_real(vr::T_AMB, 20.0 + 2.0 * second), fmi2OK);
        assert_eq!(s.do_step(t, h), fmi2OK);
    }
    let out = s.get_reals(&[vr::T, vr::T_HS]).expect("T, T_hs");
    (out[0], out[1])
}

#[test]
fn result_does_not_depend_on_the_communication_step() {
    // The step is exact, so only rounding separates step sizes: 20000 compositions of a few
    // ulps of 50 degC each stay below the stated tolerance of 1e-10 K. Inputs switch on whole
    // seconds (V_out crosses the 12 V limit and changes sign), each run sees the same inputs.
    let api = fmu_api!(peltier_plant);
    let rec = Recorder::new();
    let coarse = run(&api, &rec, 20.0, 20);
    for n in [200, 20_000] {
        let fine = run(&api, &rec, 20.0, n);
        assert!(
            (fine.0 - coarse.0).abs() < 1e-10 && (fine.1 - coarse.1).abs() < 1e-10,
            "n = {n}: {fine:?} vs {coarse:?}"
        );
    }
}

#[test]
fn zero_voltage_without_module_conduction_relaxes_exponentially() {
    let api = fmu_api!(peltier_plant);
    let rec = Recorder::new();
    let s = slave(&api, &rec);
    for (vr, x) in [
        (vr::K_TH, 0.0),
        (vr::C_CORE, 2.0),
        (vr::ALPHA_AMB, 0.5),
        (vr::T_START, 45.0),
    ] {
        assert_eq!(s.set_real(vr, x), fmi2OK);
    }
    assert_eq!(s.init(0.0), fmi2OK);
    assert_eq!(s.get_real(vr::T), Ok(45.0));
    assert_eq!(s.set_real(vr::T_AMB, 25.0), fmi2OK);
    for k in 0..1000 {
        assert_eq!(s.do_step(k as f64 * 4e-3, 4e-3), fmi2OK);
    }
    // T(4 s) = 25 + 20 exp(-0.5 / 2 * 4); the sink (I = 0, K_th = 0) relaxes on its own.
    let expected = 25.0 + 20.0 * (-1.0f64).exp();
    let t = s.get_real(vr::T).expect("T");
    assert!((t - expected).abs() < 1e-12, "T = {t}, expected {expected}");
}

#[test]
fn current_output_follows_v_out_through_the_voltage_limit() {
    let api = fmu_api!(peltier_plant);
    let rec = Recorder::new();
    let s = slave(&api, &rec);
    assert_eq!(s.init(0.0), fmi2OK);
    // Defaults: R_el = 2 Ohm, V_max = 12 V.
    for (v, i) in [(3.0, 1.5), (-5.0, -2.5), (30.0, 6.0), (-12.5, -6.0)] {
        assert_eq!(s.set_real(vr::V_OUT, v), fmi2OK);
        assert_eq!(s.get_real(vr::I), Ok(i), "V_out = {v}");
    }
}

#[test]
fn cooling_holds_the_core_below_a_hot_ambient() {
    // Sign convention shared with ThermalPlant: V_out > 0 cools. At T_amb = 60 degC the
    // default plant settles at 39.8 degC with V_out = 2.966 V (PeltierParams::default), and
    // at the ambient with V_out = 0. 300 s are 39 time constants of the slowest mode.
    let api = fmu_api!(peltier_plant);
    let rec = Recorder::new();
    let settle = |v: f64| {
        let s = slave(&api, &rec);
        assert_eq!(s.init(0.0), fmi2OK);
        assert_eq!(s.set_real(vr::T_AMB, 60.0), fmi2OK);
        assert_eq!(s.set_real(vr::V_OUT, v), fmi2OK);
        assert_eq!(s.do_step(0.0, 300.0), fmi2OK);
        s.get_real(vr::T).expect("T")
    };
    assert!((settle(2.966) - 39.8).abs() < 0.02);
    assert!((settle(0.0) - 60.0).abs() < 1e-9);
}

#[test]
fn invalid_parameters_and_inputs_are_refused_with_a_message() {
    let api = fmu_api!(peltier_plant);
    let rec = Recorder::new();
    let s = slave(&api, &rec);
    assert_eq!(s.set_real(vr::C_CORE, -1.0), fmi2OK);
    assert_eq!(s.setup(0.0), fmi2OK);
    assert_eq!(s.enter_init(), fmi2OK);
    assert_eq!(s.exit_init(), fmi2Error);
    rec.expect_error(&["fmi2ExitInitializationMode", "C_core", "outside its range"]);

    assert_eq!(s.reset(), fmi2OK);
    assert_eq!(s.set_real(vr::S, 0.5), fmi2OK);
    assert_eq!(s.set_real(vr::R_EL, 0.2), fmi2OK);
    assert_eq!(s.init(0.0), fmi2Error);
    rec.expect_error(&["fmi2ExitInitializationMode", "run away"]);

    assert_eq!(s.reset(), fmi2OK);
    assert_eq!(s.set_real(vr::T_HS_START, f64::INFINITY), fmi2OK);
    assert_eq!(s.init(0.0), fmi2Error);
    rec.expect_error(&["fmi2ExitInitializationMode", "T_hs_start", "finite"]);

    assert_eq!(s.reset(), fmi2OK);
    assert_eq!(s.init(0.0), fmi2OK);
    assert_eq!(s.set_real(vr::V_OUT, 3.0), fmi2OK);
    assert_eq!(s.do_step(0.0, 0.5), fmi2OK);
    let saved = s.get_state().expect("state");
    let before = s.get_reals(&[vr::T, vr::T_HS]).expect("T, T_hs");
    assert_eq!(s.set_real(vr::T_AMB, f64::NAN), fmi2OK);
    assert_eq!(s.do_step(0.5, 0.5), fmi2Error);
    rec.expect_error(&["fmi2DoStep", "T_amb", "not finite"]);
    // The state is as it was; a restore brings the instance back to stepping.
    assert_eq!(s.get_reals(&[vr::T, vr::T_HS]), Ok(before));
    assert_eq!(s.set_state(saved), fmi2OK);
    assert_eq!(s.set_real(vr::T_AMB, 20.0), fmi2OK);
    assert_eq!(s.do_step(0.5, 0.5), fmi2OK);
    assert_eq!(s.free_state(saved), fmi2OK);
}
