//! `thermoreg reproduce` and `thermoreg tune`: the paper's numerical study (section V), run by
//! [`thermoreg_studies::reproduce`] and written here as CSV, PNG and `summary.json`.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use clap::Args;
use serde_json::json;

use super::progress::Bars;
use super::CliResult;
use super::{figures, plot};
use thermoreg::models::Sample;
use thermoreg::scenarios::{self, RampRun, Run};
use thermoreg::{PlantParams, RegulatorParams};
use thermoreg_studies::reproduce::{self as study, ReproduceOptions, Reproduction};

/// Options shared by `reproduce` and `tune`.
#[derive(Debug, Args, Clone)]
pub struct StudyOptions {
    /// Parameters as JSON: `{"regulator": {...}, "plant": {...}}`, with the FMUs' names
    /// (`"R1"`..`"R10"`, `"C1"`..`"C4"`, `"C_fb"`, `"Vcc"`, `"K"`, `"R25"`, ...) or the
    /// library's (`"r": [10 values]`, `"thermistor": {"r25": ...}`); any field may be left
    /// out (defaults: Table I of the paper). Validated before anything runs (docs/master.md).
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

#[derive(Debug, Default, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
struct ParamsFile {
    regulator: RegulatorParams,
    plant: PlantParams,
}

pub(crate) fn load_params(
    path: Option<&Path>,
) -> Result<(RegulatorParams, PlantParams), Box<dyn std::error::Error>> {
    let file: ParamsFile = match path {
        None => ParamsFile::default(),
        Some(p) => {
            let text = fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
            let mut value: serde_json::Value =
                serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))?;
            if let Some(regulator) = value.get_mut("regulator") {
                *regulator = regulator_with_fmu_names(regulator)
                    .map_err(|e| format!("{}: regulator: {e}", p.display()))?;
            }
            serde_json::from_value(value).map_err(|e| format!("{}: {e}", p.display()))?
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

/// Where the SpikingRegulator FMU's parameter names live in [`RegulatorParams`] (its JSON
/// form): `R3` is `r[2]`, `R25` is `thermistor.r25`.
fn regulator_field(name: &str) -> Option<(&'static str, Option<&'static str>, Option<usize>)> {
    let indexed = |prefix: char, count: usize, field: &'static str| {
        let n: usize = name.strip_prefix(prefix)?.parse().ok()?;
        (1..=count)
            .contains(&n)
            .then_some((field, None, Some(n - 1)))
    };
    if let Some(found) = indexed('R', 10, "r").or_else(|| indexed('C', 4, "c")) {
        return Some(found);
    }
    let plain = |field| Some((field, None, None));
    match name {
        "C_fb" => plain("c_fb"),
        "C_ff" => plain("c_ff"),
        "C_LP" => plain("c_lp"),
        "Vcc" => plain("vcc"),
        "V_A" => plain("v_a"),
        "V_B" => plain("v_b"),
        "V_on" => plain("v_on"),
        "V_off" => plain("v_off"),
        "Kp" => plain("kp"),
        "V_th" => plain("v_th"),
        "V_switch" => plain("v_switch"),
        "K" => plain("k"),
        "R25" => Some(("thermistor", Some("r25"), None)),
        "B" => Some(("thermistor", Some("b"), None)),
        "T_ref" => Some(("thermistor", Some("t_ref_c"), None)),
        _ => None,
    }
}

/// The `regulator` object of a `--params` file with the FMU's names turned into the
/// library's, over the defaults (so `{"R1": 1e3}` changes R1 only). The library's own names
/// are applied first, the FMU's after them; unknown names are left for serde to refuse.
fn regulator_with_fmu_names(given: &serde_json::Value) -> Result<serde_json::Value, String> {
    let Some(object) = given.as_object() else {
        return Ok(given.clone());
    };
    if !object.keys().any(|k| regulator_field(k).is_some()) {
        return Ok(given.clone());
    }
    let mut merged = serde_json::to_value(RegulatorParams::default()).map_err(|e| e.to_string())?;
    for (key, value) in object.iter().filter(|(k, _)| regulator_field(k).is_none()) {
        merged[key.as_str()] = value.clone();
    }
    for (key, value) in object {
        let Some((field, inner, index)) = regulator_field(key) else {
            continue;
        };
        let slot = match (inner, index) {
            (Some(inner), _) => &mut merged[field][inner],
            (None, Some(i)) => &mut merged[field][i],
            (None, None) => &mut merged[field],
        };
        *slot = value.clone();
    }
    Ok(merged)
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

/// `--out` names a directory (created if missing), not a file.
pub fn check_out_dir(out: &Path) -> CliResult {
    if out.exists() && !out.is_dir() {
        return Err(format!(
            "--out {} is a file; --out takes a directory (created if missing) for the CSV files, figures and summary.json",
            out.display()
        )
        .into());
    }
    Ok(())
}

pub fn reproduce(args: ReproduceArgs) -> CliResult {
    check_out_dir(&args.out)?;
    let (_, summary) = run_study(&args)?;
    write_summary(&args.out, &summary)?;
    Ok(())
}

/// Writes `summary.json` into `dir`.
pub fn write_summary(dir: &Path, summary: &serde_json::Value) -> CliResult {
    let path = dir.join("summary.json");
    let mut f = fs::File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    writeln!(f, "{}", serde_json::to_string_pretty(summary)?)?;
    Ok(())
}

/// Checks the options, runs the study ([`thermoreg_studies::reproduce`]), writes its CSVs and
/// figures into `args.out`, and returns the results with the summary (not yet written).
pub fn run_study(
    args: &ReproduceArgs,
) -> Result<(Reproduction, serde_json::Value), Box<dyn std::error::Error>> {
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
    let r = study::reproduce(
        &ReproduceOptions {
            regulator,
            plant,
            models_dt: args.models_dt,
            ramp_dt: args.ramp_dt,
            ubar_sample_dt: args.study.ubar_sample_dt,
            fit_half_width: args.study.fit_half_width,
        },
        &mut Bars::default(),
    )?;
    write_ubar(&args.out, &r)?;
    write_models(&args.out, &r, &regulator)?;
    write_ramp(&args.out, &r, args.ramp_dt)?;
    let summary = summary(&r);
    eprintln!(
        "wrote {}: models.csv ubar.csv ramp.csv models.png ubar.png ramp.png (and .svg) summary.json",
        args.out.display()
    );
    let mean = |w: RampRun| {
        r.ramp_result(w)
            .map_or(f64::NAN, |x| x.metrics.mean_abs_error_30_50)
    };
    eprintln!(
        "T_set = {:.3} degC, c = {:.4} 1/s, K tuned = {:.4} (paper 0.9); ramp mean |T - T_set| (30..50): no_ff {:.3}, k_paper {:.3}, k_tuned {:.3}",
        r.tuning.t_set_c,
        r.tuning.c_per_s,
        r.tuning.k_tuned,
        mean(RampRun::NoFeedforward),
        mean(RampRun::KPaper),
        mean(RampRun::KTuned),
    );
    Ok((r, summary))
}

/// Scenario `ubar`: `ubar.csv` and `ubar.png`.
fn write_ubar(dir: &Path, r: &Reproduction) -> CliResult {
    let (curve, tuning) = (&r.curve, &r.tuning);
    write_csv(
        &dir.join("ubar.csv"),
        &["T".into(), "u_mean".into()],
        &[&curve.t, &curve.u_mean],
    )?;
    plot::save(
        dir,
        "ubar",
        &figures::ubar(&curve.t, &curve.u_mean, tuning.t_set_c),
    )?;
    Ok(())
}

/// Scenario `models`: `models.csv` and `models.png`.
fn write_models(dir: &Path, r: &Reproduction, regulator: &RegulatorParams) -> CliResult {
    let (a, b) = (&r.models.a, &r.models.b);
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
        &dir.join("models.csv"),
        &header,
        &cols.iter().map(|c| c.as_slice()).collect::<Vec<_>>(),
    )?;
    // The low-pass filter's time constant: dV_LP/dt = (u - V_LP)/(C_LP R9) - V_LP/(C_LP R10).
    let tau_lp = regulator.c_lp / (1.0 / regulator.r9() + 1.0 / regulator.r10());
    plot::save(
        dir,
        "models",
        &figures::models(&figures::ModelsData {
            t: &t,
            t_core: [&cols[1], &cols[2]],
            u: [&cols[3], &cols[4]],
            f1: [&cols[5], &cols[6]],
            f2: [&cols[7], &cols[8]],
            tau_lp,
        }),
    )?;
    Ok(())
}

/// Scenario `ramp`: `ramp.csv` and `ramp.png`.
fn write_ramp(dir: &Path, r: &Reproduction, ramp_dt: f64) -> CliResult {
    let runs = &r.ramp;
    let t_r: Vec<f64> = column(&runs[0].run, |s| s.t);
    let t_amb: Vec<f64> = column(&runs[0].run, |s| s.t_amb);
    let mut header = vec!["t".to_string(), "T_amb".to_string()];
    let mut cols: Vec<Vec<f64>> = vec![t_r.clone(), t_amb.clone()];
    for x in runs {
        for (name, f) in [("T", 0usize), ("u_fb", 1), ("u_ff", 2)] {
            header.push(format!("{name}_{}", x.which.key()));
            cols.push(column(&x.run, move |s| [s.t_core, s.u_fb, s.u_ff][f]));
        }
    }
    write_csv(
        &dir.join("ramp.csv"),
        &header,
        &cols.iter().map(|c| c.as_slice()).collect::<Vec<_>>(),
    )?;
    let label = |w: RampRun, k: f64| match w {
        RampRun::NoFeedforward => "no feedforward".to_string(),
        RampRun::KPaper => format!("K = {k} (paper)"),
        RampRun::KTuned => format!("K = {k:.3} (tuned)"),
    };
    let data = figures::RampData {
        t: &t_r,
        t_amb: &t_amb,
        runs: runs
            .iter()
            .enumerate()
            .map(|(i, x)| figures::RampCurves {
                label: label(x.which, x.metrics.k),
                t_core: &cols[2 + 3 * i],
                u_fb: &cols[3 + 3 * i],
                u_ff: (x.which != RampRun::NoFeedforward).then(|| cols[4 + 3 * i].as_slice()),
            })
            .collect(),
        t_set: r.tuning.t_set_c,
        dt: ramp_dt,
    };
    plot::save(dir, "ramp", &figures::ramp(&data))?;
    Ok(())
}

/// `summary.json`: the study's numbers under the keys that docs/results.md and the golden
/// outputs (tests/golden/outputs.json) refer to.
fn summary(r: &Reproduction) -> serde_json::Value {
    let tuning = &r.tuning;
    let model_json = |run: &Run, (paper_jumps, paper_wall): (u64, f64)| {
        json!({
            "jumps": run.stats.jumps,
            "spikes": run.stats.spikes,
            "accepted_steps": run.stats.accepted_steps,
            "rejected_steps": run.stats.rejected_steps,
            "wall_s": run.wall_s,
            "wall_per_jump_s": run.wall_s / run.stats.jumps.max(1) as f64,
            "paper_jumps": paper_jumps,
            "paper_wall_s": paper_wall,
            "paper_wall_per_jump_s": paper_wall / paper_jumps as f64,
        })
    };
    let m = &r.models_comparison;
    let ripple = &r.ramp_ripple;
    json!({
        "t_set_c": tuning.t_set_c,
        "gate_crossing_c": r.gate_crossing_c,
        "t_set_paper_c": study::T_SET_PAPER_C,
        "slope_u_per_degc": tuning.slope_u_per_degc,
        "local_slope_u_per_degc": tuning.local_slope_u_per_degc,
        "c_per_s": tuning.c_per_s,
        "k_tuned": tuning.k_tuned,
        "k_paper": tuning.k_paper,
        "fit_half_width_c": tuning.fit_half_width,
        "ubar_wall_s": r.ubar_wall_s,
        "models": {
            "A": model_json(&r.models.a, study::PAPER_MODEL_A),
            "B": model_json(&r.models.b, study::PAPER_MODEL_B),
            "max_pointwise_abs_dT": m.max_pointwise_abs_dt,
            "max_abs_diff_1s_means_T": m.max_abs_diff_1s_means_t,
        },
        "ramp": r.ramp.iter().map(|x| (x.which.key().to_string(), json!(x.metrics))).collect::<serde_json::Map<_, _>>(),
        "ramp_ripple_k_tuned_30_50": ripple.k_tuned_30_50,
        "ramp_ripple_k_tuned_30_37": ripple.k_tuned_30_37,
        "ramp_ripple_k_tuned_43_50": ripple.k_tuned_43_50,
        "ramp_ripple_k_tuned_38_42": ripple.k_tuned_38_42,
        "models_ripple_A_5_20": m.ripple_a_5_20,
        "models_ripple_B_5_20": m.ripple_b_5_20,
        "beat_u_fb_held_t": r.beats,
        "predicted_equilibrium_errors": r.predicted_equilibrium_errors,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `--params` file may use the FMU's names; they land where the library's
    /// names do, over the defaults.
    #[test]
    fn params_accept_the_fmu_names() {
        let dir = std::env::temp_dir().join(format!("thermoreg-params-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let fmu_names = dir.join("fmu.json");
        fs::write(
            &fmu_names,
            r#"{"regulator": {"R1": 123000, "R10": 2e6, "C_fb": 1e-6, "K": 2.5, "R25": 4.7e5, "Vcc": 12}}"#,
        )
        .unwrap();
        let (regulator, _) = load_params(Some(&fmu_names)).unwrap();
        let default = RegulatorParams::default();
        assert_eq!(regulator.r[0], 123000.0);
        assert_eq!(regulator.r[9], 2e6);
        assert_eq!(regulator.r[1..9], default.r[1..9]);
        assert_eq!((regulator.c_fb, regulator.k), (1e-6, 2.5));
        assert_eq!((regulator.thermistor.r25, regulator.vcc), (4.7e5, 12.0));
        assert_eq!(regulator.c, default.c);
        let library_names = dir.join("library.json");
        let mut r = default.r;
        r[0] = 123000.0;
        fs::write(
            &library_names,
            format!(
                r#"{{"regulator": {{"r": {}}}}}"#,
                serde_json::to_string(&r).unwrap()
            ),
        )
        .unwrap();
        assert_eq!(load_params(Some(&library_names)).unwrap().0.r, r);
        let unknown = dir.join("unknown.json");
        fs::write(&unknown, r#"{"regulator": {"R11": 1, "R1": 1000}}"#).unwrap();
        let e = load_params(Some(&unknown)).unwrap_err().to_string();
        assert!(e.contains("R11"), "{e}");
        fs::remove_dir_all(&dir).unwrap();
    }
}
