//! One neuron's phase in closed form (eq. neuron with the charge current held).
//!
//! A phase is anchored at the instant it began (or at the last change of inputs): the anchor
//! time and voltage determine the voltage at any later time and the instant of the phase's
//! end, without reference to the step boundaries at which the engine happens to look. This is
//! what makes spike times independent of the communication step size.

use serde::{Deserialize, Serialize};

/// What a neuron is doing between events.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum NeuronMode {
    /// Not part of the circuit (neurons 3, 4 without feedforward): no events, V frozen.
    Absent,
    /// Output switch off: `V(t) = V_anchor + (I_FET / C_i)(t - t_anchor)`, linear; the phase
    /// ends when V reaches V_on.
    Charging,
    /// Model A only, output switch on: `V(t) = V_inf + (V_anchor - V_inf) e^{-(t - t_anchor)/(R5 C_i)}`
    /// with `V_inf = I_FET R5`; the phase ends when V reaches V_off (never if `V_inf >= V_off`).
    Discharging,
}

/// A neuron's phase: its mode and the anchor from which the closed form is evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NeuronPhase {
    pub mode: NeuronMode,
    /// Time (s) at which the phase began or was last re-anchored.
    pub t_anchor: f64,
    /// Capacitor voltage (V) at `t_anchor`.
    pub v_anchor: f64,
}

/// The held-input closed-form constants of one neuron.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeuronRates {
    /// Charging slope `I_FET / C_i` (V/s).
    pub slope: f64,
    /// `(V_on - V_off) / slope`: the charge time after a reset, the same expression as
    /// [`phase_end`] evaluates for `V_anchor = V_off`, so both give identical bits.
    pub charge_from_off: f64,
    /// Discharge target `V_inf = I_FET R5` (V).
    pub v_inf: f64,
    /// Discharge time constant `R5 C_i` (s).
    pub tau: f64,
    /// Discharge time from V_on to V_off (s), infinite if the discharge never ends. Model A
    /// only: model B never discharges (its spikes are instantaneous), so [`Self::new_b`] leaves
    /// it infinite and saves the logarithm on every change of input.
    pub discharge_from_on: f64,
}

impl NeuronRates {
    /// The rates for `model`: [`Self::new`] for model A, [`Self::new_b`] for model B.
    #[inline]
    pub fn for_model(
        p: &crate::params::RegulatorParams,
        model: crate::params::SpikeModel,
        i: usize,
        i_fet: f64,
    ) -> Self {
        match model {
            crate::params::SpikeModel::A => Self::new(p, i, i_fet),
            crate::params::SpikeModel::B => Self::new_b(p, i, i_fet),
        }
    }

    /// Model B's rates: those of [`Self::new`] (the same operations, so the same bits) except
    /// `discharge_from_on`, which model B never reads and which stays infinite.
    #[inline]
    pub fn new_b(p: &crate::params::RegulatorParams, i: usize, i_fet: f64) -> Self {
        let slope = crate::circuit::neuron::charge_slope(p, i, i_fet);
        let (v_inf, tau) = crate::circuit::neuron::discharge_target(p, i, i_fet);
        let mut rates = Self {
            slope,
            charge_from_off: f64::INFINITY,
            v_inf,
            tau,
            discharge_from_on: f64::INFINITY,
        };
        rates.charge_from_off = charge_duration(&rates, p.v_off, p.v_on);
        rates
    }

    /// Every rate, for model A (and for readers that want them all).
    pub fn new(p: &crate::params::RegulatorParams, i: usize, i_fet: f64) -> Self {
        let mut rates = Self::new_b(p, i, i_fet);
        rates.discharge_from_on = discharge_duration(&rates, p.v_on, p.v_off);
        rates
    }
}

/// Time to charge from `v` to `v_on` (0 if already there; infinite without a charge current).
fn charge_duration(r: &NeuronRates, v: f64, v_on: f64) -> f64 {
    charge_time(r.slope, v_on - v, v, v_on)
}

/// [`charge_duration`] at `slope` with the rise `v_on - v` given (the engine caches it for
/// `v = V_off`), so both give the same bits.
#[inline]
pub(super) fn charge_time(slope: f64, rise: f64, v: f64, v_on: f64) -> f64 {
    if v >= v_on {
        return 0.0;
    }
    let q = rise / slope;
    // With `v < v_on` the rise is positive, so `q > 0` implies `0 < slope < inf` (an infinite
    // slope gives 0 or NaN, a negative one a negative q): one floating-point comparison for
    // the usual case. The rest is the full test, `slope > 0 && slope.is_finite()` for every
    // f64 (NaN fails both), which keeps the result of a q that underflowed to 0 or is NaN.
    if q > 0.0 || (slope > 0.0 && slope <= f64::MAX) {
        q
    } else {
        f64::INFINITY
    }
}

/// Time to discharge from `v` to `v_off` along eq. neuron with S_out = 1:
/// `R5 C_i ln((v - V_inf) / (V_off - V_inf))` (cf. [`crate::circuit::neuron::discharge_time_a`]);
/// 0 if already at or below V_off, infinite if `V_inf >= V_off` (the MOSFET current holds the
/// capacitor above V_off).
pub(super) fn discharge_duration(r: &NeuronRates, v: f64, v_off: f64) -> f64 {
    if v <= v_off {
        0.0
    } else if r.v_inf >= v_off {
        f64::INFINITY
    } else {
        r.tau * ((v - r.v_inf) / (v_off - r.v_inf)).ln()
    }
}

/// Instant the phase ends (the neuron's next event), infinite if never.
#[inline]
pub fn phase_end(ph: &NeuronPhase, r: &NeuronRates, v_on: f64, v_off: f64) -> f64 {
    match ph.mode {
        NeuronMode::Absent => f64::INFINITY,
        NeuronMode::Charging => {
            // Fast path, bit-identical to the general expression for V_anchor = V_off.
            let d = if ph.v_anchor == v_off {
                r.charge_from_off
            } else {
                charge_duration(r, ph.v_anchor, v_on)
            };
            ph.t_anchor + d
        }
        NeuronMode::Discharging => {
            let d = if ph.v_anchor == v_on {
                r.discharge_from_on
            } else {
                discharge_duration(r, ph.v_anchor, v_off)
            };
            ph.t_anchor + d
        }
    }
}

/// [`phase_end`] of a phase just re-anchored at an arbitrary voltage (a change of input):
/// the same bits, with the test for the commonest mode first and without the shortcut for
/// `V_anchor = V_off`, which such an anchor rarely has (the shortcut's
/// `charge_from_off` is `charge_duration` at `V_off`, so both give the same bits).
/// The other modes out of line, so that the test is one comparison.
#[inline(always)]
pub fn phase_end_reanchored(ph: &NeuronPhase, r: &NeuronRates, v_on: f64, v_off: f64) -> f64 {
    if ph.mode == NeuronMode::Charging {
        ph.t_anchor + charge_duration(r, ph.v_anchor, v_on)
    } else {
        phase_end_cold(ph, r, v_on, v_off)
    }
}

/// [`phase_end`] out of line.
#[cold]
#[inline(never)]
fn phase_end_cold(ph: &NeuronPhase, r: &NeuronRates, v_on: f64, v_off: f64) -> f64 {
    phase_end(ph, r, v_on, v_off)
}

/// Capacitor voltage at time `t >= t_anchor` (eq. neuron in closed form).
#[inline]
pub fn voltage(ph: &NeuronPhase, r: &NeuronRates, t: f64) -> f64 {
    let dt = t - ph.t_anchor;
    match ph.mode {
        NeuronMode::Absent => ph.v_anchor,
        NeuronMode::Charging => charging_voltage(ph, r, dt),
        NeuronMode::Discharging => r.v_inf + (ph.v_anchor - r.v_inf) * (-dt / r.tau).exp(),
    }
}

/// [`voltage`] of a charging phase, `dt = t - t_anchor` after its anchor.
#[inline(always)]
pub fn charging_voltage(ph: &NeuronPhase, r: &NeuronRates, dt: f64) -> f64 {
    // `is_finite` as a subtraction and a test for NaN: `x - x` is 0 exactly for a finite x
    // and NaN for an infinite or NaN one, and `y == y` is false only for a NaN y (one
    // comparison of y with itself, no zero to compare with). LLVM makes `is_finite` (and
    // `abs() < inf`) an integer test of the bits with two 64-bit constants per call.
    #[allow(clippy::eq_op)]
    let zero_if_finite = r.slope - r.slope;
    #[allow(clippy::eq_op)]
    if zero_if_finite == zero_if_finite {
        ph.v_anchor + r.slope * dt
    } else {
        ph.v_anchor
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The same bits, NaN as NaN (Rust does not fix the payload of a NaN an operation makes).
    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    /// Values where the tests of the closed forms switch: zeros of both signs, V_off and V_on
    /// themselves and their neighbours, the infinities, NaN, subnormals, and ordinary values.
    fn specials(v_on: f64, v_off: f64) -> Vec<f64> {
        let mut x = vec![
            0.0,
            -0.0,
            5e-324,
            -5e-324,
            f64::MIN_POSITIVE,
            1e-300,
            1e300,
            f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            1.0,
            -1.0,
            0.37,
            12.5,
        ];
        for v in [v_on, v_off] {
            x.extend([v, v.next_up(), v.next_down()]);
        }
        x
    }

    /// [`phase_end_reanchored`] and the charging branch of [`voltage`] as the engine now
    /// writes them ([`charging_voltage`], with its NaN test of `slope - slope`) against
    /// [`phase_end`] and the voltage as written before (`slope - slope == 0.0`), bit for bit:
    /// every mode, anchors and slopes among the special values (V_off exactly, where
    /// `phase_end` takes `charge_from_off`, with both signs of a zero V_off; infinite and
    /// NaN slopes), `charge_from_off` computed as the engine computes it.
    #[test]
    fn the_reanchored_end_and_the_charging_voltage_have_the_old_bits() {
        for (v_on, v_off) in [(5.0, 0.0), (5.0, -0.0), (3.3, 0.7), (0.7, 3.3)] {
            let values = specials(v_on, v_off);
            let mut cases = 0;
            for mode in [
                NeuronMode::Absent,
                NeuronMode::Charging,
                NeuronMode::Discharging,
            ] {
                for &slope in &values {
                    let mut r = NeuronRates {
                        slope,
                        charge_from_off: 0.0,
                        v_inf: 0.25 * v_off,
                        tau: 0.01,
                        discharge_from_on: 0.02,
                    };
                    r.charge_from_off = charge_time(slope, v_on - v_off, v_off, v_on);
                    for &v_anchor in &values {
                        for &t_anchor in &[0.0, 1.5, 1e9] {
                            let ph = NeuronPhase {
                                mode,
                                t_anchor,
                                v_anchor,
                            };
                            let end = phase_end_reanchored(&ph, &r, v_on, v_off);
                            let want = phase_end(&ph, &r, v_on, v_off);
                            assert!(same(end, want), "{ph:?} {r:?}: {end} against {want}");
                            if mode == NeuronMode::Charging {
                                for dt in [0.0, 1e-3, 0.5, 1e300] {
                                    let dv = charging_voltage(&ph, &r, dt);
                                    #[allow(clippy::eq_op)]
                                    let before = if r.slope - r.slope == 0.0 {
                                        ph.v_anchor + r.slope * dt
                                    } else {
                                        ph.v_anchor
                                    };
                                    assert!(same(dv, before), "{ph:?} {r:?} {dt}");
                                    let full = voltage(&ph, &r, t_anchor + dt);
                                    let by_dt = charging_voltage(&ph, &r, t_anchor + dt - t_anchor);
                                    assert!(same(full, by_dt), "{ph:?} {r:?} {dt}");
                                }
                            }
                            cases += 1;
                        }
                    }
                }
            }
            assert!(cases > 3_000, "{cases}");
        }
    }
}
