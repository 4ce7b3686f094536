"""Figures of the friction continuation (matplotlib, imported lazily, Agg backend).

``pip install ".[plot]"`` installs matplotlib. Every function writes one
file (the format follows its suffix: .png, .pdf, .svg) and returns its path.
"""

import numpy as np

from .canvas import new_figure, save as _save
from .figures import polar_panel


def plot_friction_curves(curves, path, mu_s=None, title=None):
    """``Psi_max(mu_s)`` and ``Omega_max(mu_s)`` with the scenario 1 and 3 levels and ``mu_crit``.

    ``curves`` is a :class:`~frictionwrench.studies.continuation.FrictionCurves`; ``mu_s``
    (optional) marks a friction coefficient of interest (the problem's, 0.1 in the paper).
    """
    fig = new_figure(10, 3.8)
    axes = fig.subplots(1, 2)
    x_max = max(curves.mu.max(), curves.mu_crit, mu_s or 0) * 1.08 or 1.0
    for ax, key, s_key, label in ((axes[0], "psi_max", "psi_max", r"$\Psi_{max}$ = max $\|\lambda\|^2$ [W/s]"),
                                  (axes[1], "omega_max", "omega_max",
                                   r"$\Omega_{max}$ = max $\|a_{obj}\|^2$ [W/s]")):
        y = getattr(curves, key)
        ax.plot(curves.mu, y, "-", color="C0", lw=1.6, label="scenario 2")
        ax.plot(curves.mu, y, ".", color="C0", ms=3)
        ax.axhline(getattr(curves.s1, s_key), color="C3", ls="--", lw=1, label="scenario 1 (no friction)")
        ax.axhline(getattr(curves.s3, s_key), color="C2", ls="--", lw=1, label="scenario 3 (ideal wheels)")
        ax.axvline(curves.mu_crit, color="k", ls=":", lw=1)
        ax.annotate(rf"$\mu_{{crit}}$ = {curves.mu_crit:.4g}", (curves.mu_crit, 0.5), xycoords=("data", "axes fraction"),
                    xytext=(3, 0), textcoords="offset points", rotation=90, ha="left", va="center", fontsize=8)
        if mu_s is not None:
            ax.axvline(mu_s, color="C1", ls="-.", lw=1)
            right = mu_s <= curves.mu_crit
            ax.annotate(rf"$\mu_s$ = {mu_s:g}", (mu_s, 0.5), xycoords=("data", "axes fraction"), rotation=90,
                        xytext=(-3 if right else 3, 0), textcoords="offset points",
                        ha="right" if right else "left", va="center", fontsize=8, color="C1")
        ax.set_xlim(0, x_max)
        ax.set_xlabel(r"wheel friction coefficient $\mu_s$")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="lower right")
    if title:
        fig.suptitle(title, fontsize=10)
    out = _save(fig, path)
    return out


def plot_friction_path(path_result, file, mu_max=None, title=None):
    """``lambda_i(mu_s)`` of one torque (a :class:`~frictionwrench.studies.friction_path.FrictionPath`)
    with its breakpoints marked."""
    bp = path_result.breakpoints
    top = mu_max if mu_max is not None else (bp[-1] * 1.25 if bp[-1] > 0 else 1.0)
    mu = np.union1d(bp[bp <= top], [top])
    lam = path_result.at(mu)
    fig = new_figure(6, 3.8)
    ax = fig.subplots()
    for i, name in enumerate(path_result.row_names):
        ax.plot(mu, lam[:, i], "-", lw=1.5, label=rf"$\lambda$ {name}")
    for x in bp[1:]:
        ax.axvline(x, color="0.6", ls=":", lw=0.8)
    ax.plot(bp, path_result.lam, "k.", ms=5)
    ax.set_xlabel(r"wheel friction coefficient $\mu_s$")
    ax.set_ylabel(r"$\lambda$ [N]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title or f"exact friction path, tau = {np.round(path_result.tau, 6).tolist()} N m", fontsize=9)
    out = _save(fig, file)
    return out


def plot_mu_crit_map(result, path, mu_s=None, title=None):
    """``mu_crit`` against the polar COM coordinates ``(|COM|, angle COM)`` (m, rad), drawn as Fig. 2.

    ``result`` is a :class:`~frictionwrench.studies.mu_crit_map.MuCritMap`; with ``mu_s``
    the configurations whose ``mu_crit`` exceeds it are outlined.
    """
    fig = new_figure(6.4, 5.0, margins=(0.5, 0.3, 0.55 if mu_s is not None else 0.35, 0.8))
    ax = fig.add_subplot(projection="polar")
    sc = polar_panel(ax, result.com_angle, result.com_r, result.mu_crit, float(np.min(result.mu_crit)),
                     float(np.max(result.mu_crit)))
    if mu_s is not None:
        above = result.mu_crit > mu_s
        ax.scatter(result.com_angle[above], result.com_r[above], s=22, facecolors="none", edgecolors="r",
                   linewidths=0.6, label=rf"$\mu_{{crit}} > \mu_s$ = {mu_s:g} ({above.sum()} of {above.size})")
        fig.legend(loc="lower center", fontsize=8)
    fig.colorbar(sc, ax=ax, shrink=0.8, pad=0.08, label=r"$\mu_{crit}$")
    fig.suptitle((title or r"Critical wheel friction $\mu_{crit}$ against the COM's polar coordinates")
                 + "\nradius: |COM| [m], angle: $\\angle$COM (90° towards the object)", fontsize=10)
    return _save(fig, path)
