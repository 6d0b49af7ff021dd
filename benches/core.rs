//! Benchmarks of the core (docs/speed.md): scenario `models` with model A and with model B,
//! the 800 s `ramp` with the tuned K, and the exact engine alone (events per second).
//!
//! `cargo bench --bench core` (criterion). The paper's Matlab/HyEQ runs took 11.9 s for 1405
//! jumps (model A) and 2.2 s for 705 jumps (model B), about 3 ms per jump; criterion prints
//! the time per run, and `thermoreg reproduce` writes the cost per jump into summary.json.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use thermoreg::averaged::{self, UbarOptions};
use thermoreg::exact::ExactEngine;
use thermoreg::models::SolverOptions;
use thermoreg::scenarios::{self, RampRun};
use thermoreg::{PlantParams, RegulatorParams, SpikeModel};

fn scenario_models(c: &mut Criterion) {
    let p = RegulatorParams::default();
    let plant = PlantParams::default();
    let opts = SolverOptions::default();
    let mut g = c.benchmark_group("models");
    g.sample_size(20);
    for model in [SpikeModel::A, SpikeModel::B] {
        let mut pm = p;
        pm.feedforward = false;
        g.bench_function(BenchmarkId::new("20s", format!("{model:?}")), |b| {
            b.iter(|| {
                scenarios::closed_loop(
                    model,
                    &pm,
                    &plant,
                    scenarios::MODELS_T0,
                    &|_| scenarios::MODELS_T_AMB,
                    scenarios::MODELS_STOP,
                    1e-3,
                    &opts,
                    &mut |_| {},
                )
                .expect("scenario models runs")
            })
        });
    }
    g.finish();
}

fn scenario_ramp(c: &mut Criterion) {
    let p = RegulatorParams::default();
    let plant = PlantParams::default();
    let opts = SolverOptions::default();
    // K is tuned once, outside the timed loop, exactly as `thermoreg reproduce` does.
    let curve = averaged::ubar_curve(&p, &UbarOptions::default(), &mut |_, _| {}).expect("ubar");
    let k = averaged::tune(&curve, &p, &plant, 10.0)
        .expect("tune")
        .k_tuned;
    let mut g = c.benchmark_group("ramp");
    g.sample_size(10);
    for which in RampRun::ALL {
        g.bench_function(BenchmarkId::new("800s", which.key()), |b| {
            b.iter(|| {
                scenarios::ramp_run(which, k, &p, &plant, 0.1, &opts, &mut |_| {})
                    .expect("ramp runs")
            })
        });
    }
    g.finish();
}

fn exact_engine(c: &mut Criterion) {
    let mut g = c.benchmark_group("exact_engine");
    for (model, ff) in [
        (SpikeModel::B, true),
        (SpikeModel::B, false),
        (SpikeModel::A, true),
    ] {
        let p = RegulatorParams {
            feedforward: ff,
            k: 0.9,
            ..RegulatorParams::default()
        };
        // Events per 10 s at T = 40, T_amb = 25 degC (distinct rates: at T = T_amb neurons 1/3 and
        // 2/4 would fire at the same instants and half the events would cost no flow), counted
        // once so criterion reports events/s.
        let mut probe = ExactEngine::new(p, model).expect("valid");
        probe.advance(40.0, 25.0, 10.0).expect("advance");
        g.throughput(Throughput::Elements(probe.jumps()));
        g.bench_function(
            BenchmarkId::new("10s_one_call", format!("{model:?}_ff{ff}")),
            |b| {
                b.iter_batched(
                    || ExactEngine::new(p, model).expect("valid"),
                    |mut e| {
                        e.advance(40.0, 25.0, 10.0).expect("advance");
                        e
                    },
                    criterion::BatchSize::SmallInput,
                )
            },
        );
    }
    g.finish();
}

/// The FMU's pattern: one `advance_to` per 1 ms communication step, 1000 steps per iteration,
/// with T held (inputs unchanged between calls) and with T changing at every step as in the
/// closed loop (each call re-anchors the core neurons and recomputes their charge currents).
fn exact_engine_fmu_pattern(c: &mut Criterion) {
    let mut g = c.benchmark_group("exact_engine_1ms_steps");
    g.throughput(Throughput::Elements(1000));
    let p = RegulatorParams {
        feedforward: true,
        k: 0.9,
        ..RegulatorParams::default()
    };
    for model in [SpikeModel::B, SpikeModel::A] {
        for changing in [false, true] {
            let name = format!(
                "{model:?}_{}",
                if changing { "T_changing" } else { "T_held" }
            );
            g.bench_function(BenchmarkId::new("1000_steps", name), |b| {
                b.iter_batched(
                    || ExactEngine::new(p, model).expect("valid"),
                    |mut e| {
                        for k in 1..=1000u32 {
                            let t = f64::from(k) * 1e-3;
                            let t_core = if changing {
                                40.0 + 1e-4 * f64::from(k % 100)
                            } else {
                                40.0
                            };
                            e.advance_to(t_core, 25.0, t).expect("advance");
                        }
                        e
                    },
                    criterion::BatchSize::SmallInput,
                )
            });
        }
    }
    g.finish();
}

criterion_group!(
    benches,
    scenario_models,
    scenario_ramp,
    exact_engine,
    exact_engine_fmu_pattern
);
criterion_main!(benches);
