"""The master's Model Exchange solver (`thermoreg cosim X.fmu --interface me`) against fmpy's
`simulate_fmu(..., fmi_type='ModelExchange')` with CVode, on the Modelica Reference FMUs
(../shared/peers/reference-fmus-fmi2; skipped with a message when absent).

Both run at rtol 1e-10 (ours: atol 1e-12; fmpy's CVode: abstol = rtol * nominal = 1e-10).
cosim/tests/model_exchange.rs shows our solution within 1e-11 of the closed forms (Dahlquist,
the bounce times of BouncingBall) and within 4e-10 of a Runge-Kutta run at 1e-4 s
(VanDerPol), so what differs here is CVode's global error, which CVode controls only per
step (measured: Dahlquist 8e-10, VanDerPol 1.4e-7, bounce times 7e-9 with the later bounces
worst, and so v after them 5.4e-8 = e g times that). The tolerances below are ten times those, room for another SUNDIALS
build; a wrong event direction, state order or a time shift of one row moves the values by
1e-3 or more.

fmpy writes two rows at each event (before and after it) and rows at the event times
between the grid points: the comparison takes fmpy's rows on the output grid, the last one
at each time (our rows at an event instant show the values after it), and BouncingBall's
bounce times as the times of fmpy's event rows. Stair asks to terminate in the event
iteration of its time event at t = 9 s: fmpy's last row shows the counter before that
iteration (9), ours after it (10, what the FMU reports at its end); the rows before agree.
"""

import os
import pathlib
import subprocess

import numpy as np
import pytest
from fmpy import simulate_fmu

REPO = pathlib.Path(__file__).resolve().parents[2]
_CANDIDATES = (REPO.parent / "shared" / "peers", pathlib.Path("/work/shared/peers"))
PEERS = next((p for p in _CANDIDATES if p.is_dir()), _CANDIDATES[0])
REFERENCE = PEERS / "reference-fmus-fmi2"

RTOL = 1e-10
TOLERANCE = {"Dahlquist": 1e-8, "VanDerPol": 1e-6, "BouncingBall": 1e-6}
BOUNCE_TOLERANCE = 1e-7
STEP = {"Dahlquist": 0.1, "VanDerPol": 0.1, "BouncingBall": 0.01, "Stair": 0.2}

pytestmark = pytest.mark.skipif(
    not REFERENCE.is_dir(),
    reason=f"{REFERENCE} is absent (the Reference FMUs are test inputs outside the project)",
)


def fmu(name):
    path = REFERENCE / f"{name}.fmu"
    if not path.is_file():
        pytest.skip(f"{path} is absent")
    return path


def ours(thermoreg_bin, path, tmp_path, step):
    out = tmp_path / f"{path.stem}.csv"
    done = subprocess.run(
        [str(thermoreg_bin), "cosim", str(path), "--interface", "me", "--rtol", str(RTOL),
         "--atol", "1e-12", "--step", str(step), "-o", str(out)],
        capture_output=True,
        text=True,
        env={k: v for k, v in os.environ.items() if k != "THERMOREG_FMU_DIR"},
    )
    assert done.returncode == 0, done.stderr
    return np.genfromtxt(out, delimiter=",", names=True, deletechars="")


def fmpy_me(path, step):
    result = simulate_fmu(str(path), fmi_type="ModelExchange", solver="CVode",
                          relative_tolerance=RTOL, output_interval=step)
    t = result["time"]
    on_grid = np.abs(t / step - np.round(t / step)) < 1e-6
    last_at_time = np.append(t[1:] != t[:-1], True)
    return result, result[on_grid & last_at_time]


@pytest.mark.parametrize("name", ["Dahlquist", "VanDerPol", "BouncingBall", "Stair"])
def test_model_exchange_run_agrees_with_fmpy_cvode(thermoreg_bin, tmp_path, name):
    path = fmu(name)
    step = STEP[name]
    mine = ours(thermoreg_bin, path, tmp_path, step)
    _, theirs = fmpy_me(path, step)
    assert len(mine) == len(theirs), (len(mine), len(theirs))
    if name == "Stair":
        assert mine["time"][-1] == theirs["time"][-1] == 9.0
        assert (mine["counter"][-1], theirs["counter"][-1]) == (10, 9)
        mine, theirs = mine[:-1], theirs[:-1]
    assert np.allclose(mine["time"], theirs["time"], rtol=0, atol=1e-9)
    for column in mine.dtype.names[1:]:
        worst = np.max(np.abs(mine[column].astype(float) - theirs[column].astype(float)))
        # Stair's counter is an Integer: equal.
        assert worst <= TOLERANCE.get(name, 0.0), f"{column}: {worst:.3e} from fmpy"


def test_bouncing_ball_bounces_when_fmpy_does(thermoreg_bin, tmp_path):
    path = fmu("BouncingBall")
    mine = ours(thermoreg_bin, path, tmp_path, 0.01)
    result, _ = fmpy_me(path, 0.01)
    t = result["time"]
    theirs = t[1:][t[1:] == t[:-1]]
    # Ours from the rows: the flight from the row before a bounce is a parabola, its root
    # the bounce (cosim/tests/model_exchange.rs checks these against the closed form).
    g, h, v = 9.81, mine["h"], mine["v"]
    bounces = [mine["time"][i] + (v[i] + np.sqrt(v[i] ** 2 + 2 * g * h[i])) / g
               for i in range(len(v) - 1) if v[i + 1] > v[i] + 1e-9]
    assert len(bounces) == len(theirs) == 11, (bounces, theirs)
    assert np.max(np.abs(np.array(bounces) - theirs)) <= BOUNCE_TOLERANCE
