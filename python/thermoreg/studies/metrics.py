"""One run of a study: the simulation and/or the averaged model, and its metrics.

:func:`run_one` is what a Dask worker executes. It never raises: a failing run (a part with a
non-physical value, an FMU error) is returned as a row with status "failed" and the error's
message, so one bad sample does not stop a 2,000-sample study.
"""

from __future__ import annotations

import math
import time

import numpy as np

import thermoreg

from .spec import Spec, averaged_parameters

#: The error metrics use the paper's zoom window: 30 <= T_amb <= 50 degC (section V, Fig. 5;
#: src/scenarios.rs `error_30_50`).
WINDOW = (30.0, 50.0)


def columns(spec: Spec) -> list:
    """The metric columns of a spec's table, in order."""
    out = []
    for m in spec.metrics:
        if m == "spikes":
            out += [f"spikes{i}" for i in range(1, 5)]
        elif m == "ripple":
            out += ["ripple_rms_30_50", "ripple_p2p_30_50"]
        elif m == "t_set":
            out += ["t_set", "c", "K_tuned", "gate_crossing"]
        else:
            out.append(m)
    if spec.t_set_reference == "sample" and "t_set" not in spec.metrics:
        out.append("t_set")
    return out


def _format(spec: Spec, name: str, value):
    kind = spec.types.get(name, "Real")
    if kind == "Integer":
        if float(value) != int(value):
            raise ValueError(f"{name} is an Integer, not {value!r}")
        return str(int(value))
    if kind == "Boolean":
        return "true" if value else "false"
    return repr(float(value))


def ripple(time_: np.ndarray, y: np.ndarray, window, smooth: float):
    """rms and peak-to-peak of y's deviation from its centred moving mean over `smooth`
    seconds (shrinking at the ends) while T_amb is in the window: the definition of
    src/scenarios.rs `ripple`, on the rows selected by `window` (a boolean mask)."""
    dt = time_[1] - time_[0] if len(time_) > 1 else 1.0
    width = max(int(round(smooth / dt)), 1)
    half = width // 2
    prefix = np.concatenate(([0.0], np.cumsum(y)))
    i = np.arange(len(y))
    lo = np.maximum(i - half, 0)
    hi = np.minimum(i + half + 1, len(y))
    mean = (prefix[hi] - prefix[lo]) / (hi - lo)
    dev = (y - mean)[window]
    if dev.size == 0:
        return math.nan, math.nan
    return float(np.sqrt(np.mean(dev * dev))), float(dev.max() - dev.min())


def run_one(spec: Spec, run_id: int, values: dict) -> dict:
    """Runs one point of a study and returns its table row (never raises)."""
    started = time.perf_counter()
    row = {"run_id": run_id}
    row.update({p.name: float(values[p.name]) for p in spec.parameters})
    row.update({c: math.nan for c in columns(spec)})
    row["status"] = "ok"
    row["error"] = ""
    try:
        reference = spec.t_set_nominal if spec.t_set_reference == "nominal" else spec.t_set_reference
        if "t_set" in spec.metrics or spec.t_set_reference == "sample":
            point = thermoreg.set_point(averaged_parameters(spec, values))
            row["t_set"] = point["t_set"]
            if "t_set" in spec.metrics:
                row["c"] = point["c"]
                row["K_tuned"] = point["K"]
                row["gate_crossing"] = point["gate_crossing"]
            if spec.t_set_reference == "sample":
                reference = point["t_set"]
        if spec.simulate():
            settings = {**spec.set, **values}
            overrides = [f"{k}={_format(spec, k, v)}" for k, v in settings.items()]
            variables = [spec.t_core, spec.t_amb]
            if "spikes" in spec.metrics:
                variables += [f"{spec.regulator}.spikes{i}" for i in range(1, 5)]
            result = thermoreg.cosim(
                spec.system, spec.stop, spec.step, spec.algorithm, set=overrides,
                vars=variables, output_interval=spec.output_interval,
            )
            t_core = result[spec.t_core]
            t_amb = result[spec.t_amb]
            window = (t_amb >= WINDOW[0]) & (t_amb <= WINDOW[1])
            if not np.all(np.isfinite(t_core)):
                raise FloatingPointError(f"{spec.t_core} is not finite")
            if {"error_mean_30_50", "error_max_30_50"} & set(spec.metrics):
                # NaN when the run never reaches the window (a short stop time).
                error = np.abs(t_core[window] - reference) if window.any() else np.array([math.nan])
                if "error_mean_30_50" in spec.metrics:
                    row["error_mean_30_50"] = float(np.mean(error))
                if "error_max_30_50" in spec.metrics:
                    row["error_max_30_50"] = float(np.max(error))
            if "T_end" in spec.metrics:
                row["T_end"] = float(t_core[-1])
            if "spikes" in spec.metrics:
                for i in range(1, 5):
                    row[f"spikes{i}"] = float(result[f"{spec.regulator}.spikes{i}"][-1])
            if "ripple" in spec.metrics:
                rms, p2p = ripple(result.time, t_core, window, spec.ripple_smooth)
                row["ripple_rms_30_50"] = rms
                row["ripple_p2p_30_50"] = p2p
    except Exception as e:  # a failed run is a row, not the end of the study
        row["status"] = "failed"
        row["error"] = f"{type(e).__name__}: {e}"
    row["wall_time"] = time.perf_counter() - started
    return row
