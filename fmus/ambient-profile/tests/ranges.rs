//! Through the C functions: every parameter of AmbientProfile has a documented range
//! (`ambient_profile::TEMPERATURE`, `TIME`); outside it `fmi2ExitInitializationMode` returns
//! fmi2Error with the range's own message, which names the parameter, its value and the range,
//! and after the refusal every getter answers without a panic, from the start values (`T_amb`
//! read NaN there).

use ambient_profile::{vr, AmbientProfile, MODE_RAMP, MODE_TABLE, TEMPERATURE, TIME};
use fmi2_export::fmi2::fmi2Status::{fmi2Error, fmi2OK};
use fmi2_export::fmu_api;
use fmi2_export::testing::{self, Recorder, Slave};
use thermoreg::params::{next_down, next_up, Range};

const PARAMETERS: [(&str, u32, Range); 4] = [
    ("T_start", vr::T_START, TEMPERATURE),
    ("T_end", vr::T_END, TEMPERATURE),
    ("t_start", vr::TIME_START, TIME),
    ("t_end", vr::TIME_END, TIME),
];

/// A ramp (mode 1), the other time chosen so that t_end > t_start holds at every tested end
/// of the time range.
fn ramp_around(s: &Slave, vr: u32) {
    assert_eq!(s.set_integer(vr::MODE, MODE_RAMP), fmi2OK);
    match vr {
        vr::TIME_START => assert_eq!(s.set_real(vr::TIME_END, TIME.max), fmi2OK),
        vr::TIME_END => assert_eq!(s.set_real(vr::TIME_START, TIME.min), fmi2OK),
        _ => {}
    }
}

#[test]
fn every_description_states_the_range() {
    for (name, _, r) in PARAMETERS {
        testing::check_description_states::<AmbientProfile>(
            name,
            &format!("range {}", r.describe()),
        );
    }
    testing::check_description_states::<AmbientProfile>("table", &TIME.describe());
    testing::check_description_states::<AmbientProfile>("table", &TEMPERATURE.describe());
}

#[test]
fn each_parameter_range_admits_its_ends_and_refuses_beyond_with_a_message() {
    let api = fmu_api!(ambient_profile);
    for (name, vr, r) in PARAMETERS {
        let mut inside = r.ends();
        // t_end > t_start: each can reach its own end only.
        match name {
            "t_start" => inside[1] = next_down(r.max),
            "t_end" => inside[0] = next_up(r.min),
            _ => {}
        }
        let refused = [r.beyond()[0], r.beyond()[1], -1e308];
        let prepare = |s: &Slave| ramp_around(s, vr);
        let message = |x| r.check(name, x).unwrap_err().to_string();
        testing::check_parameter_range::<AmbientProfile>(
            &api, prepare, vr, &inside, &refused, message,
        );
    }
}

/// The table's times and values have the same ranges as t_start/t_end and T_start/T_end.
#[test]
fn table_entries_outside_their_ranges_are_refused() {
    let api = fmu_api!(ambient_profile);
    let rec = Recorder::new();
    let table = |text: &str| {
        let s = testing::in_initialization_mode::<AmbientProfile>(&api, &rec);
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

/// A refused initialization: every getter answers, and `T_amb` reads the start value.
#[test]
fn getters_after_a_refused_initialization_do_not_compute_with_the_refused_set() {
    let api = fmu_api!(ambient_profile);
    let ramp = |s: &Slave| assert_eq!(s.set_integer(vr::MODE, MODE_RAMP), fmi2OK);
    for (name, vr, _) in PARAMETERS {
        for x in [f64::NAN, 1e300, -1e300] {
            testing::check_refused_init_keeps_start_outputs::<AmbientProfile>(
                &api, ramp, name, vr, x,
            );
        }
    }
}
