"""``frictionwrench wrenchset``: reachable ellipsoids and polytopes of lambda, w_obj or a_obj."""

import numpy as np

from ..contact import ContactSystem
from ..errors import InputError
from ..wrenchsets import MAPS, compute_ellipsoid, compute_static_polytope, compute_torque_polytope
from ..wrenchsets.maps import coordinate_names
from ..io.output import check_output_path
from ..plotting.canvas import check_figure_path
from ._common import add_problem_options, configuration, load, numbers, wrote

SETS = ("ellipsoid", "polytope", "static")

#: most joints of ``--set polytope``: it solves up to 2 * 3^n_wheels LPs and enumerates the
#: vertices of each pattern's torque region in n_a dimensions (7 joints fail in pycddlib)
MAX_POLYTOPE_JOINTS = 6


def add_parser(sub):
    p = sub.add_parser("wrenchset", help="reachable sets of contact forces, object wrenches or accelerations")
    add_problem_options(p, scenario_default=2)
    p.add_argument("--set", required=True, choices=SETS,
                   help="ellipsoid: image of the torque ellipsoid (scenarios 1, 3); polytope: image of the "
                        "torque box; static: wrenches held against an immovable object")
    p.add_argument("--map", default="object-wrench", choices=MAPS,
                   help="lambda (N), object-wrench w_obj = G lambda (N, N, N m) or object-acceleration")
    p.add_argument("--tau-max", help="torque limits in N m, one value or one per joint (polytope, static)")
    p.add_argument("--tau-min", help="lower torque limits in N m (default: -tau_max)")
    p.add_argument("--pattern", default="active", choices=("active", "separated"),
                   help="contact pattern of the ellipsoid (default: the contact pushes)")
    p.add_argument("--plot", metavar="FILE", help="draw 2-D projections, the other scenarios overlaid")
    p.set_defaults(func=run)


def _limits(args, n_a):
    if args.set == "ellipsoid":
        if args.tau_max is not None or args.tau_min is not None:
            raise InputError("--tau-max/--tau-min apply to --set polytope and --set static, "
                             "the ellipsoid is the image of the torque ellipsoid tau^T W tau <= 1")
        return {}
    if args.tau_max is None:
        raise InputError(f"--set {args.set} needs --tau-max (N m, one value or {n_a} comma-separated)")
    out = {}
    for key, text in (("tau_max", args.tau_max), ("tau_min", args.tau_min)):
        if text is not None:
            values = numbers(f"--{key.replace('_', '-')}", text)
            if values.size not in (1, n_a):
                raise InputError(f"--{key.replace('_', '-')} needs 1 or {n_a} comma-separated values, "
                                 f"got {values.size}: {text!r}")
            out[key] = values
    return out


def compute(kind, system, map, pattern="active", **limits):
    """The set of ``kind`` (see ``SETS``) for ``system``."""
    if kind == "ellipsoid":
        return compute_ellipsoid(system, map, pattern)
    if kind == "polytope":
        return compute_torque_polytope(system, map=map, **limits)
    return compute_static_polytope(system, map=map, **limits)


def run(args):
    if args.plot:
        check_output_path(check_figure_path(args.plot, "--plot"), "--plot")  # before any computation
    problem = load(args)
    joints, q = configuration(args, problem)
    task = problem.task
    if args.set == "polytope" and task.snake.n_joints > MAX_POLYTOPE_JOINTS:
        raise InputError(f"--set polytope supports up to {MAX_POLYTOPE_JOINTS} joints (up to 2 * 3^n_wheels linear "
                         f"programs and a vertex enumeration in n_a dimensions per pattern); {problem.source} has "
                         f"{task.snake.n_joints}: use --set static or --set ellipsoid")
    limits = _limits(args, task.snake.n_joints)
    system = ContactSystem.assemble(task, q, args.scenario)
    result = compute(args.set, system, args.map, args.pattern, **limits)
    names = coordinate_names(system, args.map)
    if args.plot:
        _plot(args, joints, task, q, system, result, names, limits)
        wrote(args.plot)
    out = result.to_dict()
    out["set"] = args.set
    out.update(map=args.map, scenario=args.scenario, coordinates=names)
    if args.set == "ellipsoid":
        out["pattern"] = args.pattern
    if args.json:
        return out
    lines = [f"{problem.name}: {args.set} of {args.map}, joints {joints.tolist()} deg, scenario {args.scenario}, "
             f"mu_s = {system.mu}", f"  coordinates: {', '.join(names)}",
             f"  dimension {out['dimension']}, volume {out['volume']:.6g}"
             + (f" ({out['note']})" if out["note"] else "")]
    if args.set == "ellipsoid":
        lines.append(f"  semi-axes {[float(f'{a:.6g}') for a in out['semi_axes']]}")
    else:
        lines.append(f"  {len(out['vertices'])} vertices:")
        lines += [f"    {[float(f'{x:.6g}') for x in v]}" for v in out["vertices"]]
    if "pieces" in out:
        lines.append(f"  union of {len(out['pieces'])} pieces: " + "; ".join(p["pattern"] for p in out["pieces"]))
    return "\n".join(lines)


def _plot(args, joints, task, q, system, result, names, limits):
    from ..plotting.wrenchsets import plot_wrench_sets

    entries = []
    for s in (1, 2, 3):
        if s == args.scenario:
            entries.append((f"scenario {s}", result, names))
            continue
        other = ContactSystem.assemble(task, q, s)
        try:
            entries.append((f"scenario {s}", compute(args.set, other, args.map, args.pattern, **limits),
                            coordinate_names(other, args.map)))
        except InputError:   # no ellipsoid in scenario 2 (piecewise affine)
            continue
    title = f"{args.set} of {args.map}, joints {joints.tolist()} deg, mu_s = {system.mu}"
    if args.set == "ellipsoid":
        title += f",\ncontact {args.pattern}: the image of the whole torque ellipsoid" + (
            " (reached where lambda_c >= 0)" if args.pattern == "active" else "")
    if limits:
        n_a = task.snake.n_joints
        hi = np.broadcast_to(limits["tau_max"], n_a)
        lo = np.broadcast_to(limits.get("tau_min", -hi), n_a)
        title += f",\n{lo.tolist()} <= tau <= {hi.tolist()} N m"
    plot_wrench_sets(entries, args.plot, title=title, highlight=f"scenario {args.scenario}",
                     colors={f"scenario {s}": f"C{s - 1}" for s in (1, 2, 3)})
