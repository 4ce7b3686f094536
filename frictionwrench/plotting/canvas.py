"""One way to make and write figures: matplotlib's object API on an Agg canvas, atomic files.

matplotlib is imported only here, when a figure is drawn (``pip install ".[plot]"``);
no pyplot state and no display are involved. Files are written under a temporary name
and renamed when complete; the format follows the suffix (.png, .pdf, .svg).
"""

from pathlib import Path

from ..errors import InputError, MissingDependency, install_hint
from ..io.output import atomic_path

#: file types matplotlib's Agg canvas writes
FORMATS = ("png", "pdf", "svg", "svgz", "ps", "eps", "jpg", "jpeg", "tif", "tiff", "webp", "pgf", "raw", "rgba")


def check_figure_path(path, name="path"):
    """``path`` as a Path whose suffix is a format in :data:`FORMATS`, or an error naming ``name``."""
    path = Path(path)
    if path.suffix.lstrip(".").lower() not in FORMATS:
        raise InputError(f"{name} {str(path)!r} needs a figure suffix, one of: "
                         + ", ".join(f".{f}" for f in FORMATS))
    return path


def require_matplotlib():
    """Import matplotlib's Agg canvas and Figure, or raise :class:`MissingDependency` saying how to install it."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as exc:
        raise MissingDependency(f"figures need matplotlib ({exc}); install it with: "
                                f"{install_hint('plot')}") from exc
    return FigureCanvasAgg, Figure


def check_matplotlib():
    """Raise :class:`MissingDependency` (saying how to install it) unless matplotlib is installed;
    found, not imported (importing it takes a noticeable time, in a process that may draw nothing)."""
    import importlib.util

    if importlib.util.find_spec("matplotlib") is None:
        raise MissingDependency(f"figures need matplotlib (not installed); install it with: {install_hint('plot')}")


def new_figure(width, height, margins=None):
    """A matplotlib ``Figure`` of ``width`` x ``height`` inches on an Agg canvas.

    ``margins``: ``(left, right, bottom, top)`` in inches, with optional ``wspace``, ``hspace``
    (fractions of a panel, as in ``subplots_adjust``): a fixed layout for the subplots made next
    (for figures drawn often, such as those of ``reproduce``, which the constrained layout engine,
    measuring every label on each save, makes slower to draw: ``benchmarks/results/figures.md``);
    None (the default): matplotlib's constrained layout.
    Either way the layout is set explicitly, whatever a matplotlibrc asks for.
    """
    if margins is not None and not 4 <= len(margins) <= 6:
        raise InputError(f"margins must be (left, right, bottom, top[, wspace[, hspace]]), got {margins!r}")
    FigureCanvasAgg, Figure = require_matplotlib()
    fig = Figure(figsize=(width, height), layout="constrained" if margins is None else "none")
    FigureCanvasAgg(fig)
    if margins is not None:
        left, right, bottom, top, *space = margins
        fig.subplots_adjust(left=left / width, right=1 - right / width, bottom=bottom / height,
                            top=1 - top / height, **dict(zip(("wspace", "hspace"), space)))
    return fig


#: zlib level of PNG files: 1 encodes several times faster than PIL's default 6, the files
#: about as large (these figures are mostly flat colour); the pixels are the same
PNG_COMPRESS_LEVEL = 1


def save(fig, path, dpi=150):
    """Write ``fig`` to ``path`` atomically; returns the path."""
    path = check_figure_path(path)
    fmt = path.suffix.lstrip(".").lower()
    extra = {"pil_kwargs": {"compress_level": PNG_COMPRESS_LEVEL}} if fmt == "png" else {}
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=fmt, dpi=dpi, **extra)
    return path
