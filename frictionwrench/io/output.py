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

from .._version import __version__
from ..errors import FrictionWrenchError, InputError, OutputError

#: packages whose versions are recorded beside every result
DEPENDENCIES = ("numpy", "scipy", "numba", "matplotlib")


def check_output_path(path, name="path", *, folder=False):
    """``path`` as a Path a file (or, with ``folder``, a folder) can be written to, checked
    before any computation; otherwise :class:`OutputError` (or :class:`InputError` for an
    empty name) naming ``name`` and the path.

    A file's path must not be an existing folder or special file (a device, a pipe), and
    the nearest existing folder above it must accept a new file (tried, so read-only
    mounts are caught as well as permissions); missing folders are created when writing.
    """
    if str(path).strip() == "":
        raise InputError(f"{name} must be a {'folder' if folder else 'file'} name, got an empty string")
    path = Path(path)
    if path.exists() or path.is_symlink():
        if folder and not path.is_dir():
            raise OutputError(f"{name} {str(path)!r} exists and is not a folder")
        if not folder and path.is_dir():
            raise OutputError(f"{name} {str(path)!r} is a folder; give a file name")
        if not folder and not path.is_file():
            raise OutputError(f"{name} {str(path)!r} exists and is not a regular file")
    above = path if folder and path.is_dir() else path.parent
    while not above.exists() and above != above.parent:
        above = above.parent
    if not above.is_dir():
        raise OutputError(f"{name} {str(path)!r}: {str(above)!r} is not a folder")
    try:
        with tempfile.TemporaryFile(dir=above):
            pass
    except OSError as exc:
        raise OutputError(f"{name} {str(path)!r}: cannot write into {str(above)!r}: "
                          f"{exc.strerror or exc}") from None
    return path


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; rename it to ``path`` only if the block succeeds.

    On an exception (or an interrupt) the temporary file is removed and ``path`` is
    left as it was. An :class:`OSError` (full disk, file-size limit, read-only folder)
    becomes an :class:`OutputError` naming ``path``.
    """
    path = Path(path)
    if path.exists() and not path.is_file():
        raise OutputError(f"cannot write {str(path)!r}: it exists and is not a regular file")
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
        os.close(fd)
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())     # mkstemp makes 0600 files; give the usual permissions
        os.replace(tmp, path)
    except BaseException as exc:
        if tmp is not None:
            with contextlib.suppress(FileNotFoundError):
                os.remove(tmp)
        if isinstance(exc, OSError) and not isinstance(exc, FrictionWrenchError):
            raise OutputError(f"cannot write {str(path)!r}: {exc.strerror or exc}; nothing was written") from exc
        raise


@contextlib.contextmanager
def output_lock(path, *companions):
    """Hold the lock of output ``path`` while a run writes it (and its work files): the sibling file
    ``.<name>.lock``, locked with ``flock`` (released by the system if the process dies, even by
    SIGKILL). A second run on the same output raises :class:`OutputError` at once instead of racing
    the first; under the lock the temporary ``.part`` files that a killed run left beside ``path``
    and ``companions`` (the JSON of a CSV) are removed."""
    import fcntl

    path = Path(path)
    lock = path.parent / f".{path.name}.lock"
    lock.parent.mkdir(parents=True, exist_ok=True)
    while True:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o666 & ~_umask())
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise OutputError(f"{str(path)!r} is being written by another frictionwrench run (it holds "
                              f"{str(lock)!r}): wait for it to end, or write to another file") from None
        try:
            same = os.fstat(fd).st_ino == os.stat(lock).st_ino    # not a lock file a finishing run unlinked
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    try:
        for target in (path, *map(Path, companions)):
            for stale in target.parent.glob(f".{target.name}.*.part"):
                with contextlib.suppress(OSError):
                    stale.unlink()
        yield
    finally:
        with contextlib.suppress(OSError):
            lock.unlink()
        os.close(fd)


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path, text):
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        Path(tmp).write_text(text)
    return Path(path)


def versions(*extra):
    """Versions of Python, frictionwrench, its dependencies and the packages ``extra`` (``None`` if absent)."""
    out = {"python": platform.python_version()}
    for name in ("frictionwrench",) + DEPENDENCIES + extra:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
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
        return _jsonable(value.item())
    if isinstance(value, float) and not np.isfinite(value):
        return None                       # strict JSON has no NaN or Infinity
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
    """Write ``data`` as indented strict JSON (non-finite numbers as ``null``), atomically."""
    return write_text(path, dumps(data) + "\n")


def dumps(data):
    """``data`` as indented strict JSON: numpy values as Python ones, NaN and infinities as ``null``."""
    return json.dumps(_jsonable(data), indent=2, allow_nan=False)
