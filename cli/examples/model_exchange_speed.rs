//! The 800 s ramp of `systems/thermoregulator.ssd` (model B, K tuned) three ways, in one
//! run, for docs/speed.md ("Model Exchange") and docs/coupling.md:
//! 1. through the three FMUs' Model Exchange interface (`cosim::model_exchange`, DOPRI5 with
//!    event location, the monolithic models' tolerances);
//! 2. the monolithic model B (`thermoreg::scenarios::closed_loop`: the same integrator, no FMI);
//! 3. the Co-Simulation master, Jacobi at 1 ms.
//!
//! Each prints its wall time (best of `--runs`, default 3), its steps, the largest
//! |T - T_mono| on the 0.1 s grid, and the coupling study's `d50`: the largest difference of
//! the sixteen 50 s means of T from the monolithic ones (docs/coupling.md).
//!
//! cargo run --release -p thermoreg-cli --example model_exchange_speed [-- --runs N --stop S
//! --nominals 0]
//! (the FMUs of `cargo run --release -p fmu-build`, from $THERMOREG_FMU_DIR or target/fmu)

use std::path::{Path, PathBuf};
use std::time::Instant;

use cosim::{model_exchange, Algorithm, MemoryObserver, ModelExchangeOptions, Options};
use thermoreg::models::SolverOptions;
use thermoreg::scenarios::{closed_loop, ramp_t_amb, RAMP_T0};
use thermoreg::{PlantParams, RegulatorParams, SpikeModel};

fn arg(name: &str, default: f64) -> f64 {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map_or(default, |v| v.parse().expect("a number"))
}

/// The sixteen 50 s means of T.
fn means_50(times: &[f64], t: &[f64]) -> Vec<f64> {
    (0..16)
        .map(|k| {
            let (a, b) = (50.0 * k as f64, 50.0 * (k + 1) as f64);
            let v: Vec<f64> = times
                .iter()
                .zip(t)
                .filter(|(s, _)| **s >= a && **s < b)
                .map(|(_, t)| *t)
                .collect();
            v.iter().sum::<f64>() / v.len().max(1) as f64
        })
        .collect()
}

fn main() {
    let runs = arg("--runs", 3.0) as usize;
    let stop = arg("--stop", 800.0);
    // `--nominals 0`: every state gets atol, as in the monolithic model (docs/coupling.md).
    let nominals = arg("--nominals", 1.0) != 0.0;
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let fmu_dir = std::env::var_os("THERMOREG_FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target/fmu"));
    let system = cosim::loading::load_system(
        &root.join("systems/thermoregulator.ssd"),
        Some(&fmu_dir),
        &[],
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let k = {
        let ssd = std::fs::read_to_string(root.join("systems/thermoregulator.ssd")).unwrap();
        const KEY: &str = r#"<ssv:Parameter name="K"><ssv:Real value=""#;
        let at = ssd.find(KEY).unwrap() + KEY.len();
        ssd[at..at + ssd[at..].find('"').unwrap()]
            .parse::<f64>()
            .unwrap()
    };
    let options = |step: f64| Options {
        start: 0.0,
        stop,
        step,
        algorithm: Algorithm::Jacobi,
        output_interval: Some(0.1),
        variables: vec!["plant.T".into()],
        fmu_logging: false,
    };
    let best = |f: &mut dyn FnMut() -> (f64, u64, Vec<f64>, Vec<f64>)| {
        let mut out = f();
        for _ in 1..runs {
            let next = f();
            if next.0 < out.0 {
                out = next;
            }
        }
        out
    };
    let (me_s, me_steps, times, me_t) = best(&mut || {
        let mut memory = MemoryObserver::default();
        let start = Instant::now();
        let summary = model_exchange::simulate(
            &system,
            None,
            options(0.1),
            ModelExchangeOptions {
                nominals,
                ..ModelExchangeOptions::default()
            },
            &mut memory,
        )
        .unwrap();
        let wall = start.elapsed().as_secs_f64();
        (
            wall,
            summary.steps,
            memory.times.clone(),
            memory.column("plant.T").unwrap(),
        )
    });
    let reg = RegulatorParams {
        k,
        feedforward: true,
        ..RegulatorParams::default()
    };
    let (mono_s, mono_steps, _, mono_t) = best(&mut || {
        let start = Instant::now();
        let run = closed_loop(
            SpikeModel::B,
            &reg,
            &PlantParams::default(),
            RAMP_T0,
            &ramp_t_amb,
            stop,
            0.1,
            &SolverOptions::default(),
            &mut |_| {},
        )
        .unwrap();
        let wall = start.elapsed().as_secs_f64();
        let t = run.samples.iter().map(|s| s.t_core).collect();
        (wall, run.stats.accepted_steps, Vec::new(), t)
    });
    let (cs_s, cs_steps, _, cs_t) = best(&mut || {
        let mut memory = MemoryObserver::default();
        let start = Instant::now();
        let summary = cosim::simulate(&system, None, options(1e-3), &mut memory).unwrap();
        let wall = start.elapsed().as_secs_f64();
        (
            wall,
            summary.steps,
            Vec::new(),
            memory.column("plant.T").unwrap(),
        )
    });
    assert_eq!(me_t.len(), mono_t.len());
    assert_eq!(cs_t.len(), mono_t.len());
    let worst = |t: &[f64]| {
        t.iter()
            .zip(&mono_t)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    let mono_means = means_50(&times, &mono_t);
    let d50 = |t: &[f64]| {
        means_50(&times, t)
            .iter()
            .zip(&mono_means)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    println!("{stop} s ramp, model B, K = {k} (best of {runs} runs)");
    println!("| run | wall time | steps | max abs(T - T_mono) (degC) | d50 (degC) |");
    println!("|---|---:|---:|---:|---:|");
    println!("| monolithic model B (no FMI) | {mono_s:.3} s | {mono_steps} | 0 | 0 |");
    println!(
        "| Model Exchange, 3 FMUs | {me_s:.3} s | {me_steps} | {:.2e} | {:.2e} |",
        worst(&me_t),
        d50(&me_t)
    );
    println!(
        "| Co-Simulation, Jacobi 1 ms | {cs_s:.3} s | {cs_steps} | {:.2e} | {:.2e} |",
        worst(&cs_t),
        d50(&cs_t)
    );
}
