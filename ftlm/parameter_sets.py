"""The paper's parameter sets as data (names are ``component.variable``).

Values from /work/shared/notes/controller-notes.md, "Parameter sets":

* ``paper-simulation``: paper Section 4.1.
* ``paper-experiment``: paper Section 5.2.  Section 5.2 does not restate the
  RBF widths xi, xi_tau nor the deadzone b_r, b_l; they are taken from
  Section 4.1 (assumption, documented in docs/ssp.md).

Each set holds the gains of BOTH controllers (fixed-time and PSF) plus the
plant deadzone.  The writer keeps, per SSP, only the names that the FMU of the
component declares as parameters, and fails on a name no FMU declares.
Gamma and Gamma_tau are diagonal gains (Gamma_i I): one scalar per joint.

Our sets (docs/reproduction.md), beside the paper's:

* ``virtual-rig``: ``paper-experiment`` (Section 5.2 gains, law as written)
  with the rig's realism switched on in the plant: encoder quantisation
  (1024 lines, quadrature, through gears 100/50), strain-gauge noise (our
  choice: 0.05 deg std, seed 1), the vendor's velocity filters (2 pi 40 and
  2 pi 2 rad/s, zeta 0.9), torque saturation at the vendor limits
  (8.39 / 1.044 N m). Deadzone: the paper's b = +-1 cannot be N m at joint 2
  (the 1.044 N m limit would leave 4 % of the range); we read it as a command
  unit normalised to joint 1, so b = +-1 N m at joint 1 and the same share of
  the range, +-0.1244 N m, at joint 2 (our choice, documented in
  docs/reproduction.md).
* ``tuned-simulation``: ``paper-simulation`` with the fixed-time controller
  switched to variant 1 (composite output, ftlm_controller.variants) and
  retuned controller gains; plant and PSF as in ``paper-simulation``.
* ``tuned-virtual-rig``: ``virtual-rig`` with the fixed-time controller
  switched to variant 1 and its gains retuned on the rig scenario itself
  (controller parameters only); plant and PSF as in ``virtual-rig``.

Input shaping and the decoupled plant (docs/reproduction.md):

* ``shaped``, ``virtual-rig-shaped``: ``paper-simulation`` / ``virtual-rig`` with the
  reference passed through an input shaper matched to the plant's clamped-hub modes (ZVD on
  the first, ZV on the second, both joints; :func:`matching_shaper`). The law as written and
  PSF keep the paper's gains.
* ``shaped-psf-loop``, ``virtual-rig-shaped-psf-loop``, ``paper-decoupled-shaped-psf-loop``: the
  same with the shaper designed for PSF's own closed loop (:func:`psf_loop_shaper`), so that each
  controller can be scored on the shaper of its own loop.
* ``paper-decoupled``: ``paper-simulation`` on a decoupled, light, stiff link 2 (the plant the
  paper's simulated numbers imply); ``paper-decoupled-shaped``: the same with its own matched
  shaper.

Sets that survive Jacobi coupling (docs/ssp.md, "Which set FTLM.ssp binds"):

* ``robust-simulation``: variant 1 tuned (on other references, ftlm/studies/robust_tuning.py) to
  survive the one-step delay of Jacobi coupling at 1 and 2 ms;
* ``robust-shaped``: the same law retuned on other, input-shaped references (the shaper of
  ``shaped``) to survive it AND meet ftlm compare's paper-simulation targets; FTLM.ssp's
  default. Every set names the reference's shaper parameters (``_UNSHAPED``: no shaper), so
  selecting an unshaped set on FTLM.ssp switches the default's shaper off.

The tuned sets' ``variant``, ``beta_i`` and ``gamma_i`` are also PSFController parameters: on
``FTLM_PSF.ssp`` a tuned set gives PSF (the paper's gains) with the same deflection feedback.
"""

from __future__ import annotations

from ftlm_controller.sampled import SampledData

__all__ = ["PARAMETER_SETS", "SSP_PARAMETER_SETS", "SAMPLING_OF_SET", "PAPER_SIMULATION", "PAPER_EXPERIMENT", "DESCRIPTIONS", "plant_parameters",
           "matching_shaper"]


def _pair(name: str, v1: float, v2: float, component: str = "controller") -> dict[str, float]:
    return {f"{component}.{name}_1": float(v1), f"{component}.{name}_2": float(v2)}


def _set(**pairs) -> dict[str, float]:
    values: dict[str, float] = {}
    for name, (v1, v2) in pairs.items():
        values.update(_pair(name, v1, v2))
    return values


_DEADZONE = {"plant.b_r1": 1.0, "plant.b_r2": 1.0, "plant.b_l1": -1.0, "plant.b_l2": -1.0}
# The law as written (ftlm_controller.variants, variant 0), stated explicitly: a selected set
# replaces the bound one name by name (docs/ssp.md), so every set must name what the default
# binding (the FMUs' start values: the sampled law, a shaped reference) or another set names.
_AS_WRITTEN = {"controller.variant": 0, "controller.beta_1": 0.0, "controller.beta_2": 0.0,
               "controller.gamma_1": 0.0, "controller.gamma_2": 0.0}



def _unshaped_reference() -> dict[str, float]:
    """The reference's shaper parameters with both shapers off (the plain command), stated
    explicitly for the same reason as ``_AS_WRITTEN``: the FMUs' default reference is shaped
    (ZVD x ZV, ftlm_controller.reference.ReferenceParams), and a selected unshaped set must switch
    that off, not inherit it. The modes and the EI tolerance stay at their defaults."""
    import dataclasses

    from ftlm_controller.reference import UNSHAPED, ReferenceParams

    return {f"reference.{f.name}": UNSHAPED.get(f.name, f.default) for f in dataclasses.fields(ReferenceParams)
            if f.name.startswith(("mode1_", "mode2_", "ei_tolerance"))}


_UNSHAPED = _unshaped_reference()

PAPER_SIMULATION: dict[str, float] = {
    **_set(
        K11=(40, 30), K12=(10, 15), K21=(1, 0.1), K22=(0.001, 0.01),
        vartheta1=(0.01, 0.001), vartheta2=(10, 10), mu=(0.1, 0.1),
        Gamma=(100, 100), Gamma_tau=(100, 100), sigma=(0.8, 0.5), sigma_tau=(1, 0.8),
        xi=(4, 4), xi_tau=(2, 2), k_b=(0.6, 0.4),
        # PSF baseline (eq. 73)
        K1=(50, 100), K2=(0.8, 0.5),
    ),
    **_AS_WRITTEN,
    **_UNSHAPED,
    **_DEADZONE,
}

PAPER_EXPERIMENT: dict[str, float] = {
    **_set(
        K11=(20, 60), K12=(10, 15), K21=(1, 0.1), K22=(0.001, 0.001),
        vartheta1=(0.003, 0.001), vartheta2=(2, 10), mu=(1, 1),
        Gamma=(5, 10), Gamma_tau=(50, 50), sigma=(0.1, 1), sigma_tau=(1, 0.001),
        xi=(4, 4), xi_tau=(2, 2),  # not restated in Section 5.2: Section 4.1 values
        k_b=(0.5, 0.4),
        K1=(80, 160), K2=(1, 2),
    ),
    **_AS_WRITTEN,
    **_UNSHAPED,
    **_DEADZONE,  # not restated in Section 5.2: Section 4.1 values
}

_RIG_TAU_MAX = (8.3895, 1.044)   # vendor: Ktg * current limit (ftlm_plant.parameters)
_RIG_REALISM: dict[str, float] = {
    "plant.encoder_lines": 1024.0,
    "plant.deflection_noise_std1": 0.05 * 3.141592653589793 / 180.0,
    "plant.deflection_noise_std2": 0.05 * 3.141592653589793 / 180.0,
    "plant.noise_seed": 1.0,
    "plant.encoder_velocity_cutoff": 2.0 * 3.141592653589793 * 40.0,
    "plant.deflection_velocity_cutoff": 2.0 * 3.141592653589793 * 2.0,
    "plant.velocity_filter_damping": 0.9,
    "plant.saturation_enabled": 1.0,
    "plant.tau_max1": _RIG_TAU_MAX[0],
    "plant.tau_max2": _RIG_TAU_MAX[1],
    "plant.b_r1": 1.0, "plant.b_l1": -1.0,
    "plant.b_r2": round(_RIG_TAU_MAX[1] / _RIG_TAU_MAX[0], 4),
    "plant.b_l2": -round(_RIG_TAU_MAX[1] / _RIG_TAU_MAX[0], 4),
}
VIRTUAL_RIG: dict[str, float] = {**PAPER_EXPERIMENT, **_RIG_REALISM}

# Variant 1 (composite output) and the retuned fixed-time gains: found by a
# random search on the 20 s paper-simulation run (docs/reproduction.md).
_TUNED_FIXED_TIME: dict[str, float] = {
    "controller.variant": 1,
    **_pair("beta", -1.4972, -0.3211),
    **_pair("gamma", 2.2276, 0.1919),
    **_set(K11=(40 * 0.15933, 30 * 0.15933), K21=(1 * 1.10729, 0.1 * 1.10729),
           Gamma=(100 * 0.28147, 100 * 0.28147), Gamma_tau=(100 * 0.28147, 100 * 0.28147),
           sigma=(0.8 * 1.08985, 0.5 * 1.08985), sigma_tau=(1 * 1.08985, 0.8 * 1.08985)),
}
TUNED_SIMULATION: dict[str, float] = {**PAPER_SIMULATION, **_TUNED_FIXED_TIME}

# Variant 1 retuned on the virtual rig itself (controller parameters only; the
# plant is `virtual-rig`, PSF keeps the paper's Section 5.2 gains K1 = [80, 160],
# K2 = [1, 2]): a (1+1) evolution strategy in log space on 10 s in-process
# runs of the rig, scoring max(ss tracking ratio / 0.4, ss vibration ratio / 0.7)
# per joint with the hub error kept inside k_b, validated on the 20 s run and
# on other noise seeds, noise levels, deadzone readings and Coulomb friction
# (docs/reproduction.md, "virtual rig"). Values rounded to 4 significant digits.
# k_b, vartheta1/2 and the RBF widths stay the paper's.
_TUNED_RIG_FIXED_TIME: dict[str, float] = {
    "controller.variant": 1,
    **_pair("beta", -0.7395, -0.4652),
    **_pair("gamma", 1.344, 0.3336),
    **_set(K11=(2.217, 3.747), K12=(5.002, 96.71), K21=(2.356, 0.1434), K22=(3.807e-05, 0.004391),
           Gamma=(15.76, 2.258), Gamma_tau=(82.92, 53.05), sigma=(6.247, 1.465),
           sigma_tau=(0.4972, 0.1041), mu=(5.817, 0.3229)),
}
TUNED_VIRTUAL_RIG: dict[str, float] = {**VIRTUAL_RIG, **_TUNED_RIG_FIXED_TIME}

# --- the shaped references and the paper's decoupled simulation plant ---------------

def plant_parameters(values: dict):
    """The PlantParameters of a set (its ``plant.*`` values over the defaults)."""
    from ftlm_plant.parameters import parameters_from_dict

    plant = {k.split(".", 1)[1]: v for k, v in values.items() if k.startswith("plant.")}
    if "saturation_enabled" in plant:
        plant["saturation_enabled"] = bool(plant["saturation_enabled"])
    return parameters_from_dict(plant)


def matching_shaper(values: dict, scale: float = 1.0) -> dict[str, float]:
    """``reference.*`` values of the shaper matched to a set's plant: ZVD on the first and ZV on the
    second clamped-hub mode (ftlm_plant.clamped_hub_modes), the same on both joints. ``scale``
    multiplies the assumed natural frequencies (the sensitivity study: a shaper designed for
    modes off by scale - 1)."""
    from ftlm_controller.reference import ZV, ZVD, shaper_parameters
    from ftlm_plant.dynamics import clamped_hub_modes

    modes = [(omega * scale, zeta) for omega, zeta in clamped_hub_modes(plant_parameters(values))]
    return {f"reference.{k}": v for k, v in shaper_parameters(modes, (ZVD, ZV)).items()}


def psf_loop_shaper(values: dict) -> dict[str, float]:
    """``reference.*`` values of the shaper designed for the closed loop of a set's PSF (its
    K1, K2 on its plant): ZVD on the first and ZV on the second lightly damped mode of that loop
    linearised at rest (ftlm_analysis.loop_modes.linearised_psf_modes), both joints. PSF holds the
    hubs loosely, so its links do not ring at the clamped-hub modes :func:`matching_shaper` uses
    (paper-simulation: 7.28 rad/s, zeta 0.097 and 18.45 rad/s, zeta 0.28, against 8.29 / 0.026
    and 18.55 / 0.26)."""
    from ftlm_analysis.loop_modes import linearised_psf_modes
    from ftlm_controller.reference import ZV, ZVD, shaper_parameters

    modes = linearised_psf_modes(plant_parameters(values), (values["controller.K1_1"], values["controller.K1_2"]),
                                 (values["controller.K2_1"], values["controller.K2_2"]))
    return {f"reference.{k}": v for k, v in shaper_parameters(modes[:2], (ZVD, ZV)).items()}


# The paper's law as written and PSF, the paper's gains, on one reference shaped for the plant's
# clamped-hub modes (the fixed-time law's loop: it holds the hubs to the reference), and on one
# shaped for PSF's own closed loop (``*-psf-loop``): each controller gets the shaper of its loop.
SHAPED: dict[str, float] = {**PAPER_SIMULATION, **matching_shaper(PAPER_SIMULATION)}
SHAPED_PSF_LOOP: dict[str, float] = {**PAPER_SIMULATION, **psf_loop_shaper(PAPER_SIMULATION)}
VIRTUAL_RIG_SHAPED: dict[str, float] = {**VIRTUAL_RIG, **matching_shaper(VIRTUAL_RIG)}
VIRTUAL_RIG_SHAPED_PSF_LOOP: dict[str, float] = {**VIRTUAL_RIG, **psf_loop_shaper(VIRTUAL_RIG)}

# The paper's own simulation plant, as its numbers imply (docs/reproduction.md): link 2 decoupled
# from link 1 (h = L1 (m_link2 lc2 + m_payload L2) = 0: lc2 = 0, link 2 balanced about its joint,
# no payload), light (J_link2 = 0.0064 kg m^2: the vendor's "inertia seen beyond spring 2") and
# stiff (Ks2 = 6.9 N m/rad: the vendor's nominal E w t^3 / (4 L) for link 2). Masses, link 1 and
# everything else as in paper-simulation.
_DECOUPLED_LINK2: dict[str, float] = {"plant.lc2": 0.0, "plant.J_link2": 0.0064, "plant.Ks2": 6.9}
PAPER_DECOUPLED: dict[str, float] = {**PAPER_SIMULATION, **_DECOUPLED_LINK2}
PAPER_DECOUPLED_SHAPED: dict[str, float] = {**PAPER_DECOUPLED, **matching_shaper(PAPER_DECOUPLED)}
PAPER_DECOUPLED_SHAPED_PSF_LOOP: dict[str, float] = {**PAPER_DECOUPLED, **psf_loop_shaper(PAPER_DECOUPLED)}

# Variant 1 tuned to survive a one-step torque delay (Jacobi coupling: libcosim, fmpy's
# simulate_ssp) at h = 1 and 2 ms, on references the scoring never uses: the search of
# ftlm/studies/robust_tuning.py (seed 1, 250 random draws + 400 ES steps, J = 1.001 on the tuning
# references), from the paper's Section 4.1 gains; values rounded to 4 significant digits.
# k_b and the RBF widths stay the paper's; plant and PSF as in paper-simulation. With
# gamma != 0 the fed rate is not the derivative of the fed output: the law plus
# deflection-rate feedback (docs/ssp.md, "Which set FTLM.ssp binds").
_ROBUST_FIXED_TIME: dict[str, float] = {
    "controller.variant": 1,
    **_pair("beta", -0.9151, -0.1695),
    **_pair("gamma", 0.869, 0.7081),
    **_set(K11=(27.03, 20.27), K12=(20.89, 31.34), K21=(0.1027, 0.01027), K22=(3.576e-4, 3.576e-3),
           vartheta1=(0.03174, 0.003174), vartheta2=(1.743, 1.743), mu=(0.08822, 0.08822),
           Gamma=(8.511, 8.511), Gamma_tau=(8.511, 8.511), sigma=(2.23, 1.393), sigma_tau=(2.787, 2.23)),
}
ROBUST_SIMULATION: dict[str, float] = {**PAPER_SIMULATION, **_ROBUST_FIXED_TIME}

# The law on the composite output on the shaped reference (the shaper of
# `shaped`, matched to the plant), tuned to survive Jacobi coupling at 1 and 2 ms AND meet ftlm
# compare's current paper-simulation targets against PSF on the same shaped reference: the
# search `python -m ftlm.studies.robust_tuning search --for robust-shaped` (seed 1, 150 ES steps, 859 runs,
# 499 s; J = 0.7613 on the shaped tuning references, every target held on each of them), from
# robust-simulation's values, on the shaped tuning references only (never the paper's); values
# rounded to 4 significant digits (J unchanged). Scored once afterwards on the paper's shaped
# reference (`score --set robust-shaped`): every target holds under both couplings at 1 and 2 ms. k_b and the RBF widths stay the paper's; plant and PSF
# as in paper-simulation.
_ROBUST_SHAPED_FIXED_TIME: dict[str, float] = {
    "controller.variant": 1,
    **_pair("beta", -0.5827, 0.3439),
    **_pair("gamma", 0.6217, 0.4899),
    **_set(K11=(21.63, 16.22), K12=(21.27, 31.9), K21=(0.1328, 0.01328), K22=(1.929e-4, 1.929e-3),
           vartheta1=(0.01617, 0.001617), vartheta2=(1.349, 1.349), mu=(0.04474, 0.04474),
           Gamma=(5.136, 5.136), Gamma_tau=(5.136, 5.136), sigma=(1.914, 1.195), sigma_tau=(2.392, 1.914)),
}
ROBUST_SHAPED: dict[str, float] = {**PAPER_SIMULATION, **_ROBUST_SHAPED_FIXED_TIME, **matching_shaper(PAPER_SIMULATION)}

PARAMETER_SETS: dict[str, dict[str, float]] = {
    "paper-simulation": PAPER_SIMULATION,
    "paper-experiment": PAPER_EXPERIMENT,
    "virtual-rig": VIRTUAL_RIG,
    "tuned-simulation": TUNED_SIMULATION,
    "tuned-virtual-rig": TUNED_VIRTUAL_RIG,
    "shaped": SHAPED,
    "virtual-rig-shaped": VIRTUAL_RIG_SHAPED,
    "paper-decoupled": PAPER_DECOUPLED,
    "paper-decoupled-shaped": PAPER_DECOUPLED_SHAPED,
    "shaped-psf-loop": SHAPED_PSF_LOOP,
    "virtual-rig-shaped-psf-loop": VIRTUAL_RIG_SHAPED_PSF_LOOP,
    "paper-decoupled-shaped-psf-loop": PAPER_DECOUPLED_SHAPED_PSF_LOOP,
    "robust-simulation": ROBUST_SIMULATION,
    "robust-shaped": ROBUST_SHAPED,
}

# How each set samples the fixed-time law (ftlm_controller.sampled; the controller FMUs' start
# values are implicit with the computation delay compensated). Decided per set:
# * paper-simulation, paper-experiment, virtual-rig, shaped, virtual-rig-shaped, paper-decoupled,
#   paper-decoupled-shaped: they state the paper's law, which is the law as written evaluated at
#   the sample (explicit, torque from the inputs of the same instant);
# * tuned-simulation, tuned-virtual-rig, robust-simulation, robust-shaped: their gains were tuned
#   with that same explicit, direct-feedthrough law (ftlm/robust_tuning.py), so they keep it.
# So every set selects explicit + no delay, named in full for the reason of _AS_WRITTEN. The
# names go into the SSPs' .ssv files (SSP_PARAMETER_SETS) and not into PARAMETER_SETS, whose
# in-process readers (ftlm/rig_study.py's make_controllers passes every controller name it does
# not know to FixedTimeGains) build the law without a sampling, which is the same law as written.
_SAMPLED_AS_WRITTEN = {f"controller.{name}": value for name, value in SampledData.as_written().as_dict().items()}
SAMPLING_OF_SET = {name: _SAMPLED_AS_WRITTEN for name in PARAMETER_SETS}
SSP_PARAMETER_SETS: dict[str, dict[str, float]] = {
    name: {**values, **SAMPLING_OF_SET[name]} for name, values in PARAMETER_SETS.items()}

# tuned set -> the paper's set it was tuned from (its plant, its PSF gains; the controller differs)
TUNED_FROM = {"tuned-simulation": "paper-simulation", "tuned-virtual-rig": "virtual-rig"}

DESCRIPTIONS = {
    "paper-simulation": "Paper Section 4.1 (simulation study)",
    "paper-experiment": "Paper Section 5.2 (experiment); xi, xi_tau and deadzone from Section 4.1",
    "virtual-rig": "paper-experiment gains on the plant with the rig's sensors, filters and torque limits",
    "tuned-simulation": "paper-simulation with the fixed-time law on a composite output, retuned (ours)",
    "tuned-virtual-rig": "virtual-rig with the fixed-time law on a composite output, retuned on the rig (ours)",
    "shaped": "paper-simulation with the reference input-shaped for the plant's clamped-hub modes (ZVD + ZV)",
    "virtual-rig-shaped": "virtual-rig with the reference input-shaped for the plant's clamped-hub modes (ZVD + ZV)",
    "paper-decoupled": "paper-simulation on a decoupled, light, stiff link 2 (h = 0, J2 = 0.0064, Ks2 = 6.9)",
    "paper-decoupled-shaped": "paper-decoupled with the reference input-shaped for its clamped-hub modes",
    "shaped-psf-loop": "paper-simulation with the reference input-shaped for PSF's own closed loop (linearised; ZVD + ZV)",
    "virtual-rig-shaped-psf-loop": "virtual-rig with the reference input-shaped for PSF's own closed loop "
                                   "(linearised; ZVD + ZV)",
    "paper-decoupled-shaped-psf-loop": "paper-decoupled with the reference input-shaped for PSF's own closed loop "
                                       "(linearised; ZVD + ZV)",
    "robust-simulation": "paper-simulation with the fixed-time law on a composite output, tuned on other references "
                         "to survive a one-step delay (Jacobi coupling) at 1 and 2 ms (ours)",
    "robust-shaped": "robust-simulation's law on the input-shaped reference (the shaper of shaped), retuned on other "
                     "shaped references to survive Jacobi coupling at 1 and 2 ms and meet the targets (ours)",
}
