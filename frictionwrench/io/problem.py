"""Problem files (TOML): a pushing task, its joint grid and an example configuration.

Format (see ``problems/reyes2017.toml``; UTF-8 text; units m, kg, kg m^2, m/s^2, deg;
links 1..n_links from the tail, as in the paper)::

    name, description                 strings
    [snake]   n_links (integer 2..1000), length, mass, inertia (one value or a list per link),
              com (m from each link's tail, optional), base_point (m from link 1's tail, optional),
              radius (m, optional: the links as capsules in a simulation, default 0);
              or urdf (a URDF file's path, relative to this file: frictionwrench.io.urdf), head_length
              (m, for a URDF without a tip link, optional), base_point and radius
    [object]  kappa (mass = kappa * m_1) or mass (kg); inertia (kg m^2);
              com_offset = [along the link, along the normal] (m, optional); for a simulation
              (docs/simulation.md): shape ("disk" with radius, or "box" with sides = [along the
              link, along the normal], m), mu_ground (>= 0, the object's friction on the ground)
    [contact] link (1..n_links), position (m from the link's tail, optional),
              side ("left" or "right")
    [[contacts]] instead of [contact]: an array of tables, one per contact (docs/model.md
              section 9), each link (1..n_links), position (m, optional), side ("left" or
              "right"), touches ("object" or "obstacle", default "object"), mu (>= 0, default 0);
              errors name the table as contacts[1], contacts[2], ... (counted from 1)
    [wheels]  links (list, optional: default every link but the contact link(s)),
              positions (m, optional), mu (>= 0), g (m/s^2, optional)
    [ground]  instead of [wheels] (docs/model.md section 10): model ("wheels", the default: the
              [wheels] table; "coulomb" or "limit-surface"), mu_long, mu_lat (>= 0, one value or
              one per ground link), links (list, optional: default every link, the contact links
              included), positions (m, "coulomb" only, optional: default each link's COM), g
              (m/s^2, optional)
    [grid]    start, stop, step (deg): the joint values of each joint
    [[obstacles]] fixed bodies of a simulation (docs/simulation.md): type ("half-plane" with
              point and normal = [x, y], the normal out of the obstacle; or "segment" with a, b =
              [x, y] and radius, m), mu (>= 0), restitution (0..1); counted from 1
    [example] joints (deg, n_links - 1 values)

Reading is strict: unknown keys are errors (a typo is never silently ignored); numbers
must be TOML numbers (``true`` or ``"10"`` are errors, not 1 or 10), integers where a
count or a link is meant; every number must lie in its physical range (:data:`LIMITS`,
positions on their link). Errors name the file and the key. The grid is built only when
it is used (:attr:`Problem.grid_deg`), and at most :data:`~frictionwrench.io.grid.MAX_CONFIGURATIONS`
configurations are allowed.
"""

import math

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path

import numpy as np

from ..errors import FrictionWrenchError, FrictionWrenchWarning, ProblemFileError
from ..model import PushingTask, RigidObject, Snake
from ..model.contact import TOUCHES, Contact
from ..model.shapes import Geometry
from .geometry import read_geometry
from .grid import GRID_DEFAULT, grid_configurations, grid_values
from .ground import read_ground
from .schema import KEYS, LIMITS, REQUIRED

#: largest problem file read (bytes): problem files are a few kB
MAX_FILE_BYTES = 1 << 20



@dataclass(frozen=True)
class Problem:
    """A loaded problem: ``task``, the per-joint grid ``grid_range = (start, stop, step)``
    (deg, built on use as :attr:`grid_deg`) and an example configuration (deg)."""

    name: str
    description: str
    task: PushingTask
    grid_range: tuple
    example_deg: np.ndarray
    source: str
    geometry: Geometry = field(default_factory=Geometry)

    @property
    def grid_deg(self):
        """The values of each joint of the grid (deg): ``start, start + step, .. <= stop``."""
        return grid_values(*self.grid_range, name=f"{self.source}: [grid]")

    def with_task(self, task):
        """The same problem with another task (for example another ``mu``)."""
        return replace(self, task=task)

    def grid(self, values_deg=None):
        """All configurations of the grid (or of ``values_deg`` for every joint), joint angles
        in deg, shape (n_conf, n_a), the first joint varying slowest."""
        return grid_configurations(self.grid_deg if values_deg is None else values_deg, self.task.snake.n_joints)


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
    if not isinstance(problem, (str, Path)) or str(problem).strip() == "":
        raise ProblemFileError(f"problem must be a problem name or a path to a .toml file, got {problem!r}")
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


def read_toml(path):
    """The tables of the TOML file ``path``; unreadable, non-UTF-8 or invalid files raise
    :class:`ProblemFileError` naming the file."""
    where = str(path)
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise ProblemFileError(f"{where}: {size} bytes is too large for a problem file "
                                   f"(at most {MAX_FILE_BYTES} bytes)")
        raw = path.read_bytes()
    except OSError as exc:
        raise ProblemFileError(f"{where}: cannot read the problem file: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ProblemFileError(f"{where}: not UTF-8 text (byte {raw[exc.start]:#04x} at offset {exc.start}); "
                               "a problem file is a TOML text file in UTF-8") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ProblemFileError(f"{where}: not valid TOML: {exc}") from None


def _check_keys(table, section, where, label=None):
    label = label or section or "top level"
    if not isinstance(table, dict):
        raise ProblemFileError(f"{where}: [{label}] must be a table")
    unknown = set(table) - KEYS[section]
    if unknown:
        raise ProblemFileError(f"{where}: unknown key(s) {sorted(unknown)} in "
                               f"[{label}]; allowed: {sorted(KEYS[section])}")
    missing = REQUIRED.get(section, set()) - set(table)
    if missing:
        raise ProblemFileError(f"{where}: missing key(s) {sorted(missing)} in [{label}]")


class _Reader:
    """Typed, range-checked values of one problem file; errors name the file and the key."""

    def __init__(self, data, where):
        self.data, self.where = data, where

    def fail(self, key, message):
        raise ProblemFileError(f"{self.where}: {key} {message}")

    def get(self, key, default=None):
        section, _, name = key.rpartition(".")
        return self.data.get(section, {}).get(name, default) if section else self.data.get(name, default)

    def integer(self, key, lo, hi=None):
        value = self.get(key)
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, f"must be an integer, got {value!r}")
        if value < lo or (hi is not None and value > hi):
            self.fail(key, f"= {value} is out of range: allowed {lo}.." + (f"{hi}" if hi is not None else ""))
        return value

    def number(self, key, value, lo=None, hi=None, unit=None):
        """One value of ``key``: a finite TOML number in ``[lo, hi]`` (default :data:`LIMITS`)."""
        limits = LIMITS.get(key, (-math.inf, math.inf, ""))
        lo, hi = (limits[0] if lo is None else lo), (limits[1] if hi is None else hi)
        unit = limits[2] if unit is None else unit
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, f"must be a number{f' ({unit})' if unit else ''}, got {value!r} "
                           f"({type(value).__name__})")
        if not math.isfinite(value):
            self.fail(key, f"must be finite, got {value!r}")
        if not lo <= value <= hi:
            self.fail(key, f"= {value!r} is out of range: allowed {lo:g} .. {hi:g}{f' {unit}' if unit else ''}")
        return float(value)

    def numbers(self, key, n, *, scalar=True, **limits):
        """``n`` values of ``key``: one number (with ``scalar``: the same for all) or a list of ``n``."""
        value = self.get(key)
        if isinstance(value, list):
            if len(value) != n:
                self.fail(key, f"needs {'one value or ' if scalar else ''}{n} values, got {len(value)}: {value!r}")
            return np.array([self.number(key, v, **limits) for v in value])
        if not scalar:
            self.fail(key, f"must be a list of {n} numbers, got {value!r}")
        return np.full(n, self.number(key, value, **limits))

    def link(self, key, value, n):
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= n:
            self.fail(key, f"= {value!r} is not a link; allowed 1..{n}")
        return value - 1

    def string(self, key, default, choices=None):
        value = self.get(key, default)
        if not isinstance(value, str) or (choices is not None and value not in choices):
            self.fail(key, f"must be {' or '.join(repr(c) for c in choices) if choices else 'a string'}, "
                           f"got {value!r}")
        return value


def _snake(r):
    if r.get("snake.urdf") is not None:
        from .urdf import problem_snake

        head, base = r.get("snake.head_length"), r.get("snake.base_point")
        snake = problem_snake(r.where, r.string("snake.urdf", None),
                              None if head is None else r.number("snake.head_length", head, 1e-6, 1e3, "m"))
        return snake if base is None else replace(
            snake, base_point=r.number("snake.base_point", base, 0.0, snake.lengths[0], "m"))
    n = r.integer("snake.n_links", 2, 1000)
    lengths = r.numbers("snake.length", n)
    com = None
    if r.get("snake.com") is not None:
        com = r.numbers("snake.com", n, lo=0.0, hi=math.inf, unit="m")
        for i, (c, length) in enumerate(zip(com, lengths)):
            if c > length:
                r.fail("snake.com", f"= {c:g} m is off link {i + 1} (length {length:g} m)")
    base = 0.0
    if r.get("snake.base_point") is not None:
        base = r.number("snake.base_point", r.get("snake.base_point"), 0.0, lengths[0], "m")
    return Snake(lengths, r.numbers("snake.mass", n), r.numbers("snake.inertia", n), com=com, base_point=base)


def _object(r, snake):
    has_kappa, has_mass = r.get("object.kappa") is not None, r.get("object.mass") is not None
    if has_kappa == has_mass:
        raise ProblemFileError(f"{r.where}: [object] needs exactly one of 'kappa' or 'mass'")
    if has_kappa:
        mass = r.number("object.kappa", r.get("object.kappa")) * snake.masses[0]
    else:
        mass = r.number("object.mass", r.get("object.mass"))
    offset = (0.0, 0.1) if r.get("object.com_offset") is None else r.numbers("object.com_offset", 2, scalar=False)
    return RigidObject(mass, r.number("object.inertia", r.get("object.inertia")), tuple(offset))


def array_of_tables(r, section):
    """``[(label, table), ...]`` of the ``[[section]]`` tables of the file read by ``r``, each checked
    against :data:`KEYS` (labels ``section[1]``, ``section[2]``, ...)."""
    tables = r.get(section)
    if not isinstance(tables, list) or not tables:
        r.fail(section, f"must be a non-empty array of tables ([[{section}]]), got {tables!r}")
    out = []
    for i, table in enumerate(tables):
        label = f"{section}[{i + 1}]"
        _check_keys(table, section, r.where, label)
        out.append((label, table))
    return out


def _contacts(r, snake):
    """The ``[[contacts]]`` tables as Contact objects (docs/model.md section 9)."""
    out = []
    for label, table in array_of_tables(r, "contacts"):
        sub = _Reader({label: table}, r.where)
        link = sub.link(f"{label}.link", table["link"], snake.n_links)
        position = None
        if table.get("position") is not None:
            position = sub.number(f"{label}.position", table["position"], 0.0, snake.lengths[link],
                                  f"m, on link {link + 1}")
        side = sub.string(f"{label}.side", "left", ("left", "right"))
        touches = sub.string(f"{label}.touches", "object", TOUCHES)
        lo, hi, _ = LIMITS["contacts.mu"]
        mu = sub.number(f"{label}.mu", table.get("mu", 0.0), lo, hi, "")
        out.append(Contact(link, position, 1 if side == "left" else -1, touches, mu))
    return tuple(out)


def _task(r, snake, obj):
    n = snake.n_links
    if (r.get("contact") is None) == (r.get("contacts") is None):
        raise ProblemFileError(f"{r.where}: needs exactly one of [contact] (the paper's one frictionless contact) "
                               "or [[contacts]] (several contacts, friction, obstacles)")
    contacts = None
    if r.get("contacts") is not None:
        contacts = _contacts(r, snake)
        c, position, side = contacts[0].link, contacts[0].position, "left" if contacts[0].side == 1 else "right"
        carrying = sorted({ct.link for ct in contacts})
    else:
        c = r.link("contact.link", r.get("contact.link"), n)
        position = None
        if r.get("contact.position") is not None:
            position = r.number("contact.position", r.get("contact.position"), 0.0, snake.lengths[c],
                                f"m, on link {c + 1}")
        side = r.string("contact.side", "left", ("left", "right"))
        carrying = [c]
    wheels = None
    if r.get("wheels.links") is not None:
        links = r.get("wheels.links")
        if not isinstance(links, list):
            r.fail("wheels.links", f"must be a list of link numbers 1..{n}, got {links!r}")
        wheels = tuple(r.link("wheels.links", k, n) for k in links)
        if len(set(wheels)) != len(wheels) or set(carrying) & set(wheels):
            r.fail("wheels.links", f"= {links!r}: the links must be distinct and not the contact link"
                                   f"{'s' if len(carrying) > 1 else ''} {', '.join(str(k + 1) for k in carrying)}")
    positions = None
    if r.get("wheels.positions") is not None:
        on = wheels if wheels is not None else tuple(k for k in range(n) if k not in carrying)
        positions = r.numbers("wheels.positions", len(on), scalar=False, lo=0.0, hi=math.inf, unit="m")
        for k, p in zip(on, positions):
            if p > snake.lengths[k]:
                r.fail("wheels.positions", f"= {p:g} m is off link {k + 1} (length {snake.lengths[k]:g} m)")
        positions = tuple(positions)
    ground, ground_g = read_ground(r, snake)
    if ground is not None:
        return PushingTask(snake, obj, c, position, 1 if side == "left" else -1, g=ground_g, contacts=contacts,
                           ground=ground)
    mu = r.number("wheels.mu", r.get("wheels.mu", 0.1))
    g = r.number("wheels.g", r.get("wheels.g", 9.81))
    if wheels == ():
        import warnings

        warnings.warn(FrictionWrenchWarning(f"{r.where}: [wheels] links = [] gives the snake no wheels: scenario 2 "
                                            f"then equals scenario 1 and mu = {mu:g} has no effect"), stacklevel=2)
    return PushingTask(snake, obj, c, position, 1 if side == "left" else -1, wheels, positions, mu, g,
                       contacts=contacts)


def load_problem(problem):
    """Load a problem by name or path; errors name the file and the key (see the module docstring)."""
    path = resolve(problem)
    where = str(path)
    data = read_toml(path)
    _check_keys(data, "", where)
    for section in KEYS:
        if section and section not in ("contacts", "obstacles", "snake:urdf") and section in data:
            urdf = section == "snake" and isinstance(data[section], dict) and "urdf" in data[section]
            _check_keys(data[section], "snake:urdf" if urdf else section, where, section)
    r = _Reader(data, where)
    section = "snake"
    try:
        snake = _snake(r)
        section = "object"
        obj = _object(r, snake)
        section = "contact"
        task = _task(r, snake, obj)
        section = "grid"
        start, stop, step = (r.number(f"grid.{k}", r.get(f"grid.{k}", d))
                             for k, d in zip(("start", "stop", "step"), GRID_DEFAULT))
        if not step > 0 or stop < start:
            raise ProblemFileError(f"{where}: [grid] needs step > 0 and stop >= start, got start = {start:g}, "
                                   f"stop = {stop:g}, step = {step:g} (deg)")
        section = "object"
        geometry = read_geometry(r, array_of_tables)
        section = "example"
        n_a = snake.n_joints
        example = (np.zeros(n_a) if r.get("example.joints") is None
                   else r.numbers("example.joints", n_a, scalar=False))
        name = r.string("name", path.stem)
        description = r.string("description", "")
    except ProblemFileError:
        raise
    except (FrictionWrenchError, TypeError, ValueError) as exc:   # a check of the model the reader lacks
        raise ProblemFileError(f"{where}: in [{section}]: {exc}") from None
    return Problem(name, description, task, (start, stop, step), example, where, geometry)
