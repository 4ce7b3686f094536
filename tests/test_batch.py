"""One ContactSystem for one or many configurations: the vectorized assembly against Pinocchio and
against single assemblies (point contacts, welded bases, sides, contact links), batch indexing and
stacking, batched solves, and translation invariance (issue 11 item 4)."""

import numpy as np
import pytest

from frictionwrench import ContactSystem, InputError, solve_contact
from helpers import pinocchio_model, pinocchio_system, random_q, random_task, reyes_task

FIELDS = ("q", "A", "J_s", "G", "M_s", "D", "C", "c_ext", "lo", "hi", "W", "Minv_B", "Minv_Js")


def variant(rng, n_links, kind):
    """A random task: the paper's contact, a point contact, or a welded base (with or without a point contact)."""
    if kind == "normal":
        return random_task(rng, n_links, mu=rng.uniform(0.05, 1.0))
    c = n_links - 1 if kind != "point" else int(rng.integers(n_links))
    base = random_task(rng, n_links, mu=rng.uniform(0.05, 1.0), contact_link=c)
    return base.with_(contact_type="point" if kind != "welded" else "normal", welded_base=kind != "point",
                      wheel_links=None, wheel_positions=None)


def configurations(rng, snake, K):
    return np.stack([random_q(rng, snake) for _ in range(K)])


def assert_close(got, want, name, rtol=1e-12):
    finite = np.isfinite(want)
    assert np.array_equal(finite, np.isfinite(got)) and np.array_equal(got[~finite], want[~finite]), name
    scale = np.abs(want[finite]).max(initial=1.0)
    np.testing.assert_allclose(got[finite], want[finite], rtol=rtol, atol=1e-14 * scale, err_msg=name)


# -- the vectorized assembly against Pinocchio -----------------------------------------------
@pytest.mark.parametrize("n_links", range(2, 10))
def test_vectorized_assembly_matches_pinocchio(n_links):
    """Mass matrix, Jacobians (the rows of A) and the Delassus matrix D = A I^-1 A^T, the torque map C
    and the torque metric W of a batch, for every task variant, against Pinocchio one by one."""
    pytest.importorskip("pinocchio")
    rng = np.random.default_rng(1000 + n_links)
    for kind in ("normal", "point", "welded", "welded+point"):
        task = variant(rng, n_links, kind)
        q = configurations(rng, task.snake, 3)
        for scenario in (1, 2):
            batch = ContactSystem.assemble(task, q, scenario)
            assert batch.is_batch and len(batch) == 3
            for k in range(3):
                A_c, A_w, I, B = pinocchio_system(task, q[k])[:4]
                A = A_c if scenario == 1 else np.vstack([A_c, A_w])
                n_s = batch.M_s.shape[-1]
                np.testing.assert_allclose(batch.M_s[k], I[:n_s, :n_s], rtol=1e-12, atol=1e-14, err_msg=kind)
                np.testing.assert_allclose(batch.A[k], A, rtol=1e-12, atol=1e-13, err_msg=kind)
                Iinv = np.linalg.inv(I)
                for got, want, name in ((batch.D[k], A @ Iinv @ A.T, "D"), (batch.C[k], A @ Iinv @ B, "C"),
                                        (batch.W[k], B.T @ Iinv @ B, "W")):
                    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-11 * np.abs(want).max(),
                                               err_msg=f"{kind} {name}")


def test_vectorized_snake_kinematics_match_pinocchio():
    """Snake methods on a batch of configurations: link Jacobians, COM positions, mass matrices."""
    pin = pytest.importorskip("pinocchio")
    rng = np.random.default_rng(77)
    for n_links in (2, 4, 9):
        task = random_task(rng, n_links)
        snake = task.snake
        q = configurations(rng, snake, 4)
        M, J, com = snake.mass_matrix(q), snake.link_jacobians(q), snake.com_positions(q)
        assert M.shape == (4, n_links + 2, n_links + 2) and J.shape == (4, n_links, 3, n_links + 2)
        model, joints, _ = pinocchio_model(snake)
        for i, jid in enumerate(joints):
            model.addFrame(pin.Frame(f"com{i}", jid, pin.SE3(np.eye(3), np.array(
                [snake.com[i] - (snake.base_point if i == 0 else 0.0), 0, 0])), pin.FrameType.OP_FRAME))
        for k in range(4):
            data = model.createData()
            M_pin = pin.crba(model, data, q[k])
            np.testing.assert_allclose(M[k], np.triu(M_pin) + np.triu(M_pin, 1).T, rtol=1e-12, atol=1e-14)
            pin.computeJointJacobians(model, data, q[k])
            pin.updateFramePlacements(model, data)
            for i in range(n_links):
                fid = model.getFrameId(f"com{i}")
                Jf = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
                np.testing.assert_allclose(J[k, i, :2], Jf[:2], atol=1e-13)
                np.testing.assert_allclose(J[k, i, 2], Jf[5], atol=1e-13)
                np.testing.assert_allclose(com[k, i], data.oMf[fid].translation[:2], atol=1e-13)


# -- batch against single assemblies ---------------------------------------------------------
@pytest.mark.parametrize("kind", ["normal", "point", "welded", "welded+point"])
@pytest.mark.parametrize("scenario", [1, 2, 3])
def test_batch_equals_single_assemblies(kind, scenario):
    """Bit for bit is the property: a batch is the single system with a leading axis (docs/model.md section
    7), so chunked studies give the values of single calls."""
    rng = np.random.default_rng(10 * len(kind) + scenario)
    for n_links in (2, 3, 5):
        task = variant(rng, n_links, kind)
        q = configurations(rng, task.snake, 5)
        batch = ContactSystem.assemble(task, q, scenario, mu=0.4)
        for k in range(5):
            single = ContactSystem.assemble(task, q[k], scenario, mu=0.4)
            assert not single.is_batch and single.mu == batch[k].mu == 0.4
            for name in FIELDS:
                assert_close(getattr(batch[k], name), getattr(single, name), name)
            assert batch[k].row_names == single.row_names == batch.row_names
        if scenario == 2:
            np.testing.assert_array_equal(batch.hi[:, batch.n_contact_rows:],
                                          np.broadcast_to(task.friction_bounds(0.4), (5, batch.n_rows - batch.n_contact_rows)))


def test_indexing_stacking_and_errors():
    task = reyes_task()
    q = configurations(np.random.default_rng(3), task.snake, 6)
    batch = ContactSystem.assemble(task, q, 2)
    assert len(batch) == 6 and batch[-1].q.tolist() == q[-1].tolist()
    sub = batch[1:4]
    assert sub.is_batch and len(sub) == 3 and np.array_equal(sub.D, batch.D[1:4])
    assert np.array_equal(batch[[5, 0]].q, q[[5, 0]])
    with pytest.raises(IndexError):
        batch[6]
    single = batch[0]
    one = single.as_batch()
    assert one.is_batch and len(one) == 1 and np.array_equal(one[0].D, single.D) and batch.as_batch() is batch
    with pytest.raises(TypeError, match="no len"):
        len(single)
    with pytest.raises(TypeError, match="cannot be indexed"):
        single[0]
    # stacking systems of other friction coefficients keeps each one's bounds
    mus = [0.0, 0.05, 0.3]
    stack = ContactSystem.stack([ContactSystem.assemble(task, q[0], 2, mu=m) for m in mus] + [batch[2:4]])
    assert len(stack) == 5 and np.array_equal(stack.mu, mus + [task.mu] * 2)
    np.testing.assert_allclose(stack.hi[:3, 1], [task.snake.masses[1] * task.g * m for m in mus])
    assert stack[1].mu == 0.05 and np.array_equal(stack[3].D, batch[2].D)
    with pytest.raises(InputError, match="row layout"):
        ContactSystem.stack([batch[0], ContactSystem.assemble(task, q[0], 1)])
    with pytest.raises(InputError, match="non-empty list"):
        ContactSystem.stack([])
    with pytest.raises(InputError, match=r"q must have shape \(5,\) or \(K, 5\)"):
        ContactSystem.assemble(task, np.zeros((3, 4)), 2)
    with pytest.raises(InputError, match="q must be finite"):
        ContactSystem.assemble(task, np.full((2, 5), np.nan), 2)
    with pytest.raises(InputError, match="scenario"):
        ContactSystem.assemble(task, q, 4)
    with pytest.raises(InputError, match=r"tau must have shape \(6, 2\) or \(6, N, 2\)"):
        batch.c(np.zeros(2))
    # what takes one configuration says so
    from frictionwrench import compute_ellipsoid, compute_torque_polytope, friction_path
    for call in (lambda: friction_path(batch, [0.1, 0.1]),
                 lambda: compute_ellipsoid(batch), lambda: compute_torque_polytope(batch, tau_max=1.0)):
        with pytest.raises(InputError, match="takes one ContactSystem .* got a batch of 6"):
            call()


@pytest.mark.parametrize("kind", ["normal", "point", "welded"])
def test_batched_solves_equal_single_solves(kind):
    """solve_contact on a batch: one torque per configuration (K, n_a) or N of them (K, N, n_a)."""
    rng = np.random.default_rng(len(kind))
    task = variant(rng, 4, kind)
    q = configurations(rng, task.snake, 4)
    batch = ContactSystem.assemble(task, q, 2)
    tau = rng.normal(scale=0.3, size=(4, 5, 3))
    many = solve_contact(batch, tau)
    one = solve_contact(batch, tau[:, 0])
    assert many.lam.shape == (4, 5, batch.n_rows) and one.lam.shape == (4, batch.n_rows)
    for k in range(4):
        ref = solve_contact(batch[k], tau[k])
        for name in ("lam", "w", "qdd", "a_obj", "lambda_norm2", "a_obj_norm2", "f_norm2"):
            np.testing.assert_allclose(getattr(many, name)[k], getattr(ref, name), rtol=1e-12, atol=1e-14)
            np.testing.assert_allclose(getattr(one, name)[k], getattr(ref, name)[0], rtol=1e-12, atol=1e-14)
        assert many.contact[k].tolist() == list(ref.contact) and many.wheels[k].tolist() == ref.wheels.tolist()
        # equations of motion I a = f + A^T lambda (eq. 14) on each configuration
        s = batch[k]
        f = np.concatenate([s.B @ tau[k, 0], task.external_wrench])
        n_s = s.M_s.shape[0]
        I = np.block([[s.M_s, np.zeros((n_s, 3))], [np.zeros((3, n_s)), s.I_obj]])
        np.testing.assert_allclose(I @ np.concatenate([one.qdd[k], one.a_obj[k]]), f + s.A.T @ one.lam[k],
                                   atol=1e-10)


def test_com_polar_of_a_batch_equals_single():
    """Bit for bit is the property: the batch's polar angle COM is the single one's, configuration by
    configuration."""
    rng = np.random.default_rng(7)
    for n_links in (2, 4):
        task = random_task(rng, n_links)
        q = configurations(rng, task.snake, 8)
        r, a = task.com_polar(q)
        want = np.array([task.com_polar(qk) for qk in q])
        np.testing.assert_allclose(r, want[:, 0], rtol=1e-13)
        np.testing.assert_allclose(np.exp(1j * a), np.exp(1j * want[:, 1]), atol=1e-13)
        assert np.all((a > -np.pi) & (a <= np.pi))


def test_scenario_1_closed_form():
    """Scenario 1 has one row: D_00 = ||row||^2_{I^-1}; C_0 tau is the acceleration of the contact by tau.
    lambda_c = max(0, -C_0 tau) / D_00 solves the one-row LCP; checked on a batch."""
    rng = np.random.default_rng(3)
    task = random_task(rng, 5)
    batch = ContactSystem.assemble(task, configurations(rng, task.snake, 20), 1)
    tau = rng.normal(scale=0.2, size=(20, 4))
    sol = solve_contact(batch, tau)
    c0 = np.einsum("ka,ka->k", batch.C[:, 0], tau)
    np.testing.assert_allclose(sol.lam[:, 0], np.maximum(0, -c0) / batch.D[:, 0, 0], rtol=1e-12, atol=1e-15)


# -- translation invariance (issue 11 item 4) ------------------------------------------------
@pytest.mark.parametrize("scenario", [1, 2, 3])
def test_far_base_gives_the_same_system_and_forces(scenario):
    """A base at 1e10, 1e12, 1e15 m gives the matrices and forces of a base at 0 to round-off (here:
    exactly, since the kinematics are relative to the base point); before, lambda drifted by 2e-5 at
    1e10 m and the contact separated at 1e15 m."""
    rng = np.random.default_rng(40 + scenario)
    task = reyes_task(mu=0.1)
    q0 = np.hstack([np.zeros((6, 3)), rng.uniform(-2.3, 2.3, (6, 2))])
    q0[:, 2] = rng.uniform(-np.pi, np.pi, 6)
    tau = rng.normal(scale=0.05, size=(6, 8, 2))
    ref = ContactSystem.assemble(task, q0, scenario)
    ref_sol = solve_contact(ref, tau)
    ref_polar = task.com_polar(q0)
    for far in (1e10, 1e12, 1e15, -3e15):
        q = q0.copy()
        q[:, 0] += far
        q[:, 1] -= 0.7 * far
        s = ContactSystem.assemble(task, q, scenario)
        for name in ("A", "D", "C", "W", "M_s", "c_ext"):
            np.testing.assert_allclose(getattr(s, name), getattr(ref, name), rtol=1e-14, atol=1e-15, err_msg=name)
        sol = solve_contact(s, tau)
        np.testing.assert_allclose(sol.lam, ref_sol.lam, rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(sol.lambda_norm2, ref_sol.lambda_norm2, rtol=1e-13, atol=1e-18)
        np.testing.assert_array_equal(sol.contact, ref_sol.contact)
        np.testing.assert_allclose(task.com_polar(q), ref_polar, rtol=1e-13, atol=1e-15)
        # the absolute positions still are where the base says
        np.testing.assert_allclose(task.snake.joint_positions(q)[:, 0] - q[:, :2],
                                   task.snake.joint_offsets(q0)[:, 0], atol=1e-15 * far)


def test_one_configuration_rounds_as_in_any_batch():
    """Bit for bit: a configuration gives the same numbers alone and inside a batch (chunked studies
    must not depend on the chunk size)."""
    rng = np.random.default_rng(11)
    task = random_task(rng, 5)
    q = np.array([random_q(rng, task.snake) for _ in range(40)])
    r, angle = task.com_polar(q)
    batch = ContactSystem.assemble(task, q, 2)
    for k in (0, 7, 39):
        single = ContactSystem.assemble(task, q[k], 2)
        assert task.com_polar(q[k]) == (r[k], angle[k])
        for name in ("D", "C", "W", "c_ext", "G"):
            np.testing.assert_array_equal(getattr(single, name), getattr(batch, name)[k], err_msg=name)


@pytest.mark.parametrize("option", [{}, {"contact_type": "point"}, {"welded_base": True, "contact_link": 2},
                                    {"welded_base": True, "contact_type": "point", "contact_link": 2},
                                    {"side": -1}, {"contact_link": 1}, {"external_wrench": (0.3, -0.2, 0.01)}])
def test_batch_maxima_equal_single_maxima_bit_for_bit_for_every_task_option(option):
    """Chunked studies rely on it: a configuration's maxima do not depend on the batch it is in."""
    from frictionwrench import maxima

    rng = np.random.default_rng(len(str(option)))
    task = reyes_task().with_(**option)
    q = configurations(rng, task.snake, 3)
    for scenario in (1, 2, 3):
        batch = maxima(ContactSystem.assemble(task, q, scenario))
        for k in range(3):
            single = maxima(ContactSystem.assemble(task, q[k], scenario))
            assert single.method == batch.method
            assert (single.psi_max, single.omega_max) == (batch.psi_max[k], batch.omega_max[k])
            assert (single.psi_max_upper, single.omega_max_upper) == (batch.psi_max_upper[k],
                                                                      batch.omega_max_upper[k])
            np.testing.assert_array_equal(single.tau_psi_max, batch.tau_psi_max[k])
            np.testing.assert_array_equal(single.tau_omega_max, batch.tau_omega_max[k])
