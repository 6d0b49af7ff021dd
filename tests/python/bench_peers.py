"""Speed of the Rust master against the other masters on the same system, in one run (not a
pytest module: no timed assertions in the suite).

The paper's ramp with feedforward (systems/thermoregulator.ssd, 800 s, T_amb 0 -> 80 degC)
at a 1 ms step through AmbientProfile, SpikingRegulator and ThermalPlant, one output row every
0.1 s with the same four variables in every tool, timed for:

- the Rust master, `thermoreg cosim ... --algorithm jacobi --output CSV`: its own reported
  time of the stepping loop, and the wall time of the whole process (unzipping, loading,
  initializing and writing the CSV included);
- the Python Jacobi loop over fmpy's FMU2Slave (peers/jacobi.py; preallocated ctypes arrays,
  status checked by fmpy): its stepping loop;
- Ecos (ecospy 0.7.2, Jacobi-type fixed_step_algorithm, instances stepped in parallel with
  TBB) on the packed .ssp: in this process through its C library (stepping and reads), and
  the `ecos simulate ... --noCsv` command (its own reported time; it records nothing).

Times faster than real time = simulated time / wall time; ratios = master / tool. Each Rust and
Ecos measurement is the best of --runs (default 3, interleaved, so that load from other
processes hits all tools alike); the Python loop runs once (it takes about a minute; with
--python-stop S it simulates only the first S seconds and its factor is per simulated second).
The results of all tools are checked to agree (ramp statistic mean |T - T_set| over
30 <= T_amb <= 50) before the table is printed.

    .venv/bin/python tests/python/bench_peers.py [--runs 3] [--python-stop 800]

FMUs and binary: THERMOREG_FMU_DIR and THERMOREG_BIN, else <cargo target dir>/fmu and
<cargo target dir>/release/thermoreg (build them: `cargo run --release -p fmu-build`,
`cargo build --release`).
"""

import argparse
import json
import os
import pathlib
import re
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

from peers import JacobiMaster, read_system  # noqa: E402
from peers import tools  # noqa: E402

REPO = pathlib.Path(__file__).resolve().parents[2]
SYSTEM = REPO / "systems" / "thermoregulator.ssd"
STOP, STEP, DT = 800.0, 1e-3, 0.1
VARS = ["ambient.T_amb", "plant.T", "regulator.V_out", "regulator.u"]
TARGET = 2000.0


def target_dir():
    out = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--no-deps"],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    return pathlib.Path(json.loads(out)["target_directory"])


def ecos_cli(ssp):
    """`ecos simulate` without CSV output: (its reported seconds, process seconds)."""
    exe = tools.ecos_ready() / "ecos"
    cmd = [
        str(exe),
        "simulate",
        "--path",
        str(ssp),
        "--stopTime",
        repr(STOP),
        "--stepSize",
        repr(STEP),
        "--parameterSet",
        "ramp",
        "--noCsv",
    ]
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    process = time.perf_counter() - t
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{p.stdout}\n{p.stderr}")
    found = re.findall(r"simulated ([\d.]+)s in ([\d.]+)s", p.stdout + p.stderr)
    if not found or abs(float(found[-1][0]) - STOP) > 1e-6:
        raise RuntimeError(f"ecos did not report the whole run:\n{p.stdout[-2000:]}")
    return float(found[-1][1]), process


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--python-stop", type=float, default=STOP)
    args = ap.parse_args()

    tdir = None
    fmu_dir = os.environ.get("THERMOREG_FMU_DIR") or str((tdir := target_dir()) / "fmu")
    binary = os.environ.get("THERMOREG_BIN") or str(
        (tdir or target_dir()) / "release" / "thermoreg"
    )
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="bench-peers-"))
    ssp = tools.pack(binary, SYSTEM, tmp / "thermoregulator.ssp", fmu_dir)
    print(
        f"system {SYSTEM.name}: {STOP:g} s, step {STEP * 1e3:g} ms, output every {DT} s, "
        f"vars {', '.join(VARS)}"
    )
    print(
        f"FMUs {fmu_dir}; master {binary}; {os.cpu_count()} CPUs, "
        f"load average {os.getloadavg()[0]:.2f} at start"
    )

    # Per measurement: (wall seconds, CPU seconds or None); the best (least wall) run is kept.
    meas = {k: [] for k in ("rust", "rust_proc", "ecos_lib", "ecos_cmd", "ecos_cmd_proc")}
    runs = {}
    for _ in range(max(args.runs, 1)):
        m = tools.run_master(
            binary,
            SYSTEM,
            stop=STOP,
            step=STEP,
            variables=VARS,
            output_interval=DT,
            fmu_dir=fmu_dir,
            out_dir=tmp,
        )
        meas["rust"].append((m.wall_time, None))
        meas["rust_proc"].append((m.process_time, m.cpu_time))
        runs["master"] = m
        e = tools.run_ecos(ssp, stop=STOP, step=STEP, variables=VARS, decimation=round(DT / STEP))
        meas["ecos_lib"].append((e.wall_time, e.cpu_time))
        runs["ecos"] = e
        cpu = tools.children_cpu()
        own, proc = ecos_cli(ssp)
        meas["ecos_cmd"].append((own, None))
        meas["ecos_cmd_proc"].append((proc, tools.children_cpu() - cpu))
    system = read_system(SYSTEM, fmu_dir)
    py_stop = min(args.python_stop, STOP)
    py = JacobiMaster(system).run(py_stop, STEP, DT, VARS)
    runs["fmpy"] = py

    # The tools computed the same thing (DESIGN.md 3.9: compared by statistics).
    stats = {}
    for name, r in runs.items():
        if r.time[-1] >= 500.0:
            stats[name] = tools.mean_abs_error(r["plant.T"], r["ambient.T_amb"])
    print(
        "mean |T - T_set| for 30 <= T_amb <= 50: "
        + ", ".join(f"{k} {v:.6f}" for k, v in stats.items())
    )
    if max(stats.values()) - min(stats.values()) > 0.02:
        raise SystemExit("the tools disagree: the timings below would compare different runs")

    best = {k: min(v) for k, v in meas.items()}
    rows = [
        ("Rust master, stepping loop (its summary)", STOP, *best["rust"]),
        ("Rust master, whole process", STOP, *best["rust_proc"]),
        ("fmpy FMU2Slave, Python Jacobi loop", py_stop, py.wall_time, py.cpu_time),
        ("Ecos, ecospy library (stepping + reads)", STOP, *best["ecos_lib"]),
        ("Ecos, `ecos simulate --noCsv` (its log)", STOP, *best["ecos_cmd"]),
        ("Ecos, `ecos simulate --noCsv` process", STOP, *best["ecos_cmd_proc"]),
    ]
    master = STOP / best["rust"][0]
    master_proc = STOP / best["rust_proc"][0]
    print(
        f"\n{'tool':<44} {'sim s':>6} {'wall s':>8} {'CPU s':>7} {'x real time':>12} "
        f"{'master / tool':>14}"
    )
    for name, sim, wall, cpu in rows:
        factor = sim / wall
        ref = master_proc if "process" in name else master
        cpu_text = f"{cpu:7.3f}" if cpu is not None else f"{'-':>7}"
        print(
            f"{name:<44} {sim:>6.0f} {wall:>8.3f} {cpu_text} {factor:>12.0f} {ref / factor:>14.1f}"
        )
    print(
        f"\nx real time = simulated / wall seconds. master / tool: the master's stepping loop "
        f"against the tools' stepping, its process against the other processes. Best of "
        f"{args.runs} interleaved runs, the Python loop once. CPU s (user + system, all threads) "
        f"> wall s means threads ran in parallel; "
        f"wall s >> CPU s means the machine was busy. Target for the master {TARGET:.0f}x: "
        f"{'met' if master >= TARGET else 'NOT met'} ({master:.0f}x; "
        f"load average {os.getloadavg()[0]:.2f} at the end)."
    )


if __name__ == "__main__":
    main()
