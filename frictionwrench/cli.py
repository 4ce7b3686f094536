"""The ``frictionwrench`` command line. JSON keys and option names are a fixed contract."""

import argparse
import json
import sys

from . import __version__
from .commands import continuation, maxima, reproduce, solve, sweep, wrenchset
from .commands import optimize
from .errors import FrictionWrenchError, SolverError

#: subcommand modules, in the order of ``frictionwrench --help``
COMMANDS = [solve, maxima, sweep, reproduce, continuation, wrenchset]
COMMANDS.append(optimize)

#: options whose value may start with a minus sign (``--tau -0.05,0.01``)
VALUE_OPTIONS = {"--joints", "--tau", "--base", "--mu", "--tau-max", "--tau-min", "--grid"}


def build_parser():
    parser = argparse.ArgumentParser(
        prog="frictionwrench",
        description="Contact forces of a snake robot pushing an object with bounded wheel friction.")
    parser.add_argument("--version", action="version", version=f"frictionwrench {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        command.add_parser(sub)
    return parser


def _join_negative_values(argv):
    """``--tau -0.05,0.01`` -> ``--tau=-0.05,0.01`` so argparse does not read an option."""
    out, i = [], 0
    while i < len(argv):
        if argv[i] in VALUE_OPTIONS and i + 1 < len(argv) and argv[i + 1].startswith("-"):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


def main(argv=None):
    args = build_parser().parse_args(_join_negative_values(sys.argv[1:] if argv is None else list(argv)))
    try:
        out = args.func(args)
    except SolverError as exc:
        print(f"frictionwrench: solver failure: {exc}", file=sys.stderr)
        return 3
    except FrictionWrenchError as exc:
        print(f"frictionwrench: error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(out, indent=2) if args.json else out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
