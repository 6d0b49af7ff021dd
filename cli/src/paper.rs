//! `thermoreg paper`: the main job. Runs the paper's study on the monolithic models (as
//! `reproduce` does), then co-simulates the ramp experiment through the FMUs and the master,
//! with and without feedforward ([`thermoreg_studies::paper`]), and compares both with the
//! monolithic model B run.

use std::path::{Path, PathBuf};

use clap::Args;
use serde_json::json;

use super::reproduce::{self, ReproduceArgs};
use super::CliResult;
use super::{figures, plot};
use thermoreg::scenarios::RampRun;
use thermoreg_studies::paper::{self as study, CosimRamp, PaperOptions};

#[derive(Debug, Args)]
pub struct PaperArgs {
    #[command(flatten)]
    pub reproduce: ReproduceArgs,
    /// Directory holding the FMUs built by `cargo run --release -p fmu-build`, searched first
    /// [default: $THERMOREG_FMU_DIR if set, else the paths in the system files: target/fmu].
    #[arg(long, value_name = "DIR")]
    pub fmu_dir: Option<PathBuf>,
    /// Directory holding thermoregulator.ssd and thermoregulator-feedback.ssd.
    #[arg(long, default_value = "systems", value_name = "DIR")]
    pub systems: PathBuf,
    /// Communication step of the co-simulation (s).
    #[arg(long, default_value_t = 1e-3, value_name = "S")]
    pub step: f64,
}

/// The rows of a co-simulated ramp as `thermoreg cosim -o` writes them (time on the grid,
/// Integers as integers: cosim's CsvObserver).
fn write_cosim_csv(path: &Path, run: &CosimRamp) -> CliResult {
    let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    run.observer
        .write_csv(file)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(())
}

pub fn paper(args: PaperArgs) -> CliResult {
    let options = PaperOptions {
        systems: args.systems.clone(),
        fmu_dir: cosim::loading::fmu_dir_or_env(args.fmu_dir.as_deref()),
        step: args.step,
        output_interval: args.reproduce.ramp_dt,
    };
    reproduce::check_out_dir(&args.reproduce.out)?;
    if !args.systems.join("thermoregulator.ssd").is_file() {
        return Err(format!(
            "{} holds no thermoregulator.ssd: run `thermoreg paper` from the repository's root, or give --systems DIR (the repository's systems/ folder)",
            args.systems.display()
        )
        .into());
    }
    // Check the systems and their FMUs before the study's minutes of work.
    study::check_systems(&options)?;
    let (reproduction, mut summary) = reproduce::run_study(&args.reproduce)?;
    let out = |name: &str| args.reproduce.out.join(name);
    let runs = study::cosim_ramps(&options, &reproduction)?;
    let t_set = reproduction.tuning.t_set_c;

    let mut cosim_json = serde_json::Map::new();
    for run in &runs {
        for w in &run.warnings {
            eprintln!("warning: {w}");
        }
        let name = run.which.key();
        write_cosim_csv(&out(&format!("cosim_{name}.csv")), run)?;
        eprintln!(
            "cosim {name}: {} steps, {:.0}x real time; mean |T - T_set| (30..50) {:.3} degC (monolithic {:.3}); 50 s means of T within {:.3} degC",
            run.summary.steps,
            run.summary.real_time_factor(),
            run.mean_abs_error_30_50,
            run.monolithic_mean_abs_error_30_50,
            run.max_abs_diff_50s_means_t
        );
        cosim_json.insert(
            name.to_string(),
            json!({
                "k": run.k,
                "algorithm": run.summary.algorithm,
                "order": run.summary.order,
                "step_s": run.step_s,
                "steps": run.summary.steps,
                "wall_s": run.summary.wall_time.as_secs_f64(),
                "real_time_factor": run.summary.real_time_factor(),
                "mean_abs_error_30_50": run.mean_abs_error_30_50,
                "monolithic_mean_abs_error_30_50": run.monolithic_mean_abs_error_30_50,
                "max_abs_diff_50s_means_T": run.max_abs_diff_50s_means_t,
                "t_at_800": run.t_at_800,
            }),
        );
    }
    let data = figures::CosimData {
        runs: runs
            .iter()
            .map(|run| figures::CosimCurves {
                title: if run.which == RampRun::KTuned {
                    format!("with feedforward, K = {:.3}", reproduction.tuning.k_tuned)
                } else {
                    "no feedforward".to_string()
                },
                t_mono: &run.t_mono,
                core_mono: &run.core_mono,
                t_cosim: &run.t_cosim,
                core_cosim: &run.core_cosim,
            })
            .collect(),
        step: args.step,
        t_set,
    };
    plot::save(&args.reproduce.out, "cosim", &figures::cosim(&data))?;
    summary["cosim"] = serde_json::Value::Object(cosim_json);
    reproduce::write_summary(&args.reproduce.out, &summary)?;
    eprintln!("wrote cosim_k_tuned.csv cosim_no_ff.csv cosim.png cosim.svg; summary.json updated");
    Ok(())
}
