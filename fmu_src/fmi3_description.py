"""The FMI 3.0 modelDescription.xml of our FMUs, from the same interface tables as FMI 2.0.

One writer for both kinds of FMI 3.0 FMU we build: the pythonfmu3 slaves
(``fmi3_adapter``, which ships this file in its FMUs) and the native C FMUs
(``ftlm_native.fmi3``). Given the FMI 2.0 table of an FMU (rows in value
reference order), it declares

* every row as an FMI 3.0 scalar with the same name, value reference, unit,
  description and start value (Real -> Float64, Integer -> Int32, Boolean);
* the independent variable ``time`` (FMI 3.0 requires exactly one), after them;
* the array outputs of :data:`ARRAY_OUTPUTS` whose elements the FMU has: read-only
  views of scalar outputs (``tau`` = [tau1, tau2]). The scalars stay the interface
  SSP 1.0 connections and ``--replace`` map; an importer that connects arrays gets
  one signal. Inputs stay scalar only: an array input beside the scalar one would
  give the FMU two inputs for one torque, and nothing in FMI 3.0 says which wins;
* a display unit on angles and their rates (:data:`DISPLAY_UNITS`): values stay
  SI, an importer shows degrees, the unit the paper's figures and tables use;
* output dependencies (none, or every input for a direct-feedthrough FMU) and
  the initial unknowns, by value reference (FMI 3.0 section 2.4.8).

Standard library only: shipped inside the pythonfmu3 FMUs.
"""
from __future__ import annotations

import math
from typing import NamedTuple, Sequence
from xml.etree import ElementTree as ET

# unit -> (display unit, factor): display value = factor * value (FMI 3.0 section 2.4.3)
_DEG_PER_RAD = 180.0 / math.pi
DISPLAY_UNITS = {
    "rad": ("deg", _DEG_PER_RAD),
    "rad/s": ("deg/s", _DEG_PER_RAD),
    "rad/s2": ("deg/s2", _DEG_PER_RAD),
}

# (array output, its scalar elements in order, description); declared by every FMU that
# has all the elements as outputs
ARRAY_OUTPUTS = (
    ("tau", ("tau1", "tau2"), "commanded joint torques [tau1, tau2] as one array (FMI 3.0)"),
    ("tau_applied", ("tau1_applied", "tau2_applied"),
     "joint torques after saturation and deadzone [tau1_applied, tau2_applied] as one array (FMI 3.0)"),
)

LOG_CATEGORIES = (
    ("logStatusWarning", "Log messages with status fmi3Warning."),
    ("logStatusError", "Log messages with status fmi3Error."),
    ("logAll", "Log all messages."),
)

_FMI3_TYPE = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}


class Fmi3Variable(NamedTuple):
    """One FMI 3.0 variable; ``elements`` are the value references an array output shows."""

    name: str
    value_reference: int
    causality: str  # input, output, parameter or independent
    type: str       # Real, Integer or Boolean (the FMI 2.0 type names of our tables)
    unit: str | None
    description: str
    start: object = None
    elements: tuple = ()


def fmi3_variables(rows: Sequence[tuple]) -> list[Fmi3Variable]:
    """The FMI 3.0 variables of an FMU whose FMI 2.0 table is ``rows``: tuples
    ``(name, causality, type, unit, description, start)`` in value reference order."""
    variables = [Fmi3Variable(name, vr, causality, vtype, unit if vtype == "Real" else None, text,
                              None if causality == "output" else start)
                 for vr, (name, causality, vtype, unit, text, start) in enumerate(rows)]
    by_name = {v.name: v for v in variables}
    variables.append(Fmi3Variable("time", len(rows), "independent", "Real", "s", "simulation time"))
    for name, element_names, text in ARRAY_OUTPUTS:
        elements = [by_name.get(e) for e in element_names]
        if all(e is not None and e.causality == "output" and e.type == "Real" for e in elements):
            if len({e.unit for e in elements}) != 1:
                raise ValueError(f"array output {name}: its elements have different units")
            variables.append(Fmi3Variable(name, len(variables), "output", "Real", elements[0].unit, text,
                                          None, tuple(e.value_reference for e in elements)))
    return variables


def _literal(vtype: str, value) -> str:
    if vtype == "Boolean":
        return "true" if value else "false"
    if vtype == "Integer":
        return str(int(value))
    return repr(float(value))  # shortest text that reads back as the same double


def model_description(*, model_name: str, instantiation_token: str, description: str | None,
                      generation_tool: str, variables: Sequence[Fmi3Variable], feedthrough: bool,
                      units: dict, needs_execution_tool: bool,
                      default_experiment=(0.0, 20.0, 1e-3), can_serialize_fmu_state=False) -> ET.Element:
    """The fmiModelDescription element. ``units``: unit name -> SI base-unit exponents
    (fmu_src.adapter_core.UNIT_DEFINITIONS); ``feedthrough``: every output depends
    directly on every input (the controllers), else on none (plant, reference);
    ``can_serialize_fmu_state``: the native FMUs serialize their state, pythonfmu3's do not."""
    attributes = {"fmiVersion": "3.0", "modelName": model_name, "instantiationToken": instantiation_token}
    if description:
        attributes["description"] = description
    attributes.update(generationTool=generation_tool, variableNamingConvention="flat")
    root = ET.Element("fmiModelDescription", attributes)
    ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": model_name,
        "needsExecutionTool": "true" if needs_execution_tool else "false",
        "canBeInstantiatedOnlyOncePerProcess": "false",
        "canGetAndSetFMUState": "true",
        "canSerializeFMUState": "true" if can_serialize_fmu_state else "false",
        "canHandleVariableCommunicationStepSize": "true",
        "hasEventMode": "false",
    })
    used = []
    for v in variables:
        if v.unit and v.unit not in used:
            used.append(v.unit)
    if used:
        definitions = ET.SubElement(root, "UnitDefinitions")
        for unit in used:
            node = ET.SubElement(definitions, "Unit", name=unit)
            if unit not in units:
                raise ValueError(f"unit {unit!r} has no definition")
            ET.SubElement(node, "BaseUnit", {k: str(e) for k, e in units[unit].items()})
            if unit in DISPLAY_UNITS:
                shown, factor = DISPLAY_UNITS[unit]
                ET.SubElement(node, "DisplayUnit", name=shown, factor=repr(factor))
    categories = ET.SubElement(root, "LogCategories")
    for name, text in LOG_CATEGORIES:
        ET.SubElement(categories, "Category", name=name, description=text)
    start, stop, step = default_experiment
    ET.SubElement(root, "DefaultExperiment", startTime=repr(float(start)), stopTime=repr(float(stop)),
                  stepSize=repr(float(step)))

    model_variables = ET.SubElement(root, "ModelVariables")
    for v in variables:
        attributes = {"name": v.name, "valueReference": str(v.value_reference), "description": v.description,
                      "causality": v.causality}
        if v.causality == "parameter":
            attributes.update(variability="fixed", initial="exact")
        elif v.causality in ("input", "output", "independent"):
            attributes["variability"] = "continuous" if v.type == "Real" else "discrete"
        elif v.causality == "local" and v.type == "Real":   # the native plant's accelerations
            attributes.update(variability="continuous", initial="calculated")
        else:
            raise ValueError(f"{v.name}: causality {v.causality!r} not supported")
        if v.unit:
            attributes["unit"] = v.unit
            if v.unit in DISPLAY_UNITS:
                attributes["displayUnit"] = DISPLAY_UNITS[v.unit][0]
        if v.start is not None and v.causality != "independent":
            attributes["start"] = _literal(v.type, v.start)
        element = ET.SubElement(model_variables, _FMI3_TYPE[v.type], attributes)
        if v.elements:
            ET.SubElement(element, "Dimension", start=str(len(v.elements)))

    structure = ET.SubElement(root, "ModelStructure")
    inputs = [v.value_reference for v in variables if v.causality == "input"]
    parameters = [v.value_reference for v in variables if v.causality == "parameter"]
    run = inputs if feedthrough else []
    outputs = [v for v in variables if v.causality == "output"]
    for tag, dependencies in (("Output", run), ("InitialUnknown", run + parameters)):
        for v in outputs:
            attributes = {"valueReference": str(v.value_reference),
                          "dependencies": " ".join(map(str, dependencies))}
            if dependencies:
                attributes["dependenciesKind"] = " ".join("dependent" for _ in dependencies)
            ET.SubElement(structure, tag, attributes)
    return root


def to_text(root: ET.Element) -> str:
    """The document as text: XML declaration, two-space indentation, final newline."""
    tree = ET.ElementTree(root)
    ET.indent(tree, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
