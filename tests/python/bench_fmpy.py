"""Cost of `fmpy.simulate_fmu` per communication step (a measurement, not a test: pytest does not
collect this file). Beside it, the cost of the bare `fmi2DoStep` through fmpy's ctypes binding,
which separates the FMU's own work from fmpy's loop and recording.

    THERMOREG_FMU_DIR=target/fmu python tests/python/bench_fmpy.py [--stop 100] [--step 1e-3]

Runs each FMU for `stop` seconds in steps of `step` (default 100 s in 1 ms steps, 1e5 steps)
at T = T_set (regulator: T_core = 39.84 degC, the paper's set point; plant: V_out = 0) and
prints seconds per step. The Rust benchmarks measure the C-level cost of one step.
"""

import argparse
import os
import pathlib
import sys
import tempfile
import time
import zipfile

import fmpy
from fmpy.fmi2 import FMU2Slave

CASES = [
    ("SpikingRegulator", "model B", {"T_core": 39.84, "T_amb": 30.0, "model": 1}),
    ("SpikingRegulator", "model A", {"T_core": 39.84, "T_amb": 30.0, "model": 0}),
    ("SpikingRegulator", "model B + feedforward",
     {"T_core": 39.84, "T_amb": 30.0, "model": 1, "feedforward": True, "K": 0.9}),
    ("ThermalPlant", "", {"V_out": 0.0, "T_amb": 30.0, "T_start": 39.84}),
]


def fmu_dir():
    env = os.environ.get("THERMOREG_FMU_DIR")
    d = pathlib.Path(env) if env else pathlib.Path(__file__).resolve().parents[2] / "target" / "fmu"
    if not (d / "SpikingRegulator.fmu").is_file():
        sys.exit(f"no FMUs in {d}: run `cargo run --release -p fmu-build` or set THERMOREG_FMU_DIR")
    return d


def bare_do_step(path, start, stop, step):
    """fmi2DoStep alone through fmpy's FMU2Slave (no recording, no input handling)."""
    md = fmpy.read_model_description(str(path))
    with tempfile.TemporaryDirectory() as tmp:
        with zipfile.ZipFile(path) as z:
            z.extractall(tmp)
        s = FMU2Slave(guid=md.guid, unzipDirectory=tmp,
                      modelIdentifier=md.coSimulation.modelIdentifier)
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        vars_ = {v.name: v for v in md.modelVariables}
        for k, x in start.items():
            v = vars_[k]
            if v.type == "Real":
                s.setReal([v.valueReference], [x])
            elif v.type == "Integer":
                s.setInteger([v.valueReference], [x])
            else:
                s.setBoolean([v.valueReference], [x])
        s.exitInitializationMode()
        n = int(round(stop / step))
        t0 = time.perf_counter()
        for k in range(n):
            s.doStep(k * step, step)
        dt = time.perf_counter() - t0
        s.terminate()
        s.freeInstance()
    return dt / n


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stop", type=float, default=100.0)
    ap.add_argument("--step", type=float, default=1e-3)
    args = ap.parse_args()
    d = fmu_dir()
    n = int(round(args.stop / args.step))
    print(f"fmpy {fmpy.__version__}, {n} steps of {args.step} s ({args.stop} s)")
    print(f"{'FMU':<40} {'simulate_fmu':>14} {'bare doStep':>14}")
    for name, label, start in CASES:
        path = d / f"{name}.fmu"
        t0 = time.perf_counter()
        res = fmpy.simulate_fmu(str(path), start_time=0.0, stop_time=args.stop,
                                output_interval=args.step, start_values=start)
        per_step = (time.perf_counter() - t0) / n
        assert len(res) == n + 1
        bare = bare_do_step(path, start, args.stop, args.step)
        title = f"{name} {label}".strip()
        print(f"{title:<40} {per_step * 1e6:11.2f} us {bare * 1e6:11.2f} us")


if __name__ == "__main__":
    main()
