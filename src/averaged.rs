//! The averaged model of paper section IV: the curve u~(T), the set point T_set, the
//! steady-state actuation map B(u), the slope c, the tuned feedforward gain K = alpha/c and the
//! predicted equilibrium errors.
//!
//! u~(T) is measured as the paper does (section V, Fig. u_Vs_T): the regulator alone runs with
//! the core temperature held at T for `dwell` seconds, level after level (1 degC steps, state
//! carried over from one level to the next), and u is averaged over each level. The runs use
//! the exact engine, so the only error in a level's mean is the sampling of u on a grid of
//! `sample_dt` (trapezoidal rule on a signal that jumps at spikes: an error of order
//! `jump * sample_dt / dwell` per spike, far below the 1e-3 V that matters here).

use crate::circuit::{actuator, amplifier, lowpass};
use crate::exact::{EngineError, ExactEngine};
use crate::params::{ParamError, PlantParams, RegulatorParams, SpikeModel};

/// How u~(T) is measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UbarOptions {
    /// Lowest level (degC); the paper's Fig. u_Vs_T starts at 0 degC.
    pub t_min: f64,
    /// Highest level (degC); the paper goes to 80 degC.
    pub t_max: f64,
    /// Level spacing (degC): 1 degC in the paper.
    pub t_step: f64,
    /// Time at each level (s): 20 s in the paper.
    pub dwell: f64,
    /// Sampling interval of u for the mean (s).
    pub sample_dt: f64,
    /// Which hybrid model's spikes (the paper uses model B).
    pub model: SpikeModel,
}

impl Default for UbarOptions {
    fn default() -> Self {
        Self {
            t_min: 0.0,
            t_max: 80.0,
            t_step: 1.0,
            dwell: 20.0,
            sample_dt: 1e-4,
            model: SpikeModel::B,
        }
    }
}

/// u~(T) sampled at the levels.
#[derive(Debug, Clone, PartialEq)]
pub struct UbarCurve {
    pub t: Vec<f64>,
    pub u_mean: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AveragedError {
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error(transparent)]
    Engine(#[from] EngineError),
    #[error("u~(T) has no zero crossing between {0} and {1} degC: no set point")]
    NoSetPoint(f64, f64),
    #[error("bad u~ options: {0}")]
    Options(String),
}

/// Measures u~(T) on the levels of `opts` (feedback buffer only: u = u_fb, as in the paper's
/// section IV-A). `progress` is told after each level.
pub fn ubar_curve(
    regulator: &RegulatorParams,
    opts: &UbarOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<UbarCurve, AveragedError> {
    if !(opts.t_step > 0.0 && opts.dwell > 0.0 && opts.sample_dt > 0.0 && opts.t_max >= opts.t_min)
    {
        return Err(AveragedError::Options(format!("{opts:?}")));
    }
    let mut p = *regulator;
    p.feedforward = false;
    let mut engine = ExactEngine::new(p, opts.model)?;
    let levels = ((opts.t_max - opts.t_min) / opts.t_step).round() as usize + 1;
    let samples = (opts.dwell / opts.sample_dt).round().max(1.0) as usize;
    let h = opts.dwell / samples as f64;
    let mut curve = UbarCurve {
        t: Vec::with_capacity(levels),
        u_mean: Vec::with_capacity(levels),
    };
    for level in 0..levels {
        let t_core = opts.t_min + level as f64 * opts.t_step;
        // Trapezoidal mean over the level; u is held by the engine between samples only in
        // the sense that it is sampled, the engine itself is exact.
        let mut u_prev = engine.outputs().u;
        let mut sum = 0.0;
        for _ in 0..samples {
            engine.advance(t_core, t_core, h)?;
            let u = engine.outputs().u;
            sum += 0.5 * (u_prev + u);
            u_prev = u;
        }
        curve.t.push(t_core);
        curve.u_mean.push(sum / samples as f64);
        progress(level + 1, levels);
    }
    Ok(curve)
}

/// The steady-state actuation map B(u) (paper eq. T): a constant u through the low-pass
/// filter (DC gain R10/(R9+R10)), the amplifier (1 + R4/R5) and the actuator A.
pub fn b_of_u(regulator: &RegulatorParams, plant: &PlantParams, u: f64) -> f64 {
    actuator::a(
        plant,
        amplifier::v_out(regulator, lowpass::dc_gain(regulator) * u),
    )
}

/// Zero of u~ by linear interpolation between the two levels that bracket its first sign
/// change.
pub fn bracketed_zero(curve: &UbarCurve) -> Result<f64, AveragedError> {
    for k in 1..curve.t.len() {
        let (u0, u1) = (curve.u_mean[k - 1], curve.u_mean[k]);
        if u0 == 0.0 {
            return Ok(curve.t[k - 1]);
        }
        if (u0 < 0.0) != (u1 < 0.0) || u1 == 0.0 {
            let w = u0 / (u0 - u1);
            return Ok(curve.t[k - 1] + w * (curve.t[k] - curve.t[k - 1]));
        }
    }
    let (first, last) = (
        curve.t.first().copied().unwrap_or(f64::NAN),
        curve.t.last().copied().unwrap_or(f64::NAN),
    );
    Err(AveragedError::NoSetPoint(first, last))
}

/// Half width (degC) of the window of levels whose regression line gives T_set.
pub const T_SET_FIT_HALF_WIDTH: f64 = 3.0;

/// The set point T_set: the zero of u~(T). Each level's mean carries a scatter of about
/// 1e-3 V (0.06 degC at the curve's slope): near T_set the warm and cold neurons fire at
/// almost the same rate, so over a 20 s level their relative phase barely drifts and the
/// level's mean depends on it (model B's jumps do not commute, DESIGN.md 3.9). Interpolating
/// between two levels keeps that scatter; the zero of the least-squares line through the
/// levels within [`T_SET_FIT_HALF_WIDTH`] of the bracketed zero averages it out over
/// 2*3+1 levels, where u~ is linear to well below the scatter.
pub fn t_set(curve: &UbarCurve) -> Result<f64, AveragedError> {
    let t0 = bracketed_zero(curve)?;
    let window = curve
        .t
        .iter()
        .copied()
        .zip(curve.u_mean.iter().copied())
        .filter(|(t, _)| (t - t0).abs() <= T_SET_FIT_HALF_WIDTH);
    if window.clone().count() < 3 {
        return Ok(t0);
    }
    let (slope, intercept) = ols_line(window);
    if slope > 0.0 && slope.is_finite() {
        Ok(-intercept / slope)
    } else {
        Ok(t0)
    }
}

/// Least-squares line y = slope x + intercept.
fn ols_line(points: impl Iterator<Item = (f64, f64)> + Clone) -> (f64, f64) {
    let n = points.clone().count() as f64;
    let (sx, sy) = points
        .clone()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    let (mx, my) = (sx / n, sy / n);
    let slope = ols_slope(points);
    (slope, my - slope * mx)
}

/// Least-squares slope of y against x.
fn ols_slope(points: impl Iterator<Item = (f64, f64)> + Clone) -> f64 {
    let n = points.clone().count() as f64;
    let (sx, sy) = points
        .clone()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    let (mx, my) = (sx / n, sy / n);
    let (sxy, sxx) = points.fold((0.0, 0.0), |(a, b), (x, y)| {
        (a + (x - mx) * (y - my), b + (x - mx) * (x - mx))
    });
    sxy / sxx
}

/// Everything the averaged model predicts, derived from one measured curve.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Tuning {
    /// Zero of u~ (degC).
    pub t_set_c: f64,
    /// Slope of u~ at T_set (V/degC), least squares over |T - T_set| <= `fit_half_width`.
    pub slope_u_per_degc: f64,
    /// c: slope of B~(e) = B(u~(e + T_set)) near e = 0 (1/s), = B'(u) * slope of u~.
    pub c_per_s: f64,
    /// Local slope of u~ between the two levels bracketing T_set (V/degC), for comparison.
    pub local_slope_u_per_degc: f64,
    /// K = alpha / c (paper section IV-B).
    pub k_tuned: f64,
    /// The paper's K = 0.9 (section V), which this project does not reproduce (DESIGN.md 3.6).
    pub k_paper: f64,
    /// Half width of the fit window (degC): the paper's linear region [30, 50] around 40.
    pub fit_half_width: f64,
}

/// The paper's feedforward gain (section V).
pub const K_PAPER: f64 = 0.9;

/// Derives T_set, c and K from a measured curve. The slope is fitted over the paper's
/// "roughly linear" region |e| <= 10 degC (section IV-A: B~(e) ~ c e for e in [-10, 10]),
/// since that is the range over which the equilibrium-error formulas are used.
pub fn tune(
    curve: &UbarCurve,
    regulator: &RegulatorParams,
    plant: &PlantParams,
    fit_half_width: f64,
) -> Result<Tuning, AveragedError> {
    let t_set_c = t_set(curve)?;
    let window = curve
        .t
        .iter()
        .copied()
        .zip(curve.u_mean.iter().copied())
        .filter(move |(t, _)| (t - t_set_c).abs() <= fit_half_width);
    let slope = ols_slope(window);
    let k = curve
        .t
        .iter()
        .position(|&t| t > t_set_c)
        .unwrap_or(curve.t.len() - 1)
        .max(1);
    let local = (curve.u_mean[k] - curve.u_mean[k - 1]) / (curve.t[k] - curve.t[k - 1]);
    // B is linear in u, so B'(u) = B(1).
    let c = b_of_u(regulator, plant, 1.0) * slope;
    Ok(Tuning {
        t_set_c,
        slope_u_per_degc: slope,
        c_per_s: c,
        local_slope_u_per_degc: local,
        k_tuned: plant.alpha / c,
        k_paper: K_PAPER,
        fit_half_width,
    })
}

/// Equilibrium error without feedforward, `e* = alpha/(alpha + c) d` (paper section IV-A).
pub fn e_star_feedback(alpha: f64, c: f64, d: f64) -> f64 {
    alpha / (alpha + c) * d
}

/// Equilibrium error with feedforward gain K, `e* = (alpha - K c)/(alpha + c) d` (IV-B).
pub fn e_star_feedforward(alpha: f64, c: f64, k: f64, d: f64) -> f64 {
    (alpha - k * c) / (alpha + c) * d
}

/// The equilibrium of the averaged model with the measured (nonlinear) curve instead of its
/// linearization: the T that solves `alpha (T_amb - T) = B(u~(T)) + K B(u~(T_amb))` (paper
/// eqs. T and simpleT with the sign of eq. 1, DESIGN.md 3.2), with u~ interpolated linearly.
/// Used to separate the error of the linearization from the error of the averaging.
pub fn equilibrium_nonlinear(
    curve: &UbarCurve,
    regulator: &RegulatorParams,
    plant: &PlantParams,
    t_amb: f64,
    k: f64,
) -> f64 {
    let ubar = |t: f64| interpolate(curve, t);
    let residual = |t: f64| {
        plant.alpha * (t_amb - t)
            - b_of_u(regulator, plant, ubar(t))
            - k * b_of_u(regulator, plant, ubar(t_amb))
    };
    // The residual decreases strictly in T (u~ increasing, -alpha T): bisection on the curve's
    // range is safe and needs no derivative.
    let (mut lo, mut hi) = (curve.t[0], curve.t[curve.t.len() - 1]);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if residual(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// u~ at T by linear interpolation (held constant outside the measured range).
pub fn interpolate(curve: &UbarCurve, t: f64) -> f64 {
    let n = curve.t.len();
    if t <= curve.t[0] {
        return curve.u_mean[0];
    }
    if t >= curve.t[n - 1] {
        return curve.u_mean[n - 1];
    }
    let k = curve.t.partition_point(|&x| x <= t).clamp(1, n - 1);
    let w = (t - curve.t[k - 1]) / (curve.t[k] - curve.t[k - 1]);
    curve.u_mean[k - 1] + w * (curve.u_mean[k] - curve.u_mean[k - 1])
}

/// The analytic set point: the temperature where the warm and cold gate voltages cross,
/// `V_G1(T) = V_G2(T)` (eqs. gate1, gate2), so both feedback neurons fire at the same rate and
/// the buffer's mean sits at V_A/2 (paper section II). Bisection on [lo, hi]; `None` if the
/// gates do not cross there.
pub fn gate_crossing(regulator: &RegulatorParams, lo: f64, hi: f64) -> Option<f64> {
    use crate::circuit::{gate, thermistor};
    let diff = |t: f64| {
        let r = thermistor::r_ntc(&regulator.thermistor, t);
        gate::v_g_warm(regulator, r) - gate::v_g_cold(regulator, r)
    };
    let (mut lo, mut hi) = (lo, hi);
    let (f_lo, f_hi) = (diff(lo), diff(hi));
    if !(f_lo.is_finite() && f_hi.is_finite()) || (f_lo > 0.0) == (f_hi > 0.0) {
        return None;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (diff(mid) > 0.0) == (f_lo > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}
