"""Figures of the paper (matplotlib, Agg backend: no display needed).

matplotlib is imported only when a figure is drawn; it is installed by the ``plot``
extra (``pip install ".[plot]"``).
"""

from .canvas import check_figure_path, require_matplotlib
from .figures import plot_com_polar, plot_com_scatter, plot_torque_maps, polar_panel

__all__ = ["plot_torque_maps", "plot_com_scatter", "plot_com_polar", "polar_panel", "check_figure_path",
           "require_matplotlib"]
