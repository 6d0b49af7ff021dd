"""The other co-simulation tools, driven the same way for the test and the benchmark: the Rust
master (the ``thermoreg cosim`` process), fmpy's own ``simulate_ssp`` and Ecos (``ecospy``), plus
the window statistics that compare closed-loop model-B runs (DESIGN.md 3.9: spike order is not
continuous in the data, so different masters are compared by statistics, not pointwise).
"""

from __future__ import annotations

import csv
import dataclasses
import os
import pathlib
import re
import resource
import stat
import subprocess
import tempfile
import time as _time

import numpy as np

#: The regulator's set point, for the statistic mean |T - T_set| (DESIGN.md 3.1: the crossing
#: of V_G1 and V_G2 at 39.83 degC). Any fixed value serves to compare two runs.
T_SET = 39.83


@dataclasses.dataclass
class Run:
    time: np.ndarray
    columns: dict[str, np.ndarray]
    wall_time: float  # seconds: the tool's own stepping time where it reports one
    process_time: float | None = None  # seconds of the whole process (Rust master)
    info: str = ""
    cpu_time: float | None = (
        None  # CPU seconds (user + system) of what wall_time or process_time covers
    )

    def __getitem__(self, name):
        return self.columns[name]


def read_csv(path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = [h.strip().strip('"') for h in rows[0]]
    data = np.array([[float(x) for x in r] for r in rows[1:] if r], dtype=float)
    cols = {h: data[:, k] for k, h in enumerate(header)}
    tcol = header[0]
    return cols.pop(tcol), cols


# -- the Rust master ---------------------------------------------------------------------------

_SUMMARY = re.compile(r"simulated (\S+) s in (\S+) s wall time")


def run_master(
    binary,
    system,
    *,
    stop,
    step,
    variables,
    output_interval=None,
    sets=(),
    fmu_dir=None,
    algorithm="jacobi",
    out_dir=None,
) -> Run:
    """Runs ``thermoreg cosim`` and reads its CSV. ``wall_time`` is the stepping loop as the
    master reports it; ``process_time`` the whole process (loading, unzipping included)."""
    out_dir = pathlib.Path(out_dir or tempfile.mkdtemp(prefix="peers-master-"))
    out = out_dir / f"master-{os.getpid()}-{_time.monotonic_ns()}.csv"
    cmd = [
        str(binary),
        "cosim",
        str(system),
        "--stop",
        repr(stop),
        "--step",
        repr(step),
        "--algorithm",
        algorithm,
        "--output",
        str(out),
        "--vars",
        ",".join(variables),
    ]
    if output_interval is not None:
        cmd += ["--output-interval", repr(output_interval)]
    if fmu_dir is not None:
        cmd += ["--fmu-dir", str(fmu_dir)]
    for s in sets:
        cmd += ["--set", s]
    cpu = children_cpu()
    t = _time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    process = _time.perf_counter() - t
    cpu = children_cpu() - cpu
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stderr}")
    m = _SUMMARY.search(p.stderr)
    wall = float(m.group(2)) if m else process
    time, cols = read_csv(out)
    out.unlink()
    return Run(time, cols, wall, process, p.stderr.strip(), cpu)


def children_cpu() -> float:
    """User + system CPU seconds of the finished child processes so far."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def pack(binary, system, out, fmu_dir=None) -> pathlib.Path:
    """``thermoreg cosim SYSTEM --pack OUT``: the system with its FMUs inside, for other tools."""
    cmd = [str(binary), "cosim", str(system), "--pack", str(out), "--quiet"]
    if fmu_dir is not None:
        cmd += ["--fmu-dir", str(fmu_dir)]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{p.stderr}")
    return pathlib.Path(out)


# -- fmpy's simulate_ssp -----------------------------------------------------------------------


def bindings_as_parameter_set(ssp):
    """The ParameterBindings of every component, as read by fmpy's own ``read_ssd``, turned into
    the one ``parameter_set`` that ``simulate_ssp`` applies (it ignores the bindings). Names are
    prefixed ``component.`` as ``set_parameters`` expects, and the values, which fmpy keeps as
    the file's text, are converted: its ``set_value`` sets a Boolean to ``value != 0.0``, which
    is true for the text "false" too."""
    from fmpy.ssp.ssd import Parameter, ParameterSet, find_components, read_ssd

    from .system import typed_value

    ssd = read_ssd(str(ssp))
    params = []
    for c in find_components(ssd.system):
        for b in c.parameterBindings:
            for ps in b.parameterValues:
                for p in ps.parameters:
                    params.append(
                        Parameter(
                            name=f"{c.name}.{p.name}",
                            type=p.type,
                            value=typed_value(p.type, p.value),
                        )
                    )
    return ParameterSet(name="bindings", parameters=params)


def run_simulate_ssp(ssp, *, stop, step, parameter_set) -> Run:
    from fmpy.ssp.simulation import simulate_ssp

    t = _time.perf_counter()
    r = simulate_ssp(str(ssp), stop_time=stop, step_size=step, parameter_set=parameter_set)
    wall = _time.perf_counter() - t
    cols = {n: np.asarray(r[n], dtype=float) for n in r.dtype.names if n != "time"}
    return Run(np.asarray(r["time"], dtype=float), cols, wall)


# -- Ecos --------------------------------------------------------------------------------------


def ecos_ready():
    """Gives the executables shipped in ecospy/binaries the execute bit they lack in the wheel
    (ecos, proxyfmu); returns the folder."""
    import importlib.util

    spec = importlib.util.find_spec("ecospy")
    folder = pathlib.Path(spec.origin).parent / "binaries"
    for name in ("ecos", "proxyfmu"):
        f = folder / name
        if f.exists() and not os.access(f, os.X_OK):
            f.chmod(f.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    return folder


def run_ecos(ssp, *, stop, step, variables, decimation=1, parameter_set="ramp") -> Run:
    """Runs the .ssp in Ecos through ecospy's C library, in this process: the simulation is
    built from the archive, initialized with the named parameter set (Ecos applies a set only
    when it is named), and stepped to ``stop`` in chunks of ``decimation`` steps, reading
    ``variables`` after each chunk with ``ecos_simulation_get_real`` (full precision; Ecos's
    CSV writer prints six decimals). ``wall_time`` covers the stepping and the reads."""
    ecos_ready()
    from ecospy import EcosSimulation

    steps = int(round(stop / step))
    if steps < 10:
        raise ValueError("Ecos 0.7.2 crashes on runs of fewer than 10 steps")
    if steps % decimation:
        raise ValueError(f"{steps} steps are not a whole number of chunks of {decimation}")
    ids = [v.replace(".", "::", 1) for v in variables]  # Ecos names "component::variable"
    sim = EcosSimulation(ssp_path=str(ssp), step_size=step)
    try:
        if sim.init(parameter_set=parameter_set) is False:
            raise RuntimeError("Ecos could not initialize the simulation")
        get = sim.get_real
        times = [sim.get_time()]
        rows = [[get(i) for i in ids]]
        t, cpu = _time.perf_counter(), _time.process_time()
        for _ in range(steps // decimation):
            times.append(sim.step(decimation))
            rows.append([get(i) for i in ids])
        wall, cpu = _time.perf_counter() - t, _time.process_time() - cpu
        sim.terminate()
    finally:
        sim.free()
    data = np.array(rows, dtype=float)
    return Run(
        np.array(times), {v: data[:, k] for k, v in enumerate(variables)}, wall, cpu_time=cpu
    )


# -- statistics --------------------------------------------------------------------------------


def window_means(time, y, width, stop):
    """Mean of y over [k*width, (k+1)*width) for each k (the last window includes stop). A row
    within 1e-6 s of a window's start belongs to it: a tool that accumulates t += h (Ecos,
    simulate_ssp) labels the row at 350 s 349.99999999 (Ecos: 1.2e-8 s off after 800 s at
    1 ms) and would move it into the previous window."""
    n = int(round(stop / width))
    k = np.minimum(np.floor(time / width + 1e-6).astype(int), n - 1)
    return np.array([y[k == i].mean() for i in range(n)])


def mean_abs_error(T, T_amb, t_set=T_SET, lo=30.0, hi=50.0):
    """mean |T - T_set| while lo <= T_amb <= hi (the ramp statistic of docs/results.md). The bounds take
    1e-9 degC of slack: Ecos's accumulated time puts the ramp's T_amb at t = 300 s at
    29.99999999..., which would drop that row."""
    m = (T_amb >= lo - 1e-9) & (T_amb <= hi + 1e-9)
    return float(np.abs(T[m] - t_set).mean())
