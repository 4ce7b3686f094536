"""CSV output: exact round trip of every double, bytes independent of the chunking, the hash check."""

import csv
import io
import json

import numpy as np
import pytest

from frictionwrench import InputError
from frictionwrench.io.tables import check_csv, csv_rows, write_csv

EXTREME = np.array([0.0, -0.0, np.nan, np.inf, -np.inf, 1e-300, -1e-300, 5e-324, -5e-324, 2.2250738585072014e-308,
                    np.finfo(float).max, -np.finfo(float).max, 0.1, 1 / 3, 1e16, 1e-5, 123456789012345678.0,
                    np.nextafter(1.0, 2.0), np.nextafter(1.0, 0.0)])


def _bits(a):
    return np.asarray(a, dtype=float).view(np.uint64)


def test_csv_rows_read_back_to_the_same_doubles():
    rng = np.random.default_rng(3)
    random = rng.normal(size=500) * 10.0 ** rng.integers(-300, 300, size=500)
    cols = {"x": np.concatenate([EXTREME, random]), "y": np.concatenate([random, EXTREME])}
    text = csv_rows(cols)
    rows = list(csv.reader(io.StringIO(text)))
    back = np.array(rows, dtype=float)
    # bit for bit, so -0.0 stays -0.0 (nan compared by its bits, which float('nan') keeps for numpy's nan)
    np.testing.assert_array_equal(_bits(back[:, 0]), _bits(cols["x"]))
    np.testing.assert_array_equal(_bits(back[:, 1]), _bits(cols["y"]))
    # the shortest round-trip text, as the standard csv module writes repr of each float
    buf = io.StringIO()
    csv.writer(buf).writerows(zip(*[[repr(float(v)) for v in c] for c in cols.values()]))
    assert text == buf.getvalue()


def test_csv_rows_of_other_dtypes_and_no_rows():
    cols = {"i": np.array([1, -2, 3], dtype=np.int64), "f": np.array([0.5, 1e-7, -3.0], dtype=np.float32)}
    rows = list(csv.reader(io.StringIO(csv_rows(cols))))
    assert rows[0] == ["1.0", "0.5"]
    assert float(rows[1][1]) == float(np.float32(1e-7))
    assert csv_rows({"a": np.zeros(0), "b": np.zeros(0)}) == ""
    with pytest.raises(InputError, match="equal lengths"):
        csv_rows({"a": np.zeros(3), "b": np.zeros(2)})


@pytest.mark.parametrize("size", [1, 2, 7, 1000])
def test_write_csv_bytes_do_not_depend_on_the_chunks(tmp_path, size):
    """Byte for byte is the property: a CSV written in chunks is the one written at once (resumed studies
    append chunks)."""
    rng = np.random.default_rng(5)
    cols = {"a": np.concatenate([EXTREME, rng.normal(size=40)]), "b": rng.normal(size=len(EXTREME) + 40)}
    n = len(cols["a"])
    whole = write_csv(tmp_path / "whole.csv", [cols], {"k": 1})[0].read_bytes()
    chunks = ({k: v[s:s + size] for k, v in cols.items()} for s in range(0, n, size))
    csv_path, json_path = write_csv(tmp_path / "chunked.csv", chunks, {"k": 1})
    assert csv_path.read_bytes() == whole
    assert whole.split(b"\r\n")[0] == b"a,b" and whole.count(b"\r\n") == n + 1
    meta = check_csv(csv_path)            # the hash computed while writing names these bytes
    assert meta["k"] == 1 and meta["csv"] == "chunked.csv"
    assert json.loads(json_path.read_text())["csv_sha256"] == meta["csv_sha256"]


def test_write_csv_chunks_need_the_same_columns(tmp_path):
    chunks = [{"a": np.zeros(2), "b": np.zeros(2)}, {"b": np.zeros(2), "a": np.zeros(2)}]
    with pytest.raises(InputError, match="columns"):
        write_csv(tmp_path / "t.csv", chunks, {})
    assert not (tmp_path / "t.csv").exists() and not (tmp_path / "t.json").exists()


def test_write_sweep_streams_the_same_bytes_in_any_chunk_size(tmp_path, monkeypatch):
    """Byte for byte is the property: the streamed sweep file does not depend on the chunk size."""
    from frictionwrench import load_problem
    import importlib

    sweep_module = importlib.import_module("frictionwrench.studies.sweep")

    result = sweep_module.sweep(load_problem("reyes2017"), 1, grid_deg=[-90.0, -30.0, 0.0, 60.0, 120.0])
    whole = sweep_module.write_sweep(result, tmp_path / "whole.csv")[0].read_bytes()
    monkeypatch.setattr(sweep_module, "CSV_ROWS", 3)                 # 25 rows in 9 chunks
    chunked = sweep_module.write_sweep(result, tmp_path / "chunked.csv")[0]
    assert chunked.read_bytes() == whole
    back = sweep_module.read_sweep(chunked)
    for name, col in result.columns().items():
        np.testing.assert_array_equal(_bits(back[name]), _bits(col))
