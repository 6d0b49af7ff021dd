"""The FMUs' Model Exchange interface as fmpy, an ODE-based importer,
drives it: the model description's ME parts, `simulate_fmu(..., fmi_type='ModelExchange')`
with CVode and with fmpy's explicit Euler against closed-form solutions, and the ME state
machine seen through fmpy's `FMU2Model`.

Tolerances are derived from the integrator, not fitted:

- CVode (fmpy: BDF, `CVodeSVtolerances` with `reltol = rtol` and `abstol = rtol * nominal`)
  accepts a step only when its local error estimate is within `rtol |x| + abstol` in each
  component. The global error is at most the sum of the local errors, each carried forward by
  the flow map; eq. 1 contracts (rate alpha), so carrying forward only shrinks them. Every step
  costs at least one right-hand-side evaluation, so with `n` calls of fmi2GetDerivatives the
  global error is at most `n (rtol max|T| + rtol nominal)`. That bound is loose (hundreds of
  local tolerances); the check that the error also shrinks with rtol shows it is the
  integrator's, not a model error.
- Explicit Euler with step h on y' = -alpha (y - y_eq): the global error is
  (alpha h / 2) |y0 - y_eq| alpha t exp(-alpha t) + O(h^2), whose maximum over t is at
  t = 1/alpha: (alpha h / 2) |y0 - y_eq| / e.
"""

import ctypes
import math
import zipfile

import fmpy
import numpy as np
import pytest
from fmpy import fmi2
from fmpy.fmi1 import FMICallException
from lxml import etree

from conftest import FMU_NAMES

# The FMUs that declare <ModelExchange> (all four).
ME_FMUS = ("SpikingRegulator", "ThermalPlant", "PeltierPlant", "AmbientProfile")

ALPHA, GAIN = 2.0, 2.0  # ThermalPlant's defaults (DESIGN.md 1)
NOMINAL_T = 10.0  # fmi2GetNominalsOfContinuousStates of ThermalPlant (fmus/thermal-plant/src/me.rs)


def xml_of(fmu_paths, name):
    with zipfile.ZipFile(fmu_paths[name]) as z:
        return etree.fromstring(z.read("modelDescription.xml"))


# ---------------------------------------------------------------- the model description


@pytest.mark.parametrize("name", FMU_NAMES)
def test_model_exchange_is_declared_where_it_is_implemented(fmu_paths, model_descriptions, name):
    md = model_descriptions[name]
    assert md.coSimulation is not None
    if name in ME_FMUS:
        assert md.modelExchange is not None
        assert md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier == name
        # fmpy does not read these flags of FMI 2.0 ME: read the XML.
        me = xml_of(fmu_paths, name).find("ModelExchange")
        assert me.get("completedIntegratorStepNotNeeded") == "true"
        assert me.get("canGetAndSetFMUstate") == me.get("canSerializeFMUstate") == "true"
    else:
        assert md.modelExchange is None
        assert not md.derivatives


@pytest.mark.parametrize("name", ME_FMUS)
def test_each_state_and_its_derivative_are_declared_once(fmu_paths, model_descriptions, name):
    md = model_descriptions[name]
    doc = xml_of(fmu_paths, name)
    variables = doc.findall("ModelVariables/ScalarVariable")
    with_derivative = [(i + 1, v) for i, v in enumerate(variables)
                       if v.find("Real") is not None and v.find("Real").get("derivative")]
    derivatives = doc.findall("ModelStructure/Derivatives/Unknown")
    # ModelStructure/Derivatives lists exactly the variables with a derivative attribute, in
    # the order of the table, and each names a distinct continuous state.
    assert [int(u.get("index")) for u in derivatives] == [i for i, _ in with_derivative]
    states = [int(v.find("Real").get("derivative")) for _, v in with_derivative]
    assert len(set(states)) == len(states)
    for s in states:
        assert variables[s - 1].get("variability") == "continuous"
    # FMI 2.0 section 2.2.8: the derivatives (initial calculated) are initial unknowns.
    initial = {int(u.get("index")) for u in doc.findall("ModelStructure/InitialUnknowns/Unknown")}
    assert {i for i, _ in with_derivative} <= initial
    # fmpy reads the same structure.
    assert [d.variable.name for d in md.derivatives] == [v.get("name") for _, v in with_derivative]


def test_thermal_plant_has_the_one_state_T(model_descriptions):
    md = model_descriptions["ThermalPlant"]
    assert [d.variable.name for d in md.derivatives] == ["der(T)"]
    assert md.derivatives[0].variable.derivative.name == "T"
    assert md.numberOfEventIndicators == 0


# ---------------------------------------------------------------- ThermalPlant under fmpy


def exact_T(t, t_start, t_amb, v_out):
    """Eq. 1 with the inputs held: T_eq + (T0 - T_eq) exp(-alpha t)."""
    t_eq = t_amb - GAIN * v_out / ALPHA
    return t_eq + (t_start - t_eq) * np.exp(-ALPHA * t)


def simulate_plant(fmu_paths, solver, output_interval=0.01, **kw):
    start = dict(T_start=30.0, T_amb=20.0, V_out=1.5)
    calls = []
    result = fmpy.simulate_fmu(
        str(fmu_paths["ThermalPlant"]), fmi_type="ModelExchange", solver=solver,
        stop_time=5.0, output_interval=output_interval, start_values=start,
        output=["T", "der(T)"], fmi_call_logger=calls.append, **kw)
    return result, start, calls


@pytest.mark.parametrize("rtol", [1e-6, 1e-8, 1e-10])
def test_thermal_plant_matches_the_closed_form_under_cvode(fmu_paths, rtol):
    r, start, calls = simulate_plant(fmu_paths, "CVode", relative_tolerance=rtol)
    t, T = r["time"], r["T"]
    error = np.max(np.abs(T - exact_T(t, start["T_start"], start["T_amb"], start["V_out"])))
    n_rhs = sum(1 for c in calls if c.startswith("fmi2GetDerivatives"))
    local = rtol * max(abs(start["T_start"]), np.max(np.abs(T))) + rtol * NOMINAL_T
    bound = n_rhs * local
    print(f"rtol {rtol:g}: max |T - exact| = {error:.3e}, {n_rhs} RHS evaluations, bound {bound:.3e}")
    assert 0 < error <= bound
    # der(T) read by name is the derivative at the output point.
    der = ALPHA * (start["T_amb"] - T) - GAIN * start["V_out"]
    assert np.max(np.abs(r["der(T)"] - der)) <= 1e-12 * np.max(np.abs(der)) + 1e-12


def test_cvode_error_shrinks_with_its_tolerance(fmu_paths):
    errors = []
    for rtol in (1e-5, 1e-7, 1e-9):
        r, start, _ = simulate_plant(fmu_paths, "CVode", relative_tolerance=rtol)
        exact = exact_T(r["time"], start["T_start"], start["T_amb"], start["V_out"])
        errors.append(np.max(np.abs(r["T"] - exact)))
    print("CVode errors at rtol 1e-5, 1e-7, 1e-9:", errors)
    # Two decades of rtol buy at least one decade of accuracy each time.
    assert errors[1] < errors[0] / 10 and errors[2] < errors[1] / 10


def test_thermal_plant_under_euler_has_the_first_order_error(fmu_paths):
    h = 1e-3
    # fmpy's Euler steps from output point to output point: both are h.
    r, start, _ = simulate_plant(fmu_paths, "Euler", output_interval=h, step_size=h)
    exact = exact_T(r["time"], start["T_start"], start["T_amb"], start["V_out"])
    error = np.max(np.abs(r["T"] - exact))
    t_eq = start["T_amb"] - GAIN * start["V_out"] / ALPHA
    predicted = ALPHA * h / 2 * abs(start["T_start"] - t_eq) / math.e
    print(f"Euler h = {h}: max error {error:.4e}, first-order prediction {predicted:.4e}")
    # The O(h^2) remainder is (alpha h) = 0.2 % of the prediction; allow 2 %.
    assert abs(error - predicted) <= 0.02 * predicted


# ---------------------------------------------------------------- the ME state machine via fmpy


@pytest.mark.parametrize("name", ME_FMUS)
def test_fmpy_fmu2model_walks_the_me_state_machine(unzipped, model_descriptions, name):
    md = model_descriptions[name]
    fmu = fmi2.FMU2Model(guid=md.guid, unzipDirectory=str(unzipped[name]),
                         modelIdentifier=md.modelExchange.modelIdentifier, instanceName="me")
    # Our own logger, kept alive for the whole test: fmpy's native logger proxy keeps a
    # process-wide pointer to the callbacks it was last given (those of an earlier test's
    # instance would be freed by now).
    messages = []

    def log(env, inst, status, category, message):
        messages.append((status, (message or b"").decode(errors="replace")))

    logger = fmi2.fmi2CallbackLoggerTYPE(log)
    callbacks = fmi2.fmi2CallbackFunctions()
    callbacks.logger = logger
    callbacks.allocateMemory = fmi2.fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
    callbacks.freeMemory = fmi2.fmi2CallbackFreeMemoryTYPE(fmpy.free)
    from fmpy.logging import addLoggerProxy

    addLoggerProxy(ctypes.byref(callbacks))
    fmu.instantiate(callbacks=callbacks)
    nx, ni = len(md.derivatives), md.numberOfEventIndicators
    try:
        # Illegal before initialization: fmi2Error and a message naming the call and state.
        with pytest.raises(FMICallException) as e:
            fmu.setTime(0.0)
        assert e.value.status == fmi2.fmi2Error
        assert "fmi2SetTime" in messages[-1][1] and "instantiated" in messages[-1][1]
        fmu.reset()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        # Event mode: the event iteration, then continuous-time mode.
        info = fmu.newDiscreteStates()
        assert info[0] == fmi2.fmi2False  # newDiscreteStatesNeeded
        fmu.enterContinuousTimeMode()
        x = np.zeros(nx)
        fmu.getContinuousStates(x.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), nx)
        fmu.setTime(0.25)
        ptr = lambda a: a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))  # noqa: E731
        fmu.setContinuousStates(ptr(x), nx)
        back, dx, z = np.zeros(nx), np.full(nx, np.nan), np.full(ni, np.nan)
        fmu.getContinuousStates(ptr(back), nx)
        assert list(back) == list(x)
        fmu.getDerivatives(ptr(dx), nx)
        assert np.all(np.isfinite(dx))
        fmu.getEventIndicators(ptr(z), ni)
        assert np.all(np.isfinite(z))
        # A wrong length is refused.
        with pytest.raises(FMICallException):
            fmu.getDerivatives(ptr(np.zeros(nx + 1)), nx + 1)
        fmu.reset()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.newDiscreteStates()
        fmu.enterContinuousTimeMode()
        step_event, terminate = fmu.completedIntegratorStep()
        assert not step_event and not terminate
        # fmi2DoStep belongs to the other interface.
        do_step = getattr(fmu.dll, "fmi2DoStep")
        do_step.argtypes = [fmi2.fmi2Component, fmi2.fmi2Real, fmi2.fmi2Real, fmi2.fmi2Boolean]
        do_step.restype = fmi2.fmi2Status
        assert do_step(fmu.component, 0.25, 0.1, fmi2.fmi2True) == fmi2.fmi2Error
        assert "other interface" in messages[-1][1]
        fmu.reset()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.newDiscreteStates()
        fmu.enterContinuousTimeMode()
        fmu.enterEventMode()
        fmu.terminate()
    finally:
        fmu.freeInstance()


# ---------------------------------------------------------------- SpikingRegulator (model B) with K

REGULATOR_OUT = ["V_out", "V_LP", "V_fb", "V_ff"] + [f"V{i}" for i in range(1, 5)] \
    + [f"spikes{i}" for i in range(1, 5)] + [f"f{i}" for i in range(1, 5)]


def regulator_runs(fmu_paths, start, rtol=1e-8, stop=2.0, dt=1e-3):
    """The regulator with held inputs: fmpy ME + CVode, and the CS FMU (the exact engine)."""
    path = str(fmu_paths["SpikingRegulator"])
    calls = []
    me = fmpy.simulate_fmu(path, fmi_type="ModelExchange", solver="CVode",
                           relative_tolerance=rtol, stop_time=stop, output_interval=dt,
                           start_values=start, output=REGULATOR_OUT,
                           fmi_call_logger=calls.append)
    cs = fmpy.simulate_fmu(path, fmi_type="CoSimulation", stop_time=stop, output_interval=dt,
                           start_values=start, output=REGULATOR_OUT)
    n_rhs = sum(1 for c in calls if c.startswith("fmi2GetDerivatives"))
    return me, cs, n_rhs


def on_grid(me, cs):
    """The ME rows at the CS output times (fmpy adds two rows at each event: take the grid
    rows, the last one where an event fell on a grid point)."""
    index = {}
    for k, t in enumerate(me["time"]):
        index[round(t, 9)] = k
    rows = [index[round(t, 9)] for t in cs["time"]]
    return me[rows]


@pytest.mark.parametrize("feedforward", [False, True])
def test_regulator_model_b_under_cvode_matches_the_exact_engine(fmu_paths, feedforward):
    rtol = 1e-8
    start = dict(T_core=38.0, T_amb=20.0, model=1, feedforward=feedforward, K=0.9)
    me, cs, n_rhs = regulator_runs(fmu_paths, start, rtol)
    grid = on_grid(me, cs)
    neurons = 4 if feedforward else 2
    for i in range(1, neurons + 1):
        assert cs[f"spikes{i}"][-1] > 40, "enough spikes to compare"
        # The same spike count at the end, and at every output point: every spike of the ME
        # run falls in the same output interval as the exact engine's.
        assert list(grid[f"spikes{i}"]) == list(cs[f"spikes{i}"]), f"spikes{i}"
    for i in range(neurons + 1, 5):
        assert cs[f"spikes{i}"][-1] == me[f"spikes{i}"][-1] == 0
    # Spike times: f_i = 1 / (last inter-spike interval). In model B the output switch is off
    # between spikes, so V_i charges from exactly V_off (the jump map resets it) at the constant
    # rate I_FET/C_i: the interval is (V_on - V_off) / rate, and an error dV of V_i at the
    # crossing moves it by dV / rate, i.e. by dV / (V_on - V_off) relative. CVode keeps each
    # step's local error below rtol (V_on + 1 V nominal), over fewer steps than RHS evaluations
    # n: relative error below n rtol (7.4 + 1) / (7.4 - 1) < 2 n rtol.
    for i in range(1, neurons + 1):
        f_me, f_cs = me[f"f{i}"][-1], cs[f"f{i}"][-1]
        rel = abs(f_me - f_cs) / f_cs
        print(f"f{i}: ME {f_me:.12g} Hz, CS {f_cs:.12g} Hz, relative difference {rel:.2e}")
        assert rel <= 2 * n_rhs * rtol
    # V_out: V_LP integrates u; CVode holds each step's local error to rtol (|V_LP| + 1), so
    # the global error is below n_rhs such tolerances, times the amplifier gain 1 + R4/R5.
    gain = cs["V_out"][-1] / cs["V_LP"][-1] if cs["V_LP"][-1] != 0 else 1.0
    bound = abs(gain) * n_rhs * rtol * (np.max(np.abs(cs["V_LP"])) + 1.0)
    error = np.max(np.abs(grid["V_out"] - cs["V_out"]))
    print(f"feedforward={feedforward}: {n_rhs} RHS evaluations, max |V_out ME - CS| = "
          f"{error:.3e} V, bound {bound:.3e} V")
    assert error <= bound


# ---------------------------------------------------------------- SpikingRegulator, models A and B

# Held inputs: below, at and above the set point T_set = 39.84 degC (paper), so that neurons 1
# and 2 spike at different rates in each case (T_amb = 20 degC drives neurons 3 and 4).
HELD_T_CORE = (36.0, 39.84, 42.0)
SPIKE_OUT = [f"spikes{i}" for i in range(1, 5)] + [f"f{i}" for i in range(1, 5)] \
    + [f"V{i}" for i in range(1, 5)]
# fmpy's CVode (fmpy/simulation.py): maxStep = (stop - start) / 50; SUNDIALS locates a root to
# within ttol = 100 uround (|t| + |h|) (cvRcheck3 of cvode.c) and returns the end of that bracket.
EPS = np.finfo(float).eps


def start_value(md, name):
    return float(next(v for v in md.modelVariables if v.name == name).start)


def regulator_spikes(fmu_paths, model, t_core, rtol=1e-8, stop=1.0, dt=1e-4, feedforward=True):
    """ME (CVode, every event recorded) and CS on a fine grid, inputs held."""
    path = str(fmu_paths["SpikingRegulator"])
    start = dict(T_core=t_core, T_amb=20.0, model=model, feedforward=feedforward, K=0.9)
    calls = []
    me = fmpy.simulate_fmu(path, fmi_type="ModelExchange", solver="CVode",
                           relative_tolerance=rtol, stop_time=stop, output_interval=dt,
                           start_values=start, output=SPIKE_OUT, record_events=True,
                           fmi_call_logger=calls.append)
    cs = fmpy.simulate_fmu(path, fmi_type="CoSimulation", stop_time=stop, output_interval=dt,
                           start_values=start, output=SPIKE_OUT)
    n_rhs = sum(1 for c in calls if c.startswith("fmi2GetDerivatives"))
    return me, cs, n_rhs


def me_spike_times(me, i):
    """The event times at which fmpy's rows show spikes{i} increasing (fmpy records a row just
    before and just after each event)."""
    s = me[f"spikes{i}"]
    return me["time"][np.nonzero(np.diff(s))[0] + 1]


def exact_spike_times(md, cs, model, i, count):
    """The exact engine's spike times of neuron i, from the CS run. With the inputs held every
    inter-spike interval is the same, 1/f_i (the engine's sums of per-input durations), and
    V_i starts at V_off: model B's spike k is at k/f_i; model A's first spike ends the first
    charge, (V_on - V_off) / slope, with the constant slope I_FET/C_i of eq. neuron while
    S_out = 0 (read from V_i on the grid before that spike), and every later one follows
    after 1/f_i (discharge and charge)."""
    k = np.arange(1, count + 1)
    period = 1.0 / cs[f"f{i}"][-1]
    if model == 1:
        return k * period
    first = np.argmax(cs[f"spikes{i}"] > 0) - 1
    slope = (cs[f"V{i}"][first] - cs[f"V{i}"][0]) / cs["time"][first]
    charge = (start_value(md, "V_on") - start_value(md, "V_off")) / slope
    return charge + (k - 1) * period, slope


def spike_time_bound(md, model, i, k, n_rhs, rtol, stop, slope=None):
    """How far CVode may put spike k of neuron i. Each event is late by at most SUNDIALS' root
    tolerance, and the next interval starts there: k ttol. Charging is linear in t (a constant
    slope), which BDF integrates exactly, so in model B (reset to V_off, then charge) that is
    all. In model A the discharge through R5 (S_out = 1: V' = -(V - V_inf) / tc, tc = R5 C_i,
    V_inf = I_FET R5) is integrated with a local error below rtol (|V| + nominal 1 V) per
    step, V <= V_on, in at most n_rhs steps over the whole run; carried forward the flow only
    contracts them, and an error dV at the end of a discharge moves it by dV / |V'(V_off)|,
    |V'(V_off)| = (V_off - V_inf) / tc; charging then carries the shift unchanged."""
    ttol = 100 * EPS * (stop + stop / 50)
    bound = 2 * k * ttol  # twice: the rounding of t and of k / f_i
    if model == 0:
        r5, c = start_value(md, "R5"), start_value(md, f"C{i}")
        v_on, v_off = start_value(md, "V_on"), start_value(md, "V_off")
        v_inf = slope * c * r5
        bound = bound + n_rhs * rtol * (v_on + 1.0) * r5 * c / (v_off - v_inf)
    return bound


@pytest.mark.parametrize("model, t_core, feedforward",
                         [(m, t, True) for m in (0, 1) for t in HELD_T_CORE] + [(0, 39.84, False)])
def test_regulator_under_cvode_reproduces_the_spikes_of_the_exact_engine(
        fmu_paths, model_descriptions, model, t_core, feedforward):
    md = model_descriptions["SpikingRegulator"]
    rtol, stop = 1e-8, 1.0
    me, cs, n_rhs = regulator_spikes(fmu_paths, model, t_core, rtol, stop, feedforward=feedforward)
    grid = on_grid(me, cs)
    neurons = 4 if feedforward else 2
    for i in range(neurons + 1, 5):
        # Absent neurons: no guard, no spike.
        assert cs[f"spikes{i}"][-1] == me[f"spikes{i}"][-1] == 0
    rates = []
    for i in range(1, neurons + 1):
        # The same count at the end and at every point of the 0.1 ms grid.
        assert cs[f"spikes{i}"][-1] > 20, "enough spikes to compare"
        assert list(grid[f"spikes{i}"]) == list(cs[f"spikes{i}"]), f"spikes{i}"
        times = me_spike_times(me, i)
        assert len(times) == cs[f"spikes{i}"][-1]
        exact = exact_spike_times(md, cs, model, i, len(times))
        slope = None
        if model == 0:
            exact, slope = exact
        k = np.arange(1, len(times) + 1)
        bound = spike_time_bound(md, model, i, k, n_rhs, rtol, stop, slope)
        error = np.abs(times - exact)
        print(f"model {'AB'[model]} T_core {t_core}: neuron {i}: {len(times)} spikes, "
              f"max |t_ME - t_exact| = {np.max(error):.2e} s, bound at the last "
              f"{bound[-1]:.2e} s ({n_rhs} RHS evaluations)")
        assert np.all(error <= bound), f"neuron {i}"
        rates.append(cs[f"f{i}"][-1])
    # The held temperatures give neurons 1 and 2 different rates (warm one faster above T_set).
    assert (rates[0] > rates[1]) == (t_core > 39.84) or abs(rates[0] - rates[1]) < 0.01 * rates[0]


def test_regulator_model_a_spike_times_converge_with_cvodes_tolerance(fmu_paths, model_descriptions):
    # The error of model A's spike times is the integrator's (the discharges): two decades of
    # rtol buy more than one decade of accuracy.
    md = model_descriptions["SpikingRegulator"]
    errors = []
    for rtol in (1e-6, 1e-10):
        me, cs, _ = regulator_spikes(fmu_paths, 0, 39.84, rtol, stop=0.5)
        worst = 0.0
        for i in range(1, 5):
            times = me_spike_times(me, i)
            exact, _ = exact_spike_times(md, cs, 0, i, len(times))
            worst = max(worst, float(np.max(np.abs(times - exact))))
        errors.append(worst)
    print("model A spike-time errors at rtol 1e-6, 1e-10:", errors)
    assert errors[1] < errors[0] / 10


# ---------------------------------------------------------------- PeltierPlant


@pytest.mark.parametrize("rtol", [1e-6, 1e-8, 1e-10])
def test_peltier_plant_under_cvode_matches_the_exact_steps(fmu_paths, rtol):
    # The CS FMU applies the exact solution of the (linear, inputs held) balances at every
    # step, so it is the closed form at the output points. Bound as for ThermalPlant: n RHS
    # evaluations times one local tolerance rtol (max|x| + nominal 10 degC) per component.
    path = str(fmu_paths["PeltierPlant"])
    start = dict(V_out=1.0, T_amb=20.0)
    calls = []
    me = fmpy.simulate_fmu(path, fmi_type="ModelExchange", solver="CVode",
                           relative_tolerance=rtol, stop_time=200.0, output_interval=0.5,
                           start_values=start, output=["T", "T_hs"],
                           fmi_call_logger=calls.append)
    cs = fmpy.simulate_fmu(path, fmi_type="CoSimulation", stop_time=200.0, output_interval=0.5,
                           start_values=start, output=["T", "T_hs"])
    n_rhs = sum(1 for c in calls if c.startswith("fmi2GetDerivatives"))
    assert abs(cs["T"][-1] - cs["T"][0]) > 5, "the plant moves"
    for name in ("T", "T_hs"):
        error = np.max(np.abs(me[name] - cs[name]))
        bound = n_rhs * rtol * (np.max(np.abs(cs[name])) + 10.0)
        print(f"rtol {rtol:g} {name}: max |ME - CS| = {error:.3e}, bound {bound:.3e}")
        assert error <= bound


# ---------------------------------------------------------------- AmbientProfile: time events


@pytest.mark.parametrize("start, breakpoints", [
    (dict(mode=2, table="0:20; 1.234:30; 2.5:25"), [1.234, 2.5]),
    (dict(mode=3, table="0:20; 1.234:30; 2.5:25"), [1.234, 2.5]),
    (dict(mode=1, T_start=0.0, T_end=80.0, t_start=0.35, t_end=2.65), [0.35, 2.65]),
])
def test_ambient_profile_breakpoints_are_time_events(fmu_paths, start, breakpoints):
    path = str(fmu_paths["AmbientProfile"])
    me = fmpy.simulate_fmu(path, fmi_type="ModelExchange", solver="CVode", stop_time=3.0,
                           output_interval=0.1, start_values=start, output=["T_amb"],
                           record_events=True)
    cs = fmpy.simulate_fmu(path, fmi_type="CoSimulation", stop_time=3.0, output_interval=0.1,
                           start_values=start, output=["T_amb"])
    # The importer stopped exactly at every breakpoint off the output grid (nextEventTime):
    # fmpy records a row there.
    off_grid = sorted({round(t, 12) for t in me["time"] if abs(t * 10 - round(t * 10)) > 1e-9})
    assert off_grid == [b for b in breakpoints if abs(b * 10 - round(b * 10)) > 1e-9]
    # On the output grid the value is the CS FMU's (the same profile function) exactly.
    index = {round(t, 9): k for k, t in enumerate(me["time"])}
    grid = me[[index[round(t, 9)] for t in cs["time"]]]
    assert list(grid["T_amb"]) == list(cs["T_amb"])
