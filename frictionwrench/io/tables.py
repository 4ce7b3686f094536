"""Streaming table output: Parquet with the run's metadata inside, or CSV with a hash-checked JSON.

Both writers take the table as an iterable of chunks (name -> 1-D array, the same
names in every chunk), so memory holds one chunk at a time, and write under a
temporary name renamed into place when complete.

* Parquet (``pyarrow``, the ``[dask]`` extra): one row group per chunk; the metadata
  (problem file, options, versions, configurations) is the JSON under the schema
  metadata key ``frictionwrench`` (:func:`parquet_metadata` reads it back).
* CSV: the metadata go to the companion ``.json``, which records the SHA-256 of the
  CSV's bytes (``csv_sha256``). The CSV is renamed into place first, then the JSON;
  a run killed between the two renames leaves a JSON naming another CSV content, which
  :func:`check_csv` detects: a CSV and a JSON that disagree are never taken as a pair.
"""

import csv
import hashlib
import io
import json
from pathlib import Path

import numpy as np

from ..errors import InputError, MissingDependency
from .output import _jsonable, atomic_path, write_json

#: schema metadata key of the run's JSON metadata in a Parquet file
PARQUET_KEY = b"frictionwrench"


def _pyarrow():
    try:
        import pyarrow
        import pyarrow.parquet
    except ModuleNotFoundError:
        raise MissingDependency("Parquet output needs pyarrow: pip install 'frictionwrench[dask]'") from None
    return pyarrow, pyarrow.parquet


def write_parquet(path, chunks, metadata):
    """Write the chunks as one Parquet file (a row group each) with ``metadata`` in its schema."""
    pa, pq = _pyarrow()
    meta = {PARQUET_KEY: json.dumps(_jsonable(metadata)).encode()}
    writer = None
    with atomic_path(path) as tmp:
        try:
            for columns in chunks:
                table = pa.table({name: pa.array(col) for name, col in columns.items()})
                if writer is None:
                    writer = pq.ParquetWriter(tmp, table.schema.with_metadata(meta))
                writer.write_table(table.replace_schema_metadata(meta))
            if writer is None:
                raise InputError("no chunks to write")
        finally:
            if writer is not None:
                writer.close()
    return Path(path)


def parquet_metadata(path):
    """The run metadata stored in a Parquet file by :func:`write_parquet`."""
    _, pq = _pyarrow()
    raw = (pq.read_schema(path).metadata or {}).get(PARQUET_KEY)
    if raw is None:
        raise InputError(f"{str(path)!r} has no frictionwrench metadata")
    return json.loads(raw)


def read_parquet(path):
    """The columns of a Parquet study as float arrays, name -> (K,) array."""
    _, pq = _pyarrow()
    table = pq.read_table(path)
    return {name: table.column(name).to_numpy() for name in table.column_names}


def csv_metadata_path(csv_path):
    """The JSON beside a CSV: ``results.csv`` -> ``results.json``."""
    csv_path = Path(csv_path)
    if csv_path.suffix.lower() == ".json":
        raise InputError(f"the CSV must not end in .json (its metadata goes there), got {str(csv_path)!r}")
    return csv_path.with_suffix(".json")


def write_csv(path, chunks, metadata):
    """Write the chunks as one CSV (floats with every digit), then its JSON naming the CSV's SHA-256.

    Each chunk is formatted, hashed and written in turn (:func:`csv_rows`), so memory holds one
    chunk's text; the bytes do not depend on how the rows are split into chunks. Returns
    ``(csv_path, json_path)``.
    """
    json_path = csv_metadata_path(path)
    digest = hashlib.sha256()
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
        header = None
        for columns in chunks:
            if header is None:
                header = list(columns)
                buf = io.StringIO()
                csv.writer(buf).writerow(header)
                text = buf.getvalue()
            else:
                text = ""
            if list(columns) != header:
                raise InputError(f"every chunk of a CSV needs the columns {header}, got {list(columns)}")
            text += csv_rows(columns)
            digest.update(text.encode())
            f.write(text)
    write_json(json_path, {**metadata, "csv": Path(path).name, "csv_sha256": digest.hexdigest()})
    return Path(path), json_path


def csv_rows(columns):
    """The CSV rows of ``columns`` (name -> 1-D array, equal lengths): each value as the ``repr`` of
    the float, the shortest text that reads back to the same double (``-0.0``, ``nan``, ``inf``
    included), comma-separated, each row ending in ``\\r\\n`` as :mod:`csv` writes them."""
    cols = [np.asarray(col, dtype=float).ravel() for col in columns.values()]
    if len({len(c) for c in cols}) > 1:
        raise InputError(f"the columns of a CSV chunk need equal lengths, got "
                         f"{ {name: len(c) for name, c in zip(columns, cols)} }")
    texts = [map(repr, c.tolist()) for c in cols]
    rows = "\r\n".join(map(",".join, zip(*texts)))
    return rows + "\r\n" if rows else ""


def file_sha256(path):
    """SHA-256 (hex) of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def check_csv(csv_path):
    """The metadata of a CSV if its JSON names the CSV's content; raises :class:`InputError` otherwise."""
    json_path = csv_metadata_path(csv_path)
    meta = json.loads(Path(json_path).read_text())
    want, got = meta.get("csv_sha256"), file_sha256(csv_path)
    if want != got:
        raise InputError(f"{str(json_path)!r} describes a CSV with SHA-256 {want}, but {str(csv_path)!r} has "
                         f"{got}: the two files come from different runs")
    return meta
