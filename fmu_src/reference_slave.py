"""Reference: the joint reference trajectories as an FMI 2.0 co-simulation slave.

A thin adapter over :class:`ftlm_controller.ReferenceGenerator`; outputs are
the reference at the FMU's current communication point (start time after
initialization, ``t + h`` after a step from ``t``).
"""

from fmi_adapter import AdapterSlave, Variable

from ftlm_controller.reference import ReferenceGenerator, ReferenceParams

_DEFAULTS = ReferenceParams()


def _per_joint(name, unit, text, kind="Real"):
    return tuple(
        Variable(f"{name}_{j}", "parameter", unit, f"{text}, joint {j}", getattr(_DEFAULTS, f"{name}_{j}"), kind)
        for j in (1, 2)
    )


class Reference(AdapterSlave):
    """Square (default), step or sine references with continuous position, velocity and acceleration."""

    description = (
        "Joint references theta_d, theta_d', theta_d'' (paper Assumption 1): square waves smoothed by "
        "quintic minimum-jerk blends (default 15 deg / 10 deg, 10 s period), or step, or sine."
    )
    feedthrough = False  # no inputs
    interface = (
        Variable("theta1_ref", "output", "rad", "reference hub angle, joint 1"),
        Variable("theta2_ref", "output", "rad", "reference hub angle, joint 2 (relative to link 1)"),
        Variable("dtheta1_ref", "output", "rad/s", "reference velocity, joint 1"),
        Variable("dtheta2_ref", "output", "rad/s", "reference velocity, joint 2"),
        Variable("ddtheta1_ref", "output", "rad/s2", "reference acceleration, joint 1"),
        Variable("ddtheta2_ref", "output", "rad/s2", "reference acceleration, joint 2"),
        *_per_joint("waveform", "1", "waveform: 0 square, 1 step, 2 sine", "Integer"),
        *_per_joint("amplitude", "rad", "amplitude (square: high level above the offset)"),
        *_per_joint("period", "s", "period (square, sine)"),
        *_per_joint("phase", "s", "delay of the waveform"),
        *_per_joint("offset", "rad", "offset (square: low level)"),
        *_per_joint("max_velocity", "rad/s", "velocity limit that sizes the blends (vendor lab value)"),
        *_per_joint("max_acceleration", "rad/s2", "acceleration limit that sizes the blends (vendor lab value)"),
        *_per_joint("transition_time", "s", "blend duration; 0 derives it from the limits"),
    )

    def setup_experiment(self, start_time, stop_time, tolerance):
        self.time = start_time

    def configure(self, parameters):
        self.generator = ReferenceGenerator(ReferenceParams.from_dict(parameters))
        self.slots = [self.index[r.name] for r in self.interface[:6]]
        if not hasattr(self, "time"):
            self.time = 0.0

    def compute_outputs(self):
        (p1, p2), (v1, v2), (a1, a2) = self.generator.evaluate_scalars(self.time)
        store = self.values
        for slot, value in zip(self.slots, (p1, p2, v1, v2, a1, a2)):
            store[slot] = value

    def advance(self, time, step_size):
        self.time = time + step_size
        return None

    def package_state(self):
        return self.time

    def restore_package_state(self, state):
        self.time = state
