"""The FTLMPlant's output table: (name, unit, description), in output order.

Shared by the pythonfmu slave (plant_slave.py, which ships this file in its
FMU) and the generator of the native C plant (native/models.py), so both
plants offer the same names and units.
"""

# Hub angles and deflections with their rates: the plant's state.
STATE_OUTPUTS = (
    ("theta1", "rad", "hub angle of motor 1"),
    ("theta2", "rad", "hub angle of motor 2, relative to the tip of link 1"),
    ("dtheta1", "rad/s", "hub angular velocity of motor 1"),
    ("dtheta2", "rad/s", "hub angular velocity of motor 2 (relative)"),
    ("alpha1", "rad", "deflection of link 1 with respect to hub 1"),
    ("alpha2", "rad", "deflection of link 2 with respect to hub 2"),
    ("dalpha1", "rad/s", "deflection rate of link 1"),
    ("dalpha2", "rad/s", "deflection rate of link 2"),
)

ACTUATOR_AND_TIP_OUTPUTS = (
    ("tau1_applied", "N.m", "joint 1 torque after saturation and deadzone (held over the last step)"),
    ("tau2_applied", "N.m", "joint 2 torque after saturation and deadzone (held over the last step)"),
    ("tip_x", "m", "x of the tip of link 2 in the base frame"),
    ("tip_y", "m", "y of the tip of link 2 in the base frame"),
)
