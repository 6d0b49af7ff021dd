//! DESIGN.md 3.9: with the inputs held, the regulator's outputs and spike counters
//! at t = 10 s are the same whether reached in steps of 1e-4, 1e-3 or 0.1 s or in one step of
//! 10 s, and equal those of the core exact engine run alone.
//!
//! Tolerance 1e-9 (relative to max(1, |value|)): spike instants are computed from per-phase
//! anchors, so they are bit-identical for any cut; only the buffers and the low-pass filter
//! carry rounding across step boundaries, and their flow contracts, so 1e5 steps add at most
//! ~1e5 ulps (~1e-11 at these magnitudes).

use fmi2_export::fmi2::fmi2Status::fmi2OK;
use fmi2_export::testing::{Recorder, Slave};
use fmi2_export::{description, fmu_api};
use spiking_regulator::{vr, MODEL_A, MODEL_B};
use thermoreg::exact::ExactEngine;
use thermoreg::{RegulatorParams, SpikeModel};

const T_CORE: f64 = 39.83;
const T_AMB: f64 = 12.0;

/// (Real outputs, spike counters) at t = 10 s through the FMU with steps of `h`.
fn fmu_run(model: i32, feedforward: bool, h: f64) -> (Vec<f64>, Vec<i32>) {
    let api = fmu_api!(spiking_regulator);
    let rec = Recorder::new();
    let guid = description::guid::<spiking_regulator::SpikingRegulator>().expect("guid");
    let s = Slave::instantiate(&api, "inv", &guid, &rec, false).expect("instantiate");
    assert_eq!(s.set_integer(vr::MODEL, model), fmi2OK);
    assert_eq!(s.set_boolean(vr::FEEDFORWARD, feedforward), fmi2OK);
    assert_eq!(s.set_real(vr::K, 0.9), fmi2OK);
    assert_eq!(s.init(0.0), fmi2OK);
    assert_eq!(s.set_real(vr::T_CORE, T_CORE), fmi2OK);
    assert_eq!(s.set_real(vr::T_AMB, T_AMB), fmi2OK);
    let n = (10.0 / h).round() as usize;
    for k in 0..n {
        assert_eq!(s.do_step(k as f64 * h, h), fmi2OK, "{:?}", rec.take());
    }
    let reals: Vec<u32> = [
        vr::V_OUT,
        vr::U,
        vr::U_FB,
        vr::U_FF,
        vr::V_FB,
        vr::V_FF,
        vr::V_LP,
    ]
    .into_iter()
    .chain((0..4).map(|i| vr::V1 + i))
    .chain((0..4).map(|i| vr::F1 + i))
    .collect();
    let ints: Vec<u32> = (0..4).map(|i| vr::SPIKES1 + i).collect();
    (
        s.get_reals(&reals).expect("reals"),
        s.get_integers(&ints).expect("ints"),
    )
}

/// The same quantities from the core engine alone, one advance to t = 10 s.
fn engine_run(model: SpikeModel, feedforward: bool) -> (Vec<f64>, Vec<i32>) {
    let params = RegulatorParams {
        feedforward,
        k: 0.9,
        ..RegulatorParams::default()
    };
    let mut e = ExactEngine::new(params, model).expect("engine");
    e.advance_to(T_CORE, T_AMB, 10.0).expect("advance");
    let o = e.outputs();
    let st = e.state();
    let mut reals = vec![o.v_out, o.u, o.u_fb, o.u_ff, st.v_fb, st.v_ff, st.v_lp];
    reals.extend(st.v);
    reals.extend((0..4).map(|i| e.stats().frequency(i)));
    let ints = e.stats().count.iter().map(|&c| c as i32).collect();
    (reals, ints)
}

fn check(model: i32, spike_model: SpikeModel, feedforward: bool) {
    let (ref_reals, ref_ints) = engine_run(spike_model, feedforward);
    assert!(
        ref_ints[0] > 100 && ref_ints[1] > 100,
        "near T_set both core neurons spike: {ref_ints:?}"
    );
    if feedforward {
        assert!(
            ref_ints[2] > 0 || ref_ints[3] > 0,
            "the ambient neurons spike: {ref_ints:?}"
        );
    }
    for h in [1e-4, 1e-3, 0.1, 10.0] {
        let (reals, ints) = fmu_run(model, feedforward, h);
        assert_eq!(ints, ref_ints, "spike counters, h = {h}");
        for (k, (a, b)) in reals.iter().zip(&ref_reals).enumerate() {
            assert!(
                (a - b).abs() <= 1e-9 * b.abs().max(1.0),
                "output {k}, h = {h}: {a} vs engine {b}"
            );
        }
    }
}

#[test]
fn model_b_without_feedforward() {
    check(MODEL_B, SpikeModel::B, false);
}

#[test]
fn model_b_with_feedforward() {
    check(MODEL_B, SpikeModel::B, true);
}

#[test]
fn model_a_without_feedforward() {
    check(MODEL_A, SpikeModel::A, false);
}

#[test]
fn model_a_with_feedforward() {
    check(MODEL_A, SpikeModel::A, true);
}
