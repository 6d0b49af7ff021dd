//! Scenario `models` (DESIGN.md 4): K = 0, no feedforward, T_amb = 20 degC, T(0) = 25 degC,
//! 20 s, plant alpha = 2, gain = 2. Models A and B side by side, and the convergence of the
//! default solver tolerances.

use thermoreg::models::{simulate, CoreTemperature, RunStats, Sample, SolverOptions};
use thermoreg::{PlantParams, RegulatorParams, SpikeModel};

const STOP: f64 = 20.0;
const DT: f64 = 1e-3;

fn run(model: SpikeModel, options: &SolverOptions) -> (Vec<Sample>, RunStats) {
    let p = RegulatorParams::default();
    assert!(!p.feedforward && p.k == 0.0);
    let core = CoreTemperature::Plant {
        t0: 25.0,
        plant: PlantParams {
            alpha: 2.0,
            gain: 2.0,
        },
    };
    let mut samples = Vec::new();
    let stats = simulate(
        model,
        &p,
        core,
        &|_| 20.0,
        STOP,
        DT,
        options,
        &mut |s| samples.push(*s),
        &mut |_, _| {},
    )
    .unwrap();
    assert_eq!(samples.len(), 20_001);
    (samples, stats)
}

/// Means of T over [k, k + 1) s, k = 0..19, from the 1 ms samples.
fn second_means(samples: &[Sample]) -> Vec<f64> {
    (0..20)
        .map(|k| {
            let w: Vec<f64> = samples[k * 1000..(k + 1) * 1000]
                .iter()
                .map(|s| s.t_core)
                .collect();
            w.iter().sum::<f64>() / w.len() as f64
        })
        .collect()
}

fn largest_difference(a: &[f64], b: &[f64]) -> (usize, f64) {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .enumerate()
        .fold((0, 0.0), |m, (i, d)| if d > m.1 { (i, d) } else { m })
}

/// The paper finds A and B "very close" (section V); the criterion here: the 1 s means of T of
/// models A and B differ by less than 0.05 degC. Also prints the largest pointwise
/// difference, which the README's results table reports (seen: 0.032 degC for
/// the means, in second 3; 0.046 degC pointwise, at 3.54 s). Two things separate the models:
/// - a bias: model A's neurons charge again only after their ~94 us discharge, so at the same
///   T its spike rates are lower (f1 by 0.3 %, f2 by 0.55 % here), which shifts u and leaves
///   T_A about 0.012 degC above T_B once settled;
/// - a phase: T carries a slow ripple of 0.015 to 0.02 degC peak to peak from the beating of
///   the two spike trains through the filter; the trains of A and B drift apart in phase
///   (DESIGN.md 3.9), so their ripples do not line up, most visibly while T settles.
#[test]
fn models_a_and_b_agree_in_scenario_models() {
    let options = SolverOptions::default();
    let (a, stats_a) = run(SpikeModel::A, &options);
    let (b, stats_b) = run(SpikeModel::B, &options);
    let (ma, mb) = (second_means(&a), second_means(&b));
    let (k, worst_mean) = largest_difference(&ma, &mb);
    let ta: Vec<f64> = a.iter().map(|s| s.t_core).collect();
    let tb: Vec<f64> = b.iter().map(|s| s.t_core).collect();
    let (j, worst_point) = largest_difference(&ta, &tb);
    let ua: Vec<f64> = a.iter().map(|s| s.u).collect();
    let ub: Vec<f64> = b.iter().map(|s| s.u).collect();
    let (ju, worst_u) = largest_difference(&ua, &ub);
    println!("model A: {stats_a:?}");
    println!("model B: {stats_b:?}");
    println!("1 s means of T: largest |A - B| = {worst_mean:.6} degC in second {k}");
    println!(
        "pointwise: largest |T_A - T_B| = {worst_point:.6} degC at t = {:.3} s",
        a[j].t
    );
    println!(
        "pointwise: largest |u_A - u_B| = {worst_u:.6} V at t = {:.3} s",
        a[ju].t
    );
    println!("T(20 s): A {:.6}, B {:.6} degC", ta[20_000], tb[20_000]);
    assert!(worst_mean < 0.05, "1 s means differ by {worst_mean} degC");

    // Model A: 4 toggles per spike (S_out on, S_b on, S_out off, S_b off) at 2 instants; a
    // discharge still running at the stop time has made only its first 2.
    let spikes_a: u64 = stats_a.spikes.iter().sum();
    assert!(
        stats_a.jumps == 4 * spikes_a || stats_a.jumps + 2 == 4 * spikes_a,
        "{stats_a:?}"
    );
    assert_eq!(stats_a.jumps, 2 * stats_a.jump_instants);
    // Model B: one jump per spike; neurons 3 and 4 are absent without feedforward.
    assert_eq!(stats_b.jumps, stats_b.spikes.iter().sum::<u64>());
    assert_eq!(stats_a.spikes[2..], [0, 0]);
    assert_eq!(stats_b.spikes[2..], [0, 0]);
}

/// The default tolerances are converged for the 1 s means of T: halving rtol and atol moves
/// them by less than 1e-5 degC in either model (three orders below the 0.05 degC of the A-B
/// comparison).
#[test]
fn default_tolerances_are_converged_for_one_second_means() {
    let coarse = SolverOptions::default();
    let fine = SolverOptions {
        rtol: coarse.rtol / 2.0,
        atol: coarse.atol / 2.0,
        ..coarse
    };
    for model in [SpikeModel::A, SpikeModel::B] {
        let (a, _) = run(model, &coarse);
        let (b, _) = run(model, &fine);
        let (k, change) = largest_difference(&second_means(&a), &second_means(&b));
        let ta: Vec<f64> = a.iter().map(|s| s.t_core).collect();
        let tb: Vec<f64> = b.iter().map(|s| s.t_core).collect();
        let (_, pointwise) = largest_difference(&ta, &tb);
        println!(
            "{model:?}: halving the tolerances moves the 1 s means of T by at most {change:e} degC \
             (second {k}), T pointwise by {pointwise:e} degC"
        );
        assert!(change < 1e-5, "{model:?}: {change:e} degC");
    }
}
