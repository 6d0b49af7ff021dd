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
#[derive(Debug, Clone, Copy, PartialEq)]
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
        Self {
            coef,
            weight,
            present,
            lp,
            c0,
            shared: present[0] && present[1] && coef[0].lambda == coef[1].lambda,
        }
    }

    /// Advances the buffers `v` and the filter `v_lp` by `t >= 0`.
    #[inline(always)]
    pub fn advance(&self, v: &mut [f64; 2], v_lp: &mut f64, t: f64) {
        let lp = &self.lp;
        let i_lp = integral_exp(lp.lambda, t);
        // e^{lambda_LP t} = 1 + lambda_LP I(lambda_LP, t).
        let e_lp = 1.0 + lp.lambda * i_lp;
        // u(s) = c0 + sum_j weight_j (V_j(0) - V_eq,j) e^{lambda_j s}.
        // Buffer j over t with its factors (e^{lambda_j t}, D(lambda_j, lambda_LP, t)): its
        // voltage and its term of the forced response. The two buffers are written out (not a
        // loop over j) so that `v` stays in registers.
        let term = |j: usize, v: &mut f64, (e, dd): (f64, f64)| {
            let Affine { v_eq, .. } = self.coef[j];
            let dv0 = *v - v_eq;
            *v = v_eq + dv0 * e;
            self.weight[j] * dv0 * dd
        };
        let factors = |j: usize| buffer_factors(self.coef[j].lambda, lp.lambda, e_lp, t);
        let [v0, v1] = v;
        let mut forced = 0.0;
        let mut shared = (0.0, 0.0);
        if self.present[0] {
            shared = factors(0);
            forced += term(0, v0, shared);
        }
        if self.present[1] {
            let f = if self.shared { shared } else { factors(1) };
            forced += term(1, v1, f);
        }
        *v_lp = *v_lp * e_lp + lp.b * (self.c0 * i_lp + forced);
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
}
