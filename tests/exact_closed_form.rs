//! The exact engine's closed forms against a numerical integration of the paper's right-hand
//! sides (eqs. neuron, bufferfb/bufferff, lowpass via `circuit::*::dv`), written here
//! independently: classical RK4 with steps that land exactly on the switching instants, which
//! the test schedules itself from the closed-form charge and discharge times. Several events of every neuron fall inside the interval, with feedforward on so
//! both buffers and all four neurons act.
//!
//! Tolerance 1e-9 V: RK4's local error is about (lambda h)^5 / 120 of the state. While a
//! neuron discharges, the fastest rate is 1/(R5 C) ~ 2.1e4 1/s, so the step is 0.1 us there
//! (lambda h ~ 2e-3, local error ~ 3e-16); otherwise the fastest is the leak 2/(C R10) ~ 4 1/s
//! and 1 us is plenty. Over ~3e5 steps rounding and truncation stay below ~1e-11 V (the
//! charging neurons carry their error, they do not forget it). A wrong closed form (a sign, a
//! missing term, a wrong rate) errs by far more.

// The neuron index i of the paper indexes several per-neuron arrays at once.
#![allow(clippy::needless_range_loop)]

use thermoreg::circuit::{self, buffer, lowpass, neuron, WARM};
use thermoreg::exact::ExactEngine;
use thermoreg::{RegulatorParams, SpikeModel};

const T_CORE: f64 = 38.0;
const T_AMB: f64 = 25.0;
/// Largest RK4 step while no neuron discharges / while one does.
const H_SLOW: f64 = 1e-6;
const H_FAST: f64 = 1e-7;

/// x = (V1..V4, V_fb, V_ff, V_LP)
type X = [f64; 7];

fn rhs(p: &RegulatorParams, i_fet: &[f64; 4], s: &[bool; 4], x: &X) -> X {
    let mut d = [0.0; 7];
    for i in 0..4 {
        d[i] = neuron::dv(p, i, i_fet[i], x[i], s[i]);
    }
    // S_i,b = S_i,out here: V_i,out = V_i > V_off > threshold while S_out is on.
    d[4] = buffer::dv(p, 0, x[4], s[0], s[1]);
    d[5] = buffer::dv(p, 1, x[5], s[2], s[3]);
    let u = buffer::control(p, x[4]) + p.k * buffer::control(p, x[5]);
    d[6] = lowpass::dv(p, u, x[6]);
    d
}

fn rk4(p: &RegulatorParams, i_fet: &[f64; 4], s: &[bool; 4], x: &mut X, t: f64) {
    let h_max = if s.iter().any(|&on| on) {
        H_FAST
    } else {
        H_SLOW
    };
    let n = (t / h_max).ceil().max(1.0) as usize;
    let h = t / n as f64;
    let add = |x: &X, k: &X, c: f64| -> X { std::array::from_fn(|j| x[j] + c * k[j]) };
    for _ in 0..n {
        let k1 = rhs(p, i_fet, s, x);
        let k2 = rhs(p, i_fet, s, &add(x, &k1, 0.5 * h));
        let k3 = rhs(p, i_fet, s, &add(x, &k2, 0.5 * h));
        let k4 = rhs(p, i_fet, s, &add(x, &k3, h));
        for j in 0..7 {
            x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
    }
}

fn initial(p: &RegulatorParams) -> X {
    [
        p.v_off,
        p.v_off,
        p.v_off,
        p.v_off,
        0.5 * p.v_a,
        0.5 * p.v_a,
        0.0,
    ]
}

fn compare(engine: &ExactEngine, x: &X, label: &str) {
    let st = engine.state();
    let got = [
        st.v[0], st.v[1], st.v[2], st.v[3], st.v_fb, st.v_ff, st.v_lp,
    ];
    for j in 0..7 {
        let d = (got[j] - x[j]).abs();
        println!(
            "{label} state {j}: exact {:.15} rk4 {:.15} diff {d:e}",
            got[j], x[j]
        );
        // The neurons carry RK4's error of every charge (~1e-12 seen); the contracting
        // buffers and filter forget it (~1e-14 seen).
        let tol = if j < 4 { 1e-9 } else { 1e-12 };
        assert!(d < tol, "{label}: component {j} differs by {d:e}");
    }
}

/// Model A: switching instants from the closed-form charge time `(V_on - V_off) C / I` and
/// discharge time `R5 C ln((V_on - I R5)/(V_off - I R5))` of each neuron.
#[test]
fn model_a_matches_rk4() {
    let p = RegulatorParams {
        feedforward: true,
        k: 0.9,
        ..Default::default()
    };
    let i_fet = circuit::charge_currents(&p, T_CORE, T_AMB);
    let t_stop = 0.2;
    let mut events: Vec<(f64, usize)> = Vec::new();
    for i in 0..4 {
        let charge = (p.v_on - p.v_off) * p.c[i] / i_fet[i];
        let discharge = neuron::discharge_time_a(&p, i, i_fet[i]);
        let mut t = 0.0;
        loop {
            t += charge;
            if t > t_stop {
                break;
            }
            events.push((t, i));
            t += discharge;
            if t > t_stop {
                break;
            }
            events.push((t, i));
        }
    }
    events.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert!(events.len() > 30);
    let mut x = initial(&p);
    let mut s = [false; 4];
    let mut t = 0.0;
    for &(te, i) in &events {
        rk4(&p, &i_fet, &s, &mut x, te - t);
        t = te;
        s[i] = !s[i];
    }
    rk4(&p, &i_fet, &s, &mut x, t_stop - t);

    let mut e = ExactEngine::new(p, SpikeModel::A).unwrap();
    e.advance(T_CORE, T_AMB, t_stop).unwrap();
    assert_eq!(e.state().s_out, s);
    compare(&e, &x, "model A");
}

/// Model B: spikes at multiples of the charge time, jump map V_i = V_off and the buffer jump
/// `a V + (1 - a) V_A` (warm) or `a V` (cold).
#[test]
fn model_b_matches_rk4() {
    model_b_against_rk4(
        RegulatorParams {
            feedforward: true,
            k: 0.9,
            ..Default::default()
        },
        "model B",
    );
}

/// Buffer leak rate equal (or nearly) to the filter's rate: the divided difference
/// `(e^{a t} - e^{b t})/(a - b)` must stay accurate at and near `a = b`.
#[test]
fn model_b_with_coinciding_buffer_and_filter_rates() {
    let base = RegulatorParams {
        feedforward: true,
        k: 0.9,
        ..Default::default()
    };
    // -2/(C_b R10) = -(1/(C_LP R9) + 1/(C_LP R10))  <=>  C_b = 2 C_LP R9 / (R9 + R10).
    let c_b = 2.0 * base.c_lp * base.r9() / (base.r9() + base.r10());
    for (c_fb, c_ff) in [(c_b, c_b), (c_b * (1.0 + 1e-9), c_b * (1.0 - 1e-7))] {
        let p = RegulatorParams { c_fb, c_ff, ..base };
        let (l_lp, _) = lowpass::coefficients(&p);
        let (l_b, _) = buffer::affine(&p, 0, false, false);
        assert!(((l_b - l_lp) / l_lp).abs() < 1e-8);
        model_b_against_rk4(p, &format!("model B, C_fb = {c_fb:e}"));
    }
}

fn model_b_against_rk4(p: RegulatorParams, label: &str) {
    let i_fet = circuit::charge_currents(&p, T_CORE, T_AMB);
    let t_stop = 0.5;
    let mut events: Vec<(f64, usize)> = Vec::new();
    for i in 0..4 {
        let period = (p.v_on - p.v_off) * p.c[i] / i_fet[i];
        let mut k = 1.0;
        while k * period <= t_stop {
            events.push((k * period, i));
            k += 1.0;
        }
    }
    events.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    assert!(events.len() > 60);
    let mut x = initial(&p);
    let s = [false; 4];
    let mut t = 0.0;
    for &(te, i) in &events {
        rk4(&p, &i_fet, &s, &mut x, te - t);
        t = te;
        x[i] = p.v_off;
        let j = circuit::buffer_of(i);
        let a = (-neuron::spike_duration_b(&p, i) / (buffer::capacitance(&p, j) * p.r4())).exp();
        let b = 4 + j;
        x[b] = if WARM[i] {
            a * x[b] + (1.0 - a) * p.v_a
        } else {
            a * x[b]
        };
    }
    rk4(&p, &i_fet, &s, &mut x, t_stop - t);

    let mut e = ExactEngine::new(p, SpikeModel::B).unwrap();
    e.advance(T_CORE, T_AMB, t_stop).unwrap();
    compare(&e, &x, label);
}
