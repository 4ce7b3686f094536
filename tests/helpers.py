"""Shared builders for the tests: random snakes and tasks, and an independent Pinocchio model."""

import numpy as np

from frictionwrench import PushingTask, RigidObject, Snake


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
