//! Every figure of `reproduce` and `paper` (models, ubar, ramp, cosim), built by the same
//! functions as in the binary from synthetic data shaped like the study's (a signal switching
//! at 100 Hz, a ramp, curves that coincide), is laid out and rendered, and its layout checked:
//! - no legend box covers a plotted data point or a drawn segment of its panel;
//! - every tick label, title and axis label lies inside the image and inside its panel, and
//!   the labels of one axis do not overlap;
//! - the PNG and the SVG are written.
//!
//! With THERMOREG_FIGURES_FROM=DIR (the --out of a `thermoreg paper` run) the figures are also
//! rebuilt from that run's CSVs and checked the same way.

use std::path::{Path, PathBuf};

use thermoreg_cli::figures::{self, CosimCurves, CosimData, ModelsData, RampCurves, RampData};
use thermoreg_cli::layout::{self, FigureLayout, Placement, Rect};
use thermoreg_cli::plot::{self, Figure};

/// What is wrong with a laid-out figure (empty if nothing).
fn violations(figure: &Figure, l: &FigureLayout) -> Vec<String> {
    let mut bad = Vec::new();
    let image = Rect::new(0.0, 0.0, f64::from(l.size.0), f64::from(l.size.1));
    if !l.title.rect.within(&image) {
        bad.push(format!("figure title {:?} outside the image", l.title.text));
    }
    for (panel, p) in figure.panels.iter().zip(&l.panels) {
        let name = &panel.title;
        for t in [&p.title, &p.x_desc, &p.y_desc] {
            if !t.rect.within(&image) || !t.rect.within(&p.outer) {
                bad.push(format!(
                    "{name}: label {:?} at {:?} outside",
                    t.text, t.rect
                ));
            }
        }
        for (axis, ticks) in [("x", &p.x.ticks), ("y", &p.y.ticks)] {
            if ticks.len() < 2 {
                bad.push(format!("{name}: {} {axis} ticks", ticks.len()));
            }
            for t in ticks.iter() {
                if !t.label.rect.within(&image) {
                    bad.push(format!(
                        "{name}: {axis} tick label {:?} at {:?} outside the image",
                        t.label.text, t.label.rect
                    ));
                } else if !t.label.rect.within(&p.outer) {
                    bad.push(format!(
                        "{name}: {axis} tick label {:?} outside its panel",
                        t.label.text
                    ));
                }
                if t.label.rect.intersects(&p.plot) {
                    bad.push(format!(
                        "{name}: {axis} tick label {:?} on the plot",
                        t.label.text
                    ));
                }
            }
            for w in ticks.windows(2) {
                if w[0].label.rect.intersects(&w[1].label.rect) {
                    bad.push(format!(
                        "{name}: {axis} tick labels {:?} and {:?} overlap",
                        w[0].label.text, w[1].label.text
                    ));
                }
            }
        }
        let Some(legend) = &p.legend else {
            if panel.series.len() + panel.hlines.len() > 1 {
                bad.push(format!("{name}: no legend"));
            }
            continue;
        };
        let b = legend.rect;
        if !b.within(&image) || !b.within(&p.outer) {
            bad.push(format!("{name}: legend {b:?} outside its panel"));
        }
        if legend.placement == Placement::Outside && b.intersects(&p.plot) {
            bad.push(format!("{name}: outside legend {b:?} on the plot area"));
        }
        for e in &legend.entries {
            if !e.text.rect.within(&b) {
                bad.push(format!("{name}: legend text {:?} sticks out", e.text.text));
            }
        }
        // The data points, mapped to pixels as the layout maps them.
        for s in &panel.series {
            let covered =
                s.x.iter()
                    .zip(s.y.iter())
                    .filter_map(|(x, y)| p.to_pixel(*x, *y))
                    .filter(|q| b.contains(*q))
                    .count();
            if covered > 0 {
                bad.push(format!(
                    "{name}: legend {b:?} covers {covered} points of {:?}",
                    s.label
                ));
            }
        }
        for (value, label) in &panel.hlines {
            if let Some((_, y)) = p.to_pixel(p.x.lo, *value) {
                if y >= b.y0 && y <= b.y1 {
                    bad.push(format!("{name}: legend covers the line {label:?}"));
                }
            }
        }
        // The segments drawn between them.
        for t in &p.traces {
            let hits = t
                .pieces
                .iter()
                .flat_map(|piece| piece.windows(2))
                .filter(|w| b.hit_by_segment(w[0], w[1]))
                .count();
            if hits > 0 {
                bad.push(format!("{name}: legend crossed by {hits} segments"));
            }
        }
    }
    bad
}

fn grid(t0: f64, t1: f64, dt: f64) -> Vec<f64> {
    let n = ((t1 - t0) / dt).round() as usize;
    (0..=n).map(|i| t0 + i as f64 * dt).collect()
}

/// A reproducible jitter in [-1, 1] (a hash of i).
fn jitter(i: usize, seed: u64) -> f64 {
    let mut z = (i as u64)
        .wrapping_add(seed)
        .wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z as f64 / u64::MAX as f64) * 2.0 - 1.0
}

struct Synthetic {
    t_models: Vec<f64>,
    models: Vec<Vec<f64>>,
    t_ubar: Vec<f64>,
    u_mean: Vec<f64>,
    t_ramp: Vec<f64>,
    t_amb: Vec<f64>,
    ramp: Vec<Vec<f64>>,
    cosim: Vec<Vec<f64>>,
}

fn synthetic() -> Synthetic {
    let t_models = grid(0.0, 20.0, 1e-3);
    let col = |f: &dyn Fn(usize, f64) -> f64| -> Vec<f64> {
        t_models.iter().enumerate().map(|(i, t)| f(i, *t)).collect()
    };
    let core = |offset: f64| {
        col(&move |_, t| 22.5 + 2.5 * (-3.0 * t).exp() - 0.3 * t * (-t).exp() + offset)
    };
    // u: a 100 Hz switching between -0.4 and -0.13, spikes up to 0.05 now and then.
    let u = |seed: u64| {
        col(&move |i, t| {
            let phase = (t * 100.0).fract();
            let base = if phase < 0.5 { -0.4 } else { -0.13 };
            if jitter(i, seed) > 0.995 {
                0.05
            } else {
                base + 0.02 * jitter(i, seed + 1)
            }
        })
    };
    let rate =
        |level: f64| col(&move |_, t| level * (1.0 - (-20.0 * t).exp()) + 1.5 * (-3.0 * t).exp());
    let models = vec![
        core(0.01),
        core(0.0),
        u(1),
        u(2),
        rate(31.2),
        rate(31.2),
        rate(59.3),
        rate(59.7),
    ];
    let t_ubar = grid(0.0, 80.0, 1.0);
    let u_mean = t_ubar
        .iter()
        .map(|t| 0.48 * ((t - 39.8) / 35.0).tanh() + 0.02)
        .collect();
    let t_ramp = grid(0.0, 800.0, 0.01);
    let t_amb: Vec<f64> = t_ramp.iter().map(|t| t / 10.0).collect();
    let ramp_col = |f: &dyn Fn(usize, f64) -> f64| -> Vec<f64> {
        t_ramp.iter().enumerate().map(|(i, t)| f(i, *t)).collect()
    };
    let t_tuned = |i: usize, t: f64| {
        40.0 - 12.0 * (-t / 150.0).exp() + 0.01 * (t - 400.0).max(0.0) + 0.3 * jitter(i, 7)
    };
    // Runs: no feedforward, K paper, K tuned; the two u_ff coincide (as in the study).
    let u_ff = ramp_col(&|i, t| -0.45 + 0.0012 * t + 0.05 * jitter(i, 9));
    let ramp = vec![
        ramp_col(&|_, t| 3.0 + 0.09 * t),
        ramp_col(&|i, t| -0.42 + 0.0011 * t + 0.2 * jitter(i, 3)),
        ramp_col(&|_, t| 7.0 + 0.08 * t),
        ramp_col(&|i, t| -0.38 + 0.001 * t + 0.2 * jitter(i, 4)),
        u_ff.clone(),
        ramp_col(&t_tuned),
        ramp_col(&|i, t| -0.2 + 0.0003 * t + 0.3 * jitter(i, 5)),
        u_ff,
    ];
    // Co-simulation: with feedforward it differs from the monolithic run by noise, without
    // it coincides.
    let cosim = vec![
        ramp_col(&t_tuned),
        ramp_col(&|i, t| t_tuned(i, t) + 1.5 * (t / 15.0).sin()),
        ramp_col(&|_, t| 3.0 + 0.09 * t),
        ramp_col(&|_, t| 3.0 + 0.09 * t),
    ];
    Synthetic {
        t_models,
        models,
        t_ubar,
        u_mean,
        t_ramp,
        t_amb,
        ramp,
        cosim,
    }
}

fn all_figures(d: &Synthetic) -> Vec<(&'static str, Figure<'_>)> {
    let m = &d.models;
    let r = &d.ramp;
    let c = &d.cosim;
    vec![
        ("ubar", figures::ubar(&d.t_ubar, &d.u_mean, 39.84)),
        (
            "models",
            figures::models(&ModelsData {
                t: &d.t_models,
                t_core: [&m[0], &m[1]],
                u: [&m[2], &m[3]],
                f1: [&m[4], &m[5]],
                f2: [&m[6], &m[7]],
                tau_lp: 0.427,
            }),
        ),
        (
            "ramp",
            figures::ramp(&RampData {
                t: &d.t_ramp,
                t_amb: &d.t_amb,
                runs: vec![
                    RampCurves {
                        label: "no feedforward".into(),
                        t_core: &r[0],
                        u_fb: &r[1],
                        u_ff: None,
                    },
                    RampCurves {
                        label: "K = 0.9 (paper)".into(),
                        t_core: &r[2],
                        u_fb: &r[3],
                        u_ff: Some(&r[4]),
                    },
                    RampCurves {
                        label: "K = 6.136 (tuned)".into(),
                        t_core: &r[5],
                        u_fb: &r[6],
                        u_ff: Some(&r[7]),
                    },
                ],
                t_set: 39.84,
                dt: 0.01,
            }),
        ),
        (
            "cosim",
            figures::cosim(&CosimData {
                runs: vec![
                    CosimCurves {
                        title: "with feedforward, K = 6.136".into(),
                        t_mono: &d.t_ramp,
                        core_mono: &c[0],
                        t_cosim: &d.t_ramp,
                        core_cosim: &c[1],
                    },
                    CosimCurves {
                        title: "no feedforward".into(),
                        t_mono: &d.t_ramp,
                        core_mono: &c[2],
                        t_cosim: &d.t_ramp,
                        core_cosim: &c[3],
                    },
                ],
                step: 1e-3,
                t_set: 39.84,
            }),
        ),
    ]
}

fn out_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn check_and_render(figs: &[(&str, Figure)], dir: &Path) {
    let mut bad = Vec::new();
    for (name, fig) in figs {
        let l = layout::layout(fig);
        bad.extend(
            violations(fig, &l)
                .into_iter()
                .map(|v| format!("{name}: {v}")),
        );
        plot::save(dir, name, fig).unwrap();
        let svg = std::fs::read_to_string(dir.join(format!("{name}.svg"))).unwrap();
        assert!(
            svg.contains("<svg")
                && svg.contains(
                    &fig.title
                        .replace('&', "&amp;")
                        .replace('<', "&lt;")
                        .replace('>', "&gt;")
                ),
            "{name}.svg"
        );
        assert!(
            std::fs::metadata(dir.join(format!("{name}.png")))
                .unwrap()
                .len()
                > 10_000
        );
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn every_figure_keeps_legends_off_the_data_and_tick_labels_in_the_image() {
    let d = synthetic();
    check_and_render(&all_figures(&d), &out_dir("figures-synthetic"));
}

/// The checks catch what the old layout did: a legend at the middle right over the data
/// (plotters' default), the last x tick label centred on the image's right edge.
#[test]
fn the_checks_catch_the_old_layout() {
    let d = synthetic();
    let figs = all_figures(&d);
    let (_, models) = &figs[1];
    let mut l = layout::layout(models);
    assert!(violations(models, &l).is_empty());
    let p = &mut l.panels[1];
    let legend = p.legend.as_mut().unwrap();
    let (w, h) = (legend.rect.w(), legend.rect.h());
    let yc = (p.plot.y0 + p.plot.y1) / 2.0;
    legend.rect = Rect::new(
        p.plot.x1 - 10.0 - w,
        yc - h / 2.0,
        p.plot.x1 - 10.0,
        yc + h / 2.0,
    );
    let last = p.x.ticks.last_mut().unwrap();
    let lw = last.label.rect.w();
    let right = f64::from(l.size.0);
    last.label.rect.x0 = right - lw / 2.0;
    last.label.rect.x1 = right + lw / 2.0;
    let bad = violations(models, &l);
    assert!(bad.iter().any(|v| v.contains("covers")), "{bad:?}");
    assert!(
        bad.iter().any(|v| v.contains("outside the image")),
        "{bad:?}"
    );
}

#[test]
fn tick_labels_carry_the_fewest_decimals_that_tell_them_apart() {
    let labels = |v: &[f64]| layout::format_ticks(v);
    assert_eq!(
        labels(&layout::tick_values(0.0, 800.0, 100.0)),
        ["0", "100", "200", "300", "400", "500", "600", "700", "800"]
    );
    assert_eq!(labels(&[0.0, 2.5, 5.0]), ["0.0", "2.5", "5.0"]);
    assert_eq!(
        labels(&layout::tick_values(-0.1, 0.1, 0.05)),
        ["\u{2212}0.10", "\u{2212}0.05", "0.00", "0.05", "0.10"]
    );
    assert_eq!(labels(&layout::tick_values(-0.45, 0.45, 0.1))[4], "0.0");
    assert_eq!(labels(&layout::tick_values(30.0, 50.0, 2.0))[0], "30");
}

/// A dashed curve is drawn where one lies under another: the two u_ff of the ramp, the
/// monolithic and co-simulated T without feedforward.
#[test]
fn a_curve_hidden_under_another_is_drawn_dashed_and_said_to_coincide() {
    let d = synthetic();
    let figs = all_figures(&d);
    let dashed = |fig: &Figure, panel: usize| {
        let l = layout::layout(fig);
        let legend = l.panels[panel].legend.clone().unwrap();
        legend
            .entries
            .iter()
            .filter(|e| e.style == layout::LineStyle::Dashed)
            .map(|e| e.text.text.clone())
            .collect::<Vec<_>>()
    };
    assert_eq!(
        dashed(&figs[2].1, 3),
        ["K = 0.9 (paper), dashed: coincides"]
    );
    assert_eq!(
        dashed(&figs[3].1, 1),
        ["monolithic model B, dashed: coincides"]
    );
    assert!(dashed(&figs[3].1, 0).is_empty());
}

/// The columns of a CSV written by `thermoreg`, by header name.
fn read_csv(path: &Path) -> std::collections::HashMap<String, Vec<f64>> {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let names: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let mut cols = vec![Vec::new(); names.len()];
    for rec in r.records() {
        for (c, v) in cols.iter_mut().zip(rec.unwrap().iter()) {
            c.push(v.parse::<f64>().unwrap_or(f64::NAN));
        }
    }
    names.into_iter().zip(cols).collect()
}

/// The figures rebuilt from the CSVs of a `thermoreg paper --out DIR` run, checked like the
/// synthetic ones: `THERMOREG_FIGURES_FROM=DIR cargo test --release -p thermoreg-cli --test
/// figures`. Without the variable this test checks nothing.
#[test]
fn the_figures_of_a_paper_run_pass_the_same_checks() {
    let Some(dir) = std::env::var_os("THERMOREG_FIGURES_FROM").map(PathBuf::from) else {
        return;
    };
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let t_set = summary["t_set_c"].as_f64().unwrap();
    let k = |run: &str| summary["ramp"][run]["k"].as_f64().unwrap();
    let ubar = read_csv(&dir.join("ubar.csv"));
    let m = read_csv(&dir.join("models.csv"));
    let r = read_csv(&dir.join("ramp.csv"));
    let c = [
        read_csv(&dir.join("cosim_k_tuned.csv")),
        read_csv(&dir.join("cosim_no_ff.csv")),
    ];
    let ramp_run = |key: &str, label: String, ff: bool| RampCurves {
        label,
        t_core: &r[&format!("T_{key}")],
        u_fb: &r[&format!("u_fb_{key}")],
        u_ff: ff.then(|| r[&format!("u_ff_{key}")].as_slice()),
    };
    let cosim_run = |i: usize, key: &str, title: String| CosimCurves {
        title,
        t_mono: &r["t"],
        core_mono: &r[&format!("T_{key}")],
        t_cosim: &c[i]["time"],
        core_cosim: &c[i]["plant.T"],
    };
    let figs = vec![
        ("ubar", figures::ubar(&ubar["T"], &ubar["u_mean"], t_set)),
        (
            "models",
            figures::models(&ModelsData {
                t: &m["t"],
                t_core: [&m["T_A"], &m["T_B"]],
                u: [&m["u_A"], &m["u_B"]],
                f1: [&m["f1_A"], &m["f1_B"]],
                f2: [&m["f2_A"], &m["f2_B"]],
                tau_lp: {
                    let p = thermoreg::RegulatorParams::default();
                    p.c_lp / (1.0 / p.r9() + 1.0 / p.r10())
                },
            }),
        ),
        (
            "ramp",
            figures::ramp(&RampData {
                t: &r["t"],
                t_amb: &r["T_amb"],
                runs: vec![
                    ramp_run("no_ff", "no feedforward".into(), false),
                    ramp_run("k_paper", format!("K = {} (paper)", k("k_paper")), true),
                    ramp_run("k_tuned", format!("K = {:.3} (tuned)", k("k_tuned")), true),
                ],
                t_set,
                dt: r["t"][1] - r["t"][0],
            }),
        ),
        (
            "cosim",
            figures::cosim(&CosimData {
                runs: vec![
                    cosim_run(
                        0,
                        "k_tuned",
                        format!("with feedforward, K = {:.3}", k("k_tuned")),
                    ),
                    cosim_run(1, "no_ff", "no feedforward".into()),
                ],
                step: 1e-3,
                t_set,
            }),
        ),
    ];
    check_and_render(&figs, &out_dir("figures-paper-run"));
}

/// A panel filled with data in every corner, whose legend is too tall for headroom, gets the
/// legend outside, right of the plot area, and still passes the checks.
#[test]
fn a_legend_with_no_room_inside_goes_outside() {
    let t = grid(0.0, 10.0, 1e-3);
    let noise: Vec<Vec<f64>> = (0..8)
        .map(|k| (0..t.len()).map(|i| jitter(i, k)).collect())
        .collect();
    let mut panel = plot::Panel::new("Noise", "t [s]", "y [1]");
    for (k, y) in noise.iter().enumerate() {
        panel = panel.series(&format!("noise {k}"), &t, y, plot::BLUE);
    }
    let fig = Figure {
        title: "Legend outside".into(),
        panels: vec![panel],
        columns: 1,
        size: (700, 300),
    };
    let l = layout::layout(&fig);
    assert_eq!(
        l.panels[0].legend.as_ref().unwrap().placement,
        Placement::Outside
    );
    check_and_render(&[("outside", fig)], &out_dir("figures-outside"));
}
