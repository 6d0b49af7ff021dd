//! The general hybrid integrator against closed forms: DOPRI5 order, dense-output order,
//! event location, jump order, Zeno detection.

use thermoreg::hybrid::*;

/// `y' = -y`, fixed steps with the DOPRI5 pair; returns the error at t = 1.
fn fixed_step_error(n: usize) -> f64 {
    let h = 1.0 / n as f64;
    let mut f = |_t: f64, y: &[f64; 1]| [-y[0]];
    let (mut t, mut y) = (0.0, [1.0]);
    let mut k1 = f(t, &y);
    for _ in 0..n {
        let s = dopri5::step(&mut f, t, &y, &k1, h, 1e-6, 1e-6);
        y = s.y1;
        k1 = s.k7;
        t += h;
    }
    (y[0] - (-1.0f64).exp()).abs()
}

#[test]
fn dopri5_is_fifth_order_on_exponential_decay() {
    let ratios: Vec<f64> = [4, 8, 16]
        .iter()
        .map(|&n| fixed_step_error(n) / fixed_step_error(2 * n))
        .collect();
    for r in &ratios {
        let order = r.log2();
        assert!(
            (order - 5.0).abs() < 0.3,
            "observed order {order} (ratios {ratios:?})"
        );
    }
}

#[test]
fn dense_output_is_fourth_order() {
    // Local interpolation error at mid-step, y' = -y from y(0) = 1: O(h^5).
    let err = |h: f64| {
        let mut f = |_t: f64, y: &[f64; 1]| [-y[0]];
        let s = dopri5::step(&mut f, 0.0, &[1.0], &[-1.0], h, 1e-6, 1e-6);
        (0..=8)
            .map(|j| {
                let t = h * j as f64 / 8.0;
                (s.dense.eval(t)[0] - (-t).exp()).abs()
            })
            .fold(0.0, f64::max)
    };
    for h in [0.4, 0.2, 0.1] {
        let order = (err(h) / err(h / 2.0)).log2();
        assert!(
            order > 4.7 && order < 5.5,
            "local interpolation order {order} at h = {h}"
        );
    }
}

/// `y' = -y` reset to 1 whenever it falls to 1/2: crossings at k ln 2.
struct HalfLife;

impl HybridSystem<1> for HalfLife {
    type Discrete = ();
    fn flow(&self, _t: f64, x: &[f64; 1], _d: &()) -> [f64; 1] {
        [-x[0]]
    }
    fn guard_count(&self) -> usize {
        1
    }
    fn guard(&self, _k: usize, _t: f64, x: &[f64; 1], _d: &()) -> f64 {
        0.5 - x[0]
    }
    fn jump(&self, _k: usize, _t: f64, x: &mut [f64; 1], _d: &mut ()) {
        x[0] = 1.0;
    }
}

#[derive(Default)]
struct JumpLog(Vec<(f64, usize)>);

impl<const N: usize, D> Observer<N, D> for JumpLog {
    fn jump(&mut self, t: f64, guard: usize, _: (&[f64; N], &D), _: (&[f64; N], &D)) {
        self.0.push((t, guard));
    }
}

#[test]
fn exponential_crossing_located_to_1e_12() {
    let options = Options {
        rtol: 1e-13,
        atol: 1e-15,
        ..Options::default()
    };
    let mut it = Integrator::new(HalfLife, 0.0, [1.0], (), options).unwrap();
    let mut log = JumpLog::default();
    it.advance_to(5.0, &mut log).unwrap();
    assert_eq!(log.0.len(), 7); // 7 ln 2 = 4.85
    for (j, &(t, _)) in log.0.iter().enumerate() {
        let exact = (j + 1) as f64 * std::f64::consts::LN_2;
        assert!(
            (t - exact).abs() <= 1e-12 * (j + 1) as f64,
            "crossing {j}: {t} vs {exact}"
        );
    }
    let first = log.0[0].0;
    assert!((first - std::f64::consts::LN_2).abs() <= 1e-12);
    assert_eq!(it.stats().jumps, 7);
    assert_eq!(it.stats().jump_instants, 7);
}

/// The event time is the jump-set end of the final bracket: never before the crossing, at most
/// `event_tol` after it (here a coarse 1e-6 s, so the bracket and not the flow decides).
#[test]
fn event_time_lies_on_the_jump_set_side_within_event_tol() {
    let options = Options {
        rtol: 1e-13,
        atol: 1e-15,
        event_tol: 1e-6,
        ..Options::default()
    };
    let mut it = Integrator::new(HalfLife, 0.0, [1.0], (), options).unwrap();
    let mut log = JumpLog::default();
    it.advance_to(1.0, &mut log).unwrap();
    let late = log.0[0].0 - std::f64::consts::LN_2;
    assert!(
        (-1e-13..=1e-6 + 1e-13).contains(&late),
        "located {late:e} s after the crossing"
    );
}

#[test]
fn piecewise_advance_finds_the_same_crossings() {
    let options = Options {
        rtol: 1e-13,
        atol: 1e-15,
        ..Options::default()
    };
    let mut it = Integrator::new(HalfLife, 0.0, [1.0], (), options).unwrap();
    let mut log = JumpLog::default();
    for j in 1..=50 {
        it.advance_to(0.1 * j as f64, &mut log).unwrap();
    }
    assert_eq!(it.time(), 5.0);
    assert_eq!(log.0.len(), 7);
    for (j, &(t, _)) in log.0.iter().enumerate() {
        let exact = (j + 1) as f64 * std::f64::consts::LN_2;
        assert!((t - exact).abs() <= 1e-12 * (j + 1) as f64);
    }
}

/// A ball falling under gravity, bouncing with restitution `e`. The jump set is
/// `height <= 0 and velocity <= 0`, i.e. `min(-height, -velocity) >= 0`.
struct Ball {
    g: f64,
    e: f64,
}

impl HybridSystem<2> for Ball {
    type Discrete = ();
    fn flow(&self, _t: f64, x: &[f64; 2], _d: &()) -> [f64; 2] {
        [x[1], -self.g]
    }
    fn guard_count(&self) -> usize {
        1
    }
    fn guard(&self, _k: usize, _t: f64, x: &[f64; 2], _d: &()) -> f64 {
        (-x[0]).min(-x[1])
    }
    fn jump(&self, _k: usize, _t: f64, x: &mut [f64; 2], _d: &mut ()) {
        x[1] *= -self.e;
    }
}

#[test]
fn bouncing_ball_impacts_match_closed_form() {
    let ball = Ball { g: 9.81, e: 0.8 };
    let mut it = Integrator::new(ball, 0.0, [1.0, 0.0], (), Options::default()).unwrap();
    let mut log = JumpLog::default();
    it.advance_to(3.0, &mut log).unwrap();
    // Quadratic flights are integrated exactly; impacts at t1 (1 + 2e + 2e^2 + ...).
    let t1 = (2.0f64 / 9.81).sqrt();
    let mut exact = t1;
    let mut flight = 2.0 * 0.8 * t1;
    assert!(log.0.len() >= 5, "{} impacts", log.0.len());
    for (j, &(t, _)) in log.0.iter().take(5).enumerate() {
        let tol = if j == 0 { 1e-12 } else { 1e-11 };
        assert!((t - exact).abs() <= tol, "impact {j}: {t} vs {exact}");
        exact += flight;
        flight *= 0.8;
    }
}

/// Guards 1 and 2 become active at the same instant; guard 0 is enabled only by the jump of
/// guard 2. The order must be 1, 2, 0: lowest active index first, all guards re-checked after
/// each jump.
struct Simultaneous;

impl HybridSystem<1> for Simultaneous {
    type Discrete = [bool; 3];
    fn flow(&self, _t: f64, _x: &[f64; 1], _d: &[bool; 3]) -> [f64; 1] {
        [1.0]
    }
    fn guard_count(&self) -> usize {
        3
    }
    fn guard(&self, k: usize, _t: f64, x: &[f64; 1], d: &[bool; 3]) -> f64 {
        match k {
            _ if d[k] => -1.0,
            0 if d[2] => 1.0,
            0 => -1.0,
            _ => x[0] - 1.0,
        }
    }
    fn jump(&self, k: usize, _t: f64, _x: &mut [f64; 1], d: &mut [bool; 3]) {
        d[k] = true;
    }
}

#[test]
fn simultaneous_jumps_lowest_index_first_then_recheck() {
    let mut it = Integrator::new(Simultaneous, 0.0, [0.0], [false; 3], Options::default()).unwrap();
    let mut log = JumpLog::default();
    it.advance_to(2.0, &mut log).unwrap();
    let guards: Vec<usize> = log.0.iter().map(|&(_, k)| k).collect();
    assert_eq!(guards, vec![1, 2, 0]);
    assert!(log.0.iter().all(|&(t, _)| t == log.0[0].0));
    assert!((log.0[0].0 - 1.0).abs() <= 1e-12);
    assert_eq!(it.stats().jumps, 3);
    assert_eq!(it.stats().jump_instants, 1);
}

/// A jump map that leaves the state in the jump set.
struct Stuck;

impl HybridSystem<1> for Stuck {
    type Discrete = ();
    fn flow(&self, _t: f64, _x: &[f64; 1], _d: &()) -> [f64; 1] {
        [1.0]
    }
    fn guard_count(&self) -> usize {
        1
    }
    fn guard(&self, _k: usize, _t: f64, x: &[f64; 1], _d: &()) -> f64 {
        x[0] - 0.5
    }
    fn jump(&self, _k: usize, _t: f64, x: &mut [f64; 1], _d: &mut ()) {
        x[0] += 0.1;
    }
}

#[test]
fn zeno_is_an_error() {
    let options = Options {
        max_jumps_per_instant: 10,
        ..Options::default()
    };
    let mut it = Integrator::new(Stuck, 0.0, [0.0], (), options).unwrap();
    match it.advance_to(1.0, &mut ()) {
        Err(HybridError::Zeno { t, jumps, guard }) => {
            assert_eq!(jumps, 10);
            assert_eq!(guard, 0);
            assert!((t - 0.5).abs() <= 1e-12);
        }
        other => panic!("expected Zeno, got {other:?}"),
    }
}

#[test]
fn initial_state_in_jump_set_jumps_first() {
    let mut it = Integrator::new(HalfLife, 0.0, [0.25], (), Options::default()).unwrap();
    let mut log = JumpLog::default();
    it.advance_to(0.5, &mut log).unwrap();
    assert_eq!(log.0, vec![(0.0, 0)]);
}

#[test]
fn bad_options_are_rejected() {
    for (options, name) in [
        (
            Options {
                rtol: 0.0,
                ..Options::default()
            },
            "rtol",
        ),
        (
            Options {
                atol: f64::NAN,
                ..Options::default()
            },
            "atol",
        ),
        (
            Options {
                max_step: -1.0,
                ..Options::default()
            },
            "max_step",
        ),
        (
            Options {
                event_tol: -1e-12,
                ..Options::default()
            },
            "event_tol",
        ),
    ] {
        match Integrator::new(HalfLife, 0.0, [1.0], (), options) {
            Err(HybridError::BadOption { name: n, .. }) => assert_eq!(n, name),
            _ => panic!("{name} accepted"),
        }
    }
}
