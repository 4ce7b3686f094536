"""Shared builders for the tests: random snakes and tasks, an independent Pinocchio model, box-LCP
cases (random, badly scaled, ill-conditioned) and checks, and the kernels' dispatch for a test."""

import numpy as np
import pytest
from lcp_reference import solve_exact

from frictionwrench import PushingTask, RigidObject, Snake
from frictionwrench.contact import ContactSystem
from frictionwrench.errors import SolverNotAvailable
from frictionwrench.solvers import registry, solve_box_lcp


def random_snake(rng, n_links, base_point=None):
    lengths = rng.uniform(0.08, 0.3, n_links)
    return Snake(lengths, rng.uniform(0.5, 2.0, n_links), rng.uniform(0.001, 0.01, n_links),
                 com=lengths * rng.uniform(0.3, 0.7, n_links),
                 base_point=rng.uniform(0, lengths[0]) if base_point is None else base_point)


def random_task(rng, n_links, mu=0.3, contact_link=None, decoupled=False):
    snake = random_snake(rng, n_links)
    c = int(rng.integers(n_links)) if contact_link is None else contact_link
    offset = (0.0, 0.1) if decoupled else (rng.uniform(-0.05, 0.05), rng.uniform(0.05, 0.2))
    obj = RigidObject(rng.uniform(2, 50), rng.uniform(0.05, 0.5), offset)
    return PushingTask(snake, obj, c, rng.uniform(0, snake.lengths[c]), int(rng.choice([1, -1])),
                       mu=mu)


def random_q(rng, snake):
    return snake.configuration(rng.uniform(-2.3, 2.3, snake.n_joints),
                               [rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-np.pi, np.pi)])


def reyes_task(mu=0.1, n_links=3):
    return PushingTask(Snake.uniform(n_links, 0.15, 1.0, 0.002), RigidObject(100.0, 0.2), mu=mu)


# -- scenario 2 maxima: the arrays of piecewise_maxima and a dense-sampling reference --------------
def snake_task(n_joints, **changes):
    base = reyes_task()
    s = base.snake
    return base.with_(snake=Snake.uniform(n_joints + 1, s.lengths[0], s.masses[0], s.inertias[0]), **changes)


def arrays(task, joints_deg, f_obj=None):
    """The inputs of piecewise_maxima for configurations with the base at the origin."""
    q = np.hstack([np.zeros((len(joints_deg), 3)), np.radians(joints_deg)])
    b = ContactSystem.assemble(task, q, 2)
    f = np.asarray(task.external_wrench if f_obj is None else f_obj, dtype=float)
    c_ext = b.c_ext if f_obj is None else np.einsum("kri,r->ki", b.G, np.linalg.solve(b.I_obj, f))
    return [b.D, b.C, c_ext, b.lo, b.hi, b.G, b.I_obj, b.W, f]


def values(args, tau):
    """Psi and Omega at torques tau (K, S, n_a), by the box LCP (eqs. 32-33)."""
    D, C, c_ext, lo, hi, G, I_obj, W, f = args
    K, S, _ = tau.shape
    c = np.einsum("kia,ksa->ksi", C, tau) + c_ext[:, None]
    res = solve_box_lcp(np.repeat(D, S, axis=0), c.reshape(K * S, -1), np.repeat(lo, S, axis=0),
                        np.repeat(hi, S, axis=0))
    assert res.found
    lam = res.lam.reshape(K, S, -1)
    psi = np.einsum("ksi,kij,ksj->ks", lam, D, lam)
    a = np.linalg.solve(I_obj, (np.einsum("kri,ksi->ksr", G, lam) + f).reshape(-1, 3).T).T.reshape(K, S, 3)
    return psi, np.einsum("ksr,rt,kst->ks", a, I_obj, a)


def dense(args, S, rng, ball):
    """Largest Psi, Omega over S random torques on the ellipsoid's boundary (and inside with ``ball``)."""
    W = args[7]
    K, m = W.shape[:2]
    x = rng.normal(size=(K, S, m))
    x /= np.linalg.norm(x, axis=2, keepdims=True)
    if ball:
        x[:, S // 2:] *= rng.uniform(size=(K, S - S // 2, 1)) ** (1 / m)
    T = np.swapaxes(np.linalg.inv(np.linalg.cholesky(W)), 1, 2)
    psi, omega = values(args, np.einsum("kab,ksb->ksa", T, x))
    return psi.max(axis=1), omega.max(axis=1)


def check_result(args, r, rtol=1e-12):
    """Reported torques lie in the ellipsoid and attain the reported values; bounds above values."""
    W = args[7]
    for name in ("psi", "omega"):
        tau = getattr(r, f"tau_{name}_max")
        assert np.all(np.einsum("ka,kab,kb->k", tau, W, tau) <= 1 + 1e-9)
        got = values(args, tau[:, None])[0 if name == "psi" else 1][:, 0]
        np.testing.assert_allclose(got, getattr(r, f"{name}_max"), rtol=rtol)
        assert np.all(getattr(r, f"{name}_max_upper") >= getattr(r, f"{name}_max"))


def pinocchio_model(snake, obj=None):
    """The snake (and optionally the object) as a Pinocchio model: PX, PY, RZ base joints
    (massless bodies) then revolute joints, the object a second PX-PY-RZ chain."""
    import pinocchio as pin

    model = pin.Model()
    model.gravity = pin.Motion.Zero()

    def planar_base(name):
        parent = 0
        for kind in ("PX", "PY"):
            parent = model.addJoint(parent, getattr(pin, f"JointModel{kind}")(), pin.SE3.Identity(), f"{name}_{kind}")
            model.appendBodyToJoint(parent, pin.Inertia.Zero(), pin.SE3.Identity())
        return model.addJoint(parent, pin.JointModelRZ(), pin.SE3.Identity(), f"{name}_RZ")

    def body(mass, com_x, izz):
        return pin.Inertia(mass, np.array([com_x, 0.0, 0.0]), np.diag([1e-3, 1e-3, izz]))

    joint = planar_base("snake")
    link_joints = [joint]
    model.appendBodyToJoint(joint, body(snake.masses[0], snake.com[0] - snake.base_point, snake.inertias[0]),
                            pin.SE3.Identity())
    offset = snake.lengths[0] - snake.base_point
    for i in range(1, snake.n_links):
        place = pin.SE3(np.eye(3), np.array([offset, 0.0, 0.0]))
        joint = model.addJoint(joint, pin.JointModelRZ(), place, f"joint_{i}")
        model.appendBodyToJoint(joint, body(snake.masses[i], snake.com[i], snake.inertias[i]), pin.SE3.Identity())
        link_joints.append(joint)
        offset = snake.lengths[i]
    obj_joint = None
    if obj is not None:
        obj_joint = planar_base("object")
        model.appendBodyToJoint(obj_joint, body(obj.mass, 0.0, obj.inertia), pin.SE3.Identity())
    return model, link_joints, obj_joint


def pinocchio_system(task, q):
    """``(A_contact, A_wheels, I, B, model, data, q_full)``: the rows, ``I = blockdiag(M_s, I_obj)`` and
    ``B`` built from Pinocchio's kinematics and CRBA alone, with the Pinocchio model, its data and
    the full configuration (snake and object) they were computed at.

    Rows in frictionwrench's conventions (docs/model.md section 2): the contact ``n . (v_obj - v_link)``
    (or its world x, y components for a point contact), the wheels ``-t_k . v_k``; a welded base keeps
    the joint coordinates only (of the rows, ``I`` and ``B``; the model keeps its base)."""
    import pinocchio as pin

    snake, obj = task.snake, task.obj
    model, joints, obj_joint = pinocchio_model(snake, obj)
    theta = snake.link_angles(q)
    c = task.contact_link
    t_vec = np.array([np.cos(theta[c]), np.sin(theta[c])])
    n_vec = task.side * np.array([-t_vec[1], t_vec[0]])
    data = model.createData()
    pin.forwardKinematics(model, data, np.concatenate([q, np.zeros(3)]))
    # the contact point from Pinocchio's placement of the contact link's joint
    x_c = task.contact_position - (snake.base_point if c == 0 else 0.0)
    p = (data.oMi[joints[c]].act(np.array([x_c, 0.0, 0.0])))[:2]
    com_obj = p + obj.com_offset[0] * t_vec + obj.com_offset[1] * n_vec
    q_full = np.concatenate([q, [com_obj[0], com_obj[1], 0.0]])

    def frame(name, joint, xy):
        return model.addFrame(pin.Frame(name, joint, pin.SE3(np.eye(3), np.array([xy[0], xy[1], 0.0])),
                                        pin.FrameType.OP_FRAME))
    f_link, f_obj = frame("link", joints[c], (x_c, 0.0)), frame("obj", obj_joint, p - com_obj)
    f_wheels = [frame(f"w{k}", joints[k], (s_k - (snake.base_point if k == 0 else 0.0), 0.0))
                for k, s_k in zip(task.wheel_links, task.wheel_positions)]
    data = model.createData()
    pin.computeJointJacobians(model, data, q_full)
    pin.updateFramePlacements(model, data)
    Jw = lambda f: pin.getFrameJacobian(model, data, f, pin.LOCAL_WORLD_ALIGNED)[:2]  # noqa: E731
    rel = Jw(f_obj) - Jw(f_link)
    rows = list(rel) if task.contact_type == "point" else [n_vec @ rel]
    wheels = [-np.array([-np.sin(theta[k]), np.cos(theta[k])]) @ Jw(f) for k, f in zip(task.wheel_links, f_wheels)]
    I = pin.crba(model, data, q_full)
    I = np.triu(I) + np.triu(I, 1).T
    B = np.vstack([np.zeros((3, snake.n_joints)), np.eye(snake.n_joints), np.zeros((3, snake.n_joints))])
    A_contact, A_wheels = np.array(rows), np.array(wheels).reshape(-1, len(q_full))
    if task.welded_base:   # drop the base coordinates
        keep = np.r_[3:len(q_full)]
        A_contact, A_wheels, I, B = A_contact[:, keep], A_wheels[:, keep], I[np.ix_(keep, keep)], B[keep]
    return A_contact, A_wheels, I, B, model, data, q_full


def random_friction_contact(rng, n_contacts, mu=0.5, sparse=True):
    """A 2-D friction-contact problem ``(M, q, mu)`` of a chain of ``n_contacts + 1`` rigid
    bodies, contact ``k`` between bodies ``k`` and ``k + 1``: ``M = J M_b^-1 J^T`` (block
    tridiagonal, positive definite for the generic ``J`` of full row rank), ``q = J v`` with random
    body velocities ``v`` (so some contacts approach, some separate)."""
    import scipy.sparse as sp

    n_bodies = n_contacts + 1
    rows, cols, vals = [], [], []
    for k in range(n_contacts):
        angle = rng.uniform(-0.6, 0.6) + np.pi / 2
        n, t = np.array([np.cos(angle), np.sin(angle)]), np.array([np.sin(angle), -np.cos(angle)])
        for body, sign in ((k + 1, 1.0), (k, -1.0)):
            arm = rng.uniform(-1, 1, 2)
            perp = np.array([-arm[1], arm[0]])
            for row, d in ((2 * k, n), (2 * k + 1, t)):
                rows += [row] * 3
                cols += [3 * body, 3 * body + 1, 3 * body + 2]
                vals += list(sign * np.array([d[0], d[1], d @ perp]))
    J = sp.csr_matrix((vals, (rows, cols)), shape=(2 * n_contacts, 3 * n_bodies))
    mass = rng.uniform(0.5, 2.0, n_bodies)
    inv = sp.diags(1.0 / np.repeat(mass, 3) * np.tile([1.0, 1.0, 2.0], n_bodies))
    M = (J @ inv @ J.T).tocsr()
    q = J @ rng.normal(size=3 * n_bodies)
    return (M if sparse else M.toarray()), q, np.full(n_contacts, mu)


def random_friction_contact_3d(rng, n_contacts, mu=0.3):
    """A 3-D friction-contact problem ``(M, q, mu)`` of a chain of ``n_contacts + 1`` rigid bodies
    in space, contact ``k`` between bodies ``k`` and ``k + 1`` with a random frame and lever arms:
    ``M = J M_b^-1 J^T`` (sparse, positive definite for the generic ``J``), ``q = J v`` with random
    body velocities (some contacts approach, some separate, some slide)."""
    import scipy.sparse as sp

    rows, cols, vals = [], [], []
    for k in range(n_contacts):
        frame, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        for body, sign in ((k + 1, 1.0), (k, -1.0)):
            arm = rng.uniform(-1, 1, 3)
            for a in range(3):
                d = frame[:, a]
                rows += [3 * k + a] * 6
                cols += list(range(6 * body, 6 * body + 6))
                vals += list(sign * np.concatenate([d, np.cross(arm, d)]))
    J = sp.csr_matrix((vals, (rows, cols)), shape=(3 * n_contacts, 6 * (n_contacts + 1)))
    inv = sp.diags(np.repeat(1.0 / rng.uniform(0.5, 2.0, n_contacts + 1), 6))
    M = (J @ inv @ J.T).tocsr()
    return M, J @ rng.normal(size=6 * (n_contacts + 1)), np.full(n_contacts, mu)


def pin_solve_3d(M, q, mu, kind="admm", tol=1e-10, max_iterations=10000):
    """A 3-D friction-contact problem in Siconos' form solved by Pinocchio's ``ADMMConstraintSolver``
    (``kind="admm"``) or ``PGSConstraintSolver`` (``"pgs"``): ``(r, converged)``. Pinocchio's cone
    has its normal last (``(t1, t2, n)``), so rows and columns are permuted there and back; the
    constraint models only carry the friction coefficients (the Delassus operator is ``M``)."""
    import pinocchio as pin

    n = mu.size
    model = pin.Model()
    model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base")
    models, datas = pin.StdVec_ConstraintModel(), pin.StdVec_ConstraintData()
    for m in mu:
        c = pin.PointContactConstraintModel(model, 1)
        c.setFriction(float(m))
        models.append(pin.ConstraintModel(c))
    for c in models:
        datas.append(c.createData())
    perm = (3 * np.arange(n)[:, None] + np.array([1, 2, 0])).ravel()
    A = (M.toarray() if hasattr(M, "toarray") else np.asarray(M, float))[np.ix_(perm, perm)]
    delassus = pin.DelassusOperatorDense(np.ascontiguousarray(A))
    if kind == "admm":
        settings, solver, result = pin.ADMMSolverSettings(), pin.ADMMConstraintSolver(3 * n), pin.ADMMSolverResult()
        settings.solve_ncp = True   # De Saxce's problem, not the relaxation
    else:
        settings, solver, result = pin.PGSSolverSettings(), pin.PGSConstraintSolver(3 * n), pin.PGSSolverResult()
    settings.max_iterations = int(max_iterations)
    for name in ("absolute_feasibility_tol", "relative_feasibility_tol", "absolute_complementarity_tol",
                 "relative_complementarity_tol"):
        setattr(settings, name, float(tol))
    converged = solver.solve(delassus, np.ascontiguousarray(np.asarray(q, float)[perm]), models, datas, settings,
                             result)
    r = np.empty(3 * n)
    r[perm] = np.asarray(result.retrieveConstraintImpulses()).ravel()
    return r, bool(converged)


# -- URDF files written by the tests (frictionwrench.io.urdf) --------------------------------
def urdf_link(name, mass=None, com=(0.0, 0.0, 0.0), inertia=(1e-4, 0.0, 0.0, 1e-4, 0.0, 1e-3), rpy=(0.0, 0.0, 0.0)):
    """A ``<link>``; ``inertia`` = (ixx, ixy, ixz, iyy, iyz, izz) in the inertial frame (``rpy``); no mass: no inertial."""
    if mass is None:
        return f'  <link name="{name}"/>\n'
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    values = " ".join(f'{k}="{v!r}"' for k, v in zip(keys, inertia))
    return (f'  <link name="{name}">\n    <inertial>\n      <origin xyz="{" ".join(map(repr, com))}" '
            f'rpy="{" ".join(map(repr, rpy))}"/>\n      <mass value="{mass!r}"/>\n      <inertia {values}/>\n'
            "    </inertial>\n  </link>\n")


def urdf_joint(name, parent, child, xyz, rpy=(0.0, 0.0, 0.0), kind="revolute", axis=(0.0, 0.0, 1.0)):
    """A ``<joint>``: origin ``xyz``, ``rpy`` in the parent's frame, ``axis`` in the child's."""
    limit = '\n    <limit lower="-3" upper="3" effort="10" velocity="1"/>' if kind in ("revolute", "prismatic") else ""
    return (f'  <joint name="{name}" type="{kind}">\n    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
            f'    <origin xyz="{" ".join(map(repr, xyz))}" rpy="{" ".join(map(repr, rpy))}"/>\n'
            f'    <axis xyz="{" ".join(map(repr, axis))}"/>{limit}\n  </joint>\n')


def urdf_robot(*parts, name="snake"):
    return f'<?xml version="1.0"?>\n<robot name="{name}">\n' + "".join(parts) + "</robot>\n"


def reyes_urdf():
    """The paper's robot (problems/reyes2017.toml: 3 links of 0.15 m, 1 kg, 0.002 kg m^2 about the
    COM at the middle) as URDF, with a massless tip link at the head end."""
    parts = [urdf_link(f"link{i}", 1.0, (0.075, 0.0, 0.0), (1e-4, 0.0, 0.0, 2e-3, 0.0, 0.002)) for i in (1, 2, 3)]
    parts += [urdf_joint(f"joint{i}", f"link{i}", f"link{i + 1}", (0.15, 0.0, 0.0)) for i in (1, 2)]
    parts += [urdf_link("tip"), urdf_joint("tip_joint", "link3", "tip", (0.15, 0.0, 0.0), kind="fixed")]
    return urdf_robot(*parts, name="reyes2017")


#: the snake of :func:`unequal_urdf`: frictionwrench's lengths (m), masses (kg), COMs (m from each tail),
#: inertias about the plane normal (kg m^2), joint signs and the joint angles at the URDF's zero posture
UNEQUAL = {"lengths": [0.1, 0.22, 0.15, 0.3], "masses": [0.8, 1.5, 0.6, 2.0], "signs": [1.0, -1.0, 1.0],
           "offsets": [0.0, 0.3, 0.2]}


def unequal_urdf():
    """A 4-link snake with unequal links written the ways URDF allows: a joint axis ``-z``, joints
    rotated about z at the zero posture, a flipped frame (roll pi), heights along the axis, a
    rotated inertial frame with products of inertia, a battery fixed to link 2 (merged into it)
    and a tip link. Its planar data: :data:`UNEQUAL` (COMs and inertias follow from the file)."""
    parts = [
        urdf_link("tail", 0.8, (0.04, 0.0, 0.01), (2e-4, 1e-5, 0.0, 3e-4, 2e-5, 1.1e-3)),
        urdf_link("body", 1.2, (0.1, 0.0, 0.0), (1e-3, 0.0, 2e-5, 2e-3, 0.0, 4e-3), rpy=(0.0, 0.0, 0.7)),
        urdf_link("battery", 0.3, (0.0, 0.0, 0.0), (1e-5, 0.0, 0.0, 1e-5, 0.0, 2e-5)),
        # link 3's frame is turned by 0.3 rad about z: its head joint lies along its own x axis
        urdf_link("neck", 0.6, (0.05, 0.0, 0.0), (1e-4, 0.0, 0.0, 1e-4, 0.0, 5e-4), rpy=(0.4, 0.0, 0.0)),
        # the head's frame is flipped (roll pi): its y and z axes point the other way
        urdf_link("head", 2.0, (0.12, 0.0, -0.02), (1e-3, 2e-4, 0.0, 1e-3, 0.0, 6e-3)),
        urdf_link("head_tip"),
        urdf_joint("j1", "tail", "body", (0.1, 0.0, 0.02)),
        urdf_joint("battery_mount", "body", "battery", (0.05, 0.0, 0.03), rpy=(0.0, 0.0, 1.0), kind="fixed"),
        urdf_joint("j2", "body", "neck", (0.22, 0.0, 0.0), rpy=(0.0, 0.0, 0.3), axis=(0.0, 0.0, -1.0)),
        urdf_joint("j3", "neck", "head", (0.15, 0.0, 0.0), rpy=(np.pi, 0.0, 0.2), axis=(0.0, 0.0, -1.0)),
        urdf_joint("tip", "head", "head_tip", (0.3, 0.0, 0.0), kind="fixed"),
    ]
    return urdf_robot(*parts, name="unequal")


def ground_system(task, q, model="coulomb", mu_long=0.05, mu_lat=0.1, links=None):
    """The cone program of a ground with friction (MODEL.md "Ground friction") for the tests: the
    task's object contact rows (scenario 1), then per listed link (default every link) its rows along
    ``u_k``, ``u_k^perp`` (and, ``"limit-surface"``, its rotation), with the sign convention of the
    wheel rows (``A = [-J_s, G^T]``, zero grasp columns). Returns ``(D, C, c_ext, lo, hi, blocks,
    semi_axes)``: ``w = D lam + C tau + c_ext``, bounds of the box rows, the blocks' rows and their
    semi-axes ``(mu_long N_k, mu_lat N_k[, mu_lat N_k L_k / 4])``, ``N_k = m_k g``."""
    from frictionwrench.contact import ContactSystem
    from frictionwrench.model.snake import perp

    snake = task.snake
    base = ContactSystem.assemble(task, q, 1)
    links = list(range(snake.n_links)) if links is None else list(links)
    J = snake.link_jacobians(q)                                   # (n_l, 3, n_s)
    u = np.stack([np.cos(snake.link_angles(q)), np.sin(snake.link_angles(q))], axis=-1)
    rows = []
    for k in links:
        dirs = [u[k], perp(u[k])]
        for d in dirs:
            rows.append(-(d @ J[k, :2]))
        if model == "limit-surface":
            rows.append(-J[k, 2])
    n_obj = 3
    A = np.concatenate([base.A, np.concatenate([np.array(rows), np.zeros((len(rows), n_obj))], axis=1)])
    n_s = base.M_s.shape[0]
    Iinv = np.zeros((n_s + n_obj, n_s + n_obj))
    Iinv[:n_s, :n_s] = np.linalg.inv(base.M_s)
    Iinv[n_s:, n_s:] = np.linalg.inv(base.I_obj)
    D = A @ Iinv @ A.T
    D = 0.5 * (D + D.T)
    Bfull = np.zeros((n_s + n_obj, base.B.shape[1]))
    Bfull[:n_s] = base.B
    C = A @ Iinv @ Bfull
    f = np.zeros(n_s + n_obj)
    f[n_s:] = task.external_wrench
    c_ext = A @ Iinv @ f
    m = base.A.shape[0]
    size = 3 if model == "limit-surface" else 2
    blocks = [tuple(range(m + size * j, m + size * (j + 1))) for j in range(len(links))]
    N = snake.masses[links] * task.g
    axes = [mu_long * N, mu_lat * N] + ([mu_lat * N * snake.lengths[links] / 4] if size == 3 else [])
    lo = np.full(D.shape[0], -np.inf)
    hi = np.full(D.shape[0], np.inf)
    lo[:m], hi[:m] = base.lo, base.hi
    return D, C, c_ext, lo, hi, blocks, np.stack(axes, axis=1).reshape(-1)


def cold_dispatch(**budgets):
    """A kernel dispatch as in a cold start (nothing compiled or in the disk cache) with these
    budgets (:class:`frictionwrench.solvers.kernels.Budgets`), recording its runs; use it with
    ``kernels.using``."""
    from frictionwrench.solvers import kernels

    return kernels.Dispatch(kernels.Budgets(**budgets), cached=lambda *a: False, record=True)


def run_sizes(dispatch, name=None):
    """The sizes of the compiled runs a recording dispatch made (of kernel ``name`` only, if given)."""
    return [stop - start for key, start, stop in dispatch.runs if name is None or key[0] == name]


# -- box LCPs ------------------------------------------------------------------------------
def random_box_lcp(rng, n, psd_rank=None):
    A = rng.normal(size=(n, n if psd_rank is None else psd_rank))
    D = A @ A.T + (0.05 * np.eye(n) if psd_rank is None else 0)
    c = rng.normal(size=n) if psd_rank is None else A @ rng.normal(size=psd_rank)
    lo = np.where(rng.random(n) < 0.3, -np.inf, -rng.uniform(0, 1, n))
    hi = np.where(rng.random(n) < 0.3, np.inf, rng.uniform(0, 1, n))
    lo[0], hi[0] = 0.0, np.inf  # a unilateral contact row
    return D, c, lo, hi


def check_kkt(D, c, lo, hi, lam, tol):
    w = D @ lam + c
    scale = np.abs(c).max() + np.abs(D).max() * max(np.abs(lam).max(), 1)
    assert np.all(lam >= lo - tol * scale) and np.all(lam <= hi + tol * scale)
    free = (lam > lo) & (lam < hi)
    assert np.all(np.abs(w[free]) <= tol * scale)
    movable = lo < hi  # w is free on a row with lo == hi
    assert np.all(w[(lam <= lo) & movable] >= -tol * scale) and np.all(w[(lam >= hi) & movable] <= tol * scale)


OTHERS = [name for name in registry.BACKENDS if name not in ("exact", "enumerate")]


def backend_or_skip(name):
    package = registry.BACKENDS[name].package
    if package:
        pytest.importorskip(package)
    try:
        registry._load(name)
    except SolverNotAvailable as exc:
        pytest.skip(str(exc))


D0 = np.array([[2, 0.5, 0.1], [0.5, 1.5, 0.2], [0.1, 0.2, 1]])
C0 = np.array([-3, 0.5, -2])
LAM0 = np.array([1.0, -0.8, 1.0])  # the solution on the box [-1, 1]^3 (checked below)
ROWS = np.diag([1e6, 1, 1e-6])
SCALED = {  # issue 11, item 1: (D, c, lo, hi, solution)
    "D0*1e100": (D0 * 1e100, C0 * 1e100, -1, 1, LAM0),
    "D0*1e-100": (D0 * 1e-100, C0 * 1e-100, -1, 1, LAM0),
    "rows*diag(1e6,1,1e-6)": (ROWS @ D0, ROWS @ C0, -1, 1, LAM0),
    "diag(1,1e-14)": (np.diag([1, 1e-14]), np.array([-0.5, -0.5e-14]), -1, 1, np.array([0.5, 0.5])),
}


def ill_conditioned(rng, n=4, count=12):
    """Positive definite D with condition numbers 1e12..1e14, solutions inside and on the box."""
    for _ in range(count):
        Q = np.linalg.qr(rng.normal(size=(n, n)))[0]
        D = Q @ np.diag(np.logspace(0, -rng.uniform(12, 14), n)) @ Q.T
        D = (D + D.T) / 2
        lam = rng.uniform(-1.3, 1.3, n)
        lo, hi = -np.ones(n), np.ones(n)
        lo[0], hi[0] = -np.inf, np.inf
        yield D, -D @ lam, lo, hi, solve_exact(D, -D @ lam, lo, hi)
