"""Configuration sources: grids and samples by index, seeded, inside the joint range, chunk independent."""

import numpy as np
import pytest
from scipy.stats import qmc

import frictionwrench as fw
from frictionwrench.errors import InputError
from frictionwrench.io.grid import grid_configurations
from frictionwrench.studies.sampling import RANDOM_BLOCK, GridSource, SampleSource, joint_limits, problem_source


def test_grid_source_is_the_grid_in_any_chunks():
    values = [-120.0, -10.0, 0.5, 77.0, 135.0]
    full = grid_configurations(values, 3)
    src = GridSource(values, 3)
    assert len(src) == len(full) == 125
    np.testing.assert_array_equal(np.vstack([src.configurations(a, min(a + 7, 125)) for a in range(0, 125, 7)]),
                                  full)
    np.testing.assert_array_equal(src.at([124, 0, 31]), full[[124, 0, 31]])


@pytest.mark.parametrize("engine, name", [(qmc.Sobol, "sobol"), (qmc.Halton, "halton")])
def test_qmc_samples_are_scipy_sequences_by_index(engine, name):
    """Chunks reached by fast_forward are the scrambled sequence drawn in one go by scipy."""
    lo, hi = np.array([-135.0, -90.0, 0.0]), np.array([135.0, 90.0, 10.0])
    with pytest.warns(UserWarning) if name == "sobol" else _nothing():
        u = engine(3, scramble=True, rng=np.random.default_rng(7)).random(100)
    src = SampleSource(100, name, 7, lo, hi)
    chunks = np.vstack([src.configurations(a, min(a + 13, 100)) for a in range(0, 100, 13)])
    np.testing.assert_allclose(chunks, lo + u * (hi - lo), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(src.at([99, 5]), chunks[[99, 5]])


class _nothing:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def test_random_samples_by_block_and_uniform():
    src = SampleSource(3 * RANDOM_BLOCK, "random", 11, [-135.0] * 2, [135.0] * 2)
    whole = src.configurations(0, len(src))
    parts = np.vstack([src.configurations(a, min(a + 1000, len(src))) for a in range(0, len(src), 1000)])
    np.testing.assert_array_equal(parts, whole)
    # uniform on the box: the mean of 12288 points lies within 4 standard errors of the centre
    assert np.all(np.abs(whole.mean(axis=0)) < 4 * 270 / np.sqrt(12 * len(whole)))
    u = (whole + 135) / 270
    sobol = (SampleSource(1024, "sobol", 11, [-135.0] * 2, [135.0] * 2).configurations(0, 1024) + 135) / 270
    assert qmc.discrepancy(sobol) < qmc.discrepancy(u[:1024])   # the quasi-random points are more even


@pytest.mark.parametrize("sampler", ["sobol", "halton", "random"])
def test_samples_seeded_and_inside_the_joint_range(sampler):
    p = fw.load_problem("reyes2017_4joint")
    lo, hi = joint_limits(p)
    np.testing.assert_array_equal(lo, [-135.0] * 4)
    np.testing.assert_array_equal(hi, [135.0] * 4)
    a = problem_source(p, samples=500, sampler=sampler, seed=3).configurations(0, 500)
    b = problem_source(p, samples=500, sampler=sampler, seed=3).configurations(0, 500)
    c = problem_source(p, samples=500, sampler=sampler, seed=4).configurations(0, 500)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    assert a.shape == (500, 4) and np.all((a >= lo) & (a <= hi))
    assert np.all(a.min(axis=0) < -120) and np.all(a.max(axis=0) > 120)   # the samples fill the range


@pytest.mark.parametrize("kwargs, word", [({"n": 0}, "samples"), ({"sampler": "lhs"}, "sampler"),
                                          ({"seed": -1}, "seed"), ({"lower": [1.0], "upper": [0.0]}, "limits")])
def test_bad_sampler_arguments(kwargs, word):
    args = {"n": 10, "sampler": "sobol", "seed": 0, "lower": [0.0], "upper": [1.0], **kwargs}
    with pytest.raises(InputError, match=word):
        SampleSource(**args)


def test_grid_beyond_int64_indices_is_refused():
    """A 16-link file's default grid (28^15 configurations): an InputError, not an OverflowError."""
    values = np.arange(-135.0, 136.0, 10.0)
    with pytest.raises(InputError, match="--samples"):
        GridSource(values, 15)
    g = GridSource(values, 13)                     # 28^13 = 6.5e18 < 2^63
    assert len(g) == 28 ** 13
    np.testing.assert_array_equal(g.configurations(len(g) - 1, len(g)), [[135.0] * 13])
    with pytest.raises(InputError, match="outside"):
        g.configurations(len(g) - 1, len(g) + 1)


def test_a_late_halton_chunk_does_not_draw_the_points_before_it():
    """Chunk 500,000 of a Halton sample: the scipy sequence's points, in memory O(chunk)."""
    import tracemalloc

    start = 500_000
    want = qmc.Halton(2, scramble=True, rng=np.random.default_rng(4)).random(start + 3)[start:]
    src = SampleSource(start + 3, "halton", 4, [0.0, 0.0], [1.0, 1.0])
    tracemalloc.start()
    try:
        got = src.configurations(start, start + 3)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-15)
    assert peak < 1e6      # drawing the 500,000 points before it: 8 MB and more
