"""Interface tables of the native (C) FMUs and the generator of their
modelDescription.xml and sources/variables.h.

Run ``python -m ftlm_native.models`` after changing a table: it rewrites the two
generated files of each model (they are committed, so the source FMUs in
``ftlm_native/<Model>/`` are complete without Python). ``tests/test_native_fmus.py``
checks that the committed files are what this script writes.

The controllers' tables are the pythonfmu controllers' own (``fmu_src/controller_io.py``),
so the native controllers have the same variables, value references, units, defaults and
descriptions, and drop into the same SSP slot.

This file is only a code generator: the FMUs themselves need neither Python
nor this file at run time.
"""
from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

# One table of units (SI base-unit exponents, FMI 2.0 section 2.2.2) and one of the
# plant's variables for the pythonfmu and the native FMUs.
from fmu_src.adapter_core import UNIT_DEFINITIONS as UNITS
from fmu_src.controller_io import fixed_time_rows, psf_rows
from fmu_src.plant_io import rows as plant_rows

HERE = Path(__file__).resolve().parent


# Model Exchange of the native plant: its continuous states in ModelState.x order, each with
# the variable that is its derivative (the velocities are states and derivatives at once).
PLANT_STATES = (
    ("theta1_true", "dtheta1_true"), ("alpha1_true", "dalpha1_true"),
    ("theta2_true", "dtheta2_true"), ("alpha2_true", "dalpha2_true"),
    ("dtheta1_true", "ddtheta1"), ("dalpha1_true", "ddalpha1"),
    ("dtheta2_true", "ddtheta2"), ("dalpha2_true", "ddalpha2"),
)
# The accelerations: local variables after every variable of the pythonfmu twin, so the twin's
# value references stay the native plant's.
PLANT_ACCELERATIONS = (
    ("ddtheta1", "rad/s2", "hub angular acceleration of motor 1 (Model Exchange: derivative of dtheta1_true; 0 in co-simulation)"),
    ("ddalpha1", "rad/s2", "deflection acceleration of link 1 (Model Exchange: derivative of dalpha1_true; 0 in co-simulation)"),
    ("ddtheta2", "rad/s2", "hub angular acceleration of motor 2 (Model Exchange: derivative of dtheta2_true; 0 in co-simulation)"),
    ("ddalpha2", "rad/s2", "deflection acceleration of link 2 (Model Exchange: derivative of dalpha2_true; 0 in co-simulation)"),
)
# tau_applied: in co-simulation the torque held over the last step (as the pythonfmu twin's); in
# Model Exchange the torque of the current input, hence its declared dependency on tau
_APPLIED = "; in Model Exchange, of the current tau{j}"


def plant_table():
    """The pythonfmu FTLMPlant's variables (fmu_src/plant_io.py): the same names, order, units,
    descriptions and defaults (PlantParameters'), the sensor models and friction included; then
    the accelerations, the derivatives of Model Exchange (local variables)."""
    rows = []
    for name, causality, vtype, unit, text, start in plant_rows():
        if name in ("tau1_applied", "tau2_applied"):
            text += _APPLIED.format(j=name[3])
        rows.append((name, causality, vtype, unit, text, start))
    rows += [(name, "local", "Real", unit, text, None) for name, unit, text in PLANT_ACCELERATIONS]
    return rows


def plant_dependencies():
    """What each output and derivative of the native plant depends on, by name: inputs and, in
    Model Exchange, continuous states (FMI 2.0 section 3.2.2, ModelStructure). The measured
    outputs are the true state in Model Exchange (it refuses the sampled sensor models); in
    co-simulation no output but tau_applied depends on an input, and that one in Model Exchange
    only: in co-simulation it is the torque held over the last step, so the declaration is
    conservative there (one ModelStructure serves both interfaces)."""
    positions = ["theta1_true", "alpha1_true", "theta2_true", "alpha2_true"]
    deps = {}
    for name in ("theta1", "theta2", "dtheta1", "dtheta2", "alpha1", "alpha2", "dalpha1", "dalpha2"):
        deps[name] = [f"{name}_true"]
        deps[f"{name}_true"] = [f"{name}_true"]
    deps["tau1_applied"] = ["tau1"]
    deps["tau2_applied"] = ["tau2"]
    deps["tip_x"] = deps["tip_y"] = positions
    # q'' (accelerations): every state but theta1 (the model has no gravity) and both torques
    for name, _unit, _text in PLANT_ACCELERATIONS:
        deps[name] = [s for s, _ in PLANT_STATES if s != "theta1_true"] + ["tau1", "tau2"]
    return deps


def rigid_arm_table():
    """A rigid two-link arm (no link flexibility) with its own naming.

    Defaults: the rigid limit of the FTLM plant's default data (links locked to
    their hubs): I1 = J_hub1 + J_link1 + (m_elbow + m_link2) L1^2, I2 = J_hub2 + J_link2,
    coupling c = L1 m_link2 lc2 (docs/interop.md).
    """
    I1 = 0.06353616 + 0.02 + (1.158 + 0.42) * 0.35 * 0.35
    I2 = 0.00301955 + 0.013
    c = 0.35 * 0.42 * 0.15
    return [
        ("torque1", "input", "Real", "N.m", "shoulder motor torque command", 0.0),
        ("torque2", "input", "Real", "N.m", "elbow motor torque command", 0.0),
        ("q1", "output", "Real", "rad", "shoulder angle", None),
        ("q2", "output", "Real", "rad", "elbow angle (relative to link 1)", None),
        ("qd1", "output", "Real", "rad/s", "shoulder angular velocity", None),
        ("qd2", "output", "Real", "rad/s", "elbow angular velocity", None),
        ("x_tip", "output", "Real", "m", "x of the tip of link 2", None),
        ("y_tip", "output", "Real", "m", "y of the tip of link 2", None),
        ("inertia1", "parameter", "Real", "kg.m2", "inertia turning with q1 about joint 1 (hub 1, link 1, elbow masses)", I1),
        ("inertia2", "parameter", "Real", "kg.m2", "inertia turning with q1 + q2 about joint 2 (hub 2, link 2)", I2),
        ("coupling", "parameter", "Real", "kg.m2", "l1 * m2 * lc2: amplitude of the cos(q2) inertia coupling", c),
        ("friction1", "parameter", "Real", "N.m.s/rad", "viscous friction on qd1", 4.0),
        ("friction2", "parameter", "Real", "N.m.s/rad", "viscous friction on qd2", 1.5),
        ("length1", "parameter", "Real", "m", "length of link 1", 0.35),
        ("length2", "parameter", "Real", "m", "length of link 2", 0.30),
        ("deadband_hi1", "parameter", "Real", "N.m", "upper deadzone breakpoint, joint 1 (>= 0)", 1.0),
        ("deadband_lo1", "parameter", "Real", "N.m", "lower deadzone breakpoint, joint 1 (<= 0)", -1.0),
        ("deadband_hi2", "parameter", "Real", "N.m", "upper deadzone breakpoint, joint 2 (>= 0)", 1.0),
        ("deadband_lo2", "parameter", "Real", "N.m", "lower deadzone breakpoint, joint 2 (<= 0)", -1.0),
        ("q1_start", "parameter", "Real", "rad", "initial q1", 0.0),
        ("q2_start", "parameter", "Real", "rad", "initial q2", 0.0),
    ]


def _controller_table(rows):
    """controller_io rows (name, causality, unit, description, start, type) -> generator rows;
    outputs have no start value (as in the pythonfmu FMUs), Integers no unit."""
    return [(name, causality, vtype, unit if vtype == "Real" else None, text,
             None if causality == "output" else start)
            for name, causality, unit, text, start, vtype in rows]


def fixed_time_table():
    return _controller_table(fixed_time_rows())


def psf_table():
    return _controller_table(psf_rows())


def reference_table():
    """The pythonfmu Reference's variables (fmu_src/reference_io.py): same names, order, units,
    descriptions and defaults (ReferenceParams': the shaped reference, ZVD x ZV)."""
    from fmu_src.reference_io import rows

    return list(rows())


MODELS = {
    "FTLMPlantNative": dict(
        table=plant_table, guid="{27cd163f-6245-41b2-b581-7765890dbccf}",
        description="Flexible two-link manipulator (same equations, RK4 and operation order as ftlm_plant), "
                    "native C: needs no Python at load time. Co-simulation and Model Exchange (the same "
                    "accelerations, deadzone and saturation; the sampled sensor models in co-simulation only).",
        states=PLANT_STATES, dependencies=plant_dependencies,
    ),
    "RigidArm2": dict(
        table=rigid_arm_table, guid="{b7d0e4a2-8c31-4f55-a1e7-2a11d0a2c0de}",
        description="Rigid planar two-link arm (no link flexibility), torque inputs with deadzone, RK4; "
                    "variables named q1, q2, qd1, qd2, torque1, torque2.",
    ),
    "FixedTimeControllerNative": dict(
        table=fixed_time_table, guid="{3d9e6c41-7b20-4f8a-b5d2-6e0c1f4a9c0d}", feedthrough=True,
        description="Neural-network fixed-time controller of the paper (Section 3), native C: the same "
                    "variables as FixedTimeController and the same floating-point operations in the same "
                    "order as ftlm_controller (bit-identical); needs no Python at load time.",
    ),
    "PSFControllerNative": dict(
        table=psf_table, guid="{8a41f0d7-2c6b-4e93-9f15-b7d3a0e6c0de}", feedthrough=True,
        description="PSF baseline of the paper (eq. 73), native C: the same variables as PSFController "
                    "and the same floats as ftlm_controller; needs no Python at load time.",
    ),
    "ReferenceNative": dict(
        table=reference_table, guid="{27bbd652-c85f-46b8-9814-1b6a9895bbe8}",
        description="Joint references theta_d, theta_d', theta_d'' with optional input shaping (same "
                    "operations in the same order as ftlm_controller.reference), native C: needs no "
                    "Python at load time.",
    ),
}


def _fmt(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    return repr(float(value))


def model_description(name: str) -> str:
    spec = MODELS[name]
    rows = spec["table"]()
    index = {r[0]: i + 1 for i, r in enumerate(rows)}   # FMI 2.0 ScalarVariable indices (1-based)
    states = spec.get("states", ())
    derivative_of = {d: s for s, d in states}
    used = []
    for r in rows:
        if r[3] and r[3] not in used:
            used.append(r[3])
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<fmiModelDescription fmiVersion="2.0" modelName="{name}" guid="{spec["guid"]}" '
           f'description={quoteattr(spec["description"])} generationTool="ftlm_native/models.py" '
           'variableNamingConvention="flat" numberOfEventIndicators="0">']
    if states:   # the same library, both interfaces (FMI 2.0 section 3.3 before 4.3)
        out += [f'  <ModelExchange modelIdentifier="{name}" completedIntegratorStepNotNeeded="true" '
                'canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true">',
                '    <SourceFiles>', f'      <File name="{name}.c"/>', '    </SourceFiles>',
                '  </ModelExchange>']
    out += [f'  <CoSimulation modelIdentifier="{name}" canHandleVariableCommunicationStepSize="true" '
            'canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true">',
            '    <SourceFiles>', f'      <File name="{name}.c"/>', '    </SourceFiles>',
            '  </CoSimulation>', '  <UnitDefinitions>']
    for u in used:
        exps = UNITS[u]
        if exps:
            attrs = " ".join(f'{k}="{v}"' for k, v in exps.items())
            out.append(f'    <Unit name="{u}">\n      <BaseUnit {attrs}/>\n    </Unit>')
        else:
            out.append(f'    <Unit name="{u}"/>')
    out += ['  </UnitDefinitions>', '  <DefaultExperiment startTime="0.0" stopTime="20.0" stepSize="0.001"/>',
            '  <ModelVariables>']
    for vr, (vname, causality, vtype, unit, text, start) in enumerate(rows):
        out.append(f'    <!-- index {vr + 1} -->')
        var = "fixed" if causality == "parameter" else ("continuous" if vtype == "Real" else "discrete")
        attrs = f'name="{vname}" valueReference="{vr}" description={quoteattr(text)} causality="{causality}" variability="{var}"'
        if causality == "parameter":
            attrs += ' initial="exact"'
        elif causality == "local":
            attrs += ' initial="calculated"'
        out.append(f'    <ScalarVariable {attrs}>')
        elem = f'      <{vtype}'
        if unit and vtype == "Real":
            elem += f' unit="{unit}"'
        if vname in derivative_of:
            elem += f' derivative="{index[derivative_of[vname]]}"'
        if start is not None:
            elem += f' start="{_fmt(start)}"'
        out.append(elem + '/>')
        out.append('    </ScalarVariable>')
    out += ['  </ModelVariables>', '  <ModelStructure>', '    <Outputs>']
    outputs = [r[0] for r in rows if r[1] == "output"]
    params = [str(i + 1) for i, r in enumerate(rows) if r[1] == "parameter"]
    input_names = [r[0] for r in rows if r[1] == "input"]
    if "dependencies" in spec:
        # per variable: inputs and (Model Exchange) continuous states
        declared = spec["dependencies"]()
    else:
        # direct feedthrough (the controllers): every output depends on every input at the same instant
        declared = {o: input_names if spec.get("feedthrough") else [] for o in outputs}

    def unknown(vname, deps):
        numbers = [str(index[d]) for d in deps]
        kinds = (f' dependenciesKind="{" ".join("dependent" for _ in deps)}"'
                 if deps and spec.get("feedthrough") else "")
        return f'      <Unknown index="{index[vname]}" dependencies="{" ".join(numbers)}"{kinds}/>'

    for o in outputs:
        out.append(unknown(o, declared[o]))
    out.append('    </Outputs>')
    if states:
        out.append('    <Derivatives>')
        for _state, derivative in states:
            out.append(unknown(derivative, declared[derivative]))
        out.append('    </Derivatives>')
    out.append('    <InitialUnknowns>')
    # at initialization: the inputs an unknown depends on, and every parameter (index order)
    initial = outputs + [d for _s, d in states if d not in outputs]
    for v in sorted(initial, key=index.get):
        deps = [d for d in declared[v] if d in input_names]
        numbers = [str(index[d]) for d in deps] + params
        kinds = (f' dependenciesKind="{" ".join("dependent" for _ in numbers)}"'
                 if deps and spec.get("feedthrough") else "")
        out.append(f'      <Unknown index="{index[v]}" dependencies="{" ".join(numbers)}"{kinds}/>')
    out += ['    </InitialUnknowns>', '  </ModelStructure>', '</fmiModelDescription>', '']
    return "\n".join(out)


def variables_header(name: str) -> str:
    """The C side of the table: value references, names, causalities, start values."""
    rows = MODELS[name]["table"]()
    guard = f"{name.upper()}_VARIABLES_H"
    out = [f"/* Generated by ftlm_native/models.py from the table of {name}: do not edit. */",
           f"#ifndef {guard}", f"#define {guard}", "",
           f'#define MODEL_IDENTIFIER_STRING "{name}"', f'#define MODEL_GUID "{MODELS[name]["guid"]}"',
           f"#define N_VARIABLES {len(rows)}",
           f"#define MODEL_FEEDTHROUGH {1 if MODELS[name].get('feedthrough') else 0}"
           "  /* 1: outputs depend directly on the inputs of the same instant */"]
    states = MODELS[name].get("states", ())
    if states:
        out.append(f"#define MODEL_CONTINUOUS_STATES {len(states)}  /* Model Exchange: {', '.join(s for s, _ in states)} */")
    out.append("")
    for vr, r in enumerate(rows):
        out.append(f"#define VR_{r[0]} {vr}")
    local = ", 3 local" if any(r[1] == "local" for r in rows) else ""
    out += ["", f"/* causality: 0 input, 1 output, 2 parameter{local}; type: 0 Real, 1 Integer, 2 Boolean */",
            "static const VariableInfo VARIABLES[N_VARIABLES] = {"]
    for r in rows:
        caus = {"input": 0, "output": 1, "parameter": 2, "local": 3}[r[1]]
        vtype = {"Real": 0, "Integer": 1, "Boolean": 2}[r[2]]
        start = 0.0 if r[5] is None else float(r[5])
        out.append(f'    {{"{r[0]}", {caus}, {vtype}, {start!r}}},')
    out.append("};")
    states = MODELS[name].get("states", ())
    if states:
        out += ["", "/* Model Exchange: the continuous states and their derivatives, in <Derivatives> order */",
                "static const int STATE_VRS[MODEL_CONTINUOUS_STATES] = {"
                + ", ".join(f"VR_{s}" for s, _ in states) + "};",
                "static const int DERIVATIVE_VRS[MODEL_CONTINUOUS_STATES] = {"
                + ", ".join(f"VR_{d}" for _, d in states) + "};"]
    out += ["", f"#endif /* {guard} */", ""]
    return "\n".join(out)


def generated_files(name: str) -> dict[Path, str]:
    return {HERE / name / "modelDescription.xml": model_description(name),
            HERE / name / "sources" / "variables.h": variables_header(name)}


def main() -> int:
    for name in MODELS:
        for path, text in generated_files(name).items():
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
            print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
