//! The figures of `reproduce` and `paper` (models, ubar, ramp, cosim), built from plain
//! columns so that a test can feed them synthetic data (cli/tests/figures.rs).

use crate::plot::{Figure, Panel, BLUE, GREEN, ORANGE};
use thermoreg_studies::analysis;

/// `ubar.png`: u~(T) and its zero crossing T_set.
pub fn ubar<'a>(t: &'a [f64], u_mean: &'a [f64], t_set: f64) -> Figure<'a> {
    Figure {
        title: "Averaged input u~(T) (model B, 20 s per 1 degC level)".into(),
        panels: vec![
            Panel::new(&format!("T_set = {t_set:.2} degC"), "T [degC]", "u~ [V]")
                .series("u~(T)", t, u_mean, BLUE)
                .hline(0.0, "u = 0"),
        ],
        columns: 1,
        size: (900, 600),
    }
}

/// The columns of scenario `models`, each as [model A, model B].
pub struct ModelsData<'a> {
    pub t: &'a [f64],
    pub t_core: [&'a [f64]; 2],
    pub u: [&'a [f64]; 2],
    pub f1: [&'a [f64]; 2],
    pub f2: [&'a [f64]; 2],
    /// Time constant of the low-pass filter, C_LP (R9 || R10) (s): u is shown as its moving
    /// mean over this window, the raw signal (switching at the neurons' ~100 Hz) faint behind.
    pub tau_lp: f64,
}

/// `models.png`: models A and B side by side.
pub fn models<'a>(d: &ModelsData<'a>) -> Figure<'a> {
    let dt = if d.t.len() > 1 { d.t[1] - d.t[0] } else { 1.0 };
    let window = ((d.tau_lp / dt).round() as usize).max(1);
    let mean = |u: &[f64]| analysis::moving_mean(u, window);
    let tau_ms = d.tau_lp * 1e3;
    let pair = |title: &str, y: &str, cols: [&'a [f64]; 2]| {
        Panel::new(title, "t [s]", y)
            .series("model A", d.t, cols[0], BLUE)
            .series("model B", d.t, cols[1], ORANGE)
    };
    Figure {
        title: "Hybrid model A (blue) and hybrid model B (orange), no feedforward, T_amb = 20 degC"
            .into(),
        panels: vec![
            pair("Core temperature", "T [degC]", d.t_core),
            Panel::new(
                &format!("Input signal: mean over tau_LP = {tau_ms:.0} ms, raw pale"),
                "t [s]",
                "u [V]",
            )
            .faint("model A, raw", d.t, d.u[0], BLUE)
            .faint("model B, raw", d.t, d.u[1], ORANGE)
            .series("model A, mean", d.t, mean(d.u[0]), BLUE)
            .series("model B, mean", d.t, mean(d.u[1]), ORANGE),
            pair("Warm neuron", "f1 [Hz]", d.f1),
            pair("Cold neuron", "f2 [Hz]", d.f2),
        ],
        columns: 2,
        size: (1200, 850),
    }
}

/// One run of scenario `ramp`.
pub struct RampCurves<'a> {
    pub label: String,
    pub t_core: &'a [f64],
    pub u_fb: &'a [f64],
    /// None for the run without feedforward.
    pub u_ff: Option<&'a [f64]>,
}

pub struct RampData<'a> {
    pub t: &'a [f64],
    pub t_amb: &'a [f64],
    pub runs: Vec<RampCurves<'a>>,
    pub t_set: f64,
    /// Output interval (s): the control signals are shown as 1 s moving means.
    pub dt: f64,
}

/// `ramp.png`: the three runs of the ramp.
pub fn ramp<'a>(d: &RampData<'a>) -> Figure<'a> {
    let colors = [BLUE, ORANGE, GREEN];
    let mut p_t = Panel::new("Core temperature", "t [s]", "T [degC]").hline(d.t_set, "T_set");
    let mut p_zoom = Panel::new("Zoom: 30 <= T_amb <= 50 degC", "T_amb [degC]", "T [degC]")
        .hline(d.t_set, "T_set")
        .x_range(30.0, 50.0);
    // The buffers jump at every spike (tens of Hz); sampled raw they fill the panel. The
    // panels show their 1 s moving mean, the CSV keeps the raw samples.
    let window = ((1.0 / d.dt).round() as usize).max(1);
    let mut p_fb = Panel::new("Feedback control signal (1 s mean)", "t [s]", "u_fb [V]");
    let mut p_ff = Panel::new("Feedforward control signal (1 s mean)", "t [s]", "u_ff [V]");
    for (run, color) in d.runs.iter().zip(colors.iter().cycle()) {
        p_t = p_t.series(&run.label, d.t, run.t_core, *color);
        p_zoom = p_zoom.series(&run.label, d.t_amb, run.t_core, *color);
        p_fb = p_fb.series(
            &run.label,
            d.t,
            analysis::moving_mean(run.u_fb, window),
            *color,
        );
        if let Some(u_ff) = run.u_ff {
            p_ff = p_ff.series(&run.label, d.t, analysis::moving_mean(u_ff, window), *color);
        }
    }
    Figure {
        title: "Ramp of T_amb 0 -> 80 degC over 800 s (model B)".into(),
        panels: vec![p_t, p_zoom, p_fb, p_ff],
        columns: 2,
        size: (1200, 850),
    }
}

/// One co-simulated ramp beside its monolithic run.
pub struct CosimCurves<'a> {
    /// Panel title, e.g. "no feedforward".
    pub title: String,
    pub t_mono: &'a [f64],
    pub core_mono: &'a [f64],
    pub t_cosim: &'a [f64],
    pub core_cosim: &'a [f64],
}

pub struct CosimData<'a> {
    /// The run with feedforward first, then the one without.
    pub runs: Vec<CosimCurves<'a>>,
    /// Communication step (s).
    pub step: f64,
    pub t_set: f64,
}

/// `cosim.png`: T of the co-simulation against the monolithic model, and their difference.
pub fn cosim<'a>(d: &CosimData<'a>) -> Figure<'a> {
    let mut panels = Vec::new();
    for run in &d.runs {
        panels.push(
            Panel::new(&run.title, "t [s]", "T [degC]")
                .series("monolithic model B", run.t_mono, run.core_mono, BLUE)
                .series(
                    &format!("FMUs + master, Gauss-Seidel, h = {} ms", d.step * 1e3),
                    run.t_cosim,
                    run.core_cosim,
                    ORANGE,
                )
                .hline(d.t_set, "T_set"),
        );
    }
    // The difference panel: co-simulation minus monolithic, on the common output grid.
    let mut diff_panel = Panel::new("Co-simulation minus monolithic", "t [s]", "dT [degC]");
    for (run, color) in d.runs.iter().zip([GREEN, BLUE]) {
        let n = run.core_cosim.len().min(run.core_mono.len());
        let diff: Vec<f64> = (0..n)
            .map(|i| run.core_cosim[i] - run.core_mono[i])
            .collect();
        diff_panel = diff_panel.series(&run.title, &run.t_cosim[..n], diff, color);
    }
    panels.push(diff_panel);
    Figure {
        title: "Ramp experiment: FMUs through the master against the monolithic model".into(),
        panels,
        columns: 1,
        size: (1100, 1100),
    }
}
