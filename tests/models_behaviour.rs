//! Behaviour of `models::simulate` and of the model systems: determinism, the jump structure
//! of model A, the order of simultaneous spikes, the sample grid, the K = 0 configuration,
//! held temperatures and argument checks.

use thermoreg::hybrid::{Integrator, Observer, Options};
use thermoreg::models::{
    self, simulate, CoreTemperature, ModelA, Regulator, Sample, SimError, SolverOptions, Switches,
};
use thermoreg::{PlantParams, RegulatorParams, SpikeModel};

type Run = (Vec<Sample>, Vec<(usize, f64)>, models::RunStats);

fn ramp_run(model: SpikeModel, stop: f64) -> Run {
    let p = RegulatorParams {
        feedforward: true,
        k: 0.9,
        ..Default::default()
    };
    let core = CoreTemperature::Plant {
        t0: 20.0,
        plant: PlantParams::default(),
    };
    let (mut samples, mut spikes) = (Vec::new(), Vec::new());
    let stats = simulate(
        model,
        &p,
        core,
        &|t| 80.0 * t / 800.0,
        stop,
        0.01,
        &SolverOptions::default(),
        &mut |s| samples.push(*s),
        &mut |i, t| spikes.push((i, t)),
    )
    .unwrap();
    (samples, spikes, stats)
}

fn bits(s: &Sample) -> Vec<u64> {
    let mut v = vec![
        s.t, s.t_core, s.t_amb, s.v_fb, s.v_ff, s.v_lp, s.u_fb, s.u_ff, s.u, s.v_out,
    ];
    v.extend(s.v);
    v.extend(s.f);
    let mut b: Vec<u64> = v.iter().map(|x| x.to_bits()).collect();
    b.extend(s.spikes);
    b
}

/// The same run twice gives bit-identical samples, spikes and counts (no hidden state, no
/// order that depends on anything but the data).
#[test]
fn runs_are_bit_identical() {
    for (model, stop) in [(SpikeModel::B, 60.0), (SpikeModel::A, 10.0)] {
        let (s1, k1, st1) = ramp_run(model, stop);
        let (s2, k2, st2) = ramp_run(model, stop);
        assert_eq!(st1, st2);
        assert_eq!(s1.len(), s2.len());
        assert!(
            s1.iter().zip(&s2).all(|(a, b)| bits(a) == bits(b)),
            "{model:?}: samples differ"
        );
        let kb = |k: &[(usize, f64)]| k.iter().map(|&(i, t)| (i, t.to_bits())).collect::<Vec<_>>();
        assert_eq!(kb(&k1), kb(&k2), "{model:?}: spikes differ");
        assert!(st1.jumps > 1000);
    }
}

#[derive(Default)]
struct Jumps(Vec<(f64, usize, Switches)>);

impl Observer<{ models::NX }, Switches> for Jumps {
    fn jump(
        &mut self,
        t: f64,
        guard: usize,
        _: (&[f64; models::NX], &Switches),
        after: (&[f64; models::NX], &Switches),
    ) {
        self.0.push((t, guard, *after.1));
    }
}

/// Model A through the integrator directly: each spike is S_out on, then S_b on at the same
/// instant (V_out = V_on > V_switch at once); the discharge ends with S_out off, then S_b off
/// at the same instant (V_out = 0). Without feedforward there are guards for neurons 1, 2
/// only: 0, 1 (S_out) and 2, 3 (S_b).
#[test]
fn model_a_spike_is_four_toggles_at_two_instants() {
    let p = RegulatorParams::default();
    let t_amb = |_t: f64| 20.0;
    let reg = Regulator::new(&p, None, &t_amb);
    let x0 = [
        30.0,
        p.v_off,
        p.v_off,
        p.v_off,
        p.v_off,
        0.5 * p.v_a,
        0.5 * p.v_a,
        0.0,
    ];
    let mut it = Integrator::new(
        ModelA(reg),
        0.0,
        x0,
        Switches::default(),
        Options::default(),
    )
    .unwrap();
    let mut log = Jumps::default();
    it.advance_to(0.5, &mut log).unwrap();
    let j = &log.0;
    assert!(j.len() >= 40);
    let mut k = 0;
    while k + 3 < j.len() {
        let (t_on, g_on, _) = j[k];
        let i = g_on;
        assert!(i < 2, "jump {k}: guard {g_on}");
        assert_eq!((j[k + 1].0, j[k + 1].1), (t_on, 2 + i), "S_b on with S_out");
        assert!(j[k + 1].2.s_out[i] && j[k + 1].2.s_b[i]);
        // The next toggles of neuron i end its discharge (another neuron may toggle between).
        let rest: Vec<_> = j[k + 2..]
            .iter()
            .filter(|e| e.1 == i || e.1 == 2 + i)
            .take(2)
            .collect();
        if rest.len() == 2 {
            assert_eq!(rest[0].1, i);
            assert_eq!(rest[1].1, 2 + i);
            assert_eq!(rest[0].0, rest[1].0, "S_b off with S_out");
            assert!(!rest[1].2.s_out[i] && !rest[1].2.s_b[i]);
            let duration = rest[0].0 - t_on;
            assert!(
                duration > 90e-6 && duration < 100e-6,
                "discharge of {duration} s"
            );
        }
        // Skip to the next S_out-on jump.
        k += 2;
        while k < j.len() && !(j[k].1 < 2 && j[k].2.s_out[j[k].1]) {
            k += 1;
        }
    }
    assert_eq!(it.stats().jumps, j.len() as u64);
}

/// With T = T_amb held, neurons 1 and 3 (and 2 and 4) have bit-identical charge currents and
/// spike at exactly the same instants; simultaneous spikes come in neuron order.
#[test]
fn simultaneous_spikes_in_neuron_order() {
    let p = RegulatorParams {
        feedforward: true,
        k: 0.9,
        ..Default::default()
    };
    for model in [SpikeModel::A, SpikeModel::B] {
        let mut spikes = Vec::new();
        simulate(
            model,
            &p,
            CoreTemperature::Held(33.0),
            &|_| 33.0,
            2.0,
            0.1,
            &SolverOptions::default(),
            &mut |_| {},
            &mut |i, t| spikes.push((i, t)),
        )
        .unwrap();
        let times = |n: usize| {
            spikes
                .iter()
                .filter(|s| s.0 == n)
                .map(|s| s.1)
                .collect::<Vec<_>>()
        };
        assert_eq!(times(0), times(2), "{model:?}");
        assert_eq!(times(1), times(3), "{model:?}");
        for w in spikes.windows(2) {
            assert!(
                w[0].1 < w[1].1 || (w[0].1 == w[1].1 && w[0].0 < w[1].0),
                "{model:?}: {w:?}"
            );
        }
    }
}

fn samples(
    model: SpikeModel,
    p: &RegulatorParams,
    core: CoreTemperature,
    stop: f64,
    dt: f64,
) -> Vec<Sample> {
    let mut s = Vec::new();
    simulate(
        model,
        p,
        core,
        &|_| 20.0,
        stop,
        dt,
        &SolverOptions::default(),
        &mut |x| s.push(*x),
        &mut |_, _| {},
    )
    .unwrap();
    s
}

/// Samples at k * dt (a product, not a running sum) for k * dt < stop, then at stop.
#[test]
fn sample_grid() {
    let p = RegulatorParams::default();
    let core = CoreTemperature::Held(30.0);
    let s = samples(SpikeModel::B, &p, core, 1.0, 0.1);
    let t: Vec<f64> = s.iter().map(|s| s.t).collect();
    let mut expected: Vec<f64> = (0..10).map(|k| k as f64 * 0.1).collect();
    expected.push(1.0);
    assert_eq!(t, expected);

    let s = samples(SpikeModel::A, &p, core, 1.0, 0.3);
    let t: Vec<f64> = s.iter().map(|s| s.t).collect();
    assert_eq!(t, vec![0.0, 0.3, 0.6, 3.0 * 0.3, 1.0]);

    let s = samples(SpikeModel::B, &p, core, 0.0, 0.1);
    assert_eq!(s.len(), 1);
    assert_eq!(s[0].t, 0.0);
    assert_eq!(s[0].v, [p.v_off; 4]);
}

/// K = 0 without feedforward: neurons 3 and 4 are absent (no spikes, voltages stay at V_off),
/// the feedforward buffer stays at V_A/2 and u_ff is 0; a held T stays exactly where it is.
#[test]
fn without_feedforward_neurons_3_and_4_are_absent() {
    let p = RegulatorParams::default();
    for model in [SpikeModel::A, SpikeModel::B] {
        let s = samples(model, &p, CoreTemperature::Held(30.0), 2.0, 0.01);
        let last = s.last().unwrap();
        assert!(last.spikes[0] > 50 && last.spikes[1] > 50);
        assert_eq!(last.spikes[2..], [0, 0]);
        assert_eq!(last.f[2..], [0.0, 0.0]);
        for x in &s {
            assert_eq!(x.t_core, 30.0);
            assert_eq!((x.v[2], x.v[3]), (p.v_off, p.v_off));
            assert_eq!(x.v_ff, 0.5 * p.v_a);
            assert_eq!(x.u_ff, 0.0);
            assert_eq!(x.u, x.u_fb);
        }
        assert!(last.f[0] > 0.0 && last.f[1] > 0.0);
    }
}

#[test]
fn bad_arguments_are_rejected() {
    let p = RegulatorParams::default();
    let core = CoreTemperature::Held(30.0);
    let o = SolverOptions::default();
    let call = |p: &RegulatorParams, core, stop, dt, o: &SolverOptions| {
        simulate(
            SpikeModel::B,
            p,
            core,
            &|_| 20.0,
            stop,
            dt,
            o,
            &mut |_| {},
            &mut |_, _| {},
        )
    };
    let arg = |r: Result<_, SimError>| match r {
        Err(SimError::BadArgument { name, .. }) => name,
        other => panic!("expected BadArgument, got {other:?}"),
    };
    assert_eq!(arg(call(&p, core, -1.0, 0.1, &o)), "stop");
    assert_eq!(arg(call(&p, core, f64::INFINITY, 0.1, &o)), "stop");
    assert_eq!(arg(call(&p, core, 1.0, 0.0, &o)), "output_interval");
    assert_eq!(
        arg(call(&p, CoreTemperature::Held(f64::NAN), 1.0, 0.1, &o)),
        "T(0)"
    );

    let bad = RegulatorParams {
        v_off: 8.0,
        ..Default::default()
    };
    match call(&bad, core, 1.0, 0.1, &o) {
        Err(SimError::Param(e)) => assert_eq!(e.name, "V_off"),
        other => panic!("{other:?}"),
    }
    let plant = CoreTemperature::Plant {
        t0: 20.0,
        plant: PlantParams {
            alpha: 0.0,
            gain: 2.0,
        },
    };
    match call(&p, plant, 1.0, 0.1, &o) {
        Err(SimError::Param(e)) => assert_eq!(e.name, "alpha"),
        other => panic!("{other:?}"),
    }
    let o_bad = SolverOptions { rtol: -1.0, ..o };
    assert!(matches!(
        call(&p, core, 1.0, 0.1, &o_bad),
        Err(SimError::Hybrid(_))
    ));
    let msg = call(&p, core, -1.0, 0.1, &o).unwrap_err().to_string();
    assert!(msg.contains("stop"), "{msg}");
}
