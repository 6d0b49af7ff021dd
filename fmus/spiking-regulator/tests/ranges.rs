//! Through the C functions: every parameter and input of SpikingRegulator has a documented
//! range (`thermoreg::params`); outside it the call returns fmi2Error with the range's own
//! message, which names the variable, its value and the range, and after a refused
//! `fmi2ExitInitializationMode` every getter answers without a panic, from the start values.

use fmi2_export::fmi2::fmi2Status::{fmi2Error, fmi2OK};
use fmi2_export::testing::{self, output_bits, Recorder, Slave};
use fmi2_export::{fmu_api, Causality, Model, VarType};
use spiking_regulator::{vr, SpikingRegulator};
use thermoreg::params::{self, Range};

/// The documented range of each Real parameter, by variable name.
fn range_of(name: &str) -> Range {
    match name {
        "Vcc" => params::SUPPLY_VOLTAGE,
        "V_A" | "V_on" | "V_off" => params::NODE_VOLTAGE,
        "V_B" | "V_th" => params::SIGNED_VOLTAGE,
        "V_switch" => params::SWITCH_THRESHOLD,
        "Kp" => params::TRANSCONDUCTANCE,
        "B" => params::BETA,
        "T_ref" => params::SENSED_TEMPERATURE,
        "K" => params::FEEDFORWARD_GAIN,
        "R25" => params::RESISTANCE,
        n if n.starts_with('R') => params::RESISTANCE,
        n if n.starts_with('C') => params::CAPACITANCE,
        other => panic!("no range for `{other}`"),
    }
}

fn real_parameters() -> impl Iterator<Item = &'static fmi2_export::Variable<SpikingRegulator>> {
    SpikingRegulator::VARIABLES
        .iter()
        .filter(|v| v.causality == Causality::Parameter && v.var_type() == VarType::Real)
}

/// Every Real parameter declares its range in its description (the modelDescription.xml has
/// no min/max: fmi2-export's variable table does not declare them), and so do the inputs.
#[test]
fn every_description_states_the_range() {
    for v in real_parameters() {
        let range = format!("range {}", range_of(v.name).describe());
        testing::check_description_states::<SpikingRegulator>(v.name, &range);
    }
    for name in ["T_core", "T_amb"] {
        let range = params::SENSED_TEMPERATURE.describe();
        testing::check_description_states::<SpikingRegulator>(name, &range);
    }
}

#[test]
fn each_parameter_range_admits_its_ends_and_refuses_beyond_with_a_message() {
    let api = fmu_api!(spiking_regulator);
    // K is tunable: its setter checks the range (tuned_k_outside_its_range_is_refused).
    for v in real_parameters().filter(|v| v.name != "K") {
        let r = range_of(v.name);
        // After an open 0 the smallest normal f64, which leaves room below it.
        let mut inside = r.ends().to_vec();
        if r.min_open && r.min == 0.0 {
            inside[0] = f64::MIN_POSITIVE;
        }
        // V_on, V_off and V_switch are also ordered (V_switch < V_off < V_on): their ends
        // alone would break that order; tests/params.rs covers them with the order kept.
        if matches!(v.name, "V_on" | "V_off" | "V_switch") {
            inside.clear();
        }
        let message = |x| r.check(v.name, x).unwrap_err().to_string();
        let vr = v.value_reference;
        testing::check_parameter_range::<SpikingRegulator>(
            &api,
            |_| {},
            vr,
            &inside,
            &r.beyond(),
            message,
        );
    }
}

/// Vcc >= 1e155 returned OK with V_out = 0 and no spikes (the MOSFET's square law overflowed).
#[test]
fn vcc_1e155_is_refused() {
    let api = fmu_api!(spiking_regulator);
    let message = |x| {
        params::SUPPLY_VOLTAGE
            .check("Vcc", x)
            .unwrap_err()
            .to_string()
    };
    testing::check_parameter_range::<SpikingRegulator>(
        &api,
        |_| {},
        vr::VCC,
        &[],
        &[1e155],
        message,
    );
}

/// The inputs: the range's ends step; beyond them, NaN and the infinities (and T_core = 1e300
/// degC, which gave the outputs of 1000 degC) fail the step with a message, and the state is
/// left as it was.
#[test]
fn input_temperatures_outside_their_range_fail_the_step() {
    let api = fmu_api!(spiking_regulator);
    let r = params::SENSED_TEMPERATURE;
    let feedforward = |s: &Slave| assert_eq!(s.set_boolean(vr::FEEDFORWARD, true), fmi2OK);
    let inside = [r.min, r.max, 39.0];
    let refused = [1000.0, r.beyond()[1], r.beyond()[0]];
    for (name, input) in [("T_core", vr::T_CORE), ("T_amb", vr::T_AMB)] {
        let message = |x| r.check_input(name, x).unwrap_err();
        let state = output_bits::<SpikingRegulator>;
        testing::check_input_range::<SpikingRegulator>(
            &api,
            feedforward,
            input,
            &inside,
            &refused,
            message,
            state,
        );
    }
}

/// K is tunable: its setter checks the range, before initialization and between steps.
#[test]
fn tuned_k_outside_its_range_is_refused() {
    let api = fmu_api!(spiking_regulator);
    let rec = Recorder::new();
    let r = params::FEEDFORWARD_GAIN;
    for k in r.ends() {
        assert_eq!(
            testing::exit_init_with::<SpikingRegulator>(&api, &rec, |_| {}, vr::K, k),
            fmi2OK
        );
    }
    for k in r.beyond().into_iter().chain(testing::NOT_FINITE) {
        let s = testing::in_initialization_mode::<SpikingRegulator>(&api, &rec);
        assert_eq!(s.set_real(vr::K, k), fmi2Error);
        rec.expect_error(&[
            "fmi2SetReal",
            &format!("`K` = {}", params::show(k)),
            "[-100, 100]",
        ]);
    }
    let s = testing::instance::<SpikingRegulator>(&api, &rec);
    assert_eq!(s.init(0.0), fmi2OK);
    assert_eq!(s.do_step(0.0, 0.1), fmi2OK);
    assert_eq!(s.set_real(vr::K, 100.0), fmi2OK);
    assert_eq!(s.set_real(vr::K, -100.0), fmi2OK);
    for k in [r.beyond()[1], 1e300, f64::NAN] {
        let saved = s.get_state().expect("state");
        assert_eq!(s.set_real(vr::K, k), fmi2Error);
        rec.expect_error(&["fmi2SetReal", "`K`", "[-100, 100]"]);
        assert_eq!(s.get_real(vr::K), Ok(-100.0));
        assert_eq!(s.set_state(saved), fmi2OK);
        assert_eq!(s.free_state(saved), fmi2OK);
    }
}

/// A refused initialization: no panic in any getter (which would turn the instance Fatal), the
/// refusal logged with its reason, the outputs those of the start values, and the instance
/// usable again after a reset.
#[test]
fn getters_after_a_refused_initialization_do_not_compute_with_the_refused_set() {
    let api = fmu_api!(spiking_regulator);
    let cases: [(u32, f64, &str); 8] = [
        (vr::VCC, -10.0, "Vcc"),
        (vr::VCC, f64::NAN, "Vcc"),
        (vr::VCC, 1e155, "Vcc"),
        (vr::R1 + 4, 0.0, "R5"),
        (vr::R1 + 3, f64::INFINITY, "R4"),
        (vr::V_A, f64::NAN, "V_A"),
        (vr::V_OFF, 8.0, "V_off"),
        (vr::KP, f64::NAN, "Kp"),
    ];
    for (vr, x, name) in cases {
        testing::check_refused_init_keeps_start_outputs::<SpikingRegulator>(
            &api,
            |_| {},
            name,
            vr,
            x,
        );
    }
}
