//! Closed-form flows of the regulator's linear parts while the switches hold: the buffers
//! (eqs. bufferfb / bufferff, affine `dV/dt = lambda (V - V_eq)`) and the low-pass filter
//! (eq. lowpass, `dV_LP/dt = lambda_LP V_LP + b u`) driven by `u = u_fb + K u_ff`.
//!
//! With the buffers affine, `u(s)` is a constant plus one exponential per buffer, so
//! `V_LP(t) = V_LP(0) e^{lambda_LP t} + b [c_0 I(lambda_LP, t) + sum_j w_j d_j D(lambda_j, lambda_LP, t)]`
//! with `I(l, t) = int_0^t e^{l s} ds` and the divided difference
//! `D(a, b, t) = (e^{a t} - e^{b t}) / (a - b)`. Both are written with `exp_m1` so that nearly
//! coinciding rates and tiny intervals lose no digits, and with the larger (least negative)
//! rate factored out so that no intermediate overflows on long intervals.

/// `int_0^t e^{lambda s} ds = (e^{lambda t} - 1) / lambda`, exactly `t` for `lambda = 0`.
/// `exp_m1` keeps full relative precision when `lambda t` is tiny.
pub fn integral_exp(lambda: f64, t: f64) -> f64 {
    let z = lambda * t;
    if z == 0.0 {
        t
    } else {
        z.exp_m1() / lambda
    }
}

/// The divided difference `(e^{a t} - e^{b t}) / (a - b)`, with its limit `t e^{a t}` at
/// `a = b`. Written as `e^{m t} (1 - e^{-d t}) / d`, `m = max(a, b)`, `d = |a - b|`: the
/// difference of two nearly equal exponentials becomes one `exp_m1`, and for non-positive rates
/// no factor exceeds 1.
pub fn exp_divided_difference(a: f64, b: f64, t: f64) -> f64 {
    let (m, d) = if a >= b { (a, a - b) } else { (b, b - a) };
    (m * t).exp() * integral_exp(-d, t)
}

/// One buffer's coefficients while its switches hold: `dV/dt = lambda (V - V_eq)`
/// (from [`crate::circuit::buffer::affine`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Affine {
    pub lambda: f64,
    pub v_eq: f64,
}

/// The low-pass filter `dV_LP/dt = lambda V_LP + b u` (from
/// [`crate::circuit::lowpass::coefficients`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPass {
    pub lambda: f64,
    pub b: f64,
}

/// `(e^{lambda t}, D(lambda, lambda_lp, t))` for a buffer rate `lambda`, reusing
/// `e_lp = e^{lambda_lp t}` when `lambda <= lambda_lp`: then
/// `e^{lambda t} = e_lp (1 + x)` and `D = e_lp x / (lambda - lambda_lp)` with
/// `x = exp_m1((lambda - lambda_lp) t)`, one transcendental call instead of two.
#[inline]
fn buffer_factors(lambda: f64, lambda_lp: f64, e_lp: f64, t: f64) -> (f64, f64) {
    let d = lambda - lambda_lp;
    if d <= 0.0 {
        let i = integral_exp(d, t);
        // e^{d t} = 1 + d * I(d, t), exact in the limit d -> 0.
        (e_lp * (1.0 + d * i), e_lp * i)
    } else {
        let e = (lambda * t).exp();
        (e, e * integral_exp(-d, t))
    }
}

/// Advances the buffers and the low-pass filter by `t >= 0` in closed form.
///
/// `v[j]` are the buffer voltages (0 = feedback, 1 = feedforward), `coef[j]` their affine
/// coefficients, `weight[j]` their weight in `u` (1 and K), `present[j]` whether buffer j
/// exists (an absent buffer is frozen and does not drive the filter). `half_va = V_A / 2`
/// converts a buffer voltage to its control signal `u_j = V_j - V_A/2`.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn flow(
    v: &mut [f64; 2],
    v_lp: &mut f64,
    coef: &[Affine; 2],
    weight: &[f64; 2],
    present: &[bool; 2],
    lp: &LowPass,
    half_va: f64,
    t: f64,
) {
    FlowPlan::new(*coef, *weight, *present, *lp, half_va).advance(v, v_lp, t);
}

/// [`flow`] with the parts that depend only on the coefficients computed once, when they
/// change (the engine keeps one per switch state; model B's never changes): the constant
/// part `c0` of `u(s)` and whether the two buffers share a rate. [`Self::advance`] then
/// takes the same operations in the same order as the flow written out in full, so the
/// same bits.
///
/// The plan also remembers the interval-only factors of the last two distinct intervals
/// ([`Self::advance_memo`]): on a step without a spike the engine flows over
/// `t_{n+1} - t_n`, the difference of two communication points, which is exact (Sterbenz)
/// and so takes only the nominal step rounded to the local grid, a few bit patterns, at most
/// two at a time on the ramp. A memo is a function of the plan's coefficients and the
/// interval's bits alone, so it dies with the plan: every change of coefficient builds a new
/// plan ([`FlowPlan::new`]).
#[derive(Debug, Clone, Copy)]
pub struct FlowPlan {
    coef: [Affine; 2],
    weight: [f64; 2],
    present: [bool; 2],
    lp: LowPass,
    /// `c0 = sum_j weight_j (V_eq,j - V_A/2)` over the present buffers, summed from 0 in
    /// index order.
    c0: f64,
    /// Whether buffer 1 takes buffer 0's factors: both present with equal rates (equal
    /// capacitances, same switches).
    shared: bool,
    /// Two intervals' factors, each [`Self::factors`] of its own interval (both of `t = 0`
    /// at first), so a hit has the bits of a recomputation; the newer first.
    memo: [FlowFactors; 2],
}

/// What a flow over `t` needs besides the coefficients and the voltages: the filter's
/// `I(lambda_LP, t)` and `e^{lambda_LP t}`, and each present buffer's
/// `(e^{lambda_j t}, D(lambda_j, lambda_LP, t))` (an absent buffer's are unused, 0).
#[derive(Debug, Clone, Copy)]
struct FlowFactors {
    /// The bits of the interval `t` these factors are for.
    t_bits: u64,
    i_lp: f64,
    e_lp: f64,
    buffer: [(f64, f64); 2],
}

impl FlowPlan {
    pub fn new(
        coef: [Affine; 2],
        weight: [f64; 2],
        present: [bool; 2],
        lp: LowPass,
        half_va: f64,
    ) -> Self {
        let mut c0 = 0.0;
        for j in (0..2).filter(|&j| present[j]) {
            c0 += weight[j] * (coef[j].v_eq - half_va);
        }
        let mut plan = Self {
            coef,
            weight,
            present,
            lp,
            c0,
            shared: present[0] && present[1] && coef[0].lambda == coef[1].lambda,
            memo: [FlowFactors {
                t_bits: 0,
                i_lp: 0.0,
                e_lp: 0.0,
                buffer: [(0.0, 0.0); 2],
            }; 2],
        };
        plan.memo = [plan.factors(0.0); 2];
        plan
    }

    /// Advances the buffers `v` and the filter `v_lp` by `t >= 0`.
    #[inline(always)]
    pub fn advance(&self, v: &mut [f64; 2], v_lp: &mut f64, t: f64) {
        self.apply(v, v_lp, &self.factors(t));
    }

    /// [`Self::advance`] with the factors of `t` taken from the memo when one of the last two
    /// distinct intervals had the same bits: the same bits as [`Self::advance`] for every
    /// `t` (NaN and infinite ones too), only cheaper on a repeated interval.
    #[inline(always)]
    pub fn advance_memo(&mut self, v: &mut [f64; 2], v_lp: &mut f64, t: f64) {
        let key = t.to_bits();
        let i = if self.memo[0].t_bits == key {
            0
        } else if self.memo[1].t_bits == key {
            1
        } else {
            return self.advance_and_remember(v, v_lp, t);
        };
        let f = self.memo[i];
        self.apply(v, v_lp, &f);
    }

    /// [`Self::advance_memo`] on a miss: the factors of `t` become the newer entry, the older
    /// one is dropped (the older of two entries by insertion; a hit moves nothing, which on
    /// two alternating intervals keeps both).
    #[cold]
    #[inline(never)]
    fn advance_and_remember(&mut self, v: &mut [f64; 2], v_lp: &mut f64, t: f64) {
        let f = self.factors(t);
        self.memo = [f, self.memo[0]];
        self.apply(v, v_lp, &f);
    }

    /// The factors of a flow over `t` ([`FlowFactors`]).
    #[inline(always)]
    fn factors(&self, t: f64) -> FlowFactors {
        let lp = &self.lp;
        let i_lp = integral_exp(lp.lambda, t);
        // e^{lambda_LP t} = 1 + lambda_LP I(lambda_LP, t).
        let e_lp = 1.0 + lp.lambda * i_lp;
        let factors = |j: usize| buffer_factors(self.coef[j].lambda, lp.lambda, e_lp, t);
        let mut buffer = [(0.0, 0.0); 2];
        if self.present[0] {
            buffer[0] = factors(0);
        }
        if self.present[1] {
            buffer[1] = if self.shared { buffer[0] } else { factors(1) };
        }
        FlowFactors {
            t_bits: t.to_bits(),
            i_lp,
            e_lp,
            buffer,
        }
    }

    /// The flow over the interval of `f`.
    #[inline(always)]
    fn apply(&self, v: &mut [f64; 2], v_lp: &mut f64, f: &FlowFactors) {
        // u(s) = c0 + sum_j weight_j (V_j(0) - V_eq,j) e^{lambda_j s}.
        // Buffer j over t with its factors (e^{lambda_j t}, D(lambda_j, lambda_LP, t)): its
        // voltage and its term of the forced response. The two buffers are written out (not a
        // loop over j) so that `v` stays in registers.
        let term = |j: usize, v: &mut f64| {
            let (e, dd) = f.buffer[j];
            let Affine { v_eq, .. } = self.coef[j];
            let dv0 = *v - v_eq;
            *v = v_eq + dv0 * e;
            self.weight[j] * dv0 * dd
        };
        let [v0, v1] = v;
        let mut forced = 0.0;
        if self.present[0] {
            forced += term(0, v0);
        }
        if self.present[1] {
            forced += term(1, v1);
        }
        *v_lp = *v_lp * f.e_lp + self.lp.b * (self.c0 * f.i_lp + forced);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The flow as it was written out in full before [`FlowPlan`] (every coefficient-only
    /// part recomputed per call), kept as the reference of the plan's bits.
    #[allow(clippy::too_many_arguments)]
    fn flow_written_out(
        v: &mut [f64; 2],
        v_lp: &mut f64,
        coef: &[Affine; 2],
        weight: &[f64; 2],
        present: &[bool; 2],
        lp: &LowPass,
        half_va: f64,
        t: f64,
    ) {
        let i_lp = integral_exp(lp.lambda, t);
        // e^{lambda_LP t} = 1 + lambda_LP I(lambda_LP, t).
        let e_lp = 1.0 + lp.lambda * i_lp;
        // u(s) = c0 + sum_j weight_j (V_j(0) - V_eq,j) e^{lambda_j s}.
        let mut c0 = 0.0;
        let mut forced = 0.0;
        let mut last: Option<(f64, f64, f64)> = None;
        for j in 0..2 {
            if !present[j] {
                continue;
            }
            let Affine { lambda, v_eq } = coef[j];
            let (e, dd) = match last {
                // Both buffers share a rate (equal capacitances, same switches): reuse.
                Some((l, e, dd)) if l == lambda => (e, dd),
                _ => buffer_factors(lambda, lp.lambda, e_lp, t),
            };
            last = Some((lambda, e, dd));
            let dv0 = v[j] - v_eq;
            v[j] = v_eq + dv0 * e;
            c0 += weight[j] * (v_eq - half_va);
            forced += weight[j] * dv0 * dd;
        }
        *v_lp = *v_lp * e_lp + lp.b * (c0 * i_lp + forced);
    }

    /// [`FlowPlan::advance`] gives the bits of the flow written out in full: random
    /// coefficients (shared and distinct rates, rates above and below the filter's, zero),
    /// weights, either buffer absent, intervals from 0 to 1e3 s.
    #[test]
    fn the_flow_plan_has_the_bits_of_the_written_out_flow() {
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut shared = 0;
        for case in 0..100_000 {
            let lambda0 = -10f64.powf(4.0 * next() - 2.0);
            let lambda1 = match case % 4 {
                0 => lambda0,
                1 => 0.0,
                _ => -10f64.powf(4.0 * next() - 2.0),
            };
            let coef = [
                Affine {
                    lambda: lambda0,
                    v_eq: 10.0 * next(),
                },
                Affine {
                    lambda: lambda1,
                    v_eq: 10.0 * next(),
                },
            ];
            let weight = [1.0, 20.0 * next() - 10.0];
            let present = [case % 7 != 3, case % 5 != 2];
            let lp = LowPass {
                lambda: -10f64.powf(3.0 * next() - 1.5),
                b: 10.0 * next() - 5.0,
            };
            let half_va = 5.0 * next();
            let t = match case % 3 {
                0 => 1e-3 * next(),
                1 => 0.0,
                _ => 1e3 * next(),
            };
            let v0 = [10.0 * next(), 10.0 * next()];
            let lp0 = 10.0 * next() - 5.0;
            let (mut v, mut v_lp) = (v0, lp0);
            flow_written_out(&mut v, &mut v_lp, &coef, &weight, &present, &lp, half_va, t);
            let plan = FlowPlan::new(coef, weight, present, lp, half_va);
            shared += usize::from(plan.shared);
            let (mut w, mut w_lp) = (v0, lp0);
            plan.advance(&mut w, &mut w_lp, t);
            assert_eq!(
                [v[0], v[1], v_lp].map(f64::to_bits),
                [w[0], w[1], w_lp].map(f64::to_bits),
                "{coef:?} {weight:?} {present:?} {lp:?} {half_va} {t}"
            );
        }
        assert!(shared > 10_000, "{shared}");
    }

    #[test]
    fn integral_exp_matches_series_for_tiny_arguments() {
        // int_0^t e^{l s} ds = t (1 + l t / 2 + (l t)^2 / 6 + ...)
        let (l, t) = (-3.0, 1e-9);
        let z: f64 = l * t;
        let series = t * (1.0 + z / 2.0 + z * z / 6.0);
        // exp_m1 (1 ulp) then one division (1/2 ulp): within 2 ulp, where 1 - e^{-x} computed
        // directly would have lost 9 of its 16 digits.
        assert!((integral_exp(l, t) - series).abs() <= 4.5e-16 * t);
        assert_eq!(integral_exp(0.0, 2.5), 2.5);
    }

    #[test]
    fn divided_difference_is_continuous_across_coinciding_rates() {
        let t = 0.3;
        let limit = t * (-2.0f64 * t).exp();
        assert_eq!(exp_divided_difference(-2.0, -2.0, t), limit);
        for eps in [1e-6, 1e-9, 1e-12] {
            let near = exp_divided_difference(-2.0 + eps, -2.0, t);
            // d/da of D at a = b is t^2 e^{a t} / 2: the deviation is first order in eps.
            assert!((near - limit).abs() <= 0.5 * t * t * eps * 1.01 + 1e-17);
        }
        // Symmetric in its rates.
        assert_eq!(
            exp_divided_difference(-1.0, -5.0, t),
            exp_divided_difference(-5.0, -1.0, t)
        );
    }

    #[test]
    fn divided_difference_does_not_overflow_on_long_intervals() {
        let d = exp_divided_difference(-2000.0, -2.3, 1e6);
        assert!(d.is_finite() && d >= 0.0);
        let d = exp_divided_difference(0.0, -2.3, 1e6);
        assert!((d - 1.0 / 2.3).abs() < 1e-15);
    }

    /// The same bits, NaN results as NaN (Rust does not fix the payload of a NaN an
    /// operation makes).
    fn same(a: [f64; 3], b: [f64; 3]) -> bool {
        a.iter()
            .zip(&b)
            .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
    }

    /// [`FlowPlan::advance_memo`] gives the bits of [`FlowPlan::advance`] for every interval,
    /// hit or miss: random plans (as in the test above: shared and distinct rates, rates
    /// above and below the filter's, zero, either buffer absent), each driven through a run
    /// of intervals drawn from the differences of consecutive communication points `n h + h`
    /// at several magnitudes of t (two or three bit patterns each, alternating), two
    /// alternating intervals, a third that evicts one, arbitrary ones, and 0, -0, a
    /// subnormal, infinity and NaN. A fresh plan with other coefficients, given the intervals
    /// of the last one, also agrees (its memo starts empty of them). Every entry of the memo
    /// stays the factors of its own interval.
    #[test]
    fn the_memo_gives_the_bits_of_the_flow() {
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let specials = [0.0, -0.0, 5e-324, f64::INFINITY, f64::NAN, 1e-3];
        let (mut hits, mut calls) = (0, 0);
        let mut last_intervals: Vec<f64> = Vec::new();
        for case in 0..2_000 {
            let lambda0 = -10f64.powf(4.0 * next() - 2.0);
            let lambda1 = match case % 4 {
                0 => lambda0,
                1 => 0.0,
                _ => -10f64.powf(4.0 * next() - 2.0),
            };
            let coef = [
                Affine {
                    lambda: lambda0,
                    v_eq: 10.0 * next(),
                },
                Affine {
                    lambda: lambda1,
                    v_eq: 10.0 * next(),
                },
            ];
            let weight = [1.0, 20.0 * next() - 10.0];
            let present = [case % 7 != 3, case % 5 != 2];
            let lp = LowPass {
                lambda: -10f64.powf(3.0 * next() - 1.5),
                b: 10.0 * next() - 5.0,
            };
            let mut plan = FlowPlan::new(coef, weight, present, lp, 5.0 * next());
            let reference = plan;
            // The intervals of this case: communication steps near t = 10^e, then the
            // previous case's intervals (a new plan must not answer them from an old memo).
            let h = 1e-3;
            let start = (10f64.powf(6.0 * next() - 2.0) / h).floor();
            let mut intervals: Vec<f64> = (0..40)
                .map(|k| {
                    let n = start + f64::from(k);
                    (n * h + h) - ((n - 1.0) * h + h)
                })
                .collect();
            let (a, b, c) = (next(), 1e3 * next(), 1e-6 * next());
            intervals.extend([a, b, a, b, a, c, b, a, c, c, a]);
            intervals.extend(specials);
            intervals.extend([specials[case % specials.len()]; 3]);
            intervals.extend(last_intervals.iter().copied());
            let (mut v, mut v_lp) = ([10.0 * next(), 10.0 * next()], 10.0 * next() - 5.0);
            for &t in &intervals {
                let before = plan.memo.map(|f| f.t_bits);
                let (mut w, mut w_lp) = (v, v_lp);
                plan.advance_memo(&mut v, &mut v_lp, t);
                reference.advance(&mut w, &mut w_lp, t);
                assert!(
                    same([v[0], v[1], v_lp], [w[0], w[1], w_lp]),
                    "case {case}, t = {t:e}: {v:?} {v_lp} against {w:?} {w_lp}"
                );
                calls += 1;
                hits += usize::from(before.contains(&t.to_bits()));
                // Restart from finite voltages after a NaN or infinite interval.
                if !(v_lp.is_finite() && v[0].is_finite() && v[1].is_finite()) {
                    (v, v_lp) = ([1.0, 2.0], 0.5);
                }
            }
            for f in plan.memo {
                let g = plan.factors(f64::from_bits(f.t_bits));
                let bits = |f: FlowFactors| {
                    [f.i_lp, f.e_lp, f.buffer[0].0, f.buffer[0].1]
                        .into_iter()
                        .chain([f.buffer[1].0, f.buffer[1].1])
                        .map(f64::to_bits)
                        .collect::<Vec<_>>()
                };
                assert!(f.t_bits == g.t_bits && (bits(f) == bits(g) || f.i_lp.is_nan()));
            }
            last_intervals = intervals;
        }
        // Both paths are taken often.
        assert!(
            hits > calls / 3 && hits < calls * 9 / 10,
            "{hits} of {calls}"
        );
    }
}
