//! Events per second of the exact engine alone (release build). Ignored by default: speed is
//! measured, not asserted. Run with
//! `cargo test --release --test exact_speed -- --ignored --nocapture`.

use std::time::Instant;
use thermoreg::exact::ExactEngine;
use thermoreg::{RegulatorParams, SpikeModel};

/// T = 40 degC and T_amb = 25 degC: all four neurons fire at 30..50 Hz, never simultaneously
/// (at T = T_amb neurons 1 and 3 would fire at identical instants, and half the events would
/// need no flow, flattering the figure).
const T_CORE: f64 = 40.0;
const T_AMB: f64 = 25.0;

fn measure(model: SpikeModel, feedforward: bool, sim_time: f64, step: Option<f64>) {
    let p = RegulatorParams {
        feedforward,
        k: 0.9,
        ..Default::default()
    };
    let mut e = ExactEngine::new(p, model).unwrap();
    let start = Instant::now();
    match step {
        None => {
            e.advance(T_CORE, T_AMB, sim_time).unwrap();
        }
        Some(h) => {
            let n = (sim_time / h).round() as u64;
            for k in 1..=n {
                e.advance_to(T_CORE, T_AMB, k as f64 * h).unwrap();
            }
        }
    }
    let wall = start.elapsed().as_secs_f64();
    let spikes: u64 = e.stats().count.iter().sum();
    if let Some(h) = step {
        println!("  {:.0} ns per advance call", wall / (sim_time / h) * 1e9);
    }
    println!(
        "{model:?} ff={feedforward} step={step:?}: {} jumps ({spikes} spikes) in {wall:.3} s \
         = {:.1} M jumps/s, {:.1} M spikes/s, {:.1} ns/jump",
        e.jumps(),
        e.jumps() as f64 / wall / 1e6,
        spikes as f64 / wall / 1e6,
        wall / e.jumps() as f64 * 1e9,
    );
    assert!(e.outputs().u.is_finite());
}

#[test]
#[ignore]
fn events_per_second() {
    measure(SpikeModel::B, true, 2e5, None);
    measure(SpikeModel::B, false, 4e5, None);
    measure(SpikeModel::A, true, 5e4, None);
    // The FMU's pattern: one advance per 1 ms communication step, inputs unchanged.
    measure(SpikeModel::B, true, 2e3, Some(1e-3));
    measure(SpikeModel::A, true, 2e3, Some(1e-3));
    // Closed loop: T changes at every 1 ms step, so every advance re-anchors the core neurons
    // and recomputes the charge currents.
    for model in [SpikeModel::B, SpikeModel::A] {
        let p = RegulatorParams {
            feedforward: true,
            k: 0.9,
            ..Default::default()
        };
        let mut e = ExactEngine::new(p, model).unwrap();
        let n = 2_000_000u32;
        let start = Instant::now();
        for k in 1..=n {
            let t = f64::from(k) * 1e-3;
            e.advance_to(T_CORE + 1e-4 * (t % 100.0), T_AMB, t).unwrap();
        }
        let wall = start.elapsed().as_secs_f64();
        println!(
            "{model:?} ff=true, T changing every 1 ms step: {:.0} ns per advance call ({} jumps)",
            wall / f64::from(n) * 1e9,
            e.jumps()
        );
    }
}
