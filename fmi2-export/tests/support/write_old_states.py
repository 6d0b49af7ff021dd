"""Writes the fixtures of the FMUs' `old_states` tests: FMU states serialized by a build of
the FMUs (fmi2SerializeFMUstate, the layout of fmi2-export/src/state.rs) and what that build
reported after restoring them, so that today's code can be checked to read them back and to
continue exactly as that build did.

Run it with the FMUs of the build whose states are to be kept readable (not today's: the
point is that the bytes come from another build), e.g. those of commit 3997542, the last
before the outputs T, T_amb and V_out became fields of the models:

    git archive 3997542 | tar -x -C /tmp/old-fmus
    (cd /tmp/old-fmus && cargo run --release -p fmu-build -- --platform linux64)
    .venv/bin/python fmi2-export/tests/support/write_old_states.py \
        /tmp/old-fmus/target/fmu 3997542

For every case it writes `fmus/<crate>/tests/fixtures/<case>.state` (the serialized bytes)
and `<case>.txt`: the values of every variable right after fmi2SetFMUstate of those bytes
(deserialized by the same build, into an instance in another state), then each action that
follows and the values of every variable after it. Reals are written as their bits (hex),
then, for the reader only, as a decimal. Format, one item a line (`#` starts a comment line):

    values                 every variable follows, `name type value`:
    T r 403e000000000000 30.0      Real: bits, decimal
    mode i 1                       Integer
    feedforward b 1                Boolean
    table s 0:20; 100:30           String: the rest of the line
    set_real NAME BITS     fmi2SetReal
    step T H               fmi2DoStep(T, H), both as bits
    exit_init              fmi2ExitInitializationMode
"""

import os
import shutil
import struct
import sys
import tempfile

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", ".."))


def bits(x):
    return struct.unpack("<Q", struct.pack("<d", x))[0]


class Case:
    """`before`: the actions up to the saved state; `after`: those replayed after it.
    Actions: ("set_real" | "set_integer" | "set_boolean" | "set_string", name, value),
    ("init", start) (setup, enter and exit initialization mode), ("setup", start),
    ("enter_init",), ("exit_init",), ("steps", n, h), ("step", h)."""

    def __init__(self, name, comment, before, after, check=None):
        self.name, self.comment, self.before, self.after = name, comment, before, after
        self.check = check


CASES = [
    (
        "ThermalPlant",
        "thermal-plant",
        [
            Case(
                "stepped",
                "ThermalPlant (eq. 1) with T_start = 30, alpha = 0.5, V_out = 1.5, "
                "T_amb = 20, five steps of 0.1 s, saved at t = 0.5",
                [
                    ("set_real", "T_start", 30.0),
                    ("set_real", "alpha", 0.5),
                    ("init", 0.0),
                    ("set_real", "V_out", 1.5),
                    ("set_real", "T_amb", 20.0),
                    ("steps", 5, 0.1),
                ],
                [("step", 0.1), ("set_real", "V_out", -0.75), ("step", 0.25)],
            ),
            Case(
                "initialization_mode",
                "ThermalPlant saved in initialization mode with T_start = 33 (the state T is "
                "not there yet: T reads T_start)",
                [
                    ("setup", 0.0),
                    ("enter_init",),
                    ("set_real", "T_start", 33.0),
                    ("set_real", "gain", 3.0),
                    ("set_real", "V_out", 0.5),
                ],
                [("exit_init",), ("step", 0.5), ("step", 0.5)],
            ),
        ],
    ),
    (
        "AmbientProfile",
        "ambient-profile",
        [
            Case(
                "ramp",
                "AmbientProfile in ramp mode (the paper's ramp, section V: 0 to 80 degC over "
                "0..800 s), three steps of 50 s, saved at t = 150",
                [
                    ("set_integer", "mode", 1),
                    ("set_real", "T_start", 0.0),
                    ("set_real", "T_end", 80.0),
                    ("set_real", "t_start", 0.0),
                    ("set_real", "t_end", 800.0),
                    ("init", 0.0),
                    ("steps", 3, 50.0),
                ],
                [("step", 50.0), ("step", 700.0)],
            ),
            Case(
                "table",
                "AmbientProfile in table mode through 0:20; 100:30; 200:25, three steps of "
                "40 s, saved at t = 120",
                [
                    ("set_integer", "mode", 3),
                    ("set_string", "table", "0:20; 100:30; 200:25"),
                    ("init", 0.0),
                    ("steps", 3, 40.0),
                ],
                [("step", 40.0), ("step", 100.0)],
            ),
        ],
    ),
    (
        "SpikingRegulator",
        "spiking-regulator",
        [
            Case(
                "model_b_mid_run",
                "SpikingRegulator, model B with feedforward, T_core = 38, T_amb = 20, twenty "
                "steps of 0.05 s (every neuron has fired), saved at t = 1",
                [
                    ("set_integer", "model", 1),
                    ("set_boolean", "feedforward", True),
                    ("setup", 0.0),
                    ("enter_init",),
                    ("set_real", "T_core", 38.0),
                    ("set_real", "T_amb", 20.0),
                    ("exit_init",),
                    ("steps", 20, 0.05),
                ],
                [("step", 0.05), ("set_real", "T_core", 36.5), ("step", 0.2)],
                check=lambda v: all(v["spikes%d" % k] > 0 for k in range(1, 5)),
            ),
            Case(
                "initialization_mode",
                "SpikingRegulator, model B, saved in initialization mode with K = 2, "
                "T_core = 37, T_amb = 22",
                [
                    ("setup", 0.0),
                    ("enter_init",),
                    ("set_integer", "model", 1),
                    ("set_real", "K", 2.0),
                    ("set_real", "T_core", 37.0),
                    ("set_real", "T_amb", 22.0),
                ],
                [("exit_init",), ("step", 0.1), ("step", 0.1)],
            ),
        ],
    ),
]


class Run:
    def __init__(self, fmu, md, unzipdir, name):
        self.md = md
        self.vars = {v.name: v for v in md.modelVariables}
        self.fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.fmu.instantiate()
        self.t = 0.0
        self.log = []

    def vr(self, name):
        return self.vars[name].valueReference

    def act(self, a, record):
        f = self.fmu
        kind = a[0]
        if kind == "set_real":
            f.setReal([self.vr(a[1])], [a[2]])
            if record:
                self.log.append("set_real %s %016x" % (a[1], bits(a[2])))
        elif kind == "set_integer":
            f.setInteger([self.vr(a[1])], [a[2]])
        elif kind == "set_boolean":
            f.setBoolean([self.vr(a[1])], [a[2]])
        elif kind == "set_string":
            f.setString([self.vr(a[1])], [a[2]])
        elif kind == "setup":
            f.setupExperiment(startTime=a[1])
            self.t = a[1]
        elif kind == "enter_init":
            f.enterInitializationMode()
        elif kind == "exit_init":
            f.exitInitializationMode()
            if record:
                self.log.append("exit_init")
        elif kind == "init":
            self.act(("setup", a[1]), record)
            f.enterInitializationMode()
            f.exitInitializationMode()
        elif kind == "steps":
            for _ in range(a[1]):
                self.act(("step", a[2]), record)
        elif kind == "step":
            h = a[1]
            f.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
            if record:
                self.log.append("step %016x %016x" % (bits(self.t), bits(h)))
            self.t += h
        else:
            raise ValueError(kind)
        if record and kind not in ("set_real", "exit_init", "step", "steps"):
            raise ValueError("action %s is not replayed by the test" % kind)

    def values(self):
        """Every variable, one at a time, as the test reads them."""
        f = self.fmu
        out = {}
        lines = ["values"]
        for v in self.md.modelVariables:
            vr = [v.valueReference]
            if v.type == "Real":
                x = f.getReal(vr)[0]
                out[v.name] = x
                lines.append("%s r %016x %r" % (v.name, bits(x), x))
            elif v.type in ("Integer", "Enumeration"):
                x = f.getInteger(vr)[0]
                out[v.name] = x
                lines.append("%s i %d" % (v.name, x))
            elif v.type == "Boolean":
                x = f.getBoolean(vr)[0]
                out[v.name] = x
                lines.append("%s b %d" % (v.name, 1 if x else 0))
            elif v.type == "String":
                x = f.getString(vr)[0].decode("utf-8")
                if "\n" in x:
                    raise ValueError("a String value with a newline")
                out[v.name] = x
                lines.append("%s s %s" % (v.name, x))
            else:
                raise ValueError(v.type)
        self.log.extend(lines)
        return out


def write_case(fmu_path, commit, crate, case):
    md = read_model_description(fmu_path)
    unzipdir = extract(fmu_path)
    try:
        # The state as the build saved it.
        a = Run(fmu_path, md, unzipdir, "saver")
        for act in case.before:
            a.act(act, record=False)
        state = a.fmu.getFMUstate()
        data = a.fmu.serializeFMUstate(state)
        a.fmu.freeFMUstate(state)
        # Restored by the same build into an instance in another state (initialized at 0 with
        # the start values), then the actions after it, each followed by every value.
        b = Run(fmu_path, md, unzipdir, "restorer")
        b.act(("init", 0.0), record=False)
        restored = b.fmu.deSerializeFMUstate(data)
        b.fmu.setFMUstate(restored)
        b.fmu.freeFMUstate(restored)
        b.t = a.t
        first = b.values()
        if case.check is not None and not case.check(first):
            raise SystemExit("%s/%s: the saved state misses what it is for" % (crate, case.name))
        for act in case.after:
            b.act(act, record=True)
            if act[0] != "set_real":
                b.values()
        for run in (a, b):
            run.fmu.freeInstance()
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)
    out = os.path.join(ROOT, "fmus", crate, "tests", "fixtures")
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, case.name + ".state"), "wb") as f:
        f.write(data)
    header = [
        "# " + case.comment + ".",
        "# State %s.state: %d bytes serialized by %s.fmu of commit %s (GUID %s)."
        % (case.name, len(data), md.modelName, commit, md.guid),
        "# Written by fmi2-export/tests/support/write_old_states.py (its docstring gives the "
        "format): what that build reported after restoring the state.",
    ]
    with open(os.path.join(out, case.name + ".txt"), "w") as f:
        f.write("\n".join(header + b.log) + "\n")
    print("%s/%s: %d bytes, %d lines" % (crate, case.name, len(data), len(b.log)))


def main():
    if len(sys.argv) != 3:
        raise SystemExit("usage: write_old_states.py DIR_OF_FMUS COMMIT")
    fmus, commit = sys.argv[1], sys.argv[2]
    for model, crate, cases in CASES:
        path = os.path.join(fmus, model + ".fmu")
        if not os.path.isfile(path):
            raise SystemExit("%s: no such FMU" % path)
        for case in cases:
            write_case(path, commit, crate, case)


if __name__ == "__main__":
    main()
