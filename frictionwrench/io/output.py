"""Writing results: atomic files (temporary name, then rename) and run metadata.

Every writer of frictionwrench (sweep CSVs, figures, summaries) goes through
:func:`atomic_path`, so an interrupted run never leaves a truncated file under the
final name, and describes its run with :func:`run_metadata`.
"""

import contextlib
import json
import os
import platform
import sys
import tempfile
import time
from importlib import metadata
from pathlib import Path

import numpy as np

#: packages whose versions are recorded beside every result
DEPENDENCIES = ("numpy", "scipy", "numba", "matplotlib")


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; rename it to ``path`` only if the block succeeds.

    On an exception (or an interrupt) the temporary file is removed and ``path`` is
    left as it was.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())     # mkstemp makes 0600 files; give the usual permissions
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.remove(tmp)
        raise


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path, text):
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        Path(tmp).write_text(text)
    return Path(path)


def versions():
    """Versions of Python, frictionwrench and its dependencies (``None`` if absent)."""
    out = {"python": platform.python_version()}
    for name in ("frictionwrench",) + DEPENDENCIES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    from .. import __version__

    out["frictionwrench"] = __version__  # the imported copy, which may not be the installed one
    return out


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    return value


def run_metadata(problem, options, run_time):
    """JSON-ready description of a run: the problem, the options, versions and run time (s).

    ``problem`` is a :class:`~frictionwrench.io.Problem`; its file's text is included so
    a result can be traced even if the file changes later.
    """
    source = Path(problem.source)
    return _jsonable({
        "problem": {"name": problem.name, "description": problem.description, "source": str(source),
                    "toml": source.read_text() if source.is_file() else None},
        "options": options,
        "versions": versions(),
        "run_time": float(run_time),
        "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "command": sys.argv if sys.argv and sys.argv[0] else None,
    })


def write_json(path, data):
    """Write ``data`` as indented JSON, atomically."""
    return write_text(path, json.dumps(_jsonable(data), indent=2) + "\n")
