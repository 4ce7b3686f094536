"""Issue 25: ground friction (anisotropic Coulomb, limit surfaces) through the task, the contact
solve, the maxima and the studies: its limits (the paper's wheel, sticking above the critical
friction), agreement with an independent assembly, Pinocchio and the other cone-program backends,
the certificate of the maxima and the problem files and commands."""

import json

import numpy as np
import pytest
from helpers import ground_system, random_q, random_task, reyes_task

from frictionwrench import PushingTask
from frictionwrench.cli import main
from frictionwrench.contact import ContactSystem, solve_contact
from frictionwrench.errors import InputError, ProblemFileError
from frictionwrench.io import load_problem
from frictionwrench.metrics import maxima
from frictionwrench.model.ground import Ground
from frictionwrench.solvers.socp import available_socp_solvers, solve_socp
from frictionwrench.studies.continuation import critical_friction


def ground_task(rng, n_links, model, mu_long=0.05, mu_lat=0.1, **kw):
    return random_task(rng, n_links, mu=0.1).with_(ground=Ground(model, mu_long, mu_lat, **kw))


def torques(rng, system, n):
    """``n`` torques inside the ellipsoid ``tau^T W tau <= 1`` of ``system``, and their ball points."""
    x = rng.normal(size=(n, system.W.shape[-1]))
    x *= rng.uniform(0.05, 1, (n, 1)) / np.linalg.norm(x, axis=1, keepdims=True)
    T = np.linalg.inv(np.linalg.cholesky(system.W)).T
    return x @ T.T, x


# -- the model's limits -----------------------------------------------------------------------
@pytest.mark.parametrize("n_links", [2, 3, 5, 8])
def test_mu_long_zero_is_the_papers_wheel(n_links):
    """A coulomb ground with mu_long = 0 on the wheels' links, at their positions, is the wheel model:
    the same lambda_n (lateral forces), the same object force and accelerations, to round-off."""
    rng = np.random.default_rng(2500 + n_links)
    for _ in range(3):
        wheels = random_task(rng, n_links, mu=rng.uniform(0.05, 0.5))
        if not wheels.wheel_links:
            continue
        ground = wheels.with_(ground=Ground("coulomb", 0.0, wheels.mu, links=wheels.wheel_links,
                                            positions=wheels.wheel_positions))
        q = random_q(rng, wheels.snake)
        s_w, s_g = ContactSystem.assemble(wheels, q, 2), ContactSystem.assemble(ground, q, 2)
        tau = torques(rng, s_w, 40)[0]
        a, b = solve_contact(s_w, tau), solve_contact(s_g, tau)
        k = s_w.n_contact_rows
        scale = np.abs(a.lam).max()
        np.testing.assert_allclose(b.lam[:, k + 1::2], a.lam[:, k:], rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(b.lam[:, :k], a.lam[:, :k], rtol=0, atol=1e-12 * scale)
        assert np.all(b.lam[:, k::2] == 0)                                    # f_t = 0: free rolling
        np.testing.assert_allclose(b.a_obj, a.a_obj, rtol=0, atol=1e-12 * np.abs(a.a_obj).max(initial=1e-300))
        np.testing.assert_allclose(b.qdd, a.qdd, rtol=0, atol=1e-11 * np.abs(a.qdd).max())


@pytest.mark.parametrize("model", ["coulomb", "limit-surface"])
def test_above_the_critical_friction_every_contact_sticks(model):
    """From mu_crit on (found by the bisection of ground_critical), scenario 2 is scenario 3 for every
    torque of the ellipsoid: every ground contact sticks and the accelerations are scenario 3's; a
    little below it, some torque of the ellipsoid makes a contact slide (the direction it found)."""
    rng = np.random.default_rng(2510)
    task = ground_task(rng, 4, model, mu_long=0.1, mu_lat=0.1, links=(0, 2))     # the snake can still move
    q = random_q(rng, task.snake)
    crit = critical_friction(ContactSystem.assemble(task, q, 3))
    s3 = ContactSystem.assemble(task, q, 3)
    above = ContactSystem.assemble(task, q, 2, mu=1.000001 * crit.mu_crit)
    tau = np.vstack([torques(rng, above, 200)[0], crit.tau])
    sol, stuck = solve_contact(above, tau), solve_contact(s3, tau)
    assert np.all(sol.ground == "stick")
    scale = np.abs(stuck.a_obj).max() + np.abs(stuck.qdd).max()
    assert scale > 1e-3 * np.abs(solve_contact(ContactSystem.assemble(task, q, 1), tau).qdd).max()
    np.testing.assert_allclose(sol.qdd, stuck.qdd, rtol=0, atol=1e-8 * scale)
    np.testing.assert_allclose(sol.a_obj, stuck.a_obj, rtol=0, atol=1e-8 * scale)
    below = ContactSystem.assemble(task, q, 2, mu=0.99 * crit.mu_crit)
    assert np.any(solve_contact(below, crit.tau).ground == np.array("slide"))


# -- the assembly ------------------------------------------------------------------------------
@pytest.mark.parametrize("model", ["coulomb", "limit-surface"])
def test_the_ground_rows_match_an_independent_assembly(model):
    """D, C, the blocks and the semi-axes of ContactSystem against tests/helpers.ground_system (built
    from the link Jacobians directly), on random tasks of 2 to 9 links."""
    rng = np.random.default_rng(2520)
    for n_links in range(2, 10):
        task = random_task(rng, n_links, mu=0.1)
        q = random_q(rng, task.snake)
        system = ContactSystem.assemble(task.with_(ground=Ground(model, 0.05, 0.1)), q, 2)
        D, C, c_ext, lo, hi, blocks, s = ground_system(task, q, model)
        np.testing.assert_allclose(system.D, D, rtol=1e-12, atol=1e-13 * np.abs(D).max())
        np.testing.assert_allclose(system.C, C, rtol=1e-12, atol=1e-13 * np.abs(C).max())
        assert system.blocks == tuple(blocks)
        np.testing.assert_allclose(system.semi_axes, s, rtol=1e-15)


@pytest.mark.parametrize("model", ["coulomb", "limit-surface"])
def test_the_ground_rows_match_pinocchio(model):
    """Each ground row is minus the velocity of the link along u_k, perp(u_k) (at the contact point)
    and, for a limit surface, minus its angular velocity: Pinocchio's frame Jacobians give the same."""
    pin = pytest.importorskip("pinocchio")
    from helpers import pinocchio_model

    rng = np.random.default_rng(2530)
    for n_links in (2, 4, 7):
        task = random_task(rng, n_links, mu=0.1)
        positions = None if model == "limit-surface" else tuple(rng.uniform(0, task.snake.lengths))
        gtask = task.with_(ground=Ground(model, 0.05, 0.1, positions=positions))
        snake = gtask.snake
        q = random_q(rng, snake)
        system = ContactSystem.assemble(gtask, q, 2)
        model_, joints, _ = pinocchio_model(snake)
        contacts = gtask.ground_contacts()
        frames = [model_.addFrame(pin.Frame(f"g{k}", joints[k], pin.SE3(np.eye(3), np.array(
            [p - (snake.base_point if k == 0 else 0.0), 0.0, 0.0])), pin.FrameType.OP_FRAME))
            for k, p in zip(contacts.links, contacts.positions)]
        data = model_.createData()
        pin.computeJointJacobians(model_, data, q)
        pin.updateFramePlacements(model_, data)
        theta = snake.link_angles(q)
        rows = []
        for k, f in zip(contacts.links, frames):
            J = pin.getFrameJacobian(model_, data, f, pin.LOCAL_WORLD_ALIGNED)
            u = np.array([np.cos(theta[k]), np.sin(theta[k])])
            rows += [-(u @ J[:2]), -(np.array([-u[1], u[0]]) @ J[:2])] + ([-J[5]] if model == "limit-surface" else [])
        k0 = system.n_contact_rows
        np.testing.assert_allclose(system.A[k0:, :snake.n_dof], np.array(rows), rtol=1e-12, atol=1e-13)
        assert np.all(system.A[k0:, snake.n_dof:] == 0)                   # the ground does not touch the object


# -- the solve -----------------------------------------------------------------------------------
@pytest.mark.parametrize("model", ["coulomb", "limit-surface"])
def test_every_backend_agrees_with_the_exact_solver(model):
    """clarabel (direct) and cvxpy's clarabel and scs give the exact solver's accelerations (to 1e-6 of
    those of the snake without ground, scenario 1) and constraint accelerations (to 1e-6 of ``c``)
    (lambda itself is not unique where D is singular: more ground rows than degrees of
    freedom), on random tasks of 2 to 9 links."""
    pytest.importorskip("clarabel")
    rng = np.random.default_rng(2540)
    names = [s for s in available_socp_solvers() if s != "exact"]
    assert "clarabel" in names
    for n_links in range(2, 10):
        task = ground_task(rng, n_links, model)
        q = random_q(rng, task.snake)
        system = ContactSystem.assemble(task, q, 2)
        tau = torques(rng, system, 6)[0]
        exact = solve_contact(system, tau)
        assert exact.solver == "socp exact" and np.all(exact.relative_residual <= 1e-10)
        free = solve_contact(ContactSystem.assemble(task, q, 1), tau)          # the motion the torques make
        motion = max(np.abs(free.qdd).max(), np.abs(free.a_obj).max())
        args = (system.D, system.c(tau), system.lo, system.hi, system.blocks, system.semi_axes)
        for name in names:
            other = solve_socp(*args, name)
            ok = other.success                  # (judged by frictionwrench's residual at the backend's tolerance)
            assert ok.mean() >= 0.5, (name, other.status)   # (the rates: benchmarks/results/socp.md)
            qdd, a_obj = system.accelerations(tau[ok], other.lam[ok])
            for got, want, scale in ((a_obj, exact.a_obj[ok], motion), (qdd, exact.qdd[ok], motion),
                                     (other.w[ok], exact.w[ok], np.abs(system.c(tau)).max())):
                np.testing.assert_allclose(got, want, rtol=0, atol=1e-6 * scale, err_msg=f"{name}, {n_links} links")


@pytest.mark.parametrize("scale", [1e-6, 1e-3, 1.0, 1e3, 1e6])
def test_answers_are_accepted_and_perturbed_ones_rejected_at_any_scale(scale):
    """Masses (and the object's) scaled by ``scale`` and lengths by ``1 / scale``: the exact answer is
    accepted with the same relative residual, and the answer with one ground force moved by 1e-6 of
    its size is rejected, whatever the units."""
    from frictionwrench import RigidObject, Snake
    from frictionwrench.solvers.socp import cone_residuals

    rng = np.random.default_rng(2550)
    base = ground_task(rng, 4, "limit-surface")
    s, o = base.snake, base.obj
    snake = Snake(s.lengths / scale, s.masses * scale, s.inertias * scale / scale ** 2, com=s.com / scale,
                  base_point=s.base_point / scale)
    obj = RigidObject(o.mass * scale, o.inertia * scale / scale ** 2, tuple(np.asarray(o.com_offset) / scale))
    task = base.with_(snake=snake, obj=obj, contact_position=base.contact_position / scale)
    q = snake.configuration(rng.uniform(-2, 2, 3), [0.0, 0.0, 0.3])
    system = ContactSystem.assemble(task, q, 2)
    tau = torques(rng, system, 20)[0]
    sol = solve_contact(system, tau)
    args = (system.D, system.c(tau)[0], system.lo, system.hi, system.blocks, system.semi_axes)
    assert np.max(cone_residuals(*args, sol.lam[0])) <= 1e-10
    moved = sol.lam[0].copy()
    j = system.blocks[1][1]
    moved[j] -= 1e-6 * np.abs(sol.lam[0]).max()
    assert np.max(cone_residuals(*args, moved)) > 1e-8


def test_solve_reports_the_ground_states_and_refuses_box_solvers():
    rng = np.random.default_rng(2560)
    task = ground_task(rng, 3, "coulomb")
    system = ContactSystem.assemble(task, random_q(rng, task.snake), 2)
    sol = solve_contact(system, np.array([0.3, -0.2]))
    assert len(sol.ground) == 3 and set(sol.ground) <= {"stick", "slide"} and sol.wheels == []
    assert sol.to_dict()["ground"] == sol.ground
    assert system.row_names[1:] == [f"ground {k} {r}" for k in (1, 2, 3) for r in ("t", "n")]
    with pytest.raises(InputError, match="does not solve cone programs"):
        solve_contact(system, np.array([0.3, -0.2]), solver="osqp")
    s3 = ContactSystem.assemble(task, random_q(rng, task.snake), 3)
    assert solve_contact(s3, np.array([0.3, -0.2])).ground == ["stick"] * 3


# -- the maxima -----------------------------------------------------------------------------------
def test_the_forces_are_lipschitz_in_ball_coordinates():
    """The certificate of method 'lipschitz': sqrt(Psi) and sqrt(Omega) change by at most the distance
    of two points of the unit ball (the projection onto a convex set is nonexpansive)."""
    rng = np.random.default_rng(2570)
    for model in ("coulomb", "limit-surface"):
        task = ground_task(rng, 4, model)
        system = ContactSystem.assemble(task, random_q(rng, task.snake), 2)
        T = np.linalg.inv(np.linalg.cholesky(system.W)).T
        x = rng.normal(size=(400, 3))
        x /= np.maximum(np.linalg.norm(x, axis=1, keepdims=True), 1)
        y = x + rng.normal(size=x.shape) * rng.uniform(1e-4, 0.5, (400, 1))
        y /= np.maximum(np.linalg.norm(y, axis=1, keepdims=True), 1)
        a, b = solve_contact(system, x @ T.T), solve_contact(system, y @ T.T)
        gap = np.linalg.norm(x - y, axis=1)
        for f in ("lambda_norm2", "a_obj_norm2"):
            change = np.abs(np.sqrt(getattr(a, f)) - np.sqrt(getattr(b, f)))
            assert np.all(change <= gap * (1 + 1e-9) + 1e-12), f
        assert np.all(a.lambda_norm2 <= np.linalg.norm(x, axis=1) ** 2 * (1 + 1e-9))   # Psi <= ||x||^2


@pytest.mark.parametrize("model", ["coulomb", "limit-surface"])
def test_maxima_match_a_dense_reference_and_stay_below_their_bounds(model):
    """Table I's snake on such a ground: Psi_max and Omega_max within 1e-6 of the best of 20,000 torques
    on the ellipsoid (and a 100 x 200 grid of its interior), never below them by more, and the
    certified upper bounds above both."""
    from frictionwrench.io import load_problem as load

    task = load(f"reyes2017_{model.replace('-', '_')}").task
    for joints in ([-135.0, -135.0], [30.0, -60.0], [90.0, 45.0]):
        q = task.snake.configuration(np.radians(joints), [0, 0, 0])
        system = ContactSystem.assemble(task, q, 2)
        m = maxima(system)
        assert m.method == "lipschitz"
        T = np.linalg.inv(np.linalg.cholesky(system.W)).T
        angle = np.linspace(0, 2 * np.pi, 20000, endpoint=False)
        circle = np.stack([np.cos(angle), np.sin(angle)], axis=1)
        ball = (np.linspace(0.005, 1, 100)[:, None, None] * circle[::100][None]).reshape(-1, 2)
        psi = solve_contact(system, circle @ T.T).lambda_norm2.max()
        omega = solve_contact(system, np.vstack([ball, circle]) @ T.T).a_obj_norm2.max()
        for found, upper, ref, name in ((m.psi_max, m.psi_max_upper, psi, "psi"),
                                        (m.omega_max, m.omega_max_upper, omega, "omega")):
            assert found >= ref - 1e-6 * max(ref, 1e-300) - 1e-12, (joints, name, found, ref)
            assert upper >= max(found, ref), (joints, name)
        # the maximizing torques give the values found
        sol = solve_contact(system, np.array([m.tau_psi_max, m.tau_omega_max]))
        np.testing.assert_allclose([sol.lambda_norm2[0], sol.a_obj_norm2[1]], [m.psi_max, m.omega_max], rtol=1e-9,
                                   atol=1e-15)
    with pytest.raises(InputError, match="lipschitz"):
        maxima(system, method="piecewise")
    with pytest.raises(InputError, match="does not apply"):
        maxima(system, method="eigen")


# -- problem files and the command line ------------------------------------------------------------
def test_problem_files_read_every_ground_key(tmp_path):
    task = load_problem("reyes2017_limit_surface").task
    assert task.ground.model == "limit-surface" and task.mu == 0.1 and task.wheel_links == ()
    g = task.ground_contacts()
    np.testing.assert_allclose(g.semi_axes(), np.tile([0.05 * 9.81, 0.1 * 9.81, 0.1 * 9.81 * 0.15 / 4], (3, 1)))
    base = open(load_problem("reyes2017_coulomb").source).read()
    cases = {
        'mu_lat = 0.1 ': ("ground.mu_lat", 'mu_lat = [0.1, 0.2] '),
        "# links = [1, 2, 3]": ("ground.links", "links = [1, 1]"),
        'model = "coulomb"': ("ground.model", 'model = "sand"'),
    }
    for old, (key, new) in cases.items():
        path = tmp_path / "p.toml"
        path.write_text(base.replace(old, new, 1))
        with pytest.raises(ProblemFileError, match=key.replace(".", r"\.")):
            load_problem(str(path))
    path.write_text(base + "\n[wheels]\nmu = 0.1\n")
    with pytest.raises(ProblemFileError, match="replaces the wheels"):
        load_problem(str(path))
    path.write_text(base.replace("mu_long = 0.05", "mu_long = 0.05\npositions = [0.1, 0.1, 0.2]"))
    with pytest.raises(ProblemFileError, match="off link 3"):
        load_problem(str(path))


def test_the_command_line_scales_the_ground_with_mu(capsys):
    assert main(["solve", "--problem", "reyes2017_coulomb", "--tau", "0.05,0.02", "--mu", "0.3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["ground"]) == 3 and out["rows"][1:3] == ["ground 1 t", "ground 1 n"]
    task = load_problem("reyes2017_coulomb").task.with_(mu=0.3)
    np.testing.assert_allclose(task.ground_contacts().mu_lat, 0.3)
    np.testing.assert_allclose(task.ground_contacts().mu_long, 0.15)       # the ratio mu_long / mu_lat kept
    system = ContactSystem.assemble(task, task.snake.configuration(np.radians([-135.0, -135.0]), [0, 0, 0]), 2)
    np.testing.assert_allclose(out["lambda"], solve_contact(system, np.array([0.05, 0.02])).lam, rtol=1e-12)
    assert main(["maxima", "--problem", "reyes2017_limit_surface", "--scenario", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["ground"]["model"] == "limit-surface" and out["scenarios"]["2"]["method"] == "lipschitz"
    assert main(["solve", "--problem", "reyes2017_coulomb", "--tau", "0.05,0.02"]) == 0
    text = capsys.readouterr().out
    assert "coulomb ground, mu_long = 0.05, mu_lat = 0.1" in text and "ground link 1" in text


def test_a_ground_replaces_the_wheels_in_python():
    task = reyes_task()
    with_ground = task.with_(ground=Ground("coulomb", 0.05, 0.2))
    assert with_ground.wheel_links == () and with_ground.mu == 0.2
    with pytest.raises(InputError):
        PushingTask(task.snake, task.obj, ground=Ground("coulomb", 0.05, 0.2), wheel_links=(1, 2))
    with pytest.raises(InputError, match="Ground model"):
        Ground("wheels", 0.1, 0.1)


def test_sweep_and_continuation_with_a_ground(tmp_path, capsys):
    """A sweep of a coulomb ground gives each configuration's maxima (and records the ground); the
    continuation runs from scenario 1 at mu = 0 to scenario 3 at mu_crit."""
    from frictionwrench import sweep
    from frictionwrench.studies.continuation import friction_curves

    problem = load_problem("reyes2017_coulomb")
    grid = np.array([-90.0, 45.0])
    result = sweep(problem, 2, grid_deg=grid)
    assert result.method == "lipschitz" and result.options()["ground"]["model"] == "coulomb"
    for k, joints in enumerate(result.joints_deg):
        system = ContactSystem.assemble(problem.task, problem.task.snake.configuration(np.radians(joints)), 2)
        m = maxima(system)
        np.testing.assert_allclose([result.psi_max[k], result.omega_max[k]], [m.psi_max, m.omega_max], rtol=1e-12)
        assert result.omega_max_upper[k] >= result.omega_max[k]
    q = problem.task.snake.configuration(np.radians([-90.0, 45.0]))
    curves = friction_curves(problem.task, q, mu=[0.0, 0.02, 0.05])
    assert curves.method[0] == "eigen" and curves.method[1] == "lipschitz" and curves.mu_crit > 0.05
    s1 = maxima(ContactSystem.assemble(problem.task, q, 1))
    assert curves.psi_max[0] == s1.psi_max
    assert main(["continuation", "--problem", "reyes2017_coulomb", "--joints=-90,45", "--mu-grid", "0,0.05,1",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["method"] == ["eigen", "lipschitz", "eigen"] and out["psi_max"][2] == out["psi_max_s3"]


def test_the_simulation_refuses_a_ground_it_does_not_model():
    """simulate models the wheels only: a ground of coulomb friction is refused by name (scenario 2),
    never simulated as if it had no friction."""
    from frictionwrench.simulation import simulate

    task = load_problem("reyes2017_coulomb").task
    q = task.snake.configuration(np.radians([-135.0, -135.0]))
    with pytest.raises(InputError, match="wheels only"):
        simulate(task, q, (0.05, -0.02), 0.01, 1e-3)
    assert main(["simulate", "--problem", "reyes2017_coulomb", "--tau", "0.05,-0.02", "--duration", "0.01"]) == 2


def test_what_knows_box_rows_only_refuses_a_ground():
    """The wrench sets and the exact friction path of the wheels refuse a ground by name (they would
    read its rows as free, scenario 3), never answer for another model."""
    from frictionwrench import compute_torque_polytope
    from frictionwrench.studies.friction_path import friction_path

    task = load_problem("reyes2017_coulomb").task
    system = ContactSystem.assemble(task, task.snake.configuration(np.radians([-135.0, -135.0])), 2)
    with pytest.raises(InputError, match="ellipse or ellipsoid limit sets"):
        compute_torque_polytope(system, tau_max=0.1)
    with pytest.raises(InputError, match="friction_curves"):
        friction_path(system, np.array([0.05, 0.01]))
