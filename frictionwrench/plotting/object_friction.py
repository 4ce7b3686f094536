"""The figure of the object-friction study (beyond the paper, docs/model.md section 9).

``Psi_max`` and ``Omega_max`` of every configuration relative to the frictionless contact,
against the COM angle of Fig. 2, one colour per friction coefficient ``mu_o`` at the object.
"""

import numpy as np

from .canvas import new_figure, save
from .figures import SCENARIO_NAMES

COLOURS = ("tab:blue", "tab:orange", "tab:red", "tab:purple", "tab:brown")
YLABELS = {"psi_max": r"$\Psi_{max}(\mu_o)\,/\,\Psi_{max}(0)$",
           "omega_max": r"$\Omega_{max}(\mu_o)\,/\,\Omega_{max}(0)$"}


def plot_object_friction(study, path, title, dpi=100):
    """Ratios to ``mu_o = 0`` of both maxima (rows) per scenario (columns) against ``angle COM``.

    ``study``: :class:`~frictionwrench.studies.object_friction.ObjectFriction` (its ``sweeps`` per
    ``(scenario, mu_o)`` and ``mu_object``, which holds 0).
    """
    scenarios = sorted({s for s, _ in study.sweeps})
    mus = [m for m in study.mu_object if m > 0]
    fig = new_figure(4.2 * len(scenarios), 6.4, margins=(0.8, 0.15, 0.9, 0.6, 0.18, 0.08))
    axes = fig.subplots(2, len(scenarios), sharex=True, squeeze=False)
    for col, scenario in enumerate(scenarios):
        ref = study.sweeps[scenario, 0.0]
        for row, key in enumerate(("psi_max", "omega_max")):
            ax = axes[row, col]
            for mu, colour in zip(mus, COLOURS):
                s = study.sweeps[scenario, mu]
                ax.scatter(np.degrees(s.com_angle), getattr(s, key) / getattr(ref, key), s=6, linewidths=0, alpha=0.8,
                           color=colour, label=rf"$\mu_o$ = {mu:g}")
            ax.axhline(1.0, color="0.4", lw=0.8, ls="--")
            ax.grid(alpha=0.3)
            if col == 0:
                ax.set_ylabel(YLABELS[key])
            if row == 0:
                ax.set_title(f"{SCENARIO_NAMES[scenario]}, {len(ref)} configurations", fontsize=10)
            else:
                ax.set_xlabel(r"$\angle$COM [deg]")
                ax.set_xticks([-180, -90, 0, 90, 180])
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(mus), fontsize=9, markerscale=2)
    fig.suptitle(title, fontsize=11)
    return save(fig, path, dpi)
