//! Every validation rule of the parameter set ([`RegulatorParams::validate`],
//! [`PlantParams::validate`]: Table I and DESIGN.md 3.1, 3.3) rejects a bad value with a
//! message naming the parameter and the rule; every parameter has a documented range whose
//! ends are admitted and whose outside, NaN and the infinities are refused, naming the value and
//! the range.

use thermoreg::params::{self, next_down, next_up, Range};
use thermoreg::{PlantParams, RegulatorParams};

fn err(p: &RegulatorParams) -> String {
    match p.validate() {
        Ok(()) => panic!("parameters {p:?} were accepted"),
        Err(e) => e.to_string(),
    }
}

fn assert_msg(msg: &str, parts: &[&str]) {
    for part in parts {
        assert!(msg.contains(part), "message {msg:?} lacks {part:?}");
    }
}

#[test]
fn defaults_are_valid() {
    RegulatorParams::default().validate().unwrap();
    PlantParams::default().validate().unwrap();
}

/// A parameter's name, range and setter.
type Ranged = (String, Range, Box<dyn Fn(&mut RegulatorParams, f64)>);
type Setter = fn(&mut RegulatorParams, f64);

/// Every ranged parameter of the regulator: its name, its range, and how to set it (keeping
/// the cross rules V_switch < V_off < V_on satisfied, so that only the range is tested).
fn ranged() -> Vec<Ranged> {
    let mut v: Vec<Ranged> = Vec::new();
    for n in 1..=10 {
        v.push((
            format!("R{n}"),
            params::RESISTANCE,
            Box::new(move |p, x| *p.r_mut(n) = x),
        ));
    }
    for i in 0..4 {
        v.push((
            format!("C{}", i + 1),
            params::CAPACITANCE,
            Box::new(move |p, x| p.c[i] = x),
        ));
    }
    let fields: [(&str, Range, Setter); 14] = [
        ("C_fb", params::CAPACITANCE, |p, x| p.c_fb = x),
        ("C_ff", params::CAPACITANCE, |p, x| p.c_ff = x),
        ("C_LP", params::CAPACITANCE, |p, x| p.c_lp = x),
        ("Vcc", params::SUPPLY_VOLTAGE, |p, x| p.vcc = x),
        ("V_A", params::NODE_VOLTAGE, |p, x| p.v_a = x),
        ("V_B", params::SIGNED_VOLTAGE, |p, x| p.v_b = x),
        ("V_on", params::NODE_VOLTAGE, |p, x| {
            p.v_on = x;
            if x.is_finite() && x > 0.0 && x <= p.v_off {
                p.v_off = x / 2.0;
                p.v_switch = p.v_switch.min(x / 4.0);
            }
        }),
        ("V_off", params::NODE_VOLTAGE, |p, x| {
            p.v_off = x;
            if x.is_finite() && x >= p.v_on && x < 20.0 {
                p.v_on = 20.0;
            }
            if x.is_finite() && x > 0.0 {
                p.v_switch = p.v_switch.min(x / 2.0);
            }
        }),
        ("Kp", params::TRANSCONDUCTANCE, |p, x| p.kp = x),
        ("V_th", params::SIGNED_VOLTAGE, |p, x| p.v_th = x),
        // Its upper end lies above V_off, so V_off and V_on move up with it.
        ("V_switch", params::SWITCH_THRESHOLD, |p, x| {
            p.v_switch = x;
            if x.is_finite() && x >= p.v_off && x < 20.0 {
                p.v_on = 20.0;
                p.v_off = next_up(x);
            }
        }),
        ("R25", params::RESISTANCE, |p, x| p.thermistor.r25 = x),
        ("B", params::BETA, |p, x| p.thermistor.b = x),
        ("T_ref", params::SENSED_TEMPERATURE, |p, x| {
            p.thermistor.t_ref_c = x
        }),
    ];
    for (name, range, set) in fields {
        v.push((name.into(), range, Box::new(set)));
    }
    v.push((
        "K".into(),
        params::FEEDFORWARD_GAIN,
        Box::new(|p, x| p.k = x),
    ));
    v
}

/// Values just inside a range (its ends, or the next f64 after an open end; after an open 0 the
/// smallest normal f64, so that V_switch < V_off < V_on still fit below it) and just outside.
fn edges(r: &Range) -> ([f64; 2], [f64; 2]) {
    let mut inside = r.ends();
    if r.min_open && r.min == 0.0 {
        inside[0] = f64::MIN_POSITIVE;
    }
    (inside, r.beyond())
}

#[test]
fn every_parameter_range_admits_its_ends_and_refuses_beyond_them() {
    let rows = ranged();
    // Every parameter of Table I, the thermistor and K has a range (V_switch lies in its own
    // and below V_off; feedforward is a Boolean).
    assert_eq!(rows.len(), 10 + 4 + 3 + 8 + 3 + 1);
    for (name, range, set) in &rows {
        let (mut inside, outside) = edges(range);
        // V_off < V_on <= 20 V and V_switch < V_off: their largest admissible values lie one
        // and two f64 below the range's upper end.
        match name.as_str() {
            "V_off" => inside[1] = next_down(range.max),
            "V_switch" => inside[1] = next_down(next_down(range.max)),
            _ => {}
        }
        for x in inside {
            let mut p = RegulatorParams::default();
            set(&mut p, x);
            assert_eq!(p.validate(), Ok(()), "{name} = {x:e} is inside {range:?}");
        }
        for x in outside
            .into_iter()
            .chain([f64::NAN, f64::INFINITY, f64::NEG_INFINITY])
        {
            let mut p = RegulatorParams::default();
            set(&mut p, x);
            let e = p.validate().expect_err(name);
            assert_eq!(e.name, name.as_str(), "{e}");
            // `show` writes NaN and the infinities as `{}` does.
            let rule = if x.is_finite() {
                "outside its range"
            } else {
                "must be finite"
            };
            assert_msg(
                &e.to_string(),
                &[
                    &format!("`{name}` = {}", params::show(x)),
                    rule,
                    &range.describe(),
                ],
            );
        }
    }
}

#[test]
fn ranges_contain_the_defaults_and_read_as_documented() {
    // The message shows the range with its unit, and why.
    assert_eq!(params::SUPPLY_VOLTAGE.describe(), "(0, 20] V");
    assert_eq!(params::RESISTANCE.describe(), "[0.001, 1e12] Ohm");
    assert_eq!(params::SENSED_TEMPERATURE.describe(), "[-55, 150] degC");
    assert_eq!(params::FEEDFORWARD_GAIN.describe(), "[-100, 100]");
    let p = RegulatorParams::default();
    assert!(params::SENSED_TEMPERATURE.contains(p.thermistor.t_ref_c));
    // The paper's ramp (0..80 degC, section V) and ubar (0..80 degC) temperatures are inside.
    for t in [0.0, 39.84, 80.0] {
        assert!(params::SENSED_TEMPERATURE.contains(t));
    }
}

/// Vcc >= 1e155 overflowed the MOSFET's square law and returned V_out = 0 with no
/// spikes; now it is refused, naming the value in short form and the range.
#[test]
fn absurd_supply_voltage_is_refused() {
    for vcc in [1e155, 1e300, 20.000001, -10.0, 0.0] {
        let p = RegulatorParams {
            vcc,
            ..RegulatorParams::default()
        };
        let e = p.validate().unwrap_err();
        assert_eq!(e.name, "Vcc");
        assert_msg(
            &e.to_string(),
            &[
                &format!("`Vcc` = {}", params::show(vcc)),
                "(0, 20] V",
                "Si7137DP",
            ],
        );
    }
    let p = RegulatorParams {
        vcc: 1e155,
        ..RegulatorParams::default()
    };
    assert!(p.validate().unwrap_err().to_string().contains("= 1e155:"));
}

#[test]
fn input_temperatures_are_checked_against_the_sensed_range() {
    for t in [-55.0, 25.0, 150.0] {
        assert_eq!(
            RegulatorParams::check_input_temperature("T_core", t),
            Ok(())
        );
    }
    // T_core = 1e300 degC gave the outputs of 1000 degC before the inputs had a range.
    for t in [1e300, 1000.0, next_up(150.0), next_down(-55.0), -300.0] {
        let e = RegulatorParams::check_input_temperature("T_core", t).unwrap_err();
        assert_msg(
            &e,
            &[
                &format!("input `T_core` = {} degC", params::show(t)),
                "outside its range [-55, 150] degC",
            ],
        );
    }
    for t in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let e = RegulatorParams::check_input_temperature("T_amb", t).unwrap_err();
        assert_msg(&e, &["input `T_amb`", "not finite", "[-55, 150] degC"]);
    }
}

#[test]
fn values_are_shown_in_short_form() {
    assert_eq!(params::show(1e155), "1e155");
    assert_eq!(params::show(5e-324), "5e-324");
    assert_eq!(params::show(-1e300), "-1e300");
    assert_eq!(params::show(7.4), "7.4");
    assert_eq!(params::show(0.0), "0");
    assert_eq!(params::show(470e3), "470000");
    assert_eq!(params::show(f64::NAN), "NaN");
}

#[test]
fn v_off_must_lie_below_v_on() {
    let mut p = RegulatorParams::default();
    p.v_off = p.v_on;
    assert_msg(&err(&p), &["`V_off`", "must be below V_on = 7.4"]);
    p.v_off = 8.0;
    assert_msg(&err(&p), &["`V_off` = 8", "must be below V_on"]);
}

#[test]
fn switch_threshold_must_lie_below_v_off() {
    let mut p = RegulatorParams::default();
    p.v_switch = p.v_off;
    assert_msg(
        &err(&p),
        &["`V_switch` = 1", "below V_off = 1", "DESIGN.md 3.3"],
    );
    p.v_switch = 5.0;
    assert_msg(&err(&p), &["`V_switch` = 5"]);
}

#[test]
fn plant_rules() {
    type Case = (&'static str, Range, fn(&mut PlantParams, f64));
    let cases: [Case; 2] = [
        ("alpha", params::HEAT_EXCHANGE_RATE, |p, x| p.alpha = x),
        ("gain", params::ACTUATOR_GAIN, |p, x| p.gain = x),
    ];
    for (name, range, set) in cases {
        let (inside, outside) = edges(&range);
        for x in inside {
            let mut p = PlantParams::default();
            set(&mut p, x);
            assert_eq!(p.validate(), Ok(()), "{name} = {x:e}");
        }
        for x in outside
            .into_iter()
            .chain([f64::NAN, f64::INFINITY, f64::NEG_INFINITY])
        {
            let mut p = PlantParams::default();
            set(&mut p, x);
            let e = p.validate().unwrap_err().to_string();
            assert_msg(
                &e,
                &[
                    &format!("`{name}` = {}", params::show(x)),
                    &range.describe(),
                ],
            );
        }
    }
    let p = PlantParams {
        alpha: 0.0,
        ..PlantParams::default()
    };
    assert_msg(
        &p.validate().unwrap_err().to_string(),
        &["`alpha` = 0: outside its range [1e-6, 1e6] 1/s"],
    );
}

#[test]
fn parameters_round_trip_through_json_and_reject_unknown_fields() {
    let p = RegulatorParams::default();
    let text = serde_json::to_string(&p).unwrap();
    let back: RegulatorParams = serde_json::from_str(&text).unwrap();
    assert_eq!(p, back);
    let partial: RegulatorParams = serde_json::from_str(r#"{"v_on": 7.0}"#).unwrap();
    assert_eq!(partial.v_on, 7.0);
    assert_eq!(partial.r, p.r);
    let e = serde_json::from_str::<RegulatorParams>(r#"{"v_onn": 7.0}"#).unwrap_err();
    assert!(e.to_string().contains("unknown field `v_onn`"), "{e}");
}

/// `contains` refuses NaN and the infinities whether the range's ends are finite (where the
/// comparisons alone refuse them) or not (where the test of `x` itself does), and admits a
/// finite value inside.
#[test]
fn contains_refuses_nan_and_the_infinities_with_finite_and_infinite_ends() {
    let ranges = [
        Range::closed(-1.0, 1.0, "", ""),
        Range::above(0.0, 1.0, "", ""),
        Range::closed(f64::NEG_INFINITY, f64::INFINITY, "", ""),
        Range::above(0.0, f64::INFINITY, "", ""),
        Range::closed(f64::NEG_INFINITY, 1.0, "", ""),
    ];
    for r in ranges {
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(!r.contains(x), "{r:?} contains {x}");
        }
        assert!(r.contains(0.5), "{r:?}");
    }
}
