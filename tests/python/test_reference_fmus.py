"""Other tools' FMUs through `thermoreg cosim X.fmu`, against fmpy's `simulate_fmu`.

The Modelica Reference FMUs (FMI 2.0 builds, ../shared/peers/reference-fmus-fmi2 from the
project root; see that folder's README) run through the master as single FMUs, as fmusim and
fmpy run them, at the step of their DefaultExperiment and at a step given on the command line.
fmpy's Co-Simulation loop (simulate_fmu with step_size = output_interval = h) is the reference:
it makes the same calls (fmi2SetupExperiment with the stop time, start values, initialization,
then fmi2DoStep(t0 + n*h, h) and fmi2GetReal of the outputs), so the values must be the same
f64s; 1e-12 leaves room only for the CSV round trip, which is exact with `{:?}` anyway.

Stair ends its simulation itself (fmi2Discard, then fmi2GetBooleanStatus(fmi2Terminated) is
true; FMI 2.0 section 4.2.3): the run must end cleanly, exit 0, at the same last row as fmpy's.

Two differences are by design (docs/master.md, "Direct feedthrough" and "Strings"):
- fmpy 0.3 records the outputs that fmi2DoStep(t_n, h) left, before it sets the inputs of
  t_n+1: a direct-feedthrough output in its row t_n+1 is computed from the inputs of t_n.
  The master sets the inputs of the row's time first, so its row t_n holds what fmpy's row
  t_n+1 holds (the outputs that depend on no input are the same row for row).
- fmpy's simulate_fmu records no String variable (0.3.32 drops them, even when named in
  `output`); the String columns are compared with fmi2GetString through fmpy's FMU2Slave,
  making simulate_fmu's calls.

The tests skip with a message naming the folder where it is absent (a fresh clone has no
../shared).
"""

import csv
import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

REPO = pathlib.Path(__file__).resolve().parents[2]
_CANDIDATES = (REPO.parent / "shared" / "peers", pathlib.Path("/work/shared/peers"))
PEERS = next((p for p in _CANDIDATES if p.is_dir()), _CANDIDATES[0])
REFERENCE = PEERS / "reference-fmus-fmi2"

#: Outputs equal to fmpy's to this (absolute; every value is O(1) or smaller).
TOLERANCE = 1e-12

pytestmark = pytest.mark.skipif(
    not REFERENCE.is_dir(),
    reason=f"{REFERENCE} is absent (the Reference FMUs are test inputs outside the project)",
)


def fmu(name):
    path = REFERENCE / f"{name}.fmu"
    if not path.is_file():
        pytest.skip(f"{path} is absent")
    return path


def run_master(thermoreg_bin, path, tmp_path, *options):
    out = tmp_path / f"{path.stem}.csv"
    done = subprocess.run(
        [str(thermoreg_bin), "cosim", str(path), "-o", str(out), *options],
        capture_output=True,
        text=True,
        env={k: v for k, v in os.environ.items() if k != "THERMOREG_FMU_DIR"},
    )
    assert done.returncode == 0, done.stderr
    return np.genfromtxt(out, delimiter=",", names=True, deletechars=""), done.stderr


def run_fmpy(path, step, stop=None):
    kwargs = {} if stop is None else {"stop_time": stop}
    return simulate_fmu(
        str(path), fmi_type="CoSimulation", step_size=step, output_interval=step, **kwargs
    )


def default_step(path):
    return read_model_description(str(path)).defaultExperiment.stepSize


def assert_same(ours, theirs):
    assert ours.dtype.names == theirs.dtype.names
    assert len(ours) == len(theirs), (len(ours), len(theirs))
    for column in theirs.dtype.names:
        worst = np.max(np.abs(ours[column].astype(float) - theirs[column].astype(float)))
        assert worst <= TOLERANCE, f"{column}: {worst:.3e} from fmpy"


@pytest.mark.parametrize("name", ["BouncingBall", "Dahlquist", "VanDerPol", "Stair"])
def test_default_experiment_run_equals_fmpy(thermoreg_bin, tmp_path, name):
    """No option: times and step from the FMU's DefaultExperiment, as fmpy takes them."""
    path = fmu(name)
    ours, _ = run_master(thermoreg_bin, path, tmp_path, "-q")
    assert_same(ours, run_fmpy(path, float(default_step(path))))


@pytest.mark.parametrize(
    "name, step, stop",
    [("BouncingBall", 0.005, 2.5), ("Dahlquist", 0.05, 3.0), ("VanDerPol", 0.002, 5.0),
     ("Resource", 0.1, 1.0)],
)
def test_given_step_and_stop_equal_fmpy(thermoreg_bin, tmp_path, name, step, stop):
    """Options win over the DefaultExperiment. Resource reads a file from its resources
    folder (the fmi2Instantiate resource URI) and outputs its first character's code."""
    path = fmu(name)
    ours, _ = run_master(
        thermoreg_bin, path, tmp_path, "-q", "--step", repr(step), "--stop", repr(stop)
    )
    assert_same(ours, run_fmpy(path, step, stop))


def test_a_set_start_value_equals_fmpy(thermoreg_bin, tmp_path):
    """`--set VARIABLE=VALUE` names the variable alone, like fmpy's start_values."""
    path = fmu("BouncingBall")
    ours, _ = run_master(thermoreg_bin, path, tmp_path, "-q", "--set", "h=2.5", "--set", "e=0.5")
    theirs = simulate_fmu(
        str(path), fmi_type="CoSimulation", step_size=0.01, output_interval=0.01,
        start_values={"h": 2.5, "e": 0.5},
    )
    assert ours["h"][0] == 2.5
    assert_same(ours, theirs)


def test_stair_ends_cleanly_at_its_end_time(thermoreg_bin, tmp_path):
    """Stair ends the simulation at 9 s of its 10 s DefaultExperiment: exit status 0, every
    row kept, the last at 9 s as fmpy's, and a note rather than the Discard advice."""
    path = fmu("Stair")
    ours, stderr = run_master(thermoreg_bin, path, tmp_path)
    assert ours["time"][-1] == 9.0
    assert "ended the simulation at t = 9 s" in stderr, stderr
    assert "smaller --step" not in stderr, stderr
    assert_same(ours, run_fmpy(path, float(default_step(path))))


def test_no_step_anywhere_is_a_clear_error(thermoreg_bin, tmp_path):
    """Resource has no DefaultExperiment stepSize: without --step nothing runs."""
    path = fmu("Resource")
    done = subprocess.run(
        [str(thermoreg_bin), "cosim", str(path), "-o", str(tmp_path / "r.csv")],
        capture_output=True,
        text=True,
    )
    assert done.returncode != 0
    assert "no --step given" in done.stderr and "DefaultExperiment stepSize" in done.stderr


def feedthrough(path, fed):
    """The outputs whose ModelStructure dependencies name one of the inputs `fed` (all
    inputs when an output lists no dependencies attribute: FMI 2.0 section 2.2.8)."""
    md = read_model_description(str(path))
    return {
        u.variable.name
        for u in md.outputs
        if u.dependencies is None or any(d.name in fed for d in u.dependencies)
    }


def read_strings(csv_path):
    """Every column of a CSV as text, through Python's csv module (RFC 4180 quoting)."""
    with open(csv_path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {name: [row[name] for row in rows] for name in rows[0]}


def fmpy_strings(path, names, step, stop, start_values=None):
    """String outputs as fmpy reads them (fmi2GetString through its FMU2Slave): the calls of
    simulate_fmu's Co-Simulation loop (fmi2SetupExperiment with the stop time, the start
    values, initialization, fmi2DoStep(t0 + n*h, h)), a row after initialization and after
    each step, as simulate_fmu records its rows."""
    md = read_model_description(str(path))
    variables = {v.name: v for v in md.modelVariables}
    unzipdir = extract(str(path))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="instance")
    try:
        slave.instantiate()
        slave.setupExperiment(startTime=0.0, stopTime=stop)
        for name, value in (start_values or {}).items():
            slave.setString([variables[name].valueReference], [value])
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        vrs = [variables[n].valueReference for n in names]
        rows = [slave.getString(vrs)]
        for n in range(round(stop / step)):
            slave.doStep(currentCommunicationPoint=n * step, communicationStepSize=step)
            rows.append(slave.getString(vrs))
        slave.terminate()
        slave.freeInstance()
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)
    return {name: [row[i].decode() for row in rows] for i, name in enumerate(names)}


def test_feedthrough_with_inputs_equals_fmpy(thermoreg_bin, tmp_path):
    """Feedthrough copies its inputs to its outputs (Real, Integer, Boolean): from an input
    file in fmpy's format, each output is its input at the row's time (Real inputs
    interpolated linearly, the discrete ones held from the table's rows, which lie on the
    grid): fmpy's row t_n+1 for the direct-feedthrough outputs (module doc), the same row
    for the others."""
    path = fmu("Feedthrough")
    step, stop = 0.1, 2.0
    table = np.array(
        [(0.0, 0.0, 0.0, 0, False), (0.5, 1.0, 3.0, 2, True), (1.5, -2.0, 1.0, 7, False)],
        dtype=[("time", float), ("Float64_continuous_input", float),
               ("Float64_discrete_input", float), ("Int32_input", int),
               ("Boolean_input", bool)],
    )
    csv = tmp_path / "in.csv"
    with open(csv, "w") as f:
        f.write(",".join(table.dtype.names) + "\n")
        for row in table:
            f.write(",".join(str(int(v)) if isinstance(v, (bool, np.bool_)) else repr(v.item())
                             for v in row) + "\n")
    ours, _ = run_master(thermoreg_bin, path, tmp_path, "-q", "--step", repr(step),
                         "--stop", repr(stop), "--input", str(csv))
    theirs = simulate_fmu(str(path), fmi_type="CoSimulation", step_size=step,
                          output_interval=step, stop_time=stop, input=table)
    names = [n for n in ours.dtype.names if n in theirs.dtype.names]
    assert "Float64_continuous_output" in names and "Int32_output" in names
    assert np.any(ours["Float64_continuous_output"] != 0)
    inputs = set(table.dtype.names) - {"time"}
    now = [n for n in names if n in feedthrough(path, inputs)]
    held = [n for n in names if n not in now]
    assert set(now) == {"Float64_continuous_output", "Float64_discrete_output", "Int32_output",
                        "Boolean_output"}, now
    assert held == ["time", "Enumeration_output"], held
    assert_same(ours[held], theirs[held])
    # Row t_n is fmpy's row t_n+1; the first rows are both the initial values.
    assert_same(ours[now][:-1], theirs[now][1:])
    assert_same(ours[now][:1], theirs[now][:1])
    # The input at the row's time, computed here: interpolated, or held from the last row of
    # the table at or before t (the master's times are the grid points, printed exactly).
    t = ours["time"]
    continuous = np.interp(t, table["time"], table["Float64_continuous_input"])
    assert np.max(np.abs(ours["Float64_continuous_output"] - continuous)) <= TOLERANCE
    last = np.searchsorted(table["time"], t + 1e-9 * step, side="right") - 1
    np.testing.assert_array_equal(ours["Int32_output"], table["Int32_input"][last])
    np.testing.assert_array_equal(ours["Float64_discrete_output"],
                                  table["Float64_discrete_input"][last])


def single_component_ssd(tmp_path, path, name, parameters=""):
    """An .ssd whose one component `m` is the FMU at `path`; `parameters`: ssv:Parameter
    elements bound to it inline."""
    binding = "" if not parameters else f"""
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>{parameters}</ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>"""
    ssd = tmp_path / f"{name}.ssd"
    ssd.write_text(f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="{name}">
  <ssd:System name="{name}">
    <ssd:Elements>
      <ssd:Component name="m" type="application/x-fmu-sharedlibrary" source="{path.as_uri()}">{binding}
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>
</ssd:SystemStructureDescription>
""")
    return ssd


@pytest.mark.parametrize("name", ["BouncingBall", "VanDerPol", "Stair"])
def test_through_an_ssd_equals_fmpy(thermoreg_bin, tmp_path, name):
    """The same FMU as the one component of an .ssd: columns `m.x`, values as fmpy's (Stair
    ends at 9 s there too)."""
    path = fmu(name)
    md = read_model_description(str(path))
    step = float(md.defaultExperiment.stepSize)
    stop = float(md.defaultExperiment.stopTime)
    ssd = single_component_ssd(tmp_path, path, name)
    ours, _ = run_master(thermoreg_bin, ssd, tmp_path, "-q", "--step", repr(step),
                         "--stop", repr(stop))
    theirs = run_fmpy(path, step, stop)
    ours.dtype.names = tuple(n.removeprefix("m.") for n in ours.dtype.names)
    assert_same(ours, theirs)


def test_enumeration_values_by_item_name_equal_fmpy(thermoreg_bin, tmp_path):
    """An SSP ssv:Enumeration value is the item's name (SSP 1.0), mapped through the FMU's
    TypeDefinitions: Feedthrough's "Option 2" is 2, as fmpy's start value 2 gives. An Integer
    value for the Enumeration is accepted too, and `--set` takes the name as well."""
    path = fmu("Feedthrough")
    parameters = """
          <ssv:Parameter name="Enumeration_input"><ssv:Enumeration value="Option 2"/></ssv:Parameter>
          <ssv:Parameter name="Int32_input"><ssv:Integer value="5"/></ssv:Parameter>
          <ssv:Parameter name="String_input"><ssv:String value="set by the system"/></ssv:Parameter>"""
    ssd = single_component_ssd(tmp_path, path, "feedthrough", parameters)
    ours, _ = run_master(thermoreg_bin, ssd, tmp_path, "-q", "--step", "0.1", "--stop", "1")
    theirs = simulate_fmu(str(path), fmi_type="CoSimulation", step_size=0.1, output_interval=0.1,
                          stop_time=1.0, start_values={"Enumeration_input": 2, "Int32_input": 5,
                                                       "String_input": "set by the system"})
    ours.dtype.names = tuple(n.removeprefix("m.") for n in ours.dtype.names)
    names = [n for n in ours.dtype.names if n in theirs.dtype.names]
    assert np.all(ours["Enumeration_output"] == 2) and np.all(ours["Int32_output"] == 5)
    assert_same(ours[names], theirs[names])
    direct, _ = run_master(thermoreg_bin, path, tmp_path, "-q", "--step", "0.1", "--stop", "1",
                           "--set", "Enumeration_input=Option 2", "--set", "Int32_input=5")
    assert_same(direct[names], theirs[names])
    # The String parameter (ssv:String) reached the FMU: String_output, its direct
    # feedthrough, as fmi2GetString gives it through fmpy.
    strings = read_strings(tmp_path / "feedthrough.csv")["m.String_output"]
    assert strings == fmpy_strings(path, ["String_output"], 0.1, 1.0,
                                   {"String_input": "set by the system"})["String_output"]
    assert strings == ["set by the system"] * 11


#: A String with what CSV must quote (RFC 4180): a comma and double quotes.
AWKWARD = 'set, "quoted" by the master'


def test_a_string_set_and_recorded_equals_fmpy(thermoreg_bin, tmp_path):
    """`--set String_input=...` on the single FMU: String_output (direct feedthrough of
    String_input) is recorded in every row, quoted in the CSV, as fmi2GetString gives it
    through fmpy; the numeric columns equal simulate_fmu's with the same start value."""
    path = fmu("Feedthrough")
    step, stop = 0.1, 1.0
    out = tmp_path / "strings.csv"
    done = subprocess.run(
        [str(thermoreg_bin), "cosim", str(path), "-q", "--step", repr(step), "--stop", repr(stop),
         "--set", f"String_input={AWKWARD}", "-o", str(out)],
        capture_output=True, text=True,
    )
    assert done.returncode == 0, done.stderr
    assert '"set, ""quoted"" by the master"' in out.read_text().splitlines()[1]
    ours = read_strings(out)
    theirs = fmpy_strings(path, ["String_output"], step, stop, {"String_input": AWKWARD})
    assert theirs["String_output"] == [AWKWARD] * 11
    assert ours["String_output"] == theirs["String_output"]
    numbers = simulate_fmu(str(path), fmi_type="CoSimulation", step_size=step,
                           output_interval=step, stop_time=stop,
                           start_values={"String_input": AWKWARD})
    # Times within rounding (fmpy sums the steps; the master prints the grid point).
    np.testing.assert_allclose([float(x) for x in ours["time"]], numbers["time"], rtol=0,
                               atol=TOLERANCE)
    for name in numbers.dtype.names[1:]:
        np.testing.assert_array_equal([float(x) for x in ours[name]], numbers[name].astype(float),
                                      err_msg=name)


def test_a_string_connection_in_an_ssd_equals_fmpy(thermoreg_bin, tmp_path):
    """Two Feedthrough components: a's String_output feeds b's String_input (and a's
    Float64_continuous_output b's Float64_continuous_input); a's inputs are set by the
    system file (ssv:String, ssv:Real). Both components then output the same constant values
    from the initial exchange on, as one Feedthrough with those start values does in fmpy
    (numbers from simulate_fmu, Strings through fmi2GetString)."""
    path = fmu("Feedthrough")
    step, stop = 0.1, 1.0
    text = AWKWARD.replace('"', "&quot;")
    ssd = tmp_path / "chain.ssd"
    ssd.write_text(f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="chain">
  <ssd:System name="chain">
    <ssd:Elements>
      <ssd:Component name="a" type="application/x-fmu-sharedlibrary" source="{path.as_uri()}">
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
            <ssv:Parameter name="String_input"><ssv:String value="{text}"/></ssv:Parameter>
            <ssv:Parameter name="Float64_continuous_input"><ssv:Real value="2.5"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="b" type="application/x-fmu-sharedlibrary" source="{path.as_uri()}"/>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="String_output" endElement="b" endConnector="String_input"/>
      <ssd:Connection startElement="a" startConnector="Float64_continuous_output" endElement="b" endConnector="Float64_continuous_input"/>
    </ssd:Connections>
  </ssd:System>
</ssd:SystemStructureDescription>
""")
    out = tmp_path / "chain.csv"
    done = subprocess.run(
        [str(thermoreg_bin), "cosim", str(ssd), "-q", "--step", repr(step), "--stop", repr(stop),
         "-o", str(out)],
        capture_output=True, text=True,
        # The system names its FMUs by URI; the project's FMU folder holds none of them.
        env={k: v for k, v in os.environ.items() if k != "THERMOREG_FMU_DIR"},
    )
    assert done.returncode == 0, done.stderr
    ours = read_strings(out)
    start = {"String_input": AWKWARD, "Float64_continuous_input": 2.5}
    theirs = fmpy_strings(path, ["String_output"], step, stop, {"String_input": AWKWARD})
    numbers = simulate_fmu(str(path), fmi_type="CoSimulation", step_size=step,
                           output_interval=step, stop_time=stop, start_values=start)
    assert numbers["Float64_continuous_output"][0] == 2.5
    for component in ("a", "b"):
        assert ours[f"{component}.String_output"] == theirs["String_output"], component
        for name in numbers.dtype.names[1:]:
            np.testing.assert_array_equal([float(x) for x in ours[f"{component}.{name}"]],
                                          numbers[name].astype(float), err_msg=component + name)
