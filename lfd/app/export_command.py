"""``python -m lfd stage=export export.format=csv|ros2|urscript|lerobot export.path=<dir>``: what leaves lfd.

- ``csv``: a stored task version's learned trajectory per arm as CSV and ``.npy`` (t, pose,
  gripper, covariance) with a JSON of its actions and action points (:mod:`lfd.io.export_files`);
- ``ros2``: a ROS 2 bag folder with per arm the Cartesian path, the joint trajectory from IK
  on the executor's robot model, and the gripper commands (:mod:`lfd.io.export_ros2`);
- ``urscript``: a URScript program per arm (:mod:`lfd.io.export_urscript`);
- ``lerobot``: the recordings (the store, or what the configured source reads) as a LeRobot
  v3.0 dataset (:mod:`lfd.io.lerobot`).

The task is ``library.task`` (default: the run's task name) at ``library.version`` (default:
the newest). The joint trajectory is the one the executor plays on the task's own
demonstrated layout (``executor=pybullet``: the controller's joint targets, which the preview
checks); the export says whether that preview succeeded.

Nothing is written outside ``export.path``, and nothing there is replaced unless
``export.overwrite=true``; a failed export leaves what was there whole
(:mod:`lfd.io.export_target`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from lfd.errors import LibraryError, StageUnavailableError
from lfd.io.export_target import write_export
from lfd.io.task_names import check_task_name
from lfd.types import ObjectObservation, Task

__all__ = ["FORMATS", "export_command", "demonstrated_scene"]

FORMATS = ("csv", "ros2", "urscript", "lerobot")


def demonstrated_scene(task: Task) -> tuple[ObjectObservation, ...]:
    """The task's objects where the teachers found them, one per perceived object."""
    seen: dict[str, ObjectObservation] = {}
    for obj in task.objects:
        name = task.labels.get(obj.name, obj.name)
        seen.setdefault(name, ObjectObservation(name, obj.pose, obj.size))
    return tuple(seen.values())


def _task(run: Any) -> Task:
    from lfd.app.library_command import default_task_name
    from lfd.io.library import TaskLibrary

    cfg = run.cfg
    if not run.library_path.exists():
        raise LibraryError(
            f"stage=export needs a stored task, but there is no task library at {run.library_path}: expected the "
            "library file of a learn stage. Run `python -m lfd` (or stage=learn) first, or set paths.library."
        )
    with TaskLibrary(run.library_path) as lib:
        if cfg.library.task:
            name = check_task_name(cfg.library.task, "library.task", lib)
        else:
            name = check_task_name(default_task_name(cfg), "task", lib)
        version = cfg.library.version
        if version is None:
            versions = lib.versions(name)
            version = versions[-1] if versions else None
        return lib.get(name, version)


def _executor(run: Any, need: str) -> Any:
    executor = run.build("executor")
    if not hasattr(executor, need):
        fmt = getattr(run.cfg.export.format, "value", run.cfg.export.format)
        raise StageUnavailableError(
            f"stage=export export.format={fmt} needs the robot model of an executor that has {need}(): expected "
            f"executor=pybullet, received executor={run.cfg.executor.name}. Use executor=pybullet."
        )
    return executor


def export_command(run: Any) -> int:
    """Write the export that ``export.format`` names into ``export.path``; return the exit status."""
    options = run.cfg.export
    fmt = str(getattr(options.format, "value", options.format))
    folder = Path(str(options.path)) if options.path else run.run_dir / "export"
    overwrite = bool(options.overwrite)
    summary: dict[str, Any] = {"format": fmt, "path": str(folder.absolute())}
    if fmt == "lerobot":
        return _lerobot(run, folder, overwrite, summary)
    task = _task(run)
    summary.update(task=task.name, version=task.version)
    files: list[Path]
    if fmt == "csv":
        from lfd.io.export_files import file_names, write_files

        files = write_export(folder, lambda staging: write_files(task, staging), file_names(task), overwrite)
    elif fmt == "ros2":
        from lfd.io.export_ros2 import bag_name, write_bag

        def bag(staging: Path) -> list[Path]:
            report, plans = _executor(run, "joint_plan").joint_plan(task, demonstrated_scene(task))
            summary["predicted_success"] = bool(report.success)
            written = write_bag(task, staging, plans, frame=str(options.frame), rate_hz=float(options.rate_hz))
            return sorted(written.iterdir())

        files = write_export(folder, bag, [bag_name(task)], overwrite)
    else:
        from lfd.io.export_urscript import file_names as script_names
        from lfd.io.export_urscript import write_scripts

        def scripts(staging: Path) -> list[Path]:
            executor = _executor(run, "robot_frames")
            frames = {arm: executor.robot_frames(arm) for arm in task.arms}
            if options.urscript.motion == "servoj":
                report, plans = _executor(run, "joint_plan").joint_plan(task, demonstrated_scene(task))
                summary["predicted_success"] = bool(report.success)
                for arm in frames:
                    frames[arm]["plan"] = plans.get(arm)
            return write_scripts(task, staging, frames, **dict(options.urscript))

        files = write_export(folder, scripts, script_names(task), overwrite)
    summary["files"] = [str(p) for p in files]
    run.summary.export = summary
    print(f"exported task {task.name!r} v{task.version} as {fmt} into {folder}:")
    print("\n".join(f"  {p}" for p in files))
    if summary.get("predicted_success") is False:
        print("warning: the exported trajectory's preview did not succeed on the demonstrated layout")
    return 0


def _lerobot(run: Any, folder: Path, overwrite: bool, summary: dict[str, Any]) -> int:
    """The recordings as a LeRobot dataset whose root is ``folder`` (replaced whole with ``overwrite``)."""
    from lfd.app.flow import load
    from lfd.app.library_command import default_task_name
    from lfd.io.lerobot import write_dataset

    task = check_task_name(default_task_name(run.cfg), "task")
    episodes = []

    def dataset(staging: Path) -> list[Path]:  # the recordings are loaded once the place is known to be fine
        recordings = load(run)
        episodes.append(len(recordings))
        root = write_dataset(recordings, staging, fps=run.cfg.export.fps, task=task)
        return sorted(p for p in root.rglob("*") if p.is_file())

    def is_dataset(path: Path) -> bool:
        return (path / "meta" / "info.json").is_file()

    files = write_export(folder, dataset, None, overwrite, replaceable=is_dataset, what="a LeRobot dataset")
    summary.update(episodes=episodes[0], files=[str(p) for p in files])
    run.summary.export = summary
    print(f"exported {episodes[0]} recordings as a LeRobot dataset: {folder}")
    return 0
