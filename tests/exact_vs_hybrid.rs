//! The exact engine against the general hybrid integrator (`models::simulate`, adaptive
//! Dormand-Prince flow with located jumps) at constant inputs: same spikes, in the same
//! order, at the same instants, and the same states on a sample grid, for models A and B.

// The neuron index i of the paper indexes several per-neuron arrays at once.
#![allow(clippy::needless_range_loop)]

use thermoreg::exact::ExactEngine;
use thermoreg::models::{self, CoreTemperature, Sample, SolverOptions};
use thermoreg::{RegulatorParams, SpikeModel};

const T_CORE: f64 = 38.0;
const T_AMB: f64 = 25.0;
const STOP: f64 = 2.0;
const DT_OUT: f64 = 0.1;

/// Every spike of the exact engine, in order: step from event to event with
/// `next_event_time`, and read which neurons spiked at that instant.
fn exact_spikes(e: &mut ExactEngine, stop: f64) -> Vec<(usize, f64)> {
    let mut spikes = Vec::new();
    loop {
        let te = e.next_event_time(T_CORE, T_AMB).unwrap();
        if te > stop {
            break;
        }
        let before = e.stats().count;
        e.advance_to(T_CORE, T_AMB, te).unwrap();
        for i in 0..4 {
            for _ in before[i]..e.stats().count[i] {
                spikes.push((i, te));
            }
        }
    }
    e.advance_to(T_CORE, T_AMB, stop).unwrap();
    spikes
}

fn compare(model: SpikeModel, options: SolverOptions, tol: Tolerances) {
    let p = RegulatorParams {
        feedforward: true,
        k: 0.9,
        ..Default::default()
    };
    let mut samples: Vec<Sample> = Vec::new();
    let mut spikes: Vec<(usize, f64)> = Vec::new();
    let run = models::simulate(
        model,
        &p,
        CoreTemperature::Held(T_CORE),
        &|_| T_AMB,
        STOP,
        DT_OUT,
        &options,
        &mut |s| samples.push(*s),
        &mut |i, t| spikes.push((i, t)),
    )
    .unwrap();

    // Spikes: the exact engine's own list.
    let mut e = ExactEngine::new(p, model).unwrap();
    let exact = exact_spikes(&mut e, STOP);
    assert_eq!(exact.len(), spikes.len(), "{model:?}: spike counts");
    assert!(exact.len() > 100);
    let mut worst: f64 = 0.0;
    for (k, (a, b)) in exact.iter().zip(&spikes).enumerate() {
        assert_eq!(a.0, b.0, "{model:?}: spike {k} from different neurons");
        worst = worst.max((a.1 - b.1).abs());
    }
    println!(
        "{model:?}: {} spikes, largest spike-time difference {worst:e} s",
        exact.len()
    );
    assert!(worst < tol.spike, "{model:?}: {worst:e}");
    assert_eq!(e.jumps(), run.jumps, "{model:?}: jump counts");
    assert_eq!(e.stats().count, run.spikes);

    // States on the sample grid (a sample at an instant with jumps shows the state after them,
    // as the engine does).
    let mut g = ExactEngine::new(p, model).unwrap();
    let mut worst_by: [f64; 9] = [0.0; 9];
    for s in &samples {
        g.advance_to(T_CORE, T_AMB, s.t).unwrap();
        let st = g.state();
        let o = g.outputs();
        let pairs = [
            (st.v[0], s.v[0]),
            (st.v[1], s.v[1]),
            (st.v[2], s.v[2]),
            (st.v[3], s.v[3]),
            (st.v_fb, s.v_fb),
            (st.v_ff, s.v_ff),
            (st.v_lp, s.v_lp),
            (o.u, s.u),
            (o.v_out, s.v_out),
        ];
        for (j, (a, b)) in pairs.into_iter().enumerate() {
            worst_by[j] = worst_by[j].max((a - b).abs());
        }
        assert_eq!(g.stats().count, s.spikes, "{model:?} at t = {}", s.t);
    }
    println!(
        "{model:?}: {} samples, largest differences (V1..V4, V_fb, V_ff, V_LP, u, V_out): {worst_by:?}",
        samples.len()
    );
    for (j, &d) in worst_by.iter().enumerate() {
        let tol = match j {
            0..=3 => tol.neuron,
            8 => tol.v_out,
            _ => tol.buffer,
        };
        assert!(d < tol, "{model:?}: component {j} differs by {d:e}");
    }
}

struct Tolerances {
    /// Spike instants (s).
    spike: f64,
    /// Neuron voltages (V).
    neuron: f64,
    /// Buffers, filter and u (V).
    buffer: f64,
    /// V_out = (1 + R4/R5) V_LP (V).
    v_out: f64,
}

/// Tolerances, with the integrator at rtol 1e-10, atol 1e-12 (seen: spikes 3e-13 s (B),
/// 2e-12 s (A); neurons 1e-10 V (B), 8e-10 V (A); buffers and filter 1.3e-10 V).
/// - Spike times: the charge is linear, which the Dormand-Prince flow integrates exactly, and
///   the integrator brackets each guard crossing to `event_tol`; model A adds the discharges,
///   whose end is found from a flow accurate to ~rtol: `rtol * 1 V / |dV/dt|` with
///   |dV/dt| ~ 2e4 V/s at V_off, per discharge. 1e-9 s covers both over a few hundred spikes.
/// - Neuron voltages inherit the spike-time difference times the charge slope
///   I_FET/C ~ 300 V/s: 1e-9 s * 300 V/s = 3e-7 V; allow 1e-6 V.
/// - Buffers, filter, u: the integrator's relative error ~rtol per step over ~1e3 steps on
///   ~1 V: ~1e-9 V, and spike-time shifts move them by only |dV/dt| ~ 4 V/s * 1e-9 s; allow
///   1e-8 V, and 1e-7 V for V_out (amplifier gain 1 + R4/R5 = 11).
const TOL: Tolerances = Tolerances {
    spike: 1e-9,
    neuron: 1e-6,
    buffer: 1e-8,
    v_out: 1e-7,
};

#[test]
fn model_b_agrees_with_the_hybrid_integrator() {
    let options = SolverOptions {
        rtol: 1e-10,
        atol: 1e-12,
        ..SolverOptions::default()
    };
    compare(SpikeModel::B, options, TOL);
}

#[test]
fn model_a_agrees_with_the_hybrid_integrator() {
    let options = SolverOptions {
        rtol: 1e-10,
        atol: 1e-12,
        ..SolverOptions::default()
    };
    compare(SpikeModel::A, options, TOL);
}
