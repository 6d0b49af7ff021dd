"""Sensitivity of T_set to each part: from a Monte Carlo table, and two checks of it.

- :func:`regression`: least squares of the samples' T_set on the parts' deviations in %, over
  the whole Monte Carlo table (all parts varying at once). With independent parts drawn
  symmetrically about their nominal values, each coefficient is the mean slope over the
  tolerance box: the degC per +1 % of that part, with the others at random.
- :func:`finite_differences`: central differences of the averaged model (thermoreg.set_point)
  about the nominal parts, one part at a time.
- :func:`closed_loop_differences`: the same, but each T_set is read off a closed-loop
  simulation through the FMUs and the master (see its docstring for how).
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


def closed_loop_set_point(values: dict, t_start: float, tolerance: float = 1e-3,
                          evaluations: int = 8, **kwargs) -> dict:
    """The set point of one part combination as the closed loop shows it: the ambient
    temperature at which the loop holds the core at the ambient itself. There the plant
    needs no heating or cooling (alpha (T_amb - T) = A(V_out) = 0 on average), so the
    regulator's mean output is zero: the zero of u~ that the averaged model calls T_set, found
    here without the averaged model. It is the root of g(T_amb) = T(T_amb) - T_amb, with
    T(T_amb) the loop's mean core temperature (closed_loop_t); at equilibrium
    T = T_set' + alpha/(alpha + c)(T_amb - T_set'), so g is close to linear with slope
    -c/(alpha + c). The first step is a fixed-point step (T_amb <- T), then secant steps, until
    a step is below `tolerance` degC. Returns the root and the last step."""
    x0, g0 = t_start, closed_loop_t(values, t_start, **kwargs) - t_start
    x1 = x0 + g0
    step = g0
    for _ in range(evaluations - 1):
        if abs(step) < tolerance:
            break
        g1 = closed_loop_t(values, x1, **kwargs) - x1
        if g1 == g0:
            break
        step = -g1 * (x1 - x0) / (g1 - g0)
        x0, g0, x1 = x1, g1, x1 + step
    return {"t_set": x1, "last_step": step}


#: Step of the closed-loop differences (relative). Within about 0.3 degC of T_set the loop's
#: mean T does not follow T_amb smoothly (measured: T_amb = T_set + 0.3 gives T = T_set + 0.33;
#: R1 + 1 % moved the loop's set point up, R1 + 5 % down, as the gate crossing does): the
#: fine structure of u~ where the warm and cold neurons beat (DESIGN.md 3.9). A +-5 % step
#: moves the largest parts' set point by about 1.2 degC, well beyond it.
CLOSED_LOOP_STEP = 0.05


def closed_loop_differences(spec: Spec, names, rel_step=CLOSED_LOOP_STEP,
                            **kwargs) -> pd.DataFrame:
    """Central differences of :func:`closed_loop_set_point`, degC per +1 %, each part moved by
    +-`rel_step`, the root search started at the nominal T_set."""
    t_set = spec.t_set_nominal
    if t_set is None:
        t_set = thermoreg.set_point(averaged_parameters(spec, {}))["t_set"]
    rows = []
    by_name = {p.name: p for p in spec.parameters}
    for name in names:
        p = by_name[name]
        h = rel_step
        lo = closed_loop_set_point({name: p.nominal * (1 - h)}, t_set, **kwargs)
        hi = closed_loop_set_point({name: p.nominal * (1 + h)}, t_set, **kwargs)
        rows.append({"part": name, "step_pct": 100 * h,
                     "degC_per_pct": (hi["t_set"] - lo["t_set"]) / (2 * 100 * h),
                     "last_step": max(abs(lo["last_step"]), abs(hi["last_step"]))})
    return pd.DataFrame(rows)
