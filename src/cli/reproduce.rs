//! `thermoreg reproduce` and `thermoreg tune`: the paper's numerical study (section V).

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;

use super::plot::{self, Panel, BLUE, GREEN, ORANGE};
use super::CliResult;
use thermoreg::averaged::{self, Tuning, UbarCurve, UbarOptions};
use thermoreg::models::{Sample, SolverOptions};
use thermoreg::scenarios::{self, RampRun, Run};
use thermoreg::{PlantParams, RegulatorParams};

/// Options shared by `reproduce` and `tune`.
#[derive(Debug, Args, Clone)]
pub struct StudyOptions {
    /// Parameters as JSON (`{"regulator": {...}, "plant": {...}}`, any field may be left out;
    /// defaults are Table I of the paper). Validated before anything runs.
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Sampling interval of u when averaging u~(T) over each 20 s level (s).
    #[arg(long, default_value_t = 1e-4, value_name = "S")]
    pub ubar_sample_dt: f64,
    /// Half width (degC) of the window around T_set over which the slope of u~ is fitted
    /// (the paper's linear region is 30..50 degC, i.e. 10).
    #[arg(long, default_value_t = 10.0, value_name = "DEGC")]
    pub fit_half_width: f64,
}

#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Directory for the CSV files, PNG figures and summary.json (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Output interval of scenario `models` (s).
    #[arg(long, default_value_t = 1e-3, value_name = "S")]
    pub models_dt: f64,
    /// Output interval of scenario `ramp` (s).
    #[arg(long, default_value_t = 0.01, value_name = "S")]
    pub ramp_dt: f64,
    #[command(flatten)]
    pub study: StudyOptions,
}

#[derive(Debug, Args)]
pub struct TuneArgs {
    /// Print the result as JSON (t_set_c, slope_u_per_degc, c_per_s, k_tuned, ...).
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub study: StudyOptions,
}

#[derive(Debug, Default, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
struct ParamsFile {
    regulator: RegulatorParams,
    plant: PlantParams,
}

fn load_params(
    path: Option<&Path>,
) -> Result<(RegulatorParams, PlantParams), Box<dyn std::error::Error>> {
    let file: ParamsFile = match path {
        None => ParamsFile::default(),
        Some(p) => {
            let text = fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))?
        }
    };
    let name = path.map_or("default parameters".to_string(), |p| {
        p.display().to_string()
    });
    file.regulator
        .validate()
        .map_err(|e| format!("{name}: {e}"))?;
    file.plant.validate().map_err(|e| format!("{name}: {e}"))?;
    Ok((file.regulator, file.plant))
}

fn bar(len: u64, message: &str) -> ProgressBar {
    // indicatif draws only when stderr is a terminal; in CI and pipes the bar stays hidden.
    let pb = ProgressBar::new(len);
    pb.set_style(
        ProgressStyle::with_template(
            "{msg:>14} [{bar:40}] {percent:>3}% {elapsed_precise} eta {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    pb.set_message(message.to_string());
    pb
}

fn measure_ubar(
    regulator: &RegulatorParams,
    plant: &PlantParams,
    study: &StudyOptions,
) -> Result<(UbarCurve, Tuning), Box<dyn std::error::Error>> {
    let opts = UbarOptions {
        sample_dt: study.ubar_sample_dt,
        ..UbarOptions::default()
    };
    let pb = bar(81, "ubar");
    let curve = averaged::ubar_curve(regulator, &opts, &mut |done, total| {
        pb.set_length(total as u64);
        pb.set_position(done as u64);
    })?;
    pb.finish_and_clear();
    let tuning = averaged::tune(&curve, regulator, plant, study.fit_half_width)?;
    Ok((curve, tuning))
}

pub fn tune(args: TuneArgs) -> CliResult {
    let (regulator, plant) = load_params(args.study.params.as_deref())?;
    let (_, t) = measure_ubar(&regulator, &plant, &args.study)?;
    let crossing = averaged::gate_crossing(&regulator, 0.0, 100.0);
    if args.json {
        let mut v = serde_json::to_value(&t)?;
        v["gate_crossing_c"] = json!(crossing);
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "T_set = {:.3} degC (zero of u~; V_G1 = V_G2 at {:.3} degC)",
            t.t_set_c,
            crossing.unwrap_or(f64::NAN)
        );
        println!(
            "slope of u~ = {:.5} V/degC (fit over |T - T_set| <= {} degC; local {:.5})",
            t.slope_u_per_degc, t.fit_half_width, t.local_slope_u_per_degc
        );
        println!("c = {:.4} 1/s", t.c_per_s);
        println!(
            "K = alpha/c = {:.4}   (the paper quotes K = {}; DESIGN.md 3.6)",
            t.k_tuned, t.k_paper
        );
    }
    Ok(())
}

fn column<'a>(run: &'a Run, f: impl Fn(&Sample) -> f64 + 'a) -> Vec<f64> {
    run.samples.iter().map(f).collect()
}

fn write_csv(
    path: &Path,
    header: &[String],
    columns: &[&[f64]],
) -> Result<(), Box<dyn std::error::Error>> {
    let mut w = csv::Writer::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    w.write_record(header)?;
    let rows = columns.iter().map(|c| c.len()).min().unwrap_or(0);
    let mut record = Vec::with_capacity(columns.len());
    for r in 0..rows {
        record.clear();
        record.extend(columns.iter().map(|c| format!("{}", c[r])));
        w.write_record(&record)?;
    }
    w.flush()?;
    Ok(())
}

/// What the study computed, for callers that go on (the `paper` main job).
pub struct Study {
    pub tuning: Tuning,
    pub ramp: Vec<(RampRun, Run, scenarios::RampMetrics)>,
    pub summary: serde_json::Value,
}

pub fn reproduce(args: ReproduceArgs) -> CliResult {
    let study = run_study(&args)?;
    write_summary(&args.out, &study.summary)?;
    Ok(())
}

/// Writes `summary.json` into `dir`.
pub fn write_summary(dir: &Path, summary: &serde_json::Value) -> CliResult {
    let path = dir.join("summary.json");
    let mut f = fs::File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    writeln!(f, "{}", serde_json::to_string_pretty(summary)?)?;
    Ok(())
}

/// Runs scenarios `ubar`, `models` and `ramp`, writes their CSVs and figures into `args.out`,
/// and returns the results with the summary (not yet written).
pub fn run_study(args: &ReproduceArgs) -> Result<Study, Box<dyn std::error::Error>> {
    for (name, dt, stop) in [
        ("--models-dt", args.models_dt, scenarios::MODELS_STOP),
        ("--ramp-dt", args.ramp_dt, scenarios::RAMP_STOP),
    ] {
        // At least 1e-5 s: finer output than that only fills memory (the events themselves
        // are located to 1e-14 s whatever the output grid).
        if !(dt.is_finite() && (1e-5..=stop).contains(&dt)) {
            return Err(format!("{name} {dt}: must lie between 1e-5 s and {stop} s").into());
        }
    }
    if !(args.study.ubar_sample_dt.is_finite() && (1e-6..=1.0).contains(&args.study.ubar_sample_dt))
    {
        return Err(format!(
            "--ubar-sample-dt {}: must lie between 1e-6 s and 1 s",
            args.study.ubar_sample_dt
        )
        .into());
    }
    let (regulator, plant) = load_params(args.study.params.as_deref())?;
    fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    let options = SolverOptions::default();
    let out = |name: &str| args.out.join(name);

    // --- scenario ubar -------------------------------------------------------------------
    let ubar_start = std::time::Instant::now();
    let (curve, tuning) = measure_ubar(&regulator, &plant, &args.study)?;
    let ubar_wall = ubar_start.elapsed().as_secs_f64();
    let crossing = averaged::gate_crossing(&regulator, 0.0, 100.0);
    write_csv(
        &out("ubar.csv"),
        &["T".into(), "u_mean".into()],
        &[&curve.t, &curve.u_mean],
    )?;
    plot::draw(
        &out("ubar.png"),
        "Averaged input u~(T) (model B, 20 s per 1 degC level)",
        &[Panel::new(
            &format!("T_set = {:.2} degC", tuning.t_set_c),
            "T [degC]",
            "u~ [V]",
        )
        .series("u~(T)", &curve.t, &curve.u_mean, BLUE)
        .hline(0.0, "u = 0")],
        1,
        (900, 600),
    )?;

    // --- scenario models -----------------------------------------------------------------
    let pb = bar(
        (2.0 * scenarios::MODELS_STOP / args.models_dt) as u64,
        "models",
    );
    let mut n = 0u64;
    let models =
        scenarios::models_scenario(&regulator, &plant, args.models_dt, &options, &mut |_| {
            n += 1;
            if n.is_multiple_of(1000) {
                pb.set_position(n);
            }
        })?;
    pb.finish_and_clear();
    let (a, b) = (&models.a, &models.b);
    let t: Vec<f64> = column(a, |s| s.t);
    let cols: Vec<Vec<f64>> = vec![
        t.clone(),
        column(a, |s| s.t_core),
        column(b, |s| s.t_core),
        column(a, |s| s.u),
        column(b, |s| s.u),
        column(a, |s| s.f[0]),
        column(b, |s| s.f[0]),
        column(a, |s| s.f[1]),
        column(b, |s| s.f[1]),
    ];
    let header: Vec<String> = [
        "t", "T_A", "T_B", "u_A", "u_B", "f1_A", "f1_B", "f2_A", "f2_B",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    write_csv(
        &out("models.csv"),
        &header,
        &cols.iter().map(|c| c.as_slice()).collect::<Vec<_>>(),
    )?;
    // Steady-state ripple of T in scenario `models` (after the start-up, 5..20 s).
    let models_ripple = [
        scenarios::ripple(&t, &cols[1], 5.0, 20.0, 1.0),
        scenarios::ripple(&t, &cols[2], 5.0, 20.0, 1.0),
    ];
    let max_pointwise = cols[1]
        .iter()
        .zip(&cols[2])
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let means_a = scenarios::window_means(&t, &cols[1], 1.0);
    let means_b = scenarios::window_means(&t, &cols[2], 1.0);
    let max_mean_diff = means_a
        .iter()
        .zip(&means_b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    plot::draw(
        &out("models.png"),
        "Hybrid model A (blue) and hybrid model B (orange), no feedforward, T_amb = 20 degC",
        &[
            Panel::new("Core temperature", "t [s]", "T [degC]")
                .series("model A", &t, &cols[1], BLUE)
                .series("model B", &t, &cols[2], ORANGE),
            Panel::new("Input signal", "t [s]", "u [V]")
                .series("model A", &t, &cols[3], BLUE)
                .series("model B", &t, &cols[4], ORANGE),
            Panel::new("Warm neuron", "t [s]", "f1 [Hz]")
                .series("model A", &t, &cols[5], BLUE)
                .series("model B", &t, &cols[6], ORANGE),
            Panel::new("Cold neuron", "t [s]", "f2 [Hz]")
                .series("model A", &t, &cols[7], BLUE)
                .series("model B", &t, &cols[8], ORANGE),
        ],
        2,
        (1200, 850),
    )?;

    // --- scenario ramp -------------------------------------------------------------------
    let mut runs = Vec::new();
    for which in RampRun::ALL {
        let pb = bar(scenarios::RAMP_STOP as u64, which.key());
        let (run, k, ff) = scenarios::ramp_run(
            which,
            tuning.k_tuned,
            &regulator,
            &plant,
            args.ramp_dt,
            &options,
            &mut |t| pb.set_position(t as u64),
        )?;
        pb.finish_and_clear();
        let metrics = scenarios::ramp_metrics(&run, tuning.t_set_c, k, ff);
        runs.push((which, run, metrics));
    }
    let t_r: Vec<f64> = column(&runs[0].1, |s| s.t);
    let t_amb: Vec<f64> = column(&runs[0].1, |s| s.t_amb);
    let mut header = vec!["t".to_string(), "T_amb".to_string()];
    let mut cols: Vec<Vec<f64>> = vec![t_r.clone(), t_amb.clone()];
    for (which, run, _) in &runs {
        for (name, f) in [("T", 0usize), ("u_fb", 1), ("u_ff", 2)] {
            header.push(format!("{name}_{}", which.key()));
            cols.push(column(run, move |s| [s.t_core, s.u_fb, s.u_ff][f]));
        }
    }
    write_csv(
        &out("ramp.csv"),
        &header,
        &cols.iter().map(|c| c.as_slice()).collect::<Vec<_>>(),
    )?;
    let label = |w: RampRun, k: f64| match w {
        RampRun::NoFeedforward => "no feedforward".to_string(),
        RampRun::KPaper => format!("K = {k} (paper)"),
        RampRun::KTuned => format!("K = {k:.3} (tuned)"),
    };
    let labels: Vec<String> = runs.iter().map(|(w, _, m)| label(*w, m.k)).collect();
    let colors = [BLUE, ORANGE, GREEN];
    let mut p_t =
        Panel::new("Core temperature", "t [s]", "T [degC]").hline(tuning.t_set_c, "T_set");
    let mut p_zoom = Panel::new("Zoom: 30 <= T_amb <= 50 degC", "T_amb [degC]", "T [degC]")
        .hline(tuning.t_set_c, "T_set")
        .x_range(30.0, 50.0);
    // The buffers jump at every spike (tens of Hz); sampled raw they fill the panel. The
    // panels show their 1 s moving mean, the CSV keeps the raw samples.
    let smooth: Vec<Vec<f64>> = cols
        .iter()
        .map(|c| scenarios::moving_mean(c, (1.0 / args.ramp_dt).round() as usize))
        .collect();
    let mut p_fb = Panel::new("Feedback control signal (1 s mean)", "t [s]", "u_fb [V]");
    let mut p_ff = Panel::new("Feedforward control signal (1 s mean)", "t [s]", "u_ff [V]");
    for (i, l) in labels.iter().enumerate() {
        p_t = p_t.series(l, &t_r, &cols[2 + 3 * i], colors[i]);
        p_zoom = p_zoom.series(l, &t_amb, &cols[2 + 3 * i], colors[i]);
        p_fb = p_fb.series(l, &t_r, &smooth[3 + 3 * i], colors[i]);
        if i > 0 {
            p_ff = p_ff.series(l, &t_r, &smooth[4 + 3 * i], colors[i]);
        }
    }
    plot::draw(
        &out("ramp.png"),
        "Ramp of T_amb 0 -> 80 degC over 800 s (model B)",
        &[p_t, p_zoom, p_fb, p_ff],
        2,
        (1200, 850),
    )?;

    // Ripple of the tuned run inside the zoom window: deviation from a 5 s moving mean.
    let tuned = &runs[2].1;
    let from = 30.0 / 80.0 * scenarios::RAMP_STOP;
    let to = 50.0 / 80.0 * scenarios::RAMP_STOP;
    let ripple = scenarios::ripple(&t_r, &column(tuned, |s| s.t_core), from, to, 5.0);

    // The beat of the feedback pair near T_set (the cause of the ripple; README).
    let beats: Vec<scenarios::Beat> = [-0.8, -0.5, -0.2, 0.2, 0.5, 0.8]
        .iter()
        .map(|de| {
            scenarios::phase_beat(
                &regulator,
                thermoreg::SpikeModel::B,
                tuning.t_set_c + de,
                30.0,
                0.25,
            )
        })
        .collect::<Result<_, _>>()?;

    // --- summary -------------------------------------------------------------------------
    let d_points: Vec<serde_json::Value> = [0.0, 20.0, 30.0, 50.0, 80.0]
        .iter()
        .map(|&ta| {
            let d = ta - tuning.t_set_c;
            json!({
                "t_amb": ta,
                "e_star_no_ff": averaged::e_star_feedback(plant.alpha, tuning.c_per_s, d),
                "e_star_k_tuned": averaged::e_star_feedforward(plant.alpha, tuning.c_per_s, tuning.k_tuned, d),
                "e_star_k_paper": averaged::e_star_feedforward(plant.alpha, tuning.c_per_s, averaged::K_PAPER, d),
                "equilibrium_nonlinear_no_ff": averaged::equilibrium_nonlinear(&curve, &regulator, &plant, ta, 0.0) - tuning.t_set_c,
            })
        })
        .collect();
    let model_json = |r: &Run, paper_jumps: u64, paper_wall: f64| {
        json!({
            "jumps": r.stats.jumps,
            "spikes": r.stats.spikes,
            "accepted_steps": r.stats.accepted_steps,
            "rejected_steps": r.stats.rejected_steps,
            "wall_s": r.wall_s,
            "wall_per_jump_s": r.wall_s / r.stats.jumps.max(1) as f64,
            "paper_jumps": paper_jumps,
            "paper_wall_s": paper_wall,
            "paper_wall_per_jump_s": paper_wall / paper_jumps as f64,
        })
    };
    let summary = json!({
        "t_set_c": tuning.t_set_c,
        "gate_crossing_c": crossing,
        "t_set_paper_c": 39.84,
        "slope_u_per_degc": tuning.slope_u_per_degc,
        "local_slope_u_per_degc": tuning.local_slope_u_per_degc,
        "c_per_s": tuning.c_per_s,
        "k_tuned": tuning.k_tuned,
        "k_paper": tuning.k_paper,
        "fit_half_width_c": tuning.fit_half_width,
        "ubar_wall_s": ubar_wall,
        "models": {
            "A": model_json(a, 1405, 11.9),
            "B": model_json(b, 705, 2.2),
            "max_pointwise_abs_dT": max_pointwise,
            "max_abs_diff_1s_means_T": max_mean_diff,
        },
        "ramp": runs.iter().map(|(w, _, m)| (w.key().to_string(), serde_json::to_value(m).unwrap_or_default())).collect::<serde_json::Map<_, _>>(),
        "ramp_ripple_k_tuned_30_50": ripple,
        "ramp_ripple_k_tuned_30_37": scenarios::ripple(&t_r, &column(tuned, |s| s.t_core), 300.0, 370.0, 5.0),
        "ramp_ripple_k_tuned_43_50": scenarios::ripple(&t_r, &column(tuned, |s| s.t_core), 430.0, 500.0, 5.0),
        "ramp_ripple_k_tuned_38_42": scenarios::ripple(&t_r, &column(tuned, |s| s.t_core), 380.0, 420.0, 5.0),
        "models_ripple_A_5_20": models_ripple[0],
        "models_ripple_B_5_20": models_ripple[1],
        "beat_u_fb_held_t": beats,
        "predicted_equilibrium_errors": d_points,
    });
    eprintln!(
        "wrote {}: models.csv ubar.csv ramp.csv models.png ubar.png ramp.png summary.json",
        args.out.display()
    );
    eprintln!(
        "T_set = {:.3} degC, c = {:.4} 1/s, K tuned = {:.4} (paper 0.9); ramp mean |T - T_set| (30..50): no_ff {:.3}, k_paper {:.3}, k_tuned {:.3}",
        tuning.t_set_c,
        tuning.c_per_s,
        tuning.k_tuned,
        runs[0].2.mean_abs_error_30_50,
        runs[1].2.mean_abs_error_30_50,
        runs[2].2.mean_abs_error_30_50
    );
    Ok(Study {
        tuning,
        ramp: runs,
        summary,
    })
}
