"""The FMUs' C symbols against the official FMI 2.0 headers in fmpy's c-code/ folder:

- tests/c/load_fmu.c dlopen()s each FMU's shared object, resolves every function into the
  header's fmi2XxxTYPE* pointers (so gcc -Wall -Werror checks each call against the official
  signatures), instantiates, initializes, steps 1 s and prints outputs; the outputs must equal
  those fmpy's simulate_fmu gets for the same start values and communication points;
- tests/c/link_check.c takes the address of every function declared by fmi2Functions.h and is
  linked against the .so: the linker resolves each header name against the exported symbols;
- tests/c/signature_check.c asserts at compile time that every type of the Rust `fmi2` crate
  (tests/c/fmi2_rust.h, generated from it by cbindgen; fmi2/tests/c_header.rs keeps it up to
  date) is the official type, so with export_fmu!'s Rust-side assertions a wrong parameter
  type of an exported function is a compile error.
"""

import os
import pathlib
import shutil
import struct
import subprocess

import fmpy
import pytest

from conftest import FMU_NAMES, REPO

C_DIR = REPO / "tests" / "c"
FMPY_C_CODE = pathlib.Path(os.path.dirname(fmpy.__file__)) / "c-code"
CFLAGS = ["-std=c99", "-O2", "-Wall", "-Wextra", "-pedantic", "-Werror", f"-I{FMPY_C_CODE}"]


@pytest.fixture(scope="session")
def gcc():
    cc = shutil.which("gcc")
    if cc is None:
        pytest.fail("gcc is needed to compile tests/c against fmpy's FMI 2.0 headers",
                    pytrace=False)
    assert (FMPY_C_CODE / "fmi2Functions.h").is_file(), FMPY_C_CODE
    return cc


def compile_c(gcc, sources, out, extra=()):
    r = subprocess.run([gcc, *CFLAGS, *map(str, sources), "-o", str(out), *extra],
                       capture_output=True, text=True)
    return r


@pytest.fixture(scope="session")
def load_fmu(gcc, tmp_path_factory):
    exe = tmp_path_factory.mktemp("c") / "load_fmu"
    r = compile_c(gcc, [C_DIR / "load_fmu.c"], exe, ["-ldl"])
    assert r.returncode == 0, r.stderr
    return exe


# name -> start values; the outputs printed are all Real and Integer outputs.
RUNS = {
    "regA": ("SpikingRegulator", {"T_core": 42.0, "T_amb": 30.0, "feedforward": True, "model": 0,
                                  "K": 0.9}),
    "regB": ("SpikingRegulator", {"T_core": 38.0, "T_amb": 30.0, "feedforward": False,
                                  "model": 1}),
    "plant": ("ThermalPlant", {"V_out": 0.7, "T_amb": 30.0, "T_start": 38.0}),
    "ambient": ("AmbientProfile", {"mode": 1, "T_start": 0.0, "T_end": 80.0, "t_end": 800.0}),
}

STOP, STEP = 1.0, 1e-3


def c_arg(var, value):
    kind = {"Real": "r", "Integer": "i", "Boolean": "b"}[var.type]
    if var.type == "Boolean":
        value = int(bool(value))
    return f"{kind}:{var.valueReference}={value!r}"


@pytest.mark.parametrize("run", RUNS)
def test_c_loader_steps_each_fmu_like_fmpy(load_fmu, shared_objects, model_descriptions,
                                            fmu_paths, run):
    name, start = RUNS[run]
    md = model_descriptions[name]
    by_name = {v.name: v for v in md.modelVariables}
    outputs = [v for v in md.modelVariables
               if v.causality == "output" and v.type in ("Real", "Integer")]
    args = [str(load_fmu), str(shared_objects[name]), md.guid, repr(STOP), repr(STEP)]
    args += [c_arg(by_name[k], x) for k, x in start.items()]
    args += ["--"] + [f"{v.type[0].lower()}:{v.valueReference}" for v in outputs]
    r = subprocess.run(args, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
    lines = r.stdout.splitlines()
    assert lines[:3] == ["platform default", "version 2.0", "resolved 34"]
    printed = {}
    for line in lines[3:-1]:
        kind, vr, text = line.split()
        printed[(kind, int(vr))] = float(text) if kind == "r" else int(text)
    assert lines[-1] == "time 1"

    res = fmpy.simulate_fmu(str(fmu_paths[name]), start_time=0.0, stop_time=STOP,
                            output_interval=STEP, start_values=start)
    last = res[-1]
    assert last["time"] == STOP
    # Same binary, same calls (start values, communication points start + n h, step = next -
    # current), so the same floating-point operations: the values agree to the bit (%.17g
    # prints a double exactly enough to read it back).
    for v in outputs:
        got = printed[(v.type[0].lower(), v.valueReference)]
        want = last[v.name]
        if v.type == "Real":
            assert struct.pack("<d", got) == struct.pack("<d", float(want)), (v.name, got, want)
        else:
            assert got == int(want), v.name
    # The run did something: the outputs left their initial values.
    first = res[0]
    assert any(first[v.name] != last[v.name] for v in outputs)


@pytest.mark.parametrize("name", FMU_NAMES)
def test_header_prototypes_link_against_the_shared_object(gcc, shared_objects, tmp_path, name):
    so = shared_objects[name]
    exe = tmp_path / "link_check"
    r = compile_c(gcc, [C_DIR / "link_check.c"], exe,
                  [str(so), f"-Wl,-rpath,{so.parent}", "-Wl,--no-undefined"])
    assert r.returncode == 0, r.stderr
    run = subprocess.run([str(exe)], capture_output=True, text=True, timeout=30)
    assert run.returncode == 0, run.stdout + run.stderr
    assert run.stdout.splitlines() == ["linked 34", "version 2.0", "platform default"]


def test_rust_declarations_are_the_official_types(gcc, tmp_path):
    r = subprocess.run([gcc, *CFLAGS, "-std=c11", "-c", str(C_DIR / "signature_check.c"),
                        "-o", str(tmp_path / "signature_check.o")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_signature_check_fails_on_a_wrong_parameter_type(gcc, tmp_path):
    # The check can fail: the generated header with one parameter of fmi2DoStepTYPE changed
    # from fmi2Real to fmi2Integer no longer compiles, and the message names the type.
    header = (C_DIR / "fmi2_rust.h").read_text()
    wrong = header.replace("rs_fmi2Real communicationStepSize",
                           "rs_fmi2Integer communicationStepSize")
    assert wrong != header
    (tmp_path / "fmi2_rust.h").write_text(wrong)
    shutil.copy(C_DIR / "signature_check.c", tmp_path / "signature_check.c")
    r = subprocess.run([gcc, *CFLAGS, "-std=c11", "-c", str(tmp_path / "signature_check.c"),
                        "-o", str(tmp_path / "signature_check.o")],
                       capture_output=True, text=True)
    assert r.returncode != 0
    assert "fmi2DoStepTYPE differs from the official header" in r.stderr, r.stderr


def test_link_check_fails_against_a_library_without_the_functions(gcc, tmp_path):
    # The link check can fail: against a shared object that exports only some of the
    # functions the linker reports the missing ones.
    stub_c = tmp_path / "stub.c"
    stub_c.write_text('const char* fmi2GetVersion(void) { return "2.0"; }\n')
    stub = tmp_path / "libstub.so"
    r = subprocess.run([gcc, "-shared", "-fPIC", str(stub_c), "-o", str(stub)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    r = compile_c(gcc, [C_DIR / "link_check.c"], tmp_path / "exe", [str(stub)])
    assert r.returncode != 0
    assert "undefined reference to `fmi2DoStep'" in r.stderr
