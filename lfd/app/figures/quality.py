"""The orientation figure and the demonstration quality report's figure.

- ``orientation_<arm>``: the rotation angle from the reference demonstration over the common time
  base, for every other aligned demonstration and for the reproduction (GMR), in degrees;
- ``quality_<arm>``: per recording, its summed DTW distance to the reference (eq. 2) as a bar,
  selected ones filled, with its rank, its worst stretch, the report's suggestion and, one a line,
  each flag's window to show again (:mod:`lfd.learning.quality_flags`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfd import quaternion as quat
from lfd.types import ArmResult


def _figure(width: float, height: float) -> Any:
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained")


def orientation_to_reference(result: ArmResult) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Angles (degrees) to the reference: ``(t (P,), demos (k-1, P), t_out (m,), reproduction (m,))``."""
    sel, traj = result.selection, result.trajectory
    reference = sel.aligned[0, :, 3:]
    demos = np.stack([quat.angle_deg(demo[:, 3:], reference) for demo in sel.aligned[1:]])
    at = np.clip(np.searchsorted(sel.t, traj.t), 0, len(sel.t) - 1)  # the reference sample at each output time
    return sel.t, demos, traj.t, quat.angle_deg(traj.pose[:, 3:], reference[at])


def figure_orientation(result: ArmResult) -> Any:
    """The angle between each aligned demonstration (and the reproduction) and the reference, over time."""
    t, demos, t_out, reproduction = orientation_to_reference(result)
    fig = _figure(8.0, 3.6)
    ax = fig.subplots()
    for i, angle in enumerate(demos):
        ax.plot(t, angle, color="0.55", lw=0.9, label="aligned demonstrations" if i == 0 else None)
    ax.plot(t_out, reproduction, color="tab:red", lw=2.0, label="reproduction (GMR)")
    ax.set_xlabel("t [s] (common time base)")
    ax.set_ylabel("angle to the reference [deg]")
    ax.set_ylim(bottom=0.0)
    ax.set_title(f"{result.arm} arm: orientation, rotation angle from the reference demonstration")
    ax.legend(fontsize=8, loc="best")
    return fig


def figure_quality(quality: dict[str, Any], result: ArmResult) -> Any:
    """The quality report of one arm: distance to the reference per recording, and what to redo."""
    rows = [
        (name, per_arm[result.arm])
        for name, per_arm in quality.items()
        if isinstance(per_arm, dict) and result.arm in per_arm
    ]
    rows.sort(key=lambda row: row[1]["rank"])
    fig = _figure(9.0, 1.2 + 0.55 * len(rows))
    ax = fig.subplots()
    y = np.arange(len(rows))[::-1]
    for yi, (_name, item) in zip(y, rows):
        flags = item.get("flags") or []
        flagged = bool(flags) or str(item["suggestion"]).startswith("show")
        colour = "tab:red" if flagged else ("tab:blue" if item["selected"] else "0.75")
        ax.barh(yi, item["distance"], color=colour, edgecolor="k", lw=0.5)
        window = item.get("worst_window_s")
        where = f"worst {window[0]:.1f}-{window[1]:.1f} s: " if window else ""
        note = f"  #{item['rank']}  {where}{item['suggestion']}"
        # what to show again, one flag a line: "show again 4.2-5.1 s: pause (0.9 s)"
        for f in flags:
            unit = f"{f['size']:.1f} s" if f["kind"] in ("pause", "regrasp") else f"{f['size'] * 100:.1f} cm"
            note += f"\n      show again {f['start_s']:.1f}-{f['end_s']:.1f} s: {f['kind']} ({unit})"
        ax.text(item["distance"], yi, note, va="center", fontsize=7)
    ax.set_yticks(y, [name for name, _ in rows], fontsize=8)
    ax.set_xlabel("summed DTW distance to the reference (eq. 2)")
    ax.set_xlim(0.0, 2.6 * max([item["distance"] for _, item in rows] + [1e-9]))
    ax.set_title(
        f"{result.arm} arm: demonstration quality (blue: selected, red: show again, grey: not selected)", fontsize=9
    )
    return fig
