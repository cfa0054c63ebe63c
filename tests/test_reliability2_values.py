"""Reliability II, items 3 and 4: no silent coercion or drop, no overflow, no traceback
(docs/reliability.md).

Each probe used to run (exit 0) with a silently wrong model, or end in a traceback;
now it is one error line naming the file, element and value, or a conversion this
file proves right.
"""
from __future__ import annotations

import math
import re
import zipfile
from pathlib import Path

import pytest
from lxml import etree

from ftlm.cli import main
from ftlm_io.errors import FtlmError
from ftlm_cosim.master import Simulation, simulate
from ssp.package import SSPPackage
from ssp_fixtures import NSDECL, chain_files, chain_ssd, make_ssp, ssv, test_fmus  # noqa: F401

DEG = 0.017453292519943295   # rad per degree: the SI factor of the unit deg


def one_error_line(capsys, code) -> str:
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 1 and len(lines) == 1 and lines[0].startswith("ftlm: error: ") and "Traceback" not in err, err
    return lines[0]


def edit_ssp(src: Path, dst: Path, ssd=None, **members) -> Path:
    """A copy of SSP ``src`` with its SSD text through ``ssd`` and members replaced (name -> bytes)."""
    with zipfile.ZipFile(src) as zf:
        content = {i.filename: zf.read(i.filename) for i in zf.infolist()}
    if ssd is not None:
        text = content["SystemStructure.ssd"].decode()
        new = ssd(text)
        assert new != text, "the edit changed nothing"
        content["SystemStructure.ssd"] = new.encode()
    content.update({k.replace("__", "/"): v for k, v in members.items()})
    with zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, data in content.items():
            zf.writestr(name, data)
    return dst


def patch_fmu(src: Path, dst: Path, units=None, unit_definitions=None, structure=None) -> Path:
    """A copy of FMU ``src`` with variable units, UnitDefinitions (name -> BaseUnit attributes)
    or its ModelStructure/Outputs (a function of the element) changed."""
    with zipfile.ZipFile(src) as zf:
        members = {i.filename: zf.read(i.filename) for i in zf.infolist()}
    root = etree.fromstring(members["modelDescription.xml"])
    for v in root.findall("ModelVariables/ScalarVariable"):
        if units and v.get("name") in units:
            v.find("Real").set("unit", units[v.get("name")])
    if unit_definitions is not None:
        old = root.find("UnitDefinitions")
        if old is not None:
            root.remove(old)
        ud = etree.Element("UnitDefinitions")
        for name, base in unit_definitions.items():
            etree.SubElement(etree.SubElement(ud, "Unit", name=name), "BaseUnit", **base)
        root.find("CoSimulation").addnext(ud)
    if structure is not None:
        structure(root.find("ModelStructure/Outputs"))
    members["modelDescription.xml"] = etree.tostring(root, xml_declaration=True, encoding="UTF-8")
    with zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    return dst


# -- connector kinds and connections --------------------------------------------------------
@pytest.mark.parametrize("kind, message", [
    ("calculatedParameter", "connector tau1 is calculatedParameter but the FMU variable has causality input"),
    ("parameter", "connector tau1 is parameter but the FMU variable has causality input"),
    ("inout", "connector tau1: kind 'inout' is not supported"),
])
def test_unexpected_connector_kind_is_refused(tmp_path, sandbox, built_products, capsys, kind, message):
    """kind="calculatedParameter" on the plant's input used to drop its connection: the
    loop ran open and the arm went to 10.5 rad, exit 0."""
    ssp = edit_ssp(built_products["FTLM"], tmp_path / "k.ssp",
                   ssd=lambda t: t.replace('name="tau1" kind="input"', f'name="tau1" kind="{kind}"'))
    line = one_error_line(capsys, main(["run", str(ssp), "--output", str(tmp_path / "r.csv"), "--quiet"]))
    assert "k.ssp:SystemStructure.ssd: component plant" in line and message in line
    assert not (tmp_path / "r.csv").exists()


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace('startElement="gain" startConnector="y" endElement="integ"',
                         'startElement="gain" startConnector="k" endElement="integ"'),
     "connection gain.k -> integ.u: must go from an output to an input (got parameter -> input"),
    (lambda t: t.replace("</ssd:Connections>", '<ssd:Connection startElement="ramp" startConnector="y" '
                         'endElement="gain" endConnector="k"/></ssd:Connections>'),
     "connection ramp.y -> gain.k: must go from an output to an input (got output -> parameter"),
])
def test_connection_from_or_to_a_parameter_is_one_line(tmp_path, sandbox, test_fmus, capsys, edit, message):
    """A connection from a parameter connector used to end in a KeyError traceback."""
    ssp = make_ssp(tmp_path / "p.ssp", edit(chain_ssd()), chain_files(test_fmus))
    line = one_error_line(capsys, main(["run", str(ssp), "--output", str(tmp_path / "r.csv"), "--quiet"]))
    assert message in line


def test_sweep_over_an_ssp_with_a_parameter_connection_is_one_line(tmp_path, sandbox, test_fmus, capsys):
    ssd = chain_ssd().replace('startElement="gain" startConnector="y" endElement="integ"',
                              'startElement="gain" startConnector="k" endElement="integ"')
    ssp = make_ssp(tmp_path / "p.ssp", ssd, chain_files(test_fmus))
    spec = tmp_path / "s.toml"
    spec.write_text(f'ssp = "{ssp.as_posix()}"\nstop_time = 0.1\n[grid]\n"ramp.a" = [1.0, 2.0]\n'
                    f'[output]\npath = "{(tmp_path / "out").as_posix()}"\n')
    line = one_error_line(capsys, main(["sweep", str(spec), "--quiet"]))
    assert "connection gain.k -> integ.u: must go from an output to an input" in line
    assert not (tmp_path / "out").exists()


# -- units ----------------------------------------------------------------------------------
UNITS = {"rad": {"rad": "1"}, "deg": {"rad": "1", "factor": repr(DEG)}, "m": {"m": "1"}}


def _unit_pair(tmp_path, test_fmus, out_unit, in_unit, suppress=False):
    """ramp.y [out_unit] -> gain.u [in_unit]; gain.y in gain.u's unit, unconnected."""
    # an unknown unit ("furlong") gets no UnitDefinition, as a careless FMU would do
    ramp_units = {"m/s": {"m": "1", "s": "-1"}, **({out_unit: UNITS[out_unit]} if out_unit in UNITS else {})}
    ramp = patch_fmu(test_fmus["Ramp"], tmp_path / "Ramp.fmu", {"y": out_unit, "a": out_unit}, ramp_units)
    gain = patch_fmu(test_fmus["Gain"], tmp_path / "Gain.fmu", {"u": in_unit, "y": in_unit},
                     {in_unit: UNITS[in_unit]} if in_unit in UNITS else {})
    flag = ' suppressUnitConversion="true"' if suppress else ""
    ssd = f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription {NSDECL} name="units" version="1.0">
  <ssd:System name="root"><ssd:Elements>
    <ssd:Component name="ramp" source="resources/Ramp.fmu"><ssd:Connectors>
      <ssd:Connector name="y" kind="output"><ssc:Real unit="{out_unit}"/></ssd:Connector></ssd:Connectors></ssd:Component>
    <ssd:Component name="gain" source="resources/Gain.fmu"><ssd:Connectors>
      <ssd:Connector name="u" kind="input"><ssc:Real unit="{in_unit}"/></ssd:Connector>
      <ssd:Connector name="y" kind="output"><ssc:Real unit="{in_unit}"/></ssd:Connector></ssd:Connectors></ssd:Component>
  </ssd:Elements><ssd:Connections>
    <ssd:Connection startElement="ramp" startConnector="y" endElement="gain" endConnector="u"{flag}/>
  </ssd:Connections></ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="1"/>
</ssd:SystemStructureDescription>"""
    return make_ssp(tmp_path / "units.ssp", ssd, {"resources/Ramp.fmu": ramp, "resources/Gain.fmu": gain})


def test_rad_output_into_a_deg_input_is_converted(tmp_path, sandbox, test_fmus):
    """A connection from a rad output to a deg input used to pass the value unconverted.
    SSP 1.0 converts between the connectors' units (deg: factor pi/180 to rad): the deg
    input receives y / (pi/180), to the last bit of one multiplication."""
    ssp = _unit_pair(tmp_path, test_fmus, "rad", "deg")
    with SSPPackage(ssp) as pkg:
        (c,) = pkg.connections
        assert c.units == "rad -> deg" and c.factor == 1.0 / DEG and c.offset == 0.0
    r = simulate(ssp, step_size=0.1, overrides={"ramp.a": 0.5, "ramp.b": 1.0}, progress=False)
    y, u = r.data[:, r.columns.index("ramp.y")], r.data[:, r.columns.index("gain.u")]
    assert y[-1] == pytest.approx(1.5)
    assert list(u) == [v * (1.0 / DEG) for v in y]
    assert u == pytest.approx([math.degrees(v) for v in y], rel=1e-15)
    suppressed = simulate(_unit_pair(tmp_path, test_fmus, "rad", "deg", suppress=True), step_size=0.1,
                          overrides={"ramp.a": 0.5}, progress=False)
    assert suppressed.data[0, suppressed.columns.index("gain.u")] == 0.5   # suppressUnitConversion="true"


@pytest.mark.parametrize("out_unit, in_unit, message", [
    ("m", "deg", "units 'm' and 'deg' measure different quantities"),
    ("furlong", "m", "unit 'furlong' has no definition"),
])
def test_units_without_a_conversion_are_refused(tmp_path, sandbox, test_fmus, out_unit, in_unit, message):
    ssp = _unit_pair(tmp_path, test_fmus, out_unit, in_unit)
    with pytest.raises(FtlmError, match=rf"connection ramp.y -> gain.u: {re.escape(message)}"):
        SSPPackage(ssp)


def test_ssd_unit_contradicting_the_fmu_is_refused(tmp_path, sandbox, built_products):
    ssp = edit_ssp(built_products["FTLM"], tmp_path / "u.ssp", ssd=lambda t: re.sub(
        r'(name="theta1" kind="output">\s*<ssc:Real unit=")rad(")', r"\1deg\2", t, count=1))
    with pytest.raises(FtlmError, match=r"component plant: connector theta1: SSD unit 'deg' contradicts the "
                                        r"FMU's unit 'rad'"):
        SSPPackage(ssp)
    # the same unit under another name (same base-unit definition) is not a contradiction
    same = edit_ssp(built_products["FTLM"], tmp_path / "same.ssp", ssd=lambda t: re.sub(
        r'(name="ddtheta1_ref" kind="output">\s*<ssc:Real unit=")rad/s2(")', r"\1rad/s^2\2", t, count=1))
    with SSPPackage(same) as pkg:
        assert pkg.components["reference"].connectors["ddtheta1_ref"].unit == "rad/s^2"


# -- ModelStructure -------------------------------------------------------------------------------
def _set_unknown(index=None, dependencies=None):
    def edit(outputs):
        unknown = outputs.find("Unknown")
        if index is not None:
            unknown.set("index", index)
        if dependencies is not None:
            unknown.set("dependencies", dependencies)
    return edit


@pytest.mark.parametrize("edit, message", [
    (_set_unknown(index="0"), "Unknown index '0' is not an index of ModelVariables (1..3)"),
    (_set_unknown(index="-1"), "Unknown index '-1' is not an index of ModelVariables (1..3)"),
    (_set_unknown(index="4"), "Unknown index '4' is not an index of ModelVariables (1..3)"),
    (_set_unknown(dependencies="-1"), "dependency '-1' is not an index of ModelVariables (1..3)"),
    (_set_unknown(dependencies="0"), "dependency '0' is not an index of ModelVariables (1..3)"),
    (_set_unknown(index="1"), "Unknown index 1 is u, causality input, not an output"),
])
def test_model_structure_index_out_of_range_is_refused(tmp_path, sandbox, test_fmus, edit, message):
    """Index 0 and dependencies="-1" used to wrap around to the last variable (the second
    hid an algebraic loop)."""
    gain = patch_fmu(test_fmus["Gain"], tmp_path / "Gain.fmu", structure=edit)
    ssp = make_ssp(tmp_path / "c.ssp", chain_ssd(), chain_files(test_fmus, **{"resources/Gain.fmu": gain}))
    with pytest.raises(FtlmError, match=re.escape(message)):
        Simulation(ssp)


# -- values that do not fit their type --------------------------------------------------------------
def _ssv(name, body, units=""):
    return (f'<?xml version="1.0" encoding="UTF-8"?><ssv:ParameterSet {NSDECL} version="1.0" name="{name}">'
            f"<ssv:Parameters>{body}</ssv:Parameters>{units}</ssv:ParameterSet>").encode()


G_UNITS = '<ssv:Units><ssc:Unit name="g"><ssc:BaseUnit kg="1" factor="0.001"/></ssc:Unit></ssv:Units>'


@pytest.mark.parametrize("body, units, message", [
    ('<ssv:Parameter name="plant.substeps"><ssv:Real value="2.5"/></ssv:Parameter>', "",
     "parameter plant.substeps: Real value 2.5 does not fit Integer variable substeps: not a whole number"),
    ('<ssv:Parameter name="plant.saturation_enabled"><ssv:Real value="0.5"/></ssv:Parameter>', "",
     "Real value 0.5 does not fit Boolean variable saturation_enabled"),
    ('<ssv:Parameter name="plant.m_payload"><ssv:Boolean value="true"/></ssv:Parameter>', "",
     "Boolean value True does not fit Real variable m_payload"),
    ('<ssv:Parameter name="plant.m_payload"><ssv:Real value="500" unit="g"/></ssv:Parameter>', "",
     "unit 'g' has no definition"),
    ('<ssv:Parameter name="plant.m_payload"><ssv:Real value="0.5" unit="m"/></ssv:Parameter>', "",
     "units 'm' and 'kg' measure different quantities"),
    ('<ssv:Parameter name="plant.substeps"><ssv:Integer value="4294967297"/></ssv:Parameter>', "",
     "schema violation"),
])
def test_ssv_value_that_does_not_fit_is_refused_naming_file_parameter_value(
        tmp_path, sandbox, built_products, body, units, message):
    """Real 2.5 into an Integer became 2, 0.5 into a Boolean became true, unit="g" on a
    kg parameter was applied as kg: now one error naming the file, parameter and value."""
    path = tmp_path / "bad.ssv"
    path.write_bytes(_ssv("bad", body, units))
    with SSPPackage(built_products["FTLM"]) as pkg:
        with pytest.raises(FtlmError, match=re.escape(message)) as raised:
            pkg.parameter_set_values(str(path))
    assert str(path) in str(raised.value)


def test_ssv_values_that_fit_are_converted_exactly(tmp_path, sandbox, built_products):
    path = tmp_path / "good.ssv"
    path.write_bytes(_ssv("good", '<ssv:Parameter name="plant.substeps"><ssv:Real value="2.0"/></ssv:Parameter>'
                                  '<ssv:Parameter name="plant.saturation_enabled"><ssv:Integer value="1"/></ssv:Parameter>'
                                  '<ssv:Parameter name="plant.m_payload"><ssv:Real value="500" unit="g"/></ssv:Parameter>'
                                  '<ssv:Parameter name="plant.B1"><ssv:Integer value="3"/></ssv:Parameter>', G_UNITS))
    with SSPPackage(built_products["FTLM"]) as pkg:
        values = {k[1]: p.value for k, p in pkg.parameter_set_values(str(path)).items()}
    assert values == {"substeps": 2, "saturation_enabled": True, "m_payload": 0.5, "B1": 3.0}
    assert type(values["substeps"]) is int and type(values["B1"]) is float
    r = simulate(built_products["FTLM"], stop_time=0.01, parameter_set=str(path), progress=False)
    assert r.parameters["plant.m_payload"] == 0.5 and r.parameters["plant.substeps"] == 2


def test_bound_ssv_value_that_does_not_fit_fails_opening_the_package(tmp_path, sandbox, built_products):
    # the set the SSD binds (the FMUs' start values, generated at build time: defaults)
    with SSPPackage(built_products["FTLM"]) as pkg:
        bound = pkg.default_sets[0]
    with zipfile.ZipFile(built_products["FTLM"]) as zf:
        text = zf.read(f"resources/{bound}.ssv").decode()
    bad = text.replace("<ssv:Parameters>", '<ssv:Parameters><ssv:Parameter name="plant.substeps">'
                       '<ssv:Real value="2.5"/></ssv:Parameter>', 1)
    ssp = edit_ssp(built_products["FTLM"], tmp_path / "b.ssp", **{f"resources__{bound}.ssv": bad.encode()})
    with pytest.raises(FtlmError, match=rf"b.ssp:resources/{bound}.ssv: parameter plant.substeps: Real value "
                                        r"2.5 does not fit Integer"):
        SSPPackage(ssp)


@pytest.fixture(scope="module")
def ftlm_sim(built_products):
    with Simulation(built_products["FTLM"]) as sim:
        yield sim


@pytest.mark.parametrize("name, value, message", [
    ("plant.substeps", "4294967297", "outside the fmi2Integer range -2147483648..2147483647"),
    ("plant.substeps", "1000000000000000000000000000001", "outside the fmi2Integer range"),
    ("plant.substeps", "1e30+1", "'1e30+1' is not a valid Integer value"),
    ("plant.substeps", "2.5", "Real value 2.5 does not fit Integer variable substeps: not a whole number"),
    ("plant.substeps", "1e30", "outside the fmi2Integer range"),
    ("plant.saturation_enabled", "0.5", "'0.5' is not a valid Boolean value"),
    ("plant.tau1", "1.0", "plant.tau1 is an input driven by the connection controller.tau1 -> plant.tau1"),
])
def test_set_value_that_does_not_fit_or_has_no_effect_is_refused(ftlm_sim, name, value, message):
    """--set plant.substeps=4294967297 wrapped to 1, 1e30+1 to a value that hung the run;
    --set on a connected input was accepted and had no effect."""
    with pytest.raises(FtlmError, match=re.escape(message)) as raised:
        ftlm_sim.run(stop_time=0.01, overrides={name: value})
    assert f"--set {name}" in str(raised.value)


def test_set_on_the_command_line_is_one_line(tmp_path, built_products, capsys):
    ssp = built_products["FTLM"]
    for value, text in [("4294967297", "outside the fmi2Integer range"), ("1e30+1", "not a valid Integer")]:
        line = one_error_line(capsys, main(["run", str(ssp), "--set", f"plant.substeps={value}", "--stop-time", "0.01",
                                            "--output", str(tmp_path / "r.csv"), "--quiet"]))
        assert f"--set plant.substeps={value}" in line and text in line
    line = one_error_line(capsys, main(["run", str(ssp), "--set", "plant.tau1=3", "--stop-time", "0.01",
                                        "--output", str(tmp_path / "r.csv"), "--quiet"]))
    assert "is an input driven by the connection" in line
    assert not (tmp_path / "r.csv").exists()


def test_duplicate_signals_are_refused(tmp_path, test_fmus, capsys):
    """--signals with a name twice wrote a CSV that fmpy could not read back."""
    ssp = make_ssp(tmp_path / "c.ssp", chain_ssd(), chain_files(test_fmus))
    line = one_error_line(capsys, main(["run", str(ssp), "--signals", "integ.x", "gain.y", "integ.x",
                                        "--output", str(tmp_path / "r.csv"), "--quiet"]))
    assert "--signals: 'integ.x' is given twice" in line and not (tmp_path / "r.csv").exists()


def test_sweep_value_that_does_not_fit_its_integer_parameter_is_refused(tmp_path, built_products, capsys):
    """A grid of floats on an Integer parameter used to be recorded as given and applied truncated."""
    ssp = built_products["FTLM"].as_posix()
    out = (tmp_path / "out").as_posix()
    cases = [('[grid]\n"plant.substeps" = [1.5, 2.0]', "[grid] plant.substeps (in FTLM.ssp): Real value 1.5 does not "
                                                       "fit Integer variable substeps: not a whole number"),
             ('samples = 2\n[random]\n"plant.substeps" = { dist = "uniform", low = 1, high = 4 }',
              "[random] plant.substeps: distribution 'uniform' draws non-integral numbers, but plant.substeps is "
              "Integer in FTLM.ssp: use randint or choice"),
             ('[set]\n"plant.saturation_enabled" = 0.5', "[set] plant.saturation_enabled (in FTLM.ssp): Real value "
                                                         "0.5 does not fit Boolean")]
    for i, (body, message) in enumerate(cases):
        spec = tmp_path / f"s{i}.toml"
        spec.write_text(f'ssp = "{ssp}"\nstop_time = 0.1\n{body}\n[output]\npath = "{out}"\n')
        line = one_error_line(capsys, main(["sweep", str(spec), "--quiet"]))
        assert f"s{i}.toml: {message}" in line
    assert not (tmp_path / "out").exists()


# -- numbers that overflow ------------------------------------------------------------------------
@pytest.mark.parametrize("args, message", [
    (["--stop-time", "1e308"], "is inf steps, more than 1e+10"),
    (["--step-size", "5e-324"], "is inf steps, more than 1e+10"),
    (["--stop-time", "inf"], "stop time inf must be a finite number"),
    (["--stop-time", "nan"], "stop time nan must be a finite number"),
])
def test_cli_numbers_that_overflow_are_one_line(tmp_path, sandbox, test_fmus, capsys, args, message):
    """--stop-time 1e308 and --step-size 5e-324 used to end in an OverflowError traceback."""
    ssp = make_ssp(tmp_path / "c.ssp", chain_ssd(), chain_files(test_fmus))
    line = one_error_line(capsys, main(["run", str(ssp), "--output", str(tmp_path / "r.csv"), "--quiet", *args]))
    assert message in line and not (tmp_path / "r.csv").exists()


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace('startTime="0"', 'startTime="-INF"'), "DefaultExperiment startTime -inf is not a finite number"),
    (lambda t: t.replace('stopTime="1.0"', 'stopTime="INF"'), "DefaultExperiment stopTime inf is not a finite number"),
    (lambda t: t.replace('startTime="0"', 'startTime="-1e308"'), "steps, more than 1e+10"),
    (lambda t: t.replace('startTime="0"', 'startTime="2"'), "stopTime 1.0 must be greater than startTime 2.0"),
    (lambda t: t.replace('endConnector="u"/>', 'endConnector="u"><ssc:LinearTransformation factor="INF"/>'
                         '</ssd:Connection>', 1), "LinearTransformation factor inf / offset 0.0 must be finite"),
])
def test_ssd_numbers_that_overflow_are_one_line(tmp_path, sandbox, test_fmus, capsys, edit, message):
    """A start time of -inf or -1e308 in the SSD used to end in an OverflowError traceback."""
    ssp = make_ssp(tmp_path / "c.ssp", edit(chain_ssd()), chain_files(test_fmus))
    line = one_error_line(capsys, main(["run", str(ssp), "--output", str(tmp_path / "r.csv"), "--quiet"]))
    assert message in line


@pytest.mark.parametrize("line, message", [("stop_time = 1e308", "is inf steps, more than 1e+10"),
                                           ("step_size = 5e-324", "is inf steps, more than 1e+10")])
def test_sweep_numbers_that_overflow_are_one_line_before_any_run(tmp_path, built_products, capsys, line, message):
    spec = tmp_path / "s.toml"
    spec.write_text(f'ssp = "{built_products["FTLM"].as_posix()}"\n{line}\n[grid]\n"plant.m_payload" = [0.0]\n'
                    f'[output]\npath = "{(tmp_path / "out").as_posix()}"\n')
    text = one_error_line(capsys, main(["sweep", str(spec), "--quiet"]))
    assert "s.toml: FTLM.ssp: step size" in text and message in text and not (tmp_path / "out").exists()


def test_non_utf8_sweep_spec_names_the_file(tmp_path, capsys):
    spec = tmp_path / "latin1.toml"
    spec.write_bytes('ssp = "build/FTLM.ssp"\n# Gr\xf6\xdfe\n'.encode("latin-1"))
    line = one_error_line(capsys, main(["sweep", str(spec), "--quiet"]))
    assert "latin1.toml: not valid TOML: not UTF-8 text" in line
