//! The exact engine against the paper's closed forms: spike periods (models A and B), the
//! never-ending discharge, absent ambient neurons, event order, re-anchoring on an input
//! change, refused inputs, and serde round trips.

// The neuron index i of the paper indexes several per-neuron arrays at once.
#![allow(clippy::needless_range_loop)]

use thermoreg::circuit::{self, buffer, neuron};
use thermoreg::exact::{EngineError, ExactEngine, NeuronMode};
use thermoreg::state::RegulatorState;
use thermoreg::{RegulatorParams, SpikeModel};

fn params(feedforward: bool) -> RegulatorParams {
    RegulatorParams {
        feedforward,
        k: if feedforward { 0.9 } else { 0.0 },
        ..Default::default()
    }
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// Model B: a neuron charges linearly from V_off to V_on and resets, so its period is
/// `(V_on - V_off) C / I_FET` (paper eq. neuron with S_out = 0); the first spike of a neuron
/// started at V_off comes one period after the start.
#[test]
fn model_b_period_is_the_charge_time() {
    let p = params(true);
    for (t_core, t_amb) in [
        (0.0, 80.0),
        (20.0, 20.0),
        (39.84, 25.0),
        (60.0, 5.0),
        (80.0, 0.0),
    ] {
        let mut e = ExactEngine::new(p, SpikeModel::B).unwrap();
        e.advance(t_core, t_amb, 2.0).unwrap();
        let i_fet = circuit::charge_currents(&p, t_core, t_amb);
        for i in 0..4 {
            let period = (p.v_on - p.v_off) * p.c[i] / i_fet[i];
            let s = e.stats();
            assert!(
                rel(s.last_interval[i].unwrap(), period) < 1e-9,
                "neuron {i} at T={t_core}"
            );
            let n = (2.0 / period).floor() as u64;
            assert_eq!(s.count[i], n, "neuron {i} at T={t_core}");
            assert!(rel(s.last_spike[i].unwrap(), n as f64 * period) < 1e-9);
            assert!(rel(s.frequency(i), 1.0 / period) < 1e-9);
        }
        // Model B: one jump per spike.
        assert_eq!(e.jumps(), e.stats().count.iter().sum::<u64>());
    }
}

/// Model A: the charge time plus the closed-form discharge from V_on to V_off through R5
/// against the MOSFET current, `R5 C ln((V_on - I R5)/(V_off - I R5))`.
#[test]
fn model_a_period_adds_the_discharge_time() {
    let p = params(true);
    for (t_core, t_amb) in [(0.0, 80.0), (38.0, 25.0), (80.0, 0.0)] {
        let mut e = ExactEngine::new(p, SpikeModel::A).unwrap();
        e.advance(t_core, t_amb, 2.0).unwrap();
        let i_fet = circuit::charge_currents(&p, t_core, t_amb);
        let mut jumps = 0;
        for i in 0..4 {
            let charge = (p.v_on - p.v_off) * p.c[i] / i_fet[i];
            let v_inf = i_fet[i] * p.r5();
            let discharge = p.r5() * p.c[i] * ((p.v_on - v_inf) / (p.v_off - v_inf)).ln();
            assert!(rel(neuron::discharge_time_a(&p, i, i_fet[i]), discharge) < 1e-14);
            let period = charge + discharge;
            let s = e.stats();
            assert!(
                rel(s.last_interval[i].unwrap(), period) < 1e-9,
                "neuron {i}"
            );
            // The spike instant is when V_i reaches V_on: the k-th at charge + (k-1) period.
            let n = s.count[i];
            assert!(rel(s.last_spike[i].unwrap(), charge + (n - 1) as f64 * period) < 1e-9);
            // Four toggles per spike, two if the last discharge is still running.
            let st = e.state();
            assert_eq!(st.s_out[i], st.s_b[i]);
            jumps += 4 * n - if st.s_out[i] { 2 } else { 0 };
        }
        assert_eq!(e.jumps(), jumps);
    }
}

/// With `I_FET R5 >= V_off` the discharge of model A never reaches V_off: the neuron stays
/// on, relaxing to `V_inf = I_FET R5`, and the engine must not hang or invent events.
#[test]
fn model_a_discharge_that_never_ends() {
    let mut p = params(false);
    *p.r_mut(5) = 2e5;
    let i_fet = circuit::charge_currents(&p, 40.0, 20.0);
    assert!(i_fet[0] * p.r5() > p.v_off && i_fet[0] * p.r5() < p.v_on);
    assert!(neuron::discharge_time_a(&p, 0, i_fet[0]).is_infinite());
    let mut e = ExactEngine::new(p, SpikeModel::A).unwrap();
    let jumps = e.advance(40.0, 20.0, 10.0).unwrap();
    assert_eq!(e.stats().count[..2], [1, 1]);
    assert_eq!(jumps, 4);
    for i in 0..2 {
        assert!(e.state().s_out[i] && e.state().s_b[i]);
        assert_eq!(e.phases()[i].mode, NeuronMode::Discharging);
        // tau = R5 C = 9.4 ms, so after ~10 s only V_inf is left.
        assert!(rel(e.state().v[i], i_fet[i] * p.r5()) < 1e-12);
    }
    assert!(e.next_event_time(40.0, 20.0).unwrap().is_infinite());
    // One closed-form step of 1e6 s: no overflow, and the buffer and filter settle at their
    // equilibria with both feedback switches on: V_fb = V_eq, V_LP = dc gain * u.
    assert_eq!(e.advance(40.0, 20.0, 1e6).unwrap(), 0);
    let (_, v_eq) = buffer::affine(&p, 0, true, true);
    assert!((e.state().v_fb - v_eq).abs() < 1e-14);
    let u = e.outputs().u;
    assert!((e.state().v_lp - circuit::lowpass::dc_gain(&p) * u).abs() < 1e-14);
}

/// A restart from a state whose buffer switch contradicts its neuron (model A, jump set
/// D_i,b) toggles the switch at once, as one jump.
#[test]
fn model_a_restart_repairs_a_contradicting_buffer_switch() {
    let p = params(false);
    let mut st = RegulatorState::initial(&p);
    st.v[0] = 5.0;
    st.s_out[0] = true; // discharging, V_1,out = 5 V > threshold: S_1,b must be on
    st.s_b[1] = true; // neuron 2 is off, V_2,out = 0: S_2,b must be off
    let mut e = ExactEngine::new(p, SpikeModel::A)
        .unwrap()
        .with_state(1.0, st);
    assert_eq!(e.advance(40.0, 20.0, 0.0).unwrap(), 2);
    assert_eq!(e.state().s_b[..2], [true, false]);
    assert_eq!(e.phases()[0].mode, NeuronMode::Discharging);
    // The discharge from 5 V ends at the closed-form instant.
    let i_fet = circuit::charge_currents(&p, 40.0, 20.0);
    let v_inf = i_fet[0] * p.r5();
    let t_off = 1.0 + p.r5() * p.c[0] * ((5.0 - v_inf) / (p.v_off - v_inf)).ln();
    assert!(rel(e.next_event_time(40.0, 20.0).unwrap(), t_off) < 1e-14);
}

/// Without feedforward, neurons 3, 4 and the feedforward buffer are absent.
#[test]
fn feedforward_off_silences_the_ambient_neurons() {
    for model in [SpikeModel::A, SpikeModel::B] {
        let p = params(false);
        let mut e = ExactEngine::new(p, model).unwrap();
        e.advance(30.0, 60.0, 3.0).unwrap();
        let (s, st) = (e.stats(), e.state());
        assert_eq!(s.count[2..], [0, 0]);
        assert_eq!(s.last_spike[2..], [None, None]);
        assert_eq!(st.v[2..], [p.v_off, p.v_off]);
        assert_eq!(st.v_ff, 0.5 * p.v_a);
        assert_eq!(e.outputs().u_ff, 0.0);
        assert!(s.count[0] > 0 && s.count[1] > 0);
        // The same run with feedforward: the ambient neurons do fire.
        let mut f = ExactEngine::new(params(true), model).unwrap();
        f.advance(30.0, 60.0, 3.0).unwrap();
        assert!(f.stats().count[2] > 0 && f.stats().count[3] > 0);
        assert_ne!(f.state().v_ff, 0.5 * p.v_a);
    }
}

/// Two spikes of the same buffer at one instant are taken in ascending neuron index
/// (DESIGN.md 3.9): warm neuron 1 first, then cold neuron 2.
#[test]
fn simultaneous_spikes_in_ascending_order() {
    let p = params(false);
    let mut st = RegulatorState::initial(&p);
    st.v[0] = p.v_on;
    st.v[1] = p.v_on;
    let mut e = ExactEngine::new(p, SpikeModel::B)
        .unwrap()
        .with_state(0.0, st);
    assert_eq!(e.advance(40.0, 20.0, 0.0).unwrap(), 2);
    let (a1, a2) = (buffer::jump_ratio(&p, 0, 0), buffer::jump_ratio(&p, 1, 0));
    let v0 = 0.5 * p.v_a;
    let ordered = a2 * (a1 * v0 + (1.0 - a1) * p.v_a);
    let reversed = a1 * (a2 * v0) + (1.0 - a1) * p.v_a;
    assert!((e.state().v_fb - ordered).abs() < 1e-15);
    assert!(
        (ordered - reversed).abs() > 1e-6,
        "the order must matter for this test"
    );
    assert_eq!(e.state().v[..2], [p.v_off, p.v_off]);
    // Not handled twice.
    assert_eq!(e.advance(40.0, 20.0, 0.0).unwrap(), 0);

    // Model A: both output and buffer switches turn on at that instant.
    let mut a = ExactEngine::new(p, SpikeModel::A)
        .unwrap()
        .with_state(0.0, st);
    assert_eq!(a.advance(40.0, 20.0, 0.0).unwrap(), 4);
    assert_eq!(a.state().s_out[..2], [true, true]);
    assert_eq!(a.state().s_b[..2], [true, true]);
    assert_eq!(a.stats().count[..2], [1, 1]);
}

/// When T changes between advances, the neurons sensing it continue from their voltage at
/// that instant with the new slope.
#[test]
fn input_change_reanchors_the_charge() {
    let p = params(false);
    let mut e = ExactEngine::new(p, SpikeModel::B).unwrap();
    e.advance(40.0, 20.0, 0.3).unwrap();
    let v1 = e.state().v[..2].to_vec();
    let i_new = circuit::charge_currents(&p, 30.0, 20.0);
    let expected: Vec<f64> = (0..2)
        .map(|i| 0.3 + (p.v_on - v1[i]) * p.c[i] / i_new[i])
        .collect();
    let next = e.next_event_time(30.0, 20.0).unwrap();
    assert!(rel(next, expected[0].min(expected[1])) < 1e-12);
    e.advance(30.0, 20.0, 0.2).unwrap();
    for i in 0..2 {
        let period = (p.v_on - p.v_off) * p.c[i] / i_new[i];
        let n_after = ((0.5 - expected[i]) / period).floor() as usize;
        let last = expected[i] + n_after as f64 * period;
        assert!(
            rel(e.stats().last_spike[i].unwrap(), last) < 1e-12,
            "neuron {i}"
        );
    }
}

fn snapshot(e: &ExactEngine) -> String {
    format!("{e:?}")
}

/// A refused advance leaves the engine exactly as it was.
#[test]
fn refused_advance_changes_nothing() {
    for model in [SpikeModel::A, SpikeModel::B] {
        let mut e = ExactEngine::new(params(true), model).unwrap();
        e.advance(38.0, 25.0, 0.4567).unwrap();
        let before = snapshot(&e);
        let bad = [
            (f64::NAN, 25.0, 0.1),
            (38.0, f64::INFINITY, 0.1),
            (f64::NEG_INFINITY, 25.0, 0.1),
            (38.0, 25.0, -1e-3),
            (38.0, 25.0, f64::NAN),
            (38.0, 25.0, f64::INFINITY),
        ];
        for (t, ta, h) in bad {
            let err = e.advance(t, ta, h).unwrap_err();
            match err {
                EngineError::NonFiniteInput { .. } => assert!(!t.is_finite() || !ta.is_finite()),
                EngineError::BadStep(_) => assert!(!(h >= 0.0 && h.is_finite())),
                other => panic!("unexpected {other:?}"),
            }
            assert_eq!(snapshot(&e), before);
        }
        assert!(matches!(
            e.advance_to(38.0, 25.0, e.time() - 1e-9),
            Err(EngineError::BadStep(_))
        ));
        // An end that is not finite, passed directly (`advance` refuses such an h first).
        for t_end in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            assert!(matches!(
                e.advance_to(38.0, 25.0, t_end),
                Err(EngineError::BadStep(_))
            ));
        }
        assert!(matches!(
            e.set_k(f64::NAN),
            Err(EngineError::NonFiniteParameter { name: "K", .. })
        ));
        assert_eq!(snapshot(&e), before);
        // New inputs refused after a change of temperature was prepared: still unchanged.
        assert!(e.advance(30.0, f64::NAN, 0.1).is_err());
        assert_eq!(snapshot(&e), before);
    }
}

/// Parameters whose spike period is below the time resolution would make the event loop
/// spin without moving time: refused, engine unchanged.
#[test]
fn zeno_rate_is_refused() {
    let mut p = params(false);
    p.kp = 1e30;
    let mut e = ExactEngine::new(p, SpikeModel::B).unwrap();
    let before = snapshot(&e);
    let err = e.advance(40.0, 20.0, 1.0).unwrap_err();
    assert!(
        matches!(err, EngineError::EventRateTooHigh { neuron: 1, .. }),
        "{err:?}"
    );
    assert_eq!(snapshot(&e), before);
}

/// Serialize mid-run (model A: mid-discharge), restore, continue both: bit-identical.
#[test]
fn serde_round_trip_continues_bit_identically() {
    for model in [SpikeModel::A, SpikeModel::B] {
        let mut e = ExactEngine::new(params(true), model).unwrap();
        e.advance(38.0, 25.0, 0.1).unwrap();
        if model == SpikeModel::A {
            // Step until some neuron is discharging.
            while !e.state().s_out.iter().any(|&s| s) {
                e.advance(38.0, 25.0, 1e-5).unwrap();
            }
        }
        let json = serde_json::to_string(&e).unwrap();
        let mut r: ExactEngine = serde_json::from_str(&json).unwrap();
        assert_eq!(serde_json::to_string(&r).unwrap(), json);
        for n in 0..500 {
            // Same inputs for a while (restored cache path), then a ramp (re-anchoring).
            let t_core = if n < 200 {
                38.0
            } else {
                38.0 + 1e-3 * n as f64
            };
            let ja = e.advance(t_core, 25.0, 1e-3).unwrap();
            let jb = r.advance(t_core, 25.0, 1e-3).unwrap();
            assert_eq!(ja, jb);
        }
        assert_eq!(
            serde_json::to_string(&r).unwrap(),
            serde_json::to_string(&e).unwrap()
        );
        assert_eq!(r.stats(), e.stats());
        assert_eq!(r.state(), e.state());
    }
}

/// `set_k` changes only the weight of u_ff in u, never the neurons.
#[test]
fn set_k_changes_only_the_filter_drive() {
    let mut a = ExactEngine::new(params(true), SpikeModel::B).unwrap();
    let mut b = a.clone();
    a.advance(38.0, 25.0, 0.5).unwrap();
    b.advance(38.0, 25.0, 0.5).unwrap();
    b.set_k(2.0).unwrap();
    a.advance(38.0, 25.0, 0.5).unwrap();
    b.advance(38.0, 25.0, 0.5).unwrap();
    assert_eq!(a.stats(), b.stats());
    assert_eq!(a.state().v_fb, b.state().v_fb);
    assert_ne!(a.state().v_lp, b.state().v_lp);
    assert_eq!(b.params().k, 2.0);
    let o = b.outputs();
    assert!((o.u - (o.u_fb + 2.0 * o.u_ff)).abs() < 1e-15);
}

/// A huge step is refused at once with a message (an FMU host could not cancel it), and a
/// temperature at or below absolute zero is refused; in both cases the engine is unchanged.
#[test]
fn huge_steps_and_impossible_temperatures_are_refused() {
    let p = RegulatorParams {
        feedforward: true,
        k: 0.9,
        ..RegulatorParams::default()
    };
    for model in [SpikeModel::A, SpikeModel::B] {
        let mut e = ExactEngine::new(p, model).unwrap();
        e.advance(39.0, 25.0, 0.1).unwrap();
        let before = format!("{e:?}");
        let err = e.advance(39.0, 25.0, 1e9).unwrap_err().to_string();
        assert!(
            err.contains("holds about") && err.contains("use shorter steps"),
            "{err}"
        );
        assert_eq!(format!("{e:?}"), before);
        for (t_core, t_amb, name) in [(-273.15, 25.0, "T_core"), (39.0, -300.0, "T_amb")] {
            let err = e.advance(t_core, t_amb, 0.1).unwrap_err().to_string();
            assert!(
                err.contains(&format!("`{name}`")) && err.contains("absolute zero"),
                "{err}"
            );
            assert_eq!(format!("{e:?}"), before);
        }
        // A long but reasonable step (about 5e5 spikes) still goes through.
        e.advance(39.0, 25.0, 3000.0).unwrap();
    }
    let mut e = ExactEngine::new(p, SpikeModel::B).unwrap();
    let err = e.set_k(f64::INFINITY).unwrap_err().to_string();
    assert_eq!(err, "parameter `K` = inf is not finite");
}
