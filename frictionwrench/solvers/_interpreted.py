"""The compiled kernels of the solvers run by the Python interpreter: no compilation.

Each compiled function of a module is rebuilt from its Python source (numba keeps it as
``py_func``) in a copy of its own module's namespace where the other compiled functions are
rebuilt ones too (those it imports: rebuilt in their module's namespace), so a call runs the very lines the compiler translates: the same
operations in the same order, the same answers and statuses (tests/test_kernel_paths.py
checks them bit for bit). Slow per problem (about 0.05 ms for a box LCP at n = 3 against
0.1 us compiled), but it starts at once, where a compiled kernel needs seconds to compile
or a fraction of one to load from the disk cache: :mod:`.kernels` decides which runs.
"""

import sys
import types

import numpy as np
from numba.core.dispatcher import Dispatcher

from . import _kernel

_namespaces = {}


def _namespace(module):
    """The module's namespace with every compiled function replaced by its source (built once), a
    function imported from another module by the one rebuilt in that module's namespace."""
    if module.__name__ not in _namespaces:
        namespace = _namespaces[module.__name__] = dict(vars(module))
        for name, value in vars(module).items():
            if isinstance(value, Dispatcher):
                f = value.py_func
                if f.__module__ == module.__name__:
                    namespace[name] = types.FunctionType(f.__code__, namespace, f.__name__, f.__defaults__,
                                                         f.__closure__)
                else:
                    namespace[name] = _namespace(sys.modules[f.__module__])[f.__name__]
    return _namespaces[module.__name__]


_namespace(_kernel)  # at import, before anything could replace a kernel function


def run(kernel, *args):
    """``kernel(*args)`` for a compiled function ``kernel``, interpreted (numpy's warnings off:
    the compiled code has none)."""
    f = kernel.py_func
    with np.errstate(all="ignore"):
        return _namespace(sys.modules[f.__module__])[f.__name__](*args)
