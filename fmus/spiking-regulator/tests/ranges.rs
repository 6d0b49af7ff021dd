//! Issue 8 through the C functions: every parameter and input of SpikingRegulator has a
//! documented range (`thermoreg::params`); outside it the call returns fmi2Error with a message
//! naming the variable, its value and the range (item 8), and after a refused
//! `fmi2ExitInitializationMode` every getter answers without a panic, from the start values
//! (item 6).

use std::os::raw::c_int;

use fmi2_export::fmi2::fmi2Status::{self, fmi2Error, fmi2OK};
use fmi2_export::testing::{self, Recorder, Slave};
use fmi2_export::{description, fmu_api, Causality, Model, VarType};
use spiking_regulator::{vr, SpikingRegulator};
use thermoreg::params::{self, Range};

fn slave<'a>(api: &'a fmi2_export::testing::Api, rec: &Recorder) -> Slave<'a> {
    let guid = description::guid::<SpikingRegulator>().expect("guid");
    Slave::instantiate(api, "regulator", &guid, rec, false).expect("instantiate")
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
        let range = range_of(v.name).describe();
        assert!(
            v.description.contains(&format!("range {range}")),
            "`{}`: {:?} lacks {range}",
            v.name,
            v.description
        );
    }
    for name in ["T_core", "T_amb"] {
        let v = SpikingRegulator::VARIABLES
            .iter()
            .find(|v| v.name == name)
            .unwrap();
        assert!(v
            .description
            .contains(&params::SENSED_TEMPERATURE.describe()));
    }
}

/// Sets one parameter in initialization mode and exits it.
fn exit_with(api: &fmi2_export::testing::Api, rec: &Recorder, vr: u32, x: f64) -> fmi2Status {
    let s = slave(api, rec);
    assert_eq!(s.setup(0.0), fmi2OK);
    assert_eq!(s.enter_init(), fmi2OK);
    assert_eq!(s.set_real(vr, x), fmi2OK);
    s.exit_init()
}

#[test]
fn each_parameter_range_admits_its_ends_and_refuses_beyond_with_a_message() {
    let api = fmu_api!(spiking_regulator);
    let rec = Recorder::new();
    // K is tunable: its setter checks the range (tuned_k_outside_its_range_is_refused).
    for v in real_parameters().filter(|v| v.name != "K") {
        let r = range_of(v.name);
        let low = match (r.min_open, r.min == 0.0) {
            (false, _) => r.min,
            (true, true) => f64::MIN_POSITIVE,
            (true, false) => next_up(r.min),
        };
        // V_on, V_off and V_switch are also ordered (V_switch < V_off < V_on): their ends
        // alone would break that order; tests/params.rs covers them with the order kept.
        if !matches!(v.name, "V_on" | "V_off" | "V_switch") {
            for x in [low, r.max] {
                assert_eq!(
                    exit_with(&api, &rec, v.value_reference, x),
                    fmi2OK,
                    "`{}` = {x:e} is inside {}: {:#?}",
                    v.name,
                    r.describe(),
                    rec.take()
                );
            }
        }
        let out_low = if r.min_open { r.min } else { next_down(r.min) };
        for x in [out_low, next_up(r.max)] {
            assert_eq!(exit_with(&api, &rec, v.value_reference, x), fmi2Error);
            rec.expect_error(&[
                "fmi2ExitInitializationMode",
                &format!("`{}` = {}", v.name, params::show(x)),
                "outside its range",
                &r.describe(),
            ]);
        }
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(exit_with(&api, &rec, v.value_reference, x), fmi2Error);
            rec.expect_error(&[
                "fmi2ExitInitializationMode",
                &format!("`{}` = {x}", v.name),
                "must be finite",
                &r.describe(),
            ]);
        }
    }
}

/// Issue 8: Vcc >= 1e155 returned OK with V_out = 0 and no spikes (the MOSFET's square law
/// overflowed).
#[test]
fn vcc_1e155_is_refused() {
    let api = fmu_api!(spiking_regulator);
    let rec = Recorder::new();
    for vcc in [1e155, 1e300] {
        assert_eq!(exit_with(&api, &rec, vr::VCC, vcc), fmi2Error);
        rec.expect_error(&[
            "fmi2ExitInitializationMode",
            &format!("`Vcc` = {}", params::show(vcc)),
            "(0, 20] V",
        ]);
    }
}

/// The inputs: the range's ends step; beyond them, NaN and the infinities (and issue 8's
/// T_core = 1e300 degC, which gave the outputs of 1000 degC) fail the step with a message, and
/// the state is left as it was.
#[test]
fn input_temperatures_outside_their_range_fail_the_step() {
    let api = fmu_api!(spiking_regulator);
    let rec = Recorder::new();
    let r = params::SENSED_TEMPERATURE;
    for (name, input) in [("T_core", vr::T_CORE), ("T_amb", vr::T_AMB)] {
        let s = slave(&api, &rec);
        assert_eq!(s.set_boolean(vr::FEEDFORWARD, true), fmi2OK);
        assert_eq!(s.init(0.0), fmi2OK);
        let mut t = 0.0;
        for x in [r.min, r.max, 39.0] {
            assert_eq!(s.set_real(input, x), fmi2OK);
            assert_eq!(s.do_step(t, 0.1), fmi2OK, "{name} = {x}: {:#?}", rec.take());
            t += 0.1;
        }
        let saved = s.get_state().expect("state");
        let before = testing::output_bits::<SpikingRegulator>(&s);
        for x in [1e300, 1000.0, next_up(r.max), next_down(r.min), -1e300] {
            assert_eq!(s.set_real(input, x), fmi2OK);
            assert_eq!(s.do_step(t, 0.1), fmi2Error, "{name} = {x}");
            rec.expect_error(&[
                "fmi2DoStep",
                &format!("input `{name}` = {} degC", params::show(x)),
                "outside its range [-55, 150] degC",
            ]);
            assert_eq!(testing::output_bits::<SpikingRegulator>(&s), before);
            assert_eq!(s.set_state(saved), fmi2OK);
        }
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(s.set_real(input, x), fmi2OK);
            assert_eq!(s.do_step(t, 0.1), fmi2Error, "{name} = {x}");
            rec.expect_error(&["fmi2DoStep", name, "not finite", "[-55, 150] degC"]);
            assert_eq!(s.set_state(saved), fmi2OK);
        }
        assert_eq!(s.free_state(saved), fmi2OK);
    }
}

/// K is tunable: its setter checks the range, before initialization and between steps.
#[test]
fn tuned_k_outside_its_range_is_refused() {
    let api = fmu_api!(spiking_regulator);
    let rec = Recorder::new();
    for k in [-100.0, 100.0] {
        assert_eq!(exit_with(&api, &rec, vr::K, k), fmi2OK);
    }
    for k in [
        next_down(-100.0),
        next_up(100.0),
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ] {
        let s = slave(&api, &rec);
        assert_eq!(s.setup(0.0), fmi2OK);
        assert_eq!(s.enter_init(), fmi2OK);
        assert_eq!(s.set_real(vr::K, k), fmi2Error);
        rec.expect_error(&[
            "fmi2SetReal",
            &format!("`K` = {}", params::show(k)),
            "[-100, 100]",
        ]);
    }
    let s = slave(&api, &rec);
    assert_eq!(s.init(0.0), fmi2OK);
    assert_eq!(s.do_step(0.0, 0.1), fmi2OK);
    assert_eq!(s.set_real(vr::K, 100.0), fmi2OK);
    assert_eq!(s.set_real(vr::K, -100.0), fmi2OK);
    for k in [next_up(100.0), 1e300, f64::NAN] {
        let saved = s.get_state().expect("state");
        assert_eq!(s.set_real(vr::K, k), fmi2Error);
        rec.expect_error(&["fmi2SetReal", "`K`", "[-100, 100]"]);
        assert_eq!(s.get_real(vr::K), Ok(-100.0));
        assert_eq!(s.set_state(saved), fmi2OK);
        assert_eq!(s.free_state(saved), fmi2OK);
    }
}

/// Every getter of every variable, one value reference at a time; all must answer fmi2OK.
fn read_everything(s: &Slave) -> Vec<String> {
    let mut out = Vec::new();
    for v in SpikingRegulator::VARIABLES {
        let vrs = [v.value_reference];
        let value = match v.var_type() {
            VarType::Real => s.get_reals(&vrs).map(|x| format!("{:?}", x[0].to_bits())),
            VarType::Integer => s.get_integers(&vrs).map(|x| format!("{}", x[0])),
            VarType::Boolean => s.get_booleans(&vrs).map(|x| format!("{}", x[0])),
            VarType::String => s.get_strings(&vrs).map(|x| x[0].clone()),
        };
        match value {
            Ok(text) => out.push(format!("{} = {text}", v.name)),
            Err(status) => panic!("getter of `{}` returned {status:?}", v.name),
        }
    }
    out
}

/// Item 6: refused exit-init, then every getter. No panic (which would turn the instance
/// Fatal), the refusal logged with its reason, and the outputs those of the start values.
#[test]
fn getters_after_a_refused_initialization_do_not_compute_with_the_refused_set() {
    let api = fmu_api!(spiking_regulator);
    let rec = Recorder::new();
    let fresh = slave(&api, &rec);
    assert_eq!(fresh.setup(0.0), fmi2OK);
    assert_eq!(fresh.enter_init(), fmi2OK);
    let start = testing::output_bits::<SpikingRegulator>(&fresh);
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
        let s = slave(&api, &rec);
        assert_eq!(s.setup(0.0), fmi2OK);
        assert_eq!(s.enter_init(), fmi2OK);
        assert_eq!(s.set_real(vr, x), fmi2OK);
        // Before the exit the set is not validated yet: the outputs already ignore it.
        read_everything(&s);
        assert_eq!(testing::output_bits::<SpikingRegulator>(&s), start);
        assert_eq!(s.exit_init(), fmi2Error);
        rec.expect_error(&["fmi2ExitInitializationMode", &format!("`{name}`")]);
        let values = read_everything(&s);
        assert_eq!(
            testing::output_bits::<SpikingRegulator>(&s),
            start,
            "{name} = {x}: {values:#?}"
        );
        // The parameter itself reads back as set; nothing was logged as fatal.
        assert_eq!(s.get_real(vr).map(f64::to_bits), Ok(x.to_bits()));
        let records = rec.take();
        assert!(
            records
                .iter()
                .all(|r| r.status != fmi2_export::fmi2::fmi2Status::fmi2Fatal as c_int),
            "{records:#?}"
        );
        // And the instance is usable again after a reset.
        assert_eq!(s.reset(), fmi2OK);
        assert_eq!(s.init(0.0), fmi2OK);
        assert_eq!(s.do_step(0.0, 0.1), fmi2OK);
    }
}
