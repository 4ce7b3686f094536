"""Beyond the paper: the case study on the ground's real friction (docs/model.md section 10).

Table I's robot and configurations with the paper's wheels and without them, on the ground:
isotropic Coulomb friction, anisotropic friction ``mu_long / mu_lat`` in {0.5, 0.25} and limit
surfaces (``mu_long / mu_lat = 0.5``), all at ``mu_lat = 0.1`` (the wheels' ``mu_s``), scenario 2.
Statistics of ``Psi_max`` and ``Omega_max`` per ground, and the finding: does a wheel-less snake push
harder or softer than the paper's, and where (by angle COM)?
"""

from dataclasses import dataclass, replace

import numpy as np

from ..model.ground import Ground
from .sweep import sweep

#: the grounds of the study: name -> Ground (None: the paper's wheels)
GROUNDS = {
    "wheels": None,
    "coulomb, isotropic": Ground("coulomb", 0.1, 0.1),
    "coulomb, mu_long/mu_lat = 0.5": Ground("coulomb", 0.05, 0.1),
    "coulomb, mu_long/mu_lat = 0.25": Ground("coulomb", 0.025, 0.1),
    "limit surface, mu_long/mu_lat = 0.5": Ground("limit-surface", 0.05, 0.1),
}
#: the maxima of the grounds' sweeps: certified bounds to 1e-2 within 4000 solves per metric (the
#: values are found as precisely as with the defaults; the bounds are looser)
OPTIONS = {"rtol": 1e-2, "max_evaluations": 4000}
#: a ground pushes "harder" where its Omega_max exceeds the wheels' by this factor, "softer" below its inverse
MARGIN = 1.1


@dataclass
class GroundStudy:
    """The sweeps of :data:`GROUNDS` (name -> SweepResult) on one problem's configurations."""

    problem: object
    sweeps: dict

    def summary(self):
        """Per ground: median and max of ``Psi_max``, ``Omega_max`` (W/s) and, against the wheels, the
        median ratio of ``Omega_max`` and the shares of configurations where it pushes harder or softer."""
        base = self.sweeps["wheels"]
        out = {}
        for name, s in self.sweeps.items():
            ratio = s.omega_max / np.maximum(base.omega_max, np.finfo(float).tiny)
            out[name] = {"psi_median": float(np.median(s.psi_max)), "psi_max": float(np.max(s.psi_max)),
                         "omega_median": float(np.median(s.omega_max)), "omega_max": float(np.max(s.omega_max)),
                         "omega_ratio_median": float(np.median(ratio)),
                         "harder": float(np.mean(ratio > MARGIN)), "softer": float(np.mean(ratio < 1 / MARGIN)),
                         "method": s.method}
        return out


def ground_study(problem, grid_deg=None, *, workers=1, progress=None, wheels=None):
    """The sweeps of scenario 2 with each ground of :data:`GROUNDS` on ``problem``'s configurations
    (its grid, or ``grid_deg``): a :class:`GroundStudy`. ``wheels``: the wheels' sweep if it was
    computed before (on the same configurations)."""
    sweeps = {}
    for name, ground in GROUNDS.items():
        if ground is None and wheels is not None:
            sweeps[name] = wheels
            continue
        task = problem.task if ground is None else problem.task.with_(ground=ground)
        sub = replace(problem, task=task)
        sweeps[name] = sweep(sub, 2, grid_deg=grid_deg, workers=workers, progress=progress,
                             options=None if ground is None else OPTIONS)
    return GroundStudy(problem, sweeps)


def column_key(name):
    """A ground's name as it appears in the CSV's column names (``coulomb_mu_long_per_mu_lat_0p5``)."""
    return name.replace(", ", "_").replace(" = ", "_").replace(" ", "_").replace("/", "_per_").replace(".", "p")


def write_ground_csv(study, path):
    """One row per configuration: the joints, angle COM and each ground's ``Psi_max``, ``Omega_max``; the
    summary in the JSON beside it. Returns the paths."""
    from ..io.tables import write_csv

    base = study.sweeps["wheels"]
    columns = {f"phi_{i + 1}_deg": base.joints_deg[:, i] for i in range(base.joints_deg.shape[1])}
    columns["com_angle_deg"] = np.degrees(base.com_angle)
    for name, s in study.sweeps.items():
        columns[f"psi_max_{column_key(name)}_W_per_s"] = s.psi_max
        columns[f"omega_max_{column_key(name)}_W_per_s"] = s.omega_max
    return write_csv(path, [columns], {"ground_study": study.summary(), "options": OPTIONS})


def ground_summary_lines(study):
    """Markdown lines of the finding for ``reproduce``'s summary: a table per ground and the verdict."""
    s = study.summary()
    n = len(study.sweeps["wheels"])
    lines = ["## Beyond the paper: the ground's real friction", "",
             f"Table I's robot on {n} configurations, scenario 2, mu_lat = 0.1 (the wheels' mu_s): the paper's "
             "wheels against the robot on its belly with anisotropic Coulomb friction and limit surfaces under every "
             "link (docs/model.md section 10). Maxima of the grounds by method `lipschitz` "
             f"(rtol {OPTIONS['rtol']:g}, at most {OPTIONS['max_evaluations']} solves per metric). `harder`/`softer`: "
             f"the share of configurations whose Omega_max is above {MARGIN:g}x / below 1/{MARGIN:g}x the wheels'.", "",
             "| ground | Psi_max median | Psi_max max | Omega_max median | Omega_max max | Omega ratio median "
             "| harder | softer |", "|---|---|---|---|---|---|---|---|"]
    for name, v in s.items():
        lines.append(f"| {name} | {v['psi_median']:.4g} | {v['psi_max']:.4g} | {v['omega_median']:.4g} | "
                     f"{v['omega_max']:.4g} | {v['omega_ratio_median']:.3g} | {v['harder']:.0%} | {v['softer']:.0%} |")
    lines += [""] + _verdict(study, s) + [""]
    return lines


def _verdict(study, s):
    """The finding, with its criterion: softer where the median ratio is below 1 / MARGIN."""
    base = study.sweeps["wheels"]
    angle = np.degrees(base.com_angle)
    out = []
    for name, v in s.items():
        if name == "wheels":
            continue
        verdict = ("softer" if v["omega_ratio_median"] < 1 / MARGIN else
                   "harder" if v["omega_ratio_median"] > MARGIN else "about as hard")
        ratio = study.sweeps[name].omega_max / np.maximum(base.omega_max, np.finfo(float).tiny)
        bins = np.arange(-180, 181, 45)
        where = np.digitize(angle, bins) - 1
        medians = [(np.median(ratio[where == b]), b) for b in range(len(bins) - 1) if np.any(where == b)]
        best = max(medians)
        out.append(f"* **{name}**: the wheel-less snake pushes **{verdict}** than the paper's (median Omega_max "
                   f"ratio {v['omega_ratio_median']:.3g}; criterion: below 1/{MARGIN:g} softer, above {MARGIN:g} "
                   f"harder); relatively best at angle COM {bins[best[1]]:g}..{bins[best[1] + 1]:g} deg (median ratio "
                   f"{best[0]:.3g} there).")
    return out
