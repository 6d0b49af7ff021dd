//! AmbientProfile through its C functions: the four profiles against hand-computed values,
//! parameter refusals, and the conformance checks of fmi2-export.

use ambient_profile::{parse_table, vr, AmbientProfile, MODE_RAMP, MODE_STEPS, MODE_TABLE};
use fmi2_export::fmi2::fmi2Status::{fmi2Error, fmi2OK};
use fmi2_export::testing::{self, Recorder, Slave};
use fmi2_export::{description, fmu_api};

fn slave<'a>(api: &'a testing::Api, rec: &Recorder) -> Slave<'a> {
    let guid = description::guid::<AmbientProfile>().expect("guid");
    Slave::instantiate(api, "ambient", &guid, rec, false).expect("instantiate")
}

/// T_amb after each step of `h` up to `stop`, starting at `start`.
fn run(s: &Slave, start: f64, h: f64, n: usize) -> Vec<f64> {
    assert_eq!(s.init(start), fmi2OK);
    let mut out = vec![s.get_real(vr::T_AMB).expect("T_amb")];
    for k in 0..n {
        assert_eq!(s.do_step(start + k as f64 * h, h), fmi2OK);
        out.push(s.get_real(vr::T_AMB).expect("T_amb"));
    }
    out
}

#[test]
fn constant_is_t_start() {
    let api = fmu_api!(ambient_profile);
    let rec = Recorder::new();
    let s = slave(&api, &rec);
    assert_eq!(s.set_real(vr::T_START, 17.5), fmi2OK);
    assert_eq!(run(&s, 0.0, 1.0, 3), vec![17.5; 4]);
}

#[test]
fn ramp_of_the_paper_rises_linearly_from_0_to_80_degc_over_800_s() {
    let api = fmu_api!(ambient_profile);
    let rec = Recorder::new();
    let s = slave(&api, &rec);
    assert_eq!(s.set_integer(vr::MODE, MODE_RAMP), fmi2OK);
    assert_eq!(s.set_real(vr::T_START, 0.0), fmi2OK);
    assert_eq!(s.set_real(vr::T_END, 80.0), fmi2OK);
    assert_eq!(s.set_real(vr::TIME_START, 100.0), fmi2OK);
    assert_eq!(s.set_real(vr::TIME_END, 900.0), fmi2OK);
    let out = run(&s, 0.0, 50.0, 20);
    // Before t_start: T_start; between: 80 (t - 100) / 800; after t_end: T_end.
    for (k, v) in out.iter().enumerate() {
        let t = 50.0 * k as f64;
        let expected = (80.0 * (t - 100.0) / 800.0).clamp(0.0, 80.0);
        assert!((v - expected).abs() < 1e-12, "t = {t}: {v} vs {expected}");
    }
}

#[test]
fn steps_are_right_continuous_and_table_interpolates() {
    let api = fmu_api!(ambient_profile);
    let rec = Recorder::new();
    let table = "0:20; 100:30; 200:25";
    let s = slave(&api, &rec);
    assert_eq!(s.set_integer(vr::MODE, MODE_STEPS), fmi2OK);
    assert_eq!(s.set_string(vr::TABLE, table), fmi2OK);
    assert_eq!(
        run(&s, -50.0, 50.0, 6),
        vec![20.0, 20.0, 20.0, 30.0, 30.0, 25.0, 25.0]
    );
    assert_eq!(
        s.get_strings(&[vr::TABLE, vr::TABLE]),
        Ok(vec![table.to_string(), table.to_string()])
    );
    let s = slave(&api, &rec);
    assert_eq!(s.set_integer(vr::MODE, MODE_TABLE), fmi2OK);
    assert_eq!(s.set_string(vr::TABLE, table), fmi2OK);
    assert_eq!(
        run(&s, -50.0, 50.0, 6),
        vec![20.0, 20.0, 25.0, 30.0, 27.5, 25.0, 25.0]
    );
}

#[test]
fn bad_parameters_are_refused_at_exit_initialization_mode() {
    let api = fmu_api!(ambient_profile);
    let rec = Recorder::new();
    let s = slave(&api, &rec);
    let refuse = |setup: &dyn Fn(&Slave), needles: &[&str]| {
        assert_eq!(s.reset(), fmi2OK);
        setup(&s);
        assert_eq!(s.setup(0.0), fmi2OK);
        assert_eq!(s.enter_init(), fmi2OK);
        assert_eq!(s.exit_init(), fmi2Error);
        rec.expect_error(needles);
    };
    refuse(
        &|s| assert_eq!(s.set_integer(vr::MODE, 7), fmi2OK),
        &["fmi2ExitInitializationMode", "mode", "7"],
    );
    refuse(
        &|s| {
            assert_eq!(s.set_integer(vr::MODE, MODE_RAMP), fmi2OK);
            assert_eq!(s.set_real(vr::TIME_END, -1.0), fmi2OK);
        },
        &["t_end", "t_start"],
    );
    refuse(
        &|s| {
            assert_eq!(s.set_integer(vr::MODE, MODE_TABLE), fmi2OK);
            assert_eq!(s.set_string(vr::TABLE, "0:20; 0:30"), fmi2OK);
        },
        &["table", "increase strictly"],
    );
    refuse(
        &|s| {
            assert_eq!(s.set_integer(vr::MODE, MODE_STEPS), fmi2OK);
            assert_eq!(s.set_string(vr::TABLE, "0:twenty"), fmi2OK);
        },
        &["table", "not a number"],
    );
}

#[test]
fn table_parser() {
    assert_eq!(parse_table("0:1;2:3;"), Ok(vec![(0.0, 1.0), (2.0, 3.0)]));
    assert_eq!(parse_table(" 1.5 : -2e1 "), Ok(vec![(1.5, -20.0)]));
    assert!(parse_table("").is_err());
    assert!(parse_table("1").is_err());
    assert!(parse_table("0:inf").is_err());
    assert!(parse_table("2:0;1:0").is_err());
}

#[test]
fn state_machine_refuses_every_illegal_call() {
    testing::check_state_machine::<AmbientProfile>(&fmu_api!(ambient_profile));
}

#[test]
fn saved_and_serialized_states_continue_bit_for_bit() {
    let prepare = |s: &Slave| {
        assert_eq!(s.set_integer(vr::MODE, MODE_TABLE), fmi2OK);
        assert_eq!(s.set_string(vr::TABLE, "0:20;0.3:25;0.7:5"), fmi2OK);
        assert_eq!(s.init(0.0), fmi2OK);
    };
    testing::check_state_round_trip::<AmbientProfile>(
        &fmu_api!(ambient_profile),
        prepare,
        |_, _| {},
        1e-2,
        50,
    );
}

#[test]
fn model_description_file_is_up_to_date() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../modelDescription/AmbientProfile.xml");
    testing::check_model_description_file::<AmbientProfile>(&path);
}
