"""Write SSP 1.0 packages (SystemStructure.ssd + resources) for a SystemSpec.

Layout of a package written by :func:`build_ssp` (docs/ssp.md, "Binding layout")::

    SystemStructure.ssd               the default variant: binds the first parameter set
    <set>.ssd                         one SSP 1.0 variant per parameter set (SSP 1.0 section 3:
                                      several SSDs at the root, SystemStructure.ssd the default);
                                      each binds only its own set
    resources/<Model>.fmu             one per component
    resources/<set>.ssv               every set, system-level names component.variable

Every SSD binds exactly ONE set, twice with the same values: at system level
(``source="resources/<set>.ssv"``) and inline per component with bare names (what
libcosim reads). SSV values carry the FMU variable's type (ssv:Real, ssv:Integer,
ssv:Boolean): libcosim refuses a Real value for an Integer or Boolean variable.

With ``default_set`` (what ``ftlm build`` uses), the default is not a hand-kept set: it is
generated from the FMUs' own start values, for every name any shipped set binds, so that an
importer that ignores bindings runs the same loop as one that applies them; and
SystemStructure.ssd then also carries every shipped set inline per component after the
default one, keyed by its ``ssv:ParameterSet`` name, for importers that select a set by that
name among component-level bindings (Ecos ``--parameterSet NAME``). SSP 1.0 semantics stay
those of the default: the system-level binding of the default set covers every name the
inline sets bind, and system level wins; libcosim takes the first component-level set (the
default); fmpy ignores bindings.

All XML is produced with lxml's element API and validated against the SSP 1.0
XSDs before it is written.  The output is deterministic (fixed zip timestamps,
sorted where order is not given by the spec).
"""

from __future__ import annotations

import re
import zipfile
from pathlib import Path

from lxml import etree

from ftlm_io.archive import write_zip
from ftlm_io.errors import FtlmError
from ftlm_io.version import generation_tool
from .fmi_types import SUPPORTED_FMI_VERSIONS, is_array, ssp_type
from .schema import MAX_XML_BYTES, NS, parse_xml, validate
from .system import SystemSpec
from .units import base_unit

__all__ = ["build_ssp", "ssd_tree", "ssv_tree", "start_values", "OSP_NS", "OMS_NS", "DEFAULT_SSD", "fmu_interface", "write_package"]

OSP_NS = "http://opensimulationplatform.com/SSP/OSPAnnotations"
OSP_ANNOTATION_TYPE = "com.opensimulationplatform"
OMS_NS = "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"
OMS_ANNOTATION_TYPE = "org.openmodelica"

#: the default variant's file name (SSP 1.0 section 3); other root-level .ssd files are variants
DEFAULT_SSD = "SystemStructure.ssd"
_SET_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")
_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration")


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _fmt(x: float) -> str:
    return repr(float(x))


def _fmi_version(fmu_path: Path) -> str | None:
    """The fmiVersion an FMU's modelDescription.xml declares, read with our hardened parser."""
    try:
        with zipfile.ZipFile(fmu_path) as zf:
            info = zf.getinfo("modelDescription.xml")
            if info.file_size > MAX_XML_BYTES:
                raise FtlmError(f"{fmu_path}: modelDescription.xml has {info.file_size} bytes, more than the "
                                f"{MAX_XML_BYTES} bytes we parse")
            data = zf.read(info)
    except KeyError:
        raise FtlmError(f"{fmu_path}: no modelDescription.xml") from None
    except (zipfile.BadZipFile, OSError, RuntimeError, ValueError, EOFError) as e:
        raise FtlmError(f"{fmu_path}: is not a valid FMU (zip) file: {e}") from None
    return parse_xml(data, f"{fmu_path}:modelDescription.xml").getroot().get("fmiVersion")


def fmu_interface(fmu_path: Path):
    """(model_description, connectors) of an FMU: connectors = [(name, kind, type, unit)]."""
    from fmpy import read_model_description

    version = _fmi_version(fmu_path)   # fmpy reads an FMI 1.0 description as if it were 2.0
    if version not in SUPPORTED_FMI_VERSIONS:
        raise FtlmError(f"{fmu_path}: FMI {version} FMU (fmiVersion {version!r} in modelDescription.xml); "
                        "only FMI 2.0 and 3.0 co-simulation FMUs are supported")
    try:
        md = read_model_description(str(fmu_path), validate=False)
    except Exception as e:  # fmpy raises plain Exceptions for broken FMUs
        raise FtlmError(f"{fmu_path}: cannot read modelDescription.xml: {e}") from None
    if md.coSimulation is None:
        raise FtlmError(f"{fmu_path}: FMU does not support co-simulation")
    connectors = []
    for kind in ("input", "output", "parameter"):
        for v in md.modelVariables:
            if v.causality != kind or is_array(v):   # FMI 3.0 arrays: no SSP 1.0 connector
                continue
            vtype = ssp_type(v)
            if vtype not in _TYPES:
                raise FtlmError(f"{fmu_path}: variable {v.name}: unsupported type {v.type}")
            unit = v.unit
            if unit is None and v.declaredType is not None:
                unit = getattr(v.declaredType, "unit", None)
            connectors.append((v.name, kind, vtype, unit))
    return md, connectors


def ssv_tree(name: str, values: dict[str, float], description: str | None = None,
             types: dict[str, str] | None = None) -> etree._ElementTree:
    """An ssv:ParameterSet (names as given, sorted); ``types`` maps a name to its FMU type
    (Real when absent). Integer values must be whole numbers, Boolean values 0 or 1."""
    root = etree.Element(_q("ssv", "ParameterSet"), nsmap={"ssv": NS["ssv"], "ssc": NS["ssc"]})
    root.set("version", "1.0")
    root.set("name", name)
    if description:
        root.set("description", description)
    params = etree.SubElement(root, _q("ssv", "Parameters"))
    for pname in sorted(values):
        p = etree.SubElement(params, _q("ssv", "Parameter"), name=pname)
        vtype = (types or {}).get(pname, "Real")
        etree.SubElement(p, _q("ssv", vtype), value=_typed_literal(name, pname, vtype, values[pname]))
    return root.getroottree()


def _typed_literal(set_name: str, pname: str, vtype: str, value) -> str:
    """The SSV literal of ``value`` for a variable of FMU type ``vtype``."""
    where = f"parameter set {set_name}: {pname}"
    if vtype == "Real":
        return _fmt(value)
    if vtype == "Integer":
        if float(value) != int(value):
            raise FtlmError(f"{where} = {value!r}: the FMU variable is an Integer, the value is not a whole number")
        return str(int(value))
    if vtype == "Boolean":
        if value not in (0, 1):
            raise FtlmError(f"{where} = {value!r}: the FMU variable is a Boolean, expected 0 or 1")
        return "true" if value else "false"
    raise FtlmError(f"{where}: parameters of type {vtype} are not supported by the writer")


def ssd_tree(system: SystemSpec, interfaces: dict[str, tuple], default_binding: str | None,
             component_values: dict[str, tuple[str, dict[str, float]]] | None = None,
             name: str | None = None,
             alternatives: dict[str, list[tuple[str, dict[str, float]]]] | None = None) -> etree._ElementTree:
    """Build the SystemStructureDescription for ``system``.

    interfaces: component name -> (model_description, connectors, resource path in the zip)
    default_binding: path of the .ssv bound at system level (or None).
    component_values: component name -> (set name, {variable: value}): the same
    values again as an inline component-level binding with bare names, for importers that
    read only component-level bindings (libcosim; docs/ssp.md, "Binding layout").
    name: the SSD's name attribute (default: the system's name); a variant SSD carries its
    file stem, as tools show it when a user picks a variant (SSP 1.0 section 3).
    alternatives: component name -> [(set name, {variable: value})]: more inline
    component-level bindings after the ``component_values`` one (Ecos selects one by name).
    """
    nsmap = {"ssd": NS["ssd"], "ssc": NS["ssc"], "ssv": NS["ssv"], "osp": OSP_NS, "oms": OMS_NS}
    root = etree.Element(_q("ssd", "SystemStructureDescription"), nsmap=nsmap)
    root.set("version", "1.0")
    root.set("name", name or system.name)
    root.set("generationTool", generation_tool("ssp.writer"))
    sysel = etree.SubElement(root, _q("ssd", "System"), name=system.name, description=system.description)

    if default_binding is not None:
        pbs = etree.SubElement(sysel, _q("ssd", "ParameterBindings"))
        etree.SubElement(pbs, _q("ssd", "ParameterBinding"), source=default_binding)

    types = {c: {n: t for n, k, t, _u in interfaces[c][1] if k == "parameter"} for c, _f in system.components}
    elements = etree.SubElement(sysel, _q("ssd", "Elements"))
    units_used: dict[str, dict] = {}
    connector_kinds: dict[tuple[str, str], tuple[str, str]] = {}
    for comp_name, _fmu in system.components:
        md, connectors, resource = interfaces[comp_name]
        comp = etree.SubElement(elements, _q("ssd", "Component"), name=comp_name,
                                type="application/x-fmu-sharedlibrary", source=resource)
        if connectors:
            cs = etree.SubElement(comp, _q("ssd", "Connectors"))
            for name, kind, vtype, unit in connectors:
                c = etree.SubElement(cs, _q("ssd", "Connector"), name=name, kind=kind)
                t = etree.SubElement(c, _q("ssc", vtype))
                if vtype == "Enumeration":
                    raise FtlmError(f"component {comp_name}: enumeration connector {name} not supported by the writer")
                if unit and vtype == "Real":
                    t.set("unit", unit)
                    if unit not in units_used:
                        bu = base_unit(unit, md)
                        if bu is None:
                            raise FtlmError(f"component {comp_name}, variable {name}: unit {unit!r} has no "
                                            "UnitDefinition in the FMU and is not in ssp.units.BASE_UNITS")
                        units_used[unit] = bu
                connector_kinds[(comp_name, name)] = (kind, vtype)
        inline = [(component_values or {}).get(comp_name, (None, None))] + (alternatives or {}).get(comp_name, [])
        inline = [(set_name, values) for set_name, values in inline if values]
        if inline:
            pbs = etree.SubElement(comp, _q("ssd", "ParameterBindings"))
            for set_name, values in inline:
                pvs = etree.SubElement(etree.SubElement(pbs, _q("ssd", "ParameterBinding")),
                                       _q("ssd", "ParameterValues"))
                pvs.append(ssv_tree(set_name, values, types=types.get(comp_name)).getroot())

    # the XSD wants at least one ssd:Connection inside ssd:Connections
    conns = etree.SubElement(sysel, _q("ssd", "Connections")) if system.connections else None
    for se, sc, ee, ec in system.connections:
        for elem, conn, want in ((se, sc, "output"), (ee, ec, "input")):
            got = connector_kinds.get((elem, conn))
            if got is None:
                raise FtlmError(f"system {system.name}: connection {se}.{sc} -> {ee}.{ec}: "
                                f"component {elem} has no connector {conn}")
            if got[0] != want:
                raise FtlmError(f"system {system.name}: connection {se}.{sc} -> {ee}.{ec}: "
                                f"{elem}.{conn} is {got[0]}, expected {want}")
        if connector_kinds[(se, sc)][1] != connector_kinds[(ee, ec)][1]:
            raise FtlmError(f"system {system.name}: connection {se}.{sc} -> {ee}.{ec}: type mismatch")
        c = etree.SubElement(conns, _q("ssd", "Connection"), startElement=se, startConnector=sc,
                             endElement=ee, endConnector=ec)
        tr = system.transformations.get((se, sc, ee, ec))
        if tr is not None:
            etree.SubElement(c, _q("ssc", "LinearTransformation"), factor=_fmt(tr[0]), offset=_fmt(tr[1]))

    # OMSimulator: fixed-step master and its step size (system-level annotation)
    anns = etree.SubElement(sysel, _q("ssd", "Annotations"))
    ann = etree.SubElement(anns, _q("ssc", "Annotation"), type=OMS_ANNOTATION_TYPE)
    oms_anns = etree.SubElement(ann, f"{{{OMS_NS}}}Annotations")
    siminfo = etree.SubElement(oms_anns, f"{{{OMS_NS}}}SimulationInformation")
    etree.SubElement(siminfo, f"{{{OMS_NS}}}FixedStepMaster", description="oms-ma",
                     stepSize=_fmt(system.step_size))

    if units_used:
        units = etree.SubElement(root, _q("ssd", "Units"))
        for uname in sorted(units_used):
            u = etree.SubElement(units, _q("ssc", "Unit"), name=uname)
            b = etree.SubElement(u, _q("ssc", "BaseUnit"))
            for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad"):
                if units_used[uname].get(k):
                    b.set(k, str(int(units_used[uname][k])))
            if "factor" in units_used[uname]:
                b.set("factor", _fmt(units_used[uname]["factor"]))
            if "offset" in units_used[uname]:
                b.set("offset", _fmt(units_used[uname]["offset"]))

    # libcosim (Open Simulation Platform): fixed-step algorithm in the DefaultExperiment
    de = etree.SubElement(root, _q("ssd", "DefaultExperiment"),
                          startTime=_fmt(system.start_time), stopTime=_fmt(system.stop_time))
    danns = etree.SubElement(de, _q("ssd", "Annotations"))
    dann = etree.SubElement(danns, _q("ssc", "Annotation"), type=OSP_ANNOTATION_TYPE)
    alg = etree.SubElement(dann, f"{{{OSP_NS}}}Algorithm")
    etree.SubElement(alg, f"{{{OSP_NS}}}FixedStepAlgorithm", baseStepSize=_fmt(system.step_size))
    return root.getroottree()


def _to_bytes(tree: etree._ElementTree) -> bytes:
    return etree.tostring(tree, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def _filter_set(system: SystemSpec, set_name: str, values: dict[str, float],
                declared: dict[str, set[str]], known_elsewhere: set[str]) -> dict[str, float]:
    out = {}
    for full, value in values.items():
        comp, sep, var = full.partition(".")
        if not sep or not var:
            raise FtlmError(f"parameter set {set_name}: name {full!r} is not 'component.variable'")
        if comp in declared and var in declared[comp]:
            out[full] = value
        elif var in known_elsewhere:
            continue  # belongs to another variant of the component (e.g. the other controller)
        else:
            raise FtlmError(f"parameter set {set_name}: {full}: no FMU declares a parameter {var!r} "
                            f"(system {system.name})")
    return out


def start_values(md, names) -> dict[str, float]:
    """The start values of the variables ``names`` of a model description, typed like an SSV
    value (Real float, Integer int, Boolean 0/1); a name without a start value is an error."""
    variables = {v.name: v for v in md.modelVariables}
    out = {}
    for name in names:
        v = variables[name]
        if v.start is None:
            raise FtlmError(f"{md.modelName}: parameter {name} has no start value to bind by default")
        vtype = ssp_type(v)
        text = str(v.start).strip()
        if vtype == "Real":
            out[name] = float(text)
        elif vtype == "Integer":
            out[name] = int(text)
        elif vtype == "Boolean":
            if text not in ("true", "false", "1", "0"):
                raise FtlmError(f"{md.modelName}: Boolean parameter {name} has start value {text!r}")
            out[name] = 1 if text in ("true", "1") else 0
        else:
            raise FtlmError(f"{md.modelName}: parameter {name} of type {v.type} cannot be bound by default")
    return out


def build_ssp(system: SystemSpec, fmu_dir, out_path, parameter_sets: dict[str, dict[str, float]] | None = None,
              descriptions: dict[str, str] | None = None, default_set: str | None = None) -> Path:
    """Write ``system`` as an SSP 1.0 package to ``out_path``; return the path.

    fmu_dir holds the FMU files named in ``system.components``.  parameter_sets
    maps set name -> {"component.variable": value} (None: no sets).
    Each of ``system.parameter_sets`` is shipped as resources/<name>.ssv and bound by its
    own variant SSD <name>.ssd. ``default_set`` None: the first is also bound by
    SystemStructure.ssd (the default). ``default_set`` a name: a set of that name is generated
    from the FMUs' start values, for every name the shipped sets bind, shipped like the others
    and bound by SystemStructure.ssd, which also carries every shipped set inline per component
    after it (selectable by name in Ecos; module docstring).
    """
    fmu_dir = Path(fmu_dir)
    out_path = Path(out_path)
    parameter_sets = parameter_sets or {}
    descriptions = descriptions or {}

    interfaces = {}
    declared: dict[str, set[str]] = {}
    seen_names = set()
    for comp_name, fmu_name in system.components:
        if comp_name in seen_names:
            raise FtlmError(f"system {system.name}: duplicate component {comp_name}")
        seen_names.add(comp_name)
        fmu = fmu_dir / fmu_name
        if not fmu.is_file():
            raise FtlmError(f"system {system.name}, component {comp_name}: FMU not found: {fmu}")
        md, connectors = fmu_interface(fmu)
        interfaces[comp_name] = (md, connectors, f"resources/{fmu_name}")
        declared[comp_name] = {n for n, k, _t, _u in connectors if k == "parameter"}

    # parameters declared by other FMUs in fmu_dir (other controller variants)
    known_elsewhere: set[str] = set()
    used = {f for _c, f in system.components}
    for other in sorted(fmu_dir.glob("*.fmu")):
        if other.name in used:
            continue
        try:
            _md, conns = fmu_interface(other)
        except FtlmError:
            continue
        known_elsewhere |= {n for n, k, _t, _u in conns if k == "parameter"}

    types = {c: {n: t for n, k, t, _u in interfaces[c][1] if k == "parameter"} for c, _f in system.components}
    ssv_files: dict[str, bytes] = {}
    filtered: dict[str, dict[str, float]] = {}
    set_names = list(system.parameter_sets)
    if default_set is not None:
        if default_set in set_names or default_set in parameter_sets:
            raise FtlmError(f"system {system.name}: the generated default set {default_set!r} is also a shipped set")
        set_names.insert(0, default_set)
    for set_name in set_names:
        if set_name != default_set and set_name not in parameter_sets:
            raise FtlmError(f"system {system.name}: unknown parameter set {set_name!r}")
        if not _SET_NAME.fullmatch(set_name) or set_name == DEFAULT_SSD[:-len(".ssd")]:
            raise FtlmError(f"system {system.name}: parameter set name {set_name!r} cannot name a variant "
                            "file <name>.ssd (letters, digits, '.', '_', '-'; not SystemStructure)")
        if set_name == default_set:
            continue   # generated below, from the names the shipped sets bind
        filtered[set_name] = _filter_set(system, set_name, parameter_sets[set_name], declared, known_elsewhere)
    if default_set is not None:
        bound = sorted({n for values in filtered.values() for n in values})
        by_component: dict[str, list[str]] = {}
        for full in bound:
            comp, _sep, var = full.partition(".")
            by_component.setdefault(comp, []).append(var)
        filtered[default_set] = {f"{c}.{v}": x for c, names in by_component.items()
                                 for v, x in start_values(interfaces[c][0], names).items()}
        descriptions = {default_set: "the FMUs' own start values (generated at build time)", **descriptions}
    for set_name in set_names:
        values = filtered[set_name]
        full_types = {f"{c}.{v}": types[c][v] for c, v in (n.split(".", 1) for n in values)}
        data = _to_bytes(ssv_tree(set_name, values, descriptions.get(set_name), full_types))
        validate(data, "ssv", f"resources/{set_name}.ssv")
        ssv_files[f"resources/{set_name}.ssv"] = data

    def by_component(set_name: str) -> dict[str, tuple[str, dict[str, float]]]:
        out: dict[str, tuple[str, dict[str, float]]] = {}
        for full, value in filtered[set_name].items():
            comp, _sep, var = full.partition(".")
            out.setdefault(comp, (set_name, {}))[1][var] = value
        return out

    def ssd_binding(set_name: str | None, name: str | None, alternatives=()) -> bytes:
        """An SSD that binds ``set_name``: system level, and inline per component (then the
        ``alternatives`` inline, after it)."""
        component_values = by_component(set_name) if set_name else {}
        more: dict[str, list[tuple[str, dict[str, float]]]] = {}
        for other in alternatives:
            for comp, entry in by_component(other).items():
                more.setdefault(comp, []).append(entry)
        source = f"resources/{set_name}.ssv" if set_name else None
        return _to_bytes(ssd_tree(system, interfaces, source, component_values, name, more))

    # SystemStructure.ssd binds the default; <set>.ssd is the variant of each set (SSP 1.0 section 3)
    default = set_names[0] if set_names else None
    ssds = {DEFAULT_SSD: ssd_binding(default, None, set_names[1:] if default_set is not None else ())}
    for set_name in set_names:
        ssds[f"{set_name}.ssd"] = ssd_binding(set_name, set_name)
    for file_name, data in ssds.items():
        validate(data, "ssd", f"{out_path.name}:{file_name}")

    members = dict(ssds)
    for comp_name, fmu_name in system.components:
        resource = interfaces[comp_name][2]
        if resource not in members:
            members[resource] = (fmu_dir / fmu_name).read_bytes()
    members.update(ssv_files)
    return write_package(out_path, members)


def write_package(out_path: Path, members: dict[str, bytes], inputs=()) -> Path:
    """Write a zip of ``members`` (name -> bytes, in that order) atomically and
    deterministically (:func:`ftlm_io.archive.write_zip`: fixed dates and
    permissions, so the same input gives the same bytes; a temporary file
    renamed into place, so a failure never leaves a half-written package)."""
    return write_zip(out_path, members, inputs=inputs)
