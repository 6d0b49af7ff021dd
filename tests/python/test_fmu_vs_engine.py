"""The SpikingRegulator FMU driven by fmpy against the Rust library run directly by the release
`thermoreg` binary: `thermoreg tune --json` measures u~(T) (scenario `ubar`, DESIGN.md 4:
T held at 0, 1, ..., 80 degC for 20 s each, model B, no feedforward) with the exact engine and
derives T_set and the slopes from it. The same curve measured here through the FMU's
fmi2DoStep, with the same sampling, must give the same numbers; and the crossing of V_G1 and
V_G2 that the binary reports must be the one of the paper's equations computed in Python.
"""

import json
import subprocess

import numpy as np
import pytest

from test_fmu_simulate import v_g_cold, v_g_warm

# The binary's defaults (src/averaged.rs, src/cli): levels 0..80 degC by 1, 20 s each, the fit
# half width 10 degC, the T_set regression window 3 degC. The sampling interval is raised from
# 1e-4 to 1e-2 s (a CLI option) so that the Python loop stays at ~1.6e5 steps.
LEVELS = np.arange(0.0, 81.0, 1.0)
DWELL = 20.0
SAMPLE_DT = 0.01
FIT_HALF_WIDTH = 10.0
T_SET_WINDOW = 3.0


def ubar_through_fmu(slave):
    """u~ per level: the trapezoidal mean of u sampled every SAMPLE_DT, as the library does,
    one fmi2DoStep per sample, the state carried from level to level."""
    f = slave.fmu
    vr_u, vr_t, vr_amb = slave.vr["u"], slave.vr["T_core"], slave.vr["T_amb"]
    samples = int(round(DWELL / SAMPLE_DT))
    h = DWELL / samples
    n = 0
    means = []
    u_prev = f.getReal([vr_u])[0]
    for level in LEVELS:
        f.setReal([vr_t, vr_amb], [level, level])
        total = 0.0
        for _ in range(samples):
            t, t_next = n * h, (n + 1) * h
            f.doStep(t, t_next - t)
            n += 1
            u = f.getReal([vr_u])[0]
            total += 0.5 * (u_prev + u)
            u_prev = u
        means.append(total / samples)
    return np.array(means)


def ols(x, y):
    slope = np.sum((x - x.mean()) * (y - y.mean())) / np.sum((x - x.mean()) ** 2)
    return slope, y.mean() - slope * x.mean()


def tuning_from_curve(t, u):
    """T_set, the fitted and the local slope, defined as in the library (src/averaged.rs):
    the zero of the least-squares line through the levels within 3 degC of the bracketed zero;
    the least-squares slope within 10 degC of T_set; the slope between the two levels that
    bracket T_set."""
    k = next(i for i in range(1, len(t)) if (u[i - 1] < 0) != (u[i] < 0) or u[i] == 0)
    t0 = t[k - 1] + u[k - 1] / (u[k - 1] - u[k]) * (t[k] - t[k - 1])
    w = np.abs(t - t0) <= T_SET_WINDOW
    slope, intercept = ols(t[w], u[w])
    t_set = -intercept / slope
    fit = np.abs(t - t_set) <= FIT_HALF_WIDTH
    slope_fit, _ = ols(t[fit], u[fit])
    j = max(1, int(np.argmax(t > t_set)))
    local = (u[j] - u[j - 1]) / (t[j] - t[j - 1])
    return t_set, slope_fit, local


def gate_crossing(lo=0.0, hi=100.0):
    """Where V_G1 = V_G2 (eqs. gate1, gate2): bisection to the last bit."""
    diff = lambda t: v_g_warm(t) - v_g_cold(t)
    f_lo = diff(lo)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if (diff(mid) > 0) == (f_lo > 0):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@pytest.fixture(scope="module")
def tune_json(thermoreg_bin):
    r = subprocess.run([str(thermoreg_bin), "tune", "--json", "--ubar-sample-dt", repr(SAMPLE_DT)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def test_gate_crossing_of_the_binary_is_that_of_the_paper_equations(tune_json):
    # Both are bisections to full precision of the same equations, written twice (Rust and
    # here); near the root the difference V_G1 - V_G2 changes by ~1e-2 V/degC and is computed
    # to ~1e-15 V, so the roots agree to ~1e-13 degC. DESIGN.md 3.1: 39.83 degC.
    assert tune_json["gate_crossing_c"] == pytest.approx(gate_crossing(), abs=1e-9)
    assert round(gate_crossing(), 2) == 39.83


def test_ubar_curve_through_the_fmu_equals_the_engine(make_slave, tune_json):
    s = make_slave("SpikingRegulator")
    s.init(model=1, feedforward=False, T_core=0.0, T_amb=0.0)
    u = ubar_through_fmu(s)
    t_set, slope, local = tuning_from_curve(LEVELS, u)
    # Same engine, same sampling instants up to rounding: the FMU's clock is the master's
    # n*h, the library's a running sum of h, which drifts by at most n ulp(t)/2 ~ 1.8e-8 s
    # after n = 1.62e5 samples. Between spikes u decays at |du/dt| <= ~4 V/s (buffer leak
    # 2/(C_fb R10)), so a level mean can differ by <= ~8e-8 V, T_set by that over the slope
    # (0.016 V/degC): <= 5e-6 degC; the slopes by <= 1e-5 relative. (Measured: 5.9e-10 V per
    # level, nearly uniform, T_set 3.5e-8 degC, slopes 1e-10.) A real difference (another
    # model, the feedforward path, one spike more in a level) moves a level mean by >= 1e-4 V
    # and T_set by >= 6e-3 degC.
    assert t_set == pytest.approx(tune_json["t_set_c"], abs=1e-5)
    assert slope == pytest.approx(tune_json["slope_u_per_degc"], rel=1e-5)
    assert local == pytest.approx(tune_json["local_slope_u_per_degc"], rel=1e-5)
    # The curve is the paper's shape: negative when cold, positive when warm, T_set near
    # 39.84 degC (the paper's value, DESIGN.md 3.1).
    assert u[0] < 0 < u[-1]
    assert abs(t_set - 39.84) < 0.1
