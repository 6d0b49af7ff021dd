"""thermoreg: the bio-inspired spiking temperature regulator (Rosito et al.) from Python.

- :func:`cosim` runs an SSP system of FMI 2.0 FMUs through the project's Rust master
  in-process (the GIL is released while it runs) and returns NumPy arrays.
- :func:`tune` and :func:`set_point` evaluate the averaged model of the paper's section IV
  (u~(T), T_set, c, K = alpha/c) for any parameter set.
- :func:`fmu` and :func:`system` give the paths of the FMUs and system files shipped in the
  wheel, e.g. for fmpy: ``fmpy.simulate_fmu(thermoreg.fmu("SpikingRegulator"))``.
- :mod:`thermoreg.studies`: many-run design studies on Dask (``thermoreg-study``).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Mapping, Optional, Sequence, Union

import numpy as np

from . import _native
from ._native import AveragedModelError, CosimError

__all__ = [
    "cosim",
    "tune",
    "set_point",
    "gate_crossing",
    "fmu",
    "system",
    "fmu_dir",
    "Result",
    "CosimError",
    "AveragedModelError",
    "PARAMETER_NAMES",
]

#: Names accepted by :func:`tune` and :func:`set_point`: the SpikingRegulator FMU's parameter
#: names (Table I, the thermistor R25/B/T_ref) and the ThermalPlant's (alpha, gain).
PARAMETER_NAMES = tuple(_native.PARAMETER_NAMES)

_DATA = Path(__file__).resolve().parent / "_data"
FMUS = ("SpikingRegulator", "ThermalPlant", "PeltierPlant", "AmbientProfile")


def fmu_dir() -> Path:
    """The folder of the FMUs shipped in the package."""
    return _DATA / "fmu"


def fmu(name: str) -> Path:
    """Path of a shipped FMU (``SpikingRegulator``, ``ThermalPlant``, ``PeltierPlant``,
    ``AmbientProfile``); a file fmpy and any FMI 2.0 tool can simulate."""
    path = fmu_dir() / f"{name}.fmu"
    if not path.exists():
        raise FileNotFoundError(f"no FMU '{name}' in {fmu_dir()} (shipped: {', '.join(FMUS)})")
    return path


def system(name: str) -> Path:
    """Path of a shipped system file: ``thermoregulator`` (feedforward),
    ``thermoregulator-feedback`` or ``thermoregulator-peltier``."""
    stem = name[:-4] if name.endswith(".ssd") else name
    path = _DATA / "systems" / f"{stem}.ssd"
    if not path.exists():
        shipped = sorted(p.stem for p in (_DATA / "systems").glob("*.ssd"))
        raise FileNotFoundError(f"no system '{name}' shipped (shipped: {', '.join(shipped)})")
    return path


def _system_path(system_: Union[str, os.PathLike]) -> Path:
    """An existing file as given; else a bare name of a shipped system; else the path as
    given, so the master reports the missing file in its own words."""
    p = Path(system_)
    if p.exists() or len(p.parts) > 1:
        return p
    try:
        return system(p.name)
    except FileNotFoundError:
        return p


def _format_value(value) -> str:
    """A `--set` value as the command line takes it. Floats use repr, the shortest text that
    reads back to the same double, so a Python float reaches the FMU bit for bit."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    return str(value)


class Result:
    """The recorded run: ``time`` (n,) and ``values`` (n, m) NumPy arrays, ``columns`` (the
    m names as COMPONENT.VARIABLE), and the master's summary (``steps``, ``wall_time``,
    ``real_time_factor``). ``result["plant.T"]`` is one column."""

    def __init__(self, raw: dict):
        self.columns: list[str] = list(raw["columns"])
        self.time = np.frombuffer(raw["time"], dtype="<f8")
        self.values = np.frombuffer(raw["values"], dtype="<f8").reshape(
            len(self.time), len(self.columns)
        )
        self.steps: int = raw["steps"]
        self.wall_time: float = raw["wall_time"]
        self.real_time_factor: float = raw["real_time_factor"]

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.values[:, self.columns.index(name)]
        except ValueError:
            raise KeyError(f"'{name}' was not recorded (recorded: {', '.join(self.columns)})")

    def __len__(self) -> int:
        return len(self.time)

    def to_dataframe(self):
        """A pandas DataFrame with a ``time`` column first, like the CLI's CSV."""
        import pandas as pd

        frame = pd.DataFrame(self.values, columns=self.columns)
        frame.insert(0, "time", self.time)
        return frame

    def __repr__(self) -> str:
        return f"Result({len(self)} rows, columns={self.columns})"


def cosim(
    system: Union[str, os.PathLike],
    stop: Optional[float],
    step: float,
    algorithm: str = "jacobi",
    set: Optional[Union[Mapping[str, object], Sequence[str]]] = None,
    vars: Optional[Sequence[str]] = None,
    output_interval: Optional[float] = None,
    fmu_dir: Optional[Union[str, os.PathLike]] = None,
    *,
    start: Optional[float] = None,
    tolerance: float = 1e-4,
    dataframe: bool = False,
):
    """Co-simulates an SSP system with the Rust master, as ``thermoreg cosim`` does.

    ``system``: an ``.ssd``/``.ssp`` path, or the name of a shipped system
    (``"thermoregulator"``). ``stop=None`` takes the system's DefaultExperiment stopTime.
    ``set``: ``{"regulator.K": 1.2}`` or ``["regulator.K=1.2"]`` (the CLI's ``--set``).
    ``vars``: the variables to record (default: every output). ``fmu_dir``: where to look for
    each FMU first, by file name (default: the FMUs shipped in this package).
    Returns a :class:`Result`, or a pandas DataFrame with ``dataframe=True``.
    Raises :class:`CosimError` with the master's message when the system or the run fails.
    """
    if set is None:
        overrides: list[str] = []
    elif isinstance(set, Mapping):
        overrides = [f"{k}={_format_value(v)}" for k, v in set.items()]
    else:
        overrides = [str(s) for s in set]
    raw = _native.cosim(
        str(_system_path(system)),
        float(step),
        stop=None if stop is None else float(stop),
        start=None if start is None else float(start),
        algorithm=algorithm,
        tolerance=float(tolerance),
        set=overrides,
        vars=list(vars or []),
        output_interval=None if output_interval is None else float(output_interval),
        fmu_dir=str(fmu_dir if fmu_dir is not None else globals()["fmu_dir"]()),
    )
    result = Result(raw)
    return result.to_dataframe() if dataframe else result


def _items(params: Optional[Mapping[str, float]]):
    return [(str(k), float(v)) for k, v in (params or {}).items()]


def tune(
    params: Optional[Mapping[str, float]] = None,
    *,
    t_min: float = 0.0,
    t_max: float = 80.0,
    t_step: float = 1.0,
    dwell: float = 20.0,
    sample_dt: float = 1e-4,
    model: str = "B",
    fit_half_width: float = 10.0,
) -> dict:
    """The averaged model over the paper's levels (section IV, DESIGN.md 2): measures u~(T)
    at t_min..t_max (20 s per level) and returns ``t_set`` (degC), ``c`` (1/s), ``K`` =
    alpha/c, the paper's ``K_paper`` = 0.9, the fitted slopes, the analytic
    ``gate_crossing`` (V_G1 = V_G2) and the curve ``t``, ``u_mean`` (NumPy arrays).
    ``params`` replaces parts of Table I (names: :data:`PARAMETER_NAMES`); the defaults give
    the numbers of ``thermoreg tune``."""
    out = _native.tune(
        _items(params),
        t_min=float(t_min),
        t_max=float(t_max),
        t_step=float(t_step),
        dwell=float(dwell),
        sample_dt=float(sample_dt),
        model=model,
        fit_half_width=float(fit_half_width),
    )
    out["t"] = np.asarray(out["t"])
    out["u_mean"] = np.asarray(out["u_mean"])
    return out


def gate_crossing(params: Optional[Mapping[str, float]] = None) -> Optional[float]:
    """Where V_G1(T) = V_G2(T) (eqs. gate1, gate2), the analytic estimate of T_set (degC)."""
    return _native.gate_crossing(_items(params))


def set_point(
    params: Optional[Mapping[str, float]] = None,
    *,
    dwell: float = 20.0,
    sample_dt: float = 1e-3,
    model: str = "B",
    fit_half_width: float = 10.0,
) -> dict:
    """The averaged model's T_set, c and K = alpha/c for one part combination (same keys as
    :func:`tune`), at a seventh of its cost (about 0.2 s): the same levels 0..80 degC in the
    same order, with u sampled every 1 ms instead of 0.1 ms. The engine is exact, so the
    trajectory is the same; only the trapezoidal mean of each level changes, by order
    jump * sample_dt / dwell per spike (src/averaged.rs): measured, T_set moves by 5e-5 degC at
    Table I and 2e-3 degC with R25 + 1 %.

    The levels are not shortened to a window around T_set: a level's mean depends on the
    state carried over from the levels before it (near T_set the warm and cold neurons' phase
    wanders, DESIGN.md 3.9), and starting at 28 degC instead of 0 moved T_set by 0.18 degC for
    C1 + 5 %. Raises :class:`AveragedModelError` for an invalid part (e.g. a negative
    resistance) or when u~ has no zero."""
    return tune(params, dwell=dwell, sample_dt=sample_dt, model=model,
                fit_half_width=fit_half_width)
