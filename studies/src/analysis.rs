//! Analysis of sampled signals, shared by the studies: means over time windows, the
//! regulation error in the paper's zoom (30 <= T_amb <= 50 degC), the ripple about a moving
//! mean and the strongest spectral line. Pure functions of slices.

/// Means of `y` over consecutive half-open windows `[k w, (k+1) w)` of a time grid `t`; the
/// last sample (at the stop time) closes the last window. The 1e-9 absorbs the rounding of
/// grid times computed as `k * dt`, so a sample on a boundary opens the next window.
pub fn window_means(t: &[f64], y: &[f64], w: f64) -> Vec<f64> {
    let n = (t.last().copied().unwrap_or(0.0) / w + 1e-9).round() as usize;
    let mut acc = vec![(0.0, 0usize); n.max(1)];
    for (ti, yi) in t.iter().zip(y) {
        let k = ((ti / w + 1e-9).floor() as usize).min(acc.len() - 1);
        acc[k].0 += yi;
        acc[k].1 += 1;
    }
    acc.iter().map(|(s, c)| s / (*c).max(1) as f64).collect()
}

/// Mean and largest |T - T_set| over the samples with 30 <= T_amb <= 50 (the paper's zoom).
pub fn error_30_50(t_core: &[f64], t_amb: &[f64], t_set: f64) -> (f64, f64) {
    let (mut sum, mut max, mut n) = (0.0, 0.0f64, 0usize);
    for (t, _) in t_core
        .iter()
        .zip(t_amb)
        .filter(|(_, a)| (30.0..=50.0).contains(*a))
    {
        let e = (t - t_set).abs();
        sum += e;
        max = max.max(e);
        n += 1;
    }
    (sum / n.max(1) as f64, max)
}

/// Ripple of a signal over a time window: the peak-to-peak and rms of its deviation from a
/// centred moving mean of width `smooth` seconds, and the period of the deviation's strongest
/// spectral line (between one cycle per window and 5 Hz, [`dominant_period`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Ripple {
    pub peak_to_peak: f64,
    pub period_s: f64,
    pub rms: f64,
}

pub fn ripple(t: &[f64], y: &[f64], from: f64, to: f64, smooth: f64) -> Ripple {
    let dt = if t.len() > 1 { t[1] - t[0] } else { 1.0 };
    let m = moving_mean(y, ((smooth / dt).round() as usize).max(1));
    let dev: Vec<(f64, f64)> = (0..t.len())
        .filter(|&i| t[i] >= from && t[i] <= to)
        .map(|i| (t[i], y[i] - m[i]))
        .collect();
    let (mn, mx) = dev
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &(_, d)| {
            (a.min(d), b.max(d))
        });
    let rms = (dev.iter().map(|(_, d)| d * d).sum::<f64>() / dev.len().max(1) as f64).sqrt();
    // Lines up to 5 Hz are searched: sample the deviation every 50 ms (or as given, if coarser).
    let stride = ((0.05 / dt).floor() as usize).max(1);
    let (td, yd): (Vec<f64>, Vec<f64>) = dev.iter().copied().step_by(stride).unzip();
    let f_max = (0.25 / (dt * stride as f64)).min(5.0);
    let period = dominant_period(&td, &yd, 1.0 / (to - from).max(dt), f_max);
    Ripple {
        peak_to_peak: mx - mn,
        period_s: period,
        rms,
    }
}

/// Centred moving mean over `width` samples (shrinking at the ends).
pub fn moving_mean(y: &[f64], width: usize) -> Vec<f64> {
    let half = width / 2;
    let mut prefix = Vec::with_capacity(y.len() + 1);
    prefix.push(0.0);
    for v in y {
        prefix.push(prefix[prefix.len() - 1] + v);
    }
    (0..y.len())
        .map(|i| {
            let lo = i.saturating_sub(half);
            let hi = (i + half + 1).min(y.len());
            (prefix[hi] - prefix[lo]) / (hi - lo) as f64
        })
        .collect()
}

/// Period (s) of the strongest spectral line of `y` between `f_min` and `f_max` (Hz): a direct
/// discrete Fourier sum over a 1e-3-relative frequency grid of the mean-removed signal. Plain
/// and O(n * grid), which is ample for the few seconds of signal it is used on.
pub fn dominant_period(t: &[f64], y: &[f64], f_min: f64, f_max: f64) -> f64 {
    let n = y.len().max(1) as f64;
    let mean = y.iter().sum::<f64>() / n;
    let (mut best_f, mut best_p) = (f64::NAN, -1.0);
    let mut f = f_min;
    while f <= f_max {
        let w = std::f64::consts::TAU * f;
        let (mut re, mut im) = (0.0, 0.0);
        for (ti, yi) in t.iter().zip(y) {
            let (s, c) = (w * ti).sin_cos();
            re += (yi - mean) * c;
            im += (yi - mean) * s;
        }
        let power = re * re + im * im;
        if power > best_p {
            best_p = power;
            best_f = f;
        }
        f *= 1.001;
    }
    1.0 / best_f
}

/// Largest |x| (0 for an empty slice).
pub fn max_abs(d: &[f64]) -> f64 {
    d.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// Root mean square (0 for an empty slice).
pub fn rms(d: &[f64]) -> f64 {
    (d.iter().map(|x| x * x).sum::<f64>() / d.len().max(1) as f64).sqrt()
}

/// Largest |difference| of two sequences, pairwise over their common length.
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Observed order between successive steps: ln(e1/e2) / ln(h1/h2) (none for the first step or
/// a zero error).
pub fn orders(h: &[f64], e: &[f64]) -> Vec<Option<f64>> {
    (0..h.len())
        .map(|i| {
            (i > 0 && e[i] > 0.0 && e[i - 1] > 0.0)
                .then(|| (e[i - 1] / e[i]).ln() / (h[i - 1] / h[i]).ln())
        })
        .collect()
}

/// Max |d| over the samples of each window `[lo, hi)` (the last window closed), 1e-9 s of
/// slack for grid times computed as `k * dt`.
pub fn per_window(t: &[f64], d: &[f64], windows: &[(f64, f64)]) -> Vec<f64> {
    windows
        .iter()
        .enumerate()
        .map(|(k, &(lo, hi))| {
            let last = k + 1 == windows.len();
            t.iter()
                .zip(d)
                .filter(|(ti, _)| **ti >= lo - 1e-9 && (**ti < hi - 1e-9 || last))
                .map(|(_, x)| x.abs())
                .fold(0.0, f64::max)
        })
        .collect()
}
