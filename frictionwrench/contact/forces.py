"""Contact forces of a ContactSystem for given joint torques (MODEL.md section 3).

The box LCP ``w = D lambda + c``, ``0 <= lambda_c _|_ w_c >= 0``, wheels in
``[-b_k, b_k]`` (scenario 2) or free (scenario 3), is solved by
:func:`frictionwrench.solve_box_lcp`; the accelerations follow from eq. 14.
"""

from dataclasses import dataclass

import numpy as np

from ..errors import SolverError
from ..solvers import solve_box_lcp
from .system import ContactSystem


@dataclass
class ContactSolution:
    """Contact forces and motion for one torque, or a batch (leading axis N).

    ``lam`` (N), ``w`` (constraint accelerations), ``qdd`` (snake), ``a_obj`` (object,
    ``[ax, ay, alpha]`` at its COM in {N}), the invariant lengths (W/s), ``contact``
    (``"active"`` when ``lambda_c > 0``, ``"bilateral"`` for a point contact), ``wheels``
    (``"stick"``, ``"slide+"``: ``lambda_k = +b_k``, the link slides along ``+t_k``,
    ``"slide-"``), and the natural-map ``kkt_residual``.
    """

    lam: np.ndarray
    w: np.ndarray
    qdd: np.ndarray
    a_obj: np.ndarray
    lambda_norm2: object
    a_obj_norm2: object
    f_norm2: object
    contact: object
    wheels: object
    kkt_residual: object
    status: object
    solver: str

    def to_dict(self):
        """JSON-ready dict of a single solution (the ``frictionwrench solve --json`` keys)."""
        return {
            "lambda": np.asarray(self.lam).tolist(),
            "a_obj": np.asarray(self.a_obj).tolist(),
            "lambda_norm2": float(self.lambda_norm2),
            "a_obj_norm2": float(self.a_obj_norm2),
            "f_norm2": float(self.f_norm2),
            "contact": self.contact,
            "wheels": list(self.wheels),
            "kkt_residual": float(self.kkt_residual),
            "status": self.status,
            "solver": self.solver,
        }


def _wheel_states(lam, w, lo, hi, scale):
    """'stick' inside the box or at a bound with zero sliding acceleration, else the slide sign."""
    at_bound = (lam <= lo) | (lam >= hi)
    sliding = at_bound & (np.abs(w) > 1e-9 * scale)
    return np.where(~sliding, "stick", np.where(w < 0, "slide+", "slide-"))


def solve_contact(system: ContactSystem, tau, solver="exact", *, fallback=True, **options):
    """Contact forces for torques ``tau`` (N m), shape (n_a,) or (N, n_a).

    A backend whose answer is not accepted (status not ``"solved"``) is replaced by
    ``exact`` when ``fallback`` is true; if that fails too, :class:`SolverError` is raised
    with the status and residual, so a wrong answer is never returned silently.
    """
    tau = system.check_tau(tau)
    c = system.c(tau)
    res = solve_box_lcp(system.D, c, system.lo, system.hi, solver=solver, **options)
    if not res.found and fallback and solver != "exact":
        res = solve_box_lcp(system.D, c, system.lo, system.hi, solver="exact")
    if not res.found:
        bad = np.flatnonzero(~np.atleast_1d(res.success))
        first = bad[0]
        raise SolverError(f"solver {res.solver!r} failed on {bad.size} problem(s), first: status "
                          f"'{np.atleast_1d(res.status)[first]}', natural-map residual "
                          f"{np.atleast_1d(res.residual)[first]:.3g}",
                          status=res.status, residual=res.residual)
    lam, w = res.lam, res.w
    qdd, a_obj = system.accelerations(tau, lam)
    scale = np.max(np.abs(c), axis=-1, initial=0.0) + 1e-300
    scale = scale if np.ndim(scale) == 0 else scale[:, None]
    k = system.n_contact_rows
    wheels = _wheel_states(lam[..., k:], w[..., k:], system.lo[k:], system.hi[k:], scale)
    contact = np.where(lam[..., 0] > 0, "active", "separated") if k == 1 else np.full(lam.shape[:-1], "bilateral")
    single = tau.ndim == 1
    return ContactSolution(
        lam=lam, w=w, qdd=qdd, a_obj=a_obj,
        lambda_norm2=system.lambda_norm2(lam), a_obj_norm2=system.a_obj_norm2(a_obj),
        f_norm2=system.f_norm2(tau),
        contact=str(contact) if single else contact,
        wheels=list(map(str, wheels)) if single else wheels,
        kkt_residual=res.residual, status=res.status, solver=res.solver)
