"""``python -m lfd stage=export export.format=csv|ros2|urscript|lerobot export.path=<dir>``: what leaves lfd.

- ``csv``: a stored task version's learned trajectory per arm as CSV and ``.npy`` (t, pose,
  gripper, covariance) with a JSON of its actions and action points (:mod:`lfd.io.export_files`);
- ``ros2``: a ROS 2 bag folder with per arm the Cartesian path, the joint trajectory, and the
  gripper commands (:mod:`lfd.io.export_ros2`);
- ``urscript``: a URScript program per arm (:mod:`lfd.io.export_urscript`);
- ``lerobot``: the recordings (the store, or what the configured source reads) as a LeRobot
  v3.0 dataset (:mod:`lfd.io.lerobot`).

The task is ``library.task`` (default: the run's task name) at ``library.version`` (default:
the newest). The robot programs (ros2, urscript) play the joint plan the executor previews on
the task's own demonstrated layout (``executor=pybullet``: the controller's joint targets from
IK on ``cell.robot``); the export says whether that preview succeeded. Each arm's program
(:mod:`lfd.io.joint_program`) starts at ``export.start`` (per arm a joint configuration, rad;
default the cell's home), holds it until the arm's turn, approaches the plan at
``export.speed_scale`` times the robot's limits and plays the plan retimed within them
(``export.retime``). Before anything is written, every program is checked against the robot
model's joint position, velocity and acceleration limits (what each format writes, at its own
rate), and its holds and approaches against collisions in the simulated cell; a program that
fails either is refused (exit status 2), naming the joint (or link), the time and the limit.

Nothing is written outside ``export.path``, and nothing there is replaced unless
``export.overwrite=true``; a failed export leaves what was there whole
(:mod:`lfd.io.export_target`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from lfd.app.run import Run, default_task_name
from lfd.errors import LibraryError, ParameterError, StageUnavailableError
from lfd.io.export_target import write_export
from lfd.io.task_names import check_task_name
from lfd.stages import JointPlanner
from lfd.types import ObjectObservation, Task

__all__ = ["FORMATS", "export_command", "demonstrated_scene", "check_start_option", "export_starts"]

FORMATS = ("csv", "ros2", "urscript", "lerobot")


def demonstrated_scene(task: Task) -> tuple[ObjectObservation, ...]:
    """The task's objects where the teachers found them, one per perceived object."""
    seen: dict[str, ObjectObservation] = {}
    for obj in task.objects:
        name = task.labels.get(obj.name, obj.name)
        seen.setdefault(name, ObjectObservation(name, obj.pose, obj.size))
    return tuple(seen.values())


def _task(run: Run) -> Task:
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


def _executor(run: Run, need: str) -> JointPlanner:
    """The executor, when it has a robot model (:class:`lfd.stages.JointPlanner`: ``need`` is one of its methods)."""
    executor = run.build("executor")
    if not isinstance(executor, JointPlanner):
        fmt = getattr(run.cfg.export.format, "value", run.cfg.export.format)
        raise StageUnavailableError(
            f"stage=export export.format={fmt} needs the robot model of an executor that has {need}(): expected "
            f"executor=pybullet, received executor={run.cfg.executor.name}. Use executor=pybullet."
        )
    return executor


def export_command(run: Run) -> int:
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
            programs, limits = _programs(run, task, summary, ())
            rate = float(options.rate_hz)
            written = write_bag(task, staging, programs, frame=str(options.frame), rate_hz=rate, limits=limits)
            return sorted(written.iterdir())

        files = write_export(folder, bag, [bag_name(task)], overwrite)
    else:
        from lfd.io.export_urscript import CONTROLLER_HZ, check_robot, servoj_stream, write_scripts
        from lfd.io.export_urscript import file_names as script_names
        from lfd.io.joint_program import check_limits

        script = dict(options.urscript)
        controller = str(options.controller)

        def scripts(staging: Path) -> list[Path]:
            servoj = script["motion"] == "servoj"
            programs, limits = _programs(run, task, summary, (1.0 / CONTROLLER_HZ[controller],) if servoj else ())
            check_robot(next(iter(limits.values())), str(run.cfg.executor.get("robot", "")))
            executor = _executor(run, "robot_frames")
            frames = {arm: executor.robot_frames(arm) for arm in task.arms}
            for arm, prog in programs.items():
                frames[arm].update(plan=prog, limits=limits[arm])
                if servoj:
                    t, q, _ = servoj_stream(prog, controller)
                    start = prog.q[int(np.searchsorted(prog.t, prog.turn))]
                    what = f"the servoj program at {CONTROLLER_HZ[controller]:g} Hz"
                    check_limits(what, arm, prog.names, np.r_[prog.turn, t], np.vstack([start, q]), limits[arm], _FIX)
                else:
                    frames[arm]["tips"] = executor.tip_poses(arm, prog.q)
            return write_scripts(
                task, staging, frames, controller=controller, scale=float(options.speed_scale), **script
            )

        files = write_export(folder, scripts, script_names(task), overwrite)
    summary["files"] = [str(p) for p in files]
    run.summary.export = summary
    print(f"exported task {task.name!r} v{task.version} as {fmt} into {folder}:")
    print("\n".join(f"  {p}" for p in files))
    program = summary.get("program")
    if program:
        print(f"the programs start at export.start and stay within the {program['robot']}'s joint limits:")
        for arm, a in program["arms"].items():
            print(
                f"  {arm}: waits until {a['turn_s']:.2f} s, on the plan at {a['on_plan_s']:.2f} s, ends at "
                f"{a['end_s']:.2f} s (previewed {a['preview_s']:.2f} s); at most {100 * a['velocity_ratio']:.0f} % "
                f"of a velocity and {100 * a['acceleration_ratio']:.0f} % of an acceleration limit"
            )
    if summary.get("predicted_success") is False:
        print("warning: the exported trajectory's preview did not succeed on the demonstrated layout")
    return 0


_FIX = (
    "Set export.retime=true (the default) to slow the plan down to the limits, a smaller export.speed_scale, "
    "or an export.start nearer the task."
)


def check_start_option(value: Any) -> None:
    """``export.start``'s form, at start-up: null, or per arm (``left``, ``right``) null or a list of finite numbers."""
    if value is None:
        return
    if not hasattr(value, "keys"):
        raise ParameterError(
            f"export.start must give each arm's start configuration: expected a mapping such as "
            f"{{left: [6 angles in rad], right: [...]}} (or null for the cell's home), received {value!r}. "
            "Set export.start='{left: [...], right: [...]}', or leave export.start out."
        )
    for arm in list(value):
        raw = value.get(arm)
        if raw is None:
            continue
        try:
            ok = not isinstance(raw, (str, bytes)) and all(
                not isinstance(v, (str, bool)) and np.isfinite(float(v)) for v in raw
            )
        except (TypeError, ValueError, OverflowError):
            ok = False
        if not ok or len(raw) == 0:
            raise ParameterError(
                f"export.start.{arm} must be the arm's joint angles in rad, a list of finite numbers (or null for "
                f"the cell's home), received {raw!r}. Set export.start.{arm}=[...], one angle per joint."
            )


def export_starts(value: Any, plans: dict[str, dict[str, Any]], executor: Any, limits: dict[str, Any]) -> dict:
    """Each arm's start configuration (n,) from ``export.start`` (None or missing arms: the cell's home)."""
    check_start_option(value)
    given = {} if value is None else value
    unknown = sorted(set(map(str, given.keys())) - set(plans))
    if unknown:
        raise ParameterError(
            f"export.start names the arms {unknown}: expected only the task's arms {sorted(plans)}. "
            "Set export.start.<arm> for those arms only."
        )
    out = {}
    for arm in plans:
        home = np.asarray(executor.home_joints(arm), float)
        raw = given.get(arm)
        if raw is None:
            out[arm] = home
            continue
        try:
            q = np.asarray(list(raw), float)
        except (TypeError, ValueError):
            q = np.zeros(0)
        lim = limits[arm]
        if q.shape != home.shape or not np.all(np.isfinite(q)):
            shown = ", ".join(f"{v:.3f}" for v in home)
            raise ParameterError(
                f"export.start.{arm} must be {len(home)} finite joint angles in rad (the {lim.robot}'s joints "
                f"{list(plans[arm]['names'])}), received {raw!r}. Set export.start.{arm}=[{shown}] "
                "(the cell's home) or another configuration."
            )
        out[arm] = q
    return out


def _programs(run: Run, task: Task, summary: dict[str, Any], check_dt: tuple[float, ...]) -> tuple[dict, dict]:
    """Each arm's program from the executor's previewed joint plan (see the module docstring), checked."""
    from lfd.io.joint_program import JointLimits, build_program, check_limits

    options = run.cfg.export
    executor = _executor(run, "joint_plan")
    scene = demonstrated_scene(task)
    report, plans = executor.joint_plan(task, scene)
    summary["predicted_success"] = bool(report.success)
    limits = {arm: JointLimits.of(executor.joint_limits(arm)) for arm in plans}
    starts = export_starts(options.get("start"), plans, executor, limits)
    for arm, q in starts.items():
        check_limits("export.start", arm, list(plans[arm]["names"]), np.zeros(1), q[None], limits[arm], _FIX)
    scale, retimed = float(options.speed_scale), bool(options.retime)
    programs = build_program(plans, starts, limits, scale=scale, retimed=retimed, check_dt=check_dt)
    peaks = {}
    for arm, prog in programs.items():
        peaks[arm] = check_limits("the exported program", arm, prog.names, prog.t, prog.q, limits[arm], _FIX)
    shown = {arm: {"t": p.t, "q": p.q, "turn": p.turn, "reached": p.reached} for arm, p in programs.items()}
    boxes = {arm: plans[arm].get("boxes_at_turn", {}) for arm in plans}
    hits = executor.program_collisions(scene, shown, boxes)
    if hits:
        first = hits[0]
        doing = "waits for its turn at" if first["t"] < programs[first["arm"]].turn else "approaches the task from"
        raise ParameterError(
            f"the exported program would collide: the {first['arm']} arm's {first['link']} touches {first['with']} at "
            f"t = {first['t']:.2f} s, while it {doing} export.start: expected a start and an approach clear of "
            "the cell, the boxes and the other arm. Nothing was written. Set export.start to a configuration "
            "clear of the cell (the default is the cell's home)."
        )
    summary["program"] = {
        "robot": next(iter(limits.values())).robot,
        "limits_source": next(iter(limits.values())).source,
        "speed_scale": scale,
        "retimed": retimed,
        "collisions_checked": "holds at export.start and approaches: links against the table, torso, boxes, other arm",
        "arms": {
            arm: {
                "turn_s": round(p.turn, 3),
                "on_plan_s": round(p.reached, 3),
                "end_s": round(float(p.t[-1]), 3),
                "preview_s": round(float(plans[arm]["t"][-1] - plans[arm]["t"][0]), 3),
                **{k: round(v, 3) for k, v in peaks[arm].items()},
            }
            for arm, p in programs.items()
        },
    }
    return programs, limits


def _lerobot(run: Run, folder: Path, overwrite: bool, summary: dict[str, Any]) -> int:
    """The recordings as a LeRobot dataset whose root is ``folder`` (replaced whole with ``overwrite``)."""
    from lfd.app.flow import load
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
