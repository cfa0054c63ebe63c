"""Physics of the flexible two-link manipulator (FTLM), plain numpy.

Lumped model: q = [theta1, alpha1, theta2, alpha2] (hub angle 1, deflection
of link 1, hub angle 2 relative to the tip of link 1, deflection of link 2),
paper eq. 1 with the input deadzone of paper eq. 2.  See docs/plant.md.

The bottom layer: imports numpy only, nothing of ours (no FMI, no SSP).
"""

from .actuator import applied_torque, deadzone, saturate
from .dynamics import (ModelConstants, accelerations, clamped_hub_modes, energy,
                       linearisation, make_fast_accelerations, mass_matrix,
                       model_constants, natural_frequencies, tip_position)
from .parameters import (ParameterError, PlantParameters, parameter_names,
                         parameters_from_dict)
from .stepper import STATE_NAMES, Plant, PlantSnapshot

__all__ = [
    "PlantParameters", "ParameterError", "parameters_from_dict",
    "parameter_names",
    "Plant", "PlantSnapshot", "STATE_NAMES",
    "deadzone", "saturate", "applied_torque",
    "ModelConstants", "model_constants", "mass_matrix", "accelerations",
    "make_fast_accelerations", "energy", "tip_position", "linearisation",
    "natural_frequencies", "clamped_hub_modes",
]
