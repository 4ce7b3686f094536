"""Finished chunks of a study, kept on disk until the whole output is written.

The chunks of a study ``out`` live in the sibling work directory
``.<out name>.<key>.chunks/``, one ``.npz`` file per chunk (written atomically), where
``key`` is the SHA-256 of the study's inputs (:func:`inputs_key`): a rerun of the same
study finds its finished chunks, a study with other inputs (problem, options,
versions, chunking, the package's source code: :func:`code_sha256`) has another key
and reuses nothing.
"""

import dataclasses
import functools
import hashlib
import json
import math
import shutil
from pathlib import Path

import numpy as np

from .output import _jsonable, atomic_path


def code_sha256(root=None):
    """SHA-256 (hex) of the package's Python source: every ``*.py`` under ``root`` (default the
    imported ``frictionwrench`` package), path and bytes, in path order.

    Part of a study's inputs, so chunks computed by other code (an edit, another commit
    with the same version string) are never reused.
    """
    return _code_sha256(str(Path(__file__).resolve().parents[1] if root is None else Path(root).resolve()))


@functools.lru_cache(maxsize=None)
def _code_sha256(root):
    digest = hashlib.sha256()
    for path in sorted(Path(root).rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode() + b"\0")
        digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest()


def canonical(value):
    """``value`` as JSON-ready data, dataclasses field by field (floats keep every digit;
    ``inf``, ``-inf`` and ``nan`` as distinct tagged strings, not JSON's null)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {"__type__": type(value).__name__,
                **{f.name: canonical(getattr(value, f.name)) for f in dataclasses.fields(value)}}
    if isinstance(value, dict):
        return {str(k): canonical(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return canonical(value.tolist())
    if isinstance(value, (list, tuple)):
        return [canonical(v) for v in value]
    if isinstance(value, np.generic):
        return canonical(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return {"__float__": repr(value)}
    return _jsonable(value)


def inputs_key(inputs):
    """SHA-256 (hex) of the canonical JSON of ``inputs``."""
    text = json.dumps(canonical(inputs), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def _digest(index, start, stop, columns):
    """SHA-256 (hex) of a chunk: its index, configuration range, and each column's name, dtype and bytes."""
    digest = hashlib.sha256(f"{index}:{start}:{stop}".encode())
    for name, col in columns.items():
        col = np.ascontiguousarray(col)
        digest.update(f"\0{name}\0{col.dtype.str}\0{col.shape}\0".encode())
        digest.update(col.tobytes())
    return digest.hexdigest()


class ChunkStore:
    """The chunk files of output ``out`` for inputs with key ``key`` (see module doc).

    A chunk file holds its columns, its index and configuration range and a SHA-256 of all three
    (:func:`_digest`); it is reused only if it reads back whole with the expected range, column
    names and lengths and its digest matches. Anything else in its place (truncated, garbage, a
    chunk of another index or size, a folder) is removed and the chunk computed again.
    """

    def __init__(self, out, key):
        self.out, self.key = Path(out), key
        self.dir = self.out.parent / f".{self.out.name}.{key[:16]}.chunks"

    def path(self, index):
        return self.dir / f"{index:09d}.npz"

    def save(self, index, start, stop, columns):
        """Write chunk ``index`` (configurations ``start:stop``; name -> 1-D array, in column order)
        atomically, with its range and digest."""
        self.dir.mkdir(parents=True, exist_ok=True)
        columns = {name: np.ascontiguousarray(col) for name, col in columns.items()}
        with atomic_path(self.path(index)) as tmp, open(tmp, "wb") as f:
            np.savez(f, __range__=np.array([index, start, stop], dtype=np.int64),
                     __sha256__=np.array(_digest(index, start, stop, columns)), **columns)

    def load(self, index, start, stop, names):
        """Chunk ``index`` as name -> array in ``names``' order, or None where the file is missing or
        is not the whole chunk of configurations ``start:stop`` with the columns ``names``."""
        try:
            with np.load(self.path(index), allow_pickle=False) as data:
                files = [f for f in data.files if f not in ("__range__", "__sha256__")]
                if files != list(names) or data["__range__"].tolist() != [index, start, stop]:
                    return None
                columns = {name: data[name] for name in files}
                digest = str(data["__sha256__"])
        except Exception:  # noqa: BLE001 -- any file that does not read back whole is not a chunk
            return None
        if any(col.shape != (stop - start,) for col in columns.values()) or \
                digest != _digest(index, start, stop, columns):
            return None
        return columns

    def valid(self, ranges, names):
        """``(good, bad)``: the indices of the chunks (``ranges[i] = (start, stop)``) on disk that
        :meth:`load` accepts, and the paths of the other files under a chunk's name."""
        good, bad = set(), []
        for path in self.dir.glob("*.npz") if self.dir.is_dir() else ():
            index = int(path.stem) if path.stem.isdigit() else -1
            if 0 <= index < len(ranges) and self.load(index, *ranges[index], names) is not None:
                good.add(index)
            else:
                bad.append(path)
        return good, bad

    def finished(self, ranges, names):
        """The chunks of :meth:`valid`, once whatever else lies under a chunk's name is removed."""
        good, bad = self.valid(ranges, names)
        for path in bad:
            if path.is_dir() and not path.is_symlink():
                shutil.rmtree(path, ignore_errors=True)
            else:
                path.unlink(missing_ok=True)
        return good

    def remove(self):
        """Delete this store's work directory."""
        shutil.rmtree(self.dir, ignore_errors=True)

    def remove_others(self):
        """Delete the work directories of ``out`` left by runs with other inputs."""
        for d in self.out.parent.glob(f".{self.out.name}.*.chunks"):
            if d != self.dir and d.is_dir():
                shutil.rmtree(d, ignore_errors=True)
