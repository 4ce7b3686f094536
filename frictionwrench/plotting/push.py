"""The figure of the push study (:mod:`frictionwrench.studies.push`): the object's displacement after
the simulation against the first instant's ``Omega_max`` (with Spearman's rho), and the displacement
over the polar COM coordinates of Fig. 2."""

import numpy as np

from .canvas import new_figure, save
from .figures import polar_panel


def plot_push_study(result, path):
    """Two panels (see the module docstring); returns the path."""
    fig = new_figure(10.0, 4.4)
    ax1 = fig.add_subplot(1, 2, 1)
    ax2 = fig.add_subplot(1, 2, 2, projection="polar")
    inside = result.inside
    ax1.scatter(result.omega_max[~inside], result.displacement[~inside] * 1e3, s=9, linewidths=0,
                label="links clear of the object")
    if inside.any():
        ax1.scatter(result.omega_max[inside], result.displacement[inside] * 1e3, s=9, linewidths=0, c="tab:red",
                    label="a link starts inside the object")
    ax1.set_xlabel(r"$\Omega_{max}$ at the first instant (W/s)")
    ax1.set_ylabel(f"object displacement after {result.duration:g} s (mm)")
    ax1.set_title(f"Spearman rho = {result.rho:.3f}: the ranking {result.finding}", fontsize=10)
    ax1.legend(loc="best", fontsize="small")
    sc = polar_panel(ax2, result.com_angle, result.com_r, result.displacement * 1e3,
                     float(np.min(result.displacement)) * 1e3,
                     float(np.max(result.displacement)) * 1e3, title=f"displacement after {result.duration:g} s (mm)")
    fig.colorbar(sc, ax=ax2, shrink=0.8)
    return save(fig, path)
