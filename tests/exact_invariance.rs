//! Step-size invariance of the exact engine: with the inputs held, the state, outputs and
//! spike counters at t = 10 s do not depend on how the interval was cut into `advance`
//! calls, and an event exactly on a step boundary is handled once.

use thermoreg::exact::{ExactEngine, RegulatorOutputs};
use thermoreg::state::{RegulatorState, SpikeStats};
use thermoreg::{RegulatorParams, SpikeModel};

const T_CORE: f64 = 38.5;
const T_AMB: f64 = 22.0;
const T_STOP: f64 = 10.0;

fn params(feedforward: bool) -> RegulatorParams {
    RegulatorParams {
        feedforward,
        k: if feedforward { 0.9 } else { 0.0 },
        ..Default::default()
    }
}

struct End {
    state: RegulatorState,
    out: RegulatorOutputs,
    stats: SpikeStats,
    jumps: u64,
    time: f64,
}

fn end(e: &ExactEngine) -> End {
    End {
        state: *e.state(),
        out: e.outputs(),
        stats: *e.stats(),
        jumps: e.jumps(),
        time: e.time(),
    }
}

/// Communication points on an exact grid `t_n = T_STOP n / N`, as a master that counts steps
/// computes them.
fn run_grid(p: RegulatorParams, model: SpikeModel, n: u32) -> End {
    let mut e = ExactEngine::new(p, model).unwrap();
    let mut jumps = 0;
    for k in 1..=n {
        jumps += e
            .advance_to(T_CORE, T_AMB, T_STOP * f64::from(k) / f64::from(n))
            .unwrap();
    }
    assert_eq!(jumps, e.jumps());
    end(&e)
}

/// Fixed `h` with `advance`, time accumulating as `time + h` (so it drifts by rounding), and
/// a last step that lands on T_STOP.
fn run_fixed_h(p: RegulatorParams, model: SpikeModel, h: f64) -> End {
    let mut e = ExactEngine::new(p, model).unwrap();
    while e.time() + 1.5 * h <= T_STOP {
        e.advance(T_CORE, T_AMB, h).unwrap();
    }
    e.advance(T_CORE, T_AMB, T_STOP - e.time()).unwrap();
    end(&e)
}

/// Largest difference over the continuous states and outputs.
fn max_diff(a: &End, b: &End) -> f64 {
    let (x, y) = (&a.state, &b.state);
    let mut d: f64 = 0.0;
    for i in 0..4 {
        d = d.max((x.v[i] - y.v[i]).abs());
    }
    for (p, q) in [
        (x.v_fb, y.v_fb),
        (x.v_ff, y.v_ff),
        (x.v_lp, y.v_lp),
        (a.out.u, b.out.u),
        (a.out.u_fb, b.out.u_fb),
        (a.out.u_ff, b.out.u_ff),
        (a.out.v_out, b.out.v_out),
    ] {
        d = d.max((p - q).abs());
    }
    d
}

fn check(reference: &End, other: &End, label: &str) {
    assert_eq!(other.time, T_STOP, "{label}");
    // Counters and spike instants are computed from phase anchors only: identical bits.
    assert_eq!(other.stats, reference.stats, "{label}");
    assert_eq!(other.jumps, reference.jumps, "{label}");
    assert_eq!(other.state.s_out, reference.state.s_out, "{label}");
    assert_eq!(other.state.s_b, reference.state.s_b, "{label}");
    let d = max_diff(reference, other);
    println!("{label}: max |difference| = {d:e}");
    assert!(d < 1e-9, "{label}: {d:e}");
}

#[test]
fn outputs_at_10_s_do_not_depend_on_the_step_size() {
    for model in [SpikeModel::A, SpikeModel::B] {
        for ff in [false, true] {
            let p = params(ff);
            let one = run_grid(p, model, 1);
            assert!(
                one.stats.count[0] > 100,
                "the interval must hold many events"
            );
            for n in [100, 10_000, 100_000] {
                check(
                    &one,
                    &run_grid(p, model, n),
                    &format!("{model:?} ff={ff} grid N={n}"),
                );
            }
            for h in [1e-4, 1e-3, 0.1] {
                check(
                    &one,
                    &run_fixed_h(p, model, h),
                    &format!("{model:?} ff={ff} h={h}"),
                );
            }
            // Neuron voltages come from the same anchors: identical bits.
            assert_eq!(run_grid(p, model, 1000).state.v, one.state.v);
        }
    }
}

/// A step that ends exactly on an event instant handles it (once); the next step does not
/// see it again, and the run agrees with one that steps over the instant.
#[test]
fn event_on_a_step_boundary_is_handled_once() {
    for model in [SpikeModel::A, SpikeModel::B] {
        let p = params(true);
        let mut x = ExactEngine::new(p, model).unwrap();
        x.advance(T_CORE, T_AMB, 0.25).unwrap();
        let mut y = x.clone();
        let te = x.next_event_time(T_CORE, T_AMB).unwrap();
        assert!(te > x.time() && te.is_finite());
        let spikes_before: u64 = x.stats().count.iter().sum();
        assert!(x.advance_to(T_CORE, T_AMB, te).unwrap() >= 1);
        assert_eq!(x.time(), te);
        assert!(x.stats().last_spike.contains(&Some(te)) || model == SpikeModel::A);
        let spikes_at = x.stats().count.iter().sum::<u64>();
        // A zero step and the following step do not handle it again.
        assert_eq!(x.advance(T_CORE, T_AMB, 0.0).unwrap(), 0);
        let t_stop = te + 0.05;
        x.advance_to(T_CORE, T_AMB, t_stop).unwrap();
        y.advance_to(T_CORE, T_AMB, t_stop).unwrap();
        assert_eq!(x.stats(), y.stats());
        assert_eq!(x.jumps(), y.jumps());
        assert!(spikes_at >= spikes_before);
        let d = max_diff(&end(&x), &end(&y));
        assert!(d < 1e-12, "{model:?}: {d:e}");
    }
}

/// Tiny steps (1 ns) across an event against one step: no digits lost to `1 - e^{-x}`.
#[test]
fn tiny_steps_across_an_event() {
    for model in [SpikeModel::A, SpikeModel::B] {
        let p = params(true);
        let mut x = ExactEngine::new(p, model).unwrap();
        x.advance(T_CORE, T_AMB, 0.25).unwrap();
        let te = x.next_event_time(T_CORE, T_AMB).unwrap();
        x.advance_to(T_CORE, T_AMB, te - 5e-7).unwrap();
        let mut y = x.clone();
        let t0 = x.time();
        for k in 1..=1000 {
            x.advance_to(T_CORE, T_AMB, t0 + 1e-9 * f64::from(k))
                .unwrap();
        }
        y.advance_to(T_CORE, T_AMB, x.time()).unwrap();
        assert_eq!(x.stats(), y.stats());
        let d = max_diff(&end(&x), &end(&y));
        assert!(d < 1e-13, "{model:?}: {d:e}");
    }
}

/// Irregular communication points: random step sizes, log-uniform over 1 us .. 0.5 s (a
/// fixed-seed generator, so the test is reproducible), some landing on event instants.
#[test]
fn irregular_steps_agree_with_one_step() {
    // SplitMix64: small, well-mixed, and enough for picking step sizes.
    let mut seed: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut uniform = move || {
        seed = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = seed;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    for model in [SpikeModel::A, SpikeModel::B] {
        let p = params(true);
        let one = run_grid(p, model, 1);
        for run in 0..3 {
            let mut e = ExactEngine::new(p, model).unwrap();
            let mut calls = 0;
            while e.time() < T_STOP {
                let t_next = if uniform() < 0.05 {
                    // Land exactly on the next event.
                    e.next_event_time(T_CORE, T_AMB).unwrap()
                } else {
                    e.time() + 1e-6 * (5e5f64).powf(uniform())
                };
                e.advance_to(T_CORE, T_AMB, t_next.min(T_STOP)).unwrap();
                calls += 1;
            }
            assert!(calls > 100);
            check(
                &one,
                &end(&e),
                &format!("{model:?} irregular run {run} ({calls} calls)"),
            );
        }
    }
}
