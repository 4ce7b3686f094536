"""Explore one posture in the browser or a notebook (docs/explore.md).

``frictionwrench explore`` serves a page on 127.0.0.1 (:func:`serve`) with sliders for the joint
angles, the friction coefficients, the scenario and the torque direction; :func:`explore_widget`
shows the same page in a notebook. The numbers come from :class:`Explorer` (the library's public
calls); :mod:`.page` draws them with Bokeh, which is imported only by the page.
"""

from .numbers import COLOURS, Explorer, Settings, View
from .server import serve
from .widget import explore_widget

__all__ = ["Explorer", "Settings", "View", "COLOURS", "serve", "explore_widget"]
