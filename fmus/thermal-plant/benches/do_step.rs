//! Cost of one `fmi2DoStep` of 1 ms at T = T_set (39.83 degC), called through the exported C
//! function with every check the glue makes. Target: under 50 ns per step.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use fmi2_export::fmi2::{fmi2Status, fmi2True};
use fmi2_export::testing::{Recorder, Slave};
use fmi2_export::{description, fmu_api};
use thermal_plant::fmi2_functions::fmi2DoStep;
use thermal_plant::{vr, ThermalPlant};

fn bench(c: &mut Criterion) {
    let api = fmu_api!(thermal_plant);
    let rec = Recorder::new();
    let guid = description::guid::<ThermalPlant>().expect("guid");
    let s = Slave::instantiate(&api, "bench", &guid, &rec, false).expect("instantiate");
    assert_eq!(s.set_real(vr::T_START, 39.83), fmi2Status::fmi2OK);
    assert_eq!(s.init(0.0), fmi2Status::fmi2OK);
    // Equilibrium input at T_set: alpha (T_amb - T) = gain V_out.
    assert_eq!(s.set_real(vr::T_AMB, 20.0), fmi2Status::fmi2OK);
    assert_eq!(s.set_real(vr::V_OUT, -19.83), fmi2Status::fmi2OK);
    let h = 1e-3;
    let mut k: u64 = 0;
    c.bench_function("ThermalPlant fmi2DoStep 1 ms", |b| {
        b.iter(|| {
            let t = k as f64 * h;
            k += 1;
            unsafe { fmi2DoStep(black_box(s.c), t, h, fmi2True) }
        })
    });
    let t = s.get_real(vr::T).expect("T");
    assert!((t - 39.83).abs() < 1e-9, "stayed at equilibrium: {t}");
}

criterion_group!(benches, bench);
criterion_main!(benches);
