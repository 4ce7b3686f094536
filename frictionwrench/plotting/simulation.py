"""Figures of a simulated push (docs/simulation.md): an animation and a summary plot.

The animation draws, per frame, the snake (its links, the wheels as green squares), the
object's outline, the contact forces at the contacts (arrows on the object, scaled to the largest
force of the run) and the wheels' lateral forces (arrows at the wheels), with the time. ``.gif`` is
written by Pillow (matplotlib's dependency), ``.mp4`` by ffmpeg where it is installed.
"""

import os
import shutil
from pathlib import Path

import numpy as np

from ..errors import InputError, MissingDependency
from ..io.output import atomic_path
from .canvas import new_figure, save

ANIMATION_FORMATS = (".gif", ".mp4")


def check_animation_path(path, name="--animate"):
    """``path`` with a suffix of :data:`ANIMATION_FORMATS` (``.mp4`` only where ffmpeg is found)."""
    path = Path(path)
    if path.suffix.lower() not in ANIMATION_FORMATS:
        raise InputError(f"{name} {str(path)!r} needs the suffix .gif or .mp4")
    if path.suffix.lower() == ".mp4" and shutil.which("ffmpeg") is None:
        raise MissingDependency(f"{name} {str(path)!r}: .mp4 needs ffmpeg on PATH (apt-get install ffmpeg); "
                                "or write a .gif")
    return path


def _outline(traj, j):
    """The object's outline (m, ..., 2) at row j, from its pose and the scene's shape."""
    body = traj.scene.body
    x, y, a = traj.object_pose[j]
    ca, sa = np.cos(a), np.sin(a)
    cx, cy = x + ca * body[5] - sa * body[6], y + sa * body[5] + ca * body[6]
    if int(body[2]) == 0:
        s = np.linspace(0, 2 * np.pi, 61)
        return np.stack([cx + body[3] * np.cos(s), cy + body[3] * np.sin(s)], 1)
    local = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1], [1, 1]]) * body[3:5]
    return np.stack([cx + ca * local[:, 0] - sa * local[:, 1], cy + sa * local[:, 0] + ca * local[:, 1]], 1)


def _limits(traj):
    snake = traj.scene.task.snake
    pts = np.concatenate([snake.joint_positions(traj.q[::max(1, len(traj.t) // 50)]).reshape(-1, 2),
                          np.concatenate([_outline(traj, j) for j in (0, len(traj.t) - 1)])])
    lo, hi = pts.min(0), pts.max(0)
    pad = 0.1 * max(hi - lo) + 0.02
    return lo - pad, hi + pad


def animate(traj, path, fps=25, duration=None, dpi=80):
    """Write the animation of ``traj`` to ``path`` (.gif or .mp4); ``duration`` (s of video) or
    one frame per ``1 / fps`` s of simulated time (at most 400 frames)."""
    path = check_animation_path(path, "path")
    from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter

    from ..simulation.frames import contact_arrows, force_scale, snake_points

    T = len(traj.t)
    frames = min(400, max(2, int(round((traj.t[-1] - traj.t[0]) * fps)) + 1 if duration is None
                          else int(duration * fps)))
    rows = np.unique(np.linspace(0, T - 1, frames).round().astype(int))
    fig = new_figure(5.0, 5.0)
    ax = fig.add_subplot()
    lo, hi = _limits(traj)
    scale = force_scale(traj, 0.25 * max(hi - lo))
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    (links,) = ax.plot([], [], "-o", color="tab:blue", lw=3, ms=3)
    (wheels,) = ax.plot([], [], "s", color="tab:green", ms=5)
    (outline,) = ax.plot([], [], "-", color="tab:gray", lw=1.5)
    (trace,) = ax.plot([], [], ":", color="tab:gray", lw=0.8)
    title = ax.set_title("")
    arrows = []

    def draw(j):
        for a in arrows:
            a.remove()
        arrows.clear()
        pts = snake_points(traj, j)
        links.set_data(pts["links"][:, 0], pts["links"][:, 1])
        wheels.set_data(pts["wheels"][:, 0], pts["wheels"][:, 1])
        o = _outline(traj, j)
        outline.set_data(o[:, 0], o[:, 1])
        trace.set_data(traj.object_pose[:j + 1, 0], traj.object_pose[:j + 1, 1])
        for (x, y, fx, fy), colour in contact_arrows(traj, j):
            if fx or fy:
                arrows.append(ax.arrow(x, y, fx * scale, fy * scale, color=colour, width=0.002,
                                       length_includes_head=True))
        title.set_text(f"t = {traj.t[j]:.3f} s")
        return [links, wheels, outline, trace, title, *arrows]

    anim = FuncAnimation(fig, draw, frames=rows, blit=False)
    writer = PillowWriter(fps=fps) if path.suffix.lower() == ".gif" else FFMpegWriter(fps=fps)
    with atomic_path(path) as tmp:
        named = Path(f"{tmp}{path.suffix}")        # the writers take the format from the suffix
        try:
            anim.save(named, writer=writer, dpi=dpi)
            os.replace(named, tmp)
        finally:
            named.unlink(missing_ok=True)
    return path


def plot_trajectory(traj, path):
    """Three panels over time: the object's displacement, each wheel's lateral slip, the energies."""
    fig = new_figure(6.0, 7.0)
    ax1, ax2, ax3 = fig.subplots(3, 1, sharex=True)
    d = traj.object_pose[:, :2] - traj.object_pose[0, :2]
    ax1.plot(traj.t, d[:, 0] * 1e3, label="x")
    ax1.plot(traj.t, d[:, 1] * 1e3, label="y")
    ax1.plot(traj.t, traj.object_displacement() * 1e3, "k", label="|d|")
    ax1.set_ylabel("object displacement (mm)")
    ax1.legend(loc="best", fontsize="small")
    for k, col in enumerate(traj.wheel_slip.T):
        ax2.plot(traj.t, col * 1e3, label=f"wheel {int(traj.scene.wheels[k, 0]) + 1}")
    ax2.set_ylabel("lateral slip (mm/s)")
    if traj.wheel_slip.shape[1]:
        ax2.legend(loc="best", fontsize="small")
    from ..simulation.trajectory import ENERGY_NAMES

    E = traj.energy
    for k, name in enumerate(ENERGY_NAMES):
        ax3.plot(traj.t, E[:, k] * 1e3, label=name.replace("_", " "))
    ax3.set_ylabel("energy (mJ)")
    ax3.set_xlabel("t (s)")
    ax3.legend(loc="best", fontsize="small")
    return save(fig, path)
