"""``python -m lfd``: Hydra composes the stages into a run.

``stage=acquire | learn | online | all | library`` chooses the part of the flow;
``all`` (the default) records simulated teachers, learns, stores the task,
perceives a fresh scene, matches, previews, asks for the green light and
executes. Every run writes ``summary.json`` and ``run.mcap`` into its run
directory. Errors meant for users are printed without a traceback and end the
run with a non-zero exit status.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import LfdError, NoMatchError

EXIT_ERROR = 2
EXIT_NO_MATCH = 3


def run(cfg: Any, run_dir: Path) -> int:
    """Perform ``cfg.stage`` with the run log observing; return the exit status."""
    from lfd.flows import Context
    from lfd.plugins import get_plugin_manager
    from lfd.runlog import RunLog

    run_dir.mkdir(parents=True, exist_ok=True)
    pm = get_plugin_manager()
    runlog = RunLog(run_dir / "run.mcap")
    pm.register(runlog, name=f"runlog-{id(runlog)}")
    ctx = Context(cfg, run_dir, pm.hook)
    status = 0
    try:
        status = _dispatch(ctx)
    except NoMatchError as exc:
        ctx.summary["error"] = str(exc)
        _print_error(exc)
        status = EXIT_NO_MATCH
    except LfdError as exc:
        ctx.summary["error"] = str(exc)
        _print_error(exc)
        status = EXIT_ERROR
    finally:
        pm.unregister(runlog)
        runlog.close()
        ctx.summary["exit_status"] = status
        (run_dir / "summary.json").write_text(json.dumps(_jsonable(ctx.summary), indent=2))
    _print_report(ctx)
    return status


def _dispatch(ctx: Any) -> int:
    from lfd import flows

    stage = ctx.summary["stage"]
    if stage == "library":
        from lfd.library_cli import library_command

        return library_command(ctx)
    if stage in ("acquire", "all"):
        recordings = flows.acquire(ctx)
        if stage == "acquire":
            return 0
    if stage in ("learn", "all"):
        recordings = flows.load_for_learning(ctx)
        flows.learn_stage(ctx, recordings)
    if stage in ("online", "all"):
        from lfd.online import online_stage

        if stage == "all" and not ctx.summary.get("task", {}).get("version"):
            return 0
        return online_stage(ctx)
    return 0


def _print_error(exc: BaseException) -> None:
    print(f"lfd: error: {exc}", file=sys.stderr)


def _print_report(ctx: Any) -> None:
    s = ctx.summary
    lines = [f"lfd {s['lfd_version']}: stage={s['stage']} finished (exit status {s['exit_status']})"]
    if "acquire" in s:
        a = s["acquire"]
        lines.append(f"  acquired {a['new_recordings']} recordings ({a['total_recordings']} in the store)")
    for arm, a in s.get("arms", {}).items():
        lines.append(f"  {arm}: reference #{a['reference']}, partner #{a['partner']}, K={a['n_components']}, "
                     f"RMSE {a['rmse_position_m'] * 1000:.1f} mm / {a['rmse_orientation_deg']:.2f} deg")
    task = s.get("task")
    if task and task.get("version"):
        lines.append(f"  task {task['name']!r} stored as version {task['version']}: " + "; ".join(task["actions"]))
    elif task:
        lines.append(f"  task not stored: {task['why']}")
    if "online" in s:
        o = s["online"]
        checks = o.get("checks", o.get("predicted_checks", {}))
        failed = [k for k, v in checks.items() if not v]
        lines.append(f"  online: matched {o['task']!r} (score {o['score']:.3f}), decision {o.get('decision')}, "
                     f"success {o.get('success')}" + (f" (failed: {', '.join(failed)})" if failed else ""))
    p = s["paths"]
    lines += [f"  recordings store: {p['recordings']}", f"  task library:     {p['library']}",
              f"  run directory:    {p['run_dir']}"]
    print("\n".join(lines))


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    return value


def _hydra_task(cfg: Any) -> None:
    from hydra.core.hydra_config import HydraConfig

    status = run(cfg, Path(HydraConfig.get().runtime.output_dir))
    if status and HydraConfig.get().mode.name == "RUN":
        raise SystemExit(status)


def main() -> None:
    """Entry point of ``python -m lfd`` and the ``lfd`` script."""
    import hydra

    from lfd.config import register_configs

    register_configs()
    hydra.main(version_base="1.3", config_path="pkg://lfd.conf", config_name="config")(_hydra_task)()


def cli() -> None:
    """``python -m lfd`` and the ``lfd`` script: :func:`main`, then a quick exit.

    Exit handlers run and the streams are flushed as usual; only the teardown
    of every imported module is skipped, because numba's and LLVM's finalizers
    alone take about 0.25 s (a sixth of a warm learn stage). Every file the run
    wrote is closed by then. While other threads or child processes live (a
    sweep's joblib launcher, a local Dask cluster), the exit is the normal one.
    Call :func:`main` instead to stay in the process.
    """
    import atexit
    import multiprocessing
    import threading

    try:
        main()
        code = 0
    except SystemExit as exc:
        if exc.code is None or isinstance(exc.code, int):
            code = exc.code or 0
        else:  # SystemExit("message"): Python prints it and exits with 1
            print(exc.code, file=sys.stderr)
            code = 1
    if threading.active_count() > 1 or multiprocessing.active_children():
        # a sweep's launcher (joblib's loky workers) or a Dask cluster is still winding down: the
        # interpreter's own shutdown joins its threads before the exit handlers, so leave it to that
        raise SystemExit(code)
    atexit._run_exitfuncs()  # noqa: SLF001  (logging.shutdown and the like: what a normal exit would run)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)

