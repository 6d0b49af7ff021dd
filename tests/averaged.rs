//! The averaged model (paper section IV) against independent computations.

use thermoreg::averaged::{self, UbarOptions};
use thermoreg::{PlantParams, RegulatorParams};

fn curve() -> averaged::UbarCurve {
    // The paper's measurement: model B, 0..80 degC in 1 degC levels of 20 s each.
    averaged::ubar_curve(
        &RegulatorParams::default(),
        &UbarOptions::default(),
        &mut |_, _| {},
    )
    .unwrap()
}

/// The zero of the simulated u~(T) sits where V_G1 = V_G2 (both feedback neurons fire at the
/// same rate and the buffer's jumps are symmetric about V_A/2): within 0.05 degC, the
/// scatter of the levels' means near the zero (README, "u~ and T_set": interpolation is off by
/// 0.049 degC; the least-squares estimator used here does better).
#[test]
fn set_point_matches_the_gate_crossing() {
    let p = RegulatorParams::default();
    let c = curve();
    let t_set = averaged::t_set(&c).unwrap();
    let crossing = averaged::gate_crossing(&p, 0.0, 100.0).unwrap();
    assert!(
        (t_set - crossing).abs() < 0.05,
        "T_set {t_set} vs crossing {crossing}"
    );
    // DESIGN.md 3.1: the 470 k thermistor puts the crossing at the paper's 39.84 degC.
    assert!((crossing - 39.84).abs() < 0.02, "crossing {crossing}");
}

#[test]
fn ubar_is_increasing_and_sigmoidal() {
    let c = curve();
    for w in c.u_mean.windows(2) {
        assert!(w[1] > w[0] - 1e-9, "u~ not increasing: {w:?}");
    }
    // Bounded by the buffer's range [0, V_A] shifted by V_A/2.
    assert!(c.u_mean.iter().all(|u| u.abs() < 1.0));
}

#[test]
fn tuning_is_derived_not_hard_coded() {
    let p = RegulatorParams::default();
    let plant = PlantParams::default();
    let c = curve();
    let t = averaged::tune(&c, &p, &plant, 10.0).unwrap();
    // c = B'(u) * slope, with B'(u) = gain * (1 + R4/R5) * R10/(R9 + R10) = 2 * 11 * 10/11.
    assert!((averaged::b_of_u(&p, &plant, 1.0) - 20.0).abs() < 1e-12);
    assert!((t.c_per_s - 20.0 * t.slope_u_per_degc).abs() < 1e-12);
    assert!((t.k_tuned - plant.alpha / t.c_per_s).abs() < 1e-12);
    // A different plant gain changes c and K in proportion.
    let plant2 = PlantParams { gain: 4.0, ..plant };
    let t2 = averaged::tune(&c, &p, &plant2, 10.0).unwrap();
    assert!((t2.c_per_s / t.c_per_s - 2.0).abs() < 1e-12);
    eprintln!("{t:?}");
}

/// Scatter (V) of u~'s level means about a local quadratic fit over the levels within
/// `half_width` degC of `t0`: the averaging noise of one 20 s level.
fn level_scatter(c: &averaged::UbarCurve, t0: f64, half_width: f64) -> f64 {
    let pts: Vec<(f64, f64)> =
        c.t.iter()
            .zip(&c.u_mean)
            .filter(|(t, _)| (*t - t0).abs() <= half_width)
            .map(|(t, u)| (t - t0, *u))
            .collect();
    // Least squares for u = a + b x + q x^2 by the normal equations (3x3, Cramer's rule).
    let s = |k: i32| pts.iter().map(|(x, _)| x.powi(k)).sum::<f64>();
    let r = |k: i32| pts.iter().map(|(x, u)| u * x.powi(k)).sum::<f64>();
    let m = [[s(0), s(1), s(2)], [s(1), s(2), s(3)], [s(2), s(3), s(4)]];
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(m);
    let rhs = [r(0), r(1), r(2)];
    let coef: Vec<f64> = (0..3)
        .map(|col| {
            let mut mc = m;
            for row in 0..3 {
                mc[row][col] = rhs[row];
            }
            det(mc) / d
        })
        .collect();
    let ss: f64 = pts
        .iter()
        .map(|(x, u)| (u - coef[0] - coef[1] * x - coef[2] * x * x).powi(2))
        .sum();
    (ss / (pts.len() as f64 - 3.0)).sqrt()
}

/// The ratio f2/f1 of the feedback neurons' model-B rates at core temperature `t`.
fn rate_ratio(p: &RegulatorParams, t: f64) -> f64 {
    let i = thermoreg::circuit::charge_currents(p, t, t);
    i[1] / i[0]
}

/// With K = 0 and constant T_amb, the closed loop settles where the averaged model puts it.
///
/// The averaged equilibrium solves `alpha (T_amb - T) = B(u~(T))` with the measured curve.
/// The simulation differs from it by the averaging error: a shift `du` of the loop's mean u
/// against the curve moves the equilibrium by `B'(u) du / (alpha + c)`. `du` is measured: the
/// level means of u~ scatter by `sigma` about a smooth (quadratic) fit — the phase effect of
/// README "u~ and T_set" — and the closed loop's own mean is one more such sample, so
/// `|du| <= 4 sigma`.
///
/// One more effect is larger than that scatter: the closed loop can *lock* the two feedback
/// neurons at a rational rate ratio f2:f1 = p:q (the buffer's phase-dependent mean acts back
/// on T and so on the rates: an Arnold tongue). Model B at T_amb = 30 locks at 7:5 and at
/// T_amb = 45 at 5:6 (ratio within 2e-6 of p/q). A locked loop sits at the resonance
/// temperature T_pq, computed here independently from the closed-form rates, so the bound is
/// then `|T_pq - T_avg|` (plus 2e-3 degC for the lock's own wander).
/// The paper's linear `e* = alpha/(alpha + c) d` adds its linearization error (the difference
/// between the two averaged equilibria) to the bound.
#[test]
fn closed_loop_steady_state_matches_the_averaged_equilibrium() {
    use thermoreg::models::SolverOptions;
    use thermoreg::scenarios;
    let p = RegulatorParams::default();
    let plant = PlantParams::default();
    let c = curve();
    let tuning = averaged::tune(&c, &p, &plant, 10.0).unwrap();
    let mut locked = 0;
    for t_amb in [20.0, 30.0, 45.0, 55.0] {
        let run = scenarios::closed_loop(
            thermoreg::SpikeModel::B,
            &p,
            &plant,
            t_amb,
            &|_| t_amb,
            90.0,
            1e-3,
            &SolverOptions::default(),
            &mut |_| {},
        )
        .unwrap();
        let tail: Vec<f64> = run
            .samples
            .iter()
            .filter(|s| s.t >= 10.0)
            .map(|s| s.t_core)
            .collect();
        let t_sim = tail.iter().sum::<f64>() / tail.len() as f64;
        let e_sim = t_sim - tuning.t_set_c;
        let t_avg = averaged::equilibrium_nonlinear(&c, &p, &plant, t_amb, 0.0);
        let e_nonlinear = t_avg - tuning.t_set_c;
        let d = t_amb - tuning.t_set_c;
        let e_linear = averaged::e_star_feedback(plant.alpha, tuning.c_per_s, d);
        let sigma = level_scatter(&c, t_avg, 5.0);
        let mut bound =
            averaged::b_of_u(&p, &plant, 1.0) * 4.0 * sigma / (plant.alpha + tuning.c_per_s);
        // Locked at a low-order rational ratio? Then find T_pq by bisection on the rates.
        let r = rate_ratio(&p, t_sim);
        if let Some((num, den)) = (1..=12)
            .map(|q| ((r * f64::from(q)).round(), f64::from(q)))
            .find(|(num, den)| (r - num / den).abs() < 1e-5)
        {
            let target = num / den;
            let (mut lo, mut hi) = (t_sim - 1.0, t_sim + 1.0);
            // The ratio f2/f1 falls as T rises (warm neuron speeds up, cold slows down).
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if rate_ratio(&p, mid) > target {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let t_pq = 0.5 * (lo + hi);
            assert!(
                (t_sim - t_pq).abs() < 2e-3,
                "T_amb {t_amb}: locked at {num}:{den} but T {t_sim} vs T_pq {t_pq}"
            );
            bound = bound.max((t_pq - t_avg).abs() + 2e-3);
            locked += 1;
            eprintln!("T_amb {t_amb}: locked at f2:f1 = {num}:{den}, T_pq {t_pq:.4}");
        }
        eprintln!(
            "T_amb {t_amb}: e_sim {e_sim:.4}, averaged {e_nonlinear:.4}, linear e* {e_linear:.4}, sigma {sigma:.2e} V, bound {bound:.4}"
        );
        assert!(
            (e_sim - e_nonlinear).abs() < bound,
            "T_amb {t_amb}: {e_sim} vs {e_nonlinear} (bound {bound})"
        );
        let linearization = (e_linear - e_nonlinear).abs();
        assert!(
            (e_sim - e_linear).abs() < bound + linearization,
            "T_amb {t_amb}: {e_sim} vs {e_linear}"
        );
    }
    // The locking is what the bound's second case is for: it must actually occur here.
    assert!(locked >= 1);
}
