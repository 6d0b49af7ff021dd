//! `thermoreg paper`: the main job. Runs the paper's study on the monolithic models (as
//! `reproduce` does), then co-simulates the ramp experiment through the FMUs and the master,
//! with and without feedforward, and compares both with the monolithic model B run.

use std::path::{Path, PathBuf};

use clap::Args;
use cosim::{Algorithm, MemoryObserver, Options, Override, SystemDescription, SystemStructure};
use serde_json::json;

use super::plot::{self, Panel, BLUE, GREEN, ORANGE};
use super::reproduce::{self, ReproduceArgs, Study};
use super::CliResult;
use thermoreg::scenarios;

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

/// The variables recorded from the co-simulation.
const VARS: [&str; 5] = [
    "ambient.T_amb",
    "plant.T",
    "regulator.u_fb",
    "regulator.u_ff",
    "regulator.V_out",
];

struct CosimRun {
    name: &'static str,
    k: f64,
    observer: MemoryObserver,
    summary: cosim::Summary,
}

fn fmu_dir(args: &PaperArgs) -> Option<PathBuf> {
    args.fmu_dir
        .clone()
        .or_else(|| std::env::var_os("THERMOREG_FMU_DIR").map(PathBuf::from))
}

/// Opens a system and its FMUs, with a hint when the FMUs are not built.
fn load_system(
    args: &PaperArgs,
    file: &str,
    overrides: &[Override],
) -> Result<SystemStructure, Box<dyn std::error::Error>> {
    let path = args.systems.join(file);
    let description = SystemDescription::open(&path)?;
    SystemStructure::load(&description, fmu_dir(args).as_deref(), overrides).map_err(|e| {
        format!("{e}\n(build the FMUs first: cargo run --release -p fmu-build; or give --fmu-dir)")
            .into()
    })
}

fn cosim_ramp(
    args: &PaperArgs,
    file: &str,
    name: &'static str,
    k: Option<f64>,
) -> Result<CosimRun, Box<dyn std::error::Error>> {
    let path = args.systems.join(file);
    let mut overrides: Vec<Override> = Vec::new();
    if let Some(k) = k {
        overrides.push(format!("regulator.K={k}").parse::<Override>()?);
    }
    let system = load_system(args, file, &overrides)?;
    for w in &system.warnings {
        eprintln!("warning: {w}");
    }
    let options = Options {
        start: 0.0,
        stop: scenarios::RAMP_STOP,
        step: args.step,
        algorithm: Algorithm::GaussSeidel,
        output_interval: Some(args.reproduce.ramp_dt),
        variables: VARS.iter().map(|s| s.to_string()).collect(),
        fmu_logging: false,
    };
    let mut observer = MemoryObserver::default();
    let summary = cosim::simulate(&system, None, options, &mut observer)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(CosimRun {
        name,
        k: k.unwrap_or(0.0),
        observer,
        summary,
    })
}

/// One co-simulated run beside its monolithic counterpart, on their output grids.
struct Compared {
    t_cosim: Vec<f64>,
    core_cosim: Vec<f64>,
    t_mono: Vec<f64>,
    core_mono: Vec<f64>,
    name: String,
}

fn column(run: &CosimRun, name: &str) -> Result<Vec<f64>, String> {
    run.observer
        .column(name)
        .ok_or_else(|| format!("co-simulation {} recorded no column {name}", run.name))
}

fn write_cosim_csv(path: &Path, run: &CosimRun) -> CliResult {
    let mut w = csv::Writer::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut header = vec!["time".to_string()];
    header.extend(run.observer.columns.iter().cloned());
    w.write_record(&header)?;
    for (t, row) in run.observer.times.iter().zip(&run.observer.rows) {
        let mut rec = vec![format!("{t}")];
        rec.extend(row.iter().map(|v| format!("{v}")));
        w.write_record(&rec)?;
    }
    w.flush()?;
    Ok(())
}

pub fn paper(args: PaperArgs) -> CliResult {
    // Check the systems and their FMUs before the study's minutes of work.
    for file in ["thermoregulator.ssd", "thermoregulator-feedback.ssd"] {
        load_system(&args, file, &[])?;
    }
    let Study {
        tuning,
        ramp,
        mut summary,
        ..
    } = reproduce::run_study(&args.reproduce)?;
    let out = |name: &str| args.reproduce.out.join(name);

    // The feedforward system with the tuned K (the monolithic `k_tuned` run), and the
    // feedback-only system (the monolithic `no_ff` run).
    let runs = [
        cosim_ramp(
            &args,
            "thermoregulator.ssd",
            "k_tuned",
            Some(tuning.k_tuned),
        )?,
        cosim_ramp(&args, "thermoregulator-feedback.ssd", "no_ff", None)?,
    ];
    let mut cosim_json = serde_json::Map::new();
    let mut panels = Vec::new();
    let mut data: Vec<Compared> = Vec::new();
    for run in &runs {
        write_cosim_csv(&out(&format!("cosim_{}.csv", run.name)), run)?;
        let (_, mono, metrics) = ramp
            .iter()
            .find(|(w, _, _)| w.key() == run.name)
            .ok_or_else(|| format!("no monolithic run {}", run.name))?;
        let t_cosim = run.observer.times.clone();
        let t_core = column(run, "plant.T")?;
        let t_amb = column(run, "ambient.T_amb")?;
        let t_mono: Vec<f64> = mono.samples.iter().map(|s| s.t).collect();
        let core_mono: Vec<f64> = mono.samples.iter().map(|s| s.t_core).collect();
        let (mean_err, _) = scenarios::error_30_50(&t_core, &t_amb, tuning.t_set_c);
        let m_cosim = scenarios::window_means(&t_cosim, &t_core, 50.0);
        let m_mono = scenarios::window_means(&t_mono, &core_mono, 50.0);
        let max_50s = m_cosim
            .iter()
            .zip(&m_mono)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        eprintln!(
            "cosim {}: {} steps, {:.0}x real time; mean |T - T_set| (30..50) {:.3} degC (monolithic {:.3}); 50 s means of T within {:.3} degC",
            run.name,
            run.summary.steps,
            run.summary.real_time_factor(),
            mean_err,
            metrics.mean_abs_error_30_50,
            max_50s
        );
        cosim_json.insert(
            run.name.to_string(),
            json!({
                "k": run.k,
                "algorithm": run.summary.algorithm,
                "order": run.summary.order,
                "step_s": args.step,
                "steps": run.summary.steps,
                "wall_s": run.summary.wall_time.as_secs_f64(),
                "real_time_factor": run.summary.real_time_factor(),
                "mean_abs_error_30_50": mean_err,
                "monolithic_mean_abs_error_30_50": metrics.mean_abs_error_30_50,
                "max_abs_diff_50s_means_T": max_50s,
                "t_at_800": t_core.last().copied().unwrap_or(f64::NAN),
            }),
        );
        data.push(Compared {
            t_cosim,
            core_cosim: t_core,
            t_mono,
            core_mono,
            name: run.name.to_string(),
        });
    }
    for Compared {
        t_cosim,
        core_cosim,
        t_mono,
        core_mono,
        name,
    } in &data
    {
        let label = if name == "k_tuned" {
            format!("with feedforward, K = {:.3}", tuning.k_tuned)
        } else {
            "no feedforward".to_string()
        };
        panels.push(
            Panel::new(&label, "t [s]", "T [degC]")
                .series("monolithic model B", t_mono, core_mono, BLUE)
                .series(
                    &format!("FMUs + master, Gauss-Seidel, h = {} ms", args.step * 1e3),
                    t_cosim,
                    core_cosim,
                    ORANGE,
                )
                .hline(tuning.t_set_c, "T_set"),
        );
    }
    // The difference panel: co-simulation minus monolithic, on the common output grid.
    let diffs: Vec<(Vec<f64>, Vec<f64>)> = data
        .iter()
        .map(
            |Compared {
                 t_cosim: t_c,
                 core_cosim: y_c,
                 core_mono: y_m,
                 ..
             }| {
                let n = y_c.len().min(y_m.len());
                (t_c[..n].to_vec(), (0..n).map(|i| y_c[i] - y_m[i]).collect())
            },
        )
        .collect();
    let mut diff_panel = Panel::new("Co-simulation minus monolithic", "t [s]", "dT [degC]");
    for ((t, d), (color, name)) in diffs
        .iter()
        .zip([(GREEN, "with feedforward"), (BLUE, "no feedforward")])
    {
        diff_panel = diff_panel.series(name, t, d, color);
    }
    panels.push(diff_panel);
    plot::draw(
        &out("cosim.png"),
        "Ramp experiment: FMUs through the master against the monolithic model",
        &panels,
        1,
        (1100, 1100),
    )?;
    summary["cosim"] = serde_json::Value::Object(cosim_json);
    reproduce::write_summary(&args.reproduce.out, &summary)?;
    eprintln!("wrote cosim_k_tuned.csv cosim_no_ff.csv cosim.png; summary.json updated");
    Ok(())
}
