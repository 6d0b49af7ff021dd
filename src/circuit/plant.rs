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
    advance_exact_with(p, t0, t_amb, v_out, step_factor(p.alpha, h))
}

/// The factor `1 - e^{-alpha h}` of [`advance_exact`] over a step `h`, as `-expm1(-alpha h)`:
/// the one expression both [`advance_exact`] and [`StepFactor`] compute it by, so that a
/// cached factor has the bits of a fresh one.
#[inline]
pub fn step_factor(alpha: f64, h: f64) -> f64 {
    -(-alpha * h).exp_m1()
}

/// [`advance_exact`] with its factor `1 - e^{-alpha h}` given ([`step_factor`] of `p.alpha`
/// and the step, e.g. from a [`StepFactor`]): the same operations in the same order, so the
/// result has the same bits.
#[inline]
pub fn advance_exact_with(p: &PlantParams, t0: f64, t_amb: f64, v_out: f64, factor: f64) -> f64 {
    let t_eq = t_amb - super::actuator::a(p, v_out) / p.alpha;
    t0 + (t_eq - t0) * factor
}

/// A one-entry cache of [`step_factor`]: a fixed-step master gives the same `alpha` and `h`
/// on every step, and `expm1` is most of the cost of the plant's step. Keyed on the bits of
/// `alpha` and `h` (not on `==`, which would take `-0.0` for `0.0`), so a hit returns exactly
/// what [`step_factor`] would compute.
///
/// The default entry is the one for `alpha = h = +0.0` (all bits zero), whose factor
/// `-expm1(-0.0 * 0.0) = +0.0` is stored with it: every entry, the default too, is a key and
/// its factor, so the cache needs no "empty" state.
#[derive(Debug, Clone, Copy, Default)]
pub struct StepFactor {
    alpha_bits: u64,
    h_bits: u64,
    factor: f64,
}

impl StepFactor {
    /// [`step_factor`]`(alpha, h)`: the kept one if `alpha` and `h` have the bits it was
    /// computed for, else computed and kept.
    #[inline]
    pub fn get(&mut self, alpha: f64, h: f64) -> f64 {
        let key = (alpha.to_bits(), h.to_bits());
        if key != (self.alpha_bits, self.h_bits) {
            self.refill(alpha, h);
        }
        self.factor
    }

    /// The kept factor if `alpha` and `h` have the bits it was computed for (then it is
    /// [`step_factor`]`(alpha, h)`), else `None`: for a caller that takes a miss out of line
    /// and calls [`Self::get`] there.
    #[inline]
    pub fn kept(&self, alpha: f64, h: f64) -> Option<f64> {
        ((alpha.to_bits(), h.to_bits()) == (self.alpha_bits, self.h_bits)).then_some(self.factor)
    }

    #[cold]
    #[inline(never)]
    fn refill(&mut self, alpha: f64, h: f64) {
        *self = StepFactor {
            alpha_bits: alpha.to_bits(),
            h_bits: h.to_bits(),
            factor: step_factor(alpha, h),
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small xorshift generator: the test needs spread-out values, not statistics.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }
        /// 10^e times a mantissa in [1, 10), e uniform in [lo, hi).
        fn log_uniform(&mut self, lo: i32, hi: i32) -> f64 {
            let e = lo + (self.next() % (hi - lo) as u64) as i32;
            let m = 1.0 + 9.0 * (self.next() >> 11) as f64 / (1u64 << 53) as f64;
            m * 10f64.powi(e)
        }
    }

    /// The cached factor gives the bits of the uncached step over random alpha, h, T, T_amb,
    /// V_out and gain (alpha and h over their whole ranges, 1e-6..1e6 1/s and 1e-9..1e3 s),
    /// with the same (alpha, h) repeated as a fixed-step master does and changed as a tuning
    /// or a variable step does; the default entry is the factor of alpha = h = +0.
    #[test]
    fn a_cached_factor_gives_the_bits_of_the_uncached_step() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let mut cache = StepFactor::default();
        assert_eq!(
            cache.get(0.0, 0.0).to_bits(),
            step_factor(0.0, 0.0).to_bits()
        );
        let mut hits = 0;
        for _ in 0..2000 {
            let p = PlantParams {
                alpha: rng.log_uniform(-6, 6),
                gain: (rng.next() % 2001) as f64 / 100.0 - 10.0,
            };
            let h = rng.log_uniform(-9, 3);
            for _ in 0..(1 + rng.next() % 4) {
                let t0 = (rng.next() % 100_000) as f64 / 97.0 - 200.0;
                let t_amb = (rng.next() % 100_000) as f64 / 89.0 - 100.0;
                let v_out = (rng.next() % 4001) as f64 / 7.0 - 285.0;
                let key_before = (cache.alpha_bits, cache.h_bits);
                if let Some(kept) = cache.kept(p.alpha, h) {
                    assert_eq!(kept.to_bits(), step_factor(p.alpha, h).to_bits());
                }
                let fresh = advance_exact(&p, t0, t_amb, v_out, h);
                let cached = advance_exact_with(&p, t0, t_amb, v_out, cache.get(p.alpha, h));
                hits += (key_before == (p.alpha.to_bits(), h.to_bits())) as u32;
                assert_eq!(
                    cached.to_bits(),
                    fresh.to_bits(),
                    "alpha = {:?}, h = {h:?}, T0 = {t0:?}",
                    p.alpha
                );
            }
        }
        // Both paths were taken: the repeats found their key kept (the returned factor then
        // is the kept one), the changes refilled it.
        assert!(hits > 1000 && hits < 5000, "{hits} hits");
    }

    /// The key is the bits: -0.0 and +0.0 are different keys, as are the two nearest
    /// neighbours of a step.
    #[test]
    fn the_key_is_the_bits() {
        let mut cache = StepFactor::default();
        let h = 1e-3;
        let f = cache.get(2.0, h);
        assert_eq!(f.to_bits(), step_factor(2.0, h).to_bits());
        for other in [
            f64::from_bits(h.to_bits() + 1),
            f64::from_bits(h.to_bits() - 1),
        ] {
            assert_eq!(
                cache.get(2.0, other).to_bits(),
                step_factor(2.0, other).to_bits()
            );
            assert_eq!(cache.h_bits, other.to_bits());
        }
        cache.get(2.0, -0.0);
        assert_eq!(cache.h_bits, (-0.0f64).to_bits());
    }
}
