"""Hypothesis: random sequences of FMI calls with random arguments, run through fmpy's ctypes
bindings inside the pytest process itself. A crash (segfault, abort, a panic unwinding into
C) would kill pytest, which is the main check; on top of that every status must be a valid
fmi2Status and never fmi2Fatal (this glue only returns fatal for a caught panic, i.e. a bug),
every fmi2Error must come with a logged message, an instance in the error state must keep
refusing until it is reset or given a saved state, and after any sequence fmi2Reset brings
the instance back to a working one."""

import ctypes
import math

import pytest
from fmpy import fmi2
from fmpy.fmi1 import FMICallException
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from conftest import Slave

OK, WARNING, DISCARD, ERROR, FATAL, PENDING = range(6)

FUZZ_SETTINGS = settings(
    max_examples=200,
    deadline=None,
    database=None,  # nothing written into the repository
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

# Value references: every declared one, neighbours, and far-away ones.
UNKNOWN_VRS = [21, 22, 99, 131, 999, 2**16, 2**31 - 1, 2**31, 2**32 - 1]

reals = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, 5e-324, 1e300, -1e300, math.nan, math.inf, -math.inf]),
    st.floats(min_value=-100.0, max_value=100.0),
)
ints = st.one_of(st.integers(min_value=-(2**31), max_value=2**31 - 1),
                 st.sampled_from([0, 1, 2, -1]))
# Step sizes: zero, negative, non-finite, subnormal and absurd ones are refused at once. Positive
# finite steps are capped at 1000 s: the regulator handles every spike of a step (~5e6 per
# second of CPU, ~180 spikes per simulated second), so a step of 1e9 s is a legitimate ten-hour
# computation, not an error, and has no place in a fast suite. 1e300 stays: it is refused
# (time resolution) before any work.
step_sizes = st.one_of(
    st.sampled_from([0.0, -0.0, -1e-3, -1.0, 1e-3, 0.1, 1.0, 1e-12, 5e-324, 1e300, math.nan,
                     math.inf, -math.inf]),
    st.floats(min_value=1e-6, max_value=2.0),
    st.floats(min_value=1e-12, max_value=1e3),
    st.floats(max_value=0.0),
)
texts = st.one_of(st.text(max_size=20),
                  st.sampled_from(["", "0:20", "0:20; 1:25", "%s%n%x", "1:nan"]))
categories = st.lists(
    st.one_of(
        st.sampled_from(["logEvents", "logStatusWarning", "logStatusDiscard", "logStatusError",
                         "logStatusFatal", "logAll"]),
        st.text(max_size=10).filter(lambda s: "\x00" not in s),
    ),
    max_size=3,
)
status_kinds = st.one_of(st.integers(0, 3), st.sampled_from([-1, 4, 99, 2**31 - 1]))


def ops_for(md, mostly_legal=False):
    vrs = {v.valueReference for v in md.modelVariables}
    inputs = sorted(v.valueReference for v in md.modelVariables
                    if v.causality == "input" or v.variability == "tunable") or sorted(vrs)
    vr = st.one_of(st.sampled_from(sorted(vrs)), st.sampled_from(UNKNOWN_VRS))
    vr_lists = st.lists(vr, max_size=4)
    n_values = lambda elem: vr_lists.flatmap(
        lambda v: st.tuples(st.just(v), st.lists(elem, min_size=len(v), max_size=len(v))))
    # Mostly sensible input values, sometimes NaN/inf/huge: sequences then get past the
    # first error often enough to reach deep states.
    set_input = st.tuples(
        st.just("setReal"),
        st.tuples(st.lists(st.sampled_from(inputs), min_size=1, max_size=1),
                  st.lists(st.one_of(st.floats(-50.0, 120.0), st.floats(-50.0, 120.0), reals),
                           min_size=1, max_size=1)))
    step_now = st.tuples(st.just("doStep"), st.just("now"), st.just(0.0),
                         st.one_of(st.floats(1e-6, 1.0), step_sizes))
    if mostly_legal:
        # Inputs, steps and FMU-state traffic, with one arbitrary call in ~9 (the full mix):
        # these sequences spend most of their length in the stepping states.
        outputs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
        typed = {v.valueReference: v.type for v in md.modelVariables}
        get_out = st.sampled_from(outputs).map(lambda r: ("get", typed[r], [r]))
        legal = st.one_of(
            set_input, step_now, step_now, get_out,
            st.just(("getFMUstate",)),
            st.tuples(st.just("setFMUstate"), st.integers(0, 5)),
            st.tuples(st.just("serialize"), st.integers(0, 5)),
            st.tuples(st.just("deserialize"), st.integers(0, 5), st.just("as is"), st.just(b"")),
        )
        # (st.one_of would flatten the full mix's branches into equal weight with these.)
        anything = ops_for(md)
        return st.integers(0, 9).flatmap(lambda k: anything if k == 0 else legal)
    return st.one_of(
        set_input,
        step_now,
        set_input,
        step_now,
        st.tuples(st.just("setupExperiment"), st.booleans(), reals, reals, st.booleans(), reals),
        st.just(("enterInitializationMode",)),
        st.just(("exitInitializationMode",)),
        st.just(("terminate",)),
        st.just(("reset",)),
        st.tuples(st.just("setDebugLogging"), st.booleans(), categories),
        st.tuples(st.just("setReal"), n_values(reals)),
        st.tuples(st.just("setInteger"), n_values(ints)),
        st.tuples(st.just("setBoolean"), n_values(st.one_of(st.booleans(), ints))),
        st.tuples(st.just("setString"), n_values(texts.filter(lambda s: "\x00" not in s))),
        st.tuples(st.just("get"), st.sampled_from(["Real", "Integer", "Boolean", "String"]),
                  vr_lists),
        st.tuples(st.just("nullArrays"), st.sampled_from(["GetReal", "SetReal", "GetInteger",
                                                           "SetBoolean", "GetString"]),
                  st.integers(0, 3)),
        st.tuples(st.just("doStep"), st.sampled_from(["now", "now", "now", "random"]), reals,
                  step_sizes),
        st.just(("getFMUstate",)),
        st.tuples(st.just("setFMUstate"), st.integers(-1, 5)),
        st.tuples(st.just("freeFMUstate"), st.integers(0, 5)),
        st.tuples(st.just("serialize"), st.integers(0, 5)),
        st.tuples(st.just("deserialize"), st.integers(0, 5),
                  st.sampled_from(["as is", "flip", "truncate", "extend", "garbage"]),
                  st.binary(max_size=64)),
        st.tuples(st.just("derivatives"), st.sampled_from(["dir", "in", "out"]), vr_lists),
        st.just(("cancelStep",)),
        st.tuples(st.just("status"), st.sampled_from(["", "Real", "Integer", "Boolean", "String"]),
                  status_kinds),
    )


def status_of(fn, *args):
    """The fmi2Status of a call through fmpy (which raises above fmi2Warning)."""
    try:
        r = fn(*args)
    except FMICallException as e:
        return e.status
    return OK if r is None else r


class Driver:
    """Runs one operation on the instance, returns its status and keeps the FMU states."""

    def __init__(self, slave):
        self.s = slave
        self.f = slave.fmu
        self.states = []  # c_void_p objects owned by this driver (NULL once freed)
        self.blobs = []  # serialized states
        # Time each state / blob was taken at (None: unknown), so that steps after a restore
        # can start where the restored instance is.
        self.state_time = {}
        self.blob_time = []
        self.time = 0.0

    def pick(self, seq, i):
        return seq[i % len(seq)] if seq else None

    def run(self, op):
        f, c = self.f, self.f.component
        name = op[0]
        if name == "setupExperiment":
            _, tol_def, tol, start, stop_def, stop = op
            st_ = status_of(f.fmi2SetupExperiment, c, int(tol_def), tol, start, int(stop_def), stop)
            if st_ == OK:
                self.time = start
            return st_
        if name in ("enterInitializationMode", "exitInitializationMode", "terminate"):
            return status_of(getattr(f, "fmi2" + name[0].upper() + name[1:]), c)
        if name == "reset":
            st_ = status_of(f.fmi2Reset, c)
            if st_ == OK:
                self.time = 0.0
            return st_
        if name == "setDebugLogging":
            _, on, cats = op
            arr = (fmi2.fmi2String * len(cats))(*[x.encode() for x in cats])
            return status_of(f.fmi2SetDebugLogging, c, int(on), len(cats), arr)
        if name.startswith("set") and name in ("setReal", "setInteger", "setBoolean", "setString"):
            vrs, values = op[1]
            ctype = {"setReal": fmi2.fmi2Real, "setInteger": fmi2.fmi2Integer,
                     "setBoolean": fmi2.fmi2Boolean, "setString": fmi2.fmi2String}[name]
            if name == "setBoolean":
                values = [int(v) for v in values]
            if name == "setString":
                values = [v.encode() for v in values]
            vr_arr = (fmi2.fmi2ValueReference * len(vrs))(*vrs)
            val_arr = (ctype * len(vrs))(*values)
            fn = getattr(f, "fmi2" + name[0].upper() + name[1:])
            return status_of(fn, c, vr_arr, len(vrs), val_arr)
        if name == "get":
            _, typ, vrs = op
            ctype = {"Real": fmi2.fmi2Real, "Integer": fmi2.fmi2Integer,
                     "Boolean": fmi2.fmi2Boolean, "String": fmi2.fmi2String}[typ]
            vr_arr = (fmi2.fmi2ValueReference * len(vrs))(*vrs)
            val_arr = (ctype * len(vrs))()
            st_ = status_of(getattr(f, "fmi2Get" + typ), c, vr_arr, len(vrs), val_arr)
            if st_ == OK and typ == "String":
                # The strings must be readable (valid until the next call, FMI 2.0).
                for p in val_arr:
                    assert p is not None
            return st_
        if name == "nullArrays":
            _, which, n = op
            # NULL arrays with a count: refused with fmi2Error (n > 0) or accepted (n = 0).
            st_ = status_of(getattr(f, "fmi2" + which), c, None, n, None)
            if n > 0:
                assert st_ == ERROR, op
            return st_
        if name == "doStep":
            _, when, t_rand, h = op
            t = self.time if when == "now" and self.time is not None else t_rand
            st_ = status_of(f.fmi2DoStep, c, t, h, fmi2.fmi2True)
            if st_ == OK:
                self.time = t + h
            return st_
        if name == "getFMUstate":
            state = fmi2.fmi2FMUstate()
            st_ = status_of(f.fmi2GetFMUstate, c, ctypes.byref(state))
            if st_ == OK:
                assert state.value is not None
                self.states.append(state)
                self.state_time[id(state)] = self.time
            return st_
        if name == "setFMUstate":
            _, i = op
            state = fmi2.fmi2FMUstate() if i < 0 else self.pick(self.states, i)
            if state is None:
                state = fmi2.fmi2FMUstate()
            st_ = status_of(f.fmi2SetFMUstate, c, state)
            if st_ == OK:
                self.time = self.state_time.get(id(state))
            return st_
        if name == "freeFMUstate":
            state = self.pick(self.states, op[1])
            if state is None:
                state = fmi2.fmi2FMUstate()
            st_ = status_of(f.fmi2FreeFMUstate, c, ctypes.byref(state))
            if st_ == OK:
                assert state.value is None
            return st_
        if name == "serialize":
            state = self.pick(self.states, op[1]) or fmi2.fmi2FMUstate()
            size = ctypes.c_size_t()
            st_ = status_of(f.fmi2SerializedFMUstateSize, c, state, ctypes.byref(size))
            if st_ != OK:
                return st_
            buf = ctypes.create_string_buffer(size.value)
            st_ = status_of(f.fmi2SerializeFMUstate, c, state, buf, size)
            if st_ == OK:
                self.blobs.append(buf.raw)
                self.blob_time.append(self.state_time.get(id(state)))
            return st_
        if name == "deserialize":
            _, i, how, junk = op
            blob = self.pick(self.blobs, i) or b""
            t_blob = self.pick(self.blob_time, i) if how == "as is" else None
            if how == "flip" and blob:
                k = junk[0] % len(blob) if junk else 0
                blob = blob[:k] + bytes([blob[k] ^ 0xFF]) + blob[k + 1:]
            elif how == "truncate":
                blob = blob[: len(junk)]
            elif how == "extend":
                blob = blob + junk
            elif how == "garbage":
                blob = junk
            state = fmi2.fmi2FMUstate()
            buf = ctypes.create_string_buffer(blob, size=len(blob))
            st_ = status_of(f.fmi2DeSerializeFMUstate, c, buf, len(blob), ctypes.byref(state))
            if st_ == OK:
                self.states.append(state)
                self.state_time[id(state)] = t_blob
            return st_
        if name == "derivatives":
            _, which, vrs = op
            n = len(vrs)
            vr_arr = (fmi2.fmi2ValueReference * n)(*vrs)
            order = (fmi2.fmi2Integer * n)(*([1] * n))
            vals = (fmi2.fmi2Real * n)()
            if which == "dir":
                return status_of(f.fmi2GetDirectionalDerivative, c, vr_arr, n, vr_arr, n, vals,
                                 vals)
            if which == "in":
                return status_of(f.fmi2SetRealInputDerivatives, c, vr_arr, n, order, vals)
            return status_of(f.fmi2GetRealOutputDerivatives, c, vr_arr, n, order, vals)
        if name == "cancelStep":
            return status_of(f.fmi2CancelStep, c)
        if name == "status":
            _, typ, kind = op
            ctype = {"": fmi2.fmi2Status, "Real": fmi2.fmi2Real, "Integer": fmi2.fmi2Integer,
                     "Boolean": fmi2.fmi2Boolean, "String": fmi2.fmi2String}[typ]
            value = ctype()
            return status_of(getattr(f, f"fmi2Get{typ}Status"), c, kind, ctypes.byref(value))
        raise AssertionError(op)

    def free_states(self):
        for state in self.states:
            assert status_of(self.f.fmi2FreeFMUstate, self.f.component, ctypes.byref(state)) == OK
        self.states.clear()


# Functions that FMI 2.0 does not allow in the error state: while the instance is there they
# must keep returning fmi2Error.
REFUSED_IN_ERROR = {"setupExperiment", "enterInitializationMode", "exitInitializationMode",
                    "terminate", "doStep",
                    "setReal", "setInteger", "setBoolean", "setString", "cancelStep"}


@pytest.fixture(scope="module", params=["SpikingRegulator", "ThermalPlant", "AmbientProfile"])
def long_lived(request, unzipped, model_descriptions):
    """One FMU2Slave per model for all examples; each example instantiates and frees through
    the raw functions (fmpy's freeInstance would also unload the library every time)."""
    name = request.param
    s = Slave(name, unzipped[name], model_descriptions[name])
    yield s
    s.fmu.freeLibrary()


def check_sequence(slave, ops):
    f = slave.fmu
    slave.messages.clear()
    slave.instantiate()
    assert f.component is not None
    d = Driver(slave)
    in_error = False
    try:
        for op in ops:
            n_err = len(slave.errors())
            status = d.run(op)
            assert status in (OK, WARNING, DISCARD, ERROR), (op, status)
            event(f"{op[0]} -> {status}")  # --hypothesis-show-statistics shows the mix
            if status == ERROR:
                # Every error is explained through the logger, naming an fmi2 function.
                new = slave.errors()[n_err:]
                assert new and all(m[3].startswith("fmi2") for m in new), (op, new)
            if in_error and op[0] in REFUSED_IN_ERROR:
                assert status == ERROR, ("accepted in the error state", op)
            if status == ERROR:
                in_error = True
            elif op[0] in ("reset", "setFMUstate") and status == OK:
                # reset leaves the error state; a restored state may be any state.
                in_error = False
        # Whatever happened, reset gives back a working instance.
        d.free_states()
        assert status_of(f.fmi2Reset, f.component) == OK
        assert status_of(f.fmi2SetupExperiment, f.component, 0, 0.0, 0.0, 0, 0.0) == OK
        assert status_of(f.fmi2EnterInitializationMode, f.component) == OK
        assert status_of(f.fmi2ExitInitializationMode, f.component) == OK
        assert status_of(f.fmi2DoStep, f.component, 0.0, 0.1, fmi2.fmi2True) == OK
        outs = [v.valueReference for v in slave.md.modelVariables
                if v.causality == "output" and v.type == "Real"]
        values = f.getReal(outs)
        assert all(math.isfinite(x) for x in values)
    finally:
        d.free_states()
        f.fmi2FreeInstance(f.component)
        f.component = None


@FUZZ_SETTINGS
@given(data=st.data())
def test_random_call_sequences_never_crash(long_lived, data):
    ops = data.draw(st.lists(ops_for(long_lived.md), max_size=40), label="ops")
    check_sequence(long_lived, ops)


@FUZZ_SETTINGS
@given(data=st.data())
def test_random_sequences_after_a_normal_start(long_lived, data):
    # The same, from an initialized instance a few steps in (where most of the interesting
    # state lives: engine, FMU states, stop time).
    prefix = [("setupExperiment", False, 0.0, 0.0, data.draw(st.booleans(), label="stop"), 5.0),
              ("enterInitializationMode",), ("exitInitializationMode",),
              ("doStep", "now", 0.0, 0.25), ("getFMUstate",), ("doStep", "now", 0.0, 0.5)]
    ops = data.draw(st.lists(ops_for(long_lived.md), max_size=30), label="ops")
    check_sequence(long_lived, prefix + ops)


@FUZZ_SETTINGS
@given(data=st.data())
def test_mostly_legal_sequences_with_state_traffic(long_lived, data):
    prefix = [("setupExperiment", False, 0.0, 0.0, False, 0.0),
              ("enterInitializationMode",), ("exitInitializationMode",), ("getFMUstate",)]
    ops = data.draw(st.lists(ops_for(long_lived.md, mostly_legal=True), max_size=40), label="ops")
    check_sequence(long_lived, prefix + ops)
