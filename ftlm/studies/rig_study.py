"""The virtual-rig studies of docs/reproduction.md, in process (``ftlm_analysis.closed_loop``).

    .venv/bin/python -m ftlm.studies.rig_study ablation [--stop 10] [--set tuned-virtual-rig]
    .venv/bin/python -m ftlm.studies.rig_study robustness [--stop 20]
    .venv/bin/python -m ftlm.studies.rig_study window [--set old|psf] [--network-scale2 0.1]
    .venv/bin/python -m ftlm.studies.rig_study simulation [--stop 20]

``ablation``: PSF (set ``virtual-rig``) and the fixed-time variant (``--set``; ``old`` = the
simulation's retuning on the rig plant, the previous ``tuned-virtual-rig``) with one part
of the rig's realism switched off at a time, both on the same modified plant.
``robustness``: ``tuned-virtual-rig`` against PSF on other noise seeds, noise levels,
deadzone readings and with Coulomb friction; prints the ratios FT / PSF of the tuning targets.
``simulation``: the law as written (set ``paper-simulation``) with one change at a time,
on the paper-simulation plant: why its links ring (the first table of docs/reproduction.md).
``window``: what the fixed-time command does in the steady-state window [8, 10] s of a
10 s rig run: its range, the share of samples outside the deadzone and at the saturation,
the dynamics network's output psi^T Z (``--network-scale2`` multiplies joint 2's Gamma and
Gamma_tau). Steady-state metrics as in ``ftlm compare`` (ftlm_analysis.metrics, true state).
"""
from __future__ import annotations

import argparse
import math

import numpy as np

from ftlm_analysis.closed_loop import simulate
from ftlm_analysis.metrics import run_metrics

PSF_NAMES = ("K1_1", "K1_2", "K2_1", "K2_2")
DEG = math.pi / 180.0
OFF_NOISE = {"plant.deflection_noise_std1": 0.0, "plant.deflection_noise_std2": 0.0}
OFF_FILTERS = {"plant.encoder_velocity_cutoff": 0.0, "plant.deflection_velocity_cutoff": 0.0}
ABLATIONS = (
    ("rig (all on)", {}),
    ("no strain-gauge noise", OFF_NOISE),
    ("no encoder quantisation", {"plant.encoder_lines": 0.0}),
    ("true velocities (no filters)", OFF_FILTERS),
    ("no encoder-velocity filter", {"plant.encoder_velocity_cutoff": 0.0}),
    ("no deflection-rate filter", {"plant.deflection_velocity_cutoff": 0.0}),
    ("no saturation", {"plant.saturation_enabled": 0.0}),
    ("no deadzone", {"plant.b_r1": 0.0, "plant.b_l1": 0.0, "plant.b_r2": 0.0, "plant.b_l2": 0.0}),
    ("deadzone b = 1 N m at both joints", {"plant.b_r2": 1.0, "plant.b_l2": -1.0}),
    ("ideal sensors (noise, quantisation, filters off)",
     {**OFF_NOISE, **OFF_FILTERS, "plant.encoder_lines": 0.0}),
)
ROBUSTNESS = (
    ("rig (noise seed 1)", {}),
    ("noise seed 2", {"plant.noise_seed": 2.0}),
    ("noise seed 3", {"plant.noise_seed": 3.0}),
    ("no strain-gauge noise", OFF_NOISE),
    ("noise 0.08 deg (the upper bound)",
     {"plant.deflection_noise_std1": 0.08 * DEG, "plant.deflection_noise_std2": 0.08 * DEG}),
    ("b2 = 0.0975 N m (equal-current deadzone reading)", {"plant.b_r2": 0.0975, "plant.b_l2": -0.0975}),
    ("Coulomb friction 0.1 / 0.01 N m", {"plant.coulomb_friction1": 0.1, "plant.coulomb_friction2": 0.01}),
)


def parameter_set(name: str) -> dict:
    from .. import parameter_sets as sets

    if name == "old":   # the simulation's retuning on the rig plant (previous tuned-virtual-rig)
        return {**sets.VIRTUAL_RIG, **sets._TUNED_FIXED_TIME}
    return dict(sets.PARAMETER_SETS[name])


def make_plant(values: dict):
    from ftlm_plant import Plant
    from ftlm_plant.parameters import parameters_from_dict

    plant = {k.split(".", 1)[1]: v for k, v in values.items() if k.startswith("plant.")}
    if "saturation_enabled" in plant:
        plant["saturation_enabled"] = bool(plant["saturation_enabled"])
    return Plant(parameters_from_dict(plant))


def make_controllers(values: dict):
    """(fixed-time controller of the set's variant, PSF of the set, k_b)."""
    from ftlm_controller import FixedTimeGains, PSFController, PSFGains
    from ftlm_controller.variants import make_fixed_time

    c = {k.split(".", 1)[1]: v for k, v in values.items() if k.startswith("controller.")}
    psf = PSFController(PSFGains(**{k: c.pop(k) for k in PSF_NAMES}))
    variant = dict(variant=int(c.pop("variant", 0)), beta=(c.pop("beta_1", 0.0), c.pop("beta_2", 0.0)),
                   gamma=(c.pop("gamma_1", 0.0), c.pop("gamma_2", 0.0)))
    gains = FixedTimeGains.from_dict(c)
    return make_fixed_time(gains, **variant), psf, [gains.k_b_1, gains.k_b_2]


def metrics_of(controller, values: dict, k_b, stop: float, step: float = 1e-3) -> dict:
    from ftlm_controller import ReferenceGenerator, ReferenceParams

    # the rig's tuning reference: the plain square wave (the FMUs' default is now shaped)
    out = simulate(controller, make_plant(values), ReferenceGenerator(ReferenceParams.plain()), stop, step)
    pair = lambda f: np.vstack([out[f.format(1)], out[f.format(2)]])
    return run_metrics(out["time"], pair("theta{}"), pair("theta{}_ref"), pair("dtheta{}_ref"),
                       pair("alpha{}"), pair("tau{}"), k_b=k_b)


def compare(ft_set: str, change: dict, stop: float):
    """(FT metrics, PSF metrics), both on the plant of ``virtual-rig`` modified by ``change``."""
    psf_values = {**parameter_set("virtual-rig"), **change}
    ft_values = {**parameter_set(ft_set), **change}
    ft, _, k_b = make_controllers(ft_values)
    _, psf, _ = make_controllers(psf_values)
    return metrics_of(ft, ft_values, k_b, stop), metrics_of(psf, psf_values, k_b, stop)


_NETWORKS_OFF = {f"controller.{g}_{j}": 1e-9 for g in ("Gamma", "Gamma_tau") for j in (1, 2)}
# (row, change of the paper-simulation set, communication step)
SIMULATION_ABLATIONS = (
    ("as written", {}, 1e-3),
    ("both networks off (Gamma = 1e-9)", _NETWORKS_OFF, 1e-3),
    ("K21 (smooth sign) = 1e-6", {"controller.K21_1": 1e-6, "controller.K21_2": 1e-6}, 1e-3),
    ("K12 = 1e-6", {"controller.K12_1": 1e-6, "controller.K12_2": 1e-6}, 1e-3),
    ("K11 = K12 = 1e-6", {f"controller.{g}_{j}": 1e-6 for g in ("K11", "K12") for j in (1, 2)}, 1e-3),
    ("step 0.2 ms instead of 1 ms", {}, 2e-4),
    ("plant without deadzone", {f"plant.{b}{j}": 0.0 for b in ("b_r", "b_l") for j in (1, 2)}, 1e-3),
)


def _simulation_ablation(stop: float) -> int:
    keys = ("tracking_error_steady_state_deg", "vibration_max_deg", "vibration_rms_deg",
            "vibration_steady_state_deg")
    print("| experiment (FT as written, one change) | ss tracking [deg] | vib. max [deg] | vib. RMS [deg] "
          "| ss vib. [deg] |")
    print("|---|---|---|---|---|")
    base = parameter_set("paper-simulation")
    rows = [(name, change, step, 0) for name, change, step in SIMULATION_ABLATIONS]
    rows.append(("PSF (reference)", {}, 1e-3, 1))
    for name, change, step, which in rows:
        values = {**base, **change}
        controllers = make_controllers(values)
        m = metrics_of(controllers[which], values, controllers[2], stop, step)
        print(f"| {name} | " + " | ".join(_pair(m, key, 3 if key.endswith("state_deg") else 2) for key in keys)
              + " |", flush=True)
    return 0


def _pair(m, key, digits=3):
    return f"{m[key][0]:.{digits}f} / {m[key][1]:.{digits}f}"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ftlm.studies.rig_study")
    parser.add_argument("study", choices=("ablation", "robustness", "window", "simulation"))
    parser.add_argument("--network-scale2", type=float, default=1.0)
    parser.add_argument("--stop", type=float, default=None, help="default: 10 s (ablation), 20 s (robustness)")
    parser.add_argument("--set", default="tuned-virtual-rig", help="fixed-time set, or 'old' (ablation)")
    args = parser.parse_args(argv)
    ss_t, ss_v = "tracking_error_steady_state_deg", "vibration_steady_state_deg"
    if args.study == "window":
        return _window(args)
    if args.study == "simulation":
        return _simulation_ablation(args.stop or 20.0)
    if args.study == "ablation":
        stop = args.stop or 10.0
        print(f"| plant change | PSF ss tracking | FT ({args.set}) ss tracking | PSF ss vib. | FT ss vib. |")
        print("|---|---|---|---|---|")
        for name, change in ABLATIONS:
            ft, psf = compare(args.set, change, stop)
            print(f"| {name} | {_pair(psf, ss_t)} | {_pair(ft, ss_t)} | {_pair(psf, ss_v)} | {_pair(ft, ss_v)} |",
                  flush=True)
    else:
        stop = args.stop or 20.0
        print("| plant | ss tracking ratio | ss vibration ratio | holds (<= 0.4, <= 0.7) |")
        print("|---|---|---|---|")
        for name, change in ROBUSTNESS:
            ft, psf = compare(args.set, change, stop)
            tr = [ft[ss_t][j] / psf[ss_t][j] for j in range(2)]
            vb = [ft[ss_v][j] / psf[ss_v][j] for j in range(2)]
            holds = all(t <= 0.4 for t in tr) and all(v <= 0.7 for v in vb)
            print(f"| {name} | {tr[0]:.3f} / {tr[1]:.3f} | {vb[0]:.3f} / {vb[1]:.3f} | {'yes' if holds else 'NO'} |",
                  flush=True)
    return 0


def _window(args) -> int:
    from ftlm_controller import ReferenceGenerator, ReferenceParams

    values = parameter_set("virtual-rig" if args.set == "psf" else args.set)
    for name in ("Gamma_2", "Gamma_tau_2"):
        values[f"controller.{name}"] *= args.network_scale2
    ft, psf, k_b = make_controllers(values)
    if args.set == "psf":   # PSF of virtual-rig: no network (psi^T Z reported as 0)
        ft = psf
    network = []
    compute = ft.compute

    def recording(*a, **k):
        tau = compute(*a, **k)
        network.append(getattr(ft, "nn_dynamics", (0.0, 0.0)))
        return tau

    ft.compute = recording
    out = simulate(ft, make_plant(values), ReferenceGenerator(ReferenceParams.plain()), args.stop or 10.0, 1e-3)
    network = np.array(network, dtype=float)
    window = (out["time"] >= 8.0) & (out["time"] <= 10.0)
    limits = (values["plant.tau_max1"], values["plant.tau_max2"])
    print(f"set {args.set}, joint-2 network gains x {args.network_scale2:g}, window [8, 10] s")
    for j in range(2):
        tau, applied = out[f"tau{j + 1}"][window], out[f"tau{j + 1}_applied"][window]
        print(f"joint {j + 1}: command {tau.min():+.2f} .. {tau.max():+.2f} N m, outside the deadzone "
              f"{100 * np.mean(applied != 0.0):.0f} %, saturated {100 * np.mean(np.abs(tau) >= limits[j]):.0f} %, "
              f"psi^T Z {network[window, j].min():+.2f} .. {network[window, j].max():+.2f} N m")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
