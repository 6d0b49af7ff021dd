//! The Dormand–Prince 5(4) pair with Shampine's 4th-order continuous extension, as in Hairer,
//! Nørsett and Wanner, *Solving Ordinary Differential Equations I*, section II.5/II.6 (the
//! `DOPRI5` code).
//!
//! One implementation of the arithmetic, generic over the [`State`] it steps: a fixed-size
//! array `[f64; N]` (the paper's models: on the stack, one step allocates nothing; the loops
//! have the constant bound N, as before this module was generic) or a run-time sized `Vec<f64>`
//! (a co-simulation master's Model Exchange system, whose dimension is known only when the
//! FMUs are loaded). Both run the same operations in the same order.

/// Nodes `c_i` of the tableau (`c_1 = 0`, `c_6 = c_7 = 1`).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;

const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
/// The 5th-order weights; the 7th stage is evaluated at the new point (FSAL).
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;

/// Differences between the 5th- and the embedded 4th-order weights (the error estimate).
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// Shampine's (1986) dense-output coefficients, as used by Hairer's `CONTD5`.
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// A continuous state the integrator can step: a vector of f64 of fixed length.
pub trait State: Clone {
    /// A state of the same length, every component 0.
    fn zeros_like(&self) -> Self;
    fn as_slice(&self) -> &[f64];
    fn as_mut_slice(&mut self) -> &mut [f64];
}

impl<const N: usize> State for [f64; N] {
    #[inline(always)]
    fn zeros_like(&self) -> Self {
        [0.0; N]
    }
    #[inline(always)]
    fn as_slice(&self) -> &[f64] {
        self
    }
    #[inline(always)]
    fn as_mut_slice(&mut self) -> &mut [f64] {
        self
    }
}

/// The run-time sized state (heap; the length is fixed for a run).
impl State for Vec<f64> {
    #[inline(always)]
    fn zeros_like(&self) -> Self {
        vec![0.0; self.len()]
    }
    #[inline(always)]
    fn as_slice(&self) -> &[f64] {
        self
    }
    #[inline(always)]
    fn as_mut_slice(&mut self) -> &mut [f64] {
        self
    }
}

/// The continuous extension of one step `[t0, t0 + h]`:
/// `y(t0 + θh) = r0 + θ (r1 + (1-θ) (r2 + θ (r3 + (1-θ) r4)))`, of order 4, exact at both
/// ends (up to the rounding of `r0 + r1`).
#[derive(Debug, Clone, Copy)]
pub struct Dense<S> {
    pub t0: f64,
    pub h: f64,
    r: [S; 5],
}

impl<S: State> Dense<S> {
    /// The interpolated state at time `t` (meant for `t` in `[t0, t0 + h]`).
    #[inline]
    pub fn eval(&self, t: f64) -> S {
        let mut y = self.r[0].zeros_like();
        self.eval_into(t, y.as_mut_slice());
        y
    }

    /// [`eval`](Self::eval) into a buffer of the state's length.
    #[inline]
    pub fn eval_into(&self, t: f64, y: &mut [f64]) {
        let theta = (t - self.t0) / self.h;
        let theta1 = 1.0 - theta;
        let [r0, r1, r2, r3, r4] = &self.r;
        let (r0, r1, r2, r3, r4) = (
            r0.as_slice(),
            r1.as_slice(),
            r2.as_slice(),
            r3.as_slice(),
            r4.as_slice(),
        );
        let n = y.len();
        for i in 0..n {
            y[i] = r0[i] + theta * (r1[i] + theta1 * (r2[i] + theta * (r3[i] + theta1 * r4[i])));
        }
    }
}

/// One attempted step: the 5th-order solution, the derivative there (the next step's first
/// stage), the weighted RMS error estimate, and the continuous extension.
#[derive(Debug, Clone)]
pub struct Step<S> {
    pub y1: S,
    pub k7: S,
    /// Hairer's norm: `sqrt(mean((e_i / (atol + rtol max(|y0_i|, |y1_i|)))^2))`; accept if <= 1.
    pub error: f64,
    pub dense: Dense<S>,
}

impl<S: State> Step<S> {
    /// A step of the length of `like`, every number 0: the buffer [`step_in`] writes.
    pub fn zeros_like(like: &S) -> Self {
        Step {
            y1: like.zeros_like(),
            k7: like.zeros_like(),
            error: 0.0,
            dense: Dense {
                t0: 0.0,
                h: 0.0,
                r: std::array::from_fn(|_| like.zeros_like()),
            },
        }
    }
}

/// The intermediate stages of a step ([`step_in`]) and of the starting-step heuristic
/// ([`initial_step_in`]): kept by a caller between steps, so that a run-time sized state
/// allocates nothing per step.
#[derive(Debug, Clone)]
pub struct Stages<S> {
    k: [S; 5],
    /// The point at which the next stage is evaluated.
    y: S,
}

impl<S: State> Stages<S> {
    /// Stages of the length of `like`.
    pub fn zeros_like(like: &S) -> Self {
        Stages {
            k: std::array::from_fn(|_| like.zeros_like()),
            y: like.zeros_like(),
        }
    }
}

/// `out = y + h * sum(a_j * k_j)`, the sum in the order of `terms`.
#[inline(always)]
fn combine<S: State>(out: &mut S, y: &S, h: f64, terms: &[(f64, &S)]) {
    let y = y.as_slice();
    for (i, o) in out.as_mut_slice().iter_mut().enumerate() {
        let mut s = 0.0;
        for (a, k) in terms {
            s += a * k.as_slice()[i];
        }
        *o = y[i] + h * s;
    }
}

/// Takes one Dormand–Prince step of size `h` from `(t, y)`, where `k1 = f(t, y)`.
/// Costs six evaluations of `f`.
#[inline]
pub fn step<S: State>(
    f: &mut impl FnMut(f64, &S) -> S,
    t: f64,
    y: &S,
    k1: &S,
    h: f64,
    rtol: f64,
    atol: f64,
) -> Step<S> {
    let mut out = Step::zeros_like(y);
    let mut stages = Stages::zeros_like(y);
    let done: Result<(), std::convert::Infallible> = step_in(
        &mut |t, x: &S, dx: &mut S| {
            *dx = f(t, x);
            Ok(())
        },
        t,
        y,
        k1,
        h,
        rtol,
        atol,
        &mut out,
        &mut stages,
    );
    match done {
        Ok(()) => out,
    }
}

/// [`step`] into the caller's buffers, with a right-hand side `f(t, x, dx)` that writes
/// `dx` and may fail: its first failure ends the step (the buffers then hold no step).
/// The same operations in the same order as [`step`] (which is this function).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn step_in<S: State, E>(
    f: &mut impl FnMut(f64, &S, &mut S) -> Result<(), E>,
    t: f64,
    y: &S,
    k1: &S,
    h: f64,
    rtol: f64,
    atol: f64,
    out: &mut Step<S>,
    stages: &mut Stages<S>,
) -> Result<(), E> {
    let Stages { k, y: yt } = stages;
    let [k2, k3, k4, k5, k6] = k;
    combine(yt, y, h, &[(A21, k1)]);
    f(t + C2 * h, yt, k2)?;
    combine(yt, y, h, &[(A31, k1), (A32, k2)]);
    f(t + C3 * h, yt, k3)?;
    combine(yt, y, h, &[(A41, k1), (A42, k2), (A43, k3)]);
    f(t + C4 * h, yt, k4)?;
    combine(yt, y, h, &[(A51, k1), (A52, k2), (A53, k3), (A54, k4)]);
    f(t + C5 * h, yt, k5)?;
    let t1 = t + h;
    combine(
        yt,
        y,
        h,
        &[(A61, k1), (A62, k2), (A63, k3), (A64, k4), (A65, k5)],
    );
    f(t1, yt, k6)?;
    let Step {
        y1,
        k7,
        error,
        dense,
    } = out;
    combine(
        y1,
        y,
        h,
        &[(A71, k1), (A73, k3), (A74, k4), (A75, k5), (A76, k6)],
    );
    f(t1, y1, k7)?;

    let mut sum = 0.0;
    let [r0, r1, r2, r3, r4] = &mut dense.r;
    r0.clone_from(y);
    {
        let (yv, y1v) = (y.as_slice(), y1.as_slice());
        let (k1, k3, k4, k5, k6, k7) = (
            k1.as_slice(),
            k3.as_slice(),
            k4.as_slice(),
            k5.as_slice(),
            k6.as_slice(),
            k7.as_slice(),
        );
        let (r1, r2, r3, r4) = (
            r1.as_mut_slice(),
            r2.as_mut_slice(),
            r3.as_mut_slice(),
            r4.as_mut_slice(),
        );
        for i in 0..yv.len() {
            let e =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let sk = atol + rtol * yv[i].abs().max(y1v[i].abs());
            sum += (e / sk) * (e / sk);
            let ydiff = y1v[i] - yv[i];
            let bspl = h * k1[i] - ydiff;
            r1[i] = ydiff;
            r2[i] = bspl;
            r3[i] = ydiff - h * k7[i] - bspl;
            r4[i] =
                h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
        }
    }
    *error = (sum / y.as_slice().len() as f64).sqrt();
    dense.t0 = t;
    dense.h = h;
    Ok(())
}

/// Hairer's starting step heuristic (`HINIT` of DOPRI5, order 5): from `f0 = f(t, y)` and one
/// more evaluation of `f`, a step whose local error is about the tolerance. The norms are
/// Hairer's (sums of squares, not means).
pub fn initial_step<S: State>(
    f: &mut impl FnMut(f64, &S) -> S,
    t: f64,
    y: &S,
    f0: &S,
    rtol: f64,
    atol: f64,
    max_step: f64,
) -> f64 {
    let mut stages = Stages::zeros_like(y);
    let h: Result<f64, std::convert::Infallible> = initial_step_in(
        &mut |t, x: &S, dx: &mut S| {
            *dx = f(t, x);
            Ok(())
        },
        t,
        y,
        f0,
        rtol,
        atol,
        max_step,
        &mut stages,
    );
    match h {
        Ok(h) => h,
    }
}

/// [`initial_step`] with the buffers and the fallible right-hand side of [`step_in`].
#[allow(clippy::too_many_arguments)]
pub fn initial_step_in<S: State, E>(
    f: &mut impl FnMut(f64, &S, &mut S) -> Result<(), E>,
    t: f64,
    y: &S,
    f0: &S,
    rtol: f64,
    atol: f64,
    max_step: f64,
    stages: &mut Stages<S>,
) -> Result<f64, E> {
    let (yv, f0v) = (y.as_slice(), f0.as_slice());
    let n = yv.len();
    let mut dnf = 0.0;
    let mut dny = 0.0;
    for i in 0..n {
        let sk = atol + rtol * yv[i].abs();
        dnf += (f0v[i] / sk) * (f0v[i] / sk);
        dny += (yv[i] / sk) * (yv[i] / sk);
    }
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        0.01 * (dny / dnf).sqrt()
    };
    h = h.min(max_step);
    let Stages { k, y: y1 } = stages;
    for ((y1, y), f0) in y1.as_mut_slice().iter_mut().zip(yv).zip(f0v) {
        *y1 = y + h * f0;
    }
    let f1 = &mut k[0];
    f(t + h, y1, f1)?;
    let f1v = f1.as_slice();
    let mut der2 = 0.0;
    for i in 0..n {
        let sk = atol + rtol * yv[i].abs();
        let d = (f1v[i] - f0v[i]) / sk;
        der2 += d * d;
    }
    let der2 = der2.sqrt() / h;
    let der12 = der2.max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 {
        (h * 1e-3).max(1e-6)
    } else {
        (0.01 / der12).powf(1.0 / 5.0)
    };
    Ok((100.0 * h).min(h1).min(max_step))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The harmonic oscillator x'' = -x as [x, v].
    fn f<S: State>(_t: f64, y: &S) -> S {
        let mut d = y.zeros_like();
        let (y, d_) = (y.as_slice(), d.as_mut_slice());
        d_[0] = y[1];
        d_[1] = -y[0];
        d
    }

    /// One step over an array and over a Vec: the same operations, the same bits.
    #[test]
    fn arrays_and_vectors_step_bit_for_bit_alike() {
        let ya = [1.0, 0.25];
        let yv = vec![1.0, 0.25];
        let ha = initial_step(&mut f, 0.0, &ya, &f(0.0, &ya), 1e-8, 1e-10, 0.1);
        let hv = initial_step(&mut f, 0.0, &yv, &f(0.0, &yv), 1e-8, 1e-10, 0.1);
        assert_eq!(ha.to_bits(), hv.to_bits());
        let a = step(&mut f, 0.0, &ya, &f(0.0, &ya), 0.05, 1e-8, 1e-10);
        let v = step(&mut f, 0.0, &yv, &f(0.0, &yv), 0.05, 1e-8, 1e-10);
        assert_eq!(a.error.to_bits(), v.error.to_bits());
        assert_eq!(a.y1.to_vec(), v.y1);
        assert_eq!(a.k7.to_vec(), v.k7);
        for t in [0.0, 0.013, 0.05] {
            assert_eq!(a.dense.eval(t).to_vec(), v.dense.eval(t));
        }
        // And the step is DOPRI5's: 5th order against cos/sin.
        let exact = [
            0.05f64.cos() + 0.25 * 0.05f64.sin(),
            -0.05f64.sin() + 0.25 * 0.05f64.cos(),
        ];
        assert!((a.y1[0] - exact[0]).abs() < 1e-10 && (a.y1[1] - exact[1]).abs() < 1e-10);
    }
}
