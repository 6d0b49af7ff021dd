"""Speed of a K sweep of the 800 s ramp, one measurement:

1. the in-process binding, one run after another on one core (thermoreg.studies.run_one);
2. the same runs on a Dask LocalCluster of 2 worker processes (thermoreg.studies.run_study);
3. the same kind of run through fmpy on the same Dask cluster, in the style of fmpy's
   parameter-variation example (one dask task per parameter value, each a Python loop over
   fmpy's FMU2Slave for the three FMUs, Jacobi: outputs read, inputs set, every FMU stepped);
4. the averaged model's T_set for one part combination (thermoreg.set_point).

fmpy's Python loop costs about 100 us per step for three FMUs, so an 800 s ramp at 1 ms takes
minutes; it runs `--fmpy-stop` seconds of the ramp (default 80 s, a tenth) and its rate is
scaled to the 800 s ramp by the number of steps (the loop's cost is per step). Results are
printed as JSON.

    python python/benchmarks/bench_studies.py [--runs 100] [--fmpy-runs 4] [--fmpy-stop 80]
"""

import argparse
import json
import os
import shutil
import tempfile
import time
import zipfile
from pathlib import Path

import numpy as np

import thermoreg
from thermoreg import studies

SPEC = Path(__file__).resolve().parents[2] / "studies" / "k-sweep" / "spec.toml"


def fmpy_ramp(k: float, stop: float, step: float = 1e-3) -> float:
    """The ramp system (systems/thermoregulator.ssd: its parameter bindings, K = k) as a
    Jacobi loop over fmpy's FMU2Slave; returns T at the end."""
    import fmpy
    from fmpy.fmi2 import FMU2Slave

    params = {
        "ambient": {"mode": 1, "T_start": 0.0, "T_end": 80.0, "t_start": 0.0, "t_end": 800.0},
        "regulator": {"feedforward": True, "K": k, "model": 1},
        "plant": {"T_start": 20.0},
    }
    names = {"ambient": "AmbientProfile", "regulator": "SpikingRegulator", "plant": "ThermalPlant"}
    tmp = tempfile.mkdtemp()
    slaves, refs = {}, {}
    try:
        for comp, name in names.items():
            path = str(thermoreg.fmu(name))
            md = fmpy.read_model_description(path)
            d = os.path.join(tmp, comp)
            with zipfile.ZipFile(path) as z:
                z.extractall(d)
            s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=name, instanceName=comp)
            s.instantiate()
            s.setupExperiment(startTime=0.0)
            s.enterInitializationMode()
            variables = {v.name: v for v in md.modelVariables}
            for var, value in params[comp].items():
                v = variables[var]
                {"Real": s.setReal, "Integer": s.setInteger, "Boolean": s.setBoolean}[v.type](
                    [v.valueReference], [value])
            s.exitInitializationMode()
            slaves[comp] = s
            refs[comp] = {v.name: v.valueReference for v in md.modelVariables}
        amb, reg, plant = slaves["ambient"], slaves["regulator"], slaves["plant"]
        r_amb, r_reg, r_plant = refs["ambient"], refs["regulator"], refs["plant"]
        n = int(round(stop / step))
        t_core = 20.0
        for i in range(n):
            t = i * step
            t_amb = amb.getReal([r_amb["T_amb"]])[0]
            v_out = reg.getReal([r_reg["V_out"]])[0]
            t_core = plant.getReal([r_plant["T"]])[0]
            reg.setReal([r_reg["T_core"], r_reg["T_amb"]], [t_core, t_amb])
            plant.setReal([r_plant["V_out"], r_plant["T_amb"]], [v_out, t_amb])
            for s in (amb, reg, plant):
                s.doStep(currentCommunicationPoint=t, communicationStepSize=step)
        t_core = plant.getReal([r_plant["T"]])[0]
        for s in slaves.values():
            s.terminate()
            s.freeInstance()
        return t_core
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--fmpy-runs", type=int, default=4)
    ap.add_argument("--fmpy-stop", type=float, default=80.0)
    ap.add_argument("--set-point-samples", type=int, default=20)
    args = ap.parse_args()
    from dask.distributed import Client, LocalCluster

    base = studies.load_spec(SPEC)
    gains = np.linspace(0.0, 12.0, args.runs)
    text = SPEC.read_text().replace(
        'grid = { start = 0.0, stop = 12.0, step = 0.25 }',
        "values = [" + ", ".join(repr(float(g)) for g in gains) + "]")
    tmp = Path(tempfile.mkdtemp())
    (tmp / "spec.toml").write_text(text)
    spec = studies.load_spec(tmp / "spec.toml")
    assert len(studies.expand(spec)) == args.runs and spec.stop == base.stop
    out = {"runs": args.runs, "cpus": os.cpu_count(), "load_average_1min": os.getloadavg()[0]}

    t0 = time.perf_counter()
    for i, v in enumerate(studies.expand(spec)):
        row = studies.run_one(spec, i, v)
        assert row["status"] == "ok", row["error"]
    serial = time.perf_counter() - t0
    out["in_process_runs_per_s"] = args.runs / serial

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        client.run(lambda: __import__("thermoreg.studies"))  # workers warm, as in a study
        t0 = time.perf_counter()
        r = studies.run_study(spec, tmp / "dask", client=client, progress=False)
        dask_time = time.perf_counter() - t0
        assert r.ran == args.runs and r.failed == 0
        out["dask_2_workers_runs_per_s"] = args.runs / dask_time
        out["scaling_efficiency_2_workers"] = serial / dask_time / 2

        if args.fmpy_runs:
            t0 = time.perf_counter()
            futures = [client.submit(fmpy_ramp, float(k), args.fmpy_stop, pure=False)
                       for k in gains[: args.fmpy_runs]]
            client.gather(futures)
            fmpy_time = time.perf_counter() - t0
            scale = args.fmpy_stop / spec.stop
            out["fmpy_dask_2_workers_runs_per_s_800s_equivalent"] = args.fmpy_runs / fmpy_time * scale
            out["fmpy_measured"] = {"runs": args.fmpy_runs, "stop_s": args.fmpy_stop,
                                    "wall_s": fmpy_time}
            out["ratio_binding_dask_over_fmpy_dask"] = (
                out["dask_2_workers_runs_per_s"] / out["fmpy_dask_2_workers_runs_per_s_800s_equivalent"])

    rng = np.random.default_rng(1)
    t0 = time.perf_counter()
    for _ in range(args.set_point_samples):
        thermoreg.set_point({"R25": 470e3 * (1 + 0.01 * rng.uniform(-1, 1))})
    out["set_point_s_per_sample"] = (time.perf_counter() - t0) / args.set_point_samples
    shutil.rmtree(tmp, ignore_errors=True)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
