"""thermoreg.cosim's Model Exchange, String columns, inputs, single FMUs and model-description
checks against the command line tool (bit for bit) and, for Model Exchange, against fmpy's
CVode and closed forms.

The Modelica Reference FMUs (/work/shared/peers/reference-fmus-fmi2, outside the project)
are test inputs; the tests that need them are skipped with a message when they are absent.
"""

import csv
import io
import math
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import thermoreg
from conftest import REPO, run_cli

SYSTEM = REPO / "systems" / "thermoregulator.ssd"
DAY = REPO / "systems" / "thermoregulator-day.ssd"
DAY_INPUT = REPO / "systems" / "ambient-day.csv"
_PEERS = [REPO.parent / "shared" / "peers", Path("/work/shared/peers")]
REFERENCE = next((p for p in _PEERS if p.is_dir()), _PEERS[0]) / "reference-fmus-fmi2"
#: A String with what CSV must quote (RFC 4180): a comma and double quotes.
AWKWARD = 'a, "quoted" text'
PREFIX = "thermoreg: error: "


def reference(name):
    path = REFERENCE / f"{name}.fmu"
    if not path.is_file():
        pytest.skip(f"{path} is absent (the Reference FMUs are test inputs outside the project)")
    return path


def edited_fmu(fmu, out, old, new):
    """A copy of `fmu` at `out` whose modelDescription.xml has `old` replaced by `new` once
    (the binaries untouched)."""
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                assert old in text, old
                data = text.replace(old, new, 1).encode()
            dst.writestr(item, data)


def cli_run(cli, *args):
    """The CLI's CSV as (header, rows of str); the run must succeed."""
    p = run_cli(cli, "cosim", *args, "-q")
    assert p.returncode == 0, p.stderr
    rows = list(csv.reader(io.StringIO(p.stdout)))
    return rows[0], rows[1:]


def cli_error(cli, *args):
    p = run_cli(cli, "cosim", *args)
    assert p.returncode != 0
    assert PREFIX in p.stderr, p.stderr
    return p.stderr.split(PREFIX, 1)[1].rstrip("\n")


def assert_same(header, rows, r):
    """The binding's result equals the CLI's CSV: the same columns; every number the same
    double (the CSV prints each f64 as the shortest text that reads back to it); Strings the
    same text. Time within 1e-12: the CSV prints the grid decimal (0.7 for 7 * 0.1)."""
    assert header == ["time"] + r.columns
    assert len(rows) == len(r)
    np.testing.assert_allclose([float(row[0]) for row in rows], r.time, rtol=0, atol=1e-12)
    for j, (name, ty) in enumerate(zip(r.columns, r.types)):
        theirs = [row[j + 1] for row in rows]
        if ty == "String":
            assert list(r[name]) == theirs, name
        else:
            assert np.array_equal(np.array(theirs, dtype=float), r[name]), name


# --- Model Exchange -------------------------------------------------------------------------


@pytest.mark.parametrize(
    "solver", [{}, {"rtol": 1e-6, "atol": 1e-8, "max_step": 0.05}], ids=["defaults", "options"]
)
def test_model_exchange_equals_the_cli_bit_for_bit(cli, solver):
    variables = ["ambient.T_amb", "plant.T", "regulator.u", "regulator.spikes1"]
    flags = [a for k, v in solver.items() for a in (f"--{k.replace('_', '-')}", v)]
    header, rows = cli_run(cli, SYSTEM, "--interface", "me", "--stop", 20, "--step", 0.1,
                           "--vars", ",".join(variables), "--set", "regulator.K=1.3",
                           "--fmu-dir", thermoreg.fmu_dir(), *flags)
    r = thermoreg.cosim(SYSTEM, 20.0, 0.1, interface="me", vars=variables,
                        set={"regulator.K": 1.3}, **solver)
    assert_same(header, rows, r)
    # The run did something: the ramp warms the plant, the regulator spikes.
    assert r["regulator.spikes1"][-1] > 10 and np.ptp(r["plant.T"]) > 1.0
    # And it is not the Co-Simulation run (the master integrated the FMUs' ODEs itself).
    cs = thermoreg.cosim(SYSTEM, 20.0, 0.1, vars=variables, set={"regulator.K": 1.3})
    assert not np.array_equal(cs["plant.T"], r["plant.T"])


def test_the_solver_options_change_the_model_exchange_run():
    loose = thermoreg.cosim("thermoregulator", 10.0, 0.1, interface="me", vars=["plant.T"],
                            rtol=1e-4, atol=1e-6)
    tight = thermoreg.cosim("thermoregulator", 10.0, 0.1, interface="me", vars=["plant.T"])
    assert loose.steps < tight.steps
    assert not np.array_equal(loose["plant.T"], tight["plant.T"])


def test_model_exchange_refusals(cli):
    with pytest.raises(ValueError, match="rtol is an option of the Model Exchange solver"):
        thermoreg.cosim(SYSTEM, 1.0, 0.1, rtol=1e-6)
    with pytest.raises(ValueError, match="unknown interface 'fmi3'"):
        thermoreg.cosim(SYSTEM, 1.0, 0.1, interface="fmi3")
    # The master's own refusal, in its words.
    expected = cli_error(cli, SYSTEM, "--interface", "me", "--algorithm", "gauss-seidel",
                         "--stop", 1, "--step", 0.1, "--fmu-dir", thermoreg.fmu_dir())
    with pytest.raises(thermoreg.CosimError) as e:
        thermoreg.cosim(SYSTEM, 1.0, 0.1, "gauss-seidel", interface="me")
    assert str(e.value) == expected


#: fmpy's CVode against ours at rtol 1e-10, from tests/python/test_master_model_exchange.py,
#: which explains them: CVode's global error measured there (Dahlquist 8e-10, VanDerPol
#: 1.4e-7, BouncingBall 5.4e-8), times ten.
FMPY_TOLERANCE = {"Dahlquist": 1e-8, "VanDerPol": 1e-6, "BouncingBall": 1e-6}
FMPY_STEP = {"Dahlquist": 0.1, "VanDerPol": 0.1, "BouncingBall": 0.01}


@pytest.mark.parametrize("name", sorted(FMPY_TOLERANCE))
def test_model_exchange_of_a_single_fmu_agrees_with_the_cli_and_fmpy(cli, name):
    from fmpy import simulate_fmu

    path, step = reference(name), FMPY_STEP[name]
    header, rows = cli_run(cli, path, "--interface", "me", "--rtol", 1e-10, "--atol", 1e-12,
                           "--step", step)
    r = thermoreg.cosim(path, step=step, interface="me", rtol=1e-10, atol=1e-12)
    assert_same(header, rows, r)
    theirs = simulate_fmu(str(path), fmi_type="ModelExchange", solver="CVode",
                          relative_tolerance=1e-10, output_interval=step)
    # fmpy writes two rows at an event (before, after) and rows at event times off the grid:
    # take its rows on the grid, the last one at each time (ours show the values after).
    t = theirs["time"]
    on_grid = np.abs(t / step - np.round(t / step)) < 1e-6
    last_at_time = np.append(t[1:] != t[:-1], True)
    theirs = theirs[on_grid & last_at_time]
    assert len(theirs) == len(r)
    np.testing.assert_allclose(theirs["time"], r.time, rtol=0, atol=1e-9)
    for column in r.columns:
        worst = np.max(np.abs(theirs[column] - r[column]))
        assert worst <= FMPY_TOLERANCE[name], f"{column}: {worst:.3e} from fmpy"


def test_model_exchange_of_dahlquist_is_the_closed_form():
    # dx/dt = -k x, x(0) = 1, k = 1 (the FMU's start values): x = exp(-t). DOPRI5 at rtol
    # 1e-10, atol 1e-12 over 10 s keeps the global error near the tolerance times the number
    # of steps' growth; cosim/tests/model_exchange.rs measures 1e-11. 1e-9 leaves room and
    # is far below a wrong sign of k (1e-1) or a row shifted by one step (1e-2).
    r = thermoreg.cosim(reference("Dahlquist"), interface="me", rtol=1e-10, atol=1e-12)
    assert len(r) == 101 and r.time[-1] == 10.0  # the DefaultExperiment: 0..10 s by 0.1 s
    assert np.max(np.abs(r["x"] - np.exp(-r.time))) < 1e-9


#: The project's ThermalPlant (eq. 1: dT/dt = alpha (T_amb - T) - gain V_out) at its start
#: values alpha = gain = 2, T_start = 25 degC.
ALPHA, GAIN, T_START = 2.0, 2.0, 25.0


def test_model_exchange_of_the_plant_is_the_closed_form_and_agrees_with_fmpy():
    from fmpy import simulate_fmu

    # Constant inputs: T relaxes to T_amb - gain V / alpha with rate alpha.
    inputs = {"T_amb": 30.0, "V_out": 0.5}
    rest = inputs["T_amb"] - GAIN * inputs["V_out"] / ALPHA
    exact = lambda t: rest + (T_START - rest) * np.exp(-ALPHA * t)  # noqa: E731
    plant = thermoreg.fmu("ThermalPlant")
    r = thermoreg.cosim(plant, 5.0, 0.1, interface="me", rtol=1e-10, atol=1e-12, set=inputs,
                        vars=["T"])
    # Measured 4.0e-10 (DOPRI5's global error at rtol 1e-10 on T ~ 27); a rate or a sign
    # wrong, or a row off by a step, is 1e-2 or more.
    assert np.max(np.abs(r["T"] - exact(r.time))) < 5e-9
    theirs = simulate_fmu(str(plant), fmi_type="ModelExchange", solver="CVode",
                          relative_tolerance=1e-10, output_interval=0.1, stop_time=5.0,
                          start_values=inputs, output=["T"])
    # No events, so fmpy's rows are the grid. CVode's own global error here is 4.8e-8
    # (measured against the closed form); ten times it, as for the Reference FMUs.
    assert np.array_equal(theirs["time"], r.time)
    assert np.max(np.abs(theirs["T"] - r["T"])) < 5e-7


def test_model_exchange_interpolates_a_continuous_input():
    # T_amb a ramp a + b t from the input table (two rows, interpolated between them),
    # V_out constant: T = a + b t - (b + gain V) / alpha + (T0 - that at 0) exp(-alpha t).
    a, b, v = 20.0, 4.0, 0.5
    feed = np.array([(0.0, a, v), (5.0, a + 5.0 * b, v)],
                    dtype=[("time", "f8"), ("T_amb", "f8"), ("V_out", "f8")])
    particular = lambda t: a + b * t - (b + GAIN * v) / ALPHA  # noqa: E731
    r = thermoreg.cosim(thermoreg.fmu("ThermalPlant"), 5.0, 0.1, interface="me", rtol=1e-10,
                        atol=1e-10, input=feed, vars=["T"])
    exact = particular(r.time) + (T_START - particular(0.0)) * np.exp(-ALPHA * r.time)
    # Measured 4.3e-10; the input held at the rows instead (T_amb = 20 throughout) would be
    # off by b t - b (1 - exp(-alpha t)) / alpha = 18 degC at the end; held for each step,
    # T_amb lags by h / 2 on average and T by about b h / 2 = 0.2 degC.
    assert np.max(np.abs(r["T"] - exact)) < 5e-9


# --- String variables -----------------------------------------------------------------------


@pytest.mark.parametrize("interface", ["cs", "me"])
def test_string_columns_are_str_equal_to_the_cli(cli, interface):
    path = reference("Feedthrough")
    header, rows = cli_run(cli, path, "--interface", interface, "--step", 0.5,
                           "--set", f"String_input={AWKWARD}")
    r = thermoreg.cosim(path, step=0.5, interface=interface, set={"String_input": AWKWARD})
    assert_same(header, rows, r)
    assert r.types[r.columns.index("String_output")] == "String"
    # String_output is String_input's direct feedthrough: the text set, in every row.
    assert list(r["String_output"]) == [AWKWARD] * 5
    assert np.isnan(r.values[:, r.columns.index("String_output")]).all()
    frame = thermoreg.cosim(path, step=0.5, interface=interface,
                            set={"String_input": AWKWARD}, dataframe=True)
    assert frame["String_output"].dtype == object
    assert frame["String_output"].tolist() == [AWKWARD] * 5
    assert frame["Int32_output"].dtype == np.float64


def test_a_string_column_among_others_keeps_its_place():
    r = thermoreg.cosim(reference("Feedthrough"), step=0.5,
                        vars=["Int32_output", "String_output", "Float64_continuous_output"],
                        set={"Int32_input": 7, "String_input": "x"})
    assert r.columns == ["Int32_output", "String_output", "Float64_continuous_output"]
    assert list(r["String_output"]) == ["x"] * 5
    assert list(r["Int32_output"]) == [7.0] * 5


# --- Inputs ---------------------------------------------------------------------------------

#: Inputs of the Feedthrough FMU with a jump at t = 1 (two rows), Booleans and Integers.
FEED = {
    "time": [0.0, 1.0, 1.0, 2.5],
    "Float64_continuous_input": [0.0, 2.0, 10.0, 13.0],
    "Float64_discrete_input": [1.0, 2.0, 3.0, 4.0],
    "Int32_input": [1, 2, 3, 4],
    "Boolean_input": [False, True, False, True],
}


def write_csv(path, columns):
    def text(v):
        if isinstance(v, (bool, np.bool_)):
            return "true" if v else "false"
        return repr(v)

    names = list(columns)
    rows = zip(*columns.values())
    path.write_text(",".join(names) + "\n" + "".join(",".join(map(text, r)) + "\n" for r in rows))


def expected_feedthrough(t):
    """The inputs' rules (cosim/src/input.rs), computed here on their own: the continuous Real
    interpolated linearly, the later row winning at the jump; the discrete ones held."""
    if t < 1.0:
        continuous = 2.0 * t
    elif t < 2.5:
        continuous = 10.0 + (t - 1.0) * 3.0 / 1.5
    else:
        continuous = 13.0
    row = max(i for i, ti in enumerate(FEED["time"]) if ti <= t)
    return (continuous, FEED["Float64_discrete_input"][row], FEED["Int32_input"][row],
            float(FEED["Boolean_input"][row]))


# Through Model Exchange only the continuous input: the master sets every input in
# continuous-time mode, where FMI 2.0 (section 3.2.3) allows only continuous Real inputs to be
# set, and the Feedthrough FMU refuses the discrete ones there (the CLI fails alike).
@pytest.mark.parametrize("interface", ["cs", "me"])
def test_inputs_from_a_csv_a_dataframe_and_an_array_equal_the_cli(cli, tmp_path, interface):
    path = reference("Feedthrough")
    feed = FEED if interface == "cs" else {k: FEED[k] for k in ("time", "Float64_continuous_input")}
    table = tmp_path / "in.csv"
    write_csv(table, feed)
    header, rows = cli_run(cli, path, "--interface", interface, "--stop", 3, "--step", 0.25,
                           "--input", table)
    from_csv = thermoreg.cosim(path, 3.0, 0.25, interface=interface, input=table)
    assert_same(header, rows, from_csv)
    frame = pd.DataFrame(feed)
    types = {"Int32_input": "i4", "Boolean_input": "?"}
    array = np.array(list(zip(*feed.values())), dtype=[(k, types.get(k, "f8")) for k in feed])
    for given in (frame, array):
        r = thermoreg.cosim(path, 3.0, 0.25, interface=interface, input=given)
        assert r.columns == from_csv.columns
        assert np.array_equal(r.values, from_csv.values, equal_nan=True)
    outputs = ["Float64_continuous_output", "Float64_discrete_output", "Int32_output",
               "Boolean_output"][: len(feed) - 1]
    for i, t in enumerate(from_csv.time):
        got = tuple(from_csv[name][i] for name in outputs)
        expected = expected_feedthrough(t)[: len(outputs)]
        assert got == pytest.approx(expected, rel=0, abs=1e-12), t


@pytest.mark.parametrize("interface", ["cs", "me"])
def test_a_system_input_from_a_dataframe_equals_the_cli_with_the_csv(cli, interface):
    header, rows = cli_run(cli, DAY, "--interface", interface, "--stop", 3600, "--step", 0.05,
                           "--output-interval", 10, "--vars", "plant.T,regulator.spikes1",
                           "--input", DAY_INPUT, "--fmu-dir", thermoreg.fmu_dir())
    frame = pd.read_csv(DAY_INPUT)
    for given in (DAY_INPUT, frame):
        r = thermoreg.cosim(DAY, 3600.0, 0.05, vars=["plant.T", "regulator.spikes1"],
                            output_interval=10.0, interface=interface, input=given)
        assert_same(header, rows, r)
    assert r["regulator.spikes1"][-1] > 0


def test_a_column_that_names_no_input_is_refused_with_the_cli_message(cli, tmp_path):
    path = reference("Feedthrough")
    for columns in ({"time": [0.0], "nope": [1.0]},
                    {"time": [0.0], "Float64_continuous_output": [1.0]}):
        table = tmp_path / "bad.csv"
        write_csv(table, columns)
        expected = cli_error(cli, path, "--step", 0.5, "--input", table)
        with pytest.raises(thermoreg.CosimError) as e:
            thermoreg.cosim(path, step=0.5, input=table)
        assert str(e.value) == expected
        # A DataFrame: the same message, the DataFrame in the file's place.
        with pytest.raises(thermoreg.CosimError) as e:
            thermoreg.cosim(path, step=0.5, input=pd.DataFrame(columns))
        assert str(e.value) == expected.replace(str(table), "input (DataFrame)")
    write_csv(table, {"time": [0.0], "plant.nope": [1.0]})
    expected = cli_error(cli, SYSTEM, "--stop", 1, "--step", 0.1, "--input", table,
                         "--fmu-dir", thermoreg.fmu_dir())
    with pytest.raises(thermoreg.CosimError) as e:
        thermoreg.cosim(SYSTEM, 1.0, 0.1, input=table)
    assert str(e.value) == expected
    assert "has no variable 'nope'" in expected


@pytest.mark.parametrize(
    "given, message",
    [
        (pd.DataFrame({"t": [0.0], "Int32_input": [1]}), r"no 'time' column \(columns: t, Int32_input\)"),
        (pd.DataFrame({"time": [0.0, 1.0, 0.5], "Int32_input": [1, 2, 3]}),
         "row 2: time 0.5 goes back"),
        (pd.DataFrame({"time": [0.0, 1.0], "Int32_input": [1.0, math.nan]}),
         "row 1: column 'Int32_input' is NaN, not a finite number"),
        (pd.DataFrame({"time": np.zeros(0), "Int32_input": np.zeros(0)}), "has no data rows"),
        (pd.DataFrame({"time": [0.0], "String_input": ["x"]}),
         "column 'String_input' holds object values, not numbers"),
    ],
    ids=["no-time", "time-goes-back", "nan", "empty", "text"],
)
def test_a_bad_input_table_is_a_value_error_naming_the_problem(given, message):
    with pytest.raises(ValueError, match=message):
        thermoreg.cosim(reference("Feedthrough"), step=0.5, input=given)


def test_an_input_of_another_kind_is_a_type_error():
    with pytest.raises(TypeError, match="CSV path, a pandas DataFrame or a NumPy structured"):
        thermoreg.cosim(reference("Feedthrough"), step=0.5, input=[[0.0, 1.0]])


# --- A single FMU ---------------------------------------------------------------------------


def test_a_single_fmu_runs_as_the_cli_runs_it(cli):
    path = reference("BouncingBall")
    # Everything from the DefaultExperiment (0..3 s by 0.01 s).
    header, rows = cli_run(cli, path)
    r = thermoreg.cosim(path)
    assert_same(header, rows, r)
    assert r.columns == ["h", "v"] and len(r) == 301
    # With settings, chosen variables and times.
    header, rows = cli_run(cli, path, "--set", "e=0.5", "--vars", "h", "--stop", 2,
                           "--step", 0.05)
    r = thermoreg.cosim(path, 2.0, 0.05, set={"e": 0.5}, vars=["h"])
    assert_same(header, rows, r)
    # A shipped FMU too, with its unprefixed names.
    header, rows = cli_run(cli, thermoreg.fmu("SpikingRegulator"), "--stop", 0.5, "--step",
                           0.001, "--set", "T_core=30", "--vars", "u,spikes1")
    r = thermoreg.cosim(thermoreg.fmu("SpikingRegulator"), 0.5, 0.001, set={"T_core": 30.0},
                        vars=["u", "spikes1"])
    assert_same(header, rows, r)
    assert r["spikes1"][-1] > 0


def test_a_single_fmu_refuses_fmu_dir_and_names_a_missing_step(cli, tmp_path):
    with pytest.raises(ValueError, match="is a single FMU, run as it is"):
        thermoreg.cosim(reference("BouncingBall"), fmu_dir=thermoreg.fmu_dir())
    no_step = tmp_path / "BouncingBall.fmu"
    edited_fmu(reference("BouncingBall"), no_step, ' stepSize="1e-2"', "")
    expected = cli_error(cli, no_step)
    assert expected.startswith("no --step given")
    with pytest.raises(thermoreg.CosimError,
                       match=f"^no step given and {no_step} has no <DefaultExperiment stepSize>"):
        thermoreg.cosim(no_step)
    with pytest.raises(ValueError, match="'x' is not COMPONENT.VARIABLE=VALUE"):
        thermoreg.cosim(reference("BouncingBall"), set=["x"])
    with pytest.raises(ValueError, match="step is needed to run a system"):
        thermoreg.cosim(SYSTEM, 1.0)


def test_tolerance_is_the_adaptive_algorithms_only():
    with pytest.raises(ValueError, match="the jacobi algorithm takes fixed steps"):
        thermoreg.cosim(SYSTEM, 1.0, 0.001, tolerance=1e-3)
    loose = thermoreg.cosim(SYSTEM, 5.0, 0.01, "adaptive", tolerance=1e-2, vars=["plant.T"])
    tight = thermoreg.cosim(SYSTEM, 5.0, 0.01, "adaptive", vars=["plant.T"])  # 1e-4
    assert loose.steps + loose.rejected_steps < tight.steps + tight.rejected_steps


# --- Model descriptions that break FMI 2.0 ---------------------------------------------------


def test_a_forbidden_model_description_is_refused_and_runs_with_lenient(cli, tmp_path):
    # The project's SpikingRegulator with one change to its model description (the binary is
    # untouched, so the lenient run works): an Integer output declared continuous, which FMI
    # 2.0 section 2.2.7 forbids (cli/tests/validation.rs makes the same edit).
    spikes1 = 'name="spikes1" valueReference="17" causality="output" variability="discrete"'
    broken = tmp_path / "SpikingRegulator.fmu"
    edited_fmu(thermoreg.fmu("SpikingRegulator"), broken, spikes1,
               spikes1.replace("discrete", "continuous"))
    args = [broken, "--stop", 0.01, "--step", 0.001]
    expected = cli_error(cli, *args)
    assert "Integer variables cannot be continuous" in expected
    with pytest.raises(thermoreg.CosimError) as e:
        thermoreg.cosim(broken, 0.01, 0.001)
    assert str(e.value) == expected
    header, rows = cli_run(cli, *args, "--lenient")
    assert_same(header, rows, thermoreg.cosim(broken, 0.01, 0.001, lenient=True))


def test_stop_from_the_system_file_is_named_in_a_time_error(cli):
    # thermoregulator-day.ssd's stopTime is 86400 s: a step that does not divide it.
    expected = cli_error(cli, DAY, "--step", 0.7, "--input", DAY_INPUT,
                         "--fmu-dir", thermoreg.fmu_dir())
    assert 'stopTime="86400"' in expected
    with pytest.raises(thermoreg.CosimError) as e:
        thermoreg.cosim(DAY, step=0.7, input=DAY_INPUT)
    assert str(e.value) == expected
