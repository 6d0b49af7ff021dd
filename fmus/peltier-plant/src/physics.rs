//! Physics of the Peltier plant: a core mass cooled or heated by a Peltier (thermoelectric)
//! module whose hot side sits on a heat sink; both masses exchange heat with the ambient.
//!
//! States (degC at the interface, kelvin only inside the Seebeck terms): the core temperature
//! `T` (the module's cold plate is bonded to the core, `T_c = T`) and the heat-sink temperature
//! `T_hs` (the hot plate is bonded to the sink, `T_h = T_hs`).
//!
//! The module is driven in current mode: the regulator's `V_out` commands a current through a
//! driver with transresistance `R_el` and a voltage limit `V_max`,
//! `I = clamp(V_out, -V_max, V_max) / R_el`. A current-mode driver makes `I` independent of the
//! module's Seebeck back-EMF, so the current is held over a communication step like `V_out`.
//!
//! Heat flows of the module (the standard thermoelectric model: Peltier/Seebeck, Joule and
//! conduction terms; `T_c`, `T_h` in kelvin, `I > 0` pumps heat from the core to the sink):
//!
//! ```text
//! Q_c = S I T_c - R_pe I^2 / 2 - K_th (T_h - T_c)     heat drawn from the core (W)
//! Q_h = S I T_h + R_pe I^2 / 2 - K_th (T_h - T_c)     heat released into the sink (W)
//! P_el = Q_h - Q_c = S I (T_h - T_c) + R_pe I^2       electrical power (W)
//! ```
//!
//! Energy balances of the two masses:
//!
//! ```text
//! C_core dT/dt    = alpha_amb (T_amb - T)   - Q_c
//! C_hs   dT_hs/dt = G_hs      (T_amb - T_hs) + Q_h
//! ```
//!
//! With `V_out` and `T_amb` held over a step, `I` is constant and both balances are linear in
//! `(T, T_hs)` with constant coefficients: `x' = A x + b`. [`advance_exact`] applies the exact
//! solution `x(h) = x_eq + exp(A h) (x(0) - x_eq)` (2x2 matrix exponential in closed form), so
//! results do not depend on how the master cuts time into steps, up to rounding.
//!
//! [`PeltierParams::validate`] requires the linear system to be stable for every admissible
//! current (`|I| <= V_max / R_el`): then `A` has two distinct or equal negative real eigenvalues
//! (its off-diagonal entries have the same sign), `x_eq` exists, and the closed form applies.

use serde::{Deserialize, Serialize};
use thermoreg::params::Range;
/// degC to kelvin: `T[K] = T[degC] + KELVIN_OFFSET`.
pub use thermoreg::params::KELVIN_OFFSET;

// The documented ranges, with the physics crate's `Range` (its messages and their wording):
// data-sheet orders of magnitude of thermoelectric modules, drivers and heat sinks, widened by
// decades; the defaults (PeltierParams::default) and every value the systems and tests use lie
// well inside.

/// S (V/K), the whole module: Bi2Te3 gives about 0.4 mV/K per couple, so 0.05 V/K for the
/// default 127 couples; 1 V/K would take some 2500. S >= 0 fixes the sign convention shared
/// with ThermalPlant (V_out > 0 cools the core).
pub const SEEBECK: Range = Range::closed(
    0.0,
    1.0,
    "V/K",
    "about 0.4 mV/K per couple, 0.05 V/K for 127 couples; >= 0: V_out > 0 cools",
);
/// R_pe (Ohm): modules of the data sheets have 0.5..10 Ohm.
pub const MODULE_RESISTANCE: Range = Range::closed(
    1e-3,
    1e3,
    "Ohm",
    "modules have 0.5 to 10 Ohm; from one couple to the largest module",
);
/// K_th (W/K); 0 is the admissible idealization of no conduction through the module.
pub const MODULE_CONDUCTANCE: Range = Range::closed(
    0.0,
    1e3,
    "W/K",
    "modules conduct some 0.1 to 2 W/K between their plates; 0 is the ideal module",
);
/// R_el (Ohm): `I = V / R_el`, from 1000 A/V to 1 uA/V.
pub const TRANSRESISTANCE: Range = Range::closed(
    1e-3,
    1e6,
    "Ohm",
    "a current driver of 1000 A/V to 1 uA/V; default 2 Ohm (6 A at 12 V)",
);
/// V_max (V): positive (the limit is `[-V_max, V_max]`) and within the range of V_out.
pub const VOLTAGE_LIMIT: Range = Range::above(
    0.0,
    1000.0,
    "V",
    "a driver input limit, positive and within V_out's range; default 12 V",
);
/// C_core, C_hs (J/K): from some milligrams of water (1 mJ/K) to a building's mass (1 GJ/K).
pub const HEAT_CAPACITY: Range = Range::closed(
    1e-3,
    1e9,
    "J/K",
    "from a milligram-scale sample to a building; defaults 7.5 and 20 J/K",
);
/// alpha_amb, G_hs (W/K): from a vacuum-insulated part to a water-cooled block, and beyond.
pub const CONDUCTANCE: Range = Range::closed(
    1e-6,
    1e6,
    "W/K",
    "a thermal conductance from 1 uW/K to 1 MW/K; defaults 0.5 and 10 W/K",
);
/// T_start, T_hs_start, T_amb (degC). The model takes S, R_pe and K_th constant, which holds
/// for Bi2Te3 modules only within about -100..200 degC; high-temperature modules are rated to
/// about 200 degC (their solder).
pub const TEMPERATURE: Range = Range::closed(
    -100.0,
    200.0,
    "degC",
    "S, R_pe, K_th are taken constant, as for Bi2Te3 modules within about -100..200 degC",
);
/// V_out (V), the regulator's amplifier output (eq. vout of the paper): within some ten volts;
/// 1000 V admits other controllers and refuses absurd values. Beyond +-V_max the driver
/// limits it, as modelled (`current`): that is physics, not a range violation.
pub const V_OUT: Range = Range::closed(
    -1000.0,
    1000.0,
    "V",
    "the regulator's amplifier output stays within some ten volts",
);

/// Parameters of the Peltier plant. Defaults: see [`PeltierParams::default`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PeltierParams {
    /// Seebeck coefficient of the module, all couples together (V/K).
    pub seebeck: f64,
    /// Electrical resistance of the module (Ohm), Joule term.
    pub r_pe: f64,
    /// Thermal conductance of the module between its plates (W/K), conduction term.
    pub k_th: f64,
    /// Transresistance of the current driver (Ohm): `I = clamp(V_out) / R_el`.
    pub r_el: f64,
    /// Voltage limit of the driver input (V): `V_out` is clamped to `[-V_max, V_max]`.
    pub v_max: f64,
    /// Heat capacity of the core (J/K).
    pub c_core: f64,
    /// Thermal conductance core <-> ambient (W/K).
    pub alpha_amb: f64,
    /// Heat capacity of the heat sink (J/K).
    pub c_hs: f64,
    /// Thermal conductance heat sink <-> ambient (W/K).
    pub g_hs: f64,
}

impl Default for PeltierParams {
    /// A small 127-couple module (S = 0.05 V/K, R_pe = 2 Ohm, K_th = 0.5 W/K, the data-sheet
    /// order of a 6 A module) with a 12 V, 6 A current driver (R_el = 2 Ohm), and masses chosen
    /// so that the unchanged regulator, built for the paper's plant, regulates it:
    ///
    /// - static small-signal gain at T_set = 39.8 degC: `dT/dV_out = -7.6 K/V` (pumping
    ///   `S T_c / R_el = 7.8 W/V` against `alpha_amb + K_th = 1.0 W/K`, less what returns from
    ///   the sink; the paper plant has `gain / alpha = 1 K/V`), so the loop is stiffer;
    /// - holding T = 39.8 degC takes V_out = -2.4 V at T_amb = 20 degC and +3.0 V at 60 degC
    ///   (-4.5 V and +7.1 V at 0 and 80 degC), inside both the driver's 12 V limit and the
    ///   regulator's feedback range of +-10 V, so regulation does not rest on feedforward;
    /// - the core is slow, `C_core / (alpha_amb + K_th) = 7.5 s` (eigenvalues of the balances
    ///   -0.13 and -0.53 1/s at V_out = 0), because near T_set the regulator's V_out carries
    ///   spike-quantization noise of about +-0.5 V: a core as fast as the paper plant's (0.5 s)
    ///   turned it, through the 7.6 K/V gain, into a ripple of 0.43 K (standard deviation
    ///   about a 10 s mean, 800 s ramp at 1 ms) against 0.08 K with the defaults.
    ///
    /// The heat sink (C_hs = 20 J/K, G_hs = 10 W/K: a finned sink with a fan) has a 2 s time
    /// constant and runs 1.6 K above ambient at the 60 degC operating point.
    fn default() -> Self {
        Self {
            seebeck: 0.05,
            r_pe: 2.0,
            k_th: 0.5,
            r_el: 2.0,
            v_max: 12.0,
            c_core: 7.5,
            alpha_amb: 0.5,
            c_hs: 20.0,
            g_hs: 10.0,
        }
    }
}

/// The plant's state: core and heat-sink temperatures (degC).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlantState {
    /// Core temperature T = T_c (degC).
    pub t: f64,
    /// Heat-sink temperature T_hs = T_h (degC).
    pub t_hs: f64,
}

/// `x' = A x + b` of the two balances at a fixed current, in 1/s and K/s.
#[derive(Debug, Clone, Copy, PartialEq)]
struct LinearSystem {
    a11: f64,
    a12: f64,
    a21: f64,
    a22: f64,
    b1: f64,
    b2: f64,
}

impl PeltierParams {
    /// Checks every parameter, naming the first that breaks its rule: each lies in its
    /// documented range, then the balances must be stable at the driver's limit.
    pub fn validate(&self) -> Result<(), String> {
        for (name, value, range) in [
            ("S", self.seebeck, SEEBECK),
            ("R_pe", self.r_pe, MODULE_RESISTANCE),
            ("K_th", self.k_th, MODULE_CONDUCTANCE),
            ("R_el", self.r_el, TRANSRESISTANCE),
            ("V_max", self.v_max, VOLTAGE_LIMIT),
            ("C_core", self.c_core, HEAT_CAPACITY),
            ("alpha_amb", self.alpha_amb, CONDUCTANCE),
            ("C_hs", self.c_hs, HEAT_CAPACITY),
            ("G_hs", self.g_hs, CONDUCTANCE),
        ] {
            range.check(name, value)?;
        }
        // The Seebeck term S I T of each balance is linear in its own temperature: at a large
        // current of either sign it feeds back positively (thermal runaway of the model). The
        // determinant of A is concave in I and its trace linear, so stability at both ends of
        // the admissible current range implies it for every current in between.
        let i_max = self.v_max / self.r_el;
        for i in [-i_max, i_max] {
            let g_core = self.core_conductance(i);
            let g_sink = self.sink_conductance(i);
            let det = g_core * g_sink - self.k_th * self.k_th;
            if g_core <= 0.0 || g_sink <= 0.0 || det <= 0.0 {
                return Err(format!(
                    "invalid parameters: at the driver's current limit I = {i} A (V_max / R_el) \
                     the Seebeck feedback S I = {} W/K outweighs the conductances \
                     (alpha_amb + K_th = {}, G_hs + K_th = {} W/K): the plant would run away; \
                     lower V_max or S, or raise R_el, alpha_amb or G_hs",
                    self.seebeck * i,
                    self.alpha_amb + self.k_th,
                    self.g_hs + self.k_th
                ));
            }
        }
        Ok(())
    }

    /// The module current (A) that the driver makes of `v_out`: the voltage limit, then the
    /// transresistance.
    ///
    /// Written out rather than `f64::clamp`, which panics when `-V_max > V_max` or `V_max` is
    /// NaN (the current getter after a refused initialization panicked there). For a
    /// valid `V_max` the result is `clamp`'s, bit for bit (NaN stays NaN).
    pub fn current(&self, v_out: f64) -> f64 {
        let limited = if v_out < -self.v_max {
            -self.v_max
        } else if v_out > self.v_max {
            self.v_max
        } else {
            v_out
        };
        limited / self.r_el
    }

    /// Effective conductance (W/K) pulling the core towards its equilibrium at current `i`:
    /// ambient exchange, module conduction, and the Seebeck term's own dependence on T_c.
    fn core_conductance(&self, i: f64) -> f64 {
        self.alpha_amb + self.k_th + self.seebeck * i
    }

    /// Same for the heat sink: the Seebeck term S I T_h heats the sink more the hotter it is.
    fn sink_conductance(&self, i: f64) -> f64 {
        self.g_hs + self.k_th - self.seebeck * i
    }

    /// The balances at current `i` written as `x' = A x + b` (x in degC).
    fn linear_system(&self, i: f64, t_amb: f64) -> LinearSystem {
        let joule_half = 0.5 * self.r_pe * i * i;
        let peltier_offset = self.seebeck * i * KELVIN_OFFSET;
        LinearSystem {
            a11: -self.core_conductance(i) / self.c_core,
            a12: self.k_th / self.c_core,
            a21: self.k_th / self.c_hs,
            a22: -self.sink_conductance(i) / self.c_hs,
            b1: (self.alpha_amb * t_amb - peltier_offset + joule_half) / self.c_core,
            b2: (self.g_hs * t_amb + peltier_offset + joule_half) / self.c_hs,
        }
    }
}

/// Heat drawn from the core by the module (W) at current `i`, cold side `t_c`, hot side `t_h`
/// (degC).
pub fn cold_side_heat(p: &PeltierParams, i: f64, t_c: f64, t_h: f64) -> f64 {
    p.seebeck * i * (t_c + KELVIN_OFFSET) - 0.5 * p.r_pe * i * i - p.k_th * (t_h - t_c)
}

/// Heat released by the module into the heat sink (W).
pub fn hot_side_heat(p: &PeltierParams, i: f64, t_c: f64, t_h: f64) -> f64 {
    p.seebeck * i * (t_h + KELVIN_OFFSET) + 0.5 * p.r_pe * i * i - p.k_th * (t_h - t_c)
}

/// Electrical power taken by the module (W): `Q_h - Q_c`.
pub fn electrical_power(p: &PeltierParams, i: f64, t_c: f64, t_h: f64) -> f64 {
    p.seebeck * i * (t_h - t_c) + p.r_pe * i * i
}

/// `(dT/dt, dT_hs/dt)` (K/s) straight from the two energy balances.
pub fn derivatives(p: &PeltierParams, x: PlantState, t_amb: f64, v_out: f64) -> (f64, f64) {
    let i = p.current(v_out);
    let q_c = cold_side_heat(p, i, x.t, x.t_hs);
    let q_h = hot_side_heat(p, i, x.t, x.t_hs);
    (
        (p.alpha_amb * (t_amb - x.t) - q_c) / p.c_core,
        (p.g_hs * (t_amb - x.t_hs) + q_h) / p.c_hs,
    )
}

/// The steady state at held inputs: `A x_eq + b = 0` (Cramer's rule). Requires validated
/// parameters (then `det A > 0`).
pub fn equilibrium(p: &PeltierParams, t_amb: f64, v_out: f64) -> PlantState {
    let s = p.linear_system(p.current(v_out), t_amb);
    let det = s.a11 * s.a22 - s.a12 * s.a21;
    PlantState {
        t: (s.a12 * s.b2 - s.a22 * s.b1) / det,
        t_hs: (s.a21 * s.b1 - s.a11 * s.b2) / det,
    }
}

/// Advances the state by `h` seconds with `t_amb` and `v_out` held: the exact solution
/// `x(h) = x_eq + exp(A h) (x(0) - x_eq)`. Requires validated parameters.
///
/// `exp(A h)` of a 2x2 matrix with real eigenvalues `l2 <= l1 < 0` is
/// `c0 I + c1 (A - m I)`, `m = tr A / 2`, `q = (l1 - l2) / 2`,
/// `c0 = (e^{l1 h} + e^{l2 h}) / 2`, `c1 = (e^{l1 h} - e^{l2 h}) / (2 q)`. `c1` is evaluated as
/// `-e^{l1 h} expm1(-2 q h) / (2 q)`, which has no cancellation as `q -> 0` (limit `h e^{m h}`)
/// and no overflow for long steps (both exponentials decay).
pub fn advance_exact(
    p: &PeltierParams,
    x: PlantState,
    t_amb: f64,
    v_out: f64,
    h: f64,
) -> PlantState {
    let s = p.linear_system(p.current(v_out), t_amb);
    let x_eq = equilibrium(p, t_amb, v_out);
    let m = 0.5 * (s.a11 + s.a22);
    let half_diff = 0.5 * (s.a11 - s.a22);
    // a12 a21 >= 0 (both K_th / C), so q is real: the eigenvalues m +- q are real.
    let q = (half_diff * half_diff + s.a12 * s.a21).sqrt();
    let det = s.a11 * s.a22 - s.a12 * s.a21;
    // l2 = m - q has no cancellation (both terms negative); l1 from l1 l2 = det.
    let l2 = m - q;
    let l1 = det / l2;
    let e1 = (l1 * h).exp();
    let e2 = (l2 * h).exp();
    let c0 = 0.5 * (e1 + e2);
    let c1 = if q > 0.0 {
        -e1 * (-2.0 * q * h).exp_m1() / (2.0 * q)
    } else {
        h * e1
    };
    let d1 = x.t - x_eq.t;
    let d2 = x.t_hs - x_eq.t_hs;
    // (A - m I) = [[half_diff, a12], [a21, -half_diff]].
    PlantState {
        t: x_eq.t + c0 * d1 + c1 * (half_diff * d1 + s.a12 * d2),
        t_hs: x_eq.t_hs + c0 * d2 + c1 * (s.a21 * d1 - half_diff * d2),
    }
}

#[cfg(test)]
mod tests {
    //! Against closed forms that do not use the matrix exponential of `advance_exact`:
    //! decoupled and symmetric cases (scalar exponentials), the steady state from the energy
    //! balances, and a fine RK4 integration of `derivatives` (written from Q_c, Q_h directly).

    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    /// Classic RK4 on `derivatives`, `n` steps over `h`: an independent numerical reference.
    fn rk4(
        p: &PeltierParams,
        mut x: PlantState,
        t_amb: f64,
        v_out: f64,
        h: f64,
        n: usize,
    ) -> PlantState {
        let dt = h / n as f64;
        let f = |x: PlantState| derivatives(p, x, t_amb, v_out);
        let add = |x: PlantState, k: (f64, f64), c: f64| PlantState {
            t: x.t + c * k.0,
            t_hs: x.t_hs + c * k.1,
        };
        for _ in 0..n {
            let k1 = f(x);
            let k2 = f(add(x, k1, dt / 2.0));
            let k3 = f(add(x, k2, dt / 2.0));
            let k4 = f(add(x, k3, dt));
            x = PlantState {
                t: x.t + dt / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0),
                t_hs: x.t_hs + dt / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1),
            };
        }
        x
    }

    #[test]
    fn defaults_are_valid() {
        assert_eq!(PeltierParams::default().validate(), Ok(()));
    }

    #[test]
    fn zero_voltage_without_conduction_is_two_pure_exponential_relaxations() {
        // I = 0 and K_th = 0: each mass relaxes alone to T_amb with rate conductance/capacity.
        let p = PeltierParams {
            k_th: 0.0,
            ..PeltierParams::default()
        };
        let x0 = PlantState {
            t: 45.0,
            t_hs: 30.0,
        };
        for h in [1e-3, 0.37, 2.0, 50.0] {
            let x = advance_exact(&p, x0, 20.0, 0.0, h);
            let t = 20.0 + 25.0 * (-p.alpha_amb / p.c_core * h).exp();
            let t_hs = 20.0 + 10.0 * (-p.g_hs / p.c_hs * h).exp();
            // Values of order 40 degC: a few ulps (1e-14) of rounding in the closed form.
            assert!(close(x.t, t, 1e-12), "h = {h}: T = {} vs {t}", x.t);
            assert!(
                close(x.t_hs, t_hs, 1e-12),
                "h = {h}: T_hs = {} vs {t_hs}",
                x.t_hs
            );
        }
    }

    #[test]
    fn zero_voltage_symmetric_masses_relax_in_sum_and_difference_modes() {
        // Equal capacities and conductances: the mean relaxes with alpha/C, the difference
        // with (alpha + 2 K_th)/C, both pure exponentials (the eigenvectors of A).
        let p = PeltierParams {
            c_core: 3.0,
            c_hs: 3.0,
            alpha_amb: 1.2,
            g_hs: 1.2,
            k_th: 0.8,
            ..PeltierParams::default()
        };
        let x0 = PlantState {
            t: 50.0,
            t_hs: 10.0,
        };
        let t_amb = 25.0;
        for h in [0.01, 1.0, 7.5] {
            let x = advance_exact(&p, x0, t_amb, 0.0, h);
            let mean = t_amb + (30.0 - t_amb) * (-1.2 / 3.0 * h).exp();
            let diff = 40.0 * (-(1.2 + 1.6) / 3.0 * h).exp();
            assert!(close(x.t, mean + diff / 2.0, 1e-12), "h = {h}: T = {}", x.t);
            assert!(
                close(x.t_hs, mean - diff / 2.0, 1e-12),
                "h = {h}: T_hs = {}",
                x.t_hs
            );
        }
    }

    #[test]
    fn constant_current_reaches_the_steady_state_of_the_energy_balances() {
        let p = PeltierParams::default();
        for (t_amb, v_out) in [(60.0, 3.0), (20.0, -2.4), (40.0, 11.0), (0.0, -12.0)] {
            // 1000 s = 90 time constants of the slowest mode (11 s at -12 V): no transient left.
            let x = advance_exact(
                &p,
                PlantState {
                    t: 25.0,
                    t_hs: 25.0,
                },
                t_amb,
                v_out,
                1000.0,
            );
            let i = p.current(v_out);
            let q_c = cold_side_heat(&p, i, x.t, x.t_hs);
            let q_h = hot_side_heat(&p, i, x.t, x.t_hs);
            // Each balance holds (W); residuals are rounding of terms of order S I T = 100 W.
            assert!(
                close(p.alpha_amb * (t_amb - x.t), q_c, 1e-10),
                "core balance"
            );
            assert!(close(p.g_hs * (x.t_hs - t_amb), q_h, 1e-10), "sink balance");
            // First law: what goes to the ambient is the electrical power.
            let to_ambient = p.alpha_amb * (x.t - t_amb) + p.g_hs * (x.t_hs - t_amb);
            assert!(close(
                to_ambient,
                electrical_power(&p, i, x.t, x.t_hs),
                1e-10
            ));
            let eq = equilibrium(&p, t_amb, v_out);
            assert!(close(x.t, eq.t, 1e-11) && close(x.t_hs, eq.t_hs, 1e-11));
        }
    }

    #[test]
    fn default_operating_points_hold_t_set_as_documented() {
        // PeltierParams::default's claims, to the digits quoted there.
        let p = PeltierParams::default();
        assert!(close(equilibrium(&p, 20.0, -2.386).t, 39.8, 0.01));
        assert!(close(equilibrium(&p, 60.0, 2.966).t, 39.8, 0.01));
        assert!(close(equilibrium(&p, 0.0, -4.48).t, 39.8, 0.01));
        assert!(close(equilibrium(&p, 80.0, 7.08).t, 39.8, 0.01));
        let sink = equilibrium(&p, 60.0, 2.966).t_hs;
        assert!(close(sink - 60.0, 1.6, 0.05), "sink rise {}", sink - 60.0);
        // dT/dV_out by a central difference of the steady state (linear in V_out near 0 up
        // to the I^2 Joule term, whose contribution cancels in the central difference).
        let gain = (equilibrium(&p, 39.8, 1e-3).t - equilibrium(&p, 39.8, -1e-3).t) / 2e-3;
        assert!(close(gain, -7.6, 0.05), "gain {gain}");
    }

    #[test]
    fn exact_step_agrees_with_fine_rk4_on_the_balances() {
        let p = PeltierParams::default();
        let x0 = PlantState {
            t: 20.0,
            t_hs: 33.0,
        };
        for (t_amb, v_out, h) in [(60.0, 7.0, 3.0), (20.0, -9.0, 1.5), (35.0, 0.5, 0.2)] {
            let exact = advance_exact(&p, x0, t_amb, v_out, h);
            // RK4 with dt = h/20000 <= 1.5e-4 s against the fastest mode (about 0.55 1/s):
            // global error of order (dt * 2.5)^4 * 40 K < 1e-12, plus rounding of 2e4 steps.
            let reference = rk4(&p, x0, t_amb, v_out, h, 20_000);
            assert!(
                close(exact.t, reference.t, 1e-10),
                "T {} vs {}",
                exact.t,
                reference.t
            );
            assert!(close(exact.t_hs, reference.t_hs, 1e-10));
        }
    }

    #[test]
    fn steps_compose_like_one_step() {
        let p = PeltierParams::default();
        let x0 = PlantState {
            t: 30.0,
            t_hs: 28.0,
        };
        let once = advance_exact(&p, x0, 50.0, 3.0, 10.0);
        let mut x = x0;
        for _ in 0..10_000 {
            x = advance_exact(&p, x, 50.0, 3.0, 1e-3);
        }
        // 1e4 compositions, each a few ulps of 40 degC: bound 1e-10.
        assert!(close(x.t, once.t, 1e-10) && close(x.t_hs, once.t_hs, 1e-10));
    }

    #[test]
    fn voltage_limit_clamps_the_current() {
        let p = PeltierParams::default();
        assert_eq!(p.current(20.0), p.current(12.0));
        assert_eq!(p.current(-1e9), -6.0);
        assert_eq!(p.current(3.0), 1.5);
        let x0 = PlantState {
            t: 40.0,
            t_hs: 40.0,
        };
        assert_eq!(
            advance_exact(&p, x0, 30.0, 50.0, 1.0),
            advance_exact(&p, x0, 30.0, 12.0, 1.0)
        );
    }

    #[test]
    fn current_never_panics_and_equals_clamp_where_clamp_is_defined() {
        // f64::clamp panicked for V_max < 0 or NaN (the getter of I after a refused
        // initialization).
        for v_max in [-1.0, f64::NAN, f64::NEG_INFINITY] {
            let p = PeltierParams {
                v_max,
                ..PeltierParams::default()
            };
            let _ = p.current(3.0);
        }
        let p = PeltierParams::default();
        for v in [-13.0, -12.0, -0.0, 0.0, 1.5, 12.0, 1e300, f64::NAN] {
            assert_eq!(
                p.current(v).to_bits(),
                (v.clamp(-p.v_max, p.v_max) / p.r_el).to_bits(),
                "{v}"
            );
        }
    }

    #[test]
    fn positive_voltage_cools_the_core_and_warms_the_sink() {
        let p = PeltierParams::default();
        let x0 = PlantState {
            t: 40.0,
            t_hs: 40.0,
        };
        let (d_core, d_sink) = derivatives(&p, x0, 40.0, 2.0);
        assert!(d_core < 0.0 && d_sink > 0.0);
        let (d_core, _) = derivatives(&p, x0, 40.0, -2.0);
        assert!(d_core > 0.0);
    }

    #[test]
    fn invalid_parameters_are_named() {
        let bad = |f: fn(&mut PeltierParams), needle: &str| {
            let mut p = PeltierParams::default();
            f(&mut p);
            let e = p.validate().expect_err(needle);
            assert!(e.contains(needle), "{e}");
        };
        bad(
            |p| p.c_core = 0.0,
            "`C_core` = 0: outside its range [0.001, 1e9] J/K",
        );
        bad(|p| p.r_el = -1.0, "`R_el`");
        bad(
            |p| p.seebeck = -0.01,
            "`S` = -0.01: outside its range [0, 1] V/K",
        );
        bad(|p| p.k_th = f64::NAN, "`K_th` = NaN: must be finite");
        bad(|p| p.v_max = f64::INFINITY, "`V_max`");
        bad(
            |p| p.v_max = -1.0,
            "`V_max` = -1: outside its range (0, 1000] V",
        );
        // S I_max = 0.5 * 60 = 30 W/K > alpha_amb + K_th: the core would run away when heated.
        bad(
            |p| {
                p.seebeck = 0.5;
                p.r_el = 0.2;
            },
            "run away",
        );
    }
}
