"""The numbers of a view as text: the equivalent commands, the JSON the page offers, the HTML table.

Every number in the table carries its full value in ``data-value`` (``repr`` of the float) and
is shown to 6 significant digits; the ids name what it is (``psi_max-2``: ``Psi_max`` of
scenario 2), so that a test reads the page as a user does and compares with
``frictionwrench maxima --json``.
"""

import html

import numpy as np

from ..io.output import dumps

#: the maxima's columns: key of :meth:`frictionwrench.Maxima.to_dict`, header
MAXIMA_COLUMNS = (("psi_max", "Psi_max [W/s]"), ("psi_max_upper", "(upper bound)"),
                  ("omega_max", "Omega_max [W/s]"), ("omega_max_upper", "(upper bound)"))

SCENARIOS = {1: "1: no friction", 2: "2: bounded wheels", 3: "3: ideal wheels"}


def _decimals(values, digits=10):
    return ",".join(f"{float(v):.{digits}g}" for v in np.atleast_1d(values))


def commands(view, problem_name):
    """The ``frictionwrench`` commands that print this view's maxima and its solution at the torque."""
    s = view.settings
    common = f"--problem {problem_name} --joints={_decimals(s.joints_deg)} --mu {s.mu:g} --mu-object {s.mu_object:g}"
    return (f"frictionwrench maxima {common} --json\n"
            f"frictionwrench solve {common} --scenario {s.scenario} --tau={_decimals(view.tau, 12)} --json")


def to_dict(view, problem_name):
    """The numbers of the view (the page's JSON download): strict-JSON-ready."""
    s, posture = view.settings, view.posture
    critical = None if posture.critical is None else posture.critical.to_dict()
    if critical is not None and critical["wheel_link"] is not None:
        critical["wheel_link"] += 1                  # links as a user reads them, from 1
    return {
        "problem": problem_name, "joints_deg": list(s.joints_deg), "mu": s.mu, "mu_object": s.mu_object,
        "scenario": s.scenario, "direction_deg": view.direction_deg,
        "scenarios": {str(k): {key: v for key, v in m.to_dict().items() if key != "evaluations"}
                      for k, m in posture.maxima.items()},
        "mu_crit": critical, "mu_crit_note": posture.critical_note,
        "tau": view.tau.tolist(), "rows": view.ellipse.system.row_names, "solution": view.solution.to_dict(),
        "object_wrench": view.wrench.tolist(), "commands": commands(view, problem_name).splitlines(),
        "seconds": view.seconds,
    }


def to_json(view, problem_name):
    return dumps(to_dict(view, problem_name))


def _cell(key, value, digits=6):
    if value is None or not np.isfinite(value):
        return f'<td id="{key}" data-value="null">-</td>'
    return f'<td id="{key}" data-value="{float(value)!r}">{float(value):.{digits}g}</td>'


def _states(solution):
    contact = solution.contact if isinstance(solution.contact, str) else ", ".join(map(str, solution.contact))
    return contact, ", ".join(map(str, solution.wheels)) or "(none)"


def table_html(view):
    """The numbers of the view as an HTML fragment (tables with ids, see the module docstring)."""
    s, posture, sol = view.settings, view.posture, view.solution
    rows = []
    for k, m in posture.maxima.items():
        d = m.to_dict()
        style = ' style="font-weight:bold;background:#eef4ff"' if k == s.scenario else ""
        rows.append(f"<tr{style}><td>{SCENARIOS[k]}</td>" + "".join(_cell(f"{key}-{k}", d[key])
                                                                    for key, _ in MAXIMA_COLUMNS)
                    + f'<td id="method-{k}">{html.escape(m.method)}</td></tr>')
    head = "".join(f"<th>{h}</th>" for _, h in MAXIMA_COLUMNS)
    parts = ['<table class="fw-maxima" style="border-collapse:collapse">'
             f"<tr><th>scenario</th>{head}<th>method</th></tr>" + "".join(rows) + "</table>",
             "<p style='margin:2px 0;font-size:11px;color:#555'>Maxima over the torque ellipse "
             "tau<sup>T</sup> W tau &le; 1 (eqs. 32-34); upper: a certified bound of the true maximum, "
             "equal to the value where the method is exact.</p>"]
    parts.append(_critical_html(posture, s.mu))
    contact, wheels = _states(sol)
    names = view.ellipse.system.row_names
    lam = "".join(f"<tr><td>lambda {html.escape(n)} [N]</td>{_cell(f'lambda-{i}', v)}</tr>"
                  for i, (n, v) in enumerate(zip(names, np.atleast_1d(sol.lam))))
    parts.append(
        f"<p style='margin:6px 0 2px 0'><b>At the chosen torque</b> (scenario {s.scenario}, direction "
        f"{view.direction_deg:.1f} deg): tau = [{', '.join(f'{t:.4g}' for t in view.tau)}] N m</p>"
        f'<table class="fw-torque"><tr><td>contact</td><td id="contact-state">{html.escape(contact)}</td></tr>'
        f'<tr><td>wheels</td><td id="wheel-states">{html.escape(wheels)}</td></tr>{lam}'
        f"<tr><td>||lambda||^2 [W/s]</td>{_cell('lambda_norm2', sol.lambda_norm2)}</tr>"
        f"<tr><td>||a_obj||^2 [W/s]</td>{_cell('a_obj_norm2', sol.a_obj_norm2)}</tr>"
        f"<tr><td>KKT residual</td>{_cell('kkt_residual', sol.kkt_residual, 2)}</tr></table>")
    parts.append(f"<p id='update-time' data-value='{view.seconds!r}' style='font-size:11px;color:#555'>"
                 f"computed in {1e3 * view.seconds:.1f} ms</p>")
    return "".join(parts)


def _critical_html(posture, mu_s):
    c = posture.critical
    if c is None:
        return f"<p>mu_crit: not defined here ({html.escape(posture.critical_note)})</p>"
    where = "no wheels" if c.wheel_link is None else f"wheel {c.wheel_link + 1}, contact {c.contact}"
    verdict = ("mu_s &ge; mu_crit: scenario 2 equals scenario 3 for every torque" if mu_s >= c.mu_crit else
               "mu_s &lt; mu_crit: some torque on the ellipse makes a wheel slide")
    return (f"<p style='margin:4px 0'>mu_crit = <span id='mu_crit' data-value='{float(c.mu_crit)!r}'>"
            f"{float(c.mu_crit):.6g}</span> ({where}); {verdict}.</p>")
