"""FixedTimeController: the paper's neural-network fixed-time law as an FMI 2.0 co-simulation slave.

A thin adapter over :class:`ftlm_controller.FixedTimeController` (paper
Section 3, eqs. 12-22 and 32-33; see docs/controller.md); doStep integrates the
adaptation laws over the step. Barrier guard (``barrier_guard``): when
|f1_i| >= k_b_i, mode 0 stops the controller for good (until a reset):
``barrier_status`` = 1 from then on, that step and every later one refused
(fmi2Discard: pythonfmu has no fmi2Error), each refusal logged at Error, and
the torque outputs NaN from then on, so that a host that ignores every status
still sees the stop in its own results (and a plant fed NaN refuses it, naming
the input); mode 1 logs a warning once and continues with a saturated barrier
(``barrier_status`` = 1 while outside).

Sampling (``discretisation_i``, ``computation_delay``, the nominal hub model;
ftlm_controller.sampled): with ``computation_delay`` = 1 (the default) the torque
output over [t_k, t_k+1] was computed in the doStep from t_k-1 (0 before the first
doStep), from the inputs at t_k-1 predicted one step ahead: the output at t_k does
not depend on the inputs at t_k, so Gauss-Seidel and Jacobi masters give the same
floats. The modelDescription (static) declares the torque dependent on every input,
which is true for both settings. With 0 the torque at a communication point is
computed from the inputs there (direct feedthrough) and held over the step.

Variant (``variant``, ftlm_controller.variants): 0 (default) is the law as
written, fed the hub angles; 1 feeds the same law the composite output
y = theta + beta alpha, y' = theta' + (beta + gamma) alpha' (parameters
``beta_i``, ``gamma_i``; the deflection inputs alpha, dalpha are then used).
"""
import math
from operator import itemgetter

from controller_io import FIXED_TIME_DIAGNOSTICS, SAMPLED_DATA_NAMES, fixed_time_rows, input_slots, read_inputs
from adapter_core import AdapterSlave, Variable

from ftlm_controller.fixed_time import BarrierViolation, FixedTimeController as _Law
from ftlm_controller.gains import FixedTimeGains
from ftlm_controller.sampled import SampledData
from ftlm_controller.variants import make_fixed_time

_VARIANT_NAMES = ("variant", "beta_1", "beta_2", "gamma_1", "gamma_2")
_NOT_GAINS = _VARIANT_NAMES + SAMPLED_DATA_NAMES


class FixedTimeController(AdapterSlave):
    """Log-BLF fixed-time tracking law with two adaptive RBF networks and smooth sign terms."""

    description = (
        "Neural-network fixed-time controller of the paper (Section 3): logarithmic barrier Lyapunov "
        "function, virtual control (eq. 14), torque (eq. 22, sign corrected), RBF networks for the "
        "unknown dynamics and the deadzone adapted by eqs. 32-33."
    )
    feedthrough = True  # computation_delay 0: the torque at t follows the measurements at t
    # (with 1 compute_outputs writes the torque computed at the last step: recomputing it lazily is harmless)
    interface = tuple(Variable(*row) for row in fixed_time_rows())   # controller_io: shared with the native FMU

    def configure(self, parameters):
        gains = {k: v for k, v in parameters.items() if k not in _NOT_GAINS}
        sampling = SampledData.from_dict({k: parameters[k] for k in SAMPLED_DATA_NAMES})
        self.law = make_fixed_time(FixedTimeGains.from_dict(gains), int(parameters["variant"]),
                                   (parameters["beta_1"], parameters["beta_2"]),
                                   (parameters["gamma_1"], parameters["gamma_2"]), sampling)
        self.delayed = bool(sampling.computation_delay)
        self.slots = input_slots(self)
        self.deflection_slots = ((self.index["alpha1"], self.index["alpha2"]),
                                 (self.index["dalpha1"], self.index["dalpha2"]))
        self.tau_slots = (self.index["tau1"], self.index["tau2"])
        self.status_slot = self.index["barrier_status"]
        # Hot path, resolved once: the law's scalar entry point fed by one C itemgetter over
        # the ten input slots (the composite variant keeps its own compute), and the 18
        # diagnostics as plain floats in the law's DIAGNOSTIC_FIELDS order, written with one
        # slice assignment when their value references are consecutive (they are: table order).
        fields = [(field, joint) for _, _, _, field, joint in FIXED_TIME_DIAGNOSTICS]
        if fields != [(f, j) for f in _Law.DIAGNOSTIC_FIELDS for j in (0, 1)]:
            raise ValueError("fixed-time slave: diagnostic outputs do not follow the law's DIAGNOSTIC_FIELDS")
        self.uses_deflection = bool(getattr(self.law, "uses_deflection", False))
        self.compute_flat = None if self.uses_deflection or self.delayed else self.law.compute_flat
        self.read_flat = itemgetter(*(slot for pair in self.slots for slot in pair))
        self.diagnostic_values = self.law.diagnostic_values
        refs = [self.index[name] for name, *_ in FIXED_TIME_DIAGNOSTICS]
        self.diagnostic_range = (refs[0], refs[-1] + 1) if refs == list(range(refs[0], refs[-1] + 1)) else None
        self.diagnostic_refs = tuple(refs)
        self.warned = False
        self.stopped = ""      # barrier_guard = 0 tripped: why (latched until a reset)
        self.stopped_at = None

    def compute_outputs(self):
        store = self.values
        law = self.law
        if self.stopped:
            # NaN, not 0: a host that ignores every status still sees the stop in its results
            # (and the plant refuses a NaN torque, naming it); logged at Error at every step
            t1, t2 = self.tau_slots
            store[t1] = store[t2] = math.nan
            store[self.status_slot] = 1
            return
        try:
            if self.compute_flat is not None:
                tau = self.compute_flat(*self.read_flat(store))
            else:
                tau = self._compute()   # with the delay: the torque computed at the last step
        except BarrierViolation as violation:
            self._stop(violation)
            return
        t1, t2 = self.tau_slots
        store[t1] = float(tau[0])
        store[t2] = float(tau[1])
        status = law.barrier_status
        store[self.status_slot] = status
        if status and not self.warned:
            self.warned = True
            self.log_warning(f"{law.barrier_message} (barrier_guard = 1: continuing with a saturated barrier)")
        self._write_diagnostics()

    def _compute(self):
        store = self.values
        inputs = read_inputs(store, self.slots)
        (a1, a2), (d1, d2) = self.deflection_slots
        return self.law.compute(*inputs, (store[a1], store[a2]), (store[d1], store[d2]))

    def _stop(self, violation, found_in_step=False):
        # The controller stops driving the arm, fault latched; the refused step logs it at
        # Error (adapter_core), with the time.
        self.stopped = (f"{violation} (barrier_guard = 0: controller stopped, torque outputs NaN from now on, "
                        "every later step refused)")
        self.stopped_at = self.communication_point
        if not found_in_step:
            # found computing an output: logged now, with the time (a plant stepped before this
            # controller would refuse the NaN torque first); a step that finds it refuses with it
            self.log_error(f"t = {self.stopped_at!r}: {self.stopped}")
        self._write_diagnostics()   # f1 at the violation
        self.compute_outputs()

    def _write_diagnostics(self):
        store = self.values
        values = self.diagnostic_values()
        if self.diagnostic_range is not None:
            first, end = self.diagnostic_range
            store[first:end] = values
        else:
            for slot, value in zip(self.diagnostic_refs, values):
                store[slot] = value

    def refused_step(self, time):
        if not self.stopped:
            return ""
        return (f"controller stopped at t = {self.stopped_at!r} (barrier violated, barrier_guard = 0): "
                "step refused, torque outputs NaN; only a reset restarts it")

    def advance(self, time, step_size):
        if self.stopped:   # the violation was found computing this step's torque
            return self.refused_step(time)
        if self.delayed:
            # the inputs at t_k, predicted to t_k+1: the torque output from t_k+1 on
            self._compute()
            try:
                self.law.advance(step_size)
            except BarrierViolation as violation:
                self._stop(violation, found_in_step=True)
                return self.stopped
            self.compute_outputs()
            return None
        self.law.advance(step_size)
        return None

    def package_state(self):
        return (self.law.get_state(), self.warned, self.stopped, self.stopped_at)

    def restore_package_state(self, state):
        law_state, self.warned, self.stopped, self.stopped_at = state
        self.law.set_state(law_state)
