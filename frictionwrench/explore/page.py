"""The explorer's page: Bokeh widgets over an :class:`~.numbers.Explorer` (docs/explore.md).

:func:`build_page` returns a :class:`Page`; every control's change calls :meth:`Page.update`,
which asks the explorer for the :class:`~.numbers.View` of the new settings and shows it in the
figures of :mod:`.figures` and in the numbers' table. The same layout serves a browser
(:mod:`.server`) and a notebook (:mod:`.widget`). Bokeh ships its scripts inside its package and
the server serves them itself, so the page works without internet access.
"""

import base64
import html
from dataclasses import replace

import numpy as np

from ..errors import FrictionWrenchError, MissingDependency, install_hint
from .drawing import PROJECTIONS, WRENCH_NAMES
from .figures import EllipseFigure, SnakeFigure, WrenchFigure
from .numbers import COLOURS
from .report import SCENARIOS, commands, table_html, to_json

#: the friction controls: (setting of :class:`~.numbers.Settings`, title, highest value, step);
#: a friction model with more coefficients adds its lines here and its fields to Settings
FRICTION_CONTROLS = (
    ("mu", "mu_s: wheels' lateral friction (scenario 2)", 0.5, 0.005),
    ("mu_object", "mu_o: friction at the object contact", 2.0, 0.01),
)

#: copy the commands to the clipboard; where the browser refuses (no secure context), say so
COPY_JS = """
const text = area.value;
const done = (ok) => { button.label = ok ? "Copied" : "Select the commands below and copy them"; };
if (navigator.clipboard && window.isSecureContext) {
  navigator.clipboard.writeText(text).then(() => done(true), () => done(false));
} else { done(false); }
"""


def require_bokeh():
    """Bokeh, or a :class:`~frictionwrench.errors.MissingDependency` naming the extra that installs it."""
    try:
        import bokeh  # noqa: F401
    except ImportError as exc:
        raise MissingDependency(f"the explorer needs Bokeh (not installed); install it with: "
                                f"{install_hint('explore')}") from exc


class Page:
    """The widgets and figures of one page (one browser tab or one notebook widget); ``view`` is the
    :class:`~.numbers.View` it shows, ``layout`` its Bokeh root."""

    def __init__(self, explorer, settings=None):
        require_bokeh()
        self.explorer = explorer
        self.settings = settings or explorer.defaults()
        self._controls()
        obstacles = any(ct.touches == "obstacle" for ct in explorer.problem.task.contacts)
        self.snake, self.ellipse, self.wrenches = SnakeFigure(obstacles), EllipseFigure(), WrenchFigure()
        self.layout = self._layout()
        self.view = None
        self.update()
        self.settings = replace(self.settings, direction_deg=self.view.direction_deg)
        self.direction.value = round(self.view.direction_deg % 360, 1)
        for widget in self._inputs:
            widget.on_change("value" if hasattr(widget, "value") else "active", self._changed)
        self.projection.on_change("active", lambda attr, old, new: self.wrenches.show(self.view, new))

    # -- controls ------------------------------------------------------------------------
    def _controls(self):
        from bokeh.models import Button, CustomJS, Div, RadioButtonGroup, Slider, TextAreaInput

        s, (lo, hi) = self.settings, self.explorer.limits
        self.joints = [Slider(start=float(lo[i]), end=float(hi[i]), value=v, step=1.0, name=f"phi_{i + 1}",
                              css_classes=[f"fw-phi_{i + 1}"],
                              title=f"phi_{i + 1} [deg]: joint between links {i + 1} and {i + 2}")
                       for i, v in enumerate(s.joints_deg)]
        self.friction = {key: Slider(start=0.0, end=max(top, 2.0 * getattr(s, key)), value=getattr(s, key),
                                     step=step, title=title, name=key, css_classes=[f"fw-{key}"])
                         for key, title, top, step in FRICTION_CONTROLS}
        self.scenario = RadioButtonGroup(labels=list(SCENARIOS.values()), active=s.scenario - 1, name="scenario")
        self.direction = Slider(start=0.0, end=360.0, value=0.0, step=0.5, name="direction",
                                css_classes=["fw-direction"], title="torque direction [deg] in the torque plane")
        self.colour = RadioButtonGroup(labels=list(COLOURS.values()), active=list(COLOURS).index(s.colour),
                                       name="colour")
        self.projection = RadioButtonGroup(labels=[f"{WRENCH_NAMES[i]} - {WRENCH_NAMES[j]}" for i, j in PROJECTIONS],
                                           active=0, name="projection")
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

    def _layout(self):
        from bokeh.layouts import column, row
        from bokeh.models import Div

        intro = Div(text=f"<h3 style='margin:0'>frictionwrench explore: {html.escape(self.explorer.name)}</h3>"
                         "<p style='margin:2px 0;font-size:12px'>Move a slider: the posture, the forces at the "
                         "chosen torque, the torque ellipse and the reachable object wrenches update. Units: "
                         "m, N, N m, W/s; hover over an arrow or the ellipse for its value.</p>", width=420)
        controls = column(intro, *self.joints, *self.friction.values(), Div(text="<b>scenario</b>"), self.scenario,
                          self.direction, row(self.at_psi, self.at_omega), Div(text="<b>colour the ellipse by</b>"),
                          self.colour, self.copy, self.command, self.download, self.numbers, width=430)
        wrench_side = column(Div(text="<b>projection of the object wrenches</b>"), self.projection,
                             self.wrenches.legend, width=440)
        figures = column(row(column(self.snake.figure, self.snake.legend), column(self.ellipse.figure,
                                                                                self.ellipse.legend)),
                         row(self.wrenches.figure, wrench_side))
        return row(controls, figures, name="page")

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
        view = self.view = self.explorer.view(self.settings)
        self.snake.show(view)
        self.ellipse.show(view)
        self.wrenches.show(view, self.projection.active)
        name = self.explorer.name
        self.command.value = commands(view, name)
        payload = base64.b64encode(to_json(view, name).encode()).decode()
        self.download.text = (f'<a id="download-json" download="frictionwrench-explore.json" '
                              f'href="data:application/json;base64,{payload}">Download the numbers (JSON)</a>')
        s = view.settings
        joints = ",".join(f"{v:g}" for v in s.joints_deg)
        self.numbers.text = (f"<span id='settings' data-joints='{joints}' data-scenario='{s.scenario}' "
                             f"data-mu='{s.mu!r}' data-mu-object='{s.mu_object!r}'></span>" + table_html(view))


def build_page(explorer, settings=None):
    """A :class:`Page` of ``explorer`` (its ``layout`` is the Bokeh root)."""
    return Page(explorer, settings)
