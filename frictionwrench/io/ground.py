"""The ``[ground]`` table of a problem file (docs/model.md section 10; the format in
:mod:`frictionwrench.io.problem`): wheels (the default), or coulomb or limit-surface friction
at the listed links."""

import math

from ..model.ground import GROUND_MODELS, Ground


def read_ground(r, snake):
    """``(ground, g)``: the :class:`~frictionwrench.model.ground.Ground` of the file read by ``r``
    (None for wheels) and its gravity (None: the ``[wheels]`` table's)."""
    if r.get("ground") is None:
        return None, None
    model = r.string("ground.model", "wheels", GROUND_MODELS)
    given = sorted(set(r.get("ground")) - {"model"})
    if model == "wheels":
        if given:
            r.fail(f"ground.{given[0]}", "belongs to the [wheels] table with model = 'wheels' (mu, g, links, "
                                         "positions there)")
        return None, None
    if r.get("wheels") is not None:
        r.fail("wheels", f"a ground of model {model!r} replaces the wheels: remove the [wheels] table")
    n = snake.n_links
    links = None
    if r.get("ground.links") is not None:
        value = r.get("ground.links")
        if not isinstance(value, list) or not value:
            r.fail("ground.links", f"must be a non-empty list of link numbers 1..{n}, got {value!r}")
        links = tuple(r.link("ground.links", k, n) for k in value)
        if len(set(links)) != len(links):
            r.fail("ground.links", f"= {value!r}: the links must be distinct")
    on = links if links is not None else tuple(range(n))
    coefficients = {}
    for name in ("mu_long", "mu_lat"):
        if r.get(f"ground.{name}") is None:
            r.fail(f"ground.{name}", f"is required for model {model!r} (>= 0, one value or one per ground link)")
        coefficients[name] = tuple(r.numbers(f"ground.{name}", len(on)))
    positions = None
    if r.get("ground.positions") is not None:
        if model != "coulomb":
            r.fail("ground.positions", "is for model 'coulomb' only: a limit surface lies along the whole link")
        positions = r.numbers("ground.positions", len(on), scalar=False, lo=0.0, hi=math.inf, unit="m")
        for k, p in zip(on, positions):
            if p > snake.lengths[k]:
                r.fail("ground.positions", f"= {p:g} m is off link {k + 1} (length {snake.lengths[k]:g} m)")
        positions = tuple(positions)
    g = r.number("ground.g", r.get("ground.g", 9.81))
    return Ground(model, coefficients["mu_long"], coefficients["mu_lat"], links, positions), g
