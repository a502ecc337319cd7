"""Figures of the high-level learning (paper Fig. 9), as matplotlib Figures.

The functions return a Figure and save nothing (the pipeline saves it);
matplotlib is imported lazily with the non-interactive Agg backend.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfd.app.figures.style import SIGMAS
from lfd.online.reproduction import gripper_command
from lfd.types import Task

_KIND_COLOURS = {
    "approach": "#9ecae1",
    "grasp": "#31a354",
    "carry": "#fdae6b",
    "release": "#de2d26",
    "retreat": "#bcbddc",
}


def figure_gripper_mapping(task: Task, arm: str, dim: int = 2) -> Any:
    """The gripper status mapped onto the learned trajectory of one dimension (Z by default).

    Parameters
    ----------
    task : Task
    arm : str
    dim : int
        Pose dimension to draw (0..6: x, y, z, qx, qy, qz, qw).

    Returns
    -------
    matplotlib.figure.Figure
        Top: the learned trajectory with the action ranges shaded and the grasp
        (green) and release (red) points marked. Bottom: the gripper status.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    traj = task.arms[arm].trajectory
    t, y = traj.t, traj.pose[:, dim]
    closed = gripper_command(task, arm)
    fig = Figure(figsize=(7.0, 4.2), layout="constrained")
    ax, ax_g = fig.subplots(2, 1, sharex=True, height_ratios=(3, 1))
    std = np.sqrt(np.maximum(traj.covariance[:, dim, dim], 0.0))
    ax.fill_between(t, y - SIGMAS * std, y + SIGMAS * std, color="0.85", label=f"GMR ±{SIGMAS} σ")
    ax.plot(t, y, color="k", lw=1.5, label="learned trajectory")
    shown: set[str] = set()
    for a in task.actions:
        if a.arm != arm or a.stop <= a.start:
            continue
        lo, hi = t[a.start], t[min(a.stop, len(t) - 1)]
        colour = _KIND_COLOURS.get(a.kind, "0.9")
        ax.axvspan(lo, hi, color=colour, alpha=0.35, lw=0, label=None if a.kind in shown else a.kind)
        shown.add(a.kind)
        if a.kind in ("grasp", "release"):
            ax.plot(t[a.start], y[a.start], "o", color=colour, ms=8)
            ax.annotate(
                f"{a.kind}\n{a.object_id}",
                (t[a.start], y[a.start]),
                textcoords="offset points",
                xytext=(6, 8),
                fontsize=7,
            )
    name = ("X", "Y", "Z", "qx", "qy", "qz", "qw")[dim]
    ax.set_ylabel(f"{name} [m]" if dim < 3 else name)
    ax.set_title(f"{arm} arm, {name}: gripper status mapped onto the learned trajectory ({task.name})")
    ax.legend(fontsize=7, loc="best")
    ax_g.step(t, closed.astype(int), where="post", color="k")
    ax_g.set_yticks([0, 1], ["OFF", "ON"])
    ax_g.set_ylabel("gripper")
    ax_g.set_xlabel("t [s]")
    return fig
