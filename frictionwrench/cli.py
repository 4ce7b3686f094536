"""The ``frictionwrench`` command line. JSON keys and option names are a fixed contract.

Exit codes: 0 done, 1 an internal error (a bug: a message, no traceback unless
``--traceback`` or ``FRICTIONWRENCH_TRACEBACK=1``), 2 bad input or an output that cannot
be written (the message names the argument or file), 3 a solver failure, 130 interrupted
(Ctrl-C), 141 stdout closed early (``... | head``, as a process ended by SIGPIPE).
"""

import argparse
import importlib
import os
import sys
import warnings

from ._version import __version__
from .errors import FrictionWrenchError, FrictionWrenchWarning, SolverError

#: subcommand modules (``frictionwrench.commands.<name>``), in the order of ``frictionwrench --help``
COMMANDS = ["solve", "maxima", "sweep", "reproduce", "continuation", "wrenchset", "fc", "optimize", "simulate", "explore"]

#: options whose value may start with a minus sign (``--tau -0.05,0.01``)
VALUE_OPTIONS = {"--joints", "--tau", "--base", "--mu", "--tau-max", "--tau-min", "--grid", "--mu-grid"}

#: environment variable that makes an internal error print its traceback
TRACEBACK_ENV = "FRICTIONWRENCH_TRACEBACK"


class HelpFormatter(argparse.HelpFormatter):
    """Adds ``(default: ...)`` to every option with a default that its help does not state."""

    def _get_help_string(self, action):
        text = action.help or ""
        if ("default" not in text and action.default not in (None, False, argparse.SUPPRESS)
                and action.option_strings):
            text += " (default: %(default)s)"
        return text


def build_parser():
    parser = argparse.ArgumentParser(
        prog="frictionwrench", formatter_class=HelpFormatter,
        description="Contact forces of a snake robot pushing an object with bounded wheel friction.")
    parser.add_argument("--version", action="version", version=f"frictionwrench {__version__}")
    parser.add_argument("--traceback", action="store_true",
                        help=f"print the traceback of an internal error (or set {TRACEBACK_ENV}=1)")
    sub = parser.add_subparsers(dest="command", required=True)
    for name in COMMANDS:
        importlib.import_module(f".commands.{name}", __package__).add_parser(sub)
    for p in sub.choices.values():
        p.formatter_class = HelpFormatter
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


def _error(message):
    print(f"frictionwrench: {message}", file=sys.stderr)


def _warn(message, category, *args, **kwargs):
    """Warnings of frictionwrench as one line on stderr (no source line); others as Python shows them."""
    if issubclass(category, FrictionWrenchWarning):
        _error(f"warning: {message}")
    else:
        warnings._showwarnmsg_impl(warnings.WarningMessage(message, category, *args, **kwargs))


def _quiet_stdout():
    """After a closed pipe: point stdout at /dev/null so the interpreter's last flush is silent."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):   # not a real file (a test's capture)
        pass


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--traceback" in argv or os.environ.get(TRACEBACK_ENV, "") not in ("", "0")
    argv = [a for a in argv if a != "--traceback"]     # accepted anywhere on the line
    try:    # (the commands import numpy, scipy and numba: a Ctrl-C during those imports is caught too)
        args = build_parser().parse_args(_join_negative_values(argv))
        with warnings.catch_warnings():
            warnings.simplefilter("always", FrictionWrenchWarning)
            warnings.showwarning = _warn
            out = args.func(args)
        from .io.output import dumps

        sys.stdout.write((dumps(out) if args.json else str(out)) + "\n")
        sys.stdout.flush()
    except KeyboardInterrupt:
        progress = sys.modules.get(f"{__package__}.commands._progress")
        if progress is not None and progress.ProgressBar.open_line:      # end the progress bar's line first
            sys.stderr.write("\n")
        _error("interrupted")
        return 130
    except BrokenPipeError:
        _quiet_stdout()
        return 141
    except SolverError as exc:
        _error(f"solver failure: {exc}")
        return 3
    except FrictionWrenchError as exc:
        _error(f"error: {exc}")
        return 2
    except Exception as exc:   # the last resort: a bug must not show a user a traceback
        if debug:
            raise
        _error(f"internal error: {type(exc).__name__}: {exc}\n  this is a bug of frictionwrench {__version__}; "
               f"please report it with the command line. Rerun with --traceback (or {TRACEBACK_ENV}=1) "
               "to see where it happened.")
        return 1
    return getattr(args, "exit_code", 0)   # a command that printed a failed result sets 3


if __name__ == "__main__":
    sys.exit(main())
