"""An SSP 1.0 system file read with lxml, independently of the Rust master: components, their
FMU files, their parameter bindings (inline ``ssd:ParameterValues`` or ``.ssv`` sources) and
the connections. Only the subset the project's systems use (one flat ``ssd:System``).

FMU sources are found the way the master's ``--fmu-dir`` option finds them: by file name in
``fmu_dir`` first, then relative to the system file (inside the archive for a ``.ssp``).
"""

from __future__ import annotations

import dataclasses
import pathlib
import tempfile
import zipfile

from lxml import etree

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
}

#: ssv value element -> FMI type name
SSV_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration")


@dataclasses.dataclass
class Parameter:
    """A value a parameter binding (or an override) gives to ``component.name``."""

    component: str
    name: str
    type: str  # 'Real' | 'Integer' | 'Boolean' | 'String' | 'Enumeration'
    value: object  # float | int | bool | str, converted from the file's text


@dataclasses.dataclass
class Component:
    name: str
    source: str  # as written in the file
    path: pathlib.Path  # the .fmu that was found
    parameters: list[Parameter]


@dataclasses.dataclass(frozen=True)
class Connection:
    start_element: str
    start_connector: str
    end_element: str
    end_connector: str


@dataclasses.dataclass
class System:
    name: str
    file: pathlib.Path
    components: list[Component]
    connections: list[Connection]
    stop_time: float | None

    def component(self, name: str) -> Component:
        for c in self.components:
            if c.name == name:
                return c
        raise KeyError(name)

    def parameters(self) -> list[Parameter]:
        """Every binding of every component, in file order (the master's order too)."""
        return [p for c in self.components for p in c.parameters]


def typed_value(ty: str, text: str):
    """The value of an ssv element's ``value`` attribute (xs:boolean is true/false/1/0)."""
    if ty == "Real":
        return float(text)
    if ty in ("Integer", "Enumeration"):
        return int(text)
    if ty == "Boolean":
        if text in ("true", "1"):
            return True
        if text in ("false", "0"):
            return False
        raise ValueError(f"not an xs:boolean: {text!r}")
    return text


def _parameter_set(component: str, element) -> list[Parameter]:
    out = []
    for p in element.findall("ssv:Parameters/ssv:Parameter", namespaces=NS):
        for ty in SSV_TYPES:
            v = p.find(f"ssv:{ty}", namespaces=NS)
            if v is not None:
                out.append(Parameter(component, p.get("name"), ty, typed_value(ty, v.get("value"))))
                break
        else:
            raise ValueError(f"parameter {component}.{p.get('name')} has no value element")
    return out


def _find_fmu(source: str, base: pathlib.Path, fmu_dir: pathlib.Path | None) -> pathlib.Path:
    name = pathlib.PurePosixPath(source).name
    candidates = []
    if fmu_dir is not None:
        candidates.append(pathlib.Path(fmu_dir) / name)
    candidates.append(base / source)
    for c in candidates:
        if c.is_file():
            return c.resolve()
    raise FileNotFoundError(f"FMU {source} not found (looked at {[str(c) for c in candidates]})")


def read_system(path, fmu_dir=None) -> System:
    """Reads a ``.ssd`` file or a ``.ssp`` archive (extracted to a temporary folder that lives
    as long as the process)."""
    path = pathlib.Path(path)
    if path.suffix == ".ssp":
        tmp = pathlib.Path(tempfile.mkdtemp(prefix="peers-ssp-"))
        with zipfile.ZipFile(path) as z:
            z.extractall(tmp)
        ssd_file = tmp / "SystemStructure.ssd"
    else:
        ssd_file = path
    base = ssd_file.parent
    root = etree.parse(str(ssd_file)).getroot()
    system = root.find("ssd:System", namespaces=NS)
    components = []
    for c in system.findall("ssd:Elements/ssd:Component", namespaces=NS):
        name = c.get("name")
        params: list[Parameter] = []
        for b in c.findall("ssd:ParameterBindings/ssd:ParameterBinding", namespaces=NS):
            if b.get("source"):
                ssv = etree.parse(str(base / b.get("source"))).getroot()
                params += _parameter_set(name, ssv)
            for s in b.findall("ssd:ParameterValues/ssv:ParameterSet", namespaces=NS):
                params += _parameter_set(name, s)
        components.append(
            Component(name, c.get("source"), _find_fmu(c.get("source"), base, fmu_dir), params)
        )
    connections = [
        Connection(
            e.get("startElement"),
            e.get("startConnector"),
            e.get("endElement"),
            e.get("endConnector"),
        )
        for e in system.findall("ssd:Connections/ssd:Connection", namespaces=NS)
    ]
    exp = root.find("ssd:DefaultExperiment", namespaces=NS)
    stop = float(exp.get("stopTime")) if exp is not None and exp.get("stopTime") else None
    return System(root.get("name"), path, components, connections, stop)
