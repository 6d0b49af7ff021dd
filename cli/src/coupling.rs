//! `thermoreg coupling`: the coupling error of the master, measured by
//! [`thermoreg_studies::coupling`] (docs/coupling.md); this writes its results as
//! `coupling.json` and `coupling.md` into `--out`.

use std::fmt::Write as _;
use std::fs;
use std::path::PathBuf;

use clap::{Args, ValueEnum};
use cosim::Algorithm;

use super::progress::Bars;
use super::CliResult;
use thermoreg_studies::coupling::{
    self as study, Coupling, CouplingOptions, Known, ModelA, ModelB, ALGORITHMS, GRID,
    KNOWN_ADAPTIVE_MAX_STEP, KNOWN_STOP,
};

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
    #[arg(long, default_value_t = thermoreg::scenarios::RAMP_STOP, value_name = "S")]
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

impl From<Part> for study::Part {
    fn from(p: Part) -> study::Part {
        match p {
            Part::ModelB => study::Part::ModelB,
            Part::ModelA => study::Part::ModelA,
            Part::Known => study::Part::Known,
        }
    }
}

fn fmt_opt(x: Option<f64>, digits: usize) -> String {
    x.map_or("–".to_string(), |v| format!("{v:.digits$}"))
}

// ----------------------------------------------------------------------------------------
// Part 1: model B

fn model_b_md(r: &ModelB, md: &mut String) -> Result<(), Error> {
    writeln!(
        md,
        "## Model B closed loop: statistics against the monolithic model B\n"
    )?;
    writeln!(md, "The 800 s ramp, output every {GRID} s. `dmean` = mean |T - T_set| over 30 <= T_amb <= 50 (co-simulation) minus the same for the monolithic run; `d50` = largest |difference| of the 16 means of T over 50 s windows. All in degC.\n")?;
    for (label, c) in [("k_tuned", &r.k_tuned), ("no_ff", &r.no_ff)] {
        writeln!(
            md,
            "### {label} (K = {:.4}, feedforward {}); monolithic: mean |T - T_set| = {:.4}, T(800) = {:.3}, {:.2} s\n",
            c.k, c.feedforward, c.monolithic.mean_abs_error_30_50, c.monolithic.t_at_800, c.monolithic.wall_s
        )?;
        writeln!(md, "| h (ms) | Jacobi mean\\|T-T_set\\| | Jacobi dmean | Jacobi d50 | GS mean\\|T-T_set\\| | GS dmean | GS d50 | Jacobi wall (s) | GS wall (s) |")?;
        writeln!(md, "|---:|---:|---:|---:|---:|---:|---:|---:|---:|")?;
        for row in &c.runs {
            let (j, g) = (&row.runs.jacobi, &row.runs.gauss_seidel);
            writeln!(
                md,
                "| {} | {:.4} | {:+.4} | {:.4} | {:.4} | {:+.4} | {:.4} | {:.2} | {:.2} |",
                json_number(row.step_ms),
                j.mean_abs_error_30_50,
                j.diff_mean_abs_error_30_50,
                j.max_abs_diff_50s_means,
                g.mean_abs_error_30_50,
                g.diff_mean_abs_error_30_50,
                g.max_abs_diff_50s_means,
                j.wall_s,
                g.wall_s,
            )?;
        }
        writeln!(md, "\nThe monolithic run with only T_amb shifted by the mean lag of the held T_amb (Jacobi: delayed h/2; Gauss–Seidel, ambient first: advanced h/2): its `dmean`, `d50` against the monolithic run, and the co-simulation against it (`c-s`: difference of mean |T - T_set|, of the 50 s means, and the pointwise max).\n")?;
        writeln!(md, "| h (ms) | J shifted dmean | J shifted d50 | J c-s dmean | J c-s d50 | J c-s pointwise | GS shifted dmean | GS shifted d50 | GS c-s dmean | GS c-s d50 | GS c-s pointwise |")?;
        writeln!(
            md,
            "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
        )?;
        for row in &c.runs {
            let mut line = format!("| {} |", json_number(row.step_ms));
            for alg in ALGORITHMS {
                let s = &row.runs.get(alg).shifted_monolithic;
                write!(
                    line,
                    " {:+.4} | {:.4} | {:+.4} | {:.4} | {:.3} |",
                    s.diff_mean_abs_error_30_50,
                    s.max_abs_diff_50s_means,
                    s.cosim_minus_shifted_mean_abs_error_30_50,
                    s.cosim_vs_shifted_max_abs_diff_50s_means,
                    s.cosim_vs_shifted_pointwise_max_abs_diff,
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
        for f in &c.monolithic_floor {
            writeln!(
                md,
                "| {} | {:+.4} | {:.4} | {:.3} |",
                f.perturbation,
                f.diff_mean_abs_error_30_50,
                f.max_abs_diff_50s_means,
                f.pointwise_max_abs_diff,
            )?;
        }
        let order = c
            .runs
            .first()
            .map(|r| r.runs.gauss_seidel.order.join(" -> "))
            .unwrap_or_default();
        writeln!(md, "\nGauss–Seidel order: {order}.\n")?;
    }
    writeln!(md, "Reading: the monolithic model B shrugs off one-off perturbations (T(0), tolerances), but a persistent perturbation of the spike timing as small as alpha x (1 + 1e-4) or T_amb 0.5 ms late moves the 50 s means by 0.01 to 0.06 degC and T pointwise by up to 1 degC: near-coincident spikes swap order (DESIGN.md 3.9). A held input is such a perturbation, so the statistics keep a swap noise that does not shrink with h in this range. With feedforward the co-simulation's offset in mean |T - T_set| is that of the monolithic run with T_amb shifted by the held input's mean lag (`c-s dmean`): the ambient neurons, weighted by K, see T_amb h/2 late (Jacobi) or h/2 early (Gauss–Seidel, ambient first). Without feedforward Gauss–Seidel (regulator before plant: the plant gets the V_out of the end of the step, a lead of h/2 that cancels the lag h/2 of the held T) matches the monolithic run to 3e-4 degC from 2 ms on, while Jacobi (both couplings h/2 late) shows swap excursions.\n")?;
    Ok(())
}

/// A number as `serde_json` writes it (`1.0`, `0.5`): the tables' step column shows the value
/// of the JSON row, as it always has.
fn json_number(x: f64) -> String {
    serde_json::Value::from(x).to_string()
}

// ----------------------------------------------------------------------------------------
// Part 2: model A

fn model_a_md(r: &ModelA, md: &mut String) -> Result<(), Error> {
    let (stop, k, windows) = (r.stop_s, r.k, &r.windows_s);
    let mono_wall = r.monolithic_wall_s;
    writeln!(
        md,
        "## Model A closed loop: pointwise against the monolithic model A\n"
    )?;
    writeln!(md, "The ramp with K = {k:.4} and feedforward over {stop} s, T compared on the {GRID} s grid (degC). `max`, `RMS` over the whole horizon; `p` = observed order ln(e_prev/e)/ln(h_prev/h) of the max error; `succ` = max |T_h - T_h_prev| between successive co-simulations and `succ/dh` that divided by the step difference (constant for first order); then the max error per time window. Monolithic model A: {mono_wall:.2} s.\n")?;
    let window_header = |md: &mut String, first: &str, lead: usize| -> Result<(), Error> {
        let mut header = first.to_string();
        let mut rule = "|---:".repeat(lead) + "|";
        for (lo, hi) in windows {
            write!(header, " {lo:.0}-{hi:.0} s |")?;
            rule.push_str("---:|");
        }
        writeln!(md, "{header}\n{rule}")?;
        Ok(())
    };
    for alg in ALGORITHMS {
        let rows = r.runs.get(alg);
        let hs: Vec<f64> = rows.iter().map(|x| x.step_ms * 1e-3).collect();
        writeln!(md, "### {}\n", alg.name())?;
        window_header(
            md,
            "| h (ms) | max | RMS | p (max) | p (RMS) | succ | succ/dh (degC/s) | wall (s) |",
            8,
        )?;
        for (i, x) in rows.iter().enumerate() {
            let succ = x.max_abs_diff_to_previous_step;
            let dh = (i > 0).then(|| hs[i - 1] - hs[i]);
            let mut line = format!(
                "| {} | {:.3e} | {:.3e} | {} | {} | {} | {} | {:.2} |",
                json_number(x.step_ms),
                x.max_abs_error,
                x.rms_error,
                fmt_opt(x.order_max, 2),
                fmt_opt(x.order_rms, 2),
                succ.map_or("–".into(), |s| format!("{s:.3e}")),
                succ.zip(dh)
                    .map_or("–".into(), |(s, dh)| format!("{:.1}", s / dh)),
                x.wall_s,
            );
            for (e, p) in x.max_abs_error_per_window.iter().zip(&x.order_per_window) {
                write!(line, " {e:.2e} (p {}) |", fmt_opt(*p, 2))?;
            }
            writeln!(md, "{line}")?;
        }
        let shifted: Vec<_> = rows
            .iter()
            .filter_map(|x| x.vs_shifted_monolithic.as_ref().map(|s| (x.step_ms, s)))
            .collect();
        if !shifted.is_empty() {
            writeln!(md, "\nAgainst the monolithic model A with T_amb shifted by the held input's mean lag ({}), max |difference| per window:\n", if alg == Algorithm::Jacobi { "delayed h/2" } else { "advanced h/2" })?;
            window_header(md, "| h (ms) | comparison |", 2)?;
            for (step_ms, s) in shifted {
                for (what, values) in [
                    (
                        "shifted monolithic - monolithic",
                        &s.shifted_vs_monolithic_per_window,
                    ),
                    (
                        "co-simulation - shifted monolithic",
                        &s.cosim_vs_shifted_per_window,
                    ),
                ] {
                    let mut line = format!("| {} | {what} |", json_number(step_ms));
                    for v in values {
                        write!(line, " {v:.2e} |")?;
                    }
                    writeln!(md, "{line}")?;
                }
            }
        }
        writeln!(md)?;
    }
    writeln!(
        md,
        "### Sensitivity of the monolithic model A (max |difference| per window)\n"
    )?;
    window_header(md, "| |", 1)?;
    for f in &r.monolithic_floor {
        let mut line = format!("| {} |", f.perturbation);
        for v in &f.max_abs_diff_per_window {
            write!(line, " {v:.2e} |")?;
        }
        writeln!(md, "{line}")?;
    }
    let mut line = "| ripple of T (p-p about its 5 s mean) |".to_string();
    for v in &r.ripple_peak_to_peak_per_window {
        write!(line, " {v:.2e} |")?;
    }
    writeln!(md, "{line}\n")?;
    writeln!(md, "Reading: every coupling error has a first-order source (each held input is h/2 late, or early), but the closed loop amplifies it: the start transient (dT/dt = -40 degC/s at t = 0); the spike timing, since a model A discharge lasts R5 C ln(V_on/V_off) = 0.094 ms and the buffers respond to the relative timing of overlapping warm and cold discharges on that scale (continuous but steep: the smoothed form of model B's order discontinuity), so the asymptotic regime needs h well below 0.1 ms; and the neutral phase of each neuron (an oscillator: a timing error never decays). The monolithic model A itself turns a 1e-6 degC change of T(0) into 3e-3 degC by 100 s and 0.17 degC by 800 s, so beyond about 100 s no pointwise reference exists at the 0.1 degC level. The T_amb-shifted comparison shows that with K about 6 the held T_amb (the ambient neurons) is most of Jacobi's error over the first 100 s.\n")?;
    Ok(())
}

// ----------------------------------------------------------------------------------------
// Part 3: the known case

fn known_md(r: &Known, md: &mut String) -> Result<(), Error> {
    writeln!(
        md,
        "## A case with a known answer: two ThermalPlant FMUs coupled through each other's T\n"
    )?;
    writeln!(md, "`systems/tests/two-plants.ssd`: dT1/dt = 2 (T2 - T1) - 2, dT2/dt = 0.5 (T1 - T2) + 0.5, T1(0) = 1, T2(0) = 0, {KNOWN_STOP} s, compared every {GRID} s with the closed form (T1 - T2 relaxes from 1 to -1 at rate 2.5 1/s; 0.5 T1 + 2 T2 stays 0.5).\n")?;
    writeln!(md, "### Fixed steps\n")?;
    writeln!(md, "`err` = max |T - T_exact|; `err/h` its first-order constant; `map` = max |master - the algorithm's discrete map computed independently| (held inputs, the plant's exact step).\n")?;
    let (c_j, c_gs) = (
        r.first_order_constants.jacobi,
        r.first_order_constants.gauss_seidel,
    );
    writeln!(md, "`end/h` = the signed error of T1 at t = {KNOWN_STOP} s over h; first-order prediction (see Reading below): Jacobi {c_j:+.4}, Gauss–Seidel {c_gs:+.4} (both T1 and T2).\n")?;
    writeln!(md, "| h (s) | Jacobi err | Jacobi err/h | Jacobi end/h | Jacobi map | GS err | GS err/h | GS end/h | GS map | Jacobi/GS |")?;
    writeln!(md, "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")?;
    for row in &r.fixed {
        let h = row.step_s;
        let (j, g) = (&row.runs.jacobi, &row.runs.gauss_seidel);
        writeln!(
            md,
            "| {h} | {:.3e} | {:.4} | {:+.4} | {:.1e} | {:.3e} | {:.4} | {:+.4} | {:.1e} | {:.2} |",
            j.max_abs_error,
            j.max_abs_error / h,
            j.end_error_over_h[0],
            j.max_abs_diff_to_discrete_map,
            g.max_abs_error,
            g.max_abs_error / h,
            g.end_error_over_h[0],
            g.max_abs_diff_to_discrete_map,
            j.max_abs_error / g.max_abs_error
        )?;
    }
    writeln!(md, "\nGauss–Seidel order: p1 -> p2.")?;
    writeln!(
        md,
        "\n### Adaptive (step doubling, largest step {KNOWN_ADAPTIVE_MAX_STEP} s)\n"
    )?;
    writeln!(md, "`local` = the largest local error of an accepted step, max over T1, T2 of |T(t+H) - closed form from T(t) over H| / (1 + |T(t+H)|), the quantity the master's estimate bounds by the tolerance; `global` = max |T - T_exact| over the run and `global scaled` = max |T - T_exact| / (1 + |T_exact|).\n")?;
    writeln!(md, "| tolerance | accepted | rejected | smallest step (s) | largest step (s) | local / tol | global | global scaled / tol |")?;
    writeln!(md, "|---:|---:|---:|---:|---:|---:|---:|---:|")?;
    for a in &r.adaptive {
        let tol = a.tolerance;
        writeln!(
            md,
            "| {tol:e} | {} | {} | {:.3e} | {:.3e} | {:.3} | {:.3e} | {:.2} |",
            a.accepted_steps,
            a.rejected_steps,
            a.smallest_step_s,
            a.largest_step_s,
            a.max_local_error_scaled / tol,
            a.max_abs_error,
            a.max_scaled_error / tol
        )?;
    }
    writeln!(md, "\nReading: the neutral mode S = a2 T1 + a1 T2 keeps every step's error. Holding p2's T costs p1 -a1 T2' h^2/2 per step; feeding p2 the T1 of the start of the step (Jacobi) costs -a2 T1' h^2/2, of the end of the step (Gauss–Seidel, p1 first) +a2 T1' h^2/2. Summed: Jacobi dS = -a1 a2 h/2 x change of (T1 + T2), Gauss–Seidel dS = +a1 a2 h/2 x change of (T1 - T2), and both temperatures end off by dS/(a1 + a2): +0.24 h and -0.40 h here, as measured. Gauss–Seidel removes the delay of one coupling but replaces it by a lead of the same size, so which algorithm is better depends on the system (here Jacobi). The adaptive algorithm bounds each step's local error by the tolerance (`local / tol` <= 1); the global error adds up the local ones (S never forgets), so it is 5 to 60 times the tolerance and falls like sqrt(tolerance): the estimate is per step, H ~ sqrt(tol), and the number of steps grows as 1/H.\n")?;
    Ok(())
}

// ----------------------------------------------------------------------------------------

/// `coupling.md`: the tables and their reading.
fn markdown(r: &Coupling) -> Result<String, Error> {
    let mut md = String::new();
    writeln!(md, "# Coupling error of the master\n")?;
    writeln!(md, "Written by `thermoreg coupling`. T_set = {:.3} degC, K = {:.4} (tuned by `ubar`: {:.4}, {:.1} s).\n", r.t_set_c, r.k, r.k_tuned, r.tune_wall_s)?;
    if let Some(b) = &r.model_b {
        model_b_md(b, &mut md)?;
    }
    if let Some(a) = &r.model_a {
        model_a_md(a, &mut md)?;
    }
    if let Some(k) = &r.known {
        known_md(k, &mut md)?;
    }
    writeln!(md, "Whole study: {:.1} s.", r.wall_s)?;
    Ok(md)
}

pub fn run(args: CouplingArgs) -> CliResult {
    let options = CouplingOptions {
        systems: args.systems.clone(),
        fmu_dir: cosim::loading::fmu_dir_or_env(args.fmu_dir.as_deref()),
        parts: args.parts.iter().map(|&p| p.into()).collect(),
        b_steps_ms: args.b_steps_ms.clone(),
        a_steps_ms: args.a_steps_ms.clone(),
        a_shifted_ms: args.a_shifted_ms.clone(),
        a_stop: args.a_stop,
        tolerances: args.tolerances.clone(),
        k: args.k,
    };
    // Refuse bad options before creating the output folder.
    options.check()?;
    fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    let report = study::coupling(&options, &mut Bars::default())?;
    let json_path = args.out.join("coupling.json");
    // Through a `Value`, whose maps are sorted: the keys of coupling.json stay in the order
    // they have always had, whatever the order of the struct fields.
    let json = serde_json::to_value(&report)?;
    fs::write(&json_path, serde_json::to_string_pretty(&json)? + "\n")
        .map_err(|e| format!("{}: {e}", json_path.display()))?;
    let md_path = args.out.join("coupling.md");
    fs::write(&md_path, markdown(&report)?).map_err(|e| format!("{}: {e}", md_path.display()))?;
    eprintln!(
        "wrote {} and {} ({:.1} s)",
        json_path.display(),
        md_path.display(),
        report.wall_s
    );
    Ok(())
}
