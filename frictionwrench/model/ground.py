"""Ground friction beyond the paper's wheels: anisotropic Coulomb friction and limit surfaces.

docs/model.md section 10 (MODEL.md "Ground friction"). Each listed link touches the ground with
the normal force ``N_k = m_k g`` (its weight). ``lambda_k``, the ground's force (and moment) on
the link, has the rows ``f_t`` along the link's axis ``u_k`` (tail to head), ``f_n`` along its
normal ``perp(u_k)`` and, for a limit surface, the moment ``m`` about the link's COM (N, N, N m):

* ``"coulomb"``: a point contact at ``positions`` (m from the link's tail, default its COM);
  ``(f_t / mu_long)^2 + (f_n / mu_lat)^2 <= N_k^2``. ``mu_long = 0`` is the paper's wheel.
* ``"limit-surface"``: the whole link on the ground with uniform pressure, about its COM;
  ``(f_t / (mu_long N_k))^2 + (f_n / (mu_lat N_k))^2 + (m / m_max,k)^2 <= 1``,
  ``m_max,k = mu_lat N_k L_k / 4``.

Each set is an ellipse or ellipsoid with the semi-axes of :meth:`GroundContacts.semi_axes`. The
task's ``mu`` scales every coefficient (``mu_lat`` of the link with the largest one becomes ``mu``,
every ratio kept), as it sets ``mu_s`` for wheels.
"""

from dataclasses import dataclass

import numpy as np

from .._checks import as_vector, link_index
from ..errors import InputError

#: ground models: the paper's wheels (the default) and the two of this module
GROUND_MODELS = ("wheels", "coulomb", "limit-surface")

#: rows of one ground contact per model
ROWS = {"coulomb": ("t", "n"), "limit-surface": ("t", "n", "m")}


@dataclass(frozen=True)
class Ground:
    """A ground of coulomb or limit-surface friction (see the module docstring).

    Parameters
    ----------
    model : {"coulomb", "limit-surface"}
    mu_long, mu_lat : float or sequence of float
        Friction coefficients along and across each listed link (>= 0): one value for every
        link, or one per link of ``links``.
    links : sequence of int, optional
        0-based links touching the ground; default every link (the contact links included).
    positions : sequence of float, optional
        ``"coulomb"`` only: m from each link's tail of its contact point; default the link's COM.
    """

    model: str
    mu_long: object
    mu_lat: object
    links: tuple = None
    positions: tuple = None

    def __post_init__(self):
        if self.model not in ROWS:
            raise InputError(f"Ground model must be one of {list(ROWS)} (the wheels are the task's default), "
                             f"got {self.model!r}")
        for name in ("mu_long", "mu_lat"):
            v = as_vector(f"Ground {name}", getattr(self, name), nonnegative=True)
            object.__setattr__(self, name, float(v[0]) if v.size == 1 else tuple(map(float, v)))
        if self.links is not None:
            if isinstance(self.links, (str, bytes)) or not hasattr(self.links, "__len__") or not len(self.links):
                raise InputError(f"Ground links must be a non-empty list of 0-based link indices, got {self.links!r}")
            object.__setattr__(self, "links", tuple(self.links))
        if self.positions is not None:
            if self.model != "coulomb":
                raise InputError("Ground positions are for the 'coulomb' model only: a limit surface lies along "
                                 "the whole link, about its COM")
            object.__setattr__(self, "positions", tuple(as_vector("Ground positions", self.positions,
                                                                   nonnegative=True)))

    @property
    def n_rows(self):
        """Rows per ground contact: 2 (coulomb: ``f_t, f_n``) or 3 (limit surface: ``f_t, f_n, m``)."""
        return len(ROWS[self.model])

    def resolve(self, snake, g, mu=None):
        """The :class:`GroundContacts` of this ground on ``snake`` under gravity ``g`` (m/s^2), the
        coefficients scaled so that the largest ``mu_lat`` is ``mu`` (None: as given)."""
        n = snake.n_links
        links = tuple(range(n)) if self.links is None else tuple(
            link_index("Ground links", k, n) for k in self.links)
        if len(set(links)) != len(links):
            raise InputError(f"Ground links must be distinct, got {list(links)}")
        coef = {}
        for name in ("mu_long", "mu_lat"):
            v = np.atleast_1d(np.asarray(getattr(self, name), dtype=float))
            if v.size not in (1, len(links)):
                raise InputError(f"Ground {name} must have 1 value or {len(links)} (one per ground link), "
                                 f"got {v.size}")
            coef[name] = np.broadcast_to(v, (len(links),)).copy()
        if self.positions is None:
            positions = snake.com[list(links)].astype(float)
        else:
            positions = np.asarray(self.positions, dtype=float)
            if positions.size != len(links):
                raise InputError(f"Ground positions must have {len(links)} values (one per ground link), "
                                 f"got {positions.size}")
            for k, p in zip(links, positions):
                if not 0 <= p <= snake.lengths[k]:
                    raise InputError(f"Ground positions: {p} m is off link {k + 1} (length {snake.lengths[k]} m)")
        reference = float(coef["mu_lat"].max())
        if mu is not None:
            if reference == 0:
                raise InputError("a ground with mu_lat = 0 on every link cannot be scaled to mu: give mu_lat > 0")
            for name in coef:
                coef[name] = coef[name] * (float(mu) / reference)
        normal = snake.masses[list(links)] * float(g)
        return GroundContacts(self.model, links, positions, normal, coef["mu_long"], coef["mu_lat"],
                              snake.lengths[list(links)].astype(float))

    def reference_mu(self):
        """The largest ``mu_lat``: the task's ``mu`` of this ground as given."""
        return float(np.max(self.mu_lat))


@dataclass(frozen=True)
class GroundContacts:
    """A ground resolved on a snake: per ground contact (in link order of ``links``, 0-based) its
    ``positions`` (m), ``normal`` force ``N_k`` (N), coefficients and link ``lengths`` (m)."""

    model: str
    links: tuple
    positions: np.ndarray
    normal: np.ndarray
    mu_long: np.ndarray
    mu_lat: np.ndarray
    lengths: np.ndarray

    @property
    def n_rows(self):
        return len(ROWS[self.model])

    def semi_axes(self):
        """(n_ground, rows): the semi-axes of each contact's limit set (N, N[, N m]): ``mu_long N_k``,
        ``mu_lat N_k`` and, for a limit surface, ``m_max,k = mu_lat N_k L_k / 4``."""
        axes = [self.mu_long * self.normal, self.mu_lat * self.normal]
        if self.model == "limit-surface":
            axes.append(self.mu_lat * self.normal * self.lengths / 4)
        return np.stack(axes, axis=1)


def ground_json(task):
    """The ground's friction of a task as the JSON outputs record it: ``{"model", "mu_long", "mu_lat",
    "links"}`` (links 1-based, the coefficients scaled by ``task.mu``) of a coulomb or limit-surface
    ground; None for wheels."""
    if task.ground is None:
        return None
    g = task.ground_contacts()
    return {"model": task.ground.model, "mu_long": g.mu_long.tolist(), "mu_lat": g.mu_lat.tolist(),
            "links": [k + 1 for k in g.links]}
