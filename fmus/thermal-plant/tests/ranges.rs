//! Issue 8 through the C functions: every parameter and input of ThermalPlant has a documented
//! range (`thermoreg::params`); outside it the call returns fmi2Error with a message naming the
//! variable, its value and the range (item 8), and after a refused
//! `fmi2ExitInitializationMode` every getter answers without a panic, from the start values
//! (item 6).

use std::os::raw::c_int;

use fmi2_export::fmi2::fmi2Status::{self, fmi2Error, fmi2Fatal, fmi2OK};
use fmi2_export::testing::{self, Api, Recorder, Slave};
use fmi2_export::{description, fmu_api, Model, VarType};
use thermal_plant::{vr, ThermalPlant};
use thermoreg::params::{self, Range};

fn slave<'a>(api: &'a Api, rec: &Recorder) -> Slave<'a> {
    let guid = description::guid::<ThermalPlant>().expect("guid");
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
        let v = ThermalPlant::VARIABLES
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

fn exit_with(api: &Api, rec: &Recorder, vr: u32, x: f64) -> fmi2Status {
    let s = slave(api, rec);
    assert_eq!(s.setup(0.0), fmi2OK);
    assert_eq!(s.enter_init(), fmi2OK);
    assert_eq!(s.set_real(vr, x), fmi2OK);
    s.exit_init()
}

#[test]
fn each_parameter_range_admits_its_ends_and_refuses_beyond_with_a_message() {
    let api = fmu_api!(thermal_plant);
    let rec = Recorder::new();
    for (name, vr, r) in PARAMETERS {
        let (inside, outside) = edges(&r);
        for x in inside {
            assert_eq!(exit_with(&api, &rec, vr, x), fmi2OK, "{name} = {x:e}");
        }
        for x in outside {
            assert_eq!(exit_with(&api, &rec, vr, x), fmi2Error, "{name} = {x:e}");
            rec.expect_error(&[
                "fmi2ExitInitializationMode",
                &format!("`{name}` = {}", params::show(x)),
                "outside its range",
                &r.describe(),
            ]);
        }
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(exit_with(&api, &rec, vr, x), fmi2Error);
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
    let api = fmu_api!(thermal_plant);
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
        let before = testing::output_bits::<ThermalPlant>(&s);
        for x in outside.into_iter().chain([1e300, -1e300]) {
            assert_eq!(s.set_real(input, x), fmi2OK);
            assert_eq!(s.do_step(t, 0.1), fmi2Error, "{name} = {x:e}");
            rec.expect_error(&[
                "fmi2DoStep",
                &format!("input `{name}` = {} {}", params::show(x), r.unit),
                "outside its range",
                &r.describe(),
            ]);
            assert_eq!(testing::output_bits::<ThermalPlant>(&s), before);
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
    for v in ThermalPlant::VARIABLES {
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
    let api = fmu_api!(thermal_plant);
    let rec = Recorder::new();
    let fresh = slave(&api, &rec);
    assert_eq!(fresh.setup(0.0), fmi2OK);
    assert_eq!(fresh.enter_init(), fmi2OK);
    let start = testing::output_bits::<ThermalPlant>(&fresh);
    for (name, vr, _) in PARAMETERS {
        for x in [f64::NAN, -1e300, 1e300] {
            let s = slave(&api, &rec);
            assert_eq!(s.setup(0.0), fmi2OK);
            assert_eq!(s.enter_init(), fmi2OK);
            assert_eq!(s.set_real(vr, x), fmi2OK);
            assert_eq!(s.exit_init(), fmi2Error);
            rec.expect_error(&["fmi2ExitInitializationMode", &format!("`{name}`")]);
            read_everything(&s);
            assert_eq!(
                testing::output_bits::<ThermalPlant>(&s),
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
