"""Joint grids: the values of each joint and every combination of them (deg)."""

import math

import numpy as np

from ..errors import InputError

#: largest number of configurations of a joint grid (values per joint ** joints)
MAX_CONFIGURATIONS = 10 ** 6

#: a problem file's grid without a [grid] table: start, stop, step (deg)
GRID_DEFAULT = (-135.0, 135.0, 10.0)


def grid_values(start, stop, step, name="grid"):
    """``start, start + step, .. <= stop`` (deg), at most :data:`MAX_CONFIGURATIONS` values;
    errors name ``name``."""
    if not (math.isfinite(start) and math.isfinite(stop) and math.isfinite(step)) or not step > 0 or stop < start:
        raise InputError(f"{name} needs STEP > 0 and STOP >= START (deg), got START = {start:g}, STOP = {stop:g}, "
                         f"STEP = {step:g}")
    count = math.floor((stop - start) / step + 1e-9) + 1
    if count > MAX_CONFIGURATIONS:
        raise InputError(f"{name} {start:g}..{stop:g} every {step:g} deg has {count:.3g} values per joint; "
                         f"at most {MAX_CONFIGURATIONS:.0e} configurations are allowed: use a larger step")
    return start + step * np.arange(count)


def check_grid_size(n_values, n_joints, name="grid"):
    """The number of configurations ``n_values ** n_joints``, or an :class:`InputError` above
    :data:`MAX_CONFIGURATIONS` naming ``name``."""
    count = int(n_values) ** int(n_joints)
    if count > MAX_CONFIGURATIONS:
        raise InputError(f"{name}: {n_values} values for each of {n_joints} joints give {float(count):.3g} "
                         f"configurations; at most {MAX_CONFIGURATIONS:.0e} are allowed: use fewer values per joint "
                         "(a larger step)")
    return count


def grid_configurations(values_deg, n_joints, name="grid"):
    """Every combination of ``values_deg`` for ``n_joints`` joints (K, n_a), the first joint slowest."""
    values = np.asarray(values_deg, dtype=float)
    if values.ndim != 1 or values.size == 0 or not np.all(np.isfinite(values)):
        raise InputError(f"{name} values must be a non-empty list of finite angles (deg), got {values_deg!r}")
    check_grid_size(values.size, n_joints, name)
    mesh = np.meshgrid(*([values] * n_joints), indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=1)
