//! Through the C functions: every parameter and input of ThermalPlant has a documented range
//! (`thermoreg::params`); outside it the call returns fmi2Error with the range's own message,
//! which names the variable, its value and the range, and after a refused
//! `fmi2ExitInitializationMode` every getter answers without a panic, from the start values.

use fmi2_export::fmu_api;
use fmi2_export::testing::{self, check_input_range, check_parameter_range, output_bits};
use thermal_plant::{vr, ThermalPlant};
use thermoreg::params::{self, Range};

const PARAMETERS: [(&str, u32, Range); 3] = [
    ("alpha", vr::ALPHA, params::HEAT_EXCHANGE_RATE),
    ("gain", vr::GAIN, params::ACTUATOR_GAIN),
    ("T_start", vr::T_START, params::PLANT_TEMPERATURE),
];
const INPUTS: [(&str, u32, Range); 2] = [
    ("V_out", vr::V_OUT, params::ACTUATOR_VOLTAGE),
    ("T_amb", vr::T_AMB, params::PLANT_TEMPERATURE),
];

#[test]
fn every_description_states_the_range() {
    for (name, _, r) in PARAMETERS.iter().chain(&INPUTS) {
        testing::check_description_states::<ThermalPlant>(name, &format!("range {}", r.describe()));
    }
}

#[test]
fn each_parameter_range_admits_its_ends_and_refuses_beyond_with_a_message() {
    let api = fmu_api!(thermal_plant);
    for (name, vr, r) in PARAMETERS {
        let message = |x| r.check(name, x).unwrap_err().to_string();
        check_parameter_range::<ThermalPlant>(&api, |_| {}, vr, &r.ends(), &r.beyond(), message);
    }
}

#[test]
fn each_input_range_admits_its_ends_and_refuses_beyond_with_a_message() {
    let api = fmu_api!(thermal_plant);
    for (name, vr, r) in INPUTS {
        let message = |x| r.check_input(name, x).unwrap_err();
        let state = output_bits::<ThermalPlant>;
        check_input_range::<ThermalPlant>(&api, |_| {}, vr, &r.ends(), &r.beyond(), message, state);
    }
}

/// A refused initialization: every getter answers, the outputs are those of the start values.
#[test]
fn getters_after_a_refused_initialization_do_not_compute_with_the_refused_set() {
    let api = fmu_api!(thermal_plant);
    for (name, vr, _) in PARAMETERS {
        for x in [f64::NAN, -1e300, 1e300] {
            testing::check_refused_init_keeps_start_outputs::<ThermalPlant>(
                &api,
                |_| {},
                name,
                vr,
                x,
            );
        }
    }
}
