"""The kernel of :mod:`._kernel` run by the Python interpreter: no compilation.

Every compiled function of the kernel is rebuilt from its Python source (numba keeps it as
``py_func``) in a namespace where the other kernel functions are the rebuilt ones too, so
a call runs the very lines the compiler translates: same operations in the same order,
the same answers and statuses (tests/test_kernel_paths.py checks them bit for bit).
About 0.1 ms per problem at n = 3 against 0.1 us compiled, but it starts at once, where
the compiled kernel needs seconds to compile or a fraction of one to load from the disk
cache: :func:`._kernel.solve_batch` sends small batches here (``_kernel.INTERPRETED_MAX``).
"""

import types

import numpy as np
from numba.core.dispatcher import Dispatcher

from . import _kernel


def _rebuild(module):
    namespace = dict(vars(module))
    for name, value in vars(module).items():
        if isinstance(value, Dispatcher):
            f = value.py_func
            namespace[name] = types.FunctionType(f.__code__, namespace, f.__name__, f.__defaults__, f.__closure__)
    return namespace


_PY = _rebuild(_kernel)


def matrix_scales(D):
    """:func:`._kernel._matrix_scales`, interpreted."""
    return _PY["_matrix_scales"](D)


def solve_range(*args):
    """:func:`._kernel._solve_range`, interpreted (numpy warnings off: the compiled kernel has none)."""
    with np.errstate(all="ignore"):
        _PY["_solve_range"](*args)


def check_range(*args):
    """:func:`._kernel._check_range`, interpreted."""
    with np.errstate(all="ignore"):
        _PY["_check_range"](*args)
