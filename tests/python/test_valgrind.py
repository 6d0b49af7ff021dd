"""Memcheck over the C test harness: tests/c/load_fmu.c (built with gcc against the official
FMI 2.0 headers, as in test_fmu_c_headers.py) runs 1,000 instance lives of each FMU's linux64
.so in one process under valgrind: instantiate, set up, start values, initialize, 100 steps of
1 ms, get/serialize/deserialize/set/free the FMU state, read every output, terminate, free.

Asserted: no memcheck error (invalid read or write, use of uninitialised memory, bad free:
`--error-exitcode`), nothing definitely, indirectly or possibly lost (each counted as an error
by `--errors-for-leak-kinds`, and read back from the leak summary), and every cycle reads the
same outputs (load_fmu checks that itself).

Accepted: "still reachable" blocks, memory a live pointer still reaches at exit. What is found
is one block of 104 bytes per FMU, of 120,000 to 400,000 allocations: glibc's dynamic TLS
block for the .so's thread-locals, allocated by ld.so (`allocate_dtv_entry`) at the library's
first thread-local access and kept by the loader; no FMU allocation is left. Such blocks are
not a leak as long as they do not grow with the number of instances, which is checked: the
same bytes after 1 cycle as after 1,000.

Run time: valgrind runs the code ~30 times slower; 1,000 cycles of 100 steps take 4 to 10 s
per FMU here (about 30 s for the file). The test skips with a message where valgrind is
missing (`bash .ci/install_cross.sh` installs it).
"""

import re
import shutil
import subprocess

import pytest

from conftest import FMU_NAMES
from test_fmu_c_headers import C_DIR, CFLAGS
from test_win64 import WIN_RUNS, loader_args, parse_outputs

CYCLES = 1000
STOP, STEP = 0.1, 1e-3

#: One run per FMU: the start values of the C test's (and the win64 test's) runs.
VALGRIND_RUNS = {"SpikingRegulator": "regA", "ThermalPlant": "plant",
                 "AmbientProfile": "ambient", "PeltierPlant": "peltier"}


@pytest.fixture(scope="session")
def valgrind():
    path = shutil.which("valgrind")
    if path is None:
        pytest.skip("valgrind not found: the memcheck test needs Debian's valgrind; "
                    "`bash .ci/install_cross.sh` installs it")
    return path


@pytest.fixture(scope="session")
def load_fmu_debug(tmp_path_factory):
    """load_fmu with debug info (-g), so that a report names its lines."""
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.fail("gcc is needed to build tests/c/load_fmu.c", pytrace=False)
    exe = tmp_path_factory.mktemp("valgrind") / "load_fmu"
    r = subprocess.run([gcc, *CFLAGS, "-g", str(C_DIR / "load_fmu.c"), "-o", str(exe), "-ldl"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return exe


LEAK_KINDS = ("definitely lost", "indirectly lost", "possibly lost", "still reachable")


def leak_summary(log):
    """Bytes per leak kind from valgrind's LEAK SUMMARY (all 0 when it says "All heap blocks
    were freed")."""
    if "All heap blocks were freed -- no leaks are possible" in log:
        return dict.fromkeys(LEAK_KINDS, 0)
    out = {}
    for kind in LEAK_KINDS:
        m = re.search(rf"{kind}: ([\d,]+) bytes in [\d,]+ blocks", log)
        assert m, f"no '{kind}' in the leak summary:\n{log}"
        out[kind] = int(m.group(1).replace(",", ""))
    return out


def memcheck(valgrind, exe, cycles, lib, args, log_file):
    r = subprocess.run(
        [valgrind, "--tool=memcheck", "--leak-check=full",
         "--show-leak-kinds=definite,indirect,possible",
         "--errors-for-leak-kinds=definite,indirect,possible", "--error-exitcode=99",
         f"--log-file={log_file}", str(exe), "-n", str(cycles), str(lib), *args],
        capture_output=True, text=True, timeout=600)
    log = log_file.read_text()
    return r, log


@pytest.mark.parametrize("name", FMU_NAMES)
def test_thousand_instance_lives_under_memcheck(valgrind, load_fmu_debug, shared_objects,
                                                model_descriptions, tmp_path, name):
    _, start = WIN_RUNS[VALGRIND_RUNS[name]]
    args = loader_args(model_descriptions[name], start, stop=STOP, step=STEP)
    r, log = memcheck(valgrind, load_fmu_debug, CYCLES, shared_objects[name], args,
                      tmp_path / "memcheck.log")
    assert r.returncode == 0, f"exit {r.returncode}\n{r.stderr}\n{log}"
    head, values, last = parse_outputs(r.stdout)
    assert head == ["platform default", "version 2.0", "resolved 34"]
    assert last.split()[0] == "time" and float(last.split()[1]) == pytest.approx(STOP)
    assert values
    assert re.search(r"ERROR SUMMARY: 0 errors from 0 contexts", log), log
    leaks = leak_summary(log)
    assert leaks["definitely lost"] == leaks["indirectly lost"] == leaks["possibly lost"] == 0, log

    # What is still reachable is allocated once, not per instance.
    r1, log1 = memcheck(valgrind, load_fmu_debug, 1, shared_objects[name], args,
                        tmp_path / "memcheck-1.log")
    assert r1.returncode == 0, f"exit {r1.returncode}\n{r1.stderr}\n{log1}"
    assert leak_summary(log1)["still reachable"] == leaks["still reachable"], (log1, log)


def test_memcheck_reports_a_leak(valgrind, tmp_path):
    # The check can fail: a program that drops a malloc'd block is refused with the exit code
    # and "definitely lost" in the summary.
    src = tmp_path / "leak.c"
    src.write_text("#include <stdlib.h>\nint main(void) {\n"
                   "    char *volatile p = malloc(100);\n    p[0] = 1;\n    p = 0;\n"
                   "    return 0;\n}\n")
    exe = tmp_path / "leak"
    gcc = shutil.which("gcc")
    subprocess.run([gcc, "-O0", "-g", str(src), "-o", str(exe)], check=True, timeout=60)
    r = subprocess.run(
        [valgrind, "--leak-check=full", "--errors-for-leak-kinds=definite,indirect,possible",
         "--error-exitcode=99", f"--log-file={tmp_path / 'leak.log'}", str(exe)],
        capture_output=True, text=True, timeout=120)
    assert r.returncode == 99
    assert leak_summary((tmp_path / "leak.log").read_text())["definitely lost"] == 100
