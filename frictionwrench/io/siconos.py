"""Reading Siconos' problem files: friction-contact problems and LCPs (text dumps).

The format is described in ``tests/data/fc2d-siconos/README.md``: ``dimension``,
``n_contacts``, then the matrix ``M`` in one of three storages (0 dense column-major,
1 sparse block, 2 CSparse text dump), then ``q`` and ``mu``. Siconos writes one optional
integer after ``mu`` (some files end with ``1``); it is ignored. Anything else malformed
raises :class:`~frictionwrench.errors.ProblemFileError` naming the file and the fault. An LCP
file (``tests/data/lcp-siconos``) is ``n``, the matrix in the same storages, ``q``, then free text.
"""

import os
import re
import stat
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from ..errors import ProblemFileError

STORAGES = {0: "dense", 1: "sparse block", 2: "sparse"}

_COL = re.compile(r"^\s*col\s+(\d+)\s*:\s*locations\s+(\d+)\s+to\s+(-?\d+)\s*$", re.ASCII)
_ENTRY = re.compile(r"^\s*(\d+)\s*:\s*(\S+)\s*$", re.ASCII)
#: the numbers of a Siconos file, as C's ``strtod``/``strtol`` write them: ASCII digits, no
#: ``_`` separators (Python's ``int("1_0")`` and ``float("1_0")`` read 10), no other scripts' digits
_INT = re.compile(r"[+-]?[0-9]+")
_FLOAT = re.compile(r"[+-]?(?:(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|inf(?:inity)?|nan)", re.IGNORECASE)
#: the largest integer of a size or an index (C's int64): a larger one is refused, naming it
INT_MAX = 2**63 - 1


@dataclass
class FrictionContactFile:
    """A friction-contact problem ``u = M r + q`` read from a Siconos file.

    Attributes
    ----------
    M : ndarray or scipy.sparse.csr_matrix, (dimension * n_contacts, same)
        Delassus matrix in the contact frames, rows ``d i .. d i + d - 1`` of contact ``i``
        (normal first). Dense for storage 0, sparse otherwise.
    q : ndarray, (dimension * n_contacts,)
    mu : ndarray, (n_contacts,)
        Friction coefficient of each contact.
    dimension : int
        2 (planar: normal, tangential) or 3.
    n_contacts : int
    storage : str
        ``"dense"``, ``"sparse block"`` or ``"sparse"`` (as stored in the file).
    path : pathlib.Path
    """

    M: object
    q: np.ndarray
    mu: np.ndarray
    dimension: int
    n_contacts: int
    storage: str
    path: Path


class _Tokens:
    """Whitespace-separated tokens of a file, read in order with errors naming the file."""

    def __init__(self, path, tokens):
        self.path, self.tokens, self.pos = path, tokens, 0

    def fail(self, what):
        raise ProblemFileError(f"{self.path}: {what}")

    def take(self, count, what, kind=float):
        if self.pos + count > len(self.tokens):
            self.fail(f"file ends while reading {what}: needs {count} values, "
                      f"{len(self.tokens) - self.pos} left")
        chunk = self.tokens[self.pos:self.pos + count]
        self.pos += count
        pattern = _INT if kind is int else _FLOAT
        bad = [t for t in chunk if not pattern.fullmatch(t)]
        if bad:
            self.fail(f"{what} must be {'integers' if kind is int else 'numbers'}, got {' '.join(bad[:4])!r}")
        if kind is int:
            big = [t for t in chunk if abs(int(t)) > INT_MAX]
            if big:
                self.fail(f"{what}: {big[0]} is beyond the largest size a file may declare (2^63 - 1)")
            return np.array([int(t) for t in chunk], dtype=np.int64)
        values = np.array(chunk, dtype=float)
        if not np.all(np.isfinite(values)):
            self.fail(f"{what} must be finite, got {chunk[int(np.argmin(np.isfinite(values)))]!r}")
        return values

    def integer(self, what, lo=None):
        value = int(self.take(1, what, int)[0])
        if lo is not None and value < lo:
            self.fail(f"{what} must be >= {lo}, got {value}")
        return value


def _dense(tok, rows, cols):
    shape = tuple(tok.take(2, "the dense matrix's 'rows columns' line", int))
    if shape != (rows, cols):
        tok.fail(f"dense matrix size {shape} differs from the header's {(rows, cols)}")
    return tok.take(rows * cols, f"the {rows}x{cols} dense matrix").reshape((rows, cols), order="F")


def _sparse_block(tok, rows, cols):
    n_blocks = tok.integer("n_blocks", 0)
    n_brows, n_bcols = tok.integer("n_block_rows", 1), tok.integer("n_block_cols", 1)
    row_end = tok.take(n_brows, "the cumulative block-row sizes", int)
    col_end = tok.take(n_bcols, "the cumulative block-column sizes", int)
    for name, ends, size in (("block-row", row_end, rows), ("block-column", col_end, cols)):
        if np.any(np.diff(np.concatenate([[0], ends])) <= 0) or ends[-1] != size:
            tok.fail(f"cumulative {name} sizes must increase to {size}, got {ends.tolist()}")
    filled1, filled2 = tok.integer("filled1", 1), tok.integer("filled2", 0)
    ptr = tok.take(filled1, "the block-row pointers", int)
    idx = tok.take(filled2, "the block-column indices", int)
    if (filled1 != n_brows + 1 or ptr[0] != 0 or np.any(np.diff(ptr) < 0) or ptr[-1] != n_blocks
            or filled2 != n_blocks):
        tok.fail(f"block pointers do not describe {n_blocks} blocks in {n_brows} block rows "
                 f"(filled1 = {filled1}, filled2 = {filled2}, pointers {ptr.tolist()[:8]}...)")
    if np.any((idx < 0) | (idx >= n_bcols)):
        tok.fail(f"block-column indices must be in 0..{n_bcols - 1}")
    row0, col0 = np.concatenate([[0], row_end]), np.concatenate([[0], col_end])
    M = sp.lil_matrix((rows, cols))
    for br in range(n_brows):
        for b in range(ptr[br], ptr[br + 1]):
            number = tok.integer(f"the number of block {b}")
            if number != b:
                tok.fail(f"block {b} is numbered {number}")
            bc = idx[b]
            h, w = row0[br + 1] - row0[br], col0[bc + 1] - col0[bc]
            M[row0[br]:row0[br + 1], col0[bc]:col0[bc + 1]] = tok.take(h * w, f"block {b}").reshape(
                (h, w), order="F")
    return M.tocsr()


def _csparse(path, tok, rows, cols):
    """The CSparse ``cs_print`` dump (compressed columns) that follows the origin integer."""
    tok.integer("the sparse matrix's origin")
    text = path.read_text().splitlines()
    # find the dump's header, then read its lines; the tokens after the dump are q and mu
    start = next((i for i, line in enumerate(text) if line.startswith("CSparse")), None)
    if start is None or start + 1 >= len(text):
        tok.fail("storage 2 needs a CSparse dump ('CSparse Version ...' line)")
    head = re.match(r"^\s*(\d+)-by-(\d+), nzmax: (\d+) nnz: (\d+)", text[start + 1], re.ASCII)
    if head is None:
        tok.fail(f"the CSparse dump must be compressed columns ('m-by-n, nzmax: ... nnz: ...'), "
                 f"got {text[start + 1].strip()!r}")
    if (int(head[1]), int(head[2])) != (rows, cols):
        tok.fail(f"CSparse size {head[1]}x{head[2]} differs from the header's {rows}x{cols}")
    nnz = int(head[4])
    ri, ci, vals = [], [], []
    col, line_no = -1, start + 2
    while line_no < len(text):
        line = text[line_no]
        if m := _COL.match(line):
            col = int(m[1])
        elif (m := _ENTRY.match(line)) and col >= 0:
            if not _FLOAT.fullmatch(m[2]):
                tok.fail(f"line {line_no + 1}: value {m[2]!r} is not a number")
            vals.append(float(m[2]))
            if not np.isfinite(vals[-1]):
                tok.fail(f"line {line_no + 1}: the CSparse matrix's values must be finite, got {m[2]!r}")
            ri.append(int(m[1]))
            ci.append(col)
        else:
            break
        line_no += 1
    if len(vals) != nnz:
        tok.fail(f"the CSparse dump lists {len(vals)} entries, its header says nnz: {nnz}")
    if ri and (max(ri) >= rows or max(ci) >= cols):
        tok.fail("a CSparse entry lies outside the matrix")
    # continue the token stream after the dump
    tok.tokens = " ".join(text[line_no:]).split()
    tok.pos = 0
    return sp.csr_matrix((vals, (ri, ci)), shape=(rows, cols))


def _matrix(path, tok, rows, cols, storage):
    if storage not in STORAGES:
        tok.fail(f"storage type must be 0 (dense), 1 (sparse block) or 2 (sparse), got {storage}")
    if storage == 0:
        return _dense(tok, rows, cols)
    if storage == 1:
        return _sparse_block(tok, rows, cols)
    return _csparse(path, tok, rows, cols)


def _tokens(path):
    path = Path(path)
    try:
        if not stat.S_ISREG(os.stat(path).st_mode):   # a named pipe would block, a device never end
            raise ProblemFileError(f"{path}: not a regular file (a problem file must be one)")
        return path, _Tokens(path, path.read_text().split())
    except (OSError, UnicodeDecodeError) as exc:
        raise ProblemFileError(f"{path}: cannot read the file ({exc})") from None


def read_siconos_lcp(path):
    """Read a Siconos LCP file ``w = M z + q``: ``(M, q)``, ``M`` a dense ndarray (n, n).

    Raises
    ------
    ProblemFileError
        Missing or malformed file (the message names the file and what is wrong).
    """
    path, tok = _tokens(path)
    n = tok.integer("the LCP size n", 1)
    storage = tok.integer("storage type")
    rows, cols = tok.integer("rows", 1), tok.integer("columns", 1)
    if (rows, cols) != (n, n):
        tok.fail(f"M must be {n}x{n}, got {rows}x{cols}")
    M = _matrix(path, tok, n, n, storage)
    return (M.toarray() if sp.issparse(M) else M), tok.take(n, "q")


def read_siconos_friction_contact(path):
    """Read a Siconos friction-contact problem file.

    Parameters
    ----------
    path : str or pathlib.Path

    Returns
    -------
    FrictionContactFile
        ``M``, ``q``, ``mu``, ``dimension``, ``n_contacts``, ``storage``, ``path``.

    Raises
    ------
    ProblemFileError
        Missing file, or a malformed one (the message names the file and what is wrong).
    """
    path, tok = _tokens(path)
    dimension = tok.integer("dimension")
    if dimension not in (2, 3):
        tok.fail(f"dimension must be 2 or 3, got {dimension}")
    n_contacts = tok.integer("n_contacts", 1)
    storage = tok.integer("storage type")
    if storage not in STORAGES:
        tok.fail(f"storage type must be 0 (dense), 1 (sparse block) or 2 (sparse), got {storage}")
    rows, cols = tok.integer("rows", 1), tok.integer("columns", 1)
    if rows != cols or rows != dimension * n_contacts:
        tok.fail(f"M must be {dimension * n_contacts}x{dimension * n_contacts} "
                 f"(dimension {dimension} x {n_contacts} contacts), got {rows}x{cols}")
    if rows + n_contacts > len(tok.tokens) - tok.pos:   # before any storage of that size
        tok.fail(f"the header's {n_contacts} contacts need {rows} values of q and {n_contacts} of mu; "
                 f"the file has {len(tok.tokens) - tok.pos} values left")
    M = _matrix(path, tok, rows, cols, storage)
    q = tok.take(rows, "q")
    mu = tok.take(n_contacts, "mu")
    if np.any(mu < 0):
        tok.fail(f"mu must be >= 0, got {mu[mu < 0][:4].tolist()}")
    rest = tok.tokens[tok.pos:]
    if len(rest) > 1 or (rest and not re.fullmatch(r"-?\d+", rest[0])):
        tok.fail(f"unexpected values after mu: {' '.join(rest[:4])!r}")
    return FrictionContactFile(M, q, mu, dimension, n_contacts, STORAGES[storage], path)
