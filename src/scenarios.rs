//! The named scenarios of DESIGN.md section 4 (the paper's section V), as plain data in and
//! plain data out. Writing files and drawing figures is the CLI's business.
//!
//! - `models`: K = 0 (neurons 3, 4 absent), T_amb = 20 degC, T(0) = 25 degC, 20 s, model A and
//!   model B side by side.
//! - `ubar`: T held at 0, 1, ..., 80 degC for 20 s each: u~(T), T_set, c, K
//!   ([`crate::averaged`]).
//! - `ramp`: 800 s, T_amb rising linearly 0 -> 80 degC, T(0) = 20 degC, model B; three runs:
//!   no feedforward, the paper's K = 0.9, and K tuned by `ubar`.

use std::time::Instant;

use crate::models::{self, CoreTemperature, RunStats, Sample, SimError, SolverOptions};
use crate::params::{PlantParams, RegulatorParams, SpikeModel};

/// A recorded run: the samples on the output grid and the solver's counts.
#[derive(Debug, Clone)]
pub struct Run {
    pub samples: Vec<Sample>,
    pub stats: RunStats,
    /// Wall-clock time of the simulation alone (s).
    pub wall_s: f64,
}

/// Runs one closed-loop simulation and keeps every sample. The arguments are those of
/// [`models::simulate`] plus a progress callback.
#[allow(clippy::too_many_arguments)]
pub fn closed_loop(
    model: SpikeModel,
    regulator: &RegulatorParams,
    plant: &PlantParams,
    t0: f64,
    t_amb: &dyn Fn(f64) -> f64,
    stop: f64,
    output_interval: f64,
    options: &SolverOptions,
    progress: &mut dyn FnMut(f64),
) -> Result<Run, SimError> {
    // Reserve for the expected samples, but not beyond a few million: an absurd interval must
    // not abort the process in one allocation (it runs, and fails cleanly if memory runs out).
    let expected = (stop / output_interval).clamp(0.0, 4e6) as usize;
    let mut samples = Vec::with_capacity(expected + 2);
    let start = Instant::now();
    let stats = models::simulate(
        model,
        regulator,
        CoreTemperature::Plant { t0, plant: *plant },
        t_amb,
        stop,
        output_interval,
        options,
        &mut |s| {
            samples.push(*s);
            progress(s.t);
        },
        &mut |_, _| {},
    )?;
    Ok(Run {
        samples,
        stats,
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// Scenario `models` (paper Fig. combientmodels).
pub struct ModelsScenario {
    pub a: Run,
    pub b: Run,
}

pub const MODELS_T_AMB: f64 = 20.0;
pub const MODELS_T0: f64 = 25.0;
pub const MODELS_STOP: f64 = 20.0;

pub fn models_scenario(
    regulator: &RegulatorParams,
    plant: &PlantParams,
    output_interval: f64,
    options: &SolverOptions,
    progress: &mut dyn FnMut(f64),
) -> Result<ModelsScenario, SimError> {
    let mut p = *regulator;
    p.feedforward = false;
    p.k = 0.0;
    let t_amb = |_: f64| MODELS_T_AMB;
    let a = closed_loop(
        SpikeModel::A,
        &p,
        plant,
        MODELS_T0,
        &t_amb,
        MODELS_STOP,
        output_interval,
        options,
        progress,
    )?;
    let b = closed_loop(
        SpikeModel::B,
        &p,
        plant,
        MODELS_T0,
        &t_amb,
        MODELS_STOP,
        output_interval,
        options,
        progress,
    )?;
    Ok(ModelsScenario { a, b })
}

/// Means of `y` over consecutive half-open windows `[k w, (k+1) w)` of a time grid `t`; the
/// last sample (at the stop time) closes the last window. The 1e-9 absorbs the rounding of
/// grid times computed as `k * dt`, so a sample on a boundary opens the next window.
pub fn window_means(t: &[f64], y: &[f64], w: f64) -> Vec<f64> {
    let n = (t.last().copied().unwrap_or(0.0) / w + 1e-9).round() as usize;
    let mut acc = vec![(0.0, 0usize); n.max(1)];
    for (ti, yi) in t.iter().zip(y) {
        let k = ((ti / w + 1e-9).floor() as usize).min(acc.len() - 1);
        acc[k].0 += yi;
        acc[k].1 += 1;
    }
    acc.iter().map(|(s, c)| s / (*c).max(1) as f64).collect()
}

/// Mean and largest |T - T_set| over the samples with 30 <= T_amb <= 50 (the paper's zoom).
pub fn error_30_50(t_core: &[f64], t_amb: &[f64], t_set: f64) -> (f64, f64) {
    let (mut sum, mut max, mut n) = (0.0, 0.0f64, 0usize);
    for (t, _) in t_core
        .iter()
        .zip(t_amb)
        .filter(|(_, a)| (30.0..=50.0).contains(*a))
    {
        let e = (t - t_set).abs();
        sum += e;
        max = max.max(e);
        n += 1;
    }
    (sum / n.max(1) as f64, max)
}

/// The ramp of scenario `ramp`: T_amb from 0 to 80 degC over 800 s.
pub const RAMP_STOP: f64 = 800.0;
pub const RAMP_T0: f64 = 20.0;
pub fn ramp_t_amb(t: f64) -> f64 {
    80.0 * (t / RAMP_STOP).clamp(0.0, 1.0)
}

/// The three runs of scenario `ramp`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RampRun {
    NoFeedforward,
    KPaper,
    KTuned,
}

impl RampRun {
    pub const ALL: [RampRun; 3] = [RampRun::NoFeedforward, RampRun::KPaper, RampRun::KTuned];
    pub fn key(self) -> &'static str {
        match self {
            RampRun::NoFeedforward => "no_ff",
            RampRun::KPaper => "k_paper",
            RampRun::KTuned => "k_tuned",
        }
    }
}

/// Regulation quality of a ramp run while 30 <= T_amb <= 50 (the paper's zoom).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RampMetrics {
    pub k: f64,
    pub feedforward: bool,
    pub mean_abs_error_30_50: f64,
    pub max_abs_error_30_50: f64,
    pub t_at_800: f64,
    pub jumps: u64,
    pub wall_s: f64,
}

pub fn ramp_metrics(run: &Run, t_set: f64, k: f64, feedforward: bool) -> RampMetrics {
    let t_core: Vec<f64> = run.samples.iter().map(|s| s.t_core).collect();
    let t_amb: Vec<f64> = run.samples.iter().map(|s| s.t_amb).collect();
    let (mean, max) = error_30_50(&t_core, &t_amb, t_set);
    RampMetrics {
        k,
        feedforward,
        mean_abs_error_30_50: mean,
        max_abs_error_30_50: max,
        t_at_800: run.samples.last().map_or(f64::NAN, |s| s.t_core),
        jumps: run.stats.jumps,
        wall_s: run.wall_s,
    }
}

/// Runs one of the ramp runs with the given tuned gain.
pub fn ramp_run(
    which: RampRun,
    k_tuned: f64,
    regulator: &RegulatorParams,
    plant: &PlantParams,
    output_interval: f64,
    options: &SolverOptions,
    progress: &mut dyn FnMut(f64),
) -> Result<(Run, f64, bool), SimError> {
    let mut p = *regulator;
    let (k, ff) = match which {
        RampRun::NoFeedforward => (0.0, false),
        RampRun::KPaper => (crate::averaged::K_PAPER, true),
        RampRun::KTuned => (k_tuned, true),
    };
    p.k = k;
    p.feedforward = ff;
    let run = closed_loop(
        SpikeModel::B,
        &p,
        plant,
        RAMP_T0,
        &ramp_t_amb,
        RAMP_STOP,
        output_interval,
        options,
        progress,
    )?;
    Ok((run, k, ff))
}

/// Ripple of a signal over a time window: the peak-to-peak and rms of its deviation from a
/// centred moving mean of width `smooth` seconds, and the period of the deviation's strongest
/// spectral line (between one cycle per window and 5 Hz, [`dominant_period`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Ripple {
    pub peak_to_peak: f64,
    pub period_s: f64,
    pub rms: f64,
}

pub fn ripple(t: &[f64], y: &[f64], from: f64, to: f64, smooth: f64) -> Ripple {
    let dt = if t.len() > 1 { t[1] - t[0] } else { 1.0 };
    let m = moving_mean(y, ((smooth / dt).round() as usize).max(1));
    let dev: Vec<(f64, f64)> = (0..t.len())
        .filter(|&i| t[i] >= from && t[i] <= to)
        .map(|i| (t[i], y[i] - m[i]))
        .collect();
    let (mn, mx) = dev
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &(_, d)| {
            (a.min(d), b.max(d))
        });
    let rms = (dev.iter().map(|(_, d)| d * d).sum::<f64>() / dev.len().max(1) as f64).sqrt();
    // Lines up to 5 Hz are searched: sample the deviation every 50 ms (or as given, if coarser).
    let stride = ((0.05 / dt).floor() as usize).max(1);
    let (td, yd): (Vec<f64>, Vec<f64>) = dev.iter().copied().step_by(stride).unzip();
    let f_max = (0.25 / (dt * stride as f64)).min(5.0);
    let period = dominant_period(&td, &yd, 1.0 / (to - from).max(dt), f_max);
    Ripple {
        peak_to_peak: mx - mn,
        period_s: period,
        rms,
    }
}

/// Centred moving mean over `width` samples (shrinking at the ends).
pub fn moving_mean(y: &[f64], width: usize) -> Vec<f64> {
    let half = width / 2;
    let mut prefix = Vec::with_capacity(y.len() + 1);
    prefix.push(0.0);
    for v in y {
        prefix.push(prefix[prefix.len() - 1] + v);
    }
    (0..y.len())
        .map(|i| {
            let lo = i.saturating_sub(half);
            let hi = (i + half + 1).min(y.len());
            (prefix[hi] - prefix[lo]) / (hi - lo) as f64
        })
        .collect()
}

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
) -> Result<Beat, crate::averaged::AveragedError> {
    let mut p = *regulator;
    p.feedforward = false;
    let dt = 1e-3;
    let mut engine = crate::exact::ExactEngine::new(p, model)?;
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
    let i = crate::circuit::charge_currents(&p, t_core, t_core);
    let period = |k: usize| match model {
        SpikeModel::A => crate::circuit::neuron::period_a(&p, k, i[k]),
        SpikeModel::B => crate::circuit::neuron::period_b(&p, k, i[k]),
    };
    let beat = 1.0 / (1.0 / period(0) - 1.0 / period(1)).abs();
    Ok(Beat {
        t_core,
        predicted_beat_period_s: beat,
        measured_period_s: measured,
        u_fb_mean_peak_to_peak: r.peak_to_peak,
    })
}

/// Period (s) of the strongest spectral line of `y` between `f_min` and `f_max` (Hz): a direct
/// discrete Fourier sum over a 1e-3-relative frequency grid of the mean-removed signal. Plain
/// and O(n * grid), which is ample for the few seconds of signal it is used on.
pub fn dominant_period(t: &[f64], y: &[f64], f_min: f64, f_max: f64) -> f64 {
    let n = y.len().max(1) as f64;
    let mean = y.iter().sum::<f64>() / n;
    let (mut best_f, mut best_p) = (f64::NAN, -1.0);
    let mut f = f_min;
    while f <= f_max {
        let w = std::f64::consts::TAU * f;
        let (mut re, mut im) = (0.0, 0.0);
        for (ti, yi) in t.iter().zip(y) {
            let (s, c) = (w * ti).sin_cos();
            re += (yi - mean) * c;
            im += (yi - mean) * s;
        }
        let power = re * re + im * im;
        if power > best_p {
            best_p = power;
            best_f = f;
        }
        f *= 1.001;
    }
    1.0 / best_f
}
