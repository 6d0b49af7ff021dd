//! The coupling error of the master, measured (docs/coupling.md).
//!
//! 1. Model B (the FMUs' default): the ramp with the tuned K (`thermoregulator.ssd`) and
//!    without feedforward (`thermoregulator-feedback.ssd`) through the master, Jacobi and
//!    Gauss–Seidel, for each communication step, against the monolithic model B run
//!    ([`scenarios::ramp_run`]). Model B's jumps do not commute (DESIGN.md 3.9), so the runs
//!    are compared by statistics: the mean |T - T_set| while 30 <= T_amb <= 50 and the mean T
//!    over each 50 s window.
//! 2. Model A (`regulator.model=0`, tuned K, feedforward): against the monolithic model A
//!    ([`scenarios::closed_loop`]) pointwise on the 0.1 s output grid (max and RMS), with the
//!    observed order between successive steps, the differences between successive
//!    co-simulations, and the error per time window.
//! 3. A case with a known answer (`systems/tests/two-plants.ssd`: two ThermalPlant FMUs
//!    coupled through each other's T, a linear system with a closed form): the adaptive
//!    algorithm for several tolerances against the closed form, and the fixed-step Jacobi and
//!    Gauss–Seidel results against the closed form and against the exact discrete maps that
//!    the two algorithms define (held inputs, the plant's exact step).
//!
//! The results are typed; their serde names are the keys of `coupling.json`.

use std::path::PathBuf;
use std::time::Instant;

use cosim::loading::load_system;
use cosim::{Algorithm, MemoryObserver, Options, Override};
use serde::Serialize;
use thermoreg::models::SolverOptions;
use thermoreg::scenarios::{self, RampRun};
use thermoreg::{PlantParams, RegulatorParams, SpikeModel};

use crate::analysis::{self, error_30_50, max_abs, orders, per_window, rms, window_means};
use crate::reproduce::{measure_ubar, ramp_metrics};
use crate::{Progress, StudyError};

/// Output interval of every comparison (s).
pub const GRID: f64 = 0.1;
/// Width of the windows of the windowed means (s).
pub const MEAN_WINDOW: f64 = 50.0;

/// The parts of the study.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// Model B closed loop, statistics against the monolithic model B.
    ModelB,
    /// Model A closed loop, pointwise against the monolithic model A.
    ModelA,
    /// The two-plant system with a closed form: adaptive, Jacobi and Gauss–Seidel.
    Known,
}

/// What the study runs. [`CouplingOptions::check`] says which values it refuses.
#[derive(Debug, Clone)]
pub struct CouplingOptions {
    /// Folder of thermoregulator.ssd, thermoregulator-feedback.ssd and tests/two-plants.ssd.
    pub systems: PathBuf,
    /// Folder searched first for the FMUs.
    pub fmu_dir: Option<PathBuf>,
    pub parts: Vec<Part>,
    /// Communication steps of the model B study (ms).
    pub b_steps_ms: Vec<f64>,
    /// Communication steps of the model A study (ms).
    pub a_steps_ms: Vec<f64>,
    /// Steps of the model A study (ms) also compared with the T_amb-shifted monolithic run.
    pub a_shifted_ms: Vec<f64>,
    /// Horizon of the model A study (s).
    pub a_stop: f64,
    /// Tolerances of the adaptive runs on the known case.
    pub tolerances: Vec<f64>,
    /// Feedforward gain K; `None`: tuned by `ubar`.
    pub k: Option<f64>,
}

impl CouplingOptions {
    /// Refuses steps that are not positive or do not divide the output grid, a model A
    /// horizon shorter than one output interval and tolerances that are not positive.
    pub fn check(&self) -> Result<(), String> {
        for (name, v) in [
            ("b-steps-ms", &self.b_steps_ms),
            ("a-steps-ms", &self.a_steps_ms),
        ] {
            if let Some(h) = v.iter().find(|h| !(h.is_finite() && **h > 0.0)) {
                return Err(format!("--{name}: step {h} ms is not positive"));
            }
            if let Some(h) = v.iter().find(|h| {
                let r = GRID / (**h * 1e-3);
                (r - r.round()).abs() > 1e-6 * r
            }) {
                return Err(format!(
                    "--{name}: {GRID} s is not a whole multiple of {h} ms"
                ));
            }
        }
        if !(self.a_stop.is_finite() && self.a_stop >= GRID) {
            return Err(format!(
                "--a-stop {}: must be at least {GRID} s",
                self.a_stop
            ));
        }
        if let Some(t) = self
            .tolerances
            .iter()
            .find(|t| !(t.is_finite() && **t > 0.0))
        {
            return Err(format!("--tolerances: {t} is not positive"));
        }
        Ok(())
    }
}

// ----------------------------------------------------------------------------------------
// The results

/// The whole study (`coupling.json`).
#[derive(Debug, Clone, Serialize)]
pub struct Coupling {
    pub t_set_c: f64,
    pub k: f64,
    pub k_tuned: f64,
    pub grid_s: f64,
    /// Wall time of the tuning by `ubar` (s); in the Markdown header only.
    #[serde(skip)]
    pub tune_wall_s: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model_b: Option<ModelB>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model_a: Option<ModelA>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub known: Option<Known>,
    pub wall_s: f64,
}

/// A pair of results, one per fixed-step algorithm.
#[derive(Debug, Clone, Serialize)]
pub struct PerAlgorithm<T> {
    pub jacobi: T,
    #[serde(rename = "gauss-seidel")]
    pub gauss_seidel: T,
}

impl<T> PerAlgorithm<T> {
    pub fn get(&self, alg: Algorithm) -> &T {
        match alg {
            Algorithm::Jacobi => &self.jacobi,
            _ => &self.gauss_seidel,
        }
    }
}

/// The fixed-step algorithms compared, in the order of the tables.
pub const ALGORITHMS: [Algorithm; 2] = [Algorithm::Jacobi, Algorithm::GaussSeidel];

#[derive(Debug, Clone, Serialize)]
pub struct ModelB {
    pub k_tuned: ModelBCase,
    pub no_ff: ModelBCase,
}

/// One closed loop of the model B study (with or without feedforward).
#[derive(Debug, Clone, Serialize)]
pub struct ModelBCase {
    pub k: f64,
    pub feedforward: bool,
    pub monolithic: ModelBMonolithic,
    pub runs: Vec<ModelBRow>,
    pub monolithic_floor: Vec<ModelBFloor>,
}

#[derive(Debug, Clone, Serialize)]
pub struct ModelBMonolithic {
    pub mean_abs_error_30_50: f64,
    pub t_at_800: f64,
    pub means_50s: Vec<f64>,
    pub wall_s: f64,
}

/// The monolithic model B against itself, perturbed: the sensitivity floor.
#[derive(Debug, Clone, Serialize)]
pub struct ModelBFloor {
    pub perturbation: &'static str,
    pub diff_mean_abs_error_30_50: f64,
    pub max_abs_diff_50s_means: f64,
    pub pointwise_max_abs_diff: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct ModelBRow {
    pub step_ms: f64,
    #[serde(flatten)]
    pub runs: PerAlgorithm<ModelBRun>,
}

/// One co-simulation of the model B study against the monolithic run.
#[derive(Debug, Clone, Serialize)]
pub struct ModelBRun {
    pub shifted_monolithic: ModelBShifted,
    pub order: Vec<String>,
    pub steps: u64,
    pub wall_s: f64,
    pub real_time_factor: f64,
    pub mean_abs_error_30_50: f64,
    pub diff_mean_abs_error_30_50: f64,
    pub max_abs_diff_50s_means: f64,
    pub diff_50s_means: Vec<f64>,
    pub pointwise_max_abs_diff: f64,
    pub t_at_800: f64,
}

/// The monolithic run with T_amb shifted by the held input's mean lag, against the
/// monolithic run and against the co-simulation.
#[derive(Debug, Clone, Serialize)]
pub struct ModelBShifted {
    pub t_amb_delay_s: f64,
    pub diff_mean_abs_error_30_50: f64,
    pub max_abs_diff_50s_means: f64,
    pub cosim_minus_shifted_mean_abs_error_30_50: f64,
    pub cosim_vs_shifted_max_abs_diff_50s_means: f64,
    pub cosim_vs_shifted_pointwise_max_abs_diff: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct ModelA {
    pub stop_s: f64,
    pub k: f64,
    pub windows_s: Vec<(f64, f64)>,
    pub monolithic_wall_s: f64,
    pub monolithic_floor: Vec<ModelAFloor>,
    pub ripple_peak_to_peak_per_window: Vec<f64>,
    pub runs: PerAlgorithm<Vec<ModelARow>>,
}

#[derive(Debug, Clone, Serialize)]
pub struct ModelAFloor {
    pub perturbation: &'static str,
    pub max_abs_diff_per_window: Vec<f64>,
}

/// One co-simulation of the model A study against the monolithic model A.
#[derive(Debug, Clone, Serialize)]
pub struct ModelARow {
    pub step_ms: f64,
    pub vs_shifted_monolithic: Option<ModelAShifted>,
    pub max_abs_error: f64,
    pub rms_error: f64,
    pub max_abs_error_per_window: Vec<f64>,
    pub max_abs_diff_to_previous_step: Option<f64>,
    pub wall_s: f64,
    pub steps: u64,
    pub order: Vec<String>,
    pub order_max: Option<f64>,
    pub order_rms: Option<f64>,
    pub order_per_window: Vec<Option<f64>>,
}

#[derive(Debug, Clone, Serialize)]
pub struct ModelAShifted {
    pub t_amb_delay_s: f64,
    pub shifted_vs_monolithic_per_window: Vec<f64>,
    pub cosim_vs_shifted_per_window: Vec<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Known {
    pub system: &'static str,
    pub stop_s: f64,
    pub first_order_constants: PerAlgorithm<f64>,
    pub fixed: Vec<KnownFixedRow>,
    pub adaptive: Vec<KnownAdaptive>,
}

#[derive(Debug, Clone, Serialize)]
pub struct KnownFixedRow {
    pub step_s: f64,
    #[serde(flatten)]
    pub runs: PerAlgorithm<KnownFixed>,
}

#[derive(Debug, Clone, Serialize)]
pub struct KnownFixed {
    /// Signed error of T1 and T2 at the stop time over h.
    pub end_error_over_h: [f64; 2],
    pub max_abs_error: f64,
    pub error_over_h: f64,
    pub max_abs_diff_to_discrete_map: f64,
    pub order: Vec<String>,
}

#[derive(Debug, Clone, Serialize)]
pub struct KnownAdaptive {
    pub tolerance: f64,
    pub accepted_steps: u64,
    pub rejected_steps: u64,
    pub smallest_step_s: f64,
    pub largest_step_s: f64,
    pub max_local_error_scaled: f64,
    pub max_abs_error: f64,
    pub max_scaled_error: f64,
}

// ----------------------------------------------------------------------------------------
// Running the master

/// One co-simulation's recorded grid.
struct Trace {
    t: Vec<f64>,
    cols: Vec<Vec<f64>>,
    summary: cosim::Summary,
}

/// Runs `file` with `overrides`, recording `vars` every `output_interval` (`None`: a row after
/// every step).
#[allow(clippy::too_many_arguments)]
fn cosim_run(
    o: &CouplingOptions,
    file: &str,
    overrides: &[String],
    algorithm: Algorithm,
    step: f64,
    stop: f64,
    vars: &[&str],
    output_interval: Option<f64>,
) -> Result<Trace, StudyError> {
    let path = o.systems.join(file);
    let overrides = overrides
        .iter()
        .map(|o| o.parse::<Override>())
        .collect::<Result<Vec<_>, _>>()
        .map_err(StudyError::Invalid)?;
    let system = load_system(&path, o.fmu_dir.as_deref(), &overrides)?;
    let options = Options {
        start: 0.0,
        stop,
        step,
        algorithm,
        output_interval,
        variables: vars.iter().map(|s| s.to_string()).collect(),
        fmu_logging: false,
    };
    let mut observer = MemoryObserver::default();
    let summary = cosim::simulate(&system, None, options, &mut observer)
        .map_err(|e| StudyError::Cosim(path.display().to_string(), e))?;
    let cols = vars
        .iter()
        .map(|v| {
            observer.column(v).ok_or_else(|| {
                StudyError::Invalid(format!("{}: no column {v} recorded", path.display()))
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Trace {
        t: observer.times,
        cols,
        summary,
    })
}

/// Mean |T - T_set| over the samples with 30 <= T_amb <= 50.
fn mean_abs_error_30_50(t_core: &[f64], t_amb: &[f64], t_set: f64) -> f64 {
    error_30_50(t_core, t_amb, t_set).0
}

/// Checks that two grids are the same (to 1e-9 s) and returns their common length.
fn common_grid(a: &[f64], b: &[f64], what: &str) -> Result<usize, StudyError> {
    let n = a.len().min(b.len());
    if n == 0 || a.len().abs_diff(b.len()) > 1 {
        return Err(StudyError::Invalid(format!(
            "{what}: output grids differ ({} vs {} rows)",
            a.len(),
            b.len()
        )));
    }
    if let Some(i) = (0..n).find(|&i| (a[i] - b[i]).abs() > 1e-9) {
        return Err(StudyError::Invalid(format!(
            "{what}: output grids differ at row {i} ({} vs {})",
            a[i], b[i]
        )));
    }
    Ok(n)
}

/// The mean lag of a held T_amb (s): Jacobi feeds T_amb(t_n) over the step (h/2 late on
/// average), Gauss–Seidel with the ambient first T_amb(t_n+1) (h/2 early).
fn held_input_delay(alg: Algorithm, h: f64) -> f64 {
    match alg {
        Algorithm::Jacobi => 0.5 * h,
        _ => -0.5 * h,
    }
}

// ----------------------------------------------------------------------------------------
// Perturbations of the monolithic runs

/// A perturbation of the monolithic run, to measure how sensitive the closed loop is.
struct Perturbation {
    what: &'static str,
    t0: f64,
    plant: PlantParams,
    /// Delay of the ramp T_amb (s).
    t_amb_delay: f64,
    options: SolverOptions,
}

/// The monolithic ramp run itself.
fn unperturbed() -> Perturbation {
    Perturbation {
        what: "none",
        t0: scenarios::RAMP_T0,
        plant: PlantParams::default(),
        t_amb_delay: 0.0,
        options: SolverOptions::default(),
    }
}

/// The initial temperature moved by 1e-6 and by 1e-3 degC, the solver's tolerances / 100
/// (tiny one-off perturbations), and two tiny persistent ones of the size a coupling error
/// has: alpha times 1 + 1e-4, and T_amb delayed by 0.5 ms (what a held input does on average
/// at h = 1 ms).
fn perturbations() -> Vec<Perturbation> {
    let d = SolverOptions::default();
    let p = PlantParams::default();
    let base = |what, t0| Perturbation {
        what,
        t0,
        ..unperturbed()
    };
    vec![
        base("T(0) + 1e-6 degC", scenarios::RAMP_T0 + 1e-6),
        base("T(0) + 1e-3 degC", scenarios::RAMP_T0 + 1e-3),
        Perturbation {
            options: SolverOptions {
                rtol: d.rtol / 100.0,
                atol: d.atol / 100.0,
                ..d
            },
            ..base("rtol, atol / 100", scenarios::RAMP_T0)
        },
        Perturbation {
            plant: PlantParams {
                alpha: p.alpha * (1.0 + 1e-4),
                ..p
            },
            ..base("alpha x (1 + 1e-4)", scenarios::RAMP_T0)
        },
        Perturbation {
            t_amb_delay: 5e-4,
            ..base("T_amb delayed 0.5 ms", scenarios::RAMP_T0)
        },
    ]
}

fn perturbed_run(
    model: SpikeModel,
    reg: &RegulatorParams,
    q: &Perturbation,
    stop: f64,
) -> Result<scenarios::Run, StudyError> {
    let delay = q.t_amb_delay;
    Ok(scenarios::closed_loop(
        model,
        reg,
        &q.plant,
        q.t0,
        &move |t| scenarios::ramp_t_amb(t - delay),
        stop,
        GRID,
        &q.options,
        &mut |_| {},
    )?)
}

/// Boundaries of model A's error windows (s), up to `stop`.
fn error_windows(stop: f64) -> Vec<(f64, f64)> {
    let mut b = vec![0.0];
    for x in [25.0, 50.0, 100.0, 200.0, 400.0, 800.0] {
        if x < stop - 1e-9 {
            b.push(x);
        }
    }
    b.push(stop);
    b.windows(2).map(|w| (w[0], w[1])).collect()
}

// ----------------------------------------------------------------------------------------
// Part 1: model B

fn model_b_case(
    o: &CouplingOptions,
    which: RampRun,
    file: &str,
    label: &str,
    k: f64,
    t_set: f64,
    progress: &mut dyn Progress,
) -> Result<ModelBCase, StudyError> {
    let reg = RegulatorParams::default();
    let plant = PlantParams::default();
    let start = Instant::now();
    let (run, k_used, ff) = scenarios::ramp_run(
        which,
        k,
        &reg,
        &plant,
        GRID,
        &SolverOptions::default(),
        &mut |_| {},
    )?;
    let mono_wall = start.elapsed().as_secs_f64();
    let metrics = ramp_metrics(&run, t_set, k_used, ff);
    let t_mono: Vec<f64> = run.samples.iter().map(|s| s.t).collect();
    let core_mono: Vec<f64> = run.samples.iter().map(|s| s.t_core).collect();
    let amb_mono: Vec<f64> = run.samples.iter().map(|s| s.t_amb).collect();
    let means_mono = window_means(&t_mono, &core_mono, MEAN_WINDOW);
    // The sensitivity floor: the monolithic model against itself, perturbed.
    let mut p = reg;
    p.k = k_used;
    p.feedforward = ff;
    let mut floors = Vec::new();
    for q in perturbations() {
        let r = perturbed_run(SpikeModel::B, &p, &q, scenarios::RAMP_STOP)?;
        let core: Vec<f64> = r.samples.iter().map(|s| s.t_core).collect();
        let t: Vec<f64> = r.samples.iter().map(|s| s.t).collect();
        let n = common_grid(&t, &t_mono, "model B floor")?;
        // The window 30 <= T_amb <= 50 of the unperturbed ramp (T_amb may be delayed).
        let mean_err = mean_abs_error_30_50(&core[..n], &amb_mono[..n], t_set);
        let d50 = window_means(&t[..n], &core[..n], MEAN_WINDOW)
            .iter()
            .zip(&means_mono)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let d: Vec<f64> = (0..n).map(|i| core[i] - core_mono[i]).collect();
        floors.push(ModelBFloor {
            perturbation: q.what,
            diff_mean_abs_error_30_50: mean_err - metrics.mean_abs_error_30_50,
            max_abs_diff_50s_means: d50,
            pointwise_max_abs_diff: max_abs(&d),
        });
    }
    let overrides: Vec<String> = if ff {
        vec![format!("regulator.K={k_used}")]
    } else {
        vec![]
    };
    let mut rows = Vec::new();
    for &h_ms in &o.b_steps_ms {
        let mut runs = Vec::with_capacity(2);
        for alg in ALGORITHMS {
            let tr = cosim_run(
                o,
                file,
                &overrides,
                alg,
                h_ms * 1e-3,
                scenarios::RAMP_STOP,
                &["ambient.T_amb", "plant.T"],
                Some(GRID),
            )?;
            let n = common_grid(&tr.t, &t_mono, label)?;
            let mean_err = mean_abs_error_30_50(&tr.cols[1], &tr.cols[0], t_set);
            let means = window_means(&tr.t[..n], &tr.cols[1][..n], MEAN_WINDOW);
            let diffs: Vec<f64> = means.iter().zip(&means_mono).map(|(a, b)| a - b).collect();
            let d50 = max_abs(&diffs);
            let d: Vec<f64> = (0..n).map(|i| tr.cols[1][i] - core_mono[i]).collect();
            let delay = held_input_delay(alg, h_ms * 1e-3);
            let shifted = perturbed_run(
                SpikeModel::B,
                &p,
                &Perturbation {
                    t_amb_delay: delay,
                    ..unperturbed()
                },
                scenarios::RAMP_STOP,
            )?;
            let core_s: Vec<f64> = shifted.samples.iter().map(|s| s.t_core).collect();
            let m = n.min(core_s.len());
            let mean_s = mean_abs_error_30_50(&core_s[..m], &amb_mono[..m], t_set);
            let means_s = window_means(&tr.t[..m], &core_s[..m], MEAN_WINDOW);
            let d50_s = max_abs(
                &means_s
                    .iter()
                    .zip(&means_mono)
                    .map(|(a, b)| a - b)
                    .collect::<Vec<_>>(),
            );
            let d50_cs = max_abs(
                &means
                    .iter()
                    .zip(&means_s)
                    .map(|(a, b)| a - b)
                    .collect::<Vec<_>>(),
            );
            let d_cs: Vec<f64> = (0..m).map(|i| tr.cols[1][i] - core_s[i]).collect();
            progress.note(&format!(
                "model B {label} {} h = {h_ms} ms: dmean {:+.4} d50 {:.4} degC ({:.2} s)",
                alg.name(),
                mean_err - metrics.mean_abs_error_30_50,
                d50,
                tr.summary.wall_time.as_secs_f64()
            ));
            runs.push(ModelBRun {
                shifted_monolithic: ModelBShifted {
                    t_amb_delay_s: delay,
                    diff_mean_abs_error_30_50: mean_s - metrics.mean_abs_error_30_50,
                    max_abs_diff_50s_means: d50_s,
                    cosim_minus_shifted_mean_abs_error_30_50: mean_err - mean_s,
                    cosim_vs_shifted_max_abs_diff_50s_means: d50_cs,
                    cosim_vs_shifted_pointwise_max_abs_diff: max_abs(&d_cs),
                },
                order: tr.summary.order.clone(),
                steps: tr.summary.steps,
                wall_s: tr.summary.wall_time.as_secs_f64(),
                real_time_factor: tr.summary.real_time_factor(),
                mean_abs_error_30_50: mean_err,
                diff_mean_abs_error_30_50: mean_err - metrics.mean_abs_error_30_50,
                max_abs_diff_50s_means: d50,
                diff_50s_means: diffs,
                pointwise_max_abs_diff: max_abs(&d),
                t_at_800: tr.cols[1].last().copied().unwrap_or(f64::NAN),
            });
        }
        let gauss_seidel = runs.pop().expect("two algorithms");
        let jacobi = runs.pop().expect("two algorithms");
        rows.push(ModelBRow {
            step_ms: h_ms,
            runs: PerAlgorithm {
                jacobi,
                gauss_seidel,
            },
        });
    }
    Ok(ModelBCase {
        k: k_used,
        feedforward: ff,
        monolithic: ModelBMonolithic {
            mean_abs_error_30_50: metrics.mean_abs_error_30_50,
            t_at_800: metrics.t_at_800,
            means_50s: means_mono,
            wall_s: mono_wall,
        },
        runs: rows,
        monolithic_floor: floors,
    })
}

fn model_b(
    o: &CouplingOptions,
    k: f64,
    t_set: f64,
    progress: &mut dyn Progress,
) -> Result<ModelB, StudyError> {
    Ok(ModelB {
        k_tuned: model_b_case(
            o,
            RampRun::KTuned,
            "thermoregulator.ssd",
            "k_tuned",
            k,
            t_set,
            progress,
        )?,
        no_ff: model_b_case(
            o,
            RampRun::NoFeedforward,
            "thermoregulator-feedback.ssd",
            "no_ff",
            k,
            t_set,
            progress,
        )?,
    })
}

// ----------------------------------------------------------------------------------------
// Part 2: model A

fn model_a_mono(
    reg: &RegulatorParams,
    q: &Perturbation,
    stop: f64,
) -> Result<(Vec<f64>, Vec<f64>), StudyError> {
    let r = perturbed_run(SpikeModel::A, reg, q, stop)?;
    Ok((
        r.samples.iter().map(|s| s.t).collect(),
        r.samples.iter().map(|s| s.t_core).collect(),
    ))
}

fn model_a(o: &CouplingOptions, k: f64, progress: &mut dyn Progress) -> Result<ModelA, StudyError> {
    let stop = o.a_stop;
    let reg = RegulatorParams {
        k,
        feedforward: true,
        ..RegulatorParams::default()
    };
    let start = Instant::now();
    let (t_mono, core_mono) = model_a_mono(&reg, &unperturbed(), stop)?;
    let mono_wall = start.elapsed().as_secs_f64();
    progress.note(&format!("model A monolithic: {stop} s in {mono_wall:.2} s"));
    let windows = error_windows(stop);
    // How sensitive the monolithic model A is: perturbed against unperturbed, per window; and
    // the ripple of T (peak-to-peak of T minus its 5 s moving mean), which bounds the
    // pointwise difference of two runs whose ripples have lost phase.
    let mut floors = Vec::new();
    for q in perturbations() {
        let (t, core) = model_a_mono(&reg, &q, stop)?;
        let n = common_grid(&t, &t_mono, "model A floor")?;
        let d: Vec<f64> = (0..n).map(|i| core[i] - core_mono[i]).collect();
        floors.push(ModelAFloor {
            perturbation: q.what,
            max_abs_diff_per_window: per_window(&t[..n], &d, &windows),
        });
    }
    let smooth = analysis::moving_mean(&core_mono, (5.0 / GRID).round() as usize);
    let dev: Vec<f64> = core_mono.iter().zip(&smooth).map(|(a, b)| a - b).collect();
    let ripple: Vec<f64> = windows
        .iter()
        .enumerate()
        .map(|(k, &(lo, hi))| {
            let last = k + 1 == windows.len();
            let (mn, mx) = t_mono
                .iter()
                .zip(&dev)
                .filter(|(ti, _)| **ti >= lo - 1e-9 && (**ti < hi - 1e-9 || last))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (_, x)| {
                    (a.min(*x), b.max(*x))
                });
            mx - mn
        })
        .collect();
    let overrides = vec![format!("regulator.K={k}"), "regulator.model=0".to_string()];
    let hs: Vec<f64> = o.a_steps_ms.iter().map(|h| h * 1e-3).collect();
    let mut by_alg = Vec::with_capacity(2);
    for alg in ALGORITHMS {
        let mut traces: Vec<Trace> = Vec::new();
        for &h in &hs {
            let tr = cosim_run(
                o,
                "thermoregulator.ssd",
                &overrides,
                alg,
                h,
                stop,
                &["ambient.T_amb", "plant.T"],
                Some(GRID),
            )?;
            progress.note(&format!(
                "model A {} h = {} ms: {:.2} s",
                alg.name(),
                h * 1e3,
                tr.summary.wall_time.as_secs_f64()
            ));
            traces.push(tr);
        }
        let mut rows = Vec::new();
        for (i, tr) in traces.iter().enumerate() {
            let n = common_grid(&tr.t, &t_mono, "model A")?;
            let d: Vec<f64> = (0..n).map(|j| tr.cols[1][j] - core_mono[j]).collect();
            let succ = (i > 0).then(|| {
                let p = &traces[i - 1];
                let m = p.cols[1].len().min(n);
                (0..m)
                    .map(|j| (tr.cols[1][j] - p.cols[1][j]).abs())
                    .fold(0.0, f64::max)
            });
            // Against the monolithic run with T_amb shifted by the held input's mean lag.
            let shifted = if o
                .a_shifted_ms
                .iter()
                .any(|x| (x * 1e-3 - hs[i]).abs() < 1e-12)
            {
                let delay = held_input_delay(alg, hs[i]);
                let (_, core_s) = model_a_mono(
                    &reg,
                    &Perturbation {
                        t_amb_delay: delay,
                        ..unperturbed()
                    },
                    stop,
                )?;
                let m = n.min(core_s.len());
                let ds: Vec<f64> = (0..m).map(|j| tr.cols[1][j] - core_s[j]).collect();
                let dm: Vec<f64> = (0..m).map(|j| core_s[j] - core_mono[j]).collect();
                Some(ModelAShifted {
                    t_amb_delay_s: delay,
                    shifted_vs_monolithic_per_window: per_window(&tr.t[..m], &dm, &windows),
                    cosim_vs_shifted_per_window: per_window(&tr.t[..m], &ds, &windows),
                })
            } else {
                None
            };
            rows.push(ModelARow {
                step_ms: hs[i] * 1e3,
                vs_shifted_monolithic: shifted,
                max_abs_error: max_abs(&d),
                rms_error: rms(&d),
                max_abs_error_per_window: per_window(&tr.t[..n], &d, &windows),
                max_abs_diff_to_previous_step: succ,
                wall_s: tr.summary.wall_time.as_secs_f64(),
                steps: tr.summary.steps,
                order: tr.summary.order.clone(),
                order_max: None,
                order_rms: None,
                order_per_window: Vec::new(),
            });
        }
        let e_max: Vec<f64> = rows.iter().map(|r| r.max_abs_error).collect();
        let e_rms: Vec<f64> = rows.iter().map(|r| r.rms_error).collect();
        let p_max = orders(&hs, &e_max);
        let p_rms = orders(&hs, &e_rms);
        // The order per window, from the max error in each window.
        let p_win: Vec<Vec<Option<f64>>> = (0..windows.len())
            .map(|w| {
                let e: Vec<f64> = rows.iter().map(|r| r.max_abs_error_per_window[w]).collect();
                orders(&hs, &e)
            })
            .collect();
        for (i, r) in rows.iter_mut().enumerate() {
            r.order_max = p_max[i];
            r.order_rms = p_rms[i];
            r.order_per_window = (0..windows.len()).map(|w| p_win[w][i]).collect();
        }
        by_alg.push(rows);
    }
    let gauss_seidel = by_alg.pop().expect("two algorithms");
    let jacobi = by_alg.pop().expect("two algorithms");
    Ok(ModelA {
        stop_s: stop,
        k,
        windows_s: windows,
        monolithic_wall_s: mono_wall,
        monolithic_floor: floors,
        ripple_peak_to_peak_per_window: ripple,
        runs: PerAlgorithm {
            jacobi,
            gauss_seidel,
        },
    })
}

// ----------------------------------------------------------------------------------------
// Part 3: the known case

/// The two-plant system of `systems/tests/two-plants.ssd`: dT_i/dt = a_i (T_other - T_i) -
/// g_i V_i with held V.
#[derive(Debug, Clone, Copy)]
pub struct TwoPlants {
    pub a: [f64; 2],
    pub g: [f64; 2],
    pub v: [f64; 2],
    pub t0: [f64; 2],
}

/// The values written in `systems/tests/two-plants.ssd`.
pub const TWO_PLANTS: TwoPlants = TwoPlants {
    a: [2.0, 0.5],
    g: [1.0, 1.0],
    v: [2.0, -0.5],
    t0: [1.0, 0.0],
};
pub const KNOWN_SYSTEM: &str = "tests/two-plants.ssd";
pub const KNOWN_STOP: f64 = 4.0;
/// The fixed steps of the known case (s).
pub const KNOWN_STEPS: [f64; 5] = [0.1, 0.05, 0.02, 0.01, 0.005];

impl TwoPlants {
    /// The closed form: D = T1 - T2 relaxes exponentially, S = a2 T1 + a1 T2 moves linearly.
    pub fn exact(&self, t: f64) -> [f64; 2] {
        let [a1, a2] = self.a;
        let b = [-self.g[0] * self.v[0], -self.g[1] * self.v[1]];
        let lam = a1 + a2;
        let d_inf = (b[0] - b[1]) / lam;
        let d = d_inf + (self.t0[0] - self.t0[1] - d_inf) * (-lam * t).exp();
        let s = a2 * self.t0[0] + a1 * self.t0[1] + (a2 * b[0] + a1 * b[1]) * t;
        [(s + a1 * d) / lam, (s - a2 * d) / lam]
    }

    /// The closed form from the state `x0` after time `t` (for the local error of a step).
    pub fn exact_from(&self, x0: [f64; 2], t: f64) -> [f64; 2] {
        TwoPlants { t0: x0, ..*self }.exact(t)
    }

    /// The first-order coupling error at the end, once T1 - T2 has settled: e(stop) = c h.
    /// S = a2 T1 + a1 T2 has no restoring force, so its error per step stays. Holding p2's T
    /// over a step costs p1 -a1 T2' h^2/2; feeding p2 T1 of the start of the step (Jacobi)
    /// costs it -a2 T1' h^2/2, of the end of the step (Gauss–Seidel, p1 first) +a2 T1' h^2/2.
    /// Summed over the run: Jacobi dS = -a1 a2 h/2 [T1 + T2] (the change over the run),
    /// Gauss–Seidel dS = +a1 a2 h/2 [T1 - T2]; both temperatures end off by dS/(a1 + a2).
    pub fn first_order_constants(&self, stop: f64) -> (f64, f64) {
        let [a1, a2] = self.a;
        let (x0, x1) = (self.t0, self.exact(stop));
        let lam = a1 + a2;
        let jacobi = -a1 * a2 / 2.0 * ((x1[0] + x1[1]) - (x0[0] + x0[1])) / lam;
        let gs = a1 * a2 / 2.0 * ((x1[0] - x1[1]) - (x0[0] - x0[1])) / lam;
        (jacobi, gs)
    }

    /// One plant's exact step with its inputs held (the ThermalPlant FMU's own formula).
    fn plant_step(&self, i: usize, t: f64, t_amb: f64, h: f64) -> f64 {
        let t_eq = t_amb - self.g[i] * self.v[i] / self.a[i];
        t + (t_eq - t) * -(-self.a[i] * h).exp_m1()
    }

    /// The discrete map of the fixed-step algorithm, computed independently of the master:
    /// Jacobi feeds each plant the other's T at t_n; Gauss–Seidel (order p1, p2) feeds p2 the
    /// T1 of t_{n+1}.
    pub fn discrete(&self, gauss_seidel: bool, h: f64, n: usize) -> [f64; 2] {
        let mut x = self.t0;
        for _ in 0..n {
            let t1 = self.plant_step(0, x[0], x[1], h);
            let t2 = self.plant_step(1, x[1], if gauss_seidel { t1 } else { x[0] }, h);
            x = [t1, t2];
        }
        x
    }
}

fn known(o: &CouplingOptions) -> Result<Known, StudyError> {
    let sys = TWO_PLANTS;
    let vars = ["p1.T", "p2.T"];
    let file = KNOWN_SYSTEM;
    let err_vs = |tr: &Trace, f: &dyn Fn(usize, f64) -> [f64; 2]| -> (f64, f64) {
        let (mut abs, mut scaled) = (0.0f64, 0.0f64);
        for (j, &t) in tr.t.iter().enumerate() {
            let y = f(j, t);
            for (col, yc) in tr.cols.iter().zip(y) {
                let e = (col[j] - yc).abs();
                abs = abs.max(e);
                scaled = scaled.max(e / (1.0 + yc.abs()));
            }
        }
        (abs, scaled)
    };
    // Fixed steps: error against the closed form, and the master against the discrete map.
    let (c_j, c_gs) = sys.first_order_constants(KNOWN_STOP);
    let mut fixed = Vec::new();
    for &h in &KNOWN_STEPS {
        let mut runs = Vec::with_capacity(2);
        for alg in ALGORITHMS {
            let tr = cosim_run(o, file, &[], alg, h, KNOWN_STOP, &vars, Some(GRID))?;
            let (e, _) = err_vs(&tr, &|_, t| sys.exact(t));
            let per_row = (GRID / h).round() as usize;
            let (m, _) = err_vs(&tr, &|j, _| {
                sys.discrete(alg == Algorithm::GaussSeidel, h, j * per_row)
            });
            let last = tr.t.len() - 1;
            let end = [0, 1].map(|c| tr.cols[c][last] - sys.exact(tr.t[last])[c]);
            runs.push(KnownFixed {
                end_error_over_h: [end[0] / h, end[1] / h],
                max_abs_error: e,
                error_over_h: e / h,
                max_abs_diff_to_discrete_map: m,
                order: tr.summary.order.clone(),
            });
        }
        let gauss_seidel = runs.pop().expect("two algorithms");
        let jacobi = runs.pop().expect("two algorithms");
        fixed.push(KnownFixedRow {
            step_s: h,
            runs: PerAlgorithm {
                jacobi,
                gauss_seidel,
            },
        });
    }
    // Adaptive: a row after every accepted step, so that each step's local error can be
    // measured against the closed form started from the step's initial state.
    let mut adaptive = Vec::new();
    for &tol in &o.tolerances {
        let tr = cosim_run(
            o,
            file,
            &[],
            Algorithm::Adaptive { tolerance: tol },
            KNOWN_ADAPTIVE_MAX_STEP,
            KNOWN_STOP,
            &vars,
            None,
        )?;
        let (e, s) = err_vs(&tr, &|_, t| sys.exact(t));
        let mut local = 0.0f64;
        for j in 1..tr.t.len() {
            let y0 = [tr.cols[0][j - 1], tr.cols[1][j - 1]];
            let y = sys.exact_from(y0, tr.t[j] - tr.t[j - 1]);
            for (c, yc) in y.iter().enumerate() {
                let got = tr.cols[c][j];
                local = local.max((got - yc).abs() / (1.0 + got.abs()));
            }
        }
        let sm = &tr.summary;
        adaptive.push(KnownAdaptive {
            tolerance: tol,
            accepted_steps: sm.steps,
            rejected_steps: sm.rejected_steps,
            smallest_step_s: sm.smallest_step,
            largest_step_s: sm.largest_step,
            max_local_error_scaled: local,
            max_abs_error: e,
            max_scaled_error: s,
        });
    }
    Ok(Known {
        system: file,
        stop_s: KNOWN_STOP,
        first_order_constants: PerAlgorithm {
            jacobi: c_j,
            gauss_seidel: c_gs,
        },
        fixed,
        adaptive,
    })
}

/// The adaptive algorithm's largest step on the known case (s): the output grid.
pub const KNOWN_ADAPTIVE_MAX_STEP: f64 = GRID;

// ----------------------------------------------------------------------------------------

/// Runs the parts of the study that `o.parts` names, after tuning K by `ubar` (as `thermoreg
/// tune` does with its defaults).
pub fn coupling(o: &CouplingOptions, progress: &mut dyn Progress) -> Result<Coupling, StudyError> {
    o.check().map_err(StudyError::Invalid)?;
    let total = Instant::now();
    let reg = RegulatorParams::default();
    let plant = PlantParams::default();
    let start = Instant::now();
    let (_, tuning) = measure_ubar(&reg, &plant, 1e-4, 10.0, &mut ())?;
    let tune_wall_s = start.elapsed().as_secs_f64();
    let k = o.k.unwrap_or(tuning.k_tuned);
    if !k.is_finite() {
        return Err(StudyError::Invalid(format!("--k {k}: must be finite")));
    }
    let t_set = tuning.t_set_c;
    let model_b = if o.parts.contains(&Part::ModelB) {
        Some(model_b(o, k, t_set, progress)?)
    } else {
        None
    };
    let model_a = if o.parts.contains(&Part::ModelA) {
        Some(model_a(o, k, progress)?)
    } else {
        None
    };
    let known = if o.parts.contains(&Part::Known) {
        Some(known(o)?)
    } else {
        None
    };
    Ok(Coupling {
        t_set_c: t_set,
        k,
        k_tuned: tuning.k_tuned,
        grid_s: GRID,
        tune_wall_s,
        model_b,
        model_a,
        known,
        wall_s: total.elapsed().as_secs_f64(),
    })
}
