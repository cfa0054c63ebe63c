"""The sampled-data fixed-time law against PSF: the tables of docs/controller.md, "Sampled data".

Usage:  .venv/bin/python bench/sampled_law.py [--table main|nominal|ablation|all] [--stop S]

``main``: FT (implicit + delay, the default; implicit without delay; as written) and PSF, plain and
shaped reference (the ``shaped`` parameter set's), h = 1, 2, 4 ms, Gauss-Seidel and Jacobi:
completes, max tracking error, max deflection, peak torque, TV(tau). ``nominal``: the default with
the nominal model's J_n, B_n off by -30 % / +30 %. ``ablation``: which term of the law the torque
chatter comes from (docs/controller.md). Every run is the in-process loop (ftlm_analysis), 20 s.
"""
from __future__ import annotations

import argparse
import sys

from ftlm.parameter_sets import SHAPED
from ftlm_analysis.sampled_study import (DEFAULT_CONTROLLERS, fixed_time, markdown, nominal_model_study, psf,
                                         study)
from ftlm_controller import FixedTimeGains, SampledData
from ftlm_controller.reference import ReferenceParams


def references() -> dict:
    shaped = {k.split(".", 1)[1]: v for k, v in SHAPED.items() if k.startswith("reference.")}
    return {"plain": ReferenceParams.plain(), "shaped": ReferenceParams(**shaped)}


def ablation_controllers() -> dict:
    """Chatter ablation: the default with one term of the law weakened at a time."""
    def ft(**gains):
        return fixed_time(SampledData(), FixedTimeGains.from_dict(gains))

    g = FixedTimeGains()
    return {
        "FT default": fixed_time(SampledData()),
        "vartheta1 x 10 (lambda1's kink band wider)": ft(vartheta1_1=10 * g.vartheta1_1,
                                                         vartheta1_2=10 * g.vartheta1_2),
        "K11 / 10 (lambda1's sign-like term smaller)": ft(K11_1=g.K11_1 / 10, K11_2=g.K11_2 / 10),
        "K21 / 10 (the smooth sign term of eq. 22 smaller)": ft(K21_1=g.K21_1 / 10, K21_2=g.K21_2 / 10),
        "Gamma = 1e-9 (dynamics network frozen at 0)": ft(Gamma_1=1e-9, Gamma_2=1e-9),
        "Gamma = 1": ft(Gamma_1=1.0, Gamma_2=1.0),
        "Gamma_tau = 1e-9 (deadzone network frozen at 0)": ft(Gamma_tau_1=1e-9, Gamma_tau_2=1e-9),
        "PSF": psf(),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--table", choices=("main", "nominal", "ablation", "all"), default="all")
    parser.add_argument("--stop", type=float, default=20.0)
    args = parser.parse_args(argv)
    refs = references()
    progress = lambda row: print(f"  ... {row.controller}, {row.reference}, {row.coupling}, {row.step * 1e3:g} ms",
                                 file=sys.stderr)
    if args.table in ("main", "all"):
        print("## FT vs PSF\n")
        print(markdown(study(refs, controllers=DEFAULT_CONTROLLERS, stop=args.stop, log=progress)))
    if args.table in ("nominal", "all"):
        print("\n## Nominal model off\n")
        print(markdown(nominal_model_study(refs["plain"], stop=args.stop, log=progress)))
    if args.table in ("ablation", "all"):
        print("\n## Chatter ablation\n")
        print(markdown(study({"plain": refs["plain"]}, steps=(1e-3, 2e-3, 4e-3), couplings=("gauss-seidel",),
                             controllers=ablation_controllers(), stop=args.stop, log=progress)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
