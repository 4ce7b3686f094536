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


class ChunkStore:
    """The chunk files of output ``out`` for inputs with key ``key`` (see module doc)."""

    def __init__(self, out, key):
        self.out, self.key = Path(out), key
        self.dir = self.out.parent / f".{self.out.name}.{key[:16]}.chunks"

    def path(self, index):
        return self.dir / f"{index:09d}.npz"

    def finished(self):
        """Indices of the chunks already on disk."""
        if not self.dir.is_dir():
            return set()
        return {int(p.stem) for p in self.dir.glob("*.npz") if p.stem.isdigit()}

    def save(self, index, columns):
        """Write chunk ``index`` (name -> 1-D array, in column order) atomically."""
        self.dir.mkdir(parents=True, exist_ok=True)
        with atomic_path(self.path(index)) as tmp, open(tmp, "wb") as f:
            np.savez(f, **columns)

    def load(self, index):
        """Chunk ``index`` as name -> array, in the order it was saved."""
        with np.load(self.path(index)) as data:
            return {name: data[name] for name in data.files}

    def remove(self):
        """Delete this store's work directory."""
        shutil.rmtree(self.dir, ignore_errors=True)

    def remove_others(self):
        """Delete the work directories of ``out`` left by runs with other inputs."""
        for d in self.out.parent.glob(f".{self.out.name}.*.chunks"):
            if d != self.dir and d.is_dir():
                shutil.rmtree(d, ignore_errors=True)
