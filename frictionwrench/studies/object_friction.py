"""Beyond the paper: how friction at the object contact changes ``Psi_max`` and ``Omega_max``.

The paper's contact is frictionless. Here the object contact of the case study gets a Coulomb
friction coefficient ``mu_o`` (docs/model.md section 9) and every configuration of Table I is
swept again: scenarios 1 and 3 exactly (``lambda`` stays positively homogeneous in ``tau``: the
method ``"eigen"`` over the stick/slide/separation patterns), scenario 2 by the sampled method
through the mixed box-and-cone solve, on a coarser sub-grid by default (its cost: see
:data:`SCENARIO2_STEP`).
"""

import csv
from concurrent.futures import Future
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..contact import ContactSystem, solve_contact
from ..errors import InputError
from ..io.output import atomic_path
from .sweep import sweep

#: friction coefficients at the object of the study (0: the paper's frictionless contact)
MU_OBJECT = (0.0, 0.2, 0.5, 1.0)
#: joint-grid step (deg) of scenario 2 in the full study: 10 x 10 of the 28 x 28 configurations. The
#: sampled maxima through the box-and-cone solve cost several times the frictionless sweep per
#: configuration (``benchmarks/results/object_friction.md``), three times over in ``reproduce``.
SCENARIO2_STEP = 30.0


@dataclass
class ObjectFriction:
    """Sweeps per ``(scenario, mu_o)`` (:class:`~frictionwrench.studies.SweepResult`) and their times (s)."""

    mu_object: tuple
    sweeps: dict = field(default_factory=dict)
    seconds: dict = field(default_factory=dict)

    @property
    def scenarios(self):
        return sorted({s for s, _ in self.sweeps})


def _grids(problem, grid_deg, scenario2_grid_deg):
    grid = problem.grid_deg if grid_deg is None else np.asarray(grid_deg, dtype=float)
    if scenario2_grid_deg is None:
        scenario2_grid_deg = grid if grid_deg is not None else np.arange(grid[0], grid[-1] + 1e-9, SCENARIO2_STEP)
    return grid, scenario2_grid_deg


def object_friction_sweep(problem, scenario, mu, grid_deg=None, scenario2_grid_deg=None):
    """The study's sweep of ``scenario`` with ``mu_o = mu`` (the grids of :func:`object_friction`)."""
    grid, grid2 = _grids(problem, grid_deg, scenario2_grid_deg)
    return sweep(problem.with_task(problem.task.with_mu_object(float(mu))), scenario,
                 grid_deg=grid2 if scenario == 2 else grid)


def object_friction(problem, mu_object=MU_OBJECT, scenarios=(1, 2, 3), grid_deg=None, scenario2_grid_deg=None,
                    given=None):
    """Sweep ``problem`` with friction coefficient ``mu_o`` at every object contact, for each of ``mu_object``.

    ``grid_deg``: joint values (deg) of scenarios 1 and 3 (default the problem's grid);
    ``scenario2_grid_deg``: those of scenario 2 (default every :data:`SCENARIO2_STEP` deg of the
    problem's grid range, or ``grid_deg`` where given). ``mu_object`` must hold 0 (the reference).
    ``given``: ``{(scenario, mu_o): sweep}`` of sweeps computed elsewhere (by
    :func:`object_friction_sweep`), each a :class:`~frictionwrench.studies.SweepResult` or a Future
    of one (another process computing it: waited for after the sweeps computed here, unless it has
    not started by then: then it is cancelled and computed here).
    """
    mu_object = tuple(float(m) for m in mu_object)
    if 0.0 not in mu_object or any(not np.isfinite(m) or m < 0 for m in mu_object):
        raise InputError(f"mu_object must be friction coefficients >= 0 including 0 (the frictionless "
                         f"reference), got {list(mu_object)}")
    pairs = [(scenario, mu) for scenario in scenarios for mu in mu_object]
    given = {(int(sc), float(mu)): s for (sc, mu), s in (given or {}).items()}
    if not set(given) <= set(pairs):
        raise InputError(f"given holds sweeps {sorted(set(given) - set(pairs))} that are not (scenario, mu_o) "
                         f"pairs of the study, {pairs}")
    here = {p: object_friction_sweep(problem, *p, grid_deg, scenario2_grid_deg) for p in pairs if p not in given}
    out = ObjectFriction(mu_object)
    for p in pairs:                     # (in the order of the pairs)
        s = here[p] if p in here else given[p]
        if isinstance(s, Future):
            s = object_friction_sweep(problem, *p, grid_deg, scenario2_grid_deg) if s.cancel() else s.result()
        out.sweeps[p] = s
        out.seconds[p] = out.sweeps[p].run_time
    return out


def write_object_friction_csv(study: ObjectFriction, path):
    """Every sweep of the study in one CSV (atomically), columns ``scenario, mu_object, phi_1_deg ..
    phi_na_deg, com_r_m, com_angle_deg, psi_max, omega_max`` (W/s)."""
    first = next(iter(study.sweeps.values()))
    n_a = first.joints_deg.shape[1]
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["scenario", "mu_object"] + [f"phi_{i + 1}_deg" for i in range(n_a)]
                        + ["com_r_m", "com_angle_deg", "psi_max", "omega_max"])
        for (scenario, mu), s in sorted(study.sweeps.items()):
            for j, r, a, p, o in zip(s.joints_deg, s.com_r, s.com_angle, s.psi_max, s.omega_max):
                writer.writerow([scenario, f"{mu:g}"] + [f"{x:g}" for x in j]
                                + [f"{r:.9g}", f"{np.degrees(a):.9g}", f"{p:.12g}", f"{o:.12g}"])
    return Path(path)


def ratios(study: ObjectFriction, scenario, mu, key):
    """Per configuration ``key(mu_o = mu) / key(mu_o = 0)`` (``key``: ``"psi_max"`` or ``"omega_max"``)."""
    return getattr(study.sweeps[scenario, mu], key) / getattr(study.sweeps[scenario, 0.0], key)


def rotation_share(result):
    """Per configuration of a sweep, the share of ``Omega_max`` due to the object's rotation,
    ``I_rot alpha^2 / ||a_obj||^2`` at the maximizing torque (one batched solve)."""
    task = result.problem.task
    q = np.hstack([np.zeros((len(result), 3)), np.radians(result.joints_deg)])
    sol = solve_contact(ContactSystem.assemble(task, q, result.scenario), result.tau_omega_max)
    rot = task.obj.inertia * sol.a_obj[:, 2] ** 2
    return np.divide(rot, sol.a_obj_norm2, out=np.zeros(len(result)), where=sol.a_obj_norm2 > 0)


def raised_share(study):
    """Share of all ratios (configurations, ``mu_o > 0``, both maxima, every scenario) at least 1 (to 1e-9)."""
    r = np.concatenate([ratios(study, sc, mu, key) for sc in study.scenarios for mu in study.mu_object if mu > 0
                        for key in ("psi_max", "omega_max")])
    return float(np.mean(r >= 1 - 1e-9))


def edge_share(study, mu):
    """Share of ``||a_obj||^2`` due to rotation for a contact force on the cone's edge,
    ``lambda = (1, +-mu)`` in the contact frame (the larger of the two signs), for the study's object."""
    obj = next(iter(study.sweeps.values())).problem.task.obj
    a, b = obj.com_offset                      # object COM from the contact point in (t, n)
    shares = []
    for sign in (1.0, -1.0):
        f_t, f_n = sign * mu, 1.0
        torque = -a * f_n + b * f_t            # (r x f)_z with r = -(a t + b n)
        rot = torque ** 2 / obj.inertia
        shares.append(rot / (rot + (f_t ** 2 + f_n ** 2) / obj.mass))
    return max(shares)


def object_friction_summary(study: ObjectFriction):
    """Markdown lines: a table of medians and maxima per scenario and ``mu_o``, and the finding."""
    lines = ["| scenario | configurations | mu_o | median Psi_max | max Psi_max | median Psi_max ratio | "
             "median Omega_max | max Omega_max | median Omega_max ratio | Omega_max ratio range | s |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for scenario in study.scenarios:
        for mu in study.mu_object:
            s = study.sweeps[scenario, mu]
            rp, ro = ratios(study, scenario, mu, "psi_max"), ratios(study, scenario, mu, "omega_max")
            lines.append(f"| {scenario} | {len(s)} | {mu:g} | {np.median(s.psi_max):.4g} | {s.psi_max.max():.4g} | "
                         f"{np.median(rp):.3f} | {np.median(s.omega_max):.4g} | {s.omega_max.max():.4g} | "
                         f"{np.median(ro):.3f} | {ro.min():.3f} .. {ro.max():.3f} | "
                         f"{study.seconds[scenario, mu]:.2f} |")
    top = max(study.mu_object)
    text = []
    for scenario in study.scenarios:
        ro, rp = ratios(study, scenario, top, "omega_max"), ratios(study, scenario, top, "psi_max")
        s0, s1 = study.sweeps[scenario, 0.0], study.sweeps[scenario, top]
        k0, k1 = int(np.argmax(s0.omega_max)), int(np.argmax(s1.omega_max))
        share, share0 = rotation_share(s1), rotation_share(s0)
        text.append(f"- scenario {scenario}: with mu_o = {top:g} the median Omega_max is {np.median(ro):.2f} times "
                    f"the frictionless one ({ro.min():.2f} .. {ro.max():.2f} over {len(ro)} configurations; "
                    f"the largest Omega_max {s0.omega_max[k0]:.4g} -> {s1.omega_max[k1]:.4g} W/s, its COM angle "
                    f"{np.degrees(s0.com_angle[k0]):.0f} -> {np.degrees(s1.com_angle[k1]):.0f} deg), Psi_max "
                    f"{np.median(rp):.2f} times ({rp.min():.2f} .. {rp.max():.2f}); the object's rotation "
                    f"makes {np.median(share):.0%} of Omega_max (median; at most {share0.max():.0%} without "
                    f"friction, whose normal passes through the object's COM).")
    low = {sc: [min(ratios(study, sc, mu, key).min() for mu in study.mu_object if mu > 0) for key in
                ("psi_max", "omega_max")]
           for sc in study.scenarios}
    claim = ("Smallest ratio over all configurations and mu_o > 0 (Psi_max, Omega_max): "
             + "; ".join(f"scenario {sc} {a:.4f}, {b:.4f}" for sc, (a, b) in low.items())
             + (f". Ratios below 1 occur: friction at the object can lower a maximum, though "
                f"{raised_share(study):.1%} of them rise or stay" if any(min(v) < 1 - 1e-9 for v in low.values()) else
                ". Friction at the object raises every maximum here")
             + ". The object's share of rotation on the cone's edge "
             + f"(|lambda_t| = mu_o lambda_n, mu_o = {top:g}) is {edge_share(study, top):.0%} for this object")
    return lines + ["", claim + ".", ""] + text
