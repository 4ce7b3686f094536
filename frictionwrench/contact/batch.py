"""The contact-system matrices of many configurations at once (vectorized over configurations).

Same quantities and conventions as :class:`~frictionwrench.contact.ContactSystem`
(eqs. 3-5, 12, 14, 20, 34; rows: the object contact, then the wheels in link order),
stacked on a leading axis ``K`` of configurations. Built with numpy array operations
for the default floating base and normal contact; any other task (a ``welded_base``
or a ``contact_type`` other than ``"normal"``) is assembled one configuration at a
time with :meth:`ContactSystem.assemble` and stacked, so every task is supported.
"""

from dataclasses import dataclass

import numpy as np

from .._checks import as_scalar
from ..errors import InputError
from ..model.snake import perp, unit
from ..model.task import PushingTask, check_scenario
from .system import ContactSystem


@dataclass(frozen=True)
class SystemBatch:
    """Matrices of ``K`` contact systems of one task and scenario (leading axis ``K``).

    Attributes have the shapes of the :class:`ContactSystem` attributes of the same
    name with a leading ``K``: ``q`` (K, n_s), ``J_s`` (K, n_c, n_s), ``G`` (K, 3, n_c),
    ``M_s`` (K, n_s, n_s), ``D`` (K, n_c, n_c), ``C`` (K, n_c, n_a), ``c_ext`` (K, n_c),
    ``lo``, ``hi`` (K, n_c), ``W`` (K, n_a, n_a); ``I_obj`` (3, 3) is shared.
    """

    task: PushingTask
    q: np.ndarray
    scenario: int
    mu: object           #: float, or None for a stack of systems with different mu
    J_s: np.ndarray
    G: np.ndarray
    M_s: np.ndarray
    I_obj: np.ndarray
    D: np.ndarray
    C: np.ndarray
    c_ext: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    W: np.ndarray

    def __len__(self):
        return self.q.shape[0]

    @property
    def n_rows(self):
        return self.D.shape[1]

    def for_scenario(self, scenario, mu=None):
        """The same configurations in another scenario, by selecting rows and bounds.

        A batch of scenario 2 or 3 holds every row, so it gives all three scenarios; a
        scenario 1 batch only gives scenario 1. ``mu`` overrides ``task.mu`` (scenario 2).
        """
        scenario = check_scenario(scenario)
        mu = self.task.mu if mu is None else as_scalar("mu", mu, nonnegative=True)
        if self.scenario == 1 and scenario != 1:
            raise InputError("a scenario 1 batch has no wheel rows; assemble scenario 2 or 3 instead")
        rows = slice(0, 1) if scenario == 1 else slice(None)
        n_c = 1 if scenario == 1 else self.n_rows
        b = self.task.friction_bounds(mu) if scenario == 2 else np.full(n_c - 1, np.inf)
        lo = np.broadcast_to(np.concatenate([[0.0], -b]), (len(self), n_c)).copy()
        hi = np.broadcast_to(np.concatenate([[np.inf], b]), (len(self), n_c)).copy()
        return SystemBatch(self.task, self.q, scenario, mu, self.J_s[:, rows], self.G[:, :, rows], self.M_s,
                           self.I_obj, self.D[:, rows, rows], self.C[:, rows], self.c_ext[:, rows], lo, hi, self.W)

    @classmethod
    def from_systems(cls, systems):
        """Stack :class:`ContactSystem` objects of one scenario, object and row layout.

        The systems may differ in configuration and in ``mu`` (their bounds are kept per
        system); ``mu`` of the batch is then None.
        """
        systems = list(systems)
        if not systems:
            raise InputError("systems must hold at least one ContactSystem, got none")
        first = systems[0]
        same = lambda s: (s.scenario == first.scenario and s.D.shape == first.D.shape  # noqa: E731
                          and np.array_equal(s.I_obj, first.I_obj)
                          and s.task.external_wrench == first.task.external_wrench)
        if not all(same(s) for s in systems):
            raise InputError("systems must share one scenario, object and row layout to be stacked")
        st = lambda name: np.stack([getattr(s, name) for s in systems])  # noqa: E731
        mu = first.mu if all(s.mu == first.mu for s in systems) else None
        return cls(first.task, st("q"), first.scenario, mu, st("J_s"), st("G"), st("M_s"),
                   first.I_obj, st("D"), st("C"), st("c_ext"), st("lo"), st("hi"), st("W"))


def _vectorizable(task):
    return not getattr(task, "welded_base", False) and getattr(task, "contact_type", "normal") == "normal"


def _chain(snake, q):
    """Link directions ``u`` (K, n_l, 2) and tail ends ``joints`` (K, n_l + 1, 2) in {N} (m)."""
    K = q.shape[0]
    theta = q[:, 2:3] + np.concatenate([np.zeros((K, 1)), np.cumsum(q[:, 3:], axis=1)], axis=1)
    u = unit(theta)
    tail = q[:, None, :2] - snake.base_point * u[:, :1]
    return u, tail + np.concatenate([np.zeros((K, 1, 2)), np.cumsum(snake.lengths[:, None] * u, axis=1)], axis=1)


def assemble_batch(task, q, scenario, mu=None):
    """Contact systems of ``task`` at configurations ``q`` (K, n_s) in ``scenario`` 1, 2 or 3.

    Equal to ``[ContactSystem.assemble(task, q_k, scenario, mu) for q_k in q]`` to
    round-off (tested), stacked in a :class:`SystemBatch`. ``mu`` overrides ``task.mu``.
    """
    scenario = check_scenario(scenario)
    snake = task.snake
    q = np.asarray(q, dtype=float)
    if q.ndim != 2 or q.shape[1] != snake.n_dof or q.shape[0] == 0 or not np.all(np.isfinite(q)):
        raise InputError(f"q must be finite with shape (K, {snake.n_dof}), K >= 1, got {q.shape}")
    mu = task.mu if mu is None else as_scalar("mu", mu, nonnegative=True)
    if not _vectorizable(task):
        return SystemBatch.from_systems(ContactSystem.assemble(task, qk, scenario, mu) for qk in q)
    K, n_s, n_l = q.shape[0], snake.n_dof, snake.n_links
    u, joints = _chain(snake, q)

    def point_jacobians(links, s):
        """(K, m, 2, n_s) Jacobians of points at ``s`` (m) from the tails of ``links``."""
        links = np.asarray(links, dtype=int)
        p = joints[:, links] + np.asarray(s, dtype=float)[None, :, None] * u[:, links]   # (K, m, 2)
        J = np.zeros((K, links.size, 2, n_s))
        J[..., 0, 0] = J[..., 1, 1] = 1.0
        J[..., 2] = perp(p - q[:, None, :2])
        lever = perp(p[:, :, None, :] - joints[:, None, 1:n_l])                        # (K, m, n_a, 2)
        mask = np.arange(n_l - 1)[None, :] < links[:, None]                            # joint k moves link > k
        J[..., 3:] = np.swapaxes(lever * mask[None, :, :, None], -1, -2)
        return J, p

    # mass matrix, eq. 4: sum_i J_i^T diag(m_i, m_i, I_i) J_i
    Jcom, _ = point_jacobians(np.arange(n_l), snake.com)
    ang = np.zeros((n_l, n_s))
    ang[:, 2] = 1.0
    ang[:, 3:] = np.arange(n_l - 1)[None, :] < np.arange(n_l)[:, None]
    M_s = (np.einsum("kira,i,kirb->kab", Jcom, snake.masses, Jcom)
           + np.einsum("ia,i,ib->ab", ang, snake.inertias, ang)[None])
    # object contact row (eq. 7-9) and wheel rows (eq. 10)
    c = task.contact_link
    n_vec = task.side * perp(u[:, c])
    Jc, p = point_jacobians([c], [task.contact_position])
    off = task.obj.com_offset
    r = -(off[0] * u[:, c] + off[1] * n_vec)                                # p - com_obj
    rows = [np.einsum("kr,kra->ka", n_vec, Jc[:, 0])]
    G = np.zeros((K, 3, 1))
    G[:, :2, 0] = n_vec
    G[:, 2, 0] = r[:, 0] * n_vec[:, 1] - r[:, 1] * n_vec[:, 0]
    lo, hi = [0.0], [np.inf]
    if scenario != 1 and task.wheel_links:
        wl = np.array(task.wheel_links)
        Jw, _ = point_jacobians(wl, task.wheel_positions)
        rows += list(np.einsum("kmr,kmra->mka", perp(u[:, wl]), Jw))
        G = np.concatenate([G, np.zeros((K, 3, wl.size))], axis=2)
        b = task.friction_bounds(mu) if scenario == 2 else np.full(wl.size, np.inf)
        lo += list(-b)
        hi += list(b)
    J_s = np.stack(rows, axis=1)                                              # (K, n_c, n_s)
    n_a = n_s - 3
    B = snake.actuation()
    L = np.linalg.cholesky(M_s)
    rhs = np.concatenate([np.broadcast_to(B, (K, n_s, n_a)), np.swapaxes(J_s, 1, 2)], axis=2)
    sol = np.linalg.solve(np.swapaxes(L, 1, 2), np.linalg.solve(L, rhs))    # M_s^-1 [B, J_s^T]
    Minv_B, Minv_Js = sol[..., :n_a], sol[..., n_a:]
    I_obj = task.obj.inertia_matrix
    Ioi = np.linalg.inv(I_obj)
    D = J_s @ Minv_Js + np.swapaxes(G, 1, 2) @ Ioi @ G
    W = Minv_B[:, 3:, :]                                                      # B^T M_s^-1 B
    c_ext = np.einsum("kri,r->ki", G, Ioi @ np.asarray(task.external_wrench))
    n_c = J_s.shape[1]
    return SystemBatch(task, q, scenario, mu, J_s, G, M_s, I_obj, 0.5 * (D + np.swapaxes(D, 1, 2)),
                       -J_s @ Minv_B, c_ext, np.broadcast_to(np.array(lo), (K, n_c)).copy(),
                       np.broadcast_to(np.array(hi), (K, n_c)).copy(), 0.5 * (W + np.swapaxes(W, 1, 2)))


def com_polar_batch(task, q):
    """``(|COM|, angle COM)`` (m, rad in (-pi, pi]) for configurations ``q`` (K, n_s), vectorized.

    The same as :meth:`PushingTask.com_polar` (Fig. 2): the snake's COM relative to the
    contact point, in the contact frame (x along the contact link, y along the normal).
    """
    snake = task.snake
    q = np.asarray(q, dtype=float)
    u, joints = _chain(snake, q)
    com = np.einsum("i,kir->kr", snake.masses, joints[:, :-1] + snake.com[:, None] * u) / snake.masses.sum()
    c = task.contact_link
    d = com - (joints[:, c] + task.contact_position * u[:, c])
    x = np.einsum("kr,kr->k", d, u[:, c])
    y = np.einsum("kr,kr->k", d, perp(u[:, c]))
    return np.hypot(x, y), np.arctan2(task.side * y + 0.0, x)  # + 0.0: no -0.0, angle in (-pi, pi]
