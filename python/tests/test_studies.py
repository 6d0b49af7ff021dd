"""thermoreg.studies: specs refused before anything runs, Dask equals in-process, failures as
rows, resume, and a real scheduler/worker cluster that loses a worker mid-study."""

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import thermoreg
from thermoreg import studies

BIN = Path(sys.executable).parent

# A short ramp: T_amb from 0 to 80 degC in 40 s instead of 800 s, so T_amb crosses the paper's
# 30..50 window (error metrics) in 10 s; each run takes about 30 ms of master time.
SHORT = """
name = "short-k"
[run]
system = "thermoregulator"
stop = 40.0
step = 0.001
output_interval = 0.05
[run.set]
"ambient.t_end" = 40.0
"""


def write_spec(tmp_path, body, name="spec.toml"):
    path = tmp_path / name
    path.write_text(body)
    return path


def k_grid(n):
    return SHORT + f"""
[parameters."regulator.K"]
grid = {{ start = 0.0, stop = {0.25 * (n - 1)}, step = 0.25 }}
[metrics]
compute = ["error_mean_30_50", "error_max_30_50", "T_end", "spikes", "ripple"]
"""


def comparable(table):
    # wall_time is the only column that may differ between two executions of the same runs.
    return table.drop(columns=["wall_time"]).sort_values("run_id").reset_index(drop=True)


# --- specs refused before anything runs -------------------------------------------------

BAD_SPECS = {
    "unknown-parameter": (k_grid(2).replace('"regulator.K"]', '"regulator.Kx"]'),
                          "parameters.'regulator.Kx'", "unknown parameter 'Kx'"),
    "unknown-system": (k_grid(2).replace('system = "thermoregulator"', 'system = "nosuch"'),
                       "run.system", "unknown system 'nosuch'"),
    "negative-tolerance": (SHORT + """
[sampling]
method = "random"
samples = 4
seed = 1
[parameters."regulator.R1"]
distribution = "uniform"
tolerance = -0.01
""", "parameters.'regulator.R1'.tolerance", "must be non-negative"),
    "malformed-toml": (k_grid(2).replace("stop = 40.0", "stop = = 40.0"), "malformed TOML",
                       "line 5"),
    "unknown-metric": (k_grid(2).replace('"ripple"]', '"ripples"]'), "metrics.compute",
                       "did you mean 'ripple'"),
}


@pytest.mark.parametrize("case", list(BAD_SPECS))
def test_a_bad_spec_is_refused_naming_the_file_and_the_key(tmp_path, case):
    body, key, message = BAD_SPECS[case]
    path = write_spec(tmp_path, body)
    with pytest.raises(studies.SpecError) as e:
        studies.load_spec(path)
    text = str(e.value)
    assert text.startswith(f"{path}: "), text
    assert key in text and message in text, text
    # The command refuses it too, and runs nothing: no output folder appears.
    out = tmp_path / "out"
    p = subprocess.run([BIN / "thermoreg-study", path, "--out", out], capture_output=True,
                       text=True)
    assert p.returncode == 2
    assert str(path) in p.stderr and key in p.stderr
    assert not out.exists()


# --- Dask ------------------------------------------------------------------------------


def test_local_cluster_of_two_workers_equals_in_process_bit_for_bit(tmp_path):
    from dask.distributed import Client, LocalCluster

    spec = studies.load_spec(write_spec(tmp_path, k_grid(20)))
    runs = studies.expand(spec)
    assert len(runs) == 20
    one_by_one = pd.DataFrame([studies.run_one(spec, i, v) for i, v in enumerate(runs)])
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        result = studies.run_study(spec, tmp_path / "dask", client=client, progress=False)
        # The runs really went to both worker processes.
        assert len(client.scheduler_info()["workers"]) == 2
    table = result.table
    assert result.ran == 20 and (table["status"] == "ok").all()
    pd.testing.assert_frame_equal(comparable(table), comparable(one_by_one), check_exact=True,
                                  check_dtype=False)
    # Not a constant table: K changes the error (feedforward, paper section IV-B).
    assert table["error_mean_30_50"].nunique() == 20
    assert (tmp_path / "dask" / "results.parquet").exists()


def test_a_failing_run_is_a_row_with_its_error(tmp_path):
    body = SHORT + """
[parameters."regulator.R1"]
values = [39e3, -1.0, 47e3]
[metrics]
compute = ["T_end", "spikes"]
"""
    spec = studies.load_spec(write_spec(tmp_path, body))
    result = studies.run_study(spec, tmp_path / "out", in_process=True, progress=False)
    t = result.table
    assert list(t["status"]) == ["ok", "failed", "ok"]
    assert "invalid parameter `R1` = -1: outside its range [0.001, 1e12] Ohm" in t["error"][1]
    assert np.isnan(t["T_end"][1]) and np.isfinite(t["T_end"][[0, 2]]).all()
    assert result.failed == 1


def test_resume_after_an_interrupted_study_runs_only_the_missing_runs(tmp_path):
    spec_path = write_spec(tmp_path, k_grid(40))
    out = tmp_path / "out"
    # A real interruption: the command is SIGKILLed once it has written a part or two.
    p = subprocess.Popen([BIN / "thermoreg-study", spec_path, "--out", out, "--in-process",
                          "--flush-every", "0", "--no-progress"], stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if len(list((out / "runs").glob("part-*.parquet"))) >= 3:
            break
        time.sleep(0.01)
    p.send_signal(signal.SIGKILL)
    p.wait()
    spec = studies.load_spec(spec_path)
    before = studies.read_parts(out, spec)
    assert 3 <= len(before) < 40, len(before)
    result = studies.run_study(spec, out, in_process=True, progress=False)
    assert result.ran == 40 - len(before)
    assert sorted(result.table["run_id"]) == list(range(40))
    # The rows written before the interruption were kept, not recomputed.
    kept = result.table.set_index("run_id").loc[before["run_id"]]
    assert np.array_equal(kept["wall_time"].to_numpy(), before["wall_time"].to_numpy())
    # A second resume has nothing left to do.
    assert studies.run_study(spec, out, in_process=True, progress=False).ran == 0


def test_a_different_spec_is_not_mixed_into_a_table(tmp_path):
    out = tmp_path / "out"
    studies.run_study(studies.load_spec(write_spec(tmp_path, k_grid(2))), out, in_process=True,
                      progress=False)
    other = studies.load_spec(write_spec(tmp_path, k_grid(3), "other.toml"))
    with pytest.raises(RuntimeError, match="another spec"):
        studies.run_study(other, out, in_process=True, progress=False)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_real_cluster_finishes_a_study_after_a_worker_is_killed(tmp_path):
    from dask.distributed import Client

    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = dict(os.environ, DASK_DISTRIBUTED__WORKER__DAEMON="False")
    procs = [subprocess.Popen([BIN / "dask", "scheduler", "--host", "127.0.0.1", "--port",
                               str(port), "--no-dashboard"], stderr=subprocess.DEVNULL, env=env)]
    try:
        # --no-nanny: each worker is one process, the one that gets SIGKILLed (no nanny to
        # restart it).
        workers = [subprocess.Popen([BIN / "dask", "worker", address, "--nthreads", "1",
                                     "--no-nanny", "--no-dashboard"],
                                    stderr=subprocess.DEVNULL, env=env) for _ in range(2)]
        procs += workers
        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=60)
        spec_path = write_spec(tmp_path, k_grid(40).replace("stop = 40.0", "stop = 120.0")
                               .replace('"ambient.t_end" = 40.0', '"ambient.t_end" = 120.0'))
        out = tmp_path / "out"
        study = subprocess.Popen([BIN / "thermoreg-study", spec_path, "--out", out,
                                  "--scheduler", address, "--flush-every", "0",
                                  "--no-progress"], stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and study.poll() is None:
            parts = list((out / "runs").glob("part-*.parquet"))
            if len(parts) >= 5:
                break
            time.sleep(0.01)
        assert study.poll() is None, "the study ended before a worker could be killed"
        workers[0].send_signal(signal.SIGKILL)
        workers[0].wait()
        _, stderr = study.communicate(timeout=300)
        assert study.returncode == 0, stderr
        table = pd.read_parquet(out / "results.parquet")
        assert sorted(table["run_id"]) == list(range(40))
        assert (table["status"] == "ok").all()
        # Every run once in the streamed parts too (a run lost with the worker was redone
        # elsewhere, and its result written once).
        parts = pd.concat([pd.read_parquet(p) for p in (out / "runs").glob("part-*.parquet")])
        assert parts["run_id"].value_counts().max() == 1 and len(parts) == 40
    finally:
        for p in procs:
            if p.poll() is None:
                p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def test_random_samples_are_seeded_and_prefix_stable(tmp_path):
    body = SHORT + """
[sampling]
method = "random"
samples = {n}
seed = 7
[parameters."regulator.R1"]
distribution = "uniform"
tolerance = 0.01
[parameters."regulator.C1"]
distribution = "normal"
tolerance = 0.05
[metrics]
compute = ["t_set"]
"""
    small = studies.expand(studies.load_spec(write_spec(tmp_path, body.format(n=10), "a.toml")))
    large = studies.expand(studies.load_spec(write_spec(tmp_path, body.format(n=5000), "b.toml")))
    assert small == large[:10]
    r1 = np.array([r["regulator.R1"] for r in large])
    # Uniform within +-1 % of Table I's 39 kOhm, filling it: mean and sd of U(a, b).
    assert r1.min() >= 39e3 * 0.99 and r1.max() <= 39e3 * 1.01
    assert abs(r1.mean() / 39e3 - 1) < 4 * 0.01 / np.sqrt(3 * 5000)
    c1 = np.array([r["regulator.C1"] for r in large]) / 0.047e-6 - 1
    assert abs(c1.std() - 0.05) < 4 * 0.05 / np.sqrt(2 * 5000)
