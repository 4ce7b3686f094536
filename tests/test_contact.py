"""Contact forces: KKT conditions, bounds, scenario limits, Pinocchio, projectors, invariance."""

import numpy as np
import pytest

from frictionwrench import ContactSystem, PushingTask, RigidObject, Snake, solve_contact, solve_box_lcp
from frictionwrench.metrics import projectors as P
from helpers import pinocchio_system, random_q, random_task, reyes_task


def random_cases(seed, count=20, links=(2, 3, 5, 9), **kw):
    rng = np.random.default_rng(seed)
    for k in range(count):
        task = random_task(rng, links[k % len(links)], **kw)
        q = random_q(rng, task.snake)
        tau = rng.normal(scale=0.5, size=task.snake.n_joints)
        yield rng, task, q, tau


@pytest.mark.parametrize("scenario", [1, 2, 3])
def test_kkt_conditions_and_power_bound(scenario):
    for _, task, q, tau in random_cases(1 + scenario, mu=0.2):
        s = ContactSystem.assemble(task, q, scenario)
        sol = solve_contact(s, tau)
        lam, w = sol.lam, s.D @ sol.lam + s.c(tau)
        np.testing.assert_allclose(w, sol.w, atol=1e-12)
        assert lam[0] >= 0 and w[0] >= -1e-12 and abs(lam[0] * w[0]) < 1e-12
        b = s.hi[1:]
        assert np.all(np.abs(lam[1:]) <= b * (1 + 1e-15))
        inside = np.abs(lam[1:]) < b
        assert np.all(np.abs(w[1:][inside]) < 1e-10)
        # friction opposes sliding: lam_k = +b_k => w_k <= 0
        assert np.all(w[1:][lam[1:] >= b] <= 1e-12) and np.all(w[1:][lam[1:] <= -b] >= -1e-12)
        # ||lambda||^2 <= c^T D^-1 c <= ||f||^2 (docs/model.md section 3)
        c = s.c(tau)
        cDc = c @ np.linalg.solve(s.D, c)
        assert sol.lambda_norm2 <= cDc * (1 + 1e-10) + 1e-14
        assert cDc <= sol.f_norm2 * (1 + 1e-10)
        # accelerations satisfy the equations of motion I a = f + A^T lambda (eq. 14)
        f = np.concatenate([s.B @ tau, task.external_wrench])
        a = np.concatenate([sol.qdd, sol.a_obj])
        I = np.block([[s.M_s, np.zeros((len(q), 3))], [np.zeros((3, len(q))), s.I_obj]])
        np.testing.assert_allclose(I @ a, f + s.A.T @ lam, atol=1e-10)
        np.testing.assert_allclose(s.A @ a, w, atol=1e-10)


def test_scenario_2_limits_are_scenarios_1_and_3():
    for _, task, q, tau in random_cases(11):
        s1 = solve_contact(ContactSystem.assemble(task, q, 1), tau)
        s2 = solve_contact(ContactSystem.assemble(task, q, 2, mu=0.0), tau)
        np.testing.assert_allclose(s2.lam, np.concatenate([s1.lam, np.zeros(len(s2.lam) - 1)]), atol=1e-13)
        np.testing.assert_allclose(s2.a_obj, s1.a_obj, atol=1e-13)
        s3 = solve_contact(ContactSystem.assemble(task, q, 3), tau)
        big = np.abs(s3.lam).max() / (task.g * task.snake.masses.min()) * 10 + 1
        s2 = solve_contact(ContactSystem.assemble(task, q, 2, mu=big), tau)
        np.testing.assert_allclose(s2.lam, s3.lam, atol=1e-12)
        assert s2.wheels == ["stick"] * len(task.wheel_links)


def test_constrained_dynamics_match_pinocchio():
    """Scenario 3 with the contact active: all rows are equalities, Pinocchio's KKT solve applies."""
    pin = pytest.importorskip("pinocchio")
    checked = 0
    for _, task, q, tau in random_cases(21, count=40):
        s = ContactSystem.assemble(task, q, 3)
        sol = solve_contact(s, tau)
        if sol.contact != "active":
            continue
        A_c, A_w, _, _, model, data, q_full = pinocchio_system(task, q)
        A_pin = np.vstack([A_c, A_w])          # in frictionwrench's row conventions (wheels -t_k . v_k)
        np.testing.assert_allclose(s.A, A_pin, atol=1e-12)
        tau_full = np.concatenate([np.zeros(3), tau, np.zeros(3)])
        ddq = pin.forwardDynamics(model, data, q_full, np.zeros_like(q_full), tau_full, A_pin,
                                  np.zeros(len(A_pin)))
        np.testing.assert_allclose(np.concatenate([sol.qdd, sol.a_obj]), ddq, atol=1e-9)
        # Pinocchio's lambda_c acts as J^T lambda_c on the system: compare the generalized forces
        np.testing.assert_allclose(s.A.T @ sol.lam, A_pin.T @ data.lambda_c, atol=1e-9)
        checked += 1
    assert checked >= 10


def test_closed_form_projectors_match_solver_when_all_rows_are_active():
    checked = 0
    for rng, task, q, tau in random_cases(31, count=40):
        task = task.with_(external_wrench=tuple(rng.normal(scale=0.1, size=3)))
        s = ContactSystem.assemble(task, q, 3)
        sol = solve_contact(s, tau)
        if sol.contact != "active":
            continue
        f_obj = np.asarray(task.external_wrench)
        f = np.concatenate([s.B @ tau, f_obj])
        np.testing.assert_allclose(sol.lam, -P.constraint_projector(s) @ f, atol=1e-10)          # eq. 19
        np.testing.assert_allclose(P.constraint_projector(s) @ s.A.T, np.eye(s.n_rows), atol=1e-10)  # eq. 17
        np.testing.assert_allclose(sol.lambda_norm2, f @ P.psi_matrix(s) @ f, rtol=1e-10)      # eq. 20-21
        np.testing.assert_allclose(sol.lam, P.lambda_phi_tau(s) @ tau + P.lambda_phi_fobj(s) @ f_obj,
                                   atol=1e-10)                                                 # eq. 22-24
        Iinv = np.linalg.inv(np.block([[s.M_s, np.zeros((len(q), 3))], [np.zeros((3, len(q))), s.I_obj]]))
        a = Iinv @ P.orthogonal_projector(s) @ f                                               # eq. 25-26
        np.testing.assert_allclose(np.concatenate([sol.qdd, sol.a_obj]), a, atol=1e-10)
        np.testing.assert_allclose(sol.a_obj, P.aobj_phi_tau(s) @ tau + P.aobj_phi_fobj(s) @ f_obj,
                                   atol=1e-10)                                                 # eq. 27-29
        a_tau = P.aobj_phi_tau(s) @ tau
        np.testing.assert_allclose(a_tau @ s.I_obj @ a_tau, tau @ P.omega_tau(s) @ tau, rtol=1e-10)  # eq. 31
        checked += 1
    assert checked >= 10


# -- invariance (docs/model.md section 6) ---------------------------------------------------------
def metrics(task, q, scenario, tau):
    sol = solve_contact(ContactSystem.assemble(task, q, scenario), tau)
    return np.array([sol.lambda_norm2, sol.a_obj_norm2, sol.f_norm2])


def reversed_description(task, q):
    """The same robot described from its head: link i becomes n-1-i (another base link)."""
    snake = task.snake
    n = snake.n_links
    L = snake.lengths
    rsnake = Snake(L[::-1], snake.masses[::-1], snake.inertias[::-1], com=(L - snake.com)[::-1])
    theta = snake.link_angles(q)
    head = snake.joint_positions(q)[-1]
    rq = rsnake.configuration(-q[3:][::-1], [head[0], head[1], theta[-1] + np.pi])
    c = n - 1 - task.contact_link
    rtask = PushingTask(rsnake, RigidObject(task.obj.mass, task.obj.inertia,
                                            (-task.obj.com_offset[0], task.obj.com_offset[1])),
                        c, L[task.contact_link] - task.contact_position, -task.side,
                        tuple(n - 1 - k for k in task.wheel_links),
                        tuple(L[k] - s for k, s in zip(task.wheel_links, task.wheel_positions)), task.mu, task.g)
    return rtask, rq


@pytest.mark.parametrize("scenario", [1, 2, 3])
def test_metrics_do_not_depend_on_the_base_link(scenario):
    for _, task, q, tau in random_cases(41 + scenario, count=12):
        rtask, rq = reversed_description(task, q)
        # same physical chain: the link COMs coincide
        np.testing.assert_allclose(rtask.snake.com_positions(rq)[::-1], task.snake.com_positions(q), atol=1e-12)
        # the torques act on the same joints, reversed, with the opposite sign convention
        np.testing.assert_allclose(metrics(rtask, rq, scenario, -tau[::-1]), metrics(task, q, scenario, tau),
                                   rtol=1e-9, atol=1e-14)
        # |COM| is invariant; the angle is measured from the link's tail-to-head axis, which flips
        (r1, a1), (r2, a2) = rtask.com_polar(rq), task.com_polar(q)
        assert r1 == pytest.approx(r2, rel=1e-12)
        assert np.cos(a1) == pytest.approx(-np.cos(a2), abs=1e-12) and np.sin(a1) == pytest.approx(np.sin(a2), abs=1e-12)


@pytest.mark.parametrize("scenario", [1, 2, 3])
def test_metrics_do_not_depend_on_base_point_or_world_frame(scenario):
    for rng, task, q, tau in random_cases(51 + scenario, count=12):
        ref = metrics(task, q, scenario, tau)
        # another base point on link 1, same link placement
        bp = rng.uniform(0, task.snake.lengths[0])
        snake2 = Snake(task.snake.lengths, task.snake.masses, task.snake.inertias, com=task.snake.com, base_point=bp)
        tail = task.snake.joint_positions(q)[0]
        u = np.array([np.cos(q[2]), np.sin(q[2])])
        q2 = q.copy()
        q2[:2] = tail + bp * u
        np.testing.assert_allclose(metrics(task.with_(snake=snake2), q2, scenario, tau), ref, rtol=1e-9, atol=1e-14)
        # a rotated and translated world
        a = rng.uniform(-np.pi, np.pi)
        R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        q3 = q.copy()
        q3[:2] = R @ q[:2] + rng.normal(size=2)
        q3[2] = q[2] + a
        np.testing.assert_allclose(metrics(task, q3, scenario, tau), ref, rtol=1e-9, atol=1e-14)
        # the mirror image: joints and the contact side flip, torques flip
        q4 = q.copy()
        q4[1], q4[2:] = -q[1], -q[2:]
        np.testing.assert_allclose(metrics(task.with_(side=-task.side), q4, scenario, -tau), ref,
                                   rtol=1e-9, atol=1e-14)


def test_metrics_do_not_depend_on_the_sign_of_a_wheel_row():
    for rng, task, q, tau in random_cases(61, count=12):
        s = ContactSystem.assemble(task, q, 2)
        S = np.diag(np.where(rng.random(s.n_rows) < 0.5, -1.0, 1.0))
        S[0, 0] = 1.0  # the contact row is unilateral: its sign is fixed by the physics
        ref = solve_box_lcp(s.D, s.c(tau), s.lo, s.hi)
        flip = solve_box_lcp(S @ s.D @ S, S @ s.c(tau), s.lo, s.hi)  # symmetric wheel boxes
        np.testing.assert_allclose(S @ flip.lam, ref.lam, atol=1e-12)
        assert flip.lam @ S @ s.D @ S @ flip.lam == pytest.approx(ref.lam @ s.D @ ref.lam, rel=1e-10)


def test_dependent_rows_give_unique_wrench_and_accelerations():
    """Two wheels on one link at the same point make two equal rows: D is singular."""
    snake = Snake.uniform(3, 0.15, 1.0, 0.002)
    base = PushingTask(snake, RigidObject(100.0, 0.2), wheel_links=(1, 2), mu=0.5)
    q = snake.configuration(np.radians([-60, 40]))
    # rows of a wheel twice: emulate with a task whose system is stacked by hand
    s = ContactSystem.assemble(base, q, 3)
    A = np.vstack([s.A, s.A[1]])
    Iinv = np.linalg.inv(np.block([[s.M_s, np.zeros((5, 3))], [np.zeros((3, 5)), s.I_obj]]))
    D = A @ Iinv @ A.T
    for tau in np.random.default_rng(5).normal(scale=0.05, size=(20, 2)):
        f = np.concatenate([s.B @ tau, np.zeros(3)])
        res = solve_box_lcp(D, A @ Iinv @ f, [0, -np.inf, -np.inf, -np.inf], np.inf)
        assert res.status == "solved"
        ref = solve_contact(s, tau)
        np.testing.assert_allclose(A.T @ res.lam, s.A.T @ ref.lam, atol=1e-10)
        assert res.lam @ D @ res.lam == pytest.approx(ref.lambda_norm2, rel=1e-9, abs=1e-15)


def test_fig1_solution_is_physical():
    task = reyes_task()
    q = task.snake.configuration(np.radians([-135, -135]))
    s = ContactSystem.assemble(task, q, 2)
    sol = solve_contact(s, [0.01, -0.02])
    # a pushing contact accelerates the object along the contact normal (+y for side left)
    assert sol.contact == "active" and sol.a_obj[1] > 0
    np.testing.assert_allclose(sol.a_obj, [0, sol.lam[0] / task.obj.mass, 0], atol=1e-15)
