"""fmpy's ctypes bindings (`fmpy.fmi2.FMU2Slave`) reach every exported function of the FMUs,
and each answers as FMI 2.0.4 and the capability flags say: the exported symbol set, the whole
API walked through, FMU state save/restore and serialization bit-for-bit, bad input refused
with logged messages, and many instances in one process."""

import ctypes
import math
import shutil
import struct
import subprocess
import threading

import numpy as np
import pytest
from fmpy import fmi2
from fmpy.fmi1 import FMICallException

from conftest import FMI2_CS_FUNCTIONS, FMI2_ME_ONLY_FUNCTIONS, FMU_NAMES

OK, WARNING, DISCARD, ERROR, FATAL = range(5)

# The two extra symbols fmu-build reads the model description and documentation from
# (fmi2-export/src/export.rs); nothing else may be exported.
EXTRA_SYMBOLS = {"thermoregModelDescription", "thermoregDocumentation"}


def expect(status, call, *args, **kwargs):
    """Runs `call(*args, **kwargs)` and asserts that fmpy raised for FMI status `status`."""
    with pytest.raises(FMICallException) as e:
        call(*args, **kwargs)
    assert e.value.status == status, str(e.value)
    return e.value


def last_error(slave):
    errs = slave.errors()
    assert errs, "no error message was logged"
    return errs[-1][3]


def bits(values):
    """Values as exact bit patterns, so a comparison is bit-for-bit (NaN included)."""
    return [struct.pack("<d", v) if isinstance(v, float) else v for v in values]


def all_outputs_bits(slave):
    return bits(list(slave.outputs().values()))


# ---------------------------------------------------------------- exported symbols


@pytest.mark.parametrize("name", FMU_NAMES)
def test_shared_object_exports_exactly_the_fmi2_functions_of_its_interfaces(
        shared_objects, model_descriptions, name):
    nm = shutil.which("nm")
    assert nm, "nm (binutils) is needed for this check"
    out = subprocess.run(
        [nm, "-D", "--defined-only", str(shared_objects[name])],
        capture_output=True, text=True, check=True,
    ).stdout
    functions = {line.split()[2] for line in out.splitlines()
                 if len(line.split()) == 3 and line.split()[1] in "TtWi"}
    fmi = {f for f in functions if f.startswith("fmi2")}
    # An FMU that declares <ModelExchange> exports its functions too (FMI 2.0.4 section 3.2);
    # a CS-only FMU must not.
    expected = FMI2_CS_FUNCTIONS
    if model_descriptions[name].modelExchange is not None:
        expected = FMI2_CS_FUNCTIONS | FMI2_ME_ONLY_FUNCTIONS
    else:
        assert not (fmi & FMI2_ME_ONLY_FUNCTIONS), "Model Exchange functions in a CS-only FMU"
    missing = expected - fmi
    assert not missing, f"missing FMI 2.0 functions: {sorted(missing)}"
    assert fmi == expected, sorted(fmi - expected)
    assert functions - fmi <= EXTRA_SYMBOLS, sorted(functions - fmi - EXTRA_SYMBOLS)


# ---------------------------------------------------------------- every function


@pytest.mark.parametrize("name", ["SpikingRegulator", "ThermalPlant", "AmbientProfile"])
def test_every_function_answers_as_the_standard_says(make_slave, name):
    s = make_slave(name, logging_on=True, record_calls=True)
    f = s.fmu
    assert f.getTypesPlatform() == "default"  # fmi2TypesPlatform.h
    assert f.getVersion() == "2.0"  # fmi2Version in fmi2Functions.h

    # Debug logging: all categories on, a named one, an unknown one (error naming it).
    f.setDebugLogging(True, [])
    f.setDebugLogging(True, ["logEvents", "logStatusDiscard"])
    f.setDebugLogging(False, ["logAll"])

    # Getters are not allowed before initialization mode (FMI 2.0.4 table 4.2.4).
    out_name = next(v.name for v in s.md.modelVariables if v.causality == "output")
    out_vr = s.vr[out_name]
    expect(ERROR, f.getReal, [out_vr])
    assert "fmi2GetReal" in last_error(s) and "illegal call sequence" in last_error(s)
    f.reset()  # the error state is left by fmi2Reset

    f.setupExperiment(tolerance=1e-6, startTime=0.0, stopTime=None)
    f.enterInitializationMode()
    # In initialization mode getters work (initial="calculated" outputs are initial unknowns).
    assert len(f.getReal([out_vr])) == 1
    f.exitInitializationMode()

    # Typed get/set; a Real value reference through the Integer getter is refused.
    values = s.outputs()
    assert all(math.isfinite(v) for v in values.values() if isinstance(v, float))
    state0 = f.getFMUstate()
    expect(ERROR, f.getInteger, [out_vr])
    assert "Integer" in last_error(s) and out_name in last_error(s)
    f.setFMUstate(state0)  # FMI 2.0: after fmi2Error, restore a saved state to go on

    if name == "SpikingRegulator":
        f.setReal([s.vr["T_core"], s.vr["T_amb"]], [41.0, 30.0])
        assert f.getReal([s.vr["T_core"]]) == [41.0]
        assert f.getInteger([s.vr["spikes1"], s.vr["model"]]) == [0, 1]
        assert f.getBoolean([s.vr["feedforward"]]) == [fmi2.fmi2False]
        f.setReal([s.vr["K"]], [0.9])  # tunable: allowed after initialization
        assert f.getReal([s.vr["K"]]) == [0.9]
        expect(ERROR, f.getString, [0])  # the regulator has no String variable
        assert "String" in last_error(s)
        f.setFMUstate(state0)
        expect(ERROR, f.setString, [0], ["x"])
        f.setFMUstate(state0)
        expect(ERROR, f.setBoolean, [s.vr["feedforward"]], [True])  # fixed after init
        assert "feedforward" in last_error(s)
        f.setFMUstate(state0)
        expect(ERROR, f.setInteger, [s.vr["model"]], [0])
        assert "model" in last_error(s)
        f.setFMUstate(state0)
    elif name == "ThermalPlant":
        f.setReal([s.vr["V_out"], s.vr["T_amb"]], [0.5, 22.0])
        assert f.getReal([s.vr["T"]]) == [25.0]  # T_start
        expect(ERROR, f.getBoolean, [0])
        f.setFMUstate(state0)
    else:
        assert f.getString([s.vr["table"]]) == [b"0:20"]
        assert f.getInteger([s.vr["mode"]]) == [0]
        expect(ERROR, f.setString, [s.vr["table"]], ["1:2"])  # fixed after init
        assert "table" in last_error(s)
        f.setFMUstate(state0)

    # Every typed getter and setter once more, generically: a variable of the type if the
    # model has one (settable after initialization only if it is an input or tunable), else
    # an unknown value reference, refused.
    getters = {"Real": f.getReal, "Integer": f.getInteger, "Boolean": f.getBoolean,
               "String": f.getString}
    setters = {"Real": (f.setReal, 1.5), "Integer": (f.setInteger, 1),
               "Boolean": (f.setBoolean, True), "String": (f.setString, "0:1")}
    for typ in getters:
        of_type = [v for v in s.md.modelVariables if v.type == typ]
        if of_type:
            assert len(getters[typ]([of_type[0].valueReference])) == 1
        else:
            expect(ERROR, getters[typ], [999])
            assert f"unknown {typ} value reference 999" in last_error(s)
            f.setFMUstate(state0)
        setter, value = setters[typ]
        settable = [v for v in of_type if v.causality == "input" or v.variability == "tunable"]
        if settable:
            state_here = f.getFMUstate()
            setter([settable[0].valueReference], [value])
            f.setFMUstate(state_here)  # back to the values before
            f.freeFMUstate(state_here)
        else:
            vr = of_type[0].valueReference if of_type else 999
            expect(ERROR, setter, [vr], [value])
            f.setFMUstate(state0)

    # Stepping and the status functions.
    f.doStep(0.0, 0.25)
    f.doStep(0.25, 0.25, fmi2.fmi2False)
    assert f.getRealStatus(fmi2.fmi2LastSuccessfulTime) == 0.5
    assert f.getBooleanStatus(fmi2.fmi2Terminated) is False
    n_msgs = len(s.messages)
    expect(DISCARD, f.getStatus, fmi2.fmi2DoStepStatus)  # nothing asynchronous is pending
    expect(DISCARD, f.getIntegerStatus, fmi2.fmi2DoStepStatus)  # FMI 2.0 has no Integer kind
    expect(DISCARD, f.getStringStatus, fmi2.fmi2PendingStatus)
    expect(DISCARD, f.getRealStatus, fmi2.fmi2DoStepStatus)
    # logStatusDiscard is on: each discard said why, naming its function.
    discards = [m for m in s.messages[n_msgs:] if m[1] == DISCARD]
    assert [m[3].split(":")[0] for m in discards] == [
        "fmi2GetStatus", "fmi2GetIntegerStatus", "fmi2GetStringStatus", "fmi2GetRealStatus"]
    # A discard is not an error: stepping goes on.
    f.doStep(0.5, 0.5)

    # FMU state: get, overwrite in place (FMI 2.0: a non-NULL *FMUstate is reused), set, free.
    st = f.getFMUstate()
    assert st.value is not None
    before = all_outputs_bits(s)
    assert f.fmi2GetFMUstate(f.component, ctypes.byref(st)) == OK
    f.doStep(1.0, 0.5)
    f.setFMUstate(st)
    assert all_outputs_bits(s) == before
    blob = f.serializeFMUstate(st)
    assert len(blob) > 0
    st2 = f.deSerializeFMUstate(blob)
    f.setFMUstate(st2)
    assert all_outputs_bits(s) == before
    f.freeFMUstate(st)
    assert st.value is None  # FMI 2.0: fmi2FreeFMUstate sets *FMUstate to NULL
    f.freeFMUstate(st)  # freeing NULL is a no-op
    f.freeFMUstate(st2)
    f.freeFMUstate(state0)
    keep = f.getFMUstate()

    # Not provided per the capability flags: error with a message naming the function.
    expect(ERROR, f.getDirectionalDerivative, [out_vr], [0], [1.0])
    assert "fmi2GetDirectionalDerivative" in last_error(s)
    assert "providesDirectionalDerivative" in last_error(s)
    f.setFMUstate(keep)
    in_vr = next(v.valueReference for v in s.md.modelVariables
                 if v.causality in ("input", "parameter"))
    expect(ERROR, f.setRealInputDerivatives, [in_vr], [1], [0.0])
    assert "canInterpolateInputs" in last_error(s)
    f.setFMUstate(keep)
    expect(ERROR, f.getRealOutputDerivatives, [out_vr], [1])
    assert "maxOutputDerivativeOrder" in last_error(s)
    f.setFMUstate(keep)
    # fmi2CancelStep: only after fmi2Pending, which this synchronous FMU never returns.
    expect(ERROR, f.cancelStep)
    assert "fmi2CancelStep" in last_error(s)
    f.setFMUstate(keep)
    f.freeFMUstate(keep)

    # After an error: only getters, FMU-state functions, reset and free (documented).
    expect(ERROR, f.doStep, 1.0, -0.1)  # step size must be > 0
    assert "communicationStepSize" in last_error(s)
    expect(ERROR, f.doStep, 1.0, 0.1)  # error state: refused
    assert "illegal call sequence" in last_error(s)
    assert len(f.getReal([out_vr])) == 1
    f.reset()

    # After reset the instance is as instantiated: a second run gives the fresh outputs.
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    assert s.outputs() == values
    f.doStep(0.0, 0.5)
    f.terminate()
    expect(ERROR, f.doStep, 0.5, 0.5)  # nothing steps after fmi2Terminate
    s.free()
    # fmpy's ctypes calls reached every function of the FMI 2.0 Co-Simulation API.
    assert s.called == FMI2_CS_FUNCTIONS, sorted(FMI2_CS_FUNCTIONS ^ s.called)


def test_set_debug_logging_refuses_an_unknown_category(make_slave):
    s = make_slave("SpikingRegulator")
    expect(ERROR, s.fmu.setDebugLogging, True, ["logNoSuchThing"])
    msg = last_error(s)
    assert "fmi2SetDebugLogging" in msg and "logNoSuchThing" in msg


def test_log_all_traces_every_call_and_events_are_logged(make_slave):
    s = make_slave("SpikingRegulator", logging_on=False)
    s.init(T_core=42.0)
    assert s.messages == []  # logging off: nothing but errors would come
    s.fmu.setDebugLogging(True, ["logAll", "logEvents"])
    s.fmu.doStep(0.0, 0.1)
    cats = {m[2] for m in s.messages}
    assert "logAll" in cats and "logEvents" in cats
    assert any("fmi2DoStep" in m[3] for m in s.messages if m[2] == "logAll")
    assert any("event" in m[3] for m in s.messages if m[2] == "logEvents")
    assert all(m[0] == "SpikingRegulator" for m in s.messages)


# ---------------------------------------------------------------- FMU state bit-for-bit


def run_steps(slave, t, steps, inputs):
    """Steps with changing inputs; returns the outputs after each step as bit patterns."""
    rows = []
    for k, h in enumerate(steps):
        slave.set(**inputs(k))
        slave.fmu.doStep(t, h)
        t += h
        rows.append(all_outputs_bits(slave))
    return t, rows


STATE_CASES = [
    ("SpikingRegulator", dict(model=0, feedforward=True, K=0.9),
     lambda k: dict(T_core=38.0 + 0.5 * math.sin(k), T_amb=30.0 + k % 3)),
    ("SpikingRegulator", dict(model=1, feedforward=True, K=0.9),
     lambda k: dict(T_core=42.0 - 0.3 * k, T_amb=25.0)),
    ("ThermalPlant", dict(T_start=30.0),
     lambda k: dict(V_out=0.1 * k - 1.0, T_amb=20.0 + k)),
]


@pytest.mark.parametrize("name,params,inputs", STATE_CASES, ids=["regA", "regB", "plant"])
def test_fmu_state_restore_and_serialize_continue_bit_for_bit(make_slave, name, params, inputs):
    # Uneven steps, so that a restored instance that kept a step-size-dependent cache would
    # show.
    steps1 = [0.013, 0.1, 0.0371, 0.25, 0.2] * 4
    steps2 = [0.05, 0.0123, 0.3, 0.111, 0.002] * 6
    s = make_slave(name)
    s.init(**params)
    t1, _ = run_steps(s, 0.0, steps1, inputs)
    state = s.fmu.getFMUstate()
    blob = s.fmu.serializeFMUstate(state)
    t2, first = run_steps(s, t1, steps2, inputs)
    s.fmu.setFMUstate(state)
    t2b, again = run_steps(s, t1, steps2, inputs)
    assert t2b == t2
    assert again == first
    # The outputs do move over the second stretch (the comparison is not vacuous).
    assert first[0] != first[-1]
    s.fmu.freeFMUstate(state)

    # Into a FRESH instance (only instantiated): deserialize, set, continue.
    fresh = make_slave(name, instance_name="fresh")
    st = fresh.fmu.deSerializeFMUstate(blob)
    # Serializing the deserialized state gives the same bytes (nothing lost on the way).
    assert fresh.fmu.serializeFMUstate(st) == blob
    fresh.fmu.setFMUstate(st)
    fresh.fmu.freeFMUstate(st)
    _, other = run_steps(fresh, t1, steps2, inputs)
    assert other == first
    # The restored time came along with the state.
    assert fresh.fmu.getRealStatus(fmi2.fmi2LastSuccessfulTime) == t2


def test_serialized_state_of_another_model_is_refused(make_slave):
    plant = make_slave("ThermalPlant")
    plant.init()
    blob = plant.fmu.serializeFMUstate(plant.fmu.getFMUstate())
    reg = make_slave("SpikingRegulator")
    expect(ERROR, reg.fmu.deSerializeFMUstate, blob)
    assert "fmi2DeSerializeFMUstate" in last_error(reg)
    reg.fmu.reset()
    expect(ERROR, reg.fmu.deSerializeFMUstate, b"\x00" * 7)
    reg.fmu.reset()
    expect(ERROR, reg.fmu.setFMUstate, fmi2.fmi2FMUstate())  # NULL state
    assert "fmi2SetFMUstate" in last_error(reg)


# ---------------------------------------------------------------- bad input


@pytest.mark.parametrize("name", ["SpikingRegulator", "ThermalPlant"])
def test_wrong_guid_is_refused_with_a_logged_message(make_slave, model_descriptions, name):
    s = make_slave(name, instantiate=False, guid="{00000000-0000-0000-0000-000000000000}")
    with pytest.raises(Exception, match="Failed to instantiate"):
        s.instantiate()
    assert s.fmu.component is None
    msg = last_error(s)
    assert msg.startswith("fmi2Instantiate")
    assert "{00000000-0000-0000-0000-000000000000}" in msg
    assert model_descriptions[name].guid in msg


@pytest.mark.parametrize("name,output", [("SpikingRegulator", "V_out"), ("ThermalPlant", "T")])
def test_setting_an_output_is_refused(make_slave, name, output):
    for phase in ("instantiated", "initialization", "stepping"):
        s = make_slave(name)
        if phase != "instantiated":
            s.fmu.setupExperiment()
            s.fmu.enterInitializationMode()
        if phase == "stepping":
            s.fmu.exitInitializationMode()
        expect(ERROR, s.set, **{output: 1.0})
        msg = last_error(s)
        assert "fmi2SetReal" in msg and output in msg and "output" in msg
        s.free()


@pytest.mark.parametrize("name,param,value", [
    ("SpikingRegulator", "R1", 40e3), ("SpikingRegulator", "V_on", 8.0),
    ("ThermalPlant", "alpha", 3.0), ("ThermalPlant", "T_start", 10.0)])
def test_setting_a_fixed_parameter_after_initialization_is_refused(make_slave, name, param, value):
    s = make_slave(name)
    s.init()
    old = s.get(param)
    expect(ERROR, s.set, **{param: value})
    msg = last_error(s)
    assert "fmi2SetReal" in msg and param in msg and "fixed" in msg
    assert s.get(param) == old


def test_unknown_value_references_are_refused(make_slave):
    s = make_slave("SpikingRegulator")
    s.init()
    expect(ERROR, s.fmu.getReal, [99999])
    assert "99999" in last_error(s)


NONFINITE = [math.nan, math.inf, -math.inf]


@pytest.mark.parametrize("bad", NONFINITE, ids=["nan", "inf", "-inf"])
@pytest.mark.parametrize("name,inp,good", [
    ("SpikingRegulator", "T_core", dict(T_core=41.0, T_amb=30.0)),
    ("SpikingRegulator", "T_amb", dict(T_core=41.0, T_amb=30.0)),
    ("ThermalPlant", "V_out", dict(V_out=0.4, T_amb=30.0)),
    ("ThermalPlant", "T_amb", dict(V_out=0.4, T_amb=30.0)),
])
def test_non_finite_input_fails_the_step_and_leaves_the_state(make_slave, name, inp, good, bad):
    params = dict(model=0, feedforward=True, K=0.9) if name == "SpikingRegulator" else {}
    # A never-failed instance: to t = 1 s, then one step 1 -> 1.1.
    ref = make_slave(name, instance_name="reference")
    ref.init(**params)
    ref.set(**good)
    for k in range(10):
        ref.fmu.doStep(0.1 * k, 0.1)
    ref.fmu.doStep(1.0, 0.1)
    expected = all_outputs_bits(ref)

    s = make_slave(name)
    s.init(**params)
    s.set(**good)
    for k in range(10):
        s.fmu.doStep(0.1 * k, 0.1)
    saved = s.fmu.getFMUstate()
    before = all_outputs_bits(s)
    s.set(**{inp: bad})
    expect(ERROR, s.fmu.doStep, 1.0, 0.1)
    msg = last_error(s)
    assert msg.startswith("fmi2DoStep") and inp in msg and "finite" in msg
    # The failed step changed nothing that can be observed.
    assert all_outputs_bits(s) == before
    # FMI 2.0: after fmi2Error, continue from a saved state; the same step then gives the
    # never-failed instance's result bit-for-bit.
    s.fmu.setFMUstate(saved)
    s.set(**good)
    s.fmu.doStep(1.0, 0.1)
    assert all_outputs_bits(s) == expected


@pytest.mark.parametrize("name,params,names", [
    ("SpikingRegulator", dict(V_off=7.4), "V_off"),  # V_off >= V_on
    ("SpikingRegulator", dict(V_off=9.0), "V_off"),
    ("SpikingRegulator", dict(V_switch=1.5), "V_switch"),  # must lie below V_off (DESIGN 3.3)
    ("SpikingRegulator", dict(C1=-1e-9), "C1"),
    ("SpikingRegulator", dict(R5=0.0), "R5"),
    ("ThermalPlant", dict(alpha=-1.0), "alpha"),
    ("ThermalPlant", dict(alpha=0.0), "alpha"),
    ("ThermalPlant", dict(T_start=math.nan), "T_start"),
])
def test_invalid_parameters_are_refused_at_exit_initialization(make_slave, name, params, names):
    s = make_slave(name)
    s.fmu.setupExperiment()
    s.fmu.enterInitializationMode()
    s.set(**params)
    expect(ERROR, s.fmu.exitInitializationMode)
    msg = last_error(s)
    assert msg.startswith("fmi2ExitInitializationMode") and names in msg, msg
    expect(ERROR, s.fmu.doStep, 0.0, 0.1)


def test_invalid_model_code_is_refused_at_set(make_slave):
    s = make_slave("SpikingRegulator")
    expect(ERROR, s.set, model=2)
    assert "model" in last_error(s)


# ---------------------------------------------------------------- many instances


def test_fifty_regulator_instances_in_one_process(make_slave):
    # Interleaved stepping of 50 instances with different T_core: each one's spike frequency
    # is that of its own temperature (closed form, test_fmu_simulate), so no state is shared.
    from test_fmu_simulate import P, neuron_currents, spike_timing

    temps = np.linspace(36.0, 44.0, 50)
    slaves = []
    for k, tc in enumerate(temps):
        s = make_slave("SpikingRegulator", instance_name=f"reg{k}")
        s.init(T_core=float(tc), T_amb=30.0, model=k % 2, feedforward=bool(k % 3))
        slaves.append(s)
    for n in range(20):
        for s in slaves:
            s.fmu.doStep(0.05 * n, 0.05)
    for k, (s, tc) in enumerate(zip(slaves, temps)):
        i1, i2, _, _ = neuron_currents(float(tc), 30.0)
        model = "AB"[k % 2]
        for idx, i in ((1, i1), (2, i2)):
            _, period = spike_timing(i, P[f"C{idx}"], model)
            (f,) = s.get(f"f{idx}")
            assert f == pytest.approx(1.0 / period, rel=1e-9), (k, idx)


def test_instances_on_several_threads(make_slave):
    # ctypes releases the GIL during a foreign call, so the four runs really overlap. Each
    # thread's result equals the same run made alone.
    def run(slave, out):
        for n in range(200):
            slave.fmu.doStep(0.01 * n, 0.01)
        out.append(all_outputs_bits(slave))

    alone = []
    ref = make_slave("SpikingRegulator", instance_name="alone")
    ref.init(T_core=40.5, T_amb=33.0, feedforward=True, K=0.9)
    run(ref, alone)
    slaves = []
    for k in range(4):
        s = make_slave("SpikingRegulator", instance_name=f"thread{k}")
        s.init(T_core=40.5, T_amb=33.0, feedforward=True, K=0.9)
        slaves.append(s)
    outs = [[] for _ in slaves]
    threads = [threading.Thread(target=run, args=(s, o)) for s, o in zip(slaves, outs)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(o == alone for o in outs)


def test_instantiate_refuses_an_unknown_fmu_type_and_null_arguments(make_slave):
    # Every FMU offers both interfaces (Model Exchange too): fmuType = fmi2ModelExchange is accepted,
    # an fmuType that is neither gets NULL and a message; a NULL instance name or GUID too
    # (FMI 2.0: fmi2Instantiate returns NULL on failure).
    s = make_slave("AmbientProfile", instantiate=False)
    assert s.md.modelExchange is not None
    f = s.fmu
    callbacks = ctypes.byref(s.callbacks)
    guid = s.md.guid.encode()
    c = f.fmi2Instantiate(b"me", fmi2.fmi2ModelExchange, guid, b"", callbacks, 0, 0)
    assert c is not None
    f.fmi2FreeInstance(c)
    assert f.fmi2Instantiate(b"bad", 2, guid, b"", callbacks, 0, 0) is None
    assert "fmuType = 2" in last_error(s)
    assert f.fmi2Instantiate(None, fmi2.fmi2CoSimulation, guid, b"", callbacks, 0, 0) is None
    assert "instanceName is NULL" in last_error(s)
    assert f.fmi2Instantiate(b"x", fmi2.fmi2CoSimulation, None, b"", callbacks, 0, 0) is None
    assert "fmuGUID is NULL" in last_error(s)
    # Without callbacks there is no logger to tell; still NULL, no crash.
    assert f.fmi2Instantiate(b"x", fmi2.fmi2CoSimulation, guid, b"", None, 0, 0) is None
    # And the correct call works.
    c = f.fmi2Instantiate(b"ok", fmi2.fmi2CoSimulation, guid, b"", callbacks, 0, 0)
    assert c is not None
    f.fmi2FreeInstance(c)
