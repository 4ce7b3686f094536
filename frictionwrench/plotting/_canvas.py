"""One way to make and write figures: matplotlib's object API on an Agg canvas, atomic files.

matplotlib is imported only here, when a figure is drawn (``pip install "frictionwrench[plot]"``);
no pyplot state and no display are involved. Files are written under a temporary name
and renamed when complete; the format follows the suffix (.png, .pdf, .svg).
"""

from pathlib import Path

from ..errors import MissingDependency
from ..io.output import atomic_path


def require_matplotlib():
    """Import matplotlib's Agg canvas and Figure, or raise :class:`MissingDependency` saying how to install it."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as exc:
        raise MissingDependency(f"figures need matplotlib ({exc}); install it with: "
                                "pip install 'frictionwrench[plot]'") from exc
    return FigureCanvasAgg, Figure


def new_figure(width, height, layout="constrained"):
    """A matplotlib ``Figure`` of ``width`` x ``height`` inches on an Agg canvas."""
    FigureCanvasAgg, Figure = require_matplotlib()
    fig = Figure(figsize=(width, height), layout=layout)
    FigureCanvasAgg(fig)
    return fig


def save(fig, path, dpi=150):
    """Write ``fig`` to ``path`` atomically; returns the path."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=path.suffix.lstrip(".") or "png", dpi=dpi)
    return path
