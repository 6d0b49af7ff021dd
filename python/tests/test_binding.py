"""thermoreg.cosim / tune / set_point / fmu against the command line tool and fmpy."""

import csv
import io
import json
import threading
import time

import numpy as np
import pytest

import thermoreg
from conftest import REPO, run_cli

SYSTEM = REPO / "systems" / "thermoregulator.ssd"


def read_cli_csv(text):
    # The CLI writes each f64 with Rust's `{:?}`, the shortest text that reads back to the same
    # double, so float() recovers its numbers exactly.
    rows = list(csv.reader(io.StringIO(text)))
    return rows[0], np.array([[float(x) for x in r] for r in rows[1:]])


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel", "adaptive"])
def test_cosim_equals_the_cli_bit_for_bit(cli, tmp_path, algorithm):
    settings = dict(stop=30.0, step=0.001, output_interval=0.01)
    variables = ["ambient.T_amb", "plant.T", "regulator.u", "regulator.V_out", "regulator.spikes1"]
    overrides = {"regulator.K": 1.3, "ambient.t_end": 30.0, "plant.T_start": 22.5}
    out = tmp_path / "cli.csv"
    p = run_cli(cli, "cosim", SYSTEM, "--stop", settings["stop"], "--step", settings["step"],
                "--output-interval", settings["output_interval"], "--algorithm", algorithm,
                "--vars", ",".join(variables), "--output", out, "--fmu-dir", thermoreg.fmu_dir(),
                *[a for k, v in overrides.items() for a in ("--set", f"{k}={v!r}")])
    assert p.returncode == 0, p.stderr
    header, table = read_cli_csv(out.read_text())
    r = thermoreg.cosim(SYSTEM, settings["stop"], settings["step"], algorithm=algorithm,
                        set=overrides, vars=variables, output_interval=settings["output_interval"])
    assert header == ["time"] + r.columns
    assert r.values.shape == (3001, len(variables))
    # Bit for bit: equal arrays of doubles, not close ones. Time is the exception: the CSV
    # prints each communication point as its grid decimal (0.47, where the f64 t0 + n h is
    # 0.47000000000000003), the binding returns the f64 the master stepped to.
    np.testing.assert_allclose(table[:, 0], r.time, rtol=0, atol=1e-12)
    assert np.array_equal(table[:, 1:], r.values)
    # And the run did something: the ramp moves T, the regulator spikes.
    assert r["regulator.spikes1"][-1] > 100
    assert np.ptp(r["plant.T"]) > 1.0


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(vars=["plant.Tx"]),
        dict(set={"regulator.Kx": 1.0}),
        dict(set={"regulator.R1": -1.0}),
    ],
    ids=["unknown-variable", "unknown-parameter", "invalid-parameter"],
)
def test_master_errors_are_exceptions_with_the_cli_message(cli, kwargs):
    args = ["cosim", SYSTEM, "--stop", 1, "--step", 0.001, "--fmu-dir", thermoreg.fmu_dir()]
    for v in kwargs.get("vars", []):
        args += ["--vars", v]
    for k, v in kwargs.get("set", {}).items():
        args += ["--set", f"{k}={v!r}"]
    p = run_cli(cli, *args)
    assert p.returncode != 0
    # The CLI's stderr may start with the FMU's log lines (its logger prints them); the error
    # itself follows its prefix.
    prefix = "thermoreg: error: "
    assert prefix in p.stderr, p.stderr
    with pytest.raises(thermoreg.CosimError) as e:
        thermoreg.cosim(SYSTEM, 1.0, 0.001, **kwargs)
    assert str(e.value) == p.stderr.split(prefix, 1)[1].rstrip("\n")


def test_a_malformed_set_is_a_value_error_with_the_cli_message():
    with pytest.raises(ValueError, match="'K' is not COMPONENT.VARIABLE"):
        thermoreg.cosim(SYSTEM, 1.0, 0.001, set=["K=1"])


def test_the_gil_is_released_while_the_master_runs():
    # If the master held the GIL, this thread could not count while cosim runs in another.
    done = threading.Event()

    def run():
        thermoreg.cosim("thermoregulator", 60.0, 0.001, vars=["plant.T"])
        done.set()

    worker = threading.Thread(target=run)
    n = 0
    worker.start()
    t0 = time.perf_counter()
    while not done.is_set():
        n += 1
    elapsed = time.perf_counter() - t0
    worker.join()
    assert elapsed > 0.02
    # A held GIL is given up every 5 ms at best (sys.getswitchinterval): a few hundred
    # iterations. A free interpreter counts millions in the same time.
    assert n > 100_000, (n, elapsed)


def test_dataframe_and_shipped_system_by_name():
    frame = thermoreg.cosim("thermoregulator", 2.0, 0.001, vars=["plant.T"],
                            output_interval=0.5, dataframe=True)
    assert list(frame.columns) == ["time", "plant.T"]
    assert frame["time"].tolist() == [0.0, 0.5, 1.0, 1.5, 2.0]
    assert frame["plant.T"].iloc[0] == 20.0  # T(0) of the ramp scenario (DESIGN.md 4)


def test_shipped_fmus_simulate_in_fmpy():
    import fmpy
    from fmpy.validation import validate_fmu

    for name in thermoreg.FMUS:
        path = thermoreg.fmu(name)
        assert path.is_file() and path.parent == thermoreg.fmu_dir()
        assert validate_fmu(str(path)) == []
    r = fmpy.simulate_fmu(str(thermoreg.fmu("SpikingRegulator")), stop_time=1.0,
                          output_interval=1e-3, start_values={"T_core": 30.0, "T_amb": 30.0},
                          output=["spikes1", "u"])
    # T_core = 30 < T_set: the cold neuron 2 drives u below zero; neuron 1 spikes (DESIGN.md 1).
    assert r["spikes1"][-1] > 10
    assert r["u"][-1] < 0
    with pytest.raises(FileNotFoundError, match="shipped"):
        thermoreg.fmu("Nope")


def test_tune_equals_the_cli_tune(cli):
    p = run_cli(cli, "tune", "--json")
    assert p.returncode == 0, p.stderr
    expected = json.loads(p.stdout)
    t = thermoreg.tune()
    assert t["t_set"] == expected["t_set_c"]
    assert t["c"] == expected["c_per_s"]
    assert t["K"] == expected["k_tuned"]
    assert t["gate_crossing"] == expected["gate_crossing_c"]
    assert len(t["t"]) == 81 and t["t"][0] == 0.0 and t["t"][-1] == 80.0


# Scatter of set_point's T_set under changes of a part too small to matter (R25 by 1e-7..1e-6,
# relative): sd 0.006 degC, range 0.017 degC over 12 evaluations (measured). Near T_set the
# warm and cold neurons fire at almost equal rates and a level's mean depends on their phase
# (DESIGN.md 3.9), which any change reshuffles.
SET_POINT_SCATTER = 0.006


@pytest.mark.parametrize("parts", [{}, {"R25": 470e3 * 1.01}, {"C1": 0.047e-6 * 1.05}],
                         ids=["TableI", "R25+1%", "C1+5%"])
def test_set_point_equals_the_full_averaged_model(parts):
    # set_point samples u every 1 ms, tune() every 0.1 ms, on the same exact trajectory: only
    # the levels' trapezoidal means differ (measured: 5e-5 and 2e-3 degC for the first two).
    quick = thermoreg.set_point(parts)
    full = thermoreg.tune(parts)
    assert abs(quick["t_set"] - full["t_set"]) < 0.01
    assert abs(quick["K"] - full["K"]) / full["K"] < 0.005


def test_set_point_moves_with_the_parts():
    nominal = thermoreg.set_point()["t_set"]
    # A more resistive thermistor reads colder: T_set moves up; a larger R1 lowers the warm
    # neurons' gate voltage (eq. gate1), so they balance the cold ones at a lower T.
    assert thermoreg.set_point({"R25": 470e3 * 1.01})["t_set"] - nominal > 10 * SET_POINT_SCATTER
    assert nominal - thermoreg.set_point({"R1": 39e3 * 1.01})["t_set"] > 10 * SET_POINT_SCATTER
    # The analytic gate crossing moves the same way (it ignores the spiking, so not as far).
    assert thermoreg.gate_crossing({"R25": 470e3 * 1.01}) > thermoreg.gate_crossing()


def test_set_point_refuses_bad_parts():
    with pytest.raises(thermoreg.AveragedModelError, match=r"`R1` = -5: outside its range \[0.001, 1e12\] Ohm"):
        thermoreg.set_point({"R1": -5.0})
    with pytest.raises(KeyError, match="unknown parameter 'R11'"):
        thermoreg.set_point({"R11": 1.0})


def test_the_fmpy_benchmark_loop_runs_the_same_system_as_the_master():
    # bench_studies.py compares the binding with an fmpy loop: it must be the same run (same
    # parameters, same Jacobi order of get/set/doStep), or the speed ratio means nothing.
    import importlib.util

    path = REPO / "python" / "benchmarks" / "bench_studies.py"
    loaded = importlib.util.spec_from_file_location("bench_studies", path)
    bench = importlib.util.module_from_spec(loaded)
    loaded.loader.exec_module(bench)
    t_fmpy = bench.fmpy_ramp(6.0, 2.0)
    r = thermoreg.cosim("thermoregulator", 2.0, 0.001,
                        set={"regulator.K": 6.0, "regulator.model": 1}, vars=["plant.T"])
    assert t_fmpy == r["plant.T"][-1]
    assert t_fmpy != 20.0
