//! Through the C functions: every parameter and input of PeltierPlant has a documented range
//! (`peltier_plant::physics`); outside it the call returns fmi2Error with the range's own
//! message, which names the variable, its value and the range, and after a refused
//! `fmi2ExitInitializationMode` every getter answers without a panic, from the start values
//! (the current getter once panicked there, in `f64::clamp`).

use fmi2_export::fmi2::fmi2Status::fmi2OK;
use fmi2_export::fmu_api;
use fmi2_export::testing::{self, check_input_range, check_parameter_range, Slave};
use peltier_plant::physics as params;
use peltier_plant::{vr, PeltierPlant};
use thermoreg::params::Range;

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
        testing::check_description_states::<PeltierPlant>(name, &format!("range {}", r.describe()));
    }
}

#[test]
fn each_parameter_range_admits_its_ends_and_refuses_beyond_with_a_message() {
    let api = fmu_api!(peltier_plant);
    for (name, vr, r) in PARAMETERS {
        let prepare = |s: &Slave| inside_ok(s, name);
        let message = |x| r.check(name, x).unwrap_err().to_string();
        check_parameter_range::<PeltierPlant>(&api, prepare, vr, &r.ends(), &r.beyond(), message);
    }
}

#[test]
fn each_input_range_admits_its_ends_and_refuses_beyond_with_a_message() {
    let api = fmu_api!(peltier_plant);
    // T and T_hs are the state; I follows V_out at once (direct feedthrough).
    let state = |s: &Slave| {
        let x = s.get_reals(&[vr::T, vr::T_HS]).expect("T, T_hs");
        x.iter().map(|x| x.to_bits()).collect()
    };
    for (name, vr, r) in INPUTS {
        let message = |x| r.check_input(name, x).unwrap_err();
        check_input_range::<PeltierPlant>(&api, |_| {}, vr, &r.ends(), &r.beyond(), message, state);
    }
}

/// A refused initialization: every getter answers, the outputs are those of the start values.
#[test]
fn getters_after_a_refused_initialization_do_not_compute_with_the_refused_set() {
    let api = fmu_api!(peltier_plant);
    for (name, vr, _) in PARAMETERS {
        // V_max negative or NaN panicked in f64::clamp (output I).
        let bad: &[f64] = if name == "V_max" {
            &[-1.0, f64::NAN, -1e300, 1e300]
        } else {
            &[f64::NAN, -1e300, 1e300]
        };
        for &x in bad {
            testing::check_refused_init_keeps_start_outputs::<PeltierPlant>(
                &api,
                |_| {},
                name,
                vr,
                x,
            );
        }
    }
}
