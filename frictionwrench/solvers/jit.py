"""``njit`` with a disk cache that frictionwrench owns, checks and can do without, and the
kernels' declarations of what to compile ahead (:func:`ahead`).

Numba's own ``cache=True`` stops the import when no cache directory is writable
(``cannot cache function``) and loads whatever it finds there, so a truncated or
corrupted file gives pickle errors, or machine code that crashes the process, on
every run until it is deleted by hand. Here the compiled kernels go to a directory
of frictionwrench's own, one per numba and Python version:

1. ``$NUMBA_CACHE_DIR/frictionwrench`` when the user set that variable,
2. otherwise ``__pycache__/frictionwrench-numba`` beside the sources if writable,
3. otherwise ``~/.cache/frictionwrench`` (``$XDG_CACHE_HOME``),

the first that is writable; with none the kernels are compiled in memory (no cache).
Every data file is written with a SHA-256 digest beside it and loaded only when the
digest matches; a file that does not unpickle or match is ignored and rewritten, so a
damaged cache repairs itself on the next run.
"""

import hashlib
import os
import sys
import tempfile
from pathlib import Path

import numba
from numba.core import caching

#: one directory per numba and Python version (numba also checks each source file's stamp)
_TAG = f"numba{numba.__version__}-py{sys.version_info[0]}{sys.version_info[1]}"


def _writable(path):
    try:
        os.makedirs(path, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
    except OSError:
        return False
    return True


def cache_dir():
    """The cache directory of the compiled kernels, or None (compiled in memory)."""
    candidates = []
    if os.environ.get("NUMBA_CACHE_DIR"):
        candidates.append(Path(os.environ["NUMBA_CACHE_DIR"]) / "frictionwrench")
    else:
        candidates.append(Path(__file__).parent / "__pycache__" / "frictionwrench-numba")
        home = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        candidates.append(Path(home) / "frictionwrench")
    for base in candidates:
        path = base / _TAG
        if _writable(path):
            return path
    return None


_DIR = cache_dir()


class _Locator(caching._SourceFileBackedLocatorMixin, caching._CacheLocator):
    """Every kernel of frictionwrench in ``_DIR``."""

    def __init__(self, py_func, py_file):
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        self._cache_path = str(_DIR)

    def get_cache_path(self):
        return self._cache_path

    @classmethod
    def from_function(cls, py_func, py_file):
        return None if _DIR is None else cls(py_func, py_file)


class _Impl(caching.CompileResultCacheImpl):
    _locator_classes = [_Locator]


class _CheckedFile(caching.IndexDataCacheFile):
    """Data files with a SHA-256 digest beside them; an index that does not load is empty."""

    def _load_index(self):
        try:
            return super()._load_index()
        except Exception:  # noqa: BLE001 -- a truncated or foreign index: start afresh
            return {}

    def _save_data(self, name, data):
        super()._save_data(name, data)
        path = self._data_path(name)
        digest = hashlib.sha256(Path(path).read_bytes()).hexdigest()
        with self._open_for_write(path + ".sha256") as f:
            f.write(digest.encode())

    def _load_data(self, name):
        path = self._data_path(name)
        blob = Path(path).read_bytes()
        want = Path(path + ".sha256").read_bytes().decode()
        if hashlib.sha256(blob).hexdigest() != want:
            raise OSError(f"cache file {path} does not match its digest")
        return super()._load_data(name)

    def load(self, key):
        try:
            return super().load(key)
        except Exception:  # noqa: BLE001 -- missing digest, damaged file: compile again
            return None


def _stamp(path):
    st = os.stat(path)
    return st.st_mtime, st.st_size


class _Cache(caching.FunctionCache):
    _impl_class = _Impl

    def __init__(self, py_func, depends=()):
        super().__init__(py_func)
        stamp = self._impl.locator.get_source_stamp()
        if depends:        # the kernels it calls in other files: a change there invalidates it too
            stamp = (stamp, tuple(_stamp(p) for p in depends))
        self._cache_file = _CheckedFile(cache_path=self._cache_path, filename_base=self._impl.filename_base,
                                        source_stamp=stamp)

    def load_overload(self, sig, target_context):
        try:
            return super().load_overload(sig, target_context)
        except Exception:  # noqa: BLE001 -- any failure to rebuild: compile in memory instead
            return None


#: kernel name -> (dispatcher, example): the kernels declared with ``njit(example=...)``
_AHEAD = {}


def njit(func=None, depends=(), example=None, **options):
    """``numba.njit(**options)`` cached in :func:`cache_dir` (in memory if there is none).

    ``depends``: the source files of the compiled functions it calls from other modules (numba
    stamps a cache entry with its own file only, so an edit there would load stale machine code).
    ``example``: a function of no arguments returning a tiny argument tuple with the types of the
    real calls: the kernel can then be compiled ahead by name (:func:`ahead`)."""
    def wrap(f):
        dispatcher = numba.njit(**options)(f)
        if _DIR is not None:
            try:
                dispatcher._cache = _Cache(dispatcher.py_func, tuple(depends))
            except Exception:  # noqa: BLE001 -- numba internals changed: no disk cache
                pass
        if example is not None:
            _AHEAD[f.__name__] = (dispatcher, example)
        return dispatcher
    return wrap if func is None else wrap(func)


def ahead(name):
    """``(kernel, args)`` of the kernel ``name`` declared with ``njit(example=...)``: a call
    ``kernel(*args)`` compiles it (or loads it from the disk cache) for the types of its real calls."""
    if name not in _AHEAD:
        raise KeyError(f"no kernel {name!r} declared to compile ahead (its module imported?); "
                       f"declared: {sorted(_AHEAD)}")
    kernel, example = _AHEAD[name]
    return kernel, example()


def missing(name):
    """Whether a disk cache shared by the processes lacks the kernel ``name`` (:func:`ahead`);
    False without a disk cache (nothing to share)."""
    return _DIR is not None and not cached(*ahead(name))


def compile_ahead(names):
    """Compile each kernel of ``names`` (:func:`ahead`) that the disk cache lacks, without loading
    the others (a process that prepares them for other processes)."""
    if _DIR is None:
        return
    for name in names:
        kernel, args = ahead(name)
        if not cached(kernel, args):
            kernel(*args)


def cached(dispatcher, args):
    """Whether the disk cache holds ``dispatcher`` compiled for the types of ``args``, so that a
    call would load it rather than compile (False when there is no cache or it cannot tell)."""
    cache = getattr(dispatcher, "_cache", None)
    if not isinstance(cache, _Cache):
        return False
    try:
        sig = tuple(dispatcher.typeof_pyval(a) for a in args)
        return cache._index_key(sig, dispatcher.targetctx.codegen()) in cache._cache_file._load_index()
    except Exception:  # noqa: BLE001 -- numba internals changed: as if not cached
        return False
