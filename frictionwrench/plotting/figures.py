"""Fig. 1(d)-(e) (maps over the torque ellipse) and Fig. 2 (maxima against the COM's polar coordinates).

Drawn with matplotlib's object-oriented API on an Agg canvas (no display, no pyplot
state); written atomically as PNG. The Fig. 2 panels of the three scenarios share one colour scale;
the Fig. 1 maps have one per panel, as in the paper.
"""

import numpy as np

from ..errors import InputError
from .canvas import new_figure as _figure
from .canvas import save as _save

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
        im = ax.pcolormesh(m.tau_1, m.tau_2, _filled(values), vmin=0.0, vmax=float(np.nanmax(values)) or 1.0,
                           cmap="viridis", shading="gouraud")
        edge = _ellipse(ax, m.W)      # the map is clipped to the true ellipse: a smooth edge, not the grid's steps
        im.set_clip_path(edge)
        ax.set_title(SCENARIO_NAMES[m.scenario], fontsize=10)
        ax.set_xlabel(r"$\tau_1$ [N m]")
        ax.set_aspect("equal")
        ax.locator_params(nbins=5)
        fig.colorbar(im, ax=ax, shrink=0.8, pad=0.03, fraction=0.06, format="%.3g")
    axes[0].set_ylabel(r"$\tau_2$ [N m]")
    fig.suptitle(f"{title}\ncolour: {LABELS[key]}, one scale per panel", fontsize=11)
    return _save(fig, path, dpi)


def _filled(values):
    """``values`` with the NaN cells outside the ellipse filled from their nearest row neighbour inside,
    so that the shading reaches the ellipse's edge (where the image is clipped)."""
    out = np.array(values, dtype=float)
    for row in out:
        inside = np.flatnonzero(np.isfinite(row))
        if inside.size:
            row[:inside[0]], row[inside[-1] + 1:] = row[inside[0]], row[inside[-1]]
    cols = np.isfinite(out).any(axis=1)
    first, last = np.argmax(cols), len(cols) - 1 - np.argmax(cols[::-1])
    out[:first], out[last + 1:] = out[first], out[last]
    return out


def _ellipse(ax, W, points=361):
    """Draw the torque ellipse ``tau^T W tau = 1`` (eq. 34) on ``ax`` and return it as a patch (for clipping)."""
    from matplotlib.patches import Polygon

    vals, vecs = np.linalg.eigh(W)
    t = np.linspace(0.0, 2 * np.pi, points)
    xy = (vecs * (1.0 / np.sqrt(vals))) @ np.stack([np.cos(t), np.sin(t)])
    patch = Polygon(xy.T, closed=True, transform=ax.transData, facecolor="none", edgecolor="0.3", lw=0.8)
    ax.add_patch(patch)
    return patch


#: drawing order of the scatter plots: scenario 3 as large open markers underneath, then 1, then 2
#: on top as small filled markers, so that scenario 2 stays visible where it equals scenario 3
SCATTER_ORDER = {3: dict(s=30, facecolors="none", linewidths=0.8, alpha=0.8),
                 1: dict(s=10, linewidths=0, alpha=0.7),
                 2: dict(s=8, linewidths=0, alpha=0.9)}


def plot_com_scatter(sweeps, key, path, title, dpi=100):
    """``key`` (``"psi_max"`` or ``"omega_max"``) of every configuration against ``|COM|`` and
    ``angle COM``, the scenarios of ``sweeps`` (a list of SweepResult) together."""
    _check_key(key)
    fig = _figure(10.0, 4.4, margins=(0.7, 0.15, 0.9, 0.8, 0.05))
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
    angle_axis(ax_a)
    ax_r.set_ylabel(LABELS[key])
    handles, labels = ax_a.get_legend_handles_labels()
    order = np.argsort(labels)                      # legend in scenario order 1, 2, 3
    fig.legend([handles[i] for i in order], [labels[i] for i in order], loc="lower center", ncol=3,
               fontsize=9, markerscale=1.5)
    for ax in (ax_r, ax_a):
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    return _save(fig, path, dpi)


def angle_axis(ax):
    """``angle COM`` in rad below the axis, as in the paper's Fig. 2, and in deg above it."""
    ax.set_xlabel(r"$\angle$COM [rad] (as in the paper; degrees above)")
    ax.set_xticks(np.pi * np.array([-1, -0.5, 0, 0.5, 1]), [r"$-\pi$", r"$-\pi/2$", "0", r"$\pi/2$", r"$\pi$"])
    top = ax.secondary_xaxis("top", functions=(np.degrees, np.radians))
    top.set_xticks([-180, -90, 0, 90, 180], ["-180°", "-90°", "0°", "90°", "180°"])
    top.tick_params(labelsize=8)


def polar_panel(ax, com_angle, com_r, values, vmin, vmax, title=None, cmap="viridis"):
    """One polar panel as in Fig. 2: angle = ``angle COM`` (rad), radius = ``|COM|`` (m), colour = ``values``.

    Radial tick labels (the last with its unit, m) on a white box above the data, between the angle
    labels; the points farthest from the median value are drawn last, so neither the largest nor the
    smallest values hide under the others. Returns the scatter (for a colour bar).
    """
    order = np.argsort(np.abs(values - np.median(values)), kind="stable")
    sc = ax.scatter(com_angle[order], com_r[order], c=values[order], vmin=vmin, vmax=vmax, cmap=cmap, s=9,
                    linewidths=0)
    r_max = float(np.max(com_r))
    step = float(np.format_float_positional(r_max / 3, precision=1, fractional=False))
    ticks = np.arange(step, r_max * 1.001, step)
    ax.set_rlim(0, r_max * 1.05)
    _, labels = ax.set_rgrids(ticks, [f"{t:g}" for t in ticks[:-1]] + [f"{ticks[-1]:g} m"], angle=135, fontsize=8)
    for label in labels:
        label.set_bbox(dict(facecolor="white", edgecolor="none", alpha=0.8, pad=1))
        label.set_zorder(5)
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
