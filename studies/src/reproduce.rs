//! The paper's study on the monolithic models (section V, DESIGN.md 4): scenario `ubar` (u~(T),
//! T_set, c and the tuned K), scenario `models` (models A and B side by side) and scenario
//! `ramp` (three runs), with what the study derives from them: the regulation error in the
//! paper's zoom, the ripple of T, the beat of the feedback pair and the equilibrium errors
//! that the averaged model predicts.

use std::time::Instant;

use thermoreg::averaged::{self, Tuning, UbarCurve, UbarOptions};
use thermoreg::models::SolverOptions;
use thermoreg::scenarios::{self, ModelsScenario, RampRun, Run};
use thermoreg::{PlantParams, RegulatorParams, SpikeModel};

use crate::analysis::{self, Ripple};
use crate::beat::{self, Beat};
use crate::{Progress, StudyError};

/// The paper's Matlab/HyEQ figures for scenario `models` (DESIGN.md 3.8): jumps and wall
/// time (s) of model A and of model B.
pub const PAPER_MODEL_A: (u64, f64) = (1405, 11.9);
pub const PAPER_MODEL_B: (u64, f64) = (705, 2.2);
/// The paper's set point (degC), quoted beside the measured one.
pub const T_SET_PAPER_C: f64 = 39.84;

/// What the study runs with.
#[derive(Debug, Clone, Copy)]
pub struct ReproduceOptions {
    pub regulator: RegulatorParams,
    pub plant: PlantParams,
    /// Output interval of scenario `models` (s).
    pub models_dt: f64,
    /// Output interval of scenario `ramp` (s).
    pub ramp_dt: f64,
    /// Sampling interval of u when averaging u~(T) over each level (s).
    pub ubar_sample_dt: f64,
    /// Half width (degC) of the window around T_set over which the slope of u~ is fitted.
    pub fit_half_width: f64,
}

/// Scenario `ubar` alone: u~(T) and the tuning derived from it (DESIGN.md 2).
pub fn measure_ubar(
    regulator: &RegulatorParams,
    plant: &PlantParams,
    sample_dt: f64,
    fit_half_width: f64,
    progress: &mut dyn Progress,
) -> Result<(UbarCurve, Tuning), StudyError> {
    let opts = UbarOptions {
        sample_dt,
        ..UbarOptions::default()
    };
    progress.stage("ubar", 81);
    let curve = averaged::ubar_curve(regulator, &opts, &mut |done, total| {
        progress.position(done as u64, total as u64);
    })?;
    progress.finish();
    let tuning = averaged::tune(&curve, regulator, plant, fit_half_width)?;
    Ok((curve, tuning))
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
    let (mean, max) = analysis::error_30_50(&t_core, &t_amb, t_set);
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

/// Models A and B of scenario `models` compared: pointwise, by 1 s means, and by the
/// steady-state ripple of T (after the start-up, 5..20 s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelsComparison {
    pub max_pointwise_abs_dt: f64,
    pub max_abs_diff_1s_means_t: f64,
    pub ripple_a_5_20: Ripple,
    pub ripple_b_5_20: Ripple,
}

/// One run of scenario `ramp` with its metrics.
#[derive(Debug, Clone)]
pub struct RampResult {
    pub which: RampRun,
    pub run: Run,
    pub metrics: RampMetrics,
}

/// Ripple of T in the tuned ramp run (deviation from its 5 s moving mean) over the zoom
/// window 30..50 degC and over its parts below, across and above T_set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RampRipple {
    pub k_tuned_30_50: Ripple,
    pub k_tuned_30_37: Ripple,
    pub k_tuned_43_50: Ripple,
    pub k_tuned_38_42: Ripple,
}

/// The averaged model's equilibrium errors e* = T - T_set at one ambient temperature (paper
/// section IV): linear, without and with feedforward, and the nonlinear equilibrium without.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PredictedErrors {
    pub t_amb: f64,
    pub e_star_no_ff: f64,
    pub e_star_k_tuned: f64,
    pub e_star_k_paper: f64,
    pub equilibrium_nonlinear_no_ff: f64,
}

/// Everything the study computed.
#[derive(Debug, Clone)]
pub struct Reproduction {
    pub curve: UbarCurve,
    pub tuning: Tuning,
    /// Where V_G1 = V_G2 (DESIGN.md 3.1), beside T_set.
    pub gate_crossing_c: Option<f64>,
    pub ubar_wall_s: f64,
    pub models: ModelsScenario,
    pub models_comparison: ModelsComparison,
    /// The runs in the order of [`RampRun::ALL`].
    pub ramp: Vec<RampResult>,
    pub ramp_ripple: RampRipple,
    /// The beat of the feedback pair with T held near T_set (the cause of the ripple).
    pub beats: Vec<Beat>,
    pub predicted_equilibrium_errors: Vec<PredictedErrors>,
}

impl Reproduction {
    /// The ramp run `which`.
    pub fn ramp_result(&self, which: RampRun) -> Option<&RampResult> {
        self.ramp.iter().find(|r| r.which == which)
    }
}

fn column(run: &Run, f: impl Fn(&thermoreg::models::Sample) -> f64) -> Vec<f64> {
    run.samples.iter().map(f).collect()
}

/// Runs scenarios `ubar`, `models` and `ramp` and what the study derives from them.
pub fn reproduce(
    o: &ReproduceOptions,
    progress: &mut dyn Progress,
) -> Result<Reproduction, StudyError> {
    let (regulator, plant) = (&o.regulator, &o.plant);
    let options = SolverOptions::default();

    // --- scenario ubar -------------------------------------------------------------------
    let ubar_start = Instant::now();
    let (curve, tuning) = measure_ubar(
        regulator,
        plant,
        o.ubar_sample_dt,
        o.fit_half_width,
        progress,
    )?;
    let ubar_wall_s = ubar_start.elapsed().as_secs_f64();
    let gate_crossing_c = averaged::gate_crossing(regulator, 0.0, 100.0);

    // --- scenario models -----------------------------------------------------------------
    let total = (2.0 * scenarios::MODELS_STOP / o.models_dt) as u64;
    progress.stage("models", total);
    let mut n = 0u64;
    let models = scenarios::models_scenario(regulator, plant, o.models_dt, &options, &mut |_| {
        n += 1;
        if n.is_multiple_of(1000) {
            progress.position(n, total);
        }
    })?;
    progress.finish();
    let t = column(&models.a, |s| s.t);
    let (core_a, core_b) = (
        column(&models.a, |s| s.t_core),
        column(&models.b, |s| s.t_core),
    );
    let models_comparison = ModelsComparison {
        max_pointwise_abs_dt: analysis::max_abs_diff(&core_a, &core_b),
        max_abs_diff_1s_means_t: analysis::max_abs_diff(
            &analysis::window_means(&t, &core_a, 1.0),
            &analysis::window_means(&t, &core_b, 1.0),
        ),
        ripple_a_5_20: analysis::ripple(&t, &core_a, 5.0, 20.0, 1.0),
        ripple_b_5_20: analysis::ripple(&t, &core_b, 5.0, 20.0, 1.0),
    };

    // --- scenario ramp -------------------------------------------------------------------
    let mut ramp = Vec::new();
    for which in RampRun::ALL {
        let total = scenarios::RAMP_STOP as u64;
        progress.stage(which.key(), total);
        let (run, k, ff) = scenarios::ramp_run(
            which,
            tuning.k_tuned,
            regulator,
            plant,
            o.ramp_dt,
            &options,
            &mut |t| progress.position(t as u64, total),
        )?;
        progress.finish();
        let metrics = ramp_metrics(&run, tuning.t_set_c, k, ff);
        ramp.push(RampResult {
            which,
            run,
            metrics,
        });
    }
    // Ripple of the tuned run inside the zoom window (and its parts): deviation from a 5 s
    // moving mean, on the grid of the first run (all three share it).
    let t_r = column(&ramp[0].run, |s| s.t);
    let tuned = ramp
        .iter()
        .find(|x| x.which == RampRun::KTuned)
        .map(|x| column(&x.run, |s| s.t_core))
        .unwrap_or_default();
    let from = 30.0 / 80.0 * scenarios::RAMP_STOP;
    let to = 50.0 / 80.0 * scenarios::RAMP_STOP;
    let ramp_ripple = RampRipple {
        k_tuned_30_50: analysis::ripple(&t_r, &tuned, from, to, 5.0),
        k_tuned_30_37: analysis::ripple(&t_r, &tuned, 300.0, 370.0, 5.0),
        k_tuned_43_50: analysis::ripple(&t_r, &tuned, 430.0, 500.0, 5.0),
        k_tuned_38_42: analysis::ripple(&t_r, &tuned, 380.0, 420.0, 5.0),
    };

    // The beat of the feedback pair near T_set (the cause of the ripple; docs/ripple.md).
    let beats = [-0.8, -0.5, -0.2, 0.2, 0.5, 0.8]
        .iter()
        .map(|de| beat::phase_beat(regulator, SpikeModel::B, tuning.t_set_c + de, 30.0, 0.25))
        .collect::<Result<Vec<_>, _>>()?;

    let predicted_equilibrium_errors = [0.0, 20.0, 30.0, 50.0, 80.0]
        .iter()
        .map(|&ta| {
            let d = ta - tuning.t_set_c;
            let c = tuning.c_per_s;
            PredictedErrors {
                t_amb: ta,
                e_star_no_ff: averaged::e_star_feedback(plant.alpha, c, d),
                e_star_k_tuned: averaged::e_star_feedforward(plant.alpha, c, tuning.k_tuned, d),
                e_star_k_paper: averaged::e_star_feedforward(plant.alpha, c, averaged::K_PAPER, d),
                equilibrium_nonlinear_no_ff: averaged::equilibrium_nonlinear(
                    &curve, regulator, plant, ta, 0.0,
                ) - tuning.t_set_c,
            }
        })
        .collect();

    Ok(Reproduction {
        curve,
        tuning,
        gate_crossing_c,
        ubar_wall_s,
        models,
        models_comparison,
        ramp,
        ramp_ripple,
        beats,
        predicted_equilibrium_errors,
    })
}
