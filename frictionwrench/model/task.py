"""A pushing task: snake, object, the object contact, the passive wheels (or a ground) and friction.

docs/model.md section 2. Links are 0-based here (link 1 of the paper is 0). The object
contact lies at distance ``contact_position`` (m) from the tail end of
``contact_link``; its unit normal ``n = side * (z x u)``, with ``u`` the link's
direction, points from the snake into the object. Wheels sit on ``wheel_links`` at
``wheel_positions`` (m from each link's tail, default the COM) and resist lateral
motion with ``|lambda_k| <= m_k g mu`` (eq. 11).

Two options beyond the paper (defaults keep its model): ``welded_base`` fixes the
base link to the world (a fixed-base planar arm), and ``contact_type = "point"``
replaces the unilateral frictionless contact by a bilateral point contact whose two
force components along world x and y are free (an arm holding the object).

Several contacts, friction at them and obstacles (docs/model.md section 9): ``contacts``, a
tuple of :class:`~frictionwrench.model.contact.Contact`. Without it the task has the one
frictionless object contact of ``contact_link``, ``contact_position``, ``side``; with it those
three fields mirror the first contact (the reference of :meth:`PushingTask.com_polar` and of the
object's ``com_offset``).

Ground friction instead of wheels (docs/model.md section 10): ``ground``, a
:class:`~frictionwrench.model.ground.Ground` of anisotropic Coulomb friction or limit surfaces; the
task then has no wheels and ``mu`` scales the ground's coefficients.
"""

from dataclasses import dataclass, replace

import numpy as np

from .._checks import as_scalar, as_vector, link_index
from ..errors import InputError
from .body import RigidObject
from .contact import Contact
from .ground import Ground
from .snake import Snake

SCENARIOS = (1, 2, 3)
CONTACT_TYPES = ("normal", "point")


def check_scenario(scenario):
    """1: no friction, 2: bounded wheel friction, 3: ideal wheels."""
    if isinstance(scenario, bool) or scenario not in SCENARIOS:
        raise InputError(f"scenario must be one of {SCENARIOS} (1 no friction, 2 bounded wheels, "
                         f"3 ideal wheels), got {scenario!r}")
    return int(scenario)


@dataclass(frozen=True)
class PushingTask:
    """The physical set-up of docs/model.md sections 1-2.

    Parameters
    ----------
    snake : Snake
    obj : RigidObject
    contact_link : int
        0-based index of the link touching the object (the paper: 0, the tail).
    contact_position : float, optional
        m from that link's tail end; default its middle.
    side : {1, -1}
        1: the object is on the link's left (``n = z x u``), -1: on its right.
    wheel_links : sequence of int, optional
        0-based links with passive wheels; default every link but ``contact_link``.
    wheel_positions : sequence of float, optional
        m from each wheel link's tail; default the link COM.
    mu : float, optional
        Static friction coefficient of the wheels (scenario 2), >= 0; default 0.1. With a
        ``ground``: the scale of its coefficients (the largest ``mu_lat`` becomes ``mu``, every
        ratio kept); default the largest ``mu_lat`` as given.
    g : float
        Gravity (m/s^2), > 0.
    external_wrench : (float, float, float)
        ``f_obj`` on the object at its COM in {N} (N, N, N m); default zero.
    welded_base : bool
        False (the paper): a floating base. True: link 0 is welded to the world at the
        base pose of ``q``; only the joint angles move, and the default ``wheel_links``
        leave out link 0 (a wheel on a fixed link constrains nothing).
    contact_type : {"normal", "point"}
        ``"normal"`` (the paper): unilateral frictionless contact along ``n``, one row
        ``lambda_c >= 0``. ``"point"``: bilateral point contact, two free rows, the force
        components along world x and y applied to the object at the contact point.
    contacts : sequence of Contact, optional
        Several contacts, with friction (``mu > 0``) or with fixed obstacles (docs/model.md
        section 9); rows in this order, each its normal (and tangential) row. Default: the one
        frictionless object contact of ``contact_link``, ``contact_position``, ``side``, which
        are set from ``contacts[0]`` when ``contacts`` is given. The object's ``com_offset`` is
        taken in the frame of the first contact that touches the object.
    ground : Ground, optional
        Ground friction at the listed links instead of wheels (docs/model.md section 10); the
        task then has no ``wheel_links``.
    """

    snake: Snake
    obj: RigidObject
    contact_link: int = 0
    contact_position: float = None
    side: int = 1
    wheel_links: tuple = None
    wheel_positions: tuple = None
    mu: float = None
    g: float = 9.81
    external_wrench: tuple = (0.0, 0.0, 0.0)
    welded_base: bool = False
    contact_type: str = "normal"
    contacts: tuple = None
    ground: Ground = None

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731 (frozen dataclass)
        if not isinstance(self.snake, Snake):
            raise InputError(f"snake must be a Snake, got {type(self.snake).__name__}")
        if not isinstance(self.obj, RigidObject):
            raise InputError(f"obj must be a RigidObject, got {type(self.obj).__name__}")
        set_("contacts", self._resolve_contacts())
        first = self.contacts[0]
        set_("contact_link", first.link)
        set_("contact_position", first.position)
        set_("side", first.side)
        if not isinstance(self.welded_base, (bool, np.bool_)):
            raise InputError(f"welded_base must be True or False, got {self.welded_base!r}")
        set_("welded_base", bool(self.welded_base))
        if self.contact_type not in CONTACT_TYPES:
            raise InputError(f"contact_type must be one of {CONTACT_TYPES} (unilateral along the normal, "
                             f"bilateral point contact), got {self.contact_type!r}")
        if self.contact_type == "point" and (len(self.contacts) > 1 or self.contacts[0].mu > 0
                                             or self.contacts[0].touches != "object"):
            raise InputError("contact_type='point' needs the one frictionless object contact; got contacts="
                             f"{list(self.contacts)}")
        if self.ground is not None and not isinstance(self.ground, Ground):
            raise InputError(f"ground must be a Ground (or None: wheels), got {type(self.ground).__name__}")
        wheels = self._resolve_wheels()
        set_("wheel_links", wheels)
        set_("wheel_positions", self._resolve_wheel_positions(wheels))
        if self.mu is None:
            set_("mu", 0.1 if self.ground is None else self.ground.reference_mu())
        set_("mu", as_scalar("mu", self.mu, nonnegative=True))
        set_("g", as_scalar("g", self.g, positive=True))
        if self.ground is not None:
            self.ground_contacts()                  # its links and positions checked against the snake
        set_("external_wrench", tuple(as_vector("external_wrench", self.external_wrench, 3)))

    def _resolve_contacts(self):
        """The contacts: ``contacts`` checked, or the paper's one contact of ``contact_link``,
        ``contact_position`` (default: mid-link) and ``side``."""
        if self.contacts is not None:
            return self._check_contacts(self.contacts)
        c = link_index("contact_link", self.contact_link, self.snake.n_links)
        length = self.snake.lengths[c]
        pos = length / 2 if self.contact_position is None else as_scalar("contact_position", self.contact_position)
        if not 0 <= pos <= length:
            raise InputError(f"contact_position={pos} must lie on link {c} (0 <= position <= {length} m)")
        if self.side not in (1, -1) or isinstance(self.side, bool):
            raise InputError(f"side must be 1 (object on the link's left) or -1 (right), got {self.side!r}")
        return (Contact(c, pos, self.side),)

    def _resolve_wheels(self):
        """The wheel links (0-based): ``wheel_links`` checked, or every link without a contact (none
        with a ground)."""
        if self.ground is not None and self.wheel_links:
            raise InputError(f"a task with a ground ({self.ground.model!r}) has no wheels; got wheel_links="
                             f"{list(self.wheel_links)}")
        if self.wheel_links is None or self.ground is not None:
            wheels = self._default_wheels()
        else:
            wheels = tuple(link_index("wheel_links", k, self.snake.n_links) for k in self.wheel_links)
        carrying = sorted(self.contact_links)
        if len(set(wheels)) != len(wheels) or set(carrying) & set(wheels):
            raise InputError(f"wheel_links must be distinct links other than the contact link"
                             f"{'s' if len(carrying) > 1 else ''} {', '.join(map(str, carrying))}, got {list(wheels)}")
        if self.welded_base and 0 in wheels:
            raise InputError(f"wheel_links={list(wheels)}: link 0 is welded to the world (welded_base=True), "
                             "a wheel on it constrains nothing")
        return wheels

    def _resolve_wheel_positions(self, wheels):
        """The wheels' positions on their links (m): ``wheel_positions`` checked, or the defaults."""
        if self.wheel_positions is None:
            return self._default_positions(wheels)
        positions = tuple(as_vector("wheel_positions", self.wheel_positions, len(wheels)))
        for k, p in zip(wheels, positions):
            if not 0 <= p <= self.snake.lengths[k]:
                raise InputError(f"wheel_positions: {p} m is off link {k} (length {self.snake.lengths[k]} m)")
        return positions

    def _check_contacts(self, contacts):
        """``contacts`` as a non-empty tuple of Contact on the snake's links, positions resolved."""
        if isinstance(contacts, Contact) or not isinstance(contacts, (list, tuple)) or not contacts:
            raise InputError(f"contacts must be a non-empty list of Contact, got {contacts!r}")
        out = []
        for i, ct in enumerate(contacts):
            if not isinstance(ct, Contact):
                raise InputError(f"contacts[{i}] must be a Contact, got {type(ct).__name__}")
            k = link_index(f"contacts[{i}].link", ct.link, self.snake.n_links)
            length = self.snake.lengths[k]
            pos = length / 2 if ct.position is None else ct.position
            if not 0 <= pos <= length:
                raise InputError(f"contacts[{i}].position={pos} must lie on link {k} (0 <= position <= {length} m)")
            out.append(replace(ct, position=float(pos)))
        return tuple(out)

    @property
    def contact_links(self):
        """The links carrying a contact (a set of 0-based indices)."""
        return {ct.link for ct in self.contacts}

    @property
    def has_friction(self):
        """True where some contact has friction (``mu > 0``): cone rows (docs/model.md section 9)."""
        return any(ct.mu > 0 for ct in self.contacts)

    def with_mu_object(self, mu):
        """A copy with friction coefficient ``mu`` (>= 0) at every contact with the object
        (``frictionwrench solve --mu-object``); ``mu = 0`` gives the frictionless contacts."""
        mu = as_scalar("mu_object", mu, nonnegative=True)
        return self.with_(contacts=tuple(replace(ct, mu=mu) if ct.touches == "object" else ct
                                         for ct in self.contacts))

    def _default_wheels(self):
        """Every link carrying no contact (and not link 0 if it is welded); none with a ground."""
        if self.ground is not None:
            return ()
        return tuple(i for i in range(self.snake.n_links)
                     if i not in self.contact_links and not (self.welded_base and i == 0))

    def _default_positions(self, wheels):
        return tuple(float(self.snake.com[k]) for k in wheels)

    def with_(self, **changes):
        """A copy with some fields changed (validated again). ``contact_position``,
        ``wheel_links`` and ``wheel_positions`` equal to their defaults are derived again for
        the copy, so ``task.with_(snake=Snake.uniform(5, ...))`` has a wheel on every other
        link of the new snake (and equal tasks give equal copies); wheel links with explicit
        positions are kept."""
        derive = {}
        single = ("contact_link", "contact_position", "side")
        if "contacts" not in changes:
            if len(self.contacts) > 1 and any(k in changes for k in single):
                raise InputError(f"this task has {len(self.contacts)} contacts: change them with "
                                 f"with_(contacts=...), not {sorted(k for k in single if k in changes)}")
            first = self.contacts[0]
            if first.touches == "object" and first.mu == 0 and len(self.contacts) == 1:
                derive["contacts"] = None          # the paper's contact: derived from the single fields
            if self.contact_position == self.snake.lengths[self.contact_link] / 2:
                derive["contact_position"] = None
            if "contacts" not in derive:           # keep the contact's touches and mu, move it with the fields
                derive["contacts"] = tuple(self._mid(ct) for ct in self.contacts)
                if any(k in changes for k in single):
                    link = changes.get("contact_link", first.link)
                    pos = changes.get("contact_position", derive.get("contact_position", first.position))
                    side = changes.get("side", first.side)
                    derive["contacts"] = (replace(first, link=link, position=pos, side=side),)
        else:
            changes = dict(changes)
            changes["contacts"] = None if changes["contacts"] is None else tuple(changes["contacts"])
        if "ground" in changes and "mu" not in changes:
            derive["mu"] = None                    # the new ground's own coefficients (or the wheels' 0.1)
        # the wheels move only together with positions at their defaults (the link COMs):
        # explicit positions belong to the links they were given for
        if self.wheel_positions == self._default_positions(self.wheel_links) or "wheel_positions" in changes:
            derive["wheel_positions"] = None
            if self.wheel_links == self._default_wheels():
                derive["wheel_links"] = None
        return replace(self, **(derive | changes))

    def _mid(self, ct):
        """``ct`` with its position None (the middle, derived again) where it is at the middle."""
        return replace(ct, position=None) if ct.position == self.snake.lengths[ct.link] / 2 else ct

    def ground_contacts(self, mu=None):
        """The ground resolved on the snake (:class:`~frictionwrench.model.ground.GroundContacts`), its
        coefficients scaled to ``mu`` (default the task's); None for a task with wheels."""
        if self.ground is None:
            return None
        mu = self.mu if mu is None else as_scalar("mu", mu, nonnegative=True)
        return self.ground.resolve(self.snake, self.g, None if mu == self.ground.reference_mu() else mu)

    def friction_bounds(self, mu=None):
        """``b_k = m_k g mu`` for each wheel (N), eq. 11."""
        mu = self.mu if mu is None else as_scalar("mu", mu, nonnegative=True)
        return np.array([self.snake.masses[k] for k in self.wheel_links]) * self.g * mu

    def com_polar(self, q):
        """Polar coordinates ``(|COM|, angle COM)`` (m, rad in (-pi, pi]) of the snake's COM (Fig. 2).

        Relative to the contact point, in the contact frame: x along the contact link from
        its tail to its head, y along the contact normal ``n`` (towards the object). ``q``
        (n_s,) gives two floats, a batch (K, n_s) two arrays (K,) (docs/model.md section 5).
        """
        local = self.snake.com_in_link_frame(q, self.contact_link, self.contact_position)
        x, y = local[..., 0], self.side * local[..., 1] + 0.0     # + 0.0: no -0.0, the angle is in (-pi, pi]
        r, angle = np.hypot(x, y), np.arctan2(y, x)
        return (float(r), float(angle)) if local.ndim == 1 else (r, angle)
