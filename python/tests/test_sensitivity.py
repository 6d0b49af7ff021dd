"""The tolerance study's sensitivity table (studies/tolerance) against finite differences of
the averaged model for every part and of closed-loop simulations for the largest few.

The table checked is the one the study shipped (studies/tolerance/results/results.parquet,
2,000 samples): a wrong table, a wrong regression or a wrong sample-to-part mapping would
disagree with differences computed here, fresh, one part at a time."""

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from thermoreg import studies
from thermoreg.studies import sensitivity

from conftest import REPO

STUDY = REPO / "studies" / "tolerance"
# Scatter of one averaged-model T_set (tests/test_binding.py, SET_POINT_SCATTER).
SCATTER = 0.006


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
    reg = sensitivity.regression(spec, table).set_index("part")
    fd = sensitivity.finite_differences(spec).set_index("part")
    for part, row in reg.iterrows():
        f = fd.loc[part]
        # Error of a central difference over +-h %: two scattered T_set, sqrt(2) SCATTER,
        # over 2h. The regression's own standard error comes with it. Both estimate the slope
        # averaged over the tolerance box (the parts are independent and symmetric, so
        # curvature and interactions do not bias the regression's linear term); 5 sigma.
        sigma = math.hypot(row["se"], math.sqrt(2) * SCATTER / (2 * f["step_pct"]))
        assert abs(row["degC_per_pct"] - f["degC_per_pct"]) < 5 * sigma, (part, row, f)
    # R6 is in no equation (DESIGN.md 3.4): exactly nothing changes, and the regression sees
    # nothing either.
    assert fd.loc["regulator.R6", "degC_per_pct"] == 0.0
    assert abs(reg.loc["regulator.R6", "degC_per_pct"]) < 4 * reg.loc["regulator.R6", "se"]
    # And the table is not all noise: the thermistor moves T_set by about 0.2 degC per %.
    assert abs(reg.loc["regulator.R25", "degC_per_pct"]) > 50 * reg.loc["regulator.R25", "se"]


def test_the_largest_sensitivities_agree_with_closed_loop_simulations(shipped):
    spec, table = shipped
    reg = sensitivity.regression(spec, table)
    top = list(reg.sort_values("variance_share", ascending=False)["part"][:3])
    cl = sensitivity.closed_loop_differences(spec, top).set_index("part")
    reg = reg.set_index("part")
    for part in top:
        r, c = reg.loc[part], cl.loc[part]
        # The closed loop's set point converges to 1e-4 degC in 3 iterations (last_step); the
        # loop's T is averaged over 200 s, whose own scatter is below 1e-3 degC (measured
        # 2e-4 under 1e-6 relative changes of R25). Allow that, the regression's error, and
        # the averaged model's scatter over the difference step.
        assert c["last_step"] < 1e-3
        sigma = math.hypot(r["se"], math.sqrt(2) * SCATTER / (2 * c["step_pct"]), 1e-3)
        assert abs(r["degC_per_pct"] - c["degC_per_pct"]) < 5 * sigma, (part, r, c)
