"""Moreau-Jean time stepping (frictionwrench/simulation): closed forms, the first instant, orders,
energy, invariance, and the two engines against each other."""

import numpy as np
import pytest

import frictionwrench as fw
from frictionwrench.model.shapes import Disk, Geometry, HalfPlane
from frictionwrench.simulation.batch import simulate_batch
from frictionwrench.simulation.trajectory import ENERGY_NAMES
from helpers import reyes_task

TAU = np.array([0.05, -0.02])


def fig1(task, base=(0.0, 0.0, 0.0)):
    return task.snake.configuration(np.radians([-135.0, -135.0]), base)


def order(dts, errors):
    """Least-squares slope of log(error) against log(dt)."""
    return float(np.polyfit(np.log(dts), np.log(errors), 1)[0])


@pytest.mark.parametrize("scenario", [1, 2, 3])
@pytest.mark.parametrize("mu_object", [0.0, 0.4])
def test_first_step_from_rest_is_the_instantaneous_problem(scenario, mu_object):
    """From rest the step's problem is the instantaneous one times dt: (v_1 - v_0) / dt = qddot to round-off."""
    task = reyes_task().with_mu_object(mu_object)
    q0 = fig1(task)
    sol = fw.solve_contact(fw.ContactSystem.assemble(task, q0, scenario), TAU)
    dt = 1e-3
    tr = fw.simulate(task, q0, TAU, dt, dt, scenario=scenario)
    scale = np.abs(sol.qdd).max()
    assert np.abs((tr.v[1] - tr.v[0]) / dt - sol.qdd).max() <= 1e-12 * scale
    assert np.abs(tr.object_velocity[1] / dt - sol.a_obj).max() <= 1e-12 * max(np.abs(sol.a_obj).max(), 1e-300)
    assert np.isclose(tr.lam[1, 0], sol.lam[0], rtol=1e-12, atol=0)


def test_first_step_is_the_mean_acceleration_up_to_order_dt_squared():
    """Against the mean acceleration over [0, dt] of a run 64 times finer the error is O(dt^2), not
    only O(dt): from rest d(qddot)/dt = 0 (M, the rows and h change with qdot, which is 0), so the
    mean acceleration over the first step is qddot(0) + O(dt^2). The measured order is 2."""
    task = reyes_task()
    q0 = fig1(task)
    dts = np.array([4e-3, 2e-3, 1e-3, 5e-4])
    errors = []
    for dt in dts:
        fine = fw.simulate(task, q0, TAU, dt, dt / 64)
        one = fw.simulate(task, q0, TAU, dt, dt)
        errors.append(np.abs((one.v[1] - fine.v[-1]) / dt).max())
    p = order(dts, errors)
    assert 1.9 <= p <= 2.1, (p, errors)


def test_object_sliding_on_coulomb_ground_stops_at_the_closed_form():
    """v0 away from the snake, friction mu_ground: stops after v0^2 / (2 mu g) in time v0 / (mu g)."""
    task = reyes_task()
    q0 = fig1(task)
    mu, g, v0 = 0.3, task.g, 0.2
    for dt in (1e-3, 2.5e-4):
        tr = fw.simulate(task, q0, np.zeros(2), 0.1, dt, scenario=1, geometry=Geometry(mu_ground=mu),
                         object_velocity=[0.0, v0, 0.0])
        speed = np.hypot(*tr.object_velocity[:, :2].T)
        stop = tr.t[np.argmax(speed <= 1e-12 * v0)]
        assert abs(stop - v0 / (mu * g)) <= dt
        assert abs(tr.object_displacement()[-1] - v0 ** 2 / (2 * mu * g)) <= v0 * dt
        assert np.all(speed[tr.t > stop] <= 1e-12 * v0)
        assert np.all(tr.states[tr.t > stop, -1] == 1)       # stuck on the ground


@pytest.mark.parametrize("scenario", [2, 3])
def test_wheels_below_their_bound_do_not_slip(scenario):
    """Ideal wheels (and bounded ones that stay inside their bound): the lateral velocity on the
    step's rows is zero to round-off at every step."""
    task = reyes_task(mu=5.0)
    tr = fw.simulate(task, fig1(task), TAU, 0.3, 1e-3, scenario=scenario)
    wheels = tr.states[1:, -3:-1]
    assert np.all(wheels == 1)                                   # stick throughout
    v_scale = np.abs(tr.v).max()
    assert np.abs(tr.wheel_slip).max() <= 1e-13 * v_scale


def _impact_push(dt, duration=0.3, theta=1.0):
    """A push with an impact and stick-slip: the object leaves slowly, braked by the ground; the
    snake, driven, catches it; the wheels stick and slide."""
    task = reyes_task(mu=0.1)
    return fw.simulate(task, fig1(task), [0.3, -0.1], duration, dt, geometry=Geometry(mu_ground=0.02),
                       object_velocity=[0.0, 0.02, 0.0], theta=theta)


def test_the_impact_push_has_an_impact_and_stick_slip():
    tr = _impact_push(1e-3)
    touching = tr.states[:, 0] != 0
    assert not touching[1:5].any() and touching.any()            # separated first, then a contact
    wheel_states = set(np.unique(tr.states[1:, -3:-1]))
    assert 1 in wheel_states and wheel_states & {2, 3}


def test_convergence_in_dt_at_order_one():
    ref = _impact_push(1e-3 / 32)
    dts = np.array([4e-3, 2e-3, 1e-3, 5e-4])
    errors = [np.abs(_impact_push(dt).object_pose[-1] - ref.object_pose[-1])[:2].max() for dt in dts]
    p = order(dts, errors)
    assert np.all(np.diff(errors) < 0)
    assert p >= 0.8, (p, errors)


def test_energy_balance_closes_to_round_off_with_torques():
    for theta in (1.0, 0.5, 0.7):
        tr = _impact_push(1e-3, theta=theta)
        scale = np.abs(tr.energy).max()
        assert np.abs(tr.energy_balance).max() <= 1e-12 * scale
        assert tr.energy[-1, ENERGY_NAMES.index("dissipated")] > 0
        scheme = tr.energy[:, ENERGY_NAMES.index("scheme")]
        assert (scheme[-1] == 0) == (theta == 0.5) and np.all(np.diff(scheme) >= 0)


@pytest.mark.parametrize("scenario", [1, 2, 3])
def test_kinetic_energy_never_increases_without_torques_but_by_the_velocity_terms(scenario):
    """No torques, the object thrown at the snake: the contacts, the wheels and the scheme only
    dissipate, so a step raises T by at most minus the error of its explicit velocity terms (the energy's
    last column, which is O(dt) over a run); the whole run loses energy."""
    task = reyes_task()
    tr = fw.simulate(task, fig1(task), np.zeros(2), 0.5, 1e-3, scenario=scenario, object_velocity=[0.02, -0.1, 0.3])
    E = tr.energy
    rise = np.diff(E[:, 0]) + np.diff(E[:, ENERGY_NAMES.index("velocity_terms")])
    assert np.all(rise <= 1e-14 * E[0, 0])
    assert np.all(np.diff(E[:, ENERGY_NAMES.index("dissipated")]) >= -1e-14 * E[0, 0])
    assert E[-1, 0] < 0.99 * E[0, 0]


def test_the_velocity_terms_error_is_order_dt():
    """A spinning snake, no torques: the velocity terms' energy error over the run halves with dt."""
    task = reyes_task()
    v0 = np.array([0.0, 0.3, 1.0, -2.0, 1.5])
    errors = []
    for dt in (2e-3, 1e-3, 5e-4):
        tr = fw.simulate(task, fig1(task), np.zeros(2), 0.4, dt, v0=v0)
        E = tr.energy
        rise = np.diff(E[:, 0]) + np.diff(E[:, ENERGY_NAMES.index("velocity_terms")])
        assert np.all(rise <= 1e-13 * E[0, 0])
        errors.append(abs(E[-1, ENERGY_NAMES.index("velocity_terms")]))
    assert 0.8 <= order([2e-3, 1e-3, 5e-4], errors) <= 1.2, errors


def test_a_moved_and_rotated_pose_gives_the_moved_and_rotated_trajectory():
    task = reyes_task()
    base = (0.3, -0.7, 1.1)
    a = fw.simulate(task, fig1(task), TAU, 0.3, 1e-3)
    b = fw.simulate(task, fig1(task, base), TAU, 0.3, 1e-3)
    c, s = np.cos(base[2]), np.sin(base[2])
    Rm = np.array([[c, -s], [s, c]])
    assert np.allclose(b.object_pose[:, :2], a.object_pose[:, :2] @ Rm.T + base[:2], rtol=0, atol=1e-12)
    assert np.allclose(b.object_pose[:, 2], a.object_pose[:, 2] + base[2], rtol=0, atol=1e-12)
    assert np.allclose(b.q[:, 3:], a.q[:, 3:], rtol=0, atol=1e-12)
    assert np.allclose(b.lam, a.lam, rtol=0, atol=1e-10 * np.abs(a.lam).max())
    assert np.allclose(b.energy, a.energy, rtol=0, atol=1e-12 * np.abs(a.energy).max())


@pytest.mark.parametrize("mu_object, mu_wall", [(0.0, 0.0), (0.5, 0.0), (0.0, 0.3)])
def test_compiled_and_reference_engines_agree(mu_object, mu_wall):
    """The same steps solved by the compiled solver and by solve_box_lcp / solve_mixed. (With Coulomb
    friction a step's problem may have several solutions; these runs have one.)"""
    task = reyes_task().with_mu_object(mu_object)
    geometry = Geometry(Disk(0.1), 0.005, (HalfPlane((0.0, -0.12), (0.0, 1.0), mu=mu_wall),))
    kw = dict(geometry=geometry, v0=[0.0, -0.2, 0.5, 0.0, 0.0])
    a = fw.simulate(task, fig1(task), TAU, 0.3, 1e-3, **kw)
    b = fw.simulate(task, fig1(task), TAU, 0.3, 1e-3, engine="reference", **kw)
    assert np.abs(a.q - b.q).max() <= 1e-9
    assert np.abs(a.object_pose - b.object_pose).max() <= 1e-9
    assert (a.states != 0).any(axis=0)[task.snake.n_links:].any()      # the half-plane was touched


def test_restitution_reverses_the_normal_velocity():
    """Object thrown at a free snake (scenario 1): with e the relative normal velocity goes from -u to e u."""
    task = reyes_task()
    for e in (0.0, 0.5, 1.0):
        tr = fw.simulate(task, fig1(task), np.zeros(2), 2e-3, 1e-3, scenario=1, restitution=e,
                         object_velocity=[0.0, -0.1, 0.0])
        n = np.array([0.0, 1.0])                      # the contact normal of link 1, from the snake to the object
        J = task.snake.point_jacobian(tr.q[0], 0, 0.075)
        before = n @ (tr.object_velocity[0, :2] - J @ tr.v[0])
        after = n @ (tr.object_velocity[1, :2] - J @ tr.v[1])
        assert np.isclose(after, -e * before, rtol=1e-12, atol=1e-15)


def test_torques_as_table_and_callable_equal_the_constant():
    """Bit for bit is the property: three ways to give the same torques give the same run."""
    task = reyes_task()
    q0 = fig1(task)
    a = fw.simulate(task, q0, TAU, 0.1, 1e-3)
    b = fw.simulate(task, q0, (np.array([0.0, 1.0]), np.array([TAU, TAU])), 0.1, 1e-3)
    c = fw.simulate(task, q0, lambda t, q, v: TAU, 0.1, 1e-3)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.q, c.q)
    ramp = fw.simulate(task, q0, np.array([[0.0, 0.0, 0.0], [0.1, *(2 * TAU)]]), 0.1, 1e-3)
    half = fw.simulate(task, q0, lambda t, q, v: 20 * t * TAU, 0.1, 1e-3)
    assert np.abs(ramp.q - half.q).max() <= 1e-14


def test_batch_members_equal_single_runs_on_both_engines():
    """Bit for bit is the property: a batch of runs is its runs, on either engine."""
    task = reyes_task()
    rng = np.random.default_rng(5)
    Q = np.array([task.snake.configuration(rng.uniform(-2.3, 2.3, 2)) for _ in range(6)])
    mus = rng.uniform(0.05, 0.5, 6)
    torques = [rng.normal(scale=0.05, size=2) for _ in range(6)]
    A = simulate_batch(task, Q, torques, 0.1, 1e-3, mu=mus)
    B = simulate_batch(task, Q, torques, 0.1, 1e-3, mu=mus, engine="reference")
    for k in range(6):
        one = fw.simulate(task.with_(mu=mus[k]), Q[k], torques[k], 0.1, 1e-3)
        assert np.array_equal(A[k].q, one.q)
        assert np.abs(B[k].q - one.q).max() <= 1e-12


def test_bad_inputs_name_the_argument():
    task = reyes_task()
    q0 = fig1(task)
    for kw, word in [(dict(theta=0.3), "theta"), (dict(restitution=2.0), "restitution"),
                     (dict(engine="rk4"), "engine"), (dict(record_every=7), "record_every")]:
        with pytest.raises(fw.InputError, match=word):
            fw.simulate(task, q0, TAU, 0.1, 1e-3, **kw)
    with pytest.raises(fw.InputError, match="whole number"):
        fw.simulate(task, q0, TAU, 0.1, 3e-3)
    with pytest.raises(fw.InputError, match="torques"):
        fw.simulate(task, q0, [1.0, 2.0, 3.0], 0.1, 1e-3)
    with pytest.raises(fw.InputError, match="callable"):
        fw.simulate(task, q0, lambda t, q, v: [1.0], 0.1, 1e-3)


def test_an_obstacle_contact_becomes_a_post_and_the_first_step_matches():
    """A task whose second contact touches a fixed obstacle (docs/model.md section 9): the simulation
    stands a post there, and its first step from rest is the instantaneous answer (with friction)."""
    from frictionwrench import Contact

    task = reyes_task().with_(contacts=(Contact(0, 0.075, 1), Contact(2, 0.1, -1, "obstacle", 0.4)))
    q0 = fig1(task)
    sol = fw.solve_contact(fw.ContactSystem.assemble(task, q0, 2), TAU)
    tr = fw.simulate(task, q0, TAU, 1e-3, 1e-3)
    assert np.abs((tr.v[1] - tr.v[0]) / 1e-3 - sol.qdd).max() <= 1e-11 * np.abs(sol.qdd).max()


def test_a_box_lies_flat_on_the_link_and_is_pushed_at_two_corners():
    """A box of side 0.1 m along the 0.15 m contact link touches it at its two near corners; the first
    step equals the instantaneous problem of those two contacts."""
    from frictionwrench import Box, Contact

    task = reyes_task()
    q0 = fig1(task)
    tr = fw.simulate(task, q0, TAU, 1e-3, 1e-3, geometry=Geometry(Box((0.1, 0.2))))
    names = [n for n, s in zip(tr.state_names, tr.states[1]) if s != 0]
    assert names == ["link 1 object vertex 3", "link 1 object vertex 4", "wheel 2", "wheel 3"]
    two = task.with_(contacts=(Contact(0, 0.025, 1), Contact(0, 0.125, 1)))
    two = two.with_(obj=fw.RigidObject(task.obj.mass, task.obj.inertia, (0.05, 0.1)))
    sol = fw.solve_contact(fw.ContactSystem.assemble(two, q0, 2), TAU)
    assert np.abs((tr.v[1] - tr.v[0]) / 1e-3 - sol.qdd).max() <= 1e-11 * np.abs(sol.qdd).max()


def test_a_step_nobody_solves_raises_with_its_residual():
    """An unreachable acceptance (tol = 1e-40): the compiled step hands the step to the reference
    solvers, which fail it too; the error names the step and the residual, nothing is returned."""
    task = reyes_task()
    with pytest.raises(fw.SolverError, match=r"step \d+ .*residual") as err:
        fw.simulate(task, fig1(task), TAU, 0.01, 1e-3, tol=1e-40)
    assert err.value.residual > 0
