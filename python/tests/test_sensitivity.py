"""The tolerance study's sensitivity table (studies/tolerance) against finite differences of
the averaged model for every part and of closed-loop simulations for the largest few.

The table checked is the one the study shipped (studies/tolerance/results/results.parquet,
2,000 samples): a wrong table, a wrong regression or a wrong sample-to-part mapping would
disagree with differences computed here, fresh, one part at a time."""

import math

import numpy as np
import pandas as pd
import pytest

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


#: Measured (studies/README.md): the closed loop's set point moves 15 to 20 % less than the
#: averaged model's for the largest parts (R1 -0.215 against -0.254 degC per %, R9 -0.213 /
#: -0.252, R25 0.176 / 0.213). The bound is that measurement with a margin, not a derived
#: tolerance: the closed loop sees the fine structure of u~ near T_set that the averaged
#: model's line fit over 7 levels smooths out.
CLOSED_LOOP_RELATIVE = 0.25


def test_the_largest_sensitivities_agree_with_closed_loop_simulations(shipped):
    spec, table = shipped
    reg = sensitivity.regression(spec, table)
    top = list(reg.sort_values("variance_share", ascending=False)["part"][:3])
    cl = sensitivity.closed_loop_differences(spec, top).set_index("part")
    reg = reg.set_index("part")
    for part in top:
        r, c = reg.loc[part], cl.loc[part]
        # The root search stopped within 0.01 degC: at most 1e-3 degC per % over +-5 %.
        assert abs(c["last_step"]) < 0.01, c
        assert np.sign(c["degC_per_pct"]) == np.sign(r["degC_per_pct"])
        assert abs(c["degC_per_pct"] / r["degC_per_pct"] - 1) < CLOSED_LOOP_RELATIVE, (part, r, c)
