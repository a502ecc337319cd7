"""The paper's figures in the run directory (``figures.format``: png, svg or pdf).

- Fig. 3: the recorded demonstrations (x, y, z over time), per arm;
- Fig. 4: the selected pair before and after DTW alignment;
- Fig. 5-7: the GMM (ellipses in the t-x, t-y, t-z planes) and the GMR trajectory
  with its band, one figure per dimension;
- Fig. 9: the gripper status mapped onto the learned Z trajectory (when a task was segmented);
- the orientation: the angle to the reference over time, and the demonstration quality report
  (:mod:`lfd.app.figures.quality`).

Every band and ellipse is +-2 sigma (:data:`SIGMAS`), about 95 % of a Gaussian, and says so in its legend.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lfd.app.figures.style import SIGMAS
from lfd.errors import ParameterError
from lfd.types import ArmResult, Recording, Task

POSITION_NAMES = ("x", "y", "z")
POSE_LABELS = ("x [m]", "y [m]", "z [m]", "qx [-]", "qy [-]", "qz [-]", "qw [-]")
FORMATS = ("png", "svg", "pdf")


@dataclass(frozen=True)
class FigureSettings:
    """``figures``: whether to write the figures, and in which file format."""

    enabled: bool = True
    format: str = "png"


def figure_settings(value: Any) -> FigureSettings:
    """``figures`` of the config (``true``, ``false`` or ``{enabled, format}``) as :class:`FigureSettings`."""
    if isinstance(value, bool) or value is None:
        return FigureSettings(enabled=value is not False)
    try:
        enabled, fmt = value.get("enabled", True), value.get("format", "png")
        unknown = sorted(set(value) - {"enabled", "format"})
    except (AttributeError, TypeError):
        enabled, fmt, unknown = None, None, []
    if not isinstance(enabled, bool) or fmt not in FORMATS or unknown:
        raise ParameterError(
            f"figures must be true, false or {{enabled: true|false, format: {'|'.join(FORMATS)}}}: received "
            f"{dict(value) if hasattr(value, 'keys') else value!r}. Set figures=false, or figures.format=svg."
        )
    return FigureSettings(enabled, str(fmt))


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figure_recordings(recordings: Sequence[Recording], result: ArmResult) -> Any:
    """Fig. 3: every recording of the arm, the selected ones drawn bold."""
    plt = _pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    selected = {result.recording_of(i) for i in result.selection.selected}
    for rid in result.recording_ids:
        stream = recordings[rid].arms[result.arm]
        t = stream.t - stream.t[0]
        for d, ax in enumerate(axes):
            bold = rid in selected
            ax.plot(
                t,
                stream.pose[:, d],
                lw=2.0 if bold else 0.8,
                alpha=1.0 if bold else 0.6,
                label=f"#{rid} {recordings[rid].teacher or recordings[rid].name}" if d == 0 else None,
            )
    for d, ax in enumerate(axes):
        ax.set_ylabel(f"{POSITION_NAMES[d]} [m]")
    axes[-1].set_xlabel("t [s]")
    axes[0].legend(fontsize=7, ncol=3)
    fig.suptitle(f"{result.arm} arm: recorded demonstrations (selected in bold)")
    fig.tight_layout()
    return fig


def figure_alignment(recordings: Sequence[Recording], result: ArmResult) -> Any:
    """Fig. 4: the reference and its partner before (left) and after (right) alignment."""
    plt = _pyplot()
    sel = result.selection
    fig, axes = plt.subplots(3, 2, figsize=(10, 7), sharex="col")
    for k, idx in enumerate(sel.selected):
        stream = recordings[result.recording_of(idx)].arms[result.arm]
        label = "reference" if k == 0 else "partner"
        for d in range(3):
            axes[d, 0].plot(stream.t - stream.t[0], stream.pose[:, d], label=label)
            axes[d, 1].plot(sel.t, sel.aligned[k, :, d], label=label)
    for d in range(3):
        axes[d, 0].set_ylabel(f"{POSITION_NAMES[d]} [m]")
    axes[0, 0].set_title("before alignment")
    axes[0, 1].set_title("after DTW alignment")
    axes[-1, 0].set_xlabel("t [s]")
    axes[-1, 1].set_xlabel("t [s] (common time base)")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    return fig


def _ellipse(ax: Any, mean: np.ndarray, cov: np.ndarray, color: str, label: str | None = None) -> None:
    from matplotlib.patches import Ellipse

    values, vectors = np.linalg.eigh(cov)
    values = np.maximum(values, 1e-18)
    angle = np.degrees(np.arctan2(vectors[1, -1], vectors[0, -1]))
    center = (float(mean[0]), float(mean[1]))
    ax.add_patch(
        Ellipse(
            center,
            2 * SIGMAS * np.sqrt(values[-1]),  # full width: +-SIGMAS standard deviations
            2 * SIGMAS * np.sqrt(values[0]),
            angle=angle,
            facecolor=color,
            alpha=0.3,
            edgecolor=color,
            label=label,
        )
    )


def figure_gmm_gmr(result: ArmResult, dim: int) -> Any:
    """Fig. 5-7: the GMM in the (t, dim) plane above, the GMR trajectory below."""
    plt = _pyplot()
    sel, model, traj = result.selection, result.model, result.trajectory
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for i, demo in enumerate(sel.aligned):
        label = "aligned demonstrations" if i == 0 else None
        for ax in (top, bottom):
            ax.plot(sel.t, demo[:, dim], color="0.6", lw=0.8, label=label)
    for k in range(model.n_components):
        idx = [0, dim + 1]
        label = f"Gaussians (±{SIGMAS} σ)" if k == 0 else None
        _ellipse(top, model.means[k, idx], model.covariances[k][np.ix_(idx, idx)], "tab:blue", label)
        top.plot(*model.means[k, idx], "k+", label="component means" if k == 0 else None)
    sigma = np.sqrt(np.maximum(traj.covariance[:, dim, dim], 0.0))
    bottom.fill_between(
        traj.t,
        traj.pose[:, dim] - SIGMAS * sigma,
        traj.pose[:, dim] + SIGMAS * sigma,
        color="tab:red",
        alpha=0.25,
        label=f"GMR ±{SIGMAS} σ",
    )
    bottom.plot(traj.t, traj.pose[:, dim], color="tab:red", lw=2, label="GMR")
    name = POSE_LABELS[dim]
    top.set_ylabel(name)
    bottom.set_ylabel(name)
    bottom.set_xlabel("t [s]")
    top.set_title(f"{result.arm} arm, {name.split()[0]}: GMM (K={model.n_components}) above, GMR below")
    top.legend(fontsize=8, loc="best")
    bottom.legend(fontsize=8)
    top.autoscale_view()
    fig.tight_layout()
    return fig


def save_learning_figures(
    run_dir: Path,
    recordings: Sequence[Recording],
    results: dict[str, ArmResult],
    task: Task | None = None,
    quality: dict[str, Any] | None = None,
    file_format: str = "png",
) -> list[str]:
    """Render every figure into ``run_dir`` as ``file_format`` files; return the file names."""
    from lfd.app.figures.quality import figure_orientation, figure_quality
    from lfd.app.figures.tasks import figure_gripper_mapping

    plt = _pyplot()
    out: list[str] = []

    def save(fig: Any, stem: str) -> None:
        name = f"{stem}.{file_format}"
        fig.savefig(run_dir / name, dpi=90, format=file_format)
        plt.close(fig)
        out.append(name)

    for arm, result in results.items():
        save(figure_recordings(recordings, result), f"fig3_{arm}_demonstrations")
        save(figure_alignment(recordings, result), f"fig4_{arm}_alignment")
        for dim, fig_no in zip(range(3), (5, 6, 7)):
            save(figure_gmm_gmr(result, dim), f"fig{fig_no}_{arm}_{POSITION_NAMES[dim]}_gmm_gmr")
        save(figure_orientation(result), f"orientation_{arm}")
        if quality:
            save(figure_quality(quality, result), f"quality_{arm}")
        if task is not None and arm in task.arms:
            save(figure_gripper_mapping(task, arm), f"fig9_{arm}_gripper_mapping")
    return out
