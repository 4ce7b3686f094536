"""Fig. 1(d)-(e) (maps over the torque ellipse) and Fig. 2 (maxima against the COM's polar coordinates).

Drawn with matplotlib's object-oriented API on an Agg canvas (no display, no pyplot
state); written atomically as PNG. The Fig. 2 panels of the three scenarios share one colour scale;
the Fig. 1 maps have one per panel, as in the paper.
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

    ``maps`` is a list of :class:`~frictionwrench.studies.TorqueMap`. As in the paper's
    Fig. 1(d)-(e), each panel has its own colour bar from 0 to its largest value, so the
    shape of every map shows (scenario 1 is about half of scenario 3 in Fig. 1(d)).
    """
    _check_key(key)
    fig = _figure(4.3 * len(maps), 3.7, margins=(0.75, 0.6, 0.5, 0.8, 0.45))
    axes = fig.subplots(1, len(maps), sharex=True, sharey=True, squeeze=False)[0]
    for ax, m in zip(axes, maps):
        values = getattr(m, key)
        im = ax.pcolormesh(m.tau_1, m.tau_2, values, vmin=0.0, vmax=float(np.nanmax(values)) or 1.0,
                           cmap="viridis", shading="nearest")
        ax.set_title(SCENARIO_NAMES[m.scenario], fontsize=10)
        ax.set_xlabel(r"$\tau_1$ [N m]")
        ax.set_aspect("equal")
        ax.locator_params(nbins=5)
        fig.colorbar(im, ax=ax, shrink=0.8, pad=0.03, fraction=0.06, format="%.3g")
    axes[0].set_ylabel(r"$\tau_2$ [N m]")
    fig.suptitle(f"{title}\ncolour: {LABELS[key]}, one scale per panel", fontsize=11)
    return _save(fig, path, dpi)


#: drawing order of the scatter plots: scenario 3 as large open markers underneath, then 1, then 2
#: on top as small filled markers, so that scenario 2 stays visible where it equals scenario 3
SCATTER_ORDER = {3: dict(s=30, facecolors="none", linewidths=0.8, alpha=0.8),
                 1: dict(s=10, linewidths=0, alpha=0.7),
                 2: dict(s=8, linewidths=0, alpha=0.9)}


def plot_com_scatter(sweeps, key, path, title, dpi=100):
    """``key`` (``"psi_max"`` or ``"omega_max"``) of every configuration against ``|COM|`` and
    ``angle COM``, the scenarios of ``sweeps`` (a list of SweepResult) together."""
    _check_key(key)
    fig = _figure(10.0, 4.0, margins=(0.7, 0.15, 0.9, 0.4, 0.05))
    ax_r, ax_a = fig.subplots(1, 2, sharey=True)
    by_scenario = {s.scenario: s for s in sweeps}
    for scenario in [k for k in SCATTER_ORDER if k in by_scenario]:
        s = by_scenario[scenario]
        marker, colour = MARKERS[scenario]
        style = dict(SCATTER_ORDER[scenario])
        colours = {"edgecolors": colour} if style.get("facecolors") == "none" else {"color": colour}
        kw = dict(marker=marker, label=SCENARIO_NAMES[scenario], **colours, **style)
        ax_r.scatter(s.com_r, getattr(s, key), **kw)
        ax_a.scatter(s.com_angle, getattr(s, key), **kw)
    ax_r.set_xlabel("|COM| [m]")
    ax_a.set_xlabel(r"$\angle$COM [rad]")
    ax_a.set_xticks(np.pi * np.array([-1, -0.5, 0, 0.5, 1]), [r"$-\pi$", r"$-\pi/2$", "0", r"$\pi/2$", r"$\pi$"])
    ax_r.set_ylabel(LABELS[key])
    handles, labels = ax_a.get_legend_handles_labels()
    order = np.argsort(labels)                      # legend in scenario order 1, 2, 3
    fig.legend([handles[i] for i in order], [labels[i] for i in order], loc="lower center", ncol=3,
               fontsize=9, markerscale=1.5)
    for ax in (ax_r, ax_a):
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    return _save(fig, path, dpi)


def polar_panel(ax, com_angle, com_r, values, vmin, vmax, title=None, cmap="viridis"):
    """One polar panel as in Fig. 2: angle = ``angle COM`` (rad), radius = ``|COM|`` (m), colour = ``values``.

    Four radial tick labels placed between the angle labels and four angle labels, so they do not
    overlap; the largest values are drawn last, on top. Returns the scatter (for a colour bar).
    """
    order = np.argsort(values)
    sc = ax.scatter(com_angle[order], com_r[order], c=values[order], vmin=vmin, vmax=vmax, cmap=cmap, s=9,
                    linewidths=0)
    r_max = float(np.max(com_r))
    step = float(np.format_float_positional(r_max / 3, precision=1, fractional=False))
    ticks = np.arange(step, r_max * 1.001, step)
    ax.set_rlim(0, r_max * 1.05)
    ax.set_rgrids(ticks, [f"{t:g}" for t in ticks], angle=135, fontsize=7)
    ax.set_thetagrids([0, 90, 180, 270], ["0°", "90°", "180°", "-90°"], fontsize=8)
    if title:
        ax.set_title(title, fontsize=10, pad=12)
    return sc


def plot_com_polar(sweeps, key, path, title, dpi=100):
    """Polar plots (angle = ``angle COM``, radius = ``|COM|`` in m) coloured by ``key``, one per
    scenario, with one colour scale; the title gets the axis description appended."""
    _check_key(key)
    vmax = max(float(np.max(getattr(s, key))) for s in sweeps)
    fig = _figure(4.0 * len(sweeps) + 1.0, 4.4, margins=(0.4, 0.1, 0.35, 1.0, 0.25))
    axes = fig.subplots(1, len(sweeps), subplot_kw={"projection": "polar"}, squeeze=False)[0]
    for ax, s in zip(axes, sweeps):
        sc = polar_panel(ax, s.com_angle, s.com_r, getattr(s, key), 0.0, vmax, SCENARIO_NAMES[s.scenario])
    fig.colorbar(sc, ax=list(axes), label=LABELS[key], shrink=0.85)
    fig.suptitle(title + "\nradius: |COM| [m], angle: $\\angle$COM (0 along the contact link, 90° towards the object)",
                 fontsize=11)
    return _save(fig, path, dpi)
