"""The coupled snake-object contact system, for one configuration or a batch (docs/model.md sections 2-3).

Assembles the constraint matrix ``A = [-J_s, G^T]`` (eq. 12), the stacked inertia
``I = blockdiag(M_s, I_obj)`` (eq. 14), the Delassus matrix ``D = A I^-1 A^T`` (the
metric tensor of the constraint basis, eq. 20) and the torque map
``C = A I^-1 [B; 0]``, so that the constraint accelerations are
``w = D lambda + C tau + c_ext`` (docs/model.md section 3). Rows: the object contact
first (one row along the normal, or world x then y for a point contact), then the
wheels in link order (scenario 1 has no wheel rows). Units: forces N, torques N m,
accelerations m/s^2 and rad/s^2, all vectors in the world frame {N}.

One implementation serves one configuration ``q`` (n_s,) and a batch ``q`` (K, n_s):
the batch has a leading axis ``K`` on every configuration-dependent field, a single
system is the batch of one with that axis removed (docs/model.md section 7). The
kinematics are taken relative to the base point, so the matrices do not depend on the
base position at all (docs/model.md section 6).

Options of the task (:class:`PushingTask`, docs/model.md section 2): ``contact_type =
"point"`` gives the contact two bilateral rows (world x, then y; ``lambda`` free)
instead of one unilateral row along the normal. ``welded_base = True`` fixes the base
coordinates ``q[:3]``: the system is written in the joint coordinates only, i.e. the
first three columns of ``J_s``, rows of ``B`` and rows and columns of ``M_s`` are
dropped (``n_s = n_a``, ``B = 1``, ``A`` has ``n_a + 3`` columns).
"""

from dataclasses import dataclass, replace

import numpy as np

from .._checks import as_scalar
from ..errors import InputError
from ..model.ground import ROWS
from ..model.task import PushingTask, check_scenario
from .rows import all_rows, cone_rows, general_contacts

#: the fields with a leading batch axis in a batch
_BATCHED = ("q", "A", "J_s", "G", "M_s", "D", "C", "c_ext", "lo", "hi", "W", "Minv_B", "Minv_Js", "semi_axes")


@dataclass(frozen=True, eq=False)
class ContactSystem:
    """Matrices of the contact-force problem for one task and scenario, at one configuration or K.

    A batch (``q`` of shape (K, n_s)) has a leading axis K on every field below marked
    ``(...)``; ``len(system)`` is K and ``system[k]`` the system of configuration k.
    """

    task: PushingTask
    q: np.ndarray        #: (..., n_s) configuration(s) (m, m, rad, rad ...)
    scenario: int
    mu: object           #: float, or (K,) for a stack of systems with different friction coefficients
    A: np.ndarray        #: (..., n_c, n_s + 3) constraint matrix, eq. 12 (n_s = n_a for a welded base)
    J_s: np.ndarray      #: (..., n_c, n_s) robot (hand) Jacobian
    G: np.ndarray        #: (..., 3, n_c) grasp matrix, zero columns for the wheels
    M_s: np.ndarray      #: (..., n_s, n_s) snake mass matrix, eq. 4
    I_obj: np.ndarray    #: (3, 3) object inertia, eq. 6
    B: np.ndarray        #: (n_s, n_a) actuation matrix, eq. 5
    D: np.ndarray        #: (..., n_c, n_c) Delassus matrix A I^-1 A^T
    C: np.ndarray        #: (..., n_c, n_a) torque map A I^-1 [B; 0]
    c_ext: np.ndarray    #: (..., n_c) A I^-1 [0; f_obj]
    lo: np.ndarray       #: (..., n_c) lower bounds of lambda
    hi: np.ndarray       #: (..., n_c) upper bounds of lambda
    W: np.ndarray        #: (..., n_a, n_a) torque-region metric B^T M_s^-1 B, eq. 34
    Minv_B: np.ndarray   #: (..., n_s, n_a) M_s^-1 B
    Minv_Js: np.ndarray  #: (..., n_s, n_c) M_s^-1 J_s^T
    semi_axes: np.ndarray  #: (..., n_b) semi-axes of the rows of :attr:`blocks` (N, N m); n_b = 0 without

    # -- assembly ------------------------------------------------------------------------
    @classmethod
    def assemble(cls, task, q, scenario, mu=None):
        """Build the system of ``task`` at ``q`` in ``scenario`` 1, 2 or 3 (docs/model.md sections 2-3).

        Parameters
        ----------
        task : PushingTask
        q : array_like, (n_s,) or (K, n_s)
            One configuration, or K of them (a batch, assembled together).
        scenario : {1, 2, 3}
        mu : float, optional
            Overrides ``task.mu`` (the wheel bounds of scenario 2).
        """
        if not isinstance(task, PushingTask):
            raise InputError(f"task must be a PushingTask, got {type(task).__name__}")
        scenario = check_scenario(scenario)
        snake = task.snake
        q = snake.check_q(q)
        mu = task.mu if mu is None else as_scalar("mu", mu, nonnegative=True)
        Q = q[None] if q.ndim == 1 else q
        K = Q.shape[0]
        wheels = list(task.wheel_links) if scenario != 1 else []
        ground = task.ground_contacts(mu) if scenario != 1 else None
        extra = (list(ground.links), list(ground.positions)) if ground else (wheels, list(task.wheel_positions))
        u, Jp, M_s = snake.assembly_terms(Q, [ct.link for ct in task.contacts] + extra[0],
                                          [ct.position for ct in task.contacts] + extra[1][:len(extra[0])])
        J_s, G, lo, hi, axes = all_rows(task, scenario, mu, Q, u, Jp, wheels, ground)
        B = snake.actuation()
        if task.welded_base:                # base coordinates fixed: keep the joint coordinates only
            J_s, M_s, B = J_s[..., 3:], M_s[:, 3:, 3:], B[3:]
        n_c = J_s.shape[1]
        Gt = np.swapaxes(G, 1, 2)
        Jt = np.swapaxes(J_s, 1, 2)
        Minv = np.linalg.inv(M_s)           # batched; faster than solving for [B, J_s^T], as accurate here
        Minv_B, Minv_Js = Minv @ B, Minv @ Jt
        I_obj = task.obj.inertia_matrix
        Ioi = np.linalg.inv(I_obj)
        D = J_s @ Minv_Js + Gt @ Ioi @ G
        W = B.T @ Minv_B
        out = cls(task, Q, scenario, mu, np.concatenate([-J_s, Gt], axis=2), J_s, G, M_s, I_obj, B,
                  0.5 * (D + np.swapaxes(D, 1, 2)), -J_s @ Minv_B,
                  Gt @ (Ioi @ np.asarray(task.external_wrench, dtype=float)),
                  np.broadcast_to(np.array(lo), (K, n_c)).copy(), np.broadcast_to(np.array(hi), (K, n_c)).copy(),
                  0.5 * (W + np.swapaxes(W, 1, 2)), Minv_B, Minv_Js, np.broadcast_to(axes, (K, axes.size)).copy())
        return out[0] if q.ndim == 1 else out

    @classmethod
    def stack(cls, systems):
        """One batch from systems (single or batches) of one task layout, scenario and object.

        The systems may differ in configuration and in ``mu`` (their bounds are kept per
        system; ``mu`` of the stack is then an array (K,), and ``task`` is the first's), as
        the friction continuation needs.
        """
        systems = [systems] if isinstance(systems, ContactSystem) else list(systems)
        if not systems or not all(isinstance(s, ContactSystem) for s in systems):
            raise InputError(f"systems must be a non-empty list of ContactSystem, got "
                             f"{[type(s).__name__ for s in systems]}")
        first = systems[0]
        for s in systems[1:]:
            if s._layout() != first._layout():
                raise InputError("systems must share one scenario, object, external wrench and row layout "
                                 f"to be stacked, got {first._layout()} and {s._layout()}")
        parts = [s.as_batch() for s in systems]
        fields = {name: np.concatenate([getattr(p, name) for p in parts]) for name in _BATCHED}
        mu = np.concatenate([np.broadcast_to(np.asarray(p.mu, dtype=float), (len(p),)) for p in parts])
        return replace(first, **fields, mu=float(mu[0]) if np.all(mu == mu[0]) else mu)

    def _layout(self):
        t = self.task
        ground = None if t.ground is None else (t.ground.model, t.ground_contacts().links)
        return (self.scenario, t.contact_type, t.welded_base, t.wheel_links, ground, t.external_wrench,
                t.snake.n_dof, tuple(np.diag(self.I_obj)), tuple((ct.link, ct.side, ct.touches, ct.mu)
                                                                 for ct in t.contacts))

    def as_batch(self):
        """This system as a batch: itself if it is one, else the batch of one (leading axis of length 1)."""
        if self.is_batch:
            return self
        return replace(self, **{name: getattr(self, name)[None] for name in _BATCHED})

    # -- batch protocol ----------------------------------------------------------------
    @property
    def is_batch(self):
        """True for a batch of configurations (leading axis K), False for one configuration."""
        return self.q.ndim == 2

    def __len__(self):
        if not self.is_batch:
            raise TypeError("a single ContactSystem has no len(); a batch is assembled from q of shape (K, n_s)")
        return self.q.shape[0]

    def __getitem__(self, k):
        """``system[k]``: the system of configuration k; a slice or index array gives a batch.

        An integer or a slice gives views of the batch's arrays (as numpy indexing does).
        """
        if not self.is_batch:
            raise TypeError("a single ContactSystem cannot be indexed; a batch is assembled from q of shape (K, n_s)")
        if isinstance(k, (int, np.integer)) and not isinstance(k, bool):
            k = range(len(self))[k]     # IndexError out of range; negative from the end
        elif isinstance(k, slice):
            k = np.arange(len(self))[k]
        else:
            k = np.asarray(k)
            if k.ndim != 1 or k.dtype.kind not in "iub" or k.size == 0:
                raise InputError(f"a batch is indexed by an integer, a slice or a non-empty 1-D integer or "
                                 f"boolean array, got {k!r}")
            k = np.arange(len(self))[k]
        if np.ndim(k) == 1 and len(k) == 0:
            raise InputError("the selection holds no configuration")
        mu = self.mu if np.ndim(self.mu) == 0 else self.mu[k]
        mu = float(mu) if np.ndim(mu) == 0 else (float(mu[0]) if np.all(mu == mu[0]) else mu)
        return replace(self, **{name: getattr(self, name)[k] for name in _BATCHED}, mu=mu)

    def require_single(self, what):
        """Raise InputError if this is a batch: ``what`` (a function name) takes one configuration."""
        if self.is_batch:
            raise InputError(f"{what} takes one ContactSystem (one configuration), got a batch of {len(self)}; "
                             "pass system[k]")

    # -- rows --------------------------------------------------------------------------
    @property
    def n_rows(self):
        return self.D.shape[-1]

    @property
    def n_joints(self):
        """Number of joint torques ``n_a``."""
        return self.B.shape[1]

    @property
    def n_contact_rows(self):
        """Rows of the contacts, before the wheel rows: 1 (the paper's ``"normal"`` contact), 2
        (``"point"``), or for several contacts each its 1 (frictionless) or 2 (``mu > 0``) rows."""
        if self.task.contact_type == "point":
            return 2
        return sum(ct.n_rows for ct in self.task.contacts)

    @property
    def cones(self):
        """``(normal, tangential, mu)`` of the contacts with friction (:func:`cone_rows`); empty
        arrays for frictionless contacts (docs/model.md section 9)."""
        return cone_rows(self.task)

    @property
    def blocks(self):
        """The rows of each ground contact's ellipsoid block (scenario 2 with a ground, docs/model.md
        section 10), a tuple of row tuples; their semi-axes are :attr:`semi_axes`. Empty otherwise."""
        if self.semi_axes.shape[-1] == 0:
            return ()
        rows = self.task.ground.n_rows
        first = self.n_contact_rows
        count = self.semi_axes.shape[-1] // rows
        return tuple(tuple(range(first + i * rows, first + (i + 1) * rows)) for i in range(count))

    @property
    def has_ground(self):
        """True where ground contacts have limit sets (scenario 2 with a ground): :func:`solve_contact`
        then solves a cone program (:func:`frictionwrench.solvers.socp.solve_socp`)."""
        return self.semi_axes.shape[-1] > 0

    @property
    def has_cones(self):
        """True where some contact has friction (``mu > 0``): then :func:`solve_contact` solves
        the mixed box-and-cone problem."""
        return self.task.has_friction

    @property
    def row_names(self):
        """``"contact"`` (or ``"contact x"``, ``"contact y"``) then ``"wheel <link>"`` (or ``"ground <link>
        t"``, ``n``, ``m``), the link numbered as problem files count it (1..n_links; ``task.wheel_links``
        are 0-based)."""
        wheels = [f"wheel {k + 1}" for k in self.task.wheel_links] if self.scenario != 1 else []
        ground = self.task.ground_contacts() if self.scenario != 1 else None
        if ground:
            wheels = [f"ground {k + 1} {row}" for k in ground.links for row in ROWS[ground.model]]
        if general_contacts(self.task):
            many = len(self.task.contacts) > 1
            contact = []
            for i, ct in enumerate(self.task.contacts):
                name = (f"contact {i + 1}" if many else "contact") + (" (obstacle)" if ct.touches == "obstacle" else "")
                contact += [f"{name} n", f"{name} t"] if ct.mu > 0 else [name]
            return contact + wheels
        contact = ["contact x", "contact y"] if self.n_contact_rows == 2 else ["contact"]
        return contact + wheels

    # -- torques, accelerations, norms ---------------------------------------------------
    def check_tau(self, tau):
        """Validate joint torques (N m): (n_a,) or (N, n_a) for one system; (K, n_a) (one per
        configuration) or (K, N, n_a) (N per configuration) for a batch of K."""
        n_a = self.n_joints
        try:
            tau = np.asarray(tau, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"tau must be numbers (N m), got {tau!r}") from None
        if self.is_batch:
            K = len(self)
            ok = tau.ndim in (2, 3) and tau.shape[0] == K and tau.shape[-1] == n_a
            allowed = f"({K}, {n_a}) or ({K}, N, {n_a}) for a batch of {K}"
        else:
            ok = tau.ndim in (1, 2) and tau.shape[-1] == n_a
            allowed = f"({n_a},) or (N, {n_a})"
        if not ok:
            raise InputError(f"tau must have shape {allowed}, got {tau.shape}")
        if not np.all(np.isfinite(tau)):
            raise InputError(f"tau must be finite, got {tau.tolist() if tau.size <= 12 else 'a non-finite value'}")
        return tau

    def _per(self, M, x):
        """``M`` with singleton axes so that its batch axis lines up with ``x``'s first axis."""
        if not self.is_batch:
            return M
        return M.reshape(M.shape[:1] + (1,) * (np.ndim(x) - 2) + M.shape[1:])

    def _apply(self, M, x):
        """``M x`` along the last axis of ``x``, batch axes aligned."""
        return np.einsum("...ij,...j->...i", self._per(M, x), x)

    def c(self, tau):
        """``c = A I^-1 f = C tau + c_ext`` for torques ``tau`` (see :meth:`check_tau`), m/s^2; C-contiguous
        (solvers written in C read the buffer as it is: daqp returns wrong answers for strided rows)."""
        tau = self.check_tau(tau)
        c = self._apply(self.C, tau) + (self.c_ext[:, None] if self.is_batch and tau.ndim == 3 else self.c_ext)
        return np.ascontiguousarray(c)

    def accelerations(self, tau, lam):
        """``a = I^-1 (f + A^T lambda)`` (eq. 14): returns ``(qddot_s, a_obj)`` with the leading axes of ``tau``."""
        tau = np.asarray(tau, dtype=float)
        lam = np.asarray(lam, dtype=float)
        qdd = self._apply(self.Minv_B, tau) - self._apply(self.Minv_Js, lam)
        f = self._apply(self.G, lam) + np.asarray(self.task.external_wrench)
        return qdd, f @ np.linalg.inv(self.I_obj).T

    def lambda_norm2(self, lam):
        """``||lambda||^2 = lambda^T D lambda`` (eq. 20), W/s."""
        lam = np.asarray(lam, dtype=float)
        return np.einsum("...i,...i->...", lam, self._apply(self.D, lam))

    def a_obj_norm2(self, a_obj):
        """``||a_obj||^2 = a_obj^T I_obj a_obj`` (eq. 30), W/s."""
        a_obj = np.asarray(a_obj, dtype=float)
        return np.einsum("...i,ij,...j->...", a_obj, self.I_obj, a_obj)

    def f_norm2(self, tau):
        """``||f||^2 = f^T I^-1 f`` of the input (W/s); ``tau^T W tau`` plus the object's part."""
        tau = np.asarray(tau, dtype=float)
        f_obj = np.asarray(self.task.external_wrench)
        return np.einsum("...i,...i->...", tau, self._apply(self.W, tau)) + f_obj @ np.linalg.solve(self.I_obj, f_obj)
