"""The tolerance study's sensitivity table (studies/tolerance) against finite differences of
the averaged model for every part and of the closed loop's set point for the largest few.

The table checked is the one the study shipped (studies/tolerance/results/results.parquet,
2,000 samples): a wrong table, a wrong regression or a wrong sample-to-part mapping would
disagree with differences computed here, fresh, one part at a time."""

import importlib.util
import math

import numpy as np
import pandas as pd
import pytest

import thermoreg

from thermoreg import studies
from thermoreg.studies import sensitivity

from conftest import REPO

STUDY = REPO / "studies" / "tolerance"


@pytest.fixture(scope="module")
def shipped():
    spec = studies.load_spec(STUDY / "spec.toml")
    table = pd.read_parquet(STUDY / "results" / "results.parquet")
    assert len(table) == 2000 and (table["status"] == "ok").all()
    # The shipped table is this spec's: its parts are the spec's first samples, in order.
    first = studies.expand(spec)[:5]
    for i, run in enumerate(first):
        for name, value in run.items():
            assert table.loc[i, name] == value
    return spec, table


def test_regression_agrees_with_averaged_model_finite_differences(shipped):
    spec, table = shipped
    reg = sensitivity.regression(spec, table)
    # The averaged T_set of one part combination scatters about the smooth trend by the
    # regression's residual (0.067 degC sd; sensitivity.AVERAGED_STEP says why).
    scatter = reg.attrs["residual_sd"]
    assert 0.02 < scatter < 0.15
    reg = reg.set_index("part")
    fd = sensitivity.finite_differences(spec).set_index("part")
    for part, row in reg.iterrows():
        f = fd.loc[part]
        # A central difference over +-h % carries two scattered values: sqrt(2) scatter / 2h.
        # Both estimate the slope averaged over the tolerance box (the parts are independent
        # and symmetric, so curvature and interactions do not bias the regression's linear
        # term; the +-5 % difference's curvature error is of order h^2 times the third
        # derivative, below 1e-3 degC per % for the gate crossing, the smooth part of T_set).
        sigma = math.hypot(row["se"], math.sqrt(2) * scatter / (2 * f["step_pct"]))
        assert abs(row["degC_per_pct"] - f["degC_per_pct"]) < 5 * sigma, (part, row, f)
    # R6 is in no equation (DESIGN.md 3.4): exactly nothing changes, and the regression sees
    # nothing either.
    assert fd.loc["regulator.R6", "degC_per_pct"] == 0.0
    assert abs(reg.loc["regulator.R6", "degC_per_pct"]) < 4 * reg.loc["regulator.R6", "se"]
    # And the table is not all noise: the thermistor moves T_set by about 0.2 degC per %.
    assert abs(reg.loc["regulator.R25", "degC_per_pct"]) > 50 * reg.loc["regulator.R25", "se"]


def _closed_loop_module():
    # studies/tolerance/closed_loop.py is the study's script, not part of the package.
    spec = importlib.util.spec_from_file_location("tolerance_closed_loop",
                                                  STUDY / "closed_loop.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_closed_loop_locks_near_t_set_so_g_has_three_roots(shipped):
    """Why a root search of g(T_amb) = T - T_amb (the study's first method, closed_loop.root_search) is not
    the averaged model's T_set: within 0.2 degC of T_set the feedback-only loop holds the core
    at the gate crossing whatever the ambient (g = T_gate - T_amb, slope -1), and the unlocked
    branches outside it cross zero again at about +-0.4 degC (studies/README.md)."""
    spec, _ = shipped
    nominal = thermoreg.set_point(studies.averaged_parameters(spec, {}))
    t_set, gate = nominal["t_set"], nominal["gate_crossing"]

    def g(x):
        return sensitivity.closed_loop_t({}, t_set + x) - (t_set + x)

    # Locked: the mean core temperature is the gate crossing (measured to 1e-5 degC), a
    # thousandth of the lock band's width.
    assert abs(sensitivity.closed_loop_t({}, t_set) - gate) < 1e-4
    # Signs of g (measured +0.140, -0.035, +0.197 | -0.203, +0.032, -0.135 degC; the
    # smallest is 3.5 times the unlocked runs' scatter of 0.01 degC): a root below the band,
    # the lock's at T_amb = T_gate, one above.
    signs = [np.sign(g(x)) for x in (-1.0, -0.3, -0.2, 0.2, 0.3, 1.0)]
    assert signs == [1, -1, 1, -1, 1, -1], signs


def test_the_largest_sensitivities_agree_with_closed_loop_simulations(shipped):
    """The closed loop's set point as the zero of its equilibrium line (closed_loop.py, the
    same quantity as the averaged model's T_set, the zero of a line through u~), moved by
    +-5 % of each of the largest three parts, against the regression over the 2,000 samples.
    No bound is a measured gap: the difference must be within 5 sigmas of the two estimates'
    standard errors (regression 0.0026, closed loop 0.0024 degC per %, measured differences
    0.0005..0.0027)."""
    spec, table = shipped
    closed_loop = _closed_loop_module()
    reg = sensitivity.regression(spec, table)
    top = list(reg.sort_values("variance_share", ascending=False)["part"][:3])
    assert set(top) == {"regulator.R1", "regulator.R9", "regulator.R25"}
    cl = sensitivity.line_differences(spec, top).set_index("part")
    reg = reg.set_index("part")
    nominal = thermoreg.set_point(studies.averaged_parameters(spec, {}))
    # The line's slope is the averaged model's -c/(alpha + c) (paper IV-A):
    # its standard error from the scatter is 0.6 %, 5 % leaves room for the bend of g.
    predicted = -nominal["c"] / (nominal["alpha"] + nominal["c"])
    for part in top:
        r, c = reg.loc[part], cl.loc[part]
        assert abs(c["slope"] / predicted - 1) < 0.05, (part, c, predicted)
        assert c["se"] < 0.005, c
        sigma = math.hypot(r["se"], c["se"])
        assert abs(c["degC_per_pct"] - r["degC_per_pct"]) < 5 * sigma, (part, r, c)
    # R25 must move the closed loop's set point by exactly the temperature at which the
    # thermistor shows its nominal resistance (DESIGN.md 3.1): an independent check of the
    # estimator, whatever the loop does near T_set.
    by_name = {p.name: p for p in spec.parameters}
    b = by_name["regulator.B"].nominal
    exact = (closed_loop.thermistor_shift(nominal["gate_crossing"], b, 1.05)
             - closed_loop.thermistor_shift(nominal["gate_crossing"], b, 0.95)) / 10.0
    c = cl.loc["regulator.R25"]
    assert abs(c["degC_per_pct"] - exact) < 5 * c["se"], (c, exact)
