"""The summary of a reproduction: statistics of the sweeps and the paper's findings, with numbers.

The findings (docs/model.md): the wheels change ``||lambda||^2`` clearly but
``||a_obj||^2`` only a little; a COM close to the object at about +-90 deg maximizes the
object's acceleration. Each is stated with the numbers of the sweeps and a verdict
from an explicit criterion, so a reader can disagree with the criterion, not the data.
"""

import numpy as np

#: values read from the paper's figures (garbled PDF text, approximate). Fig. 1(d)-(e): the interval in
#: which each colour bar ends, from its top tick label and the tick spacing (scenario 2's reading of
#: Fig. 1(d) is uncertain); Fig. 2: axis tick labels and where its markers lie
PAPER = {
    "fig1d_top": {1: (0.5, 0.6), 2: (0.6, 0.7), 3: (0.9, 1.0)},
    "fig1e_top": {1: (0.007, 0.008), 2: (0.008, 0.009), 3: (0.008, 0.009)},
    "fig2a_com_ticks": (0.04, 0.08, 0.12),
    "fig2c_omega_ticks": (0.010, 0.015, 0.020),
    "fig2c_omega_markers": 0.010,
}


def summary_table(sweeps):
    """Markdown table: min / mean / max of ``Psi_max`` and ``Omega_max`` (W/s) per scenario
    ("not computed" for a metric a sweep did not search: NaN in every row)."""
    lines = ["| scenario | Psi_max min (W/s) | mean (W/s) | max (W/s) | Omega_max min (W/s) | mean (W/s) | max (W/s) |",
             "|---|---|---|---|---|---|---|"]

    def cells(v):
        if np.all(np.isnan(v)):
            return "not computed | - | -"
        return f"{v.min():.4g} | {v.mean():.4g} | {v.max():.4g}"

    for s in sweeps:
        lines.append(f"| {s.scenario} | {cells(s.psi_max)} | {cells(s.omega_max)} |")
    return "\n".join(lines)


def _ratio(a, b):
    """``a / b`` per configuration, NaN where ``b = 0`` (ignored by the statistics)."""
    return np.divide(a, b, out=np.full(np.shape(a), np.nan), where=b > 0)


def _verdict(ok):
    return "**supported**" if ok else "**not supported**"


def _row(sweep, joints_deg):
    hit = np.flatnonzero(np.all(np.isclose(sweep.joints_deg, joints_deg), axis=1))
    return int(hit[0]) if hit.size else None


def findings(problem, two, four=(), psi_match=None):
    """Markdown lines checking the paper's findings on the 2-joint sweeps ``two`` (scenarios 1, 2, 3)
    and, if given, the 4-joint sweeps ``four``; each ends in a verdict from a stated criterion.
    ``psi_match``: the interval of ``mu_s`` at which scenario 2's ``Psi_max`` of the Fig. 1 configuration
    matches the paper's colour bar (:func:`friction_for_psi`), or None."""
    lines = _wheels_change_lambda(two) + [_com_near_90(two)]
    k = _row(two[0], problem.example_deg)
    if k is not None:
        lines.append(_fig1_values(problem, two, k, psi_match))
    lines.append(_fig2_ranges(two))
    if len(four) == 3:
        lines += [_four_joints(four), _held_still(four[2])]
    return lines


def _median(a):
    return float(np.nanmedian(a))


def _wheels_change_lambda(two):
    """Findings 1 and 2: the wheels change ``||lambda||^2`` clearly, ``||a_obj||^2`` only a little."""
    s1, s2, s3 = two
    psi_ratio = {k: _ratio(s.psi_max, s1.psi_max) for k, s in ((2, s2), (3, s3))}
    omega_ratio = {k: _ratio(s.omega_max, s1.omega_max) for k, s in ((2, s2), (3, s3))}
    med = _median
    return [
        "1. *The passive wheels change the constraint force ||lambda||^2 clearly.* Per configuration, "
        f"Psi_max of scenario 3 / scenario 1 has median {med(psi_ratio[3]):.3f} (range "
        f"{np.nanmin(psi_ratio[3]):.3f} to {np.nanmax(psi_ratio[3]):.3f}); scenario 2 / scenario 1 median "
        f"{med(psi_ratio[2]):.3f}. Mean Psi_max: {s1.psi_max.mean():.4g}, {s2.psi_max.mean():.4g}, "
        f"{s3.psi_max.mean():.4g} W/s in scenarios 1, 2, 3. Criterion: median ratio (3/1) above 1.2: "
        f"{_verdict(med(psi_ratio[3]) > 1.2)}.",
        "2. *... but the object's acceleration ||a_obj||^2 only a little.* Omega_max of scenario 3 / "
        f"scenario 1 has median {med(omega_ratio[3]):.3f} (range {np.nanmin(omega_ratio[3]):.3f} to "
        f"{np.nanmax(omega_ratio[3]):.3f}); scenario 2 / scenario 1 median {med(omega_ratio[2]):.3f}. Mean "
        f"Omega_max: {s1.omega_max.mean():.4g}, {s2.omega_max.mean():.4g}, {s3.omega_max.mean():.4g} W/s. "
        "Criterion: the median relative increase of Omega_max (3/1) is less than half that of Psi_max: "
        f"{med(omega_ratio[3]) - 1:.3f} vs {med(psi_ratio[3]) - 1:.3f}: "
        f"{_verdict(med(omega_ratio[3]) - 1 < 0.5 * (med(psi_ratio[3]) - 1))}.",
    ]


def _com_near_90(two):
    """Finding 3: a COM close to the object at about +-90 deg maximizes the object's acceleration."""
    parts, ok_all = [], True
    for s in two:
        k = int(np.argmax(s.omega_max))
        top = s.omega_max >= np.quantile(s.omega_max, 0.95)
        near90 = np.abs(np.abs(np.degrees(s.com_angle[top])) - 90) <= 30
        close = s.com_r[top] <= np.median(s.com_r)
        share = float(np.mean(near90 & close))
        ok_all &= share >= 0.8
        pct = 100 * np.mean(s.com_r <= s.com_r[k])
        parts.append(f"scenario {s.scenario}: the largest Omega_max ({s.omega_max[k]:.4g} W/s) is at joints "
                     f"{s.joints_deg[k].tolist()} deg, |COM| = {s.com_r[k]:.4f} m (the smallest {pct:.0f}% of "
                     f"|COM| values, which range from {s.com_r.min():.4f} to {s.com_r.max():.4f} m), angle COM = "
                     f"{np.degrees(s.com_angle[k]):.1f} deg; of the top 5% configurations by Omega_max "
                     f"{100 * near90.mean():.0f}% have |angle COM| within 90 +- 30 deg, {100 * close.mean():.0f}% "
                     f"a |COM| below the median, {100 * share:.0f}% both")
    return ("3. *A COM close to the object at about +-90 deg maximizes the object's acceleration.* "
            + "; ".join(parts) + ". Criterion: in every scenario at least 80% of the top 5% configurations "
            f"have both: {_verdict(ok_all)}. (Angle COM is measured from the contact link's direction, "
            "tail to head, towards the contact normal, i.e. the object.)")


def _fig1_values(problem, two, k, psi_match):
    """Finding 4: the values of Fig. 1(d)-(e) at the configuration ``k`` of the sweeps."""
    s2 = two[1]
    parts, agree = [], True
    for s in two:
        for key, fig, name in (("psi_max", "fig1d_top", "Psi_max"), ("omega_max", "fig1e_top", "Omega_max")):
            lo, hi = PAPER[fig][s.scenario]
            v = float(getattr(s, key)[k])
            inside = lo <= v <= hi
            agree &= inside or (key, s.scenario) == ("psi_max", 2)
            off = "" if inside else f", {100 * (v / hi - 1):+.0f}% above its top" if v > hi else \
                f", {100 * (v / lo - 1):+.0f}% below its bottom"
            parts.append(f"scenario {s.scenario} {name} {v:.4g} (paper {lo:g}-{hi:g}{off})")
    s2_top = PAPER["fig1d_top"][2]
    match = ("" if psi_match is None else
             f" Our scenario 2 Psi_max at this configuration equals the paper's {s2_top[0]:g}-{s2_top[1]:g} "
             f"for mu_s between {psi_match[0]:.4g} and {psi_match[1]:.4g} instead of {problem.task.mu:g}: the "
             "paper's Fig. 1(d) would be consistent with a smaller wheel friction (a smaller torque region would "
             "lower scenarios 1 and 3 too, which agree), or its colour bar is misread.")
    return (f"4. *Fig. 1(d)-(e)*, configuration {problem.example_deg.tolist()} deg: " + "; ".join(parts)
            + " (W/s). Criterion: every value inside the paper's colour-bar interval, scenario 2's "
            f"Psi_max aside (its reading is uncertain): {_verdict(agree)}. Scenario 2's Psi_max "
            f"{'agrees' if s2_top[0] <= s2.psi_max[k] <= s2_top[1] else 'disagrees'}." + match)


def _fig2_ranges(two):
    """Finding 5: the ranges of Fig. 2's axes and markers."""
    om = max(float(s.omega_max.max()) for s in two)
    r_lo, r_hi = min(s.com_r.min() for s in two), max(s.com_r.max() for s in two)
    ticks_in = all(r_lo <= t <= r_hi for t in PAPER["fig2a_com_ticks"])
    near = abs(om / PAPER["fig2c_omega_markers"] - 1) <= 0.15
    return (f"5. *Fig. 2 ranges*: |COM| spans {r_lo:.3f} to {r_hi:.3f} m (the paper's Fig. 2(a) |COM| tick "
            f"labels: {', '.join(map(str, PAPER['fig2a_com_ticks']))} m, "
            f"{'all' if ticks_in else 'not all'} inside our span); the largest Omega_max is {om:.4f} W/s, "
            f"{100 * (om / PAPER['fig2c_omega_markers'] - 1):+.0f}% from the paper's Fig. 2(c) markers near "
            f"{PAPER['fig2c_omega_markers']:g} W/s (its tick labels: "
            f"{', '.join(map(str, PAPER['fig2c_omega_ticks']))}). Criterion: the tick labels inside our span "
            f"and the largest Omega_max within 15% of the markers: {_verdict(ticks_in and near)}.")


def _four_joints(four):
    """Finding 6: Fig. 2(e), as finding 2 for the 4-joint snake."""
    f1, f2, f3 = four
    med = _median
    r = _ratio(f3.omega_max, f1.omega_max)
    rp = _ratio(f3.psi_max, f1.psi_max)
    return (f"6. *Fig. 2(e), 4 joints*: Omega_max ranges {f1.omega_max.min():.4g} to {f1.omega_max.max():.4g}"
            f" W/s (scenario 1), {f2.omega_max.min():.4g} to {f2.omega_max.max():.4g} (2), "
            f"{f3.omega_max.min():.4g} to {f3.omega_max.max():.4g} (3); scenario 3 / scenario 1 median "
            f"{med(r):.3f} for Omega_max against {med(rp):.3f} for Psi_max. Criterion, as in finding 2 "
            "(the relative increase of Omega_max less than half that of Psi_max): "
            f"{_verdict(med(r) - 1 < 0.5 * (med(rp) - 1))}.")


def _held_still(sweep):
    """Why ``Psi_max`` of scenario 3 is 1 (its upper bound ``max ||f||^2 = max tau^T W tau = 1``, eq. 34)
    where it is: the ideal wheels hold the snake still against some torque."""
    at_bound = np.abs(sweep.psi_max - 1.0) <= 1e-9
    wheels = len(sweep.problem.task.wheel_links)
    return (f"7. *Psi_max = 1 in scenario 3 ({100 * at_bound.mean():.0f}% of the {len(sweep)} 4-joint "
            "configurations)* is not a defect: 1 is the largest input ``||f||^2 = tau^T W tau`` on the torque "
            "ellipsoid (eq. 34), and ``||lambda||^2 <= ||f||^2``. It is reached where the constraint forces take "
            f"all of the input: with {wheels} ideal wheels, whose lateral forces can balance the three equations of "
            "the free base with one degree of freedom to spare, some torque is held by the wheels alone, the "
            "contact force is 0 and nothing accelerates (a_obj = 0, qdd = 0). The 2-joint snake has two wheels, "
            "too few to hold it still, and stays below 1.")



def friction_for_psi(task, joints_deg, target, rtol=1e-3):
    """The wheel friction coefficients ``(mu_lo, mu_hi)`` between which the scenario 2 ``Psi_max`` of the
    configuration ``joints_deg`` (deg) crosses ``target`` (W/s), to ``rtol`` of ``mu_crit``; None if
    ``target`` lies outside the range from scenario 1 to scenario 3. For a sequence of targets, a list
    of those, searched together.

    ``Psi_max`` is nondecreasing in ``mu_s``: the box of the wheel bounds grows with ``mu_s`` around 0
    while the contact row's set is a cone, so ``||lambda(tau)||^2``, the norm of a projection onto
    sets ``s K`` with ``0 in K``, grows with ``s`` (docs/model.md); hence a search by sections: each
    round solves ``Psi_max`` at the quarter points of every open bracket in one batched
    :func:`~frictionwrench.maxima` call and keeps the quarter where ``Psi_max`` first reaches the
    target, so ``Psi_max(mu_lo) < target <= Psi_max(mu_hi)`` at the bracket's ends (those solved in
    scenario 2; the starting ends are 0 and ``mu_crit``). The brackets are those of a bisection with
    the same ``rtol`` (where ``Psi_max`` is monotone as computed), two halvings per round, so one
    halving more where the bisection would take an odd number.
    """
    from ..contact import ContactSystem
    from ..metrics import maxima
    from .continuation import critical_friction

    targets = np.atleast_1d(np.asarray(target, dtype=float))
    q = task.snake.configuration(np.radians(joints_deg))
    low, high = (maxima(ContactSystem.assemble(task, q, s)).psi_max for s in (1, 3))
    inside = (low <= targets) & (targets <= high)
    mu_crit = critical_friction(ContactSystem.assemble(task, q, 3)).mu_crit
    lo, hi = np.zeros(targets.size), np.full(targets.size, mu_crit)
    quarters = np.array([0.25, 0.5, 0.75])
    while True:
        open_ = np.flatnonzero(inside & (hi - lo > rtol * mu_crit))
        if open_.size == 0:
            break
        mu = lo[open_, None] + (hi - lo)[open_, None] * quarters                       # (B, 3)
        stack = ContactSystem.stack([ContactSystem.assemble(task, q, 2, mu=m) for m in mu.ravel()])
        reached = maxima(stack).psi_max.reshape(mu.shape) >= targets[open_, None]
        first = np.where(reached.any(axis=1), np.argmax(reached, axis=1), 3)        # first quarter point reaching it
        edges = np.hstack([lo[open_, None], mu, hi[open_, None]])                    # (B, 5)
        rows = np.arange(open_.size)
        lo[open_], hi[open_] = edges[rows, first], edges[rows, first + 1]
    out = [(float(a), float(b)) if ok else None for a, b, ok in zip(lo, hi, inside)]
    return out if np.ndim(target) else out[0]
