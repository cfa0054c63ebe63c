"""The FMI 3.0 side of the native FMUs: modelDescription.xml, buildDescription.xml and
``fmi3_variables.h`` of each model, generated from its FMI 2.0 table (``models.MODELS``).

Written at build time into the FMU (``ftlm_native.build``, ``fmi_version=3``); the C
sources are the model's own, compiled against ``common/fmi3_slave.h`` instead of
``common/fmi2_slave.h``. Value references are the FMI 2.0 ones; the FMI 3.0 FMU
adds the independent variable ``time`` and the array outputs
(``fmu_src.fmi3_description``).
"""
from __future__ import annotations

import uuid
from xml.etree import ElementTree as ET

from fmu_src.fmi3_description import fmi3_variables, model_description, to_text
from ftlm_io.version import generation_tool

from . import models

# Namespace of the instantiation tokens of our FMI 3.0 FMUs (uuid5 = SHA-1 of namespace + text).
TOKEN_NAMESPACE = uuid.UUID("5f0d8d9e-3c2b-4a71-8e55-9b7a1c6e2f30")
# How our build compiles the sources (ftlm_native.build.compiler_flags without the warnings):
# declared in buildDescription.xml for hosts that rebuild the FMU.
COMPILER_OPTIONS = "-std=c99 -O2 -ffp-contract=off -fno-fast-math"


def variables(name: str):
    return fmi3_variables(models.MODELS[name]["table"]())


def token_for(text_without_token: str) -> str:
    """The instantiation token: a uuid5 of the modelDescription written with an empty
    token, so it changes exactly when the FMU's interface does."""
    return "{" + str(uuid.uuid5(TOKEN_NAMESPACE, text_without_token)) + "}"


def add_model_exchange(root: ET.Element, name: str) -> None:
    """Declare Model Exchange beside co-simulation in the FMI 3.0 description ``root`` of a model
    with continuous states (``models.MODELS[name]["states"]``): the <ModelExchange> element, the
    ``derivative`` of each derivative variable, and a ModelStructure with the model's own
    dependencies (inputs and states, by value reference; an array output has its elements')."""
    spec = models.MODELS[name]
    states = spec.get("states", ())
    if not states:
        return
    fmi3 = variables(name)
    vr = {v.name: v.value_reference for v in fmi3}
    root.insert(list(root).index(root.find("CoSimulation")), ET.Element("ModelExchange", {
        "modelIdentifier": name, "needsExecutionTool": "false", "canBeInstantiatedOnlyOncePerProcess": "false",
        "canGetAndSetFMUState": "true", "canSerializeFMUState": "true", "needsCompletedIntegratorStep": "false"}))
    elements = {e.get("name"): e for e in root.find("ModelVariables")}
    for state, derivative in states:
        elements[derivative].set("derivative", str(vr[state]))
    declared = spec["dependencies"]()
    by_vr = {v.value_reference: v.name for v in fmi3}
    for v in fmi3:   # an array output depends on what its elements depend on
        if v.elements:
            declared[v.name] = list(dict.fromkeys(d for e in v.elements for d in declared[by_vr[e]]))
    inputs = [v.name for v in fmi3 if v.causality == "input"]
    parameters = [str(v.value_reference) for v in fmi3 if v.causality == "parameter"]
    structure = root.find("ModelStructure")
    structure.clear()

    def unknown(tag, name, numbers):
        attributes = {"valueReference": str(vr[name]), "dependencies": " ".join(numbers)}
        if numbers:
            attributes["dependenciesKind"] = " ".join("dependent" for _ in numbers)
        ET.SubElement(structure, tag, attributes)

    outputs = [v.name for v in fmi3 if v.causality == "output"]
    for o in outputs:
        unknown("Output", o, [str(vr[d]) for d in declared[o]])
    for _state, derivative in states:
        unknown("ContinuousStateDerivative", derivative, [str(vr[d]) for d in declared[derivative]])
    initial = outputs + [d for _s, d in states if d not in outputs]
    for v in sorted(initial, key=vr.get):   # the inputs it depends on, and every parameter
        unknown("InitialUnknown", v, [str(vr[d]) for d in declared[v] if d in inputs] + parameters)


def model_description_text(name: str) -> tuple[str, str]:
    """(modelDescription.xml, its instantiation token) of the FMI 3.0 build of ``name``."""
    spec = models.MODELS[name]

    def text(token):
        root = model_description(
            model_name=name, instantiation_token=token, description=spec["description"],
            generation_tool=generation_tool("ftlm_native"), variables=variables(name),
            feedthrough=bool(spec.get("feedthrough", False)), units=models.UNITS,
            needs_execution_tool=False, can_serialize_fmu_state=True)
        add_model_exchange(root, name)
        return to_text(root)

    token = token_for(text(""))
    return text(token), token


def build_description_text(name: str) -> str:
    """sources/buildDescription.xml (FMI 3.0 source FMUs list their sources here)."""
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<fmiBuildDescription fmiVersion="3.0">\n'
        f'  <BuildConfiguration modelIdentifier="{name}">\n'
        f'    <SourceFileSet language="C99" compilerOptions="{COMPILER_OPTIONS}">\n'
        f'      <SourceFile name="{name}.c"/>\n'
        '    </SourceFileSet>\n'
        '  </BuildConfiguration>\n'
        '</fmiBuildDescription>\n')


def variables_header(name: str, token: str) -> str:
    """sources/fmi3_variables.h: what the FMI 3.0 slave layer needs beyond variables.h."""
    fmi3 = variables(name)
    time = next(v for v in fmi3 if v.causality == "independent")
    arrays = [v for v in fmi3 if v.elements]
    out = [f"/* Generated by ftlm_native/fmi3.py from the table of {name}: do not edit. */",
           "#ifndef FMI3_VARIABLES_H", "#define FMI3_VARIABLES_H", "",
           f'#define FMI3_INSTANTIATION_TOKEN "{token}"',
           f"#define VR_TIME {time.value_reference}", "",
           "/* array outputs: views of scalar outputs (name, value reference, size, elements) */",
           f"#define N_ARRAY_OUTPUTS {len(arrays)}",
           "static const ArrayOutput ARRAY_OUTPUTS[N_ARRAY_OUTPUTS + 1] = {"]
    for v in arrays:
        elements = ", ".join(map(str, v.elements))
        out.append(f'    {{"{v.name}", {v.value_reference}, {len(v.elements)}, {{{elements}}}}},')
    out += ["    {NULL, 0, 0, {0}}  /* end */", "};", "", "#endif /* FMI3_VARIABLES_H */", ""]
    return "\n".join(out)


def generated_files(name: str) -> dict[str, str]:
    """Path inside the FMU -> text, for the FMI 3.0 build of ``name``."""
    md, token = model_description_text(name)
    return {"modelDescription.xml": md,
            "sources/buildDescription.xml": build_description_text(name),
            "sources/fmi3_variables.h": variables_header(name, token)}
