"""Reference: the joint reference trajectories as an FMI 2.0 co-simulation slave.

A thin adapter over :class:`ftlm_controller.ReferenceGenerator`; outputs are
the reference at the FMU's current communication point (start time after
initialization, ``t + h`` after a step from ``t``).
"""

from adapter_core import AdapterSlave, Variable
from reference_io import rows

from ftlm_controller.reference import ReferenceGenerator, ReferenceParams


class Reference(AdapterSlave):
    """Square (default), step or sine references with continuous position, velocity and acceleration,
    optionally input-shaped."""

    description = (
        "Joint references theta_d, theta_d', theta_d'' (paper Assumption 1): square waves smoothed by "
        "quintic minimum-jerk blends (default 15 deg / 10 deg, 10 s period), or step, or sine; "
        "input-shaped (ZV, ZVD, EI for one or two modes; default ZVD on the default plant's first "
        "clamped-hub mode cascaded with ZV on its second)."
    )
    feedthrough = False  # no inputs
    interface = tuple(
        Variable(name, causality, unit, text, 0.0 if start is None else start, vtype)
        for name, causality, vtype, unit, text, start in rows()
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
