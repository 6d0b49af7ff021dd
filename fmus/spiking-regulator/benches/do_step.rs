//! Cost of one `fmi2DoStep` of 1 ms at T = T_set (39.83 degC, both core neurons spiking at
//! about 43 Hz), called through the exported C function with every check the glue makes.
//! Target: under 200 ns per step.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use fmi2_export::fmi2::{fmi2Status, fmi2True};
use fmi2_export::testing::{Recorder, Slave};
use fmi2_export::{description, fmu_api};
use spiking_regulator::fmi2_functions::fmi2DoStep;
use spiking_regulator::{vr, SpikingRegulator, MODEL_A, MODEL_B};

fn bench(c: &mut Criterion) {
    let api = fmu_api!(spiking_regulator);
    let rec = Recorder::new();
    let guid = description::guid::<SpikingRegulator>().expect("guid");
    for (name, model, feedforward) in [
        (
            "SpikingRegulator fmi2DoStep 1 ms, model B, feedback only",
            MODEL_B,
            false,
        ),
        (
            "SpikingRegulator fmi2DoStep 1 ms, model B, feedforward",
            MODEL_B,
            true,
        ),
        (
            "SpikingRegulator fmi2DoStep 1 ms, model A, feedback only",
            MODEL_A,
            false,
        ),
    ] {
        let s = Slave::instantiate(&api, "bench", &guid, &rec, false).expect("instantiate");
        assert_eq!(s.set_integer(vr::MODEL, model), fmi2Status::fmi2OK);
        assert_eq!(
            s.set_boolean(vr::FEEDFORWARD, feedforward),
            fmi2Status::fmi2OK
        );
        assert_eq!(s.init(0.0), fmi2Status::fmi2OK);
        assert_eq!(s.set_real(vr::T_CORE, 39.83), fmi2Status::fmi2OK);
        assert_eq!(s.set_real(vr::T_AMB, 20.0), fmi2Status::fmi2OK);
        let h = 1e-3;
        let mut k: u64 = 0;
        c.bench_function(name, |b| {
            b.iter(|| {
                // t_k = k h, as a master without drift computes it.
                let t = k as f64 * h;
                k += 1;
                let status = unsafe { fmi2DoStep(black_box(s.c), t, h, fmi2True) };
                debug_assert_eq!(status, fmi2Status::fmi2OK);
                status
            })
        });
        let spikes = s
            .get_integers(&[vr::SPIKES1, vr::SPIKES1 + 1])
            .expect("spikes");
        println!(
            "  ({k} steps = {:.1} s simulated, spikes1/2 = {spikes:?})",
            k as f64 * h
        );
        assert_eq!(s.get_real(vr::V_OUT).map(f64::is_finite), Ok(true));
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
