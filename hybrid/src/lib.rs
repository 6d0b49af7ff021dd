//! A general hybrid-system integrator in the spirit of the HyEQ toolbox (Sanfelice et al.):
//! a hybrid system is a flow map, a flow set, a jump set and a jump map,
//!
//! ```text
//!   x' = f(t, x, d)          while every guard g_k(t, x, d) < 0   (flow set C)
//!   (x, d)+ = G_k(t, x, d)   when  guard g_k(t, x, d) >= 0        (jump set D_k)
//! ```
//!
//! with a continuous state `x` in `R^N` and a discrete state `d` (for instance a vector of
//! switches) that only jumps. [`HybridSystem`] is that definition; [`Integrator`] solves it.
//!
//! # How it solves
//! - **Flow**: adaptive Dormand–Prince 5(4) ([`dopri5`]) with Hairer's error norm
//!   (`atol + rtol max(|y0|, |y1|)`, RMS over the components), a PI step-size controller,
//!   `max_step`, and Shampine's 4th-order continuous extension as dense output.
//! - **Direction of a crossing**: each guard is written so that its jump set is `g_k >= 0`; the
//!   flow set is where every guard is negative. "Entering the jump set" is therefore always a
//!   crossing of `g_k` from negative to non-negative; a system that wants the other direction
//!   negates its function. Between jumps every guard is negative at the current time.
//! - **Event location**: after each accepted step every guard is evaluated at its end. For each
//!   guard that is `>= 0` there, the crossing is bracketed on the dense output by an Illinois
//!   regula falsi with end-point offsets ([`root`]) until the bracket is at most `event_tol`
//!   wide (default 1e-14 s, or 4 units in the last place of t where that is coarser). The
//!   event time is the bracket's right end, a time where the guard is already `>= 0` on the
//!   dense output, at most `event_tol` after a time where it is still negative. The earliest such time over
//!   all guards ends the step: the flow up to it is reported, the state there is taken from
//!   the dense output, the jumps are applied, and a new step starts at that instant.
//! - **Several jumps at one instant**, in a fixed order: the guard with the lowest index whose
//!   value is `>= 0` jumps first; then all guards are evaluated again at the same instant on the
//!   new state, and again the lowest index jumps, until no guard is `>= 0`. More than
//!   `max_jumps_per_instant` consecutive jumps at one instant is reported as
//!   [`HybridError::Zeno`]. After jumps the next step keeps the size proposed before them,
//!   unless the jumps made the flow more than 4 times faster (in the error-weighted norm; e.g.
//!   a neuron that starts its fast discharge): then Hairer's starting-step heuristic, capped
//!   by that proposal, chooses it.
//! - **Counts** ([`Stats`]): accepted and rejected flow steps, flow-map evaluations, jumps
//!   (every application of a jump map) and jump instants (distinct times at which one or more
//!   jumps took place).
//! - The hot path allocates nothing: states and stages are `[f64; N]` arrays on the stack.
//!
//! The Dormand–Prince arithmetic ([`dopri5`]: stages, error norm, dense output, starting
//! step), the step loop ([`attempt`]: the step tried, rejected and retried smaller until
//! accepted), the step-size controller ([`control`]) and the root finder ([`root`]) are also
//! used on their own, over a run-time sized state (`Vec<f64>`, [`dopri5::State`]), by a
//! master that integrates FMI Model Exchange FMUs, whose dimension and events are known only
//! at run time (package cosim, `model_exchange`): one implementation for both. Such a caller
//! keeps the step's buffers ([`dopri5::Step`], [`dopri5::Stages`]) between steps and gives a
//! right-hand side that writes into a buffer and may fail ([`dopri5::step_in`]), so that its
//! steps allocate nothing either.
//!
//! A crossing that enters and leaves the jump set within one step (the guard is negative at
//! both ends) is not seen, as in every step-end sign test; `max_step` bounds how long such an
//! excursion can be. The guards of the paper's models are monotone in time between jumps, so
//! this cannot happen there.
//!
//! # Why not an existing crate
//! Checked on crates.io: `ode_solvers` (DOPRI5 and DOP853 with dense output on a fixed grid,
//! a `solout` callback that can only stop the run; no event location), `russell_ode` (dense
//! output, no root finding; heap `Vector`s in every step), `diffsol` (root finding that stops
//! the solver; restarting after a state jump means re-initialising the problem, and its state
//! types live on the heap) and `differential-equations` (Brent event location, but events
//! report or terminate; an API that changes from release to release). None applies jump maps
//! with a discrete state, orders simultaneous jumps, or guards against Zeno loops, and the
//! paper's regulator makes tens of thousands of jumps per run, so restarting a general solver
//! at each of them would dominate the cost. The integrator here is small (one RK pair, one
//! root finder, one loop) and is tested against closed forms in `tests/hybrid_integrator.rs` of the physics crate
//! (package thermoreg, which re-exports this crate as `thermoreg::hybrid`).

pub mod dopri5;
pub mod root;

pub use dopri5::Dense;

/// A hybrid system with continuous state `[f64; N]` and discrete state `Self::Discrete`.
pub trait HybridSystem<const N: usize> {
    /// The discrete state (switches, modes); `()` when there is none.
    type Discrete: Copy + std::fmt::Debug;

    /// Flow map: `dx/dt = f(t, x, d)`.
    fn flow(&self, t: f64, x: &[f64; N], d: &Self::Discrete) -> [f64; N];

    /// Number of guards (jump conditions); may depend on the system's configuration.
    fn guard_count(&self) -> usize;

    /// Guard `k`: the jump set `D_k` is `guard(k, ..) >= 0`.
    fn guard(&self, k: usize, t: f64, x: &[f64; N], d: &Self::Discrete) -> f64;

    /// Jump map `G_k`, applied when guard `k` is `>= 0`. It must leave guard `k` negative
    /// (otherwise the system is Zeno at that instant).
    fn jump(&self, k: usize, t: f64, x: &mut [f64; N], d: &mut Self::Discrete);
}

/// One accepted piece of flow, `[t_start, t_end]`, with its continuous extension. A jump, if
/// any, happens at `t_end`, after the segment has been reported.
#[derive(Clone, Copy)]
pub struct Segment<'a, const N: usize> {
    pub t_start: f64,
    pub t_end: f64,
    dense: &'a Dense<[f64; N]>,
}

impl<const N: usize> Segment<'_, N> {
    /// The state at `t` in `[t_start, t_end]`, from the dense output.
    pub fn eval(&self, t: f64) -> [f64; N] {
        self.dense.eval(t)
    }
}

/// Receives the solution as it is computed. Both methods do nothing by default.
pub trait Observer<const N: usize, D> {
    /// An accepted flow segment; `d` is the discrete state during it.
    fn flow(&mut self, _segment: &Segment<'_, N>, _d: &D) {}
    /// Guard `guard` jumped at `t` from `(x_before, d_before)` to `(x_after, d_after)`.
    fn jump(&mut self, _t: f64, _guard: usize, _before: (&[f64; N], &D), _after: (&[f64; N], &D)) {}
}

impl<const N: usize, D> Observer<N, D> for () {}

/// Integrator options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Relative tolerance of the flow.
    pub rtol: f64,
    /// Absolute tolerance of the flow.
    pub atol: f64,
    /// Largest flow step (s).
    pub max_step: f64,
    /// Width of the final bracket of a guard crossing (s); never below 4 units in the last
    /// place of t, so 0 means "as fine as the resolution of t allows". Default 1e-14 s: each
    /// event is late by at most that, and such lateness accumulates over the thousands of
    /// spikes of a run (model B resets V_i exactly, so spike k is late by the sum of the
    /// lateness of spikes 1..k).
    pub event_tol: f64,
    /// More consecutive jumps than this at one instant is an error (Zeno).
    pub max_jumps_per_instant: u32,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            rtol: 1e-8,
            atol: 1e-10,
            max_step: 0.1,
            event_tol: 1e-14,
            max_jumps_per_instant: 64,
        }
    }
}

/// Work counters of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Stats {
    pub accepted_steps: u64,
    pub rejected_steps: u64,
    pub flow_evals: u64,
    /// Applications of a jump map.
    pub jumps: u64,
    /// Distinct instants at which one or more jumps took place.
    pub jump_instants: u64,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HybridError {
    #[error("invalid solver option `{name}` = {value}: {rule}")]
    BadOption {
        name: &'static str,
        value: f64,
        rule: &'static str,
    },
    #[error("initial state is not finite")]
    NonFiniteInitialState,
    #[error("step size {h:e} s too small at t = {t} s (state or flow not finite, or too stiff)")]
    StepTooSmall { t: f64, h: f64 },
    #[error("{jumps} consecutive jumps at t = {t} s (last by guard {guard}): Zeno behaviour")]
    Zeno { t: f64, jumps: u32, guard: usize },
    #[error("end time {t_end} s is not finite or lies before the current time {t} s")]
    BadEndTime { t: f64, t_end: f64 },
}

impl Options {
    pub fn validate(&self) -> Result<(), HybridError> {
        let bad = |name, value, rule| Err(HybridError::BadOption { name, value, rule });
        if !(self.rtol.is_finite() && self.rtol > 0.0) {
            return bad("rtol", self.rtol, "must be positive and finite");
        }
        if !(self.atol.is_finite() && self.atol > 0.0) {
            return bad("atol", self.atol, "must be positive and finite");
        }
        if self.max_step.is_nan() || self.max_step <= 0.0 {
            return bad("max_step", self.max_step, "must be positive");
        }
        if !(self.event_tol.is_finite() && self.event_tol >= 0.0) {
            return bad(
                "event_tol",
                self.event_tol,
                "must be non-negative and finite",
            );
        }
        if self.max_jumps_per_instant == 0 {
            return bad("max_jumps_per_instant", 0.0, "must be at least 1");
        }
        Ok(())
    }
}

/// The step-size controller of Hairer's DOPRI5 (a PI controller), shared by [`Integrator`]
/// and other loops over [`dopri5::step`].
pub mod control {
    const SAFETY: f64 = 0.9;
    const FAC_MIN: f64 = 0.2; // a step shrinks by at most 5x
    const FAC_MAX: f64 = 10.0; // and grows by at most 10x
    const BETA: f64 = 0.04; // PI stabilisation
    const EXPO1: f64 = 0.2 - BETA * 0.75;
    /// After jumps, the step is re-estimated when the weighted flow norm grew by more than
    /// this.
    pub const RESTART_RATIO: f64 = 4.0;
    /// `facold` at the start and after jumps.
    pub const FACOLD_START: f64 = 1e-4;

    /// The next step after a step of size `h` with error `err <= 1` was accepted; `facold`
    /// (the previous accepted error) is updated. After a rejection the step does not grow.
    #[inline(always)]
    pub fn accepted(h: f64, err: f64, facold: &mut f64, rejected: bool) -> f64 {
        let fac11 = err.powf(EXPO1);
        let fac = (fac11 / facold.powf(BETA) / SAFETY).clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
        let mut h_next = h / fac;
        if rejected {
            h_next = h_next.min(h);
        }
        *facold = err.max(1e-4);
        h_next
    }

    /// The step to retry after a step of size `h` with error `err > 1` (or not finite) was
    /// rejected.
    #[inline(always)]
    pub fn rejected(h: f64, err: f64) -> f64 {
        h / if err.is_finite() {
            (err.powf(EXPO1) / SAFETY).min(1.0 / FAC_MIN)
        } else {
            1.0 / FAC_MIN
        }
    }

    /// Whether a step `h` at time `t` is below the resolution of t (the integrator gives up).
    #[inline(always)]
    pub fn too_small(h: f64, t: f64) -> bool {
        h <= 16.0 * f64::EPSILON * t.abs().max(1e-300)
    }

    /// RMS of `dx/dt` weighted like the error: `atol + rtol |x|`.
    #[inline]
    pub fn weighted_rms(dx: &[f64], x: &[f64], rtol: f64, atol: f64) -> f64 {
        let sum: f64 = dx
            .iter()
            .zip(x)
            .map(|(f, x)| (f / (atol + rtol * x.abs())).powi(2))
            .sum();
        (sum / dx.len() as f64).sqrt()
    }
}
use control::RESTART_RATIO;

/// An accepted step of [`attempt`]; the step itself is in the caller's [`dopri5::Step`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Accepted {
    /// Its size.
    pub h: f64,
    /// Its end: `t + h`, or the target itself when the step was cut to land on it.
    pub t1: f64,
    /// Whether it ends on the target.
    pub last: bool,
    /// The size proposed for the next step (the PI controller, [`control::accepted`]).
    pub h_next: f64,
    /// The attempts rejected before it.
    pub rejected: u64,
}

/// Why [`attempt`] took no step.
#[derive(Debug, Clone, PartialEq)]
pub enum AttemptError<E> {
    /// The right-hand side failed.
    Flow(E),
    /// The step fell below the resolution of t ([`control::too_small`]) after `rejected`
    /// attempts, every one rejected (the caller counts them as it counts those before an
    /// accepted step).
    StepTooSmall { t: f64, h: f64, rejected: u64 },
}

/// One accepted Dormand–Prince step from `(t, y)` (`k1 = f(t, y)`) towards `target`: the
/// step loop of [`Integrator`], shared with other loops over [`dopri5::step_in`] (the Model
/// Exchange master of package cosim). It tries `proposal`, or the rest of the way when that
/// is within 1% of it (so that no sliver of a step is left), and retries smaller steps
/// ([`control::rejected`]) until the error estimate is at most 1; a rejected step is never
/// the last one. `facold` is the PI controller's memory; the step is left in `step`.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn attempt<S: dopri5::State, E>(
    f: &mut impl FnMut(f64, &S, &mut S) -> Result<(), E>,
    t: f64,
    y: &S,
    k1: &S,
    target: f64,
    proposal: f64,
    rtol: f64,
    atol: f64,
    facold: &mut f64,
    step: &mut dopri5::Step<S>,
    stages: &mut dopri5::Stages<S>,
) -> Result<Accepted, AttemptError<E>> {
    let remaining = target - t;
    let mut h = proposal;
    let mut last = false;
    if 1.01 * h >= remaining {
        h = remaining;
        last = true;
    }
    let mut rejected = 0;
    loop {
        dopri5::step_in(f, t, y, k1, h, rtol, atol, step, stages).map_err(AttemptError::Flow)?;
        let err = step.error;
        if err <= 1.0 {
            let h_next = control::accepted(h, err, facold, rejected > 0);
            let t1 = if last { target } else { t + h };
            return Ok(Accepted {
                h,
                t1,
                last,
                h_next,
                rejected,
            });
        }
        rejected += 1;
        last = false;
        h = control::rejected(h, err);
        if control::too_small(h, t) {
            return Err(AttemptError::StepTooSmall { t, h, rejected });
        }
    }
}

/// Solves a [`HybridSystem`] forward in time; can be advanced piecewise.
pub struct Integrator<const N: usize, S: HybridSystem<N>> {
    system: S,
    options: Options,
    t: f64,
    x: [f64; N],
    d: S::Discrete,
    /// `f(t, x, d)`: the first stage of the next step.
    k1: [f64; N],
    /// Proposed size of the next step.
    h: f64,
    facold: f64,
    /// Whether the jumps at the current instant have been processed.
    settled: bool,
    stats: Stats,
}

impl<const N: usize, S: HybridSystem<N>> Integrator<N, S> {
    /// Starts at `(t0, x0, d0)`. Jumps enabled at `t0` are applied by the first
    /// [`advance_to`](Self::advance_to), so that its observer sees them.
    pub fn new(
        system: S,
        t0: f64,
        x0: [f64; N],
        d0: S::Discrete,
        options: Options,
    ) -> Result<Self, HybridError> {
        options.validate()?;
        if !t0.is_finite() || x0.iter().any(|v| !v.is_finite()) {
            return Err(HybridError::NonFiniteInitialState);
        }
        let mut it = Self {
            k1: [0.0; N],
            system,
            options,
            t: t0,
            x: x0,
            d: d0,
            h: options.max_step,
            facold: control::FACOLD_START,
            settled: false,
            stats: Stats::default(),
        };
        it.k1 = it.eval_flow(t0, &x0);
        it.h = it.estimate_step();
        Ok(it)
    }

    pub fn time(&self) -> f64 {
        self.t
    }
    pub fn state(&self) -> &[f64; N] {
        &self.x
    }
    pub fn discrete(&self) -> &S::Discrete {
        &self.d
    }
    pub fn stats(&self) -> &Stats {
        &self.stats
    }
    pub fn system(&self) -> &S {
        &self.system
    }
    pub fn options(&self) -> &Options {
        &self.options
    }

    fn eval_flow(&mut self, t: f64, x: &[f64; N]) -> [f64; N] {
        self.stats.flow_evals += 1;
        self.system.flow(t, x, &self.d)
    }

    /// RMS of `dx/dt` weighted like the error: `atol + rtol |x|`.
    fn flow_norm(&self, dx: &[f64; N]) -> f64 {
        let Options { rtol, atol, .. } = self.options;
        control::weighted_rms(dx, &self.x, rtol, atol)
    }

    fn estimate_step(&mut self) -> f64 {
        let (system, d) = (&self.system, self.d);
        let mut evals = 0;
        let h = dopri5::initial_step(
            &mut |t, x| {
                evals += 1;
                system.flow(t, x, &d)
            },
            self.t,
            &self.x,
            &self.k1,
            self.options.rtol,
            self.options.atol,
            self.options.max_step,
        );
        self.stats.flow_evals += evals;
        h
    }

    /// Applies the jumps enabled at the current instant, lowest guard index first, re-checking
    /// all guards after each one.
    fn settle(&mut self, observer: &mut impl Observer<N, S::Discrete>) -> Result<(), HybridError> {
        self.settled = true;
        let mut count = 0u32;
        loop {
            let (t, x, d) = (self.t, &self.x, &self.d);
            let Some(k) =
                (0..self.system.guard_count()).find(|&k| self.system.guard(k, t, x, d) >= 0.0)
            else {
                break;
            };
            count += 1;
            if count > self.options.max_jumps_per_instant {
                return Err(HybridError::Zeno {
                    t,
                    jumps: count - 1,
                    guard: k,
                });
            }
            let (x_before, d_before) = (self.x, self.d);
            self.system.jump(k, t, &mut self.x, &mut self.d);
            self.stats.jumps += 1;
            observer.jump(t, k, (&x_before, &d_before), (&self.x, &self.d));
        }
        if count > 0 {
            self.stats.jump_instants += 1;
            let before = self.flow_norm(&self.k1);
            self.k1 = self.eval_flow(self.t, &self.x.clone());
            self.facold = control::FACOLD_START;
            // A jump that makes the flow much faster (a neuron starting its discharge) gets a
            // fresh step estimate; otherwise the step proposed before the jump stands.
            if self.flow_norm(&self.k1) > RESTART_RATIO * before {
                self.h = self.h.min(self.estimate_step());
            }
        }
        Ok(())
    }

    /// Integrates up to `t_end` (flows and jumps), reporting to `observer`. On return the time
    /// is `t_end` and the jumps enabled at `t_end` have been applied.
    pub fn advance_to(
        &mut self,
        t_end: f64,
        observer: &mut impl Observer<N, S::Discrete>,
    ) -> Result<(), HybridError> {
        if !t_end.is_finite() || t_end < self.t {
            return Err(HybridError::BadEndTime { t: self.t, t_end });
        }
        if !self.settled {
            self.settle(observer)?;
        }
        let Options {
            rtol,
            atol,
            max_step,
            event_tol,
            ..
        } = self.options;
        // The buffers of a step, on the stack.
        let mut step = dopri5::Step::zeros_like(&self.x);
        let mut stages = dopri5::Stages::zeros_like(&self.x);
        while self.t < t_end {
            let t = self.t;
            let proposal = self.h.min(max_step);
            let (system, d) = (&self.system, self.d);
            let mut evals = 0;
            let accepted = attempt(
                &mut |t, x: &[f64; N], dx: &mut [f64; N]| {
                    evals += 1;
                    *dx = system.flow(t, x, &d);
                    Ok::<(), std::convert::Infallible>(())
                },
                t,
                &self.x,
                &self.k1,
                t_end,
                proposal,
                rtol,
                atol,
                &mut self.facold,
                &mut step,
                &mut stages,
            );
            self.stats.flow_evals += evals;
            let Accepted {
                t1,
                last,
                h_next,
                rejected,
                ..
            } = match accepted {
                Ok(a) => a,
                Err(AttemptError::StepTooSmall { t, h, rejected }) => {
                    self.stats.rejected_steps += rejected;
                    return Err(HybridError::StepTooSmall { t, h });
                }
                Err(AttemptError::Flow(never)) => match never {},
            };
            self.stats.rejected_steps += rejected;
            self.stats.accepted_steps += 1;

            // Event location: the earliest crossing of any guard in (t, t1]. The state at the
            // step's end is the RK solution itself, elsewhere the dense output.
            let state_at = |s: f64| if s == t1 { step.y1 } else { step.dense.eval(s) };
            let mut event: Option<f64> = None;
            for k in 0..self.system.guard_count() {
                let upper = event.unwrap_or(t1);
                let g1 = self.system.guard(k, upper, &state_at(upper), &self.d);
                if g1.is_nan() || g1 < 0.0 {
                    continue;
                }
                let g0 = self.system.guard(k, t, &self.x, &self.d);
                let (system, d) = (&self.system, &self.d);
                let (_, te) = root::bracket(
                    |s| system.guard(k, s, &state_at(s), d),
                    t,
                    upper,
                    g0,
                    g1,
                    event_tol,
                );
                event = Some(te);
            }

            match event {
                Some(te) => {
                    let x_e = state_at(te);
                    observer.flow(
                        &Segment {
                            t_start: t,
                            t_end: te,
                            dense: &step.dense,
                        },
                        &self.d,
                    );
                    self.t = te;
                    self.x = x_e;
                    self.h = h_next;
                    self.settle(observer)?;
                }
                None => {
                    observer.flow(
                        &Segment {
                            t_start: t,
                            t_end: t1,
                            dense: &step.dense,
                        },
                        &self.d,
                    );
                    self.t = t1;
                    self.x = step.y1;
                    self.k1 = step.k7;
                    // A step shortened to land on t_end says little about the next one.
                    self.h = if last { h_next.max(proposal) } else { h_next };
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    /// x' = -x at t0 = 1 s only, NaN at every later time: every attempt of the first step
    /// has a stage after t0 (the smallest stage offset, h / 5 with h above 16 eps, is
    /// more than an ulp of 1), so its error is NaN and it is rejected, until the step
    /// falls below the resolution of t. `calls` counts the evaluations after t0.
    struct NanAfterStart {
        calls: Cell<u64>,
    }

    impl HybridSystem<1> for NanAfterStart {
        type Discrete = ();
        fn flow(&self, t: f64, x: &[f64; 1], _: &()) -> [f64; 1] {
            if t == 1.0 {
                [-x[0]]
            } else {
                self.calls.set(self.calls.get() + 1);
                [f64::NAN]
            }
        }
        fn guard_count(&self) -> usize {
            0
        }
        fn guard(&self, _: usize, _: f64, _: &[f64; 1], _: &()) -> f64 {
            -1.0
        }
        fn jump(&self, _: usize, _: f64, _: &mut [f64; 1], _: &mut ()) {}
    }

    #[test]
    fn the_attempts_rejected_before_the_step_falls_too_small_are_counted() {
        let system = NanAfterStart {
            calls: Cell::new(0),
        };
        let mut it = Integrator::new(system, 1.0, [1.0], (), Options::default()).unwrap();
        // The initial step estimate evaluated the flow after t0 too.
        let before = it.system().calls.get();
        let e = it.advance_to(2.0, &mut ()).unwrap_err();
        assert!(matches!(e, HybridError::StepTooSmall { .. }), "{e}");
        // Each attempt evaluates the six stages after the first (first same as last: k1 is
        // the flow at t0); none was accepted.
        let attempts = it.system().calls.get() - before;
        assert_eq!(attempts % 6, 0, "{attempts} evaluations");
        assert!(attempts / 6 > 1, "{attempts} evaluations");
        assert_eq!(it.stats().accepted_steps, 0);
        assert_eq!(it.stats().rejected_steps, attempts / 6);
    }
}
