"""`fmpy.simulate_fmu` runs each FMU alone, and the results are compared with computations made
here, independently of the Rust code:

- ThermalPlant with V_out and T_amb held: the closed form of eq. 1 (DESIGN.md 3.2 sign);
- SpikingRegulator with T_core and T_amb held: the neurons do not see the buffers, so each one
  fires periodically with a period that follows from the paper's equations (thermistor, gate1..
  gate4, ifet, eq. neuron) in closed form; spike counters and f1..f4 are checked against it;
- step-size invariance seen from Python: runs with communication steps 1 ms, 0.1 s, 1 s and a
  single 10 s step agree at their common output points.
"""

import math

import fmpy
import numpy as np
import pytest

# ---------------------------------------------------------------- independent reference

# Table I of the paper and the values of its section V (DESIGN.md 1), and the thermistor of
# DESIGN.md 3.1 (beta model, 470 kOhm part of the NTCLE100E3 series).
TABLE_I = dict(
    R1=39e3, R2=100e3, R3=470e3, R4=10e3, R5=1e3, R6=200e3, R7=82e3, R8=1.0, R9=1e6, R10=10e6,
    C1=0.047e-6, C2=0.047e-6, C_fb=0.047e-6, C_ff=0.047e-6, C_LP=0.47e-6,
    Vcc=10.0, V_A=2.0, V_B=1.0,
)
SECTION_V = dict(V_on=7.4, V_off=1.0, Kp=5e-6, V_th=0.7)
THERMISTOR = dict(R25=470e3, B=4570.0, T_ref=25.0)
P = {**TABLE_I, **SECTION_V, **THERMISTOR, "C3": 0.047e-6, "C4": 0.047e-6}


def r_ntc(t_c, p=P):
    """Beta model, temperatures in degC at the interface, kelvin inside."""
    t_k, t_ref_k = t_c + 273.15, p["T_ref"] + 273.15
    return p["R25"] * math.exp(p["B"] * (1.0 / t_k - 1.0 / t_ref_k))


def v_g_warm(t_c, p=P):
    """Paper eq. gate1 (neuron 1, T) and gate3 (neuron 3, T_amb)."""
    return p["Vcc"] / (1.0 + 0.5 * p["R1"] * (1.0 / p["R3"] + 1.0 / (r_ntc(t_c, p) + p["R2"])))


def v_g_cold(t_c, p=P):
    """Paper eq. gate2 (neuron 2, T) and gate4 (neuron 4, T_amb)."""
    par = 1.0 / (1.0 / (p["R2"] + p["R7"]) + 1.0 / (p["R8"] + r_ntc(t_c, p)))
    return p["Vcc"] * p["R9"] / (p["R9"] + par)


def i_fet(v_g, p=P):
    """Paper eq. ifet with V_S = Vcc."""
    return p["Kp"] * (v_g - p["Vcc"] - p["V_th"]) ** 2


def neuron_currents(t_core, t_amb, p=P):
    return [
        i_fet(v_g_warm(t_core, p), p),
        i_fet(v_g_cold(t_core, p), p),
        i_fet(v_g_warm(t_amb, p), p),
        i_fet(v_g_cold(t_amb, p), p),
    ]


def spike_timing(i, c, model, p=P):
    """(first spike instant, period) of a neuron with constant charge current `i`, starting at
    V_off with its switch off (DESIGN.md 4).

    Eq. neuron: charging (S_out = 0) is linear, dV/dt = I/C, from V_off to V_on. Model B jumps
    back to V_off at once. Model A discharges with S_out = 1, dV/dt = (I - V/R5)/C, an
    exponential towards V_inf = I R5 that reaches V_off after R5 C ln((V_on - V_inf)/(V_off -
    V_inf)). A spike is counted when V reaches V_on."""
    charge = (p["V_on"] - p["V_off"]) * c / i
    if model == "B":
        return charge, charge
    v_inf = i * p["R5"]
    discharge = p["R5"] * c * math.log((p["V_on"] - v_inf) / (p["V_off"] - v_inf))
    return charge, charge + discharge


MODEL_CODE = {"A": 0, "B": 1}


def simulate_regulator(fmu_paths, t_core, t_amb, model, feedforward, interval, stop=10.0):
    return fmpy.simulate_fmu(
        str(fmu_paths["SpikingRegulator"]),
        start_time=0.0,
        stop_time=stop,
        output_interval=interval,
        start_values={
            "T_core": t_core,
            "T_amb": t_amb,
            "model": MODEL_CODE[model],
            "feedforward": feedforward,
        },
    )


# Spike instants from the closed form and from the engine differ by rounding only: the engine
# sums per-phase durations (a few ulps each, ~1e-15 s at t = 10 s, times ~500 spikes), the
# reference multiplies. An output point closer than this to a spike instant may fall on either
# side, so the counter there is not checked.
SPIKE_TIME_MARGIN = 1e-9

# f_i = 1 / (difference of two spike instants near t = 10 s): the instants carry ~1e-15 s of
# rounding each against an interval of ~2e-2 s, so ~1e-13 relative; 1e-9 is the bound asserted.
FREQ_RTOL = 1e-9

CASES = [
    (t_core, model, ff)
    for t_core in (38.0, 42.0)
    for model in ("A", "B")
    for ff in (False, True)
]


@pytest.mark.parametrize("interval", [1e-3, 0.1])
@pytest.mark.parametrize("t_core,model,ff", CASES)
def test_regulator_spikes_match_closed_form(fmu_paths, t_core, model, ff, interval):
    t_amb = 30.0
    res = simulate_regulator(fmu_paths, t_core, t_amb, model, ff, interval)
    t = res["time"]
    assert t[0] == 0.0 and abs(t[-1] - 10.0) < 1e-12
    currents = neuron_currents(t_core, t_amb)
    caps = [P["C1"], P["C2"], P["C3"], P["C4"]]
    present = [True, True, ff, ff]
    checked = 0
    for k in range(4):
        counts = res[f"spikes{k + 1}"]
        freqs = res[f"f{k + 1}"]
        if not present[k]:
            # DESIGN.md 4: without feedforward neurons 3, 4 are absent.
            assert np.all(counts == 0) and np.all(freqs == 0.0)
            continue
        first, period = spike_timing(currents[k], caps[k], model)
        # Expected number of spikes in [0, t]: spikes at first + n period, n = 0, 1, ...
        x = (t - first) / period
        expected = np.where(t >= first, np.floor(x) + 1, 0)
        spike_near = np.abs(x - np.round(x)) * period < SPIKE_TIME_MARGIN
        ok = ~spike_near
        assert np.array_equal(counts[ok], expected[ok]), (
            f"neuron {k + 1}: counters differ from the closed form at t = "
            f"{t[ok][counts[ok] != expected[ok]][:5]}"
        )
        checked += int(ok.sum())
        # f_i is 0 until the second spike, then exactly 1/period.
        two = expected >= 2
        assert np.all(freqs[ok & (expected < 2)] == 0.0)
        np.testing.assert_allclose(freqs[ok & two], 1.0 / period, rtol=FREQ_RTOL, atol=0)
        # The run is long enough to test something: hundreds of spikes in 10 s.
        assert counts[-1] > 100
    assert checked > 0


def test_neuron_temperature_dependence(fmu_paths):
    # Warm neuron 1 fires faster and cold neuron 2 slower at 42 than at 38 degC (paper, text
    # after eq. ifet), and both agree with the closed form; independent of the test above
    # in that it compares two temperatures.
    r38 = simulate_regulator(fmu_paths, 38.0, 30.0, "B", False, 0.1)
    r42 = simulate_regulator(fmu_paths, 42.0, 30.0, "B", False, 0.1)
    assert r42["f1"][-1] > r38["f1"][-1]
    assert r42["f2"][-1] < r38["f2"][-1]
    # Near T_set = 39.83 degC (DESIGN.md 3.1) the two core neurons swap order.
    assert r38["f1"][-1] < r38["f2"][-1] and r42["f1"][-1] > r42["f2"][-1]


REAL_OUTPUTS = ["V_out", "u", "u_fb", "u_ff", "V_fb", "V_ff", "V_LP", "V1", "V2", "V3", "V4",
                "f1", "f2", "f3", "f4"]
COUNTERS = ["spikes1", "spikes2", "spikes3", "spikes4"]

# Step-size invariance: the engine locates every spike exactly inside a step, so the
# communication grid only changes rounding. The buffers and filter are carried across step
# boundaries with contracting flows, so the rounding does not grow; 1e-9 (relative to
# max(1, |x|)) is the bound asserted.
INVARIANCE_TOL = 1e-9


@pytest.mark.parametrize("t_core,model,ff", CASES)
def test_regulator_step_size_invariance(fmu_paths, t_core, model, ff):
    runs = {
        h: simulate_regulator(fmu_paths, t_core, 30.0, model, ff, h)
        for h in (1e-3, 0.1, 1.0, 10.0)
    }
    fine = runs[1e-3]
    for h, res in runs.items():
        if h == 1e-3:
            continue
        stride = int(round(h / 1e-3))
        ref = fine[::stride]
        assert len(ref) == len(res)
        np.testing.assert_allclose(res["time"], ref["time"], rtol=0, atol=1e-12)
        for n in COUNTERS:
            assert np.array_equal(res[n], ref[n]), (h, n)
        for n in REAL_OUTPUTS:
            err = np.abs(res[n] - ref[n]) / np.maximum(1.0, np.abs(ref[n]))
            assert err.max() <= INVARIANCE_TOL, (h, n, err.max())


def test_regulator_outputs_move(fmu_paths):
    # The invariance test is not vacuous: the outputs change over the run and differ between
    # model A and model B and with the feedforward path on or off.
    a = simulate_regulator(fmu_paths, 42.0, 30.0, "A", True, 0.1)
    b = simulate_regulator(fmu_paths, 42.0, 30.0, "B", True, 0.1)
    nf = simulate_regulator(fmu_paths, 42.0, 30.0, "B", False, 0.1)
    for n in ("V_out", "u", "V_fb", "V_LP"):
        assert np.ptp(b[n]) > 1e-3, n
    assert abs(a["V_fb"][-1] - b["V_fb"][-1]) > 1e-6
    assert np.all(nf["u_ff"] == 0.0) and np.ptp(b["u_ff"]) > 1e-3


def test_regulator_initial_outputs(fmu_paths):
    # DESIGN.md 4: V_i = V_off, V_fb = V_ff = V_A/2, V_LP = 0 at t = 0; so u = V_out = 0.
    r = simulate_regulator(fmu_paths, 38.0, 30.0, "B", True, 0.1)[0]
    assert r["time"] == 0.0
    assert [r[f"V{i}"] for i in range(1, 5)] == [P["V_off"]] * 4
    assert r["V_fb"] == r["V_ff"] == P["V_A"] / 2
    assert r["V_LP"] == r["V_out"] == r["u"] == 0.0
    assert [r[n] for n in COUNTERS] == [0, 0, 0, 0]


# ---------------------------------------------------------------- plant


def plant_closed_form(t, t0, t_amb, v_out, alpha=2.0, gain=2.0):
    """Eq. 1 with A(V) = gain V and constant inputs: T(t) = T_eq + (T0 - T_eq) exp(-alpha t),
    T_eq = T_amb - gain V_out / alpha."""
    t_eq = t_amb - gain * v_out / alpha
    return t_eq + (t0 - t_eq) * np.exp(-alpha * t)


# The FMU applies the exact solution once per step; each step rounds by ~1 ulp of T (~4e-15
# at 30 degC) and the error contracts by exp(-alpha h) per step, so it stays below
# ulp / (1 - exp(-alpha h)) ~ 2e-12 even in the worst case for h = 1 ms and ~1e-13 in
# practice. 1e-12 relative to max(1, |T|) is the bound asserted.
PLANT_TOL = 1e-12


@pytest.mark.parametrize("interval", [1e-3, 0.1])
@pytest.mark.parametrize(
    "v_out,t_amb,t_start,alpha,gain",
    [(1.0, 30.0, 25.0, 2.0, 2.0), (-0.7, 20.0, 39.84, 2.0, 2.0), (0.0, 80.0, 0.0, 0.5, 3.0)],
)
def test_plant_matches_closed_form(fmu_paths, v_out, t_amb, t_start, alpha, gain, interval):
    res = fmpy.simulate_fmu(
        str(fmu_paths["ThermalPlant"]),
        start_time=0.0,
        stop_time=10.0,
        output_interval=interval,
        start_values={"V_out": v_out, "T_amb": t_amb, "T_start": t_start, "alpha": alpha,
                      "gain": gain},
    )
    ref = plant_closed_form(res["time"], t_start, t_amb, v_out, alpha, gain)
    err = np.abs(res["T"] - ref) / np.maximum(1.0, np.abs(ref))
    assert err.max() <= PLANT_TOL, err.max()
    assert res["T"][0] == t_start
    # The run moves away from the start far enough that a wrong sign or rate would show.
    assert abs(res["T"][-1] - t_start) > 1.0


def test_regulator_defaults_are_table_i(model_descriptions):
    # The start values of the parameters are Table I, section V and DESIGN.md 3.1, as the
    # closed-form reference above assumes; K defaults to 0 (never the hard-coded tuned value).
    md = {v.name: v for v in model_descriptions["SpikingRegulator"].modelVariables}
    for name, value in P.items():
        assert float(md[name].start) == value, name
    assert float(md["K"].start) == 0.0
    plant = {v.name: v for v in model_descriptions["ThermalPlant"].modelVariables}
    assert float(plant["alpha"].start) == 2.0 and float(plant["gain"].start) == 2.0


@pytest.mark.parametrize("start", [1e3, 1e6])
@pytest.mark.parametrize("model", [0, 1])
def test_regulator_step_size_invariance_at_late_start_times(make_slave, start, model):
    # The same invariance through fmpy's FMU2Slave with communication points start + n h
    # (simulate_fmu's own grid is not exact at large start times): 10 s in 1e4 steps of 1 ms,
    # in 100 steps of 0.1 s and in one step. At t = 1e6 s an ulp of time is 1.2e-10 s, so the
    # spike instants carry that much rounding: the outputs still agree to 1e-9.
    def run(h, n):
        s = make_slave("SpikingRegulator", instance_name=f"h{h}")
        s.init(start_time=start, T_core=42.0, T_amb=30.0, model=model, feedforward=True,
               K=0.9)
        t = start
        for k in range(n):
            nxt = start + (k + 1) * h
            s.fmu.doStep(t, nxt - t)
            t = nxt
        return s.outputs()

    fine = run(1e-3, 10_000)
    assert fine["spikes1"] > 400
    for h, n in ((0.1, 100), (10.0, 1)):
        other = run(h, n)
        for name in COUNTERS:
            assert other[name] == fine[name], (h, name)
        for name in REAL_OUTPUTS:
            assert abs(other[name] - fine[name]) <= INVARIANCE_TOL * max(1.0, abs(fine[name])), (
                h, name)
