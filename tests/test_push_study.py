"""The study of the push after the first instant (frictionwrench/studies/push.py)."""

import numpy as np
import pytest

import frictionwrench as fw
from frictionwrench.studies.push import CRITERION, PushStudy, push_study, push_summary_lines, write_push_study
from frictionwrench.studies.sweep import sweep


@pytest.fixture(scope="module")
def small():
    problem = fw.load_problem("reyes2017")
    return problem, sweep(problem, 3, grid_deg=[-135.0, -45.0, 45.0, 135.0])


def test_each_row_is_its_own_simulation(small, tmp_path):
    problem, sw = small
    res = push_study(problem, sw, duration=0.1, dt=1e-3, chunk_size=5)
    k = 6
    q0 = problem.task.snake.configuration(np.radians(sw.joints_deg[k]))
    tr = fw.simulate(problem.task, q0, sw.tau_omega_max[k], 0.1, 1e-3, scenario=3)
    assert res.displacement[k] == tr.object_displacement()[-1]
    assert np.array_equal(res.final_pose[k], tr.object_pose[-1])
    # rho and the finding as stated
    from scipy.stats import spearmanr

    assert res.rho == spearmanr(res.omega_max, res.displacement).statistic
    assert res.finding == next((f for f, v in CRITERION.items() if res.rho >= v), "does not hold")
    text = "\n".join(push_summary_lines(res))
    assert f"{res.rho:.3f}" in text and res.finding in text
    csv, meta = write_push_study(res, tmp_path / "push.csv")
    assert csv.read_text().count("\n") == len(sw) + 1 and meta.is_file()


def test_the_chunking_does_not_change_the_table(small):
    problem, sw = small
    a = push_study(problem, sw, duration=0.05, dt=1e-3, chunk_size=3, workers=1)
    b = push_study(problem, sw, duration=0.05, dt=1e-3, chunk_size=16, workers=2)
    for name, col in a.columns().items():
        assert np.array_equal(col, b.columns()[name]), name


@pytest.mark.dask
@pytest.mark.slow
def test_on_a_local_dask_cluster_the_table_is_the_same(small):
    """Bit for bit is the property: the push study's table does not depend on where it is computed."""
    problem, sw = small
    a = push_study(problem, sw, duration=0.05, dt=1e-3, chunk_size=4)
    b = push_study(problem, sw, duration=0.05, dt=1e-3, chunk_size=4, scheduler="local", workers=2)
    for name, col in a.columns().items():
        assert np.array_equal(col, b.columns()[name]), name


def test_finding_thresholds():
    K = 5
    args = dict(joints_deg=np.zeros((K, 2)), com_r=np.ones(K), com_angle=np.zeros(K), tau=np.zeros((K, 2)),
                final_pose=np.zeros((K, 3)), contact_time=np.zeros(K), inside=np.zeros(K, bool), duration=0.5,
                dt=1e-3, scenario=2)
    omega = np.arange(K, dtype=float)
    assert PushStudy(omega_max=omega, displacement=omega ** 2, **args).finding == "holds"
    assert PushStudy(omega_max=omega, displacement=-omega, **args).finding == "does not hold"
    assert PushStudy(omega_max=omega, displacement=np.array([0, 1, 3, 2, 4.0]), **args).finding == "holds"
    assert PushStudy(omega_max=omega, displacement=np.array([1, 0, 3, 4, 2.0]), **args).finding == "holds partly"
