"""Exceptions of frictionwrench: one root class, a few specific subclasses."""


class FrictionWrenchError(Exception):
    """Root of every error raised by frictionwrench."""


class InputError(FrictionWrenchError, ValueError):
    """An argument has the wrong shape, type or value; the message names it."""


class ProblemFileError(InputError):
    """A problem file is missing, unknown or malformed; the message names the key."""


class OutputError(FrictionWrenchError, OSError):
    """An output file cannot be written (bad path, read-only folder, full disk, file-size limit);
    the message names the file. Nothing is left half-written."""


class MissingDependency(FrictionWrenchError, ImportError):
    """An optional package is not installed; the message says which extra installs it."""


class SolverNotAvailable(MissingDependency):
    """A backend was asked for whose package is not installed."""


class SolverError(FrictionWrenchError, RuntimeError):
    """A solver failed; ``status`` and ``residual`` say how."""

    def __init__(self, message, status=None, residual=None):
        super().__init__(message)
        self.status = status
        self.residual = residual


class WorkerLost(FrictionWrenchError, RuntimeError):
    """A worker process of a study ended before returning its result (killed, out of memory)."""


def install_hint(extra):
    """How to install an optional extra, as the README installs it (from the source folder)."""
    return f'pip install ".[{extra}]" (in the frictionwrench source folder)'


class FrictionWrenchWarning(UserWarning):
    """Input that is valid but probably not what was meant (the command line prints it on stderr)."""
