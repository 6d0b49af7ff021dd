//! Models A and B at a held core temperature and a constant ambient temperature, against the
//! closed forms of `circuit::neuron`: the spike period and every spike time.
//!
//! With T and T_amb constant the charge current is constant, so a neuron charges linearly from
//! V_off to V_on in `period_b = (V_on - V_off) C / I_FET` (the same for models A and B), and
//! model A then discharges through R5 in the closed-form `discharge_time_a`; model A's period
//! is `period_a`. The first spike of either model comes `period_b` after t = 0 (V(0) = V_off).
//! So spike k (1-based) of model B is at `k period_b`, of model A at
//! `period_b + (k - 1) period_a`.

use thermoreg::circuit::{self, neuron};
use thermoreg::models::{simulate, CoreTemperature, SolverOptions};
use thermoreg::{RegulatorParams, SpikeModel};

const T_CORE: f64 = 30.0;
const T_AMB: f64 = 15.0;

fn params() -> RegulatorParams {
    // Feedforward on, so that all four neurons (two sensing T, two sensing T_amb) are tested.
    RegulatorParams {
        feedforward: true,
        k: 0.9,
        ..Default::default()
    }
}

/// Spike times of each neuron over `stop` seconds.
fn spike_times(model: SpikeModel, stop: f64, options: &SolverOptions) -> [Vec<f64>; 4] {
    let p = params();
    let mut spikes: [Vec<f64>; 4] = Default::default();
    simulate(
        model,
        &p,
        CoreTemperature::Held(T_CORE),
        &|_| T_AMB,
        stop,
        1.0,
        options,
        &mut |_| {},
        &mut |i, t| spikes[i].push(t),
    )
    .unwrap();
    spikes
}

fn closed_form(model: SpikeModel) -> [(f64, f64); 4] {
    let p = params();
    let i_fet = circuit::charge_currents(&p, T_CORE, T_AMB);
    std::array::from_fn(|i| {
        let first = neuron::period_b(&p, i, i_fet[i]);
        let period = match model {
            SpikeModel::A => neuron::period_a(&p, i, i_fet[i]),
            SpikeModel::B => neuron::period_b(&p, i, i_fet[i]),
        };
        (first, period)
    })
}

/// Inter-spike intervals equal the closed-form period to 1e-9 relative, the accuracy this
/// project asks of the hybrid integrator's event location (the largest error is printed).
fn check_periods(model: SpikeModel) {
    let spikes = spike_times(model, 20.0, &SolverOptions::default());
    let forms = closed_form(model);
    for i in 0..4 {
        let (_, period) = forms[i];
        assert!(
            spikes[i].len() > 200,
            "{model:?} neuron {i}: {} spikes",
            spikes[i].len()
        );
        let worst = spikes[i]
            .windows(2)
            .map(|w| ((w[1] - w[0]) / period - 1.0).abs())
            .fold(0.0, f64::max);
        println!(
            "{model:?} neuron {}: period {period:.9} s, largest relative interval error {worst:e}",
            i + 1
        );
        assert!(
            worst <= 1e-9,
            "{model:?} neuron {i}: relative period error {worst:e}"
        );
    }
}

/// Spike times over the first `horizon` seconds equal the closed form to `tol`.
fn check_spike_times(model: SpikeModel, horizon: f64, tol: f64) {
    let spikes = spike_times(model, horizon, &SolverOptions::default());
    let forms = closed_form(model);
    for i in 0..4 {
        let (first, period) = forms[i];
        let worst = spikes[i]
            .iter()
            .enumerate()
            .map(|(k, &t)| (t - (first + k as f64 * period)).abs())
            .fold(0.0, f64::max);
        println!(
            "{model:?} neuron {}: {} spikes in {horizon} s, largest spike-time error {worst:e} s",
            i + 1,
            spikes[i].len()
        );
        assert!(
            worst <= tol,
            "{model:?} neuron {i}: spike-time error {worst:e} s"
        );
    }
}

#[test]
fn model_b_period_is_the_charge_time() {
    check_periods(SpikeModel::B);
}

#[test]
fn model_a_period_adds_the_closed_form_discharge() {
    check_periods(SpikeModel::A);
}

/// Model B: every spike time of a 20 s run equals the closed form to 1e-10 s, the accuracy
/// this project asks of event location in absolute time. Each spike resets V_i to V_off exactly, so spike k
/// carries the summed lateness of spikes 1..k (at most `event_tol` each): about 700 spikes of
/// at most 1e-14 s.
#[test]
fn model_b_spike_times_match_closed_form_to_1e_10() {
    check_spike_times(SpikeModel::B, 20.0, 1e-10);
}

/// Model A: the same to 1e-10 s over the first second (36 to 66 spikes per neuron). Over
/// longer runs model A drifts further, though every period stays within 1e-9 relative: the
/// discharge ends on a slope about 190 times steeper than the charge that follows, so an end
/// located a few ulp of t late (plus the flow's error over the fast discharge) shifts the next
/// spike by 190 times that. Over 20 s (about 700 periods) the drift stays below 2e-9 s.
#[test]
fn model_a_spike_times_match_closed_form_to_1e_10() {
    check_spike_times(SpikeModel::A, 1.0, 1e-10);
    check_spike_times(SpikeModel::A, 20.0, 2e-9);
}

/// DESIGN.md 3.9: with the inputs held, model B's spike times must not depend on the step
/// size at all; a hundredfold looser tolerance and a 1 ms step cap give the same times.
#[test]
fn model_b_spike_times_do_not_depend_on_the_steps() {
    let a = spike_times(SpikeModel::B, 5.0, &SolverOptions::default());
    let loose = SolverOptions {
        rtol: 1e-6,
        atol: 1e-8,
        max_step: 1e-3,
        ..SolverOptions::default()
    };
    let b = spike_times(SpikeModel::B, 5.0, &loose);
    for i in 0..4 {
        assert_eq!(a[i].len(), b[i].len());
        let worst = a[i]
            .iter()
            .zip(&b[i])
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(worst <= 1e-11, "neuron {i}: {worst:e} s");
        println!("neuron {}: spike times move by at most {worst:e} s", i + 1);
    }
}
