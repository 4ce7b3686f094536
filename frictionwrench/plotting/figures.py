"""Fig. 1(d)-(e) (maps over the torque ellipse) and Fig. 2 (maxima against the COM's polar coordinates).

Drawn with matplotlib's object-oriented API on an Agg canvas (no display, no pyplot
state); written atomically as PNG. Panels that are compared share one colour scale.
"""

import numpy as np

from ..errors import InputError
from ._canvas import new_figure as _figure
from ._canvas import save as _save

LABELS = {
    "lambda_norm2": r"$\|\lambda\|^2$ [W/s]",
    "a_obj_norm2": r"$\|a_{obj}\|^2$ [W/s]",
    "psi_max": r"$\Psi_{max}$ [W/s]",
    "omega_max": r"$\Omega_{max}$ [W/s]",
}
SCENARIO_NAMES = {1: "Scenario 1 (no friction)", 2: "Scenario 2 (bounded wheels)", 3: "Scenario 3 (ideal wheels)"}
MARKERS = {1: ("o", "tab:blue"), 2: ("s", "tab:orange"), 3: ("D", "tab:green")}


def _check_key(key):
    if key not in LABELS:
        raise InputError(f"key must be one of {sorted(LABELS)}, got {key!r}")


def plot_torque_maps(maps, key, path, title, dpi=100):
    """One panel per scenario of ``key`` (``"lambda_norm2"`` or ``"a_obj_norm2"``) over the torque ellipse.

    ``maps`` is a list of :class:`~frictionwrench.studies.TorqueMap`; one colour scale
    (0 to the largest value) for all panels.
    """
    _check_key(key)
    vmax = max(np.nanmax(getattr(m, key)) for m in maps)
    fig = _figure(4.0 * len(maps) + 0.8, 3.6)
    axes = fig.subplots(1, len(maps), sharex=True, sharey=True, squeeze=False)[0]
    for ax, m in zip(axes, maps):
        im = ax.pcolormesh(m.tau_1, m.tau_2, getattr(m, key), vmin=0.0, vmax=vmax, cmap="viridis",
                           shading="nearest")
        ax.set_title(SCENARIO_NAMES[m.scenario])
        ax.set_xlabel(r"$\tau_1$ [N m]")
        ax.set_aspect("equal")
        ax.locator_params(nbins=5)
    axes[0].set_ylabel(r"$\tau_2$ [N m]")
    fig.colorbar(im, ax=list(axes), label=LABELS[key], shrink=0.9)
    fig.suptitle(title)
    return _save(fig, path, dpi)


def plot_com_scatter(sweeps, key, path, title, dpi=100):
    """``key`` (``"psi_max"`` or ``"omega_max"``) of every configuration against ``|COM|`` and
    ``angle COM``, the scenarios of ``sweeps`` (a list of SweepResult) together."""
    _check_key(key)
    fig = _figure(10.0, 3.8)
    ax_r, ax_a = fig.subplots(1, 2, sharey=True)
    for s in sweeps:
        marker, colour = MARKERS[s.scenario]
        kw = dict(marker=marker, s=9, alpha=0.55, color=colour, linewidths=0, label=SCENARIO_NAMES[s.scenario])
        ax_r.scatter(s.com_r, getattr(s, key), **kw)
        ax_a.scatter(s.com_angle, getattr(s, key), **kw)
    ax_r.set_xlabel("|COM| [m]")
    ax_a.set_xlabel(r"$\angle$COM [rad]")
    ax_a.set_xticks(np.pi * np.array([-1, -0.5, 0, 0.5, 1]), [r"$-\pi$", r"$-\pi/2$", "0", r"$\pi/2$", r"$\pi$"])
    ax_r.set_ylabel(LABELS[key])
    fig.legend(*ax_a.get_legend_handles_labels(), loc="outside lower center", ncol=3, fontsize=9, markerscale=2)
    for ax in (ax_r, ax_a):
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    return _save(fig, path, dpi)


def plot_com_polar(sweeps, key, path, title, dpi=100):
    """Polar plots (angle = ``angle COM``, radius = ``|COM|`` in m) coloured by ``key``, one per
    scenario, with one colour scale; the title gets the axis description appended."""
    _check_key(key)
    vmax = max(float(np.max(getattr(s, key))) for s in sweeps)
    fig = _figure(4.0 * len(sweeps) + 0.8, 4.0)
    axes = fig.subplots(1, len(sweeps), subplot_kw={"projection": "polar"}, squeeze=False)[0]
    for ax, s in zip(axes, sweeps):
        order = np.argsort(getattr(s, key))       # largest values drawn last, on top
        sc = ax.scatter(s.com_angle[order], s.com_r[order], c=getattr(s, key)[order], vmin=0.0, vmax=vmax,
                        cmap="viridis", s=10, linewidths=0)
        ax.set_title(SCENARIO_NAMES[s.scenario], fontsize=10, pad=16)
        ax.set_rlabel_position(200)
        ax.tick_params(labelsize=7)
    fig.colorbar(sc, ax=list(axes), label=LABELS[key], shrink=0.85)
    fig.suptitle(title + "\nradius: |COM| [m], angle: $\\angle$COM (0 along the contact link, 90° towards the object)",
                 fontsize=11)
    return _save(fig, path, dpi)
