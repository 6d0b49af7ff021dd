"""thermoreg: the bio-inspired spiking temperature regulator (Rosito et al.) from Python.

- :func:`cosim` runs an SSP system of FMI 2.0 FMUs, or a single FMU, through the project's
  Rust master in-process (the GIL is released while it runs), through Co-Simulation or Model
  Exchange, with inputs from a CSV, a DataFrame or a structured array, and returns NumPy
  arrays (String variables as str).
- :func:`tune` and :func:`set_point` evaluate the averaged model of the paper's section IV
  (u~(T), T_set, c, K = alpha/c) for any parameter set.
- :func:`fmu` and :func:`system` give the paths of the FMUs and system files shipped in the
  wheel, e.g. for fmpy: ``fmpy.simulate_fmu(thermoreg.fmu("SpikingRegulator"))``.
- :mod:`thermoreg.studies`: many-run design studies on Dask (``thermoreg-study``).
"""

from __future__ import annotations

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
    m names: COMPONENT.VARIABLE for a system, VARIABLE for a single FMU), ``types`` (each
    column's FMI type: ``Real``, ``Integer``, ``Boolean``, ``Enumeration`` or ``String``),
    and the master's summary (``steps``, ``rejected_steps``, ``wall_time``,
    ``real_time_factor``, ``ended``). ``result["plant.T"]`` is one column: float64, or for a
    String column an object array of Python str (``values`` holds NaN there, as the master's
    f64 row does). ``ended`` is ``(component, time)`` when an FMU ended the simulation before
    the stop time (FMI 2.0 section 4.2.3; not an error, the rows up to then are kept), else
    ``None``; ``interrupted_at`` the time a Ctrl-C stopped the run at, else ``None``."""

    def __init__(self, raw: dict):
        self.columns: list[str] = list(raw["columns"])
        self.types: list[str] = list(raw["types"])
        self.time = np.frombuffer(raw["time"], dtype="<f8")
        self.values = np.frombuffer(raw["values"], dtype="<f8").reshape(
            len(self.time), len(self.columns)
        )
        text_columns = [c for c, t in zip(self.columns, self.types) if t == "String"]
        flat = np.empty(len(raw["strings"]), dtype=object)
        flat[:] = raw["strings"]
        by_row = flat.reshape(len(self.time), len(text_columns))
        #: The String columns, each an object array of str (one per row).
        self.strings: dict[str, np.ndarray] = {
            name: by_row[:, j] for j, name in enumerate(text_columns)
        }
        self.steps: int = raw["steps"]
        self.rejected_steps: int = raw["rejected_steps"]
        self.wall_time: float = raw["wall_time"]
        self.real_time_factor: float = raw["real_time_factor"]
        self.ended: Optional[tuple[str, float]] = raw["ended"]
        #: The time the run reached when Ctrl-C stopped it, else None.
        self.interrupted_at: Optional[float] = raw["interrupted_at"]

    def __getitem__(self, name: str) -> np.ndarray:
        if name in self.strings:
            return self.strings[name]
        try:
            return self.values[:, self.columns.index(name)]
        except ValueError:
            raise KeyError(f"'{name}' was not recorded (recorded: {', '.join(self.columns)})")

    def __len__(self) -> int:
        return len(self.time)

    def to_dataframe(self):
        """A pandas DataFrame with a ``time`` column first, like the CLI's CSV; String columns
        hold Python str (object dtype), the others float64."""
        import pandas as pd

        frame = pd.DataFrame(self.values, columns=self.columns)
        for name, texts in self.strings.items():
            frame[name] = pd.Series(texts, dtype=object)
        frame.insert(0, "time", self.time)
        return frame

    def __repr__(self) -> str:
        return f"Result({len(self)} rows, columns={self.columns})"


def _input_arguments(input) -> dict:
    """The native function's input arguments: a CSV path as it is (the master reads it, as
    ``--input``), else the columns of a DataFrame or a structured array as float64 lists
    (Booleans as 0/1, as the CLI reads ``true``/``false``)."""
    if input is None:
        return {}
    if isinstance(input, (str, os.PathLike)):
        return {"input_file": str(input)}
    try:
        import pandas as pd
    except ImportError:  # pandas is a dependency; a structured array needs no pandas.
        pd = None
    if pd is not None and isinstance(input, pd.DataFrame):
        label = "input (DataFrame)"
        names = [str(c) for c in input.columns]
        column = lambda name: input[name].to_numpy()  # noqa: E731
        if len(set(names)) != len(names):
            raise ValueError(f"{label}: column names repeat ({', '.join(names)})")
    elif isinstance(input, np.ndarray) and input.dtype.names is not None:
        label = "input (structured array)"
        names = list(input.dtype.names)
        column = lambda name: np.asarray(input[name])  # noqa: E731
    else:
        raise TypeError(
            "input must be a CSV path, a pandas DataFrame or a NumPy structured array with a"
            f" 'time' column, not {type(input).__name__}"
        )
    if "time" not in names:
        raise ValueError(f"{label}: no 'time' column (columns: {', '.join(names)})")
    columns = {}
    for name in names:
        values = column(name)
        if values.ndim != 1 or values.dtype.kind not in "biuf":
            raise ValueError(
                f"{label}: column '{name}' holds {values.dtype} values, not numbers (the input"
                " feeds Real, Integer, Boolean and Enumeration inputs, as the CLI's CSV does)"
            )
        columns[name] = values.astype(np.float64).tolist()
    others = [n for n in names if n != "time"]
    return {
        "input_label": label,
        "input_names": others,
        "input_time": columns["time"],
        "input_columns": [columns[n] for n in others],
    }


def cosim(
    system: Union[str, os.PathLike],
    stop: Optional[float] = None,
    step: Optional[float] = None,
    algorithm: str = "jacobi",
    set: Optional[Union[Mapping[str, object], Sequence[str]]] = None,
    vars: Optional[Sequence[str]] = None,
    output_interval: Optional[float] = None,
    fmu_dir: Optional[Union[str, os.PathLike]] = None,
    *,
    start: Optional[float] = None,
    tolerance: Optional[float] = None,
    interface: str = "cs",
    rtol: Optional[float] = None,
    atol: Optional[float] = None,
    max_step: Optional[float] = None,
    input=None,
    lenient: bool = False,
    dataframe: bool = False,
):
    """Co-simulates an SSP system, or runs a single FMU, with the Rust master, as
    ``thermoreg cosim`` does (the same options give the same numbers, bit for bit).

    ``system``: an ``.ssd``/``.ssp`` path, the name of a shipped system
    (``"thermoregulator"``), or an ``.fmu``: a system of one component, whose variables are
    named without a component (``set={"h": 2}``, ``vars=["h"]``, columns ``h``, input columns
    ``h``), as fmpy names them.
    ``stop``, ``start``: default to the DefaultExperiment's stopTime and startTime (0).
    ``step``: the communication step (for ``algorithm="adaptive"`` the largest step; for
    ``interface="me"`` the output grid when no FMU runs through Co-Simulation); needed for a
    system, for an FMU it defaults to its DefaultExperiment stepSize.
    ``algorithm``: ``"jacobi"``, ``"gauss-seidel"`` or ``"adaptive"``; ``tolerance`` is the
    adaptive algorithm's (default 1e-4) and refused with the others, as ``--tolerance`` is.
    ``interface``: ``"cs"`` (Co-Simulation, each FMU integrates itself) or ``"me"`` (Model
    Exchange for every FMU that offers it: the master integrates them together with DOPRI5
    and event location, docs/master.md); ``rtol`` (default 1e-8), ``atol`` (1e-10) and
    ``max_step`` (0.1 s) are that solver's, refused with ``"cs"``.
    ``set``: ``{"regulator.K": 1.2}`` or ``["regulator.K=1.2"]`` (the CLI's ``--set``).
    ``vars``: the variables to record (default: every output).
    ``input``: top-level inputs, as ``--input``: a CSV path in fmpy's format, or a pandas
    DataFrame or NumPy structured array with a ``time`` column and columns named like the
    inputs (fmpy's ``simulate_fmu(input=...)``); continuous Real inputs are interpolated
    linearly between rows, the others hold the last row at or before the time; before the
    first row the first holds, after the last the last. A column that names no input is
    refused with the master's message.
    ``fmu_dir``: where to look for each FMU of a system first, by file name (default: the
    FMUs shipped in this package); refused for a single FMU.
    ``lenient``: run FMUs whose model description breaks a rule of FMI 2.0, with warnings.
    Returns a :class:`Result`, or a pandas DataFrame with ``dataframe=True`` (String columns
    as Python str, object dtype).
    Raises :class:`CosimError` with the master's message when the system or the run fails,
    ValueError for a malformed ``set`` entry or input.
    Ctrl-C (SIGINT) ends a run after its current step, as it does the CLI's: the FMUs are
    terminated and the KeyboardInterrupt carries the rows so far as ``.result`` (its
    ``interrupted_at`` is the time reached). The run goes on in a thread of its own, so this
    holds when ``cosim`` is called from Python's main thread.
    """
    if set is None:
        overrides: list[str] = []
    elif isinstance(set, Mapping):
        overrides = [f"{k}={_format_value(v)}" for k, v in set.items()]
    else:
        overrides = [str(s) for s in set]
    path = _system_path(system)
    single_fmu = path.suffix.lower() == ".fmu"
    if fmu_dir is not None:
        folder = str(fmu_dir)
    elif single_fmu:
        folder = None
    else:
        folder = str(globals()["fmu_dir"]())
    number = lambda x: None if x is None else float(x)  # noqa: E731
    try:
        raw = _native.cosim(
            str(path),
            number(step),
            stop=number(stop),
            start=number(start),
            algorithm=algorithm,
            tolerance=number(tolerance),
            set=overrides,
            vars=list(vars or []),
            output_interval=number(output_interval),
            fmu_dir=folder,
            fmu_dir_given=fmu_dir is not None,
            interface=interface,
            rtol=number(rtol),
            atol=number(atol),
            max_step=number(max_step),
            lenient=bool(lenient),
            **_input_arguments(input),
        )
    except KeyboardInterrupt as interrupt:
        # The master stopped after its current step and kept the rows so far (the native
        # module puts them on the exception); they become the exception's `result`.
        partial = getattr(interrupt, "partial", None)
        if partial is not None:
            result = Result(partial)
            interrupt.result = result.to_dataframe() if dataframe else result
            del interrupt.partial
        raise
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
