"""SpikingRegulator alone with held inputs through the master's Model Exchange solver
(`thermoreg cosim SpikingRegulator.fmu --interface me`) against the same FMU through
Co-Simulation, whose exact engine locates every spike in closed form (DESIGN.md 3.8): the
spike counters must agree on every row of a 0.1 ms grid, for model A and model B, at core
temperatures below, at and above the set point.

A spike located a time d late or early moves a counter across a row only if a row lies
within d of it: at the solver's tolerances (rtol 1e-10, event tolerance 1e-14 s) the ME spike
times are within about 1e-10 s (model A, whose discharge is integrated) or 1e-13 s (model
B) of the exact ones (test_model_exchange.py measures fmpy's CVode there). Both runs are
deterministic; in these six no spike lies that close to a row (every row agrees), while a
wrong event direction, a missed or doubled jump or a wrong jump order changes the counts by
whole spikes within the first rows.
"""

import os
import subprocess

import numpy as np
import pytest


def run(thermoreg_bin, fmu, tmp_path, interface, model, t_core):
    out = tmp_path / f"{interface}-{model}-{t_core}.csv"
    extra = ["--rtol", "1e-10", "--atol", "1e-12"] if interface == "me" else []
    done = subprocess.run(
        [str(thermoreg_bin), "cosim", str(fmu), "--interface", interface, *extra,
         "--stop", "1", "--step", "1e-4", "--set", f"model={model}",
         "--set", f"T_core={t_core}", "--set", "T_amb=20",
         "--vars", "spikes1,spikes2", "-o", str(out)],
        capture_output=True, text=True,
        env={k: v for k, v in os.environ.items() if k != "THERMOREG_FMU_DIR"},
    )
    assert done.returncode == 0, done.stderr
    return np.genfromtxt(out, delimiter=",", names=True, deletechars="")


@pytest.mark.parametrize("model", [0, 1], ids=["model A", "model B"])
@pytest.mark.parametrize("t_core", [36.0, 39.84, 42.0])
def test_spike_counts_equal_the_exact_engine_on_every_row(thermoreg_bin, fmu_paths, tmp_path,
                                                          model, t_core):
    fmu = fmu_paths["SpikingRegulator"]
    me = run(thermoreg_bin, fmu, tmp_path, "me", model, t_core)
    cs = run(thermoreg_bin, fmu, tmp_path, "cs", model, t_core)
    assert len(me) == len(cs) == 10001
    assert np.array_equal(me["time"], cs["time"])
    for name in ("spikes1", "spikes2"):
        differ = np.flatnonzero(me[name] != cs[name])
        assert differ.size == 0, (name, me["time"][differ[:3]], me[name][differ[:3]],
                                  cs[name][differ[:3]])
    # The runs spike: the comparison is not of two zero columns.
    assert me["spikes1"][-1] + me["spikes2"][-1] > 10
