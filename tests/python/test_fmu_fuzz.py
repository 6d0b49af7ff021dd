"""API fuzzing: random sequences of FMI calls with random arguments, through the FMUs' C
functions (ctypes), every sequence in a forked child process so that a crash is counted and
reported with the sequence that caused it.

- `SEQUENCES_PER_FMU` (10,000; `THERMOREG_FUZZ_SEQUENCES` overrides) sequences per FMU, all
  four FMUs. Sequence `i` of FMU `X` is drawn from `random.Random(f"{X}:{base + i}")`
  (`THERMOREG_FUZZ_BASE`, default 0), so it is reproducible from its seed alone:
  `THERMOREG_FUZZ_REPLAY=X:seed` replays one in the pytest process (test_replay_one_sequence).
- A child runs a chunk of sequences and reports its counts and assertion failures through a
  pipe. A child that dies (signal, abort, exit without a report) or stalls is a crash: the
  parent reruns its chunk one sequence per child and reports exactly the sequences that
  crash. Two children run at a time (the machine's two cores).
- Four kinds of sequence: anything from a fresh instance; anything after a normal start;
  mostly legal stepping with FMU-state traffic; (often absurd) parameters, initialization and
  a read of every output, then mostly legal calls.
- Checked for every call: the status is OK, Warning, Discard or Error (never Fatal: this glue
  returns Fatal only for a caught panic, a bug; a Fatal's message must reach the logger, and
  the open bugs listed in KNOWN_FATALS are counted, not failed); every fmi2Error of an
  instance that has a
  logger came with a logged error message naming an fmi2 function; an instance in the error
  state keeps refusing until reset or given a state; a serialized state that was modified
  (flipped, truncated, extended, garbage) is refused; NULL arrays with a count are refused;
  the child's stderr never receives a panic message. After every sequence, fmi2Reset gives
  back a working instance.
- test_every_single_byte_corruption_of_a_state_is_refused: exhaustively, each FMU.
"""

import ctypes
import faulthandler
import hashlib
import json
import math
import os
import random
import select
import signal
import struct
import tempfile
import time

import pytest

from conftest import FMU_NAMES

OK, WARNING, DISCARD, ERROR, FATAL, PENDING = range(6)
STATUS_NAMES = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]

SEQUENCES_PER_FMU = int(os.environ.get("THERMOREG_FUZZ_SEQUENCES", "10000"))
SEED_BASE = int(os.environ.get("THERMOREG_FUZZ_BASE", "0"))
CHUNK = 500  # sequences per child
WORKERS = 2  # children at a time
CHUNK_TIMEOUT = 120.0  # s; a chunk that takes longer is a stall
SINGLE_TIMEOUT = 30.0  # s, one sequence alone

# ---------------------------------------------------------------- the C API through ctypes

P = ctypes.c_void_p
INT = ctypes.c_int
DBL = ctypes.c_double
SIZE = ctypes.c_size_t
LOGGER = ctypes.CFUNCTYPE(None, P, ctypes.c_char_p, INT, ctypes.c_char_p, ctypes.c_char_p)


class Callbacks(ctypes.Structure):
    _fields_ = [("logger", LOGGER), ("allocateMemory", P), ("freeMemory", P),
                ("stepFinished", P), ("componentEnvironment", P)]


SIGNATURES = {
    "fmi2Instantiate": (P, [ctypes.c_char_p, INT, ctypes.c_char_p, ctypes.c_char_p, P, INT, INT]),
    "fmi2FreeInstance": (None, [P]),
    "fmi2SetDebugLogging": (INT, [P, INT, SIZE, P]),
    "fmi2SetupExperiment": (INT, [P, INT, DBL, DBL, INT, DBL]),
    "fmi2EnterInitializationMode": (INT, [P]),
    "fmi2ExitInitializationMode": (INT, [P]),
    "fmi2Terminate": (INT, [P]),
    "fmi2Reset": (INT, [P]),
    "fmi2CancelStep": (INT, [P]),
    "fmi2DoStep": (INT, [P, DBL, DBL, INT]),
    "fmi2GetFMUstate": (INT, [P, P]),
    "fmi2SetFMUstate": (INT, [P, P]),
    "fmi2FreeFMUstate": (INT, [P, P]),
    "fmi2SerializedFMUstateSize": (INT, [P, P, P]),
    "fmi2SerializeFMUstate": (INT, [P, P, P, SIZE]),
    "fmi2DeSerializeFMUstate": (INT, [P, P, SIZE, P]),
    "fmi2GetDirectionalDerivative": (INT, [P, P, SIZE, P, SIZE, P, P]),
    "fmi2SetRealInputDerivatives": (INT, [P, P, SIZE, P, P]),
    "fmi2GetRealOutputDerivatives": (INT, [P, P, SIZE, P, P]),
}
for _t in ("Real", "Integer", "Boolean", "String"):
    SIGNATURES[f"fmi2Get{_t}"] = (INT, [P, P, SIZE, P])
    SIGNATURES[f"fmi2Set{_t}"] = (INT, [P, P, SIZE, P])
for _t in ("", "Real", "Integer", "Boolean", "String"):
    SIGNATURES[f"fmi2Get{_t}Status"] = (INT, [P, INT, P])

CTYPE = {"Real": DBL, "Integer": INT, "Boolean": INT, "String": ctypes.c_char_p}


class Api:
    """The FMI functions of one shared object, with their C signatures."""

    def __init__(self, path):
        self.lib = ctypes.CDLL(str(path))
        for name, (restype, argtypes) in SIGNATURES.items():
            fn = getattr(self.lib, name)
            fn.restype, fn.argtypes = restype, argtypes
            setattr(self, name[4:], fn)


class Fmu:
    """What the generator and the driver need to know of one FMU (read in the parent)."""

    def __init__(self, name, so_path, md, resource_uri):
        self.name = name
        self.api = Api(so_path)
        self.guid = md.guid.encode()
        self.resource_uri = resource_uri.encode()
        self.vrs = {t: sorted(v.valueReference for v in md.modelVariables if v.type == t)
                    for t in CTYPE}
        self.all_vrs = sorted({v.valueReference for v in md.modelVariables})
        # What a master sets between steps; a model without inputs (AmbientProfile) gets its
        # parameters instead (refused while stepping, which is a case too).
        self.inputs = [(v.valueReference, v.type) for v in md.modelVariables
                       if v.causality == "input" or v.variability == "tunable"] or \
            [(v.valueReference, v.type) for v in md.modelVariables
             if v.causality == "parameter"]
        self.outputs = [(v.valueReference, v.type) for v in md.modelVariables
                        if v.causality == "output"]
        self.parameters = [(v.valueReference, v.type) for v in md.modelVariables
                           if v.causality == "parameter"]
        # (value reference, start) of the Real inputs, for prepared states.
        self.real_inputs = [(v.valueReference, float(v.start or 0.0)) for v in md.modelVariables
                            if v.causality == "input" and v.type == "Real"]


@pytest.fixture(scope="module")
def fmus(shared_objects, model_descriptions, unzipped):
    return {n: Fmu(n, shared_objects[n], model_descriptions[n],
                   (unzipped[n] / "resources").as_uri())
            for n in FMU_NAMES}


# ---------------------------------------------------------------- random sequences

NAN, INF = math.nan, math.inf
SPECIAL_REALS = [0.0, -0.0, 1e-300, -1e-300, 5e-324, 1e300, -1e300, NAN, INF, -INF, 1.0, -1.0,
                 1e15, -1e15, 1.7976931348623157e308, 273.15, -273.15, -273.16]
UNKNOWN_VRS = [21, 22, 99, 131, 999, 2**16, 2**31 - 1, 2**31, 2**32 - 1]
CATEGORIES = ["logEvents", "logStatusWarning", "logStatusDiscard", "logStatusError",
              "logStatusFatal", "logAll"]
TEXTS = ["", "0:20", "0:20; 1:25", "0:20;1:25;2:30", "%s%n%x", "1:nan", "0:1e308; 1:-1e308",
         ";;;", "0:20; 0:25", "x", "\u00e9\u4e2d\U0001f600", "9" * 400]
ALPHABET = "0123456789:;.,-+eE naif%s\t\n\u00e9"
# Open bugs the fuzzer finds, as (FMU, call, message) to be counted instead of failed while a
# fix is pending; THERMOREG_FUZZ_STRICT=1 fails on them anyway. Empty: none is open.
KNOWN_FATALS = [] if os.environ.get("THERMOREG_FUZZ_STRICT") == "1" else [
]
REFUSED_IN_ERROR = {"setupExperiment", "enterInitializationMode", "exitInitializationMode",
                    "terminate", "doStep", "setReal", "setInteger", "setBoolean", "setString",
                    "cancelStep"}


def a_real(rng):
    k = rng.random()
    if k < 0.3:
        return rng.choice(SPECIAL_REALS)
    if k < 0.65:
        return rng.uniform(-100.0, 100.0)
    if k < 0.85:
        return struct.unpack("<d", rng.getrandbits(64).to_bytes(8, "little"))[0]
    return rng.uniform(-1.0, 1.0) * 10.0 ** rng.randint(-12, 12)


def an_int(rng):
    k = rng.random()
    if k < 0.5:
        return rng.choice([0, 1, 2, -1, 3, 2**31 - 1, -(2**31)])
    return rng.randint(-(2**31), 2**31 - 1)


def a_text(rng):
    if rng.random() < 0.5:
        return rng.choice(TEXTS)
    return "".join(rng.choice(ALPHABET) for _ in range(rng.randint(0, 20)))


def a_step(rng):
    # Zero, negative, non-finite, subnormal and absurd steps are refused at once. Positive
    # finite steps are mostly short: the regulator handles every spike of a step (~180 per
    # simulated second), so a long step is legitimate work, not an error; a few reach 1000 s
    # (more events than one call handles: fmi2Discard). 1e300 is refused before any work.
    k = rng.random()
    if k < 0.25:
        return rng.choice([0.0, -0.0, -1e-3, -1.0, 1e-3, 0.1, 1.0, 1e-12, 5e-324, 1e300, NAN,
                           INF, -INF])
    if k < 0.85:
        return rng.uniform(1e-6, 2.0)
    if k < 0.88:
        return 10.0 ** rng.uniform(-12.0, 3.0)
    return -abs(a_real(rng))


def a_vr(rng, fmu, typ=None):
    if rng.random() < 0.15:
        return rng.choice(UNKNOWN_VRS)
    pool = fmu.vrs[typ] if typ and fmu.vrs[typ] and rng.random() < 0.7 else fmu.all_vrs
    return rng.choice(pool)


def values_for(rng, typ, n):
    if typ == "Real":
        return [a_real(rng) for _ in range(n)]
    if typ == "Integer":
        return [an_int(rng) for _ in range(n)]
    if typ == "Boolean":
        return [rng.choice([0, 1, 1, 2, -1, an_int(rng)]) for _ in range(n)]
    return [a_text(rng) for _ in range(n)]


def set_input(rng, fmu):
    vr, typ = rng.choice(fmu.inputs)
    if typ == "Real" and rng.random() < 0.8:
        value = rng.uniform(-50.0, 120.0)
    else:
        value = values_for(rng, typ, 1)[0]
    return ("set", typ, [vr], [value])


def any_op(rng, fmu):
    k = rng.randrange(27)
    if k < 3:
        return set_input(rng, fmu)
    if k < 6:
        return ("doStep", "now", 0.0, rng.uniform(1e-6, 1.0) if rng.random() < 0.5
                else a_step(rng))
    if k == 6:
        return ("setupExperiment", rng.random() < 0.5, a_real(rng),
                a_real(rng) if rng.random() < 0.3 else 0.0, rng.random() < 0.5,
                a_real(rng) if rng.random() < 0.5 else rng.uniform(0.0, 10.0))
    if k == 7:
        return (rng.choice(["enterInitializationMode", "exitInitializationMode"]),)
    if k == 8:
        return (rng.choice(["terminate", "reset", "cancelStep"]),)
    if k == 9:
        cats = [rng.choice(CATEGORIES) if rng.random() < 0.8 else a_text(rng)
                for _ in range(rng.randint(0, 3))]
        return ("setDebugLogging", rng.random() < 0.7, cats)
    if k in (10, 11):
        typ = rng.choice(list(CTYPE))
        vrs = [a_vr(rng, fmu, typ) for _ in range(rng.randint(0, 4))]
        return ("set", typ, vrs, values_for(rng, typ, len(vrs)))
    if k in (12, 13):
        typ = rng.choice(list(CTYPE))
        return ("get", typ, [a_vr(rng, fmu, typ) for _ in range(rng.randint(0, 4))])
    if k == 14:
        return ("nullArrays", rng.choice(["GetReal", "SetReal", "GetInteger", "SetBoolean",
                                          "GetString", "SetString"]), rng.randint(0, 3))
    if k == 15:
        return ("doStep", rng.choice(["now", "random"]), a_real(rng), a_step(rng))
    if k in (16, 17):
        return ("getFMUstate", rng.randint(0, 5) if rng.random() < 0.2 else None)
    if k == 18:
        return ("setFMUstate", rng.randint(-1, 5))
    if k == 19:
        return ("freeFMUstate", rng.randint(0, 5))
    if k in (20, 21):
        return ("serialize", rng.randint(0, 5), rng.random() < 0.1)
    if k in (22, 23):
        return deserialize_op(rng)
    if k == 24:
        return ("derivatives", rng.choice(["dir", "in", "out"]),
                [a_vr(rng, fmu) for _ in range(rng.randint(0, 3))])
    if k == 25:
        return ("status", rng.choice(["", "Real", "Integer", "Boolean", "String"]),
                rng.choice([0, 1, 2, 3, -1, 4, 99, 2**31 - 1]))
    return ("nullComponent", rng.choice(["DoStep", "GetReal", "Reset", "FreeInstance",
                                         "SetFMUstate"]))


def deserialize_op(rng):
    how = rng.choice(["as is", "as is", "flip", "truncate", "extend", "garbage", "null"])
    junk = bytes(rng.getrandbits(8) for _ in range(rng.randint(0, 64)))
    return ("deserialize", rng.randint(0, 5), how, rng.randint(0, 1 << 30), junk.hex())


def legal_op(rng, fmu):
    k = rng.randrange(9)
    if k < 2:
        return set_input(rng, fmu)
    if k < 5:
        return ("doStep", "now", 0.0, rng.uniform(1e-6, 1.0) if rng.random() < 0.9
                else a_step(rng))
    if k == 5:
        vr, typ = rng.choice(fmu.outputs)
        return ("get", typ, [vr])
    if k == 6:
        return rng.choice([("getFMUstate", None), ("setFMUstate", rng.randint(0, 5))])
    if k == 7:
        return ("serialize", rng.randint(0, 5), False)
    return ("deserialize", rng.randint(0, 5), "as is", 0, "")


def generate(fmu, seed):
    """(instantiation, ops) of sequence `seed` of `fmu`: a pure function of its arguments."""
    rng = random.Random(f"{fmu.name}:{seed}")
    inst = {"logger": rng.random() < 0.9, "logging_on": rng.random() < 0.3, "bad": None}
    if rng.random() < 0.03:
        inst["bad"] = rng.choice(["guid", "fmu type", "name", "null guid", "callbacks"])
    kind = rng.randrange(4)
    if kind == 3:
        # Parameters first (often absurd), then initialization, reads of every output (also in
        # the error state a refused initialization leads to), steps and state traffic.
        ops = [("setupExperiment", False, 0.0, 0.0, False, 0.0)]
        for _ in range(rng.randint(1, 3)):
            vr, typ = rng.choice(fmu.parameters)
            ops.append(("set", typ, [vr], values_for(rng, typ, 1)))
        ops += [("enterInitializationMode",), ("exitInitializationMode",)]
        ops += [("get", typ, [vr]) for vr, typ in fmu.outputs]
        ops += [any_op(rng, fmu) if rng.random() < 0.2 else legal_op(rng, fmu)
                for _ in range(rng.randint(0, 30))]
    elif kind == 0:
        ops = [any_op(rng, fmu) for _ in range(rng.randint(0, 40))]
    elif kind == 1:
        prefix = [("setupExperiment", False, 0.0, 0.0, rng.random() < 0.5, 5.0),
                  ("enterInitializationMode",), ("exitInitializationMode",),
                  ("doStep", "now", 0.0, 0.25), ("getFMUstate", None),
                  ("doStep", "now", 0.0, 0.5)]
        ops = prefix + [any_op(rng, fmu) for _ in range(rng.randint(0, 30))]
    else:
        prefix = [("setupExperiment", False, 0.0, 0.0, False, 0.0),
                  ("enterInitializationMode",), ("exitInitializationMode",),
                  ("getFMUstate", None)]
        ops = prefix + [any_op(rng, fmu) if rng.random() < 0.1 else legal_op(rng, fmu)
                        for _ in range(rng.randint(0, 80))]
    return inst, ops


# ---------------------------------------------------------------- running one sequence


class Stats:
    def __init__(self):
        self.sequences = 0
        self.calls = 0
        self.statuses = [0] * 6
        self.errors_with_logger = 0
        self.errors_explained = 0
        self.corrupted_refused = 0
        self.known_fatals = 0

    def as_dict(self):
        return dict(vars(self))


class Driver:
    """Runs the operations of one sequence on one instance; keeps its FMU states and blobs."""

    def __init__(self, fmu, stats, with_logger, logging_on):
        self.fmu, self.a, self.stats = fmu, fmu.api, stats
        self.messages = []  # (status, message bytes)
        self.with_logger = with_logger

        def log(env, inst, status, category, message):
            self.messages.append((status, message or b""))

        self.callbacks = Callbacks()
        if with_logger:
            self._logger = LOGGER(log)  # kept alive as long as the instance
            self.callbacks.logger = self._logger
        self.logging_on = logging_on
        self.c = None
        self.states = []  # [c_void_p, time at which it was taken or None]
        self.blobs = []  # [bytes, time]
        self.valid_blobs = set()
        self.time = 0.0
        self.init_refused = False  # the last fmi2ExitInitializationMode returned fmi2Error

    def instantiate(self, bad=None):
        a = self.a
        name = None if bad == "name" else b"fuzz"
        guid = {"guid": b"{00000000-0000-0000-0000-000000000000}", "null guid": None}.get(
            bad, self.fmu.guid)
        # Every FMU offers both interfaces: the bad type is one that is neither.
        fmu_type = 2 if bad == "fmu type" else 1
        cb = None if bad == "callbacks" else ctypes.byref(self.callbacks)
        self.c = a.Instantiate(name, fmu_type, guid, self.fmu.resource_uri, cb, 0,
                               int(self.logging_on))
        return self.c

    def pick(self, seq, i):
        return seq[i % len(seq)] if seq else None

    def call(self, fn, *args):
        self.stats.calls += 1
        return fn(*args)

    def run(self, op):
        a, c, name = self.a, self.c, op[0]
        if name == "setupExperiment":
            _, tol_def, tol, start, stop_def, stop = op
            s = self.call(a.SetupExperiment, c, int(tol_def), tol, start, int(stop_def), stop)
            if s == OK:
                self.time = start
            return s
        if name in ("enterInitializationMode", "exitInitializationMode", "terminate",
                    "cancelStep"):
            s = self.call(getattr(a, name[0].upper() + name[1:]), c)
            if name == "exitInitializationMode":
                self.init_refused = s == ERROR
            return s
        if name == "reset":
            s = self.call(a.Reset, c)
            if s == OK:
                self.time = 0.0
            return s
        if name == "setDebugLogging":
            _, on, cats = op
            arr = (ctypes.c_char_p * len(cats))(*[x.encode() for x in cats])
            return self.call(a.SetDebugLogging, c, int(on), len(cats), arr)
        if name == "set":
            _, typ, vrs, values = op
            if typ == "String":
                values = [v.encode() for v in values]
            vr_arr = (ctypes.c_uint * len(vrs))(*vrs)
            val_arr = (CTYPE[typ] * len(vrs))(*values)
            return self.call(getattr(a, "Set" + typ), c, vr_arr, len(vrs), val_arr)
        if name == "get":
            _, typ, vrs = op
            vr_arr = (ctypes.c_uint * len(vrs))(*vrs)
            val_arr = (CTYPE[typ] * len(vrs))()
            s = self.call(getattr(a, "Get" + typ), c, vr_arr, len(vrs), val_arr)
            if s == OK and typ == "String":
                # The strings must be readable (valid until the next call, FMI 2.0).
                assert all(p is not None for p in val_arr), op
            return s
        if name == "nullArrays":
            _, which, n = op
            s = self.call(getattr(a, which), c, None, n, None)
            # NULL arrays with a count are refused (n > 0) or harmless (n = 0).
            assert n == 0 or s == ERROR, (op, s)
            return s
        if name == "doStep":
            _, when, t_rand, h = op
            t = self.time if when == "now" and self.time is not None else t_rand
            s = self.call(a.DoStep, c, t, h, 1)
            if s == OK:
                self.time = t + h
            return s
        if name == "getFMUstate":
            # None: a new state (*FMUstate = NULL); i: overwrite state i in place.
            existing = self.pick(self.states, op[1]) if op[1] is not None else None
            state = existing[0] if existing else ctypes.c_void_p()
            s = self.call(a.GetFMUstate, c, ctypes.byref(state))
            if s == OK:
                assert state.value is not None
                if existing:
                    existing[1] = self.time
                else:
                    self.states.append([state, self.time])
            return s
        if name == "setFMUstate":
            entry = self.pick(self.states, op[1]) if op[1] >= 0 else None
            state = entry[0] if entry else ctypes.c_void_p()
            s = self.call(a.SetFMUstate, c, state)
            if s == OK:
                self.time = entry[1]
            return s
        if name == "freeFMUstate":
            entry = self.pick(self.states, op[1])
            state = entry[0] if entry else ctypes.c_void_p()
            s = self.call(a.FreeFMUstate, c, ctypes.byref(state))
            if s == OK:
                assert state.value is None
                if entry:
                    self.states.remove(entry)
            return s
        if name == "serialize":
            _, i, short = op
            entry = self.pick(self.states, i)
            state = entry[0] if entry else ctypes.c_void_p()
            size = ctypes.c_size_t()
            s = self.call(a.SerializedFMUstateSize, c, state, ctypes.byref(size))
            if s != OK:
                return s
            n = size.value - 1 if short and size.value else size.value
            buf = ctypes.create_string_buffer(max(n, 1))
            s = self.call(a.SerializeFMUstate, c, state, buf, n)
            if short:
                assert s == ERROR, ("a buffer below the size was accepted", op)
            if s == OK:
                blob = buf.raw[:n]
                self.blobs.append([blob, entry[1]])
                self.valid_blobs.add(blob)
            return s
        if name == "deserialize":
            _, i, how, k, junk = op
            junk = bytes.fromhex(junk)
            entry = self.pick(self.blobs, i)
            blob, t_blob = entry if entry else (b"", None)
            if how == "null":
                s = self.call(a.DeSerializeFMUstate, c, None, len(junk) + 1,
                              ctypes.byref(ctypes.c_void_p()))
                assert s == ERROR, (op, s)
                return s
            if how == "flip" and blob:
                k %= len(blob)
                blob = blob[:k] + bytes([blob[k] ^ (1 + k % 255)]) + blob[k + 1:]
            elif how == "truncate" and blob:
                blob = blob[: k % len(blob)]
            elif how == "extend":
                blob = blob + (junk or b"\0")
            elif how == "garbage":
                blob = junk
            state = ctypes.c_void_p()
            s = self.call(a.DeSerializeFMUstate, c, blob, len(blob), ctypes.byref(state))
            if how != "as is" and blob not in self.valid_blobs:
                # A modified byte string is never taken for a state.
                assert s == ERROR, ("a modified serialized state was accepted", op)
                self.stats.corrupted_refused += 1
            if s == OK:
                self.states.append([state, t_blob if how == "as is" else None])
            return s
        if name == "derivatives":
            _, which, vrs = op
            n = len(vrs)
            vr_arr = (ctypes.c_uint * n)(*vrs)
            order = (ctypes.c_int * n)(*([1] * n))
            vals = (ctypes.c_double * n)()
            if which == "dir":
                return self.call(a.GetDirectionalDerivative, c, vr_arr, n, vr_arr, n, vals,
                                 vals)
            if which == "in":
                return self.call(a.SetRealInputDerivatives, c, vr_arr, n, order, vals)
            return self.call(a.GetRealOutputDerivatives, c, vr_arr, n, order, vals)
        if name == "status":
            _, typ, kind = op
            value = {"": INT, "Real": DBL, "Integer": INT, "Boolean": INT,
                     "String": ctypes.c_char_p}[typ]()
            return self.call(getattr(a, f"Get{typ}Status"), c, kind, ctypes.byref(value))
        if name == "nullComponent":
            which = op[1]
            # No instance, so no logger to tell: the status is all there is.
            if which == "FreeInstance":
                self.call(a.FreeInstance, None)
                return None
            args = {"DoStep": (0.0, 0.1, 1), "GetReal": (None, 0, None), "Reset": (),
                    "SetFMUstate": (None,)}[which]
            s = self.call(getattr(a, which), None, *args)
            assert s == ERROR, (op, s)
            return None
        raise AssertionError(op)

    def free_states(self):
        for state, _ in self.states:
            assert self.a.FreeFMUstate(self.c, ctypes.byref(state)) == OK
        self.states.clear()


def check_sequence(fmu, seed, stats):
    """Runs sequence `seed` of `fmu`; raises AssertionError (with the reason) on a violation."""
    inst, ops = generate(fmu, seed)
    d = Driver(fmu, stats, inst["logger"], inst["logging_on"])
    stats.sequences += 1
    a = fmu.api
    c = d.instantiate(inst["bad"])
    if inst["bad"]:
        assert not c, f"fmi2Instantiate accepted a bad call ({inst['bad']})"
        if inst["logger"] and inst["bad"] in ("guid", "fmu type", "null guid"):
            assert any(st == ERROR for st, _ in d.messages), "refusal not logged"
        return
    assert c, "fmi2Instantiate failed"
    in_error = False
    try:
        for op in ops:
            n_before = len(d.messages)
            status = d.run(op)
            if status is None:
                continue
            if status == FATAL:
                fatal = [m for st, m in d.messages[n_before:] if st == FATAL]
                if d.with_logger:
                    # A caught panic: its message must have reached the logger (not stderr).
                    assert fatal and b"internal error (panic): " in fatal[-1], (op, fatal)
                if any(fmu.name == n and op[:2] == call and d.init_refused
                       and (not d.with_logger or fatal[-1].startswith(m))
                       for n, call, m in KNOWN_FATALS):
                    stats.known_fatals += 1
                    return  # after fmi2Fatal only fmi2FreeInstance is allowed
            assert status in (OK, WARNING, DISCARD, ERROR), (op, STATUS_NAMES[status]
                                                             if 0 <= status < 6 else status)
            stats.statuses[status] += 1
            if status == ERROR and d.with_logger:
                stats.errors_with_logger += 1
                new = [m for st, m in d.messages[n_before:] if st >= ERROR]
                assert new and all(m.startswith(b"fmi2") for m in new), (op, new)
                stats.errors_explained += 1
            if in_error and op[0] in REFUSED_IN_ERROR:
                assert status == ERROR, ("accepted in the error state", op)
            if status == ERROR:
                in_error = True
            elif op[0] in ("reset", "setFMUstate") and status == OK:
                # reset leaves the error state; a restored state may be any state.
                in_error = False
        # Whatever happened, reset gives back a working instance.
        d.free_states()
        assert a.Reset(c) == OK
        assert a.SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) == OK
        assert a.EnterInitializationMode(c) == OK
        assert a.ExitInitializationMode(c) == OK
        assert a.DoStep(c, 0.0, 0.1, 1) == OK
        outs = [vr for vr, typ in fmu.outputs if typ == "Real"]
        vals = (ctypes.c_double * len(outs))()
        assert a.GetReal(c, (ctypes.c_uint * len(outs))(*outs), len(outs), vals) == OK
        assert all(math.isfinite(x) for x in vals), list(vals)
    finally:
        d.free_states()
        a.FreeInstance(c)


# ---------------------------------------------------------------- forked children


def run_in_child(body, stderr_path):
    """Forks a child that runs `body()` (a JSON-able result) with stderr sent to
    `stderr_path`; returns (pid, read end of the pipe the result comes through)."""
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # child
        code = 0
        try:
            os.close(r)
            err = open(stderr_path, "w")  # noqa: SIM115 - lives until os._exit
            os.dup2(err.fileno(), 2)
            # pytest's faulthandler writes to its own copy of the old stderr: point it at the
            # child's, so that a crash's Python traceback lands in the report.
            faulthandler.enable(file=err)
            data = json.dumps(body()).encode()
            view = memoryview(data)
            while view:
                view = view[os.write(w, view):]
        except BaseException:  # noqa: BLE001 - any exception is reported as a bad exit
            code = 3
        finally:
            os._exit(code)
    os.close(w)
    return pid, r


def run_children(jobs, timeout, workers=WORKERS):
    """Runs each job (a zero-argument function) in its own forked child, `workers` at a time.
    Returns, per job in order, (result or None, how the child ended, its stderr text)."""
    results = [None] * len(jobs)
    pending = list(range(len(jobs)))
    running = {}  # fd -> [index, pid, chunks, start, stderr path]
    tmp = tempfile.mkdtemp(prefix="fmu-fuzz-")
    while pending or running:
        while pending and len(running) < workers:
            i = pending.pop(0)
            path = os.path.join(tmp, f"{i}.err")
            pid, fd = run_in_child(jobs[i], path)
            running[fd] = [i, pid, [], time.monotonic(), path]
        ready, _, _ = select.select(list(running), [], [], 1.0)
        now = time.monotonic()
        for fd in list(running):
            i, pid, chunks, start, path = running[fd]
            done = False
            if fd in ready:
                data = os.read(fd, 1 << 16)
                if data:
                    chunks.append(data)
                else:
                    done = True
            if not done and now - start > timeout:
                os.kill(pid, signal.SIGKILL)
                done = "stalled"
            if not done:
                continue
            os.close(fd)
            _, status = os.waitpid(pid, 0)
            with open(path, errors="replace") as f:
                err = f.read()
            os.unlink(path)
            del running[fd]
            if done == "stalled":
                results[i] = (None, f"stalled (killed after {timeout:.0f} s)", err)
            elif os.WIFSIGNALED(status):
                results[i] = (None, f"killed by {signal.Signals(os.WTERMSIG(status)).name}",
                              err)
            elif os.WEXITSTATUS(status) != 0:
                results[i] = (None, f"exit status {os.WEXITSTATUS(status)}", err)
            else:
                try:
                    results[i] = (json.loads(b"".join(chunks)), "ok", err)
                except ValueError:
                    results[i] = (None, "exited without a complete report", err)
    os.rmdir(tmp)
    return results


def chunk_job(check, fmu, seeds):
    def body():
        stats = Stats()
        failures = []
        for seed in seeds:
            try:
                check(fmu, seed, stats)
            except Exception as e:  # noqa: BLE001 - an AssertionError, or a harness bug
                if len(failures) < 20:
                    failures.append({"seed": seed, "reason": repr(e)[:2000]})
        return {"stats": stats.as_dict(), "failures": failures}

    return body


def fuzz(fmu, seeds, check=check_sequence, chunk=CHUNK, chunk_timeout=CHUNK_TIMEOUT,
         single_timeout=SINGLE_TIMEOUT):
    """Runs `check(fmu, seed, stats)` for every seed in forked children; returns the summed
    stats, the assertion failures and the crashes (each with its exact seed)."""
    chunks = [seeds[i:i + chunk] for i in range(0, len(seeds), chunk)]
    total, failures, crashes = Stats().as_dict(), [], []

    def add(result, err):
        if "panicked" in err:
            failures.append({"seed": None, "reason": f"panic text on stderr: {err[:2000]}"})
        if result is not None:
            for k, v in result["stats"].items():
                total[k] = [x + y for x, y in zip(total[k], v)] if isinstance(v, list) \
                    else total[k] + v
            failures.extend(result["failures"])

    outcomes = run_children([chunk_job(check, fmu, c) for c in chunks], chunk_timeout)
    for seeds_of_chunk, (result, how, err) in zip(chunks, outcomes):
        if result is not None:
            add(result, err)
            continue
        # A crash: one sequence per child, to name exactly the sequences that crash (and to
        # run the others of the chunk, whose results died with it).
        singles = run_children([chunk_job(check, fmu, [s]) for s in seeds_of_chunk],
                               single_timeout)
        for r1, _, err1 in singles:
            add(r1, err1)
        found = [(s, how1, err1) for s, (r1, how1, err1) in zip(seeds_of_chunk, singles)
                 if r1 is None]
        if not found:
            crashes.append({"seeds": seeds_of_chunk, "how": how,
                            "note": "the chunk crashed, no single sequence did alone"})
        for s, how1, err1 in found:
            crashes.append({"seed": s, "how": how1, "stderr": err1[-2000:]})
    return total, failures, crashes


def describe_crash(fmu, crash):
    if "seed" not in crash:
        return repr(crash)
    inst, ops = generate(fmu, crash["seed"])
    lines = [f"{fmu.name} sequence {crash['seed']}: {crash['how']} "
             f"(replay: THERMOREG_FUZZ_REPLAY={fmu.name}:{crash['seed']})",
             f"  instantiate {inst}"] + [f"  {op!r}" for op in ops]
    if crash.get("stderr"):
        lines.append("  stderr: " + crash["stderr"])
    return "\n".join(lines)


@pytest.mark.parametrize("name", FMU_NAMES)
def test_random_call_sequences_never_crash(fmus, name):
    fmu = fmus[name]
    seeds = list(range(SEED_BASE, SEED_BASE + SEQUENCES_PER_FMU))
    t0 = time.monotonic()
    total, failures, crashes = fuzz(fmu, seeds)
    elapsed = time.monotonic() - t0
    print(f"\n{name}: {total['sequences']} sequences, {total['calls']} calls in "
          f"{elapsed:.1f} s; statuses {dict(zip(STATUS_NAMES, total['statuses']))}; "
          f"{total['errors_explained']}/{total['errors_with_logger']} errors with a logger "
          f"explained; {total['corrupted_refused']} modified states refused; "
          f"{total['known_fatals']} known fatals (KNOWN_FATALS)")
    assert not crashes, "\n\n".join(describe_crash(fmu, c) for c in crashes)
    assert not failures, "\n".join(f"{name} seed {f['seed']}: {f['reason']}" for f in failures)
    assert total["sequences"] == SEQUENCES_PER_FMU
    assert total["errors_explained"] == total["errors_with_logger"] > 0
    assert total["corrupted_refused"] > 0


def test_replay_one_sequence(fmus):
    """THERMOREG_FUZZ_REPLAY=FMU:seed runs that one sequence here, in the pytest process."""
    spec = os.environ.get("THERMOREG_FUZZ_REPLAY")
    if not spec:
        pytest.skip("set THERMOREG_FUZZ_REPLAY=FMU:seed to replay one fuzz sequence")
    name, seed = spec.split(":")
    check_sequence(fmus[name], int(seed), Stats())


def test_the_harness_names_exactly_the_crashing_sequences(fmus):
    """The crash path of the harness itself: sequences that segfault or abort in a chunk are
    found and named, the others are not, a stall is caught, panic text on a child's stderr is
    noticed, and the run goes on."""
    fmu = fmus["ThermalPlant"]

    def check(fmu_, seed, stats):
        stats.sequences += 1
        if seed == 7:
            ctypes.string_at(0)  # SIGSEGV
        if seed == 12:
            os.abort()
        if seed == 21:
            time.sleep(60)
        if seed == 15:
            os.write(2, b"thread 'main' panicked at src/lib.rs:1:1:\n")
        assert seed != 3, "an assertion failure is a failure, not a crash"

    total, failures, crashes = fuzz(fmu, list(range(25)), check=check, chunk=10,
                                    chunk_timeout=3.0, single_timeout=1.0)
    named = {c.get("seed"): c["how"] for c in crashes}
    assert set(named) == {7, 12, 21}, crashes
    assert "SIGSEGV" in named[7] and "SIGABRT" in named[12] and "stalled" in named[21]
    assert sorted(f["seed"] for f in failures if f["seed"] is not None) == [3]
    # Panic text on a child's stderr is a failure too (of the chunk that printed it).
    assert [f for f in failures if f["seed"] is None and "panic text" in f["reason"]], failures
    assert total["sequences"] == 22  # all but the three that crashed, counted once
    assert "sequence 7" in describe_crash(fmu, crashes[0])


# ---------------------------------------------------------------- serialized states


def prepared_state(fmu):
    """(driver, serialized state) of an instance a few steps in, with inputs set."""
    d = Driver(fmu, Stats(), True, False)
    assert d.instantiate()
    for op in [("setupExperiment", False, 0.0, 0.0, False, 0.0), ("enterInitializationMode",),
               ("exitInitializationMode",)]:
        assert d.run(op) == OK, (op, d.messages)
    for k in range(20):
        for vr, start in fmu.real_inputs:
            assert d.run(("set", "Real", [vr], [start + 0.01 * k * (1.0 + abs(start))])) == OK
        assert d.run(("doStep", "now", 0.0, 0.05)) == OK
    assert d.run(("getFMUstate", None)) == OK
    assert d.run(("serialize", 0, False)) == OK
    return d, d.blobs[0][0]


def outputs_after_steps(d, n=20):
    out = []
    for _ in range(n):
        assert d.run(("doStep", "now", 0.0, 0.05)) == OK
        for typ in ("Real", "Integer"):
            vrs = [vr for vr, t in d.fmu.outputs if t == typ]
            vals = (CTYPE[typ] * len(vrs))()
            assert getattr(d.a, "Get" + typ)(d.c, (ctypes.c_uint * len(vrs))(*vrs), len(vrs),
                                             vals) == OK
            out += [struct.pack("<d", x) if typ == "Real" else x for x in vals]
    return out


def corruptions(blob):
    """Every single-byte corruption (each position, each of the 255 other values), every
    truncation, and extensions by 1 to 64 bytes."""
    for k in range(len(blob)):
        for v in range(256):
            if v != blob[k]:
                yield "byte", k, blob[:k] + bytes([v]) + blob[k + 1:]
    for n in range(len(blob)):
        yield "truncation", n, blob[:n]
    rng = random.Random(1)
    for n in range(1, 65):
        yield "extension", n, blob + bytes(rng.getrandbits(8) for _ in range(n))
        yield "extension", n, blob + bytes(n)


def corruption_acceptance(fmu):
    """Per kind: (accepted, tried), and examples of accepted ones."""
    d, blob = prepared_state(fmu)
    tally, examples = {}, []
    a = d.a
    for kind, where, bad in corruptions(blob):
        state = ctypes.c_void_p()
        n_before = len(d.messages)
        s = a.DeSerializeFMUstate(d.c, bad, len(bad), ctypes.byref(state))
        acc, tried = tally.get(kind, (0, 0))
        tally[kind] = (acc + (s != ERROR), tried + 1)
        if s == OK:
            assert a.FreeFMUstate(d.c, ctypes.byref(state)) == OK
            if len(examples) < 5:
                examples.append((kind, where))
        elif s == ERROR:
            new = [m for st, m in d.messages[n_before:] if st >= ERROR]
            assert new and new[-1].startswith(b"fmi2DeSerializeFMUstate"), (kind, where, new)
        d.messages.clear()
    return d, blob, tally, examples


@pytest.mark.parametrize("name", FMU_NAMES)
def test_every_single_byte_corruption_of_a_state_is_refused(fmus, name):
    fmu = fmus[name]
    d, blob, tally, examples = corruption_acceptance(fmu)
    print(f"\n{name}: state of {len(blob)} bytes; accepted/tried: {tally}")
    assert all(acc == 0 for acc, _ in tally.values()), (tally, examples)
    assert tally["byte"][1] == 255 * len(blob)
    # The valid state still restores bit-identically: into a fresh instance, serialized again
    # to the same bytes, and the run continues as the original one does.
    d.free_states()
    d.a.FreeInstance(d.c)
    original, blob = prepared_state(fmu)
    expected = outputs_after_steps(original)
    fresh = Driver(fmu, Stats(), True, False)
    assert fresh.instantiate()
    fresh.blobs.append([blob, original.blobs[0][1]])
    assert fresh.run(("deserialize", 0, "as is", 0, "")) == OK, fresh.messages
    assert fresh.run(("serialize", 0, False)) == OK
    assert fresh.blobs[1][0] == blob
    assert fresh.run(("setFMUstate", 0)) == OK
    assert outputs_after_steps(fresh) == expected
    for x in (original, fresh):
        x.free_states()
        x.a.FreeInstance(x.c)


# ---------------------------------------------------------------- a forged state


def cbor_item_end(b, i):
    """End of the CBOR scalar (integer or float) that starts at b[i]."""
    major, info = b[i] >> 5, b[i] & 0x1F
    assert major in (0, 1, 7), hex(b[i])
    extra = {24: 1, 25: 2, 26: 4, 27: 8}.get(info, 0)
    return i + 1 + extra


def cbor_float(b, i):
    fmt = {0xF9: ">e", 0xFA: ">f", 0xFB: ">d"}[b[i]]
    return struct.unpack(fmt, b[i + 1: cbor_item_end(b, i)])[0]


def forge_r5(blob, occurrence, value):
    """`blob` with R5 set to `value` (as a CBOR f64) in the `occurrence`-th `r` array (0: the
    parameters, 1: the engine's copy) and the digest recomputed: not a corruption but a
    forgery, which only the checks after the digest can refuse. Returns (forged, old R5)."""
    guid_len = blob[12]
    at_len = 13 + guid_len
    header, body = blob[: at_len + 8], blob[at_len + 8: -32]
    key = b"\x61r\x8a"  # text "r", then an array of 10
    i = -1
    for _ in range(occurrence + 1):
        i = body.index(key, i + 1)
    j = i + len(key)
    for _ in range(4):  # R1..R4
        j = cbor_item_end(body, j)
    old = cbor_float(body, j)
    body = body[:j] + b"\xfb" + struct.pack(">d", value) + body[cbor_item_end(body, j):]
    header = header[:at_len] + struct.pack("<Q", len(body))
    signed = header + body
    return signed + hashlib.sha256(signed).digest(), old


@pytest.mark.parametrize("occurrence,needle", [(0, b"R5"), (1, b"engine: ")])
def test_a_forged_regulator_state_with_r5_nan_is_refused(fmus, occurrence, needle):
    # A corrupted state once gave a regulator with R5 = NaN whose calls returned
    # OK with V_out = NaN. The digest stops corruption; a forged digest meets the validation
    # of the restored state (the parameters' rules), so no call computes with R5 = NaN.
    fmu = fmus["SpikingRegulator"]
    d, blob = prepared_state(fmu)
    forged, r5 = forge_r5(blob, occurrence, NAN)
    assert r5 == 1e3  # Table I: the edit found R5
    state = ctypes.c_void_p()
    s = d.a.DeSerializeFMUstate(d.c, forged, len(forged), ctypes.byref(state))
    assert s == ERROR
    msg = [m for st, m in d.messages if st == ERROR][-1]
    assert msg.startswith(b"fmi2DeSerializeFMUstate: restored FMU state refused") \
        and needle in msg and b"NaN" in msg, msg
    # The same edit with a valid R5 is accepted: it is the value that is refused.
    forged, _ = forge_r5(blob, occurrence, 2 * r5)
    assert d.a.DeSerializeFMUstate(d.c, forged, len(forged), ctypes.byref(state)) == OK, \
        d.messages[-1:]
    assert d.a.FreeFMUstate(d.c, ctypes.byref(state)) == OK
    d.free_states()
    d.a.FreeInstance(d.c)
