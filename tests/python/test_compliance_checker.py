"""The FMU Compliance Checker (modelica-tools/FMUComplianceChecker, in ../shared/peers/) on
every FMU of the project, as Co-Simulation and as Model Exchange: it simulates each for 2 s
and must report no warning and no error, neither of its own nor from the FMU.

It is a weaker check than `fmpy validate` (it accepted Integer outputs declared continuous,
which fmpy refuses; ../shared/peers/README.md), so test_fmu_description.py runs both. The
test skips with a message where ../shared is absent.
"""

import pathlib
import re
import subprocess

import numpy as np
import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
_CANDIDATES = (REPO.parent / "shared" / "peers", pathlib.Path("/work/shared/peers"))
PEERS = next((p for p in _CANDIDATES if p.is_dir()), _CANDIDATES[0])
FMU_CHECK = PEERS / "fmu-compliance-checker" / "fmuCheck.linux64"
FMU_NAMES = ["SpikingRegulator", "ThermalPlant", "PeltierPlant", "AmbientProfile"]


@pytest.fixture(scope="module")
def checker():
    if not FMU_CHECK.is_file():
        pytest.skip(f"the FMU Compliance Checker is not at {FMU_CHECK} (../shared/peers absent)")
    FMU_CHECK.chmod(FMU_CHECK.stat().st_mode | 0o111)
    return FMU_CHECK


@pytest.mark.parametrize("kind", ["cs", "me"])
@pytest.mark.parametrize("name", FMU_NAMES)
def test_compliance_checker_reports_nothing(checker, fmu_dir, tmp_path, name, kind):
    fmu = pathlib.Path(fmu_dir) / f"{name}.fmu"
    run = subprocess.run(
        [str(checker), "-k", kind, "-h", "1e-3", "-s", "2", "-o", str(tmp_path / "out.csv"),
         str(fmu)],
        capture_output=True, text=True, cwd=tmp_path, timeout=300)
    log = run.stdout + run.stderr
    assert run.returncode == 0, log
    assert "Simulation finished successfully at time 2" in log, log
    # The summary's three counts: what the FMU logged, and the checker's own findings.
    fmu_reported = re.search(r"FMU reported:\s*(\d+) warning\(s\) and error\(s\)", log)
    warnings = re.search(r"Checker reported:\s*(\d+) Warning\(s\)", log)
    errors = re.search(r"(\d+) Error\(s\)", log)
    assert fmu_reported and warnings and errors, log
    assert (int(fmu_reported[1]), int(warnings[1]), int(errors[1])) == (0, 0, 0), log
    # The output file holds the 2 s run.
    rows = (tmp_path / "out.csv").read_text().splitlines()
    assert len(rows) > 100, rows[:3]


def test_model_a_passes_the_same_walk_under_fmpy(fmu_dir, model_descriptions):
    """The checker sets no start values: a copy of SpikingRegulator.fmu whose XML says
    `model` start="0" still reports model = 1 in its `-f` output, so the runs above exercise
    hybrid model B (the default) only. Model A gets the checker's walk from fmpy instead: the
    model description validated (`validate=True`), then Model Exchange with fixed-step forward
    Euler, every call fmi2OK (fmpy raises otherwise), nothing logged as a warning or error,
    and the spikes of the Co-Simulation FMU.

    The step: model A discharges a neuron through R5 with the time constant tc = R5 C_i
    (47 us, Table I), and Euler is stable only below 2 tc; h = 1e-5 s (the checker's
    `-h 1e-3` would not be). Per cycle Euler moves a spike by at most: the two events, each
    late by less than h; its discharge, which reaches V_off within one step of the exact
    one; and V_i overshooting V_off by up to h V_off / tc, which the next (linear, exactly
    integrated) charge at the slope I_FET/C_i takes that much longer to make up. Spike k of
    both runs (CS on the same grid of h) is compared to k such cycles plus one grid step."""
    import fmpy

    md = model_descriptions["SpikingRegulator"]
    value = {v.name: v.start for v in md.modelVariables}
    r5, v_off = float(value["R5"]), float(value["V_off"])
    path = str(pathlib.Path(fmu_dir) / "SpikingRegulator.fmu")
    start = dict(model=0, feedforward=True, K=0.9, T_core=39.84, T_amb=20.0)
    out = [f"spikes{i}" for i in range(1, 5)] + [f"V{i}" for i in range(1, 5)]
    messages = []

    def logger(component, instance, status, category, message):
        messages.append((status, message))

    h, stop = 1e-5, 0.2
    me = fmpy.simulate_fmu(path, validate=True, fmi_type="ModelExchange", solver="Euler",
                           step_size=h, output_interval=h, stop_time=stop, start_values=start,
                           output=out, logger=logger)
    cs = fmpy.simulate_fmu(path, fmi_type="CoSimulation", output_interval=h, stop_time=stop,
                           start_values=start, output=out)
    assert not [m for m in messages if m[0] >= 1], messages  # fmi2Warning and above
    for i in range(1, 5):
        spikes = lambda r: r["time"][np.nonzero(np.diff(r[f"spikes{i}"]))[0] + 1]  # noqa: E731
        t_me, t_cs = spikes(me), spikes(cs)
        assert len(t_cs) >= 3
        first = np.nonzero(cs[f"spikes{i}"])[0][0] - 1
        slope = (cs[f"V{i}"][first] - cs[f"V{i}"][0]) / cs["time"][first]
        tc = r5 * float(value[f"C{i}"])
        cycle = 3 * h + h * v_off / tc / slope
        n = min(len(t_me), len(t_cs))
        drift = np.abs(t_me[:n] - t_cs[:n])
        print(f"neuron {i}: {len(t_me)} spikes (CS {len(t_cs)}), drift up to {drift.max():.2e} s, "
              f"bound per cycle {cycle:.2e} s")
        assert np.all(drift <= np.arange(1, n + 1) * cycle + h)
        # A count differs only where a spike lies within that drift of the stop time.
        assert abs(len(t_me) - len(t_cs)) <= 1
        if len(t_me) != len(t_cs):
            assert stop - max(t_me[-1], t_cs[-1]) <= (n + 1) * cycle + h
