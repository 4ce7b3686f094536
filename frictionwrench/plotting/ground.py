"""The ground study's figure (:mod:`frictionwrench.studies.ground_study`): ``Psi_max`` and ``Omega_max``
of every configuration against angle COM, one series per ground, as Fig. 2 of the paper."""

import numpy as np

from .canvas import new_figure, save

#: the values drawn on the log scale at least (a ground that holds the snake gives Omega_max = 0)
FLOOR = 1e-12


def plot_ground_study(study, path):
    """Two panels, ``Psi_max`` and ``Omega_max`` (W/s, log scale) against angle COM (deg); returns the path."""
    fig = new_figure(10.0, 4.4)
    angle = np.degrees(study.sweeps["wheels"].com_angle)
    for i, (field, label) in enumerate((("psi_max", r"$\Psi_{max}$ (W/s)"), ("omega_max", r"$\Omega_{max}$ (W/s)"))):
        ax = fig.add_subplot(1, 2, i + 1)
        for name, s in study.sweeps.items():
            values = getattr(s, field)
            ax.scatter(angle, np.maximum(values, FLOOR), s=5, linewidths=0, label=name,
                       marker="o" if name == "wheels" else ".")
        ax.set_yscale("log")
        ax.set_xlabel("angle COM (deg)")
        ax.set_ylabel(label + f" (below {FLOOR:g}: at {FLOOR:g})")
        ax.set_xlim(-180, 180)
        ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize="x-small", markerscale=2)
    fig.suptitle(f"{study.problem.name}, scenario 2: the paper's wheels and the ground's real friction "
                 r"($\mu_{lat}$ = 0.1)", fontsize=10)
    return save(fig, path)
