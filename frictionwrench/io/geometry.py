"""The simulation's keys of a problem file (docs/simulation.md): ``[snake] radius``, ``[object] shape``,
``radius``, ``sides``, ``mu_ground`` and the ``[[obstacles]]`` tables, read as strictly as the rest
(:mod:`.problem`: unknown keys refused, numbers in :data:`.schema.LIMITS`, errors naming the file
and the key)."""

from ..model.shapes import Box, Disk, Geometry, HalfPlane, Segment
from .schema import LIMITS

SHAPES = ("disk", "box")
OBSTACLE_TYPES = ("half-plane", "segment")


def read_geometry(r, array_of_tables):
    """The :class:`Geometry` of the file read by ``r`` (the problem reader), its ``[[obstacles]]``
    listed by ``array_of_tables`` (:func:`.problem.array_of_tables`)."""
    shape_name = r.string("object.shape", "disk", SHAPES)
    if shape_name == "disk":
        if r.get("object.sides") is not None:
            r.fail("object.sides", 'belongs to shape = "box"; a disk has a radius')
        radius = r.get("object.radius")
        shape = Disk(None if radius is None else r.number("object.radius", radius))
    else:
        if r.get("object.radius") is not None:
            r.fail("object.radius", 'belongs to shape = "disk"; a box has sides')
        if r.get("object.sides") is None:
            r.fail("object.sides", 'is required with shape = "box" ([along the link, along the normal], m)')
        shape = Box(tuple(r.numbers("object.sides", 2, scalar=False)))
    link_radius = 0.0 if r.get("snake.radius") is None else r.number("snake.radius", r.get("snake.radius"))
    mu_ground = r.number("object.mu_ground", r.get("object.mu_ground", 0.0))
    obstacles = () if r.get("obstacles") is None else _obstacles(r, array_of_tables(r, "obstacles"))
    return Geometry(shape, link_radius, obstacles, mu_ground)


def _obstacles(r, tables):
    out = []
    for label, table in tables:
        kind = table["type"]
        if kind not in OBSTACLE_TYPES:
            r.fail(f"{label}.type", f"must be one of {OBSTACLE_TYPES}, got {kind!r}")
        need = ("point", "normal") if kind == "half-plane" else ("a", "b")
        wrong = sorted(set(table) & ({"point", "normal", "a", "b", "radius"} - set(need) - {"radius"}))
        if kind == "half-plane" and "radius" in table:
            wrong.append("radius")
        if wrong:
            r.fail(f"{label}", f"type = {kind!r} takes {list(need)}{'' if kind == 'half-plane' else ' and radius'}, "
                               f"not {wrong}")
        missing = [k for k in need if k not in table]
        if missing:
            r.fail(f"{label}", f"type = {kind!r} needs {missing}")
        values = {k: _vector(r, label, k, table[k]) for k in need}
        mu = _scalar(r, label, "mu", table.get("mu", 0.0))
        e = _scalar(r, label, "restitution", table.get("restitution", 0.0))
        if kind == "half-plane":
            if values["normal"][0] == 0 and values["normal"][1] == 0:
                r.fail(f"{label}.normal", "must be a non-zero vector")
            out.append(HalfPlane(values["point"], values["normal"], mu=mu, restitution=e))
        else:
            radius = _scalar(r, label, "radius", table.get("radius", 0.0))
            if values["a"] == values["b"] and radius <= 0:
                r.fail(f"{label}.radius", "must be > 0 for a segment with a == b (a post)")
            out.append(Segment(values["a"], values["b"], radius, mu=mu, restitution=e))
    return tuple(out)


def _scalar(r, label, key, value):
    lo, hi, unit = LIMITS[f"obstacles.{key}"]
    return r.number(f"{label}.{key}", value, lo, hi, unit)


def _vector(r, label, key, value):
    if not isinstance(value, list) or len(value) != 2:
        r.fail(f"{label}.{key}", f"must be a list of 2 numbers [x, y], got {value!r}")
    return tuple(_scalar(r, label, key, v) for v in value)
