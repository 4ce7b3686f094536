"""The keys of a problem file's tables and the physical ranges of its numbers (the format is
described in :mod:`frictionwrench.io.problem`)."""

#: the keys each table may hold ("" the top level; "snake:urdf" a [snake] table with urdf)
KEYS = {
    "": {"name", "description", "snake", "object", "contact", "contacts", "wheels", "ground", "grid", "example",
         "obstacles"},
    "snake": {"n_links", "length", "mass", "inertia", "com", "base_point", "radius"},
    "snake:urdf": {"urdf", "head_length", "base_point", "radius"},     # [snake] with urdf: the links from the URDF
    "object": {"kappa", "mass", "inertia", "com_offset", "shape", "radius", "sides", "mu_ground"},
    "contact": {"link", "position", "side"},
    "contacts": {"link", "position", "side", "touches", "mu"},
    "wheels": {"links", "positions", "mu", "g"},
    "ground": {"model", "mu_long", "mu_lat", "links", "positions", "g"},
    "grid": {"start", "stop", "step"},
    "example": {"joints"},
    "obstacles": {"type", "point", "normal", "a", "b", "radius", "mu", "restitution"},
}
REQUIRED = {"": {"snake", "object"}, "snake": {"n_links", "length", "mass", "inertia"}, "snake:urdf": {"urdf"},
            "object": {"inertia"}, "contact": {"link"}, "contacts": {"link"}, "obstacles": {"type"}}

#: physical ranges (lowest, highest, unit) of a problem file's numbers; positions (com,
#: base_point, contact.position, wheels.positions) must lie on their link (0 .. its length)
LIMITS = {
    "snake.length": (1e-6, 1e3, "m"),
    "snake.mass": (1e-6, 1e6, "kg"),
    "snake.inertia": (1e-12, 1e6, "kg m^2"),
    "object.kappa": (1e-6, 1e9, ""),
    "object.mass": (1e-6, 1e9, "kg"),
    "object.inertia": (1e-12, 1e9, "kg m^2"),
    "object.com_offset": (-1e3, 1e3, "m"),
    "wheels.mu": (0.0, 1e6, ""),
    "contacts.mu": (0.0, 1e6, ""),
    "wheels.g": (1e-3, 1e3, "m/s^2"),
    "ground.mu_long": (0.0, 1e6, ""),
    "ground.mu_lat": (0.0, 1e6, ""),
    "ground.g": (1e-3, 1e3, "m/s^2"),
    "grid.start": (-360.0, 360.0, "deg"),
    "grid.stop": (-360.0, 360.0, "deg"),
    "grid.step": (0.0, 720.0, "deg"),
    "example.joints": (-360.0, 360.0, "deg"),
    "snake.radius": (0.0, 1e3, "m"),
    "object.radius": (1e-6, 1e3, "m"),
    "object.sides": (1e-6, 1e3, "m"),
    "object.mu_ground": (0.0, 1e6, ""),
    "obstacles.point": (-1e6, 1e6, "m"),
    "obstacles.normal": (-1e6, 1e6, ""),
    "obstacles.a": (-1e6, 1e6, "m"),
    "obstacles.b": (-1e6, 1e6, "m"),
    "obstacles.radius": (0.0, 1e3, "m"),
    "obstacles.mu": (0.0, 1e6, ""),
    "obstacles.restitution": (0.0, 1.0, ""),
}
