//! Issue 8 through the C functions: every parameter and input of PeltierPlant has a documented
//! range (`peltier_plant::physics`); outside it the call returns fmi2Error with a message naming the
//! variable, its value and the range (item 8), and after a refused
//! `fmi2ExitInitializationMode` every getter answers without a panic, from the start values
//! (item 6).

use std::os::raw::c_int;

use fmi2_export::fmi2::fmi2Status::{self, fmi2Error, fmi2Fatal, fmi2OK};
use fmi2_export::testing::{self, Api, Recorder, Slave};
use fmi2_export::{description, fmu_api, Model, VarType};
use peltier_plant::physics as params;
use peltier_plant::{vr, PeltierPlant};
use thermoreg::params::{show, Range};

fn slave<'a>(api: &'a Api, rec: &Recorder) -> Slave<'a> {
    let guid = description::guid::<PeltierPlant>().expect("guid");
    Slave::instantiate(api, "plant", &guid, rec, false).expect("instantiate")
}

fn next_up(x: f64) -> f64 {
    if x == 0.0 {
        f64::from_bits(1)
    } else if x > 0.0 {
        f64::from_bits(x.to_bits() + 1)
    } else {
        f64::from_bits(x.to_bits() - 1)
    }
}

fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

/// The ends inside (an open end: the next f64) and the values just beyond them.
fn edges(r: &Range) -> ([f64; 2], [f64; 2]) {
    let low = if r.min_open { next_up(r.min) } else { r.min };
    let out_low = if r.min_open { r.min } else { next_down(r.min) };
    ([low, r.max], [out_low, next_up(r.max)])
}

const PARAMETERS: [(&str, u32, Range); 11] = [
    ("S", vr::S, params::SEEBECK),
    ("R_pe", vr::R_PE, params::MODULE_RESISTANCE),
    ("K_th", vr::K_TH, params::MODULE_CONDUCTANCE),
    ("R_el", vr::R_EL, params::TRANSRESISTANCE),
    ("V_max", vr::V_MAX, params::VOLTAGE_LIMIT),
    ("C_core", vr::C_CORE, params::HEAT_CAPACITY),
    ("alpha_amb", vr::ALPHA_AMB, params::CONDUCTANCE),
    ("C_hs", vr::C_HS, params::HEAT_CAPACITY),
    ("G_hs", vr::G_HS, params::CONDUCTANCE),
    ("T_start", vr::T_START, params::TEMPERATURE),
    ("T_hs_start", vr::T_HS_START, params::TEMPERATURE),
];
const INPUTS: [(&str, u32, Range); 2] = [
    ("V_out", vr::V_OUT, params::V_OUT),
    ("T_amb", vr::T_AMB, params::TEMPERATURE),
];

/// The parameters whose range ends would make the balances run away at the driver's current
/// limit (the stability rule of `PeltierParams::validate`, checked after the ranges): their
/// ends are tested with a driver that cannot push more than about 1 A.
fn inside_ok(s: &Slave, name: &str) {
    match name {
        "S" | "V_max" => assert_eq!(s.set_real(vr::R_EL, 1e6), fmi2OK),
        "R_el" => assert_eq!(s.set_real(vr::V_MAX, 1e-3), fmi2OK),
        _ => {}
    }
}

#[test]
fn every_description_states_the_range() {
    for (name, _, r) in PARAMETERS.iter().chain(&INPUTS) {
        let v = PeltierPlant::VARIABLES
            .iter()
            .find(|v| v.name == *name)
            .unwrap();
        assert!(
            v.description.contains(&format!("range {}", r.describe())),
            "`{name}`: {:?} lacks {}",
            v.description,
            r.describe()
        );
    }
}

fn exit_with(api: &Api, rec: &Recorder, name: &str, vr: u32, x: f64) -> fmi2Status {
    let s = slave(api, rec);
    assert_eq!(s.setup(0.0), fmi2OK);
    assert_eq!(s.enter_init(), fmi2OK);
    inside_ok(&s, name);
    assert_eq!(s.set_real(vr, x), fmi2OK);
    s.exit_init()
}

#[test]
fn each_parameter_range_admits_its_ends_and_refuses_beyond_with_a_message() {
    let api = fmu_api!(peltier_plant);
    let rec = Recorder::new();
    for (name, vr, r) in PARAMETERS {
        let (inside, outside) = edges(&r);
        for x in inside {
            assert_eq!(
                exit_with(&api, &rec, name, vr, x),
                fmi2OK,
                "{name} = {x:e}: {:#?}",
                rec.take()
            );
        }
        for x in outside {
            assert_eq!(
                exit_with(&api, &rec, name, vr, x),
                fmi2Error,
                "{name} = {x:e}"
            );
            rec.expect_error(&[
                "fmi2ExitInitializationMode",
                &format!("`{name}` = {}", show(x)),
                "outside its range",
                &r.describe(),
            ]);
        }
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(exit_with(&api, &rec, name, vr, x), fmi2Error);
            rec.expect_error(&[
                "fmi2ExitInitializationMode",
                &format!("`{name}` = {x}"),
                "must be finite",
                &r.describe(),
            ]);
        }
    }
}

#[test]
fn each_input_range_admits_its_ends_and_refuses_beyond_with_a_message() {
    let api = fmu_api!(peltier_plant);
    let rec = Recorder::new();
    for (name, input, r) in INPUTS {
        let s = slave(&api, &rec);
        assert_eq!(s.init(0.0), fmi2OK);
        let (inside, outside) = edges(&r);
        let mut t = 0.0;
        for x in inside {
            assert_eq!(s.set_real(input, x), fmi2OK);
            assert_eq!(
                s.do_step(t, 0.1),
                fmi2OK,
                "{name} = {x:e}: {:#?}",
                rec.take()
            );
            t += 0.1;
        }
        let saved = s.get_state().expect("state");
        // T and T_hs are the state; I follows V_out at once (direct feedthrough).
        let before = s.get_reals(&[vr::T, vr::T_HS]);
        for x in outside.into_iter().chain([1e300, -1e300]) {
            assert_eq!(s.set_real(input, x), fmi2OK);
            assert_eq!(s.do_step(t, 0.1), fmi2Error, "{name} = {x:e}");
            rec.expect_error(&[
                "fmi2DoStep",
                &format!("input `{name}` = {} {}", show(x), r.unit),
                "outside its range",
                &r.describe(),
            ]);
            assert_eq!(s.get_reals(&[vr::T, vr::T_HS]), before);
            assert_eq!(s.set_state(saved), fmi2OK);
        }
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(s.set_real(input, x), fmi2OK);
            assert_eq!(s.do_step(t, 0.1), fmi2Error);
            rec.expect_error(&["fmi2DoStep", name, "not finite", &r.describe()]);
            assert_eq!(s.set_state(saved), fmi2OK);
        }
        assert_eq!(s.free_state(saved), fmi2OK);
    }
}

/// Every getter of every variable, one value reference at a time; all must answer fmi2OK.
fn read_everything(s: &Slave) {
    for v in PeltierPlant::VARIABLES {
        let vrs = [v.value_reference];
        let status = match v.var_type() {
            VarType::Real => s.get_reals(&vrs).err(),
            VarType::Integer => s.get_integers(&vrs).err(),
            VarType::Boolean => s.get_booleans(&vrs).err(),
            VarType::String => s.get_strings(&vrs).err(),
        };
        assert_eq!(status, None, "getter of `{}`", v.name);
    }
}

/// Item 6: refused exit-init, then every getter: no panic, the refusal logged, the outputs
/// those of the start values.
#[test]
fn getters_after_a_refused_initialization_do_not_compute_with_the_refused_set() {
    let api = fmu_api!(peltier_plant);
    let rec = Recorder::new();
    let fresh = slave(&api, &rec);
    assert_eq!(fresh.setup(0.0), fmi2OK);
    assert_eq!(fresh.enter_init(), fmi2OK);
    let start = testing::output_bits::<PeltierPlant>(&fresh);
    for (name, vr, _) in PARAMETERS {
        // The case: V_max negative or NaN panicked in f64::clamp (output I).
        let bad: &[f64] = if name == "V_max" {
            &[-1.0, f64::NAN, -1e300, 1e300]
        } else {
            &[f64::NAN, -1e300, 1e300]
        };
        for &x in bad {
            let s = slave(&api, &rec);
            assert_eq!(s.setup(0.0), fmi2OK);
            assert_eq!(s.enter_init(), fmi2OK);
            assert_eq!(s.set_real(vr, x), fmi2OK);
            assert_eq!(s.exit_init(), fmi2Error);
            rec.expect_error(&["fmi2ExitInitializationMode", &format!("`{name}`")]);
            read_everything(&s);
            assert_eq!(
                testing::output_bits::<PeltierPlant>(&s),
                start,
                "{name} = {x}"
            );
            let records = rec.take();
            assert!(
                records.iter().all(|r| r.status != fmi2Fatal as c_int),
                "{records:#?}"
            );
        }
    }
}
