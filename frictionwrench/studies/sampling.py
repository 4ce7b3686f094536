"""Configurations by index: a joint grid or a seeded sample of the joint range, generated per chunk.

A large study never holds its configurations: a source gives the joint angles (deg)
of configurations ``start .. stop - 1`` on demand, the same angles whatever the
chunks asked for (tested), so a chunk can be computed on any worker from its index
range alone.

* :class:`GridSource`: every combination of the per-joint values, the first joint
  slowest (the order of :func:`~frictionwrench.io.grid.grid_configurations`).
* :class:`SampleSource`: ``n`` points of a scrambled Sobol or Halton sequence
  (``scipy.stats.qmc``) or uniform random points, seeded, mapped onto the joint
  range of the problem: ``[grid] start .. stop`` for every joint (problem files have
  no other joint limits).
"""

import warnings

import numpy as np

from ..errors import InputError

#: the samplers of :class:`SampleSource`
SAMPLERS = ("sobol", "halton", "random")

#: points per block of the ``random`` sampler; block ``b`` is drawn from ``default_rng([seed, b])``
RANDOM_BLOCK = 4096

#: largest grid of a :class:`GridSource`: its indices are int64 (and ``len()`` a C ssize_t)
MAX_GRID = 2 ** 63 - 1


def spread(n, k):
    """At most ``k`` distinct indices spread evenly over ``0 .. n - 1``."""
    return np.unique(np.linspace(0, n - 1, min(k, n)).astype(np.int64))


def joint_limits(problem):
    """The joint range ``(lower, upper)`` (deg, each (n_a,)) of ``problem``: its grid's start and stop."""
    n_a = problem.task.snake.n_joints
    grid = np.asarray(problem.grid_deg, dtype=float)
    return np.full(n_a, grid.min()), np.full(n_a, grid.max())


class GridSource:
    """Every combination of ``values_deg`` (1-D, deg) for ``n_joints`` joints, the first joint slowest."""

    def __init__(self, values_deg, n_joints):
        values = np.asarray(values_deg, dtype=float)
        if values.ndim != 1 or values.size == 0 or not np.all(np.isfinite(values)):
            raise InputError(f"grid values must be a non-empty list of finite angles (deg), got {values_deg!r}")
        if isinstance(n_joints, bool) or not isinstance(n_joints, (int, np.integer)) or n_joints < 1:
            raise InputError(f"n_joints must be a positive integer, got {n_joints!r}")
        if values.size ** int(n_joints) > MAX_GRID:
            raise InputError(f"a grid of {values.size} values for each of {n_joints} joints has "
                             f"{values.size ** int(n_joints):.3g} configurations, more than can be indexed "
                             f"({MAX_GRID:.3g}): sample the joint range instead (--samples N)")
        self.values, self.n_joints = values, int(n_joints)

    def __len__(self):
        return self.values.size ** self.n_joints

    def configurations(self, start, stop):
        """Joint angles (deg), shape (stop - start, n_a), of configurations ``start .. stop - 1``."""
        if not 0 <= start <= stop <= len(self):
            raise InputError(f"grid range {start}..{stop} outside 0..{len(self)}")
        return self.at(np.arange(start, stop, dtype=np.int64))

    def at(self, indices):
        """Joint angles (deg) of the configurations with these indices."""
        idx = np.unravel_index(np.asarray(indices, dtype=np.int64), (self.values.size,) * self.n_joints)
        return np.stack([self.values[i] for i in idx], axis=1)

    def pilot(self, k):
        """``k`` configurations spread evenly over the grid (its first ones share their first joints)."""
        return self.at(spread(len(self), k))

    def spec(self):
        """JSON-ready description (recorded in the output's metadata and hashed into the chunk keys)."""
        return {"kind": "grid", "values_deg": [float(v) for v in self.values], "n_joints": self.n_joints}


class SampleSource:
    """``n`` seeded points of ``sampler`` in the box ``lower .. upper`` (deg, each (n_a,)).

    ``sobol`` and ``halton`` are scrambled with ``seed`` and reach point ``i`` without drawing
    the points before it (Sobol's ``fast_forward``; Halton's index ``num_generated``);
    ``random`` draws blocks of :data:`RANDOM_BLOCK` uniform points, block ``b`` from
    ``numpy.random.default_rng([seed, b])``.
    """

    def __init__(self, n, sampler, seed, lower, upper):
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise InputError(f"samples must be a positive integer, got {n!r}")
        if sampler not in SAMPLERS:
            raise InputError(f"sampler must be one of {SAMPLERS}, got {sampler!r}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise InputError(f"seed must be a non-negative integer, got {seed!r}")
        lower, upper = np.atleast_1d(np.asarray(lower, float)), np.atleast_1d(np.asarray(upper, float))
        if lower.shape != upper.shape or lower.ndim != 1 or not np.all(np.isfinite(lower) & np.isfinite(upper)) \
                or np.any(upper < lower):
            raise InputError(f"joint limits need finite lower <= upper of one shape, got {lower} and {upper}")
        self.n, self.sampler, self.seed, self.lower, self.upper = int(n), sampler, int(seed), lower, upper
        self.n_joints = lower.size

    def __len__(self):
        return self.n

    def configurations(self, start, stop):
        """Joint angles (deg), shape (stop - start, n_a), of samples ``start .. stop - 1``."""
        if not 0 <= start <= stop <= self.n:
            raise InputError(f"sample range {start}..{stop} outside 0..{self.n}")
        u = self._unit(start, stop)
        return self.lower + u * (self.upper - self.lower)

    def at(self, indices):
        """Joint angles (deg) of the samples with these (sorted or not) indices."""
        return np.vstack([self.configurations(int(i), int(i) + 1) for i in np.asarray(indices).ravel()])

    def _unit(self, start, stop):
        d = self.n_joints
        if self.sampler == "random":
            blocks = range(start // RANDOM_BLOCK, (stop - 1) // RANDOM_BLOCK + 1) if stop > start else []
            u = np.vstack([np.random.default_rng([self.seed, b]).random((RANDOM_BLOCK, d)) for b in blocks] or
                          [np.empty((0, d))])
            first = start - (start // RANDOM_BLOCK) * RANDOM_BLOCK
            return u[first:first + stop - start]
        engine = (qmc_engine(self.sampler))(d, scramble=True, rng=np.random.default_rng(self.seed))
        if start and self.sampler == "halton":
            # Halton's fast_forward draws and discards `start` points (memory and time O(start));
            # its points are the van der Corput digits of their index from num_generated on
            engine.num_generated = start
        elif start:
            engine.fast_forward(start)                # Sobol: Gray-code steps, no memory
        with warnings.catch_warnings():   # Sobol's note on powers of 2 concerns the balance of a prefix
            warnings.simplefilter("ignore", UserWarning)
            return engine.random(stop - start)

    def pilot(self, k):
        """The first ``k`` samples: a low-discrepancy (or uniform) sequence covers the range from its
        start, and reaching a far index can cost as much as drawing every point before it."""
        return self.configurations(0, min(k, self.n))

    def spec(self):
        """JSON-ready description (recorded in the output's metadata and hashed into the chunk keys)."""
        return {"kind": "samples", "sampler": self.sampler, "samples": self.n, "seed": self.seed,
                "lower_deg": self.lower.tolist(), "upper_deg": self.upper.tolist()}


def qmc_engine(name):
    """The ``scipy.stats.qmc`` class of a sampler name (``sobol``, ``halton``)."""
    from scipy.stats import qmc

    return {"sobol": qmc.Sobol, "halton": qmc.Halton}[name]


def problem_source(problem, *, grid_deg=None, samples=None, sampler="sobol", seed=0):
    """The configurations of a study: ``samples`` points of ``sampler`` in the joint range, else the
    grid (``grid_deg`` per joint, default the problem's)."""
    n_a = problem.task.snake.n_joints
    if samples is not None:
        if grid_deg is not None:
            raise InputError("give either grid values or samples, not both")
        return SampleSource(samples, sampler, seed, *joint_limits(problem))
    return GridSource(problem.grid_deg if grid_deg is None else grid_deg, n_a)


class SubsetSource:
    """The configurations of ``base`` with the given indices, in that order (a fixed subset of a grid)."""

    def __init__(self, base, indices):
        idx = np.asarray(indices, dtype=np.int64)
        if idx.ndim != 1 or idx.size == 0 or idx.min() < 0 or idx.max() >= len(base):
            raise InputError(f"subset indices must be a non-empty list within 0..{len(base) - 1}")
        self.base, self.indices, self.n_joints = base, idx, base.n_joints

    def __len__(self):
        return self.indices.size

    def configurations(self, start, stop):
        return self.base.at(self.indices[start:stop])

    def at(self, indices):
        return self.base.at(self.indices[np.asarray(indices, dtype=np.int64)])

    def pilot(self, k):
        return self.at(spread(len(self), k))

    def spec(self):
        import hashlib

        return {"kind": "subset", "base": self.base.spec(), "size": int(self.indices.size),
                "indices_sha256": hashlib.sha256(self.indices.tobytes()).hexdigest()}
