"""The scripts of examples/ run as a user runs them (each in a fresh directory, with the test
environment's Python) and write what they say, holding sane numbers.

Bounds, from runs of this build (observed values in brackets) with room for a change of spike
order (DESIGN.md 3.9), but failing if the regulator stops regulating:
- regulator_fmpy: the warm and cold spike rates cross where T_core = T_set, within 0.2 degC
  (39.84 at T_set 39.84), the rates reach 30..60 Hz, and the 1 s mean of u ends positive;
- cosim_ramp: mean |T - T_set| for 30 <= T_amb <= 50 below 0.5 degC (0.18; 3.7 with the
  paper's K, 4.3 without feedforward);
- swap_plant: the Peltier plant within 1 degC on average for 20 <= T_amb <= 60 (0.47), the
  thermal plant far worse with the same K = 0.9 (7.4);
- cosim_day: after the first 10 minutes the core within 0.5 degC of T_set on average (0.22)
  and never more than 6 degC off (3.6, where T_amb crosses T_set), on the 1441 rows of a day.
"""

import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"
sys.path.insert(0, str(EXAMPLES))
from common import T_SET, read_csv  # noqa: E402
from plants import helpers  # noqa: E402

pytest.importorskip("matplotlib")


@pytest.fixture
def run_example(fmu_dir):
    """Runs examples/NAME in CWD with the master and FMUs this suite tests."""
    env = dict(os.environ, THERMOREG_FMU_DIR=str(fmu_dir),
               THERMOREG_BIN=str(helpers.thermoreg_bin()))
    env.pop("DISPLAY", None)
    return lambda name, cwd, *args: _run(env, name, cwd, *args)


def _run(env, name, cwd, *args):
    r = subprocess.run([sys.executable, str(EXAMPLES / name), *map(str, args)], cwd=cwd,
                       env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, f"{name} failed:\n{r.stdout}\n{r.stderr}"
    return r.stdout


def png(path):
    assert path.is_file(), path
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 10_000, path


def test_regulator_fmpy(tmp_path, run_example):
    out = run_example("regulator_fmpy.py", tmp_path)
    assert "generated 2026-" in out  # modelDescription's generationDateAndTime, read by fmpy
    png(tmp_path / "regulator.png")
    r = read_csv(tmp_path / "regulator.csv")
    t = r["time"]
    assert len(t) == 40_001 and t[-1] == pytest.approx(40.0)
    after = t > 1.0
    cross = np.argmax((r["f1"] > r["f2"]) & after)
    assert abs(r["T_core"][cross] - T_SET) < 0.2, r["T_core"][cross]
    for f in ("f1", "f2"):
        assert 30.0 < r[f][after].min() and r[f][after].max() < 60.0, f
    assert np.mean(r["u"][t > 39.0]) > 0.0 > np.mean(r["u"][(t > 1.0) & (t < 2.0)])


def test_cosim_ramp(tmp_path, run_example):
    run_example("cosim_ramp.py", tmp_path)
    png(tmp_path / "ramp.png")
    r = read_csv(tmp_path / "ramp.csv")
    assert len(r["time"]) == 8001 and r["time"][-1] == pytest.approx(800.0)
    window = (r["ambient.T_amb"] >= 30) & (r["ambient.T_amb"] <= 50)
    error = np.mean(np.abs(r["plant.T"][window] - T_SET))
    assert error < 0.5, error
    assert np.all(np.isfinite(r["regulator.u"]))


def test_swap_plant(tmp_path, run_example):
    run_example("swap_plant.py", tmp_path)
    png(tmp_path / "swap.png")
    assert "PeltierPlant.fmu" in (tmp_path / "peltier.ssd").read_text()
    errors = {}
    for name in ("thermal", "peltier"):
        r = read_csv(tmp_path / f"{name}.csv")
        window = (r["ambient.T_amb"] >= 20) & (r["ambient.T_amb"] <= 60)
        errors[name] = np.mean(np.abs(r["plant.T"][window] - T_SET))
    assert errors["peltier"] < 1.0 and errors["thermal"] > 5 * errors["peltier"], errors


def test_cosim_day_reads_the_ambient_from_the_csv(tmp_path, run_example):
    out = run_example("cosim_day.py", tmp_path)
    assert "mean |T - T_set|" in out
    png(tmp_path / "day.png")
    r = read_csv(tmp_path / "day.csv")
    assert len(r["time"]) == 1441 and r["time"][-1] == pytest.approx(86400.0)
    # The regulator saw the CSV's temperatures (rows every 600 s, linear in between): the
    # input column one step after each CSV row, within the 10 ms of ramp between them.
    csv = read_csv(REPO / "systems" / "ambient-day.csv")
    at_rows = np.interp(csv["time"], r["time"], r["regulator.T_amb"])
    assert np.max(np.abs(at_rows - csv["T_amb"])) < 0.01
    settled = r["time"] >= 600
    error = np.abs(r["plant.T"] - T_SET)[settled]
    assert error.mean() < 0.5 and error.max() < 6.0, (error.mean(), error.max())
