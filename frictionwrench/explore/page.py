"""The explorer's page: Bokeh widgets and figures over an :class:`~.numbers.Explorer` (docs/explore.md).

:func:`build_page` returns the page's layout; every control's change calls :meth:`Page.update`,
which asks the explorer for the :class:`~.numbers.View` of the new settings and moves the data
into the figures' sources. The same layout serves a browser (:mod:`.server`) and a notebook
(:mod:`.widget`). Bokeh ships its scripts inside its package and the server serves them itself,
so the page works without internet access.
"""

import base64
import html
from dataclasses import replace

import numpy as np

from ..errors import FrictionWrenchError

from .drawing import PROJECTIONS, WRENCH_NAMES, ellipse_outline, snake_drawing
from .numbers import COLOURS
from .report import SCENARIOS, commands, table_html, to_json

#: the friction controls: (setting of :class:`~.numbers.Settings`, title, highest value, step);
#: a friction model with more coefficients adds its lines here and its fields to Settings
FRICTION_CONTROLS = (
    ("mu", "mu_s: wheels' lateral friction (scenario 2)", 0.5, 0.005),
    ("mu_object", "mu_o: friction at the object contact", 2.0, 0.01),
)

#: most points of the reached-wrench clouds drawn (every k-th grid point: the browser draws each)
CLOUD_POINTS = 400

COLOURS_OF = {"contact": "#d62728", "obstacle": "#9467bd", "wheel": "#2ca02c"}

#: copy the command to the clipboard; where the browser refuses (no secure context), select it
COPY_JS = """
const text = area.value;
const done = (ok) => { button.label = ok ? "Copied" : "Select the text below and copy it"; };
if (navigator.clipboard && window.isSecureContext) {
  navigator.clipboard.writeText(text).then(() => done(true), () => done(false));
} else { done(false); }
"""


def _require_bokeh():
    try:
        import bokeh  # noqa: F401
    except ImportError as exc:
        from ..errors import MissingDependency, install_hint

        raise MissingDependency(f"the explorer needs Bokeh (not installed); install it with: "
                                f"{install_hint('explore')}") from exc


class Page:
    """The widgets, figures and sources of one page (one browser tab or one notebook widget)."""

    def __init__(self, explorer, settings=None):
        _require_bokeh()
        self.explorer = explorer
        self.settings = settings or explorer.defaults()
        self._controls()
        self._figures()
        self.layout = self._layout()
        self.view = None
        self.update()
        self.settings = replace(self.settings, direction_deg=self.view.direction_deg)
        self.direction.value = round(self.view.direction_deg % 360, 1)
        for widget in self._inputs:
            widget.on_change("value" if hasattr(widget, "value") else "active", self._changed)

    # -- controls ------------------------------------------------------------------------
    def _controls(self):
        from bokeh.models import Button, CustomJS, Div, RadioButtonGroup, Slider, TextAreaInput

        s, (lo, hi) = self.settings, self.explorer.limits
        self.joints = [Slider(start=float(lo[i]), end=float(hi[i]), value=v, step=1.0, name=f"phi_{i + 1}",
                              css_classes=[f"fw-phi_{i + 1}"],
                              title=f"phi_{i + 1} [deg]: joint between links {i + 1} and {i + 2}")
                       for i, v in enumerate(s.joints_deg)]
        self.friction = {key: Slider(start=0.0, end=max(top, 2.0 * getattr(s, key)), value=getattr(s, key),
                                     step=step, title=title, name=key)
                         for key, title, top, step in FRICTION_CONTROLS}
        self.scenario = RadioButtonGroup(labels=list(SCENARIOS.values()), active=s.scenario - 1, name="scenario")
        self.direction = Slider(start=0.0, end=360.0, value=0.0, step=0.5, name="direction",
                                title="torque direction [deg] in the torque plane")
        self.colour = RadioButtonGroup(labels=list(COLOURS.values()), active=list(COLOURS).index(s.colour),
                                       name="colour")
        self.at_psi = Button(label="torque at Psi_max", name="at_psi", width=150)
        self.at_omega = Button(label="torque at Omega_max", name="at_omega", width=150)
        self.at_psi.on_click(lambda: self._at("Psi_max"))
        self.at_omega.on_click(lambda: self._at("Omega_max"))
        self.command = TextAreaInput(value="", name="command", width=420, rows=5,
                                     stylesheets=[":host textarea {font-family: monospace; font-size: 11px}"])
        self.copy = Button(label="Copy the frictionwrench commands", name="copy", button_type="primary", width=260)
        self.copy.js_on_click(CustomJS(args=dict(area=self.command, button=self.copy), code=COPY_JS))
        # fixed sizes: a Div whose size changes makes the browser lay out the whole page again
        self.download = Div(text="", name="download", width=420, height=22)
        self.numbers = Div(text="", name="numbers", width=420, height=560, css_classes=["fw-numbers"],
                           styles={"overflow-y": "auto"})
        self._inputs = self.joints + list(self.friction.values()) + [self.scenario, self.direction, self.colour]

    def _at(self, which):
        p = self.view.ellipse.markers[which]
        if np.all(np.isfinite(p)):
            self.direction.value = round(float(np.degrees(np.arctan2(p[1], p[0]))) % 360, 3)

    def current(self):
        """The :class:`~.numbers.Settings` the controls show."""
        return replace(self.settings, joints_deg=tuple(float(w.value) for w in self.joints),
                       scenario=self.scenario.active + 1, direction_deg=float(self.direction.value),
                       colour=list(COLOURS)[self.colour.active],
                       **{key: float(w.value) for key, w in self.friction.items()})

    # -- figures -------------------------------------------------------------------------
    def _figures(self):
        from bokeh.models import ColumnDataSource

        self.src = {name: ColumnDataSource(data) for name, data in {
            "links": dict(x=[], y=[]), "object": dict(x=[], y=[], r=[]), "com": dict(x=[], y=[]),
            "bar": dict(x0=[], y0=[], x1=[], y1=[]), "image": dict(image=[], x=[], y=[], dw=[], dh=[]),
            "boundary": dict(x=[], y=[]), "Psi_max": dict(x=[], y=[]), "Omega_max": dict(x=[], y=[]),
            "chosen": dict(x=[], y=[]), "numbers": dict(x=[], y=[], text=[]),
        }.items()}
        for kind in COLOURS_OF:
            self.src[kind] = ColumnDataSource(dict(x0=[], y0=[], x1=[], y1=[], force=[], name=[]))
        for i, _ in enumerate(PROJECTIONS):
            for part in ("cloud", "outline", "point"):
                self.src[f"w{i}-{part}"] = ColumnDataSource(dict(x=[], y=[]))
        self.snake_fig = self._snake_figure()
        self.ellipse_fig = self._ellipse_figure()
        self.wrench_figs = [self._wrench_figure(i, j, k) for k, (i, j) in enumerate(PROJECTIONS)]

    def _snake_figure(self):
        from bokeh.models import Arrow, HoverTool, Label, VeeHead
        from bokeh.plotting import figure

        p = figure(width=500, height=470, match_aspect=True, title="posture and forces at the chosen torque",
                   x_axis_label="x [m]", y_axis_label="y [m]", tools="pan,wheel_zoom,reset,save", name="snake_fig")
        p.circle("x", "y", radius="r", source=self.src["object"], fill_color="#c7c7c7", fill_alpha=0.5,
                 line_color="#7f7f7f", legend_label="object (disc about its COM)")
        p.line("x", "y", source=self.src["links"], line_width=7, line_color="#1f77b4", legend_label="snake")
        p.scatter("x", "y", source=self.src["links"], size=8, fill_color="white", line_color="#1f77b4")
        p.text("x", "y", text="text", source=self.src["numbers"], text_font_size="11px", text_color="#1f77b4",
               x_offset=4, y_offset=-4)
        p.scatter("x", "y", source=self.src["com"], marker="x", size=12, line_width=2, line_color="black",
                  legend_label="snake's COM")
        labels = {"contact": "force on the object (contact)", "obstacle": "obstacle's force on the snake",
                  "wheel": "ground's force on a wheel"}
        obstacles = any(ct.touches == "obstacle" for ct in self.explorer.problem.task.contacts)
        for kind, colour in COLOURS_OF.items():
            if kind == "obstacle" and not obstacles:
                continue
            seg = p.segment("x0", "y0", "x1", "y1", source=self.src[kind], line_color=colour, line_width=3,
                            legend_label=labels[kind])
            p.add_layout(Arrow(end=VeeHead(size=10, fill_color=colour, line_color=colour), line_alpha=0,
                               source=self.src[kind], x_start="x0", y_start="y0", x_end="x1", y_end="y1"))
            p.add_tools(HoverTool(renderers=[seg], tooltips=[("", "@name"), ("force", "@force{0.0000} N")]))
        p.segment("x0", "y0", "x1", "y1", source=self.src["bar"], line_color="black", line_width=2,
                  legend_label="scale bar (every arrow on this scale)")
        self.bar_label = Label(x=0, y=0, text="", text_font_size="11px", x_offset=4, y_offset=-6)
        p.add_layout(self.bar_label)
        _legend_below(p)
        return p

    def _ellipse_figure(self):
        from bokeh.models import ColorBar, LinearColorMapper
        from bokeh.palettes import Viridis256
        from bokeh.plotting import figure

        p = figure(width=470, height=470, title="", tools="pan,wheel_zoom,reset,save,hover", name="ellipse_fig",
                   tooltips=[("value", "@image{0.0000} W/s")])
        self.mapper = LinearColorMapper(palette=Viridis256, nan_color=(0, 0, 0, 0))
        p.image("image", "x", "y", "dw", "dh", source=self.src["image"], color_mapper=self.mapper)
        p.add_layout(ColorBar(color_mapper=self.mapper, title="W/s", width=10), "right")
        p.line("x", "y", source=self.src["boundary"], line_color="black", legend_label="tau^T W tau = 1")
        p.scatter("x", "y", source=self.src["chosen"], size=13, fill_color="white", line_color="#d62728",
                  line_width=3, legend_label="the chosen torque")
        p.scatter("x", "y", source=self.src["Psi_max"], marker="star", size=17, fill_color="#ff7f0e",
                  line_color="black", legend_label="torque at Psi_max")
        p.scatter("x", "y", source=self.src["Omega_max"], marker="diamond", size=15, fill_color="#e377c2",
                  line_color="black", legend_label="torque at Omega_max")
        _legend_below(p)
        return p

    def _wrench_figure(self, i, j, k):
        from bokeh.plotting import figure

        p = figure(width=325, height=300, title="", x_axis_label=WRENCH_NAMES[i], y_axis_label=WRENCH_NAMES[j],
                   tools="pan,wheel_zoom,reset,save", name=f"wrench_fig_{k}")
        legend = (lambda text: {"legend_label": text}) if k == 0 else (lambda text: {})  # one legend for the three
        p.scatter("x", "y", source=self.src[f"w{k}-cloud"], size=3, fill_alpha=0.25, line_alpha=0,
                  fill_color="#1f77b4", **legend("reached (grid of torques)"))
        p.line("x", "y", source=self.src[f"w{k}-outline"], line_color="black", line_width=1.5,
               **legend("ellipsoid image (compute_ellipsoid)"))
        p.scatter("x", "y", source=self.src[f"w{k}-point"], size=10, fill_color="white", line_color="#d62728",
                  line_width=3, **legend("at the chosen torque"))
        if k == 0:
            p.legend.location, p.legend.label_text_font_size = "top_left", "9px"
            p.legend.background_fill_alpha, p.legend.border_line_alpha = 0.5, 0
        return p

    def _layout(self):
        from bokeh.layouts import column, row
        from bokeh.models import Div

        intro = Div(text=f"<h3 style='margin:0'>frictionwrench explore: {self.explorer.name}</h3>"
                         "<p style='margin:2px 0;font-size:12px'>Move a slider: the posture, the forces at the "
                         "chosen torque, the torque ellipse and the reachable object wrenches update. Units: "
                         "m, N, N m, W/s.</p>", width=420)
        controls = column(intro, *self.joints, *self.friction.values(), Div(text="<b>scenario</b>"), self.scenario,
                          self.direction, row(self.at_psi, self.at_omega), Div(text="<b>colour the ellipse by</b>"),
                          self.colour, self.copy, self.command, self.download, self.numbers, width=430)
        return row(controls, column(row(self.snake_fig, self.ellipse_fig), row(*self.wrench_figs)), name="page")

    # -- updates -------------------------------------------------------------------------
    def _changed(self, attr, old, new):
        try:
            self.update()
        except FrictionWrenchError as exc:      # a solver failure or a bad value: say it on the page
            self.numbers.text = (f"<p id='error' style='color:#b00'>{html.escape(type(exc).__name__)}: "
                                 f"{html.escape(str(exc))}</p>")

    def update(self):
        """Recompute the view of the controls' settings and show it."""
        self.settings = self.current() if self.view is not None else self.settings
        view = self.explorer.view(self.settings)
        self.view = view
        self._show_snake(view)
        self._show_ellipse(view)
        self._show_wrenches(view)
        name = self.explorer.name
        self.command.value = commands(view, name)
        payload = base64.b64encode(to_json(view, name).encode()).decode()
        self.download.text = (f'<a id="download-json" download="frictionwrench-explore.json" '
                              f'href="data:application/json;base64,{payload}">Download the numbers (JSON)</a>')
        joints = ",".join(f"{v:g}" for v in view.settings.joints_deg)
        self.numbers.text = (f"<span id='settings' data-joints='{joints}' data-scenario='{view.settings.scenario}' "
                             f"data-mu='{view.settings.mu!r}' data-mu-object='{view.settings.mu_object!r}'></span>"
                             + table_html(view))

    def _show_snake(self, view):
        d = snake_drawing(view)
        self.src["links"].data = dict(x=d.joints[:, 0], y=d.joints[:, 1])
        middle = 0.5 * (d.joints[1:] + d.joints[:-1])
        self.src["numbers"].data = dict(x=middle[:, 0], y=middle[:, 1], text=[str(i + 1) for i in range(len(middle))])
        self.src["com"].data = dict(x=[d.com[0]], y=[d.com[1]])
        self.src["object"].data = dict(x=[d.object_center[0]], y=[d.object_center[1]], r=[d.object_radius])
        by_kind = {"force on the object (contact)": "contact", "obstacle's force on the snake": "obstacle",
                   "ground's force on a wheel": "wheel"}
        empty = dict(x0=[], y0=[], x1=[], y1=[], force=[], name=[])
        shown = {by_kind[a.label]: dict(x0=a.x0, y0=a.y0, x1=a.x1, y1=a.y1, force=a.force, name=a.name)
                 for a in d.arrows}
        for kind in COLOURS_OF:
            self.src[kind].data = shown.get(kind, empty)
        x_min, _, y_min, _ = d.extent
        length = d.scale * d.bar_force
        y_bar = y_min - 0.05 * (d.extent[1] - x_min)
        self.src["bar"].data = dict(x0=[x_min], y0=[y_bar], x1=[x_min + length], y1=[y_bar])
        self.bar_label.x, self.bar_label.y = x_min + length, y_bar
        self.bar_label.text = f"{d.bar_force:g} N" if d.bar_force > 0 else "no forces"

    def _show_ellipse(self, view):
        e, key = view.ellipse, view.settings.colour
        image = e.images[key]
        dx, dy = e.x[1] - e.x[0], e.y[1] - e.y[0]
        self.src["image"].data = dict(image=[image], x=[e.x[0] - dx / 2], y=[e.y[0] - dy / 2],
                                      dw=[e.x[-1] - e.x[0] + dx], dh=[e.y[-1] - e.y[0] + dy])
        finite = image[np.isfinite(image)]
        self.mapper.low, self.mapper.high = (float(finite.min()), float(finite.max())) if finite.size else (0, 1)
        self.src["boundary"].data = dict(x=e.boundary[:, 0], y=e.boundary[:, 1])
        for name, p in e.markers.items():
            self.src[name].data = dict(x=[p[0]], y=[p[1]]) if np.all(np.isfinite(p)) else dict(x=[], y=[])
        self.src["chosen"].data = dict(x=[view.point[0]], y=[view.point[1]])
        self.ellipse_fig.title.text = (f"torque ellipse, scenario {view.settings.scenario}, coloured by "
                                       f"{COLOURS[key]} [W/s]")
        self.ellipse_fig.xaxis.axis_label, self.ellipse_fig.yaxis.axis_label = e.axes

    def _show_wrenches(self, view):
        e = view.ellipse
        cloud = e.wrenches[::max(1, len(e.wrenches) // CLOUD_POINTS)]
        for k, (i, j) in enumerate(PROJECTIONS):
            self.src[f"w{k}-cloud"].data = dict(x=cloud[:, i], y=cloud[:, j])
            outline = (np.zeros((0, 2)) if e.wrench_ellipsoid is None else
                       ellipse_outline(e.wrench_ellipsoid.center, e.wrench_ellipsoid.generator, i, j))
            self.src[f"w{k}-outline"].data = dict(x=outline[:, 0], y=outline[:, 1])
            self.src[f"w{k}-point"].data = dict(x=[view.wrench[i]], y=[view.wrench[j]])
        self.wrench_figs[0].title.text = f"object wrenches reached, scenario {view.settings.scenario}"


def _legend_below(p):
    """Move the figure's legend under the plot, in two columns, so that it hides nothing."""
    legend = p.legend[0]
    p.center.remove(legend)
    legend.location, legend.orientation, legend.ncols = "center", "vertical", 2
    legend.label_text_font_size, legend.border_line_alpha = "10px", 0
    p.add_layout(legend, "below")


def build_page(explorer, settings=None):
    """A :class:`Page` of ``explorer`` (its ``layout`` is the Bokeh root)."""
    return Page(explorer, settings)
