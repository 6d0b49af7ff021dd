//! `thermoreg coupling`: the coupling error of the master, measured (issue 4, "What must
//! hold"). Writes `coupling.json` and `coupling.md` into `--out`.
//!
//! 1. Model B (the FMUs' default): the ramp with the tuned K (`thermoregulator.ssd`) and
//!    without feedforward (`thermoregulator-feedback.ssd`) through the master, Jacobi and
//!    Gauss–Seidel, for each communication step, against the monolithic model B run
//!    ([`scenarios::ramp_run`]). Model B's jumps do not commute (DESIGN.md 3.9), so the runs
//!    are compared by statistics: the mean |T - T_set| while 30 <= T_amb <= 50 and the mean T
//!    over each 50 s window.
//! 2. Model A (`regulator.model=0`, tuned K, feedforward): against the monolithic model A
//!    ([`thermoreg::models::simulate`]) pointwise on the 0.1 s output grid (max and RMS), with the observed
//!    order between successive steps, the differences between successive co-simulations, and
//!    the error per time window.
//! 3. A case with a known answer (`systems/tests/two-plants.ssd`: two ThermalPlant FMUs
//!    coupled through each other's T, a linear system with a closed form): the adaptive
//!    algorithm for several tolerances against the closed form, and the fixed-step Jacobi and
//!    Gauss–Seidel results against the closed form and against the exact discrete maps that
//!    the two algorithms define (held inputs, the plant's exact step).

use std::fmt::Write as _;
use std::fs;
use std::path::PathBuf;
use std::time::Instant;

use clap::{Args, ValueEnum};
use cosim::{Algorithm, MemoryObserver, Options, Override, SystemDescription, SystemStructure};
use serde_json::{json, Value};

use super::CliResult;
use thermoreg::averaged::{self, UbarOptions};
use thermoreg::models::SolverOptions;
use thermoreg::scenarios::{self, RampRun};
use thermoreg::{PlantParams, RegulatorParams, SpikeModel};

type Error = Box<dyn std::error::Error>;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Part {
    /// Model B closed loop, statistics against the monolithic model B.
    ModelB,
    /// Model A closed loop, pointwise against the monolithic model A.
    ModelA,
    /// The two-plant system with a closed form: adaptive, Jacobi and Gauss–Seidel.
    Known,
}

#[derive(Debug, Args)]
pub struct CouplingArgs {
    /// Directory for coupling.json and coupling.md (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Directory holding the FMUs built by `cargo run --release -p fmu-build` [default: the
    /// paths in the system files, i.e. target/fmu].
    #[arg(long, value_name = "DIR")]
    pub fmu_dir: Option<PathBuf>,
    /// Directory holding thermoregulator.ssd, thermoregulator-feedback.ssd and
    /// tests/two-plants.ssd.
    #[arg(long, default_value = "systems", value_name = "DIR")]
    pub systems: PathBuf,
    /// Parts of the study to run.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "model-b,model-a,known"
    )]
    pub parts: Vec<Part>,
    /// Communication steps of the model B study (ms).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "10,5,2,1,0.5",
        value_name = "MS"
    )]
    pub b_steps_ms: Vec<f64>,
    /// Communication steps of the model A study (ms).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "10,5,2,1,0.5",
        value_name = "MS"
    )]
    pub a_steps_ms: Vec<f64>,
    /// Steps of the model A study (ms) at which the co-simulation is also compared with the
    /// monolithic run whose T_amb is shifted by the held input's mean lag (one more
    /// monolithic model A run each).
    #[arg(long, value_delimiter = ',', default_value = "1", value_name = "MS")]
    pub a_shifted_ms: Vec<f64>,
    /// Horizon of the model A study (s); the ramp itself always spans 800 s.
    #[arg(long, default_value_t = scenarios::RAMP_STOP, value_name = "S")]
    pub a_stop: f64,
    /// Tolerances of the adaptive runs on the known case.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "1e-3,1e-4,1e-5",
        value_name = "E"
    )]
    pub tolerances: Vec<f64>,
    /// Feedforward gain K [default: tuned by `ubar`, as `thermoreg tune` does].
    #[arg(long, value_name = "K")]
    pub k: Option<f64>,
}

/// Output interval of every comparison (s).
const GRID: f64 = 0.1;
/// Width of the windows of the windowed means (s).
const MEAN_WINDOW: f64 = 50.0;

/// One co-simulation's recorded grid.
struct Trace {
    t: Vec<f64>,
    cols: Vec<Vec<f64>>,
    summary: cosim::Summary,
}

fn cosim_run(
    args: &CouplingArgs,
    file: &str,
    overrides: &[String],
    algorithm: Algorithm,
    step: f64,
    stop: f64,
    vars: &[&str],
) -> Result<Trace, Error> {
    cosim_run_every(
        args,
        file,
        overrides,
        algorithm,
        step,
        stop,
        vars,
        Some(GRID),
    )
}

/// As [`cosim_run`], with the output interval given (`None`: a row after every step).
#[allow(clippy::too_many_arguments)]
fn cosim_run_every(
    args: &CouplingArgs,
    file: &str,
    overrides: &[String],
    algorithm: Algorithm,
    step: f64,
    stop: f64,
    vars: &[&str],
    output_interval: Option<f64>,
) -> Result<Trace, Error> {
    let path = args.systems.join(file);
    let description = SystemDescription::open(&path)?;
    let overrides = overrides
        .iter()
        .map(|o| o.parse::<Override>())
        .collect::<Result<Vec<_>, _>>()?;
    let fmu_dir = args
        .fmu_dir
        .clone()
        .or_else(|| std::env::var_os("THERMOREG_FMU_DIR").map(PathBuf::from));
    let system = SystemStructure::load(&description, fmu_dir.as_deref(), &overrides)
        .map_err(|e| {
            format!("{e}\n(build the FMUs first: cargo run --release -p fmu-build, and pass --fmu-dir $CARGO_TARGET_DIR/fmu if the target dir is not ./target)")
        })?;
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
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let cols = vars
        .iter()
        .map(|v| {
            observer
                .column(v)
                .ok_or_else(|| format!("{}: no column {v} recorded", path.display()))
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
    scenarios::error_30_50(t_core, t_amb, t_set).0
}

/// Checks that two grids are the same (to 1e-9 s) and returns their common length.
fn common_grid(a: &[f64], b: &[f64], what: &str) -> Result<usize, Error> {
    let n = a.len().min(b.len());
    if n == 0 || a.len().abs_diff(b.len()) > 1 {
        return Err(format!(
            "{what}: output grids differ ({} vs {} rows)",
            a.len(),
            b.len()
        )
        .into());
    }
    if let Some(i) = (0..n).find(|&i| (a[i] - b[i]).abs() > 1e-9) {
        return Err(format!(
            "{what}: output grids differ at row {i} ({} vs {})",
            a[i], b[i]
        )
        .into());
    }
    Ok(n)
}

fn max_abs(d: &[f64]) -> f64 {
    d.iter().fold(0.0, |m, x| m.max(x.abs()))
}

fn rms(d: &[f64]) -> f64 {
    (d.iter().map(|x| x * x).sum::<f64>() / d.len().max(1) as f64).sqrt()
}

/// Observed order between successive steps: ln(e1/e2) / ln(h1/h2).
fn orders(h: &[f64], e: &[f64]) -> Vec<Option<f64>> {
    (0..h.len())
        .map(|i| {
            (i > 0 && e[i] > 0.0 && e[i - 1] > 0.0)
                .then(|| (e[i - 1] / e[i]).ln() / (h[i - 1] / h[i]).ln())
        })
        .collect()
}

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
) -> Result<scenarios::Run, Error> {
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

/// Max |d| over the samples of each window.
fn per_window(t: &[f64], d: &[f64], windows: &[(f64, f64)]) -> Vec<f64> {
    windows
        .iter()
        .enumerate()
        .map(|(k, &(lo, hi))| {
            let last = k + 1 == windows.len();
            t.iter()
                .zip(d)
                .filter(|(ti, _)| **ti >= lo - 1e-9 && (**ti < hi - 1e-9 || last))
                .map(|(_, x)| x.abs())
                .fold(0.0, f64::max)
        })
        .collect()
}

fn algorithms() -> [Algorithm; 2] {
    [Algorithm::Jacobi, Algorithm::GaussSeidel]
}

fn fmt_opt(x: Option<f64>, digits: usize) -> String {
    x.map_or("–".to_string(), |v| format!("{v:.digits$}"))
}

// ----------------------------------------------------------------------------------------
// Part 1: model B

fn model_b(args: &CouplingArgs, k: f64, t_set: f64, md: &mut String) -> Result<Value, Error> {
    let reg = RegulatorParams::default();
    let plant = PlantParams::default();
    let mut out = serde_json::Map::new();
    writeln!(
        md,
        "## Model B closed loop: statistics against the monolithic model B\n"
    )?;
    writeln!(md, "The 800 s ramp, output every {GRID} s. `dmean` = mean |T - T_set| over 30 <= T_amb <= 50 (co-simulation) minus the same for the monolithic run; `d50` = largest |difference| of the 16 means of T over 50 s windows. All in degC.\n")?;
    for (which, file, label) in [
        (RampRun::KTuned, "thermoregulator.ssd", "k_tuned"),
        (
            RampRun::NoFeedforward,
            "thermoregulator-feedback.ssd",
            "no_ff",
        ),
    ] {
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
        let metrics = scenarios::ramp_metrics(&run, t_set, k_used, ff);
        let t_mono: Vec<f64> = run.samples.iter().map(|s| s.t).collect();
        let core_mono: Vec<f64> = run.samples.iter().map(|s| s.t_core).collect();
        let amb_mono: Vec<f64> = run.samples.iter().map(|s| s.t_amb).collect();
        let means_mono = scenarios::window_means(&t_mono, &core_mono, MEAN_WINDOW);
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
            let d50 = scenarios::window_means(&t[..n], &core[..n], MEAN_WINDOW)
                .iter()
                .zip(&means_mono)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            let d: Vec<f64> = (0..n).map(|i| core[i] - core_mono[i]).collect();
            floors.push(json!({
                "perturbation": q.what,
                "diff_mean_abs_error_30_50": mean_err - metrics.mean_abs_error_30_50,
                "max_abs_diff_50s_means": d50,
                "pointwise_max_abs_diff": max_abs(&d),
            }));
        }
        let overrides: Vec<String> = if ff {
            vec![format!("regulator.K={k_used}")]
        } else {
            vec![]
        };
        let mut rows = Vec::new();
        for &h_ms in &args.b_steps_ms {
            let mut row = json!({ "step_ms": h_ms });
            for alg in algorithms() {
                let tr = cosim_run(
                    args,
                    file,
                    &overrides,
                    alg,
                    h_ms * 1e-3,
                    scenarios::RAMP_STOP,
                    &["ambient.T_amb", "plant.T"],
                )?;
                let n = common_grid(&tr.t, &t_mono, label)?;
                let mean_err = mean_abs_error_30_50(&tr.cols[1], &tr.cols[0], t_set);
                let means = scenarios::window_means(&tr.t[..n], &tr.cols[1][..n], MEAN_WINDOW);
                let diffs: Vec<f64> = means.iter().zip(&means_mono).map(|(a, b)| a - b).collect();
                let d50 = max_abs(&diffs);
                let d: Vec<f64> = (0..n).map(|i| tr.cols[1][i] - core_mono[i]).collect();
                // The monolithic run with T_amb shifted by the mean lag of the held T_amb:
                // Jacobi feeds T_amb(t_n) over the step (a lag of h/2 on average),
                // Gauss–Seidel with the ambient first T_amb(t_n+1) (a lead of h/2).
                let delay = match alg {
                    Algorithm::Jacobi => 0.5 * h_ms * 1e-3,
                    _ => -0.5 * h_ms * 1e-3,
                };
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
                let means_s = scenarios::window_means(&tr.t[..m], &core_s[..m], MEAN_WINDOW);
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
                row[alg.name()] = json!({
                    "shifted_monolithic": {
                        "t_amb_delay_s": delay,
                        "diff_mean_abs_error_30_50": mean_s - metrics.mean_abs_error_30_50,
                        "max_abs_diff_50s_means": d50_s,
                        "cosim_minus_shifted_mean_abs_error_30_50": mean_err - mean_s,
                        "cosim_vs_shifted_max_abs_diff_50s_means": d50_cs,
                        "cosim_vs_shifted_pointwise_max_abs_diff": max_abs(&d_cs),
                    },
                    "order": tr.summary.order,
                    "steps": tr.summary.steps,
                    "wall_s": tr.summary.wall_time.as_secs_f64(),
                    "real_time_factor": tr.summary.real_time_factor(),
                    "mean_abs_error_30_50": mean_err,
                    "diff_mean_abs_error_30_50": mean_err - metrics.mean_abs_error_30_50,
                    "max_abs_diff_50s_means": d50,
                    "diff_50s_means": diffs,
                    "pointwise_max_abs_diff": max_abs(&d),
                    "t_at_800": tr.cols[1].last().copied().unwrap_or(f64::NAN),
                });
                eprintln!(
                    "model B {label} {} h = {h_ms} ms: dmean {:+.4} d50 {:.4} degC ({:.2} s)",
                    alg.name(),
                    mean_err - metrics.mean_abs_error_30_50,
                    d50,
                    tr.summary.wall_time.as_secs_f64()
                );
            }
            rows.push(row);
        }
        writeln!(
            md,
            "### {label} (K = {:.4}, feedforward {ff}); monolithic: mean |T - T_set| = {:.4}, T(800) = {:.3}, {:.2} s\n",
            k_used, metrics.mean_abs_error_30_50, metrics.t_at_800, mono_wall
        )?;
        writeln!(md, "| h (ms) | Jacobi mean\\|T-T_set\\| | Jacobi dmean | Jacobi d50 | GS mean\\|T-T_set\\| | GS dmean | GS d50 | Jacobi wall (s) | GS wall (s) |")?;
        writeln!(md, "|---:|---:|---:|---:|---:|---:|---:|---:|---:|")?;
        for r in &rows {
            let g = |a: &str, f: &str| r[a][f].as_f64().unwrap_or(f64::NAN);
            writeln!(
                md,
                "| {} | {:.4} | {:+.4} | {:.4} | {:.4} | {:+.4} | {:.4} | {:.2} | {:.2} |",
                r["step_ms"],
                g("jacobi", "mean_abs_error_30_50"),
                g("jacobi", "diff_mean_abs_error_30_50"),
                g("jacobi", "max_abs_diff_50s_means"),
                g("gauss-seidel", "mean_abs_error_30_50"),
                g("gauss-seidel", "diff_mean_abs_error_30_50"),
                g("gauss-seidel", "max_abs_diff_50s_means"),
                g("jacobi", "wall_s"),
                g("gauss-seidel", "wall_s"),
            )?;
        }
        writeln!(md, "\nThe monolithic run with only T_amb shifted by the mean lag of the held T_amb (Jacobi: delayed h/2; Gauss–Seidel, ambient first: advanced h/2): its `dmean`, `d50` against the monolithic run, and the co-simulation against it (`c-s`: difference of mean |T - T_set|, of the 50 s means, and the pointwise max).\n")?;
        writeln!(md, "| h (ms) | J shifted dmean | J shifted d50 | J c-s dmean | J c-s d50 | J c-s pointwise | GS shifted dmean | GS shifted d50 | GS c-s dmean | GS c-s d50 | GS c-s pointwise |")?;
        writeln!(
            md,
            "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
        )?;
        for r in &rows {
            let mut line = format!("| {} |", r["step_ms"]);
            for a in ["jacobi", "gauss-seidel"] {
                let g = |f: &str| r[a]["shifted_monolithic"][f].as_f64().unwrap_or(f64::NAN);
                write!(
                    line,
                    " {:+.4} | {:.4} | {:+.4} | {:.4} | {:.3} |",
                    g("diff_mean_abs_error_30_50"),
                    g("max_abs_diff_50s_means"),
                    g("cosim_minus_shifted_mean_abs_error_30_50"),
                    g("cosim_vs_shifted_max_abs_diff_50s_means"),
                    g("cosim_vs_shifted_pointwise_max_abs_diff"),
                )?;
            }
            writeln!(md, "{line}")?;
        }
        writeln!(
            md,
            "\nSensitivity floor, the monolithic model B against itself perturbed:\n"
        )?;
        writeln!(md, "| perturbation | dmean | d50 | max pointwise |")?;
        writeln!(md, "|---|---:|---:|---:|")?;
        for f in &floors {
            writeln!(
                md,
                "| {} | {:+.4} | {:.4} | {:.3} |",
                f["perturbation"].as_str().unwrap_or(""),
                f["diff_mean_abs_error_30_50"].as_f64().unwrap_or(f64::NAN),
                f["max_abs_diff_50s_means"].as_f64().unwrap_or(f64::NAN),
                f["pointwise_max_abs_diff"].as_f64().unwrap_or(f64::NAN),
            )?;
        }
        let order = rows
            .first()
            .and_then(|r| r["gauss-seidel"]["order"].as_array().cloned())
            .unwrap_or_default();
        writeln!(
            md,
            "\nGauss–Seidel order: {}.\n",
            order
                .iter()
                .filter_map(|v| v.as_str())
                .collect::<Vec<_>>()
                .join(" -> ")
        )?;
        out.insert(
            label.to_string(),
            json!({
                "k": k_used,
                "feedforward": ff,
                "monolithic": {
                    "mean_abs_error_30_50": metrics.mean_abs_error_30_50,
                    "t_at_800": metrics.t_at_800,
                    "means_50s": means_mono,
                    "wall_s": mono_wall,
                },
                "runs": rows,
                "monolithic_floor": floors,
            }),
        );
    }
    writeln!(md, "Reading: the monolithic model B shrugs off one-off perturbations (T(0), tolerances), but a persistent perturbation of the spike timing as small as alpha x (1 + 1e-4) or T_amb 0.5 ms late moves the 50 s means by 0.01 to 0.06 degC and T pointwise by up to 1 degC: near-coincident spikes swap order (DESIGN.md 3.9). A held input is such a perturbation, so the statistics keep a swap noise that does not shrink with h in this range. With feedforward the co-simulation's offset in mean |T - T_set| is that of the monolithic run with T_amb shifted by the held input's mean lag (`c-s dmean`): the ambient neurons, weighted by K, see T_amb h/2 late (Jacobi) or h/2 early (Gauss–Seidel, ambient first). Without feedforward Gauss–Seidel (regulator before plant: the plant gets the V_out of the end of the step, a lead of h/2 that cancels the lag h/2 of the held T) matches the monolithic run to 3e-4 degC from 2 ms on, while Jacobi (both couplings h/2 late) shows swap excursions.\n")?;
    Ok(Value::Object(out))
}

// ----------------------------------------------------------------------------------------
// Part 2: model A

fn model_a_mono(
    reg: &RegulatorParams,
    q: &Perturbation,
    stop: f64,
) -> Result<(Vec<f64>, Vec<f64>), Error> {
    let r = perturbed_run(SpikeModel::A, reg, q, stop)?;
    Ok((
        r.samples.iter().map(|s| s.t).collect(),
        r.samples.iter().map(|s| s.t_core).collect(),
    ))
}

fn model_a(args: &CouplingArgs, k: f64, md: &mut String) -> Result<Value, Error> {
    let stop = args.a_stop;
    let reg = RegulatorParams {
        k,
        feedforward: true,
        ..RegulatorParams::default()
    };
    let start = Instant::now();
    let (t_mono, core_mono) = model_a_mono(&reg, &unperturbed(), stop)?;
    let mono_wall = start.elapsed().as_secs_f64();
    eprintln!("model A monolithic: {stop} s in {mono_wall:.2} s");
    let windows = error_windows(stop);
    // How sensitive the monolithic model A is: perturbed against unperturbed, per window; and
    // the ripple of T (peak-to-peak of T minus its 5 s moving mean), which bounds the
    // pointwise difference of two runs whose ripples have lost phase.
    let mut floors = Vec::new();
    for q in perturbations() {
        let (t, core) = model_a_mono(&reg, &q, stop)?;
        let n = common_grid(&t, &t_mono, "model A floor")?;
        let d: Vec<f64> = (0..n).map(|i| core[i] - core_mono[i]).collect();
        floors.push(json!({
            "perturbation": q.what,
            "max_abs_diff_per_window": per_window(&t[..n], &d, &windows),
        }));
    }
    let smooth = scenarios::moving_mean(&core_mono, (5.0 / GRID).round() as usize);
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
    let hs: Vec<f64> = args.a_steps_ms.iter().map(|h| h * 1e-3).collect();
    let mut out = serde_json::Map::new();
    writeln!(
        md,
        "## Model A closed loop: pointwise against the monolithic model A\n"
    )?;
    writeln!(md, "The ramp with K = {k:.4} and feedforward over {stop} s, T compared on the {GRID} s grid (degC). `max`, `RMS` over the whole horizon; `p` = observed order ln(e_prev/e)/ln(h_prev/h) of the max error; `succ` = max |T_h - T_h_prev| between successive co-simulations and `succ/dh` that divided by the step difference (constant for first order); then the max error per time window. Monolithic model A: {mono_wall:.2} s.\n")?;
    let window_header = |md: &mut String, first: &str, lead: usize| -> Result<(), Error> {
        let mut header = first.to_string();
        let mut rule = "|---:".repeat(lead) + "|";
        for (lo, hi) in &windows {
            write!(header, " {lo:.0}-{hi:.0} s |")?;
            rule.push_str("---:|");
        }
        writeln!(md, "{header}\n{rule}")?;
        Ok(())
    };
    let mut by_alg = serde_json::Map::new();
    for alg in algorithms() {
        let mut traces: Vec<Trace> = Vec::new();
        for &h in &hs {
            let tr = cosim_run(
                args,
                "thermoregulator.ssd",
                &overrides,
                alg,
                h,
                stop,
                &["ambient.T_amb", "plant.T"],
            )?;
            eprintln!(
                "model A {} h = {} ms: {:.2} s",
                alg.name(),
                h * 1e3,
                tr.summary.wall_time.as_secs_f64()
            );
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
            let shifted = if args
                .a_shifted_ms
                .iter()
                .any(|x| (x * 1e-3 - hs[i]).abs() < 1e-12)
            {
                let delay = match alg {
                    Algorithm::Jacobi => 0.5 * hs[i],
                    _ => -0.5 * hs[i],
                };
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
                Some(json!({
                    "t_amb_delay_s": delay,
                    "shifted_vs_monolithic_per_window": per_window(&tr.t[..m], &dm, &windows),
                    "cosim_vs_shifted_per_window": per_window(&tr.t[..m], &ds, &windows),
                }))
            } else {
                None
            };
            rows.push(json!({
                "step_ms": hs[i] * 1e3,
                "vs_shifted_monolithic": shifted,
                "max_abs_error": max_abs(&d),
                "rms_error": rms(&d),
                "max_abs_error_per_window": per_window(&tr.t[..n], &d, &windows),
                "max_abs_diff_to_previous_step": succ,
                "wall_s": tr.summary.wall_time.as_secs_f64(),
                "steps": tr.summary.steps,
                "order": tr.summary.order,
            }));
        }
        let col = |rows: &[Value], f: &str| -> Vec<f64> {
            rows.iter()
                .map(|r| r[f].as_f64().unwrap_or(f64::NAN))
                .collect()
        };
        let e_max = col(&rows, "max_abs_error");
        let e_rms = col(&rows, "rms_error");
        let p_max = orders(&hs, &e_max);
        let p_rms = orders(&hs, &e_rms);
        // The order per window, from the max error in each window.
        let nw = windows.len();
        let e_win: Vec<Vec<f64>> = rows
            .iter()
            .map(|r| {
                (0..nw)
                    .map(|w| {
                        r["max_abs_error_per_window"][w]
                            .as_f64()
                            .unwrap_or(f64::NAN)
                    })
                    .collect()
            })
            .collect();
        let p_win: Vec<Vec<Option<f64>>> = (0..nw)
            .map(|w| {
                let e: Vec<f64> = e_win.iter().map(|e| e[w]).collect();
                orders(&hs, &e)
            })
            .collect();
        for (i, r) in rows.iter_mut().enumerate() {
            r["order_max"] = json!(p_max[i]);
            r["order_rms"] = json!(p_rms[i]);
            r["order_per_window"] = json!((0..nw).map(|w| p_win[w][i]).collect::<Vec<_>>());
        }
        writeln!(md, "### {}\n", alg.name())?;
        window_header(
            md,
            "| h (ms) | max | RMS | p (max) | p (RMS) | succ | succ/dh (degC/s) | wall (s) |",
            8,
        )?;
        for (i, r) in rows.iter().enumerate() {
            let succ = r["max_abs_diff_to_previous_step"].as_f64();
            let dh = (i > 0).then(|| hs[i - 1] - hs[i]);
            let mut line = format!(
                "| {} | {:.3e} | {:.3e} | {} | {} | {} | {} | {:.2} |",
                r["step_ms"],
                e_max[i],
                e_rms[i],
                fmt_opt(p_max[i], 2),
                fmt_opt(p_rms[i], 2),
                succ.map_or("–".into(), |s| format!("{s:.3e}")),
                succ.zip(dh)
                    .map_or("–".into(), |(s, dh)| format!("{:.1}", s / dh)),
                r["wall_s"].as_f64().unwrap_or(f64::NAN),
            );
            for w in 0..nw {
                write!(
                    line,
                    " {:.2e} (p {}) |",
                    e_win[i][w],
                    fmt_opt(p_win[w][i], 2)
                )?;
            }
            writeln!(md, "{line}")?;
        }
        let shifted: Vec<&Value> = rows
            .iter()
            .filter(|r| !r["vs_shifted_monolithic"].is_null())
            .collect();
        if !shifted.is_empty() {
            writeln!(md, "\nAgainst the monolithic model A with T_amb shifted by the held input's mean lag ({}), max |difference| per window:\n", if alg == Algorithm::Jacobi { "delayed h/2" } else { "advanced h/2" })?;
            window_header(md, "| h (ms) | comparison |", 2)?;
            for r in shifted {
                for (what, key) in [
                    (
                        "shifted monolithic - monolithic",
                        "shifted_vs_monolithic_per_window",
                    ),
                    (
                        "co-simulation - shifted monolithic",
                        "cosim_vs_shifted_per_window",
                    ),
                ] {
                    let mut line = format!("| {} | {what} |", r["step_ms"]);
                    for v in r["vs_shifted_monolithic"][key]
                        .as_array()
                        .into_iter()
                        .flatten()
                    {
                        write!(line, " {:.2e} |", v.as_f64().unwrap_or(f64::NAN))?;
                    }
                    writeln!(md, "{line}")?;
                }
            }
        }
        writeln!(md)?;
        by_alg.insert(alg.name().to_string(), Value::Array(rows));
    }
    writeln!(
        md,
        "### Sensitivity of the monolithic model A (max |difference| per window)\n"
    )?;
    window_header(md, "| |", 1)?;
    for f in &floors {
        let mut line = format!("| {} |", f["perturbation"].as_str().unwrap_or(""));
        for v in f["max_abs_diff_per_window"]
            .as_array()
            .into_iter()
            .flatten()
        {
            write!(line, " {:.2e} |", v.as_f64().unwrap_or(f64::NAN))?;
        }
        writeln!(md, "{line}")?;
    }
    let mut line = "| ripple of T (p-p about its 5 s mean) |".to_string();
    for v in &ripple {
        write!(line, " {v:.2e} |")?;
    }
    writeln!(md, "{line}\n")?;
    writeln!(md, "Reading: every coupling error has a first-order source (each held input is h/2 late, or early), but the closed loop amplifies it: the start transient (dT/dt = -40 degC/s at t = 0); the spike timing, since a model A discharge lasts R5 C ln(V_on/V_off) = 0.094 ms and the buffers respond to the relative timing of overlapping warm and cold discharges on that scale (continuous but steep: the smoothed form of model B's order discontinuity), so the asymptotic regime needs h well below 0.1 ms; and the neutral phase of each neuron (an oscillator: a timing error never decays). The monolithic model A itself turns a 1e-6 degC change of T(0) into 3e-3 degC by 100 s and 0.17 degC by 800 s, so beyond about 100 s no pointwise reference exists at the 0.1 degC level. The T_amb-shifted comparison shows that with K about 6 the held T_amb (the ambient neurons) is most of Jacobi's error over the first 100 s.\n")?;
    out.insert("stop_s".into(), json!(stop));
    out.insert("k".into(), json!(k));
    out.insert("windows_s".into(), json!(windows));
    out.insert("monolithic_wall_s".into(), json!(mono_wall));
    out.insert("monolithic_floor".into(), json!(floors));
    out.insert("ripple_peak_to_peak_per_window".into(), json!(ripple));
    out.insert("runs".into(), Value::Object(by_alg));
    Ok(Value::Object(out))
}

// ----------------------------------------------------------------------------------------
// Part 3: the known case

/// The two-plant system of `systems/tests/two-plants.ssd`.
#[derive(Debug, Clone, Copy)]
struct TwoPlants {
    a: [f64; 2],
    g: [f64; 2],
    v: [f64; 2],
    t0: [f64; 2],
}

const TWO_PLANTS: TwoPlants = TwoPlants {
    a: [2.0, 0.5],
    g: [1.0, 1.0],
    v: [2.0, -0.5],
    t0: [1.0, 0.0],
};
const KNOWN_STOP: f64 = 4.0;

impl TwoPlants {
    /// The closed form: D = T1 - T2 relaxes exponentially, S = a2 T1 + a1 T2 moves linearly.
    fn exact(&self, t: f64) -> [f64; 2] {
        let [a1, a2] = self.a;
        let b = [-self.g[0] * self.v[0], -self.g[1] * self.v[1]];
        let lam = a1 + a2;
        let d_inf = (b[0] - b[1]) / lam;
        let d = d_inf + (self.t0[0] - self.t0[1] - d_inf) * (-lam * t).exp();
        let s = a2 * self.t0[0] + a1 * self.t0[1] + (a2 * b[0] + a1 * b[1]) * t;
        [(s + a1 * d) / lam, (s - a2 * d) / lam]
    }

    /// The closed form from the state `x0` after time `t` (for the local error of a step).
    fn exact_from(&self, x0: [f64; 2], t: f64) -> [f64; 2] {
        TwoPlants { t0: x0, ..*self }.exact(t)
    }

    /// The first-order coupling error at the end, once T1 - T2 has settled: e(stop) = c h.
    /// S = a2 T1 + a1 T2 has no restoring force, so its error per step stays. Holding p2's T
    /// over a step costs p1 -a1 T2' h^2/2; feeding p2 T1 of the start of the step (Jacobi)
    /// costs it -a2 T1' h^2/2, of the end of the step (Gauss–Seidel, p1 first) +a2 T1' h^2/2.
    /// Summed over the run: Jacobi dS = -a1 a2 h/2 [T1 + T2] (the change over the run),
    /// Gauss–Seidel dS = +a1 a2 h/2 [T1 - T2]; both temperatures end off by dS/(a1 + a2).
    fn first_order_constants(&self, stop: f64) -> (f64, f64) {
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
    fn discrete(&self, gauss_seidel: bool, h: f64, n: usize) -> [f64; 2] {
        let mut x = self.t0;
        for _ in 0..n {
            let t1 = self.plant_step(0, x[0], x[1], h);
            let t2 = self.plant_step(1, x[1], if gauss_seidel { t1 } else { x[0] }, h);
            x = [t1, t2];
        }
        x
    }
}

fn known(args: &CouplingArgs, md: &mut String) -> Result<Value, Error> {
    let sys = TWO_PLANTS;
    let vars = ["p1.T", "p2.T"];
    let file = "tests/two-plants.ssd";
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
    writeln!(
        md,
        "## A case with a known answer: two ThermalPlant FMUs coupled through each other's T\n"
    )?;
    writeln!(md, "`systems/tests/two-plants.ssd`: dT1/dt = 2 (T2 - T1) - 2, dT2/dt = 0.5 (T1 - T2) + 0.5, T1(0) = 1, T2(0) = 0, {KNOWN_STOP} s, compared every {GRID} s with the closed form (T1 - T2 relaxes from 1 to -1 at rate 2.5 1/s; 0.5 T1 + 2 T2 stays 0.5).\n")?;
    // Fixed steps: error against the closed form, and the master against the discrete map.
    let hs = [0.1, 0.05, 0.02, 0.01, 0.005];
    let mut fixed = Vec::new();
    writeln!(md, "### Fixed steps\n")?;
    writeln!(md, "`err` = max |T - T_exact|; `err/h` its first-order constant; `map` = max |master - the algorithm's discrete map computed independently| (held inputs, the plant's exact step).\n")?;
    let (c_j, c_gs) = sys.first_order_constants(KNOWN_STOP);
    writeln!(md, "`end/h` = the signed error of T1 at t = {KNOWN_STOP} s over h; first-order prediction (see Reading below): Jacobi {c_j:+.4}, Gauss–Seidel {c_gs:+.4} (both T1 and T2).\n")?;
    writeln!(md, "| h (s) | Jacobi err | Jacobi err/h | Jacobi end/h | Jacobi map | GS err | GS err/h | GS end/h | GS map | Jacobi/GS |")?;
    writeln!(md, "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")?;
    for &h in &hs {
        let mut row = json!({ "step_s": h });
        let mut errs = [0.0; 2];
        let mut maps = [0.0; 2];
        let mut ends = [0.0; 2];
        for (a, alg) in algorithms().into_iter().enumerate() {
            let tr = cosim_run(args, file, &[], alg, h, KNOWN_STOP, &vars)?;
            let (e, _) = err_vs(&tr, &|_, t| sys.exact(t));
            let per_row = (GRID / h).round() as usize;
            let (m, _) = err_vs(&tr, &|j, _| {
                sys.discrete(alg == Algorithm::GaussSeidel, h, j * per_row)
            });
            let last = tr.t.len() - 1;
            let end = [0, 1].map(|c| tr.cols[c][last] - sys.exact(tr.t[last])[c]);
            errs[a] = e;
            maps[a] = m;
            ends[a] = end[0] / h;
            row[alg.name()] = json!({
                "end_error_over_h": [end[0] / h, end[1] / h],
                "max_abs_error": e,
                "error_over_h": e / h,
                "max_abs_diff_to_discrete_map": m,
                "order": tr.summary.order,
            });
        }
        writeln!(
            md,
            "| {h} | {:.3e} | {:.4} | {:+.4} | {:.1e} | {:.3e} | {:.4} | {:+.4} | {:.1e} | {:.2} |",
            errs[0],
            errs[0] / h,
            ends[0],
            maps[0],
            errs[1],
            errs[1] / h,
            ends[1],
            maps[1],
            errs[0] / errs[1]
        )?;
        fixed.push(row);
    }
    writeln!(md, "\nGauss–Seidel order: p1 -> p2.")?;
    // Adaptive: a row after every accepted step, so that each step's local error can be
    // measured against the closed form started from the step's initial state.
    let h_max = GRID;
    let mut adaptive = Vec::new();
    writeln!(
        md,
        "\n### Adaptive (step doubling, largest step {h_max} s)\n"
    )?;
    writeln!(md, "`local` = the largest local error of an accepted step, max over T1, T2 of |T(t+H) - closed form from T(t) over H| / (1 + |T(t+H)|), the quantity the master's estimate bounds by the tolerance; `global` = max |T - T_exact| over the run and `global scaled` = max |T - T_exact| / (1 + |T_exact|).\n")?;
    writeln!(md, "| tolerance | accepted | rejected | smallest step (s) | largest step (s) | local / tol | global | global scaled / tol |")?;
    writeln!(md, "|---:|---:|---:|---:|---:|---:|---:|---:|")?;
    for &tol in &args.tolerances {
        let tr = cosim_run_every(
            args,
            file,
            &[],
            Algorithm::Adaptive { tolerance: tol },
            h_max,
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
        writeln!(
            md,
            "| {tol:e} | {} | {} | {:.3e} | {:.3e} | {:.3} | {:.3e} | {:.2} |",
            sm.steps,
            sm.rejected_steps,
            sm.smallest_step,
            sm.largest_step,
            local / tol,
            e,
            s / tol
        )?;
        adaptive.push(json!({
            "tolerance": tol,
            "accepted_steps": sm.steps,
            "rejected_steps": sm.rejected_steps,
            "smallest_step_s": sm.smallest_step,
            "largest_step_s": sm.largest_step,
            "max_local_error_scaled": local,
            "max_abs_error": e,
            "max_scaled_error": s,
        }));
    }
    writeln!(md, "\nReading: the neutral mode S = a2 T1 + a1 T2 keeps every step's error. Holding p2's T costs p1 -a1 T2' h^2/2 per step; feeding p2 the T1 of the start of the step (Jacobi) costs -a2 T1' h^2/2, of the end of the step (Gauss–Seidel, p1 first) +a2 T1' h^2/2. Summed: Jacobi dS = -a1 a2 h/2 x change of (T1 + T2), Gauss–Seidel dS = +a1 a2 h/2 x change of (T1 - T2), and both temperatures end off by dS/(a1 + a2): +0.24 h and -0.40 h here, as measured. Gauss–Seidel removes the delay of one coupling but replaces it by a lead of the same size, so which algorithm is better depends on the system (here Jacobi). The adaptive algorithm bounds each step's local error by the tolerance (`local / tol` <= 1); the global error adds up the local ones (S never forgets), so it is 5 to 60 times the tolerance and falls like sqrt(tolerance): the estimate is per step, H ~ sqrt(tol), and the number of steps grows as 1/H.\n")?;
    Ok(json!({
        "system": file,
        "stop_s": KNOWN_STOP,
        "first_order_constants": { "jacobi": c_j, "gauss-seidel": c_gs },
        "fixed": fixed,
        "adaptive": adaptive,
    }))
}

// ----------------------------------------------------------------------------------------

pub fn run(args: CouplingArgs) -> CliResult {
    for (name, v) in [
        ("b-steps-ms", &args.b_steps_ms),
        ("a-steps-ms", &args.a_steps_ms),
    ] {
        if let Some(h) = v.iter().find(|h| !(h.is_finite() && **h > 0.0)) {
            return Err(format!("--{name}: step {h} ms is not positive").into());
        }
        if let Some(h) = v.iter().find(|h| {
            let r = GRID / (**h * 1e-3);
            (r - r.round()).abs() > 1e-6 * r
        }) {
            return Err(format!("--{name}: {GRID} s is not a whole multiple of {h} ms").into());
        }
    }
    if !(args.a_stop.is_finite() && args.a_stop >= GRID) {
        return Err(format!("--a-stop {}: must be at least {GRID} s", args.a_stop).into());
    }
    if let Some(t) = args
        .tolerances
        .iter()
        .find(|t| !(t.is_finite() && **t > 0.0))
    {
        return Err(format!("--tolerances: {t} is not positive").into());
    }
    fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    let total = Instant::now();
    let reg = RegulatorParams::default();
    let plant = PlantParams::default();
    let start = Instant::now();
    let curve = averaged::ubar_curve(
        &reg,
        &UbarOptions {
            sample_dt: 1e-4,
            ..UbarOptions::default()
        },
        &mut |_, _| {},
    )?;
    let tuning = averaged::tune(&curve, &reg, &plant, 10.0)?;
    let tune_wall = start.elapsed().as_secs_f64();
    let k = args.k.unwrap_or(tuning.k_tuned);
    if !k.is_finite() {
        return Err(format!("--k {k}: must be finite").into());
    }
    let t_set = tuning.t_set_c;
    let mut md = String::new();
    writeln!(md, "# Coupling error of the master\n")?;
    writeln!(md, "Written by `thermoreg coupling`. T_set = {t_set:.3} degC, K = {k:.4} (tuned by `ubar`: {:.4}, {tune_wall:.1} s).\n", tuning.k_tuned)?;
    let mut report = json!({
        "t_set_c": t_set,
        "k": k,
        "k_tuned": tuning.k_tuned,
        "grid_s": GRID,
    });
    if args.parts.contains(&Part::ModelB) {
        report["model_b"] = model_b(&args, k, t_set, &mut md)?;
    }
    if args.parts.contains(&Part::ModelA) {
        report["model_a"] = model_a(&args, k, &mut md)?;
    }
    if args.parts.contains(&Part::Known) {
        report["known"] = known(&args, &mut md)?;
    }
    let wall = total.elapsed().as_secs_f64();
    report["wall_s"] = json!(wall);
    writeln!(md, "Whole study: {wall:.1} s.")?;
    let json_path = args.out.join("coupling.json");
    fs::write(&json_path, serde_json::to_string_pretty(&report)? + "\n")
        .map_err(|e| format!("{}: {e}", json_path.display()))?;
    let md_path = args.out.join("coupling.md");
    fs::write(&md_path, &md).map_err(|e| format!("{}: {e}", md_path.display()))?;
    eprintln!(
        "wrote {} and {} ({wall:.1} s)",
        json_path.display(),
        md_path.display()
    );
    Ok(())
}
