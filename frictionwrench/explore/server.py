"""Serve the explorer's page on the loopback interface (``frictionwrench explore``).

A Bokeh server bound to 127.0.0.1 only: every browser tab gets its own :class:`~.page.Page` over
one shared :class:`~.numbers.Explorer` (its caches serve every tab). Bokeh's scripts come from the
server itself (``/static``), never from a CDN.
"""

import socket
import sys

from .numbers import Explorer

HOST = "127.0.0.1"


def free_port():
    """A TCP port of the loopback interface that is free now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((HOST, 0))
        return s.getsockname()[1]


def make_server(explorer, port=0, io_loop=None):
    """A Bokeh ``Server`` of ``explorer``'s page on ``127.0.0.1:port`` (0: a free port), not started."""
    from .page import build_page, require_bokeh

    require_bokeh()
    from bokeh.application import Application
    from bokeh.application.handlers.function import FunctionHandler
    from bokeh.server.server import Server

    def document(doc):
        page = build_page(explorer)
        doc.add_root(page.layout)
        doc.title = f"frictionwrench explore: {explorer.name}"

    port = free_port() if port == 0 else port
    return Server({"/": Application(FunctionHandler(document))}, address=HOST, port=port, io_loop=io_loop,
                  allow_websocket_origin=[f"{HOST}:{port}", f"localhost:{port}"], num_procs=1)


def serve(problem, *, name=None, port=5006, open_browser=True, announce=None):
    """Serve the page of ``problem`` until interrupted (Ctrl-C); ``announce(url)`` is called once
    the server listens (default: print the address on stderr)."""
    explorer = Explorer(problem, name)
    explorer.view(explorer.defaults())           # compiles the kernels before the first page asks
    try:
        server = make_server(explorer, port)
    except OSError as exc:
        from ..errors import InputError

        raise InputError(f"--port {port}: cannot listen on {HOST}:{port}: {exc.strerror or exc}") from None
    url = f"http://{HOST}:{server.port}/"
    server.start()
    (announce or (lambda u: print(f"frictionwrench: serving {u} (Ctrl-C stops it)", file=sys.stderr,
                                  flush=True)))(url)
    if open_browser:
        server.io_loop.add_callback(_open, url)
    try:
        server.io_loop.start()
    finally:
        server.stop()
    return url


def _open(url):
    import webbrowser

    webbrowser.open_new_tab(url)
