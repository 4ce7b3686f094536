"""The result of a simulation: arrays over time, a JSON summary and a table for Parquet or CSV.

docs/simulation.md, section 5. Row ``j`` is the time ``t[j]``: the state after the step ending
then (row 0: the initial state) and the forces of that step (row 0: zero). Frames {N}; units SI.
"""

from dataclasses import dataclass, field

import numpy as np

from ._loop import ACTIVE, DISSIPATED, KINETIC, SCHEME, SEPARATED, SLIDE_NEG, SLIDE_POS, STICK, VELOCITY_TERMS, WORK

#: text of the state codes in :attr:`Trajectory.states`
STATE_NAMES = {SEPARATED: "separated", STICK: "stick", SLIDE_POS: "slide+", SLIDE_NEG: "slide-", ACTIVE: "active"}
#: columns of :attr:`Trajectory.energy`
ENERGY_NAMES = ("kinetic", "work", "dissipated", "scheme", "velocity_terms")


@dataclass
class Trajectory:
    """A simulated push.

    Attributes
    ----------
    t : (T,) s
    q, v : (T, n_s) the snake's coordinates and velocities (m, rad; m/s, rad/s)
    object_pose, object_velocity : (T, 3) the object's COM and angle in {N} (m, m, rad), its twist
    lam : (T, n_lam) forces of each step (impulse / dt, N): per slot its normal and tangential
        force, then each wheel's lateral force, then the object's ground friction (x, y);
        :attr:`lam_names` names them
    states : (T, n_slots + n_w + 1) int8 state codes (:data:`STATE_NAMES`) of the slots, the wheels,
        the object's ground contact; :attr:`state_names` names them
    wheel_slip : (T, n_w) lateral velocity ``t_k . v_k`` (m/s) of each wheel on the rows of its step
    energy : (T, 5) J: kinetic ``T``; cumulative work of the torques and ``f_obj``; dissipated at the
        contacts; dissipated by the scheme ``(theta - 1/2) ||dv||^2``; the error of the velocity terms
        (docs/simulation.md section 4). :attr:`energy_balance` is their closure.
    residual : (T,) the contact problem's residual of each step (dimensionless, per block)
    scene : the :class:`~frictionwrench.simulation.scene.Scene`
    options : dict of the run (dt, theta, scenario, ...)
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    object_pose: np.ndarray
    object_velocity: np.ndarray
    lam: np.ndarray
    states: np.ndarray
    wheel_slip: np.ndarray
    energy: np.ndarray
    residual: np.ndarray
    scene: object
    options: dict = field(default_factory=dict)

    @property
    def lam_names(self):
        slots = [f"{s} {k}" for s in self.scene.slot_names() for k in ("n", "t")]
        wheels = [f"wheel {int(k) + 1}" for k in self.scene.wheels[:, 0]]
        return slots + wheels + ["ground x", "ground y"]

    @property
    def state_names(self):
        return self.scene.slot_names() + [f"wheel {int(k) + 1}" for k in self.scene.wheels[:, 0]] + ["ground"]

    @property
    def energy_balance(self):
        """``work - (T - T_0) - dissipated - scheme - velocity_terms`` (J, (T,)): zero to round-off."""
        E = self.energy
        return E[:, WORK] - (E[:, KINETIC] - E[0, KINETIC]) - E[:, DISSIPATED] - E[:, SCHEME] - E[:, VELOCITY_TERMS]

    def object_displacement(self):
        """Distance (m) of the object's COM from its start, (T,)."""
        return np.hypot(*(self.object_pose[:, :2] - self.object_pose[0, :2]).T)

    def contact_time(self):
        """Time (s) during which some link touched the object (a closed row with a force)."""
        object_slots = [i for i, name in enumerate(self.scene.slot_names()) if " object" in name]
        touching = np.zeros(len(self.t), bool)
        if object_slots:
            touching = np.any(self.states[:, object_slots] != SEPARATED, axis=1)
        dt = self.t[1] - self.t[0] if len(self.t) > 1 else 0.0
        return float(np.count_nonzero(touching[1:]) * dt)

    def largest_rotation_per_step(self):
        """The largest angle (deg) a link turns in one step: the velocity terms are explicit, so a run is
        accurate while this stays small (a degree or two); large values ask for a smaller dt."""
        if len(self.t) < 2:
            return 0.0
        theta = self.q[:, 2:3] + np.concatenate([np.zeros((len(self.t), 1)), np.cumsum(self.q[:, 3:], 1)], 1)
        per_row = np.abs(np.diff(theta, axis=0)).max()
        return float(np.degrees(per_row) / self.options.get("record_every", 1))

    def summary(self):
        """JSON-ready summary: the final object pose, the largest wheel slip, the contact time, energies."""
        E = self.energy
        scale = max(np.abs(E[:, :5]).max(), 1e-300)
        return {
            "final_time": float(self.t[-1]),
            "steps": int(self.options.get("steps", len(self.t) - 1)),
            "final_object_pose": {"x": float(self.object_pose[-1, 0]), "y": float(self.object_pose[-1, 1]),
                                  "angle_deg": float(np.degrees(self.object_pose[-1, 2]))},
            "object_displacement": float(self.object_displacement()[-1]),
            "largest_wheel_slip": float(np.abs(self.wheel_slip).max(initial=0.0)),
            "contact_time": self.contact_time(),
            "energy": {"kinetic_initial": float(E[0, KINETIC]), "kinetic_final": float(E[-1, KINETIC]),
                       "work": float(E[-1, WORK]), "dissipated": float(E[-1, DISSIPATED]),
                       "scheme": float(E[-1, SCHEME]), "velocity_terms": float(E[-1, VELOCITY_TERMS]),
                       "balance_error": float(np.abs(self.energy_balance).max()),
                       "balance_error_relative": float(np.abs(self.energy_balance).max() / scale)},
            "largest_residual": float(self.residual.max(initial=0.0)),
            "largest_rotation_per_step_deg": self.largest_rotation_per_step(),
            "options": self.options,
        }

    def columns(self):
        """The table: name -> (T,) array (states as their codes)."""
        cols = {"t": self.t}
        for a in range(self.q.shape[1]):
            cols[f"q{a}"] = self.q[:, a]
        for a in range(self.v.shape[1]):
            cols[f"v{a}"] = self.v[:, a]
        for k, name in enumerate(("x", "y", "angle")):
            cols[f"object_{name}"] = self.object_pose[:, k]
            cols[f"object_v{name}"] = self.object_velocity[:, k]
        for name, col in zip(self.lam_names, self.lam.T):
            cols[f"lam {name}"] = col
        for name, col in zip(self.state_names, self.states.T):
            cols[f"state {name}"] = col.astype(float)
        for k, col in enumerate(self.wheel_slip.T):
            cols[f"slip wheel {int(self.scene.wheels[k, 0]) + 1}"] = col
        for name, col in zip(ENERGY_NAMES, self.energy.T):
            cols[f"energy {name}"] = col
        cols["residual"] = self.residual
        return cols
