//! The mechanism behind the regulated temperature's ripple (docs/ripple.md): near T_set the
//! warm and cold feedback neurons fire at nearly equal rates, and the short-term mean of u_fb
//! oscillates at their beat frequency |f1 - f2|. The beat period comes from the closed-form
//! spike periods; the measured one from the spectrum of the simulated u_fb.

use thermoreg::{averaged, RegulatorParams, SpikeModel};
use thermoreg_studies::{analysis, beat};

#[test]
fn u_fb_wanders_at_the_beat_of_the_feedback_pair() {
    let p = RegulatorParams::default();
    let t_set = averaged::gate_crossing(&p, 0.0, 100.0).unwrap();
    for model in [SpikeModel::A, SpikeModel::B] {
        for de in [-0.5, 0.3] {
            let b = beat::phase_beat(&p, model, t_set + de, 30.0, 0.25).unwrap();
            // The frequency grid is 0.1 % wide and 30 s of signal resolve ~1/30 Hz; 1 % leaves
            // margin for both while telling the beat apart from any other line.
            let rel = (b.measured_period_s / b.predicted_beat_period_s - 1.0).abs();
            assert!(rel < 0.01, "{model:?} at T_set{de:+}: {b:?}");
            // And it is no small effect: a tenth of a volt is several degC of u~'s slope.
            assert!(b.u_fb_mean_peak_to_peak > 0.05, "{b:?}");
        }
    }
}

#[test]
fn window_means_and_moving_mean_are_exact_on_simple_signals() {
    // Samples at 0, 0.5, ..., 3 s: windows [0,1), [1,2), [2,3]; the stop sample closes the last.
    let tw: Vec<f64> = (0..=6).map(|k| f64::from(k) * 0.5).collect();
    let yw: Vec<f64> = tw.iter().map(|t| 2.0 * t).collect();
    assert_eq!(analysis::window_means(&tw, &yw, 1.0), vec![0.5, 2.5, 5.0]);
    let (mean, max) =
        analysis::error_30_50(&[40.0, 41.0, 38.0, 10.0], &[29.0, 30.0, 50.0, 51.0], 40.0);
    assert_eq!((mean, max), (1.5, 2.0));
    let y: Vec<f64> = (0..10).map(f64::from).collect();
    let m = analysis::moving_mean(&y, 3);
    assert_eq!(m[0], 0.5);
    assert_eq!(m[5], 5.0);
    assert_eq!(m[9], 8.5);
    let t: Vec<f64> = (0..1000).map(|k| f64::from(k) * 0.01).collect();
    let s: Vec<f64> = t
        .iter()
        .map(|t| (std::f64::consts::TAU * t / 0.8).sin())
        .collect();
    let p = analysis::dominant_period(&t, &s, 0.1, 5.0);
    assert!((p / 0.8 - 1.0).abs() < 2e-3, "{p}");
}
