//! Every validation rule of the parameter set ([`RegulatorParams::validate`],
//! [`PlantParams::validate`]: Table I and DESIGN.md 3.1, 3.3) rejects a bad value with a
//! message naming the parameter and the rule.

use thermoreg::{PlantParams, RegulatorParams};

/// A named change to a parameter set.
type Edit = (&'static str, fn(&mut RegulatorParams));
/// A named setter of one value.
type Setter = (&'static str, fn(&mut RegulatorParams, f64));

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

#[test]
fn non_positive_resistances_are_rejected() {
    for n in 1..=10 {
        for bad in [0.0, -1.0] {
            let mut p = RegulatorParams::default();
            *p.r_mut(n) = bad;
            assert_msg(&err(&p), &[&format!("`R{n}`"), "must be positive"]);
        }
    }
}

#[test]
fn non_positive_capacitances_are_rejected() {
    for i in 0..4 {
        let mut p = RegulatorParams::default();
        p.c[i] = 0.0;
        assert_msg(&err(&p), &[&format!("`C{}`", i + 1), "must be positive"]);
    }
    let cases: [Edit; 3] = [
        ("C_fb", |p| p.c_fb = -1e-9),
        ("C_ff", |p| p.c_ff = 0.0),
        ("C_LP", |p| p.c_lp = -0.47e-6),
    ];
    for (name, set) in cases {
        let mut p = RegulatorParams::default();
        set(&mut p);
        assert_msg(&err(&p), &[&format!("`{name}`"), "must be positive"]);
    }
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
fn thermistor_needs_positive_r25_and_b() {
    let mut p = RegulatorParams::default();
    p.thermistor.r25 = 0.0;
    assert_msg(&err(&p), &["`R25`", "must be positive"]);
    let mut p = RegulatorParams::default();
    p.thermistor.b = -4570.0;
    assert_msg(&err(&p), &["`B` = -4570", "must be positive"]);
    let mut p = RegulatorParams::default();
    p.thermistor.t_ref_c = -300.0;
    assert_msg(&err(&p), &["`T_ref`", "absolute zero"]);
}

#[test]
fn non_finite_values_are_rejected() {
    let setters: [Setter; 8] = [
        ("R3", |p, v| *p.r_mut(3) = v),
        ("Vcc", |p, v| p.vcc = v),
        ("V_on", |p, v| p.v_on = v),
        ("Kp", |p, v| p.kp = v),
        ("V_th", |p, v| p.v_th = v),
        ("V_B", |p, v| p.v_b = v),
        ("K", |p, v| p.k = v),
        ("T_ref", |p, v| p.thermistor.t_ref_c = v),
    ];
    for (name, set) in setters {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut p = RegulatorParams::default();
            set(&mut p, bad);
            assert_msg(&err(&p), &[&format!("`{name}`"), "must be finite"]);
        }
    }
}

#[test]
fn plant_rules() {
    let p = PlantParams {
        alpha: 0.0,
        ..PlantParams::default()
    };
    assert!(p
        .validate()
        .unwrap_err()
        .to_string()
        .contains("`alpha` = 0: must be positive"));
    let p = PlantParams {
        gain: f64::NAN,
        ..PlantParams::default()
    };
    assert!(p
        .validate()
        .unwrap_err()
        .to_string()
        .contains("`gain` = NaN: must be finite"));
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
