"""The 3-D friction-contact solver (issue 28): every backend on Siconos' 25 problems with the
outcome of each (solver, problem) pair written down, closed forms of one contact, agreement of
the backends and with Pinocchio, row scaling and units, certificates, bad input, the command."""

import json

import numpy as np
import pytest
import scipy.optimize as so
import scipy.sparse as sp

from frictionwrench import InputError, read_siconos_friction_contact, solve_friction_contact
from frictionwrench.cli import main
from frictionwrench.solvers.fc3d import _core
from helpers import pin_solve_3d, random_friction_contact_3d

SMALL = ["Confeti-ex13-4contact-Fc3D-SBM.dat", "FC3D_Example1.dat", "FC3D_Example1_SBM.dat",
         "FrictionContact3D_1c.dat", "FrictionContact3D_RR_1c.dat", "NESpheres_10_1.dat",
         *(f"Rover{k}.dat" for k in (1039, 1040, 1041, 11035, 11211, 3865, 4144, 4493, 4516, 4609, 4622))]
MEDIUM = ["Confeti-ex03-Fc3D-SBM.dat", "OneObject-i100000-316.hdf5.dat", "OneObject-i1028-138.hdf5.dat"]
LARGE = ["BoxesStack1-i100000-32.hdf5.dat", "Capsules-i100-1090.dat", "Capsules-i100-889.dat",
         "Capsules-i101-404.dat", "RockPile_tob1.dat"]
ROCKPILE = ("RockPile_tob1: 463 contacts, mu = 1, a rank-deficient M (1389 rows); every backend stalls "
            "at a residual of 1e-3 to 1e-2 (whether a peer solves it is for benchmarks/friction_contact.py "
            "to show; not yet measured)")
#: (solver, problem) pairs expected to fail, with the reason; every other pair must solve to 1e-10
EXPECTED_FAILURES = {
    **{(s, "RockPile_tob1.dat"): ROCKPILE for s in (None, "nsgs", "newton", "fixed_point")},
    **{("nsgs", p): "Gauss-Seidel stalls within its 2000 sweeps on the stacks and capsule sets (residual "
                    "1e-5 to 1e-4): the default continues with Newton and the fixed point"
       for p in LARGE[:4]},
    **{("newton", p): "semismooth Newton from r = 0 stalls on the rank-deficient sets (no descent; "
                      "Acary, Bremond, Huber 2018 found the same): the default starts it from NSGS"
       for p in [*LARGE[:4], "Rover3865.dat"]},
    (None, "BoxesStack1-i100000-32.hdf5.dat"): "the default ends at a row residual of 4e-10 (ABH error 2e-9, "
                                                "below every peer's): above 1e-10, not yet at round-off",
    ("fixed_point", "BoxesStack1-i100000-32.hdf5.dat"): "the fixed point converges slowly (residual 1e-9 "
                                                           "after 100 cone programs)",
    ("fixed_point", "OneObject-i1028-138.hdf5.dat"): "the fixed point cycles from r = 0 (error 4e-5)",
}


def problem(shared_data, name):
    return read_siconos_friction_contact(shared_data / "fc3d-siconos" / name)


def assert_coulomb(M, q, mu, r, rel=1e-9):
    """De Saxce's conditions checked contact by contact, independently of the solver's residual:
    each against the contact's own force and its rows' own terms."""
    M = M.toarray() if sp.issparse(M) else np.asarray(M)
    u = M @ r + q
    terms = np.abs(q) + np.abs(M) @ np.abs(r)
    for i, m in enumerate(np.broadcast_to(mu, q.size // 3)):
        rn, rt, un, ut = r[3 * i], r[3 * i + 1:3 * i + 3], u[3 * i], u[3 * i + 1:3 * i + 3]
        tr = rel * max(abs(rn), np.linalg.norm(rt)) + 1e-300
        tn, tt = rel * terms[3 * i] + 1e-300, rel * np.linalg.norm(terms[3 * i + 1:3 * i + 3]) + 1e-300
        assert rn >= -tr and un >= -tn, (i, rn, un)
        assert min(rn / tr, un / tn) <= 1, (i, rn, un)                       # complementarity
        assert np.linalg.norm(rt) <= m * rn + tr, (i, rt, rn)                # in the cone
        if np.linalg.norm(ut) > tt:                                          # slides: against u_t
            np.testing.assert_allclose(rt, -m * rn * ut / np.linalg.norm(ut), atol=tr, err_msg=str(i))


def pairs(solvers, names):
    out = []
    for s in solvers:
        for name in names:
            marks = [pytest.mark.slow] if name in LARGE else []
            if (s, name) in EXPECTED_FAILURES:
                marks.append(pytest.mark.xfail(strict=True, reason=EXPECTED_FAILURES[(s, name)]))
            out.append(pytest.param(s, name, marks=marks, id=f"{s}-{name}"))
    return out


@pytest.mark.parametrize("solver, name", pairs([None, "nsgs", "newton", "fixed_point"], SMALL + MEDIUM + LARGE))
def test_siconos_problems(shared_data, solver, name):
    p = problem(shared_data, name)
    res = solve_friction_contact(p, solver=solver)
    assert res.success and res.residual <= 1e-10, (res.status, res.residual)
    assert res.status.startswith("solved") and res.error <= 1e-8
    assert_coulomb(p.M, p.q, p.mu, res.r)
    np.testing.assert_allclose(res.u, p.M @ res.r + p.q, rtol=0, atol=1e-12 * (1 + np.abs(res.u).max()))
    assert len(res.states) == p.n_contacts and set(res.states) <= {"separated", "stick", "slide"}
    if solver is None:
        assert res.extras["tried"][-1]["solver"] == res.solver or res.residual == min(
            t["residual"] for t in res.extras["tried"])


def test_default_returns_the_best_answer_it_found(shared_data):
    p = problem(shared_data, "OneObject-i1028-138.hdf5.dat")
    res = solve_friction_contact(p)
    assert res.residual == min(t["residual"] for t in res.extras["tried"])
    assert [t["solver"] for t in res.extras["tried"]][0] == "nsgs"


@pytest.mark.parametrize("name", ["FrictionContact3D_1c.dat", "Rover4144.dat", "NESpheres_10_1.dat"])
def test_convex_relaxation_is_a_different_model(shared_data, name):
    p = problem(shared_data, name)
    exact = solve_friction_contact(p)
    res = solve_friction_contact(p, solver="convex")
    assert res.extras["model"] == "convex relaxation"
    if "slide" in exact.states:   # a sliding contact separates in the relaxation: not a Coulomb solution
        assert not res.success and "not a Coulomb solution" in res.status
    else:
        assert res.success and res.status.startswith("solved (the convex relaxation")


def one_contact(W, q, mu):
    return np.asarray(W, float), np.asarray(q, float), np.array([mu])


@pytest.mark.parametrize("solver", [None, "nsgs", "newton", "fixed_point"])
def test_one_contact_closed_forms(solver):
    # separated: q_n > 0
    res = solve_friction_contact(*one_contact(np.eye(3), [1.0, 0.3, -0.2], 0.5), solver, dimension=3)
    assert res.success and res.states == ["separated"] and np.all(res.r == 0)
    # stick: r = -q inside the cone
    res = solve_friction_contact(*one_contact(np.eye(3), [-1.0, 0.1, 0.05], 0.5), solver, dimension=3)
    assert res.success and res.states == ["stick"]
    np.testing.assert_allclose(res.r, [1.0, -0.1, -0.05], atol=1e-14)
    # slide, W = I: r_n = 1, r_t = -mu q_t / ||q_t||
    res = solve_friction_contact(*one_contact(np.eye(3), [-1.0, 2.0, 1.0], 0.5), solver, dimension=3)
    assert res.success and res.states == ["slide"] and res.unique is True
    np.testing.assert_allclose(res.r, [1.0, *(-0.5 * np.array([2.0, 1.0]) / np.sqrt(5))], atol=1e-14)
    # slide, W = diag(2, 1, 3): r_n = 1/2, r_t = mu r_n e with e_k = -q_k / (mu r_n d_k + alpha), ||e|| = 1
    W, q, mu = one_contact(np.diag([2.0, 1.0, 3.0]), [-1.0, 1.0, -2.0], 0.4)
    d, qt, rn = np.array([1.0, 3.0]), q[1:], 0.5
    alpha = so.brentq(lambda a: np.linalg.norm(qt / (mu * rn * d + a)) - 1, 1e-9, 10)
    e = -qt / (mu * rn * d + alpha)
    res = solve_friction_contact(W, q, mu, solver, dimension=3)
    assert res.success and res.states == ["slide"]
    np.testing.assert_allclose(res.r, [rn, *(mu * rn * e)], atol=1e-13)
    np.testing.assert_allclose(res.u[1:], -alpha * e, atol=1e-13)    # the sliding velocity opposes r_t


def test_one_contact_with_two_solutions_is_not_unique():
    # W nonsymmetric with a strong normal-tangential coupling: a separated and a sliding solution
    W = np.array([[1.0, -3.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    res = solve_friction_contact(W, np.array([0.5, -1.0, 0.0]), 0.5, "nsgs", dimension=3)
    assert res.success and res.unique is False


@pytest.mark.parametrize("seed", range(6))
def test_random_problems_backends_agree(seed):
    rng = np.random.default_rng(seed)
    M, q, mu = random_friction_contact_3d(rng, 5, mu=0.1)
    answers = {s: solve_friction_contact(M, q, mu, s, dimension=3) for s in (None, "nsgs", "newton", "fixed_point")}
    for s, res in answers.items():
        assert res.success, (s, res.status, res.residual)
        assert_coulomb(M, q, mu, res.r)
    ref = answers["nsgs"].r
    if answers[None].unique:     # certified: every backend must find the same forces
        for s, res in answers.items():
            np.testing.assert_allclose(res.r, ref, atol=1e-8 * np.abs(ref).max(), err_msg=s)


def test_uniqueness_certificate_on_small_friction():
    rng = np.random.default_rng(7)
    M, q, mu = random_friction_contact_3d(rng, 4, mu=0.05)
    res = solve_friction_contact(M, q, mu, dimension=3)
    assert res.success and res.unique is True


@pytest.mark.parametrize("seed", range(4))
def test_row_scaling_keeps_the_solution(seed):
    rng = np.random.default_rng(100 + seed)
    M, q, mu = random_friction_contact_3d(rng, 6, mu=0.4)
    M = M.toarray()
    # the normal row and the tangential pair of each contact scaled by their own factors
    s = np.concatenate([[a, b, b] for a, b in 10.0 ** rng.uniform(-8, 8, (6, 2))])
    for solver in (None, "nsgs", "newton"):
        res = solve_friction_contact(s[:, None] * M, s * q, mu, solver, dimension=3)
        if res.success:   # an accepted answer of the scaled problem solves the original one
            assert _core.coulomb_residual(M, q, mu, res.r) <= 1e-9, solver
            assert_coulomb(M, q, mu, res.r, rel=1e-8)
    assert solve_friction_contact(s[:, None] * M, s * q, mu, dimension=3).success


def test_units_do_not_change_the_answer():
    rng = np.random.default_rng(3)
    M, q, mu = random_friction_contact_3d(rng, 8, mu=0.3)
    c = np.repeat(10.0 ** rng.uniform(-6, 6, 8), 3)    # per contact: the force units
    ref = solve_friction_contact(M, q, mu, dimension=3)
    res = solve_friction_contact(1e9 * (M.multiply(c[None, :]) if sp.issparse(M) else M * c), 1e9 * q, mu,
                                 dimension=3)
    assert ref.success and res.success
    np.testing.assert_allclose(res.r * c, ref.r, rtol=1e-7, atol=1e-9 * np.abs(ref.r).max())
    assert res.states == ref.states


PIN_SOLVES = [(k, n) for k in ("admm", "pgs") for n in ("FrictionContact3D_1c.dat", "FC3D_Example1.dat",
                                                       "NESpheres_10_1.dat", "Confeti-ex13-4contact-Fc3D-SBM.dat")]
PIN_SOLVES += [("admm", "FrictionContact3D_RR_1c.dat"), ("admm", "Rover11035.dat")]   # where PGS stalls


@pytest.mark.parametrize("kind, name", PIN_SOLVES)
def test_agrees_with_pinocchio(shared_data, kind, name):
    p = problem(shared_data, name)
    r_pin, converged = pin_solve_3d(p.M, p.q, p.mu, kind)
    ours = solve_friction_contact(p)
    assert ours.success and converged
    pin_res = _core.coulomb_residual(p.M, p.q, p.mu, r_pin)   # Pinocchio stops at its own criteria
    assert pin_res <= 1e-3
    np.testing.assert_allclose(ours.r, r_pin, atol=(10 * pin_res + 1e-9) * np.abs(ours.r).max())


@pytest.mark.parametrize("seed", range(3))
def test_agrees_with_pinocchio_on_random_problems(seed):
    M, q, mu = random_friction_contact_3d(np.random.default_rng(20 + seed), 4, mu=0.05)
    ours = solve_friction_contact(M, q, mu, dimension=3)
    assert ours.success and ours.unique is True       # so any solver must find these forces
    r_pin, converged = pin_solve_3d(M, q, mu, "admm")
    assert converged
    np.testing.assert_allclose(ours.r, r_pin, atol=1e-6 * np.abs(ours.r).max())


def test_bad_input_is_named():
    with pytest.raises(InputError, match="q must have 3 n values"):
        solve_friction_contact(np.eye(4), np.ones(4), 0.3, dimension=3)
    with pytest.raises(InputError, match="dimension must be 2 or 3, got 4"):
        solve_friction_contact(np.eye(4), np.ones(4), 0.3, dimension=4)
    with pytest.raises(InputError, match="solver must be None or one of"):
        solve_friction_contact(np.eye(3), np.ones(3), 0.3, "lemke", dimension=3)
    with pytest.raises(InputError, match="has no option"):
        solve_friction_contact(np.eye(3), np.ones(3), 0.3, "nsgs", dimension=3, engine="cvxpy")
    with pytest.raises(InputError, match="need a named solver"):
        solve_friction_contact(np.eye(3), np.ones(3), 0.3, dimension=3, max_sweeps=3)
    with pytest.raises(InputError, match="symmetric M"):
        solve_friction_contact(np.array([[1.0, 1, 0], [0, 1, 0], [0, 0, 1]]), -np.ones(3), 0.3, "convex", dimension=3)


def test_cvxpy_engine_agrees(shared_data):
    p = problem(shared_data, "Rover4144.dat")
    a = solve_friction_contact(p, solver="fixed_point")
    b = solve_friction_contact(p, solver="fixed_point", engine="cvxpy")
    assert a.success and b.success
    np.testing.assert_allclose(a.r, b.r, atol=1e-8 * np.abs(a.r).max())


def test_cli_fc_3d_json_and_the_solve_time(shared_data, capsys):
    path = shared_data / "fc3d-siconos" / "Rover4144.dat"
    assert main(["fc", str(path), "--json", "--solver", "nsgs", "--tol", "1e-12"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["dimension"] == 3 and out["solver"] == "nsgs" and out["residual"] <= 1e-12
    # issue 29: the solve's time apart from the start-up (imports, loading the compiled kernels)
    assert out["seconds"] > 0 and out["startup_seconds"] > 0
    assert main(["fc2d", str(path)]) == 0
    text = capsys.readouterr().out
    assert "3-D, 4 contacts" in text and "start-up" in text
    assert main(["fc", str(path), "--solver", "lemke"]) == 2
    assert "does not solve 3-D problems" in capsys.readouterr().err
