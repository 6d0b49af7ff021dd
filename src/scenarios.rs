//! The named scenarios of DESIGN.md section 4 (the paper's section V): their definitions and
//! the model runs, as plain data in and plain data out. The analysis of the runs (window
//! means, ripple, the beat of the feedback pair) and the co-simulated counterparts are the
//! studies' business (package thermoreg-studies); files and figures are the CLI's.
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
#[derive(Debug, Clone)]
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
