"""A CSV written by the Rust master (`thermoreg cosim -o`) reads back in fmpy and pandas with
the right types: the time column prints as the grid t0 + n h (`0.7`, not
`0.7000000000000001`), the regulator's spike counters (FMI Integer outputs) are written as
integers (pandas gives them int64 columns; fmpy 0.3's read_csv reads every column as float64),
and the Real columns are floats, the same in both readers.

The master is `$THERMOREG_BIN` (else `release/thermoreg` under the cargo target directory),
the FMUs are in `$THERMOREG_FMU_DIR` (else `fmu/` there): see plants/helpers.py.
"""

import subprocess

import numpy as np
import pytest
from fmpy.util import read_csv

from plants import helpers
from plants.helpers import SYSTEMS

PROJECT_FMUS = ("AmbientProfile", "SpikingRegulator", "ThermalPlant")
SPIKES = [f"regulator.spikes{i}" for i in range(1, 5)]


@pytest.fixture(scope="module")
def master_csv(tmp_path_factory):
    """20 s of the ramp at a 1 ms step, a row every 0.1 s, every output recorded."""
    out = tmp_path_factory.mktemp("csv") / "ramp.csv"
    fmus = helpers.fmu_dir(PROJECT_FMUS)
    cmd = [
        str(helpers.thermoreg_bin()), "cosim", str(SYSTEMS / "thermoregulator.ssd"),
        "--fmu-dir", str(fmus), "--stop", "20", "--step", "0.001",
        "--output-interval", "0.1", "-q", "-o", str(out),
    ]
    done = subprocess.run(cmd, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return out


def test_time_column_prints_as_the_grid(master_csv):
    lines = master_csv.read_text().splitlines()
    times = [line.split(",", 1)[0] for line in lines[1:]]
    assert len(times) == 201
    # Exactly the decimals a user writes: 0.0, 0.1, ..., 20.0.
    assert times == [repr(round(n * 0.1, 10)) for n in range(201)]
    assert "0.7" in times and "0.7000000000000001" not in times


def test_integer_outputs_are_written_as_integers(master_csv):
    lines = master_csv.read_text().splitlines()
    header = lines[0].split(",")
    for name in SPIKES:
        i = header.index(name)
        literals = [line.split(",")[i] for line in lines[1:]]
        assert all(text.isdigit() for text in literals), (name, literals[:5])
    assert int(lines[-1].split(",")[header.index("regulator.spikes1")]) > 0, "the neurons spiked"


def test_fmpy_reads_the_csv(master_csv):
    """fmpy 0.3's read_csv (the FMI cross-check format) reads every column as float64; the
    integer columns come back as whole numbers."""
    data = read_csv(str(master_csv))
    assert data.dtype.names[0] == "time"
    np.testing.assert_array_equal(data["time"], [float(repr(round(n * 0.1, 10))) for n in range(201)])
    for name in SPIKES:
        np.testing.assert_array_equal(data[name], np.round(data[name]), err_msg=name)
    for name in ("plant.T", "regulator.u", "ambient.T_amb"):
        assert data[name].dtype == np.float64, (name, data[name].dtype)


def test_pandas_reads_the_same_types_and_values(master_csv):
    pd = pytest.importorskip("pandas")
    # The python engine parses each number with float(): exact, as fmpy does.
    frame = pd.read_csv(master_csv, engine="python")
    data = read_csv(str(master_csv))
    assert list(frame.columns) == list(data.dtype.names)
    assert len(set(frame.columns)) == len(frame.columns), "no repeated column"
    for name in SPIKES:
        assert pd.api.types.is_integer_dtype(frame[name]), (name, frame[name].dtype)
    for name in frame.columns:
        # Full precision: pandas' round-trip parser and fmpy's give the same f64s.
        np.testing.assert_array_equal(frame[name].to_numpy(), data[name], err_msg=name)
    assert pd.api.types.is_float_dtype(frame["plant.T"])


def test_a_direct_feedthrough_output_belongs_to_its_row(tmp_path):
    """PeltierPlant's current I = clamp(V_out, -V_max, V_max) / R_el depends directly on its
    input V_out (ModelStructure: I's dependencies name V_out). The master sets the inputs of
    a row's time before reading I for it, so each row holds I of the V_out at that time,
    computed here from the input table (V_max = 12 V, R_el = 2 Ohm: the start values). fmpy
    0.3's simulate_fmu records the outputs fmi2DoStep(t_n, h) left, before it sets the inputs
    of t_n+1: its I at t_n+1 is the master's at t_n. The temperatures, which depend on no
    input, are the same row for row (1e-12: both masters make the same calls on them; the
    extra fmi2SetReal of the same V_out before the master's reading changes no state)."""
    from fmpy import simulate_fmu

    fmus = helpers.fmu_dir(("PeltierPlant",))
    path = fmus / "PeltierPlant.fmu"
    step, stop = 0.1, 3.0
    table = np.array([(0.0, 0.0, 20.0), (1.0, 20.0, 20.0), (2.0, -6.0, 25.0), (3.0, 4.0, 25.0)],
                     dtype=[("time", float), ("V_out", float), ("T_amb", float)])
    inputs = tmp_path / "in.csv"
    rows = "".join(f"{t!r},{v!r},{a!r}\n" for t, v, a in table.tolist())
    inputs.write_text("time,V_out,T_amb\n" + rows)
    out = tmp_path / "peltier.csv"
    done = subprocess.run(
        [str(helpers.thermoreg_bin()), "cosim", str(path), "--step", repr(step), "--stop",
         repr(stop), "--input", str(inputs), "-q", "-o", str(out)],
        capture_output=True, text=True,
    )
    assert done.returncode == 0, done.stderr
    ours = read_csv(str(out))
    theirs = simulate_fmu(str(path), fmi_type="CoSimulation", step_size=step,
                          output_interval=step, stop_time=stop, input=table)
    assert len(ours) == len(theirs) == 31
    current = np.clip(np.interp(ours["time"], table["time"], table["V_out"]), -12.0, 12.0) / 2.0
    assert np.max(np.abs(ours["I"] - current)) <= 1e-12
    assert np.any(ours["I"] == 6.0) and np.any(ours["I"] < 0), "the clamp and a sign change"
    # To 1e-12: fmpy's times are running sums a few ulps off the grid, where the table's
    # 20 V/s slope over 2 Ohm moves I by about 1e-15.
    assert np.max(np.abs(ours["I"][:-1] - theirs["I"][1:])) <= 1e-12
    assert ours["I"][0] == theirs["I"][0]
    assert np.max(np.abs(ours["I"] - theirs["I"])) > 1, "fmpy's I lags: the test sees it"
    for name in ("T", "T_hs"):
        assert np.max(np.abs(ours[name] - theirs[name])) <= 1e-12, name
