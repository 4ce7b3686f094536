"""Coulomb friction at contacts, several contacts and obstacles (docs/model.md section 9)."""

import json

import numpy as np
import pytest

from frictionwrench import ContactSystem, InputError, ProblemFileError, PushingTask, SolverError, load_problem, maxima, \
    solve_box_lcp, solve_contact, solve_friction_contact
from frictionwrench.cli import main
from frictionwrench.model.contact import Contact
from frictionwrench.solvers.mixed import mixed_residual, solve_mixed
from helpers import pinocchio_model, random_q, random_task, reyes_task


def one_contact(rng, n_links, mu):
    return random_task(rng, n_links).with_mu_object(mu)


def two_on_object(rng, n_links, mu):
    """Links 0 and 2 touching one object on the same side, both with friction ``mu``."""
    t = random_task(rng, n_links)
    side = int(rng.choice([1, -1]))
    return t.with_(contacts=(Contact(0, rng.uniform(0, t.snake.lengths[0]), side, mu=mu),
                             Contact(2, rng.uniform(0, t.snake.lengths[2]), side, mu=mu)))


def with_obstacle(rng, n_links, mu):
    """An object contact on link 0 with friction and a frictional obstacle contact on the last link."""
    t = random_task(rng, n_links)
    last = n_links - 1
    return t.with_(contacts=(Contact(0, None, 1, mu=mu),
                             Contact(last, rng.uniform(0, t.snake.lengths[last]), -1, "obstacle", mu=0.5 * mu)))


BUILDERS = {"one contact": one_contact, "two contacts": two_on_object, "obstacle": with_obstacle}


def check_coulomb(system, sol, tau):
    """Every row's conditions, with ``w`` recomputed from the accelerations as ``A a`` (eq. 12)."""
    lam = sol.lam
    w = np.einsum("...ij,...j->...i", system.A, np.concatenate([sol.qdd, sol.a_obj], axis=-1))
    scale = np.abs(system.c(tau)).max() + np.abs(system.D).max() * np.abs(lam).max() + 1e-300
    np.testing.assert_allclose(w, sol.w, atol=1e-10 * scale)
    f_scale = np.abs(lam).max() + 1e-300
    tol_w, tol_f = 1e-9 * scale, 1e-12 * f_scale
    row, states = 0, []
    for ct, state in zip(system.task.contacts, sol.contact):
        ln, wn = lam[row], w[row]
        assert ln >= 0 and wn >= -tol_w and min(ln, wn) <= max(tol_w, tol_f)
        if ct.mu > 0:
            lt, wt = lam[row + 1], w[row + 1]
            assert abs(lt) <= ct.mu * ln + tol_f
            if abs(lt) < ct.mu * ln - tol_f:            # strictly inside the cone: no sliding
                assert abs(wt) <= tol_w and state == "stick"
            elif ln > tol_f and lt > 0:                 # on the +mu edge: w_t <= 0 (slides along -t)
                assert wt <= tol_w and state in ("stick", "slide+")
            elif ln > tol_f:
                assert wt >= -tol_w and state in ("stick", "slide-")
            else:
                assert state == "separated"
        states.append(state)
        row += ct.n_rows
    lo, hi = system.lo[row:], system.hi[row:]
    x, ww = lam[row:], w[row:]
    assert np.all(x >= lo - tol_f) and np.all(x <= hi + tol_f)
    inside = (x > lo + tol_f) & (x < hi - tol_f)
    assert np.all(np.abs(ww[inside]) <= tol_w)
    assert np.all(ww[x >= hi - tol_f] <= tol_w) and np.all(ww[x <= lo + tol_f] >= -tol_w)
    return states


@pytest.mark.parametrize("kind", sorted(BUILDERS))
@pytest.mark.parametrize("scenario", [1, 2, 3])
def test_coulomb_conditions_row_by_row(kind, scenario):
    rng = np.random.default_rng([7, scenario, len(kind)])
    seen = set()
    for trial in range(6):
        task = BUILDERS[kind](rng, 4, mu=float(rng.choice([0.2, 0.6, 1.5])))
        system = ContactSystem.assemble(task, random_q(rng, task.snake), scenario)
        for tau in rng.normal(scale=2.0, size=(5, 3)):
            sol = solve_contact(system, tau)
            assert sol.status.startswith("solved") and sol.relative_residual <= 1e-10
            seen.update(check_coulomb(system, sol, tau))
    assert {"stick", "separated"} & seen and seen & {"slide+", "slide-"}   # the tests reach sliding


@pytest.mark.parametrize("mu", [0.0, 1e-9, 1e-3, 1.0, 1e3, 1e6])
@pytest.mark.parametrize("kind", sorted(BUILDERS))
def test_every_friction_coefficient_solves(kind, mu):
    """From frictionless to sticking (1e6, the problem files' largest ``mu``), on one and two object
    contacts and an obstacle, each answer checked row by row by Coulomb's conditions (issue 29: at
    ``mu = 1e6`` the acceptance test used to reject every state pattern on some processors)."""
    rng = np.random.default_rng([29, len(kind), int(np.log10(mu)) + 20 if mu else 99])
    for trial in range(4):
        task = BUILDERS[kind](rng, 4, mu=mu)
        q = random_q(rng, task.snake)
        for scenario in (1, 2, 3):
            system = ContactSystem.assemble(task, q, scenario)
            tau = rng.normal(scale=2.0, size=(6, 3))
            batch = solve_contact(system, tau)
            for j in range(len(tau)):
                sol = solve_contact(system, tau[j])
                assert sol.status.startswith("solved") and sol.relative_residual <= 1e-10
                check_coulomb(system, sol, tau[j])
                np.testing.assert_allclose(batch.lam[j], sol.lam, rtol=1e-9, atol=1e-12 * np.abs(sol.lam).max())


def test_batch_equals_single_solves():
    """Bit for bit is the property: a problem's forces do not depend on the batch it is solved in (studies
    chunk their batches)."""
    rng = np.random.default_rng(11)
    task = two_on_object(rng, 4, 0.4)
    q = np.stack([random_q(rng, task.snake) for _ in range(3)])
    batch = ContactSystem.assemble(task, q, 2)
    tau = rng.normal(size=(3, 4, 3))
    sol = solve_contact(batch, tau)
    for k in range(3):
        for j in range(4):
            one = solve_contact(batch[k], tau[k, j])
            np.testing.assert_allclose(sol.lam[k, j], one.lam, rtol=1e-12, atol=1e-12)
            assert list(sol.contact[k, j]) == one.contact


def test_mu_zero_is_the_frictionless_model_exactly():
    rng = np.random.default_rng(3)
    for _ in range(5):
        task = random_task(rng, 4)
        q = random_q(rng, task.snake)
        again = task.with_mu_object(0.3).with_mu_object(0.0)
        assert again == task
        for scenario in (1, 2, 3):
            a, b = (ContactSystem.assemble(t, q, scenario) for t in (task, again))
            tau = rng.normal(size=3)
            sa, sb = solve_contact(a, tau), solve_contact(b, tau)
            assert np.array_equal(sa.lam, sb.lam) and sa.contact == sb.contact == sa.contact
    # several frictionless contacts go through the box path; the mixed solver agrees with it
    task = two_on_object(rng, 4, 0.0)
    system = ContactSystem.assemble(task, random_q(rng, task.snake), 2)
    c = system.c(rng.normal(size=(6, 3)))
    box = solve_box_lcp(system.D, c, system.lo, system.hi)
    lam, err, status = solve_mixed(system.D[None], c, system.lo[None], system.hi[None], [], [], [])
    np.testing.assert_allclose(lam, box.lam, rtol=1e-10, atol=1e-12)
    tau = rng.normal(size=3)
    sol = solve_contact(system, tau)
    assert sol.solver == "exact" and len(sol.contact) == 2
    check_coulomb(system, sol, tau)


def test_large_mu_is_a_sticking_bilateral_contact():
    """With mu huge, a closed contact's tangential row is the bilateral ``w_t = 0`` (the tangential
    rows are stored free, so the box LCP of lo, hi is the bilateral model)."""
    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(20):
        task = one_contact(rng, 4, 1e6)
        system = ContactSystem.assemble(task, random_q(rng, task.snake), 2)
        tau = rng.normal(size=3)
        bilateral = solve_box_lcp(system.D, system.c(tau), system.lo, system.hi)
        if bilateral.lam[0] <= 1e-6:
            continue
        sol = solve_contact(system, tau)
        np.testing.assert_allclose(sol.lam, bilateral.lam, rtol=1e-9, atol=1e-9 * np.abs(sol.lam).max())
        assert sol.contact == ["stick"]
        checked += 1
    assert checked >= 5


def test_mixed_solve_against_solve_friction_contact_and_enumeration():
    rng = np.random.default_rng(8)
    compared = 0
    for _ in range(10):
        task = two_on_object(rng, 4, float(rng.uniform(0.1, 1.0)))
        system = ContactSystem.assemble(task, random_q(rng, task.snake), 1)   # no wheels: Siconos' layout
        normal, tangent, mu = system.cones
        assert normal.tolist() == [0, 2] and tangent.tolist() == [1, 3]
        tau = rng.normal(size=3)
        sol = solve_contact(system, tau)
        ref = solve_friction_contact(system.D, system.c(tau), mu, solver="enumerate")
        if ref.unique:
            np.testing.assert_allclose(sol.lam, ref.r, rtol=1e-9, atol=1e-12 * np.abs(ref.r).max())
            assert sol.contact == ref.states
            compared += 1
        # with wheels (scenario 2): Lemke and the pattern solve against every pattern
        s2 = ContactSystem.assemble(task, system.q, 2)
        c = s2.c(rng.normal(size=(4, 3)))
        lam_l, err_l, st_l = solve_mixed(s2.D[None], c, s2.lo[None], s2.hi[None], *s2.cones)
        lam_e, err_e, st_e = solve_mixed(s2.D[None], c, s2.lo[None], s2.hi[None], *s2.cones, solver="enumerate")
        unique = st_e == "solved"
        np.testing.assert_allclose(lam_l[unique], lam_e[unique], rtol=1e-9, atol=1e-10)
        assert np.all(err_l <= 1e-10)
        # without the pattern solve (the maxima search's call): Lemke's answers, as accurate
        lam_u, err_u, st_u = solve_mixed(s2.D[None], c, s2.lo[None], s2.hi[None], *s2.cones, polish=False)
        np.testing.assert_allclose(lam_u[unique], lam_e[unique], rtol=1e-9, atol=1e-10)
        assert np.all(err_u <= 1e-10) and all(st.startswith("solved") for st in st_u)
    assert compared >= 5


def test_mixed_residual_is_row_wise_and_detects_violations():
    """The acceptance test of the mixed solve: unchanged by any positive row scaling of (D, c) and by
    the units of a contact's forces, zero at the exact answer, and large at a perturbed one."""
    rng = np.random.default_rng(2)
    task = with_obstacle(rng, 4, 0.5)
    s = ContactSystem.assemble(task, random_q(rng, task.snake), 2)
    c = s.c(rng.normal(size=(1, 3)))
    args = (s.D[None], c, s.lo[None], s.hi[None], *s.cones)
    lam, res, _ = solve_mixed(*args)
    assert res[0] <= 1e-12
    n = s.n_rows
    rows = np.exp(rng.uniform(-20, 20, n))                      # any row scaling
    units = np.ones(n)                                          # per contact (n, t rows together), and a wheel
    units[:2], units[2:4], units[4:] = 1e-7, 1e6, 1e3
    D2, c2 = rows[:, None] * s.D * units[None, :], rows * c
    lam2 = lam / units
    scaled = mixed_residual(D2[None], c2, s.lo[None] / units, s.hi[None] / units, *s.cones, lam2)[1][0]
    assert scaled <= 1e-12
    rejected = 0
    for row in range(n):                # a perturbed answer: rejected, or projected back onto the solution
        for sign in (1.0, -1.0):
            bad = lam.copy()
            bad[0, row] += sign * 1e-3 * (1 + abs(bad[0, row]))
            moved, ref = mixed_residual(*args, bad)
            if np.array_equal(moved, lam):
                continue
            assert ref[0] > 1e-6, (row, sign, ref)
            again = mixed_residual(D2[None], c2, s.lo[None] / units, s.hi[None] / units, *s.cones, bad / units)[1][0]
            np.testing.assert_allclose(again, ref[0], rtol=1e-6)
            rejected += 1
    assert rejected >= n


@pytest.mark.parametrize("scenario", [1, 3])
@pytest.mark.parametrize("kind", sorted(BUILDERS))
def test_maxima_eigen_against_sampled_on_cone_tasks(scenario, kind):
    rng = np.random.default_rng([4, scenario, len(kind)])
    for _ in range(2):
        task = BUILDERS[kind](rng, 3, mu=float(rng.uniform(0.2, 1.0)))
        system = ContactSystem.assemble(task, random_q(rng, task.snake), scenario)
        exact = maxima(system)
        assert exact.method == "eigen"
        sampled = maxima(system, method="sampled")
        for key in ("psi_max", "omega_max"):
            e, s = getattr(exact, key), getattr(sampled, key)
            assert e >= s * (1 - 1e-9) - 1e-15 and s >= e * (1 - 1e-3)
        # the maximizing torques attain the maxima through the solve
        assert solve_contact(system, exact.tau_psi_max).lambda_norm2 == pytest.approx(exact.psi_max, rel=1e-9)
        assert solve_contact(system, exact.tau_omega_max).a_obj_norm2 == pytest.approx(exact.omega_max, rel=1e-9)


def test_maxima_chooses_sampled_with_wheel_bounds_and_batches_agree():
    rng = np.random.default_rng(9)
    task = one_contact(rng, 3, 0.5)
    q = np.stack([random_q(rng, task.snake) for _ in range(2)])
    batch = ContactSystem.assemble(task, q, 2)
    out = maxima(batch, n_directions=36, n_radii=3)
    assert out.method == "sampled"
    for k in range(2):
        one = maxima(batch[k], n_directions=36, n_radii=3)
        assert one.psi_max == pytest.approx(out.psi_max[k], rel=1e-12)
        # no torque sample beats the sampled maximum
        taus = rng.normal(size=(200, 2))
        taus /= np.sqrt(np.einsum("ni,ij,nj->n", taus, batch[k].W, taus))[:, None]
        assert solve_contact(batch[k], taus).lambda_norm2.max() <= one.psi_max * (1 + 1e-9)


def test_metrics_invariant_under_world_frame():
    rng = np.random.default_rng(12)
    task = with_obstacle(rng, 4, 0.7)
    q = random_q(rng, task.snake)
    moved = q.copy()
    moved[:3] += [3.0, -2.0, 1.1]
    tau = rng.normal(size=3)
    a, b = (solve_contact(ContactSystem.assemble(task, x, 2), tau) for x in (q, moved))
    np.testing.assert_allclose(a.lam, b.lam, rtol=1e-9, atol=1e-12)
    assert a.a_obj_norm2 == pytest.approx(b.a_obj_norm2, rel=1e-9) and a.contact == b.contact


def test_obstacle_has_zero_grasp_column_and_row_names():
    rng = np.random.default_rng(1)
    task = with_obstacle(rng, 4, 0.3)
    s = ContactSystem.assemble(task, random_q(rng, task.snake), 2)
    assert s.row_names[:4] == ["contact 1 n", "contact 1 t", "contact 2 (obstacle) n", "contact 2 (obstacle) t"]
    assert np.all(s.G[:, 2:] == 0) and np.any(s.G[:, :2] != 0)
    assert task.wheel_links == (1, 2)


def test_contact_and_task_errors():
    snake = reyes_task().snake
    for kw, words in ((dict(link=1.5), "link"), (dict(link=0, side=0), "side"),
                      (dict(link=0, touches="wall"), "touches"), (dict(link=0, mu=-1), "mu")):
        with pytest.raises(InputError, match=words):
            Contact(**kw)
    base = reyes_task()
    with pytest.raises(InputError, match=r"contacts\[0\].link"):
        base.with_(contacts=(Contact(5),))
    with pytest.raises(InputError, match="position"):
        base.with_(contacts=(Contact(0, 0.5),))
    with pytest.raises(InputError, match="non-empty"):
        base.with_(contacts=())
    with pytest.raises(InputError, match="point"):
        PushingTask(snake, base.obj, contact_type="point", contacts=(Contact(0, mu=0.2),))
    with pytest.raises(InputError, match="wheel_links"):
        base.with_(contacts=(Contact(0), Contact(1)), wheel_links=(1, 2))
    two = base.with_(contacts=(Contact(0), Contact(2, touches="obstacle")))
    assert two.wheel_links == (1,) and two.contact_link == 0
    with pytest.raises(InputError, match="contacts"):
        two.with_(contact_link=1)


CONTACTS_FILE = """
name = "two contacts and a wall"
[snake]
n_links = 4
length = 0.15
mass = 1.0
inertia = 0.002
[object]
kappa = 100
inertia = 0.2
[[contacts]]
link = 1
mu = 0.3
[[contacts]]
link = 3
position = 0.05
side = "left"
mu = 0.3
[[contacts]]
link = 4
side = "right"
touches = "obstacle"
mu = 0.5
[wheels]
mu = 0.1
"""


def test_problem_file_with_contacts(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text(CONTACTS_FILE)
    task = load_problem(str(f)).task
    assert [(c.link, c.side, c.touches, c.mu) for c in task.contacts] == [
        (0, 1, "object", 0.3), (2, 1, "object", 0.3), (3, -1, "obstacle", 0.5)]
    assert task.contacts[0].position == pytest.approx(0.075) and task.contacts[1].position == 0.05
    assert task.wheel_links == (1,)
    s = ContactSystem.assemble(task, task.snake.configuration(np.radians([-90, 60, 30])), 2)
    assert s.n_rows == 7 and s.cones[0].tolist() == [0, 2, 4]
    check_coulomb(s, solve_contact(s, [0.3, -0.2, 0.1]), np.array([0.3, -0.2, 0.1]))


@pytest.mark.parametrize("old, new, words", [
    ("mu = 0.5\n", "mu = -0.5\n", ["contacts[3].mu", "out of range"]),
    ('touches = "obstacle"', 'touches = "wall"', ["contacts[3].touches", "'object' or 'obstacle'"]),
    ("link = 4", "link = 5", ["contacts[3].link", "1..4"]),
    ("position = 0.05", "position = 0.5", ["contacts[2].position", "on link 3"]),
    ("position = 0.05", "positon = 0.05", ["unknown key", "contacts[2]", "positon"]),
    ("link = 3\n", "", ["missing key", "contacts[2]", "link"]),
    ("mu = 0.3\n[[contacts]]\nlink = 3", "mu = true\n[[contacts]]\nlink = 3", ["contacts[1].mu", "number"]),
    ("[wheels]\nmu = 0.1", "[wheels]\nmu = 0.1\nlinks = [2, 3]", ["wheels.links", "contact links 1, 3, 4"]),
    ("[wheels]", "[contact]\nlink = 1\n[wheels]", ["exactly one of [contact]", "[[contacts]]"]),
])
def test_problem_file_contacts_errors(tmp_path, old, new, words):
    assert old in CONTACTS_FILE
    f = tmp_path / "bad.toml"
    f.write_text(CONTACTS_FILE.replace(old, new, 1))
    with pytest.raises(ProblemFileError) as info:
        load_problem(str(f))
    for w in words + [str(f)]:
        assert w in str(info.value)


def test_problem_file_needs_a_contact(tmp_path):
    f = tmp_path / "none.toml"
    text = CONTACTS_FILE.split("[[contacts]]")[0] + "[wheels]\nmu = 0.1\n"
    f.write_text(text)
    with pytest.raises(ProblemFileError, match="exactly one of"):
        load_problem(str(f))
    f.write_text(text.replace("[snake]", "contacts = 3\n[snake]"))
    with pytest.raises(ProblemFileError, match="array of tables"):
        load_problem(str(f))


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_mu_object(capsys, tmp_path):
    args = ("solve", "--joints=-135,-135", "--tau", "1,0.5", "--json")
    code, out, _ = run(capsys, *args, "--mu-object", "0.3")
    assert code == 0
    data = json.loads(out)
    task = reyes_task().with_mu_object(0.3)
    s = ContactSystem.assemble(task, task.snake.configuration(np.radians([-135, -135])), 2)
    sol = solve_contact(s, [1.0, 0.5])
    assert data["lambda"] == sol.lam.tolist() and len(data["lambda"]) == 4     # normal, tangential, 2 wheels
    assert data["contact"] == sol.contact and data["contact"][0] in ("stick", "slide+", "slide-", "separated")
    _, plain, _ = run(capsys, *args)
    _, zero, _ = run(capsys, *args, "--mu-object", "0")
    assert zero == plain
    code, _, err = run(capsys, *args, "--mu-object", "-0.1")
    assert code != 0 and "--mu-object" in err and "Traceback" not in err
    f = tmp_path / "c.toml"
    f.write_text(CONTACTS_FILE)
    code, out, _ = run(capsys, "solve", "--problem", str(f), "--joints=-90,60,30", "--tau", "0.3,-0.2,0.1", "--json")
    assert code == 0 and len(json.loads(out)["contact"]) == 3 and len(json.loads(out)["lambda"]) == 7


@pytest.mark.parametrize("kind", sorted(BUILDERS))
def test_critical_friction_with_cones(kind):
    """mu_crit over the stick/slide patterns: no sampled torque needs more, the reported torque needs it,
    and scenario 2 at mu_crit equals scenario 3 on the samples."""
    from frictionwrench import critical_friction

    rng = np.random.default_rng([21, len(kind)])
    task = BUILDERS[kind](rng, 4, mu=0.6)
    q = random_q(rng, task.snake)
    s3 = ContactSystem.assemble(task, q, 3)
    cf = critical_friction(s3)
    b = task.friction_bounds(1.0)
    T = np.linalg.inv(np.linalg.cholesky(s3.W)).T
    x = rng.normal(size=(3000, 3))
    tau = (x / np.linalg.norm(x, axis=1, keepdims=True)) @ T.T
    k0 = s3.n_contact_rows
    need = (np.abs(solve_contact(s3, tau).lam[:, k0:]) / b).max()
    assert need <= cf.mu_crit * (1 + 1e-9) and need >= 0.9 * cf.mu_crit
    at = np.abs(solve_contact(s3, cf.tau).lam[k0:]) / b
    assert at.max() == pytest.approx(cf.mu_crit, rel=1e-9)
    s2 = ContactSystem.assemble(task, q, 2, mu=cf.mu_crit * (1 + 1e-12))
    np.testing.assert_allclose(solve_contact(s2, tau).lam, solve_contact(s3, tau).lam, rtol=1e-9, atol=1e-9)


def test_wrench_sets_refuse_cone_rows():
    from frictionwrench import compute_ellipsoid, compute_torque_polytope

    task = reyes_task().with_mu_object(0.3)
    system = ContactSystem.assemble(task, task.snake.configuration(np.radians([-135, -135])), 2)
    with pytest.raises(InputError, match="cone rows"):
        compute_ellipsoid(system)
    with pytest.raises(InputError, match="cone rows"):
        compute_torque_polytope(system, tau_max=1.0)


def test_cli_maxima_mu_object(capsys):
    code, out, _ = run(capsys, "maxima", "--joints=-135,-135", "--scenario", "3", "--mu-object", "0.5", "--json")
    assert code == 0
    data = json.loads(out)["scenarios"]["3"]
    task = reyes_task().with_mu_object(0.5)
    m = maxima(ContactSystem.assemble(task, task.snake.configuration(np.radians([-135, -135])), 3))
    assert data["psi_max"] == m.psi_max and data["omega_max"] == m.omega_max and data["method"] == "eigen"


def test_mixed_solve_reports_a_problem_without_solution():
    """``w_n = -lambda_n - 1 < 0`` for every ``lambda_n >= 0``: no pattern solves it; Lemke's ray and the
    enumeration both say so, and the answer is NaN, never a wrong one."""
    D = np.array([[[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]])
    c = np.array([[-1.0, 0.3, 0.2]])
    lo, hi = np.array([[0.0, -np.inf, -0.1]]), np.array([[np.inf, np.inf, 0.1]])
    for solver in ("lemke", "enumerate"):
        lam, err, status = solve_mixed(D, c, lo, hi, [0], [1], [0.5], solver=solver)
        assert status[0].startswith("no solution") and np.all(np.isnan(lam)) and not err[0] <= 1e-10
    with pytest.raises(InputError, match="solver"):
        solve_mixed(D, c, lo, hi, [0], [1], [0.5], solver="nsgs")


def test_rows_match_pinocchio_jacobians():
    """Every contact row of ``A = [-J_s, G^T]`` against Pinocchio's point Jacobians: an object contact's
    rows are ``d . (J_obj,p - J_link,p)`` (``d = n, t``), an obstacle's ``-d . J_link,p``; the object's
    COM placed by ``com_offset`` from the first object contact (docs/model.md section 9)."""
    pin = pytest.importorskip("pinocchio")
    rng = np.random.default_rng(31)
    for build in (two_on_object, with_obstacle):
        for _ in range(4):
            task = build(rng, 4, 0.5)
            q = random_q(rng, task.snake)
            s = ContactSystem.assemble(task, q, 2)
            snake, obj = task.snake, task.obj
            model, joints, obj_joint = pinocchio_model(snake, obj)
            theta = snake.link_angles(q)
            first = task.contacts[0]
            u0 = np.array([np.cos(theta[first.link]), np.sin(theta[first.link])])
            n0 = first.side * np.array([-u0[1], u0[0]])
            p0 = snake.point_position(q, first.link, first.position)
            com_obj = p0 + obj.com_offset[0] * u0 + obj.com_offset[1] * n0
            frames = []
            for i, ct in enumerate(task.contacts):
                p = snake.point_position(q, ct.link, ct.position)
                x = ct.position - (snake.base_point if ct.link == 0 else 0.0)
                f_link = model.addFrame(pin.Frame(f"link{i}", joints[ct.link],
                                                  pin.SE3(np.eye(3), np.array([x, 0, 0.0])), pin.FrameType.OP_FRAME))
                f_obj = model.addFrame(pin.Frame(f"obj{i}", obj_joint,
                                                 pin.SE3(np.eye(3), np.array([*(p - com_obj), 0.0])),
                                                 pin.FrameType.OP_FRAME))
                frames.append((ct, f_link, f_obj))
            data = model.createData()
            q_full = np.concatenate([q, [com_obj[0], com_obj[1], 0.0]])
            pin.computeJointJacobians(model, data, q_full)
            pin.updateFramePlacements(model, data)
            Jw = lambda f: pin.getFrameJacobian(model, data, f, pin.LOCAL_WORLD_ALIGNED)[:2]  # noqa: E731
            rows = []
            for ct, f_link, f_obj in frames:
                t = np.array([np.cos(theta[ct.link]), np.sin(theta[ct.link])])
                n = ct.side * np.array([-t[1], t[0]])
                rel = Jw(f_obj) - Jw(f_link) if ct.touches == "object" else -Jw(f_link)
                rows += [n @ rel] + ([t @ rel] if ct.mu > 0 else [])
            np.testing.assert_allclose(s.A[:len(rows)], np.array(rows), atol=1e-12)


def test_with_keeps_contacts_consistent():
    from frictionwrench import Snake

    base = reyes_task()
    task = base.with_mu_object(0.4)
    longer = task.with_(snake=Snake.uniform(5, 0.3, 1.0, 0.002))
    assert longer.contacts == (Contact(0, 0.15, 1, "object", 0.4),) and longer.wheel_links == (1, 2, 3, 4)
    moved = task.with_(contact_position=0.02, side=-1)
    assert moved.contacts == (Contact(0, 0.02, -1, "object", 0.4),) and moved.contact_position == 0.02
    assert moved.with_mu_object(0.0) == base.with_(contact_position=0.02, side=-1)
    two = task.with_(contacts=(Contact(0, mu=0.4), Contact(2, 0.1, touches="obstacle")))
    assert two.with_(mu=0.3).contacts == two.contacts and two.with_(mu=0.3).wheel_links == (1,)


def test_sweep_with_friction_at_the_object(tmp_path, capsys):
    """``sweep --mu-object``: the eigen maxima of the cone task, and the friction in the metadata."""
    import csv

    import frictionwrench as fw

    out = tmp_path / "s.csv"
    assert main(["sweep", "--problem", "reyes2017", "--scenario", "3", "--grid", "-135,135,135",
                 "--mu-object", "0.5", "--out", str(out), "--no-progress"]) == 0
    rows = list(csv.DictReader(out.open()))
    p = fw.load_problem("reyes2017")
    task = p.task.with_mu_object(0.5)
    for row in rows:
        q = task.snake.configuration(np.radians([float(row["phi_1_deg"]), float(row["phi_2_deg"])]))
        m = fw.maxima(fw.ContactSystem.assemble(task, q, 3))
        assert float(row["omega_max_W_per_s"]) == pytest.approx(m.omega_max, rel=1e-12)
    frictionless = fw.sweep(p, 3, grid_deg=[-135.0, 0.0, 135.0])
    assert max(float(r["omega_max_W_per_s"]) for r in rows) > frictionless.omega_max.max()
    meta = json.loads(out.with_suffix(".json").read_text())
    assert meta["options"]["contacts"][0]["mu"] == 0.5 and meta["options"]["contacts"][0]["link"] == 1


def test_sampled_cone_maxima_of_a_batch_equal_each_systems_own():
    """The compass search solves only the systems with a live start: a batch whose systems converge
    after different numbers of steps gives each system's own maxima and torques, bit for bit."""
    p = load_problem("reyes2017")
    joints = np.array([[-135.0, -135.0], [-45.0, 75.0], [15.0, -105.0], [105.0, 45.0], [135.0, 135.0]])
    q = np.hstack([np.zeros((len(joints), 3)), np.radians(joints)])
    batch = ContactSystem.assemble(p.task.with_mu_object(0.5), q, 2)
    out = maxima(batch, n_directions=36, n_radii=3)
    assert out.method == "sampled"
    singles = [maxima(batch[k], n_directions=36, n_radii=3) for k in range(len(joints))]
    for k, one in enumerate(singles):
        assert (one.psi_max, one.omega_max) == (out.psi_max[k], out.omega_max[k])
        np.testing.assert_array_equal(one.tau_psi_max, out.tau_psi_max[k])
        np.testing.assert_array_equal(one.tau_omega_max, out.tau_omega_max[k])
    # the searches end at different steps, and the converged systems are not solved again
    assert len({one.evaluations for one in singles}) > 1
    assert out.evaluations < max(one.evaluations for one in singles)


@pytest.mark.parametrize("n_links", [4, 11])
def test_ten_contacts_are_not_enumerated(n_links):
    """Ten contacts with friction have 4^10 patterns (issue 29: maxima, sweep --scenario 2 and
    continuation hung on them): the exact enumeration is refused with its size, maxima samples
    instead and reports a failed solve with its reason, quickly."""
    from frictionwrench import critical_friction
    from frictionwrench.metrics import MAX_PATTERNS, MaximaProblem, choose_method, contact_patterns

    task = reyes_task(n_links=n_links)
    contacts = tuple(Contact(k % n_links, 0.01 + 0.013 * k, 1 if k % 2 else -1, "object" if k < 5 else "obstacle",
                             mu=0.3) for k in range(10))
    task = task.with_(contacts=contacts)
    q = task.snake.configuration(np.radians(np.linspace(-120, 100, n_links - 1)))
    for scenario in (1, 2, 3):
        system = ContactSystem.assemble(task, q, scenario)
        assert choose_method(system) == "sampled"
        with pytest.raises(InputError, match=rf"1\.05e\+06 contact patterns.*\(at most {MAX_PATTERNS}\)"):
            contact_patterns(MaximaProblem.of(system))
        try:
            m = maxima(system)
            assert m.method == "sampled" and np.isfinite(m.psi_max)
        except SolverError as exc:
            assert "too many to enumerate" in str(exc) or "patterns" in str(exc)
    if task.wheel_links:
        with pytest.raises(InputError, match="contact patterns"):
            critical_friction(ContactSystem.assemble(task, q, 2))
