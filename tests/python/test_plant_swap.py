"""Swapping the plant: the unchanged regulator FMU drives another plant when
only the system file changes.

- PeltierPlant (fmus/peltier-plant, a Rust FMU of a different structure: two states, Seebeck,
  Joule and conduction terms, a voltage limit) through systems/thermoregulator-peltier.ssd,
  which is systems/thermoregulator-k-paper.ssd (the paper's K = 0.9) with another plant;
- PythonThermalPlant (tests/python/plants, written with pythonfmu, built here into a tmp dir),
  through a copy of systems/thermoregulator.ssd whose plant points at it.

Each system runs through the project's Rust master, `thermoreg cosim`, on the paper's ramp
experiment (T_amb 0 -> 80 degC in 800 s, with feedforward: the Peltier system and its
ThermalPlant reference with the paper's K = 0.9, the pythonfmu plant and its reference with
the tuned K of systems/thermoregulator.ssd).
"""

import zipfile

import fmpy
import numpy as np
import pytest
from fmpy.validation import validate_fmu
from lxml import etree

from plants import helpers
from plants.helpers import SSD_NS, SYSTEMS

PROJECT_FMUS = ("AmbientProfile", "SpikingRegulator", "ThermalPlant", "PeltierPlant")


@pytest.fixture(scope="module")
def fmus():
    return helpers.fmu_dir(PROJECT_FMUS)


@pytest.fixture(scope="module")
def python_plant(tmp_path_factory):
    """PythonThermalPlant.fmu as pythonfmu builds it by default (no FMU state)."""
    return helpers.build_python_plant(tmp_path_factory.mktemp("pythonfmu"))


@pytest.fixture(scope="module")
def python_plant_system(tmp_path_factory, fmus, python_plant):
    """systems/thermoregulator.ssd with the plant's source pointing at the pythonfmu FMU."""
    d = tmp_path_factory.mktemp("system")
    return _system_with_python_plant(d, fmus, python_plant)


def _system_with_python_plant(d, fmus, plant_fmu):
    return helpers.write_system(
        SYSTEMS / "thermoregulator.ssd",
        d / "SystemStructure.ssd",
        {
            "ambient": fmus / "AmbientProfile.fmu",
            "regulator": fmus / "SpikingRegulator.fmu",
            "plant": plant_fmu,
        },
    )


def _ramp(system, out, fmus, *args):
    helpers.run_cosim(system, out, "--fmu-dir", fmus, *args)
    return helpers.read_csv(out)


#: The system that thermoregulator-peltier.ssd differs from only in its plant: both keep the
#: paper's K = 0.9, because the tuned K of thermoregulator.ssd is derived for ThermalPlant and
#: over-compensates the Peltier plant (systems/thermoregulator-peltier.ssd says by how much).
PELTIER_BASE = SYSTEMS / "thermoregulator-k-paper.ssd"


@pytest.fixture(scope="module")
def thermal_ramp(tmp_path_factory, fmus):
    """The reference: the ramp with ThermalPlant (K = 0.9) at 1 ms, a row every 0.1 s."""
    out = tmp_path_factory.mktemp("thermal") / "thermal.csv"
    return _ramp(PELTIER_BASE, out, fmus, "--step", 1e-3, "--output-interval", 0.1)


@pytest.fixture(scope="module")
def peltier_ramp(tmp_path_factory, fmus):
    out = tmp_path_factory.mktemp("peltier") / "peltier.csv"
    return _ramp(
        SYSTEMS / "thermoregulator-peltier.ssd", out, fmus, "--step", 1e-3, "--output-interval", 0.1
    )


def _canonical(element):
    return etree.tostring(element, method="c14n")


def test_peltier_system_changes_only_the_plant():
    """thermoregulator-peltier.ssd is thermoregulator-k-paper.ssd with another plant: the
    ambient profile, the regulator (and its parameters), the plant's connectors and every
    connection are the same elements; the plant's source and parameters differ."""
    base = etree.parse(str(PELTIER_BASE))
    peltier = etree.parse(str(SYSTEMS / "thermoregulator-peltier.ssd"))
    for name in ("ambient", "regulator"):
        assert _canonical(helpers.component(base, name)) == _canonical(
            helpers.component(peltier, name)
        ), name
    connections = "//ssd:Connections"
    assert _canonical(base.xpath(connections, namespaces=SSD_NS)[0]) == _canonical(
        peltier.xpath(connections, namespaces=SSD_NS)[0]
    )
    plants = [helpers.component(t, "plant") for t in (base, peltier)]
    assert [p.get("source") for p in plants] == [
        "../target/fmu/ThermalPlant.fmu",
        "../target/fmu/PeltierPlant.fmu",
    ]
    connectors = [p.find("ssd:Connectors", SSD_NS) for p in plants]
    assert _canonical(connectors[0]) == _canonical(connectors[1])


def test_peltier_fmu_passes_fmpy_validation(fmus):
    assert validate_fmu(str(fmus / "PeltierPlant.fmu")) == []


def test_peltier_plant_regulates_near_t_set(peltier_ramp, thermal_ramp):
    """The unchanged regulator holds the Peltier plant near T_set while 20 <= T_amb <= 60.

    Bound: mean |T - T_set| <= 1 K and max <= 2 K over that window. Without regulation T would
    follow T_amb, a mean distance of 10 K from T_set; with the paper's plant the same regulator
    leaves 7.4 K (measured, printed below), because that plant's 1 K/V static gain makes a weak
    loop, while the Peltier plant's 7.6 K/V makes it stiff (PeltierParams::default). Observed
    with the defaults: mean 0.46 K, max 1.0 K; the bounds leave room for a change of spike
    order (DESIGN.md 3.9) but fail if the loop stops regulating or oscillates.
    """
    header, data = peltier_ramp
    mean, worst = helpers.regulation_error(header, data)
    ref_mean, ref_worst = helpers.regulation_error(*thermal_ramp)
    print(
        f"mean/max |T - T_set| for 20 <= T_amb <= 60: PeltierPlant {mean:.3f}/{worst:.3f} K, "
        f"ThermalPlant {ref_mean:.3f}/{ref_worst:.3f} K"
    )
    assert mean <= 1.0 and worst <= 2.0, (mean, worst)
    # The loop is stiffer than with the paper's plant: a clear margin, not a tie.
    assert mean < 0.5 * ref_mean
    # No limit cycle: the ripple about a 10 s moving mean stays below 0.2 K (observed 0.08 K,
    # as with ThermalPlant; a core as fast as the paper plant's gave 0.43 K).
    t = helpers.column(header, data, "time")
    core = helpers.column(header, data, "plant.T")[(t >= 300) & (t < 500)]
    k = 100  # rows of 0.1 s: 10 s
    moving_mean = np.convolve(core, np.ones(k) / k, mode="same")
    ripple = float(np.std((core - moving_mean)[k:-k]))
    assert ripple < 0.2, ripple
    # The voltage limit is never the reason: |V_out| stays inside V_max = 12 V.
    assert np.max(np.abs(helpers.column(header, data, "regulator.V_out"))) < 12.0


def test_python_plant_gives_the_thermal_plant_result(tmp_path, fmus, python_plant_system):
    """Same equation, both integrated exactly and in the same operation order: the
    closed-loop runs agree to 1e-9 in every recorded variable (observed: bit for bit), and so
    do the regulation statistics.

    Jacobi at 1 ms over the first 100 s (the Python plant runs at about 10 to 20 times real
    time) and Gauss-Seidel at 10 ms over the whole ramp, where the plant steps after the
    regulator and sees its new V_out.
    """
    python_lib = helpers.libpython()
    cases = [
        ("jacobi", ["--stop", 100, "--step", 1e-3], 1001),
        ("gauss-seidel", ["--step", 1e-2], 8001),
    ]
    for algorithm, args, rows in cases:
        args = [*args, "--output-interval", 0.1, "--algorithm", algorithm]
        h_py, d_py = helpers.read_csv(
            _run(python_plant_system, tmp_path / f"py-{algorithm}.csv", fmus, *args,
                 "--preload", python_lib)
        )
        h_rs, d_rs = helpers.read_csv(
            _run(SYSTEMS / "thermoregulator.ssd", tmp_path / f"rs-{algorithm}.csv", fmus, *args)
        )
        assert h_py == h_rs, algorithm
        assert d_py.shape == d_rs.shape and d_py.shape[0] == rows, (algorithm, d_py.shape)
        diff = np.max(np.abs(d_py - d_rs), axis=0)
        assert max(diff) <= 1e-9, f"{algorithm}: {dict(zip(h_py, diff))}"
    # The whole-ramp run: the ramp statistic of docs/results.md, equal too.
    mean, worst = helpers.regulation_error(h_py, d_py)
    ref_mean, ref_worst = helpers.regulation_error(h_rs, d_rs)
    print(f"10 ms Gauss-Seidel, mean/max |T - T_set|: PythonThermalPlant {mean:.4f}/{worst:.4f}"
          f" K, ThermalPlant {ref_mean:.4f}/{ref_worst:.4f} K")
    assert abs(mean - ref_mean) <= 1e-9 and abs(worst - ref_worst) <= 1e-9


def _run(system, out, fmus, *args):
    helpers.run_cosim(system, out, "--fmu-dir", fmus, *args)
    return out


def test_python_plant_rolls_back_in_the_adaptive_algorithm(tmp_path, fmus):
    """Built with --handle-state, the pythonfmu plant supports fmi2Get/SetFMUstate: the
    adaptive algorithm rejects and repeats steps through it and ends where it ends with
    ThermalPlant (same accepted and rejected steps, same values to 1e-9)."""
    plant = helpers.build_python_plant(tmp_path / "stateful", handle_state=True)
    system = _system_with_python_plant(tmp_path, fmus, plant)
    args = ["--stop", 10, "--step", 1e-2, "--algorithm", "adaptive", "--tolerance", 1e-6]
    py = helpers.run_cosim(system, tmp_path / "py.csv", "--fmu-dir", fmus, *args,
                           "--preload", helpers.libpython(), quiet=False)
    rs = helpers.run_cosim(SYSTEMS / "thermoregulator.ssd", tmp_path / "rs.csv", "--fmu-dir",
                           fmus, *args, quiet=False)
    counts = helpers.summary_counts(py.stderr)
    assert counts == helpers.summary_counts(rs.stderr)
    assert counts[1] > 0, "no step was rejected: the rollback was not exercised"
    h_py, d_py = helpers.read_csv(tmp_path / "py.csv")
    h_rs, d_rs = helpers.read_csv(tmp_path / "rs.csv")
    assert h_py == h_rs and d_py.shape == d_rs.shape
    assert np.max(np.abs(d_py - d_rs)) <= 1e-9


def test_master_runs_what_the_standard_allows_in_the_pythonfmu_fmu(tmp_path, fmus, python_plant,
                                                                  python_plant_system):
    """DESIGN.md 7: pythonfmu's model description departs from what fmpy's validator expects,
    and the master must not be stricter than the FMI 2.0 standard.

    What pythonfmu 0.7.0 writes, and what the master does with it:
    - no <InitialUnknowns> (fmpy flags it): the list only tells a master which initial values
      depend on what; a Co-Simulation master that reads outputs after initialization does not
      need it, so the master runs the FMU;
    - outputs without a `dependencies` attribute, i.e. T may depend on every input (direct
      feedthrough): Gauss-Seidel still finds an order, because the regulator's V_out has no
      feedthrough, so there is no algebraic loop;
    - needsExecutionTool="true", variableNamingConvention="structured", no units on the
      variables while the system file's connectors name units: all accepted;
    - canGetAndSetFMUstate="false": Jacobi and Gauss-Seidel run; only the adaptive algorithm,
      which must roll back, refuses, with a message naming the FMU and the capability;
    - the binary leaves libpython's symbols to the host: without `--preload` the load fails
      with the loader's message naming the missing symbol, not with a crash.
    """
    problems = validate_fmu(str(python_plant))
    assert any("InitialUnknowns" in p for p in problems), problems
    md = fmpy.read_model_description(str(python_plant), validate=False)
    assert md.coSimulation.needsExecutionTool is True
    assert md.coSimulation.canGetAndSetFMUstate is False
    with zipfile.ZipFile(python_plant) as z:
        xml = etree.fromstring(z.read("modelDescription.xml"))
    assert xml.find("ModelStructure/InitialUnknowns") is None
    assert xml.find("ModelStructure/Outputs/Unknown").get("dependencies") is None

    for algorithm in ("jacobi", "gauss-seidel"):
        done = helpers.run_cosim(python_plant_system, tmp_path / f"{algorithm}.csv", "--stop", 1,
                                 "--step", 1e-3, "--algorithm", algorithm, "--preload",
                                 helpers.libpython(), quiet=False)
        assert done.returncode == 0, done.stderr
        header, data = helpers.read_csv(tmp_path / f"{algorithm}.csv")
        assert "plant.T" in header and data.shape[0] == 1001
    # The order the master reports: the plant (feedthrough assumed) after the regulator.
    assert "order ambient -> regulator -> plant" in done.stderr, done.stderr

    refused = helpers.run_cosim(python_plant_system, tmp_path / "adaptive.csv", "--stop", 1,
                                "--step", 1e-3, "--algorithm", "adaptive", "--preload",
                                helpers.libpython(), check=False)
    assert refused.returncode != 0
    assert "plant" in refused.stderr and "canGetAndSetFMUstate" in refused.stderr, refused.stderr

    unloaded = helpers.run_cosim(python_plant_system, tmp_path / "nolib.csv", "--stop", 1,
                                 "--step", 1e-3, check=False)
    assert unloaded.returncode != 0
    assert "PythonThermalPlant.so" in unloaded.stderr, unloaded.stderr
    assert "undefined symbol" in unloaded.stderr, unloaded.stderr
