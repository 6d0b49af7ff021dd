"""The FMUs' Windows binaries (binaries/win64/<modelIdentifier>.dll, cross-built by fmu-build
for Rust's x86_64-pc-windows-gnu target with the mingw-w64 linker):

- each archive holds both platforms, fmpy validates it, and its modelDescription.xml is the one
  kept in modelDescription/ (the DLL changes nothing in it);
- each DLL is a PE32+ x86-64 library exporting exactly the Co-Simulation functions, and
  imports only DLLs that every Windows 10 has (`x86_64-w64-mingw32-objdump -p`): the GNU
  runtime (libgcc, winpthread) is linked statically;
- tests/c/load_fmu.c, built with mingw-w64 against the official FMI 2.0 headers (fmpy's
  c-code/ folder, as for the Linux C test), LoadLibrary()s each DLL under Wine and runs the
  call sequence and checks of the Linux C test (test_fmu_c_headers.py); its outputs equal
  those of the linux64 .so run by the gcc build of the same program.

Wine 8.0 (Debian 12) has no bcryptprimitives.dll, which Rust's standard library imports for
`ProcessPrng`; tests/c/bcryptprimitives_shim.c, built here and put next to the test program, is
a stand-in over BCryptGenRandom for Wine only (docs/fmus.md, "Windows"). The tests skip with a
message where mingw-w64 or Wine is missing; `bash .ci/install_cross.sh` installs them.
"""

import math
import os
import pathlib
import re
import shutil
import subprocess
import tempfile
import zipfile

import fmpy
import pytest
from fmpy.validation import validate_fmu

from conftest import FMI2_CS_FUNCTIONS, FMI2_ME_ONLY_FUNCTIONS, FMU_NAMES, REPO
from test_fmu_c_headers import C_DIR, CFLAGS, FMPY_C_CODE, RUNS, STEP, STOP, c_arg

MINGW_GCC = "x86_64-w64-mingw32-gcc"
MINGW_OBJDUMP = "x86_64-w64-mingw32-objdump"
INSTALL_HINT = "`bash .ci/install_cross.sh` installs it"

#: The Linux C test's runs, and PeltierPlant, which it leaves to fmpy.
WIN_RUNS = {
    **RUNS,
    "peltier": ("PeltierPlant", {"V_out": 0.7, "T_amb": 30.0, "T_start": 38.0}),
}

#: The DLLs an FMU's DLL may import: those in System32 of every Windows 10 installation, none
#: of them a redistributable. kernel32/ntdll (the Win32 and native APIs), msvcrt (the system's
#: own C runtime, which mingw-w64 targets, in Windows since XP), ws2_32 and userenv (linked
#: by Rust's std for sockets and the home directory), advapi32 and bcrypt (older std
#: versions), bcryptprimitives (ProcessPrng, Windows 8 and later), and the API sets
#: api-ms-win-core-* (names the loader maps to system DLLs, Windows 8 and later; Rust's std
#: uses api-ms-win-core-synch-l1-2-0 for WaitOnAddress). Not allowed: libgcc_s_seh-1,
#: libwinpthread-1, libstdc++-6 (mingw's runtime, absent on a stock Windows; it must be
#: linked statically), and the versioned MSVC runtimes (vcruntime140, msvcp140), which need a
#: redistributable installed.
STOCK_WINDOWS_DLLS = frozenset(
    """
    kernel32.dll ntdll.dll msvcrt.dll ws2_32.dll userenv.dll advapi32.dll bcrypt.dll
    bcryptprimitives.dll
    """.split()
)
STOCK_API_SET_PREFIX = "api-ms-win-core-"


def _need(program, what):
    path = shutil.which(program)
    if path is None:
        pytest.skip(f"{program} not found ({what}); {INSTALL_HINT}")
    return path


@pytest.fixture(scope="session")
def mingw_gcc():
    return _need(MINGW_GCC, "Debian's gcc-mingw-w64-x86-64 builds the Windows test program")


@pytest.fixture(scope="session")
def mingw_objdump():
    return _need(MINGW_OBJDUMP, "Debian's binutils-mingw-w64-x86-64 lists the DLL imports")


def _find_wine64():
    """Debian's wine64 loader: on PATH on some systems, else /usr/lib/wine/wine64, else where
    `dpkg -L wine64` puts it."""
    found = shutil.which("wine64")
    if found:
        return found
    candidates = [pathlib.Path("/usr/lib/wine/wine64")]
    try:
        listed = subprocess.run(["dpkg", "-L", "wine64"], capture_output=True, text=True,
                                timeout=30).stdout.split()
        candidates += [pathlib.Path(p) for p in listed if p.endswith("/wine64")]
    except (OSError, subprocess.SubprocessError):
        pass
    for c in candidates:
        if c.is_file() and os.access(c, os.X_OK):
            return str(c)
    return None


def _rust_win64_target_installed():
    try:
        sysroot = subprocess.run(["rustc", "--print", "sysroot"], capture_output=True,
                                 text=True, timeout=60, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return False
    return (pathlib.Path(sysroot) / "lib" / "rustlib" / "x86_64-pc-windows-gnu" / "lib").is_dir()


@pytest.fixture(scope="session")
def dlls(unzipped, model_descriptions, fmu_paths):
    """name -> binaries/win64/<modelIdentifier>.dll inside the extracted FMU. FMUs built
    without win64 skip the tests where the cross toolchain is missing (fmu-build then makes
    linux64-only archives, with a message), and fail where it is installed."""
    out, missing = {}, []
    for name, d in unzipped.items():
        ident = model_descriptions[name].coSimulation.modelIdentifier
        out[name] = d / "binaries" / "win64" / f"{ident}.dll"
        if not out[name].is_file():
            missing.append(name)
    if missing:
        where = fmu_paths[missing[0]].parent
        if shutil.which(MINGW_GCC) is None or not _rust_win64_target_installed():
            pytest.skip(f"the FMUs in {where} have no binaries/win64: the cross toolchain "
                        f"(Rust target x86_64-pc-windows-gnu, {MINGW_GCC}) is missing; "
                        f"{INSTALL_HINT}, then `cargo run --release -p fmu-build`")
        pytest.fail(f"{missing} in {where} have no binaries/win64 although the cross "
                    "toolchain is installed: rebuild with `cargo run --release -p fmu-build`",
                    pytrace=False)
    return out


# --- the archives -------------------------------------------------------------------------


@pytest.mark.parametrize("name", FMU_NAMES)
def test_archive_holds_both_platforms_validates_and_keeps_its_model_description(
        dlls, fmu_paths, model_descriptions, name):
    ident = model_descriptions[name].coSimulation.modelIdentifier
    with zipfile.ZipFile(fmu_paths[name]) as z:
        names = set(z.namelist())
        xml = z.read("modelDescription.xml").decode()
    assert {f"binaries/linux64/{ident}.so", f"binaries/win64/{ident}.dll"} <= names
    assert {"linux64", "win64"} <= set(fmpy.supported_platforms(str(fmu_paths[name])))
    assert validate_fmu(str(fmu_paths[name])) == []
    kept = (REPO / "modelDescription" / f"{name}.xml").read_text()
    assert xml == kept


# --- the DLLs as files ----------------------------------------------------------------------


def objdump_p(objdump, dll):
    r = subprocess.run([objdump, "-p", str(dll)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    return r.stdout


def dll_imports(text):
    """The DLL names of the import table, lower case (Windows' names are case-insensitive)."""
    return sorted({m.lower() for m in re.findall(r"^\s*DLL Name: (\S+)", text, re.M)})


def dll_exports(text):
    """The names of the export table ("[Ordinal/Name Pointer] Table" lines "[   N] name")."""
    table = text.split("[Ordinal/Name Pointer] Table", 1)
    assert len(table) == 2, "no export table"
    return set(re.findall(r"^\s*\[\s*\d+\]\s+(\S+)\s*$", table[1].split("\n\n", 1)[0], re.M))


def disallowed_imports(imports):
    return [d for d in imports
            if d not in STOCK_WINDOWS_DLLS and not d.startswith(STOCK_API_SET_PREFIX)]


@pytest.mark.parametrize("name", FMU_NAMES)
def test_dll_imports_only_what_a_stock_windows_10_has(mingw_objdump, dlls, name):
    text = objdump_p(mingw_objdump, dlls[name])
    assert "file format pei-x86-64" in text
    imports = dll_imports(text)
    assert "kernel32.dll" in imports, imports  # the table was read
    assert disallowed_imports(imports) == [], imports
    # Named for the message: the mingw runtime DLLs a dynamic link would pull in.
    assert not [d for d in imports if re.match(r"lib(gcc|winpthread|stdc\+\+)", d)], imports


def test_the_import_check_refuses_a_mingw_runtime_dll():
    # The check can fail: the imports of a DLL linked against the shared libgcc and
    # winpthread (mingw's default for C++), and of one needing the MSVC redistributable.
    imports = ["kernel32.dll", "libgcc_s_seh-1.dll", "libwinpthread-1.dll", "vcruntime140.dll",
               "api-ms-win-core-synch-l1-2-0.dll", "api-ms-win-crt-runtime-l1-1-0.dll"]
    assert disallowed_imports(imports) == ["libgcc_s_seh-1.dll", "libwinpthread-1.dll",
                                           "vcruntime140.dll",
                                           "api-ms-win-crt-runtime-l1-1-0.dll"]


@pytest.mark.parametrize("name", FMU_NAMES)
def test_dll_exports_the_fmi2_functions_of_its_interfaces(mingw_objdump, dlls, name):
    exports = dll_exports(objdump_p(mingw_objdump, dlls[name]))
    fmi2 = {e for e in exports if e.startswith("fmi2")}
    # Exactly the functions of the interfaces the model description declares: Co-Simulation
    # always, Model Exchange's own where it declares <ModelExchange> (all four FMUs now).
    description = (REPO / "modelDescription" / f"{name}.xml").read_text()
    expected = set(FMI2_CS_FUNCTIONS)
    if "<ModelExchange " in description:
        expected |= FMI2_ME_ONLY_FUNCTIONS
    assert fmi2 == expected, sorted(fmi2 ^ expected)
    # fmu-build reads these two from the host library; the DLL has them from the same macro.
    assert {"thermoregModelDescription", "thermoregDocumentation"} <= exports


# --- the DLLs under Wine --------------------------------------------------------------------


class Wine:
    """Runs Windows programs with Debian's wine64 in a prefix of this test session: quiet
    (WINEDEBUG=-all), no Mono or Gecko installer (WINEDLLOVERRIDES), one wineserver kept for
    the session (`-p`: a program then starts in ~0.03 s instead of ~0.5-3 s for a new server
    and its services), stopped at the end (`wineserver -k` of this prefix only)."""

    def __init__(self, loader, prefix):
        self.loader = loader
        self.server = pathlib.Path(loader).with_name("wineserver")
        self.env = {**os.environ, "WINEPREFIX": str(prefix), "WINEDEBUG": "-all",
                    "WINEDLLOVERRIDES": "mscoree,mshtml="}
        self.env.pop("DISPLAY", None)

    def start(self):
        """Makes the prefix (wineboot, ~6 s), waits for its server to exit, then starts the
        persistent one: a server started before the prefix exists hangs wineboot."""
        boot = self.run("wineboot", "-i", timeout=300)
        assert boot.returncode == 0, boot.stdout + boot.stderr
        if self.server.is_file():
            self._server("-w", timeout=120)
            self._server("-p", timeout=60)

    def _server(self, option, timeout):
        # The server goes to the background: it must not hold our pipes open.
        subprocess.run([str(self.server), option], env=self.env, stdin=subprocess.DEVNULL,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=timeout)

    def run(self, exe, *args, cwd=None, timeout=120):
        """The program's exit status and output. The output goes through files, not pipes: the
        services Wine starts with a program (winedevice.exe, ...) live as long as the server and
        inherit its descriptors, so reading a pipe to its end would wait for the server."""
        with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
            r = subprocess.run([self.loader, str(exe), *args], stdin=subprocess.DEVNULL,
                               stdout=out, stderr=err, timeout=timeout, env=self.env, cwd=cwd)
            out.seek(0)
            err.seek(0)
            return subprocess.CompletedProcess(r.args, r.returncode,
                                               out.read().decode(errors="replace"),
                                               err.read().decode(errors="replace"))

    def stop(self):
        if self.server.is_file():
            self._server("-k", timeout=60)


def windows_path(path):
    """Wine's drive Z: is the Unix root."""
    return "Z:" + str(pathlib.Path(path).resolve()).replace("/", "\\")


@pytest.fixture(scope="session")
def wine(tmp_path_factory):
    loader = _find_wine64()
    if loader is None:
        pytest.skip(f"Wine's wine64 loader not found (Debian's wine64 package); {INSTALL_HINT}")
    w = Wine(loader, tmp_path_factory.mktemp("wineprefix"))
    w.start()
    yield w
    w.stop()


def mingw_compile(mingw_gcc, sources, out, extra=()):
    r = subprocess.run([mingw_gcc, *CFLAGS, *map(str, sources), "-o", str(out), *extra],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return out


@pytest.fixture(scope="session")
def load_fmu_exe(mingw_gcc, wine, tmp_path_factory):
    """load_fmu.exe next to the bcryptprimitives.dll shim; run once without arguments (the
    usage message, exit status 2)."""
    d = tmp_path_factory.mktemp("win64")
    exe = mingw_compile(mingw_gcc, [C_DIR / "load_fmu.c"], d / "load_fmu.exe")
    mingw_compile(mingw_gcc, [C_DIR / "bcryptprimitives_shim.c"], d / "bcryptprimitives.dll",
                  ["-shared", "-lbcrypt"])
    r = wine.run(exe, cwd=d)
    assert r.returncode == 2 and "usage" in r.stderr, r.stdout + r.stderr
    return exe


@pytest.fixture(scope="session")
def load_fmu_linux(tmp_path_factory):
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.fail("gcc is needed to build tests/c/load_fmu.c for linux64", pytrace=False)
    exe = tmp_path_factory.mktemp("linux64") / "load_fmu"
    r = subprocess.run([gcc, *CFLAGS, str(C_DIR / "load_fmu.c"), "-o", str(exe), "-ldl"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return exe


def loader_args(md, start, stop=STOP, step=STEP):
    """GUID, stop, step, start values, "--", every Real and Integer output."""
    by_name = {v.name: v for v in md.modelVariables}
    outputs = [v for v in md.modelVariables
               if v.causality == "output" and v.type in ("Real", "Integer")]
    return ([md.guid, repr(stop), repr(step)] + [c_arg(by_name[k], x) for k, x in start.items()]
            + ["--"] + [f"{v.type[0].lower()}:{v.valueReference}" for v in outputs])


def parse_outputs(stdout):
    """load_fmu's output lines -> (header lines, {(kind, vr): value}, last line)."""
    lines = stdout.splitlines()
    values = {}
    for line in lines[3:-1]:
        kind, vr, text = line.split()
        values[(kind, int(vr))] = float(text) if kind == "r" else int(text)
    return lines[:3], values, lines[-1]


#: Outputs agree to this, relative to max(1, |linux64 value|): the same Rust code, compiled by
#: the same LLVM for the same x86-64 instruction set; what differs is the math library behind
#: exp/ln/powf (glibc's libm on Linux, mingw-w64's on Windows), whose results may differ in the
#: last bit, and a last-bit difference grows by at most a few ulps through the steps.
#: Measured (1 s at 1 ms, and 10 s): the DLL under Wine and the .so differ in at most 2 of the
#: regulator's 15 Reals, by at most 2.2e-16 relative (one ulp); the plants agree to the bit.
REAL_TOLERANCE = 1e-12


def compare(win, linux, md):
    """Integer outputs (the step-size-invariant spike counters) equal, Reals to
    REAL_TOLERANCE; returns the largest relative difference of the Reals."""
    names = {(v.type[0].lower(), v.valueReference): v.name for v in md.modelVariables}
    assert win.keys() == linux.keys()
    worst = 0.0
    for key, want in linux.items():
        got = win[key]
        if key[0] == "i":
            assert got == want, (names[key], got, want)
        else:
            assert math.isfinite(got), names[key]
            rel = abs(got - want) / max(1.0, abs(want))
            assert rel <= REAL_TOLERANCE, (names[key], got, want)
            worst = max(worst, rel)
    return worst


@pytest.mark.parametrize("run", WIN_RUNS)
def test_wine_runs_each_dll_like_the_linux64_build(load_fmu_exe, wine, load_fmu_linux, dlls,
                                                   shared_objects, model_descriptions, run):
    name, start = WIN_RUNS[run]
    md = model_descriptions[name]
    args = loader_args(md, start)
    w = wine.run(load_fmu_exe, windows_path(dlls[name]), *args, cwd=load_fmu_exe.parent)
    assert w.returncode == 0, w.stdout + w.stderr
    lin = subprocess.run([str(load_fmu_linux), str(shared_objects[name]), *args],
                         capture_output=True, text=True, timeout=60)
    assert lin.returncode == 0, lin.stdout + lin.stderr
    w_head, w_values, w_last = parse_outputs(w.stdout)
    l_head, l_values, l_last = parse_outputs(lin.stdout)
    # Same header checks as the Linux C test: fmi2TypesPlatform, fmi2Version, all 34 symbols;
    # fmi2Instantiate accepted the archive's GUID, so the DLL was built from the same table.
    assert w_head == l_head == ["platform default", "version 2.0", "resolved 34"]
    assert w_last == l_last == "time 1"
    compare(w_values, l_values, md)


def test_spike_counts_on_windows_do_not_depend_on_the_step(load_fmu_exe, wine, dlls,
                                                           model_descriptions):
    # The exact engine places every spike at its own time, whatever the communication step:
    # the counters after 1 s are the same at h = 1 ms and h = 10 ms, in the DLL as in the .so.
    name, start = WIN_RUNS["regA"]
    md = model_descriptions[name]
    counts = []
    for step in (1e-3, 1e-2):
        r = wine.run(load_fmu_exe, windows_path(dlls[name]), *loader_args(md, start, step=step),
                     cwd=load_fmu_exe.parent)
        assert r.returncode == 0, r.stdout + r.stderr
        _, values, _ = parse_outputs(r.stdout)
        counts.append({k: v for k, v in values.items() if k[0] == "i"})
    assert len(counts[0]) == 4 and sum(counts[0].values()) > 0, counts[0]
    assert counts[0] == counts[1]


def test_wine_needs_the_shim_for_rusts_processprng(load_fmu_exe, wine, dlls, model_descriptions,
                                                   tmp_path):
    # Why the shim is there: without a bcryptprimitives.dll beside the program (or in the
    # working directory), Wine 8.0 cannot resolve the DLL's imports: LoadLibrary fails with
    # ERROR_MOD_NOT_FOUND (126). A stock Windows 10 has the DLL in System32.
    alone = shutil.copy(load_fmu_exe, tmp_path / "load_fmu.exe")
    md = model_descriptions["ThermalPlant"]
    r = wine.run(alone, windows_path(dlls["ThermalPlant"]), md.guid, "1.0", "0.5", cwd=tmp_path)
    if r.returncode == 0:
        pytest.skip("this Wine has its own bcryptprimitives.dll: the shim is no longer needed")
    assert r.returncode == 1 and "error 126" in r.stderr, r.stdout + r.stderr
