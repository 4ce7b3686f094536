"""Reading Siconos friction-contact files: the 3-D collection (issue 28) and the faults of
issue 29 (sizes beyond int64, non-finite CSparse values, ``1_0``, a named pipe)."""

import json
import os
import threading

import numpy as np
import pytest
import scipy.sparse as sp

from frictionwrench import ProblemFileError, read_siconos_friction_contact
from frictionwrench.cli import main

FC3D = {  # name: (contacts, storage)
    "BoxesStack1-i100000-32.hdf5.dat": (52, "sparse block"),
    "Capsules-i100-1090.dat": (276, "sparse block"),
    "Capsules-i100-889.dat": (276, "sparse block"),
    "Capsules-i101-404.dat": (225, "sparse block"),
    "Confeti-ex03-Fc3D-SBM.dat": (54, "sparse block"),
    "Confeti-ex13-4contact-Fc3D-SBM.dat": (4, "sparse block"),
    "FC3D_Example1.dat": (3, "dense"),
    "FC3D_Example1_SBM.dat": (3, "sparse block"),
    "FrictionContact3D_1c.dat": (1, "dense"),
    "FrictionContact3D_RR_1c.dat": (1, "dense"),
    "NESpheres_10_1.dat": (9, "dense"),
    "OneObject-i100000-316.hdf5.dat": (25, "sparse block"),
    "OneObject-i1028-138.hdf5.dat": (23, "sparse block"),
    "RockPile_tob1.dat": (463, "sparse block"),
    **{f"Rover{k}.dat": (c, "dense") for k, c in [(1039, 4), (1040, 5), (1041, 5), (11035, 1), (11211, 1),
                                                  (3865, 5), (4144, 4), (4493, 4), (4516, 4), (4609, 5),
                                                  (4622, 4)]},
}


def dense(M):
    return M.toarray() if sp.issparse(M) else np.asarray(M)


def write_csparse(path, dimension, M, q, mu, value_text=None):
    """``M`` in storage 2 (the CSparse dump), its first value written as ``value_text`` if given."""
    C = sp.csc_matrix(M)
    m = M.shape[0]
    lines = ["CSparse Version 3.1.9, May 4, 2016.", f"{m}-by-{m}, nzmax: {C.nnz} nnz: {C.nnz}, 1-norm: 1"]
    for j in range(m):
        lines.append(f"    col {j} : locations {C.indptr[j]} to {C.indptr[j + 1] - 1}")
        lines += [f"      {i} : {v:.17g}" for i, v in zip(C.indices[C.indptr[j]:C.indptr[j + 1]],
                                                      C.data[C.indptr[j]:C.indptr[j + 1]])]
    if value_text is not None:
        lines[3] = lines[3].rsplit(":", 1)[0] + ": " + value_text
    path.write_text(f"{dimension}\n{mu.size}\n2\n{m}\n{m}\n2\n" + "\n".join(lines) + "\n"
                    + " ".join(f"{v:.17g}" for v in q) + "\n" + " ".join(f"{v:.17g}" for v in mu) + "\n")


@pytest.mark.parametrize("name", FC3D)
def test_fc3d_files_read(shared_data, name):
    p = read_siconos_friction_contact(shared_data / "fc3d-siconos" / name)
    n, storage = FC3D[name]
    assert (p.dimension, p.n_contacts, p.storage) == (3, n, storage)
    assert p.M.shape == (3 * n, 3 * n) and p.q.shape == (3 * n,) and p.mu.shape == (n,)
    M = dense(p.M)
    # a Delassus matrix J M^-1 J^T: nearly symmetric (Siconos prints some with few digits), and
    # positive semidefinite; a misplaced block would break both
    assert np.abs(M - M.T).max() <= 3e-3 * np.abs(M).max()
    assert np.linalg.eigvalsh((M + M.T) / 2).min() >= -1e-6 * np.abs(M).max()   # 7-digit prints


def test_fc3d_closed_form_file(shared_data):
    p = read_siconos_friction_contact(shared_data / "fc3d-siconos" / "FrictionContact3D_1c.dat")
    np.testing.assert_array_equal(p.M, [[15, -1, -2], [-1, 14, 1], [-2, 1, 16]])
    np.testing.assert_array_equal(p.q, [-1, 2, 3])
    np.testing.assert_array_equal(p.mu, [0.1])


def test_fc3d_storages_agree(shared_data, tmp_path):
    dense_file = read_siconos_friction_contact(shared_data / "fc3d-siconos" / "FC3D_Example1.dat")
    block = read_siconos_friction_contact(shared_data / "fc3d-siconos" / "FC3D_Example1_SBM.dat")
    np.testing.assert_array_equal(dense(block.M), dense_file.M)
    np.testing.assert_array_equal(block.q, dense_file.q)
    src = read_siconos_friction_contact(shared_data / "fc3d-siconos" / "Confeti-ex13-4contact-Fc3D-SBM.dat")
    write_csparse(tmp_path / "sparse.dat", 3, dense(src.M), src.q, src.mu)
    p = read_siconos_friction_contact(tmp_path / "sparse.dat")
    assert (p.storage, p.dimension, p.n_contacts) == ("sparse", 3, 4)
    np.testing.assert_array_equal(dense(p.M), dense(src.M))
    np.testing.assert_array_equal(p.q, src.q)


HUGE = [2**63, 2**64, 10**30]


def header_file(tmp_path, field, value, storage):
    """A one-contact 3-D file (dense or sparse-block) with one header field replaced."""
    head = {"dimension": 3, "n_contacts": 1, "rows": 3}
    head[field] = value
    body = {0: "3 3\n1 0 0 0 1 0 0 0 1\n",
            1: "1\n1\n1\n3\n3\n2\n1\n0 1\n0\n0\n1 0 0 0 1 0 0 0 1\n"}[storage]
    path = tmp_path / f"huge-{field}-{storage}.dat"
    path.write_text(f"{head['dimension']}\n{head['n_contacts']}\n{storage}\n{head['rows']}\n{head['rows']}\n"
                    f"{body}-1 0 0\n0.3\n")
    return path


@pytest.mark.parametrize("storage", [0, 1])
@pytest.mark.parametrize("field", ["dimension", "n_contacts", "rows"])
@pytest.mark.parametrize("value", HUGE)
def test_sizes_beyond_int64_are_a_file_error(tmp_path, capsys, storage, field, value):
    # issue 29: was OverflowError ("Python int too large to convert to C long"), exit 1
    path = header_file(tmp_path, field, value, storage)
    with pytest.raises(ProblemFileError) as info:
        read_siconos_friction_contact(path)
    assert path.name in str(info.value) and str(value) in str(info.value)
    assert main(["fc", str(path)]) == 2
    err = capsys.readouterr().err
    assert path.name in err and str(value) in err and "internal error" not in err


def test_sizes_in_the_block_structure_beyond_int64(tmp_path):
    text = header_file(tmp_path, "rows", 3, 1).read_text().replace("\n0 1\n0\n0\n", f"\n0 1\n{2**64}\n0\n", 1)
    (tmp_path / "index.dat").write_text(text)
    with pytest.raises(ProblemFileError, match=f"index.dat.*{2**64}"):
        read_siconos_friction_contact(tmp_path / "index.dat")


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "1e400"])
def test_csparse_non_finite_values_name_the_file(tmp_path, capsys, value):
    # issue 29: was read, and the command line said "M must be finite" without the file
    path = tmp_path / "nonfinite.dat"
    write_csparse(path, 3, np.eye(3), np.array([-1.0, 0, 0]), np.array([0.3]), value)
    with pytest.raises(ProblemFileError, match=f"nonfinite.dat: line \\d+: .*finite, got '{value}'"):
        read_siconos_friction_contact(path)
    assert main(["fc", str(path)]) == 2
    assert "nonfinite.dat" in capsys.readouterr().err


@pytest.mark.parametrize("where", ["n_contacts", "q", "mu", "matrix", "csparse"])
def test_underscores_are_not_digit_separators(tmp_path, where):
    # issue 29: Python's int() and float() read "1_0" as 10; C's strtod stops at the underscore
    if where == "csparse":
        write_csparse(tmp_path / "u.dat", 3, np.eye(3), np.array([-1.0, 0, 0]), np.array([0.3]), "1_0")
    else:
        text = "3\n1\n0\n3\n3\n3 3\n1 0 0 0 1 0 0 0 1\n-1 0 0\n0.3\n"
        old, new = {"n_contacts": ("3\n1\n0", "3\n0_1\n0"), "q": ("-1 0 0", "-1_0 0 0"),
                    "mu": ("0.3\n", "0.3_0\n"), "matrix": ("1 0 0 0 1", "1_0 0 0 0 1")}[where]
        (tmp_path / "u.dat").write_text(text.replace(old, new, 1))
    with pytest.raises(ProblemFileError, match="u.dat: .*(must be|not a number)"):
        read_siconos_friction_contact(tmp_path / "u.dat")


def test_other_scripts_digits_are_refused(tmp_path):
    (tmp_path / "d.dat").write_text("3\n\u0661\n0\n3\n3\n3 3\n1 0 0 0 1 0 0 0 1\n-1 0 0\n0.3\n")
    with pytest.raises(ProblemFileError, match="d.dat: n_contacts must be integers"):
        read_siconos_friction_contact(tmp_path / "d.dat")


def unblock_readers(fifo, done):
    """Until ``done`` is set: open ``fifo`` for writing whenever a reader waits on it, then close it,
    so that a reader that (wrongly) opened it gets an empty file instead of blocking for ever."""
    while not done.wait(0.01):
        try:
            os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
        except OSError:   # ENXIO: nobody reads it
            pass


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="named pipes are POSIX")
def test_a_named_pipe_is_refused(tmp_path, capsys):
    # issue 29: fc2d on a named pipe nobody writes to hung
    fifo = tmp_path / "pipe.dat"
    os.mkfifo(fifo)
    done = threading.Event()
    helper = threading.Thread(target=unblock_readers, args=(fifo, done))
    helper.start()
    try:
        with pytest.raises(ProblemFileError, match="pipe.dat: not a regular file"):
            read_siconos_friction_contact(fifo)
        assert main(["fc", str(fifo), "--json"]) == 2
        assert "not a regular file" in capsys.readouterr().err
        with pytest.raises(ProblemFileError, match="not a regular file"):
            read_siconos_friction_contact(tmp_path)      # a directory
    finally:
        done.set()
        helper.join()


def test_fc_command_reads_both_dimensions(shared_data, capsys):
    for sub, path in (("fc2d", "fc2d-siconos/FC2D_SliderCrankLagrangian00000.dat"),
                      ("fc", "fc2d-siconos/FC2D_SliderCrankLagrangian00000.dat"),
                      ("fc", "fc3d-siconos/FrictionContact3D_1c.dat")):
        assert main([sub, str(shared_data / path), "--json"]) == 0
        out = json.loads(capsys.readouterr().out)
        assert out["success"] and out["residual"] <= 1e-10
        assert out["dimension"] == (3 if "fc3d" in path else 2)
