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

/// Runs one closed-loop simulation and keeps every sample.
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
    let mut samples = Vec::with_capacity((stop / output_interval) as usize + 2);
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

/// Means of T over consecutive windows of `window` seconds (samples on a uniform grid).
pub fn window_means(samples: &[Sample], window: f64) -> Vec<f64> {
    let mut means = Vec::new();
    let (mut sum, mut n, mut k) = (0.0, 0usize, 1usize);
    for s in samples {
        // A sample exactly on a boundary closes the window before it (half-open windows).
        while s.t >= k as f64 * window - 1e-9 * window && n > 0 {
            means.push(sum / n as f64);
            sum = 0.0;
            n = 0;
            k += 1;
        }
        sum += s.t_core;
        n += 1;
    }
    if n > 0
        && samples
            .last()
            .is_some_and(|s| s.t >= k as f64 * window - 1e-9 * window)
    {
        means.push(sum / n as f64);
    }
    means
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
    let window: Vec<f64> = run
        .samples
        .iter()
        .filter(|s| (30.0..=50.0).contains(&s.t_amb))
        .map(|s| (s.t_core - t_set).abs())
        .collect();
    let mean = window.iter().sum::<f64>() / window.len().max(1) as f64;
    let max = window.iter().copied().fold(0.0, f64::max);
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

/// Ripple of a signal over a time window: the peak-to-peak of its deviation from a centred
/// moving mean of width `smooth` seconds, and its dominant period from the mean interval
/// between upward crossings of that mean.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Ripple {
    pub peak_to_peak: f64,
    pub period_s: f64,
    pub rms: f64,
}

pub fn ripple(t: &[f64], y: &[f64], from: f64, to: f64, smooth: f64) -> Ripple {
    let dt = if t.len() > 1 { t[1] - t[0] } else { 1.0 };
    let half = ((smooth / dt / 2.0).round() as usize).max(1);
    let idx: Vec<usize> = (0..t.len())
        .filter(|&i| t[i] >= from && t[i] <= to)
        .collect();
    let mut dev = Vec::with_capacity(idx.len());
    for &i in &idx {
        let lo = i.saturating_sub(half);
        let hi = (i + half).min(y.len() - 1);
        let m = y[lo..=hi].iter().sum::<f64>() / (hi - lo + 1) as f64;
        dev.push((t[i], y[i] - m));
    }
    let (mn, mx) = dev
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &(_, d)| {
            (a.min(d), b.max(d))
        });
    let rms = (dev.iter().map(|(_, d)| d * d).sum::<f64>() / dev.len().max(1) as f64).sqrt();
    let ups: Vec<f64> = dev
        .windows(2)
        .filter(|w| w[0].1 < 0.0 && w[1].1 >= 0.0)
        .map(|w| w[1].0)
        .collect();
    let period = if ups.len() > 1 {
        (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64
    } else {
        f64::NAN
    };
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
