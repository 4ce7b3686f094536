"""The 2-D friction-contact solver (issue 12): Siconos' problems, agreement of the backends,
Coulomb's law row by row, limits mu = 0 and mu large, several solutions and none, the reader."""

import json

import numpy as np
import pytest
import scipy.sparse as sp

from frictionwrench import (InputError, ProblemFileError, read_siconos_friction_contact,
                            solve_friction_contact, solve_lcp)
from frictionwrench.cli import main
from helpers import random_friction_contact

FILES = {  # name: contacts
    "FC2D_SliderCrankLagrangian00000.dat": 2,
    "FrictionContactProblem00031.dat": 11,
    "FrictionContactProblem00071.dat": 89,
    "FrictionContactProblem00394.dat": 6,
    "fc2d_granularflowonwall_00667_00000.dat": 667,
}


def dense(M):
    return M.toarray() if sp.issparse(M) else np.asarray(M)


def assert_coulomb(M, q, mu, r, rel=1e-9):
    """Signorini and Coulomb's 2-D law checked row by row, independently of the solver's residual:
    each velocity against its own row's terms, each force against its contact's force scale
    (Siconos' 00394 and 00667 have |q| ~ 1e-15 and 1e-19, where an absolute tolerance accepts any r
    near 0; a row scaled far below its partner must not hide its own violation)."""
    M = dense(M)
    u = M @ r + q
    terms = np.abs(q) + np.abs(M) @ np.abs(r)
    for i, m in enumerate(np.broadcast_to(mu, q.size // 2)):
        rn, rt, un, ut = r[2 * i], r[2 * i + 1], u[2 * i], u[2 * i + 1]
        tr = rel * max(abs(rn), abs(rt)) + 1e-300
        tn, tt = rel * terms[2 * i] + 1e-300, rel * terms[2 * i + 1] + 1e-300
        assert rn >= -tr and un >= -tn, (i, rn, un)
        assert min(abs(rn) / tr, abs(un) / tn) <= 1, (i, rn, un)         # complementarity
        assert abs(rt) <= m * rn + tr, (i, rt, rn)                        # in the cone
        if ut > tt:
            assert abs(rt + m * rn) <= tr, (i, ut, rt, rn)                # slides along +t: r_t = -mu r_n
        if ut < -tt:
            assert abs(rt - m * rn) <= tr, (i, ut, rt, rn)                # slides along -t: r_t = +mu r_n


def solvers_for(n):
    out = [None, "nsgs", "lemke"]
    return out + ["enumerate"] if n <= 6 else out


@pytest.mark.parametrize("name", FILES)
def test_siconos_problems_solve_to_round_off(shared_data, name):
    p = read_siconos_friction_contact(shared_data / "fc2d-siconos" / name)
    assert (p.dimension, p.n_contacts) == (2, FILES[name])
    answers = {}
    for solver in solvers_for(p.n_contacts):
        res = solve_friction_contact(p.M, p.q, p.mu, solver)
        assert res.success and res.status.startswith("solved"), (solver, res.status)
        assert res.error <= 1e-10, (solver, res.error)
        assert_coulomb(p.M, p.q, p.mu, res.r)
        np.testing.assert_allclose(res.u, p.M @ res.r + p.q, rtol=0, atol=1e-12 * (1 + np.abs(res.u).max()))
        assert len(res.states) == p.n_contacts
        answers[res.solver] = res
    if "enumerate" in answers:
        assert answers["enumerate"].unique is True
    # the solution is unique where enumeration says so; elsewhere lemke and nsgs agree here too
    scale = 1 + np.abs(answers["lemke"].r).max()
    for solver, res in answers.items():
        np.testing.assert_allclose(res.r, answers["lemke"].r, rtol=0, atol=1e-9 * scale, err_msg=solver)


def test_siconos_convex_relaxation_is_labelled_a_different_model(shared_data):
    p = read_siconos_friction_contact(shared_data / "fc2d-siconos" / "FrictionContactProblem00071.dat")
    res = solve_friction_contact(p.M, p.q, p.mu, "convex")
    exact = solve_friction_contact(p.M, p.q, p.mu, "nsgs")
    # sliding contacts separate in the relaxation: it is not a Coulomb solution, and says so
    assert "slide+" in exact.states or "slide-" in exact.states
    assert not res.success and "not a Coulomb solution" in res.status and res.error > 1e-3
    # an interior point: its own model solved to 1e-5, not to round-off
    assert res.extras["model"] == "convex relaxation" and res.extras["relaxation_error"] < 1e-5
    # ... but it is a good warm start
    warm = solve_friction_contact(p.M, p.q, p.mu, "nsgs", r0=res.r)
    assert warm.success and np.allclose(warm.r, exact.r, atol=1e-9)


@pytest.mark.parametrize("seed", range(12))
def test_random_problems_satisfy_coulomb_and_backends_agree(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 6))
    M, q, mu = random_friction_contact(rng, n, mu=rng.uniform(0.05, 1.5), sparse=bool(seed % 2))
    results = {s: solve_friction_contact(M, q, mu, s) for s in ("enumerate", "nsgs", "lemke", None)}
    for solver, res in results.items():
        assert res.success, (solver, res.status)
        assert_coulomb(M, q, mu, res.r)
    if results["enumerate"].unique:
        for solver, res in results.items():
            np.testing.assert_allclose(res.r, results["enumerate"].r, rtol=0,
                                       atol=1e-9 * (1 + np.abs(res.r).max()), err_msg=solver)
            assert res.states == results["enumerate"].states, solver


@pytest.mark.parametrize("seed", range(6))
def test_random_nonsymmetric_problems(seed):
    # nonsymmetric M (not a Delassus matrix): whatever a backend returns as solved obeys Coulomb's law
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(1, 4))
    M = rng.normal(size=(2 * n, 2 * n)) + 3 * np.eye(2 * n)
    q, mu = rng.normal(size=2 * n), rng.uniform(0, 1, n)
    enum = solve_friction_contact(M, q, mu, "enumerate")
    for solver in ("nsgs", "lemke", None):
        res = solve_friction_contact(M, q, mu, solver)
        if res.success:
            assert_coulomb(M, q, mu, res.r)
            assert any(np.allclose(res.r, s, atol=1e-9) for s in enum.extras["solutions"]), solver
        else:
            assert res.error > 1e-10 and not res.status.startswith("solved")
    assert enum.success == bool(enum.extras["solutions"])


def test_large_synthetic_problem_nsgs():
    rng = np.random.default_rng(7)
    M, q, mu = random_friction_contact(rng, 2500, mu=0.5)
    res = solve_friction_contact(M, q, mu)
    assert res.success and res.solver == "nsgs" and res.error <= 1e-10
    assert res.extras["polished"]
    assert_coulomb(M, q, mu, res.r)
    assert {"separated", "stick", "slide+", "slide-"} <= set(res.states)


@pytest.mark.parametrize("seed", range(5))
def test_mu_zero_is_the_frictionless_lcp(seed):
    rng = np.random.default_rng(200 + seed)
    M, q, _ = random_friction_contact(rng, int(rng.integers(2, 7)), sparse=False)
    lcp = solve_lcp(M[0::2, 0::2], q[0::2])
    for solver in (None, "nsgs", "lemke", "enumerate"):
        res = solve_friction_contact(M, q, 0.0, solver)
        assert res.success, solver
        np.testing.assert_allclose(res.r[0::2], lcp.lam, rtol=0, atol=1e-12 * (1 + lcp.lam.max()))
        assert np.all(res.r[1::2] == 0)


@pytest.mark.parametrize("seed", range(5))
def test_large_mu_is_the_sticking_contact(seed):
    # q = -M r* with r*_n > 0: r* is the bilateral (sticking) solution u = 0, a Coulomb solution
    # once mu >= max |r*_t| / r*_n; with mu far above that, every backend finds it
    rng = np.random.default_rng(300 + seed)
    n = int(rng.integers(2, 7))
    M, _, _ = random_friction_contact(rng, n, sparse=False)
    r_star = np.ravel(np.column_stack([rng.uniform(0.5, 2, n), rng.uniform(-2, 2, n)]))
    q = -M @ r_star
    mu = 1e3 * np.max(np.abs(r_star[1::2]) / r_star[0::2])
    for solver in (None, "nsgs", "lemke", "enumerate"):
        res = solve_friction_contact(M, q, mu, solver)
        assert res.success, solver
        np.testing.assert_allclose(res.r, r_star, rtol=0, atol=1e-10 * np.abs(r_star).max())
        assert res.states == ["stick"] * n


def test_several_solutions_reported_not_unique():
    # one contact, W = [[1, -4], [0, 1]], q = (1, -1), mu = 0.5 (Painleve-like coupling W_nt < 0):
    # separated r = 0 (u_n = 1), slide+ r = (1, 0.5) (u_t = -0.5), stick r = -W^-1 q = (3, 1)
    W, q, mu = np.array([[1.0, -4.0], [0.0, 1.0]]), np.array([1.0, -1.0]), 0.5
    for solver in ("enumerate", None):
        res = solve_friction_contact(W, q, mu, solver)
        assert res.success and res.unique is False and "one of 3 solutions" in res.status
        found = sorted(map(tuple, res.extras["solutions"]))
        np.testing.assert_allclose(found, [(0, 0), (1, 0.5), (3, 1)], atol=1e-15)
    for solver in ("nsgs", "lemke"):  # each finds one of them, uniqueness undecided
        res = solve_friction_contact(W, q, mu, solver)
        assert res.success and res.unique is None
        assert min(np.abs(res.r - s).max() for s in [(0, 0), (1, 0.5), (3, 1)]) < 1e-14


def test_no_solution_fails_clearly():
    # W = [[3, -3], [-4, 3]], q = (-3, 0), mu = 1: q_n < 0 (no separation); stick r = -W^-1 q = (-3, -4)
    # has r_n < 0; slide+ needs (3 - 3) r_n = 3; slide- gives r_n = 0.5, u_t = -3.5 < 0: no solution
    W, q = np.array([[3.0, -3.0], [-4.0, 3.0]]), np.array([-3.0, 0.0])
    for solver in (None, "enumerate", "lemke", "nsgs"):
        res = solve_friction_contact(W, q, 1.0, solver)
        assert not res.success and not res.status.startswith("solved"), solver
        assert not res.error <= 1e-10
    res = solve_friction_contact(W, q, 1.0)
    assert res.status.startswith("no solution") and res.extras["tried"][-1]["solver"] == "enumerate"


def test_default_falls_back_until_a_backend_solves():
    # nonsymmetric M: Lemke ends on a secondary ray, nsgs does not converge, convex needs a symmetric M;
    # enumeration finds the one solution
    M = np.array([[-1.0, -2, 3, 0, 5, -3], [3, 3, -1, -3, -1, 0], [5, 4, -1, 1, 2, 5], [-2, 3, 5, 5, -1, -2],
                  [2, -3, -2, -3, -2, 4], [3, 2, 5, 1, -3, -2]])
    q = np.array([-2.0, 1, -1, -1, -3, 1])
    res = solve_friction_contact(M, q, 0.5)
    assert [t["solver"] for t in res.extras["tried"]] == ["lemke", "nsgs", "convex+nsgs", "enumerate"]
    assert [t["error"] > 1e-10 for t in res.extras["tried"]] == [True, True, True, False]
    assert res.success and res.solver == "enumerate" and res.unique is True
    assert_coulomb(M, q, 0.5, res.r)
    for solver in ("lemke", "nsgs"):
        alone = solve_friction_contact(M, q, 0.5, solver)
        assert not alone.success and not alone.status.startswith("solved") and not alone.error <= 1e-10


def test_states_and_their_signs():
    # decoupled contacts (M = I): q_n < 0 with |q_t| small sticks, large q_t slides against it
    M = np.eye(8)
    q = np.array([1.0, 5.0, -1.0, 0.2, -1.0, 2.0, -1.0, -2.0])
    res = solve_friction_contact(M, q, 0.5, "nsgs")
    assert res.states == ["separated", "stick", "slide-", "slide+"]
    np.testing.assert_allclose(res.r, [0, 0, 1, -0.2, 1, -0.5, 1, 0.5], atol=1e-15)
    assert res.u[5] > 0 and res.u[7] < 0  # slide-: u_t > 0, r_t = -mu r_n; slide+: the reverse


def test_bad_input_is_named():
    with pytest.raises(InputError, match="q must have 2 n values"):
        solve_friction_contact(np.eye(3), np.ones(3), 0.5)
    with pytest.raises(InputError, match="M must be 4x4"):
        solve_friction_contact(np.eye(3), np.ones(4), 0.5)
    with pytest.raises(InputError, match="mu must be >= 0"):
        solve_friction_contact(np.eye(2), np.ones(2), -0.1)
    with pytest.raises(InputError, match="solver must be"):
        solve_friction_contact(np.eye(2), np.ones(2), 0.1, "pgs")
    with pytest.raises(InputError, match="no option"):
        solve_friction_contact(np.eye(2), np.ones(2), 0.1, "nsgs", omega=1.0)
    with pytest.raises(InputError, match="max_contacts"):
        solve_friction_contact(np.eye(20), np.ones(20), 0.1, "enumerate")
    with pytest.raises(InputError, match="symmetric"):
        solve_friction_contact(np.array([[1.0, 1.0], [0.0, 1.0]]), np.ones(2), 0.1, "convex")


def test_reader_storages_agree(shared_data, tmp_path):
    # the same problem written in the three storages reads back identically
    src = read_siconos_friction_contact(shared_data / "fc2d-siconos" / "FrictionContactProblem00031.dat")
    assert src.storage == "sparse block" and sp.issparse(src.M)
    M = src.M.toarray()
    m = M.shape[0]
    tail = " ".join(f"{v:.17g}" for v in src.q) + "\n" + " ".join(f"{v:.17g}" for v in src.mu) + "\n"
    head = f"2\n{src.n_contacts}\n"
    (tmp_path / "dense.dat").write_text(head + f"0\n{m}\n{m}\n{m}\t{m}\n"
                                        + " ".join(f"{v:.17g}" for v in M.ravel(order="F")) + "\n" + tail)
    C = sp.csc_matrix(M)
    lines = ["CSparse Version 3.1.9, May 4, 2016.", f"{m}-by-{m}, nzmax: {C.nnz} nnz: {C.nnz}, 1-norm: 1"]
    for j in range(m):
        lines.append(f"    col {j} : locations {C.indptr[j]} to {C.indptr[j + 1] - 1}")
        lines += [f"      {i} : {v:.17g}" for i, v in zip(C.indices[C.indptr[j]:C.indptr[j + 1]],
                                                      C.data[C.indptr[j]:C.indptr[j + 1]])]
    (tmp_path / "sparse.dat").write_text(head + f"2\n{m}\n{m}\n2\n" + "\n".join(lines) + "\n" + tail)
    for name, storage in (("dense.dat", "dense"), ("sparse.dat", "sparse")):
        p = read_siconos_friction_contact(tmp_path / name)
        assert p.storage == storage and p.n_contacts == 11
        np.testing.assert_array_equal(dense(p.M), M)
        np.testing.assert_array_equal(p.q, src.q)
        np.testing.assert_array_equal(p.mu, src.mu)


def test_sparse_block_layout(tmp_path):
    # 2 contacts, blocks (0, 0), (0, 1), (1, 1) with distinct values, each stored column-major
    text = """2
2
1
4
4
3
2
2
2 4
2 4
3
3
0 2 3
0 1 1
0
1 2 3 4
1
5 6 7 8
2
9 10 11 12
-1 0 -2 0.5
0.3 0.7
"""
    (tmp_path / "block.dat").write_text(text)
    p = read_siconos_friction_contact(tmp_path / "block.dat")
    np.testing.assert_array_equal(p.M.toarray(), [[1, 3, 5, 7], [2, 4, 6, 8], [0, 0, 9, 11], [0, 0, 10, 12]])
    np.testing.assert_array_equal(p.q, [-1, 0, -2, 0.5])
    np.testing.assert_array_equal(p.mu, [0.3, 0.7])
    (tmp_path / "renumbered.dat").write_text(text.replace("\n1\n5 6", "\n4\n5 6"))
    with pytest.raises(ProblemFileError, match="block 1 is numbered 4"):
        read_siconos_friction_contact(tmp_path / "renumbered.dat")


@pytest.mark.parametrize("name", ["FrictionContactProblem00031.dat", "FrictionContactProblem00071.dat"])
def test_block_files_read_as_delassus_matrices(shared_data, name):
    # misplaced blocks (wrong pointers, indices or sizes) would break the symmetry of J M^-1 J^T
    p = read_siconos_friction_contact(shared_data / "fc2d-siconos" / name)
    M = p.M.toarray()
    assert np.abs(M - M.T).max() <= 1e-15 * np.abs(M).max()
    assert np.linalg.eigvalsh(M).min() > 0


def test_csparse_file_is_nearly_symmetric(shared_data):
    p = read_siconos_friction_contact(shared_data / "fc2d-siconos" / "fc2d_granularflowonwall_00667_00000.dat")
    assert p.storage == "sparse" and p.M.shape == (1334, 1334) and p.M.nnz == 3822
    assert abs(p.M - p.M.T).max() <= 1e-5 * abs(p.M).max()
    np.testing.assert_array_equal(p.mu, 0.5)


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace("2\n11\n1\n", "2\n11\n7\n", 1), "storage type must be"),
    (lambda t: t.replace("2\n11\n1\n22\n22", "2\n11\n1\n22\n20", 1), "M must be 22x22"),
    (lambda t: t.rsplit("9.000000000000000222044605e-01", 3)[0], "file ends while reading mu"),
    (lambda t: t.replace("4.435920e-01", "abc", 1), "must be numbers"),
    (lambda t: t + " 3.5 7\n", "unexpected values after mu"),
])
def test_malformed_files_raise_naming_the_fault(shared_data, tmp_path, edit, message):
    text = (shared_data / "fc2d-siconos" / "FrictionContactProblem00031.dat").read_text()
    bad = tmp_path / "bad.dat"
    bad.write_text(edit(text))
    with pytest.raises(ProblemFileError, match=message) as info:
        read_siconos_friction_contact(bad)
    assert "bad.dat" in str(info.value)
    with pytest.raises(ProblemFileError, match="cannot read"):
        read_siconos_friction_contact(tmp_path / "missing.dat")


def test_cli_fc2d_json(shared_data, capsys):
    path = shared_data / "fc2d-siconos" / "FC2D_SliderCrankLagrangian00000.dat"
    assert main(["fc2d", str(path), "--solver", "lemke", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    p = read_siconos_friction_contact(path)
    ref = solve_friction_contact(p.M, p.q, p.mu, "enumerate")
    assert out["solver"] == "lemke" and out["status"] == "solved" and out["error"] <= 1e-10 and out["residual"] <= 1e-10
    np.testing.assert_allclose(out["r"], ref.r, atol=1e-12)
    assert out["states"] == ref.states and set(out) >= {"r", "u", "error", "status", "solver", "seconds",
                                                        "unique", "states"}
    assert main(["fc2d", str(path), "--solver", "enumerate"]) == 0
    text = capsys.readouterr().out
    assert "unique True" in text and "2 slide+" in text
    assert main(["fc2d", str(path.with_name("nope.dat"))]) == 2


def test_lcp_reader(shared_data, tmp_path):
    from frictionwrench.io.siconos import read_siconos_lcp

    M, q = read_siconos_lcp(shared_data / "lcp-siconos" / "lcp_deudeu.dat")
    np.testing.assert_array_equal(M, [[2, 1], [1, 2]])
    np.testing.assert_array_equal(q, [-5, -6])
    for path in sorted((shared_data / "lcp-siconos").glob("*.dat")):  # free text after q is allowed
        M, q = read_siconos_lcp(path)
        assert M.shape == (q.size, q.size) and np.all(np.isfinite(M))
    text = (shared_data / "lcp-siconos" / "lcp_deudeu.dat").read_text()
    (tmp_path / "short.dat").write_text(text.rsplit("-6.0", 1)[0].rsplit("-5.0", 1)[0])
    with pytest.raises(ProblemFileError, match="short.dat: file ends while reading q"):
        read_siconos_lcp(tmp_path / "short.dat")


def test_cli_fc2d_reports_no_solution(tmp_path, capsys):
    # the one-contact problem of test_no_solution_fails_clearly, as a dense Siconos file
    path = tmp_path / "none.dat"
    path.write_text("2\n1\n0\n2\n2\n2 2\n3 -4 -3 3\n-3 0\n1\n")
    assert main(["fc2d", str(path), "--json"]) == 3      # printed, and the exit code says it failed
    out = json.loads(capsys.readouterr().out)
    assert out["success"] is False and out["status"].startswith("no solution") and out["error"] is None
    assert out["r"] == [None, None] and out["solver"] == "enumerate"


def test_wrong_answer_of_a_large_scale_problem_is_not_accepted():
    # u = s (M0 r + q0): the solution does not depend on s. At s = 1e12 the answer r_t = +mu r_n
    # with u_t > 0 (the force along the sliding) has natural-map error 2.5e-13 (normalised by
    # 1 + ||q||) and was returned by enumerate (and the default) as "one of 3 solutions"
    M0, q0, mu = np.array([[2.0, 0.3], [0.3, 1.0]]), np.array([-1.0, 0.5]), 0.3
    exact = np.array([1 / 1.91, -0.3 / 1.91])  # slide-: u_n = 0 with r_t = -mu r_n
    wrong = np.array([0.4784689, 0.14354067])
    ref = solve_friction_contact(M0, q0, mu, "enumerate")
    np.testing.assert_allclose(ref.r, exact, rtol=1e-14)
    for s in (1e-20, 1e-12, 1e12):
        for solver in (None, "lemke", "nsgs", "enumerate"):
            res = solve_friction_contact(M0 * s, q0 * s, mu, solver)
            assert res.success and res.status == "solved", (s, solver, res.status)
            np.testing.assert_allclose(res.r, exact, rtol=1e-12, err_msg=f"{s} {solver}")
            assert res.states == ["slide-"] and res.residual <= 1e-15
    from frictionwrench.solvers.fc2d._core import coulomb_residual, natural_map_error
    assert natural_map_error(M0 * 1e12, q0 * 1e12, np.array([mu]), wrong) < 1e-10
    assert coulomb_residual(M0 * 1e12, q0 * 1e12, np.array([mu]), wrong) > 0.1


def test_huge_mu_does_not_accept_a_penetrating_answer():
    # mu = 1e300: mu |u_t| swamps u_n in the natural map, so r = 0 with u_n = -1 had error 0
    # and enumerate reported it as one of 2 solutions; large mu is the sticking solution
    M, q = np.array([[2.0, 0.3], [0.3, 1.0]]), np.array([-1.0, 0.5])
    stick = np.linalg.solve(M, -q)
    for mu in (1e8, 1e300):
        res = solve_friction_contact(M, q, mu, "enumerate")
        assert res.success and res.unique is True and res.states == ["stick"], (mu, res.status)
        np.testing.assert_allclose(res.r, stick, rtol=1e-14)


def row_scales(rng, n, kind):
    if kind == "normal small":
        return np.tile([1e-8, 1e8], n)
    if kind == "normal large":
        return np.tile([1e8, 1e-8], n)
    return 10.0 ** rng.uniform(-8, 8, 2 * n)


@pytest.mark.parametrize("kind", ["normal small", "normal large", "random"])
@pytest.mark.parametrize("solver", [None, "lemke", "nsgs", "enumerate"])
def test_an_accepted_answer_of_a_row_scaled_problem_solves_the_original(solver, kind):
    """A positive scaling of the rows of (M, q) leaves the solutions of the 2-D Coulomb problem as
    they are (each condition involves only the signs of u_n, u_t and the ratio r_t / r_n): an answer
    accepted for the scaled problem must solve the original one (issue 29: with normal rows 1e16
    below their tangential rows the acceptance accepted every contact separated while u_n < 0)."""
    rng = np.random.default_rng([29, len(kind), len(str(solver))])
    solved = 0
    for trial in range(8):
        A = rng.normal(size=(6, 6))
        M = A @ A.T / 6 + 0.1 * np.eye(6)
        q = rng.normal(size=6)
        q[0::2] -= 0.7
        if trial == 0 and kind == "normal small":      # the case
            rng2 = np.random.default_rng(131)
            A = rng2.normal(size=(6, 6))
            M = A @ A.T / 6 + 0.1 * np.eye(6)
            q = rng2.normal(size=6)
            q[0::2] -= 0.7
        s = row_scales(rng, 3, kind)
        ref = solve_friction_contact(M, q, 0.3, "enumerate")
        res = solve_friction_contact(s[:, None] * M, s * q, 0.3, solver)
        if res.success:
            assert_coulomb(M, q, 0.3, res.r)
            assert any(np.allclose(res.r, x, rtol=1e-8, atol=1e-12) for x in ref.extras["solutions"])
            solved += 1
        else:
            assert not res.status.startswith("solved")
    assert solved == 8          # equilibrated by rows, every backend solves them


def test_large_sparse_chain_with_random_row_scales():
    rng = np.random.default_rng(500)
    M, q, mu = random_friction_contact(rng, 500, mu=0.4)
    s = 10.0 ** rng.uniform(-8, 8, q.size)
    res = solve_friction_contact(sp.diags(s) @ M, s * q, mu)
    assert res.success, res.status
    assert_coulomb(M, q, mu, res.r)


@pytest.mark.parametrize("solver", [None, "lemke", "nsgs", "enumerate"])
def test_answer_is_invariant_to_the_units_of_each_contact(solver):
    # u' = C u, r' = C^-1 r with C constant per contact (other units per contact) and any
    # global factor on M and q: the same Coulomb problem, so the same answer up to that scaling
    rng = np.random.default_rng(12)
    M, q, mu = random_friction_contact(rng, 4, mu=0.4, sparse=False)
    ref = solve_friction_contact(M, q, mu, solver)
    assert ref.success, ref.status
    c = np.repeat([1e-6, 1.0, 1e5, 3e-3], 2)
    for s in (1e-9, 1.0, 1e9):
        res = solve_friction_contact(s * c[:, None] * M * c[None, :], s * c * q, mu, solver)
        assert res.success, (s, res.status)
        np.testing.assert_allclose(res.r * c, ref.r, rtol=1e-9, atol=1e-12 * np.abs(ref.r).max())
        assert res.states == ref.states


def test_enumerate_searches_the_whole_set_of_a_singular_pattern():
    # M = J J^T of rank 1, J = (1, 1, 2, -2), mu = 1: u = J (J . r) + q. With contact 2 separated
    # (u_n2 = 2 s + 2 >= 0 at s = J . r = 3) contact 1 has u_n1 = u_t1 = s - 3 = 0 for every
    # r_n1 + r_t1 = 3 with |r_t1| <= r_n1: the segment r_n1 >= 1.5 of solutions. Checking only
    # the least-squares point of the singular stick pattern (0.5, 0.5 after equilibration: r_2 not
    # exactly 0) missed it, and enumerate said "solved", unique True
    J = np.array([1.0, 1, 2, -2])
    M, q = np.outer(J, J), np.array([-3.0, -3, 2, -3])
    for r in ([1.5, 1.5, 0, 0], [3, 0, 0, 0], [10, -7, 0, 0]):
        assert_coulomb(M, q, 1.0, np.array(r, dtype=float))
    res = solve_friction_contact(M, q, 1.0, "enumerate")
    assert res.success and res.unique is False and res.extras["continuum"], res.status
    assert "infinitely many" in res.status
    assert_coulomb(M, q, 1.0, res.r)


@pytest.mark.parametrize("name, approaching", [("FrictionContactProblem00394.dat", 3),
                                               ("fc2d_granularflowonwall_00667_00000.dat", 200)])
def test_tiny_siconos_problems_are_not_solved_by_zero(shared_data, name, approaching):
    # their q is at round-off scale, so r = 0 has natural-map error below 1e-10, yet contacts
    # with q_n < 0 penetrate at r = 0; the problem is positively homogeneous in q (r scales with q)
    p = read_siconos_friction_contact(shared_data / "fc2d-siconos" / name)
    assert (p.q[0::2] < 0).sum() == approaching
    from frictionwrench.solvers.fc2d._core import coulomb_residual, natural_map_error
    M, q, mu = p.M, p.q, np.broadcast_to(p.mu, p.n_contacts)
    zero = np.zeros(q.size)
    assert natural_map_error(M, q, mu, zero) < 1e-10 and coulomb_residual(M, q, mu, zero) == 1.0
    res = solve_friction_contact(M, q * 1e15, mu)   # the same problem in other units
    assert res.success and res.states.count("separated") < p.n_contacts
    np.testing.assert_allclose(solve_friction_contact(M, q, mu).r * 1e15, res.r, rtol=1e-8,
                               atol=1e-10 * np.abs(res.r).max())


@pytest.mark.parametrize("storage", [1, 2])
def test_reader_refuses_a_header_larger_than_the_file(tmp_path, storage):
    # 2e6 contacts declared in a file of 60 bytes with a well-formed block structure: refused
    # before the matrix of 4e6 rows is allocated (was 0.7 GB and 10 s in scipy's lil storage for
    # the sparse-block file, linear in the header's count)
    body = {1: "1 1 1\n4000000\n4000000\n2 1\n0 1\n0\n0 1.0\n",
            2: "0\nCSparse Version 3.1.4\n4000000-by-4000000, nzmax: 1 nnz: 1\n    col 0 : locations 0 to 0\n"
               "      0 : 1.0\n"}[storage]
    path = tmp_path / "huge.dat"
    path.write_text(f"2\n2000000\n{storage}\n4000000\n4000000\n{body}")
    with pytest.raises(ProblemFileError, match="2000000 contacts need 4000000 values of q"):
        read_siconos_friction_contact(path)


@pytest.mark.parametrize("M, q, mu, match", [
    (np.eye(2), [1 + 1j, 0], 0.3, "q must be real numbers, got complex"),      # was cut to 1
    (np.eye(2), ["1", "0"], 0.3, "q must be real numbers, got strings"),      # was parsed
    (np.eye(2), [1.0, 0], True, "mu must be real numbers, got booleans"),     # was mu = 1
    (np.eye(2, dtype=complex), [1.0, 0], 0.3, "M must be real numbers, got complex"),
    (sp.csr_matrix(np.eye(2, dtype=complex)), [1.0, 0], 0.3, "M must be real numbers"),
])
def test_non_real_input_is_refused(M, q, mu, match):
    with pytest.raises(InputError, match=match):
        solve_friction_contact(M, q, mu)
