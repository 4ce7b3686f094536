"""The rows of the contact system (docs/model.md sections 2, 9 and 10): the object contacts, the
wheels' no-slip rows and the ground contacts, as Jacobians ``J_s`` (K, rows, n_s), object maps ``G``
(K, 3, rows) and bounds; :class:`.system.ContactSystem` assembles the system from them."""

import numpy as np

from ..model.snake import perp


def all_rows(task, scenario, mu, Q, u, Jp, wheels, ground):
    """``(J_s, G, lo, hi, semi_axes)`` of the system of ``task`` in ``scenario`` at configurations ``Q``
    (K, n_s), from the links' axes ``u`` and the point Jacobians ``Jp`` of the contacts, then of the
    ``wheels`` (links) or the ``ground`` contacts (:class:`~frictionwrench.model.ground.GroundContacts`):
    the object rows (:func:`_contact_block`), then the wheel rows (no lateral slip ``t_k . v_k = 0``,
    eq. 10; ``|lambda_k| <= b_k``, eq. 11, in scenario 2, free in 3) or the ground rows (ellipse or
    ellipsoid blocks of ``semi_axes`` in scenario 2; free in 3, where ``semi_axes`` is empty)."""
    K, m = Q.shape[0], len(task.contacts)
    J_c, G_c, lo, hi = _contact_block(task, Q, u, Jp[:, :m])
    axes = np.zeros(0)
    if wheels:
        t_w = perp(u[:, wheels])[..., None]                            # (K, n_w, 2, 1)
        J_w = t_w[:, :, 0] * Jp[:, m:, 0] + t_w[:, :, 1] * Jp[:, m:, 1]
        J_s = np.concatenate([J_c, J_w], axis=1)
        G = np.concatenate([G_c, np.zeros((K, 3, len(wheels)))], axis=2)
        b = task.friction_bounds(mu) if scenario == 2 else np.full(len(wheels), np.inf)
        lo, hi = lo + list(-b), hi + list(b)
    elif ground:
        J_g = _ground_rows(task.snake, u, Jp[:, m:], ground)
        J_s = np.concatenate([J_c, J_g], axis=1)
        G = np.concatenate([G_c, np.zeros((K, 3, J_g.shape[1]))], axis=2)
        axes = ground.semi_axes().ravel()
        free = np.where(axes > 0, np.inf, 0.0) if scenario == 3 else np.full(axes.size, np.inf)
        lo, hi = lo + list(-free), hi + list(free)
        if scenario == 3:
            axes = np.zeros(0)
    else:
        J_s, G = J_c, G_c
    return J_s, G, lo, hi, axes


def _contact_block(task, Q, u, Jp):
    """The contacts' rows: ``J_c`` (K, rows, n_s), ``G_c`` (K, 3, rows) and their bounds (lists): the
    paper's unilateral normal (eqs. 7-9), a bilateral point contact's world x and y, or several
    contacts with friction and obstacles (:func:`_contact_rows`, docs/model.md section 9)."""
    K = Q.shape[0]
    t_vec = u[:, task.contact_link]
    n_vec = task.side * perp(t_vec)
    off = task.obj.com_offset
    r = -(off[0] * t_vec + off[1] * n_vec)                              # contact point - object COM
    if general_contacts(task):
        return _contact_rows(task, Q, u, Jp)
    if task.contact_type == "point":        # bilateral: world x and y components, both free
        G_c = np.zeros((K, 3, 2))
        G_c[:, 0, 0] = G_c[:, 1, 1] = 1.0
        G_c[:, 2, 0], G_c[:, 2, 1] = -r[:, 1], r[:, 0]
        return Jp[:, 0], G_c, [-np.inf, -np.inf], [np.inf, np.inf]
    J_c = (n_vec[:, :1] * Jp[:, 0, 0] + n_vec[:, 1:] * Jp[:, 0, 1])[:, None]    # n . (v_obj,p - v_link,p) >= 0
    G_c = np.stack([n_vec[:, 0], n_vec[:, 1], r[:, 0] * n_vec[:, 1] - r[:, 1] * n_vec[:, 0]], 1)[..., None]
    return J_c, G_c, [0.0], [np.inf]


def _ground_rows(snake, u, Jp, ground):
    """Rows of the ground contacts (docs/model.md section 10), (K, n_ground * rows, n_s): the velocity of
    each contact point along its link's axis ``u_k`` and normal ``perp(u_k)`` (the wheel rows' sign
    convention) and, for a limit surface, the link's angular velocity."""
    links = list(ground.links)
    t_vec, n_vec = u[:, links], perp(u[:, links])                                    # (K, n_g, 2)
    rows = [t_vec[..., :1] * Jp[..., 0, :] + t_vec[..., 1:] * Jp[..., 1, :],
            n_vec[..., :1] * Jp[..., 0, :] + n_vec[..., 1:] * Jp[..., 1, :]]
    if ground.model == "limit-surface":
        rows.append(np.broadcast_to(snake.angular_jacobians()[links], rows[0].shape))
    J = np.stack(rows, axis=2)                                                       # (K, n_g, rows, n_s)
    return J.reshape(J.shape[0], -1, J.shape[-1])


# -- several contacts, friction at them, obstacles (docs/model.md section 9) ----------------
def general_contacts(task):
    """True where the rows of the contacts differ from the paper's one frictionless object contact."""
    return len(task.contacts) > 1 or task.has_friction or task.contacts[0].touches != "object"


def _contact_rows(task, Q, u, Jp):
    """Rows of ``task.contacts`` (each its normal row, then its tangential row if ``mu > 0``):
    ``J_c`` (K, m, n_s), ``G_c`` (K, 3, m), bounds ``lo``, ``hi`` (lists; a tangential row is
    stored free, its cone ``|lambda_t| <= mu lambda_n`` is :attr:`ContactSystem.cones`).

    ``n = side * perp(u_link)``, ``t = u_link``; the object's COM is at ``com_offset`` from the
    first object contact in that contact's frame ``(t, n)``; an obstacle's column of ``G`` is 0.
    """
    K = Q.shape[0]
    contacts = task.contacts
    links = [ct.link for ct in contacts]
    # contact points (K, m, 2) as offsets from the base point
    p = task.snake._point_offsets(task.snake._chain(Q), links, [ct.position for ct in contacts])
    ref = next((i for i, ct in enumerate(contacts) if ct.touches == "object"), 0)
    t_ref = u[:, links[ref]]
    n_ref = contacts[ref].side * perp(t_ref)
    off = task.obj.com_offset
    com = p[:, ref] + off[0] * t_ref + off[1] * n_ref                              # object COM
    J_rows, G_cols, lo, hi = [], [], [], []
    for i, ct in enumerate(contacts):
        t_vec = u[:, ct.link]
        r = p[:, i] - com
        dirs = [ct.side * perp(t_vec)] + ([t_vec] if ct.mu > 0 else [])
        for d in dirs:
            J_rows.append(d[:, :1] * Jp[:, i, 0] + d[:, 1:] * Jp[:, i, 1])
            col = np.stack([d[:, 0], d[:, 1], r[:, 0] * d[:, 1] - r[:, 1] * d[:, 0]], 1)
            G_cols.append(col if ct.touches == "object" else np.zeros((K, 3)))
        lo += [0.0] + ([-np.inf] if ct.mu > 0 else [])
        hi += [np.inf] + ([np.inf] if ct.mu > 0 else [])
    return np.stack(J_rows, 1), np.stack(G_cols, 2), lo, hi


def cone_rows(task):
    """``(normal, tangential, mu)``: row indices (int arrays) and friction coefficients of the
    contacts with ``mu > 0`` (their rows come first, in the order of ``task.contacts``)."""
    normal, tangential, mu, row = [], [], [], 0
    for ct in task.contacts:
        if ct.mu > 0:
            normal.append(row)
            tangential.append(row + 1)
            mu.append(ct.mu)
        row += ct.n_rows
    return np.array(normal, dtype=int), np.array(tangential, dtype=int), np.array(mu, dtype=float)
