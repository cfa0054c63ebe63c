"""Declarative description of the SSP systems we ship (pure data, no logic).

A system lists its components (name -> FMU file name), its connections
(start component, start connector, end component, end connector) and the
default experiment.  ``ssp.writer.build_ssp`` turns one of these into an
``.ssp`` file; the connectors themselves come from each FMU's
modelDescription.xml.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["SystemSpec", "FTLM", "FTLM_PSF", "SYSTEMS"]


@dataclass(frozen=True)
class SystemSpec:
    name: str
    description: str
    components: tuple[tuple[str, str], ...]              # (component name, FMU file name)
    connections: tuple[tuple[str, str, str, str], ...]   # (start elem, start conn, end elem, end conn)
    start_time: float = 0.0
    stop_time: float = 20.0
    step_size: float = 1e-3
    parameter_sets: tuple[str, ...] = ("paper-simulation", "paper-experiment", "virtual-rig",
                                       "tuned-simulation", "tuned-virtual-rig")  # first = bound default
    # optional ssc:LinearTransformation per connection: (start elem, start conn) -> (factor, offset)
    transformations: dict = field(default_factory=dict)


_REFERENCE_SIGNALS = ("theta1_ref", "theta2_ref", "dtheta1_ref", "dtheta2_ref", "ddtheta1_ref", "ddtheta2_ref")
_MEASUREMENTS = ("theta1", "theta2", "dtheta1", "dtheta2", "alpha1", "alpha2", "dalpha1", "dalpha2")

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
)

SYSTEMS = {s.name: s for s in (FTLM, FTLM_PSF)}
