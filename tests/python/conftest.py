"""Shared fixtures of the Python suite: where the FMUs are, their unzipped folders and model
descriptions, and FMU2Slave instances with a logger that records every message.

The FMUs come from `cargo run --release -p fmu-build`. `THERMOREG_FMU_DIR` names the folder
of the .fmu files (tests/run_all.sh sets it); without it the suite looks in `fmu/` under the
target directory that `cargo metadata` reports. Missing FMUs fail the suite with a message
saying how to build them: a test run that silently skips the FMUs would prove nothing.
"""

import ctypes
import json
import os
import pathlib
import subprocess
import zipfile

import fmpy
import fmpy.fmi2 as fmi2
import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]

FMU_NAMES = ("SpikingRegulator", "ThermalPlant", "AmbientProfile", "PeltierPlant")

#: The functions of fmi2Functions.h that a Co-Simulation FMU exports (FMI 2.0.4 section 2.1
#: "common functions" and 4.2 "Co-Simulation"): what `nm -D` must show.
FMI2_CS_FUNCTIONS = frozenset(
    """
    fmi2GetTypesPlatform fmi2GetVersion fmi2SetDebugLogging fmi2Instantiate fmi2FreeInstance
    fmi2SetupExperiment fmi2EnterInitializationMode fmi2ExitInitializationMode fmi2Terminate
    fmi2Reset fmi2GetReal fmi2GetInteger fmi2GetBoolean fmi2GetString fmi2SetReal
    fmi2SetInteger fmi2SetBoolean fmi2SetString fmi2GetFMUstate fmi2SetFMUstate
    fmi2FreeFMUstate fmi2SerializedFMUstateSize fmi2SerializeFMUstate fmi2DeSerializeFMUstate
    fmi2GetDirectionalDerivative fmi2SetRealInputDerivatives fmi2GetRealOutputDerivatives
    fmi2DoStep fmi2CancelStep fmi2GetStatus fmi2GetRealStatus fmi2GetIntegerStatus
    fmi2GetBooleanStatus fmi2GetStringStatus
    """.split()
)

#: The functions only a Model Exchange FMU has: a CS-only FMU must not export them.
FMI2_ME_ONLY_FUNCTIONS = frozenset(
    """
    fmi2EnterEventMode fmi2NewDiscreteStates fmi2EnterContinuousTimeMode
    fmi2CompletedIntegratorStep fmi2SetTime fmi2SetContinuousStates fmi2GetDerivatives
    fmi2GetEventIndicators fmi2GetContinuousStates fmi2GetNominalsOfContinuousStates
    """.split()
)

FMI2_STATUS = {"OK": 0, "Warning": 1, "Discard": 2, "Error": 3, "Fatal": 4, "Pending": 5}


def _cargo_target_dir():
    try:
        out = subprocess.run(
            ["cargo", "metadata", "--format-version", "1", "--no-deps"],
            cwd=REPO,
            capture_output=True,
            text=True,
            check=True,
        ).stdout
    except (OSError, subprocess.CalledProcessError) as e:
        return None, f"`cargo metadata` failed: {e}"
    return pathlib.Path(json.loads(out)["target_directory"]), None


@pytest.fixture(scope="session")
def fmu_dir():
    """The folder holding SpikingRegulator.fmu, ThermalPlant.fmu and AmbientProfile.fmu."""
    env = os.environ.get("THERMOREG_FMU_DIR")
    if env:
        d, how = pathlib.Path(env), f"THERMOREG_FMU_DIR={env}"
    else:
        target, err = _cargo_target_dir()
        if target is None:
            pytest.fail(f"THERMOREG_FMU_DIR is not set and {err}", pytrace=False)
        d, how = target / "fmu", f"`cargo metadata` target directory ({target})/fmu"
    missing = [n for n in FMU_NAMES if not (d / f"{n}.fmu").is_file()]
    if missing:
        pytest.fail(
            f"FMUs {missing} not found in {d} (from {how}). Build them with "
            "`cargo run --release -p fmu-build` (or set THERMOREG_FMU_DIR to the folder of "
            "the .fmu files); tests/run_all.sh does both.",
            pytrace=False,
        )
    return d


@pytest.fixture(scope="session")
def thermoreg_bin():
    """The release `thermoreg` binary: THERMOREG_BIN (tests/run_all.sh sets it), else
    release/thermoreg under `cargo metadata`'s target directory. Missing: the suite fails."""
    env = os.environ.get("THERMOREG_BIN")
    if env:
        path, how = pathlib.Path(env), f"THERMOREG_BIN={env}"
    else:
        target, err = _cargo_target_dir()
        if target is None:
            pytest.fail(f"THERMOREG_BIN is not set and {err}", pytrace=False)
        path, how = target / "release" / "thermoreg", "`cargo metadata` target directory"
    if not (path.is_file() and os.access(path, os.X_OK)):
        pytest.fail(
            f"thermoreg binary {path} (from {how}) not found: build it with "
            "`cargo build --release` or set THERMOREG_BIN; tests/run_all.sh does both.",
            pytrace=False,
        )
    return path


@pytest.fixture(scope="session")
def fmu_paths(fmu_dir):
    return {n: fmu_dir / f"{n}.fmu" for n in FMU_NAMES}


@pytest.fixture(scope="session")
def unzipped(fmu_paths, tmp_path_factory):
    """name -> folder the FMU was extracted to (once per session)."""
    dirs = {}
    for name, path in fmu_paths.items():
        d = tmp_path_factory.mktemp(f"unzip-{name}")
        with zipfile.ZipFile(path) as z:
            z.extractall(d)
        dirs[name] = d
    return dirs


@pytest.fixture(scope="session")
def model_descriptions(fmu_paths):
    return {n: fmpy.read_model_description(str(p)) for n, p in fmu_paths.items()}


@pytest.fixture(scope="session")
def shared_objects(unzipped, model_descriptions):
    """name -> path of binaries/linux64/<modelIdentifier>.so inside the extracted FMU."""
    out = {}
    for name, d in unzipped.items():
        ident = model_descriptions[name].coSimulation.modelIdentifier
        out[name] = d / "binaries" / "linux64" / f"{ident}.so"
    return out


class Slave:
    """An fmpy FMU2Slave plus everything a test wants next to it: value references by name,
    the log messages the FMU sent (formatted through fmpy's native printf proxy, as a host
    would show them), and teardown that frees the instance exactly once."""

    def __init__(self, name, unzip_dir, md, instance_name=None, guid=None, logging_on=False,
                 record_calls=False):
        self.name = name
        self.md = md
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.messages = []  # (instanceName, status, category, message)
        self.called = set()  # names of the FMI functions fmpy called (record_calls=True)
        self.freed = False
        self.fmu = fmi2.FMU2Slave(
            guid=md.guid if guid is None else guid,
            unzipDirectory=str(unzip_dir),
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=instance_name or name,
            # fmpy logs "fmi2Xxx(arguments) -> status" after every call it makes.
            fmiCallLogger=(lambda msg: self.called.add(msg.split("(", 1)[0]))
            if record_calls else None,
        )

        def log(env, inst, status, category, message):
            self.messages.append(
                (
                    (inst or b"").decode(errors="replace"),
                    status,
                    (category or b"").decode(errors="replace"),
                    (message or b"").decode(errors="replace"),
                )
            )

        # The references keep the callback and the struct alive as long as the instance.
        self._logger = fmi2.fmi2CallbackLoggerTYPE(log)
        self.callbacks = fmi2.fmi2CallbackFunctions()
        self.callbacks.logger = self._logger
        self.callbacks.allocateMemory = fmi2.fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        self.callbacks.freeMemory = fmi2.fmi2CallbackFreeMemoryTYPE(fmpy.free)
        # fmpy's native proxy formats the printf-style message before Python sees it.
        from fmpy.logging import addLoggerProxy

        addLoggerProxy(ctypes.byref(self.callbacks))
        self.logging_on = logging_on

    def instantiate(self):
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=self.logging_on)
        return self

    def init(self, start_time=0.0, stop_time=None, **start):
        """setupExperiment, start values by name (Real/Integer/Boolean by the declared type),
        enter/exit initialization mode."""
        self.fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
        self.fmu.enterInitializationMode()
        self.set(**start)
        self.fmu.exitInitializationMode()
        return self

    def set(self, **values):
        for k, x in values.items():
            v = self.var(k)
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [float(x)])
            elif v.type == "Integer":
                self.fmu.setInteger([v.valueReference], [int(x)])
            elif v.type == "Boolean":
                self.fmu.setBoolean([v.valueReference], [bool(x)])
            else:
                self.fmu.setString([v.valueReference], [x])

    def var(self, name):
        for v in self.md.modelVariables:
            if v.name == name:
                return v
        raise KeyError(name)

    def get(self, *names):
        """Values by name, each read with the getter of its type."""
        out = []
        for n in names:
            v = self.var(n)
            getter = {
                "Real": self.fmu.getReal,
                "Integer": self.fmu.getInteger,
                "Boolean": self.fmu.getBoolean,
                "String": self.fmu.getString,
            }[v.type]
            out.append(getter([v.valueReference])[0])
        return out

    def outputs(self):
        """Every output by name, in model-description order."""
        names = [v.name for v in self.md.modelVariables if v.causality == "output"]
        return dict(zip(names, self.get(*names)))

    def errors(self):
        return [m for m in self.messages if m[1] >= FMI2_STATUS["Error"]]

    def free(self):
        if not self.freed:
            self.freed = True
            self.fmu.freeInstance()


@pytest.fixture
def make_slave(unzipped, model_descriptions):
    """Factory: make_slave(name, **kw) -> instantiated Slave; freed at teardown."""
    made = []

    def make(name, instantiate=True, **kw):
        s = Slave(name, unzipped[name], model_descriptions[name], **kw)
        made.append(s)
        if instantiate:
            s.instantiate()
        return s

    yield make
    for s in made:
        if s.fmu.component is not None:
            s.free()
