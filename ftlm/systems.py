"""Declarative description of the SSP systems we ship (pure data, no logic).

A system lists its components (name -> FMU file name), its connections
(start component, start connector, end component, end connector) and the
default experiment.  ``ssp.writer.build_ssp`` turns one of these into an
``.ssp`` file; the connectors themselves come from each FMU's
modelDescription.xml.
"""

from __future__ import annotations

import dataclasses

from ssp.system import SystemSpec

__all__ = ["SystemSpec", "DEFAULT_SET", "FTLM", "FTLM_PSF", "SYSTEMS", "FTLM_NATIVE", "FTLM_PSF_NATIVE", "NATIVE_SYSTEMS",
           "FMI3_SYSTEMS", "FMI3_NATIVE_SYSTEMS", "fmi3_system"]


_REFERENCE_SIGNALS = ("theta1_ref", "theta2_ref", "dtheta1_ref", "dtheta2_ref", "ddtheta1_ref", "ddtheta2_ref")
_MEASUREMENTS = ("theta1", "theta2", "dtheta1", "dtheta2", "alpha1", "alpha2", "dalpha1", "dalpha2")

# The parameter sets each system ships (ftlm.parameter_sets), each selectable by name. The default
# binding is none of them: `ftlm build` generates it from the FMUs' own start values
# (DEFAULT_SET, ssp.writer.build_ssp), so that an importer that ignores bindings runs the same loop
# as one that applies them, and FTLM and FTLM_PSF run the same (default) reference.
DEFAULT_SET = "defaults"
_PARAMETER_SETS = ("paper-simulation", "paper-experiment", "virtual-rig", "tuned-simulation", "tuned-virtual-rig",
                   "shaped", "virtual-rig-shaped", "paper-decoupled", "paper-decoupled-shaped", "shaped-psf-loop",
                   "virtual-rig-shaped-psf-loop", "paper-decoupled-shaped-psf-loop", "robust-simulation",
                   "robust-shaped")

_CONNECTIONS = (
    tuple(("reference", s, "controller", s) for s in _REFERENCE_SIGNALS)
    + tuple(("plant", s, "controller", s) for s in _MEASUREMENTS)
    + (("controller", "tau1", "plant", "tau1"), ("controller", "tau2", "plant", "tau2"))
)

FTLM = SystemSpec(
    name="FTLM",
    description="Flexible two-link manipulator with the neural-network fixed-time controller",
    components=(
        ("reference", "Reference.fmu"),
        ("controller", "FixedTimeController.fmu"),
        ("plant", "FTLMPlant.fmu"),
    ),
    connections=_CONNECTIONS,
    parameter_sets=_PARAMETER_SETS,
)

FTLM_PSF = SystemSpec(
    name="FTLM_PSF",
    description="Flexible two-link manipulator with the PSF (proportional state feedback) baseline controller",
    components=(
        ("reference", "Reference.fmu"),
        ("controller", "PSFController.fmu"),
        ("plant", "FTLMPlant.fmu"),
    ),
    connections=_CONNECTIONS,
    parameter_sets=_PARAMETER_SETS,
)

SYSTEMS = {s.name: s for s in (FTLM, FTLM_PSF)}


def _native(system: SystemSpec) -> SystemSpec:
    """The same system with every component's native (C) FMU: same names, connections and sets."""
    return dataclasses.replace(
        system, name=f"{system.name}_native",
        description=f"{system.description}; every component a native C FMU (no Python in the importer)",
        components=tuple((name, fmu.replace(".fmu", "Native.fmu")) for name, fmu in system.components))


FTLM_NATIVE = _native(FTLM)
FTLM_PSF_NATIVE = _native(FTLM_PSF)

#: built where a C compiler is present (ftlm build)
NATIVE_SYSTEMS = {s.name: s for s in (FTLM_NATIVE, FTLM_PSF_NATIVE)}


def fmi3_system(system: SystemSpec) -> SystemSpec:
    """The same system over the FMI 3.0 builds of its FMUs (build/fmus3, the same file names)."""
    return dataclasses.replace(system, name=f"{system.name}_fmi3",
                               description=f"{system.description} (FMI 3.0 FMUs)")


# FTLM_fmi3, FTLM_PSF_fmi3 (and the all-native FTLM_native_fmi3, FTLM_PSF_native_fmi3): built
# from build/fmus3; the same CSV as their FMI 2.0 twins bit for bit
FMI3_SYSTEMS = {s.name: s for s in map(fmi3_system, SYSTEMS.values())}
FMI3_NATIVE_SYSTEMS = {s.name: s for s in map(fmi3_system, NATIVE_SYSTEMS.values())}
