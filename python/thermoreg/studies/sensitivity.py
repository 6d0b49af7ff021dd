"""Sensitivity of T_set to each part: from a Monte Carlo table, and two checks of it.

- :func:`regression`: least squares of the samples' T_set on the parts' deviations in %, over
  the whole Monte Carlo table (all parts varying at once). With independent parts drawn
  symmetrically about their nominal values, each coefficient is the mean slope over the
  tolerance box: the degC per +1 % of that part, with the others at random.
- :func:`finite_differences`: central differences of the averaged model (thermoreg.set_point)
  about the nominal parts, one part at a time.
- :func:`line_differences`: the same, but each T_set is read off closed-loop simulations
  through the FMUs and the master: the zero of a line through g(T_amb) = T - T_amb fitted
  1..3 degC either side of T_set (:func:`equilibrium_line`). Not a root search of g: near
  T_set the feedback-only loop locks the core at the gate crossing, so g has three roots
  (studies/README.md, "closed loop").
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

import thermoreg

from .spec import Spec, averaged_parameters


def _random_parts(spec: Spec):
    return [p for p in spec.parameters if p.kind in ("uniform", "normal")]


def regression(spec: Spec, table: pd.DataFrame, column: str = "t_set") -> pd.DataFrame:
    """degC per +1 % of each part, its standard error, and the part's share of the variance
    of `column` (coefficient^2 * variance of the part's deviation / variance of T_set)."""
    ok = table[table["status"] == "ok"]
    parts = _random_parts(spec)
    x = np.column_stack([(ok[p.name].to_numpy() / p.nominal - 1.0) * 100.0 for p in parts])
    y = ok[column].to_numpy()
    design = np.column_stack([np.ones(len(y)), x])
    coef, *_ = np.linalg.lstsq(design, y, rcond=None)
    residual = y - design @ coef
    dof = max(len(y) - design.shape[1], 1)
    sigma2 = residual @ residual / dof
    cov = sigma2 * np.linalg.inv(design.T @ design)
    se = np.sqrt(np.diag(cov))
    var_y = float(np.var(y, ddof=1))
    rows = []
    for j, p in enumerate(parts):
        s = coef[j + 1]
        rows.append({
            "part": p.name,
            "tolerance_pct": 100.0 * (p.tolerance if p.tolerance is not None else math.nan),
            "degC_per_pct": s,
            "se": se[j + 1],
            "variance_share": s * s * float(np.var(x[:, j], ddof=1)) / var_y,
        })
    out = pd.DataFrame(rows)
    out.attrs["residual_sd"] = math.sqrt(sigma2)
    out.attrs["r_squared"] = 1.0 - float(residual @ residual) / (var_y * (len(y) - 1))
    return out


#: Step of the averaged model's finite differences (relative). The averaged T_set of a part
#: combination scatters about the smooth trend by 0.067 degC (sd; the residual of the
#: regression over the 2,000 samples of studies/tolerance): near T_set the warm and cold
#: neurons' relative phase sets each level's mean (DESIGN.md 3.9), and any change of a part
#: reshuffles it. A central difference over +-5 % carries 0.067 sqrt(2) / 10 = 0.0095 degC per
#: % of that; over +-1 % it would be 0.047, the size of the smaller sensitivities.
AVERAGED_STEP = 0.05


def finite_differences(spec: Spec, names=None, rel_step=AVERAGED_STEP) -> pd.DataFrame:
    """Central differences of the averaged model's T_set about the nominal parts, in degC per
    +1 %, over +-`rel_step` (see AVERAGED_STEP)."""
    rows = []
    for p in _random_parts(spec):
        if names is not None and p.name not in names:
            continue
        h = rel_step
        t = {}
        for sign in (+1, -1):
            values = {p.name: p.nominal * (1 + sign * h)}
            t[sign] = thermoreg.set_point(averaged_parameters(spec, values))["t_set"]
        rows.append({"part": p.name, "step_pct": 100 * h,
                     "degC_per_pct": (t[1] - t[-1]) / (2 * 100 * h)})
    return pd.DataFrame(rows)


def closed_loop_t(values: dict, t_amb: float, settle: float = 20.0, average: float = 200.0,
                  step: float = 0.001) -> float:
    """Mean core temperature of the feedback-only loop (K = 0) of the paper's plant through
    the FMUs and the master, ambient held at `t_amb`, over `average` s after `settle` s."""
    overrides = {
        "ambient.mode": 0, "ambient.T_start": t_amb, "plant.T_start": t_amb,
        "regulator.feedforward": False, "regulator.K": 0.0, "regulator.model": 1,
    }
    overrides.update(values)
    r = thermoreg.cosim("thermoregulator", settle + average, step, set=overrides,
                        vars=["plant.T"], output_interval=0.01)
    return float(np.mean(r["plant.T"][r.time >= settle]))


#: Offsets x = T_amb - T_set (degC) of the closed-loop runs whose line gives the set point:
#: 1 to 3 degC on each side, symmetric so that a bend of g that is even in x does not move
#: the zero to first order. The inner edge leaves out the lock band (|x| <= 0.2 on a 0.1 degC
#: grid) and the bend of the unlocked branches towards zero next to it (0.024..0.027 degC
#: nearer zero than the line at |x| = 0.6, within the runs' scatter of 0.01 degC from
#: |x| = 0.9 on); the outer edge keeps to the 7 levels (+-3 degC) of the averaged model's line.
OFFSETS = np.r_[-np.arange(3.0, 0.99, -0.25), np.arange(1.0, 3.01, 0.25)]

#: Relative step of the closed-loop central differences, the averaged model's (+-5 %,
#: sensitivity.AVERAGED_STEP), so both are secants over the same span.
STEP = 0.05


def equilibrium_line(values: dict, centre: float, offsets=OFFSETS, **kwargs) -> dict:
    """Fits g(T_amb) = T - T_amb = a + b (T_amb - centre) to feedback-only closed-loop runs at
    T_amb = centre + offsets, for the parts `values` (COMPONENT.VARIABLE -> value). Returns
    the zero centre - a/b, its standard error (from the residuals, through the delta method),
    the slope b, the residual sd and the points."""
    x = np.asarray(offsets, dtype=float)
    g = np.array([closed_loop_t(values, centre + xi, **kwargs) - (centre + xi) for xi in x])
    design = np.column_stack([np.ones_like(x), x])
    (a, b), *_ = np.linalg.lstsq(design, g, rcond=None)
    residual = g - design @ np.array([a, b])
    s2 = float(residual @ residual) / (len(x) - 2)
    cov = s2 * np.linalg.inv(design.T @ design)
    grad = np.array([-1.0 / b, a / b**2])
    return {"t_set": centre - a / b, "se": math.sqrt(float(grad @ cov @ grad)), "slope": b,
            "residual_sd": math.sqrt(s2), "t_amb": centre + x, "g": g}


def averaged_t_set(spec, values: dict) -> float:
    """The averaged model's T_set for the parts `values` (thermoreg.set_point)."""
    return thermoreg.set_point(averaged_parameters(spec, values))["t_set"]


def line_differences(spec, names, rel_step=STEP, **kwargs) -> pd.DataFrame:
    """Central differences of the closed loop's set point (equilibrium_line), degC per +1 %,
    each part moved by +-`rel_step` alone. Each line is centred on the averaged T_set of the
    same parts, so that the offsets leave out that part combination's lock band; the zero is
    the closed loop's (a centre off by d moves nothing but which points are used, as long as
    d is well inside the 0.6 degC margin)."""
    by_name = {p.name: p for p in spec.parameters}
    rows = []
    for name in names:
        p = by_name[name]
        ends = {}
        for sign in (+1, -1):
            values = {name: p.nominal * (1 + sign * rel_step)}
            ends[sign] = equilibrium_line(values, averaged_t_set(spec, values), **kwargs)
        span = 2 * 100 * rel_step
        rows.append({
            "part": name, "step_pct": 100 * rel_step,
            "degC_per_pct": (ends[1]["t_set"] - ends[-1]["t_set"]) / span,
            "se": math.hypot(ends[1]["se"], ends[-1]["se"]) / span,
            "slope": 0.5 * (ends[1]["slope"] + ends[-1]["slope"]),
            "residual_sd": max(ends[1]["residual_sd"], ends[-1]["residual_sd"]),
        })
    return pd.DataFrame(rows)
