"""``python -m lfd``: Hydra composes the stages into a run (``stage=...``: :mod:`lfd.app.flow`).

Every run writes ``summary.json`` and ``run.mcap`` into its run directory, whatever happens (an
error, a failing observer, a run log that cannot be finished, Ctrl-C, SIGTERM). Errors meant for
users are printed without a traceback: exit status 2 (3: no task matches the scene; 4: the task was
not done); anything else is an internal error (1), its traceback in ``lfd.log``. 130 and 143: a
Ctrl-C and a SIGTERM (:mod:`lfd.app.stopping`). ``-q`` is ``quiet=true``; logging is described in
:mod:`lfd.app.logs`, sweeps' job tables in :mod:`lfd.app.sweep`.
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import threading
from pathlib import Path
from typing import Any

from lfd.app.stopping import EXIT_ERROR, EXIT_INTERNAL, EXIT_NO_MATCH, sigterm_as_interrupt, stop_reason
from lfd.errors import LfdError, NoMatchError

_log = logging.getLogger("lfd.app")


def run(cfg: Any, run_dir: Path) -> int:
    """Perform ``cfg.stage`` with the observers registered; write ``summary.json``; return the exit status."""
    from lfd.app.summary import RunSummary

    stage = cfg.stage.value if hasattr(cfg.stage, "value") else str(cfg.stage)
    summary = RunSummary(stage=stage, paths={"run_dir": str(Path(run_dir).absolute())})
    try:
        run_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        _print_error(
            f"Cannot create the run directory {str(run_dir)!r}: expected a folder lfd can create, received "
            f"{type(exc).__name__}: {exc.strerror or exc}. Choose another one (hydra.run.dir=<folder>)."
        )
        return EXIT_ERROR
    try:
        with sigterm_as_interrupt():
            status = _perform(cfg, run_dir, summary)
    except KeyboardInterrupt as exc:  # summary.json is written and the run log closed (in _perform)
        what, code = stop_reason(exc)
        if not (run_dir / "summary.json").is_file():  # stopped before _perform's own finally (its imports)
            summary.error, summary.exit_status = what, code
            _write_summary(summary, run_dir / "summary.json")
        print(
            f"lfd: {what}: the run stopped; summary.json and run.mcap are in {Path(run_dir).absolute()}",
            file=sys.stderr,
        )
        _said.add("stop")
        raise
    try:
        print(summary.report())
    except Exception as exc:  # the summary.json is written; a report that fails must not hide it
        _log.warning("could not print the report: %s: %s", type(exc).__name__, exc)
    return status


def _perform(cfg: Any, run_dir: Path, summary: Any) -> int:
    """The run between its observers; ``summary.json`` is written in every case (the ``finally``)."""
    from lfd.app.logs import StepLog, run_logging
    from lfd.app.perform import perform
    from lfd.app.run import Run
    from lfd.app.runlog.live import start_live
    from lfd.app.runlog.log import RunLog
    from lfd.app.summary import StepTimer
    from lfd.checks import counting_repairs
    from lfd.io.foxglove_layout import write_layout
    from lfd.plugins import get_plugin_manager

    status = EXIT_INTERNAL
    pm, observers, run_log = None, [], None
    try:
        with counting_repairs() as repairs, run_logging(None, summary.warnings) as forward:
            try:
                from lfd.app.config_checks import check_options, resolved_paths

                recordings, library = resolved_paths(cfg)
                summary.paths.update(recordings=str(recordings), library=str(library))

                check_options(cfg)
                pm = get_plugin_manager()
                run_log = forward.run_log = RunLog(run_dir / "run.mcap")
                write_layout(run_dir)  # foxglove_layout.json: the run log's panels for Foxglove
                observers = [StepTimer(summary), StepLog(), run_log]
                live = start_live(cfg)  # live=foxglove: the same messages, streamed as they are made
                if live is not None:
                    observers.append(live)
                for observer in observers:
                    pm.register(observer, name=f"{type(observer).__name__}-{id(observer)}")
                status = perform(Run(cfg, run_dir, pm.hook, summary, recordings, library, pm))
            except NoMatchError as exc:
                status = _failed(summary, exc, EXIT_NO_MATCH)
            except LfdError as exc:
                status = _failed(summary, exc, EXIT_ERROR)
            except Exception as exc:  # lfd's own bug (a plugin's is a StageError): said, its traceback in lfd.log
                status = _failed(summary, exc, EXIT_INTERNAL)
            except KeyboardInterrupt as exc:
                summary.error, status = stop_reason(exc)
                raise
            finally:
                summary.repairs = dict(repairs)
                _finish(pm, observers, run_log, summary)
    finally:
        summary.exit_status = status
        _write_summary(summary, run_dir / "summary.json")
    return status


def _failed(summary: Any, exc: BaseException, status: int) -> int:
    if isinstance(exc, LfdError):
        summary.error = str(exc)
        _print_error(str(exc))
        if exc.__cause__ is not None:  # e.g. a StageError: the plugin's traceback, for its authors
            _log.debug("the cause of the error above:", exc_info=exc.__cause__)
    else:
        summary.error = f"internal error: {type(exc).__name__}: {exc}"
        _log.debug("internal error", exc_info=exc)
        print(
            f"lfd: internal error: {type(exc).__name__}: {exc}\n"
            "This is a bug in lfd, not in your input: its traceback is in the run directory's lfd.log "
            "(and summary.json). Please report it with that file.",
            file=sys.stderr,
        )
    return status


def _finish(pm: Any, observers: list[Any], run_log: Any, summary: Any) -> None:
    """Unregister the observers and finish the run log; a failure is a warning, never an exception."""
    for observer in observers:
        try:
            pm.unregister(observer)
        except Exception as exc:
            _log.warning("could not unregister observer %s: %s", type(observer).__name__, exc)
        if observer is not run_log and getattr(observer, "closed", None) is False:  # live=foxglove's stream
            with contextlib.suppress(Exception):
                observer.close()
    if run_log is not None:
        try:
            run_log.json("/lfd/repairs", summary.repairs)
            run_log.close()
        except Exception as exc:
            run_log.closed = True  # nothing more goes into it
            with contextlib.suppress(Exception):
                run_log._file.close()
            _log.warning(
                "the run log %s could not be finished and may be incomplete: %s: %s",
                run_log.path,
                type(exc).__name__,
                exc,
            )


def _write_summary(summary: Any, path: Path) -> None:
    try:
        summary.write(path)
    except Exception as exc:
        _print_error(f"could not write {str(path)!r}: {type(exc).__name__}: {exc}")


def _print_error(message: str) -> None:
    print(f"lfd: error: {message}", file=sys.stderr)


def _hydra_task(cfg: Any) -> int:
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    from lfd.app.logs import configure_console

    global _task_started
    _task_started = True
    hydra_cfg = HydraConfig.get()
    configure_console(quiet=bool(cfg.get("quiet", False)), verbose=hydra_cfg.verbose)
    status = run(cfg, Path(hydra_cfg.runtime.output_dir))
    if status and hydra_cfg.mode == RunMode.RUN:
        raise SystemExit(status)
    return status  # a sweep's job: lfd.app.sweep tabulates every job at the end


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
    sys.argv[1:] = _with_lfd_hydra_options(sys.argv[1:])
    import hydra

    from lfd.app.config import register_configs

    register_configs()
    full_error = os.environ.get("HYDRA_FULL_ERROR")
    os.environ["HYDRA_FULL_ERROR"] = "1"  # Hydra re-raises instead of printing a traceback: lfd says it (below)
    try:
        with sigterm_as_interrupt():  # SIGTERM while the config is composed stops as Ctrl-C does, too
            hydra.main(version_base="1.3", config_path="pkg://lfd.conf", config_name="config")(_hydra_task)()
    except Exception as exc:
        if full_error == "1":  # the user asked for Hydra's complete traces
            raise
        _report_hydra_error(exc, sys.argv[1:])
    finally:
        if full_error is None:
            os.environ.pop("HYDRA_FULL_ERROR", None)
        else:
            os.environ["HYDRA_FULL_ERROR"] = full_error


_task_started = False  # set by the task function: an exception before it is the command line's, after it lfd's
_said: set[str] = set()  # "stop": run() has said that a Ctrl-C or SIGTERM stopped the run


def _report_hydra_error(exc: Exception, args: list[str]) -> None:
    """Say what Hydra raised out of ``hydra.main``, without a traceback, and exit (2: the command line; 1: lfd)."""
    from hydra.errors import CompactHydraException
    from omegaconf.errors import OmegaConfBaseException

    if isinstance(exc, CompactHydraException):  # Hydra's own wording, as Hydra prints it
        print(exc, file=sys.stderr)
        if isinstance(exc.__cause__, OmegaConfBaseException):
            print(exc.__cause__, file=sys.stderr)
        raise SystemExit(EXIT_ERROR) from None
    if not _task_started:
        given = " ".join(a for a in args if a not in LFD_HYDRA_OPTIONS)
        _print_error(
            f"The command line ({given}) cannot be composed into a config: {type(exc).__name__}: {exc}. Expected "
            "overrides group=option (an option's name, e.g. dtw=numba) or key=value; python -m lfd --help lists "
            "the groups, their options and the keys."
        )
        raise SystemExit(EXIT_ERROR) from None
    _log.debug("internal error", exc_info=exc)
    print(f"lfd: internal error: {type(exc).__name__}: {exc} (a bug in lfd: please report it)", file=sys.stderr)
    raise SystemExit(EXIT_INTERNAL) from None


#: Hydra config groups lfd chooses unless the command line does: lfd.log and a console without third-party
#: INFO (conf/hydra/job_logging/lfd.yaml, lfd.app.logs), run folders checked and a sweep's job table
#: (conf/hydra/callbacks/lfd.yaml, lfd.app.sweep)
LFD_HYDRA_OPTIONS = ("hydra/job_logging=lfd", "hydra/callbacks=lfd")


def _with_lfd_hydra_options(args: list[str]) -> list[str]:
    """``args`` with ``-q`` as ``quiet=true`` and lfd's Hydra options where the user chose none for the group."""
    args = ["quiet=true" if a in ("-q", "--quiet") else a for a in args]
    chosen = {a.split("=", 1)[0].removeprefix("override ").lstrip("~+") for a in args if "=" in a}
    return args + [o for o in LFD_HYDRA_OPTIONS if o.split("=", 1)[0] not in chosen]  # after any flag (argparse)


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

    try:
        main()
        code = 0
    except KeyboardInterrupt as exc:  # said in one line by run(); no traceback for a stop the user asked for
        what, code = stop_reason(exc)
        if "stop" not in _said:  # stopped while the config was composed: no run had started
            print(f"lfd: {what} before the run started: nothing was done", file=sys.stderr)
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
