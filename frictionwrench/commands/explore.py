"""``frictionwrench explore``: a page on 127.0.0.1 with sliders over one posture (docs/explore.md)."""

import argparse

from ..io import load_problem


def port(text):
    if not text.isdigit() or not 0 <= int(text) <= 65535:
        raise argparse.ArgumentTypeError(f"must be a TCP port 0..65535 (0: any free port), got {text!r}")
    return int(text)


def add_parser(sub):
    p = sub.add_parser("explore", help="explore a posture in the browser: sliders for the joints, the friction, "
                                       "the scenario and the torque")
    p.add_argument("--problem", default="reyes2017", help="problem name or path to a TOML file (default: %(default)s)")
    p.add_argument("--port", type=port, default=5006, help="TCP port on 127.0.0.1 (0: any free port)")
    p.add_argument("--no-browser", action="store_true", help="serve only: do not open a browser tab")
    p.set_defaults(func=run, json=False)


def run(args):
    problem = load_problem(args.problem)
    from ..explore.server import serve      # imports Bokeh (the "explore" extra) only here

    try:
        url = serve(problem, name=args.problem, port=args.port, open_browser=not args.no_browser)
    except KeyboardInterrupt:              # Ctrl-C is how a server stops: not an error
        return "frictionwrench: stopped"
    return f"frictionwrench: stopped serving {url}"
