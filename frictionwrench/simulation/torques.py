"""Joint torques of a simulation: constant, a table linearly interpolated in time, or a feedback law."""

import numpy as np

from .._checks import real_array
from ..errors import InputError


def torque_profile(torques, n_a):
    """``(times (m,), values (m, n_a), callback)`` for the compiled step (:mod:`._loop`).

    ``torques``: a vector (n_a,) held constant (N m); a tuple of two arrays ``(times, values)``, increasing times
    (s) and values (m, n_a) interpolated linearly and held constant outside; an array (m, 1 + n_a)
    whose first column is the time; or a callable ``tau(t, q, v) -> (n_a,)`` (feedback, evaluated
    at each step's ``t_k + theta dt`` with ``q_k``, ``v_k``): ``callback`` is then that callable and
    the table a placeholder.
    """
    if callable(torques):
        return np.zeros(1), np.zeros((1, n_a)), torques
    if isinstance(torques, tuple) and len(torques) == 2 and all(np.ndim(x) >= 1 for x in torques):
        times, values = real_array("torque times", torques[0]), real_array("torque values", torques[1])
    else:
        arr = real_array("torques", torques)
        if arr.ndim == 1:
            times, values = np.zeros(1), arr[None]
        elif arr.ndim == 2 and arr.shape[1] == 1 + n_a:
            times, values = arr[:, 0], arr[:, 1:]
        else:
            raise InputError(f"torques must be a vector of {n_a} values (N m), a table of shape (m, {1 + n_a}) "
                             f"(time, then the torques) or a callable tau(t, q, v); got shape {arr.shape}")
    values = np.atleast_2d(values)
    if times.ndim != 1 or values.shape != (times.size, n_a) or times.size == 0:
        raise InputError(f"torques: a table needs times of shape (m,) and values (m, {n_a}), got {times.shape} "
                         f"and {values.shape}")
    if not (np.all(np.isfinite(times)) and np.all(np.isfinite(values))):
        raise InputError("torque table: times and values must be finite")
    if np.any(np.diff(times) <= 0):
        raise InputError(f"torque table: times must increase strictly, got {times.tolist()}")
    return np.ascontiguousarray(times, float), np.ascontiguousarray(values, float), None


def evaluate(callback, t, q, v, n_a):
    """``callback(t, q, v)`` checked: finite, shape (n_a,)."""
    tau = np.asarray(callback(t, q.copy(), v.copy()), dtype=float)
    if tau.shape != (n_a,) or not np.all(np.isfinite(tau)):
        raise InputError(f"the torque callable must return {n_a} finite values (N m), got {tau!r} at t = {t:g} s")
    return tau
