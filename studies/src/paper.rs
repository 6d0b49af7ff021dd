//! The main job's second half: the ramp experiment of scenario `ramp` co-simulated through
//! the FMUs and the master (Gauss–Seidel), with the tuned K and without feedforward, each
//! beside its monolithic model B run from [`crate::reproduce`].

use std::path::PathBuf;

use cosim::loading::load_system;
use cosim::{Algorithm, MemoryObserver, Options, Override, SystemStructure};
use thermoreg::scenarios::{self, RampRun};

use crate::analysis;
use crate::reproduce::Reproduction;
use crate::StudyError;

/// The systems of the two runs: with feedforward (the regulator's K set to the tuned value)
/// and feedback only.
pub const SYSTEM_FEEDFORWARD: &str = "thermoregulator.ssd";
pub const SYSTEM_FEEDBACK: &str = "thermoregulator-feedback.ssd";

/// The variables recorded from the co-simulation.
pub const VARS: [&str; 5] = [
    "ambient.T_amb",
    "plant.T",
    "regulator.u_fb",
    "regulator.u_ff",
    "regulator.V_out",
];

/// Where the systems and FMUs are, and how the co-simulation steps.
#[derive(Debug, Clone)]
pub struct PaperOptions {
    /// Folder of thermoregulator.ssd and thermoregulator-feedback.ssd.
    pub systems: PathBuf,
    /// Folder searched first for the FMUs.
    pub fmu_dir: Option<PathBuf>,
    /// Communication step (s).
    pub step: f64,
    /// Output interval (s): that of the monolithic ramp runs, so the grids match.
    pub output_interval: f64,
}

/// Loads both systems and their FMUs, so that a missing build is reported before the study's
/// minutes of work.
pub fn check_systems(o: &PaperOptions) -> Result<(), StudyError> {
    for file in [SYSTEM_FEEDFORWARD, SYSTEM_FEEDBACK] {
        load_system(&o.systems.join(file), o.fmu_dir.as_deref(), &[])?;
    }
    Ok(())
}

/// One co-simulated ramp run and its comparison with the monolithic run of the same case.
#[derive(Debug, Clone)]
pub struct CosimRamp {
    /// The monolithic counterpart ([`RampRun::KTuned`] or [`RampRun::NoFeedforward`]).
    pub which: RampRun,
    pub k: f64,
    pub step_s: f64,
    /// The recorded [`VARS`] on the output grid.
    pub observer: MemoryObserver,
    pub summary: cosim::Summary,
    /// Warnings of the system check (shown, not fatal).
    pub warnings: Vec<String>,
    /// Mean |T - T_set| over 30 <= T_amb <= 50, co-simulated and monolithic.
    pub mean_abs_error_30_50: f64,
    pub monolithic_mean_abs_error_30_50: f64,
    /// Largest |difference| of the means of T over 50 s windows.
    pub max_abs_diff_50s_means_t: f64,
    pub t_at_800: f64,
    /// T of the co-simulation and of the monolithic run on their output grids.
    pub t_cosim: Vec<f64>,
    pub core_cosim: Vec<f64>,
    pub t_mono: Vec<f64>,
    pub core_mono: Vec<f64>,
}

fn column(observer: &MemoryObserver, name: &str, which: RampRun) -> Result<Vec<f64>, StudyError> {
    observer.column(name).ok_or_else(|| {
        StudyError::Invalid(format!(
            "co-simulation {} recorded no column {name}",
            which.key()
        ))
    })
}

fn cosim_ramp(
    o: &PaperOptions,
    file: &str,
    which: RampRun,
    k: Option<f64>,
    study: &Reproduction,
) -> Result<CosimRamp, StudyError> {
    let path = o.systems.join(file);
    let mut overrides: Vec<Override> = Vec::new();
    if let Some(k) = k {
        overrides.push(
            format!("regulator.K={k}")
                .parse::<Override>()
                .map_err(StudyError::Invalid)?,
        );
    }
    let system: SystemStructure = load_system(&path, o.fmu_dir.as_deref(), &overrides)?;
    let options = Options {
        start: 0.0,
        stop: scenarios::RAMP_STOP,
        step: o.step,
        algorithm: Algorithm::GaussSeidel,
        output_interval: Some(o.output_interval),
        variables: VARS.iter().map(|s| s.to_string()).collect(),
        fmu_logging: false,
    };
    let mut observer = MemoryObserver::default();
    let summary = cosim::simulate(&system, None, options, &mut observer)
        .map_err(|e| StudyError::Cosim(path.display().to_string(), e))?;
    let mono = study
        .ramp_result(which)
        .ok_or_else(|| StudyError::Invalid(format!("no monolithic run {}", which.key())))?;
    let t_cosim = observer.times.clone();
    let core_cosim = column(&observer, "plant.T", which)?;
    let t_amb = column(&observer, "ambient.T_amb", which)?;
    let t_mono: Vec<f64> = mono.run.samples.iter().map(|s| s.t).collect();
    let core_mono: Vec<f64> = mono.run.samples.iter().map(|s| s.t_core).collect();
    let (mean_err, _) = analysis::error_30_50(&core_cosim, &t_amb, study.tuning.t_set_c);
    let max_50s = analysis::max_abs_diff(
        &analysis::window_means(&t_cosim, &core_cosim, 50.0),
        &analysis::window_means(&t_mono, &core_mono, 50.0),
    );
    Ok(CosimRamp {
        which,
        k: k.unwrap_or(0.0),
        step_s: o.step,
        summary,
        warnings: system.warnings.iter().map(|w| w.to_string()).collect(),
        mean_abs_error_30_50: mean_err,
        monolithic_mean_abs_error_30_50: mono.metrics.mean_abs_error_30_50,
        max_abs_diff_50s_means_t: max_50s,
        t_at_800: core_cosim.last().copied().unwrap_or(f64::NAN),
        observer,
        t_cosim,
        core_cosim,
        t_mono,
        core_mono,
    })
}

/// The feedforward system with the tuned K (against the monolithic `k_tuned` run), then the
/// feedback-only system (against `no_ff`).
pub fn cosim_ramps(o: &PaperOptions, study: &Reproduction) -> Result<[CosimRamp; 2], StudyError> {
    Ok([
        cosim_ramp(
            o,
            SYSTEM_FEEDFORWARD,
            RampRun::KTuned,
            Some(study.tuning.k_tuned),
            study,
        )?,
        cosim_ramp(o, SYSTEM_FEEDBACK, RampRun::NoFeedforward, None, study)?,
    ])
}
