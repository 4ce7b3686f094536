"""``frictionwrench reproduce``: the paper's case study (Figs. 1(d)-(e), 2(a)-(e), sweeps, summary)."""

import numpy as np

from ..io.output import check_output_path
from ..studies import reproduce
from ._common import wrote
from ._progress import ProgressBar
from ._study import positive_int

#: joint values (deg) of ``--quick``: a smoke test, not the paper's grids
QUICK_GRIDS = {"2joint": np.arange(-135.0, 136.0, 45.0), "4joint": np.arange(-135.0, 136.0, 90.0)}


def add_parser(sub):
    p = sub.add_parser("reproduce", help="reproduce the paper's case study: figures, sweeps, summary.md")
    p.add_argument("--out", default="frictionwrench-reproduction", help="output folder (created if needed)")
    p.add_argument("--quick", action="store_true",
                   help="coarse grids (2 joints every 45 deg, 4 joints every 90 deg): a smoke test in seconds")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--workers", type=positive_int, help="worker processes of the scenario 2 sweeps (default: every "
                                                        "core)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def run(args):
    check_output_path(args.out, "--out", folder=True)
    progress = None
    if not args.no_progress:
        bar = ProgressBar()
        progress = lambda label, done, total: bar(done, total, label)  # noqa: E731
    ctx = reproduce(args.out, grids=QUICK_GRIDS if args.quick else None, progress=progress, workers=args.workers,
                    figure_worker=True)
    files = [str(f) for f in ctx.files]
    wrote(f"{len(files)} files to {ctx.out}/")
    if args.json:
        return {"out": str(ctx.out), "files": files, "timings": ctx.timings}
    steps = ", ".join(f"{k} {v:.1f} s" for k, v in ctx.timings.items() if k != "total")
    return (f"wrote {len(files)} files to {ctx.out}/ in {ctx.timings['total']:.1f} s ({steps}); "
            f"see {ctx.out / 'summary.md'}")
