"""2-D projections of reachable wrench sets, several scenarios overlaid (matplotlib, Agg backend)."""

from itertools import combinations

import numpy as np

from ..wrenchsets import Ellipsoid, Polytope
from .canvas import new_figure, save

#: line widths of overlaid sets, widest first, so that sets on one line stay visible
_WIDTHS = (7.0, 4.5, 2.0, 1.0)


def _embed(points, names, all_names):
    """Columns of ``points`` (k, len(names)) placed among ``all_names`` (zeros elsewhere)."""
    out = np.zeros((points.shape[0], len(all_names)))
    for j, name in enumerate(names):
        out[:, all_names.index(name)] = points[:, j]
    return out


def _outline(polytope):
    """Vertices of a planar polytope in boundary order (closed), or its 1 or 2 extreme points."""
    V = polytope.vertices
    if polytope.dimension < 2:
        return V
    c = V.mean(axis=0)
    order = np.argsort(np.arctan2(V[:, 1] - c[1], V[:, 0] - c[0]))
    return np.vstack([V[order], V[order[:1]]])


def _draw(ax, kind, shape, color, width, label, strong):
    """Draw a planar Polytope (``kind="poly"``) or boundary points (``"curve"``)."""
    if kind == "curve":
        ax.plot(shape[:, 0], shape[:, 1], color=color, lw=2.5 if strong else 1.5, label=label)
        return
    pts = _outline(shape)
    if shape.dimension == 2:
        ax.fill(pts[:, 0], pts[:, 1], color=color, alpha=0.35 if strong else 0.15, lw=0)
        ax.plot(pts[:, 0], pts[:, 1], color=color, lw=2.5 if strong else 1.5, label=label)
    else:
        ax.plot(pts[:, 0], pts[:, 1], color=color, lw=width, solid_capstyle="butt", marker="o",
                ms=width + 2, label=label)


def plot_wrench_sets(entries, path, *, title=None, highlight=None, colors=None):
    """Draw 2-D projections of sets of several scenarios on one figure and save it to ``path``.

    Parameters
    ----------
    entries : list of (label, set, names)
        ``set`` an :class:`Ellipsoid`, :class:`Polytope` or
        :class:`frictionwrench.wrenchsets.TorqueLimitSet` (its pieces outlined, its hull
        filled); ``names`` its coordinate names. Coordinates a set lacks (scenario 1 has
        no wheel forces) are drawn as 0.
    path : str
        Output file (PNG, PDF, SVG: by extension).
    highlight : str, optional
        Label of the set drawn strongest.
    colors : dict, optional
        Label -> matplotlib colour (default ``"C0"``, ``"C1"``, ... in order).
    """
    all_names = []
    for _, _, names in entries:
        all_names += [n for n in names if n not in all_names]
    d = len(all_names)
    pairs = list(combinations(range(d), 2)) if d <= 3 else [(0, j) for j in range(1, min(d, 5))]
    pairs = pairs or [(0, 0)]
    fig = new_figure(4.2 * len(pairs), 4.0)
    axes = fig.subplots(1, len(pairs), squeeze=False)
    for k, (label, item, names) in enumerate(entries):
        color = (colors or {}).get(label, f"C{k}")
        width, strong = _WIDTHS[min(k, len(_WIDTHS) - 1)], label == highlight
        for ax, (i, j) in zip(axes[0], pairs):
            if isinstance(item, Ellipsoid):
                L = _embed(item.generator.T, names, all_names).T
                c = _embed(item.center[None], names, all_names)[0]
                _draw(ax, "curve", Ellipsoid(c, L).project([i, j]).boundary(), color, width, label, strong)
            elif isinstance(item, Polytope):
                _draw(ax, "poly", Polytope(_embed(item.vertices, names, all_names)[:, [i, j]]),
                      color, width, label, strong)
            else:   # a TorqueLimitSet: hull, and the pieces of the union as thin outlines
                hull = Polytope(_embed(item.hull.vertices, names, all_names)[:, [i, j]])
                _draw(ax, "poly", hull, color, width, f"{label} ({len(item.union.pieces)} patterns)", strong)
                for piece in item.union.pieces:
                    p = Polytope(_embed(piece.vertices, names, all_names)[:, [i, j]])
                    if p.dimension == 2:
                        pts = _outline(p)
                        ax.plot(pts[:, 0], pts[:, 1], color=color, lw=0.6, ls="--")
    for ax, (i, j) in zip(axes[0], pairs):
        ax.set_xlabel(all_names[i])
        ax.set_ylabel(all_names[j])
        ax.grid(True, lw=0.3)
        ax.axhline(0, color="0.6", lw=0.5)
        ax.axvline(0, color="0.6", lw=0.5)
    axes[0, 0].legend(fontsize=8, loc="best")
    if title:
        fig.suptitle(title, fontsize=10)
    return save(fig, path, dpi=110)
