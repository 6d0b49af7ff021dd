//! Issue 8 through the C functions: every parameter of AmbientProfile has a documented range
//! (`ambient_profile::TEMPERATURE`, `TIME`); outside it `fmi2ExitInitializationMode` returns
//! fmi2Error with a message naming the parameter, its value and the range (item 8), and after
//! the refusal every getter answers without a panic, from the start values (item 6).

use std::os::raw::c_int;

use ambient_profile::{vr, AmbientProfile, MODE_RAMP, MODE_TABLE, TEMPERATURE, TIME};
use fmi2_export::fmi2::fmi2Status::{self, fmi2Error, fmi2Fatal, fmi2OK};
use fmi2_export::testing::{Api, Recorder, Slave};
use fmi2_export::{description, fmu_api, Model, VarType};
use thermoreg::params::{show, Range};

fn slave<'a>(api: &'a Api, rec: &Recorder) -> Slave<'a> {
    let guid = description::guid::<AmbientProfile>().expect("guid");
    Slave::instantiate(api, "ambient", &guid, rec, false).expect("instantiate")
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

/// A ramp (mode 1) with one parameter set, the others chosen so that t_end > t_start holds at
/// every tested end of the time range.
fn exit_with(api: &Api, rec: &Recorder, vr: u32, x: f64) -> fmi2Status {
    let s = slave(api, rec);
    assert_eq!(s.setup(0.0), fmi2OK);
    assert_eq!(s.enter_init(), fmi2OK);
    assert_eq!(s.set_integer(vr::MODE, MODE_RAMP), fmi2OK);
    match vr {
        vr::TIME_START => assert_eq!(s.set_real(vr::TIME_END, TIME.max), fmi2OK),
        vr::TIME_END => assert_eq!(s.set_real(vr::TIME_START, TIME.min), fmi2OK),
        _ => {}
    }
    assert_eq!(s.set_real(vr, x), fmi2OK);
    s.exit_init()
}

const PARAMETERS: [(&str, u32, Range); 4] = [
    ("T_start", vr::T_START, TEMPERATURE),
    ("T_end", vr::T_END, TEMPERATURE),
    ("t_start", vr::TIME_START, TIME),
    ("t_end", vr::TIME_END, TIME),
];

#[test]
fn every_description_states_the_range() {
    for (name, _, r) in PARAMETERS {
        let v = AmbientProfile::VARIABLES
            .iter()
            .find(|v| v.name == name)
            .unwrap();
        assert!(
            v.description.contains(&format!("range {}", r.describe())),
            "`{name}`: {:?}",
            v.description
        );
    }
    let table = AmbientProfile::VARIABLES
        .iter()
        .find(|v| v.name == "table")
        .unwrap();
    assert!(table.description.contains(&TIME.describe()));
    assert!(table.description.contains(&TEMPERATURE.describe()));
}

#[test]
fn each_parameter_range_admits_its_ends_and_refuses_beyond_with_a_message() {
    let api = fmu_api!(ambient_profile);
    let rec = Recorder::new();
    for (name, vr, r) in PARAMETERS {
        let (mut inside, outside) = edges(&r);
        // t_end > t_start: each can reach its own end only.
        match name {
            "t_start" => inside[1] = next_down(r.max),
            "t_end" => inside[0] = next_up(r.min),
            _ => {}
        }
        for x in inside {
            assert_eq!(
                exit_with(&api, &rec, vr, x),
                fmi2OK,
                "{name} = {x:e}: {:#?}",
                rec.take()
            );
        }
        for x in outside.into_iter().chain([1e300, -1e308]) {
            assert_eq!(exit_with(&api, &rec, vr, x), fmi2Error, "{name} = {x:e}");
            rec.expect_error(&[
                "fmi2ExitInitializationMode",
                &format!("`{name}` = {}", show(x)),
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

/// The table's times and values have the same ranges as t_start/t_end and T_start/T_end.
#[test]
fn table_entries_outside_their_ranges_are_refused() {
    let api = fmu_api!(ambient_profile);
    let rec = Recorder::new();
    let table = |text: &str| {
        let s = slave(&api, &rec);
        assert_eq!(s.setup(0.0), fmi2OK);
        assert_eq!(s.enter_init(), fmi2OK);
        assert_eq!(s.set_integer(vr::MODE, MODE_TABLE), fmi2OK);
        assert_eq!(s.set_string(vr::TABLE, text), fmi2OK);
        s.exit_init()
    };
    let good = format!(
        "{:e}:{:e}; 0:20; {:e}:{:e}",
        TIME.min,
        next_up(TEMPERATURE.min),
        TIME.max,
        TEMPERATURE.max
    );
    assert_eq!(table(&good), fmi2OK, "{good}: {:#?}", rec.take());
    for (text, needle) in [
        (
            "0:20; 1e300:25",
            "time 1e300 is outside the range [-1e12, 1e12] s",
        ),
        ("-1e13:20; 0:25", "time -1e13 is outside"),
        (
            "0:-300",
            "value -300 is outside the range (-273.15, 1000] degC",
        ),
        ("0:-273.15", "value -273.15 is outside"),
        ("0:20; 1:1e300", "value 1e300 is outside"),
    ] {
        assert_eq!(table(text), fmi2Error, "{text}");
        rec.expect_error(&["fmi2ExitInitializationMode", "table entry", needle]);
    }
}

/// Item 6: refused exit-init, then every getter: no panic, the refusal logged, and `T_amb`
/// reads the start value (before, NaN).
#[test]
fn getters_after_a_refused_initialization_do_not_compute_with_the_refused_set() {
    let api = fmu_api!(ambient_profile);
    let rec = Recorder::new();
    for (name, vr, _) in PARAMETERS {
        for x in [f64::NAN, 1e300, -1e300] {
            let s = slave(&api, &rec);
            assert_eq!(s.setup(0.0), fmi2OK);
            assert_eq!(s.enter_init(), fmi2OK);
            assert_eq!(s.set_integer(vr::MODE, MODE_RAMP), fmi2OK);
            assert_eq!(s.set_real(vr, x), fmi2OK);
            assert_eq!(s.exit_init(), fmi2Error);
            rec.expect_error(&["fmi2ExitInitializationMode", &format!("`{name}`")]);
            for v in AmbientProfile::VARIABLES {
                let vrs = [v.value_reference];
                let status = match v.var_type() {
                    VarType::Real => s.get_reals(&vrs).err(),
                    VarType::Integer => s.get_integers(&vrs).err(),
                    VarType::Boolean => s.get_booleans(&vrs).err(),
                    VarType::String => s.get_strings(&vrs).err(),
                };
                assert_eq!(status, None, "getter of `{}`", v.name);
            }
            assert_eq!(s.get_real(vr::T_AMB), Ok(20.0), "{name} = {x}");
            let records = rec.take();
            assert!(
                records.iter().all(|r| r.status != fmi2Fatal as c_int),
                "{records:#?}"
            );
        }
    }
}
