//! Benchmarks of the core library (issue 2, "Speed"): `cargo bench --bench core`.
//!
//! Each group is one function below; add further groups (scenario `models` with A and B, the
//! 800 s `ramp`) beside `exact_engine` and list them in `criterion_group!`.

use criterion::{black_box, criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use thermoreg::exact::ExactEngine;
use thermoreg::{RegulatorParams, SpikeModel};

/// The exact engine alone (target: above 10 million events per second). T = 40 degC,
/// T_amb = 25 degC, feedforward on: four neurons at 40..45 Hz that never fire at the same
/// instant. Throughput is in jumps (model B: spikes; model A: switch toggles, 4 per spike).
fn exact_engine(c: &mut Criterion) {
    const T_CORE: f64 = 40.0;
    const T_AMB: f64 = 25.0;
    let p = RegulatorParams {
        feedforward: true,
        k: 0.9,
        ..Default::default()
    };
    let mut group = c.benchmark_group("exact_engine");
    for model in [SpikeModel::B, SpikeModel::A] {
        let Ok(engine) = ExactEngine::new(p, model) else {
            panic!("default parameters are valid")
        };
        // One long advance: the event loop itself.
        let span = 200.0;
        let mut probe = engine.clone();
        let Ok(jumps) = probe.advance(T_CORE, T_AMB, span) else {
            panic!("valid inputs")
        };
        group.throughput(Throughput::Elements(jumps));
        group.bench_function(format!("{model:?}/one advance of {span} s"), |b| {
            b.iter_batched_ref(
                || engine.clone(),
                |e| e.advance(black_box(T_CORE), black_box(T_AMB), span),
                BatchSize::SmallInput,
            )
        });
        // The FMU's pattern: one advance per 1 ms communication step.
        let steps = 10_000u32;
        let mut probe = engine.clone();
        for k in 1..=steps {
            let _ = probe.advance_to(T_CORE, T_AMB, f64::from(k) * 1e-3);
        }
        group.throughput(Throughput::Elements(probe.jumps()));
        group.bench_function(format!("{model:?}/{steps} advances of 1 ms"), |b| {
            b.iter_batched_ref(
                || engine.clone(),
                |e| {
                    for k in 1..=steps {
                        let _ = e.advance_to(black_box(T_CORE), T_AMB, f64::from(k) * 1e-3);
                    }
                },
                BatchSize::SmallInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, exact_engine);
criterion_main!(benches);
