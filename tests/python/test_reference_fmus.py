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

The tests skip with a message naming the folder where it is absent (a fresh clone has no
../shared).
"""

import os
import pathlib
import subprocess

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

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


def test_feedthrough_with_inputs_equals_fmpy(thermoreg_bin, tmp_path):
    """Feedthrough copies its inputs to its outputs (Real, Integer, Boolean): from an input
    file in fmpy's format, the outputs equal fmpy's with the same input table. Both masters
    set the inputs of t_n before the step from t_n and record after it, so an output at
    t_n+1 is the input of t_n in both. Real inputs are interpolated linearly in both; the
    discrete ones change at the table's rows, which lie on the grid."""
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
    assert_same(ours[names], theirs[names])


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
