//! The Peltier actuator A(V_out) of eq. 1; section V takes `A(V) = 2 V`.

use crate::params::PlantParams;

pub fn a(p: &PlantParams, v_out: f64) -> f64 {
    p.gain * v_out
}
