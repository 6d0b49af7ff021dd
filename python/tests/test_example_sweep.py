"""examples/sweep_k.py, the parameter-sweep example of the examples folder, runs (in-process:
the Dask paths are tested by test_studies.py) and finds what the full k-sweep study finds:
the mean error of the ramp is smallest near K = alpha/c of the averaged model, and the
feedforward helps (K = 6 against K = 0)."""

import pathlib
import re
import subprocess
import sys

REPO = pathlib.Path(__file__).resolve().parents[2]


def test_the_sweep_example_finds_the_tuned_gain(tmp_path):
    run = subprocess.run([sys.executable, str(REPO / "examples" / "sweep_k.py"), "--in-process"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "sweep.png").stat().st_size > 10_000
    assert any((tmp_path / "sweep").iterdir())
    best = re.search(r"best K on this grid for the mean error: (\S+) \((\S+) degC\); "
                     r"averaged model: K = alpha/c = (\S+)", run.stdout)
    assert best, run.stdout
    k_best, error_best, k_tuned = float(best[1]), float(best[2]), float(best[3])
    # The grid is 0, 2, .., 8: the point nearest alpha/c = 6.14 must be the best one.
    assert k_best == 6.0 and abs(k_tuned - 6.136) < 0.01, run.stdout
    rows = {float(m[1]): float(m[2]) for m in
            re.finditer(r"^\s*(\d+\.\d)\s+(\S+)\s+\S+\s+ok$", run.stdout, re.M)}
    assert sorted(rows) == [0.0, 2.0, 4.0, 6.0, 8.0], run.stdout
    # Without feedforward (K = 0) the error is the paper's ~4.3 degC; tuned, ~0.2 degC.
    assert rows[0.0] > 4.0 and error_best < 0.3, rows
