"""The friction continuation: exact paths, mu_crit and the curves, each checked independently."""

import csv
import json

import numpy as np
import pytest

from frictionwrench import ContactSystem, load_problem, maxima, solve_box_lcp, solve_contact
from frictionwrench.cli import main
from frictionwrench.errors import InputError
from frictionwrench.studies.continuation import critical_friction, friction_curves
from frictionwrench.studies.friction_path import friction_path
from frictionwrench.studies.mu_crit_map import mu_crit_map, mu_crit_summary, write_mu_crit_csv
from helpers import random_q, random_task, reyes_task

FIG1 = (-135, -135)


def direct(system, tau, mu):
    """The scenario 2 box LCP at friction coefficients ``mu`` (M,) solved from scratch, in one batch:
    ``lambda`` (M, n) and the states that :func:`solve_contact` would report."""
    mu = np.atleast_1d(mu)
    b = mu[:, None] * system.task.friction_bounds(1.0)
    c = np.broadcast_to(system.c(tau), b.shape[:1] + (b.shape[1] + 1,))
    res = solve_box_lcp(system.D, c, np.hstack([np.zeros((len(mu), 1)), -b]),
                        np.hstack([np.full((len(mu), 1), np.inf), b]))
    assert res.found
    lam, w = res.lam, res.w
    sliding = (np.abs(lam[:, 1:]) >= b) & (np.abs(w[:, 1:]) > 1e-9 * np.abs(c).max())
    wheels = np.where(~sliding, "stick", np.where(w[:, 1:] < 0, "slide+", "slide-"))
    states = [["active" if l0 > 0 else "separated"] + list(ws) for l0, ws in zip(lam[:, 0], wheels)]
    return lam, states


def boundary(system, n):
    """``n`` torques on the ellipsoid's boundary ``tau^T W tau = 1`` (random directions, seeded)."""
    x = np.random.default_rng(n).normal(size=(n, system.W.shape[0]))
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    return np.linalg.solve(np.linalg.cholesky(system.W).T, x.T).T


def check_path(system, tau, rng):
    path = friction_path(system, tau)
    bp, lam = path.breakpoints, path.lam
    assert bp[0] == 0 and np.all(np.diff(bp) > 0)
    mids = 0.5 * (bp[1:] + bp[:-1])
    last = bp[-1]
    mus = np.concatenate([bp, mids, rng.uniform(0, 1.5 * last + 1e-6, 20), [10 * last + 1]])
    ref, _ = direct(system, tau, mus)
    np.testing.assert_allclose(path.at(mus), ref, rtol=0, atol=1e-11 * np.abs(lam).max() + 1e-15)
    # the states of each piece are what a direct solve reports at the piece's middle ...
    _, states = direct(system, tau, np.append(mids, 2 * last + 1))
    for got, want, lam_c in zip(path.states, states, path.at(np.append(mids, 2 * last + 1))[:, 0]):
        assert got == want or (got[1:] == want[1:] and abs(lam_c) < 1e-12)  # contact at exactly 0 force
    # ... every interior breakpoint changes the pattern, and beyond the last one it is scenario 3
    assert all(a != b for a, b in zip(path.states[1:], path.states[:-1]))
    assert set(path.states[-1][1:]) <= {"stick"}
    s3 = solve_contact(ContactSystem.assemble(system.task, system.q, 3), tau).lam
    np.testing.assert_allclose(lam[-1], s3, atol=1e-12 * np.abs(s3).max() + 1e-15)
    return path


@pytest.mark.parametrize("n_links", [3, 5, 9])
def test_friction_path_equals_direct_solves(n_links):
    """The continuation's forces against direct solves at each mu (another path through the solver: the
    property is that the path follows the solutions)."""
    rng = np.random.default_rng(n_links)
    pieces = []
    for _ in range(8):
        task = random_task(rng, n_links)
        system = ContactSystem.assemble(task, random_q(rng, task.snake), 2)
        for tau in rng.normal(size=(3, n_links - 1)):
            pieces.append(len(check_path(system, tau, rng).breakpoints))
    assert max(pieces) >= 3  # the cases include paths with several pieces


def test_friction_path_degenerate_starts():
    rng = np.random.default_rng(5)
    task = reyes_task()
    system = ContactSystem.assemble(task, task.snake.configuration(np.radians(FIG1)), 2)
    zero = friction_path(system, [0.0, 0.0])
    assert zero.breakpoints.tolist() == [0.0] and not np.any(zero.lam)
    C, D = system.C, system.D
    # contact on the switching line: c_0 = 0 at the start
    check_path(system, [-C[0, 1], C[0, 0]], rng)
    # wheel 1 with zero acceleration at mu_s = 0 (contact active): its sliding direction is undecided
    g = C[1] - D[1, 0] / D[0, 0] * C[0]
    for tau in (np.array([-g[1], g[0]]), np.array([g[1], -g[0]])):
        if -(C[0] @ tau) / D[0, 0] > 0:
            check_path(system, tau, rng)
    # straight snake: symmetric rows
    straight = ContactSystem.assemble(task, task.snake.configuration([0.0, 0.0]), 2)
    for tau in ([1.0, 0.0], [0.0, 1.0], [1.0, -2.0], [1.0, 1.0]):
        check_path(straight, tau, rng)


def test_friction_path_homogeneity():
    """lambda(s tau; mu) = s lambda(tau; mu / s): breakpoints and forces scale with s."""
    rng = np.random.default_rng(7)
    task = random_task(rng, 5)
    system = ContactSystem.assemble(task, random_q(rng, task.snake), 2)
    tau = rng.normal(size=4)
    a, b = friction_path(system, tau), friction_path(system, 3.5 * tau)
    np.testing.assert_allclose(b.breakpoints, 3.5 * a.breakpoints, rtol=1e-12)
    np.testing.assert_allclose(b.lam, 3.5 * a.lam, rtol=1e-12, atol=1e-14)
    assert a.states == b.states


@pytest.mark.parametrize("case", ["fig1", "reyes_other", "four_joint", "random_2", "random_4", "random_8"])
def test_mu_crit_is_exact(case):
    rng = np.random.default_rng(len(case))
    if case.startswith("random"):
        task = random_task(rng, int(case[-1]) + 1, decoupled=False)
        q = random_q(rng, task.snake)
    else:
        task = reyes_task(n_links=5 if case == "four_joint" else 3)
        joints = {"fig1": FIG1, "reyes_other": (90, -45), "four_joint": (-135, 45, 15, -75)}[case]
        q = task.snake.configuration(np.radians(joints))
    s3 = ContactSystem.assemble(task, q, 3)
    crit = critical_friction(s3)
    mu_c = crit.mu_crit
    assert mu_c > 0
    b = task.friction_bounds(1.0)
    k = task.wheel_links.index(crit.wheel_link)
    # attained: at the reported torque (on the boundary) that wheel's ideal force is mu_crit m_k g ...
    assert crit.tau @ s3.W @ crit.tau == pytest.approx(1.0, rel=1e-12)
    sol3 = solve_contact(s3, crit.tau)
    assert abs(sol3.lam[1 + k]) == pytest.approx(mu_c * b[k], rel=1e-10)
    assert sol3.contact == crit.contact or abs(sol3.lam[0]) < 1e-12
    # ... and not exceeded by any sampled torque of the ellipsoid
    taus = boundary(s3, 4000)
    lam3 = solve_contact(s3, taus).lam
    assert np.max(np.abs(lam3[:, 1:]) / b) <= mu_c * (1 + 1e-12)
    # the exact path of that torque ends (all wheels stick) exactly at mu_crit
    s2 = ContactSystem.assemble(task, q, 2)
    assert friction_path(s2, crit.tau).breakpoints[-1] == pytest.approx(mu_c, rel=1e-10)
    # just above: scenario 2 equals scenario 3 at every sampled torque, and the maxima agree
    above = ContactSystem.assemble(task, q, 2, mu=mu_c * (1 + 1e-6))
    taus_all = np.concatenate([taus, crit.tau[None], 0.5 * taus[:500]])
    np.testing.assert_allclose(solve_contact(above, taus_all).lam, solve_contact(s3, taus_all).lam,
                               rtol=0, atol=1e-12 * np.abs(lam3).max())
    m3 = maxima(s3, method="eigen")
    m2 = maxima(above, method="sampled")
    assert m2.psi_max == pytest.approx(m3.psi_max, rel=1e-9)
    assert m2.omega_max == pytest.approx(m3.omega_max, rel=1e-9)
    # just below: at the critical torque the wheel slides, so scenario 2 differs from scenario 3
    below = ContactSystem.assemble(task, q, 2, mu=mu_c * (1 - 1e-4))
    sol2 = solve_contact(below, crit.tau)
    assert sol2.wheels[k] != "stick"
    assert np.max(np.abs(sol2.lam - sol3.lam)) > 1e-5 * mu_c * b[k]


@pytest.mark.parametrize("kind", ["normal", "point", "welded"])
def test_mu_crit_of_a_batch_and_of_a_point_contact(kind):
    """critical_friction of a batch equals that of each configuration; with a point contact (one
    bilateral pattern) and a welded base it is attained and bounds dense samples (it crashed with a
    point contact: the contact's second row was read as a wheel)."""
    rng = np.random.default_rng(len(kind))
    base = random_task(rng, 4, contact_link=3)
    task = base if kind == "normal" else base.with_(contact_type="point" if kind == "point" else "normal",
                                                     welded_base=kind == "welded", wheel_links=None,
                                                     wheel_positions=None)
    q = np.stack([random_q(rng, task.snake) for _ in range(4)])
    batch = ContactSystem.assemble(task, q, 3)
    crit = critical_friction(batch)
    b = task.friction_bounds(1.0)
    k0 = batch.n_contact_rows
    for k in range(len(batch)):
        one = critical_friction(batch[k])
        assert one.mu_crit == pytest.approx(crit.mu_crit[k], rel=1e-13) and one.wheel_link == crit.wheel_link[k]
        assert one.contact == crit.contact[k] and np.allclose(one.tau, crit.tau[k], rtol=1e-12, atol=1e-15)
        s3 = batch[k]
        w = task.wheel_links.index(one.wheel_link)
        sol = solve_contact(s3, one.tau)
        assert one.tau @ s3.W @ one.tau == pytest.approx(1.0, rel=1e-12)
        assert abs(sol.lam[k0 + w]) == pytest.approx(one.mu_crit * b[w], rel=1e-10)
        lam = solve_contact(s3, boundary(s3, 3000)).lam
        assert np.max(np.abs(lam[:, k0:]) / b) <= one.mu_crit * (1 + 1e-12)
    if kind == "point":
        assert set(crit.contact) == {"bilateral"}
        with pytest.raises(InputError, match="contact_type='point'"):    # was a numpy broadcast error
            friction_path(ContactSystem.assemble(task, q[0], 2), np.full(3, 0.1))


def test_mu_crit_is_frame_invariant():
    rng = np.random.default_rng(11)
    task = random_task(rng, 4)
    joints = rng.uniform(-2, 2, 3)
    values = [critical_friction(ContactSystem.assemble(task, task.snake.configuration(joints, base), 3)).mu_crit
              for base in ([0, 0, 0], [1.0, -2.0, 0.7], [-0.3, 0.4, -2.5])]
    np.testing.assert_allclose(values, values[0], rtol=1e-11)


def test_curve_endpoints_and_interior_values():
    task = reyes_task()
    q = task.snake.configuration(np.radians(FIG1))
    s1 = maxima(ContactSystem.assemble(task, q, 1), method="eigen")
    s3 = maxima(ContactSystem.assemble(task, q, 3), method="eigen")
    crit = critical_friction(ContactSystem.assemble(task, q, 3))
    mus = [0.0, 0.3 * crit.mu_crit, 0.8 * crit.mu_crit, crit.mu_crit, 2 * crit.mu_crit]
    curves = friction_curves(task, q, mus)
    assert curves.mu.tolist() == mus
    assert curves.method == ["eigen", "piecewise", "piecewise", "eigen", "eigen"]
    assert curves.psi_max[0] == pytest.approx(s1.psi_max, rel=1e-14)
    assert curves.omega_max[0] == pytest.approx(s1.omega_max, rel=1e-14)
    assert curves.psi_max[3] == pytest.approx(s3.psi_max, rel=1e-14)
    # independent: sampled scenario 2 at mu_crit and at mu_s -> 0 reproduces the endpoint values
    at_crit = maxima(ContactSystem.assemble(task, q, 2, mu=crit.mu_crit))
    near0 = maxima(ContactSystem.assemble(task, q, 2, mu=1e-12))
    assert at_crit.psi_max == pytest.approx(curves.psi_max[3], rel=1e-9)
    assert at_crit.omega_max == pytest.approx(curves.omega_max[3], rel=1e-9)
    assert near0.psi_max == pytest.approx(curves.psi_max[0], rel=1e-9)
    assert near0.omega_max == pytest.approx(curves.omega_max[0], rel=1e-9)
    # interior points against exact paths on 360 directions: by homogeneity
    # lambda(r tau; mu) = r lambda(tau; mu / r), the best radius on each ray lies at r = 1
    # or at r = mu / nu_j for a breakpoint nu_j > mu, so each ray is maximized exactly
    s2 = ContactSystem.assemble(task, q, 2)
    paths = [friction_path(s2, t) for t in boundary(s2, 360)]
    for mu, psi, omega in zip(mus[1:3], curves.psi_max[1:3], curves.omega_max[1:3]):
        best = [0.0, 0.0]
        for p in paths:
            nu = np.append(p.breakpoints[p.breakpoints > mu], mu)
            lam = (mu / nu)[:, None] * p.at(nu)
            a = lam @ s2.G.T @ np.linalg.inv(s2.I_obj).T
            best = [max(best[0], s2.lambda_norm2(lam).max()), max(best[1], s2.a_obj_norm2(a).max())]
        assert best[0] <= psi * (1 + 1e-9) and psi <= best[0] * (1 + 2e-3)
        assert best[1] <= omega * (1 + 1e-9) and omega <= best[1] * (1 + 2e-3)


def test_default_grid_runs_from_zero_to_mu_crit_and_is_refined():
    task = reyes_task()
    q = task.snake.configuration(np.radians(FIG1))
    curves = friction_curves(task, q, rounds=2)
    mu = curves.mu
    assert mu[0] == 0.0 and mu[-1] == curves.mu_crit and np.all(np.diff(mu) > 0)
    assert curves.method[0] == curves.method[-1] == "eigen"
    assert curves.psi_max[-1] == pytest.approx(curves.s3.psi_max, rel=1e-14)
    spacing = np.diff(mu)
    assert spacing.min() < spacing.max() / 3          # not uniform: refined where the curves bend
    # F(mu) / mu^2 is non-increasing (F(nu) >= (nu / mu)^2 F(mu) for nu < mu, by homogeneity)
    ratio = curves.psi_max[1:] / mu[1:] ** 2
    assert np.all(np.diff(ratio) <= 1e-6 * ratio[1:])
    # every value lies between the scenario 1 and scenario 3 levels here
    assert np.all(curves.psi_max >= curves.s1.psi_max * (1 - 1e-12))
    assert np.all(curves.psi_max <= curves.s3.psi_max * (1 + 1e-9))


def test_curves_reject_bad_input():
    task = reyes_task()
    q = task.snake.configuration(np.radians(FIG1))
    with pytest.raises(InputError, match="mu"):
        friction_curves(task, q, [0.1, -0.2])
    with pytest.raises(InputError, match="external_wrench"):
        critical_friction(ContactSystem.assemble(task.with_(external_wrench=(1.0, 0, 0)), q, 3))
    with pytest.raises(InputError, match="scenario 2"):
        friction_path(ContactSystem.assemble(task, q, 3), [0.1, 0.1])
    with pytest.raises(InputError, match="tau"):
        friction_path(ContactSystem.assemble(task, q, 2), [0.1])


def test_mu_crit_map_csv_and_summary(tmp_path):
    problem = load_problem("reyes2017")
    joints = problem.grid()[::97]
    result = mu_crit_map(problem, joints)
    moved = mu_crit_map(problem, joints, base=(0.5, -1.0, 1.2))
    np.testing.assert_allclose(moved.mu_crit, result.mu_crit, rtol=1e-11)
    np.testing.assert_allclose(moved.com_r, result.com_r, rtol=1e-12)
    task = problem.task
    for j, mu in zip(joints, result.mu_crit):
        q = task.snake.configuration(np.radians(j))
        assert mu == critical_friction(ContactSystem.assemble(task, q, 2)).mu_crit
    path = write_mu_crit_csv(result, tmp_path / "mu_crit.csv")
    assert path.read_text().startswith("phi_1_deg,phi_2_deg,com_r_m,com_angle_deg,mu_crit,wheel_link,contact\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mu_crit.csv"]   # no temporary file left
    rows = list(csv.DictReader(path.open()))
    assert len(rows) == len(joints)
    np.testing.assert_allclose([float(r["mu_crit"]) for r in rows], result.mu_crit, rtol=1e-11)
    np.testing.assert_allclose([float(r["com_angle_deg"]) for r in rows], np.degrees(result.com_angle), rtol=1e-8)
    assert [int(r["wheel_link"]) for r in rows] == (result.wheel_link + 1).tolist()   # as problem files count
    assert {int(r["wheel_link"]) for r in rows} <= {2, 3}          # [wheels] of reyes2017: links 2 and 3
    text = mu_crit_summary(result, 0.1)
    assert f"{int(np.sum(result.mu_crit <= 0.1))} of {len(joints)}" in text
    assert f"{result.mu_crit.min():.4g}" in text and f"{result.mu_crit.max():.4g}" in text


def test_figures(tmp_path):
    from frictionwrench.plotting.continuation import plot_friction_curves, plot_friction_path, plot_mu_crit_map

    task = reyes_task()
    q = task.snake.configuration(np.radians(FIG1))
    curves = friction_curves(task, q, [0.0, 0.05, 0.2])
    files = [plot_friction_curves(curves, tmp_path / "c.png", mu_s=0.1),
             plot_friction_path(friction_path(ContactSystem.assemble(task, q, 2), [0.01, -0.02]), tmp_path / "p.png"),
             plot_mu_crit_map(mu_crit_map(load_problem("reyes2017"), [[0, 0], [-135, -135]]), tmp_path / "m.png", 0.1)]
    for f in files:
        assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.png", "m.png", "p.png"]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_contract(capsys, tmp_path):
    code, out, _ = run(capsys, "continuation", "--problem", "reyes2017", "--joints=-135,-135", "--mu-grid", "0,0.05,1",
                       "--json")
    data = json.loads(out)
    assert code == 0
    for key in ("mu", "psi_max", "omega_max", "mu_crit", "psi_max_s1", "omega_max_s1", "psi_max_s3", "omega_max_s3"):
        assert key in data
    task = reyes_task()
    q = task.snake.configuration(np.radians(FIG1))
    s1, s3 = (maxima(ContactSystem.assemble(task, q, s), method="eigen") for s in (1, 3))
    assert data["mu"] == [0.0, 0.05, 1.0]
    assert data["psi_max"][0] == data["psi_max_s1"] == pytest.approx(s1.psi_max, rel=1e-15)
    assert data["omega_max"][2] == data["omega_max_s3"] == pytest.approx(s3.omega_max, rel=1e-15)
    assert data["mu_crit"] == pytest.approx(critical_friction(ContactSystem.assemble(task, q, 3)).mu_crit, rel=1e-15)
    code, out, _ = run(capsys, "continuation", "--joints", "-135,-135", "--tau", "-0.05,0.01", "--json",
                       "--plot", str(tmp_path / "path.png"))
    data = json.loads(out)
    path = friction_path(ContactSystem.assemble(task, q, 2), [-0.05, 0.01])
    assert code == 0 and data["breakpoints"] == path.breakpoints.tolist()
    assert data["lambda_at_breakpoints"] == path.lam.tolist()
    assert (tmp_path / "path.png").stat().st_size > 0
    code, out, _ = run(capsys, "continuation", "--mu-grid", "0,0.2")
    assert code == 0 and "mu_crit" in out and "eigen" in out
    code, out, _ = run(capsys, "continuation", "--tau", "0.01,0.02")
    assert code == 0 and "breakpoints" in out


@pytest.mark.parametrize("argv, words", [
    (["--mu-grid", "0,-1"], ["--mu-grid", ">= 0"]),
    (["--mu", "0,0.1"], ["--mu", "one value"]),
    (["--tau", "1"], ["--tau", "2"]),
    (["--tau", "1,1", "--mu-grid", "0.1"], ["--mu-grid", "--tau"]),
    (["--joints", "1,2,3"], ["--joints", "2"]),
])
def test_cli_errors(capsys, argv, words):
    code, _, err = run(capsys, "continuation", *argv)
    assert code == 2
    for w in words:
        assert w in err
