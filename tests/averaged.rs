//! The averaged model (paper section IV) against independent computations.

use thermoreg::averaged::{self, UbarOptions};
use thermoreg::{PlantParams, RegulatorParams};

fn curve() -> averaged::UbarCurve {
    // The paper's measurement: model B, 0..80 degC in 1 degC levels of 20 s each.
    averaged::ubar_curve(
        &RegulatorParams::default(),
        &UbarOptions::default(),
        &mut |_, _| {},
    )
    .unwrap()
}

/// The zero of the simulated u~(T) sits where V_G1 = V_G2 (both feedback neurons fire at the
/// same rate and the buffer's jumps are symmetric about V_A/2): within 0.05 degC (issue 2).
#[test]
fn set_point_matches_the_gate_crossing() {
    let p = RegulatorParams::default();
    let c = curve();
    let t_set = averaged::t_set(&c).unwrap();
    let crossing = averaged::gate_crossing(&p, 0.0, 100.0).unwrap();
    assert!(
        (t_set - crossing).abs() < 0.05,
        "T_set {t_set} vs crossing {crossing}"
    );
    // DESIGN.md 3.1: the 470 k thermistor puts the crossing at the paper's 39.84 degC.
    assert!((crossing - 39.84).abs() < 0.02, "crossing {crossing}");
}

#[test]
fn ubar_is_increasing_and_sigmoidal() {
    let c = curve();
    for w in c.u_mean.windows(2) {
        assert!(w[1] > w[0] - 1e-9, "u~ not increasing: {w:?}");
    }
    // Bounded by the buffer's range [0, V_A] shifted by V_A/2.
    assert!(c.u_mean.iter().all(|u| u.abs() < 1.0));
}

#[test]
fn tuning_is_derived_not_hard_coded() {
    let p = RegulatorParams::default();
    let plant = PlantParams::default();
    let c = curve();
    let t = averaged::tune(&c, &p, &plant, 10.0).unwrap();
    // c = B'(u) * slope, with B'(u) = gain * (1 + R4/R5) * R10/(R9 + R10) = 2 * 11 * 10/11.
    assert!((averaged::b_of_u(&p, &plant, 1.0) - 20.0).abs() < 1e-12);
    assert!((t.c_per_s - 20.0 * t.slope_u_per_degc).abs() < 1e-12);
    assert!((t.k_tuned - plant.alpha / t.c_per_s).abs() < 1e-12);
    // A different plant gain changes c and K in proportion.
    let plant2 = PlantParams { gain: 4.0, ..plant };
    let t2 = averaged::tune(&c, &p, &plant2, 10.0).unwrap();
    assert!((t2.c_per_s / t.c_per_s - 2.0).abs() < 1e-12);
    eprintln!("{t:?}");
}
