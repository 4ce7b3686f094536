"""Maxima of the invariant lengths over the torque region (eqs. 32-34, docs/model.md section 4).

``Psi_max = max ||lambda||^2`` and ``Omega_max = max ||a_obj||^2`` over
``tau_bar = {tau : tau^T W tau <= 1}``, ``W = B^T M_s^-1 B`` (W/s), for one
:class:`~frictionwrench.contact.ContactSystem` or a batch, by one entry point :func:`maxima`
with a ``method``, as ``scipy.optimize.minimize``: a thin dispatcher over one module per method,
one result type (:class:`~.result.Maxima`), options checked in one place (:func:`check_options`):

* ``"eigen"`` (:mod:`.eigen`): exact, where ``lambda(tau)`` is positively homogeneous in ``tau``
  (no external wrench, every bound 0 or infinite) and the contact patterns can be enumerated.
* ``"piecewise"`` (:mod:`.piecewise`): any system with box rows (scenario 2, an external wrench):
  the exact shortcut where no finite bound is reached on the ellipsoid (``mu_s >= mu_crit``), the
  exact ``Omega_max`` of a rank-one object wrench (:mod:`.linear_max`), branch and bound with
  certified upper bounds elsewhere.
* ``"sampled"`` (:mod:`.sampled`): any system, friction cones included, without a certificate.

``method=None`` chooses in one place (:func:`choose_method`). How each works, and its accuracy and
cost: docs/algorithms.md, ``benchmarks/maxima_scaling.py``.
"""

import inspect

import numpy as np

from ..contact.system import ContactSystem
from ..errors import InputError
from .eigen import eigen
from .patterns import eigen_reason, never_binding
from .problem import MaximaProblem
from .lipschitz import lipschitz
from .result import Maxima
from .sampled import SAMPLED_OPTIONS, sampled


def torque_region(system: ContactSystem):
    """The metric ``W = B^T M_s^-1 B`` of the torque ellipsoid ``tau^T W tau <= 1`` (eq. 34)."""
    return system.W


def piecewise(problem, *, rtol=1e-6, max_evaluations=600, solver="exact", metrics=("psi", "omega")):
    """Method "piecewise": the exact shortcut where the bounds never bind on the ellipsoid
    (:func:`.patterns.never_binding`: the opened system's maxima, method "eigen"), branch and bound
    on the others (:func:`.piecewise.piecewise_maxima`). The maxima not in ``metrics`` are NaN."""
    from .piecewise import METRICS, piecewise_maxima

    if problem.has_ground:
        raise InputError("maxima method 'piecewise' needs box rows only; a ground of coulomb or limit-surface "
                         "friction uses method 'lipschitz' (or None)")
    if problem.cones[0].size:
        raise InputError("maxima method 'piecewise' needs box rows only; tasks with friction cones at their "
                         "contacts use method 'sampled' (or None)")
    out = Maxima.empty(problem.K, problem.n_joints, "piecewise")
    easy = never_binding(problem)
    if easy.any():
        out.put(easy, eigen(problem.take(easy).opened()))
    if not easy.all():
        hard = problem.take(~easy)
        found = piecewise_maxima(hard.D, hard.C, hard.c_ext, hard.lo, hard.hi, hard.G, hard.I_obj, hard.W, hard.f_obj,
                                 rtol=rtol, max_evaluations=max_evaluations, solver=solver, metrics=metrics)
        out.put(~easy, found)
        out.evaluations = int(np.sum(found.evaluations)) // problem.K      # (per configuration)
    for name in METRICS:
        if name not in metrics:
            for field in (f"{name}_max", f"tau_{name}_max", f"{name}_max_upper"):
                getattr(out, field)[:] = np.nan
    return out


#: method name -> function of a :class:`~.problem.MaximaProblem` and the method's options -> batch Maxima
METHODS = {"eigen": eigen, "piecewise": piecewise, "sampled": sampled, "lipschitz": lipschitz}
#: the options of each method (the keyword arguments of its function)
OPTIONS = {name: tuple(inspect.signature(fn).parameters)[1:] for name, fn in METHODS.items()}
#: the integer options of the method "sampled" (>= 1; None allowed for the two with a derived default)
_SAMPLED_COUNTS = ("n_directions", "n_radii", "refine", "polish", "polish_iterations", "ascent_iterations")


def check_options(method, options):
    """``options`` of ``method`` checked (names, types, ranges): the one place they are checked.
    Returns them, ``metrics`` as a tuple."""
    unknown = set(options) - set(OPTIONS[method])
    if unknown:
        raise InputError(f"unknown option(s) {sorted(unknown)} of maxima's method {method!r}; "
                         f"allowed: {sorted(OPTIONS[method])}")
    options = dict(options)
    for name, value in options.items():
        where = f"option {name} of maxima's method {method!r}"
        if name in ("rtol", "min_step") and (isinstance(value, bool) or not isinstance(value, (int, float, np.floating))
                                             or not 0 < value < 1):
            raise InputError(f"{where} must be a number in (0, 1), got {value!r}")
        counted = name == "max_evaluations" or (name in _SAMPLED_COUNTS and not (value is None and name in
                                                                                 ("n_directions", "polish")))
        if counted and (isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1):
            raise InputError(f"{where} must be an integer >= 1, got {value!r}")
        if name == "metrics":
            from .piecewise import check_metrics

            options[name] = check_metrics(value, where)
    return options


def _choose(problem, why_not):
    if why_not is None:
        return "eigen"
    if problem.cones[0].size:
        return "sampled"
    return "lipschitz" if problem.has_ground else "piecewise"


def choose_method(system):
    """The method :func:`maxima` uses with ``method=None``: ``"eigen"`` where ``lambda`` is
    positively homogeneous in ``tau`` and the patterns allow it (for every system of a batch),
    else ``"piecewise"`` (box rows), or ``"sampled"`` where contacts have friction cones."""
    problem = MaximaProblem.of(system)
    return _choose(problem, eigen_reason(problem))


def maxima(system, method=None, **options):
    """``Psi_max`` and ``Omega_max`` over the torque ellipsoid (eqs. 32-34) of one system or a batch.

    Parameters
    ----------
    system : ContactSystem
        One configuration, or a batch (all configurations computed together).
    method : {None, "eigen", "piecewise", "sampled"}
        ``None`` chooses (:func:`choose_method`): ``"eigen"`` where it applies (exact), else
        ``"piecewise"`` (branch and bound with certified upper bounds), or ``"sampled"`` for tasks
        with friction cones (no bound). ``"eigen"`` where it does not apply raises :class:`InputError`
        saying why.
    **options
        Options of the method that runs: ``"piecewise"``: ``rtol`` (relative gap at which the
        search stops, default 1e-6), ``max_evaluations`` (box LCPs per configuration and metric
        after the start, default 600), ``solver``, ``metrics`` (``("psi", "omega")``, or one of
        them: the other is then NaN); ``"sampled"``: :data:`~.sampled.SAMPLED_OPTIONS`.
        ``"eigen"`` has none; with ``method=None`` the options of both other methods are accepted
        and ignored where ``"eigen"`` is chosen (``method`` of the result says which ran).

    Returns
    -------
    Maxima
        Of one system, or of the batch (leading axis K), with ``psi_max_upper``,
        ``omega_max_upper``: certified upper bounds of the true maxima (equal to the values where
        exact, NaN for ``"sampled"``).
    """
    if not isinstance(system, ContactSystem):
        raise InputError(f"system must be a ContactSystem (one configuration or a batch; ContactSystem.stack "
                         f"joins several), got {type(system).__name__}")
    if method is not None and method not in METHODS:
        raise InputError(f"method must be None or one of {sorted(METHODS)}, got {method!r}")
    problem = MaximaProblem.of(system)
    why_not = eigen_reason(problem)
    if method == "eigen" and why_not is not None:
        raise InputError(f"maxima method 'eigen' does not apply: {why_not}; use method='piecewise' or None")
    if method == "eigen" and options:
        raise InputError(f"maxima method 'eigen' has no options, got {sorted(options)}")
    chosen = method or _choose(problem, why_not)
    if chosen != "eigen":
        options = check_options(chosen, options)
    elif set(options) - set(OPTIONS["piecewise"]) - set(OPTIONS["sampled"]):
        raise InputError(f"unknown option(s) {sorted(options)} of maxima; allowed: "
                         f"{sorted(set(OPTIONS['piecewise']) | set(OPTIONS['sampled']))}")
    out = METHODS[chosen](problem, **({} if chosen == "eigen" else options))
    out.method = chosen
    return out if system.is_batch else out[0]


__all__ = ["maxima", "choose_method", "check_options", "torque_region", "METHODS", "OPTIONS", "SAMPLED_OPTIONS"]
