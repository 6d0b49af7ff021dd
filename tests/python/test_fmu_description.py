"""The packaged FMUs as files: fmpy's validation, the FMI 2.0 XSD shipped in fmpy, the XML kept
in the top-level modelDescription/ folder, the FMU layout and the interface of DESIGN.md 5."""

import os
import pathlib
import zipfile

import fmpy
import fmpy.validation
import pytest
from lxml import etree

from conftest import FMU_NAMES, REPO

XSD = pathlib.Path(os.path.dirname(fmpy.__file__)) / "schema" / "fmi2" / "fmi2ModelDescription.xsd"


@pytest.fixture(scope="module")
def schema():
    # The XSD includes its sibling files (fmi2ScalarVariable.xsd, ...) by relative path, so it
    # is parsed from its own location.
    return etree.XMLSchema(etree.parse(str(XSD)))


@pytest.mark.parametrize("name", FMU_NAMES)
def test_fmpy_validation_reports_no_problem(fmu_paths, name):
    # DESIGN.md 7: `python -m fmpy.validation` does nothing; the function returns the list.
    problems = fmpy.validation.validate_fmu(str(fmu_paths[name]))
    assert problems == []


@pytest.mark.parametrize("name", FMU_NAMES)
def test_model_description_validates_against_fmi2_xsd(fmu_paths, schema, name):
    with zipfile.ZipFile(fmu_paths[name]) as z:
        xml = z.read("modelDescription.xml")
    doc = etree.fromstring(xml)
    ok = schema.validate(doc)
    assert ok, "\n".join(str(e) for e in schema.error_log)


def test_xsd_check_can_fail(schema):
    # The schema check above must be able to fail: a ScalarVariable without a type element and
    # with an unknown causality is refused.
    bad = (
        b'<fmiModelDescription fmiVersion="2.0" modelName="x" guid="{0}">'
        b'<CoSimulation modelIdentifier="x"/><ModelVariables>'
        b'<ScalarVariable name="a" valueReference="0" causality="sideways"/>'
        b"</ModelVariables><ModelStructure/></fmiModelDescription>"
    )
    assert not schema.validate(etree.fromstring(bad))


@pytest.mark.parametrize("name", FMU_NAMES)
def test_packaged_xml_equals_the_committed_one(fmu_paths, name):
    with zipfile.ZipFile(fmu_paths[name]) as z:
        packaged = z.read("modelDescription.xml")
    committed = (REPO / "modelDescription" / f"{name}.xml").read_bytes()
    assert packaged == committed


@pytest.mark.parametrize("name", FMU_NAMES)
def test_fmu_layout(fmu_paths, model_descriptions, name):
    ident = model_descriptions[name].coSimulation.modelIdentifier
    assert ident == name
    with zipfile.ZipFile(fmu_paths[name]) as z:
        names = set(z.namelist())
    assert "modelDescription.xml" in names
    assert f"binaries/linux64/{ident}.so" in names
    assert "documentation/index.html" in names
    # Nothing outside the standard's folders (FMI 2.0.4 section 2.3).
    allowed = ("modelDescription.xml", "binaries/", "documentation/", "resources/", "sources/")
    assert all(n.startswith(allowed) for n in names), sorted(names)


@pytest.mark.parametrize("name", FMU_NAMES)
def test_capability_flags(model_descriptions, name):
    # Variable communication step size, get/set and serialize FMU state, more than one
    # instance per process; Model Exchange too where a model implements it, with the same
    # identifier and FMU-state flags (test_model_exchange.py checks the rest).
    md = model_descriptions[name]
    assert md.fmiVersion == "2.0"
    me = md.modelExchange
    if me is not None:
        assert me.modelIdentifier == md.coSimulation.modelIdentifier
        assert me.canGetAndSetFMUstate and me.canSerializeFMUstate
        assert not me.canBeInstantiatedOnlyOncePerProcess
        assert not me.providesDirectionalDerivative
    cs = md.coSimulation
    assert cs.canHandleVariableCommunicationStepSize
    assert cs.canGetAndSetFMUstate
    assert cs.canSerializeFMUstate
    assert not cs.canBeInstantiatedOnlyOncePerProcess
    assert not cs.providesDirectionalDerivative


def _by_name(md):
    return {v.name: v for v in md.modelVariables}


def test_regulator_interface_of_design_5(model_descriptions):
    v = _by_name(model_descriptions["SpikingRegulator"])
    for n in ("T_core", "T_amb"):
        assert (v[n].causality, v[n].type, v[n].unit) == ("input", "Real", "degC")
    outputs = ["V_out", "u", "u_fb", "u_ff", "V_fb", "V_ff", "V_LP"]
    outputs += [f"V{i}" for i in range(1, 5)] + [f"f{i}" for i in range(1, 5)]
    for n in outputs:
        assert (v[n].causality, v[n].type) == ("output", "Real"), n
    for i in range(1, 5):
        assert (v[f"spikes{i}"].causality, v[f"spikes{i}"].type) == ("output", "Integer")
    table_1 = [f"R{i}" for i in range(1, 11)]
    table_1 += ["C1", "C2", "C_fb", "C_ff", "C_LP", "Vcc", "V_A", "V_B"]
    for n in table_1 + ["R25", "B", "T_ref", "K", "V_on", "V_off", "Kp", "V_th"]:
        assert v[n].causality == "parameter", n
    assert v["K"].variability == "tunable"
    assert (v["feedforward"].causality, v["feedforward"].type) == ("parameter", "Boolean")
    assert (v["model"].causality, v["model"].type) == ("parameter", "Integer")


def test_plant_interface_of_design_5(model_descriptions):
    v = _by_name(model_descriptions["ThermalPlant"])
    assert (v["V_out"].causality, v["V_out"].unit) == ("input", "V")
    assert (v["T_amb"].causality, v["T_amb"].unit) == ("input", "degC")
    assert (v["T"].causality, v["T"].unit) == ("output", "degC")
    for n in ("alpha", "gain", "T_start"):
        assert v[n].causality == "parameter"


@pytest.mark.parametrize("name", FMU_NAMES)
def test_documentation_describes_every_variable(fmu_paths, model_descriptions, name):
    # documentation/index.html describes the variables, the paper and the
    # errata. Its variable table must list exactly the model description's variables.
    with zipfile.ZipFile(fmu_paths[name]) as z:
        html = z.read("documentation/index.html")
    doc = etree.fromstring(html, etree.HTMLParser())
    (table,) = [t for t in doc.iter("table")
                if any("value reference" in "".join(th.itertext()) for th in t.iter("th"))]
    rows = [[("".join(td.itertext())).strip() for td in tr.findall("td")]
            for tr in table.iter("tr")]
    rows = [r for r in rows if r]
    listed = [(r[0], int(r[1]), r[2], r[3]) for r in rows]
    md = model_descriptions[name]
    assert listed == [(v.name, v.valueReference, v.type, v.causality) for v in md.modelVariables]
    text = "".join(doc.itertext())
    assert "Behavior at the FMI interface" in text
    # The paper's models cite the paper; the signal source and the Peltier plant are not from it.
    if name in ("SpikingRegulator", "ThermalPlant"):
        assert "Rosito" in text and "Errata" in text
