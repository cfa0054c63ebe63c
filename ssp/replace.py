"""Put any FMI 2.0 or 3.0 co-simulation FMU in a component's place (``ftlm run --replace``).

:func:`replace_component` checks the new FMU against the component's role in
the SSP (every connection and every parameter binding that touches the
component, after the ``--map ours=theirs`` renaming) and lists *every*
mismatch in one :class:`FtlmError` line::

    cannot replace plant with X.fmu: missing output theta1; input tau2 has unit N
    but the connection carries N.m; ...

Checked per connection: the variable exists, its causality (output where the
component drives the connection, input where it is driven), its type, and its
unit against the unit of the connector at the other end (equal names, or the
same SI base-unit definition). Checked per bound parameter (bound by any SSD of
the package, or named ``component.variable`` in any shipped ``.ssv``): it is a
parameter (or input) and has the same type. A bound parameter that the new FMU
does not have, and that ``--map`` does not name, belongs to the old model: it is
dropped from every binding with one warning line listing them all (``strict``:
a mismatch instead). ``--map ours=`` (empty right-hand side) drops the
connections/bindings of ``ours`` silently: the other end keeps its start value
(e.g. a rigid arm has no link deflection alpha1).

When the check passes, a new SSP 1.0 package is written: in every SSD (the
default SystemStructure.ssd and each variant <set>.ssd) the component's
``source`` points to the new FMU in ``resources/``, its connectors are
regenerated from the FMU's modelDescription (with units), connections and
parameter names (inline component-level sets and every shipped ``.ssv`` with
``component.variable`` names) are renamed through the mapping, the old FMU is
removed when nothing uses it, and the SSDs and SSVs are validated against the
SSP 1.0 XSDs.
"""
from __future__ import annotations

import os
import tempfile
import warnings
import zipfile
from pathlib import Path

from lxml import etree

from ftlm_io.errors import FtlmError
from ftlm_io.version import generation_tool
from .fmi_types import SUPPORTED_FMI_VERSIONS, is_array, ssp_type
from .package import SSPPackage
from .schema import NS, parse_xml, validate
from .units import base_unit
from .variants import root_ssd_names
from .writer import fmu_interface, write_package

__all__ = ["parse_mapping", "check_replacement", "replace_component"]


def parse_mapping(items) -> dict[str, str]:
    """['theta1=q1', 'alpha1='] -> {'theta1': 'q1', 'alpha1': ''}."""
    out: dict[str, str] = {}
    for text in items or ():
        ours, sep, theirs = text.partition("=")
        ours, theirs = ours.strip(), theirs.strip()
        if not sep or not ours:
            raise FtlmError(f"--map {text!r}: expected ours=theirs (or ours= to leave it unconnected)")
        if ours in out:
            raise FtlmError(f"--map {ours}={out[ours]} and --map {text.strip()}: {ours} is mapped twice")
        out[ours] = theirs
    _check_one_to_one(out)
    return out


def _check_one_to_one(mapping: dict[str, str], identity=()) -> None:
    """Refuse two of our names given one name of the new FMU: whichever binding or connection an
    importer applied last would decide the run (a saved SSV would hold that name twice).
    ``identity``: our names that keep their own name (not in ``mapping``), which collide with a
    mapping onto that name too (``--map b_r1=b_l1`` while ``b_l1`` stays ``b_l1``)."""
    given: dict[str, str] = {}
    for ours, theirs in [(o, t) for o, t in mapping.items() if t] + [(o, o) for o in identity if o not in mapping]:
        first = given.setdefault(theirs, ours)
        if first != ours:
            said = [f"--map {n}={theirs}" if n in mapping else f"{n} (unmapped, keeps its name)" for n in (first, ours)]
            raise FtlmError(f"{said[0]} and {said[1]} give two of our variables the one name {theirs!r} "
                            "of the new FMU: map each to its own variable, or leave one out with 'ours='")


def parse_replace(text: str) -> tuple[str, Path]:
    comp, sep, path = text.partition("=")
    if not sep or not comp.strip() or not path.strip():
        raise FtlmError(f"--replace {text!r}: expected COMPONENT=PATH.fmu")
    return comp.strip(), Path(path.strip())


def _unit_key(unit, md=None, units=None):
    if unit is None:
        return None
    if units and unit in units:
        d = {k: float(v) for k, v in units[unit].items()}
    else:
        d = base_unit(unit, md)
        d = None if d is None else {k: float(v) for k, v in d.items()}
    if d is None:
        return ("name", unit)
    d.setdefault("factor", 1.0)
    d.setdefault("offset", 0.0)
    return tuple(sorted((k, v) for k, v in d.items() if v != 0.0 or k == "factor"))


def check_replacement(pkg: SSPPackage, component: str, fmu_path: Path, mapping: dict[str, str],
                      bound=None, strict: bool = False):
    """Check putting ``fmu_path`` in ``component``; return (model_description, connectors, problems, dropped).

    ``bound``: the component's bound parameter names (default: those the package's default SSD
    binds). A bound parameter that is not mapped and that the new FMU does not have is the old
    model's business: it goes into ``dropped`` (and into ``problems`` when ``strict``). A
    parameter named by ``--map`` must exist in the new FMU.
    """
    if component not in pkg.components:
        raise FtlmError(f"cannot replace {component}: system {pkg.system_name} has no component {component!r} "
                        f"({', '.join(pkg.components)})")
    fmu_path = Path(fmu_path)
    label = f"cannot replace {component} with {fmu_path.name}"
    if not fmu_path.is_file():
        raise FtlmError(f"{label}: file not found: {fmu_path}")
    try:
        md, connectors = fmu_interface(fmu_path)
    except FtlmError as e:
        raise FtlmError(f"{label}: {e}") from None
    if md.fmiVersion not in SUPPORTED_FMI_VERSIONS:
        raise FtlmError(f"{label}: FMI {md.fmiVersion} FMU; only FMI 2.0 and 3.0 co-simulation FMUs are supported")
    variables = {v.name: v for v in md.modelVariables}
    old = pkg.components[component]
    problems: list[str] = []
    for ours in mapping:
        if ours not in old.connectors and ours not in old.variables:
            problems.append(f"--map {ours}=...: component {component} has no variable {ours!r}")
    # our names that keep their name in the new FMU, among those a connection or binding uses
    used = {c.start_connector for c in pkg.connections if c.start_element == component}
    used |= {c.end_connector for c in pkg.connections if c.end_element == component}
    used |= set(bound if bound is not None else (var for (comp, var) in pkg.parameter_values if comp == component))
    _check_one_to_one(mapping, sorted(used))

    def check_var(ours, want_causality, want_type, want_unit, partner_unit_md, what):
        theirs = mapping.get(ours, ours)
        if theirs == "":
            return
        named = theirs if theirs == ours else f"{theirs} (for {ours})"
        v = variables.get(theirs)
        if v is None:
            problems.append(f"missing {what} {named}")
            return
        if v.causality not in want_causality:
            problems.append(f"{named} has causality {v.causality}, expected {' or '.join(want_causality)}")
        if is_array(v):
            problems.append(f"{what} {named} is an FMI 3.0 array variable (SSP 1.0 connects scalars)")
            return
        if want_type and ssp_type(v) != want_type:
            problems.append(f"{what} {named} has type {v.type}, expected {want_type}")
        if want_unit is not None:
            unit = v.unit or (getattr(v.declaredType, "unit", None) if v.declaredType is not None else None)
            if unit is None:
                problems.append(f"{what} {named} has no unit but the connection carries {want_unit}")
            elif _unit_key(unit, md) != _unit_key(want_unit, partner_unit_md, pkg.units):
                problems.append(f"{what} {named} has unit {unit} but the connection carries {want_unit}")

    seen = set()
    for c in pkg.connections:
        for side in ("start", "end"):
            elem = c.start_element if side == "start" else c.end_element
            if elem != component:
                continue
            ours = c.start_connector if side == "start" else c.end_connector
            other_elem = c.end_element if side == "start" else c.start_element
            other_conn = c.end_connector if side == "start" else c.start_connector
            partner = pkg.components[other_elem]
            other_unit = partner.connectors[other_conn].unit
            if other_unit is None:
                pv = partner.variables.get(other_conn)
                other_unit = getattr(pv, "unit", None) if pv is not None else None
            key = (ours, side)
            if key in seen:
                continue
            seen.add(key)
            want_type = partner.connectors[other_conn].type
            if side == "start":
                check_var(ours, ("output",), want_type, other_unit, partner.model_description, "output")
            else:
                check_var(ours, ("input",), want_type, other_unit, partner.model_description, "input")
    if bound is None:
        bound = {var for (comp, var) in pkg.parameter_values if comp == component}
    dropped = []
    for ours in sorted(bound):
        if ours not in mapping and ours not in variables:
            dropped.append(ours)
            if strict:
                problems.append(f"missing parameter {ours}")
            continue
        old_var = old.variables.get(ours)
        check_var(ours, ("parameter", "input"), ssp_type(old_var) if old_var is not None else None, None, None,
                  "parameter")
    return md, connectors, problems, dropped


def _bound_parameters(pkg: SSPPackage, trees: dict, component: str) -> set[str]:
    """Every parameter name bound for ``component`` anywhere in the package: by the default SSD
    (resolved by our reader), by the component-level bindings of every variant SSD, and as
    ``component.variable`` in every shipped .ssv (each is bound by its variant)."""
    names = {var for (comp, var) in pkg.parameter_values if comp == component}
    for tree in trees.values():
        system = tree.getroot().find("ssd:System", NS)
        for comp_el in system.findall("ssd:Elements/ssd:Component", NS):
            if comp_el.get("name") != component:
                continue
            for b in comp_el.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
                prefix = b.get("prefix", "")
                inline = b.find("ssd:ParameterValues/ssv:ParameterSet", NS)
                ps = inline if inline is not None else (
                    parse_xml(pkg.root / b.get("source"), b.get("source")).getroot() if b.get("source") else None)
                if ps is not None:
                    names |= {prefix + p.get("name") for p in ps.iter(f"{{{NS['ssv']}}}Parameter")}
        for ps in system.findall("ssd:ParameterBindings/ssd:ParameterBinding/ssd:ParameterValues/ssv:ParameterSet", NS):
            names |= _prefixed(ps, f"{component}.")
    for path in sorted(pkg.root.rglob("*.ssv")):
        if path.relative_to(pkg.root).as_posix().startswith(".fmus/"):
            continue
        names |= _prefixed(parse_xml(path, path.name).getroot(), f"{component}.")
    return names


def _prefixed(ps_root, prefix: str) -> set[str]:
    return {p.get("name")[len(prefix):] for p in ps_root.iter(f"{{{NS['ssv']}}}Parameter")
            if p.get("name").startswith(prefix)}


def _connectors_element(connectors, md, units_needed) -> etree._Element:
    cs = etree.Element(f"{{{NS['ssd']}}}Connectors")
    for name, kind, vtype, unit in connectors:
        if vtype not in ("Real", "Integer", "Boolean", "String"):
            continue
        k = etree.SubElement(cs, f"{{{NS['ssd']}}}Connector", name=name, kind=kind)
        t = etree.SubElement(k, f"{{{NS['ssc']}}}{vtype}")
        if vtype == "Real" and unit:
            t.set("unit", unit)
            units_needed[unit] = base_unit(unit, md)
    return cs


def _rename_set(ps_root, rename, prefix=""):
    """Rename/drop ssv:Parameter names in an ssv:ParameterSet element; True if changed."""
    changed = False
    for p in list(ps_root.iter(f"{{{NS['ssv']}}}Parameter")):
        name = p.get("name")
        if not name.startswith(prefix):
            continue
        new = rename(name[len(prefix):])
        if new is None:
            continue
        changed = True
        if new == "":
            p.getparent().remove(p)
        else:
            p.set("name", prefix + new)
    return changed


def _replace_in_ssd(root, system, comp_el, component, connectors, md, fmu_path, rename, mapping, root_dir,
                    rewritten: dict[str, bytes]) -> None:
    """Put the new FMU's interface into one SSD (in place): connectors with units, the
    component's bindings and the system's inline sets renamed, connections renamed or dropped."""
    units_needed: dict[str, dict] = {}
    old_cs = comp_el.find("ssd:Connectors", NS)
    new_cs = _connectors_element(connectors, md, units_needed)
    if old_cs is not None:
        old_cs.addprevious(new_cs)
        comp_el.remove(old_cs)
    else:
        comp_el.insert(0, new_cs)
    # component-level bindings: inline sets renamed; referenced .ssv files renamed once
    for b in comp_el.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
        if b.get("prefix"):
            raise FtlmError(f"cannot replace {component}: a component-level ParameterBinding with "
                            f"prefix={b.get('prefix')!r} is not supported by --replace")
        inline = b.find("ssd:ParameterValues/ssv:ParameterSet", NS)
        if inline is not None:
            _rename_set(inline, rename)
        elif b.get("source") and b.get("source") not in rewritten:
            src = b.get("source")
            t = parse_xml(root_dir / src, src)
            if _rename_set(t.getroot(), rename):
                rewritten[src] = etree.tostring(t, xml_declaration=True, encoding="UTF-8", pretty_print=True)
    # system-level inline sets: names component.variable
    for ps in system.findall("ssd:ParameterBindings/ssd:ParameterBinding/ssd:ParameterValues/ssv:ParameterSet", NS):
        _rename_set(ps, rename, f"{component}.")
    conns = system.find("ssd:Connections", NS)
    if conns is not None:
        for c in list(conns):
            if not isinstance(c.tag, str):
                continue
            drop = False
            for e_attr, c_attr in (("startElement", "startConnector"), ("endElement", "endConnector")):
                if c.get(e_attr) == component and c.get(c_attr) in mapping:
                    new = mapping[c.get(c_attr)]
                    if new == "":
                        drop = True
                    else:
                        c.set(c_attr, new)
            if drop:
                conns.remove(c)
    if not units_needed:
        return
    units = root.find("ssd:Units", NS)
    if units is None:
        units = etree.Element(f"{{{NS['ssd']}}}Units")
        de = root.find("ssd:DefaultExperiment", NS)
        if de is not None:
            de.addprevious(units)
        else:
            root.append(units)
    have = {u.get("name") for u in units.findall("ssc:Unit", NS)}
    for uname in sorted(units_needed):
        if uname in have:
            continue
        bu = units_needed[uname]
        if bu is None:
            raise FtlmError(f"cannot replace {component} with {fmu_path.name}: unit {uname!r} has no "
                            "UnitDefinition in the FMU and is not in ssp.units.BASE_UNITS")
        u = etree.SubElement(units, f"{{{NS['ssc']}}}Unit", name=uname)
        b = etree.SubElement(u, f"{{{NS['ssc']}}}BaseUnit")
        for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad"):
            if bu.get(k):
                b.set(k, str(int(bu[k])))
        for k in ("factor", "offset"):
            if k in bu:
                b.set(k, repr(float(bu[k])))


def replace_component(ssp_path, component: str, fmu_path, mapping: dict[str, str] | None = None,
                      out_path=None, strict: bool = False, warn=None) -> Path:
    """Write a copy of ``ssp_path`` with ``component`` replaced by ``fmu_path``; return its path.

    Every SSD of the package (the default and each variant) gets the new component.
    ``out_path`` defaults to a temporary file (the caller removes it).
    Raises FtlmError listing every interface mismatch. Parameters bound for the component
    that the new FMU does not have (and that ``mapping`` does not name) are removed from
    every binding, reported in one line through ``warn`` (default: ``warnings.warn``);
    with ``strict`` they are mismatches instead.
    """
    mapping = dict(mapping or {})
    fmu_path = Path(fmu_path)
    with SSPPackage(ssp_path) as pkg:
        root_dir = pkg.root
        # members in the package's own order (SSDs first in ours), as extracted by the reader
        with zipfile.ZipFile(ssp_path) as zf:
            members = [n for n in zf.namelist() if not n.endswith("/") and (root_dir / n).is_file()]
        ssd_files = root_ssd_names(members)
        trees = {f: parse_xml(root_dir / f, f) for f in ssd_files}
        bound = _bound_parameters(pkg, trees, component) if component in pkg.components else set()
        md, connectors, problems, dropped = check_replacement(pkg, component, fmu_path, mapping, bound, strict)
        if problems:
            raise FtlmError(f"cannot replace {component} with {fmu_path.name}: " + "; ".join(problems))
        if dropped:
            message = (f"replacing {component} with {fmu_path.name}: dropped {len(dropped)} parameter"
                       f"{'s' if len(dropped) > 1 else ''} bound for {component} that {fmu_path.name} does not "
                       f"have: {', '.join(dropped)}")
            (warn or (lambda m: warnings.warn(m, stacklevel=3)))(message)
        mapping.update({name: "" for name in dropped})

        # new resource name: resources/<file>, unless another file of that name is used
        new_source = f"resources/{fmu_path.name}"
        if new_source in members and (root_dir / new_source).read_bytes() != fmu_path.read_bytes():
            new_source = f"resources/{component}/{fmu_path.name}"

        def rename(ours):
            if ours not in mapping:
                return None
            return mapping[ours]

        rewritten: dict[str, bytes] = {}
        ssd_bytes: dict[str, bytes] = {}
        old_sources, still_used = set(), set()
        for file_name, tree in trees.items():
            root = tree.getroot()
            system = root.find("ssd:System", NS)
            comps = {c.get("name"): c for c in system.findall("ssd:Elements/ssd:Component", NS)}
            if component not in comps:
                raise FtlmError(f"cannot replace {component}: {file_name} has no component {component!r}")
            comp_el = comps[component]
            old_sources.add(comp_el.get("source"))
            comp_el.set("source", new_source)
            root.set("generationTool", generation_tool("ssp.replace"))  # this SSD is now ours
            still_used |= {c.get("source") for c in comps.values()}
            _replace_in_ssd(root, system, comp_el, component, connectors, md, fmu_path, rename, mapping,
                            root_dir, rewritten)
            data = etree.tostring(tree, xml_declaration=True, encoding="UTF-8", pretty_print=True)
            validate(data, "ssd", f"{file_name} (after replacing {component})")
            ssd_bytes[file_name] = data
        # system-level names component.variable in every shipped .ssv
        for m in members:
            if not m.endswith(".ssv") or m in rewritten:
                continue
            t = parse_xml(root_dir / m, m)
            if _rename_set(t.getroot(), rename, f"{component}."):
                rewritten[m] = etree.tostring(t, xml_declaration=True, encoding="UTF-8", pretty_print=True)
        for name, data in rewritten.items():
            validate(data, "ssv", name)
        package = dict(ssd_bytes)
        for m in members:
            if m in package or m == new_source:
                continue
            if m in old_sources and m not in still_used:
                continue
            package[m] = rewritten.get(m) or (root_dir / m).read_bytes()
        package[new_source] = fmu_path.read_bytes()
    return _checked_package(package, Path(ssp_path), component, fmu_path, out_path)


def _checked_package(package: dict[str, bytes], ssp_path: Path, component: str, fmu_path: Path, out_path) -> Path:
    """Write ``package`` to a scratch file and open it with our reader (connectors against the
    FMU, bindings resolved); only then to ``out_path`` (None: the scratch file is the result,
    the caller removes it). A refusal names the user's files, and leaves no scratch file."""
    fd, name = tempfile.mkstemp(prefix=f"ftlm-replaced-{component}-", suffix=".ssp")
    os.close(fd)
    scratch = Path(name)
    try:
        write_package(scratch, package)
        try:
            with SSPPackage(scratch):
                pass
        except FtlmError as e:
            ours = f"{ssp_path.name} with {component} replaced by {fmu_path.name}"
            raise FtlmError(str(e).replace(str(scratch), ours).replace(scratch.name, ours)) from None
        if out_path is None:
            return scratch
        write_package(Path(out_path), package)
        scratch.unlink()
        return Path(out_path)
    except BaseException:
        scratch.unlink(missing_ok=True)
        raise


