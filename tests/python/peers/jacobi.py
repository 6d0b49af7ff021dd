"""A fixed-step Jacobi co-simulation master in Python over fmpy's ``FMU2Slave``.

It reproduces the FMI call sequence that the Rust master documents (cosim/src/algorithm.rs,
"The FMI call sequence"), so that both give the same numbers for the same system and step:

1. every FMU: ``fmi2Instantiate``; then every FMU: ``fmi2SetupExperiment`` (no tolerance,
   start, stop defined);
2. the parameter bindings of the system file, then the overrides, with the setter of the
   variable's declared type (``fmi2SetInteger`` for ``mode``, ``fmi2SetBoolean`` for
   ``feedforward``);
3. every FMU: ``fmi2EnterInitializationMode``; N sweeps (N = number of FMUs) in the
   Gauss-Seidel order of the connection graph, each FMU: set its connected inputs from the
   current output buffers (zero before the first read), read its coupled outputs;
4. every FMU: ``fmi2ExitInitializationMode``; the same N sweeps again; the row at t0;
5. per step n, t_n = t0 + n*h from the integer n: every FMU gets its inputs from the outputs
   at t_n, every FMU steps in declaration order (``noSetFMUStatePriorToCurrentPoint`` true),
   every FMU's coupled outputs are read;
6. ``fmi2Terminate``, ``fmi2FreeInstance``.

The step loop calls fmpy's bound FMI functions (``fmu.fmi2GetReal`` etc., which check the
returned status) with ctypes arrays allocated once, rather than ``getReal([vr])``, which
builds two arrays and a list per call: that is how a Python master would be written for
speed, and it is what the benchmark times.
"""

from __future__ import annotations

import dataclasses
import shutil
import tempfile
import time as _time

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2Boolean, fmi2Integer, fmi2Real, fmi2True, fmi2ValueReference

from .system import Parameter, System, typed_value

_CTYPE = {"Real": fmi2Real, "Integer": fmi2Integer, "Boolean": fmi2Boolean}


def gauss_seidel_order(n: int, edges: list[tuple[int, int]]) -> list[int]:
    """Topological order; inside an algebraic loop, the slave waiting for the fewest remaining
    predecessors first, ties by declaration order (the rule the Rust master documents)."""
    done = [False] * n
    order = []
    while len(order) < n:
        waiting = {
            s: sum(1 for f, t in edges if t == s and f != s and not done[f])
            for s in range(n)
            if not done[s]
        }
        nxt = min(waiting, key=lambda s: (waiting[s], s))
        done[nxt] = True
        order.append(nxt)
    return order


class _Batch:
    """Value references and values of one type, as ctypes arrays of fixed size."""

    def __init__(self, ty: str, vrs: list[int]):
        self.ty = ty
        self.n = len(vrs)
        self.vrs = (fmi2ValueReference * self.n)(*vrs)
        self.values = (_CTYPE[ty] * self.n)()


class _Slave:
    def __init__(self, component, tmp):
        self.name = component.name
        self.unzip = extract(str(component.path), unzipdir=tempfile.mkdtemp(dir=tmp))
        self.md = read_model_description(str(component.path), validate=False)
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.unzip,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=component.name,
        )
        # name -> (type, index in that type's batch); batches built by finish()
        self.out_index: dict[str, tuple[str, int]] = {}
        self.in_index: dict[str, tuple[str, int]] = {}
        self._out_vrs: dict[str, list[int]] = {t: [] for t in _CTYPE}
        self._in_vrs: dict[str, list[int]] = {t: [] for t in _CTYPE}

    def var(self, name):
        try:
            return self.variables[name]
        except KeyError:
            raise KeyError(f"{self.name} has no variable {name}") from None

    @staticmethod
    def _kind(v) -> str:
        return "Integer" if v.type == "Enumeration" else v.type

    def add(self, table, vrs, name):
        if name in table:
            return table[name]
        v = self.var(name)
        ty = self._kind(v)
        if ty not in _CTYPE:
            raise TypeError(f"{self.name}.{name} is a {v.type}: not exchanged")
        table[name] = (ty, len(vrs[ty]))
        vrs[ty].append(v.valueReference)
        return table[name]

    def finish(self):
        f = self.fmu
        self.outs = {t: _Batch(t, v) for t, v in self._out_vrs.items() if v}
        self.ins = {t: _Batch(t, v) for t, v in self._in_vrs.items() if v}
        getters = {"Real": f.fmi2GetReal, "Integer": f.fmi2GetInteger, "Boolean": f.fmi2GetBoolean}
        setters = {"Real": f.fmi2SetReal, "Integer": f.fmi2SetInteger, "Boolean": f.fmi2SetBoolean}
        self._reads = [(getters[t], b.vrs, b.n, b.values) for t, b in self.outs.items()]
        self._writes = [(setters[t], b.vrs, b.n, b.values) for t, b in self.ins.items()]

    def read_outputs(self):
        c = self.fmu.component
        for fn, vrs, n, values in self._reads:
            fn(c, vrs, n, values)

    def write_inputs(self):
        c = self.fmu.component
        for fn, vrs, n, values in self._writes:
            fn(c, vrs, n, values)

    def set(self, name, value):
        v = self.var(name)
        vr = [v.valueReference]
        if v.type == "Real":
            self.fmu.setReal(vr, [float(value)])
        elif v.type in ("Integer", "Enumeration"):
            self.fmu.setInteger(vr, [int(value)])
        elif v.type == "Boolean":
            self.fmu.setBoolean(vr, [bool(value)])
        else:
            self.fmu.setString(vr, [str(value)])

    def get(self, name) -> float:
        v = self.var(name)
        vr = [v.valueReference]
        if v.type == "Real":
            return self.fmu.getReal(vr)[0]
        if v.type in ("Integer", "Enumeration"):
            return float(self.fmu.getInteger(vr)[0])
        if v.type == "Boolean":
            return float(self.fmu.getBoolean(vr)[0] != 0)
        raise TypeError(f"{self.name}.{name} is a String")


@dataclasses.dataclass
class Result:
    time: np.ndarray
    columns: dict[str, np.ndarray]
    steps: int
    wall_time: float  # seconds of the stepping loop (instantiation and initialization excluded)
    order: list[str]
    cpu_time: float = 0.0  # CPU seconds of this process during the stepping loop

    def __getitem__(self, name):
        return self.columns[name]


def parse_override(text: str, system: System, model_descriptions) -> Parameter:
    """``component.variable=value``, typed by the variable's declared type."""
    lhs, _, value = text.partition("=")
    comp, _, var = lhs.partition(".")
    v = {x.name: x for x in model_descriptions[comp].modelVariables}[var]
    ty = v.type
    if ty == "Boolean":
        return Parameter(comp, var, ty, value.strip().lower() in ("true", "1"))
    return Parameter(comp, var, ty, typed_value(ty, value.strip()))


class JacobiMaster:
    """Runs ``system`` with the fixed-step Jacobi algorithm. ``overrides`` are
    ``component.variable=value`` strings applied after the system file's bindings."""

    def __init__(self, system: System, overrides=()):
        self.system = system
        self.overrides = list(overrides)

    def run(
        self, stop, step, output_interval=None, variables=(), start=0.0, accumulate_time=False
    ) -> Result:
        """Steps from ``start`` to ``stop``; rows every ``output_interval`` (default: every
        step) with ``variables`` (``component.variable``). Communication points are
        t0 + n*h from the step counter, as the Rust master computes them; with
        ``accumulate_time`` they are a running sum t += h instead, as Ecos and fmpy's
        simulate_ssp compute them (after 800 s at 1 ms the sum is 1.2e-8 s off)."""
        tmp = tempfile.mkdtemp(prefix="peers-jacobi-")
        slaves: list[_Slave] = []
        try:
            return self._run(
                slaves, tmp, start, stop, step, output_interval, list(variables), accumulate_time
            )
        finally:
            for s in slaves:
                if s.fmu.component is not None:
                    s.fmu.freeInstance()
            shutil.rmtree(tmp, ignore_errors=True)

    def _run(self, slaves, tmp, t0, stop, h, output_interval, variables, accumulate_time):
        system = self.system
        for c in system.components:
            slaves.append(_Slave(c, tmp))
        index = {s.name: i for i, s in enumerate(slaves)}
        # Routes: (to_slave, to_type, to_index, from_slave, from_type, from_index); order of
        # the connections in the file, per receiving slave.
        routes: list[list[tuple]] = [[] for _ in slaves]
        edges = []
        for con in system.connections:
            src, dst = index[con.start_element], index[con.end_element]
            fty, fi = slaves[src].add(
                slaves[src].out_index, slaves[src]._out_vrs, con.start_connector
            )
            tty, ti = slaves[dst].add(slaves[dst].in_index, slaves[dst]._in_vrs, con.end_connector)
            routes[dst].append((tty, ti, src, fty, fi))
            edges.append((src, dst))
        probes = []
        for name in variables:
            comp, _, var = name.partition(".")
            s = slaves[index[comp]]
            coupled = s.out_index.get(var)
            probes.append((s, var, coupled))
        for s in slaves:
            s.finish()

        mds = {s.name: s.md for s in slaves}
        settings = system.parameters() + [parse_override(o, system, mds) for o in self.overrides]

        def feed(d):
            ins = slaves[d].ins
            for tty, ti, src, fty, fi in routes[d]:
                value = slaves[src].outs[fty].values[fi]
                if tty != fty:  # through f64, as the Rust master converts
                    value = float(value)
                    value = (
                        int(round(value))
                        if tty == "Integer"
                        else int(value != 0.0) if tty == "Boolean" else value
                    )
                ins[tty].values[ti] = value

        # 1-2: instantiate, set up, settings.
        for s in slaves:
            s.fmu.instantiate(loggingOn=False)
        for s in slaves:
            s.fmu.setupExperiment(tolerance=None, startTime=t0, stopTime=stop)
        for p in settings:
            slaves[index[p.component]].set(p.name, p.value)
        # 3-4: initialization, with N Gauss-Seidel sweeps inside and after it.
        sweep = gauss_seidel_order(len(slaves), edges)

        def sweeps():
            for _ in range(max(len(slaves), 1)):
                for i in sweep:
                    feed(i)
                    slaves[i].write_inputs()
                    slaves[i].read_outputs()

        for s in slaves:
            s.fmu.enterInitializationMode()
        sweeps()
        for s in slaves:
            s.fmu.exitInitializationMode()
        sweeps()

        steps = int(round((stop - t0) / h))
        every = 1 if output_interval is None else int(round(output_interval / h))
        times, rows = [], []

        def record(t):
            row = []
            for s, var, coupled in probes:
                if coupled is not None:
                    ty, i = coupled
                    v = s.outs[ty].values[i]
                    row.append(
                        float(v) if ty == "Real" else float(v != 0) if ty == "Boolean" else float(v)
                    )
                else:
                    row.append(s.get(var))
            times.append(t)
            rows.append(row)

        record(t0)
        # 5: the step loop, with everything looked up once.
        do_steps = [(s.fmu.fmi2DoStep, s.fmu.component) for s in slaves]
        feeds = [
            (
                slaves[d].ins["Real"].values,
                [(ti, slaves[src].outs["Real"].values, fi) for _, ti, src, _, fi in routes[d]],
            )
            for d in range(len(slaves))
            if routes[d]
        ]
        all_real = all(tty == "Real" and fty == "Real" for r in routes for tty, _, _, fty, _ in r)
        writes = [s.write_inputs for s in slaves]
        reads = [s.read_outputs for s in slaves]
        wall, cpu = _time.perf_counter(), _time.process_time()
        t = t0
        for n in range(steps):
            if not accumulate_time:
                t = t0 + n * h
            if all_real:
                for dst, rs in feeds:
                    for ti, src, fi in rs:
                        dst[ti] = src[fi]
            else:
                for d in range(len(slaves)):
                    feed(d)
            for w in writes:
                w()
            for do_step, c in do_steps:
                do_step(c, t, h, fmi2True)
            for r in reads:
                r()
            if accumulate_time:
                t += h
            if (n + 1) % every == 0 or n + 1 == steps:
                record(t if accumulate_time else t0 + (n + 1) * h)
        wall, cpu = _time.perf_counter() - wall, _time.process_time() - cpu
        for s in slaves:
            s.fmu.terminate()
        columns = {name: np.array([r[k] for r in rows]) for k, name in enumerate(variables)}
        return Result(np.array(times), columns, steps, wall, [slaves[i].name for i in sweep], cpu)
