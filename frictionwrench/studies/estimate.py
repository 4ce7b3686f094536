"""The time a sweep or a study will take, from a pilot run on a few of its configurations: the
command line's estimates before a long run (``--max-time``, ``--yes``)."""

import time
from dataclasses import dataclass

from .sampling import GridSource
from .sweep import sweep


@dataclass(frozen=True)
class Pilot:
    """The cost of a sweep in one process, from a pilot: ``per_call`` (s) for each chunk (assembly,
    the method's set-up) plus ``per_configuration`` (s) for each configuration in it."""

    per_call: float
    per_configuration: float

    def seconds(self, n, chunk_size, processes=1, start=0.0):
        """Estimated wall time (s) of ``n`` configurations in chunks of ``chunk_size`` shared by
        ``processes`` processes that take ``start`` s to start."""
        chunks = -(-n // chunk_size)
        share = min(processes, chunks)
        return (chunks * self.per_call + n * self.per_configuration) / max(1, share) + (start if share > 1 else 0.0)


#: configurations of a pilot (at most; a sixteenth of a smaller source), and the calls they are split
#: into for the per-call cost
PILOT_SIZE, PILOT_SPLIT = 128, 4


def pilot(problem, scenario, *, mu=None, source=None):
    """The :class:`Pilot` cost of ``problem``'s sweep, timed on :data:`PILOT_SIZE` configurations of
    ``source`` spread over it (:meth:`GridSource.pilot`): once in one call (``a + K b``) and once in
    :data:`PILOT_SPLIT` calls (``PILOT_SPLIT a + K b``), so the configurations' own costs, which vary
    between postures, cancel. A quarter of them is computed first, untimed (the kernels' compile or
    load); everything runs compiled (a pilot must not run the interpreted path that a process's first
    small batches take, which a whole run does not)."""
    from ..solvers import compiled

    source = GridSource(problem.grid_deg, problem.task.snake.n_joints) if source is None else source
    configurations = source.pilot(min(PILOT_SIZE, max(4 * PILOT_SPLIT, len(source) // 16)))
    k = len(configurations)
    split = min(PILOT_SPLIT, k)
    run = lambda part: compiled(sweep, problem, scenario, mu=mu, configurations=part)  # noqa: E731
    run(configurations[::split])
    t = time.perf_counter()
    run(configurations)
    whole = time.perf_counter() - t
    t = time.perf_counter()
    for i in range(split):
        run(configurations[i::split])
    parts = time.perf_counter() - t
    per_call = max(parts - whole, 0.0) / (split - 1) if split > 1 else 0.0
    return Pilot(per_call, max(whole - per_call, 0.0) / k)
