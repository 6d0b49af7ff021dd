//! The beat of the feedback pair near T_set, the mechanism behind the regulated temperature's
//! ripple (docs/ripple.md).

use thermoreg::averaged::AveragedError;
use thermoreg::{circuit, exact, RegulatorParams, SpikeModel};

use crate::analysis::{dominant_period, moving_mean, ripple};

/// The slow wander of the buffer's mean when a warm and a cold neuron fire at nearly equal
/// rates (near T_set). Each spike scales the buffer's distance to its target by the jump
/// ratio a, so the buffer responds to the *timing* of the two spike trains, not only to their
/// rates: its mean over a few spike periods depends on the relative phase of the trains, and
/// that phase turns once per beat period `1 / |f1 - f2|`. This runs the exact engine with the
/// core temperature held at `t_core` for `duration` seconds and returns the peak-to-peak and
/// the period of the moving mean of u_fb over `smooth` seconds, beside the beat period that
/// the closed-form rates predict.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Beat {
    pub t_core: f64,
    pub predicted_beat_period_s: f64,
    pub measured_period_s: f64,
    pub u_fb_mean_peak_to_peak: f64,
}

pub fn phase_beat(
    regulator: &RegulatorParams,
    model: SpikeModel,
    t_core: f64,
    duration: f64,
    smooth: f64,
) -> Result<Beat, AveragedError> {
    let mut p = *regulator;
    p.feedforward = false;
    let dt = 1e-3;
    let mut engine = exact::ExactEngine::new(p, model)?;
    let n = (duration / dt).round() as usize;
    let mut t = Vec::with_capacity(n);
    let mut u = Vec::with_capacity(n);
    for k in 1..=n {
        engine.advance_to(t_core, t_core, k as f64 * dt)?;
        t.push(k as f64 * dt);
        u.push(engine.outputs().u_fb);
    }
    let m = moving_mean(&u, (smooth / dt).round() as usize);
    // Skip the first second (start-up from V_fb = V_A/2) and the smoothing edges.
    let r = ripple(
        &t,
        &m,
        1.0 + smooth,
        duration - smooth,
        4.0 * smooth.max(1.0),
    );
    let skip = ((1.0 + smooth) / dt) as usize;
    // Every 10th sample (10 ms) resolves the <= 2 Hz lines searched for and keeps the Fourier
    // sum cheap.
    let (td, md): (Vec<f64>, Vec<f64>) = t[skip..n - skip]
        .iter()
        .zip(&m[skip..n - skip])
        .step_by(10)
        .map(|(a, b)| (*a, *b))
        .unzip();
    let measured = dominant_period(&td, &md, 0.5 / duration.max(1.0), 0.5 / smooth);
    let i = circuit::charge_currents(&p, t_core, t_core);
    let period = |k: usize| match model {
        SpikeModel::A => circuit::neuron::period_a(&p, k, i[k]),
        SpikeModel::B => circuit::neuron::period_b(&p, k, i[k]),
    };
    let beat = 1.0 / (1.0 / period(0) - 1.0 / period(1)).abs();
    Ok(Beat {
        t_core,
        predicted_beat_period_s: beat,
        measured_period_s: measured,
        u_fb_mean_peak_to_peak: r.peak_to_peak,
    })
}
