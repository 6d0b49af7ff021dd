"""Study specs (TOML): parsing, checking before anything runs, and expanding into runs.

A spec names the system, the run settings, the parameters and how they vary, and the metrics
(python/README.md, "Study specs", documents every key). Every problem is reported as
``FILE: KEY: message``, and the parameter names are checked against the FMUs' own model
descriptions, so a typo is refused before the first run, not found in 2,000 failed rows.
"""

from __future__ import annotations

import difflib
import hashlib
import itertools
import json
import math
import sys
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import asdict, dataclass, field
from pathlib import Path
from statistics import NormalDist
from typing import Any, Optional

import numpy as np

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

import thermoreg

#: Metrics a spec may ask for (see metrics.py for their definitions).
METRICS = (
    "error_mean_30_50",
    "error_max_30_50",
    "T_end",
    "spikes",
    "ripple",
    "t_set",
)
#: Metrics that need a closed-loop simulation; `t_set` alone needs only the averaged model.
SIMULATED_METRICS = {"error_mean_30_50", "error_max_30_50", "T_end", "spikes", "ripple"}
DISTRIBUTIONS = ("uniform", "normal")
ALGORITHMS = ("jacobi", "gauss-seidel", "adaptive")


class SpecError(ValueError):
    """A spec refused before anything runs; the message names the file and the key."""


@dataclass
class Parameter:
    """One varied parameter, COMPONENT.VARIABLE."""

    name: str
    nominal: float
    #: "values" (a list or grid, for sampling "grid") or a distribution (sampling "random").
    kind: str
    values: list = field(default_factory=list)
    #: Relative half width (uniform) or relative standard deviation (normal) about `nominal`.
    tolerance: Optional[float] = None
    low: Optional[float] = None
    high: Optional[float] = None


@dataclass
class Spec:
    file: str
    name: str
    system: str
    stop: float
    step: float
    algorithm: str
    output_interval: Optional[float]
    set: dict
    parameters: list
    sampling: str
    samples: int
    seed: Optional[int]
    metrics: list
    t_core: str
    t_amb: str
    regulator: Optional[str]
    plant: Optional[str]
    #: Reference for the error metrics: "nominal", "sample" or a number (degC).
    t_set_reference: Any
    #: Nominal T_set of the averaged model, computed once when the spec is loaded.
    t_set_nominal: Optional[float]
    ripple_smooth: float
    #: Nominal value of every averaged-model parameter of the regulator and the plant.
    averaged_nominal: dict
    #: COMPONENT -> the FMU's modelIdentifier.
    components: dict
    #: COMPONENT.VARIABLE -> Real, Integer, Boolean (of the set and varied variables).
    types: dict

    def simulate(self) -> bool:
        return any(m in SIMULATED_METRICS for m in self.metrics)

    def digest(self) -> str:
        """Identifies the runs: a table written under another digest is not resumed."""
        d = asdict(self)
        d.pop("file")
        # The system by its content, not its path: the same study in another checkout (or
        # with the package installed elsewhere) is the same study.
        d["system"] = hashlib.sha256(Path(self.system).read_bytes()).hexdigest()
        return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _fail(file: str, key: str, message: str):
    raise SpecError(f"{file}: {key}: {message}")


def _suggest(name: str, known) -> str:
    close = difflib.get_close_matches(name, list(known), n=1)
    return f"; did you mean '{close[0]}'?" if close else ""


def _number(file, key, value, positive=False, allow_zero=False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        _fail(file, key, f"must be a finite number, not {value!r}")
    if positive and not (value > 0 or (allow_zero and value == 0)):
        _fail(file, key, f"must be {'non-negative' if allow_zero else 'positive'}, not {value!r}")
    return float(value)


SSD = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"
SSV = "{http://ssp-standard.org/SSP1/SystemStructureParameterValues}"


def _read_system(path: Path, fmu_dir: Path):
    """Components of an .ssd: name -> (modelIdentifier, {variable: (causality, start)}),
    with the start values replaced by the system file's parameter bindings, as the master
    applies them."""
    root = ET.parse(path).getroot()
    components = {}
    types = {}
    for comp in root.iter(f"{SSD}Component"):
        name = comp.get("name")
        source = Path(comp.get("source", ""))
        fmu = fmu_dir / source.name
        if not fmu.exists():
            fmu = (path.parent / source).resolve()
        with zipfile.ZipFile(fmu) as z:
            md = ET.fromstring(z.read("modelDescription.xml"))
        variables = {}
        for sv in md.iter("ScalarVariable"):
            start = None
            for child in sv:
                types[f"{name}.{sv.get('name')}"] = child.tag
                if child.get("start") is not None:
                    text = child.get("start")
                    start = {"true": 1.0, "false": 0.0}.get(text, None)
                    if start is None:
                        try:
                            start = float(text)
                        except ValueError:
                            start = None
            variables[sv.get("name")] = (sv.get("causality", "local"), start)
        for p in comp.iter(f"{SSV}Parameter"):
            for child in p:
                value = child.get("value")
                if value is not None and p.get("name") in variables:
                    v = {"true": 1.0, "false": 0.0}.get(value)
                    causality = variables[p.get("name")][0]
                    variables[p.get("name")] = (causality, float(value) if v is None else v)
        model_identifier = None
        for cs in md.iter("CoSimulation"):
            model_identifier = cs.get("modelIdentifier")
        components[name] = (model_identifier, variables)
    return components, types


def _grid(file, key, g) -> list:
    if isinstance(g, list):
        return [_number(file, f"{key}", v) for v in g]
    if not isinstance(g, dict):
        _fail(file, key, "must be a list of values or a table {start, stop, step}")
    unknown = set(g) - {"start", "stop", "step"}
    if unknown:
        _fail(file, f"{key}.{sorted(unknown)[0]}", "unknown key (start, stop, step)")
    for k in ("start", "stop", "step"):
        if k not in g:
            _fail(file, f"{key}.{k}", "missing")
    start = _number(file, f"{key}.start", g["start"])
    stop = _number(file, f"{key}.stop", g["stop"])
    step = _number(file, f"{key}.step", g["step"], positive=True)
    n = int(math.floor((stop - start) / step + 1e-9)) + 1
    if n < 1:
        _fail(file, f"{key}.stop", "below start")
    # start + i*step, not repeated addition, so K = 0.25*i exactly where it can be.
    return [start + i * step for i in range(n)]


def load_spec(path, fmu_dir=None) -> Spec:
    """Reads and checks a spec. Raises :class:`SpecError` naming the file and the key."""
    path = Path(path)
    file = str(path)
    try:
        raw = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise SpecError(f"{file}: no such file")
    except tomllib.TOMLDecodeError as e:
        raise SpecError(f"{file}: malformed TOML: {e}")
    fmu_dir = Path(fmu_dir) if fmu_dir else thermoreg.fmu_dir()

    top = {"name", "description", "run", "parameters", "sampling", "metrics"}
    for k in raw:
        if k not in top:
            _fail(file, k, f"unknown key{_suggest(k, top)} (known: {', '.join(sorted(top))})")
    run = raw.get("run")
    if not isinstance(run, dict):
        _fail(file, "run", "missing table [run]")
    run_keys = {"system", "stop", "step", "algorithm", "output_interval", "set"}
    for k in run:
        if k not in run_keys:
            _fail(file, f"run.{k}", f"unknown key{_suggest(k, run_keys)}")

    # The system: a path relative to the spec, or the name of a shipped system.
    if "system" not in run:
        _fail(file, "run.system", "missing")
    system_name = str(run["system"])
    candidate = (path.parent / system_name)
    if candidate.is_file():
        system = candidate.resolve()
    else:
        try:
            system = thermoreg.system(system_name)
        except FileNotFoundError as e:
            _fail(file, "run.system", f"unknown system '{system_name}' ({e})")
    try:
        components, types = _read_system(system, fmu_dir)
    except (OSError, ET.ParseError, zipfile.BadZipFile, KeyError) as e:
        _fail(file, "run.system", f"cannot read {system}: {e}")

    stop = _number(file, "run.stop", run.get("stop", float("nan")), positive=True)
    step = _number(file, "run.step", run.get("step", float("nan")), positive=True)
    algorithm = run.get("algorithm", "jacobi")
    if algorithm not in ALGORITHMS:
        _fail(file, "run.algorithm", f"'{algorithm}' is not one of {', '.join(ALGORITHMS)}")
    output_interval = run.get("output_interval")
    if output_interval is not None:
        output_interval = _number(file, "run.output_interval", output_interval, positive=True)

    def check_variable(key: str, name: str, settable: bool = True):
        comp, _, var = name.partition(".")
        if not var:
            _fail(file, key, f"'{name}' is not COMPONENT.VARIABLE")
        if comp not in components:
            _fail(file, key, f"unknown component '{comp}'{_suggest(comp, components)} "
                  f"(components of {system.name}: {', '.join(components)})")
        variables = components[comp][1]
        if var not in variables:
            _fail(file, key, f"unknown parameter '{var}' of component '{comp}' "
                  f"({components[comp][0]}){_suggest(var, variables)}")
        if settable and variables[var][0] not in ("parameter", "input"):
            _fail(file, key, f"'{name}' is an {variables[var][0]}, not a parameter or an input")
        return comp, var

    fixed = run.get("set", {})
    if not isinstance(fixed, dict):
        _fail(file, "run.set", "must be a table of COMPONENT.VARIABLE = value")
    fixed_set = {}
    for k, v in fixed.items():
        check_variable(f"run.set.'{k}'", k)
        if isinstance(v, bool):
            fixed_set[k] = v
        elif v == "K_tuned":
            # The gain K = alpha/c the averaged model tunes for the nominal parts (paper IV-B);
            # derived when the spec is loaded, never written into a spec (DESIGN.md 3.6).
            fixed_set[k] = v
        else:
            fixed_set[k] = _number(file, f"run.set.'{k}'", v)

    sampling = raw.get("sampling", {"method": "grid"})
    method = sampling.get("method", "grid")
    if method not in ("grid", "random"):
        _fail(file, "sampling.method", f"'{method}' is not grid or random")
    for k in sampling:
        if k not in ("method", "samples", "seed"):
            _fail(file, f"sampling.{k}", "unknown key (method, samples, seed)")
    samples, seed = 0, None
    if method == "random":
        if "seed" not in sampling:
            _fail(file, "sampling.seed", "random sampling needs a seed, so the study can be redone")
        seed = sampling["seed"]
        if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
            _fail(file, "sampling.seed", f"must be a non-negative integer, not {seed!r}")
        samples = sampling.get("samples")
        if not isinstance(samples, int) or isinstance(samples, bool) or samples < 1:
            _fail(file, "sampling.samples", f"must be a positive integer, not {samples!r}")

    params = raw.get("parameters", {})
    if not isinstance(params, dict) or not params:
        _fail(file, "parameters", "needs at least one parameter table")
    parameters = []
    for name, p in params.items():
        key = f"parameters.'{name}'"
        comp, var = check_variable(key, name)
        nominal = components[comp][1][var][1]
        if name in fixed_set:
            nominal = float(fixed_set[name])
        if not isinstance(p, dict):
            _fail(file, key, "must be a table")
        allowed = {"values", "grid", "distribution", "tolerance", "low", "high", "nominal"}
        for k in p:
            if k not in allowed:
                _fail(file, f"{key}.{k}", f"unknown key{_suggest(k, allowed)}")
        if "nominal" in p:
            nominal = _number(file, f"{key}.nominal", p["nominal"])
        if "values" in p or "grid" in p:
            if method != "grid":
                _fail(file, key, "values/grid need sampling.method = \"grid\"")
            values = _grid(file, f"{key}.values", p["values"]) if "values" in p else \
                _grid(file, f"{key}.grid", p["grid"])
            if not values:
                _fail(file, key, "no values")
            parameters.append(Parameter(name, nominal if nominal is not None else values[0],
                                        "values", values))
            continue
        if "distribution" not in p:
            _fail(file, key, "needs values, grid or distribution")
        if method != "random":
            _fail(file, key, "a distribution needs sampling.method = \"random\"")
        dist = p["distribution"]
        if dist not in DISTRIBUTIONS:
            _fail(file, f"{key}.distribution", f"'{dist}' is not one of {', '.join(DISTRIBUTIONS)}")
        if nominal is None:
            _fail(file, f"{key}.nominal", "the FMU has no start value: give nominal")
        if "tolerance" in p:
            tol = _number(file, f"{key}.tolerance", p["tolerance"], positive=True, allow_zero=True)
            parameters.append(Parameter(name, nominal, dist, tolerance=tol))
        elif dist == "uniform" and "low" in p and "high" in p:
            low = _number(file, f"{key}.low", p["low"])
            high = _number(file, f"{key}.high", p["high"])
            if not high >= low:
                _fail(file, f"{key}.high", f"must not be below low = {low}")
            parameters.append(Parameter(name, nominal, dist, low=low, high=high))
        else:
            _fail(file, f"{key}.tolerance", "missing (or low and high, for uniform)")

    metrics_table = raw.get("metrics", {})
    mkeys = {"compute", "t_set", "t_core", "t_amb", "ripple_smooth"}
    for k in metrics_table:
        if k not in mkeys:
            _fail(file, f"metrics.{k}", f"unknown key{_suggest(k, mkeys)}")
    metrics = metrics_table.get("compute", ["error_mean_30_50", "error_max_30_50", "T_end", "spikes"])
    for m in metrics:
        if m not in METRICS:
            _fail(file, "metrics.compute", f"unknown metric '{m}'{_suggest(m, METRICS)} "
                  f"(known: {', '.join(METRICS)})")
    t_core = metrics_table.get("t_core", "plant.T")
    t_amb = metrics_table.get("t_amb", "ambient.T_amb")
    if any(m in SIMULATED_METRICS for m in metrics):
        check_variable("metrics.t_core", t_core, settable=False)
        check_variable("metrics.t_amb", t_amb, settable=False)
    ripple_smooth = _number(file, "metrics.ripple_smooth", metrics_table.get("ripple_smooth", 1.0),
                            positive=True)
    reference = metrics_table.get("t_set", "nominal")
    if not (reference in ("nominal", "sample") or
            (isinstance(reference, (int, float)) and not isinstance(reference, bool))):
        _fail(file, "metrics.t_set", f"must be \"nominal\", \"sample\" or a number, not {reference!r}")

    regulator = next((c for c, (mi, _) in components.items() if mi == "SpikingRegulator"), None)
    plant = next((c for c, (mi, _) in components.items() if mi == "ThermalPlant"), None)
    averaged_nominal = {}
    if regulator:
        for var, (causality, start) in components[regulator][1].items():
            if var in thermoreg.PARAMETER_NAMES and causality == "parameter" and start is not None:
                averaged_nominal[f"{regulator}.{var}"] = start
    if plant:
        for var in ("alpha", "gain"):
            start = components[plant][1].get(var, (None, None))[1]
            if start is not None:
                averaged_nominal[f"{plant}.{var}"] = start
    for k, v in fixed_set.items():
        if k in averaged_nominal:
            averaged_nominal[k] = float(v)
    nominal_point = None
    if any(v == "K_tuned" for v in fixed_set.values()):
        if regulator is None:
            _fail(file, "run.set", "\"K_tuned\" needs a SpikingRegulator component")
        nominal_point = thermoreg.set_point({k.split(".", 1)[1]: v
                                             for k, v in averaged_nominal.items()})
        fixed_set = {k: (nominal_point["K"] if v == "K_tuned" else v) for k, v in fixed_set.items()}

    needs_t_set = "t_set" in metrics or reference != "nominal" or any(
        m in ("error_mean_30_50", "error_max_30_50") for m in metrics)
    if needs_t_set and regulator is None:
        _fail(file, "metrics", "T_set needs a SpikingRegulator component in the system")
    spec = Spec(
        file=file, name=str(raw.get("name", path.parent.name)), system=str(system),
        stop=stop, step=step, algorithm=algorithm, output_interval=output_interval,
        set=fixed_set, parameters=parameters, sampling=method, samples=samples, seed=seed,
        metrics=list(metrics), t_core=t_core, t_amb=t_amb, regulator=regulator, plant=plant,
        t_set_reference=reference, t_set_nominal=None, ripple_smooth=ripple_smooth,
        averaged_nominal=averaged_nominal, components={c: mi for c, (mi, _) in components.items()},
        types={k: types[k] for k in list(fixed_set) + [p.name for p in parameters]},
    )
    if reference == "nominal" and needs_t_set:
        point = nominal_point or thermoreg.set_point(averaged_parameters(spec, {}))
        spec.t_set_nominal = point["t_set"]
    return spec


def averaged_parameters(spec: Spec, values: dict) -> dict:
    """The averaged model's parameters (:data:`thermoreg.PARAMETER_NAMES`) of one run: the
    regulator's and the ThermalPlant's values, nominal unless the run varies them."""
    merged = dict(spec.averaged_nominal)
    for k, v in values.items():
        if k in merged:
            merged[k] = float(v)
    return {k.split(".", 1)[1]: v for k, v in merged.items()}


def expand(spec: Spec) -> list:
    """The runs of a spec, in a fixed order: a list of {name: value}. Grid: the full factorial
    in the spec's parameter order (the last parameter varies fastest). Random: `samples` draws
    from one NumPy Generator seeded with `seed`, sample by sample, so the first n samples of a
    study are the same for any larger `samples`."""
    if spec.sampling == "grid":
        names = [p.name for p in spec.parameters]
        return [dict(zip(names, combo)) for combo in
                itertools.product(*[p.values for p in spec.parameters])]
    rng = np.random.Generator(np.random.PCG64(spec.seed))
    # One standard uniform per sample and parameter, drawn row by row (sample by sample), so a
    # sample's values do not depend on the number of samples; normals by the inverse CDF of
    # the same draw.
    z = rng.random((spec.samples, len(spec.parameters)))
    runs = []
    for i in range(spec.samples):
        run = {}
        for j, p in enumerate(spec.parameters):
            u = float(z[i, j])
            if p.kind == "uniform":
                lo, hi = ((p.low, p.high) if p.tolerance is None else
                          (p.nominal * (1 - p.tolerance), p.nominal * (1 + p.tolerance)))
                run[p.name] = lo + (hi - lo) * u
            else:
                # tolerance = relative standard deviation.
                run[p.name] = p.nominal * (1 + p.tolerance * _STANDARD_NORMAL.inv_cdf(max(u, 2.0**-53)))
        runs.append(run)
    return runs


_STANDARD_NORMAL = NormalDist()
