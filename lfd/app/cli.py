"""``python -m lfd``: Hydra composes the stages into a run.

``stage=acquire | learn | online | all | library`` chooses the part of the flow
(:mod:`lfd.app.flow`);
``all`` (the default) records simulated teachers, learns, stores the task,
perceives a fresh scene, matches, previews, asks for the green light and
executes. Every run writes ``summary.json`` and ``run.mcap`` into its run
directory. Errors meant for users are printed without a traceback and end the
run with a non-zero exit status.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

from lfd.errors import LfdError, NoMatchError

EXIT_ERROR = 2
EXIT_NO_MATCH = 3


def run(cfg: Any, run_dir: Path) -> int:
    """Perform ``cfg.stage`` with the observers registered; write ``summary.json``; return the exit status."""
    from lfd.app.flow import Run, perform
    from lfd.app.runlog import RunLog
    from lfd.app.summary import RunSummary, StepTimer
    from lfd.plugins import get_plugin_manager

    run_dir.mkdir(parents=True, exist_ok=True)
    recordings, library = Path(cfg.paths.recordings).absolute(), Path(cfg.paths.library).absolute()
    stage = cfg.stage.value if hasattr(cfg.stage, "value") else str(cfg.stage)
    summary = RunSummary(
        stage=stage, paths={"recordings": str(recordings), "library": str(library), "run_dir": str(run_dir.absolute())}
    )
    pm = get_plugin_manager()
    run_log = RunLog(run_dir / "run.mcap")
    observers = [StepTimer(summary), run_log]
    for observer in observers:
        pm.register(observer, name=f"{type(observer).__name__}-{id(observer)}")
    status = 0
    try:
        status = perform(Run(cfg, run_dir, pm.hook, summary, recordings, library))
    except NoMatchError as exc:
        summary.error = str(exc)
        _print_error(exc)
        status = EXIT_NO_MATCH
    except LfdError as exc:
        summary.error = str(exc)
        _print_error(exc)
        status = EXIT_ERROR
    finally:
        for observer in observers:
            pm.unregister(observer)
        run_log.close()
        summary.exit_status = status
        summary.write(run_dir / "summary.json")
    print(summary.report())
    return status


def _print_error(exc: BaseException) -> None:
    print(f"lfd: error: {exc}", file=sys.stderr)


def _hydra_task(cfg: Any) -> None:
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    status = run(cfg, Path(HydraConfig.get().runtime.output_dir))
    if status and HydraConfig.get().mode == RunMode.RUN:
        raise SystemExit(status)


def main() -> None:
    """Entry point of ``python -m lfd`` and the ``lfd`` script (``--version`` prints lfd's version, not Hydra's)."""
    if "--version" in sys.argv[1:]:
        from lfd._version import __version__

        print(f"lfd {__version__}")
        return
    if sys.argv[1:] in (["--help"], ["-h"]):  # Hydra's page without Hydra's slow group listing (lfd.app.help)
        from lfd.app.help import fast_help

        if fast_help(sys.argv[1:]):
            return
    import hydra

    from lfd.app.config import register_configs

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
    atexit._run_exitfuncs()  # private, on purpose: logging.shutdown and the like, what a normal exit would run
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
