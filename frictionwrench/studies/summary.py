"""The summary of a reproduction: statistics of the sweeps and the paper's findings, with numbers.

The findings (MODEL.md section 5): the wheels change ``||lambda||^2`` clearly but
``||a_obj||^2`` only a little; a COM close to the object at about +-90 deg maximizes the
object's acceleration. Each is stated with the numbers of the sweeps and a verdict
from an explicit criterion, so a reader can disagree with the criterion, not the data.
"""

import numpy as np

#: values read from the paper's figures (garbled PDF text, approximate): colour-bar tops of
#: Fig. 1(d) (||lambda||^2) and 1(e) (||a_obj||^2) per scenario, and axis tick labels of Fig. 2
PAPER = {
    "fig1d_top": {1: "0.5-0.6", 2: "0.6 (uncertain reading)", 3: "0.9"},
    "fig1e_top": {1: 0.007, 2: 0.008, 3: 0.008},
    "fig2a_com_ticks": "0.04, 0.08, 0.12",
    "fig2c_omega_ticks": "0.010, 0.015, 0.020",
}


def summary_table(sweeps):
    """Markdown table: min / mean / max of ``Psi_max`` and ``Omega_max`` (W/s) per scenario."""
    lines = ["| scenario | Psi_max min | mean | max | Omega_max min | mean | max |", "|---|---|---|---|---|---|---|"]
    for s in sweeps:
        lines.append(f"| {s.scenario} | {s.psi_max.min():.4g} | {s.psi_max.mean():.4g} | {s.psi_max.max():.4g} | "
                     f"{s.omega_max.min():.4g} | {s.omega_max.mean():.4g} | {s.omega_max.max():.4g} |")
    return "\n".join(lines)


def _ratio(a, b):
    """``a / b`` per configuration, NaN where ``b = 0`` (ignored by the statistics)."""
    return np.divide(a, b, out=np.full(np.shape(a), np.nan), where=b > 0)


def _verdict(ok):
    return "**supported**" if ok else "**not supported**"


def _row(sweep, joints_deg):
    hit = np.flatnonzero(np.all(np.isclose(sweep.joints_deg, joints_deg), axis=1))
    return int(hit[0]) if hit.size else None


def findings(problem, two, four=()):
    """Markdown lines checking the paper's findings on the 2-joint sweeps ``two`` (scenarios 1, 2, 3)
    and, if given, the 4-joint sweeps ``four``."""
    s1, s2, s3 = two
    lines = []
    # 1. wheels change ||lambda||^2 clearly, ||a_obj||^2 only a little
    psi_ratio = {k: _ratio(s.psi_max, s1.psi_max) for k, s in ((2, s2), (3, s3))}
    omega_ratio = {k: _ratio(s.omega_max, s1.omega_max) for k, s in ((2, s2), (3, s3))}
    med = lambda a: float(np.nanmedian(a))  # noqa: E731
    lines += [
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
    # 2. a COM close to the object at about +-90 deg maximizes the object's acceleration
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
    lines.append("3. *A COM close to the object at about +-90 deg maximizes the object's acceleration.* "
                 + "; ".join(parts) + ". Criterion: in every scenario at least 80% of the top 5% configurations "
                 f"have both: {_verdict(ok_all)}. (Angle COM is measured from the contact link's direction, "
                 "tail to head, towards the contact normal, i.e. the object.)")
    # 3. the values of the paper's figures
    k = _row(s1, problem.example_deg)
    if k is not None:
        vals = ", ".join(f"scenario {s.scenario}: Psi_max {s.psi_max[k]:.3f} (paper's colour bar ~"
                         f"{PAPER['fig1d_top'][s.scenario]}), Omega_max {s.omega_max[k]:.4f} (~"
                         f"{PAPER['fig1e_top'][s.scenario]})" for s in two)
        lines.append(f"4. *Fig. 1(d)-(e)*, configuration {problem.example_deg.tolist()} deg: {vals} W/s. "
                     "The paper's colour-bar tops are read from the garbled PDF text and are approximate; "
                     "a colour bar ends near the largest value drawn.")
    om = max(float(s.omega_max.max()) for s in two)
    lines.append(f"5. *Fig. 2 ranges*: |COM| spans {min(s.com_r.min() for s in two):.3f} to "
                 f"{max(s.com_r.max() for s in two):.3f} m (the paper's Fig. 2(a) |COM| tick labels: "
                 f"{PAPER['fig2a_com_ticks']} m); the largest Omega_max is {om:.4f} W/s (the paper's Fig. 2(c) "
                 f"Omega_max tick labels: {PAPER['fig2c_omega_ticks']} W/s, with its markers near 0.010).")
    if len(four) == 3:
        f1, f2, f3 = four
        r = _ratio(f3.omega_max, f1.omega_max)
        lines.append(f"6. *Fig. 2(e), 4 joints*: Omega_max ranges {f1.omega_max.min():.4g} to {f1.omega_max.max():.4g}"
                     f" W/s (scenario 1), {f2.omega_max.min():.4g} to {f2.omega_max.max():.4g} (2), "
                     f"{f3.omega_max.min():.4g} to {f3.omega_max.max():.4g} (3); scenario 3 / scenario 1 median "
                     f"{med(r):.3f}, so the wheels again change the object's acceleration "
                     f"{'little' if med(r) < 1.25 else 'clearly'}.")
    return lines
