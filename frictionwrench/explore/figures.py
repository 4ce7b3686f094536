"""The explorer's figures (Bokeh): the posture with its forces, the torque ellipse, the wrench set.

Each figure owns its data sources and a ``show(view)`` that moves a :class:`~.numbers.View` into
them. A source is sent to the browser only where its data changed, and the legends are static
HTML under the figures (a Bokeh legend is laid out again at every repaint): both keep the
browser's work per change small (``benchmarks/results/explore_update.md``).
"""

import numpy as np

from .drawing import PROJECTIONS, WRENCH_NAMES, ellipse_outline, snake_drawing
from .numbers import COLOURS

#: the arrows' colours and legend entries
ARROWS = {"contact": ("#d62728", "force on the object (contact)"),
          "obstacle": ("#9467bd", "obstacle's force on the snake"),
          "wheel": ("#2ca02c", "ground's force on a wheel")}

#: most points of the reached-wrench cloud drawn (every k-th grid point)
CLOUD_POINTS = 400


def put(source, **columns):
    """Set ``source.data`` to ``columns`` unless it holds them already (then nothing is sent)."""
    old = source.data
    if set(old) == set(columns) and all(_same(old[k], v) for k, v in columns.items()):
        return
    source.data = columns


def _same(a, b):
    if len(a) != len(b):
        return False
    try:
        return all(np.array_equal(np.asarray(x), np.asarray(y)) for x, y in zip(a, b))
    except (TypeError, ValueError):
        return list(a) == list(b)


def legend_html(items, width):
    """A static legend: ``items`` are ``(kind, colour, text)`` with kind ``"line"`` or a symbol."""
    def swatch(kind, colour):
        if kind == "line":
            return (f"<span style='display:inline-block;width:18px;border-top:3px solid {colour};"
                    "vertical-align:middle'></span>")
        return f"<span style='color:{colour};font-size:14px'>{kind}</span>"
    cells = "".join(f"<span style='display:inline-block;min-width:46%;margin:1px 6px 1px 0'>{swatch(k, c)} "
                    f"{t}</span>" for k, c, t in items)
    return f"<div style='font-size:11px;width:{width - 20}px'>{cells}</div>"


class SnakeFigure:
    """The posture (base pose 0), the object and the forces at the chosen torque, one scale for all."""

    def __init__(self, obstacles, width=500, height=440):
        from bokeh.models import Arrow, ColumnDataSource, Div, HoverTool, Label, VeeHead
        from bokeh.plotting import figure

        self.src = {name: ColumnDataSource(data) for name, data in {
            "links": dict(x=[], y=[]), "object": dict(x=[], y=[], r=[]), "com": dict(x=[], y=[]),
            "bar": dict(x0=[], y0=[], x1=[], y1=[]), "numbers": dict(x=[], y=[], text=[])}.items()}
        p = figure(width=width, height=height, match_aspect=True, title="posture and forces at the chosen torque",
                   x_axis_label="x [m]", y_axis_label="y [m]", tools="pan,wheel_zoom,reset,save", name="snake_fig")
        p.circle("x", "y", radius="r", source=self.src["object"], fill_color="#c7c7c7", fill_alpha=0.5,
                 line_color="#7f7f7f")
        p.line("x", "y", source=self.src["links"], line_width=7, line_color="#1f77b4")
        p.scatter("x", "y", source=self.src["links"], size=8, fill_color="white", line_color="#1f77b4")
        p.text("x", "y", text="text", source=self.src["numbers"], text_font_size="11px", text_color="#1f77b4",
               x_offset=5, y_offset=-3)
        p.scatter("x", "y", source=self.src["com"], marker="x", size=12, line_width=2, line_color="black")
        self.kinds = [k for k in ARROWS if k != "obstacle" or obstacles]
        for kind in self.kinds:
            colour = ARROWS[kind][0]
            self.src[kind] = ColumnDataSource(dict(x0=[], y0=[], x1=[], y1=[], force=[], name=[]))
            seg = p.segment("x0", "y0", "x1", "y1", source=self.src[kind], line_color=colour, line_width=3)
            p.add_layout(Arrow(end=VeeHead(size=10, fill_color=colour, line_color=colour), line_alpha=0,
                               source=self.src[kind], x_start="x0", y_start="y0", x_end="x1", y_end="y1"))
            p.add_tools(HoverTool(renderers=[seg], tooltips=[("", "@name"), ("force", "@force{0.0000} N")]))
        p.segment("x0", "y0", "x1", "y1", source=self.src["bar"], line_color="black", line_width=2)
        self.bar_label = Label(x=0, y=0, text="", text_font_size="11px", x_offset=4, y_offset=-6)
        p.add_layout(self.bar_label)
        self.figure = p
        items = [("line", "#1f77b4", "snake (links numbered from the tail)"), ("&#9679;", "#c7c7c7",
                 "object (a disc about its COM)"), ("&#215;", "black", "snake's COM"),
                 ("line", "black", "scale bar: every arrow on its scale")]
        items += [("line", ARROWS[k][0], ARROWS[k][1]) for k in self.kinds]
        self.legend = Div(text=legend_html(items, width), width=width)

    def show(self, view):
        d = snake_drawing(view)
        put(self.src["links"], x=d.joints[:, 0], y=d.joints[:, 1])
        middle = 0.5 * (d.joints[1:] + d.joints[:-1])
        put(self.src["numbers"], x=middle[:, 0], y=middle[:, 1], text=[str(i + 1) for i in range(len(middle))])
        put(self.src["com"], x=[d.com[0]], y=[d.com[1]])
        put(self.src["object"], x=[d.object_center[0]], y=[d.object_center[1]], r=[d.object_radius])
        by_label = {label: kind for kind, (_, label) in ARROWS.items()}
        shown = {by_label[a.label]: a for a in d.arrows}
        for kind in self.kinds:
            a = shown.get(kind)
            put(self.src[kind], **(dict(x0=a.x0, y0=a.y0, x1=a.x1, y1=a.y1, force=a.force, name=a.name) if a else
                                   dict(x0=[], y0=[], x1=[], y1=[], force=[], name=[])))
        x_min, x_max, y_min, _ = d.extent
        y_bar = y_min - 0.05 * (x_max - x_min)
        put(self.src["bar"], x0=[x_min], y0=[y_bar], x1=[x_min + d.scale * d.bar_force], y1=[y_bar])
        self.bar_label.x, self.bar_label.y = x_min + d.scale * d.bar_force, y_bar
        self.bar_label.text = f"{d.bar_force:g} N" if d.bar_force > 0 else "no forces"


class EllipseFigure:
    """The torque ellipse coloured by ``||lambda||^2`` or ``||a_obj||^2``, the maximizers and the torque."""

    def __init__(self, width=470, height=440):
        from bokeh.models import ColorBar, ColumnDataSource, Div, LinearColorMapper
        from bokeh.palettes import Viridis256
        from bokeh.plotting import figure

        self.src = {name: ColumnDataSource(data) for name, data in {
            "image": dict(image=[], x=[], y=[], dw=[], dh=[]), "boundary": dict(x=[], y=[]),
            "Psi_max": dict(x=[], y=[]), "Omega_max": dict(x=[], y=[]), "chosen": dict(x=[], y=[])}.items()}
        p = figure(width=width, height=height, title="", tools="pan,wheel_zoom,reset,save,hover", name="ellipse_fig",
                   tooltips=[("value", "@image{0.0000} W/s")])
        self.mapper = LinearColorMapper(palette=Viridis256, nan_color=(0, 0, 0, 0))
        p.image("image", "x", "y", "dw", "dh", source=self.src["image"], color_mapper=self.mapper)
        p.add_layout(ColorBar(color_mapper=self.mapper, title="W/s", width=10), "right")
        p.line("x", "y", source=self.src["boundary"], line_color="black")
        p.scatter("x", "y", source=self.src["chosen"], size=13, fill_color="white", line_color="#d62728",
                  line_width=3)
        p.scatter("x", "y", source=self.src["Psi_max"], marker="star", size=17, fill_color="#ff7f0e",
                  line_color="black")
        p.scatter("x", "y", source=self.src["Omega_max"], marker="diamond", size=15, fill_color="#e377c2",
                  line_color="black")
        self.figure = p
        self.legend = Div(text=legend_html([("line", "black", "the ellipse tau<sup>T</sup> W tau = 1"),
                                            ("&#9675;", "#d62728", "the chosen torque"),
                                            ("&#9733;", "#ff7f0e", "the torque at Psi_max"),
                                            ("&#9670;", "#e377c2", "the torque at Omega_max")], width), width=width)

    def show(self, view):
        e, key = view.ellipse, view.settings.colour
        image = e.images[key]
        dx, dy = e.x[1] - e.x[0], e.y[1] - e.y[0]
        put(self.src["image"], image=[image], x=[e.x[0] - dx / 2], y=[e.y[0] - dy / 2],
            dw=[e.x[-1] - e.x[0] + dx], dh=[e.y[-1] - e.y[0] + dy])
        finite = image[np.isfinite(image)]
        self.mapper.low, self.mapper.high = (float(finite.min()), float(finite.max())) if finite.size else (0, 1)
        put(self.src["boundary"], x=e.boundary[:, 0], y=e.boundary[:, 1])
        for name, p in e.markers.items():
            put(self.src[name], **(dict(x=[p[0]], y=[p[1]]) if np.all(np.isfinite(p)) else dict(x=[], y=[])))
        put(self.src["chosen"], x=[view.point[0]], y=[view.point[1]])
        self.figure.title.text = f"torque ellipse, scenario {view.settings.scenario}, coloured by {COLOURS[key]} [W/s]"
        self.figure.xaxis.axis_label, self.figure.yaxis.axis_label = e.axes


class WrenchFigure:
    """One 2-D projection (of :data:`~.drawing.PROJECTIONS`) of the object wrenches reached."""

    def __init__(self, width=500, height=330):
        from bokeh.models import ColumnDataSource, Div
        from bokeh.plotting import figure

        self.src = {part: ColumnDataSource(dict(x=[], y=[])) for part in ("cloud", "outline", "point")}
        p = figure(width=width, height=height, title="", tools="pan,wheel_zoom,reset,save", name="wrench_fig")
        p.scatter("x", "y", source=self.src["cloud"], size=4, fill_alpha=0.3, line_alpha=0, fill_color="#1f77b4")
        p.line("x", "y", source=self.src["outline"], line_color="black", line_width=1.5)
        p.scatter("x", "y", source=self.src["point"], size=11, fill_color="white", line_color="#d62728",
                  line_width=3)
        self.figure = p
        self.legend = Div(text=legend_html([("&#9679;", "#1f77b4", "reached on the torque ellipse (its grid)"),
                                            ("line", "black", "ellipsoid image (compute_ellipsoid; scenarios 1, 3)"),
                                            ("&#9675;", "#d62728", "at the chosen torque")], width), width=width)

    def show(self, view, projection):
        i, j = PROJECTIONS[projection]
        e = view.ellipse
        cloud = e.wrenches[::max(1, len(e.wrenches) // CLOUD_POINTS)]
        put(self.src["cloud"], x=cloud[:, i], y=cloud[:, j])
        outline = (np.zeros((0, 2)) if e.wrench_ellipsoid is None else
                   ellipse_outline(e.wrench_ellipsoid.center, e.wrench_ellipsoid.generator, i, j))
        put(self.src["outline"], x=outline[:, 0], y=outline[:, 1])
        put(self.src["point"], x=[view.wrench[i]], y=[view.wrench[j]])
        self.figure.title.text = f"object wrenches reached, scenario {view.settings.scenario}: {wrench_note(e)}"
        self.figure.xaxis.axis_label, self.figure.yaxis.axis_label = WRENCH_NAMES[i], WRENCH_NAMES[j]


def wrench_note(ellipse):
    """The dimension of the reached wrenches, in words (one frictionless contact: a segment)."""
    W = ellipse.wrenches
    if not W.size:
        return "none"
    scale = np.abs(W).max(axis=0)                         # each coordinate in its own unit (N, N m)
    s = np.linalg.svd(W[:, scale > 0] / scale[scale > 0], compute_uv=False) if np.any(scale > 0) else [0.0]
    rank = int(np.sum(s > 1e-9 * s[0])) if s[0] > 0 else 0
    return {0: "a point", 1: "a segment (1-D)", 2: "a planar set (2-D)"}.get(rank, "a 3-D set")
