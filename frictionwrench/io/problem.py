"""Problem files (TOML): a pushing task, its joint grid and an example configuration.

Format (see ``problems/reyes2017.toml``; units m, kg, kg m^2, deg; links 1..n_links
from the tail, as in the paper)::

    name, description                 strings
    [snake]   n_links (int >= 2), length, mass, inertia (one value or a list per link),
              com (m from each link's tail, optional), base_point (m, optional)
    [object]  kappa (mass = kappa * m_1) or mass (kg); inertia (kg m^2);
              com_offset = [along the link, along the normal] (m, optional)
    [contact] link (1..n_links), position (m from the link's tail, optional),
              side ("left" or "right")
    [wheels]  links (list, optional: default every link but the contact link),
              positions (m, optional), mu (>= 0), g (m/s^2, optional)
    [grid]    start, stop, step (deg): the joint values of each joint
    [example] joints (deg, n_links - 1 values)

Unknown keys are errors: a typo is never silently ignored.
"""

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path

import numpy as np

from ..errors import FrictionWrenchError, InputError, ProblemFileError
from ..model import PushingTask, RigidObject, Snake

KEYS = {
    "": {"name", "description", "snake", "object", "contact", "wheels", "grid", "example"},
    "snake": {"n_links", "length", "mass", "inertia", "com", "base_point"},
    "object": {"kappa", "mass", "inertia", "com_offset"},
    "contact": {"link", "position", "side"},
    "wheels": {"links", "positions", "mu", "g"},
    "grid": {"start", "stop", "step"},
    "example": {"joints"},
}
REQUIRED = {"": {"snake", "object", "contact"}, "snake": {"n_links", "length", "mass", "inertia"},
            "object": {"inertia"}, "contact": {"link"}}


@dataclass(frozen=True)
class Problem:
    """A loaded problem: ``task``, the per-joint grid values (deg), an example (deg)."""

    name: str
    description: str
    task: PushingTask
    grid_deg: np.ndarray
    example_deg: np.ndarray
    source: str

    def with_task(self, task):
        """The same problem with another task (for example another ``mu``)."""
        return replace(self, task=task)

    def grid(self, values_deg=None):
        """All configurations of the grid (or of ``values_deg`` for every joint), joint angles
        in deg, shape (n_conf, n_a), the first joint varying slowest."""
        return grid_configurations(self.grid_deg if values_deg is None else values_deg, self.task.snake.n_joints)


def grid_configurations(values_deg, n_joints):
    """Every combination of ``values_deg`` for ``n_joints`` joints (K, n_a), the first joint slowest."""
    values = np.asarray(values_deg, dtype=float)
    if values.ndim != 1 or values.size == 0 or not np.all(np.isfinite(values)):
        raise InputError(f"grid values must be a non-empty list of finite angles (deg), got {values_deg!r}")
    mesh = np.meshgrid(*([values] * n_joints), indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=1)


def _search_dirs():
    """Where named problems live: the installed package's data, then the checkout."""
    dirs = []
    try:
        packaged = resources.files("frictionwrench") / "problems"
        if packaged.is_dir():
            dirs.append(Path(str(packaged)))
    except (ModuleNotFoundError, TypeError):
        pass
    checkout = Path(__file__).resolve().parents[2] / "problems"
    if checkout.is_dir():
        dirs.append(checkout)
    return dirs


def known_problems():
    """Names of the problems shipped with frictionwrench."""
    return sorted({p.stem for d in _search_dirs() for p in d.glob("*.toml")})


def resolve(problem):
    """Path of a problem given by name (``"reyes2017"``) or by a path to a TOML file."""
    path = Path(problem)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise ProblemFileError(f"problem file {str(path)!r} " + ("is not a file" if path.exists() else
                                                                     "does not exist"))
        return path
    for d in _search_dirs():
        if (d / f"{problem}.toml").is_file():
            return d / f"{problem}.toml"
    raise ProblemFileError(f"unknown problem {problem!r}; known problems: {known_problems()} "
                           "(or give a path to a .toml file)")


def _check_keys(table, section, where):
    if not isinstance(table, dict):
        raise ProblemFileError(f"{where}: [{section}] must be a table")
    unknown = set(table) - KEYS[section]
    if unknown:
        raise ProblemFileError(f"{where}: unknown key(s) {sorted(unknown)} in "
                               f"[{section or 'top level'}]; allowed: {sorted(KEYS[section])}")
    missing = REQUIRED.get(section, set()) - set(table)
    if missing:
        raise ProblemFileError(f"{where}: missing key(s) {sorted(missing)} in [{section or 'top level'}]")


def _link(value, n, key, where):
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= n:
        raise ProblemFileError(f"{where}: {key} = {value!r} is not a link; allowed 1..{n}")
    return value - 1


def load_problem(problem):
    """Load a problem by name or path; errors name the file and the key."""
    path = resolve(problem)
    where = str(path)
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ProblemFileError(f"{where}: not valid TOML: {exc}") from None
    _check_keys(data, "", where)
    for section in KEYS:
        if section and section in data:
            _check_keys(data[section], section, where)
    sn, ob, co = data["snake"], data["object"], data["contact"]
    wh, gr = data.get("wheels", {}), data.get("grid", {})
    key = "snake"
    try:
        n = sn["n_links"]
        if isinstance(n, bool) or not isinstance(n, int) or n < 2:
            raise ProblemFileError(f"{where}: snake.n_links must be an integer >= 2, got {n!r}")
        per_link = {}
        for k in ("length", "mass", "inertia", "com"):
            if k in sn and np.ndim(sn[k]) != 0 and np.size(sn[k]) != n:
                raise ProblemFileError(f"{where}: snake.{k} must be one value or n_links = {n} values, "
                                       f"got {np.size(sn[k])}")
            if k in sn:
                per_link[k] = np.broadcast_to(np.asarray(sn[k], dtype=float), (n,))
        snake = Snake(per_link["length"], per_link["mass"], per_link["inertia"], com=per_link.get("com"),
                      base_point=sn.get("base_point", 0.0))
        key = "object"
        if ("kappa" in ob) == ("mass" in ob):
            raise ProblemFileError(f"{where}: [object] needs exactly one of 'kappa' or 'mass'")
        mass = ob["kappa"] * snake.masses[0] if "kappa" in ob else ob["mass"]
        obj = RigidObject(mass, ob["inertia"], tuple(ob.get("com_offset", (0.0, 0.1))))
        key = "contact"
        side = co.get("side", "left")
        if side not in ("left", "right"):
            raise ProblemFileError(f"{where}: contact.side must be 'left' or 'right', got {side!r}")
        c = _link(co["link"], n, "contact.link", where)
        key = "wheels"
        wheels = None
        if "links" in wh:
            if not isinstance(wh["links"], list):
                raise ProblemFileError(f"{where}: wheels.links must be a list of link numbers")
            wheels = tuple(_link(k, n, "wheels.links", where) for k in wh["links"])
        task = PushingTask(snake, obj, c, co.get("position"), 1 if side == "left" else -1, wheels,
                           wh.get("positions"), wh.get("mu", 0.1), wh.get("g", 9.81))
        key = "grid"
        start, stop, step = (float(gr.get(k, d)) for k, d in (("start", -135.0), ("stop", 135.0), ("step", 10.0)))
        if not step > 0 or stop < start:
            raise ProblemFileError(f"{where}: grid needs step > 0 and stop >= start, got {start}, {stop}, {step}")
        grid = np.arange(start, stop + 1e-9 * step, step)
        key = "example"
        example = np.asarray(data.get("example", {}).get("joints", [0.0] * (n - 1)), float)
        if example.shape != (n - 1,):
            raise ProblemFileError(f"{where}: example.joints needs {n - 1} values, got {example.tolist()}")
    except ProblemFileError:
        raise
    except (FrictionWrenchError, TypeError, ValueError) as exc:
        raise ProblemFileError(f"{where}: in [{key}]: {exc}") from None
    return Problem(str(data.get("name", path.stem)), str(data.get("description", "")), task, grid,
                   example, where)
