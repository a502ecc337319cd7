"""What the steps of one run share (:class:`Run`), and the run-wide decisions that every stage makes alike.

A leaf of :mod:`lfd.app`: it imports no stage, no command and no observer, so that every part of the
application (the flow, the online phase, the commands) can take a typed ``run: Run``.

- :func:`default_task_name`: the name a learned or corrected task is stored under, and the one that
  ``stage=correct`` and ``stage=export`` look for;
- :func:`sweep_job`: whether this run is a job of a ``-m`` sweep, whose stored versions never become
  the active ones.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from lfd.io.task_names import safe_task_name

if TYPE_CHECKING:
    from omegaconf import DictConfig
    from pluggy import HookRelay, PluginManager

    from lfd.app.summary import RunSummary

__all__ = ["Run", "default_task_name", "sweep_job"]


@dataclass
class Run:
    """One run: the composed config, the observers' hook, the summary, the recordings store and the library.

    ``plugins`` is the plugin manager behind ``hook``, for an observer of a part of the run
    (:meth:`observed_by`); ``None`` where nothing observes (a test, a notebook).
    """

    cfg: DictConfig
    run_dir: Path
    hook: HookRelay | None
    summary: RunSummary
    recordings_path: Path
    library_path: Path
    plugins: PluginManager | None = None

    def build(self, slot: str) -> Any:
        """The stage object of ``slot`` as the config describes it (``name`` + parameters)."""
        from lfd.app.config import stage_params
        from lfd.plugins import create

        name, params = stage_params(self.cfg.get(slot), slot)
        return create(slot, name, **params)

    @contextlib.contextmanager
    def observed_by(self, observer: object) -> Iterator[None]:
        """``observer`` sees the steps of the ``with`` block (the operator console, the online phase's)."""
        if self.plugins is None:
            yield
            return
        name = f"{type(observer).__name__}-{id(observer)}"
        self.plugins.register(observer, name=name)
        try:
            yield
        finally:
            self.plugins.unregister(name=name)


def default_task_name(cfg: Any) -> str:
    """The name a learned task is stored under: ``task`` when set, else derived from the source.

    ``source=sim``, and ``source=mcap`` reading the recordings store (``paths.recordings``),
    teach the assembly: ``"assembly"``. A source reading a path (``files``, ``mcap`` elsewhere)
    gives the file's or folder's stem (``.../robottasks9/pouring.npy`` -> ``"pouring"``), made a
    valid task name (``my data (1).npy`` -> ``"my_data_1"``, :func:`lfd.io.task_names.safe_task_name`).
    Any other source gives its own name (``source=synthetic`` -> ``"synthetic"``). An explicit
    ``task`` is returned as given: where it enters, :func:`lfd.io.task_names.check_task_name` checks it.
    """
    if cfg.get("task"):
        return str(cfg.task)
    source = cfg.source
    name = str(source.get("name", "") or "")
    path = source.get("path") if hasattr(source, "get") else None
    if name == "sim" or not name:
        return "assembly"
    if path:
        store = cfg.get("paths", {}).get("recordings") if hasattr(cfg, "get") else None
        if name == "mcap" and store and Path(str(path)).absolute() == Path(str(store)).absolute():
            return "assembly"
        stem = Path(str(path).rstrip("/\\")).stem
        return safe_task_name(stem or name, safe_task_name(name))
    return safe_task_name(name)


def sweep_job() -> bool:
    """True inside a job of a ``-m`` sweep (Hydra's mode is MULTIRUN); False otherwise, also without Hydra."""
    try:
        from hydra.core.hydra_config import HydraConfig
        from hydra.types import RunMode

        return bool(HydraConfig.get().mode == RunMode.MULTIRUN)
    except (ImportError, ValueError):  # ValueError: HydraConfig is not set (compose API, plain Python)
        return False
