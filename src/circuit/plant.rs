//! The thermal plant, eq. 1: `dT/dt = alpha (T_amb - T) - A(V_out)` (eq. simpleT's sign is a
//! typo, DESIGN.md 3.2).

use crate::params::PlantParams;

pub fn dt(p: &PlantParams, t: f64, t_amb: f64, v_out: f64) -> f64 {
    p.alpha * (t_amb - t) - super::actuator::a(p, v_out)
}

/// Exact solution of eq. 1 over a step `h` with `T_amb` and `V_out` held:
/// `T(h) = T_eq + (T0 - T_eq) e^{-alpha h}`, `T_eq = T_amb - A(V_out)/alpha`. Written with
/// `expm1` so that tiny steps lose no digits.
pub fn advance_exact(p: &PlantParams, t0: f64, t_amb: f64, v_out: f64, h: f64) -> f64 {
    let t_eq = t_amb - super::actuator::a(p, v_out) / p.alpha;
    t0 + (t_eq - t0) * -(-p.alpha * h).exp_m1()
}
