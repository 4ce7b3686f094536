"""The package's layers: no module imports from a layer above its own (every import, lazy ones too).

The order is the one the imports follow (docs/model.md section 8): errors/_checks, then the box-LCP
solvers (a leaf: nothing of model, contact, metrics, ...), model, io (the problem reader builds
tasks), contact, metrics, wrench sets, plotting, studies (the reproduction draws figures), the
package root (the public API), the explorer (its page shows the public API's numbers), commands,
the command line.
"""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "frictionwrench"

#: layers from the bottom up; a module may import from its own layer and the ones below
LAYERS = [
    ("errors", "_checks", "_version"),
    ("solvers",),
    ("model",),
    ("io",),
    ("contact",),
    ("metrics",),
    ("wrenchsets",),
    ("simulation",),
    ("plotting",),
    ("studies",),
    ("<root>",),
    ("explore",),
    ("commands",),
    ("cli", "__main__"),
]
RANK = {name: rank for rank, names in enumerate(LAYERS) for name in names}

#: imports known to break the order, waiting for a fix on another branch; an entry that no longer
#: occurs fails the test, so that this list is emptied as soon as the fix is merged
PENDING = set()


def module_name(path):
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def layer(module):
    """The layer name of a dotted module name inside the package."""
    parts = module.split(".")
    return "<root>" if len(parts) == 1 else parts[1]


def exists(module):
    rel = Path(*module.split(".")[1:]) if "." in module else Path()
    return (PACKAGE / rel).with_suffix(".py").is_file() or (PACKAGE / rel / "__init__.py").is_file()


def imports(source, module, is_package):
    """The package modules that ``source`` (of ``module``) imports: (line, target) pairs."""
    package = module if is_package else module.rpartition(".")[0]
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "frictionwrench":
                    yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = ".".join(base[:len(base) - node.level + 1])
                target = f"{base}.{node.module}" if node.module else base
            elif (node.module or "").split(".")[0] == "frictionwrench":
                target = node.module
            else:
                continue
            for alias in node.names:   # "from . import lemke" imports the submodule
                sub = f"{target}.{alias.name}"
                yield node.lineno, sub if exists(sub) else target


def violations(source, module, is_package=False):
    own = RANK[layer(module)]
    for line, target in imports(source, module, is_package):
        if RANK[layer(target)] > own:
            yield module, target, line


def all_modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        yield path, module_name(path)


def test_every_module_has_a_layer():
    unknown = sorted({layer(m) for _, m in all_modules()} - set(RANK))
    assert not unknown, f"modules outside the layers {LAYERS}: {unknown}; add them to LAYERS in {__file__}"


def test_no_module_imports_from_a_layer_above():
    found = set()
    bad = []
    for path, module in all_modules():
        for mod, target, line in violations(path.read_text(), module, path.name == "__init__.py"):
            if (mod, target) in PENDING:
                found.add((mod, target))
                continue
            bad.append(f"{path.relative_to(PACKAGE.parent)}:{line} ({layer(mod)}) imports {target} ({layer(target)})")
    assert not bad, "imports from a layer above:\n" + "\n".join(bad)
    stale = PENDING - found
    assert not stale, f"these PENDING imports are gone, delete them from {__file__}: {sorted(stale)}"


@pytest.mark.parametrize("source, module, is_package, bad", [
    ("from ..studies import sweep", "frictionwrench.solvers.lcp", False, True),        # solvers is a leaf
    ("from ..contact.system import ContactSystem", "frictionwrench.solvers.lcp", False, True),
    ("def f():\n    from ..plotting import plot\n", "frictionwrench.metrics.maxima", False, True),   # lazy
    ("import frictionwrench.cli", "frictionwrench.model.snake", False, True),
    ("from .. import __version__", "frictionwrench.model.snake", False, True),          # the package root
    ("from ..metrics import maxima", "frictionwrench.contact", True, True),
    ("from .forces import solve_contact", "frictionwrench.contact", True, False),
    ("from ..solvers import solve_box_lcp", "frictionwrench.contact.forces", False, False),
    ("from . import lemke", "frictionwrench.solvers.lcp", False, False),
    ("from ..errors import InputError", "frictionwrench.solvers.registry", False, False),
])
def test_the_checker_finds_upward_imports(source, module, is_package, bad):
    assert bool(list(violations(source, module, is_package))) == bad


def private_imports(source, module, is_package):
    """Imports of ``source`` (of ``module``) that reach a private module or name of another package
    of the layers (``from ..solvers._jit import njit``, ``from ..io.output import _jsonable``)."""
    shared = ("errors", "_checks", "_version")
    for line, target in imports(source, module, is_package):
        if layer(target) != layer(module) and layer(target) not in shared and any(
                part.startswith("_") and part != "__init__" for part in target.split(".")[1:]):
            yield module, target, line
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom):
            for alias in node.names:
                one = ast.ImportFrom(module=node.module, names=[alias], level=node.level)
                private = alias.name.startswith("_") and alias.name != "__version__"
                for _, target in imports(ast.unparse(one), module, is_package):
                    if private and not target.endswith(f".{alias.name}") and layer(target) != layer(module) \
                            and layer(target) not in shared:      # a private name (submodules: the loop above)
                        yield module, f"{target}.{alias.name}", node.lineno


def test_no_package_imports_another_ones_private_names():
    bad = []
    for path, module in all_modules():
        for mod, target, line in private_imports(path.read_text(), module, path.name == "__init__.py"):
            bad.append(f"{path.relative_to(PACKAGE.parent)}:{line} imports {target}")
    assert not bad, "private names imported across packages:\n" + "\n".join(sorted(set(bad)))


@pytest.mark.parametrize("source, module, bad", [
    ("from ..solvers._jit import njit", "frictionwrench.metrics.linear_max", True),
    ("from ..solvers.jit import njit", "frictionwrench.metrics.linear_max", False),
    ("from ..io.output import _jsonable", "frictionwrench.io.tables", False),          # its own package
    ("from ..io.output import _jsonable", "frictionwrench.studies.sweep", True),
    ("from ..solvers import _jit", "frictionwrench.studies.reproduce", True),
    ("def f():\n    from ..solvers.lemke import _solve_lcp_range\n", "frictionwrench.studies.reproduce", True),
    ("from ..solvers import solve_box_lcp", "frictionwrench.contact.forces", False),
    ("from .._checks import real_array", "frictionwrench.simulation.torques", False),
    ("from .jit import njit", "frictionwrench.solvers.lemke", False),
])
def test_the_checker_finds_private_imports(source, module, bad):
    assert bool(list(private_imports(source, module, False))) == bad


def test_every_compiled_function_uses_the_owned_cache():
    """numba's own ``cache=True`` stops the import where no cache directory is writable (a
    read-only install); every compiled function goes through ``solvers.jit.njit``."""
    offenders = []
    for path in PACKAGE.rglob("*.py"):
        if path.name == "jit.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "numba":
                offenders += [f"{path.relative_to(PACKAGE)}: from numba import {a.name}" for a in node.names
                              if a.name in ("njit", "jit", "vectorize", "guvectorize")]
            if isinstance(node, ast.keyword) and node.arg == "cache":
                offenders.append(f"{path.relative_to(PACKAGE)}:{node.value.lineno}: cache=...")
    assert offenders == []


def test_the_command_line_starts_without_scipy_sparse():
    """scipy.sparse (and the wrench sets' scipy modules) are imported where they are used: the
    package root names its API lazily and the fc2d command imports it in ``run``, so a command
    other than ``fc2d`` does not import them at start; ``import frictionwrench`` and the command
    line's own module import no numpy at all (a Ctrl-C from the first instant is caught)."""
    code = ("import sys, frictionwrench, frictionwrench.cli; light = 'numpy' not in sys.modules; "
            "frictionwrench.cli.build_parser(); import frictionwrench.studies.reproduce; "
            "print(sorted(m for m in ('scipy.sparse', 'scipy.spatial', 'scipy.optimize', 'scipy.special') "
            "if m in sys.modules), light, set(frictionwrench.__all__) <= set(dir(frictionwrench)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=PACKAGE.parent).stdout
    assert out.strip() == "[] True True"       # (and dir() names them before their first use)


def test_the_lazy_names_of_the_root():
    import importlib

    import frictionwrench

    for name, module in frictionwrench._PUBLIC.items():
        assert getattr(frictionwrench, name) is getattr(importlib.import_module(f"frictionwrench.{module}"), name)
        assert name in frictionwrench.__all__
    with pytest.raises(AttributeError, match="no_such_name"):
        frictionwrench.no_such_name


def test_the_fc_command_names_every_backend():
    from frictionwrench.commands import fc as command
    from frictionwrench.solvers import fc2d, fc3d

    assert sorted(command.SOLVERS[2]) == sorted(fc2d.BACKENDS)
    assert sorted(command.SOLVERS[3]) == sorted(fc3d.BACKENDS)
