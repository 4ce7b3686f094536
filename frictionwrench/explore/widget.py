"""The explorer's page in a Jupyter notebook: the same Bokeh layout as an ipywidget (jupyter_bokeh).

The widget's controls call back into the notebook's kernel, as the page's call back into the
server; it shows in JupyterLab and Notebook 7 where ``jupyter_bokeh`` is installed (the
``explore`` extra installs it with ipywidgets).
"""

from pathlib import Path

from ..errors import MissingDependency, install_hint
from .numbers import Explorer
from .page import build_page


def explore_widget(problem="reyes2017", *, name=None, **settings):
    """The page of ``problem`` (a name, a path or a :class:`~frictionwrench.Problem`) as a widget.

    ``settings`` are fields of :class:`~frictionwrench.explore.Settings` to open with (for example
    ``joints_deg=(40, -70), scenario=3``). Returns a ``jupyter_bokeh.BokehModel``; its ``page``
    attribute is the :class:`~frictionwrench.explore.page.Page` (its ``view`` the numbers shown).
    """
    try:
        from jupyter_bokeh.widgets import BokehModel
    except ImportError as exc:
        raise MissingDependency("the explorer's notebook widget needs ipywidgets and jupyter_bokeh (not "
                                f"installed); install them with: {install_hint('explore')}") from exc
    if isinstance(problem, (str, Path)):
        from .. import load_problem

        name, problem = name or str(problem), load_problem(problem)
    explorer = Explorer(problem, name)
    page = build_page(explorer, explorer.defaults(**settings))
    widget = BokehModel(page.layout)
    widget.page = page
    return widget
