"""The controllers' interface tables, shared by the pythonfmu slaves FixedTimeController and
PSFController (this file is shipped in their FMUs) and by the generator of the native C
controllers (ftlm_native/models.py), so that all four offer the same variables.

Both controllers have exactly the same inputs and torque outputs, so either drops into the
same place of an SSP. Rows are plain tuples ``(name, causality, unit, description, start,
type)``, the fields of ``adapter_core.Variable`` in that order, so that this module needs
nothing of pythonfmu.
"""
import dataclasses

from ftlm_controller.gains import FixedTimeGains, PSFGains
from ftlm_controller.sampled import SampledData
from ftlm_controller.variants import AS_WRITTEN

MEASUREMENTS = (
    ("theta1", "rad", "measured hub angle, joint 1"),
    ("theta2", "rad", "measured hub angle, joint 2 (relative to link 1)"),
    ("dtheta1", "rad/s", "measured hub velocity, joint 1"),
    ("dtheta2", "rad/s", "measured hub velocity, joint 2"),
    ("alpha1", "rad", "measured deflection, link 1 (not used by the paper's law)"),
    ("alpha2", "rad", "measured deflection, link 2 (not used by the paper's law)"),
    ("dalpha1", "rad/s", "measured deflection rate, link 1 (not used by the paper's law)"),
    ("dalpha2", "rad/s", "measured deflection rate, link 2 (not used by the paper's law)"),
)
REFERENCES = (
    ("theta1_ref", "rad", "reference angle, joint 1"),
    ("theta2_ref", "rad", "reference angle, joint 2"),
    ("dtheta1_ref", "rad/s", "reference velocity, joint 1"),
    ("dtheta2_ref", "rad/s", "reference velocity, joint 2"),
    ("ddtheta1_ref", "rad/s2", "reference acceleration, joint 1"),
    ("ddtheta2_ref", "rad/s2", "reference acceleration, joint 2"),
)
INPUT_ROWS = tuple((name, "input", unit, text, 0.0, "Real") for name, unit, text in MEASUREMENTS + REFERENCES)
TORQUE_ROWS = (
    ("tau1", "output", "N.m", "commanded joint 1 torque, held over the next step", 0.0, "Real"),
    ("tau2", "output", "N.m", "commanded joint 2 torque, held over the next step", 0.0, "Real"),
)
# the fixed-time controller's torque: what it depends on changes with computation_delay, the
# declared dependency (on every input) is the conservative one, true for both settings
FIXED_TIME_TORQUE_ROWS = tuple(
    (name, "output", "N.m",
     f"commanded joint {j} torque, held over the next step (computation_delay = 1: computed at the "
     "previous communication point, so it does not depend on the inputs of this one; 0: from the "
     "inputs of this one; the declared dependency on every input holds for both)", 0.0, "Real")
    for j, name in ((1, "tau1"), (2, "tau2")))

# ---------------------------------------------------------------- fixed-time law
# gain name without joint suffix -> (unit, description); units as in ftlm_controller.gains
FIXED_TIME_GAINS = {
    "K11": ("1/s", "virtual-control gain of the L1^(1/2) term (eq. 14)"),
    "K12": ("1/s", "virtual-control gain of the L1^2 term (eq. 14)"),
    "K21": ("N.m", "gain of the smoothed sign term (eq. 22)"),
    "K22": ("N.m.s3/rad3", "gain of the cubic term (eq. 22)"),
    "vartheta1": ("rad2", "f1^2 smoothing threshold (Remark 2)"),
    "vartheta2": ("rad2/s2", "f2^2 smoothing threshold (Remark 3)"),
    "mu": ("1/s", "virtual-control damping mu (eq. 14)"),
    "Gamma": ("1/s", "adaptation rate of the dynamics network, Gamma I (eq. 32)"),
    "Gamma_tau": ("1/s", "adaptation rate of the deadzone network, Gamma_tau I (eq. 33)"),
    "sigma": ("1", "leakage of the dynamics network (eq. 32)"),
    "sigma_tau": ("1", "leakage of the deadzone network (eq. 33)"),
    "xi": ("1", "Gaussian width of Z(S) (eq. 10)"),
    "xi_tau": ("1", "Gaussian width of Z(S_tau) (eq. 10)"),
    "k_b": ("rad", "barrier bound on |theta - theta_ref| (eq. 15)"),
}

# the diagnostic outputs, per joint: (output name, unit, description, law field, joint index);
# the fields in the order of FixedTimeController.DIAGNOSTIC_FIELDS (the slave checks it)
FIXED_TIME_DIAGNOSTICS = tuple(
    (f"{name}_{joint}", unit, f"{text}, joint {joint}", field, joint - 1)
    for name, field, unit, text in (
        ("f1", "f1", "rad", "tracking error f1 = theta - theta_ref (eq. 12)"),
        ("f2", "f2", "rad/s", "velocity error f2 = dtheta - lambda1 (eq. 13)"),
        ("lambda1", "lambda1", "rad/s", "virtual control lambda1 (eq. 14)"),
        ("dlambda1", "dlambda1", "rad/s2", "time derivative of lambda1 along the trajectory"),
        ("barrier", "barrier_L1", "1", "barrier Lyapunov value L1 (eq. 15)"),
        ("nn_dynamics", "nn_dynamics", "N.m", "output psi^T Z(S) of the dynamics network"),
        ("nn_deadzone", "nn_deadzone", "N.m", "output psi_tau^T Z(S_tau) of the deadzone network"),
        ("weight_norm", "weight_norm", "1", "norm of the dynamics network's weights"),
        ("weight_tau_norm", "weight_tau_norm", "1", "norm of the deadzone network's weights"),
    )
    for joint in (1, 2)
)

BARRIER_STATUS_ROW = ("barrier_status", "output", "1",
                      "0: |f1| < k_b on both joints; 1: barrier violated (barrier_guard = 1: at the last sample; "
                      "barrier_guard = 0: the controller has stopped for good, torque 0)", 0, "Integer")

# how the law is sampled (ftlm_controller.sampled.SampledData): field -> (unit, description)
SAMPLED_DATA = {
    "discretisation": ("1", "0 = explicit (the law as written at the sample), 1 = implicit (the f2 terms of "
                            "eq. 22 at the one-sample prediction of f2 through the nominal hub model)"),
    "computation_delay": ("1", "1 = the torque is computed at t_k from the inputs at t_k (state predicted to "
                               "t_k+1 with the nominal hub model) and output from t_k+1 on, 0 before the first "
                               "step; 0 = output at t_k from the inputs at t_k (direct feedthrough)"),
    "nominal_inertia": ("kg.m2", "hub inertia of the nominal hub model"),
    "nominal_damping": ("N.m.s/rad", "viscous damping of the nominal hub model"),
    "nominal_deadzone_right": ("N.m", "right deadzone break point of the nominal hub model"),
    "nominal_deadzone_left": ("N.m", "left deadzone break point of the nominal hub model"),
    "nominal_deadzone_slope": ("1", "deadzone slope of the nominal hub model"),
}


def sampled_data_rows() -> tuple:
    """One parameter per field of SampledData; defaults: implicit with the delay compensated."""
    rows = []
    for field in dataclasses.fields(SampledData):
        if field.name == "computation_delay":
            unit, text = SAMPLED_DATA[field.name]
            rows.append((field.name, "parameter", unit, text, field.default, "Integer"))
            continue
        base, joint = field.name.rsplit("_", 1)
        unit, text = SAMPLED_DATA[base]
        if base == "discretisation":
            rows.append((field.name, "parameter", unit, f"joint {joint}: {text}", field.default, "Integer"))
        else:
            rows.append((field.name, "parameter", unit,
                         f"{text}, joint {joint} (used by discretisation 1 and computation_delay 1)",
                         field.default, "Real"))
    return tuple(rows)


SAMPLED_DATA_NAMES = tuple(field.name for field in dataclasses.fields(SampledData))

# composition parameters of ftlm_controller.variants (not gains of the law itself)
VARIANT_ROWS = (
    ("variant", "parameter", "1",
     "0 = the paper's law as written (hub angles); 1 = the same law on the composite output "
     "theta + beta alpha (ftlm_controller.variants)", AS_WRITTEN, "Integer"),
    *((f"beta_{j}", "parameter", "1",
       f"variant 1: deflection weight in the tracked output theta + beta alpha, joint {j}", 0.0, "Real")
      for j in (1, 2)),
    *((f"gamma_{j}", "parameter", "1",
       f"variant 1: extra deflection-rate weight in the fed rate, joint {j}", 0.0, "Real")
      for j in (1, 2)),
)


def fixed_time_gain_rows() -> tuple:
    """One parameter per field of FixedTimeGains, default the Section 4.1 value."""
    rows = []
    for field in dataclasses.fields(FixedTimeGains):
        if field.name == "barrier_guard":
            rows.append((field.name, "parameter", "1",
                         "barrier guard: 0 = stop with an error, 1 = continue with a saturated barrier",
                         field.default, "Integer"))
            continue
        base, joint = field.name.rsplit("_", 1)
        unit, text = FIXED_TIME_GAINS[base]
        rows.append((field.name, "parameter", unit, f"{text}, joint {joint} (default: paper Section 4.1)",
                     field.default, "Real"))
    return tuple(rows)


def fixed_time_rows() -> tuple:
    """The FixedTimeController interface, in value-reference order."""
    return (*INPUT_ROWS, *FIXED_TIME_TORQUE_ROWS,
            *((name, "output", unit, text, 0.0, "Real") for name, unit, text, _, _ in FIXED_TIME_DIAGNOSTICS),
            BARRIER_STATUS_ROW, *fixed_time_gain_rows(), *VARIANT_ROWS, *sampled_data_rows())


# ---------------------------------------------------------------- PSF baseline
PSF_GAINS = {"K1": ("N.m/rad", "position gain"), "K2": ("N.m.s/rad", "velocity gain")}


VARIANT_NAMES = tuple(row[0] for row in VARIANT_ROWS)

# the same composition for PSF (ftlm_controller.variants.make_psf): the same names as the
# fixed-time controller's, so one parameter set gives both controllers the same feedback
PSF_VARIANT_ROWS = (
    ("variant", "parameter", "1",
     "0 = eq. 73 as written (hub angles); 1 = eq. 73 on the composite output theta + beta alpha "
     "(ftlm_controller.variants.make_psf)", AS_WRITTEN, "Integer"),
    *VARIANT_ROWS[1:],
)


def psf_rows() -> tuple:
    """The PSFController interface, in value-reference order."""
    rows = [*INPUT_ROWS, *TORQUE_ROWS,
            ("f1_1", "output", "rad", "tracking error theta1 - theta1_ref (variant 1: y1 - theta1_ref)", 0.0, "Real"),
            ("f1_2", "output", "rad", "tracking error theta2 - theta2_ref (variant 1: y2 - theta2_ref)", 0.0, "Real")]
    for field in dataclasses.fields(PSFGains):
        base, joint = field.name.rsplit("_", 1)
        unit, text = PSF_GAINS[base]
        rows.append((field.name, "parameter", unit, f"{text}, joint {joint} (eq. 73; default paper Section 4.1)",
                     field.default, "Real"))
    return (*rows, *PSF_VARIANT_ROWS)


# ---------------------------------------------------------------- slave helpers
def input_slots(slave):
    """Value references of (theta, dtheta, theta_d, dtheta_d, ddtheta_d) pairs."""
    pairs = (("theta1", "theta2"), ("dtheta1", "dtheta2"), ("theta1_ref", "theta2_ref"),
             ("dtheta1_ref", "dtheta2_ref"), ("ddtheta1_ref", "ddtheta2_ref"))
    return tuple((slave.index[a], slave.index[b]) for a, b in pairs)


def read_inputs(values, slots):
    """The five (joint 1, joint 2) tuples the control laws take."""
    return tuple((values[a], values[b]) for a, b in slots)
