"""The same SSP system through other masters, compared with the Rust master (`thermoreg cosim`).

1. A Python Jacobi loop over fmpy's FMU2Slave (peers/jacobi.py) that follows the FMI call
   sequence the Rust master documents, on a system read independently with lxml
   (peers/system.py): it must give the Rust master's Jacobi result at the same step to 1e-9
   (the bound the comparison promises). Both drive the same binaries with the same doubles in the same order,
   so the runs are in fact bit-identical; 1e-9 leaves room for nothing but the last bits.
   A negative control shows the comparison can tell masters apart: the Rust master's
   Gauss-Seidel run differs from the Jacobi one by far more than 1e-9.
2. fmpy's own `simulate_ssp` on the packed .ssp. It differs from the master in ways the tests
   pin down: it ignores ParameterBindings (parameters only through `parameter_set=`; without
   it the FMUs run their start values), starts every connector at 0.0 (the first step sees
   T_core = 0 rather than the plant's 20 degC), labels each row with the time at the start of
   the step although it holds the values at its end, and advances time by `time += step`, so
   the last label is 799.9999999994 and one step more than stop/step is taken. Model B's
   closed loop is compared with the master's by the ramp statistics (DESIGN.md 3.9).
3. Ecos (ecospy 0.7.2) on the packed .ssp with the parameter set "ramp". Its master is its
   `fixed_step_algorithm`: every instance, in parallel (TBB), sets its inputs, steps, reads its
   outputs, and the connections are copied after all have stepped: a Jacobi scheme. It
   accumulates time (t += h): the Python loop with a running-sum clock reproduces Ecos bit for
   bit. It agrees with the Rust master's Jacobi run pointwise over 20 s to 1e-9 (2e-11
   observed, all from the clock), and by the ramp statistics over 800 s.

Needs the FMUs (THERMOREG_FMU_DIR, conftest's `fmu_dir`) and the master binary (THERMOREG_BIN,
else <cargo target dir>/release/thermoreg); tests/run_all.sh sets both.
"""

import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

from peers import JacobiMaster, read_system
from peers import tools

REPO = pathlib.Path(__file__).resolve().parents[2]
SYSTEMS = REPO / "systems"
RAMP = SYSTEMS / "thermoregulator.ssd"
FEEDBACK = SYSTEMS / "thermoregulator-feedback.ssd"


def _bound_k(ssd):
    """The regulator's K as the file binds it (the tuned K that `thermoreg tune --write-system`
    writes into RAMP; cli/tests/system_k.rs checks it against `thermoreg tune`)."""
    from lxml import etree

    ns = {"ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
    (value,) = etree.parse(str(ssd)).xpath("//ssv:Parameter[@name='K']/ssv:Real/@value",
                                           namespaces=ns)
    return float(value)


#: Every Real output of the regulator and the plant, the ambient temperature and the Integer
#: spike counters: a difference anywhere in the loop shows up in one of them.
REGULATOR_OUTPUTS = [
    "V_out",
    "u",
    "u_fb",
    "u_ff",
    "V_fb",
    "V_ff",
    "V_LP",
    "V1",
    "V2",
    "V3",
    "V4",
    "spikes1",
    "spikes2",
    "spikes3",
    "spikes4",
]
VARS = ["ambient.T_amb", "plant.T"] + [f"regulator.{v}" for v in REGULATOR_OUTPUTS]

#: Window statistics of two model-B closed loops run by different masters at the same step:
#: observed 0.0026 degC (simulate_ssp vs master at 10 ms, from the zero first-step inputs and
#: the one-step label shift) and 1e-9 (Ecos). 0.02 degC is ten times below that bound
#: for the coupling error at 1 ms against the monolithic model (0.2 degC), a much larger
#: perturbation than a change of master.
STAT_TOL = 0.02


@pytest.fixture(scope="session")
def thermoreg_bin():
    env = os.environ.get("THERMOREG_BIN")
    if env:
        b = pathlib.Path(env)
    else:
        out = subprocess.run(
            ["cargo", "metadata", "--format-version", "1", "--no-deps"],
            cwd=REPO,
            capture_output=True,
            text=True,
        )
        if out.returncode != 0:
            pytest.fail(
                f"THERMOREG_BIN is not set and cargo metadata failed: {out.stderr}", pytrace=False
            )
        b = pathlib.Path(json.loads(out.stdout)["target_directory"]) / "release" / "thermoreg"
    if not b.is_file():
        pytest.fail(
            f"{b} not found: build it with `cargo build --release` (or set THERMOREG_BIN)",
            pytrace=False,
        )
    return b


@pytest.fixture(scope="session")
def packed_ssp(thermoreg_bin, fmu_dir, tmp_path_factory):
    """systems/thermoregulator.ssd with its three FMUs inside (the master's --pack)."""
    return tools.pack(
        thermoreg_bin, RAMP, tmp_path_factory.mktemp("ssp") / "thermoregulator.ssp", fmu_dir
    )


def master(thermoreg_bin, fmu_dir, system, **kw):
    return tools.run_master(thermoreg_bin, system, fmu_dir=fmu_dir, **kw)


# -- 1. the Python Jacobi loop equals the Rust master's Jacobi run --------------------------

CASES = {
    # The ramp with feedforward as shipped: an Integer (ambient.mode) and a Boolean
    # (regulator.feedforward) binding.
    "ramp-1ms": (RAMP, 1e-3, []),
    # Feedback only (feedforward=false, K=0 from the file).
    "feedback-1ms": (FEEDBACK, 1e-3, []),
    # Overrides of each type after the bindings: model A (Integer), a constant ambient
    # (Integer mode 0), another K and start temperature; a coarser step.
    "overrides-5ms": (
        RAMP,
        5e-3,
        [
            "regulator.model=0",
            "ambient.mode=0",
            "ambient.T_start=25",
            "regulator.K=1.3",
            "plant.T_start=30",
        ],
    ),
    "feedforward-off-2ms": (RAMP, 2e-3, ["regulator.feedforward=false"]),
}


@pytest.mark.parametrize("case", list(CASES))
def test_fmpy_jacobi_loop_equals_master_jacobi(case, thermoreg_bin, fmu_dir):
    ssd, h, sets = CASES[case]
    stop, dt = 20.0, 0.01 if h < 2e-3 else 0.02 if h < 5e-3 else 0.05
    rust = master(
        thermoreg_bin,
        fmu_dir,
        ssd,
        stop=stop,
        step=h,
        variables=VARS,
        output_interval=dt,
        sets=sets,
    )
    py = JacobiMaster(read_system(ssd, fmu_dir), sets).run(stop, h, dt, VARS)
    assert py.order == ["ambient", "regulator", "plant"]
    assert "order ambient -> regulator -> plant" in rust.info
    assert len(py.time) == len(rust.time) == round(stop / dt) + 1
    # The master's CSV prints each communication point as the grid value t0 + n h reads in
    # decimal (0.47, not the f64 sum 0.47000000000000003): equal to within float noise.
    np.testing.assert_allclose(py.time, rust.time, rtol=0, atol=1e-12)
    worst = {v: float(np.max(np.abs(py[v] - rust[v]))) for v in VARS}
    assert max(worst.values()) <= 1e-9, worst
    # The run did something: the loop spiked and the core moved.
    assert rust["regulator.spikes1"][-1] + rust["regulator.spikes2"][-1] > 10
    assert np.ptp(rust["plant.T"]) > 1.0


def test_negative_control_gauss_seidel_differs(thermoreg_bin, fmu_dir):
    """The 1e-9 comparison discriminates: the Rust master's Gauss-Seidel run (plant after the
    regulator in the same step) is off the Python Jacobi loop by far more than 1e-9."""
    v = ["plant.T", "regulator.V_out"]
    gs = master(
        thermoreg_bin,
        fmu_dir,
        RAMP,
        stop=5.0,
        step=1e-3,
        variables=v,
        output_interval=0.01,
        algorithm="gauss-seidel",
    )
    py = JacobiMaster(read_system(RAMP, fmu_dir)).run(5.0, 1e-3, 0.01, v)
    assert np.max(np.abs(py["plant.T"] - gs["plant.T"])) > 1e-6


# -- 2. fmpy's simulate_ssp ----------------------------------------------------------------


def test_simulate_ssp_ignores_parameter_bindings(packed_ssp, model_descriptions):
    """Without parameter_set, simulate_ssp runs the FMUs' start values, not the file's ramp."""
    start = {
        (n, v.name): v.start for n, md in model_descriptions.items() for v in md.modelVariables
    }
    # The start values differ from the bindings (mode 1 = ramp from 0 degC, plant at 20 degC),
    # or this test would show nothing.
    assert int(start["AmbientProfile", "mode"]) == 0
    t_amb, t_core = float(start["AmbientProfile", "T_start"]), float(
        start["ThermalPlant", "T_start"]
    )
    assert t_amb != 0.0 and t_core != 20.0
    r = tools.run_simulate_ssp(packed_ssp, stop=1.0, step=0.01, parameter_set=None)
    np.testing.assert_array_equal(r["ambient.T_amb"], t_amb)  # constant, not the ramp
    # The first row holds T after one 10 ms step from the plant's own start value.
    assert abs(r["plant.T"][0] - t_core) < abs(r["plant.T"][0] - 20.0)
    ps = tools.bindings_as_parameter_set(packed_ssp)
    assert {p.name: p.value for p in ps.parameters} == {
        "ambient.mode": 1,
        "ambient.T_start": 0.0,
        "ambient.T_end": 80.0,
        "ambient.t_start": 0.0,
        "ambient.t_end": 800.0,
        "regulator.feedforward": True,
        "regulator.K": _bound_k(RAMP),
        "plant.T_start": 20.0,
    }


def test_simulate_ssp_time_labels(packed_ssp):
    """Each row is labelled with the start of its step but holds the outputs at its end: the
    ramp's T_amb in the row labelled t is 80 (t + h) / 800. Time advances by t += h."""
    h = 0.01
    ps = tools.bindings_as_parameter_set(packed_ssp)
    r = tools.run_simulate_ssp(packed_ssp, stop=2.0, step=h, parameter_set=ps)
    np.testing.assert_allclose(r["ambient.T_amb"], 0.1 * (r.time + h), rtol=0, atol=1e-12)
    assert r.time[0] == 0.0


def test_simulate_ssp_ramp_statistics_match_master(packed_ssp, thermoreg_bin, fmu_dir):
    """The 800 s ramp with the bindings given through parameter_set, against the master's Jacobi
    run at the same 10 ms step (simulate_ssp takes ~110 us a step: 1 ms would take 90 s):
    mean |T - T_set| while 30 <= T_amb <= 50, and the mean T over each 50 s."""
    h, stop = 0.01, 800.0
    ps = tools.bindings_as_parameter_set(packed_ssp)
    fm = tools.run_simulate_ssp(packed_ssp, stop=stop, step=h, parameter_set=ps)
    # `while time < stop: ...; time += h`: the sum after 80000 steps is 800 - 6e-10 < 800,
    # so it takes one step more (80001 rows, one per step, labelled 0 .. 799.9999999994 and
    # holding the values at 0.01 .. 800.01); the master writes 80001 rows at 0 .. 800.
    assert len(fm.time) == round(stop / h) + 1 and abs(fm.time[-1] - stop) < 1e-6
    rust = master(
        thermoreg_bin,
        fmu_dir,
        RAMP,
        stop=stop,
        step=h,
        variables=["plant.T", "ambient.T_amb"],
        output_interval=h,
    )
    e_fm = tools.mean_abs_error(fm["plant.T"], fm["ambient.T_amb"])
    e_rs = tools.mean_abs_error(rust["plant.T"], rust["ambient.T_amb"])
    assert abs(e_fm - e_rs) < STAT_TOL, (e_fm, e_rs)
    w_fm = tools.window_means(fm.time, fm["plant.T"], 50.0, stop)
    w_rs = tools.window_means(rust.time, rust["plant.T"], 50.0, stop)
    assert np.max(np.abs(w_fm - w_rs)) < STAT_TOL, w_fm - w_rs
    # Not equal pointwise: the first step saw T_core = 0 and the labels are one step early.
    assert np.max(np.abs(fm["plant.T"] - rust["plant.T"])) > 1e-3


# -- 3. Ecos -------------------------------------------------------------------------------


def test_ecos_matches_master_jacobi_pointwise_20s(packed_ssp, thermoreg_bin, fmu_dir):
    v = [
        "ambient.T_amb",
        "plant.T",
        "regulator.V_out",
        "regulator.u",
        "regulator.V_fb",
        "regulator.V_ff",
    ]
    e = tools.run_ecos(packed_ssp, stop=20.0, step=1e-3, variables=v, decimation=10)
    rust = master(
        thermoreg_bin, fmu_dir, RAMP, stop=20.0, step=1e-3, variables=v, output_interval=0.01
    )
    assert len(e.time) == len(rust.time)
    # Ecos accumulates t += h: 3e-12 s off after 20 s.
    np.testing.assert_allclose(e.time, rust.time, rtol=0, atol=1e-9)
    worst = {x: float(np.max(np.abs(e[x] - rust[x]))) for x in v}
    assert max(worst.values()) <= 1e-9, worst


def test_ecos_is_jacobi_with_accumulated_time(packed_ssp, fmu_dir):
    """What Ecos's master is, exactly: the Python Jacobi loop with the communication points
    summed (t += h) instead of t0 + n*h reproduces Ecos's run (which differs from the Rust
    master's by up to 2e-11 over these 20 s) bit for bit (so it does over 800 s, checked by
    hand once): same binaries, same doubles, same order of calls."""
    v = ["ambient.T_amb", "plant.T", "regulator.V_out", "regulator.u"]
    e = tools.run_ecos(packed_ssp, stop=20.0, step=1e-3, variables=v, decimation=10)
    py = JacobiMaster(read_system(RAMP, fmu_dir)).run(20.0, 1e-3, 0.01, v, accumulate_time=True)
    np.testing.assert_array_equal(py.time, e.time)
    for x in v:
        np.testing.assert_array_equal(py[x], e[x], err_msg=x)
    exact = JacobiMaster(read_system(RAMP, fmu_dir)).run(20.0, 1e-3, 0.01, v)
    assert np.max(np.abs(exact["regulator.V_out"] - e["regulator.V_out"])) > 1e-13


def test_ecos_ramp_statistics_match_master(packed_ssp, thermoreg_bin, fmu_dir):
    """The 800 s ramp at 1 ms, output every 0.1 s, in Ecos and in the master (Jacobi)."""
    stop, h = 800.0, 1e-3
    v = ["plant.T", "ambient.T_amb"]
    e = tools.run_ecos(packed_ssp, stop=stop, step=h, variables=v, decimation=100)
    rust = master(thermoreg_bin, fmu_dir, RAMP, stop=stop, step=h, variables=v, output_interval=0.1)
    assert len(e.time) == len(rust.time) == 8001
    e_ec = tools.mean_abs_error(e["plant.T"], e["ambient.T_amb"])
    e_rs = tools.mean_abs_error(rust["plant.T"], rust["ambient.T_amb"])
    assert abs(e_ec - e_rs) < STAT_TOL, (e_ec, e_rs)
    w = tools.window_means(e.time, e["plant.T"], 50.0, stop) - tools.window_means(
        rust.time, rust["plant.T"], 50.0, stop
    )
    assert np.max(np.abs(w)) < STAT_TOL, w


def test_ecos_applies_the_bindings_only_when_the_set_is_named(packed_ssp, model_descriptions):
    """Ecos applies an ssv:ParameterSet only when it is chosen by name (here "ramp"); without a
    name it runs the FMUs' start values, like simulate_ssp without parameter_set."""
    t_amb = float(
        next(
            v.start
            for v in model_descriptions["AmbientProfile"].modelVariables
            if v.name == "T_start"
        )
    )
    v = ["ambient.T_amb"]
    unnamed = tools.run_ecos(packed_ssp, stop=1.0, step=0.01, variables=v, parameter_set=None)
    np.testing.assert_array_equal(unnamed["ambient.T_amb"], t_amb)
    named = tools.run_ecos(packed_ssp, stop=1.0, step=0.01, variables=v, parameter_set="ramp")
    np.testing.assert_allclose(named["ambient.T_amb"], 0.1 * named.time, rtol=0, atol=1e-12)
