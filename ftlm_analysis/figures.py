"""Figures in the layout of the paper's Figs. 3-6: both controllers on the same axes."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ftlm_io.atomic import replacing

from .metrics import DEG

# file name, title, y label, what to plot per run: run -> (2, n) array in plotted units
FIGURES = (
    ("fig3_tracking.png", "Trajectory tracking", "angle [deg]", "tracking"),
    ("fig4_vibration.png", "Elastic vibration", "deflection alpha [deg]", "alpha"),
    ("fig5_tracking_error.png", "Tracking error", "theta - theta_ref [deg]\n(symlog: linear within +-1)", "error"),
    ("fig6_control_input.png", "Control input", "commanded torque tau [N m]", "tau"),
)
# colours told apart at a glance (and in greyscale by line style): the two PSF runs blue / green
STYLE = {"fixed_time": dict(color="tab:red", label="fixed-time + deflection feedback"),
         "fixed_time_as_written": dict(color="tab:orange", label="fixed-time (as written)"),
         "psf": dict(color="tab:blue", label="PSF"),
         "psf_feedback": dict(color="tab:green", label="PSF + deflection feedback", linestyle="--"),
         "fixed_time_as_written_shaped": dict(color="tab:brown", label="fixed-time (as written), shaped",
                                              linestyle="-."),
         "psf_shaped": dict(color="tab:purple", label="PSF, shaped", linestyle=":"),
         "psf_clamped_hub_shaper": dict(color="tab:olive", label="PSF, clamped-hub shaper", linestyle="--"),
         "psf_shaped_clamped_hub": dict(color="tab:olive", label="PSF, clamped-hub shaper", linestyle="--"),
         "fixed_time_as_written_psf_loop_shaper": dict(color="tab:brown", label="fixed-time (as written), "
                                                       "PSF-loop shaper", linestyle="-."),
         "fixed_time_default": dict(color="tab:red", label="fixed-time, the FMUs' start values (sampled)"),
         "psf_own_loop_shaper": dict(color="tab:purple", label="PSF, shaper for its own loop", linestyle=":")}


def _series(run: dict, what: str) -> np.ndarray:
    if what == "tracking":
        return run["theta"] * DEG
    if what == "alpha":
        return run["alpha"] * DEG
    if what == "error":
        return (run["theta"] - run["theta_ref"]) * DEG
    return run["tau"]


def write_figures(runs: dict[str, dict], out_dir: Path, title_suffix: str = "",
                  labels: dict[str, str] | None = None, k_b: dict | None = None,
                  deadzone: dict | None = None, sets: dict | None = None) -> list[Path]:
    """One PNG per figure, a panel per joint/link; returns the paths. ``labels``: legend text
    per run name (default: STYLE's); a run name without a STYLE gets matplotlib's next colour.
    ``k_b``: run -> [k_b_1, k_b_2] [rad], drawn as the +-k_b barrier in the error figure;
    ``deadzone``: run -> [(b_l1, b_r1), (b_l2, b_r2)] [N m], shaded in the input figure;
    ``sets``: run -> parameter set, named in the title. The legend sits below the axes, off
    the data."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    named = sorted(set(sets.values())) if sets else []
    paths = []
    for filename, title, ylabel, what in FIGURES:
        fig, axes = plt.subplots(2, 1, figsize=(10, 7.5), sharex=True)
        for joint, ax in enumerate(axes):
            if what == "tracking":
                first = next(iter(runs.values()))
                ax.plot(first["time"], first["theta_ref"][joint] * DEG, "k--", lw=1.0, label="reference")
            for name, run in runs.items():
                style = {**STYLE.get(name, {"label": name}), **({"label": labels[name]} if labels and name in labels else {})}
                ax.plot(run["time"], _series(run, what)[joint], lw=0.9, **style)
            if what == "error" and k_b:
                for bound in sorted({round(v[joint], 12) for v in k_b.values()}):
                    for sign in (1, -1):
                        ax.axhline(sign * bound * DEG, color="k", lw=1.2, ls=":",
                                   label=f"barrier +-k_b = {bound:g} rad" if sign == 1 else None)
                # symmetric-log axis: linear within +-1 deg, so both the errors (a few deg) and the
                # barrier (tens of deg) are visible on one panel
                ax.set_yscale("symlog", linthresh=1.0)
            if what == "tau" and deadzone:
                for lower, upper in sorted({tuple(v[joint]) for v in deadzone.values()}):
                    if upper > lower:
                        ax.axhspan(lower, upper, color="0.85", zorder=0,
                                   label=f"deadzone [{lower:g}, {upper:g}] N m")
            ax.set_ylabel(f"{'link' if what == 'alpha' else 'joint'} {joint + 1}\n{ylabel}")
            ax.grid(True, alpha=0.3)
        handles, texts = axes[0].get_legend_handles_labels()
        more = [(h, t) for h, t in zip(*axes[1].get_legend_handles_labels()) if t not in texts]
        handles += [h for h, _ in more]
        texts += [t for _, t in more]
        axes[-1].set_xlabel("time [s]")
        fig.suptitle(title + title_suffix + (f"\nparameter sets: {', '.join(named)}" if named else ""),
                     fontsize=11)
        # one entry a line: the run labels are long, two columns ran off the figure's edges
        fig.legend(handles, texts, loc="lower center", ncol=1, fontsize=8, frameon=False)
        fig.tight_layout(rect=(0, 0.03 + 0.024 * len(texts), 1, 1))
        path = Path(out_dir) / filename
        with replacing(path) as temporary:
            fig.savefig(temporary, dpi=110, bbox_inches="tight")   # nothing cut at the edges
        plt.close(fig)
        paths.append(path)
    return paths
